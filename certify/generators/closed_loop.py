"""What the Lyapunov generators share: the closed loop, the equilibrium, exact polynomials, options.

Untrusted like every generator: the kernel recomputes the closed loop and every identity itself.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np
import sympy
from flint import arb, fmpq, fmpq_mat

from certify.dsl import CertificateRequest, Region, System, to_kernel
from certify.dsl.requests import request_error
from certify.errors import InputError
from certify.generators.base import GenerationFailed
from certify.solvers.polynomials import Polynomial
from certify.solvers.rounding import is_psd_exact

ExactPoly = dict[tuple[int, ...], Fraction]


def closed_loop(system: System, request: CertificateRequest) -> sympy.Matrix:
    """f_cl(x): the dynamics with every input replaced by its feedback law, parameters substituted.

    Raises
    ------
    InputError
        If an input has no feedback law (a Lyapunov certificate is about the closed loop).
    """
    missing = [u.name for u in system.inputs if u.name not in system.feedback]
    if missing:
        raise request_error(request, f"'{request.kind}' needs a feedback law for input(s) "
                                     f"{', '.join(missing)}")
    laws = {u: system.feedback[u.name] for u in system.inputs}
    values = system.parameter_values()
    return system.f().xreplace(laws).xreplace(values).applyfunc(lambda e: e.xreplace(values))


def equilibrium_state(system: System, request: CertificateRequest) -> dict[sympy.Symbol, sympy.Expr]:
    """x*: the named equilibrium's state values (exact), or the origin."""
    if request.at is None:
        return {s: sympy.Integer(0) for s in system.states}
    state, _ = system.equilibrium_point(request.at)
    return dict(state)


@dataclass(frozen=True)
class Shifted:
    """A polynomial closed loop in the coordinates z = x − x* (the same symbols), x* rational: what the
    sum-of-squares kinds search in, and the kernel checks in (docs/formats.md)."""

    states: list[sympy.Symbol]
    x_star: dict[sympy.Symbol, sympy.Expr]
    f: sympy.Matrix  # f_cl(z + x*)

    def to_z(self, expr: sympy.Expr) -> sympy.Expr:
        """An expression in x, written in z."""
        return sympy.expand(expr.xreplace({s: s + v for s, v in self.x_star.items()}))

    def to_x(self, p: ExactPoly) -> ExactPoly:
        """A polynomial in z, written in the user's x."""
        return to_poly(sympy.expand(poly_expr(p, self.states).xreplace(
            {s: s - v for s, v in self.x_star.items()})), self.states)


def check_rational_equilibrium(system: System, request: CertificateRequest) -> None:
    """Reject (before any work) a sum-of-squares request at an equilibrium with an irrational state: the
    identities are written in z = x − x* with rational coefficients."""
    if request.at is not None and request.at not in system.equilibria:
        raise request_error(request, f"unknown equilibrium '{request.at}'")
    state = equilibrium_state(system, request)
    bad = [f"{s} = {to_kernel(v)}" for s, v in state.items() if not v.is_Rational]
    if bad:
        raise request_error(request, f"'{request.kind}' needs a rational equilibrium (its identities are "
                                     f"written in x − x*), but {where(request)} has {', '.join(bad)}")


def shifted(system: System, request: CertificateRequest) -> Shifted:
    """The closed loop of ``request`` in z = x − x* (:class:`Shifted`)."""
    check_rational_equilibrium(system, request)
    x_star = equilibrium_state(system, request)
    states = list(system.states)
    f = closed_loop(system, request).xreplace({s: s + v for s, v in x_star.items()}).applyfunc(sympy.expand)
    return Shifted(states, x_star, f)


def exact_jacobian(f: sympy.Matrix, states: list[sympy.Symbol], point: dict[sympy.Symbol, sympy.Expr]
                   ) -> sympy.Matrix:
    """∂f/∂x at ``point``, every entry simplified exactly."""
    jac = f.jacobian(states).xreplace(point)
    return jac.applyfunc(lambda e: e if e.is_Rational else sympy.simplify(e))


def where(request: CertificateRequest) -> str:
    """The equilibrium a request is about, as a message names it: ``'up'`` or ``the origin``."""
    return f"'{request.at}'" if request.at else "the origin"


