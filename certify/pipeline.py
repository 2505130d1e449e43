"""The one-way pipeline: system → generators (untrusted) → kernel (trusted) → proofs and reports."""

from __future__ import annotations

import os
import signal
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

from certify.atomic import write_atomic
from certify.certified_sets import SimulationEvidence
from certify.document import build_document, serialize
from certify.dsl import CertificateRequest, System
from certify.dsl.model import MAX_SYSTEM_NAME, is_system_name
from certify.errors import InputError
from certify.generators import GENERATORS, Generated, GenerationFailed, validate
from certify.generators.base import certificate_id
from certify.kernel import verify_document
from certify.kernel.verdict import CertificateVerdict
from certify.report.data import report_data
from certify.results import INCONCLUSIVE, VERIFIED, CertificateResult, CheckResult


def _not_generated(request: CertificateRequest, detail: str) -> CertificateResult:
    """An inconclusive result for a certificate certify could not produce: nothing was proved."""
    return CertificateResult(id=certificate_id(request),
                             kind=request.kind, theorem="", citation="", verdict=INCONCLUSIVE, claims={},
                             obligations=[{"name": "generate", "method": "none", "verdict": INCONCLUSIVE,
                                           "detail": detail}],
                             instantiation={}, evidence={"warnings": [detail]})


def _generate(system: System, request: CertificateRequest) -> Generated | CertificateResult:
    """Run the request's generator under a guard: whatever goes wrong becomes an inconclusive result
    that names it (one bad request never costs the others), never a traceback."""
    generator = GENERATORS.get(request.kind)
    if generator is None:
        return _not_generated(request, f"certify has no generator for '{request.kind}' certificates yet")
    try:
        generated = generator(system, request)
    except GenerationFailed as failure:
        return _not_generated(request, f"no certificate found: {failure}")
    except InputError as error:
        return _not_generated(request, f"bad request: {error}")
    except Exception as error:  # noqa: BLE001 — the guard: an unexpected failure is named, not raised
        return _not_generated(request, f"the generator failed ({type(error).__name__}: {error}); "
                                       "nothing was proved; please report it")
    theorem = dict(generated.certificate["theorem"])  # a copy: generators share their theorem constants
    generated.certificate.update(id=certificate_id(request), name=request.name, theorem=theorem)
    return generated


def _double_check(system: System, g: Generated, result: CertificateResult, samples: int) -> None:
    """Simulate the certified set (or, for a model-following certificate, the plant under its loops); record
    the evidence, and flag a contradiction of a verified claim."""
    if g.certified_set is None and g.tracking is None:
        return
    if samples <= 0:
        result.evidence["simulation"] = {"skipped": "simulation turned off (samples = 0)"}
        return
    from certify.simulate import double_check, tracking_check  # scipy and matplotlib: only to simulate

    if g.certified_set is not None:
        sim = double_check(system, g.certified_set, samples=samples)
    else:
        assert g.tracking is not None
        sim = tracking_check(system, g.tracking, samples=samples)
        _tracks(system, g, sim)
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


def _tracks(system: System, g: Generated, sim: SimulationEvidence) -> None:
    """Run the system's tracks that take their gains from this model-following certificate: each adds its
    table of metrics (``track NAME``), its plots and its counterexamples to the certificate's evidence, and a
    run that collides or leaves the system's limits a line to its ``collisions`` or ``out_of_limits`` (the
    check is then not verified, as for a scenario)."""
    from certify.simulate.tracks import track_check

    assert g.tracking is not None
    for track in (t for t in system.tracks if t.certificate == g.certificate.get("id")):
        try:
            found = track_check(system, g.tracking, track)
        except (ValueError, ArithmeticError) as error:
            sim.evidence.setdefault("warnings", []).append(f"track {track.name} not simulated: {error}")
            continue
        sim.evidence[f"track {track.name}"] = found["table"]
        for key in ("collisions", "out_of_limits"):
            if found[key]:
                sim.evidence.setdefault(key, []).extend(found[key])
        sim.evidence["counterexamples"] += found["counterexamples"]
        sim.plots += found["plots"]
        sim.contradicts = sim.contradicts or bool(found["counterexamples"])


