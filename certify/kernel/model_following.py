"""Model-following control certificates (docs/formats.md, ``model_following``): the time-scaled high gain
of the process loop against a bounded perturbation, and the peaking bounds.

Setting (seed 002 §3.2): m chains of integrators of lengths r_1, …, r_m (N = Σ r_i), ξ̇ = Aξ + B(v + Δ) with
(A, B) their Brunovsky form, built by the kernel; a nominal gain K, and for ε in (0, 1] the scaling
D = diag(ε^(r_i−1), …, ε, 1) per chain and the process loop's gain K_ε. The perturbation is a hypothesis:
‖Δ(t)‖ ≤ δ + L·‖e(t)‖ along the error e the loop acts on. Obligations (exact unless said):

- ``equilibrium``: the named equilibrium (the set point) is one of the plant as written, f(x*, u*) = 0
  exactly (each input given by the system's feedback law where it has one): the one fact about the plant
  the kind checks; the chains are a hypothesis (a ``linearizing_law`` certificate proves them).
- ``scaling``: ε·D⁻¹(A − B·K_ε)·D = A − B·K, so ζ = D⁻¹e obeys ζ̇ = (A − BK)ζ/ε + BΔ (D⁻¹B = B).
- ``P_bounds``: 0 < p_min, p_min·I ⪯ P ⪯ p_max·I (LDLᵀ).
- ``decrease``: λ > 0, q > 0, and Q = −((A − BK)ᵀP + P(A − BK)) has Q ⪰ 2λ·P and Q ⪰ q·I; the model's
  P_M ≻ 0 has (A − BK)ᵀP_M + P_M(A − BK) ⪯ 0.
- ``coupling``: β ≥ 0 and BᵀP²B ⪯ β²·I, i.e. ‖PB‖ ≤ β.
- ``eps_star``: ε ≤ 1 and ε < ε* = q/(2Lβ) (ε* = 1 when Lβ = 0), exactly.
- ``bounds``: σ = (1 − 2Lβε/q)·λ/ε, r = β·δ/(σ·p_min), and κ ≥ 0 with κ²·p_min ≥ p_max.
- ``peaking`` (balls): for the initial error box |e_i(0)| ≤ w_i, c(P, w) = Σ|P_ij|·w_i·w_j ≥ max eᵀPe on
  it, g_j(P) = K_j·P⁻¹·K_jᵀ, W = β·δ/(σ·√p_min): M_j ≥ √(c(P_M, w)·g_j(P_M)) + √g_j(P)·W/ε and
  H_j ≥ √g_j(P)·(√c(P, D⁻¹w) + W)/ε; and, exactly, h_j = Σ_i |K_ε,ji|·w_i.

Conclusion. With V = ζᵀPζ, θ = 1 − 2Lβε/q and Q ⪰ 2θλ·P + (1 − θ)q·I: V̇ ≤ −(2θλ/ε)·V + 2β‖ζ‖·δ, as
‖Δ‖ ≤ δ + L‖ζ‖ (‖e‖ ≤ ‖ζ‖ when ε ≤ 1); so w = √V has ẇ ≤ −σ·w + β·δ/√p_min, w(t) ≤ e^(−σt)·w(0) +
W·(1 − e^(−σt)) (comparison lemma), and ‖e(t)‖ ≤ κ·e^(−σt)·‖D⁻¹e(0)‖ + r for all t ≥ 0: exponentially
stable when δ = 0, else ultimately bounded by r, and ‖e(t)‖ ≤ r for all t when e(0) = 0. The same P, λ, q,
β hold for every ε' in (0, 1] below ε*, so K_ε' = K·D_ε'⁻¹/ε' gives the same conclusions (σ, r for ε').
Model following (the simpler design: v = −Kξ̃* − K_ε·ξ̃ with the model ξ* started at
the plant's state, so ξ̃ = ξ − ξ* starts at 0, and the model's error ξ̃* = ξ* − ξ_d obeys ξ̃̇* = (A − BK)ξ̃*
from e(0), so ξ̃*ᵀP_Mξ̃* never grows): |v_j(t)| ≤ M_j for all t ≥ 0, by |K_j x| ≤ √(xᵀPx·g_j(P)) and
K_ε·ξ̃ = K·ζ/ε. High gain (v =
−K_ε(ξ − ξ_d)): |v_j(t)| ≤ H_j for all t ≥ 0, and |v_j(0)| = h_j at a vertex of the box; where h_j > M_j,
the high gain peaks above every value the model-following input takes.

A declared model mismatch (the optional ``mismatch`` block: a parameter p of the system is ``actual`` in
the plant where the laws use its value, the outputs and the extension ψ of the linearizing law, a box X of
the extended states, bounds m, γ and s; then δ = 0). In the nominal chart ξ = φ(x) = (h_i, L_f0 h_i, …)
of the extended system (ψ keeps the nominal p), the plant gives ξ̇ = ∂φ/∂x·f_plant = Aξ + Bv + Δ_m with
Δ_m = ∂φ/∂x·(f_plant − f) on *every* coordinate of the chains, so ė = (A − BK_ε)e + BΔ + Δ_m and ζ = D⁻¹e
obeys ζ̇ = (A − BK)ζ/ε + BΔ + D⁻¹Δ_m: a lower coordinate k of a chain of length r_i enters with the factor
ε^−(r_i−1−k). The obligation ``mismatch`` (balls, after ``coupling``):

- X holds the equilibrium (its extension states at 0), exactly;
- f is affine in p and ∂f/∂p free of the inputs (exact identities: ∂²f/∂p² ≡ 0, ∂²f/∂p∂u_j ≡ 0), so
  Δ_m = (actual − nominal)·∂φ/∂x·∂f/∂p at the laws' p, whatever the inputs;
- |Δ_m,c| ≤ m_c on X for every coordinate c: one ball evaluation on X with p set exactly first, every
  denominator proved non-zero on X (rejected when a point of X, its centre or a face centre, has
  |Δ_m,c| > m_c);
- γ² ≥ c(P, D⁻¹m) = Σ|P_ij|·(m_i/d_i)·(m_j/d_j), and P ⪰ s²·D² (LDLᵀ) with s > 0.

Then, while x(t) ∈ X: 2ζᵀP·D⁻¹Δ_m ≤ 2√V·√((D⁻¹Δ_m)ᵀP(D⁻¹Δ_m)) ≤ 2√V·γ (Cauchy–Schwarz in the P inner
product; the quadratic form's maximum on the box |w_c| ≤ m_c/d_c is at most c(P, D⁻¹m)), so ẇ ≤ −σw + γ,
w(t) ≤ e^(−σt)·w(0) + (γ/σ)(1 − e^(−σt)); and ‖e‖² = ζᵀD²ζ ≤ V/s². Hence on every interval [0, T) on which
the state stays in X, ‖e(t)‖ ≤ κ·e^(−σt)·‖D⁻¹e(0)‖ + r with r = γ/(σ·s), κ² s² ≥ p_max (``bounds``), and
the peaking bounds hold with W = γ/σ. Without a mismatch the constants are today's: p_e = p_min in place
of s² (P ⪰ p_min·I ⪰ p_min·D² as ε ≤ 1), W = β·δ/(σ·√p_min), r = β·δ/(σ·p_min), the same checks and
words (certificates without the block read and verify as before). Whether the state stays in X is not
proved: a track checks it along its run (evidence).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property

from flint import arb, fmpq, fmpq_mat, fmpq_mpoly

from certify.kernel import controlaffine as ca
from certify.kernel import numbers as nb
from certify.kernel import obligations as ob
from certify.kernel import schema as sc
from certify.kernel.algebra import Quo
from certify.kernel.closedloop import closed_loop, identity, require_ordinary
from certify.kernel.controlaffine import MAX_OUTPUTS, orders
from certify.kernel.covers import Box, at_most, balls, definite
from certify.kernel.equilibrium import at_rest
from certify.kernel.errors import FormatError
from certify.kernel.evaluate import evaluate, evaluate_parameters
from certify.kernel.expr import Name, substitute
from certify.kernel.linalg import chains, charge_elimination, charge_product, scaled_identity
from certify.kernel.numbers import Value
from certify.kernel.obligations import reject, undecided
from certify.kernel.schema import System, join
from certify.kernel.statements import MODEL_FOLLOWING, equilibrium, fill, number

KEYS = ("equilibrium", "relative_degree", "gain", "epsilon", "high_gain", "perturbation", "P", "P_model",
        "constants", "overshoot", "initial_error", "peaks")
CONSTANTS = ("lambda", "q", "p_min", "p_max", "beta")
PEAKS = ("model_following", "high_gain")
BOUNDS = ("eps_star", "decay_rate", "ultimate_bound", "overshoot")
CLAIMS = (*BOUNDS, "peak_model_following", "peak_high_gain", "peak_high_gain_start")
ORDER = ("equilibrium", "scaling", "P_bounds", "decrease", "coupling", "eps_star", "bounds", "peaking")
ORDER_MISMATCH = (*ORDER[:5], "mismatch", *ORDER[5:])
MISMATCH = ("parameter", "actual", "outputs", "extension", "region", "bounds", "gamma", "sqrt_p_e")
THETA = "θ"  # the plant's value of the mismatched parameter, a variable of the algebra (no name of a system)


@dataclass(frozen=True)
class Mismatch:
    """A declared model mismatch (the module docstring): the plant's parameter ``parameter`` is ``actual``
    where the laws use ``nominal``; ``lie`` is the extended system with the plant's parameter the variable
    θ, the outputs and the chains' orders; |Δ_c| ≤ bounds[c] on the box ``region`` of its states."""

    parameter: str
    nominal: fmpq
    actual: fmpq
    lie: ca.Instance
    region: list[tuple[fmpq, fmpq]]
    bounds: list[fmpq]
    gamma: fmpq
    root: fmpq  # s, with P ⪰ s²·D²


