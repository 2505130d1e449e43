"""The ``certify`` command line: ``check``, ``verify``, ``reproduce``.

Exit codes: 0 everything verified (or reproduced) and the evidence agrees; 1 something not verified,
rejected or contradicted, or a report that could not be written; 2 bad input or usage, reported as
one line on stderr. ``check --expect-failure PATH`` turns the first two around for the systems there
(``systems/expected_failures/`` by convention): each must *not* verify, and one that does exits 1.

``verify`` imports the kernel alone: numpy, scipy and cvxpy are never loaded by it, and sympy only
with the DSL front end, when a system file is compared (``--system FILE.sys``, or by default the
project's ``systems/NAME.sys``, see :func:`project_system_files`; ``--no-system-check`` compares none)
whose canonical system is not remembered (:mod:`certify.system_memo`).

By default every command prints one unbroken line per system (or certificate file, or claim), a line
per certificate that is not verified, and a summary line counting them by verdict (:func:`tally`);
``--verbose`` adds the tables, whose columns are named by the ``--json`` keys they show.

Everything shown on a terminal passes through :func:`printable`: names, ids and messages come from
files a user may have been handed, and a bidi override or a lone surrogate in them must neither
reorder what the user reads nor crash the command.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import BrokenExecutor
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

from rich.console import Console
from rich.progress import BarColumn, Progress, TaskID, TextColumn, TimeElapsedColumn
from rich.table import Table
from rich.text import Text

from certify.errors import InputError
from certify.results import VERIFIED
from certify.version import __version__

if TYPE_CHECKING:  # the front end (sympy) is imported only when a system file is read
    from certify.dsl import System

EXIT_OK, EXIT_NOT_VERIFIED, EXIT_BAD_INPUT = 0, 1, 2
EXIT_CODES = ("Exit codes: 0 everything verified (reproduced) and the evidence agrees; 1 something "
              "not verified (rejected, inconclusive, contradicted by simulation, a scenario that collides, "
              "about another system "
              "than its system file, a number that differs), an --expect-failure system that verified, or a "
              "report not written; 2 bad input or usage (one line on stderr).")
VERDICT_STYLE = {"verified": "green", "reproduced": "green", "rejected": "red", "differs": "red",
                 "collision": "red", "out_of_limits": "red", "inconclusive": "yellow",
                 "not_reproduced": "yellow"}


def printable(text: object) -> str:
    """``text`` on one line with every character a terminal would not show as itself escaped.

    Escaped as Python does (``\\u202e``, ``\\x1b``, ``\\n``): what ``str.isprintable`` rejects — C0
    and C1 controls, newlines included, format characters (every bidi control: U+200E/F, U+202A–E,
    U+2066–9), lone surrogates, line separators, unassigned code points.
    """
    text = str(text)
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else ascii(c)[1:-1] for c in text)


def _plain(text: object, style: str = "") -> Text:
    """A table cell or message: printable text, never read as rich markup."""
    return Text(printable(text), style=style)


def _styled(verdict: str) -> Text:
    return _plain(verdict, VERDICT_STYLE.get(verdict, ""))


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line and exit code 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {printable(message)}\n")


#: The most initial conditions ``check --samples`` simulates per certified set.
MAX_SAMPLES = 10_000


def _count(text: str) -> int:
    """A count given on the command line: an integer from 0 to :data:`MAX_SAMPLES`."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got '{text}'") from None
    if not 0 <= value <= MAX_SAMPLES:
        raise argparse.ArgumentTypeError(f"must be from 0 to {MAX_SAMPLES}, got {value}")
    return value


def _workers(text: str) -> int:
    """A number of worker processes given on the command line: a whole number, at least 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got '{text}'") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def default_workers() -> int:
    """``check --workers``'s default: the cores this process may run on."""
    count = getattr(os, "process_cpu_count", os.cpu_count)()  # process_cpu_count: Python 3.13
    return count or 1


def _system_files(paths: Sequence[str]) -> list[Path]:
    """The ``.sys`` files named, and those directly in the folders named (not in their subfolders)."""
    files: list[Path] = []
    for raw in paths:
        path = Path(raw)
        if path.is_dir():
            found = sorted(path.glob("*.sys"))
            if not found:
                raise InputError("no .sys files in this folder", raw)
            files.extend(found)
        elif path.is_file():
            files.append(path)
        else:
            raise InputError("no such file or folder", raw)
    return files


