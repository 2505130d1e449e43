"""Evaluate the expressions of a system file into sympy values, checking names, shapes and sizes.

Expressions are built with sympy constructors (``Integer``, ``Rational``, ``Symbol``, ``Add``, ``Mul``,
``Pow``, ``sin``, ...): user text never reaches ``eval``, ``sympify`` or ``parse_expr``. Every construct
of the grammar has one method of the same name; matrix functions have one ``fn_<name>`` method each.
"""

from __future__ import annotations

from fractions import Fraction
from typing import NoReturn

import sympy
from lark import Token, Tree
from sympy.matrices.exceptions import NonInvertibleMatrixError

from certify.dsl import written
from certify.dsl.hints import FUNCTION_ALIASES, did_you_mean
from certify.dsl.model import MAX_DIMENSION, Location
from certify.dsl.values import (
    ANY_VARIABLE,
    ARTICLE,
    CONSTANTS,
    MATRIX_FUNCTIONS,
    SCALAR_FUNCTIONS,
    Node,
    Value,
    bit_bound,
    is_finite,
    is_matrix,
    power_bit_bound,
    shape_of,
)
from certify.dsl.writer import Writer
from certify.errors import InputError
from certify.kernel.expr import MAX_LENGTH

_MAX_NUMBER_DIGITS = 1000
#: The most bits :func:`~certify.dsl.values.bit_bound` may estimate for the numbers of a power or a
#: substitution.
_MAX_POWER_BITS = 100_000


