"""The ``certify`` command line: ``check``, ``verify``, ``reproduce``.

Exit codes: 0 everything verified (or reproduced) and the evidence agrees; 1 something not verified,
rejected or contradicted; 2 bad input or usage, reported as one line on stderr.

``verify`` imports the kernel alone: numpy, scipy, sympy and cvxpy are never loaded by it.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from certify import __version__
from certify.errors import InputError

EXIT_OK, EXIT_NOT_VERIFIED, EXIT_BAD_INPUT = 0, 1, 2
VERDICT_STYLE = {"verified": "green", "reproduced": "green", "rejected": "red", "differs": "red",
                 "inconclusive": "yellow", "not_reproduced": "yellow"}


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line and exit code 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def _system_files(paths: Sequence[str]) -> list[Path]:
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
    return Progress(TextColumn("{task.description}"), BarColumn(),
                    TextColumn("{task.completed}/{task.total}"), TimeElapsedColumn(),
                    console=console, transient=True)


def _styled(verdict: str) -> str:
    return f"[{VERDICT_STYLE.get(verdict, 'white')}]{verdict}[/]"


def _show(value: Any, width: int = 48) -> str:
    """A claim's value on one short line: matrices as nested brackets, long text cut."""
    if isinstance(value, list):
        text = "[" + ", ".join(_show(v, width) for v in value) + "]"
    else:
        text = str(value)
    return text if len(text) <= width else text[: width - 1] + "…"


def _print_systems(console: Console, systems: list[dict[str, Any]]) -> None:
    table = Table(title="certify")
    for column in ("system", "certificate", "verdict", "claims"):
        table.add_column(column)
    for system in systems:
        for cert in system["certificates"]:
            claims = "\n".join(f"{k} = {_show(v)}" for k, v in cert["claims"].items())
            table.add_row(system["name"], cert["id"], _styled(cert["verdict"]), claims)
            for obligation in cert["obligations"]:
                if obligation["verdict"] != "verified":
                    table.add_row("", f"  {obligation['name']}", _styled(obligation["verdict"]),
                                  obligation["detail"])
        if not system["certificates"]:
            table.add_row(system["name"], "(none requested)", _styled(system["verdict"]), "")
    console.print(table)


def _emit(args: argparse.Namespace, payload: dict[str, Any], human: Any) -> None:
    if args.json:
        sys.stdout.write(json.dumps(payload, indent=2) + "\n")
    else:
        human()


def cmd_check(args: argparse.Namespace, err: Console) -> int:
    """Parse every system first (bad input writes nothing), then certify and write each."""
    from certify.dsl import load
    from certify.generators import validate
    from certify.pipeline import check, write_outputs

    systems = [load(path) for path in _system_files(args.paths or ["systems"])]
    for system in systems:
        validate(system)
    names = [s.name for s in systems]
    duplicate = next((n for n in names if names.count(n) > 1), None)
    if duplicate is not None:
        raise InputError(f"two system files declare the system '{duplicate}'")
    results, warnings = [], []
    with _progress(err) as progress:
        task = progress.add_task("certifying", total=len(systems))
        for system in systems:
            progress.update(task, description=f"certifying {system.name}")
            result = check(system, samples=args.samples)
            write_outputs(result, Path(args.proofs), None if args.no_reports else Path(args.reports))
            results.append(result)
            warnings.extend(result.warnings)
            progress.advance(task)
    for warning in warnings:
        err.print(f"[yellow]warning:[/] {warning}")
    summary = [r.summary() for r in results]
    _emit(args, {"systems": summary}, lambda: _print_systems(Console(), summary))
    ok = all(r.verdict == "verified" and not r.contradicted for r in results)
    return EXIT_OK if ok else EXIT_NOT_VERIFIED


def cmd_verify(args: argparse.Namespace, err: Console) -> int:
    """Re-check certificate files with the kernel alone."""
    from certify.kernel import FormatError, verify_file

    systems = []
    for path in args.certificates:
        if not Path(path).is_file():
            raise InputError("no such file", path)
    for path in args.certificates:
        try:
            verdict = verify_file(path)
        except FormatError as error:
            raise InputError(error.message, path, error.line, error.column) from None
        entry = {"name": verdict.system, "file": path, "verdict": verdict.verdict,
                 "certificates": [{**c.to_dict(), "evidence": {}} for c in verdict.certificates]}
        if verdict.error is not None:
            entry["error"] = verdict.error
            err.print(f"{path}: [red]rejected[/]: {verdict.error}", markup=True, highlight=False)
        systems.append(entry)
    _emit(args, {"systems": systems}, lambda: _print_systems(Console(), systems))
    return EXIT_OK if all(s["verdict"] == "verified" for s in systems) else EXIT_NOT_VERIFIED


def cmd_reproduce(args: argparse.Namespace, err: Console) -> int:
    """Recompute the published results of the source documents, number by number."""
    from certify.reproduce import reproduce_all

    with _progress(err) as progress:
        claims = reproduce_all(progress)

    def human() -> None:
        table = Table(title="published results of the seeds, recomputed by certify")
        for column in ("source", "quantity", "published", "recomputed", "verdict"):
            table.add_column(column)
        for c in claims:
            table.add_row(c["source"], c["quantity"], c["published"], c["recomputed"], _styled(c["verdict"]))
        Console().print(table)

    _emit(args, {"claims": claims}, human)
    return EXIT_OK if all(c["verdict"] == "reproduced" for c in claims) else EXIT_NOT_VERIFIED


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``certify`` command."""
    parser = _Parser(prog="certify", description="Machine-checked certificates for control systems.",
                     epilog="Exit codes: 0 all verified; 1 something not verified, rejected or "
                            "contradicted; 2 bad input or usage.")
    parser.add_argument("--version", action="version", version=f"certify {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    check = sub.add_parser("check", help="certify system files (default: systems/)")
    check.add_argument("paths", nargs="*", metavar="PATH", help="system files or folders of them")
    check.add_argument("--proofs", default="proofs", help="folder for certificates (default: proofs)")
    check.add_argument("--reports", default="reports", help="folder for reports (default: reports)")
    check.add_argument("--no-reports", action="store_true", help="write certificates only")
    check.add_argument("--samples", type=int, default=48, metavar="N",
                       help="initial conditions simulated per certified set (0: no simulation; default 48)")
    check.set_defaults(run=cmd_check)

    verify = sub.add_parser("verify", help="re-check certificate files with the kernel alone")
    verify.add_argument("certificates", nargs="+", metavar="CERT")
    verify.set_defaults(run=cmd_verify)

    reproduce = sub.add_parser("reproduce", help="recompute the seeds' published results")
    reproduce.set_defaults(run=cmd_reproduce)

    for command in (check, verify, reproduce):
        command.add_argument("--json", action="store_true", help="print a JSON summary on stdout only")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``certify`` command; returns the exit code."""
    args = build_parser().parse_args(argv)
    err = Console(stderr=True)
    try:
        return int(args.run(args, err))
    except InputError as error:
        sys.stderr.write(f"{error}\n")
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        sys.stderr.write("certify: interrupted; files written so far are complete, none is partial\n")
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