@dataclass(frozen=True)
class Instance:
    """What a ``model_following`` certificate says (the module docstring names each part)."""

    system: System
    equilibrium: str
    eq: dict[str, str]  # {at} and {eq}: the set point's words
    r: list[int]
    gain: fmpq_mat
    epsilon: fmpq
    high_gain: fmpq_mat
    delta: fmpq
    lipschitz: fmpq
    p: fmpq_mat
    p_model: fmpq_mat
    constants: dict[str, fmpq]
    overshoot: fmpq
    widths: list[fmpq]
    peaks: dict[str, list[fmpq]]
    mismatch: Mismatch | None

    @cached_property
    def brunovsky(self) -> tuple[fmpq_mat, fmpq_mat]:
        return chains(self.r)

    @cached_property
    def scaling(self) -> list[fmpq]:
        """The diagonal of D."""
        return [self.epsilon ** (ri - 1 - k) for ri in self.r for k in range(ri)]

    @cached_property
    def eps_star(self) -> fmpq | None:
        """q/(2Lβ); none when Lβ = 0."""
        c = self.constants
        lb = self.lipschitz * c["beta"]
        return None if lb == 0 else c["q"] / (2 * lb)

    @cached_property
    def decay_rate(self) -> fmpq:
        """σ = (1 − 2Lβε/q)·λ/ε, rejected unless q > 0 and σ > 0."""
        c = self.constants
        sigma = (1 - 2 * self.lipschitz * c["beta"] * self.epsilon / c["q"]) * c["lambda"] / self.epsilon \
            if c["q"] > 0 else fmpq(0)
        if not sigma > 0:
            raise reject(f"σ = (1 − 2Lβε/q)·λ/ε is not > 0 (q = {number(c['q'])}, λ = {number(c['lambda'])})")
        return sigma

    @cached_property
    def p_e(self) -> fmpq:
        """p_e with ‖e‖² ≤ V/p_e: s² under a mismatch (P ⪰ s²·D²), else p_min (P ⪰ p_min·I ⪰ p_min·D²)."""
        c = self.constants
        if not c["p_min"] > 0:
            raise reject(f"p_min = {number(c['p_min'])} is not > 0")
        return c["p_min"] if self.mismatch is None else self.mismatch.root ** 2

    @cached_property
    def ultimate_bound(self) -> fmpq:
        """r = β·δ/(σ·p_min), or γ/(σ·s) under a mismatch (where δ = 0)."""
        if self.mismatch is not None:
            return self.mismatch.gamma / (self.decay_rate * self.mismatch.root)
        return self.constants["beta"] * self.delta / (self.decay_rate * self.p_e)

    def level(self) -> arb:
        """W ≥ lim sup √V: β·δ/(σ·√p_min), or γ/σ under a mismatch."""
        if self.mismatch is not None:
            return arb(self.mismatch.gamma / self.decay_rate)
        c = self.constants
        return arb(c["beta"] * self.delta / self.decay_rate) / arb(c["p_min"]).sqrt()

    @cached_property
    def start(self) -> list[fmpq]:
        """h_j = Σ_i |K_ε,ji|·w_i: the high-gain input at t = 0 from the worst vertex of the box."""
        k = self.high_gain.table()
        return [sum((abs(x) * w for x, w in zip(row, self.widths, strict=True)), fmpq(0)) for row in k]


