"""``certify check``: what it tells the user (files written, progress, headlines) and its bad input."""

from __future__ import annotations

import json
import shutil

import pytest
from helpers import ROOT, SYSTEMS, run_here
from rich.console import Console
from rich.progress import Progress

import certify
from certify import cli
from certify.kernel import verify_file


def test_negative_samples_is_bad_input(tmp_path, capfd):
    proc = run_here(capfd, "check", str(SYSTEMS / "double_integrator.sys"), "--samples", "-1", cwd=tmp_path)
    assert proc.returncode == 2
    line, = proc.stderr.strip().splitlines()
    assert "--samples" in line and "-1" in line
    assert not (tmp_path / "proofs").exists()


@pytest.mark.parametrize("value", ["x", "1.5", ""])
def test_non_integer_samples_is_bad_input(tmp_path, value, capfd):
    proc = run_here(capfd, "check", str(SYSTEMS / "double_integrator.sys"), "--samples", value, cwd=tmp_path)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1


def test_says_what_it_wrote(tmp_path, capfd):
    proc = run_here(capfd, "check", str(SYSTEMS / "uncontrollable.sys"), "--samples", "0", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    written = ["proofs/uncontrollable.cert.json", "reports/uncontrollable.html", "reports/uncontrollable.pdf"]
    assert f"wrote {', '.join(written)}" in proc.stderr.splitlines()
    for name in written:
        assert (tmp_path / name).stat().st_size > 0
    assert not (tmp_path / "reports" / "index.html").exists()  # one system: no index to link


def test_no_empty_line_on_stderr(tmp_path, capfd):
    proc = run_here(capfd, "check", str(SYSTEMS / "double_integrator.sys"), "--no-reports", "--samples", "0",
                    cwd=tmp_path)
    assert proc.returncode == 0
    assert proc.stderr.splitlines() == ["wrote proofs/double_integrator.cert.json"]


def test_report_error_is_one_line_and_exit_1_and_the_proof_is_kept(tmp_path, capfd):
    (tmp_path / "reports").write_text("a file where the reports folder should be\n")
    proc = run_here(capfd, "check", str(SYSTEMS / "double_integrator.sys"), "--samples", "0", cwd=tmp_path)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    error, = [line for line in proc.stderr.splitlines() if "report not written" in line]
    assert error.startswith("double_integrator: report not written: ")
    assert verify_file(tmp_path / "proofs" / "double_integrator.cert.json").verdict == "verified"


def test_index_links_every_report(tmp_path, capfd):
    (tmp_path / "systems").mkdir()
    for name in ("double_integrator", "uncontrollable"):
        shutil.copy(SYSTEMS / f"{name}.sys", tmp_path / "systems")
    proc = run_here(capfd, "check", "--samples", "0", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "wrote reports/index.html" in proc.stderr.splitlines()
    index = (tmp_path / "reports" / "index.html").read_text()
    assert "double_integrator.html" in index and "uncontrollable.html" in index


def test_json_summary_says_what_was_proved(tmp_path, capfd):
    proc = run_here(capfd, "check", str(SYSTEMS / "uncontrollable.sys"),
                    str(SYSTEMS / "double_integrator.sys"), "--no-reports", "--samples", "0", "--json",
                    cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    systems = {s["name"]: s for s in json.loads(proc.stdout)["systems"]}
    for system in systems.values():
        assert system["headline"] and system["report_error"] is None
        for cert in system["certificates"]:
            assert cert["statement"] and cert["headline"] == f"proved: {cert['statement']}"
    # Hand derivations: C = [[1, 1], [0, 0]] has rank 1 of 2; C = [[0, 1], [1, 0]] has rank 2.
    assert "not controllable" in systems["uncontrollable"]["headline"]
    assert "not controllable" not in systems["double_integrator"]["headline"]


def test_table_wraps_long_claims_instead_of_cutting_them(tmp_path, capfd):
    proc = run_here(capfd, "check", str(SYSTEMS / "duffing.sys"), "--verbose", "--no-reports", "--samples",
                    "0", cwd=tmp_path, env={"COLUMNS": "80"})
    assert proc.returncode == 0, proc.stderr
    assert "…" not in proc.stdout
    lines = proc.stdout.splitlines()  # the system's line, the table, the summary line
    assert lines[0].startswith("duffing (") and lines[-1] == "1 system: 1 verified"
    assert max(len(line) for line in lines[1:-1]) <= 80
    claims = "".join(line.split("│")[4].strip() for line in proc.stdout.splitlines() if line.count("│") == 5)
    assert "globally_asymptotically_stable = True" in claims  # folded across lines, not cut


def test_progress_names_and_counts_each_certificate():
    with Progress(console=Console(force_terminal=True, file=open("/dev/null", "w"))) as progress:
        task = progress.add_task("", total=5)
        ticker = cli._CertificateTicker(progress, task, "vanderpol", done=3)
        state = progress.tasks[0]
        ticker("lyapunov_lmi@origin")
        assert (state.completed, state.description) == (3, "vanderpol: lyapunov_lmi@origin")
        ticker("region_of_attraction@origin")
        assert (state.completed, state.description) == (4, "vanderpol: region_of_attraction@origin")


def test_check_reports_each_certificate_as_it_starts(tmp_path, monkeypatch):
    seen = []
    monkeypatch.setattr(cli._CertificateTicker, "__call__", lambda self, cert_id: seen.append(cert_id))
    code = cli.main(["check", str(SYSTEMS / "vanderpol.sys"), "--no-reports", "--samples", "0",
                     "--proofs", str(tmp_path)])
    assert code == 0
    written = json.loads((tmp_path / "vanderpol.cert.json").read_text())
    assert seen == [c["id"] for c in written["certificates"]]


def test_python_api_writes_what_the_cli_writes(tmp_path):
    result = certify.check(certify.load(str(SYSTEMS / "uncontrollable.sys")), samples=0)
    written = certify.write(result, proofs=tmp_path / "api", reports=None)
    assert written.proof == tmp_path / "api" / "uncontrollable.cert.json" and written.reports == []
    assert cli.main(["check", str(SYSTEMS / "uncontrollable.sys"), "--no-reports", "--samples", "0",
                     "--proofs", str(tmp_path / "cli")]) == 0
    assert written.proof.read_bytes() == (tmp_path / "cli" / "uncontrollable.cert.json").read_bytes()
    assert verify_file(written.proof).verdict == "verified"


def test_python_api_is_documented():
    for function in (certify.load, certify.check, certify.write):
        doc = function.__doc__ or ""
        for parameter in function.__code__.co_varnames[:function.__code__.co_argcount]:
            assert parameter in doc, f"{function.__name__}: parameter {parameter} undocumented"


def test_readme_documents_the_cli_options():
    readme = (ROOT / "README.md").read_text()
    commands = cli.build_parser()._subparsers._group_actions[0].choices  # the check/verify/reproduce parsers
    for command in commands.values():
        for option in command._option_string_actions:
            if option.startswith("--") and option != "--help":
                assert option in readme, option
    for words in ("index.html", "as NAME", "exit code"):
        assert words in readme, words