def _progress(console: Console) -> Progress:
    """A transient progress bar on a terminal; nothing at all (not even a blank line) elsewhere."""
    return Progress(TextColumn("{task.description}"), BarColumn(),
                    TextColumn("{task.completed}/{task.total}"), TimeElapsedColumn(),
                    console=console, transient=True, disable=not console.is_terminal)


def _show(value: Any) -> str:
    """A claim's value as text: matrices as nested brackets of their entries."""
    return "[" + ", ".join(_show(v) for v in value) + "]" if isinstance(value, list) else str(value)


def _id_cell(cert_id: str, width: int = 20) -> Text:
    """A certificate id; a long one broken before its ``@EQUILIBRIUM`` and ``:NAME`` parts."""
    if len(cert_id) <= width:
        return _plain(cert_id)
    return Text("\n").join(_plain(part) for part in re.split(r"(?=[@:])", cert_id))


def _system_table(system: dict[str, Any]) -> Table:
    """One row per certificate: what was proved first, the kernel's verdict beside it, then claims.

    The columns are named by the ``--json`` keys they show (``id``, ``headline``, ``verdict``,
    ``claims``).
    """
    table = Table(show_header=True, expand=False)
    table.add_column("id", overflow="fold", no_wrap=True)
    table.add_column("headline", overflow="fold")
    table.add_column("verdict", overflow="fold", no_wrap=True)
    table.add_column("claims", overflow="fold")
    for cert in system["certificates"]:
        table.add_row(_id_cell(cert["id"]), _plain(cert["headline"]), _styled(cert["verdict"]),
                      Text("\n").join(_plain(f"{k} = {_show(v)}") for k, v in cert["claims"].items()))
        for obligation in cert["obligations"]:
            if obligation["verdict"] != "verified":
                table.add_row(_plain(f"  {obligation['name']}"), _plain(obligation["detail"]),
                              _styled(obligation["verdict"]), Text(""))
    return table


def _headline_style(system: dict[str, Any]) -> str:
    """A system's headline colour: its verdict's, or for an expected failure whether it failed as expected."""
    if system.get("expected_failure"):
        return "red" if system["verdict"] == VERIFIED else "green"
    return VERDICT_STYLE.get(system["verdict"], "")


#: The start of ``verify``'s line saying that a certificate's system was compared with a system file.
CHECKED_AGAINST = "system checked against "


def _line(console: Console, *parts: Text | str) -> None:
    """Print one line, never broken: a terminal wraps it on screen, a pipe or a file gets it whole."""
    console.print(Text.assemble(*parts), soft_wrap=True)


def _print_systems(console: Console, systems: list[dict[str, Any]], verbose: bool) -> None:
    """Per system (or certificate file): a line ``NAME (FILE): HEADLINE``, then what it needs.

    ``verify`` adds a line with the system hash and which system file it was compared with, and the
    dynamics when it was compared with none (the reader must then see what the proof is about).
    By default a certificate that is not verified gets one line ``ID: HEADLINE`` (its first failing
    hypothesis); ``verbose`` prints the dynamics and the table of every certificate instead.
    """
    for system in systems:
        _line(console, _plain(system["name"], "bold"), _plain(f" ({system['file']}): "),
              _plain(system["headline"], _headline_style(system)))
        if "system_hash" in system:
            _line(console, _plain(f"  system {system['system_hash']}; {system['system_check']}"))
            if verbose or not system["system_check"].startswith(CHECKED_AGAINST):
                _line(console, _plain(f"  dynamics: {system['dynamics']}"))
        if verbose:
            if system["certificates"]:
                console.print(_system_table(system))
            continue
        for cert in system["certificates"]:
            if cert["verdict"] != VERIFIED:
                _line(console, _plain(f"  {cert['id']}: "), _plain(cert["headline"], VERDICT_STYLE.get(
                    cert["verdict"], "")))


#: The order verdicts are counted in.
_VERDICTS = ("verified", "reproduced", "rejected", "differs", "inconclusive", "not_reproduced")