def _level(p: fmpq_mat, widths: list[fmpq]) -> arb:
    """√(Σ|P_ij|·w_i·w_j), at least √(eᵀPe) for every |e_i| ≤ w_i."""
    t = p.table()
    return arb(sum((abs(t[i][j]) * wi * wj for i, wi in enumerate(widths) for j, wj in enumerate(widths)),
                   fmpq(0))).sqrt()


def _gains(k: fmpq_mat, p: fmpq_mat) -> list[arb]:
    """√(K_j·P⁻¹·K_jᵀ) for each row K_j: the largest |K_j x| on {xᵀPx ≤ 1}."""
    charge_elimination(p)
    if p.det() == 0:
        raise reject("P or P_M is singular")
    inv = p.inv()
    return [arb(sum((row[i] * inv[i, t] * row[t] for i in range(len(row)) for t in range(len(row))),
                    fmpq(0))).sqrt() for row in k.table()]


def _equilibrium(st: Instance) -> tuple[str, str]:
    """The set point is an equilibrium of the plant as written: f(x*, u*) = 0 exactly."""
    return at_rest(st.system, st.equilibrium, closed_loop(st.system))


def _scaling(st: Instance) -> tuple[str, str]:
    a, b = st.brunovsky
    n = a.nrows()
    d, d_inv = fmpq_mat(n, n), fmpq_mat(n, n)
    for i, x in enumerate(st.scaling):
        d[i, i], d_inv[i, i] = x, 1 / x
    charge_product(st.high_gain, d)
    residual = st.epsilon * d_inv * (a - b * st.high_gain) * d - (a - b * st.gain)
    for i in range(n):
        for j in range(n):
            if residual[i, j] != 0:
                raise reject(f"entry [{i}][{j}] of ε·D⁻¹(A − B·K_ε)·D − (A − B·K) is "
                             f"{number(residual[i, j])}, not 0: K_ε is not the time-scaled K·D⁻¹/ε")
    return "exact", (f"ε·D⁻¹(A − B·K_ε)·D = A − B·K exactly, D = diag(ε^(r_i−1), …, 1) per chain, "
                     f"ε = {number(st.epsilon)}")