def eigenvalue_text(a: np.ndarray) -> str:
    """Float eigenvalues of ``a`` for a message, 4 significant digits, a complex pair once: ``−2, 1 ± 3i``."""
    shown: list[str] = []
    for lam in sorted(np.linalg.eigvals(np.asarray(a, dtype=float)), key=lambda z: (z.real, z.imag)):
        if lam.imag < -1e-12 * max(1.0, abs(lam)):
            continue
        real = f"{lam.real:.4g}" if abs(lam.real) > 1e-12 * max(1.0, abs(lam)) else "0"
        if abs(lam.imag) <= 1e-12 * max(1.0, abs(lam)):
            text = real
        else:
            text = f"±{lam.imag:.4g}i" if real == "0" else f"{real} ± {lam.imag:.4g}i"
        if text not in shown:
            shown.append(text)
    return ", ".join(shown).replace("-", "−")


def lyapunov_matrix(a: sympy.Matrix, request: CertificateRequest) -> sympy.Matrix:
    """The exact P ≻ 0 with AᵀP + PA = −I, for a rational A at the request's equilibrium.

    Such a P exists (and is unique) if and only if A is Hurwitz (Lyapunov), so its absence is the
    reason no quadratic V comes from the linearization. Solved over the rationals (python-flint).

    Raises
    ------
    GenerationFailed
        If A is not rational, or not Hurwitz (the message gives its float eigenvalues).
    """
    if not all(e.is_Rational for e in a):
        raise GenerationFailed(f"the linearization at {where(request)} is not rational, so there is no "
                               "exact Lyapunov equation AᵀP + PA = −I to solve for a quadratic V")
    n = a.rows
    pairs = [(i, j) for i in range(n) for j in range(i, n)]
    unknown = {pair: k for k, pair in enumerate(pairs)}

    def index(i: int, j: int) -> int:
        return unknown[(min(i, j), max(i, j))]

    # Entry (i, j) of AᵀP + PA is Σₖ a_ki·p_kj + p_ik·a_kj: one linear equation per i ≤ j.
    system = fmpq_mat(len(pairs), len(pairs))
    for row, (i, j) in enumerate(pairs):
        for k in range(n):
            system[row, index(k, j)] += fmpq(int(a[k, i].p), int(a[k, i].q))
            system[row, index(i, k)] += fmpq(int(a[k, j].p), int(a[k, j].q))
    rhs = fmpq_mat(len(pairs), 1, [-1 if i == j else 0 for i, j in pairs])
    reason = None
    try:
        solution = system.solve(rhs)
    except ZeroDivisionError:
        reason = "two eigenvalues sum to 0, so AᵀP + PA = −I has no unique solution"
    else:
        p = [[Fraction(int(solution[index(i, j), 0].p), int(solution[index(i, j), 0].q)) for j in range(n)]
             for i in range(n)]
        if is_psd_exact(p, strict=True):
            return sympy.Matrix(n, n, lambda i, j: sympy.Rational(p[i][j].numerator, p[i][j].denominator))
        reason = "the solution P of AᵀP + PA = −I is not positive definite"
    raise GenerationFailed(
        f"the linearization at {where(request)} is not Hurwitz (eigenvalues "
        f"{eigenvalue_text(np.array(a.evalf(), dtype=float))}; {reason}): no quadratic V with "
        f"AᵀP + PA ≺ 0 exists, which '{request.kind}' needs")


def to_poly(expr: sympy.Expr, states: list[sympy.Symbol]) -> ExactPoly:
    """An exact polynomial in the states with rational coefficients.

    Raises
    ------
    ValueError
        If ``expr`` is not such a polynomial.
    """
    poly = sympy.Poly(sympy.expand(expr), *states)
    out: ExactPoly = {}
    for monomial, coeff in poly.terms():
        if not coeff.is_Rational:
            raise ValueError(f"coefficient {coeff} is not rational")
        out[tuple(monomial)] = Fraction(int(coeff.p), int(coeff.q))
    return out