def tally(noun: str, labels: Sequence[str], extra: Sequence[str] = ()) -> str:
    """The summary line: ``NOUNS: COUNT LABEL, ...`` (``22 systems: 21 verified, 1 rejected``).

    Parameters
    ----------
    noun : str
        What is counted, singular (``system``); an ``s`` is added unless there is one.
    labels : sequence of str
        One label per item (its verdict, or an expected failure's outcome); counted in the order of
        :data:`_VERDICTS`, then in order of first appearance.
    extra : sequence of str
        Further counts, already worded (``1 contradicted by simulation``), appended as they are.
    """
    counts: dict[str, int] = {}
    for label in sorted(labels, key=lambda k: _VERDICTS.index(k) if k in _VERDICTS else len(_VERDICTS)):
        counts[label] = counts.get(label, 0) + 1
    parts = [f"{n} {label}" for label, n in counts.items()] + list(extra)
    return f"{len(labels)} {noun}{'s' * (len(labels) != 1)}: " + (", ".join(parts) or "none")


def _outcome(system: dict[str, Any]) -> str:
    """What a system counts as in the summary line: its verdict, or how an expected failure went."""
    if system.get("expected_failure"):
        return "verified although expected to fail" if system["verdict"] == VERIFIED else \
            "not verified, as expected"
    return str(system["verdict"])


def _print_tally(console: Console, line: str, ok: bool) -> None:
    """The summary line, in green when the command exits 0, else in red (on a terminal)."""
    _line(console, _plain(line, "bold green" if ok else "bold red"))


def _emit(args: argparse.Namespace, payload: dict[str, Any], human: Callable[[], None]) -> None:
    if args.json:  # ensure_ascii: any text becomes a valid JSON escape, never a raw control character
        sys.stdout.write(json.dumps(payload, indent=2, ensure_ascii=True) + "\n")
    else:
        human()


class _CertificateTicker:
    """Moves a progress bar one step as each certificate of a system starts, and names it."""

    def __init__(self, progress: Progress, task: TaskID, system: str, done: int) -> None:
        self.progress, self.task, self.system, self.done = progress, task, system, done
        self.started = 0

    def __call__(self, cert_id: str) -> None:
        self.progress.update(self.task, completed=self.done + self.started,
                             description=printable(f"{self.system}: {cert_id}"))
        self.started += 1

    def writing(self) -> None:
        """Every certificate of the system made: its files are being written."""
        self.progress.update(self.task, completed=self.done + self.started,
                             description=printable(f"{self.system}: writing"))


def _written(paths: Sequence[Path]) -> str:
    return "wrote " + ", ".join(str(p) for p in paths)


def _expected_failure(summary: dict[str, Any]) -> dict[str, Any]:
    """A system's summary marked as an expected failure, its headline saying whether it failed as expected."""
    verdict = "but verified" if summary["verdict"] == VERIFIED else "not verified (as expected)"
    return {**summary, "expected_failure": True,
            "headline": f"expected failure, {verdict}: {summary['headline']}"}


@dataclass(frozen=True)
class _SystemTask:
    """One system to certify and write: a task of ``check``, run here or in a worker process."""

    system: System
    expected_failure: bool
    samples: int
    proofs: Path
    reports: Path | None
    #: Whether to use and fill the check cache (:mod:`certify.cache`) in ``root``.
    cache: bool = True
    #: The folder relative ``proofs`` and ``reports`` are in: the command's working folder, given to dask
    #: workers (whose own folder may be another) as a path.
    root: Path = Path()

    def cache_key(self) -> str:
        """What makes this task's outputs, hashed (:func:`certify.cache.key`)."""
        from certify.cache import key

        return key(self.system.source_sha256(), {
            "file": self.system.file, "expected_failure": self.expected_failure, "samples": self.samples,
            "proofs": str(self.proofs), "reports": None if self.reports is None else str(self.reports)})


@dataclass(frozen=True)
class _Checked:
    """What a :class:`_SystemTask` gives back: the system's summary, its lines for stderr, and whether
    it makes the run exit 1."""

    summary: dict[str, Any]
    messages: list[str]
    failed: bool


