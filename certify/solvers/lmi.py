"""Lyapunov LMI for ẋ = Ax and the decay rate a given P certifies (untrusted, floating point)."""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import scipy.linalg

from certify.solvers.backends import solve_problem


def lyapunov_lmi(a: np.ndarray, delta: float = 1e-3, backend: str = "clarabel") -> np.ndarray | None:
    """A symmetric P with P ⪰ δI and AᵀP + PA ⪯ −δI, or ``None`` when none is found.

    The LMI is homogeneous in P, so it is normalised by trace(P) = n, and among the normalised
    solutions the one with the largest common margin t (P ⪰ tI, AᵀP + PA ⪯ −tI, t ≥ δ) is returned:
    P is O(1) and as far from both cone boundaries as possible, which is what survives rounding.

    Parameters
    ----------
    a : (n, n) array
        The system matrix.
    delta : float
        The margin required on both inequalities (absolute, with trace(P) = n).
    backend : str
        ``"clarabel"`` or ``"scs"``.
    """
    a = np.asarray(a, dtype=float)
    n = a.shape[0]
    p = cp.Variable((n, n), symmetric=True)
    t = cp.Variable()
    eye = np.eye(n)
    lyap = a.T @ p + p @ a
    constraints = [
        cp.trace(p) == n,
        p >> t * eye,
        0.5 * (lyap + lyap.T) << -t * eye,  # symmetric by construction; written so cvxpy sees it
        t >= delta,
    ]
    problem = cp.Problem(cp.Maximize(t), constraints)
    if not solve_problem(problem, backend).usable or p.value is None:
        return None
    value: np.ndarray = 0.5 * (p.value + p.value.T)
    return value


def max_decay_rate(a: np.ndarray, p: np.ndarray) -> float:
    """The largest α with AᵀP + PA + 2αP ⪯ 0 (for P ≻ 0): half the least eigenvalue of the pencil.

    AᵀP + PA + 2αP ⪯ 0 ⇔ −(AᵀP + PA) ⪰ 2αP, so α = λ_min(−(AᵀP + PA), P) / 2. Negative when P does
    not prove stability. The generator rounds it down; the kernel checks the rounded value.

    Raises
    ------
    numpy.linalg.LinAlgError
        If ``p`` is not positive definite.
    """
    a = np.asarray(a, dtype=float)
    p = np.asarray(p, dtype=float)
    m = -(a.T @ p + p @ a)
    return float(scipy.linalg.eigh(0.5 * (m + m.T), 0.5 * (p + p.T), eigvals_only=True)[0]) / 2