def _source(system: System) -> dict[str, str] | None:
    """The file the system was read from: its base name and the sha256 of its text followed by the texts of
    the plants it uses (docs/formats.md)."""
    if not system.file:
        return None
    return {"file": Path(system.file).name, "sha256": system.source_sha256()}


def _kernel(document: dict[str, Any]) -> tuple[list[CertificateVerdict | None], str | None]:
    """The kernel's verdict per certificate, or None for all with the reason when the kernel could not
    read the document (a bug in certify's front end or generators: nothing is proved then)."""
    try:
        verdict = verify_document(document)
    except Exception as error:  # noqa: BLE001 — named in every certificate, never a traceback
        return [None] * len(document["certificates"]), f"the kernel failed ({type(error).__name__}: {error})"
    if verdict.error is not None:
        return [None] * len(document["certificates"]), f"the kernel rejected the document: {verdict.error}"
    return list(verdict.certificates), None


def check(system: System, samples: int = 48,
          on_certificate: Callable[[str], None] | None = None) -> CheckResult:
    """Generate every certificate ``system`` asks for, have the kernel check them, then simulate.

    Parameters
    ----------
    system : System
        A parsed system file (:func:`certify.load`).
    samples : int
        Initial conditions simulated per certified set (0: no simulation).
    on_certificate : callable, optional
        Called with each requested certificate's id as its generation starts (progress bars).

    Nothing is written; see :func:`write_outputs`.
    """
    validate(system)
    if samples < 0:
        raise ValueError(f"samples must be ≥ 0, not {samples}")
    start = time.perf_counter()
    outcomes = []
    for request in system.certificates:
        if on_certificate is not None:
            on_certificate(certificate_id(request))
        outcomes.append((request, _generate(system, request)))
    generated = [o for _, o in outcomes if isinstance(o, Generated)]
    document = build_document(system.canonical(), [g.certificate for g in generated], _source(system))
    generate_time = time.perf_counter() - start

    start = time.perf_counter()
    verdicts, failure = _kernel(document)
    kernel_time = time.perf_counter() - start

    start = time.perf_counter()
    checked = iter(zip(generated, verdicts, strict=True))
    results = []
    for request, outcome in outcomes:
        if isinstance(outcome, CertificateResult):
            results.append(outcome)
            continue
        g, cv = next(checked)
        if cv is None:
            results.append(_not_generated(request, str(failure)))
            continue
        result = CertificateResult(id=cv.id, kind=cv.kind, theorem=cv.theorem,
                                   citation=g.certificate["theorem"]["citation"], verdict=cv.verdict,
                                   claims=g.certificate["claims"],
                                   obligations=[o.to_dict() for o in cv.obligations],
                                   instantiation=g.certificate["instantiation"], evidence=dict(g.evidence),
                                   statement=cv.statement, conclusion=cv.conclusion)
        _double_check(system, g, result, samples)
        results.append(result)
    scenarios: list[dict[str, Any]] = []
    if samples > 0 and system.scenarios:
        from certify.simulate import scenario_plots

        scenarios = scenario_plots(system)
    simulate_time = time.perf_counter() - start
    timings = {"generate": generate_time, "kernel": kernel_time, "simulate": simulate_time}
    tracked = [c.evidence.get("simulation", {}) for c in results]
    collisions = [*(p["evidence"]["clearance"]["summary"] for p in scenarios
                    if p.get("evidence", {}).get("clearance", {}).get("verdict", "clear") != "clear"),
                  *(line for sim in tracked for line in sim.get("collisions", []))]
    out_of_limits = [*(p["evidence"]["limits"]["summary"] for p in scenarios
                       if p.get("evidence", {}).get("limits", {}).get("verdict", "within") != "within"),
                     *(line for sim in tracked for line in sim.get("out_of_limits", []))]
    result = CheckResult(name=system.name, file=system.file, document=document, certificates=results,
                         timings=timings, collisions=collisions, out_of_limits=out_of_limits)
    result.report = report_data(system, result)
    result.report["scenarios"] = scenarios
    return result


