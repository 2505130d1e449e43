"""Seed 000 §1–§2 and §6.2 on the linear Examples 2.10 and 2.11: the Kalman rank test from their
kernel-verified controllability certificates, and on the certificates' (A, B), in exact sympy arithmetic,
the solution formula (Theorem 1.4), Cayley–Hamilton (Lemma 2.6), the reachable set as the range of C
(Lemma 2.8), the steering input of Theorem 2.5's proof and pole placement (§6.2).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from fractions import Fraction
from typing import Any

import sympy
from flint import fmpq, fmpq_mat

from certify.reproduce.claim import SEED_000, Claim, Outcome, computed, equal
from certify.results import CertificateResult

#: The two linear examples of seed 000 §2.5 as the seed states them (A, B).
SYSTEMS = {
    "Ex. 2.10": """
system seed000_double_integrator
source "seed 000, Example 2.10"
state q, v
input u
let A = [[0, 1], [0, 0]]
let B = [[0], [1]]
der [q, v] = A*[q, v] + B*u
certificate kalman
""",
    "Ex. 2.11": """
system seed000_uncontrollable
source "seed 000, Example 2.11"
state x1, x2
input u
let A = [[1, 0], [0, 2]]
let B = [[1], [0]]
der [x1, x2] = A*[x1, x2] + B*u
certificate kalman
""",
}


def _matrix(entries: list[list[Any]]) -> fmpq_mat:
    return fmpq_mat([[fmpq(*map(int, e.split("/"))) if "/" in e else fmpq(int(e)) for e in row]
                     for row in entries])


def controllability(cert: CertificateResult) -> fmpq_mat:
    a = _matrix(cert.instantiation["A"])
    b = _matrix(cert.instantiation["B"])
    blocks, block = [], b
    for _ in range(a.nrows()):
        blocks.append(block)
        block = a * block
    return fmpq_mat([[blk[i, j] for blk in blocks for j in range(blk.ncols())] for i in range(a.nrows())])


def show(rows: Sequence[Sequence[object]]) -> str:
    """A matrix, given by its rows, as ``[[a, b], [c, d]]``."""
    return "[" + ", ".join("[" + ", ".join(map(str, row)) + "]" for row in rows) + "]"


def _show(matrix: fmpq_mat | sympy.Matrix) -> str:
    return show(matrix.tolist())


def _rank(c: CertificateResult) -> str:
    return str(c.claims["rank"])


def _controllable(c: CertificateResult) -> str:
    return "yes" if c.claims["controllable"] else "no"


# --- exact sympy arithmetic on the certified (A, B) --------------------------------------------------------

t, tau = sympy.symbols("t tau", real=True)
T = sympy.Symbol("T", positive=True)
s, lam = sympy.symbols("s lambda")


def rational(text: str) -> sympy.Rational:
    """A certificate's rational number (``"-3/4"``) as a sympy Rational, read as a Fraction."""
    value = Fraction(text)
    return sympy.Rational(value.numerator, value.denominator)


def exact_matrix(entries: Sequence[Sequence[str]]) -> sympy.Matrix:
    """A certificate's matrix of rationals as an exact sympy matrix."""
    return sympy.Matrix([[rational(e) for e in row] for row in entries])


def _pair(cert: CertificateResult) -> tuple[sympy.Matrix, sympy.Matrix]:
    """The certificate's (A, B) as exact sympy matrices."""
    return exact_matrix(cert.instantiation["A"]), exact_matrix(cert.instantiation["B"])


def _exp(a: sympy.Matrix, at: sympy.Expr) -> sympy.Matrix:
    """e^{A·at}, from e^{At} computed once per A (sympy's matrix exponential is the slow step)."""
    return _exp_t(sympy.ImmutableMatrix(a)).subs(t, at)


@functools.cache
def _exp_t(a: sympy.ImmutableMatrix) -> sympy.Matrix:
    return (a * t).exp()


def _integral(m: sympy.Matrix, lower: sympy.Expr, upper: sympy.Expr, var: sympy.Symbol) -> sympy.Matrix:
    return m.applyfunc(lambda e: sympy.integrate(e, (var, lower, upper)))


