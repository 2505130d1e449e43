"""Golden files of what ``certify`` prints (black's pattern): a change in output is a diff in review.

Regenerate after an intended change with ``CERTIFY_UPDATE_GOLDEN=1 pytest tests/test_cli_golden.py``
and read the diff before committing it. Outside a terminal (here: stdout is a pipe, 80 columns) the
default output is one unbroken line per system, and ``--verbose`` adds the tables.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from helpers import ROOT, run_here

GOLDEN = Path(__file__).parent / "golden"
#: ``check`` writes only a certificate, to a scratch folder, and simulates nothing.
CHECK = ("--no-reports", "--samples", "0", "--proofs", "{tmp}")

CASES = {
    # The example of the README's quick tour: a Kalman certificate that proves NOT controllable.
    "check_uncontrollable.txt": ("check", "systems/uncontrollable.sys", *CHECK),
    "check_uncontrollable_verbose.txt": ("check", "systems/uncontrollable.sys", "--verbose", *CHECK),
    "check_vanderpol.txt": ("check", "systems/vanderpol.sys", *CHECK),
    "check_vanderpol_verbose.txt": ("check", "systems/vanderpol.sys", "--verbose", *CHECK),
    # a certificate that is not verified gets its own line: its first failing hypothesis
    "check_saddle_expected_failure.txt": ("check", "--expect-failure", "systems/expected_failures/saddle.sys",
                                          *CHECK),
    "verify_pendulum.txt": ("verify", "proofs/pendulum.cert.json"),
    "verify_pendulum_no_system_check.txt": ("verify", "proofs/pendulum.cert.json", "--no-system-check"),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_output_matches_golden_file(name, tmp_path, capfd):
    proc = run_here(capfd, *(a.format(tmp=tmp_path) for a in CASES[name]), cwd=ROOT, env={"COLUMNS": "80"})
    assert proc.returncode == 0, proc.stderr
    golden = GOLDEN / name
    if os.environ.get("CERTIFY_UPDATE_GOLDEN"):
        golden.write_text(proc.stdout)
    assert proc.stdout == golden.read_text()
