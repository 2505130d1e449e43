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


def robust_lyapunov(a: np.ndarray, b: np.ndarray, rate: float,
                    backend: str = "clarabel") -> np.ndarray | None:
    """P ≻ 0 with AᵀP + PA ⪯ −2·rate·P and ‖PB‖ ≤ 1 that maximises q in AᵀP + PA ⪯ −q·I: the largest
    q/(2‖PB‖), the ε* of a perturbation entering through B (``None`` when the solver finds none)."""
    n, m = a.shape[0], b.shape[1]
    p, q = cp.Variable((n, n), symmetric=True), cp.Variable()
    lyap = a.T @ p + p @ a
    sym = 0.5 * (lyap + lyap.T)
    coupling = cp.bmat([[np.eye(n), p @ b], [b.T @ p, np.eye(m)]])
    constraints = [p >> 1e-9 * np.eye(n), sym << -q * np.eye(n), sym << -2 * rate * p,
                   0.5 * (coupling + coupling.T) >> 0]
    problem = cp.Problem(cp.Maximize(q), constraints)
    if not solve_problem(problem, backend).usable or p.value is None:
        return None
    value: np.ndarray = 0.5 * (p.value + p.value.T)
    return value


def mismatch_lyapunov(a: np.ndarray, floor: np.ndarray, w: np.ndarray, rate: float,
                      backend: str = "clarabel") -> np.ndarray | None:
    """P ⪰ diag(``floor``) with AᵀP + PA ⪯ −2·rate·P that minimises Σ|P_ij|·w_i·w_j (≥ max uᵀPu on the box
    |u_i| ≤ w_i): for the model_following mismatch, floor = D² and w = D⁻¹m, the smallest γ² at this rate
    (``None`` when the solver finds none)."""
    p = cp.Variable(a.shape, symmetric=True)
    lyap = a.T @ p + p @ a
    problem = cp.Problem(cp.Minimize(cp.sum(cp.multiply(np.outer(w, w), cp.abs(p)))),
                         [p >> np.diag(floor), 0.5 * (lyap + lyap.T) << -2 * rate * p])
    if not solve_problem(problem, backend).usable or p.value is None:
        return None
    value: np.ndarray = 0.5 * (p.value + p.value.T)
    return value


def peak_lyapunov(a: np.ndarray, k: np.ndarray, corner: np.ndarray,
                  backend: str = "clarabel") -> np.ndarray | None:
    """P ≻ 0 with AᵀP + PA ⪯ −10⁻³·P (a margin that survives rounding) and Σ|P_ij|·c_i·c_j ≤ 1
    (c = ``corner``) that minimises max_j K_j·P⁻¹·K_jᵀ: the ellipsoid holding the box |x_i| ≤ c_i
    (invariant for ẋ = Ax) on which |K_j x| is smallest (``None`` when none is found)."""
    n, m = a.shape[0], k.shape[0]
    p, t = cp.Variable((n, n), symmetric=True), cp.Variable()
    lyap = a.T @ p + p @ a
    floor = 1e-4 / max(float(corner @ corner), 1.0)  # keeps P away from singular, so that it can be rounded
    box = cp.sum(cp.multiply(np.outer(corner, corner), cp.abs(p)))  # ≥ eᵀPe on the box |e_i| ≤ corner_i
    constraints = [p >> floor * np.eye(n), 0.5 * (lyap + lyap.T) << -1e-3 * p, box <= 1]
    for j in range(m):
        row = k[j:j + 1, :]
        block = cp.bmat([[p, row.T], [row, cp.reshape(t, (1, 1), order="C")]])
        constraints.append(0.5 * (block + block.T) >> 0)
    problem = cp.Problem(cp.Minimize(t), constraints)
    if not solve_problem(problem, backend).usable or p.value is None:
        return None
    value: np.ndarray = 0.5 * (p.value + p.value.T)
    return value
