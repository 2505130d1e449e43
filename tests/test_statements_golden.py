"""Golden files of the kernel's words about every committed proof (issue 24): what each certificate is said to
prove — its conclusion, its statement and its headline — and the document's headline, as ``certify verify``
composes them from the kernel's verdict. A change of words is a visible diff in review (black's pattern,
as tests/test_cli_golden.py does for the CLI's tables).

The proofs are read as committed (proofs/*.cert.json and proofs/expected_failures/); when they are
regenerated (``make demo``) or the kernel's templates change, regenerate the golden files with

    CERTIFY_UPDATE_GOLDEN=1 .venv/bin/pytest tests/test_statements_golden.py

and read every changed line of tests/golden/statements/ before committing it: each is a claim certify makes.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from certify.kernel import verify_document
from certify.results import CertificateResult, CheckResult

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = Path(__file__).parent / "golden" / "statements"
PROOFS = sorted((ROOT / "proofs").glob("*.cert.json")) + sorted(
    (ROOT / "proofs" / "expected_failures").glob("*.cert.json"))
UPDATE = bool(os.environ.get("CERTIFY_UPDATE_GOLDEN"))


def _name(proof: Path) -> str:
    """The golden file of a proof, relative to GOLDEN: ``sta.txt``, ``expected_failures/saddle.txt``."""
    return str(proof.relative_to(ROOT / "proofs")).removesuffix(".cert.json") + ".txt"


def words(proof: Path) -> str:
    """What the kernel says about one certificate file, one line per item, in the CLI's composition."""
    verdict = verify_document(json.loads(proof.read_text(encoding="utf-8")))
    certificates = [CertificateResult(id=c.id, kind=c.kind, theorem=c.theorem, citation="", verdict=c.verdict,
                                      claims=dict(c.claims), obligations=[], instantiation={},
                                      statement=c.statement, conclusion=c.conclusion)
                    for c in verdict.certificates]
    system = CheckResult(name=verdict.system, file=str(proof.relative_to(ROOT)), document={},
                         certificates=certificates, timings={})
    lines = [f"# certify verify {system.file}: the kernel's words (tests/test_statements_golden.py)",
             f"verdict: {verdict.verdict}" + (f" ({verdict.error})" if verdict.error else ""),
             f"headline: {system.headline}"]
    for c in certificates:
        lines += ["", f"certificate: {c.id} ({c.kind}, {c.verdict})", f"theorem: {c.theorem}",
                  f"conclusion: {c.conclusion}", f"statement: {c.statement}", f"headline: {c.headline}"]
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("proof", PROOFS, ids=_name)
def test_words_match_golden_file(proof: Path) -> None:
    golden = GOLDEN / _name(proof)
    said = words(proof)
    if UPDATE:
        golden.parent.mkdir(parents=True, exist_ok=True)
        golden.write_text(said, encoding="utf-8")
    assert golden.is_file(), f"no golden file {golden.relative_to(ROOT)}: regenerate (see this module)"
    assert said == golden.read_text(encoding="utf-8")


def test_every_golden_file_has_its_proof() -> None:
    expected = {_name(p) for p in PROOFS}
    stale = sorted(str(p.relative_to(GOLDEN)) for p in GOLDEN.rglob("*.txt")
                   if str(p.relative_to(GOLDEN)) not in expected)
    if UPDATE:
        for name in stale:
            (GOLDEN / name).unlink()
        stale = []
    assert not stale, f"golden files without a proof: {stale}"
    assert PROOFS, "no proof found"


def test_the_golden_files_say_what_issue_24_requires() -> None:
    # The sliding-mode conclusions name their set: from z2 = 10 (others 0) s = om + z1 + z2 = 10 is outside
    # Λ ⊂ {|s| ≤ 1}, and s does not reach 0 within 2.94 there (ṡ = −sign(s) + Δ with |Δ| < 1 near Λ only)
    for name in ("smc_dynamic", "sta", "host_r1", "host_r1_perturbed"):
        text = (GOLDEN / f"{name}.txt").read_text(encoding="utf-8")
        sliding = text.partition("(sliding_mode, verified)")[2]
        conclusion = sliding.partition("conclusion: ")[2].partition("\n")[0]
        assert conclusion.startswith(("from Λ, ", "for the system's μ = ")) and "from Λ" in conclusion, name
        assert "from every initial state in λ = {" in sliding.lower(), name
        headline = text.partition("headline: ")[2].partition("\n")[0]
        assert "from Λ" in headline, name
