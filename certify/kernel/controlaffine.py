"""Control-affine systems ẋ = f0(x) + Σ_j g_j(x)·u_j with outputs h_i: the Lie derivatives L_{f0}^k h_i and
L_{g_j}L_{f0}^k h_i and the decoupling matrix A_ij = L_{g_j}L_{f0}^{r_i−1}h_i in the exact algebra, and the
obligations about them that the relative-degree, linearizing-law and feedback-linearizability kinds share
(docs/formats.md, ``relative_degree``); and a dynamic extension, read and applied, that the linearizing-law
and model-following kinds share."""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from flint import fmpq

from certify.kernel import numbers as nb
from certify.kernel import obligations as ob
from certify.kernel import schema as sc
from certify.kernel.algebra import Algebra, Quo, det, minors, submatrix
from certify.kernel.closedloop import identity
from certify.kernel.errors import FormatError
from certify.kernel.evaluate import evaluate_parameters
from certify.kernel.expr import Expr, Name, substitute
from certify.kernel.numbers import Value
from certify.kernel.obligations import reject, undecided
from certify.kernel.schema import System, join
from certify.kernel.statements import DEFINED, number

MAX_OUTPUTS, MAX_ORDER, MAX_CHAIN = 6, 8, 4
EXTENSION = ("input", "law", "states", "input_name", "output", "order")  # a dynamic extension's keys


def orders(x: object, path: str, count: int | None = None) -> list[int]:
    """Relative degrees r_i in 1 … MAX_ORDER, at most MAX_OUTPUTS of them (exactly ``count`` when given)."""
    rs = sc.array(x, path, MAX_OUTPUTS, count)
    return [sc.integer(r, sc.join(path, i), 1, MAX_ORDER) for i, r in enumerate(rs)]


@dataclass
class Instance:
    """A control-affine system with outputs: ``d`` holds ``outputs``, ``relative_degree``, ``point``,
    ``rank`` and ``determinant`` as read by a kind, and the Lie derivatives it computes once."""

    system: System
    d: dict[str, Any]
    cache: dict[str, Any] = field(default_factory=dict)

    @property
    def n(self) -> int:
        return len(self.system.states)

    def written(self) -> list[Expr]:
        """f, the outputs, D and the kind's ``d["expressions"]`` (a law, ψ, a witness), as written."""
        determinant = [] if self.d["determinant"] is None else [self.d["determinant"]]
        return [*self.system.dynamics, *self.d["outputs"], *determinant, *self.d.get("expressions", ())]

    @ob.once
    def algebra(self) -> Algebra:
        """The exact algebra of :meth:`written` over the states, inputs and a kind's ``d["variables"]``."""
        names = (*self.system.states, *self.system.inputs, *self.d.get("variables", ()))
        return Algebra(names, evaluate_parameters(self.system.parameters), self.written())

    @ob.once
    def fields(self) -> tuple[list[Quo], list[list[Quo]]]:
        """f0 = f at u = 0 and g_j = ∂f/∂u_j (checked constant in u by ``control_affine``)."""
        alg, n = self.algebra(), self.n
        f = [alg.convert(e) for e in self.system.dynamics]
        g = [[alg.derivative(fi, n + j) for fi in f] for j in range(len(self.system.inputs))]
        us = [alg.q(alg.x(n + j)) for j in range(len(self.system.inputs))]
        return [alg.add(fi, alg.neg(alg.sum(alg.mul(g[j][i], u) for j, u in enumerate(us))))
                for i, fi in enumerate(f)], g

    @ob.once
    def lie_f0(self, i: int, k: int) -> Quo:
        """L_{f0}^k h_i."""
        if k == 0:
            return self.algebra().convert(self.d["outputs"][i])
        return self.algebra().lie(self.lie_f0(i, k - 1), self.fields()[0])

    def lie_g(self, i: int, j: int, k: int) -> Quo:
        """L_{g_j}L_{f0}^k h_i."""
        return self.algebra().lie(self.lie_f0(i, k), self.fields()[1][j])

    @ob.once
    def decoupling(self) -> list[list[Quo]]:
        r = self.d["relative_degree"]
        return [[self.lie_g(i, j, r[i] - 1) for j in range(len(self.system.inputs))] for i in range(len(r))]

    def point(self) -> list[Value]:
        """The algebra's generators at the instantiation's point (every other variable 0)."""
        alg = self.algebra()
        values = [self.d["point"][x] for x in self.system.states] + [fmpq(0)] * (len(alg.states) - self.n)
        return alg.point(values)

    def value(self, q: Quo, point: Sequence[Value]) -> Value:
        """q at ``point`` (from :meth:`point`): exact, or a ball."""
        return nb.div(self.algebra().value(q[0], point), self.algebra().value(q[1], point))


