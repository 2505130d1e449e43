"""Parser of the kernel expression grammar (docs/formats.md) into a small immutable AST.

Nodes: ``Num`` (integer literal), ``Name`` (parameter, state, input or ``pi``), ``Neg``, ``Sum`` and
``Prod`` (flat: ``(op, operand)`` pairs evaluated left to right, the first op ``+`` or ``*``), ``Pow`` and
``Call``. Flat sums and products keep long expressions shallow; nesting (parentheses, calls, exponents)
is limited to ``MAX_DEPTH`` so that no input can exhaust the stack.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass

from certify.kernel.errors import FormatError
from certify.kernel.numbers import STEP, charge

FUNCTIONS = frozenset({"sin", "cos", "tan", "exp", "log", "sqrt", "abs", "sign"})
CONSTANTS = frozenset({"pi"})
MAX_LENGTH, MAX_DEPTH, MAX_DIGITS, MAX_NODES = 100_000, 100, 1000, 1_000_000


@dataclass(frozen=True)
class Num:
    value: int


@dataclass(frozen=True)
class Name:
    id: str


@dataclass(frozen=True)
class Neg:
    operand: Expr


@dataclass(frozen=True)
class Sum:
    terms: tuple[tuple[str, Expr], ...]


@dataclass(frozen=True)
class Prod:
    factors: tuple[tuple[str, Expr], ...]


@dataclass(frozen=True)
class Pow:
    base: Expr
    exponent: Expr


@dataclass(frozen=True)
class Call:
    func: str
    arg: Expr


Expr = Num | Name | Neg | Sum | Prod | Pow | Call
Token = tuple[str, str, int]  # kind ("int", "name", "op", "end"), text, offset
_TOKEN = re.compile(r"[ \t\r\n]*(?:([0-9]+)|([A-Za-z_][A-Za-z0-9_]*)|(.))", re.DOTALL)


class _Parser:
    def __init__(self, text: str) -> None:
        self.tokens: list[Token] = []
        pos = 0
        while (m := _TOKEN.match(text, pos)) is not None:
            g = m.lastindex or 0
            if g == 3 and m.group(3) not in "+-*/^()":
                raise FormatError(f"unexpected character '{m.group(3)}' at column {m.start(3) + 1}")
            self.tokens.append((("int", "name", "op")[g - 1], m.group(g), m.start(g)))
            pos = m.end()
        self.tokens.append(("end", "", len(text)))
        self.i = 0

    def peek(self) -> str:
        return self.tokens[self.i][1]

    def next(self) -> Token:
        self.i += 1
        return self.tokens[self.i - 1]

    def error(self, tok: Token, what: str = "unexpected {}") -> FormatError:  # {} is the token found
        found = "end of expression" if tok[0] == "end" else f"'{tok[1]}'"
        return FormatError(f"{what.replace('{}', found)} at column {tok[2] + 1}")

    def nested(self, depth: int) -> int:
        if depth > MAX_DEPTH:
            raise self.error(self.tokens[self.i], f"expression nested deeper than {MAX_DEPTH} levels")
        return depth

    def expr(self, depth: int) -> Expr:
        terms = [("+", self.term(self.nested(depth)))]
        while self.peek() in ("+", "-"):
            terms.append((self.next()[1], self.term(depth)))
        return terms[0][1] if len(terms) == 1 else Sum(tuple(terms))

    def term(self, depth: int) -> Expr:
        factors = [("*", self.unary(depth))]
        while self.peek() in ("*", "/"):
            factors.append((self.next()[1], self.unary(depth)))
        return factors[0][1] if len(factors) == 1 else Prod(tuple(factors))

    def unary(self, depth: int) -> Expr:
        negations = 0
        while self.peek() == "-":
            self.next()
            negations += 1
        node = self.atom(depth)
        if self.peek() == "^":
            self.next()
            node = Pow(node, self.unary(self.nested(depth + 1)))
        return Neg(node) if negations % 2 else node

    def atom(self, depth: int) -> Expr:
        tok = kind, text, _ = self.next()
        if kind == "int" and len(text) > MAX_DIGITS:
            raise self.error(tok, f"integer longer than {MAX_DIGITS} digits")
        if kind == "int":
            return Num(int(text))
        if kind == "name" and self.peek() == "(":
            if text not in FUNCTIONS:
                raise self.error(tok, f"unknown function '{text}'")
            self.next()
            return Call(text, self.parenthesised(depth))
        if kind == "name" and text in FUNCTIONS:
            raise self.error(tok, f"function '{text}' needs an argument in parentheses")
        if kind == "name":
            return Name(text)
        if text == "(":
            return self.parenthesised(depth)
        raise self.error(tok)

    def parenthesised(self, depth: int) -> Expr:
        node = self.expr(depth + 1)
        if self.peek() != ")":
            raise self.error(self.tokens[self.i], "expected ')', found {}")
        self.next()
        return node


def parse_expression(text: str) -> Expr:
    """Parse one expression of the kernel grammar (``-2^2`` is ``-(2^2)``, ``2^-1`` is ``2^(-1)``).

    Raises
    ------
    FormatError
        Naming the offending token and its 1-based column, or a size limit that is exceeded.
    """
    if len(text) > MAX_LENGTH:
        raise FormatError(f"expression longer than {MAX_LENGTH} characters")
    parser = _Parser(text)
    charge(3 * STEP * len(parser.tokens))  # parsing costs about three interpreted steps a token
    node = parser.expr(0)
    if parser.tokens[parser.i][0] != "end":
        raise parser.error(parser.tokens[parser.i])
    return node


def _children(node: Expr) -> list[Expr]:
    if isinstance(node, Sum | Prod):
        return [e for _, e in (node.terms if isinstance(node, Sum) else node.factors)]
    if isinstance(node, Pow):
        return [node.base, node.exponent]
    return [node.operand] if isinstance(node, Neg) else [node.arg] if isinstance(node, Call) else []


def nodes(node: Expr) -> Iterator[Expr]:
    """Every node of an expression, in preorder."""
    stack = [node]
    while stack:
        n = stack.pop()
        yield n
        stack += reversed(_children(n))


def names(node: Expr) -> set[str]:
    """The names an expression refers to (``pi`` excluded)."""
    return {n.id for n in nodes(node) if isinstance(n, Name)} - CONSTANTS


def substitute(node: Expr, values: Mapping[str, Expr], sizes: dict[str, int] | None = None) -> Expr:
    """``node`` with every name in ``values`` replaced by its expression (shared, not copied).

    Raises FormatError when the result, read as a tree, has more than ``MAX_NODES`` nodes; its size is
    charged (every later pass reads it whole). ``sizes`` caches the node counts of ``values`` across calls.
    """
    sizes = {} if sizes is None else sizes
    total = 0
    for n in nodes(node):
        if isinstance(n, Name) and n.id in values and n.id not in sizes:
            sizes[n.id] = sum(1 for _ in nodes(values[n.id]))
        total += sizes[n.id] if isinstance(n, Name) and n.id in values else 1
        if total > MAX_NODES:
            raise FormatError(f"an expression with more than {MAX_NODES} nodes once names are substituted")
    charge(STEP * total)
    return _substitute(node, values)


def _substitute(node: Expr, values: Mapping[str, Expr]) -> Expr:
    if isinstance(node, Name):
        return values.get(node.id, node)
    return map_children(node, lambda child: _substitute(child, values))


def map_children(node: Expr, fn: Callable[[Expr], Expr]) -> Expr:
    """``node`` with ``fn`` applied to each direct child (a leaf is returned as it is)."""
    if isinstance(node, Neg):
        return Neg(fn(node.operand))
    if isinstance(node, Sum):
        return Sum(tuple((op, fn(e)) for op, e in node.terms))
    if isinstance(node, Prod):
        return Prod(tuple((op, fn(e)) for op, e in node.factors))
    if isinstance(node, Pow):
        return Pow(fn(node.base), fn(node.exponent))
    return Call(node.func, fn(node.arg)) if isinstance(node, Call) else node


def degree(node: Expr, variables: frozenset[str]) -> int:
    """Syntactic degree in ``variables``: 0 constant, 1 affine, 2 anything else (conservative)."""
    if isinstance(node, Name):
        return int(node.id in variables)
    ds = [degree(c, variables) for c in _children(node)]
    if isinstance(node, Prod):
        divides = any(d and op == "/" for d, (op, _) in zip(ds, node.factors, strict=True))
        return 2 if divides else min(sum(ds), 2)
    if isinstance(node, Sum | Neg):
        return max(ds)
    return 0 if not any(ds) else 2  # Num, and Pow or Call of constants