def _semidefinite(m: fmpq_mat, what: str) -> None:
    definite(m, f"{what} is not positive semidefinite", semidefinite=True, after=" < 0")


def _p_bounds(st: Instance) -> tuple[str, str]:
    c, n = st.constants, st.p.nrows()
    if not c["p_min"] > 0:
        raise reject(f"p_min = {number(c['p_min'])} is not > 0")
    _semidefinite(st.p - scaled_identity(n, c["p_min"]), "P − p_min·I")
    _semidefinite(scaled_identity(n, c["p_max"]) - st.p, "p_max·I − P")
    return "exact", f"p_min·I ⪯ P ⪯ p_max·I with p_min = {number(c['p_min'])}, p_max = {number(c['p_max'])}"


def _decrease(st: Instance) -> tuple[str, str]:
    a, b = st.brunovsky
    closed, lam, q = a - b * st.gain, st.constants["lambda"], st.constants["q"]
    if not (lam > 0 and q > 0):
        raise reject(f"λ = {number(lam)} and q = {number(q)} are not both > 0")
    charge_product(st.p, closed)
    minus_q = -(closed.transpose() * st.p + st.p * closed)
    _semidefinite(minus_q - 2 * lam * st.p, "Q − 2λ·P, Q = −((A − BK)ᵀP + P(A − BK)),")
    _semidefinite(minus_q - scaled_identity(closed.nrows(), q), "Q − q·I")
    definite(st.p_model, "P_M is not positive definite", after=" ≤ 0")
    charge_product(st.p_model, closed)
    _semidefinite(-(closed.transpose() * st.p_model + st.p_model * closed), "−((A − BK)ᵀP_M + P_M(A − BK))")
    return "exact", (f"(A − BK)ᵀP + P(A − BK) ⪯ −2λ·P and ⪯ −q·I with λ = {number(lam)}, q = {number(q)}; "
                     "(A − BK)ᵀP_M + P_M(A − BK) ⪯ 0 with P_M ≻ 0")


def _coupling(st: Instance) -> tuple[str, str]:
    _, b = st.brunovsky
    beta = st.constants["beta"]
    if not beta >= 0:
        raise reject(f"β = {number(beta)} is not ≥ 0")
    charge_product(st.p, b)
    pb = st.p * b
    _semidefinite(scaled_identity(b.ncols(), beta ** 2) - pb.transpose() * pb, "β²·I − BᵀP²B")
    return "exact", f"‖PB‖ ≤ β = {number(beta)}"


