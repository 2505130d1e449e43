"""What the Lyapunov generators share: the closed loop, the equilibrium, exact polynomials, options.

Untrusted like every generator: the kernel recomputes the closed loop and every identity itself.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Any

import sympy
from flint import arb

from certify.dsl import CertificateRequest, System, to_kernel
from certify.errors import InputError
from certify.solvers.polynomials import Polynomial

ExactPoly = dict[tuple[int, ...], Fraction]


def request_error(request: CertificateRequest, message: str) -> InputError:
    """An input error pointing at the ``certificate`` line."""
    return InputError(message, request.loc.file, request.loc.line, request.loc.column)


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


def exact_jacobian(f: sympy.Matrix, states: list[sympy.Symbol], point: dict[sympy.Symbol, sympy.Expr]
                   ) -> sympy.Matrix:
    """∂f/∂x at ``point``, every entry simplified exactly."""
    jac = f.jacobian(states).xreplace(point)
    return jac.applyfunc(lambda e: e if e.is_Rational else sympy.simplify(e))


def lyapunov_equation(a: sympy.Matrix) -> sympy.Matrix:
    """The exact solution P of AᵀP + PA = −I (unique when A is Hurwitz)."""
    n = a.rows
    symbols = sympy.symbols(f"p0:{n * (n + 1) // 2}")
    p = sympy.zeros(n, n)
    k = 0
    for i in range(n):
        for j in range(i, n):
            p[i, j] = p[j, i] = symbols[k]
            k += 1
    equations = a.T * p + p * a + sympy.eye(n)
    solution = sympy.solve([equations[i, j] for i in range(n) for j in range(i, n)], symbols, dict=True)
    if not solution:
        raise ValueError("the Lyapunov equation has no unique solution (A has eigenvalues summing to 0)")
    return p.xreplace(solution[0])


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


def polys_of(f: sympy.Matrix, states: list[sympy.Symbol], request: CertificateRequest) -> list[ExactPoly]:
    """The closed loop as exact polynomials, or an input error naming the certificate line."""
    try:
        return [to_poly(fi, states) for fi in f]
    except (ValueError, sympy.PolynomialError) as error:
        raise request_error(request, f"'{request.kind}' needs polynomial dynamics ({error})") from None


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


def option(request: CertificateRequest, name: str, default: Any) -> Any:
    """An option of the ``certificate`` line (exact sympy values become Fractions or ints)."""
    value = request.options.get(name, default)
    if isinstance(value, sympy.Rational):
        return int(value) if value.q == 1 else Fraction(int(value.p), int(value.q))
    return value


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
