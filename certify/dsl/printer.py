"""Print sympy expressions in the kernel's expression grammar (docs/formats.md, "Expressions").

The output uses only integers, names, ``pi``, the functions ``sin cos tan exp log sqrt abs sign``,
``+ - * / ^`` and parentheses. Add and Mul arguments are sorted with sympy's ``default_sort_key``
so the same expression prints the same way in every run; re-parsing the output (by the DSL or the
kernel) gives back the same expression.
"""

from __future__ import annotations

import re

import sympy
from sympy.core.sorting import default_sort_key

from certify.kernel import expr as ke

#: Precedence levels of printed forms: a form may stand where its level is at least the level needed.
ADD, MUL, UNARY, POW, ATOM = range(1, 6)

_FUNCTIONS: dict[type, str] = {
    sympy.sin: "sin", sympy.cos: "cos", sympy.tan: "tan", sympy.exp: "exp",
    sympy.log: "log", sympy.Abs: "abs", sympy.sign: "sign",
}
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_HALF = sympy.Rational(1, 2)


def to_kernel(expr: sympy.Basic) -> str:
    """Print ``expr`` in the kernel grammar.

    Parameters
    ----------
    expr : sympy.Expr
        An exact scalar expression.

    Returns
    -------
    str
        The expression, e.g. ``-3*x/4 + sqrt(g)``.

    Raises
    ------
    ValueError
        For anything the grammar cannot express: floats, complex numbers, infinities, matrices,
        unknown functions or constants, symbol names that are not grammar names.
    """
    return printed(expr)[0]


def _at(expr: sympy.Basic, level: int) -> str:
    """Print ``expr`` where a form of at least ``level`` is needed, parenthesising if necessary."""
    text, own = printed(expr)
    return text if own >= level else f"({text})"


def printed(expr: sympy.Basic) -> tuple[str, int]:
    """``expr`` in the kernel grammar (as :func:`to_kernel`) and the precedence level of that form."""
    if isinstance(expr, sympy.Integer):
        return str(expr), ATOM if expr >= 0 else UNARY
    if isinstance(expr, sympy.Rational):
        return f"{expr.p}/{expr.q}", MUL
    if expr is sympy.pi:
        return "pi", ATOM
    if expr is sympy.E:
        return "exp(1)", ATOM
    if isinstance(expr, sympy.Symbol):
        if not _NAME.match(expr.name):
            raise ValueError(f"cannot print symbol name {expr.name!r}")
        return expr.name, ATOM
    if isinstance(expr, sympy.Add):
        return _print_add(expr), ADD
    if isinstance(expr, sympy.Mul):
        return _print_mul(expr)
    if isinstance(expr, sympy.Pow):
        return _print_pow(expr)
    name = _FUNCTIONS.get(type(expr))
    if name is not None and len(expr.args) == 1:
        return f"{name}({printed(expr.args[0])[0]})", ATOM
    raise ValueError(f"cannot print {type(expr).__name__} {expr} in the kernel grammar")


def _print_add(expr: sympy.Add) -> str:
    """Terms in ``default_sort_key`` order, a negative term written as ``- t``."""
    parts: list[str] = []
    for k, term in enumerate(sorted(expr.args, key=default_sort_key)):
        if k and term.could_extract_minus_sign():
            parts.append(f"- {_at(-term, MUL)}")
        elif k:
            parts.append(f"+ {_at(term, MUL)}")
        else:
            parts.append(_at(term, MUL) if not term.could_extract_minus_sign() else printed(term)[0])
    return " ".join(parts)


def _print_mul(expr: sympy.Mul) -> tuple[str, int]:
    """``[-]num1*num2/den`` with the rational coefficient split between numerator and denominator."""
    coeff, rest = expr.as_coeff_Mul()
    if not isinstance(coeff, sympy.Rational):
        raise ValueError(f"cannot print the coefficient {coeff} in the kernel grammar")
    numer: list[sympy.Basic] = []
    denom: list[sympy.Basic] = []
    for factor in sympy.Mul.make_args(rest):
        base, power = factor.as_base_exp() if isinstance(factor, sympy.Pow) else (factor, sympy.S.One)
        if isinstance(power, sympy.Rational) and power < 0:
            denom.append(_power(base, -power))
        else:
            numer.append(factor)
    numer.sort(key=default_sort_key)
    denom.sort(key=default_sort_key)
    p, q = abs(coeff.p), coeff.q
    num_parts = ([str(p)] if p != 1 or not numer else []) + [_at(f, UNARY) for f in numer]
    if q != 1:
        denom.insert(0, sympy.Integer(q))
    text = "*".join(num_parts)
    if len(denom) == 1:
        text += "/" + _at(denom[0], UNARY)
    elif denom:
        text += "/(" + "*".join(_at(f, UNARY) for f in denom) + ")"
    if coeff < 0:
        return "-" + text, UNARY if len(num_parts) == 1 and not denom else MUL
    return text, MUL


def _print_pow(expr: sympy.Pow) -> tuple[str, int]:
    """``sqrt(b)``, ``1/b^k`` for negative rational exponents, else ``b^e`` (right-associative)."""
    base, power = expr.args
    if power == _HALF:
        return f"sqrt({printed(base)[0]})", ATOM
    if isinstance(power, sympy.Rational) and power < 0:
        return "1/" + _at(_power(base, -power), UNARY), MUL
    return f"{_at(base, ATOM)}^{_at(power, UNARY)}", POW


def _power(base: sympy.Basic, power: sympy.Rational) -> sympy.Basic:
    """``base^power`` for a positive rational power, unevaluated so that printing keeps its shape."""
    return base if power == 1 else sympy.Pow(base, power, evaluate=False)


def from_kernel(text: str, symbols: dict[str, sympy.Symbol]) -> sympy.Expr:
    """The sympy expression of a kernel expression text (the inverse of :func:`to_kernel`), read by the
    kernel's own parser (:func:`certify.kernel.expr.parse_expression`), never by ``sympify``.

    Parameters
    ----------
    text : str
        An expression of the kernel grammar.
    symbols : dict
        Name to symbol for every name in ``text`` but ``pi``.

    Raises
    ------
    ValueError
        For a name ``symbols`` does not give (the kernel's FormatError for a malformed text).
    """
    functions = {"sin": sympy.sin, "cos": sympy.cos, "tan": sympy.tan, "exp": sympy.exp, "log": sympy.log,
                 "sqrt": sympy.sqrt, "abs": sympy.Abs, "sign": sympy.sign}

    def convert(node: ke.Expr) -> sympy.Expr:
        if isinstance(node, ke.Num):
            return sympy.Integer(node.value)
        if isinstance(node, ke.Name):
            if node.id == "pi":
                return sympy.pi
            if node.id not in symbols:
                raise ValueError(f"from_kernel: unknown name {node.id!r} in {text[:60]!r}")
            return symbols[node.id]
        if isinstance(node, ke.Neg):
            return -convert(node.operand)
        if isinstance(node, ke.Sum):
            return sympy.Add(*(convert(t) if op == "+" else -convert(t) for op, t in node.terms))
        if isinstance(node, ke.Prod):
            return sympy.Mul(*(convert(f) if op == "*" else 1 / convert(f) for op, f in node.factors))
        if isinstance(node, ke.Pow):
            return sympy.Pow(convert(node.base), convert(node.exponent))
        return functions[node.func](convert(node.arg))

    return convert(ke.parse_expression(text))