def _quotients(mm: Mismatch, r: list[int]) -> list[Quo]:
    """Δ_c/(actual − nominal) = ∂ξ_c/∂x·∂f/∂θ for each coordinate c of the chains, rejected unless f is
    affine in θ and ∂f/∂θ is free of the inputs (exact identities): then Δ = ∂ξ/∂x·(f_plant − f) exactly."""
    lie = mm.lie
    alg, n, m = lie.algebra(), lie.n, len(lie.system.inputs)
    rate = [alg.derivative(alg.convert(e), n + m) for e in lie.system.dynamics]  # ∂f/∂θ
    for i, d in enumerate(rate):
        identity(alg, alg.derivative(d, n + m), f"∂²f_{i + 1}/∂{mm.parameter}² ≡ 0")
        for j, u in enumerate(lie.system.inputs):
            identity(alg, alg.derivative(d, n + j), f"∂²f_{i + 1}/∂{mm.parameter}∂{u} ≡ 0")
    return [alg.lie(lie.lie_f0(i, k), rate) for i, ri in enumerate(r) for k in range(ri)]


def _values(mm: Mismatch, quotients: list[Quo], box: list[tuple[fmpq, fmpq]]) -> list[Value]:
    """Δ_c on the box (exact or balls), θ set to the nominal value exactly before the balls ((θ − 2)·x at
    θ = 2 is 0, not a ball); undecided unless every denominator is proved non-zero there."""
    alg, n, m = mm.lie.algebra(), mm.lie.n, len(mm.lie.system.inputs)
    pairs: Box = [(lo, hi) for lo, hi in box]
    point = alg.point([*balls(pairs), *[fmpq(0)] * m, mm.nominal])
    at: dict[str | int, int | fmpq] = {str(alg.x(n + m)): mm.nominal}

    def value(p: fmpq_mpoly) -> Value:
        return alg.value(p.subs(at), point)
    for den in alg.dens:
        if nb.sign(value(den)) in (0, None):
            raise undecided(f"the denominator {alg.show(den)} is not proved non-zero on X")
    return [nb.mul(nb.div(value(q[0]), value(q[1])), mm.actual - mm.nominal) for q in quotients]


def enclosures(mm: Mismatch, r: list[int]) -> list[Value]:
    """Δ_c on X for each coordinate c of the chains, exact or a ball (:func:`_quotients`, :func:`_values`)."""
    return _values(mm, _quotients(mm, r), mm.region)


def _witness(mm: Mismatch, quotients: list[Quo], c: int) -> str | None:
    """A point of X (its centre, the centres of its faces) where |Δ_c| > m_c is proved, described."""
    centre = [(lo + hi) / 2 for lo, hi in mm.region]
    faces = (centre[:i] + [end] + centre[i + 1:] for i, pair in enumerate(mm.region) for end in pair)
    for x in [centre, *faces]:
        v = _values(mm, quotients, [(xi, xi) for xi in x])[c]
        if 1 in (nb.sign(nb.sub(v, mm.bounds[c])), nb.sign(nb.sub(nb.neg(v), mm.bounds[c]))):
            at = ", ".join(f"{name} = {number(xi)}" for name, xi in zip(mm.lie.system.states, x, strict=True))
            return f"|Δ_{c + 1}| = |{nb.show(v)}| > m_{c + 1} = {number(mm.bounds[c])} at {at}"
    return None


def _mismatch(st: Instance) -> tuple[str, str]:
    """X holds the equilibrium; |Δ_c| ≤ m_c on X (:func:`enclosures`); γ² ≥ c(P, D⁻¹m); P ⪰ s²·D²."""
    mm = st.mismatch
    assert mm is not None
    state, _ = st.system.equilibria[st.equilibrium]
    params = evaluate_parameters(st.system.parameters)
    at_eq = [evaluate(e, params) for e in state] + [fmpq(0)] * (len(mm.region) - len(state))
    for x, (lo, hi), at in zip(mm.lie.system.states, mm.region, at_eq, strict=True):
        if not (isinstance(at, fmpq) and lo <= at <= hi):
            raise reject(f"the region X does not contain the equilibrium: {x} = {nb.show(at)} is not in "
                         f"[{number(lo)}, {number(hi)}]")
    quotients = _quotients(mm, st.r)
    for c, v in enumerate(_values(mm, quotients, mm.region)):
        what = f"|Δ_{c + 1}| ≤ m_{c + 1} on X"
        try:
            at_most(v, mm.bounds[c], what)
            at_most(nb.neg(v), mm.bounds[c], what)
        except ob.Outcome as o:
            witness = None if o.verdict == "rejected" else _witness(mm, quotients, c)
            if witness is not None:
                raise reject(f"{what} fails: {witness}", "rigorous") from None
            raise
    t = st.p.table()
    w = [b / d for b, d in zip(mm.bounds, st.scaling, strict=True)]
    level = sum((abs(t[i][j]) * wi * wj for i, wi in enumerate(w) for j, wj in enumerate(w)), fmpq(0))
    if not (mm.gamma >= 0 and mm.gamma ** 2 >= level):
        raise reject(f"γ = {number(mm.gamma)} is not ≥ √c(P, D⁻¹m) = √{number(level)}")
    d2 = fmpq_mat(len(w), len(w))
    for i, di in enumerate(st.scaling):
        d2[i, i] = di ** 2
    _semidefinite(st.p - d2 * mm.root ** 2, "P − s²·D²")
    return "rigorous", (f"with {mm.parameter} = {number(mm.actual)} in the plant and {number(mm.nominal)} in "
                        f"the laws, |Δ_c| ≤ m = ({', '.join(number(b) for b in mm.bounds)}) on X (ball "
                        f"arithmetic; f affine in {mm.parameter}, exactly), γ = {number(mm.gamma)} ≥ "
                        f"√c(P, D⁻¹m), P ⪰ s²·D² with s = {number(mm.root)}")


