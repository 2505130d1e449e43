"""Feedback-linearizability certificates (docs/formats.md, ``feedback_linearizable``): the rank and
involutivity test of full-state feedback linearization, recomputed exactly.

For ẋ = f0(x) + g(x)u with one input and n states (f0, g and the affine check from
:mod:`certify.kernel.controlaffine`), ad_f0^0 g = g, ad_f0^k g = [f0, ad_f0^(k−1) g] with
[a, b] = (∂b/∂x)a − (∂a/∂x)b, G = [g, ad_f0 g, …, ad_f0^(n−1) g] and D_(n−1) = span{g, …, ad_f0^(n−2) g},
all in the exact algebra. The kernel checks det G ≡ D (the certificate's expression) and then:

- *yes*: D(x°) ≠ 0 and, for every 0 ≤ i < j ≤ n − 2, det[g, …, ad_f0^(n−2) g, [ad^i g, ad^j g]] ≡ 0, so
  D_(n−1) (of rank n − 1 where D ≠ 0) is involutive there; with a linearizing output h, also
  L_g L_f0^k h ≡ 0 for k < n − 1 and L_g L_f0^(n−1) h(x°) ≠ 0 (relative degree n at x°).
- *no* with a witness: D(x°) ≠ 0, the witness vector ≡ the kernel's [ad^i g, ad^j g], and
  det[g, …, ad_f0^(n−2) g, bracket](x°) ≠ 0: the bracket leaves D_(n−1) at x°.
- *no* by rank: D ≡ 0, so G(x) has rank < n at every x.

Conclusion (Khalil, Nonlinear Systems, 3rd ed., Thm 13.2; Isidori, Thm 4.2.3): feedback linearizable on
a neighbourhood of every state where D ≠ 0 (yes); not on any neighbourhood of x° (no, witness); not on
any open set (no, rank).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping
from typing import Any

from flint import fmpq

from certify.kernel import controlaffine as ca
from certify.kernel import numbers as nb
from certify.kernel import obligations as ob
from certify.kernel import schema as sc
from certify.kernel.algebra import Algebra, Quo, det
from certify.kernel.closedloop import closed_loop, identity, require_ordinary
from certify.kernel.equilibrium import at_rest
from certify.kernel.errors import DomainError, FormatError, Undecidable
from certify.kernel.evaluate import evaluate, evaluate_parameters
from certify.kernel.obligations import Outcome, reject, undecided
from certify.kernel.schema import System, join
from certify.kernel.statements import FEEDBACK_LINEARIZATION, fill, number

KEYS = ("equilibrium", "linearizable", "point", "determinant", "output", "witness")
CLAIMS = ("linearizable",)
ORDER = ("control_affine", "determinant", "rank", "involutive", "output")
MAX_STATES = 6  # algebra.det expands by cofactors


def bracket(alg: Algebra, a: list[Quo], b: list[Quo]) -> list[Quo]:
    """The Lie bracket [a, b] = (∂b/∂x)·a − (∂a/∂x)·b."""
    return [alg.add(alg.lie(bi, a), alg.neg(alg.lie(ai, b))) for ai, bi in zip(a, b, strict=True)]


class Instance(ca.Instance):
    """A :class:`ca.Instance` (``outputs`` is [h] or [], ``expressions`` the witness bracket) with the
    fields ad_f0^k g."""

    @ob.once
    def ad(self, k: int) -> list[Quo]:
        """ad_f0^k g."""
        f0, g = self.fields()
        return g[0] if k == 0 else bracket(self.algebra(), f0, self.ad(k - 1))

    def span(self) -> list[list[Quo]]:
        """g, ad_f0 g, …, ad_f0^(n−2) g: the basis of D_(n−1)."""
        return [self.ad(k) for k in range(self.n - 1)]

    @property
    def yes(self) -> bool:
        return bool(self.d["linearizable"] == "yes")


def _fields_text(k: int) -> str:
    """g, ad_f0 g, …, ad_f0^(k−1) g."""
    return ", ".join(["g", "ad_f0 g", "ad_f0^2 g"][:k]) if k <= 3 else f"g, ad_f0 g, …, ad_f0^{k - 1} g"


def _span_text(n: int) -> str:
    return f"span{{{_fields_text(n - 1)}}}" if n > 1 else "{0}"


def _where(st: Instance) -> str:
    """x° in words, naming the instantiation's equilibrium when x° is its state and f(x°, u*) = 0 exactly
    (:func:`~certify.kernel.equilibrium.at_rest`): the word is said only when it is checked."""
    d, s = st.d, st.system
    where = "x° = (" + ", ".join(f"{x} = {number(d['point'][x])}" for x in s.states) + ")"
    if d["equilibrium"] is not None:
        params = evaluate_parameters(s.parameters)
        values = [evaluate(e, params) for e in s.equilibria[d["equilibrium"]][0]]
        if all(isinstance(v, fmpq) and v == d["point"][x] for v, x in zip(values, s.states, strict=True)):
            try:
                at_rest(s, d["equilibrium"], closed_loop(s))
                where += f", equilibrium '{d['equilibrium']}'"
            except (Outcome, DomainError, Undecidable):
                pass
    return where


def _non_zero(st: Instance, q: Quo, what: str) -> tuple[str, str]:
    """Raise unless q(x°) ≠ 0 (exact, or a ball excluding 0); the method and the value's words."""
    v = st.value(q, st.point())
    sign = nb.sign(v)
    if sign == 0:
        raise reject(f"{what} = 0 at {_where(st)}")
    if sign is None:
        raise undecided(f"{what} = {nb.show(v)} is not proved non-zero at {_where(st)}")
    return ob.method_of([v]), f"{what} = {nb.show(v)} ≠ 0 at {_where(st)}"


