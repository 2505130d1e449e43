"""Conic solver backends: Clarabel (interior point, the default) and SCS (first order, the second).

Untrusted: a status only says whether the numbers are worth rounding; the kernel decides.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass
from typing import Any

import cvxpy as cp

#: Backend names, default first.
BACKENDS = ("clarabel", "scs")

#: Solver name and options per backend. Clarabel's interior point reaches 1e-9 cheaply (15-30
#: iterations on our problems); a problem that needs more is nearly degenerate (a bisection step at the
#: supremum), and giving up after 60 costs nothing but that step; SCS is a first-order method, so it
#: gets a looser target and more iterations.
_OPTIONS: dict[str, tuple[str, dict[str, Any]]] = {
    "clarabel": (
        cp.CLARABEL,
        {"tol_gap_abs": 1e-9, "tol_gap_rel": 1e-9, "tol_feas": 1e-9, "max_iter": 60},
    ),
    "scs": (cp.SCS, {"eps_abs": 1e-7, "eps_rel": 1e-7, "eps_infeas": 1e-9, "max_iters": 20_000}),
}

_USABLE = (cp.OPTIMAL, cp.OPTIMAL_INACCURATE)


@dataclass(frozen=True)
class SolveResult:
    """Outcome of one solve.

    Attributes
    ----------
    status : str
        cvxpy's status string, or ``"solver_error"`` when the solver raised.
    usable : bool
        Whether the variables hold a (possibly inaccurate) solution worth rounding.
    seconds : float
        Wall-clock time of the call, compilation included.
    """

    status: str
    usable: bool
    seconds: float


def solve_problem(problem: cp.Problem, backend: str = "clarabel") -> SolveResult:
    """Solve ``problem`` with ``backend``; solver failures are reported, never raised.

    Raises
    ------
    ValueError
        If ``backend`` is not one of :data:`BACKENDS` (a usage error, not a solver failure).
    """
    if backend not in _OPTIONS:
        raise ValueError(f"unknown backend {backend!r}; choose one of {', '.join(BACKENDS)}")
    solver, options = _OPTIONS[backend]
    start = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # "solution may be inaccurate": see status
            problem.solve(solver=solver, verbose=False, **options)
    except cp.error.SolverError:
        return SolveResult("solver_error", False, time.perf_counter() - start)
    status = str(problem.status)
    return SolveResult(status, status in _USABLE, time.perf_counter() - start)
