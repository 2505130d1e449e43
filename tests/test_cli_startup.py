"""Start-up (issue 18.12): a file that does not parse is reported before any numerics load.

lark parses every file given before the front end builds a system with sympy, and the solvers, numpy
and matplotlib load only after every file is valid; so ``certify check bad.sys`` with a syntax error
answers in a fraction of a second (it took about 3 s when sympy, numpy and cvxpy loaded first).

Imports on demand (issue 22): ``certify --version``, ``verify`` and a ``check`` whose only certificate is
``kalman`` load no cvxpy, scipy or matplotlib (each generator module is imported when its kind is first
used, and simulation and plotting only when something is simulated or plotted).
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from helpers import PROOFS, ROOT, SYSTEMS, run

#: The issue's demand: a syntax error is reported in under a second, Python's start-up included.
LIMIT = 1.0
HEAVY = ("sympy", "numpy", "scipy", "cvxpy", "matplotlib")
#: What issue 22 keeps out of the commands that need no solver, simulation or plot.
SOLVERS_AND_PLOTS = {"scipy", "cvxpy", "matplotlib"}
#: ``der x = -x +``: the expression ends at the end of line 3, column 13.
BAD = "system bad\nstate x\nder x = -x +\n"


def _loaded_after(args: list[str], cwd: Path,
                  env: dict[str, str] | None = None) -> tuple[int, str, list[str]]:
    """Run ``certify.cli.main(args)`` in a fresh interpreter (``env``: extra variables): its exit code, its
    stderr and the heavy modules it imported."""
    code = ("import sys\nfrom certify.cli import main\n"
            f"try:\n    rc = main({args!r})\nexcept SystemExit as stop:\n    rc = stop.code\n"
            f"print(','.join(m for m in {HEAVY!r} if m in sys.modules))\n"
            "sys.exit(rc)\n")
    proc = subprocess.run([sys.executable, "-c", code], cwd=cwd, capture_output=True, text=True, timeout=120,
                          env={**os.environ, **(env or {})})
    return proc.returncode, proc.stderr, [m for m in proc.stdout.splitlines()[-1].split(",") if m]


@pytest.fixture
def bad(tmp_path: Path) -> Path:
    (tmp_path / "bad.sys").write_text(BAD, encoding="utf-8")
    return tmp_path


def test_a_syntax_error_loads_no_numerics(bad: Path) -> None:
    code, err, loaded = _loaded_after(["check", "bad.sys"], bad)
    assert code == 2 and err.startswith("bad.sys:3:13: "), err
    assert loaded == []


def test_a_syntax_error_in_a_later_file_is_told_before_sympy_loads(bad: Path) -> None:
    code, err, loaded = _loaded_after(["check", str(SYSTEMS / "pendulum.sys"), "bad.sys"], bad)
    assert code == 2 and err.startswith("bad.sys:3:13: "), err
    assert loaded == []


def test_a_valid_file_with_a_bad_option_loads_no_solver(tmp_path: Path) -> None:
    (tmp_path / "opt.sys").write_text("system s\nstate x\nder x = -x\nequilibrium o: x = 0\n"
                                      "certificate sos_lyapunov at o with degree = 3\n", encoding="utf-8")
    code, err, loaded = _loaded_after(["check", "opt.sys"], tmp_path)
    assert code == 2 and err.startswith("opt.sys:5:"), err
    assert loaded == ["sympy"]  # the front end's own; no numpy, cvxpy or matplotlib


def test_a_syntax_error_answers_within_a_second(bad: Path) -> None:
    """The best of three runs, so that a machine busy with other work does not decide the test."""
    times = []
    for _ in range(3):
        start = time.monotonic()
        proc = run("check", "bad.sys", cwd=bad)
        times.append(time.monotonic() - start)
        assert proc.returncode == 2 and proc.stderr.startswith("bad.sys:3:13: "), proc.stderr
    assert sorted(p.name for p in bad.iterdir()) == ["bad.sys"]
    assert min(times) < LIMIT, ", ".join(f"{t:.2f} s" for t in times)


def test_version_loads_nothing_heavy(tmp_path: Path) -> None:
    code, _, loaded = _loaded_after(["--version"], tmp_path)
    assert code == 0 and loaded == []


def test_verify_loads_no_solver_and_no_plotting(tmp_path: Path) -> None:
    """The certificate is compared with systems/double_integrator.sys, not yet remembered (an empty memo,
    :mod:`certify.system_memo`), so the front end (sympy) loads; once remembered it does not
    (tests/test_system_memo.py)."""
    code, err, loaded = _loaded_after(["verify", "proofs/double_integrator.cert.json"], ROOT,
                                      {"XDG_CACHE_HOME": str(tmp_path)})
    assert code == 0, err
    assert loaded == ["sympy"]


def test_a_kalman_only_check_loads_no_solver_and_no_plotting(tmp_path: Path) -> None:
    """The proof written is still the committed one, byte for byte."""
    code, err, loaded = _loaded_after(["check", str(SYSTEMS / "double_integrator.sys"), "--no-reports",
                                       "--proofs", "p"], tmp_path)
    assert code == 0, err
    assert not SOLVERS_AND_PLOTS & set(loaded), loaded
    assert (tmp_path / "p" / "double_integrator.cert.json").read_bytes() == \
        (PROOFS / "double_integrator.cert.json").read_bytes()


def test_python_dash_m_certify_is_the_command() -> None:
    """``python -m certify`` (as ``python -X importtime -m certify verify …`` profiles it) runs the CLI."""
    proc = subprocess.run([sys.executable, "-m", "certify", "verify", "proofs/double_integrator.cert.json",
                           "--no-system-check"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[-1] == "1 certificate file: 1 verified"
    bad = subprocess.run([sys.executable, "-m", "certify", "verify"], cwd=ROOT, capture_output=True,
                         text=True, timeout=120)
    assert bad.returncode == 2 and "the following arguments are required: CERT" in bad.stderr


def test_a_check_without_reports_draws_nothing(tmp_path: Path) -> None:
    """``--no-reports`` simulates (a contradiction still fails the run) but draws no figure: vanderpol's
    campaigns and scenario load no matplotlib, and the proof is still the committed one, byte for byte."""
    code, err, loaded = _loaded_after(["check", str(SYSTEMS / "vanderpol.sys"), "--no-reports", "--no-cache",
                                       "--workers", "1", "--proofs", "p"], tmp_path)
    assert code == 0, err
    assert "scipy" in loaded and "matplotlib" not in loaded, loaded
    assert (tmp_path / "p" / "vanderpol.cert.json").read_bytes() == \
        (PROOFS / "vanderpol.cert.json").read_bytes()