def control_affine(st: Instance) -> tuple[str, str]:
    alg, n, m = st.algebra(), st.n, len(st.system.inputs)
    if not m:
        raise reject("the system has no input")
    g = st.fields()[1]
    for j, k, i in itertools.product(range(m), range(m), range(n)):
        identity(alg, alg.derivative(g[j][i], n + k), f"∂²f_{i + 1}/∂u_{j + 1}∂u_{k + 1} ≡ 0")
    for i, h in enumerate(st.d["outputs"]):
        q = alg.convert(h)
        for k in range(m):
            identity(alg, alg.derivative(q, n + k), f"∂h_{i + 1}/∂u_{k + 1} ≡ 0")
    return "exact", f"f = f0(x) + Σ g_j(x)·u_j exactly ({m} input(s)), and the outputs do not depend on u"


def lower_orders(st: Instance) -> tuple[str, str]:
    alg, r = st.algebra(), st.d["relative_degree"]
    for i, ri in enumerate(r):
        for k, j in itertools.product(range(ri - 1), range(len(st.system.inputs))):
            identity(alg, st.lie_g(i, j, k), f"L_g{j + 1} L_f0^{k} h_{i + 1} ≡ 0")
        zero = [alg.zero(q) for q in st.decoupling()[i]]
        if all(z is True for z in zero):
            raise reject(f"row {i + 1} of A (L_g L_f0^{ri - 1} h_{i + 1}) is identically 0: r_{i + 1} = {ri} "
                         "is not the relative degree of that output")
        if False not in zero:
            raise undecided(f"row {i + 1} of A is not proved not identically 0")
    return "exact", ("L_{g_j} L_{f0}^k h_i ≡ 0 for every j and k < r_i − 1 (exact identities), and no row "
                     "of A is identically 0")


def defined_at_point(st: Instance) -> None:
    """Reject (exactly 0) or leave undecided (a ball holding 0) unless every denominator written in f, the
    outputs, D and the kind's expressions is non-zero at the point: the written expressions, not their
    reduced quotients (x/x is undefined at 0, and sin(2x) − 2·sin(x)·cos(x) is 0 everywhere)."""
    alg = st.algebra()
    for e in st.written():
        alg.convert(e)
    point = st.point()
    for den in alg.dens:
        v = alg.value(den, point)
        if nb.sign(v) == 0:
            raise reject(f"the denominator {alg.show(den)} is 0 at the point: the expressions are not "
                         "defined there")
        if nb.sign(v) is None:
            raise undecided(f"the denominator {alg.show(den)} is not proved non-zero at the point "
                            f"({nb.show(v)})")


def rank_at_point(st: Instance) -> tuple[str, str]:
    defined_at_point(st)
    alg, a, rank = st.algebra(), st.decoupling(), st.d["rank"]
    if not 0 <= rank <= min(len(a), len(a[0])):
        raise reject(f"rank {rank} is not between 0 and {min(len(a), len(a[0]))}")
    if rank == 0:
        return "exact", "rank ≥ 0 at the point (nothing to show)"
    point = st.point()
    for rows, cols in minors(a, rank):
        v = st.value(det(alg, submatrix(a, rows, cols)), point)
        if nb.sign(v) not in (0, None):
            where = ", ".join(f"{x} = {number(st.d['point'][x])}" for x in st.system.states)
            return ob.method_of([v]), (f"the minor of rows {[i + 1 for i in rows]}, columns "
                                       f"{[j + 1 for j in cols]} of A is {nb.show(v)} ≠ 0 at {where}")
    raise undecided(f"no {rank}×{rank} minor of A is proved non-zero at the point")