def given_v(system: System, request: CertificateRequest, loop: Shifted) -> ExactPoly | None:
    """The request's ``V`` option (written in x) as an exact polynomial in z = x − x*, or None without one.

    Raises
    ------
    InputError
        When V is not a polynomial in the states with rational coefficients.
    """
    given = request.options.get("V")  # an expression: validate() refused a quoted string
    if given is None:
        return None
    v = loop.to_z(given.xreplace(system.parameter_values()))
    try:
        return to_poly(v, list(system.states))
    except (ValueError, sympy.PolynomialError):
        raise request_error(request, f"option V must be a polynomial in the states with rational "
                                     f"coefficients, not {to_kernel(v)}") from None


def polys_of(f: sympy.Matrix, states: list[sympy.Symbol], request: CertificateRequest) -> list[ExactPoly]:
    """The closed loop as exact polynomials, or an input error naming the certificate line."""
    polys = []
    for state, fi in zip(states, f, strict=True):
        try:
            polys.append(to_poly(fi, states))
        except (ValueError, sympy.PolynomialError):
            raise request_error(request, f"'{request.kind}' needs polynomial dynamics with rational "
                                         f"coefficients, but the closed loop has der {state} = "
                                         f"{to_kernel(fi)}") from None
    return polys


def require_origin_equilibrium(fpolys: list[ExactPoly]) -> None:
    """Fail unless the polynomial closed loop vanishes at the origin (no constant terms).

    Raises
    ------
    GenerationFailed
        Naming f(0): no Lyapunov certificate about the origin exists then.
    """
    offset = [next((c for m, c in fi.items() if not any(m)), Fraction(0)) for fi in fpolys]
    if any(offset):
        raise GenerationFailed("the origin is not an equilibrium of the closed loop: f(0) = "
                               f"({', '.join(str(o) for o in offset)})")


def poly_expr(poly: Polynomial, states: list[sympy.Symbol]) -> sympy.Expr:
    """A polynomial dict as a sympy expression (exact coefficients stay exact)."""
    return sympy.Add(*[sympy.Rational(c.numerator, c.denominator) * sympy.Mul(*[s**e for s, e in
                       zip(states, m, strict=True)]) for m, c in poly.items()])


def poly_string(poly: Polynomial, states: list[sympy.Symbol]) -> str:
    """A polynomial dict in the kernel's expression syntax."""
    return to_kernel(poly_expr(poly, states))


def fraction_matrix(rows: list[list[Fraction]]) -> list[list[str]]:
    """A rational matrix as certificate strings."""
    return [[str(x.numerator) if x.denominator == 1 else f"{x.numerator}/{x.denominator}" for x in row]
            for row in rows]


def gram_entry(basis: list, matrix: list[list[Fraction]]) -> dict[str, list]:
    """A ``{basis, gram}`` pair of a certificate (docs/formats.md): the monomials' exponents and the exact
    Gram matrix as strings."""
    return {"basis": [list(m) for m in basis], "gram": fraction_matrix(matrix)}


def balls_positive_definite(m: list[list[arb]], margin: float = 0.0) -> bool:
    """Whether an LDLᵀ in ball arithmetic proves every matrix in the balls positive definite.

    Every pivot must exceed ``margin`` (a small margin leaves room for the kernel's own rounding).
    """
    a = [list(row) for row in m]
    n = len(a)
    for k in range(n):
        if not a[k][k] > margin:
            return False
        for i in range(k + 1, n):
            factor = a[i][k] / a[k][k]
            for j in range(k + 1, n):
                a[i][j] -= factor * a[k][j]
    return True


def requested_region(system: System, request: CertificateRequest) -> Region:
    """The declared region a request names with ``region = "NAME"``, bounding every state (checked before
    anything runs, for every kind that takes a region).

    Raises
    ------
    InputError
        Pointing at the ``certificate`` line (no such region) or at the ``region`` line (a state unbounded).
    """
    name = request.options.get("region")
    if not isinstance(name, str) or name not in system.regions:
        declared = ", ".join(f"'{r}'" for r in system.regions) or "none is declared"
        raise request_error(request, f"'{request.kind}' needs region = \"NAME\" of a declared region "
                                     f"({declared})")
    region = system.regions[name]
    missing = [s.name for s in system.states if s.name not in region.bounds]
    if missing:
        raise InputError(f"region '{name}' must bound every state for '{request.kind}' (missing: "
                         f"{', '.join(missing)})", region.loc.file, region.loc.line, region.loc.column)
    return region
