"""The values of system-file expressions: what they are, which names and functions they may use, and
the pure predicates the builders share.

Values are sympy scalars or ``ImmutableMatrix`` (vectors are n×1). A matrix product whose result is
1×1 is a scalar, so ``transpose(x)*P*x`` is a quadratic form.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeAlias

import sympy
from lark import Token, Tree

Value: TypeAlias = "sympy.Expr | sympy.ImmutableMatrix"
Node: TypeAlias = "Tree | Token"

SCALAR_FUNCTIONS: dict[str, Callable[[sympy.Expr], sympy.Expr]] = {
    "sin": sympy.sin, "cos": sympy.cos, "tan": sympy.tan, "exp": sympy.exp, "log": sympy.log,
    "sqrt": sympy.sqrt, "abs": sympy.Abs, "sign": sympy.sign,
}
MATRIX_FUNCTIONS = ("transpose", "inverse", "jacobian", "det", "identity", "zeros", "diag")
CONSTANTS: dict[str, sympy.Expr] = {"pi": sympy.pi}

# Which kinds of names each kind of expression may use.
PARAMETERS_ONLY = frozenset({"parameter"})
STATE_FEEDBACK = frozenset({"parameter", "state"})
ANY_VARIABLE = frozenset({"parameter", "state", "input"})
#: A certificate's options may also use the variables (names without dynamics, ``variable x``).
OPTION_NAMES = ANY_VARIABLE | {"variable"}

_NOT_FINITE = (sympy.zoo, sympy.nan, sympy.oo, -sympy.oo)
#: Points at which an expression is evaluated to show that it is not identically 0.
_PROBES = 5
#: How messages name a name of each kind.
ARTICLE = {"parameter": "a parameter", "state": "a state", "input": "an input", "let": "a let",
           "variable": "a variable",
           "output": "an output", "perturbation": "the perturbation"}


def shape_of(value: Value) -> str:
    """Describe a value's shape for messages: ``a scalar``, ``a vector of length 3``, ``a 2x2 matrix``."""
    if not isinstance(value, sympy.MatrixBase):
        return "a scalar"
    if value.cols == 1:
        return f"a vector of length {value.rows}"
    return f"a {value.rows}x{value.cols} matrix"


def is_matrix(value: Value) -> bool:
    """Whether ``value`` is a matrix (or a vector), not a scalar."""
    return isinstance(value, sympy.MatrixBase)


def is_finite(value: Value) -> bool:
    """Whether ``value`` has no infinite or undefined part."""
    return not value.has(*_NOT_FINITE)


def bit_bound(expr: sympy.Basic, leaves: dict[sympy.Symbol, int], values: dict[sympy.Symbol, sympy.Expr],
              memo: dict[sympy.Basic, int]) -> int:
    """An upper bound on the bits of the numbers sympy may build when it evaluates ``expr`` with each
    symbol of ``leaves`` standing for numbers of that many bits (others: 1), exponents at ``values``.

    A product adds its factors' bits, a sum adds one bit per doubling of its terms, and an integer power
    multiplies its base's bits by the exponent: ``(2*x)^(10^9)`` is 2·10⁹ bits, however small its tree.
    """
    if expr in memo:
        return memo[expr]
    if isinstance(expr, sympy.MatrixBase):
        bits = max((bit_bound(e, leaves, values, memo) for e in expr), default=1)
    elif isinstance(expr, sympy.Rational):
        bits = max(int(expr.p).bit_length(), int(expr.q).bit_length(), 1)
    elif isinstance(expr, sympy.Symbol):
        bits = leaves.get(expr, 1)
    elif isinstance(expr, sympy.Pow):
        base, exponent = (bit_bound(a, leaves, values, memo) for a in expr.args)
        bits = power_bit_bound(base, expr.exp.xreplace(values)) + exponent
    elif isinstance(expr, sympy.Add):
        bits = max(bit_bound(a, leaves, values, memo) for a in expr.args) + len(expr.args).bit_length()
    else:  # products, functions, matrices: the sum of the parts (1 for a constant such as pi)
        bits = max(1, sum(bit_bound(a, leaves, values, memo) for a in expr.args))
    memo[expr] = bits
    return bits


def power_bit_bound(base: int, exponent: sympy.Expr) -> int:
    """:func:`bit_bound` of a power of a base of ``base`` bits: times the exponent's numerator when it is a
    rational number (sympy raises the base's numbers to it), else the base's."""
    return base * max(abs(int(exponent.p)), 1) if isinstance(exponent, sympy.Rational) else base


def vanishes(expr: sympy.Expr) -> bool:
    """Whether ``expr`` (free of parameters) is identically 0.

    It is not when it has a clearly non-zero value (30 digits) at one of a few fixed probe points; when
    it has none, sympy's ``simplify`` decides.
    """
    if expr == 0:
        return True
    free = sorted(expr.free_symbols, key=lambda s: s.name)
    for k in range(_PROBES):
        point = {s: sympy.Rational(3 + 7 * i + 11 * k, 13 + 5 * k) for i, s in enumerate(free)}
        value = sympy.N(expr, 30, subs=point)
        if value.is_Number and value.is_finite and value.is_real and abs(value) > 1e-15:
            return False
    return sympy.simplify(expr) == 0