def _check_system(task: _SystemTask, ticker: _CertificateTicker | None = None) -> _Checked:
    """Certify one system and write its proof (and reports): the same files, whichever process runs it.

    ``ticker`` (in this process only) moves the progress bar as each certificate starts, then as the
    files are written.
    """
    from certify import cache
    from certify.pipeline import check, write_outputs
    from certify.simulate.plots import drawing

    system = task.system
    entry_key = task.cache_key() if task.cache else None
    if entry_key is not None:
        cached = _from_cache(task, entry_key, ticker)
        if cached is not None:
            return cached
    with drawing(task.reports is not None):  # no reports: simulate, but draw no figure
        result = check(system, samples=task.samples, on_certificate=ticker)
    if ticker is not None:
        ticker.writing()
    outputs = write_outputs(result, task.proofs, task.reports, task.root)
    messages = [f"warning: {w}" for w in _unsaid_warnings(result)]
    messages.append(_written([outputs.proof, *outputs.reports]))
    if outputs.report_error is not None:
        messages.append(f"{system.name}: report not written: {outputs.report_error}")
    summary = {**result.summary(), "report_error": outputs.report_error}
    if task.expected_failure:
        summary = _expected_failure(summary)
        unexpected = result.verdict == VERIFIED
        if unexpected:
            messages.append(f"{system.file}: verified, but it is an expected failure")
    else:
        unexpected = result.verdict != VERIFIED
    failed = unexpected or result.contradicted or outputs.report_error is not None
    checked = _Checked(summary, messages, failed)
    if entry_key is not None and outputs.report_error is None:
        cache.store(task.root, entry_key, asdict(checked), [outputs.proof, *outputs.reports])
    return checked


def _from_cache(task: _SystemTask, entry_key: str, ticker: _CertificateTicker | None) -> _Checked | None:
    """The cached check of ``task`` (:mod:`certify.cache`), its files written again, once the kernel has
    re-checked the cached proof and given every certificate the verdict, statement and conclusion the
    cached summary records; else None (a miss: the system is checked afresh)."""
    from certify.atomic import write_atomic
    from certify.cache import load
    from certify.kernel import verify_file

    entry = load(task.root, entry_key)
    if entry is None:
        return None
    try:
        checked = _Checked(**{k: entry.summary[k] for k in ("summary", "messages", "failed")})
        recorded = {c["id"]: (c["verdict"], c["statement"], c["conclusion"])
                    for c in checked.summary["certificates"]}
    except (KeyError, TypeError):
        return None
    if ticker is not None:
        ticker.progress.update(ticker.task, description=printable(f"{task.system.name}: cached, re-checking"))
    verdict = verify_file(entry.file(0))
    again = {c.id: (c.verdict, c.statement, c.conclusion) for c in verdict.certificates}
    if verdict.error is not None or any(recorded.get(i) != v for i, v in again.items()) or any(
            v[0] == VERIFIED and i not in again for i, v in recorded.items()):
        return None
    for index, path in enumerate(entry.summary["files"]):
        write_atomic(task.root / path, entry.file(index).read_bytes())
    if ticker is not None:
        ticker.started = len(task.system.certificates)
        ticker.writing()
    return checked


def _run(tasks: list[_SystemTask], workers: int, dask: str | None, err: Console) -> list[_Checked]:
    """Every task on the dask cluster at ``dask`` (:func:`certify.pipeline.run_on_dask`), else in this
    process one after another (one worker, or one task), else on a pool of ``workers`` processes
    (:func:`certify.pipeline.run_tasks`); the outcomes in the order of ``tasks``.

    The progress bar counts certificates: here it names each as it starts; with a pool it moves by a
    system's certificates as that system is written, and names it.
    """
    total = [len(task.system.certificates) for task in tasks]
    with _progress(err) as progress:
        bar = progress.add_task("certifying", total=sum(total))
        if dask is None and (workers == 1 or len(tasks) <= 1):
            checked = []
            for index, task in enumerate(tasks):
                ticker = _CertificateTicker(progress, bar, task.system.name, sum(total[:index]))
                checked.append(_check_system(task, ticker))
            return checked
        from certify.pipeline import run_on_dask, run_tasks

        def done(index: int) -> None:
            progress.update(bar, advance=total[index],
                            description=printable(f"{tasks[index].system.name}: written"))

        if dask is not None:
            here = Path.cwd()
            return run_on_dask(_check_system, [replace(task, root=here) for task in tasks], dask, done)
        return run_tasks(_check_system, tasks, workers, done)


