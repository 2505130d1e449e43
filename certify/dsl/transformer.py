"""Turn the lark tree of a system file into a :class:`~certify.dsl.model.System`.

Statements are processed in file order, so a name must be declared before it is used. Expressions
are built with sympy constructors (``Integer``, ``Rational``, ``Symbol``, ``Add``, ``Mul``, ``Pow``,
``sin``, ...): user text never reaches ``eval``, ``sympify`` or ``parse_expr``. Every construct of the
grammar has one method of the same name; matrix functions have one ``fn_<name>`` method each.

Values are sympy scalars or ``ImmutableMatrix`` (vectors are n×1). A matrix product whose result is
1×1 is a scalar, so ``transpose(x)*P*x`` is a quadratic form.

sympy evaluates as it builds (``x^2/x`` is ``x``), which is fine for generators but not for the
canonical system: every expression that goes into it is read a second time by :class:`Writer` into
the tree of what the user wrote (:mod:`certify.dsl.written`), and that is what the kernel checks.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from fractions import Fraction
from typing import NoReturn, TypeAlias

import sympy
from lark import Token, Tree
from sympy.matrices.exceptions import MatrixError, NonInvertibleMatrixError
from sympy.polys.polyerrors import PolynomialError

from certify.dsl import written
from certify.dsl.hints import FUNCTION_ALIASES, did_you_mean
from certify.dsl.model import (
    CERTIFICATE_KINDS,
    MAX_DIMENSION,
    MAX_INPUTS,
    MAX_STATES,
    MAX_SYSTEM_NAME,
    CertificateRequest,
    Equilibrium,
    Location,
    NewtonBlock,
    Parameter,
    Region,
    Scenario,
    System,
    Written,
    is_system_name,
)
from certify.dsl.requests import OPTIONS, SCENARIO, STRING_OPTIONS, Number, type_error
from certify.errors import InputError
from certify.kernel.errors import FormatError
from certify.kernel.expr import MAX_LENGTH, parse_expression

Value: TypeAlias = "sympy.Expr | sympy.ImmutableMatrix"
Node: TypeAlias = "Tree | Token"
Assigned: TypeAlias = "tuple[sympy.Expr, Token]"
#: Reads a plant file: its text and parse tree (:func:`certify.dsl.parser._plant`).
Include: TypeAlias = "Callable[[str], tuple[str, Tree]]"

KEYWORDS = frozenset({
    "system", "use", "title", "source", "parameter", "state", "fast", "perturbation", "input", "output",
    "let", "der", "newton", "feedback", "equilibrium", "region", "certificate", "simulate", "at", "with",
    "as", "from", "for", "in",
})
SCALAR_FUNCTIONS: dict[str, Callable[[sympy.Expr], sympy.Expr]] = {
    "sin": sympy.sin, "cos": sympy.cos, "tan": sympy.tan, "exp": sympy.exp, "log": sympy.log,
    "sqrt": sympy.sqrt, "abs": sympy.Abs, "sign": sympy.sign,
}
MATRIX_FUNCTIONS = ("transpose", "inverse", "jacobian", "det", "identity", "zeros", "diag")
CONSTANTS: dict[str, sympy.Expr] = {"pi": sympy.pi}
RESERVED = KEYWORDS | set(SCALAR_FUNCTIONS) | set(MATRIX_FUNCTIONS) | set(CONSTANTS)

# Which kinds of names each kind of expression may use.
PARAMETERS_ONLY = frozenset({"parameter"})
STATE_FEEDBACK = frozenset({"parameter", "state"})
ANY_VARIABLE = frozenset({"parameter", "state", "input"})

_NOT_FINITE = (sympy.zoo, sympy.nan, sympy.oo, -sympy.oo)
_MAX_NUMBER_DIGITS = 1000
#: The most bits :func:`_bits` may estimate for the numbers of a power or a substitution.
_MAX_POWER_BITS = 100_000
#: The determinant a ``newton`` block records is passed through trigsimp up to this many operations (the
#: dynamics keep it as computed, a polynomial in the Jacobian's entries like the written cofactor form).
_SIMPLIFY_OPS = 100
#: Points at which an expression is evaluated to show that it is not identically 0.
_PROBES = 5
#: The statements a plant file may hold (rules of grammar.lark): the model, not what is asked of it.
PLANT_STATEMENTS = frozenset({"use_stmt", "parameter_stmt", "state_stmt", "input_stmt", "let_stmt",
                              "der_one", "der_many", "output_stmt"})
#: How deeply plants may use plants.
MAX_PLANT_DEPTH = 16
_ARTICLE = {"parameter": "a parameter", "state": "a state", "input": "an input", "let": "a let",
            "output": "an output", "perturbation": "the perturbation"}


def build_system(tree: Tree, text: str, filename: str, include: Include) -> System:
    """Build the system of a parsed file, reading the plants it uses with ``include``; errors raise
    :class:`InputError` at the offending token."""
    return Builder(text, filename, include).start(tree)


def _shape(value: Value) -> str:
    """Describe a value's shape for messages: ``a scalar``, ``a vector of length 3``, ``a 2x2 matrix``."""
    if not isinstance(value, sympy.MatrixBase):
        return "a scalar"
    if value.cols == 1:
        return f"a vector of length {value.rows}"
    return f"a {value.rows}x{value.cols} matrix"


def _is_matrix(value: Value) -> bool:
    return isinstance(value, sympy.MatrixBase)


