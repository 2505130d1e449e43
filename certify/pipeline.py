"""The one-way pipeline: system → generators (untrusted) → kernel (trusted) → proofs and reports."""

from __future__ import annotations

import hashlib
import platform
import time
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path
from typing import Any

from certify import __version__
from certify.atomic import write_atomic
from certify.document import build_document, serialize
from certify.dsl import System
from certify.generators import GENERATORS, Generated
from certify.kernel import verify_document
from certify.results import INCONCLUSIVE, CertificateResult, CheckResult

#: What the reports say is trusted rather than checked, per certificate kind.
TRUSTED = {
    "kalman": "Trusted: the Kalman rank theorem (and, at an equilibrium, the linearization principle), "
              "as cited. Checked by the kernel: the equilibrium, the Jacobians, and the rank of the "
              "controllability matrix, exactly or with rigorous intervals.",
}

DEPENDENCIES = ("python-flint", "sympy", "numpy", "lark", "Jinja2", "typst", "rich")


def _unimplemented(kind: str, request_id: str) -> CertificateResult:
    detail = f"certify has no generator for '{kind}' certificates yet"
    return CertificateResult(id=request_id, kind=kind, theorem="", citation="", verdict=INCONCLUSIVE,
                             claims={}, obligations=[{"name": "generate", "method": "none",
                                                      "verdict": INCONCLUSIVE, "detail": detail}],
                             instantiation={}, evidence={"warnings": [detail]})


def check(system: System) -> CheckResult:
    """Generate every certificate ``system`` asks for and have the kernel check them.

    Nothing is written; see :func:`write_outputs`.
    """
    start = time.perf_counter()
    generated: list[Generated] = []
    missing: list[CertificateResult] = []
    for request in system.certificates:
        generator = GENERATORS.get(request.kind)
        if generator is None:
            missing.append(_unimplemented(request.kind, f"{request.kind}@{request.at}" if request.at
                                          else request.kind))
        else:
            generated.append(generator(system, request))
    canonical = system.canonical()
    document = build_document(canonical, [g.certificate for g in generated])
    generate_time = time.perf_counter() - start

    start = time.perf_counter()
    verdict = verify_document(document)
    kernel_time = time.perf_counter() - start
    if verdict.error is not None:
        raise RuntimeError(f"the kernel rejected a freshly generated document: {verdict.error}")

    results = [
        CertificateResult(id=cv.id, kind=cv.kind, theorem=cv.theorem,
                          citation=g.certificate["theorem"]["citation"], verdict=cv.verdict,
                          claims=g.certificate["claims"],
                          obligations=[o.to_dict() for o in cv.obligations],
                          instantiation=g.certificate["instantiation"], evidence=g.evidence)
        for g, cv in zip(generated, verdict.certificates, strict=True)
    ] + missing
    result = CheckResult(name=system.name, file=system.file, document=document, certificates=results,
                         timings={"generate": generate_time, "kernel": kernel_time})
    result.report = report_data(system, result)
    return result


def _versions() -> dict[str, str]:
    versions = {}
    for name in DEPENDENCIES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def report_data(system: System, result: CheckResult) -> dict[str, Any]:
    """The data the HTML and PDF reports are rendered from (see certify.report)."""
    canonical = result.document["system"]
    text = serialize(result.document)
    return {
        "system": {"name": system.name, "title": system.title, "source": system.source,
                   "file": system.file, "hash": result.document["system_hash"],
                   "states": canonical["states"], "inputs": canonical["inputs"],
                   "parameters": canonical["parameters"], "equations": canonical["dynamics"],
                   "equilibria": canonical["equilibria"]},
        "verdict": result.verdict,
        "certificates": [{**c.summary(), "citation": c.citation, "instantiation": c.instantiation,
                          "trusted": TRUSTED.get(c.kind, "")} for c in result.certificates],
        "provenance": {
            "certify_version": __version__, "python": platform.python_version(),
            "dependencies": _versions(), "certificate_file": f"proofs/{system.name}.cert.json",
            "certificate_hash": "sha256:" + hashlib.sha256(text.encode()).hexdigest(),
            "system_hash": result.document["system_hash"],
            "generated": datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
            "timings": {k: round(v, 4) for k, v in result.timings.items()},
        },
    }


def write_outputs(result: CheckResult, proofs_dir: Path, reports_dir: Path | None) -> list[Path]:
    """Write ``proofs/NAME.cert.json`` and, unless ``reports_dir`` is None, the HTML and PDF reports.

    Every file is written atomically; reports are rendered in full before any is written.
    """
    from certify.report import write_reports

    written = []
    if reports_dir is not None:
        written.extend(write_reports(result.report, reports_dir))
    written.append(write_atomic(proofs_dir / f"{result.name}.cert.json", serialize(result.document)))
    return written
