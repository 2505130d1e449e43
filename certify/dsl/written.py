"""Expressions as written: the tree the canonical system is printed from, so the kernel checks the file.

sympy evaluates while it builds: ``x^2/x`` becomes ``x``, ``exp(log(x))`` becomes ``x`` and
``0*log(x)`` becomes ``0``. Each of these rewrites changes where the expression is defined, so a
canonical system printed from sympy values would let the kernel check a different system than the
file. The front end therefore builds, beside the evaluated sympy value that generators use, this
small tree of what the user wrote, and prints it in the kernel grammar (docs/formats.md).

The only rewrites are those that change neither the value nor where it is defined: ``e + 0``,
``0 + e``, ``e - 0``, ``1*e``, ``e*1``, ``e/1`` and ``e^1`` become ``e``; ``0 - e`` and ``-1*e``
become ``-e``; ``a + -b`` becomes ``a - b``; and ``0*e`` becomes ``0`` when every factor is defined
everywhere (``node.total``: numbers, names, ``+ - *``, constant non-negative integer powers and
``sin cos exp abs sign`` of such). Matrix arithmetic is spelled out entry by entry; ``det`` and
``inverse`` of a matrix that depends on states or inputs by cofactor expansion (adjugate over
determinant), ``jacobian`` by the textbook rules, and the Newton step of a ``newton`` line from
those; a ``let ... with x = a`` substitution puts the written replacements in place.

Every node carries ``size`` (its size as a tree, shared subtrees counted each time they occur:
what printing it costs) and ``total`` (defined for every real value of its names). Build nodes with
the functions below, which fold the neutral elements and keep both up to date. A matrix is a tuple
of rows, each a tuple of nodes; a vector is n×1.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from fractions import Fraction
from typing import TypeAlias

import sympy

from certify.dsl.printer import ADD, ATOM, MUL, POW, UNARY, printed

#: A written expression (scalar) is at most this many nodes; the kernel reads at most 100 000
#: characters per expression and every node prints at least one.
MAX_NODES = 100_000
#: ``det`` and ``inverse`` of a matrix depending on states or inputs are written out by cofactor
#: expansion, so up to this size (720 products of 6 entries at 6×6).
MAX_EXPANDED = 6

_TOTAL_FUNCTIONS = frozenset({"sin", "cos", "exp", "abs", "sign"})
_FLIP = {"+": "-", "-": "+"}


class TooLarge(Exception):
    """A written expression would exceed :data:`MAX_NODES` nodes."""


@dataclass(frozen=True, eq=False)
class Num:
    """A non-negative rational literal (``0.5`` is 1/2)."""

    value: Fraction
    size: int = 1
    total: bool = True


@dataclass(frozen=True, eq=False)
class Name:
    """A parameter, state, input or ``pi``."""

    id: str
    size: int = 1
    total: bool = True


@dataclass(frozen=True, eq=False)
class Neg:
    arg: Node
    size: int
    total: bool


@dataclass(frozen=True, eq=False)
class Sum:
    """``first op1 t1 op2 t2 ...`` with ops ``+`` and ``-``, left to right."""

    first: Node
    rest: tuple[tuple[str, Node], ...]
    size: int
    total: bool


@dataclass(frozen=True, eq=False)
class Product:
    """``first op1 f1 op2 f2 ...`` with ops ``*`` and ``/``, left to right."""

    first: Node
    rest: tuple[tuple[str, Node], ...]
    size: int
    total: bool


@dataclass(frozen=True, eq=False)
class Pow:
    base: Node
    exp: Node
    size: int
    total: bool


@dataclass(frozen=True, eq=False)
class Call:
    fn: str
    arg: Node
    size: int
    total: bool


@dataclass(frozen=True, eq=False)
class Const:
    """A value free of states and inputs that sympy computed (``det`` or ``inverse`` of a constant
    matrix): no state-dependent domain can be lost in it."""

    value: sympy.Expr
    size: int = 1
    total: bool = False


Node: TypeAlias = "Num | Name | Neg | Sum | Product | Pow | Call | Const"
Matrix: TypeAlias = "tuple[tuple[Node, ...], ...]"
Value: TypeAlias = "Node | Matrix"

ZERO, ONE = Num(Fraction(0)), Num(Fraction(1))


def _sized(size: int) -> int:
    if size > MAX_NODES:
        raise TooLarge(f"more than {MAX_NODES} nodes")
    return size


def _is(node: Node, value: int) -> bool:
    return isinstance(node, Num) and node.value == value


def is_matrix(value: Value) -> bool:
    return isinstance(value, tuple)


# ----------------------------------------------------------------- scalar constructors


def number(value: Fraction) -> Node:
    """A rational constant; a negative one is written ``-(p/q)``."""
    return Num(value) if value >= 0 else Neg(Num(-value), 2, True)


def constant(value: sympy.Expr) -> Node:
    """A value free of states and inputs that sympy computed: a rational as a number, else :class:`Const`."""
    if isinstance(value, sympy.Rational):
        return number(Fraction(int(value.p), int(value.q)))
    return Const(value)


def neg(arg: Node) -> Node:
    """``-arg`` (``-0`` is ``0``)."""
    return ZERO if _is(arg, 0) else Neg(arg, _sized(arg.size + 1), arg.total)


def add(first: Node, rest: Iterable[tuple[str, Node]]) -> Node:
    """``first ± ...``, dropping terms that are the literal 0; ``+ -t`` is written ``- t``."""
    terms = [(_FLIP[op], t.arg) if isinstance(t, Neg) else (op, t) for op, t in rest if not _is(t, 0)]
    if _is(first, 0) and terms:
        op, head = terms.pop(0)
        first = head if op == "+" else neg(head)
    if not terms:
        return first
    size = first.size + sum(t.size for _, t in terms) + 1
    return Sum(first, tuple(terms), _sized(size), first.total and all(t.total for _, t in terms))


def mul(first: Node, rest: Iterable[tuple[str, Node]]) -> Node:
    """``first */ ...``, dropping factors 1 and folding ``0*e`` when every factor is total."""
    factors = [(op, f) for op, f in rest if not _is(f, 1)]
    if factors and factors[0][0] == "*" and (_is(first, 1) or isinstance(first, Neg) and _is(first.arg, 1)):
        rest_product = mul(factors[0][1], factors[1:])
        return rest_product if _is(first, 1) else neg(rest_product)
    if not factors:
        return first
    everywhere = first.total and all(op == "*" and f.total for op, f in factors)
    if everywhere and (_is(first, 0) or any(_is(f, 0) for _, f in factors)):
        return ZERO
    size = first.size + sum(f.size for _, f in factors) + 1
    return Product(first, tuple(factors), _sized(size), everywhere)


def power(base: Node, exp: Node) -> Node:
    """``base^exp`` (``e^1`` is ``e``)."""
    if _is(exp, 1):
        return base
    everywhere = base.total and isinstance(exp, Num) and exp.value.denominator == 1
    return Pow(base, exp, _sized(base.size + exp.size + 1), everywhere)


def call(fn: str, arg: Node) -> Node:
    """``fn(arg)`` for a kernel function name."""
    return Call(fn, arg, _sized(arg.size + 1), fn in _TOTAL_FUNCTIONS and arg.total)


# ----------------------------------------------------------------- matrices


def column(entries: Iterable[Node]) -> Matrix:
    return tuple((e,) for e in entries)


def entries(value: Value) -> list[Node]:
    """The entries of a vector (or a scalar, as one entry), in order."""
    return [row[0] for row in value] if is_matrix(value) else [value]


def entrywise(fn: Callable[..., Node], *matrices: Matrix) -> Matrix:
    """Apply ``fn`` to corresponding entries of matrices of one shape."""
    rows = zip(*matrices, strict=True)
    return tuple(tuple(fn(*cells) for cells in zip(*row, strict=True)) for row in rows)


def transpose(m: Matrix) -> Matrix:
    return tuple(zip(*m, strict=True))


def times(left: Value, right: Value) -> Value:
    """``left * right``: matrix product (a 1×1 result is a scalar) or scaling."""
    if is_matrix(left) and is_matrix(right):
        product = tuple(tuple(_dot(row, col) for col in transpose(right)) for row in left)
        return product[0][0] if len(product) == 1 and len(product[0]) == 1 else product
    if is_matrix(left):
        return entrywise(lambda e: mul(e, [("*", right)]), left)
    if is_matrix(right):
        return entrywise(lambda e: mul(left, [("*", e)]), right)
    return mul(left, [("*", right)])


def over(left: Value, right: Node) -> Value:
    """``left / right`` for a scalar ``right``."""
    if is_matrix(left):
        return entrywise(lambda e: mul(e, [("/", right)]), left)
    return mul(left, [("/", right)])


def _dot(row: Iterable[Node], col: Iterable[Node]) -> Node:
    terms = [mul(a, [("*", b)]) for a, b in zip(row, col, strict=True)]
    return add(terms[0], [("+", t) for t in terms[1:]])


def _minor(m: Matrix, i: int, j: int) -> Matrix:
    return tuple(row[:j] + row[j + 1:] for k, row in enumerate(m) if k != i)


def det(m: Matrix) -> Node:
    """Laplace expansion along the first row, skipping literal zeros (no division is introduced)."""
    if not m:
        return ONE
    terms = [(j, mul(a, [("*", det(_minor(m, 0, j)))])) for j, a in enumerate(m[0]) if not _is(a, 0)]
    if not terms:
        return ZERO
    (j0, head), rest = terms[0], terms[1:]
    return add(head if j0 % 2 == 0 else neg(head), [("+" if j % 2 == 0 else "-", t) for j, t in rest])


def _cofactor(m: Matrix, i: int, j: int) -> Node:
    minor = det(_minor(m, i, j))
    return minor if (i + j) % 2 == 0 else neg(minor)


def inverse(m: Matrix) -> Matrix:
    """The adjugate over the determinant: defined exactly where det(m) ≠ 0 and the entries are."""
    d = det(m)
    n = len(m)
    return tuple(tuple(mul(_cofactor(m, j, i), [("/", d)]) for j in range(n)) for i in range(n))


def newton_step(residual: Value, states: list[str]) -> Matrix:
    """The Newton step −(∂h/∂z)⁻¹ h for the residual h (a scalar or a vector) and the names z.

    Entry i is ``-(Σ_j adj(J)_ij h_j)/det(J)`` with J = ∂h/∂z by :func:`derivative` and the adjugate
    and determinant by cofactors, as :func:`inverse`: defined exactly where h is and det(J) ≠ 0.
    """
    h = entries(residual)
    jac = tuple(tuple(derivative(e, z) for z in states) for e in h)
    d = det(jac)
    step = []
    for i in range(len(h)):
        terms = [mul(_cofactor(jac, j, i), [("*", e)]) for j, e in enumerate(h)]
        step.append(mul(neg(add(terms[0], [("+", t) for t in terms[1:]])), [("/", d)]))
    return column(step)


# ----------------------------------------------------------------- substitution


def substitute(value: Value, by: dict[str, Node], values: dict[sympy.Symbol, sympy.Expr]) -> Value:
    """``value`` with each name of ``by`` replaced by its node, all at once.

    The nodes are rebuilt with the constructors above, so the result is what writing the replacements
    in place gives. A :class:`Const` holding a replaced parameter is recomputed from the replacements'
    sympy ``values``; a replacement there that is not defined everywhere is kept beside it as ``+ 0*r``,
    so the result is defined exactly where the written replacements are.
    """
    replace = _Substitution(by, values).of
    return tuple(tuple(replace(e) for e in row) for row in value) if is_matrix(value) else replace(value)


class _Substitution:
    """The replacement of names by nodes, with a memo by node identity (shared subtrees are rebuilt once)."""

    def __init__(self, by: dict[str, Node], values: dict[sympy.Symbol, sympy.Expr]) -> None:
        self.by = by
        self.values = values
        self.done: dict[int, Node] = {}

    def of(self, node: Node) -> Node:
        key = id(node)
        if key not in self.done:
            self.done[key] = self.rule(node)
        return self.done[key]

    def rule(self, node: Node) -> Node:
        if isinstance(node, Name):
            return self.by.get(node.id, node)
        if isinstance(node, Const):
            used = sorted(names(node) & self.by.keys())
            if not used:
                return node
            partial = [("+", mul(ZERO, [("*", self.by[n])])) for n in used if not self.by[n].total]
            return add(constant(node.value.xreplace(self.values)), partial)
        if isinstance(node, Neg):
            return neg(self.of(node.arg))
        if isinstance(node, Sum):
            return add(self.of(node.first), [(op, self.of(t)) for op, t in node.rest])
        if isinstance(node, Product):
            return mul(self.of(node.first), [(op, self.of(f)) for op, f in node.rest])
        if isinstance(node, Pow):
            return power(self.of(node.base), self.of(node.exp))
        if isinstance(node, Call):
            return call(node.fn, self.of(node.arg))
        return node


# ----------------------------------------------------------------- derivatives


def derivative(node: Node, var: str) -> Node:
    """∂node/∂var by the textbook rules, keeping where the written form is defined.

    A subexpression free of ``var`` has derivative ``0*e``, which folds to ``0`` only when ``e`` is
    defined everywhere; every other rule keeps the factors it differentiates around, so the result is
    never defined where ``node`` is not.
    """
    return _Derivative(var).of(node)


class _Derivative:
    """∂/∂var with memos by node identity, so shared subtrees (inlined lets) are visited once."""

    def __init__(self, var: str) -> None:
        self.var = var
        self.done: dict[int, Node] = {}
        self.mentioned: dict[int, bool] = {}

    def mentions(self, node: Node) -> bool:
        key = id(node)
        if key not in self.mentioned:
            if isinstance(node, Name | Const):
                self.mentioned[key] = self.var in names(node)
            else:
                self.mentioned[key] = any(self.mentions(child) for child in _children(node))
        return self.mentioned[key]

    def of(self, node: Node) -> Node:
        key = id(node)
        if key not in self.done:
            self.done[key] = self.rule(node) if self.mentions(node) else mul(ZERO, [("*", node)])
        return self.done[key]

    def rule(self, node: Node) -> Node:
        if isinstance(node, Name):
            return ONE
        if isinstance(node, Const):
            return constant(sympy.diff(node.value, sympy.Symbol(self.var, real=True)))
        if isinstance(node, Neg):
            return neg(self.of(node.arg))
        if isinstance(node, Sum):
            return add(self.of(node.first), [(op, self.of(t)) for op, t in node.rest])
        if isinstance(node, Product):
            return self.product(node)
        if isinstance(node, Pow):
            return self.power(node)
        return mul(_outer_derivative(node), [("*", self.of(node.arg))])

    def product(self, node: Product) -> Node:
        """Σ (the product with f replaced by f') over factors f, − Σ product·g'/g over divisors g;
        factors free of ``var`` give no term (the other terms keep them)."""
        factors = [("*", node.first), *node.rest]
        terms: list[tuple[str, Node]] = []
        for i, (op, factor) in enumerate(factors):
            if not self.mentions(factor):
                continue
            if op == "*":
                replaced = [(o, self.of(f) if k == i else f) for k, (o, f) in enumerate(factors)]
                terms.append(("+", mul(replaced[0][1], replaced[1:])))
            else:
                terms.append(("-", mul(node, [("*", self.of(factor)), ("/", factor)])))
        first = terms[0][1] if terms[0][0] == "+" else neg(terms[0][1])
        return add(first, terms[1:])

    def power(self, node: Pow) -> Node:
        """e*b^(e - 1)*b' for e free of ``var``, else b^e*(e'*log(b) + e*b'/b)."""
        base, exp = node.base, node.exp
        if not self.mentions(exp):
            lowered = number(exp.value - 1) if isinstance(exp, Num) else add(exp, [("-", ONE)])
            return mul(exp, [("*", power(base, lowered)), ("*", self.of(base))])
        log_term = mul(self.of(exp), [("*", call("log", base))])
        return mul(node, [("*", add(log_term, [("+", mul(exp, [("*", self.of(base)), ("/", base)]))]))])


def _outer_derivative(node: Call) -> Node:
    """f'(a) for ``f(a)``: the factor the chain rule multiplies by a'."""
    a, two = node.arg, Num(Fraction(2))
    rules: dict[str, Callable[[], Node]] = {
        "sin": lambda: call("cos", a),
        "cos": lambda: neg(call("sin", a)),
        "tan": lambda: add(ONE, [("+", power(node, two))]),
        "exp": lambda: node,
        "log": lambda: add(mul(ONE, [("/", a)]), [("+", mul(ZERO, [("*", node)]))]),  # keeps a > 0
        "sqrt": lambda: mul(ONE, [("/", mul(two, [("*", node)]))]),
        "abs": lambda: call("sign", a),
        "sign": lambda: mul(ZERO, [("*", node)]),
    }
    return rules[node.fn]()


def _children(node: Node) -> list[Node]:
    if isinstance(node, Neg | Call):
        return [node.arg]
    if isinstance(node, Pow):
        return [node.base, node.exp]
    if isinstance(node, Sum | Product):
        return [node.first, *(n for _, n in node.rest)]
    return []


def names(value: Value) -> set[str]:
    """Every name in a written scalar or matrix (each shared node visited once)."""
    seen: set[int] = set()
    found: set[str] = set()
    stack: list[Node] = [e for row in value for e in row] if is_matrix(value) else [value]
    while stack:
        node = stack.pop()
        if id(node) in seen:
            continue
        seen.add(id(node))
        if isinstance(node, Name):
            found.add(node.id)
        elif isinstance(node, Const):
            found.update(s.name for s in node.value.free_symbols)
        stack += _children(node)
    return found


# ----------------------------------------------------------------- printing


def to_text(node: Node) -> str:
    """Print ``node`` in the kernel grammar, parenthesised only where precedence needs it."""
    return _print(node)[0]


def _at(node: Node, level: int) -> str:
    text, own = _print(node)
    return text if own >= level else f"({text})"


def _print(node: Node) -> tuple[str, int]:
    if isinstance(node, Num):
        value = node.value
        return (str(value.numerator), ATOM) if value.denominator == 1 else (str(value), MUL)
    if isinstance(node, Name):
        return node.id, ATOM
    if isinstance(node, Neg):
        return "-" + _at(node.arg, UNARY), UNARY
    if isinstance(node, Sum):
        return _at(node.first, ADD) + "".join(f" {op} {_at(t, MUL)}" for op, t in node.rest), ADD
    if isinstance(node, Product):
        return _at(node.first, MUL) + "".join(op + _at(f, UNARY) for op, f in node.rest), MUL
    if isinstance(node, Pow):
        return f"{_at(node.base, ATOM)}^{_at(node.exp, UNARY)}", POW
    if isinstance(node, Call):
        return f"{node.fn}({to_text(node.arg)})", ATOM
    return printed(node.value)