def _finite(value: Value) -> bool:
    return not value.has(*_NOT_FINITE)


def _bits(expr: sympy.Basic, leaves: dict[sympy.Symbol, int], values: dict[sympy.Symbol, sympy.Expr],
          memo: dict[sympy.Basic, int]) -> int:
    """An upper bound on the bits of the numbers sympy may build when it evaluates ``expr`` with each
    symbol of ``leaves`` standing for numbers of that many bits (others: 1), exponents at ``values``.

    A product adds its factors' bits, a sum adds one bit per doubling of its terms, and an integer power
    multiplies its base's bits by the exponent: ``(2*x)^(10^9)`` is 2·10⁹ bits, however small its tree.
    """
    if expr in memo:
        return memo[expr]
    if isinstance(expr, sympy.MatrixBase):
        bits = max((_bits(e, leaves, values, memo) for e in expr), default=1)
    elif isinstance(expr, sympy.Rational):
        bits = max(int(expr.p).bit_length(), int(expr.q).bit_length(), 1)
    elif isinstance(expr, sympy.Symbol):
        bits = leaves.get(expr, 1)
    elif isinstance(expr, sympy.Pow):
        base, exponent = (_bits(a, leaves, values, memo) for a in expr.args)
        bits = _power_bits(base, expr.exp.xreplace(values)) + exponent
    elif isinstance(expr, sympy.Add):
        bits = max(_bits(a, leaves, values, memo) for a in expr.args) + len(expr.args).bit_length()
    else:  # products, functions, matrices: the sum of the parts (1 for a constant such as pi)
        bits = max(1, sum(_bits(a, leaves, values, memo) for a in expr.args))
    memo[expr] = bits
    return bits


def _power_bits(base: int, exponent: sympy.Expr) -> int:
    """:func:`_bits` of a power of a base of ``base`` bits: times the exponent's numerator when it is a
    rational number (sympy raises the base's numbers to it), else the base's."""
    return base * max(abs(int(exponent.p)), 1) if isinstance(exponent, sympy.Rational) else base


def _vanishes(expr: sympy.Expr) -> bool:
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