def _eps_star(st: Instance) -> tuple[str, str]:
    eps, star = st.epsilon, st.eps_star
    if star is None:
        return "exact", f"ε = {number(eps)} ≤ 1, and Lβ = 0: no bound on ε"
    if not eps < star:
        raise reject(f"ε = {number(eps)} is not below ε* = q/(2Lβ) = {number(star)}")
    return "exact", f"ε = {number(eps)} < ε* = q/(2Lβ) = {number(star)}"


def _bounds(st: Instance) -> tuple[str, str]:
    c, kappa = st.constants, st.overshoot
    p_e = ("p_min", "β·δ/(σ·p_min)") if st.mismatch is None else ("s²", "γ/(σ·s)")
    if not (kappa >= 0 and kappa ** 2 * st.p_e >= c["p_max"]):
        raise reject(f"the overshoot κ = {number(kappa)} is not ≥ √(p_max/{p_e[0]})")
    return "exact", (f"σ = (1 − 2Lβε/q)·λ/ε = {number(st.decay_rate)}, r = {p_e[1]} = "
                     f"{number(st.ultimate_bound)}, κ = {number(kappa)} ≥ √(p_max/{p_e[0]})")


def _peaking(st: Instance) -> tuple[str, str]:
    eps, w = arb(st.epsilon), st.level()
    model = _level(st.p_model, st.widths)
    scaled = _level(st.p, [x / d for x, d in zip(st.widths, st.scaling, strict=True)])
    for j, (g_model, g) in enumerate(zip(_gains(st.gain, st.p_model), _gains(st.gain, st.p), strict=True)):
        at_most(g_model * model + g * w / eps, st.peaks["model_following"][j],
                f"M_{j + 1} ≥ √(c(P_M, w)·g(P_M)) + √g(P)·W/ε")
        at_most(g * (scaled + w) / eps, st.peaks["high_gain"][j], f"H_{j + 1} ≥ √g(P)·(√c(P, D⁻¹w) + W)/ε")
    shown = {key: ", ".join(number(x) for x in v) for key, v in st.peaks.items()}
    starts = ", ".join(number(x) for x in st.start)
    return "rigorous", (f"|v_j| ≤ ({shown['model_following']}) under model following and ≤ "
                        f"({shown['high_gain']}) under high gain; h = ({starts})")


_CHECKS = {"equilibrium": _equilibrium, "scaling": _scaling, "P_bounds": _p_bounds, "decrease": _decrease,
           "coupling": _coupling, "mismatch": _mismatch, "eps_star": _eps_star, "bounds": _bounds,
           "peaking": _peaking}


def _list(x: object, path: str) -> list[fmpq]:
    return [sc.rational(v, join(path, i)) for i, v in enumerate(sc.array(x, path, MAX_OUTPUTS))]


def _shown(v: object) -> str:
    if isinstance(v, list):
        return "[" + ", ".join(number(x) for x in v) + "]"
    if v is None:
        return "null"
    assert isinstance(v, fmpq)
    return number(v)


_CLAIMS = ob.Claims(
    lambda st: {"eps_star": st.eps_star, "decay_rate": st.decay_rate, "ultimate_bound": st.ultimate_bound,
                "overshoot": st.overshoot, "peak_model_following": st.peaks["model_following"],
                "peak_high_gain": st.peaks["high_gain"], "peak_high_gain_start": st.start},
    {"eps_star": lambda x, path: None if x is None else sc.rational(x, path),
     **dict.fromkeys(BOUNDS[1:], sc.rational), "peak_model_following": _list, "peak_high_gain": _list,
     "peak_high_gain_start": _list},
    "the claims are ε*, σ, r and h as the kernel computed them, and the overshoot and the peaks it checked",
    show=_shown)


