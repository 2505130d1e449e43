"""Read expression nodes a second time, into the tree of what the user wrote (:mod:`certify.dsl.written`).

sympy evaluates as it builds (``x^2/x`` is ``x``), which is fine for generators but not for the
canonical system: every expression that goes into it is read again by :class:`Writer`, and that is what
the kernel checks.
"""

from __future__ import annotations

from collections.abc import Callable
from fractions import Fraction
from typing import NoReturn, Protocol

import sympy
from lark import Tree

from certify.dsl import written
from certify.dsl.model import Location
from certify.dsl.values import ANY_VARIABLE, SCALAR_FUNCTIONS, Node, Value, is_matrix
from certify.kernel.errors import FormatError
from certify.kernel.expr import MAX_LENGTH, parse_expression


class Checker(Protocol):
    """What a :class:`Writer` asks of the builder that checked the expressions it writes
    (:class:`~certify.dsl.expressions.ExpressionBuilder`)."""

    names: dict[str, tuple[str, Location]]
    let_nodes: dict[str, Node]

    def fail(self, message: str, node: Node | Location) -> NoReturn: ...

    def expression(self, node: Node, where: str, scope: frozenset[str]) -> Value: ...

    def integer(self, value: Value, node: Node, what: str) -> int: ...


class Writer:
    """Read expression nodes a second time, into the tree of what the user wrote.

    Runs after the builder has checked a statement, so names, shapes and indices are known to
    be valid. It asks the builder for constant integers (indices, sizes), for the sympy value of
    ``det``/``inverse`` of a matrix free of states and inputs, and for ``let`` definitions, which it
    writes on first use.
    """

    def __init__(self, builder: Checker) -> None:
        self.builder = builder
        self.lets: dict[str, written.Value] = {}

    def text(self, node: Node, where: str) -> str:
        """The kernel-grammar text of a scalar expression, as written."""
        return self.texts(node, where)[0]

    def texts(self, node: Node, where: str,
              then: Callable[[written.Value], written.Value] | None = None) -> list[str]:
        """The kernel-grammar texts of a scalar (one) or of a vector's entries, as written (and passed
        through ``then``, if given: the Newton step of a residual).

        Each text is read back by the kernel's parser, so a canonical system the front end accepts
        is one the kernel can read.
        """
        try:
            value = self.visit(node)
            if then is not None:
                value = then(value)
        except written.TooLarge as exc:
            self.builder.fail(f"{where} is too large once written out ({exc}): the kernel reads at most "
                              f"{MAX_LENGTH} characters an expression", node)
        texts = []
        for entry in written.entries(value):
            text = written.to_text(entry)
            try:
                parse_expression(text)
            except FormatError as exc:
                self.builder.fail(f"the kernel cannot read {where} as written: {exc}", node)
            texts.append(text)
        return texts

    def visit(self, node: Tree) -> written.Value:
        return getattr(self, node.data)(node)

    def constant_integer(self, node: Node, what: str) -> int:
        builder = self.builder
        return builder.integer(builder.expression(node, what, ANY_VARIABLE), node, what)

    def number(self, tree: Tree) -> written.Value:
        return written.number(Fraction(str(tree.children[0])))

    def name(self, tree: Tree) -> written.Value:
        name = str(tree.children[0])
        if name in self.builder.let_nodes:
            if name not in self.lets:
                self.lets[name] = self.visit(self.builder.let_nodes[name])
            return self.lets[name]
        return written.Name(name)

    def substitution(self, tree: Tree, values: dict[sympy.Symbol, sympy.Expr] | None = None) -> written.Value:
        """The written expression with the written replacements in place (:func:`written.substitute`);
        ``values`` are the replacements' sympy values, when the builder has them."""
        node, assignments = tree.children
        pairs = [(str(a.children[0]), a.children[1]) for a in assignments.children]
        by = {name: self.visit(replacement) for name, replacement in pairs}
        if values is None:
            values = {sympy.Symbol(name, real=True): self.builder.expression(replacement, "", ANY_VARIABLE)
                      for name, replacement in pairs}
        return written.substitute(self.visit(node), by, values)

    def sum(self, tree: Tree) -> written.Value:
        first, *rest = [self.visit(child) for child in tree.children[::2]]
        operators = [str(op) for op in tree.children[1::2]]
        if not written.is_matrix(first):
            return written.add(first, zip(operators, rest, strict=True))
        for op, value in zip(operators, rest, strict=True):
            first = written.entrywise(lambda a, b, op=op: written.add(a, [(op, b)]), first, value)
        return first

    def product(self, tree: Tree) -> written.Value:
        operands = [self.visit(child) for child in tree.children[::2]]
        operators = [str(op) for op in tree.children[1::2]]
        if not any(written.is_matrix(v) for v in operands):
            return written.mul(operands[0], zip(operators, operands[1:], strict=True))
        result = operands[0]
        for op, value in zip(operators, operands[1:], strict=True):
            result = written.times(result, value) if op == "*" else written.over(result, value)
        return result

    def neg(self, tree: Tree) -> written.Value:
        value = self.visit(tree.children[1])
        return written.entrywise(written.neg, value) if written.is_matrix(value) else written.neg(value)

    def power(self, tree: Tree) -> written.Value:
        base, _, exponent = tree.children
        return written.power(self.visit(base), self.visit(exponent))

    def index(self, tree: Tree) -> written.Value:
        target_node, args = tree.children
        target = self.visit(target_node)
        idx = [self.constant_integer(n, "an index") for n in args.children]
        if len(idx) == 2:
            return target[idx[0]][idx[1]]
        if len(target[0]) == 1:
            return target[idx[0]][0]
        return written.column(target[idx[0]])

    def brackets(self, tree: Tree) -> written.Value:
        values = [self.visit(n) for n in tree.children[0].children]
        if not written.is_matrix(values[0]):
            return written.column(values)
        return tuple(tuple(written.entries(v)) for v in values)

    def call(self, tree: Tree) -> written.Value:
        token, args = tree.children
        name = str(token)
        if name in SCALAR_FUNCTIONS:
            return written.call(name, self.visit(args.children[0]))
        return getattr(self, f"fn_{name}")(tree, list(args.children))

    def fn_transpose(self, tree: Tree, nodes: list[Node]) -> written.Value:
        return written.transpose(self.visit(nodes[0]))

    def fn_det(self, tree: Tree, nodes: list[Node]) -> written.Value:
        return self.expanded(tree, nodes[0], written.det)

    def fn_inverse(self, tree: Tree, nodes: list[Node]) -> written.Value:
        return self.expanded(tree, nodes[0], written.inverse)

    def expanded(self, tree: Tree, node: Node,
                 expand: Callable[[written.Matrix], written.Value]) -> written.Value:
        """``det``/``inverse``: by cofactors when the matrix depends on states or inputs (so no factor
        of the determinant is cancelled), else the exact value sympy computes."""
        matrix = self.visit(node)
        kinds = {self.builder.names.get(n, ("parameter",))[0] for n in written.names(matrix)}
        if kinds & {"state", "input"}:
            n, most = len(matrix), written.MAX_EXPANDED
            if n > most:
                self.builder.fail(f"det and inverse of a matrix that depends on states or inputs are written "
                                  f"out by cofactors, so up to {most}x{most}, not {n}x{n}", node)
            return expand(matrix)
        value = self.builder.expression(tree, "this matrix function", ANY_VARIABLE)
        if not is_matrix(value):
            return written.constant(value)
        return tuple(tuple(written.constant(e) for e in value.row(i)) for i in range(value.rows))

    def fn_identity(self, tree: Tree, nodes: list[Node]) -> written.Value:
        n = self.constant_integer(nodes[0], "the size")
        return tuple(tuple(written.ONE if i == j else written.ZERO for j in range(n)) for i in range(n))

    def fn_zeros(self, tree: Tree, nodes: list[Node]) -> written.Value:
        rows = self.constant_integer(nodes[0], "the number of rows")
        cols = self.constant_integer(nodes[1], "the number of columns")
        return tuple(tuple(written.ZERO for _ in range(cols)) for _ in range(rows))

    def fn_diag(self, tree: Tree, nodes: list[Node]) -> written.Value:
        values = [self.visit(n) for n in nodes]
        return tuple(tuple(v if i == j else written.ZERO for j in range(len(values)))
                     for i, v in enumerate(values))

    def fn_jacobian(self, tree: Tree, nodes: list[Node]) -> written.Value:
        f, variables = self.visit(nodes[0]), self.visit(nodes[1])
        names = [v.id if isinstance(v, written.Name) else None for v in written.entries(variables)]
        if None in names:
            self.builder.fail("jacobian needs names to differentiate by, as written (not expressions)",
                              nodes[1])
        return tuple(tuple(written.derivative(entry, v) for v in names) for entry in written.entries(f))
