"""``certify check --expect-failure``: systems that must not verify (``systems/expected_failures/``).

The saddle's A = diag(1, −1) has the eigenvalue +1, so no P ≻ 0 has AᵀP + PA ≺ 0 (e1ᵀ(AᵀP + PA)e1 =
2·P11 > 0): its Lyapunov certificate can never verify. The double integrator's controllability matrix
[[0, 1], [1, 0]] has rank 2 by hand: its Kalman certificate verifies.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest
from helpers import ROOT, SYSTEMS, run_here

from certify.kernel import verify_file

EXPECTED = SYSTEMS / "expected_failures"
SADDLE = EXPECTED / "saddle.sys"
WIDE = {"COLUMNS": "300"}  # each headline on one line


@pytest.fixture
def work(tmp_path: Path) -> Path:
    """A scratch folder with systems/double_integrator.sys and systems/expected_failures/saddle.sys."""
    (tmp_path / "systems" / "expected_failures").mkdir(parents=True)
    shutil.copy(SYSTEMS / "double_integrator.sys", tmp_path / "systems")
    shutil.copy(SADDLE, tmp_path / "systems" / "expected_failures")
    return tmp_path


def test_saddle_is_an_expected_failure(tmp_path, capfd):
    proc = run_here(capfd, "check", "--expect-failure", str(SADDLE), "--no-reports", "--samples", "0",
                    cwd=tmp_path, env=WIDE)
    assert proc.returncode == 0, proc.stderr
    assert "saddle" in proc.stdout and "expected failure, not verified (as expected)" in proc.stdout
    assert "verified, but" not in proc.stderr
    # written like any other, and the kernel alone agrees that nothing is verified
    assert verify_file(tmp_path / "proofs" / "expected_failures" / "saddle.cert.json").verdict != "verified"


def test_a_verifying_system_passed_as_expected_failure_exits_1_naming_it(tmp_path, capfd):
    system = str(SYSTEMS / "double_integrator.sys")
    proc = run_here(capfd, "check", "--expect-failure", system, "--no-reports", "--samples", "0",
                    cwd=tmp_path, env=WIDE)
    assert proc.returncode == 1
    assert f"{system}: verified, but it is an expected failure" in proc.stderr.splitlines()
    assert "expected failure, but verified" in proc.stdout


def test_json_marks_expected_failures_only(work, capfd):
    proc = run_here(capfd, "check", "systems", "--expect-failure", "systems/expected_failures",
                    "--no-reports", "--samples", "0", "--json", cwd=work)
    assert proc.returncode == 0, proc.stderr
    systems = {s["name"]: s for s in json.loads(proc.stdout)["systems"]}
    assert set(systems) == {"double_integrator", "saddle"}
    assert systems["saddle"]["expected_failure"] is True and systems["saddle"]["verdict"] != "verified"
    assert systems["saddle"]["headline"].startswith("expected failure, not verified (as expected): ")
    assert "expected_failure" not in systems["double_integrator"]
    assert systems["double_integrator"]["verdict"] == "verified"


def test_a_folder_is_not_read_into_its_expected_failures(work, capfd):
    proc = run_here(capfd, "check", "systems", "--no-reports", "--samples", "0", "--json", cwd=work)
    assert proc.returncode == 0, proc.stderr  # the saddle would make it 1
    assert [s["name"] for s in json.loads(proc.stdout)["systems"]] == ["double_integrator"]
    assert not (work / "proofs" / "saddle.cert.json").exists()
    assert not (work / "proofs" / "expected_failures").exists()


def test_an_expected_failure_among_ordinary_systems_is_in_the_index(work, capfd):
    proc = run_here(capfd, "check", "systems", "--expect-failure", "systems/expected_failures", "--samples",
                    "0", cwd=work)
    assert proc.returncode == 0, proc.stderr
    index = (work / "reports" / "index.html").read_text()
    assert "saddle.html" in index and "double_integrator.html" in index
    assert (work / "proofs" / "expected_failures" / "saddle.cert.json").is_file()


def test_an_ordinary_failure_still_fails_beside_expected_ones(work, capfd):
    shutil.copy(SADDLE, work / "systems" / "saddle_again.sys")
    text = (work / "systems" / "saddle_again.sys").read_text().replace("system saddle", "system saddle2")
    (work / "systems" / "saddle_again.sys").write_text(text)
    proc = run_here(capfd, "check", "systems", "--expect-failure", "systems/expected_failures",
                    "--no-reports", "--samples", "0", cwd=work)
    assert proc.returncode == 1


@pytest.mark.parametrize("make", [lambda p: None, lambda p: p.mkdir()])
def test_a_missing_or_empty_expected_failure_folder_is_bad_input(tmp_path, make, capfd):
    make(tmp_path / "none")
    proc = run_here(capfd, "check", "--expect-failure", "none", cwd=tmp_path)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1
    assert proc.stderr.startswith("none: ") and not (tmp_path / "proofs").exists()


def test_every_expected_failure_is_documented_and_in_the_demo():
    readme = (ROOT / "README.md").read_text()
    rows = set(re.findall(r"^\| `systems/expected_failures/(\w+)\.sys` \|", readme, flags=re.MULTILINE))
    assert rows == {p.stem for p in EXPECTED.glob("*.sys")} and "saddle" in rows
    # --no-print-directory: under `make test` this make is a sub-make, which would print its directory
    demo = subprocess.run(["make", "-n", "--no-print-directory", "demo"], cwd=ROOT, capture_output=True,
                          text=True, check=True)
    (command,) = [line for line in demo.stdout.splitlines() if "certify check" in line]
    assert command.endswith("certify check systems/ --expect-failure systems/expected_failures/")