def _determinant(st: Instance) -> tuple[str, str]:
    alg = st.algebra()
    columns = [st.ad(k) for k in range(st.n)]  # det Gᵀ = det G: the fields as rows
    identity(alg, alg.add(det(alg, columns), alg.neg(alg.convert(st.d["determinant"]))), "det G(x) ≡ D(x)")
    return "exact", (f"det G(x) ≡ D(x) = {st.d['determinant_text']}, G = [{_fields_text(st.n)}] "
                     "(exact identity)")


def _rank(st: Instance) -> tuple[str, str]:
    alg, text = st.algebra(), st.d["determinant_text"]
    if st.yes or st.d["witness"] is not None:
        ca.defined_at_point(st)
        method, words = _non_zero(st, alg.convert(st.d["determinant"]), "D(x°)")
        return method, f"{words}: G(x) has rank {st.n} on the open set {{D ≠ 0}}, which holds x°"
    z = alg.zero(alg.convert(st.d["determinant"]))
    if z is None:
        raise undecided(f"D = {text} is not proved identically 0 or not")
    if not z:
        raise reject(f"a 'no' without a witness bracket needs det G ≡ 0, but D = {text} is not identically 0")
    return "exact", f"D ≡ 0: G(x) has rank < {st.n} at every x"


def _involutive(st: Instance) -> tuple[str, str]:
    alg, n, w, span = st.algebra(), st.n, st.d["witness"], _span_text(st.n)
    if st.yes:
        if w is not None:
            raise reject("a 'yes' has no witness bracket (witness must be null)")
        if n <= 2:
            return "exact", f"{span} has dimension at most 1: it is involutive (nothing to check)"
        for i, j in itertools.combinations(range(n - 1), 2):
            identity(alg, det(alg, [*st.span(), bracket(alg, st.ad(i), st.ad(j))]),
                     f"det[{_fields_text(n - 1)}, [ad^{i} g, ad^{j} g]] ≡ 0")
        return "exact", (f"det[{_fields_text(n - 1)}, [ad^i g, ad^j g]] ≡ 0 for every 0 ≤ i < j ≤ {n - 2} "
                         f"(exact identities): {span} is involutive wherever D ≠ 0")
    if w is None:
        return "exact", f"not needed: G has rank < {n} everywhere"
    i, j = w["i"], w["j"]
    if not 0 <= i < j <= n - 2:
        raise reject(f"the witness [ad^{i} g, ad^{j} g] needs 0 ≤ i < j ≤ n − 2 = {n - 2}")
    mine, claimed = bracket(alg, st.ad(i), st.ad(j)), [alg.convert(e) for e in w["bracket"]]
    for k, (a, b) in enumerate(zip(mine, claimed, strict=True)):
        identity(alg, alg.add(a, alg.neg(b)), f"component {k + 1} of [ad^{i} g, ad^{j} g] ≡ the witness's")
    method, words = _non_zero(st, det(alg, [*st.span(), claimed]),
                              f"det[{_fields_text(n - 1)}, [ad^{i} g, ad^{j} g]](x°)")
    return method, (f"[ad^{i} g, ad^{j} g] = ({', '.join(w['bracket_text'])}) exactly, and {words}: the "
                    f"bracket is not in {span} at x°")


def _output(st: Instance) -> tuple[str, str]:
    alg, n = st.algebra(), st.n
    if not st.d["outputs"]:
        return "exact", "no linearizing output claimed"
    if not st.yes:
        raise reject("a 'no' has no linearizing output (output must be null)")
    for k in range(n - 1):
        identity(alg, st.lie_g(0, 0, k), f"L_g L_f0^{k} h ≡ 0")
    method, words = _non_zero(st, st.lie_g(0, 0, n - 1), f"L_g L_f0^{n - 1} h(x°)")
    return method, (f"L_g L_f0^k h ≡ 0 for k < {n - 1} (exact identities) and {words}: h = "
                    f"{st.d['outputs_text'][0]} has relative degree {n} at x°")


#: The obligations' checks, by name (the generator tries candidate outputs with ``CHECKS["output"]``).
CHECKS: dict[str, Callable[[Instance], tuple[str, str]]] = {
    "control_affine": ca.control_affine, "determinant": _determinant, "rank": _rank,
    "involutive": _involutive, "output": _output}