class ExpressionBuilder:
    """Evaluate expression nodes where only some kinds of names may appear (``scope``); errors raise
    :class:`InputError` at the offending token. The statements' builder extends it."""

    def __init__(self, filename: str) -> None:
        self.file = filename
        self.names: dict[str, tuple[str, Location]] = {}
        self.values: dict[sympy.Symbol, sympy.Expr] = {}
        #: :func:`~certify.dsl.values.bit_bound` of each parameter's value.
        self.bits: dict[sympy.Symbol, int] = {}
        self.bits_memo: dict[sympy.Basic, int] = {}
        self.lets: dict[str, Value] = {}
        self.let_nodes: dict[str, Node] = {}
        self.writer = Writer(self)
        self.scope = ANY_VARIABLE
        self.where = ""
        self.defining: str | None = None

    # ----------------------------------------------------------------- helpers

    def loc(self, node: Node) -> Location:
        """The 1-based position of a token or tree."""
        if isinstance(node, Token):
            return Location(self.file, node.line or 1, node.column or 1)
        return Location(self.file, getattr(node.meta, "line", 1), getattr(node.meta, "column", 1))

    def fail(self, message: str, node: Node | Location) -> NoReturn:
        """Raise :class:`InputError` at ``node``."""
        where = node if isinstance(node, Location) else self.loc(node)
        raise InputError(message, where.file, where.line, where.column)

    def visit(self, node: Tree) -> Value:
        """Evaluate an expression node with the method named after its rule."""
        return getattr(self, node.data)(node)

    def expression(self, node: Node, where: str, scope: frozenset[str]) -> Value:
        """Evaluate ``node`` where only names of the kinds in ``scope`` may appear."""
        self.scope, self.where = scope, where
        return self.visit(node)

    def scalar(self, node: Node, where: str, scope: frozenset[str]) -> sympy.Expr:
        """Evaluate ``node``, which must be a scalar defined at the parameter values."""
        value = self.expression(node, where, scope)
        if is_matrix(value):
            self.fail(f"{where} must be a scalar, not {shape_of(value)}", node)
        self.defined(value, node, where)
        return value

    def defined(self, value: Value, node: Node, where: str) -> None:
        """Reject a value that is infinite or undefined once parameter values are substituted."""
        if not is_finite(value.xreplace(self.values)):
            self.fail(f"{where} is not finite at the parameter values (division by zero?)", node)


    def variable(self, token: Token, kinds: tuple[str, ...]) -> str:
        """Check that ``token`` names an existing state or input (of one of ``kinds``)."""
        name = str(token)
        kind = self.names.get(name, ("", None))[0]
        if kind not in kinds:
            wanted = " or ".join(kinds)
            if not kind:
                same_kind = [n for n, (k, _) in self.names.items() if k in kinds]
                self.fail(f"unknown {wanted} '{name}'{did_you_mean(name, same_kind)}", token)
            self.fail(f"'{name}' is {ARTICLE[kind]}, not {' or '.join(ARTICLE[k] for k in kinds)}", token)
        return name

    def integer(self, value: Value, node: Node, what: str) -> int:
        """The value of a constant integer expression."""
        number = value.xreplace(self.values) if not is_matrix(value) else None
        if not isinstance(number, sympy.Integer):
            self.fail(f"{what} must be a constant integer", node)
        return int(number)

    def dimension(self, value: Value, node: Node, what: str) -> int:
        """A matrix dimension: an integer from 1 to ``MAX_DIMENSION``."""
        n = self.integer(value, node, what)
        if not 1 <= n <= MAX_DIMENSION:
            self.fail(f"{what} must be between 1 and {MAX_DIMENSION}, not {n}", node)
        return n

    def number_bits(self, expr: Value, replaced: dict[sympy.Symbol, sympy.Expr] | None = None) -> int:
        """:func:`~certify.dsl.values.bit_bound` of ``expr`` at the parameters' values (with each symbol of
        ``replaced`` standing for its replacement)."""
        if not replaced:
            return bit_bound(expr, self.bits, self.values, self.bits_memo)
        leaves = {**self.bits, **{s: self.number_bits(r) for s, r in replaced.items()}}
        return bit_bound(expr, leaves, self.values, {})

    def computable(self, bits: int, what: str, node: Node) -> None:
        """Fail at ``node`` when sympy's numbers could reach ``bits`` > ``_MAX_POWER_BITS`` bits."""
        if bits > _MAX_POWER_BITS:
            self.fail(f"{what} to compute exactly: its numbers could reach {bits} bits, more than "
                      f"{_MAX_POWER_BITS}", node)

    # ------------------------------------------------------------- expressions

    def number(self, tree: Tree) -> sympy.Expr:
        """An integer, decimal or scientific literal, as an exact rational."""
        token = tree.children[0]
        text = str(token)
        mantissa, _, exponent = text.lower().partition("e")
        if len(mantissa) > _MAX_NUMBER_DIGITS or (exponent and abs(int(exponent)) > _MAX_NUMBER_DIGITS):
            self.fail(f"number too large: at most {_MAX_NUMBER_DIGITS} digits and exponents up to "
                      f"{_MAX_NUMBER_DIGITS}", token)
        fraction = Fraction(text)
        return sympy.Rational(fraction.numerator, fraction.denominator)

    def name(self, tree: Tree) -> Value:
        """A constant, parameter, state, input or let; lets are inlined."""
        token = tree.children[0]
        name = str(token)
        if name in CONSTANTS:
            return CONSTANTS[name]
        if name in SCALAR_FUNCTIONS or name in MATRIX_FUNCTIONS:
            self.fail(f"'{name}' is a function: write {name}(...)", token)
        if name not in self.names:
            if name == self.defining:
                self.fail(f"let '{name}' cannot use itself: a let uses only the lets above it", token)
            if name == "e":
                self.fail("unknown name 'e'; for Euler's number write exp(1)", token)
            usable = [n for n, (kind, _) in self.names.items() if kind in self.scope or kind == "let"]
            hint = did_you_mean(name, [*usable, *CONSTANTS]) or did_you_mean(name, self.names)
            self.fail(f"unknown name '{name}'{hint}", token)
        kind = self.names[name][0]
        if kind == "output":
            self.fail(f"'{name}' is an output and cannot be used in expressions", token)
        if kind == "perturbation":
            self.fail(f"{self.where} cannot use the perturbation '{name}': it appears in no expression "
                      f"(the equation 'der z = g' of a fast state z means {name}*der z = g)", token)
        if kind == "let":
            value = self.lets[name]
            for symbol in sorted(value.free_symbols, key=lambda s: s.name):
                used = self.names[symbol.name][0]
                if used not in self.scope:
                    self.fail(f"{self.where} cannot use '{name}', which depends on {ARTICLE[used]} "
                              f"'{symbol.name}'", token)
            return value
        if kind not in self.scope:
            kinds = [k + "s" for k in ("parameter", "state", "input", "variable") if k in self.scope]
            allowed = kinds[0] if len(kinds) == 1 else ", ".join(kinds[:-1]) + " and " + kinds[-1]
            self.fail(f"{self.where} may use only {allowed}; '{name}' is {ARTICLE[kind]}", token)
        return sympy.Symbol(name, real=True)

    def substitution(self, tree: Tree) -> Value:
        """``expr with x = a, y = b``: ``expr`` with states and parameters replaced, all at once (so
        ``with x = y, y = x`` swaps them); a parameter by an expression of parameters only."""
        node, assignments = tree.children
        value = self.visit(node)
        replaced: dict[sympy.Symbol, sympy.Expr] = {}
        for assignment in assignments.children:
            token, replacement = assignment.children
            name = self.variable(token, ("state", "parameter"))
            symbol = sympy.Symbol(name, real=True)
            if symbol in replaced:
                self.fail(f"'{name}' is replaced twice", token)
            new = self.visit(replacement)
            if is_matrix(new):
                self.fail(f"'{name}' must be replaced by a scalar, not {shape_of(new)}", replacement)
            if self.names[name][0] == "parameter":
                for used in sorted(new.free_symbols, key=lambda s: s.name):
                    kind = self.names[used.name][0]
                    if kind != "parameter":
                        self.fail(f"parameter '{name}' can be replaced only by an expression of parameters "
                                  f"and numbers, not of {ARTICLE[kind]} '{used}'", replacement)
            replaced[symbol] = new
        self.written_first(tree, replaced)
        self.computable(self.number_bits(value, replaced), f"{self.where} is too large", tree)
        result = value.xreplace(replaced)
        if not is_finite(result) or result.has(sympy.I):
            with_ = ", ".join(f"{s} = {v}" for s, v in replaced.items())
            self.fail(f"{self.where} is undefined with {with_} (division by zero or a root of a negative "
                      "number?)", tree)
        return result

    def written_first(self, tree: Tree, replaced: dict[sympy.Symbol, sympy.Expr]) -> None:
        """Write the ``let ... with`` of ``tree`` out before sympy substitutes (and keep it for the let).

        sympy's tree of a substitution can stay small while its numbers grow without bound (six
        nested ``let f2 = f1*f1 with x = f1, y = f1`` raise integers to powers beyond 2^(2^30)), so the
        written tree, whose size counts every occurrence, is built first and a substitution larger than
        the kernel could read is refused at its let before sympy sees it.
        """
        scope, where = self.scope, self.where
        try:
            value = self.writer.substitution(tree, replaced)
            if self.defining is not None:  # always, as the grammar allows 'with' only in a let
                self.writer.lets[self.defining] = value
        except written.TooLarge as exc:
            self.fail(f"{where} is too large once written out ({exc}): the kernel reads at most "
                      f"{MAX_LENGTH} characters an expression", tree)
        finally:
            self.scope, self.where = scope, where

    def sum(self, tree: Tree) -> Value:
        """``a + b - c``: scalars, or matrices of one shape."""
        operands = [self.visit(child) for child in tree.children[::2]]
        operators = tree.children[1::2]
        if not any(is_matrix(v) for v in operands):
            pairs = zip(operators, operands[1:], strict=True)
            signed = [operands[0]] + [-v if op == "-" else v for op, v in pairs]
            return sympy.Add(*signed)
        total = operands[0]
        for op, value in zip(operators, operands[1:], strict=True):
            if is_matrix(total) != is_matrix(value) or (is_matrix(total) and total.shape != value.shape):
                verb = "add" if op == "+" else "subtract"
                self.fail(f"cannot {verb} {shape_of(total)} and {shape_of(value)}", op)
            total = total + value if op == "+" else total - value
        return total

    def product(self, tree: Tree) -> Value:
        """``a * b / c``: scalar and matrix products; division by non-zero scalars only."""
        operands = [self.visit(child) for child in tree.children[::2]]
        operators = tree.children[1::2]
        for op, value in zip(operators, operands[1:], strict=True):
            if op == "/" and not is_matrix(value) and value == 0:
                self.fail("division by zero", op)
        if not any(is_matrix(v) for v in operands):
            factors = [operands[0]] + [sympy.Pow(v, -1) if op == "/" else v
                                       for op, v in zip(operators, operands[1:], strict=True)]
            return sympy.Mul(*factors)
        result = operands[0]
        for op, value in zip(operators, operands[1:], strict=True):
            result = self.multiply(result, value, op) if op == "*" else self.divide(result, value, op)
        return result

    def multiply(self, left: Value, right: Value, op: Token) -> Value:
        """Matrix product (a 1×1 result is a scalar), or scaling by a scalar."""
        if is_matrix(left) and is_matrix(right):
            if left.cols != right.rows:
                self.fail(f"cannot multiply {shape_of(left)} by {shape_of(right)}: inner dimensions "
                          f"{left.cols} and {right.rows} differ", op)
            result = left * right
            return result[0, 0] if result.shape == (1, 1) else result
        return left * right

    def divide(self, left: Value, right: Value, op: Token) -> Value:
        """``value / scalar``."""
        if is_matrix(right):
            self.fail(f"cannot divide by {shape_of(right)}; use inverse(M)", op)
        return left * sympy.Pow(right, -1)

    def neg(self, tree: Tree) -> Value:
        """``-a``."""
        return -self.visit(tree.children[1])

    def power(self, tree: Tree) -> sympy.Expr:
        """``a ^ b`` for scalars, right-associative."""
        base_node, op, exp_node = tree.children
        base, exponent = self.visit(base_node), self.visit(exp_node)
        for value, node in ((base, base_node), (exponent, exp_node)):
            if is_matrix(value):
                self.fail(f"'^' needs scalars, not {shape_of(value)}", node)
        at = exponent.xreplace(self.values)
        self.computable(power_bit_bound(self.number_bits(base), at), "power too large", op)
        if exponent.is_Rational and not exponent.is_integer and base.is_negative:
            self.fail("a negative number to a fractional power is not real", op)
        result = sympy.Pow(base, exponent)
        if not is_finite(result):
            self.fail("undefined power (division by zero?)", op)
        return result

    def index(self, tree: Tree) -> Value:
        """``v[i]`` (entry of a vector, row of a matrix as a vector) or ``M[i, j]``; 0-based."""
        target_node, args = tree.children
        target = self.visit(target_node)
        if not is_matrix(target):
            self.fail("cannot index a scalar", args)
        if len(args.children) > 2:
            self.fail("at most two indices: M[i, j]", args)
        idx = [self.integer(self.visit(n), n, "an index") for n in args.children]
        for k, (i, size) in enumerate(zip(idx, target.shape, strict=False)):
            if not 0 <= i < size:
                self.fail(f"index {i} is out of range for {shape_of(target)}", args.children[k])
        if len(idx) == 2:
            return target[idx[0], idx[1]]
        if target.cols == 1:
            return target[idx[0], 0]
        return sympy.ImmutableMatrix(target.row(idx[0]).T)

    def brackets(self, tree: Tree) -> sympy.ImmutableMatrix:
        """``[a, b]`` is a column vector; ``[[a, b], [c, d]]`` (a list of vectors) is a matrix by rows."""
        nodes = tree.children[0].children
        values = [self.visit(n) for n in nodes]
        if len(values) > MAX_DIMENSION:
            self.fail(f"too many entries: at most {MAX_DIMENSION}", nodes[MAX_DIMENSION])
        if not is_matrix(values[0]):
            for value, node in zip(values, nodes, strict=True):
                if is_matrix(value):
                    self.fail(f"a vector's entries must be scalars, not {shape_of(value)}", node)
            return sympy.ImmutableMatrix(len(values), 1, values)
        width = values[0].rows
        for value, node in zip(values, nodes, strict=True):
            if not is_matrix(value) or value.cols != 1 or value.rows != width:
                self.fail(f"each row must be a vector of length {width}, not {shape_of(value)}", node)
        return sympy.ImmutableMatrix([list(v) for v in values])

    def call(self, tree: Tree) -> Value:
        """A scalar function (``sin``, ``sqrt``, ...) or a matrix function (``fn_<name>``)."""
        token, args = tree.children
        name = str(token)
        nodes = list(args.children)
        if name in SCALAR_FUNCTIONS:
            if len(nodes) != 1:
                self.fail(f"{name} takes one argument, not {len(nodes)}", token)
            value = self.visit(nodes[0])
            if is_matrix(value):
                self.fail(f"{name} needs a scalar, not {shape_of(value)}", nodes[0])
            result = SCALAR_FUNCTIONS[name](value)
            if not is_finite(result):
                self.fail(f"{name} is undefined here (its value is {result})", token)
            if result.has(sympy.I):
                self.fail(f"{name} is not real here (its value is {result})", token)
            return result
        if name not in MATRIX_FUNCTIONS:
            known = ", ".join([*SCALAR_FUNCTIONS, *MATRIX_FUNCTIONS])
            alias = FUNCTION_ALIASES.get(name)
            hint = ("; use ^ for powers, as in x^2" if alias == "^" else f"; did you mean '{alias}'?" if alias
                    else did_you_mean(name, [*SCALAR_FUNCTIONS, *MATRIX_FUNCTIONS]))
            self.fail(f"unknown function '{name}'{hint} (known functions: {known})", token)
        return getattr(self, f"fn_{name}")(token, [self.visit(n) for n in nodes], nodes)

    def arity(self, token: Token, values: list[Value], count: int) -> None:
        """Fail unless a function got ``count`` arguments."""
        if len(values) != count:
            self.fail(f"{token} takes {count} argument{'s' if count > 1 else ''}, not {len(values)}", token)

    def matrix_arg(self, value: Value, node: Node, token: Token, square: bool = False) -> Value:
        """A matrix argument, optionally square."""
        if not is_matrix(value) or (square and value.rows != value.cols):
            self.fail(f"{token} needs a {'square ' if square else ''}matrix, not {shape_of(value)}", node)
        return value

    def fn_transpose(self, token: Token, values: list[Value], nodes: list[Node]) -> Value:
        """``transpose(M)``."""
        self.arity(token, values, 1)
        return sympy.ImmutableMatrix(self.matrix_arg(values[0], nodes[0], token).T)

    def fn_inverse(self, token: Token, values: list[Value], nodes: list[Node]) -> Value:
        """``inverse(M)`` of a non-singular square matrix."""
        self.arity(token, values, 1)
        matrix = self.matrix_arg(values[0], nodes[0], token, square=True)
        try:
            return sympy.ImmutableMatrix(matrix.inv())
        except NonInvertibleMatrixError:
            self.fail("inverse of a singular matrix", nodes[0])

    def fn_det(self, token: Token, values: list[Value], nodes: list[Node]) -> Value:
        """``det(M)`` of a square matrix."""
        self.arity(token, values, 1)
        return self.matrix_arg(values[0], nodes[0], token, square=True).det()

    def fn_identity(self, token: Token, values: list[Value], nodes: list[Node]) -> Value:
        """``identity(n)``."""
        self.arity(token, values, 1)
        return sympy.ImmutableMatrix(sympy.eye(self.dimension(values[0], nodes[0], "the size")))

    def fn_zeros(self, token: Token, values: list[Value], nodes: list[Node]) -> Value:
        """``zeros(rows, cols)``."""
        self.arity(token, values, 2)
        rows = self.dimension(values[0], nodes[0], "the number of rows")
        cols = self.dimension(values[1], nodes[1], "the number of columns")
        return sympy.ImmutableMatrix(sympy.zeros(rows, cols))

    def fn_diag(self, token: Token, values: list[Value], nodes: list[Node]) -> Value:
        """``diag(a, b, ...)`` of scalars."""
        if len(values) > MAX_DIMENSION:
            self.fail(f"diag takes at most {MAX_DIMENSION} entries", token)
        for value, node in zip(values, nodes, strict=True):
            if is_matrix(value):
                self.fail(f"diag needs scalars, not {shape_of(value)}", node)
        return sympy.ImmutableMatrix(sympy.diag(*values))

    def fn_jacobian(self, token: Token, values: list[Value], nodes: list[Node]) -> Value:
        """``jacobian(f, [x1, x2, ...])``: rows for the entries of f (one row if f is a scalar)."""
        self.arity(token, values, 2)
        f, variables = values
        if is_matrix(f) and f.cols != 1:
            self.fail(f"jacobian needs a scalar or a vector to differentiate, not {shape_of(f)}", nodes[0])
        if not is_matrix(variables) or variables.cols != 1:
            self.fail(f"jacobian needs a vector of variables, not {shape_of(variables)}", nodes[1])
        entries = list(variables)
        if not all(isinstance(v, sympy.Symbol) for v in entries) or len(set(entries)) != len(entries):
            self.fail("jacobian needs distinct names (states, inputs or parameters) to differentiate by",
                      nodes[1])
        column = f if is_matrix(f) else sympy.ImmutableMatrix([f])
        return sympy.ImmutableMatrix(column.jacobian(entries))