def _mismatch_words(st: Instance) -> tuple[str, str]:
    """The mismatch as a scope (short, long): empty without one."""
    mm = st.mismatch
    if mm is None:
        return "", ""
    p, a, nominal = mm.parameter, number(mm.actual), number(mm.nominal)
    box = ", ".join(f"{x} ∈ [{number(lo)}, {number(hi)}]"
                    for x, (lo, hi) in zip(mm.lie.system.states, mm.region, strict=True))
    ext = mm.lie.d["extension"]
    chart = (f"ξ = (h_i, L_f h_i, …) of the outputs h = ({', '.join(mm.lie.d['outputs_text'])})"
             + ("" if ext is None else f" of the system extended by {ext['input']} = ψ, the certificate's"))
    return (f", with {p} = {a} in the plant ({nominal} in the laws), while the state stays in X",
            f"; the plant's {p} is {a} where the laws use {nominal}, which adds Δ_m = ∂ξ/∂x·(f_plant − f) to "
            f"every coordinate of the chains (ė = (A − BK_ε)e + BΔ + Δ_m, {chart}): f is affine in {p} and "
            f"∂f/∂{p} is free of the inputs (exact "
            f"identities), and |Δ_m| ≤ m = ({', '.join(number(b) for b in mm.bounds)}) per coordinate on the "
            f"box X = {{{box}}} of the extended states, which holds the equilibrium (ball arithmetic); with "
            f"γ = {number(mm.gamma)} ≥ √c(P, D⁻¹m) and P ⪰ s²·D², s = {number(mm.root)}, the bounds below "
            "hold on every interval of time on which the state stays in X")


def _statement(st: Instance) -> tuple[str, str]:
    starts, mfc, mm = st.start, st.peaks["model_following"], st.mismatch
    peaking = [str(j + 1) for j in range(len(starts)) if starts[j] > mfc[j]]
    listed = {key: ", ".join(number(x) for x in v) for key, v in
              {"box": st.widths, "mfc": mfc, "hg": st.peaks["high_gain"], "start": starts}.items()}
    values: dict[str, str | tuple[str, str]] = {
        **st.eq, **listed, "r": ", ".join(map(str, st.r)), "eps": number(st.epsilon),
        "delta": number(st.delta), "L": number(st.lipschitz), "sigma": number(st.decay_rate),
        "bound": number(st.ultimate_bound), "kappa": number(st.overshoot),
        "stability": "exponentially stable" if st.delta == 0 and mm is None else "ultimately bounded",
        "which": "exponentially stable when δ = 0 and ultimately bounded otherwise" if mm is None else
        "ultimately bounded while the state stays in X", "mismatch": _mismatch_words(st),
        "eps_star": "every ε in (0, 1]" if st.eps_star is None or st.eps_star > 1 else
        f"every ε in (0, {number(st.eps_star)})",
        "peaking": (f"high-gain input(s) {', '.join(peaking)} exceed at t = 0 every value the "
                    "model-following input takes" if peaking else
                    "no high-gain input is proved to exceed the model-following bound")}
    return fill("model_following", MODEL_FOLLOWING, values)


