"""Delay-margin certificates (docs/formats.md, ``delay_margin``).

One input u with a feedback law u = k(x), applied with a delay T: at x* the linearization is
ẋ = A x + B K x(t − T) (A = ∂f/∂x, B = ∂f/∂u, K = ∂k/∂x), with characteristic function
det(sI − A − BK e^{−sT}) = p(s) + q(s) e^{−sT}, p = det(sI − A) and, BK having rank one, q = det(sI − A −
BK) − p (so deg q < deg p: retarded type). Given p + q Hurwitz (stable at T = 0), roots move continuously
with T and reach the imaginary axis only at s = jω, ω > 0 (s = 0 would make p(0) + q(0) = 0), where
|p(jω)| = |q(jω)|: F(ω²) = 0 for the polynomial F(w) = |p(j√w)|² − |q(j√w)|². The certificate isolates
the positive roots of F; at each, e^{−jωT} = −p(jω)/q(jω) gives the first crossing delay T = θ/ω,
θ = π + arg(q(jω)/p(jω)) in (0, 2π); the delay margin T* is the least of them (+∞ without a root).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import cached_property

from flint import acb, arb, fmpq, fmpq_mat, fmpq_poly

from certify.kernel import numbers as nb
from certify.kernel import obligations as ob
from certify.kernel import schema as sc
from certify.kernel.closedloop import require_ordinary
from certify.kernel.equilibrium import at_rest, point
from certify.kernel.errors import FormatError, Undecidable
from certify.kernel.evaluate import jacobian_at
from certify.kernel.expr import Name, Sum
from certify.kernel.linalg import charge_elimination, charge_product, matrices
from certify.kernel.obligations import Outcome, reject, undecided
from certify.kernel.roots import count_roots, hurwitz_failure, positive_part
from certify.kernel.schema import System, join
from certify.kernel.statements import DELAY, equilibrium, fill, number

KEYS = ("equilibrium", "A", "B", "K", "crossings", "delay_margin")
ORDER = ("equilibrium", "linearization", "stable_without_delay", "crossings", "delay_margin")
REFINE_BITS = 110  # each crossing ω² is bisected to this relative width before ω and T are computed


def quasi_polynomial(a: fmpq_mat, b: fmpq_mat, k: fmpq_mat) -> tuple[fmpq_poly, fmpq_poly]:
    """p = det(sI − A) and q = det(sI − A − BK) − p, so that det(sI − A − BK·z) = p + q·z for every z."""
    charge_product(b, k)
    charge_elimination(a)
    p = a.charpoly()
    return p, (a + b * k).charpoly() - p


def crossing_polynomial(p: fmpq_poly, q: fmpq_poly) -> fmpq_poly:
    """F(w) = |p(j√w)|² − |q(j√w)|², without its factors w and with every root made simple: its roots are
    the ω² > 0 where |p(jω)| = |q(jω)|, each a sign change."""
    minus = fmpq_poly([0, -1])
    r = p * p(minus) - q * q(minus)  # even: r(jω) = |p(jω)|² − |q(jω)|² for real p, q
    nb.charge(nb.STEP * (r.degree() + 1) ** 2)
    f = positive_part(fmpq_poly([c * (-1) ** (i // 2) for i, c in enumerate(r.coeffs()) if i % 2 == 0]))
    if f.is_zero():
        raise reject("|p(jω)| = |q(jω)| for every ω: the system is not of retarded type")
    return f // f.gcd(f.derivative())


def _at(p: fmpq_poly, s: acb) -> acb:
    out = acb(0)
    for c in reversed(p.coeffs()):
        out = out * s + acb(arb(c))
    return out


def crossing(f: fmpq_poly, lo: fmpq, hi: fmpq, p: fmpq_poly, q: fmpq_poly) -> tuple[arb, arb]:
    """Balls for ω and for the first delay T = θ/ω at which jω is a root, given that ω² is the only root of
    the square-free ``f`` in (lo, hi] (so f changes sign there): ω² is bisected exactly first."""
    if f(hi) == 0:
        lo = hi
    sign = f(lo) > 0
    while hi - lo > hi / 2**REFINE_BITS:
        nb.charge(nb.STEP * (f.degree() + 1))
        mid = (lo + hi) / 2
        v = f(mid)
        if v == 0:
            lo = hi = mid
        elif (v > 0) == sign:
            lo = mid
        else:
            hi = mid
    with nb.working_precision():
        omega = arb(lo).union(arb(hi)).sqrt()
        jw = acb(0, omega)
        t = (arb.pi() + (_at(q, jw) / _at(p, jw)).arg()) / omega
    if not t.is_finite():
        raise Undecidable(f"the phase at ω ∈ {omega} is not enclosed at the working precision")
    return omega, t


@dataclass
class Instance:
    """One certificate: what it says and what the obligations compute once."""

    system: System
    eq: str | None
    given: dict[str, list[list[sc.Number]]]
    crossings: list[tuple[fmpq, fmpq]]
    margin: tuple[fmpq, fmpq] | None

    @cached_property
    def linear(self) -> dict[str, list[list[nb.Value]]]:
        """The kernel's A, B, K at x*."""
        s, n = self.system, len(self.system.states)
        env = point(s, self.eq)
        jac = jacobian_at(s.dynamics, env, s.states + s.inputs)
        k = jacobian_at([s.feedback[s.inputs[0]]], env, s.states)
        return {"A": [r[:n] for r in jac], "B": [r[n:] for r in jac], "K": k}

    def polynomials(self) -> tuple[fmpq_poly, fmpq_poly]:
        """p and q (inconclusive when A, B or K is irrational)."""
        a, b, k = matrices(*self.linear.values())
        if not (isinstance(a, fmpq_mat) and isinstance(b, fmpq_mat) and isinstance(k, fmpq_mat)):
            raise undecided("needs rational A, B and K, but the linearization has irrational entries")
        return quasi_polynomial(a, b, k)

    @cached_property
    def times(self) -> list[tuple[arb, arb]]:
        """(ω, T) of each crossing, once the crossings are located (inconclusive otherwise)."""
        try:
            p, q, f = _located(self)
        except Outcome:
            raise undecided("not checked: the crossings are not located", "exact") from None
        return [crossing(f, lo, hi, p, q) for lo, hi in self.crossings]