_CLAIMS = ob.Claims(lambda st: st.d, {"linearizable": lambda raw, path: raw},
                     "the claim is the instantiation's answer",
                     {"linearizable": "claims.linearizable: claimed {shown}, but the instantiation says "
                                      "'{mine}'"})


def _statement(st: Instance) -> tuple[str, str]:
    d, n, where = st.d, st.n, _where(st)
    span, det = _span_text(n), f"det G(x) ≡ D(x) = {d['determinant_text']}"
    defined = ca.where_defined(st, " and")[1]
    if st.yes:
        short, law = "feedback linearizable near x°", ""
        if d["outputs"]:
            law = (f"; y = {d['outputs_text'][0]} has relative degree {n} at x°, so z = (h, L_f0 h, …, "
                   f"L_f0^{n - 1} h) are linearizing coordinates and u = (v − L_f0^{n} h)/L_g L_f0^{n - 1} h "
                   "a linearizing feedback near x°")
        prop = (f"{det} and {span} is involutive wherever D(x) ≠ 0, so the system is feedback linearizable "
                "(local coordinates z = T(x) and a feedback u = α(x) + β(x)v give ż = Az + Bv with (A, B) in "
                f"Brunovsky form) on a neighbourhood of every state where D(x) ≠ 0{defined}, an open set "
                f"holding {where}{law}")
    elif d["witness"] is not None:
        i, j = d["witness"]["i"], d["witness"]["j"]
        short = "not feedback linearizable near x°"
        vector = ", ".join(d["witness"]["bracket_text"])
        prop = (f"{det} is not 0 at {where}, but [ad^{i} g, ad^{j} g] = ({vector}) is not in {span} at x°: "
                "that distribution is not involutive on any neighbourhood of x°, so the system is not "
                "feedback linearizable on any neighbourhood of x°")
    else:
        where_defined = ca.where_defined(st, " where")
        short = f"not feedback linearizable on any open set{where_defined[0]}"
        prop = (f"det G(x) ≡ 0: G(x) has rank < {n} at every x{where_defined[1]}, so the system is not "
                f"feedback linearizable on any open set{where_defined[1]}")
    values = {"short": short, "n": str(n), "property": prop}
    return fill("feedback_linearizable", FEEDBACK_LINEARIZATION, values)


def _witness(x: object, path: str, n: int, allowed: list[str]) -> dict[str, Any] | None:
    if x is None:
        return None
    w, bp = sc.fields(x, path, ("i", "j", "bracket")), join(path, "bracket")
    texts = [sc.string(e, join(bp, k)) for k, e in enumerate(sc.array(w["bracket"], bp, n, n))]
    return {"i": sc.integer(w["i"], join(path, "i"), 0, MAX_STATES),
            "j": sc.integer(w["j"], join(path, "j"), 0, MAX_STATES), "bracket_text": texts,
            "bracket": [sc.expression(t, join(bp, k), allowed) for k, t in enumerate(texts)]}


def instantiate(cert: Mapping[str, object], system: System, path: str) -> Instance:
    ip = join(path, "instantiation")
    inst = sc.fields(cert["instantiation"], ip, KEYS)
    require_ordinary(system, "feedback_linearizable")
    n = len(system.states)
    if len(system.inputs) != 1:
        raise FormatError(f"feedback_linearizable is about one input; the system has {len(system.inputs)}")
    if n > MAX_STATES:
        raise FormatError(f"feedback_linearizable checks systems of at most {MAX_STATES} states, not {n}")
    eq = None if inst["equilibrium"] is None else sc.string(inst["equilibrium"], join(ip, "equilibrium"))
    if eq is not None and eq not in system.equilibria:
        raise FormatError(f"{join(ip, 'equilibrium')}: the system has no equilibrium '{eq}'")
    if inst["linearizable"] not in ("yes", "no"):
        raise FormatError(f"{join(ip, 'linearizable')}: expected 'yes' or 'no', found "
                          f"{sc.describe(inst['linearizable'])}")
    allowed = [name for name, _ in system.parameters] + list(system.states)
    pp, dp, op = join(ip, "point"), join(ip, "determinant"), join(ip, "output")
    point = sc.rational_fields(inst["point"], pp, system.states)
    det_text = sc.string(inst["determinant"], dp)
    out_texts = [] if inst["output"] is None else [sc.string(inst["output"], op)]
    d: dict[str, Any] = {
        "equilibrium": eq, "linearizable": inst["linearizable"], "point": point, "determinant_text": det_text,
        "determinant": sc.expression(det_text, dp, allowed), "outputs_text": out_texts,
        "outputs": [sc.expression(t, op, allowed) for t in out_texts],
        "witness": _witness(inst["witness"], join(ip, "witness"), n, allowed)}
    d["expressions"] = d["witness"]["bracket"] if d["witness"] else []
    return Instance(system, d)


KIND = ob.Kind((KEYS, CLAIMS, ORDER), instantiate, CHECKS, _CLAIMS, _statement)
