"""What is committed is what every machine writes: proofs (exact rationals), never reports.

Reports carry floating-point evidence that differs in the last digits between machines (BLAS, CPU, libm), so
they are build outputs; proofs must not depend on the floating-point path. The second test perturbs it: every
solver variable is moved by a relative 1e-11 (alternating in sign) after each solve, as another BLAS or
another CPU would, and the proofs written from the perturbed solutions are byte for byte the committed ones
(written by ``make demo``): rounding to small denominators and the kernel's exact check absorb the change.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from helpers import ROOT

import certify
from certify.solvers import backends, lmi, sos


@pytest.mark.skipif(shutil.which("git") is None or not (ROOT / ".git").exists(), reason="not a git checkout")
def test_reports_are_build_outputs() -> None:
    tracked = subprocess.run(["git", "ls-files", "reports"], cwd=ROOT, capture_output=True, text=True,
                             check=True).stdout
    assert tracked == ""
    ignored = subprocess.run(["git", "check-ignore", "-q", "reports/index.html"], cwd=ROOT)
    assert ignored.returncode == 0


SOLVED = ["vanderpol", "duffing", "linear8", "cubic_roa", "pendulum", "pendulum_upright", "implicit_scalar",
          "crane", "sos_examples"]  # crane: the model_following SDPs (robust_lyapunov, peak_lyapunov)


def test_proofs_do_not_depend_on_the_floating_point_path(monkeypatch: pytest.MonkeyPatch,
                                                         tmp_path: Path) -> None:
    solve, moved = backends.solve_problem, []

    def perturbed(problem, backend="clarabel"):  # type: ignore[no-untyped-def]
        result = solve(problem, backend)
        for k, v in enumerate(problem.variables()):
            if v.value is not None:
                v.value = np.asarray(v.value) * (1 + (-1) ** k * 1e-11)
                moved.append(v)
        return result
    for module in (lmi, sos):
        monkeypatch.setattr(module, "solve_problem", perturbed)
    for name in SOLVED:
        result = certify.check(certify.load(str(ROOT / "systems" / f"{name}.sys")), samples=0)
        certify.write(result, proofs=str(tmp_path), reports=None)
        assert (tmp_path / f"{name}.cert.json").read_bytes() == \
            (ROOT / "proofs" / f"{name}.cert.json").read_bytes(), name
    assert moved, "no solver was called: the test perturbed nothing"