def _equilibrium(st: Instance) -> tuple[str, str]:
    s, u = st.system, st.system.inputs[0]
    method, _ = at_rest(s, st.eq, (*s.dynamics, Sum((("+", s.feedback[u]), ("-", Name(u))))),
                        [f"f_{x}" for x in s.states] + [f"k(x*) − {u}*"], s.states + s.inputs if st.eq is None
                        else ())
    where = "the origin" if st.eq is None else f"equilibrium '{st.eq}'"
    return method, f"f(x*, u*) = 0 and the feedback law gives u* = k(x*) at {where}"


def _linearization(st: Instance) -> tuple[str, str]:
    methods = {ob.compare(label, mine, st.given[label]) for label, mine in st.linear.items()}
    return ("exact" if methods == {"exact"} else "rigorous"), (
        "∂f/∂x, ∂f/∂u and ∂k/∂x at x*, recomputed by forward-mode differentiation, match A, B and K")


def _stable_without_delay(st: Instance) -> tuple[str, str]:
    p, q = st.polynomials()
    failure = hurwitz_failure(p + q)
    if failure is not None:
        raise reject(f"det(sI − A − BK) = {(p + q).str(var='s')} has the Hurwitz determinant "
                     f"Δ_{failure[0]} = {number(failure[1])} ≤ 0: the loop is not stable without delay")
    return "exact", (f"det(sI − A − BK) = p + q = {(p + q).str(var='s')} is Hurwitz (exact Routh–Hurwitz), "
                     f"and deg q = {q.degree()} < deg p = {p.degree()} (retarded type)")


def _located(st: Instance) -> tuple[fmpq_poly, fmpq_poly, fmpq_poly]:
    """p, q and F, after checking that the intervals isolate every positive root of F."""
    p, q = st.polynomials()
    f = crossing_polynomial(p, q)
    for i, (lo, hi) in enumerate(st.crossings):
        if i and lo < st.crossings[i - 1][1]:
            raise reject(f"crossings[{i}] begins before crossings[{i - 1}] ends")
        found = count_roots(f, lo, hi)
        if found != 1:
            raise reject(f"crossings[{i}] = ({lo}, {hi}] holds {found} roots of F(w) = {f.str(var='w')}, "
                         "not 1")
    total = count_roots(f, fmpq(0), None)
    if total != len(st.crossings):
        raise reject(f"F(w) = {f.str(var='w')} has {total} positive root(s), but {len(st.crossings)} "
                     "interval(s) are given")
    return p, q, f


def _crossings(st: Instance) -> tuple[str, str]:
    _, _, f = _located(st)
    return "exact", (f"F(w) = |p(j√w)|² − |q(j√w)|² (square-free part) = {f.str(var='w')} has exactly "
                     f"{len(st.crossings)} root(s) w = ω² > 0, one in each interval (Sturm)")