def solution_formula(cert: CertificateResult) -> Outcome:
    """Theorem 1.4: x(t) = e^{At}x0 + ∫₀ᵗ e^{A(t−τ)}Bu(τ)dτ solves ẋ = Ax + Bu, x(0) = x0, for a symbolic
    input u (the integral left unevaluated, differentiated by Leibniz's rule)."""
    a, b = _pair(cert)
    x0 = sympy.Matrix(sympy.symbols(f"x0_1:{a.rows + 1}"))
    u = sympy.Matrix([sympy.Function(f"u{j + 1}")(tau) for j in range(b.cols)])
    forced = (_exp(a, t - tau) * b * u).applyfunc(lambda e: sympy.Integral(e, (tau, 0, t)))
    x = _exp(a, t) * x0 + forced
    residual = (x.diff(t) - a * x - b * u.subs(tau, t)).applyfunc(sympy.simplify)
    start = (x.subs(t, 0).doit() - x0).applyfunc(sympy.simplify)
    ok = residual.is_zero_matrix and start.is_zero_matrix
    shown = (f"e^(At) = {_show(_exp(a, t))}; ẋ − Ax − Bu ≡ {_show(residual.T)}ᵀ, "
             f"x(0) − x0 = {_show(start.T)}ᵀ")
    return shown, "reproduced" if ok else "differs", (
        "exact (sympy) for a symbolic input u, the integral differentiated by Leibniz's rule" if ok else
        "the formula does not solve the system exactly")


def cayley_hamilton(cert: CertificateResult) -> Outcome:
    """Lemma 2.6: p(A) = 0 for p(λ) = det(λI − A), evaluated by Horner's rule in exact arithmetic."""
    a, _ = _pair(cert)
    p = a.charpoly(lam)
    value = sympy.zeros(a.rows)
    for c in p.all_coeffs():
        value = value * a + c * sympy.eye(a.rows)
    ok = value.is_zero_matrix
    shown = f"p(λ) = {p.as_expr()}, p(A) = {_show(value)}"
    return shown, "reproduced" if ok else "differs", "" if ok else "p(A) ≠ 0"


def _gramian(a: sympy.Matrix, b: sympy.Matrix) -> sympy.Matrix:
    """W(T) = ∫₀ᵀ e^{Aτ}BBᵀe^{Aᵀτ}dτ (exact), whose range is R(T) of (11)."""
    e = _exp(a, tau)
    return _integral(e * b * b.T * e.T, 0, T, tau)


def _positive(e: sympy.Expr) -> bool:
    """``e`` > 0 for every T > 0: sympy decides it, or e(0) = 0 and e' > 0 for T > 0."""
    return bool(e.is_positive) or (sympy.simplify(e.subs(T, 0)) == 0 and bool(sympy.diff(e, T).is_positive))


def reachable_set(cert: CertificateResult) -> Outcome:
    """Lemma 2.8: R(T) = range W(T) equals range(C) for every T > 0: the left null vectors of C annihilate
    W(T), and the sum of W(T)'s principal minors of size rank C (W ⪰ 0) is > 0."""
    a, b = _pair(cert)
    c = sympy.Matrix.hstack(*(a**k * b for k in range(a.rows)))
    w, r = _gramian(a, b), c.rank()
    inside = all((v.T * w).applyfunc(sympy.simplify).is_zero_matrix for v in c.T.nullspace())
    minors = sympy.simplify(w.charpoly(lam).all_coeffs()[r] * (-1) ** r)
    ok = inside and _positive(minors)
    shown = f"W(T) = {_show(w)}, rank C = {r}: range W(T) = range C for T > 0"
    return (shown if ok else f"W(T) = {_show(w)}", "reproduced" if ok else "differs",
            f"exact (sympy): every left null vector of C annihilates W(T), and W's principal {r}×{r} minors "
            f"sum to {sympy.factor(minors)} > 0" if ok else "range W(T) ≠ range C")


def steering(cert: CertificateResult) -> Outcome:
    """Theorem 2.5, sufficiency: u(t) = Bᵀe^{Aᵀ(T−t)}W(T)⁻¹(xf − e^{AT}x0) gives x(T) = xf for symbolic x0, xf
    and T > 0."""
    a, b = _pair(cert)
    x0, xf = (sympy.Matrix(sympy.symbols(f"{name}_1:{a.rows + 1}")) for name in ("x0", "xf"))
    u = b.T * _exp(a, T - t).T * _gramian(a, b).inv() * (xf - _exp(a, T) * x0)
    end = _exp(a, T) * x0 + _integral((_exp(a, T - t) * b * u).applyfunc(sympy.expand), 0, T, t)
    miss = (end - xf).applyfunc(sympy.simplify)
    example = u.subs({T: 1, **dict.fromkeys(x0, 0), xf[0]: 1, **dict.fromkeys(xf[1:], 0)}).applyfunc(
        sympy.simplify)
    return (f"x(T) − xf = {_show(miss.T)}ᵀ for symbolic x0, xf, T > 0 (x0 = 0 to xf = e1 in T = 1: "
            f"u(t) = {example[0]})", "reproduced" if miss.is_zero_matrix else "differs",
            "the minimum-energy input through the Gramian W(T) of Lemma 2.8 (invertible as rank C = n), "
            "exact (sympy)")


