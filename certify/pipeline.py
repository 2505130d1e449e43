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
from certify.dsl import CertificateRequest, System
from certify.generators import GENERATORS, Generated, GenerationFailed, validate
from certify.generators.base import certificate_id
from certify.kernel import verify_document
from certify.results import INCONCLUSIVE, VERIFIED, CertificateResult, CheckResult
from certify.simulate import double_check, scenario_plots

#: What the reports say is trusted rather than checked, per certificate kind.
TRUSTED = {
    "kalman": "Trusted: the Kalman rank theorem (and, at an equilibrium, the linearization principle), "
              "as cited. Checked by the kernel: the equilibrium, the Jacobians, and the rank of the "
              "controllability matrix, exactly or with rigorous intervals.",
    "lyapunov_lmi": "Trusted: Lyapunov's theorem for linear systems (and, at an equilibrium of a "
                    "nonlinear system, the indirect method), as cited. Checked by the kernel: the "
                    "equilibrium, the Jacobian A, P ≻ 0 and −(AᵀP + PA + 2αP) ≻ 0 by exact LDLᵀ.",
    "sos_lyapunov": "Trusted: Lyapunov's direct method, as cited. Checked by the kernel: V(0) = 0, both "
                    "polynomial identities coefficient by coefficient, and both Gram matrices ⪰ 0 exactly.",
    "region_of_attraction": "Trusted: the sublevel-set estimate of the region of attraction, as cited. "
                            "Checked by the kernel: both SOS identities with the multiplier, and every "
                            "Gram matrix ⪰ 0, in exact rational arithmetic.",
    "lyapunov_identity": "Trusted: Lyapunov's direct method, as cited. Checked by the kernel: V as a "
                         "quadratic form with S ≻ 0, and V̇ = −wᵀDw as an exact identity (trigonometric "
                         "terms handled exactly).",
    "lasalle": "Trusted: LaSalle's invariance principle, as cited. Checked by the kernel: V as a quadratic "
               "form with S(x) ≻ 0 (rigorous intervals on a cover), V̇ = −wᵀDw ≤ 0 exactly, and the "
               "invariance identity on {V̇ = 0}.",
}

DEPENDENCIES = ("python-flint", "sympy", "numpy", "scipy", "cvxpy", "clarabel", "scs", "lark", "Jinja2",
                "typst", "rich", "matplotlib")


def _not_generated(request: CertificateRequest, detail: str) -> CertificateResult:
    """An inconclusive result for a certificate certify could not produce: nothing was proved."""
    return CertificateResult(id=certificate_id(request),
                             kind=request.kind, theorem="", citation="", verdict=INCONCLUSIVE, claims={},
                             obligations=[{"name": "generate", "method": "none", "verdict": INCONCLUSIVE,
                                           "detail": detail}],
                             instantiation={}, evidence={"warnings": [detail]})


def _generate(system: System, request: CertificateRequest) -> Generated | CertificateResult:
    generator = GENERATORS.get(request.kind)
    if generator is None:
        return _not_generated(request, f"certify has no generator for '{request.kind}' certificates yet")
    try:
        return generator(system, request)
    except GenerationFailed as failure:
        return _not_generated(request, f"no certificate found: {failure}")


def _double_check(system: System, g: Generated, result: CertificateResult, samples: int) -> None:
    """Simulate the certified set; record the evidence, and flag a contradiction of a verified claim."""
    if g.certified_set is None or samples <= 0:
        return
    sim = double_check(system, g.certified_set, samples=samples)
    result.evidence["simulation"] = sim.evidence
    result.plots = sim.plots
    if sim.contradicts:
        if result.verdict == VERIFIED:
            result.contradicted = True
            result.evidence.setdefault("warnings", []).append(
                "BUG: the kernel verified this certificate but simulation found counterexamples; "
                "please report it")
        else:
            result.evidence.setdefault("warnings", []).append(
                "simulation found counterexamples to this (unverified) claim")


def check(system: System, samples: int = 48) -> CheckResult:
    """Generate every certificate ``system`` asks for, have the kernel check them, then simulate.

    ``samples`` initial conditions are simulated per certified set (0: no simulation). Nothing is
    written; see :func:`write_outputs`.
    """
    validate(system)
    start = time.perf_counter()
    outcomes = [_generate(system, request) for request in system.certificates]
    generated = [o for o in outcomes if isinstance(o, Generated)]
    document = build_document(system.canonical(), [g.certificate for g in generated])
    generate_time = time.perf_counter() - start

    start = time.perf_counter()
    verdict = verify_document(document)
    kernel_time = time.perf_counter() - start
    if verdict.error is not None:
        raise RuntimeError(f"the kernel rejected a freshly generated document: {verdict.error}")

    start = time.perf_counter()
    checked = iter(zip(generated, verdict.certificates, strict=True))
    results = []
    for outcome in outcomes:
        if isinstance(outcome, CertificateResult):
            results.append(outcome)
            continue
        g, cv = next(checked)
        result = CertificateResult(id=cv.id, kind=cv.kind, theorem=cv.theorem,
                                   citation=g.certificate["theorem"]["citation"], verdict=cv.verdict,
                                   claims=g.certificate["claims"],
                                   obligations=[o.to_dict() for o in cv.obligations],
                                   instantiation=g.certificate["instantiation"], evidence=dict(g.evidence))
        _double_check(system, g, result, samples)
        results.append(result)
    scenarios = scenario_plots(system) if samples > 0 else []
    simulate_time = time.perf_counter() - start
    timings = {"generate": generate_time, "kernel": kernel_time, "simulate": simulate_time}
    result = CheckResult(name=system.name, file=system.file, document=document, certificates=results,
                         timings=timings)
    result.report = report_data(system, result)
    result.report["scenarios"] = scenarios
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
                          "evidence": {k: v for k, v in c.evidence.items() if k != "simulation"},
                          "trusted": TRUSTED.get(c.kind, ""), "plots": c.plots,
                          "simulation": c.evidence.get("simulation", {})} for c in result.certificates],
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