def cmd_check(args: argparse.Namespace, err: Console) -> int:
    """Parse every system first (bad input writes nothing), then certify and write each.

    The systems of ``--expect-failure`` are checked and written alike, but must not verify.
    """
    from certify.dsl import load_all  # lark first: a syntax error is told before sympy loads

    ordinary = _system_files(args.paths or ([] if args.expect_failure else ["systems"]))
    expected = _system_files(args.expect_failure)
    systems = load_all([*ordinary, *expected])
    from certify.dsl.requests import check_requests

    expected_names = {s.name for s in systems[len(ordinary):]}
    for system in systems:  # the request table (options, their types and ranges) before the solvers load
        check_requests(system)
    from certify.generators import validate  # after parsing: a bad file is told before the solvers load

    for system in systems:
        validate(system)
    if not args.no_cache:  # so that `certify verify` compares its proofs with these files without sympy
        from certify import system_memo

        for system in systems:
            system_memo.remember(system)
    names = [s.name for s in systems]
    duplicate = next((n for n in names if names.count(n) > 1), None)
    if duplicate is not None:
        raise InputError(f"two system files declare the system '{duplicate}'")
    reports_dir = None if args.no_reports else Path(args.reports)
    tasks = [_SystemTask(system, system.name in expected_names, args.samples,
                         Path(args.proofs) / ("expected_failures" if system.name in expected_names else ""),
                         reports_dir, not args.no_cache) for system in systems]
    checked = _run(tasks, args.workers or default_workers(), args.dask, err)
    summaries = [c.summary for c in checked]
    messages = [m for c in checked for m in c.messages]
    failed = any(c.failed for c in checked)
    if reports_dir is not None and len(summaries) > 1:
        index_error = _write_index(summaries, reports_dir)
        failed = failed or index_error is not None
        messages.append(_written([reports_dir / "index.html"]) if index_error is None else
                        f"index not written: {index_error}")
    _emit(args, {"systems": summaries}, lambda: _print_checked(summaries, args.verbose, not failed))
    sys.stdout.flush()  # the table first, then what was written (stderr), on a shared terminal too
    for message in messages:
        err.print(_plain(message, "yellow" if message.startswith("warning:") else ""), soft_wrap=True)
    return EXIT_NOT_VERIFIED if failed else EXIT_OK


def _unsaid_warnings(result: Any) -> list[str]:
    """The warnings of a checked system (``CERT_ID: TEXT``) that its output does not already say: a
    certificate that is not verified is headed by the same words when they are why it failed."""
    return [f"{c.id}: {w}" for c in result.certificates for w in c.evidence.get("warnings", [])
            if c.verdict == VERIFIED or not c.headline.endswith(w)]


def _print_checked(summaries: list[dict[str, Any]], verbose: bool, ok: bool) -> None:
    """``check``'s output: each system, then the summary line (contradictions and unwritten reports
    counted beside the verdicts)."""
    console = Console()
    _print_systems(console, summaries, verbose)
    contradicted = sum(any(c.get("contradicted") for c in s["certificates"]) for s in summaries)
    unwritten = sum(s.get("report_error") is not None for s in summaries)
    extra = [f"{contradicted} contradicted by simulation"] * bool(contradicted) + \
        [f"{unwritten} without report"] * bool(unwritten)
    _print_tally(console, tally("system", [_outcome(s) for s in summaries], extra), ok)


def _write_index(summaries: list[dict[str, Any]], reports_dir: Path) -> str | None:
    """Write ``reports/index.html`` linking every report of this run; None, or why it failed."""
    from certify.report import write_index

    try:
        write_index(summaries, reports_dir)
    except Exception as error:  # like a report's: one line and exit code 1, never a traceback
        return f"{type(error).__name__}: {error}"
    return None


def _canonical(path: str | Path) -> dict[str, Any]:
    """The canonical system of a system file: remembered (:mod:`certify.system_memo`), else read by the DSL
    front end (imported only now) and remembered."""
    from certify import system_memo

    canonical = system_memo.recall(path)
    if canonical is None:
        from certify.dsl import load

        canonical = system_memo.remember(load(path))
    return canonical


def _source_systems(paths: Sequence[str]) -> dict[str, tuple[str, dict[str, Any]]]:
    """System name → (file, canonical system) for each ``--system`` file, read by the DSL front end."""
    sources: dict[str, tuple[str, dict[str, Any]]] = {}
    for path in paths:
        canonical = _canonical(path)
        if canonical["name"] in sources:
            raise InputError(f"two --system files declare the system '{canonical['name']}'", path)
        sources[canonical["name"]] = (path, canonical)
    return sources


def _shown(path: Path) -> str:
    """A path as short as it is clear: relative to the current folder when inside it."""
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path.resolve())


