"""Golden files of the kernel's words about every committed proof (issue 24), one file per certificate kind
(issue 19): what each certificate of that kind is said to prove — its theorem, conclusion, statement and
headline — as ``certify verify`` composes them from the kernel's verdict; ``documents.txt`` holds each
certificate file's verdict and headline. The kernel's words are an interface: a change of words is a
visible diff in its kind's file in review (black's pattern, as tests/test_cli_golden.py does for the CLI's
tables).

The proofs are read as committed (proofs/*.cert.json and proofs/expected_failures/); when they are
regenerated (``make demo``) or the kernel's templates change, regenerate the golden files with

    CERTIFY_UPDATE_GOLDEN=1 .venv/bin/pytest tests/test_statements_golden.py

and read every changed line of tests/golden/statements/ before committing it: each is a claim certify makes.
"""

from __future__ import annotations

import functools
import json
import os
from pathlib import Path

import pytest
from helpers import ROOT

from certify.kernel import verify_document
from certify.results import CertificateResult, CheckResult

GOLDEN = Path(__file__).parent / "golden" / "statements"
PROOFS = sorted((ROOT / "proofs").glob("*.cert.json")) + sorted(
    (ROOT / "proofs" / "expected_failures").glob("*.cert.json"))
UPDATE = bool(os.environ.get("CERTIFY_UPDATE_GOLDEN"))
#: The golden file of the documents' verdicts and headlines (every other file is a kind's).
DOCUMENTS = "documents"


def _kinds() -> list[str]:
    """The kinds of the committed certificates, as their files name them (read without checking)."""
    docs = [json.loads(p.read_text(encoding="utf-8")) for p in PROOFS]
    return sorted({str(c.get("kind")) for d in docs for c in d.get("certificates") or []})


@functools.cache
def words() -> dict[str, str]:
    """What the kernel says about the committed proofs, in the CLI's composition: the text of each golden
    file by name (a kind, or ``documents``), one line per item, the proofs in order."""
    title = "# the kernel's {} in proofs/ (tests/test_statements_golden.py)"
    files = {DOCUMENTS: [title.format("verdict and headline of every certificate file")]}
    for proof in PROOFS:
        verdict = verify_document(json.loads(proof.read_text(encoding="utf-8")))
        certificates = [CertificateResult(id=c.id, kind=c.kind, theorem=c.theorem, citation="",
                                          verdict=c.verdict, claims=dict(c.claims), obligations=[],
                                          instantiation={}, statement=c.statement, conclusion=c.conclusion)
                        for c in verdict.certificates]
        system = CheckResult(name=verdict.system, file=str(proof.relative_to(ROOT)), document={},
                             certificates=certificates, timings={})
        files[DOCUMENTS] += ["", f"certify verify {system.file}",
                             f"verdict: {verdict.verdict}" + (f" ({verdict.error})" if verdict.error else ""),
                             f"headline: {system.headline}"]
        for c in certificates:
            lines = files.setdefault(c.kind, [title.format(f"words for every {c.kind} certificate")])
            lines += ["", f"{system.file}: {c.id} ({c.verdict})", f"theorem: {c.theorem}",
                      f"conclusion: {c.conclusion}", f"statement: {c.statement}", f"headline: {c.headline}"]
    return {name: "\n".join(lines) + "\n" for name, lines in files.items()}


@pytest.mark.parametrize("name", [DOCUMENTS, *_kinds()])
def test_words_match_golden_file(name: str) -> None:
    golden = GOLDEN / f"{name}.txt"
    said = words()[name]
    if UPDATE:
        GOLDEN.mkdir(parents=True, exist_ok=True)
        golden.write_text(said, encoding="utf-8")
    assert golden.is_file(), f"no golden file {golden.relative_to(ROOT)}: regenerate (see this module)"
    assert said == golden.read_text(encoding="utf-8")


def test_every_golden_file_has_its_kind() -> None:
    expected = {f"{name}.txt" for name in words()}
    stale = sorted(str(p.relative_to(GOLDEN)) for p in GOLDEN.rglob("*.txt")
                   if str(p.relative_to(GOLDEN)) not in expected)
    if UPDATE:
        for name in stale:
            (GOLDEN / name).unlink()
        for folder in sorted((p for p in GOLDEN.rglob("*") if p.is_dir()), reverse=True):
            if not any(folder.iterdir()):
                folder.rmdir()
        stale = []
    assert not stale, f"golden files without a kind: {stale}"
    assert PROOFS, "no proof found"


def _section(text: str, proof: str) -> str:
    """The lines a golden file holds about ``proofs/PROOF.cert.json``, up to the next proof's."""
    return text.partition(f"\nproofs/{proof}.cert.json: ")[2].partition("\n\n")[0]


def test_the_golden_files_say_what_issue_24_requires() -> None:
    # The sliding-mode conclusions name their set: from z2 = 10 (others 0) s = om + z1 + z2 = 10 is outside
    # Λ ⊂ {|s| ≤ 1}, and s does not reach 0 within 2.94 there (ṡ = −sign(s) + Δ with |Δ| < 1 near Λ only)
    sliding = (GOLDEN / "sliding_mode.txt").read_text(encoding="utf-8")
    for name in ("smc_dynamic", "sta", "host_r1", "host_r1_perturbed"):
        section = _section(sliding, name)
        assert "(verified)" in section.partition("\n")[0], name
        conclusion = section.partition("conclusion: ")[2].partition("\n")[0]
        assert conclusion.startswith(("from Λ, ", "for the system's μ = ")) and "from Λ" in conclusion, name
        assert "from every initial state in λ = {" in section.lower(), name
        documents = (GOLDEN / f"{DOCUMENTS}.txt").read_text(encoding="utf-8")
        headline = documents.partition(f"certify verify proofs/{name}.cert.json\n")[2].split("\n")[1]
        assert headline.startswith("headline: ") and "from Λ" in headline, name
