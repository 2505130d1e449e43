"""Golden files of what ``certify`` prints (black's pattern): a change in output is a diff in review.

Regenerate after an intended change with ``CERTIFY_UPDATE_GOLDEN=1 pytest tests/test_cli_golden.py``
and read the diff before committing it.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from test_cli import ROOT, run

GOLDEN = Path(__file__).parent / "golden"

CASES = {
    # The example of the README's quick tour: a Kalman certificate that proves NOT controllable.
    "check_uncontrollable.txt": ("check", "systems/uncontrollable.sys"),
    "check_vanderpol.txt": ("check", "systems/vanderpol.sys"),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_table_matches_golden_file(name, tmp_path):
    proc = run(*CASES[name], "--no-reports", "--samples", "0", "--proofs", str(tmp_path), cwd=ROOT,
               env={"COLUMNS": "80"})
    assert proc.returncode == 0, proc.stderr
    golden = GOLDEN / name
    if os.environ.get("CERTIFY_UPDATE_GOLDEN"):
        golden.write_text(proc.stdout)
    assert proc.stdout == golden.read_text()
