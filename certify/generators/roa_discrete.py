"""Region-of-attraction certificates of a discrete-time closed loop x⁺ = f_cl(x): what roa.py's search needs
in discrete time.

roa.py bisects on c with the one-step change V(z⁺) − V(z) in the place of V̇, z⁺ = f_cl(z + x*) − x*
(:func:`step`): it finds σ = wᵀSw ⪰ 0 and Q ⪰ 0 with

    V − V(z⁺) − ε‖z‖² − σ·(c − V) = zᵀQz,

so that V(x⁺) ≤ V(x) − ε‖x − x*‖² on {V ≤ c}, rounds to exact rationals, and the kernel checks the identities
with V ∘ f composed itself. Without ``with V = …``, V = zᵀPz with P from the linearization's discrete
Lyapunov equation AᵀPA − P = −I (:func:`lyapunov_matrix`).
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import scipy.linalg
import sympy

from certify.dsl import CertificateRequest
from certify.generators.closed_loop import ExactPoly, Shifted
from certify.generators.sos_lyapunov import schur_stable
from certify.solvers.polynomials import poly_add

THEOREM = {
    "name": "Discrete-time Lyapunov sublevel-set estimate of the region of attraction",
    "citation": "If V ≥ ε‖x − x*‖² and V(f(x)) ≤ V(x) − ε‖x − x*‖² on {V ≤ c}, the compact set {V ≤ c} is "
    "forward invariant under x⁺ = f(x) (V(f(x)) ≤ c on it) and every solution from it has "
    "ε·Σ_k ‖x_k − x*‖² ≤ V(x_0), so it lies in the region of attraction of x* (J. P. LaSalle, The Stability "
    "and Control of Discrete Processes, Springer 1986; N. Bof, R. Carli, L. Schenato, Lyapunov theory for "
    "discrete time systems, arXiv:1809.05289, 2018); S-procedure with SOS multipliers (P. A. Parrilo "
    "2000); exact rounding (H. Peyrl, P. A. Parrilo 2008)",
}
#: The largest denominator of the rounded entries of P (the kernel checks V = zᵀPz as written, not P).
DENOMINATOR = 10**6


def step(loop: Shifted, fpolys: list[ExactPoly]) -> list[ExactPoly]:
    """z⁺ = f_cl(z + x*) − x*: the closed loop's step in z = x − x*, from ``fpolys`` = f_cl(z + x*)."""
    origin = (0,) * len(fpolys)
    return [poly_add(p, {origin: -Fraction(str(loop.x_star[s]))}) for p, s in zip(fpolys, loop.states,
                                                                                  strict=True)]


def lyapunov_matrix(a: sympy.Matrix, request: CertificateRequest) -> sympy.Matrix:
    """P ≈ the solution of AᵀPA − P = −I for the linearization A at the request's equilibrium
    (``scipy.linalg.solve_discrete_lyapunov``), symmetric with rational entries of denominator at most
    :data:`DENOMINATOR`.

    Raises
    ------
    GenerationFailed
        If A is not Schur stable (floating point): then no such P ≻ 0 exists.
    """
    schur_stable(a, request)
    p = scipy.linalg.solve_discrete_lyapunov(np.array(a.evalf(), dtype=float).T, np.eye(a.rows))
    p = (p + p.T) / 2
    entries = [[Fraction(float(x)).limit_denominator(DENOMINATOR) for x in row] for row in p]
    return sympy.Matrix([[sympy.Rational(q.numerator, q.denominator) for q in row] for row in entries])