def read_mismatch(x: object, path: str, system: System, r: list[int]) -> Mismatch:
    """The ``mismatch`` block: the extended system with the plant's parameter the variable θ (ψ keeps the
    nominal value), the region over its states, the bounds m and γ, s."""
    d = sc.fields(x, path, MISMATCH)
    params = [name for name, _ in system.parameters]
    name = sc.identifier(d["parameter"], join(path, "parameter"))
    if name not in params:
        raise FormatError(f"{join(path, 'parameter')}: '{name}' is not a parameter of the system")
    nominal = evaluate_parameters(system.parameters)[name]
    if not isinstance(nominal, fmpq):
        raise FormatError(f"{join(path, 'parameter')}: '{name}' is not a rational parameter")
    ext = ca.read_extension(d["extension"], join(path, "extension"), system, params)
    plant = dataclasses.replace(system, dynamics=tuple(substitute(e, {name: Name(THETA)})
                                                       for e in system.dynamics))
    lifted = plant if ext is None else ca.extended(plant, ext)
    op = join(path, "outputs")
    texts = [sc.string(e, join(op, i)) for i, e in enumerate(sc.array(d["outputs"], op, MAX_OUTPUTS, len(r)))]
    outputs = [sc.expression(t, join(op, i), [*params, *system.states]) for i, t in enumerate(texts)]
    rp, n = join(path, "region"), sum(r)
    if len(lifted.states) != n:
        raise FormatError(f"{rp}: the chains have {n} coordinates, the extended system {len(lifted.states)} "
                          "states")
    box = sc.fields(d["region"], rp, lifted.states)
    region = []
    for x in lifted.states:
        xp = join(rp, x)
        lo, hi = (sc.rational(v, join(xp, i)) for i, v in enumerate(sc.array(box[x], xp, 2, 2)))
        if not lo <= hi:
            raise FormatError(f"{join(rp, x)}: the lower bound is above the upper")
        region.append((lo, hi))
    bp = join(path, "bounds")
    bounds = [sc.rational(v, join(bp, i)) for i, v in enumerate(sc.array(d["bounds"], bp, n, n))]
    lie = ca.Instance(lifted, {"outputs": outputs, "relative_degree": r, "determinant": None,
                               "variables": [THETA], "outputs_text": texts, "extension": ext})
    gamma, root = (sc.rational(d[k], join(path, k)) for k in ("gamma", "sqrt_p_e"))
    if not root > 0:
        raise FormatError(f"{join(path, 'sqrt_p_e')}: s = {number(root)} is not > 0")
    return Mismatch(name, nominal, sc.rational(d["actual"], join(path, "actual")), lie, region, bounds, gamma,
                    root)


def _spec(cert: Mapping[str, object], system: System, path: str) -> ob.Spec:
    """The shape of a certificate: with a ``mismatch`` block, its key and obligation too."""
    inst = cert.get("instantiation")
    if isinstance(inst, dict) and "mismatch" in inst:
        return (*KEYS, "mismatch"), CLAIMS, ORDER_MISMATCH
    return KEYS, CLAIMS, ORDER


def instantiate(cert: Mapping[str, object], system: System, path: str) -> Instance:
    require_ordinary(system, "model_following")
    ip = join(path, "instantiation")
    inst = sc.fields(cert["instantiation"], ip, KEYS, ("mismatch",))
    eq = sc.string(inst["equilibrium"], join(ip, "equilibrium"))
    if eq not in system.equilibria:
        raise FormatError(f"{join(ip, 'equilibrium')}: the system declares no equilibrium '{eq}'")
    r = orders(inst["relative_degree"], join(ip, "relative_degree"))
    m, n = len(r), sum(r)
    pp = join(ip, "perturbation")
    pert = sc.rational_fields(inst["perturbation"], pp, ("delta", "lipschitz"))
    wp = join(ip, "initial_error")
    widths = [sc.rational(v, join(wp, i)) for i, v in enumerate(sc.array(inst["initial_error"], wp, n, n))]
    if min(widths + list(pert.values())) < 0:
        raise FormatError(f"{ip}: δ, L and the initial error's half-widths must be ≥ 0")
    kp = join(ip, "peaks")
    peaks = {key: [sc.rational(v, join(join(kp, key), j))
                   for j, v in enumerate(sc.array(x, join(kp, key), m, m))]
             for key, x in sc.fields(inst["peaks"], kp, PEAKS).items()}
    p, p_model = (sc.symmetric(inst[key], join(ip, key), n) for key in ("P", "P_model"))
    eps = sc.rational(inst["epsilon"], join(ip, "epsilon"))
    if not 0 < eps <= 1:
        raise FormatError(f"{join(ip, 'epsilon')}: ε = {eps} is not in (0, 1]")
    gain, high_gain = (sc.rationals(inst[key], join(ip, key), m, n) for key in ("gain", "high_gain"))
    constants = sc.rational_fields(inst["constants"], join(ip, "constants"), CONSTANTS)
    mismatch = None
    if "mismatch" in inst:
        mismatch = read_mismatch(inst["mismatch"], join(ip, "mismatch"), system, r)
        if pert["delta"] != 0 or min(mismatch.bounds) < 0:
            raise FormatError(f"{join(ip, 'mismatch')}: with a mismatch δ must be 0 (the mismatch is the "
                              "perturbation's constant part) and its bounds ≥ 0")
    return Instance(system, eq, equilibrium(system, eq), r, gain, eps,
                    high_gain, pert["delta"], pert["lipschitz"], p, p_model, constants,
                    sc.rational(inst["overshoot"], join(ip, "overshoot")), widths, peaks, mismatch)


KIND = ob.Kind(_spec, instantiate, _CHECKS, _CLAIMS, _statement)