class Builder:
    """Interpret the statements of one file, accumulating the pieces of a :class:`System`."""

    def __init__(self, text: str, filename: str, include: Include) -> None:
        self.text = text
        self.file = filename
        self.include = include
        self.plants: list[tuple[str, str]] = []
        self.reading: list[tuple[str, str]] = [(os.path.realpath(filename), filename)]
        self.used: dict[str, Location] = {}
        self.system_name: str | None = None
        self.title: str | None = None
        self.source: str | None = None
        self.header: dict[str, Location] = {}
        self.names: dict[str, tuple[str, Location]] = {}
        self.parameters: list[Parameter] = []
        self.values: dict[sympy.Symbol, sympy.Expr] = {}
        #: :func:`_bits` of each parameter's value.
        self.bits: dict[sympy.Symbol, int] = {}
        self.bits_memo: dict[sympy.Basic, int] = {}
        self.states: list[sympy.Symbol] = []
        self.state_locs: dict[str, Location] = {}
        self.fast: list[sympy.Symbol] = []
        self.perturbation: tuple[sympy.Symbol, Token] | None = None
        self.inputs: list[sympy.Symbol] = []
        self.outputs: list[tuple[str, sympy.Expr]] = []
        self.lets: dict[str, Value] = {}
        self.let_nodes: dict[str, Node] = {}
        self.written = Written()
        self.writer = Writer(self)
        self.dynamics: dict[str, tuple[sympy.Expr, Location, str]] = {}
        self.newton_blocks: list[NewtonBlock] = []
        self.feedback: dict[str, sympy.Expr] = {}
        self.equilibria: dict[str, Equilibrium] = {}
        self.regions: dict[str, Region] = {}
        self.certificates: list[CertificateRequest] = []
        self.scenarios: dict[str, Scenario] = {}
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
        if _is_matrix(value):
            self.fail(f"{where} must be a scalar, not {_shape(value)}", node)
        self.defined(value, node, where)
        return value

    def defined(self, value: Value, node: Node, where: str) -> None:
        """Reject a value that is infinite or undefined once parameter values are substituted."""
        if not _finite(value.xreplace(self.values)):
            self.fail(f"{where} is not finite at the parameter values (division by zero?)", node)

    def at(self, loc: Location) -> str:
        """Where an earlier statement is: ``at line 3`` of this file, ``in FILE:3:7`` of another one."""
        return f"at line {loc.line}" if loc.file == self.file else f"in {loc.file}:{loc.line}:{loc.column}"

    def new_name(self, token: Token) -> str:
        """Check that ``token`` may name a new parameter, state, input, output or let."""
        name = str(token)
        if name in RESERVED:
            self.fail(f"'{name}' is a reserved word and cannot be used as a name", token)
        if name in self.names:
            kind, first = self.names[name]
            self.fail(f"duplicate name '{name}': already declared as {_ARTICLE[kind]} {self.at(first)}",
                      token)
        return name

    def declare(self, token: Token, kind: str) -> sympy.Symbol:
        """Register a new name of ``kind``; return its real symbol."""
        name = self.new_name(token)
        self.names[name] = (kind, self.loc(token))
        return sympy.Symbol(name, real=True)

    def variable(self, token: Token, kinds: tuple[str, ...]) -> str:
        """Check that ``token`` names an existing state or input (of one of ``kinds``)."""
        name = str(token)
        kind = self.names.get(name, ("", None))[0]
        if kind not in kinds:
            wanted = " or ".join(kinds)
            if not kind:
                same_kind = [n for n, (k, _) in self.names.items() if k in kinds]
                self.fail(f"unknown {wanted} '{name}'{did_you_mean(name, same_kind)}", token)
            self.fail(f"'{name}' is {_ARTICLE[kind]}, not {' or '.join(_ARTICLE[k] for k in kinds)}", token)
        return name

    def integer(self, value: Value, node: Node, what: str) -> int:
        """The value of a constant integer expression."""
        number = value.xreplace(self.values) if not _is_matrix(value) else None
        if not isinstance(number, sympy.Integer):
            self.fail(f"{what} must be a constant integer", node)
        return int(number)

    def dimension(self, value: Value, node: Node, what: str) -> int:
        """A matrix dimension: an integer from 1 to ``MAX_DIMENSION``."""
        n = self.integer(value, node, what)
        if not 1 <= n <= MAX_DIMENSION:
            self.fail(f"{what} must be between 1 and {MAX_DIMENSION}, not {n}", node)
        return n

    def assignments(self, tree: Tree, kinds: tuple[str, ...], where: str) -> dict[str, Assigned]:
        """``name = value`` pairs of parameter-only scalars, names of ``kinds``, each at most once."""
        result: dict[str, Assigned] = {}
        for assignment in tree.children:
            token, node = assignment.children
            name = self.variable(token, kinds)
            if name in result:
                self.fail(f"'{name}' is given twice", token)
            result[name] = (self.scalar(node, f"the value of '{name}' in {where}", PARAMETERS_ONLY), token)
        return result

    def number_bits(self, expr: Value, replaced: dict[sympy.Symbol, sympy.Expr] | None = None) -> int:
        """:func:`_bits` of ``expr`` at the parameters' values (with each symbol of ``replaced`` standing
        for its replacement)."""
        if not replaced:
            return _bits(expr, self.bits, self.values, self.bits_memo)
        leaves = {**self.bits, **{s: self.number_bits(r) for s, r in replaced.items()}}
        return _bits(expr, leaves, self.values, {})

    def computable(self, bits: int, what: str, node: Node) -> None:
        """Fail at ``node`` when sympy's numbers could reach ``bits`` > ``_MAX_POWER_BITS`` bits."""
        if bits > _MAX_POWER_BITS:
            self.fail(f"{what} to compute exactly: its numbers could reach {bits} bits, more than "
                      f"{_MAX_POWER_BITS}", node)

    def in_range(self, value: sympy.Expr, spec: Number, what: str, symbol: str, node: Node) -> None:
        """Fail at ``node`` unless ``value`` (parameters substituted) is a number ``spec`` allows."""
        problem = spec.problem(value.xreplace(self.values), what, symbol)
        if problem is not None:
            self.fail(problem, node)

    def require_all(self, given: dict[str, Assigned], kind: str, symbols: list[sympy.Symbol], where: str,
                    token: Token) -> None:
        """Fail at ``token`` unless ``given`` has a value for every one of ``symbols``."""
        for symbol in symbols:
            if symbol.name not in given:
                self.fail(f"{where} gives no value for {kind} '{symbol.name}'", token)

    # -------------------------------------------------------------- statements

    def start(self, tree: Tree) -> System:
        """Process every statement in order, then check the whole system."""
        self.statements(tree)
        return self.finish()

    def statements(self, tree: Tree, plant: bool = False) -> None:
        """Process the statements of one file in order (of a plant file: only ``PLANT_STATEMENTS``)."""
        for statement in tree.children:
            if plant and statement.data not in PLANT_STATEMENTS:
                keyword = statement.data.split("_")[0]
                self.fail(f"a plant file cannot hold a '{keyword}' line (only parameter, state, input, let, "
                          "der, output and use): write it in the system file that uses the plant", statement)
            try:
                getattr(self, statement.data)(statement)
            except RecursionError:
                self.fail("expression is nested too deeply", statement)
            except (ArithmeticError, ValueError, MatrixError, PolynomialError) as exc:
                self.fail(f"cannot evaluate this statement: {exc}", statement)

    def finish(self) -> System:
        """Check completeness (a name, states, one ``der`` per state) and assemble the system."""
        if self.system_name is None:
            plant = "; a .plant file is not a system: 'use' it in one" if self.file.endswith(".plant") else ""
            self.fail(f"missing 'system NAME' line{plant}", Location(self.file, 1, 1))
        if not self.states:
            self.fail("no states: declare them with 'state x, y'", self.header["system"])
        for state in self.states:
            if state.name not in self.dynamics:
                newton = f" or 'newton {state.name}: h'" if state in self.fast else ""
                self.fail(f"state '{state.name}' has no 'der {state.name} = ...' equation{newton}",
                          self.state_locs[state.name])
        self.check_perturbation()
        return System(
            name=self.system_name, title=self.title or "", source=self.source or "", file=self.file,
            text=self.text, parameters=self.parameters, states=self.states, inputs=self.inputs,
            outputs=self.outputs, dynamics=[self.dynamics[s.name][0] for s in self.states],
            feedback=self.feedback, equilibria=self.equilibria, regions=self.regions,
            certificates=self.certificates, scenarios=list(self.scenarios.values()), written=self.written,
            lets=dict(self.lets), fast=self.fast, plants=self.plants,
            perturbation=None if self.perturbation is None else self.perturbation[0],
            newton=tuple(self.newton_blocks),
        )

    def check_perturbation(self) -> None:
        """A singularly perturbed system: fast states and one perturbation, each needing the other, and
        a value of the perturbation in every scenario."""
        if self.fast and self.perturbation is None:
            first = self.fast[0].name
            self.fail(f"fast state '{first}' needs the small parameter: declare it with 'perturbation eps' "
                      f"('der {first} = g' then means eps*der {first} = g)", self.state_locs[first])
        if self.perturbation is None:
            return
        symbol, token = self.perturbation
        if not self.fast:
            self.fail(f"'perturbation {symbol.name}' needs at least one fast state: declare it with "
                      f"'fast z' (its equation then means {symbol.name}*der z = g)", token)
        for scenario in self.scenarios.values():
            if scenario.epsilon is None:
                self.fail(f"scenario '{scenario.name}' gives no value for the perturbation '{symbol.name}' "
                          f"(add 'with {symbol.name} = 1/100', say)", scenario.loc)

    def header_line(self, tree: Tree, key: str) -> str:
        """The value of a ``system``/``title``/``source`` line, which may appear once."""
        if key in self.header:
            self.fail(f"duplicate '{key}' line (first at line {self.header[key].line})", tree)
        self.header[key] = self.loc(tree)
        token = tree.children[0]
        return str(token)[1:-1] if token.type == "STRING" else str(token)

    def system_stmt(self, tree: Tree) -> None:
        """``system NAME``: at most ``MAX_SYSTEM_NAME`` characters, since it names the system's files."""
        name = self.header_line(tree, "system")
        if not is_system_name(name):
            self.fail(f"a system name is at most {MAX_SYSTEM_NAME} characters, not {len(name)}: it names "
                      f"the files proofs/NAME.cert.json and reports/NAME.html", tree.children[0])
        self.system_name = name

    def use_stmt(self, tree: Tree) -> None:
        """``use "PATH.plant"``: the statements of a plant file, as if written here.

        The path is relative to this file's folder; a plant may use plants, each is used once, and the
        plants' texts are kept in order (``System.plants``). Errors in a plant are at its own lines.
        """
        token = tree.children[0]
        written = str(token)[1:-1]
        if not written.endswith(".plant"):
            self.fail(f"a plant file's name ends in '.plant': use \"{written}\" names no plant file", token)
        path = os.path.normpath(os.path.join(os.path.dirname(self.file), written))
        key = os.path.realpath(path)
        files = [k for k, _ in self.reading]
        if key in files:
            chain = [p for _, p in self.reading[files.index(key):]]
            self.fail(f"plants used in a cycle: {' uses '.join([*chain, path])}", token)
        if key in self.used:
            first = self.used[key]
            self.fail(f"'{path}' is already used in {first.file}:{first.line}:{first.column}: a plant is "
                      "used once", token)
        if len(self.reading) > MAX_PLANT_DEPTH:
            self.fail(f"plants used too deeply: more than {MAX_PLANT_DEPTH} levels", token)
        try:
            text, plant = self.include(path)
        except InputError as exc:
            if exc.line is not None:  # in the plant's text: at its own line
                raise
            self.fail(f"cannot use '{path}': {exc.message}", token)
        self.used[key] = self.loc(token)
        self.plants.append((path, text))
        outer = self.file
        self.reading.append((key, path))
        self.file = path
        try:
            self.statements(plant, plant=True)
        finally:
            self.file = outer
            self.reading.pop()

    def title_stmt(self, tree: Tree) -> None:
        """``title "text"``."""
        self.title = self.header_line(tree, "title")

    def source_stmt(self, tree: Tree) -> None:
        """``source "text"``."""
        self.source = self.header_line(tree, "source")

    def parameter_stmt(self, tree: Tree) -> None:
        """``parameter NAME = expr``: a finite constant of earlier parameters."""
        token, node = tree.children
        name = self.new_name(token)
        expr = self.expression(node, f"parameter '{name}'", PARAMETERS_ONLY)
        if _is_matrix(expr):
            self.fail(f"parameter '{name}' must be a scalar, not {_shape(expr)}", node)
        value = expr.xreplace(self.values)
        if not _finite(value):
            self.fail(f"parameter '{name}' has no finite value (division by zero?)", node)
        if value.has(sympy.I) or value.is_real is False:
            self.fail(f"parameter '{name}' is not real: {value}", node)
        self.written.parameters[name] = self.writer.text(node, f"parameter '{name}'")
        symbol = self.declare(token, "parameter")
        self.parameters.append(Parameter(name, symbol, expr, value, self.loc(token)))
        self.values[symbol] = value
        self.bits[symbol] = _bits(value, self.bits, self.values, self.bits_memo)

    def state_stmt(self, tree: Tree) -> list[sympy.Symbol]:
        """``state x, y, ...``; returns the new states."""
        added = []
        for token in tree.children[0].children:
            if len(self.states) + len(added) >= MAX_STATES:
                self.fail(f"too many states: at most {MAX_STATES} are allowed", token)
            added.append(self.declare(token, "state"))
            self.state_locs[str(token)] = self.loc(token)
        self.states.extend(added)
        return added

    def fast_stmt(self, tree: Tree) -> None:
        """``fast z, ...``: states whose ``der z = g`` means ε·ż = g (ε: the ``perturbation``)."""
        self.fast.extend(self.state_stmt(tree))

    def perturbation_stmt(self, tree: Tree) -> None:
        """``perturbation eps``: the name of the small parameter ε > 0 of the fast states (no value)."""
        token = tree.children[0]
        if self.perturbation is not None:
            first = self.perturbation[1]
            self.fail(f"a second perturbation: '{first}' (line {first.line}) is already the small "
                      "parameter, and a system has exactly one", token)
        self.perturbation = (self.declare(token, "perturbation"), token)

    def input_stmt(self, tree: Tree) -> None:
        """``input u, v, ...``."""
        for token in tree.children[0].children:
            if len(self.inputs) >= MAX_INPUTS:
                self.fail(f"too many inputs: at most {MAX_INPUTS} are allowed", token)
            self.inputs.append(self.declare(token, "input"))

    def output_stmt(self, tree: Tree) -> None:
        """``output NAME = expr``: a scalar, or a vector flattened to ``NAME1``, ``NAME2``, ..."""
        token, node = tree.children
        name = self.new_name(token)
        value = self.expression(node, f"output '{name}'", ANY_VARIABLE)
        self.defined(value, node, f"output '{name}'")
        if _is_matrix(value) and value.cols != 1:
            self.fail(f"output '{name}' must be a scalar or a vector, not {_shape(value)}", node)
        texts = self.writer.texts(node, f"output '{name}'")
        if not _is_matrix(value):
            self.outputs.append((name, value))
            self.written.outputs[name] = texts[0]
        else:
            for k, (entry, text) in enumerate(zip(value, texts, strict=True), start=1):
                component = Token.new_borrow_pos("NAME", f"{name}{k}", token)
                self.declare(component, "output")
                self.outputs.append((str(component), entry))
                self.written.outputs[str(component)] = text
        self.declare(token, "output")

    def let_stmt(self, tree: Tree) -> None:
        """``let NAME = expr`` (or ``expr with x = a, ...``): a definition inlined wherever NAME is used."""
        token, node = tree.children
        name = self.new_name(token)
        self.defining = name
        self.lets[name] = self.expression(node, f"let '{name}'", ANY_VARIABLE)
        self.defining = None
        self.let_nodes[name] = node
        self.declare(token, "let")

    def set_dynamics(self, token: Token, rhs: sympy.Expr, text: str, statement: str = "der") -> None:
        """Record the right-hand side ``rhs`` (written ``text``) of a state once (``token`` is a state),
        from a ``der`` or a ``newton`` line (``statement``)."""
        name = str(token)
        if name in self.dynamics:
            _, first, earlier = self.dynamics[name]
            if earlier != statement:
                self.fail(f"state '{name}' has both a 'der' and a 'newton' line ('{earlier}' "
                          f"{self.at(first)}): give its dynamics once", token)
            self.fail(f"duplicate '{statement}' for state '{name}' (first {self.at(first)})", token)
        self.dynamics[name] = (rhs, self.loc(token), statement)
        self.written.dynamics[name] = text

    def der_one(self, tree: Tree) -> None:
        """``der x = expr``."""
        token, node = tree.children
        self.variable(token, ("state",))
        rhs = self.scalar(node, f"der {token}", ANY_VARIABLE)
        self.set_dynamics(token, rhs, self.writer.text(node, f"der {token}"))

    def der_many(self, tree: Tree) -> None:
        """``der [x, y] = vector``: one state per entry."""
        names, node = tree.children
        tokens = names.children
        for token in tokens:
            self.variable(token, ("state",))
        value = self.expression(node, "the right-hand side", ANY_VARIABLE)
        entries = [value] if not _is_matrix(value) else list(value) if value.cols == 1 else []
        if len(entries) != len(tokens):
            self.fail(f"der of {len(tokens)} states needs a vector of length {len(tokens)}, "
                      f"not {_shape(value)}", node)
        self.defined(value, node, "the right-hand side")
        texts = self.writer.texts(node, "the right-hand side")
        for token, entry, text in zip(tokens, entries, texts, strict=True):
            self.set_dynamics(token, entry, text)

    def newton_one(self, tree: Tree) -> None:
        """``newton z: h``."""
        token, node = tree.children
        self.newton(tree, [token], node)

    def newton_many(self, tree: Tree) -> None:
        """``newton [z1, z2]: [h1, h2]``."""
        names, node = tree.children
        self.newton(tree, list(names.children), node)

    def newton(self, tree: Tree, tokens: list[Token], node: Node) -> None:
        """Fast states z computed by the Newton flow ε ż = −(∂h/∂z)⁻¹ h: their dynamics are that step,
        −adj(J)·h/det(J) with J = ∂h/∂z, and the line is kept as a :class:`NewtonBlock`."""
        states: list[sympy.Symbol] = []
        for token in tokens:
            name = self.variable(token, ("state",))
            symbol = sympy.Symbol(name, real=True)
            if symbol not in self.fast:
                self.fail(f"'{name}' is not a fast state: a newton line gives eps*der {name}, so declare it "
                          f"with 'fast {name}'", token)
            if symbol in states:
                self.fail(f"'{name}' is listed twice", token)
            states.append(symbol)
        where = "the newton residual"
        value = self.expression(node, where, ANY_VARIABLE)
        residual = [value] if not _is_matrix(value) else list(value) if value.cols == 1 else []
        if len(residual) != len(states):
            wanted = "a scalar" if len(states) == 1 else f"a vector of length {len(states)}"
            self.fail(f"newton for {len(states)} state{'s' if len(states) > 1 else ''} needs a residual "
                      f"of {len(states)} entr{'ies' if len(states) > 1 else 'y'} ({wanted}), not "
                      f"{_shape(value)}", node)
        self.defined(value, node, where)
        jacobian = sympy.Matrix(residual).jacobian(states)
        determinant = jacobian.det(method="berkowitz")
        if _vanishes(determinant.xreplace(self.values)):
            self.fail(f"the Jacobian of the newton residual by {', '.join(map(str, tokens))} is singular "
                      "everywhere (its determinant is identically 0): the Newton step is undefined", node)
        numerators = jacobian.adjugate(method="berkowitz") * sympy.Matrix(residual)
        texts = self.writer.texts(node, where, lambda h: written.newton_step(h, [s.name for s in states]))
        for token, numerator, text in zip(tokens, numerators, texts, strict=True):
            self.set_dynamics(token, -numerator / determinant, text, "newton")
        if sympy.count_ops(determinant) <= _SIMPLIFY_OPS:
            determinant = sympy.trigsimp(determinant)
        self.newton_blocks.append(NewtonBlock(tuple(states), tuple(residual), determinant, self.loc(tree),
                                              self.estimated(states, residual)))

    def estimated(self, states: list[sympy.Symbol], residual: list[sympy.Expr]
                  ) -> tuple[sympy.Symbol, ...] | None:
        """The slow states that fast ``states`` estimate one-to-one (:attr:`NewtonBlock.estimates`)."""
        used = set().union(*(h.free_symbols for h in residual))
        slow = [s for s in self.states if s in used and s not in self.fast]
        if len(slow) != len(states):
            return None
        at_truth = dict(zip(states, slow, strict=True))
        if all(_vanishes(h.xreplace(at_truth).xreplace(self.values)) for h in residual):
            return tuple(slow)
        return None

    def feedback_stmt(self, tree: Tree) -> None:
        """``feedback u = expr``: a state-feedback law for an input, kept apart from the dynamics."""
        token, node = tree.children
        name = self.variable(token, ("input",))
        if name in self.feedback:
            self.fail(f"duplicate feedback law for input '{name}'", token)
        self.feedback[name] = self.scalar(node, f"feedback '{name}'", STATE_FEEDBACK)
        self.written.feedback[name] = self.writer.text(node, f"feedback '{name}'")

    def equilibrium_stmt(self, tree: Tree) -> None:
        """``equilibrium NAME: x = v, ..., u = w``: every state and input, parameter-only values."""
        token, assignments = tree.children
        name = str(token)
        if name in self.equilibria:
            self.fail(f"duplicate equilibrium '{name}'", token)
        where = f"equilibrium '{name}'"
        given = self.assignments(assignments, ("state", "input"), where)
        self.require_all(given, "state", self.states, where, token)
        self.require_all(given, "input", self.inputs, where, token)
        state = {s.name: given[s.name][0] for s in self.states}
        inputs = {u.name: given[u.name][0] for u in self.inputs}
        self.equilibria[name] = Equilibrium(name, state, inputs, self.loc(token))
        self.written.equilibria[name] = {str(var): self.writer.text(node, f"the value of '{var}' in {where}")
                                         for var, node in (a.children for a in assignments.children)}

    def region_stmt(self, tree: Tree) -> None:
        """``region NAME: x in [lo, hi], ...``: a box over some states and inputs."""
        token, *bounds = tree.children
        name = str(token)
        if name in self.regions:
            self.fail(f"duplicate region '{name}'", token)
        result: dict[str, tuple[sympy.Expr, sympy.Expr]] = {}
        for bound in bounds:
            var, lo_node, hi_node = bound.children
            var_name = self.variable(var, ("state", "input"))
            if var_name in result:
                self.fail(f"'{var_name}' is bounded twice in region '{name}'", var)
            lo = self.scalar(lo_node, f"the lower bound of '{var_name}'", PARAMETERS_ONLY)
            hi = self.scalar(hi_node, f"the upper bound of '{var_name}'", PARAMETERS_ONLY)
            if (hi - lo).xreplace(self.values).is_negative:
                self.fail(f"empty interval for '{var_name}': the lower bound exceeds the upper one", lo_node)
            result[var_name] = (lo, hi)
            self.written.regions.setdefault(name, {})[var_name] = (
                self.writer.text(lo_node, f"the lower bound of '{var_name}'"),
                self.writer.text(hi_node, f"the upper bound of '{var_name}'"))
        self.regions[name] = Region(name, result, self.loc(token))

    def certificate_stmt(self, tree: Tree) -> None:
        """``certificate KIND [at EQUILIBRIUM] [with name = value, ...] [as NAME]``."""
        kind, at, options, name = tree.children
        if str(kind) not in CERTIFICATE_KINDS:
            self.fail(f"unknown certificate kind '{kind}'{did_you_mean(str(kind), CERTIFICATE_KINDS)} "
                      f"(known kinds: {', '.join(CERTIFICATE_KINDS)})", kind)
        if at is not None and str(at) not in self.equilibria:
            hint = did_you_mean(str(at), self.equilibria) or " (declare it before the certificate)"
            self.fail(f"unknown equilibrium '{at}'{hint}", at)
        values: dict[str, object] = {}
        locs: dict[str, Location] = {}
        for option in options.children if options is not None else []:
            key, node = option.children
            if str(key) in values:
                self.fail(f"option '{key}' is given twice", key)
            locs[str(key)] = self.loc(node)
            if isinstance(node, Token):
                values[str(key)] = str(node)[1:-1]
            elif str(key) in STRING_OPTIONS & OPTIONS.get(str(kind), frozenset()):
                # said before its words are read as names (solver = clarabel: not "unknown name")
                self.fail(type_error(str(kind), str(key), None), node)
            else:
                value = self.expression(node, f"option '{key}'", ANY_VARIABLE)
                self.defined(value, node, f"option '{key}'")
                values[str(key)] = value
        request = CertificateRequest(str(kind), None if at is None else str(at), values, self.loc(kind),
                                     option_locs=locs)
        request.name = self.request_name(request, name)
        self.certificates.append(request)

    def request_name(self, request: CertificateRequest, token: Token | None) -> str | None:
        """The name that tells ``request`` apart from earlier ones of its kind at its equilibrium.

        An explicit ``as NAME`` must be new there; without one, the first request keeps no name and
        later ones are named "2", "3", ... in order, unless an earlier unnamed one has the same options.
        (Explicit names are identifiers, so they never look like these numbers.)
        """
        what = request.kind + (f" at {request.at}" if request.at else "")
        same = [r for r in self.certificates if (r.kind, r.at) == (request.kind, request.at)]
        if token is not None:
            for earlier in same:
                if earlier.name == str(token):
                    self.fail(f"duplicate certificate: {what} is already named '{token}' at line "
                              f"{earlier.loc.line}", token)
            return str(token)
        unnamed = [r for r in same if r.name is None or r.name.isdigit()]
        for earlier in unnamed:
            if earlier.options == request.options:
                self.fail(f"duplicate certificate: {what} with the same options is already requested at "
                          f"line {earlier.loc.line}; to compare variants, give each 'as NAME'", request.loc)
        return str(len(unnamed) + 1) if unnamed else None

    def simulate_stmt(self, tree: Tree) -> None:
        """``simulate NAME: from x = v, ... for T [with u = w, ...]``."""
        token, initial, horizon_node, inputs = tree.children
        name = str(token)
        if name in self.scenarios:
            self.fail(f"duplicate scenario '{name}'", token)
        where = f"scenario '{name}'"
        start = self.assignments(initial, ("state",), where)
        self.require_all(start, "state", self.states, where, token)
        horizon = self.scalar(horizon_node, "the horizon", PARAMETERS_ONLY)
        self.in_range(horizon, SCENARIO["horizon"], "the horizon", "T", horizon_node)
        kinds = ("input", "perturbation") if self.perturbation is not None else ("input",)
        given = self.assignments(inputs, kinds, where) if inputs is not None else {}
        epsilon = None
        if self.perturbation is not None and self.perturbation[0].name in given:
            epsilon, eps_token = given.pop(self.perturbation[0].name)
            self.in_range(epsilon, SCENARIO["perturbation"], f"the perturbation '{eps_token}'",
                          str(eps_token), eps_token)
        self.scenarios[name] = Scenario(name, {k: v for k, (v, _) in start.items()}, horizon,
                                        {k: v for k, (v, _) in given.items()}, self.loc(token), epsilon)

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
                    self.fail(f"{self.where} cannot use '{name}', which depends on {_ARTICLE[used]} "
                              f"'{symbol.name}'", token)
            return value
        if kind not in self.scope:
            kinds = [k + "s" for k in ("parameter", "state", "input") if k in self.scope]
            allowed = kinds[0] if len(kinds) == 1 else ", ".join(kinds[:-1]) + " and " + kinds[-1]
            self.fail(f"{self.where} may use only {allowed}; '{name}' is {_ARTICLE[kind]}", token)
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
            if _is_matrix(new):
                self.fail(f"'{name}' must be replaced by a scalar, not {_shape(new)}", replacement)
            if self.names[name][0] == "parameter":
                for used in sorted(new.free_symbols, key=lambda s: s.name):
                    kind = self.names[used.name][0]
                    if kind != "parameter":
                        self.fail(f"parameter '{name}' can be replaced only by an expression of parameters "
                                  f"and numbers, not of {_ARTICLE[kind]} '{used}'", replacement)
            replaced[symbol] = new
        self.written_first(tree, replaced)
        self.computable(self.number_bits(value, replaced), f"{self.where} is too large", tree)
        result = value.xreplace(replaced)
        if not _finite(result) or result.has(sympy.I):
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
        if not any(_is_matrix(v) for v in operands):
            pairs = zip(operators, operands[1:], strict=True)
            signed = [operands[0]] + [-v if op == "-" else v for op, v in pairs]
            return sympy.Add(*signed)
        total = operands[0]
        for op, value in zip(operators, operands[1:], strict=True):
            if _is_matrix(total) != _is_matrix(value) or (_is_matrix(total) and total.shape != value.shape):
                verb = "add" if op == "+" else "subtract"
                self.fail(f"cannot {verb} {_shape(total)} and {_shape(value)}", op)
            total = total + value if op == "+" else total - value
        return total

    def product(self, tree: Tree) -> Value:
        """``a * b / c``: scalar and matrix products; division by non-zero scalars only."""
        operands = [self.visit(child) for child in tree.children[::2]]
        operators = tree.children[1::2]
        for op, value in zip(operators, operands[1:], strict=True):
            if op == "/" and not _is_matrix(value) and value == 0:
                self.fail("division by zero", op)
        if not any(_is_matrix(v) for v in operands):
            factors = [operands[0]] + [sympy.Pow(v, -1) if op == "/" else v
                                       for op, v in zip(operators, operands[1:], strict=True)]
            return sympy.Mul(*factors)
        result = operands[0]
        for op, value in zip(operators, operands[1:], strict=True):
            result = self.multiply(result, value, op) if op == "*" else self.divide(result, value, op)
        return result

    def multiply(self, left: Value, right: Value, op: Token) -> Value:
        """Matrix product (a 1×1 result is a scalar), or scaling by a scalar."""
        if _is_matrix(left) and _is_matrix(right):
            if left.cols != right.rows:
                self.fail(f"cannot multiply {_shape(left)} by {_shape(right)}: inner dimensions "
                          f"{left.cols} and {right.rows} differ", op)
            result = left * right
            return result[0, 0] if result.shape == (1, 1) else result
        return left * right

    def divide(self, left: Value, right: Value, op: Token) -> Value:
        """``value / scalar``."""
        if _is_matrix(right):
            self.fail(f"cannot divide by {_shape(right)}; use inverse(M)", op)
        return left * sympy.Pow(right, -1)

    def neg(self, tree: Tree) -> Value:
        """``-a``."""
        return -self.visit(tree.children[1])

    def power(self, tree: Tree) -> sympy.Expr:
        """``a ^ b`` for scalars, right-associative."""
        base_node, op, exp_node = tree.children
        base, exponent = self.visit(base_node), self.visit(exp_node)
        for value, node in ((base, base_node), (exponent, exp_node)):
            if _is_matrix(value):
                self.fail(f"'^' needs scalars, not {_shape(value)}", node)
        at = exponent.xreplace(self.values)
        self.computable(_power_bits(self.number_bits(base), at), "power too large", op)
        if exponent.is_Rational and not exponent.is_integer and base.is_negative:
            self.fail("a negative number to a fractional power is not real", op)
        result = sympy.Pow(base, exponent)
        if not _finite(result):
            self.fail("undefined power (division by zero?)", op)
        return result

    def index(self, tree: Tree) -> Value:
        """``v[i]`` (entry of a vector, row of a matrix as a vector) or ``M[i, j]``; 0-based."""
        target_node, args = tree.children
        target = self.visit(target_node)
        if not _is_matrix(target):
            self.fail("cannot index a scalar", args)
        if len(args.children) > 2:
            self.fail("at most two indices: M[i, j]", args)
        idx = [self.integer(self.visit(n), n, "an index") for n in args.children]
        for k, (i, size) in enumerate(zip(idx, target.shape, strict=False)):
            if not 0 <= i < size:
                self.fail(f"index {i} is out of range for {_shape(target)}", args.children[k])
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
        if not _is_matrix(values[0]):
            for value, node in zip(values, nodes, strict=True):
                if _is_matrix(value):
                    self.fail(f"a vector's entries must be scalars, not {_shape(value)}", node)
            return sympy.ImmutableMatrix(len(values), 1, values)
        width = values[0].rows
        for value, node in zip(values, nodes, strict=True):
            if not _is_matrix(value) or value.cols != 1 or value.rows != width:
                self.fail(f"each row must be a vector of length {width}, not {_shape(value)}", node)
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
            if _is_matrix(value):
                self.fail(f"{name} needs a scalar, not {_shape(value)}", nodes[0])
            result = SCALAR_FUNCTIONS[name](value)
            if not _finite(result):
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
        if not _is_matrix(value) or (square and value.rows != value.cols):
            self.fail(f"{token} needs a {'square ' if square else ''}matrix, not {_shape(value)}", node)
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
            if _is_matrix(value):
                self.fail(f"diag needs scalars, not {_shape(value)}", node)
        return sympy.ImmutableMatrix(sympy.diag(*values))

    def fn_jacobian(self, token: Token, values: list[Value], nodes: list[Node]) -> Value:
        """``jacobian(f, [x1, x2, ...])``: rows for the entries of f (one row if f is a scalar)."""
        self.arity(token, values, 2)
        f, variables = values
        if _is_matrix(f) and f.cols != 1:
            self.fail(f"jacobian needs a scalar or a vector to differentiate, not {_shape(f)}", nodes[0])
        if not _is_matrix(variables) or variables.cols != 1:
            self.fail(f"jacobian needs a vector of variables, not {_shape(variables)}", nodes[1])
        entries = list(variables)
        if not all(isinstance(v, sympy.Symbol) for v in entries) or len(set(entries)) != len(entries):
            self.fail("jacobian needs distinct names (states, inputs or parameters) to differentiate by",
                      nodes[1])
        column = f if _is_matrix(f) else sympy.ImmutableMatrix([f])
        return sympy.ImmutableMatrix(column.jacobian(entries))


class Writer:
    """Read expression nodes a second time, into the tree of what the user wrote.

    Runs after the :class:`Builder` has checked a statement, so names, shapes and indices are known to
    be valid. It asks the builder for constant integers (indices, sizes), for the sympy value of
    ``det``/``inverse`` of a matrix free of states and inputs, and for ``let`` definitions, which it
    writes on first use.
    """

    def __init__(self, builder: Builder) -> None:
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
        if not _is_matrix(value):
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