def determinant(st: Instance) -> tuple[str, str]:
    alg, a, d = st.algebra(), st.decoupling(), st.d["determinant"]
    if d is None:
        if len(a) == len(a[0]) and st.d["rank"] == len(a):
            raise reject("A is square and of full rank at the point: its determinant must be given")
        return "exact", "no determinant claimed (A is not square or not of full rank)"
    if len(a) != len(a[0]):
        raise reject("a determinant is claimed, but A is not square")
    identity(alg, alg.add(det(alg, a), alg.neg(alg.convert(d))), "det A(x) ≡ D(x)")
    return "exact", f"det A(x) ≡ D(x) = {st.d['determinant_text']} (exact identity)"


def constant_determinant(st: Instance) -> bool:
    """Whether the instantiation's D is a constant."""
    n, d = st.algebra().convert(st.d["determinant"])
    return bool(n.is_constant() and d.is_constant())


def has_poles(st: Instance) -> bool:
    """Whether an expression as written divides by a non-constant denominator, so that a statement over the
    states holds only where they are defined (each is converted here: the statement does not depend on
    which obligations ran)."""
    alg = st.algebra()
    for e in st.written():
        alg.convert(e)
    return bool(alg.dens)


def where_defined(st: Instance, joiner: str) -> tuple[str, str]:
    """``joiner`` + "(the expressions are) defined" as a (short, long) pair when the expressions have a pole,
    else empty: "at every state" + where_defined(st, " where")."""
    return (f"{joiner} {DEFINED.short}", f"{joiner} {DEFINED.long}") if has_poles(st) else ("", "")


def regular_set(st: Instance) -> tuple[str, str]:
    """Where the verified det A ≡ D is not 0, as a scope (short, long): every state when D is a (non-zero)
    constant, and only where the expressions are defined when one has a denominator that is not a
    constant."""
    text = st.d["determinant_text"]
    if constant_determinant(st):
        short, long = where_defined(st, " where")
        return f"at every state{short}", f"at every state{long} (det A(x) ≡ {text})"
    short, long = where_defined(st, " and")
    return f"where det A(x) ≠ 0{short}", f"at every state where det A(x) = {text} is not 0{long}"


def extended(system: System, ext: Mapping[str, Any]) -> System:
    """The system with ``ext['input']`` replaced by ψ and the chain ν' = ν1, …, ν_{q−1}' = w."""
    k = system.inputs.index(ext["input"])
    dynamics = [substitute(e, {ext["input"]: ext["law"]}) for e in system.dynamics]
    chain = [Name(s) for s in ext["states"][1:]] + [Name(ext["input_name"])]
    return dataclasses.replace(
        system, states=(*system.states, *ext["states"]), dynamics=(*dynamics, *chain),
        inputs=(*system.inputs[:k], ext["input_name"], *system.inputs[k + 1:]), feedback={},
        dynamics_text=(*system.dynamics_text, *ext["states"][1:], ext["input_name"]))


def read_extension(x: object, path: str, system: System, params: list[str]) -> dict[str, Any] | None:
    """A dynamic extension (docs/formats.md, ``linearizing_law``; ``None`` for none): the input ψ replaces,
    its law, the chain's fresh states and new input, the output whose derivative it solves and its order."""
    if x is None:
        return None
    e = sc.fields(x, path, EXTENSION)
    u = sc.identifier(e["input"], join(path, "input"))
    if u not in system.inputs:
        raise FormatError(f"{join(path, 'input')}: '{u}' is not an input of the system")
    sp = join(path, "states")
    states = [sc.identifier(s, join(sp, i)) for i, s in enumerate(sc.array(e["states"], sp, MAX_CHAIN))]
    new = sc.identifier(e["input_name"], join(path, "input_name"))
    taken = {*params, *system.states, *system.inputs}
    for name, p in [*[(s, join(sp, i)) for i, s in enumerate(states)], (new, join(path, "input_name"))]:
        if name in taken or name == "pi":
            raise FormatError(f"{p}: '{name}' is already a name of the system")
        taken.add(name)
    if not states:
        raise FormatError(f"{sp}: the extension needs at least one state")
    allowed = [*params, *system.states, *states, *(v for v in system.inputs if v != u)]
    text = sc.string(e["law"], join(path, "law"))
    return {"input": u, "states": states, "input_name": new,
            "law": sc.expression(text, join(path, "law"), allowed),
            "output": sc.integer(e["output"], join(path, "output"), 1, MAX_OUTPUTS) - 1,
            "order": sc.integer(e["order"], join(path, "order"), 1, MAX_ORDER)}