def project_system_files(cert: str | Path, name: str) -> list[Path]:
    """The system files ``certify verify`` compares a certificate about the system ``name`` with by default.

    ``systems/NAME.sys`` of the current folder and, for a certificate in a project's ``proofs/`` (or in a
    folder of it, as ``proofs/expected_failures/``), the file at the same place under that project's
    ``systems/``: those that exist, each once. ``name`` comes from the certificate, so it is looked for
    among the names of the files there, never joined into a path.
    """
    folder = Path(cert).resolve().parent
    places = [Path("systems")]
    for proofs in (folder, folder.parent):
        if proofs.name == "proofs":
            places.append(proofs.parent / "systems" / Path(*folder.parts[len(proofs.parts):]))
    found: dict[Path, Path] = {}
    for place in places:
        if place.is_dir():
            for path in sorted(place.glob("*.sys")):
                if path.stem == name and path.is_file():
                    found.setdefault(path.resolve(), path)
    return list(found.values())


def _differences(embedded: dict[str, Any], source: dict[str, Any]) -> str:
    """Which parts of two canonical systems differ: ``dynamics (w), parameters (g)``."""
    parts = []
    for key in sorted(embedded.keys() | source.keys()):
        mine, theirs = embedded.get(key), source.get(key)
        if mine == theirs:
            continue
        if isinstance(mine, list) and isinstance(theirs, list) and \
                all(isinstance(p, list) and len(p) >= 2 for p in mine + theirs):
            a, b = dict((str(p[0]), p[1:]) for p in mine), dict((str(p[0]), p[1:]) for p in theirs)
            named = [n for n in [*a, *(n for n in b if n not in a)] if a.get(n) != b.get(n)]
            parts.append(f"{key} ({', '.join(named)})" if named else f"{key} (order)")
        else:
            parts.append(key)
    return ", ".join(parts)


def _binding_error(path: str, verdict: Any, source: str, canonical: dict[str, Any]) -> str | None:
    """Why a kernel-accepted certificate file is not about the system file ``source``, or None.

    The decision compares the system hash the kernel checked with the hash of the system the front
    end reads from the file; the file is read again only to name the parts that differ.
    """
    from certify.kernel import system_hash

    expected = system_hash(canonical)
    if verdict.system_hash == expected:
        return None
    embedded = json.loads(Path(path).read_text(encoding="utf-8"))["system"]
    return (f"system: the certificate is about another system than {source}: its embedded system "
            f"hashes to {verdict.system_hash}, {source} to {expected}; they differ in "
            f"{_differences(embedded, canonical)}")


class _Binding:
    """Which system files ``verify`` compares each certificate with, and the comparison.

    With ``--system`` files, those (matched by system name when there are several); with
    ``--no-system-check``, none; else the files :func:`project_system_files` finds. Each file is read
    once, by the DSL front end, which is imported only when there is a file to read.
    """

    def __init__(self, args: argparse.Namespace) -> None:
        self.sources = _source_systems(args.system) if args.system else {}
        self.off = bool(args.no_system_check)
        self.read: dict[Path, dict[str, Any]] = {}

    def files(self, path: str, name: str) -> list[tuple[str, dict[str, Any]]] | str:
        """The (shown path, canonical system) pairs to compare with, or why none is (a note)."""
        if self.off:
            return "system not compared with a system file (--no-system-check)"
        if self.sources:
            if len(self.sources) == 1:
                return [next(iter(self.sources.values()))]
            return [self.sources[name]] if name in self.sources else []
        found = project_system_files(path, name)
        if not found:
            return (f"system not compared: no systems/{name}.sys here or in the certificate's project "
                    "(--system FILE.sys names one)")
        for file in found:
            if file.resolve() not in self.read:
                self.read[file.resolve()] = _canonical(file)
        return [(_shown(file), self.read[file.resolve()]) for file in found]

    def check(self, path: str, verdict: Any) -> tuple[str | None, str]:
        """Why the kernel-accepted ``verdict`` of ``path`` is not about its system file(s) (None: it is),
        and the line that says what was compared."""
        files = self.files(path, verdict.system)
        if isinstance(files, str):
            return None, files
        if not files:
            return f"system: no --system file declares the system '{verdict.system}'", "system not compared"
        errors = [_binding_error(path, verdict, source, canonical) for source, canonical in files]
        note = CHECKED_AGAINST + " and ".join(source for source, _ in files)
        return next((e for e in errors if e is not None), None), note