@dataclass
class Written:
    """What :func:`write_outputs` wrote: the proof always, the reports unless they failed."""

    proof: Path
    reports: list[Path] = field(default_factory=list)
    report_error: str | None = None


def _first_line(error: BaseException) -> str:
    """The first line of an error's message ("" when it has none)."""
    text = str(error).strip()
    return text.splitlines()[0] if text else ""


def write_outputs(result: CheckResult, proofs_dir: Path, reports_dir: Path | None,
                  root: Path = Path()) -> Written:
    """Write ``proofs_dir/NAME.cert.json`` first, then (unless ``reports_dir`` is None) the HTML and PDF
    reports.

    Relative folders are in ``root`` (default: this process's working folder; a dask worker is given the
    command's). The paths returned, and the certificate named in the reports, are as the folders were
    given, wherever this process runs.

    Every file is written atomically. A report that cannot be rendered never costs the proof: the error
    is returned in ``report_error`` (one line) and the earlier reports are left as they were.

    Raises
    ------
    InputError
        Before anything is written, when the system's name cannot name a file (see
        :func:`certify.dsl.model.is_system_name`; a parsed system's name always can).
    """
    from certify.report import write_reports

    if not is_system_name(result.name):
        raise InputError(f"the system name '{result.name}' cannot name its files: at most {MAX_SYSTEM_NAME} "
                         "ASCII letters, digits and '_', not starting with a digit")
    proof = Path(proofs_dir) / f"{result.name}.cert.json"
    write_atomic(root / proof, serialize(result.document))
    written = Written(proof)
    if reports_dir is not None:
        try:
            reports = write_reports(result.report, Path(reports_dir), str(proof), root)
            written.reports = [Path(reports_dir) / report.name for report in reports]
        except Exception as error:  # noqa: BLE001 — reported as one line; the proof is already safe
            first = _first_line(error)
            written.report_error = f"the report of {result.name} failed ({type(error).__name__}: {first})"
    return written


#: The variables that set how many threads BLAS and OpenMP start in a process.
THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


#: Whether SIGINT can be blocked while the pool starts its workers (POSIX; not on Windows).
_CAN_BLOCK = hasattr(signal, "pthread_sigmask")


