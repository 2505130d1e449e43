"""The one-way pipeline: system → generators (untrusted) → kernel (trusted) → proofs and reports."""

from __future__ import annotations

import time
from pathlib import Path

from certify.atomic import write_atomic
from certify.document import build_document, serialize
from certify.dsl import CertificateRequest, System
from certify.generators import GENERATORS, Generated, GenerationFailed, validate
from certify.generators.base import certificate_id
from certify.kernel import verify_document
from certify.report.data import report_data
from certify.results import INCONCLUSIVE, VERIFIED, CertificateResult, CheckResult
from certify.simulate import double_check, scenario_plots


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