def _verified_entry(path: str, binding: _Binding) -> dict[str, Any]:
    """The summary entry of one certificate file, checked by the kernel (and bound to its system file).

    A certificate whose document is rejected (by the kernel, or as being about another system than
    its system file) is shown rejected, with the reason as a failed ``system`` obligation.
    """
    from certify.kernel import FormatError, verify_file
    from certify.results import REJECTED, CertificateResult, CheckResult

    try:
        verdict = verify_file(path)
    except FormatError as error:
        raise InputError(error.message, path, error.line, error.column) from None
    error, note = verdict.error, ""
    if error is None:
        error, note = binding.check(path, verdict)
    failed = [] if error is None else [{"name": "system", "method": "exact", "verdict": REJECTED,
                                         "detail": error}]
    certificates = [CertificateResult(id=c.id, kind=c.kind, theorem=c.theorem, citation="",
                                      verdict=REJECTED if failed else c.verdict, claims=dict(c.claims),
                                      obligations=[*failed, *(o.to_dict() for o in c.obligations)],
                                      instantiation={}, statement=c.statement, conclusion=c.conclusion)
                    for c in verdict.certificates]
    summary = CheckResult(name=verdict.system, file=path, document={}, certificates=certificates,
                          timings={}).summary()
    if verdict.error is None:
        summary.update(system_hash=verdict.system_hash, dynamics="; ".join(verdict.dynamics),
                       system_check=note)
    if error is not None:
        summary.update(verdict=REJECTED, headline=f"rejected: {error}", error=error)
    return summary


def cmd_verify(args: argparse.Namespace, err: Console) -> int:
    """Re-check certificate files with the kernel alone, and compare each with its system file (see
    :class:`_Binding`)."""
    for path in args.certificates:
        if not Path(path).is_file():
            raise InputError("no such file", path)
    binding = _Binding(args)
    systems = [_verified_entry(path, binding) for path in args.certificates]
    for system in systems:
        if "error" in system:
            err.print(Text.assemble(_plain(f"{system['file']}: "), _styled("rejected"),
                                    _plain(f": {system['error']}")), soft_wrap=True)
    ok = all(s["verdict"] == VERIFIED for s in systems)

    def human() -> None:
        console = Console()
        _print_systems(console, systems, args.verbose)
        _print_tally(console, tally("certificate file", [s["verdict"] for s in systems]), ok)

    _emit(args, {"systems": systems}, human)
    return EXIT_OK if ok else EXIT_NOT_VERIFIED


def cmd_reproduce(args: argparse.Namespace, err: Console) -> int:
    """Recompute the published results of the source documents, number by number."""
    from certify.reproduce import reproduce_all

    with _progress(err) as progress:
        claims = reproduce_all(progress)

    ok = all(c["verdict"] == "reproduced" for c in claims)

    def human() -> None:
        console = Console()
        if args.verbose:
            console.print(_claims_table(claims))
        else:
            for c in claims:
                _line(console, _styled(c["verdict"]), _plain(
                    f"  {c['source']}: {c['quantity']}: published {c['published']}, recomputed "
                    f"{c['recomputed']}" + (f"; {c['note']}" if c["note"] and c["verdict"] != "reproduced"
                                            else "")))
        _print_tally(console, tally("claim", [c["verdict"] for c in claims]), ok)

    _emit(args, {"claims": claims}, human)
    return EXIT_OK if ok else EXIT_NOT_VERIFIED