def _start_worker() -> None:
    """A worker ignores Ctrl-C (the command stops it), and its BLAS and OpenMP run one thread (unless set
    in the environment): the pool's processes already keep the cores busy, and threads spinning beside
    them cost CPU for nothing. A worker is started with SIGINT blocked (:func:`run_tasks`), so that a
    Ctrl-C while it imports is not a traceback; ignored from here on, one already pending is dropped."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if _CAN_BLOCK:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    for name in THREAD_VARIABLES:
        os.environ.setdefault(name, "1")


Task = TypeVar("Task")
Outcome = TypeVar("Outcome")


def run_tasks(function: Callable[[Task], Outcome], tasks: Sequence[Task], workers: int,
              on_done: Callable[[int], None]) -> list[Outcome]:
    """``function`` of every task, each in a process of a pool of ``workers`` (started by *spawn*).

    Parameters
    ----------
    function : callable
        A module-level function (the pool pickles it by name); it and the tasks are pickled to the workers,
        the outcomes back.
    tasks : sequence
        Independent tasks (systems), started in this order.
    workers : int
        The most processes run at once (at least 1; no more than there are tasks are started). Each runs
        BLAS and OpenMP on one thread, unless :data:`THREAD_VARIABLES` say otherwise.
    on_done : callable
        Called here with a task's index as it finishes, in whatever order they finish (progress bars).

    Returns
    -------
    list
        The outcomes in the order of ``tasks``, whatever order they finished in.

    The first exception raised by a task (or a ``KeyboardInterrupt`` here, or a worker that died,
    ``BrokenProcessPool``) is raised here once no worker is left running: the tasks not started are
    cancelled and the running ones stopped (workers ignore SIGINT: Ctrl-C reaches this process, which
    terminates them). What a task writes, it writes atomically, so a stopped task leaves the files of the
    others as they were.
    """
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    pool = ProcessPoolExecutor(min(workers, len(tasks)), mp_context=multiprocessing.get_context("spawn"),
                               initializer=_start_worker)
    try:
        if _CAN_BLOCK:  # the workers start (on submit) with SIGINT blocked, as this process is for a moment
            signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:
            futures = {pool.submit(function, task): index for index, task in enumerate(tasks)}
        finally:  # a Ctrl-C pressed meanwhile is raised here, once unblocked
            if _CAN_BLOCK:
                signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
        for future in as_completed(futures):
            future.result()
            on_done(futures[future])
        return [future.result() for future in futures]
    except BaseException:
        for process in list(pool._processes.values()):  # no public way before Python 3.14
            process.terminate()
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


#: Seconds to wait for a dask scheduler to answer, and for its first worker.
DASK_TIMEOUT = 10


def certify_version() -> str:
    """The version of certify this process runs (asked of each dask worker: all must run the same)."""
    from certify.version import __version__

    return __version__


def run_on_dask(function: Callable[[Task], Outcome], tasks: Sequence[Task], address: str,
                on_done: Callable[[int], None]) -> list[Outcome]:
    """``function`` of every task, on the workers of the dask.distributed cluster at ``address``.

    Parameters
    ----------
    function, tasks, on_done
        As for :func:`run_tasks`. The workers must see the files the tasks name (one machine, or a shared
        file system: a ``LocalCluster``, a SLURM cluster's shared home) and run this version of certify.
    address : str
        The scheduler's address, e.g. ``tcp://127.0.0.1:8786``.

    Returns
    -------
    list
        The outcomes in the order of ``tasks``.

    Raises
    ------
    InputError
        Before any task is sent: no scheduler answers at ``address`` within :data:`DASK_TIMEOUT` s, it
        has no worker, a worker runs more than one thread (a task is a process's work: matplotlib and the
        solvers are not thread-safe), or a worker runs another version of certify.

    The first exception raised by a task (or a ``KeyboardInterrupt`` here) cancels the tasks not finished
    and is raised here; what a task wrote, it wrote atomically.
    """
    from distributed import Client, as_completed
    from distributed.comm import get_address_host, parse_address
    from distributed.comm.registry import get_backend

    try:  # a malformed address before any connection (a Client that failed to start hangs as it is freed)
        get_backend(parse_address(address)[0])
        get_address_host(address)
    except (ValueError, TypeError) as error:
        raise InputError(f"--dask {address}: not a dask scheduler address ({_first_line(error)})") from None
    try:
        client = Client(address, timeout=DASK_TIMEOUT, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as error:
        reason = _first_line(error) or type(error).__name__
        raise InputError(f"--dask {address}: no dask scheduler answers there ({reason})") from None
    with client:
        try:
            client.wait_for_workers(1, timeout=DASK_TIMEOUT)
        except TimeoutError:
            raise InputError(f"--dask {address}: no worker joined in {DASK_TIMEOUT} s") from None
        threaded = sorted(w for w, n in client.nthreads().items() if n != 1)
        if threaded:
            raise InputError(f"--dask {address}: worker {threaded[0]} runs {client.nthreads()[threaded[0]]} "
                             "threads; start the workers with one thread each (dask worker ADDRESS "
                             "--nthreads 1 --nworkers N)")
        ours = certify_version()
        other = next(((w, v) for w, v in sorted(client.run(certify_version).items()) if v != ours), None)
        if other is not None:
            raise InputError(f"--dask {address}: worker {other[0]} runs certify {other[1]}, this command "
                             f"{ours}: install the same version on every worker")
        futures = client.map(function, list(tasks), pure=False)
        index = {future.key: i for i, future in enumerate(futures)}
        try:
            for future in as_completed(futures, loop=client.loop):
                future.result()
                on_done(index[future.key])
            return [future.result() for future in futures]
        except BaseException:
            client.cancel(futures)
            raise