def _delay_margin(st: Instance) -> tuple[str, str]:
    if not st.crossings or st.margin is None:
        if st.crossings or st.margin is not None:
            raise reject("delay_margin is null (+∞) exactly when there is no crossing")
        _ = st.times  # inconclusive unless the (no) crossings are located
        return "exact", "no root reaches the imaginary axis for any delay: T* = +∞"
    ends, (mlo, mhi) = [nb.bounds(t) for _, t in st.times], st.margin
    lo, hi = min(a for a, _ in ends), min(b for _, b in ends)
    found = f"T* ∈ [{float(lo):.10g}, {float(hi):.10g}] (the least θ/ω over the crossings, in arb)"
    if mhi < lo or mlo > hi:
        raise reject(f"{found} is outside the claimed [{mlo}, {mhi}]", "rigorous")
    if lo < mlo or mhi < hi:
        raise undecided(f"{found} is not inside the claimed [{mlo}, {mhi}]")
    return "rigorous", f"{found} lies in the claimed [{mlo}, {mhi}]"


_CHECKS: dict[str, Callable[[Instance], tuple[str, str]]] = {
    "equilibrium": _equilibrium, "linearization": _linearization,
    "stable_without_delay": _stable_without_delay, "crossings": _crossings, "delay_margin": _delay_margin}


def _interval(x: object, path: str, crossing: bool = False) -> tuple[fmpq, fmpq]:
    """A delay enclosure, 0 < lo ≤ hi, or with ``crossing`` an interval (lo, hi] of ω², 0 ≤ lo < hi."""
    lo, hi = sc.pair(x, path)
    if not (0 <= lo < hi if crossing else 0 < lo <= hi):
        raise FormatError(f"{path}: expected {'0 ≤ lo < hi' if crossing else '0 < lo ≤ hi'}, "
                          f"found [{lo}, {hi}]")
    return lo, hi


_CLAIMS = ob.Claims(lambda st: {"delay_margin": st.margin},
                     {"delay_margin": lambda x, p: None if x == "inf" else _interval(x, p)},
                     "the claim delay_margin is the enclosure that the delay_margin obligation checks",
                     {"delay_margin": "claims.delay_margin: claimed {raw!r}, but the instantiation's is "
                                      "{mine}"}, lambda v: "null (+∞)" if v is None else str(v))


def _statement(st: Instance) -> tuple[str, str]:
    values = {**equilibrium(st.system, st.eq), "input": st.system.inputs[0]}
    if st.margin is None:
        values.update(delays="every delay T ≥ 0", crossing=": no root ever reaches the imaginary axis")
    else:
        lo, hi = st.margin
        first = min(st.times, key=lambda wt: nb.bounds(wt[1])[1])[0] if st.times else None
        at = "" if first is None else f" at ω ≈ {first.mid().str(6, radius=False)}"
        values.update(delays=f"every delay T in [0, {number(lo)})", crossing=f"; at T* ∈ [{number(lo)}, "
                      f"{number(hi)}] a root reaches the imaginary axis{at}")
    return fill("delay_margin", DELAY, values)


def instantiate(cert: Mapping[str, object], system: System, path: str) -> Instance:
    inst = sc.fields(cert["instantiation"], join(path, "instantiation"), KEYS)
    require_ordinary(system, "delay_margin")
    if len(system.inputs) != 1 or system.inputs[0] not in system.feedback:
        raise FormatError(f"delay_margin needs exactly one input, with a feedback law; the system has inputs "
                          f"{list(system.inputs)} and laws for {list(system.feedback)}")
    ip, n = join(path, "instantiation"), len(system.states)
    eq = None if inst["equilibrium"] is None else sc.string(inst["equilibrium"], join(ip, "equilibrium"))
    given = {"A": sc.matrix(inst["A"], join(ip, "A"), n, n), "B": sc.matrix(inst["B"], join(ip, "B"), n, 1),
             "K": sc.matrix(inst["K"], join(ip, "K"), 1, n)}
    cp = join(ip, "crossings")
    crossings = [_interval(x, join(cp, i), crossing=True)
                 for i, x in enumerate(sc.array(inst["crossings"], cp, 2 * sc.MAX_STATES))]
    raw, mp = inst["delay_margin"], join(ip, "delay_margin")
    return Instance(system, eq, given, crossings, None if raw is None else _interval(raw, mp))


KIND = ob.Kind((KEYS, ("delay_margin",), ORDER), instantiate, _CHECKS, _CLAIMS, _statement)