def _closed_loop_polynomial(cert: CertificateResult) -> tuple[sympy.Poly, list[sympy.Symbol]]:
    a, b = _pair(cert)
    k = sympy.symbols(f"k1:{a.rows * b.cols + 1}")
    gain = sympy.Matrix(b.cols, a.rows, k)
    return sympy.Poly((s * sympy.eye(a.rows) - (a - b * gain)).det(), s), list(k)


def pole_placement(cert: CertificateResult) -> Outcome:
    """§6.2(1): det(sI − (A − BK)) takes every monic value: its coefficients are affine in K with a
    Jacobian of rank n."""
    p, k = _closed_loop_polynomial(cert)
    rank = sympy.Matrix([[sympy.diff(c, ki) for ki in k] for c in p.all_coeffs()[1:]]).rank()
    n = p.degree()
    if rank < n:
        return f"det(sI − A + BK) = {p.as_expr()}", "differs", f"the Jacobian has rank {rank} < {n}"
    return (f"det(sI − A + BK) = {p.as_expr()}", "reproduced",
            f"K = [k1, …] symbolic: the coefficients are affine in K with a Jacobian of rank {rank} = n, so "
            "every monic polynomial of degree n is reached")


def fixed_mode(cert: CertificateResult) -> Outcome:
    """Ex. 2.11: the uncontrollable mode stays an eigenvalue of A − BK for every K."""
    p, _ = _closed_loop_polynomial(cert)
    fixed = [str(m) for m in cert.claims["uncontrollable_modes"]]
    stays = all(sympy.expand(p.as_expr().subs(s, rational(m))) == 0 for m in fixed)
    return (f"det(sI − A + BK) = {sympy.factor(p.as_expr())}", "reproduced" if stays and fixed else "differs",
            f"K symbolic: s = {', '.join(fixed)} is a root for every K, so no feedback moves x2's mode")


CLAIMS = [
    Claim(SEED_000, "Ex. 2.10", "Theorem 1.4: (4) solves (1) with x(0) = x0, for every input u",
          "x(t) = e^{At}x0 + ∫₀ᵗ e^{A(t−τ)}Bu(τ)dτ", computed(solution_formula)),
    Claim(SEED_000, "Ex. 2.10", "Lemma 2.6 (Cayley–Hamilton): p(A) = 0", "p(A) = 0",
          computed(cayley_hamilton)),
    Claim(SEED_000, "Ex. 2.10", "Lemma 2.8: reachable set R(T) = range(C), every T > 0", "R(T) = range(C)",
          computed(reachable_set)),
    Claim(SEED_000, "Ex. 2.10", "Theorem 2.5, sufficiency: an input steers any x0 to any xf in any T > 0",
          "u exists", computed(steering)),
    Claim(SEED_000, "Ex. 2.10", "controllability matrix C = [B AB]", "[[0, 1], [1, 0]]",
          equal(lambda c: _show(controllability(c)), "[[0, 1], [1, 0]]")),
    Claim(SEED_000, "Ex. 2.10", "det(C)", "-1", equal(lambda c: str(controllability(c).det()), "-1")),
    Claim(SEED_000, "Ex. 2.10", "rank(C)", "2", equal(_rank, "2")),
    Claim(SEED_000, "Ex. 2.10", "controllable", "yes", equal(_controllable, "yes")),
    Claim(SEED_000, "Ex. 2.10", "§6.2(1): controllable ⟹ the poles of A − BK are placed arbitrarily",
          "arbitrary poles", computed(pole_placement)),
    Claim(SEED_000, "Ex. 2.11", "Theorem 1.4: (4) solves (1) with x(0) = x0, for every input u",
          "x(t) = e^{At}x0 + ∫₀ᵗ e^{A(t−τ)}Bu(τ)dτ", computed(solution_formula)),
    Claim(SEED_000, "Ex. 2.11", "Lemma 2.6 (Cayley–Hamilton): p(A) = 0", "p(A) = 0",
          computed(cayley_hamilton)),
    Claim(SEED_000, "Ex. 2.11", "Lemma 2.8: reachable set R(T) = range(C), every T > 0", "R(T) = range(C)",
          computed(reachable_set)),
    Claim(SEED_000, "Ex. 2.11", "controllability matrix C = [B AB]", "[[1, 1], [0, 0]]",
          equal(lambda c: _show(controllability(c)), "[[1, 1], [0, 0]]")),
    Claim(SEED_000, "Ex. 2.11", "rank(C)", "1", equal(_rank, "1")),
    Claim(SEED_000, "Ex. 2.11", "controllable", "no", equal(_controllable, "no")),
    Claim(SEED_000, "Ex. 2.11", "uncontrollable mode (x2(t) = e^{2t} x2(0))", "2",
          equal(lambda c: ", ".join(c.claims["uncontrollable_modes"]) or "none", "2")),
    Claim(SEED_000, "Ex. 2.11", "x2 cannot be influenced: no feedback moves its mode", "x2 not influenced",
          computed(fixed_mode)),
]