def _claims_table(claims: list[dict[str, str]]) -> Table:
    """``reproduce --verbose``: one row per claim, the columns named by its ``--json`` keys."""
    table = Table(title="published results of the seeds, recomputed by certify")
    columns = ("source", "quantity", "published", "recomputed", "verdict", "note")
    for column in columns:
        table.add_column(column, overflow="fold")
    for c in claims:
        table.add_row(*(_styled(c[k]) if k == "verdict" else _plain(c[k]) for k in columns))
    return table


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``certify`` command."""
    parser = _Parser(prog="certify", description="Machine-checked certificates for control systems.",
                     epilog=EXIT_CODES)
    parser.add_argument("--version", action="version", version=f"certify {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    check = sub.add_parser("check", help="certify system files (default: systems/)", epilog=EXIT_CODES,
                           description="Generate every requested certificate, have the kernel check "
                                       "it, simulate the certified sets, and write proofs/NAME.cert.json "
                                       "and reports/NAME.html, reports/NAME.pdf (and reports/index.html "
                                       "when several systems are checked).")
    check.add_argument("paths", nargs="*", metavar="PATH", help="system files or folders of them")
    check.add_argument("--expect-failure", nargs="+", action="extend", default=[], metavar="PATH",
                       help="system files or folders of them that must not verify (checked and written "
                            "as usual; exit code 1 if one verifies): systems/expected_failures/")
    check.add_argument("--proofs", default="proofs", help="folder for certificates (default: proofs)")
    check.add_argument("--reports", default="reports", help="folder for reports (default: reports)")
    check.add_argument("--no-reports", action="store_true", help="write certificates only")
    check.add_argument("--no-cache", action="store_true",
                       help="check every system afresh, neither reading nor filling .certify-cache/ (an "
                            "unchanged system is otherwise taken from it once the kernel has re-checked "
                            "its cached proof)")
    check.add_argument("--samples", type=_count, default=48, metavar="N",
                       help=f"initial conditions simulated per certified set (0: no simulation; at most "
                            f"{MAX_SAMPLES}; default 48)")
    executor = check.add_mutually_exclusive_group()
    # No default here: argparse lets an option given at its default value pass beside the other one.
    executor.add_argument("--workers", type=_workers, metavar="N",
                          help="systems certified at once, each in its own process (default: the cores "
                               f"this process may use, here {default_workers()}; 1: one after another in "
                               "this process); the files written are the same")
    executor.add_argument("--dask", metavar="ADDRESS",
                          help="certify the systems on the workers of the dask.distributed scheduler at "
                               "ADDRESS (e.g. tcp://127.0.0.1:8786; one thread per worker, the same "
                               "certify, a shared file system); the files written are the same")
    check.set_defaults(run=cmd_check)

    verify = sub.add_parser("verify", help="re-check certificate files with the kernel alone",
                            epilog=EXIT_CODES,
                            description="Re-check certificate files with the trusted kernel alone. Shows "
                                        "each file's system hash and dynamics, and compares the system "
                                        "with its system file: by default systems/NAME.sys of the current "
                                        "folder and of the certificate's project (beside its proofs/), "
                                        "when there is one; a certificate about another system than that "
                                        "file is rejected, naming both hashes. Only when a system file is "
                                        "read is the front end (sympy) loaded; no solver or numpy ever is.")
    verify.add_argument("certificates", nargs="+", metavar="CERT",
                        help="certificate file written by 'certify check' (proofs/NAME.cert.json)")
    binding = verify.add_mutually_exclusive_group()
    binding.add_argument("--system", action="append", metavar="FILE.sys",
                         help="the system file the certificate must be about, instead of systems/NAME.sys: "
                              "re-read by the front end and compared by hash (repeatable: matched by "
                              "system name)")
    binding.add_argument("--no-system-check", action="store_true",
                         help="compare with no system file (the kernel alone; the output says the system "
                              "was not compared)")
    verify.set_defaults(run=cmd_verify)

    reproduce = sub.add_parser("reproduce", help="recompute the seeds' published results", epilog=EXIT_CODES)
    reproduce.set_defaults(run=cmd_reproduce)

    details = {check: "each system's table of certificates (claims, failed obligations)",
               verify: "each file's dynamics and table of certificates (claims, failed obligations)",
               reproduce: "the table of every claim, with its note"}
    for command, detail in details.items():
        command.add_argument("--json", action="store_true", help="print a JSON summary on stdout only")
        command.add_argument("-v", "--verbose", action="store_true",
                             help=f"print {detail}; by default one line each and a summary line")
    return parser


def _survive_any_text() -> None:
    """Whatever a file contains, writing it to stdout or stderr never raises UnicodeEncodeError."""
    for stream in (sys.stdout, sys.stderr):
        reconfigure = getattr(stream, "reconfigure", None)
        if reconfigure is not None:
            reconfigure(errors="backslashreplace")


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``certify`` command; returns the exit code."""
    _survive_any_text()
    args = build_parser().parse_args(argv)
    err = Console(stderr=True)
    try:
        return int(args.run(args, err))
    except InputError as error:
        sys.stderr.write(f"{printable(error)}\n")
        return EXIT_BAD_INPUT
    except BrokenExecutor as error:  # a worker process killed (out of memory, a signal) or crashed
        sys.stderr.write(f"certify: a worker process stopped ({printable(error)}); files written so far "
                         "are complete, none is partial\n")
        return EXIT_NOT_VERIFIED
    except OSError as error:  # a proof or report that cannot be written (--proofs naming a file, a full disk)
        sys.stderr.write(f"certify: {printable(error)}\n")
        return EXIT_NOT_VERIFIED
    except KeyboardInterrupt:
        sys.stderr.write("certify: interrupted; files written so far are complete, none is partial\n")
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
