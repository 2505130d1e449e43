"""Sliding-mode certificates (docs/formats.md, ``sliding_mode``): a first-order sliding mode with a dynamic
sliding variable (seed 002, Theorem 3) and the super-twisting algorithm with gain scaling μ (seed 002,
Theorem 4; Moreno and Osorio's quadratic form), under a perturbation Δ(x) that may depend on the state
the control acts on (an algebraic loop) and, through exogenous states, on time.

The sliding variable s = σ(x) = Σ aⱼxⱼ is linear; it is solved for one state z_s (a_{z_s} ≠ 0). Every
other state but the integral state v belongs to a block: an *exogenous* block E with V_E = eᵀPe and
∇V_E·f ≡ 0 exactly (e.g. the oscillator generating Δ_t(t)), or an *ISS* block Y with f_Y ≡ A·y + B·s
exactly, −(AᵀP + PA) ⪰ q·I, λmax(P) ≤ λ̄ and r·q² > 4·λ̄·(BᵀP²B)·c², so that V_Y = yᵀPy decreases on
{V_Y = r} while |s| ≤ c. Each block's set {V ≤ r} lies in a box of the certificate (bᵢ² ≥ r·(P⁻¹)ᵢᵢ).

``first_order``: ṡ ≡ −ρ·sign(s) + Δ. On Λ = {|s| ≤ c} ∩ blocks' sets, |Δ| ≤ δ < ρ, so d|s|/dt ≤ −(ρ − δ):
Λ is positively invariant and s reaches 0 within c/(ρ − δ).

``super_twisting``: ṡ ≡ −(α1/μ)·⌈s⌋^{1/2} + β·v + Δ and v̇ ≡ −(α2/(2μ²β))·sign(s), ⌈s⌋^{1/2} written
``sqrt(abs(s))*sign(s)``. With w = βv + Δ and ζ = (⌈s⌋^{1/2}, μw), ζ̇ = (A_sζ + B_s·μ²|ζ1|·Δ̇)/(μ|ζ1|)
where A_s = ½[[−α1, 1], [−α2, 0]], B_s = (0, 1). With A_sᵀP_s + P_sA_s = −I exactly, V_μ = ζᵀP_sζ has
V̇_μ = (−|ζ|² + μ²|ζ1|Δ̇·ζᵀ(2P_sB_s))/(μ|ζ1|) and 2ζ1·(P_sζ)₂ = ζᵀMζ, M = [[2p12, p22], [p22, 0]]. On
Γ = {V_μ ≤ k}, k = c·det P_s/p22, max |s| = k(P_s⁻¹)₁₁ = c and max |μw| = (k(P_s⁻¹)₂₂)^{1/2} ≤ W̄. In the
coordinates (block states, s, ζ2), where Λ = Γ ∩ blocks' sets does not depend on μ (the seed's Lemma 1),
μΔ̇ = μ·R0 + R1 with R0 = Σ_{j ≠ z_s, v} (∂ⱼΔ − ∂_{z_s}Δ·aⱼ/a_{z_s})·fⱼ and
R1 = (∂_{z_s}Δ/a_{z_s})·(−α1⌈s⌋^{1/2} + ζ2) (Δ and those fⱼ do not depend on v, which the partition
checks). A cover of the box bounds |R0| ≤ R̄0 and |R1| ≤ R̄1, so for every μ ≤ μ_max,
μ²|Δ̇| ≤ Θ̄ = μ_max²R̄0 + μ_max·R̄1, and (1 − η)I ± Θ̄M ⪰ 0 (exact)
give V̇_μ ≤ −η|ζ|²/(μ|ζ1|) ≤ −η·V_μ^{1/2}/(μλ̄_s^{1/2}) (λmax(P_s) ≤ λ̄_s): Λ is positively invariant and
s and w reach 0 within 2μ(λ̄_s·k)^{1/2}/η, after which v = −Δ/β; the ISS blocks then tend to 0.

Trusted, not checked: the Lyapunov argument for V_μ, which is continuous and differentiable except on
{s = 0}, crossed by every Filippov solution except at the origin (Moreno and Osorio, IEEE TAC 57(4),
2012, Theorem 1 and its proof); the interval bounds use sign ∈ [−1, 1], so they hold on Filippov's
convexification.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property, partial
from typing import Any

from flint import fmpq, fmpq_mat

from certify.kernel import covers, domain
from certify.kernel import numbers as nb
from certify.kernel import obligations as ob
from certify.kernel import schema as sc
from certify.kernel.algebra import Algebra, Quo
from certify.kernel.closedloop import closed_loop, identity
from certify.kernel.errors import FormatError, Undecidable
from certify.kernel.evaluate import evaluate, evaluate_parameters, jacobian_at
from certify.kernel.expr import Call, Expr, Name, map_children, names
from certify.kernel.linalg import scaled_identity
from certify.kernel.numbers import Value
from certify.kernel.obligations import reject
from certify.kernel.schema import System, join
from certify.kernel.statements import FIRST_ORDER, SUPER_TWISTING, fill, number

KEYS = ("law", "sliding", "state", "integral", "perturbation", "gains", "level", "exogenous", "iss",
        "constants", "P_s", "lambda_max", "zeta_bound", "eta", "mu_max", "cover")
#: law → (theorem, gains, constants, obligations, claims): what each law reads, checks and claims.
LAWS: dict[str, tuple[str, tuple[str, ...], tuple[str, ...], tuple[str, ...], tuple[str, ...]]] = {
    "first_order": (FIRST_ORDER, ("rho",), ("delta",),
                    ("partition", "sliding_identity", "exogenous", "iss", "bounds", "gain"),
                    ("s_max", "delta", "reaching_time")),
    "super_twisting": (SUPER_TWISTING, ("alpha1", "alpha2", "mu", "beta"),
                       ("delta", "delta_t", "delta_z", "drift", "loop"),
                       ("partition", "sliding_identity", "integral_identity", "exogenous", "iss", "P_s",
                        "bounds", "gain"),
                       ("P_s", "k", "s_max", "v_max", "delta", "delta_t", "delta_z", "drift", "loop",
                        "mu_max", "eta", "reaching_time")),
}
_STA_ONLY = ("P_s", "lambda_max", "zeta_bound", "eta", "mu_max")


@dataclass
class Block:
    """An exogenous or ISS block as read: its states, P, level r, box bounds (and A, B, q, λ̄ for ISS)."""

    states: list[str]
    P: fmpq_mat
    level: fmpq
    bounds: list[fmpq]
    A: fmpq_mat | None = None
    B: list[fmpq] | None = None
    q: fmpq | None = None
    lambda_max: fmpq | None = None


@dataclass
class Instance:
    """One certificate as read, and what its obligations compute once."""

    system: System
    f: tuple[Expr, ...]
    d: dict[str, Any]
    claims: dict[str, object] = field(default_factory=dict)  # the statement quotes the claimed reaching time
    cache: dict[str, Any] = field(default_factory=dict)

    @property
    def sta(self) -> bool:
        return bool(self.d["law"] == "super_twisting")

    @cached_property
    def params(self) -> dict[str, Value]:
        return evaluate_parameters(self.system.parameters)

    def blocks(self) -> list[Block]:
        return [*self.d["exogenous"], *self.d["iss"]]

    def block_states(self) -> list[str]:
        """The states of every block, in system order: the first coordinates of the cover."""
        inside = {x for b in self.blocks() for x in b.states}
        return [x for x in self.system.states if x in inside]

    def atoms(self) -> tuple[str, str]:
        """Fresh names for sign(s) and |s|^{1/2} in the exact algebra."""
        return self.system.fresh("sign_s"), self.system.fresh("root_s")

    @cached_property
    def algebra(self) -> Algebra:
        return Algebra((*self.system.states, *self.atoms()), self.params,
                       [*self.f, self.d["sliding"], self.d["perturbation"]])

    def quo(self, e: Expr) -> Quo:
        return self.algebra.convert(e)

    def var(self, x: str) -> Quo:
        """A state, or an atom of :meth:`atoms`, in the algebra."""
        return self.quo(Name(x))

    @cached_property
    def coefficients(self) -> list[fmpq]:
        """aⱼ = ∂σ/∂xⱼ, exact (σ is checked linear by ``partition``)."""
        env = {**self.params, **{x: fmpq(0) for x in self.system.states}}
        row = jacobian_at([self.d["sliding"]], env, self.system.states)[0]
        if not all(isinstance(a, fmpq) for a in row):
            raise Undecidable("the coefficients of the sliding variable are not rational")
        return [a for a in row if isinstance(a, fmpq)]

    def rewritten(self, e: Expr) -> Expr:
        """``e`` with sign(σ) and sqrt(abs(σ)) replaced by the atoms of :meth:`atoms` (any argument equal
        to σ in the exact algebra): they are then free generators, so an identity proved is an identity
        for every value they take."""
        alg, (sg, rt) = self.algebra, self.atoms()

        def sliding(arg: Expr) -> bool:
            return alg.zero(alg.add(alg.convert(arg), alg.neg(self.quo(self.d["sliding"])))) is True

        def walk(node: Expr) -> Expr:
            if isinstance(node, Call) and names(node.arg) & set(self.system.states):
                inner = node.arg
                if node.func == "sign" and sliding(inner):
                    return Name(sg)
                if node.func == "sqrt" and isinstance(inner, Call) and inner.func == "abs" \
                        and sliding(inner.arg):
                    return Name(rt)
            return map_children(node, walk)
        return walk(e)

    @ob.once
    def rate(self, x: str) -> Quo:
        """f_x with the atoms of :meth:`rewritten`, in the algebra."""
        return self.quo(self.rewritten(self.f[self.system.states.index(x)]))


def _partition(st: Instance) -> tuple[str, str]:
    s, d = st.system, st.d
    missing = [u for u in s.inputs if u not in s.feedback]
    if missing:
        raise reject(f"input(s) {missing} have no feedback law, so there is no closed loop")
    alg, a = st.algebra, st.coefficients
    linear = alg.sum(alg.mul(alg.num(aj), alg.q(alg.x(j))) for j, aj in enumerate(a))
    identity(alg, alg.add(st.quo(d["sliding"]), alg.neg(linear)), "σ(x) ≡ Σ aⱼxⱼ (a linear sliding variable)")
    zs, v = d["state"], d["integral"]
    if a[s.states.index(zs)] == 0:
        raise reject(f"the sliding variable does not depend on '{zs}', so it cannot be solved for it")
    if v is not None:
        if a[s.states.index(v)] != 0:
            raise reject(f"the sliding variable depends on the integral state '{v}'")
        used = [x for x in s.states if x not in (v, zs) and v in names(st.f[s.states.index(x)])]
        if v in names(d["perturbation"]) or used:
            where = "Δ" if v in names(d["perturbation"]) else f"the rate of {used}"
            raise reject(f"the integral state '{v}' appears in {where}: bounds on Λ must not depend on it")
    integral = "the integral state, " if v else ""
    return "exact", (f"s = σ(x) is linear with coefficient {number(a[s.states.index(zs)])} on '{zs}'; "
                     f"every state is the sliding state, {integral}or in one block (read at schema)")


def _sliding_identity(st: Instance) -> tuple[str, str]:
    """ṡ = Σ aⱼfⱼ is the law's right-hand side: −ρ·sign(s) + Δ, or −(α1/μ)·|s|^{1/2}sign(s) + βv + Δ."""
    alg, a, g = st.algebra, st.coefficients, st.d["gains"]
    sdot = alg.sum(alg.mul(alg.num(aj), st.rate(x)) for x, aj in zip(st.system.states, a, strict=True) if aj)
    sg, rt = (st.var(x) for x in st.atoms())
    delta = st.quo(st.d["perturbation"])
    if not st.sta:
        what, law = "ṡ ≡ −ρ·sign(s) + Δ", alg.add(alg.mul(alg.num(-g["rho"]), sg), delta)
    else:
        what, v = "ṡ ≡ −(α1/μ)·|s|^{1/2}·sign(s) + β·v + Δ", st.var(st.d["integral"])
        law = alg.mul(alg.num(-g["alpha1"] / g["mu"]), alg.mul(rt, sg))
        law = alg.sum([law, alg.mul(alg.num(g["beta"]), v), delta])
    identity(alg, alg.add(sdot, alg.neg(law)), what)
    return "exact", f"{what} (exact, sign(s) and |s|^{{1/2}} as free generators)"


def _integral_identity(st: Instance) -> tuple[str, str]:
    alg, g = st.algebra, st.d["gains"]
    target = alg.mul(alg.num(-g["alpha2"] / (2 * g["mu"] ** 2 * g["beta"])), st.var(st.atoms()[0]))
    identity(alg, alg.add(st.rate(st.d["integral"]), alg.neg(target)), "v̇ ≡ −(α2/(2μ²β))·sign(s)")
    return "exact", "v̇ ≡ −(α2/(2μ²β))·sign(s) (exact)"


def _block_set(st: Instance, b: Block, label: str) -> None:
    """P ≻ 0, r > 0 and the box bᵢ² ≥ r·(P⁻¹)ᵢᵢ that holds {yᵀPy ≤ r}."""
    covers.definite(b.P, f"{label}: P is not positive definite")
    if b.level <= 0:
        raise reject(f"{label}: the level {b.level} is not positive")
    for x, bound, square in zip(b.states, b.bounds, covers.extents(b.P, b.level), strict=True):
        if bound < 0 or bound ** 2 < square:
            raise reject(f"{label}: the bound {bound} of {x} is below max |{x}| = (r·(P⁻¹)ᵢᵢ)^(1/2) = "
                         f"({square})^(1/2) on {{V ≤ {b.level}}}")


def _exogenous(st: Instance) -> tuple[str, str]:
    for k, b in enumerate(st.d["exogenous"]):
        label, n = f"exogenous block {k} ({', '.join(b.states)})", len(b.states)
        _block_set(st, b, label)
        alg, ys, rates = st.algebra, [st.var(x) for x in b.states], [st.rate(x) for x in b.states]
        rate = alg.sum(alg.mul(alg.num(2 * b.P[i, j]), alg.mul(ys[i], rates[j]))
                       for i in range(n) for j in range(n))
        identity(alg, rate, f"{label}: d/dt (eᵀPe) ≡ 0")  # ∇(eᵀPe)·f = 2·eᵀP·f_e
    return "exact", f"{len(st.d['exogenous'])} exogenous block(s): eᵀPe is conserved exactly, its set boxed"


def _iss(st: Instance) -> tuple[str, str]:
    alg, c = st.algebra, st.d["level"]
    sigma = st.quo(st.d["sliding"])
    for i, b in enumerate(st.d["iss"]):
        label = f"ISS block {i} ({', '.join(b.states)})"
        assert b.A is not None and b.B is not None and b.q is not None and b.lambda_max is not None
        n = len(b.states)
        for r, x in enumerate(b.states):
            target = alg.sum([*(alg.mul(alg.num(b.A[r, j]), st.var(y)) for j, y in enumerate(b.states)),
                              alg.mul(alg.num(b.B[r]), sigma)])
            identity(alg, alg.add(st.rate(x), alg.neg(target)), f"{label}: ḟ_{x} ≡ (A·y + B·s)_{r}")
        _block_set(st, b, label)
        if b.q <= 0:
            raise reject(f"{label}: q = {b.q} is not positive")
        covers.definite(-(b.A.transpose() * b.P + b.P * b.A) - scaled_identity(n, b.q),
                        f"{label}: −(AᵀP + PA) ⪰ q·I fails", semidefinite=True)
        covers.definite(b.lambda_max * scaled_identity(n) - b.P, f"{label}: λmax(P) ≤ λ̄ fails",
                        semidefinite=True)
        pb2 = sum((y ** 2 for y in (b.P * fmpq_mat(n, 1, b.B)).entries()), fmpq(0))
        if not b.level * b.q ** 2 > 4 * b.lambda_max * pb2 * c ** 2:
            raise reject(f"{label}: r·q² = {b.level * b.q ** 2} is not above 4·λ̄·|PB|²·c² = "
                         f"{4 * b.lambda_max * pb2 * c ** 2}: yᵀPy may grow on its boundary while |s| ≤ {c}")
    return "exact", (f"{len(st.d['iss'])} ISS block(s): ẏ ≡ A·y + B·s exactly, and yᵀPy decreases on "
                     f"{{yᵀPy = r}} while |s| ≤ {number(c)} (r·q² > 4·λ̄·|PB|²·c²)")


def _k(st: Instance) -> fmpq:
    p = st.d["P_s"]
    if p[1, 1] == 0:
        raise reject("P_s has p22 = 0, so k = c·det P_s/p22 is undefined (P_s is not positive definite)")
    k: fmpq = st.d["level"] * p.det() / p[1, 1]
    return k


def _p_s(st: Instance) -> tuple[str, str]:
    g, p = st.d["gains"], st.d["P_s"]
    a = fmpq_mat(2, 2, [-g["alpha1"] / 2, fmpq(1, 2), -g["alpha2"] / 2, 0])  # A_s
    if a.transpose() * p + p * a != -scaled_identity(2):
        raise reject(f"A_sᵀP_s + P_sA_s = {a.transpose() * p + p * a}, not −I")
    covers.definite(p, "P_s is not positive definite")
    covers.definite(st.d["lambda_max"] * scaled_identity(2) - p, "λmax(P_s) ≤ λ̄_s fails", semidefinite=True)
    wmax2 = _k(st) * p.inv()[1, 1]
    if st.d["zeta_bound"] < 0 or st.d["zeta_bound"] ** 2 < wmax2:
        raise reject(f"the bound W̄ = {st.d['zeta_bound']} of |μw| is below max |μw| on Γ = ({wmax2})^(1/2)")
    return "exact", (f"A_sᵀP_s + P_sA_s = −I and P_s ≻ 0 exactly; on Γ = {{V_μ ≤ k}}, k = {number(_k(st))}: "
                     f"max |s| = c = {number(st.d['level'])}, max |μw| ≤ {number(st.d['zeta_bound'])}")


def box(st: Instance) -> covers.Box:
    """The box the cover covers: each block state's bounds, then s ∈ [−c, c] (then ζ2 ∈ [−W̄, W̄])."""
    bounds = {x: bd for b in st.blocks() for x, bd in zip(b.states, b.bounds, strict=True)}
    ends = [bounds[x] for x in st.block_states()] + [st.d["level"]] + ([st.d["zeta_bound"]] if st.sta else [])
    return [(-e, e) for e in ends]


def _root(s: Value) -> Value:
    """⌈s⌋^{1/2} = sign(s)·|s|^{1/2} of an exact end point."""
    r = nb.apply("sqrt", nb.apply("abs", s))
    return nb.neg(r) if nb.sign(s) == -1 else r


def leaf_env(st: Instance, box: covers.Box) -> dict[str, Value]:
    """The parameters and every state but the integral one as balls on one box of the cover: the block
    states from their coordinates, z_s = (s − Σ_{j ≠ z_s} aⱼxⱼ)/a_{z_s}."""
    s, a, inside = st.system, st.coefficients, st.block_states()
    env: dict[str, Value] = {**st.params, **dict(zip(inside, covers.balls(box), strict=False))}
    sball = covers.balls(box[len(inside):len(inside) + 1])[0]
    rest = nb.sub(sball, covers.dot([a[s.states.index(x)] for x in inside], [env[x] for x in inside]))
    env[st.d["state"]] = nb.div(rest, a[s.states.index(st.d["state"])])
    return env


def _defined(st: Instance, box: covers.Box) -> None:
    """Inconclusive unless every expression of the closed loop as written (the laws substituted) is defined
    on the whole box (see :mod:`~certify.kernel.domain`): the identities were checked on reduced quotients,
    the bounds on Δ alone. For the super-twisting law the integral state is v = (ζ2/μ − Δ)/β there."""
    env = leaf_env(st, box)
    if st.sta:
        g, zeta2 = st.d["gains"], covers.balls(box[-1:])[0]
        delta = domain.enclosure(st.d["perturbation"], env)
        env[st.d["integral"]] = nb.div(nb.sub(nb.div(zeta2, g["mu"]), delta), g["beta"])
    rates = {f"the rate of {x}": f for x, f in zip(st.system.states, st.f, strict=True)}
    written = {**rates, "Δ": st.d["perturbation"], "the sliding variable": st.d["sliding"]}
    domain.defined_on(written, env, f"the box {covers.show_box(box)}")


def leaf_values(st: Instance, box: covers.Box) -> dict[str, Value]:
    """The enclosures on one box of the cover of what the constants bound: Δ, and for the super-twisting
    law R0, R1, the exogenous part of Δ̇ (``delta_t``) and each plant partial derivative of Δ
    (``delta_z <x>``)."""
    s, d, a = st.system, st.d, st.coefficients
    env = leaf_env(st, box)
    zs, v = d["state"], d["integral"]
    out = {"delta": evaluate(d["perturbation"], env)}
    if not st.sta:
        return out
    variables = [x for x in s.states if x != v]
    grad = dict(zip(variables, jacobian_at([d["perturbation"]], env, variables)[0], strict=True))
    others = [x for x in variables if x != zs]
    rates = {x: evaluate(st.f[s.states.index(x)], env) for x in others}
    exo = [x for b in d["exogenous"] for x in b.states]
    a_s = a[s.states.index(zs)]
    weights = [nb.sub(grad[x], nb.mul(grad[zs], a[s.states.index(x)] / a_s)) for x in others]
    out["drift"] = covers.dot(weights, [rates[x] for x in others])
    (lo, hi), zeta2 = box[-2], covers.balls(box[-1:])[0]  # s, then ζ2: the last two coordinates
    root = covers.balls([(_root(lo), _root(hi))])[0]
    out["loop"] = nb.mul(nb.div(grad[zs], a_s), nb.add(nb.mul(-d["gains"]["alpha1"], root), zeta2))
    out["delta_t"] = covers.dot([grad[x] for x in exo], [rates[x] for x in exo])
    out.update({f"delta_z {x}": grad[x] for x in variables if x not in exo})
    return out


_NAMES = {"delta": "Δ", "drift": "R0", "loop": "R1", "delta_t": "∇_eΔ·f_e"}


def _bounds(st: Instance) -> tuple[str, str]:
    constants = st.d["constants"]

    def leaf(label: str, box: covers.Box, path: str) -> None:
        """The written expressions are defined on the leaf, and each enclosure of :func:`leaf_values` is at
        most its constant in size."""
        _defined(st, box)
        for key, value in leaf_values(st, box).items():
            name, _, x = key.partition(" ")
            what = f"|∂Δ/∂{x}| ≤ δ_z" if x else f"|{_NAMES[name]}| ≤ {name}"
            covers.at_most(nb.apply("abs", value), constants[name], f"{what} on {covers.show_box(box)}")

    leaves = covers.walk(st.d["cover"], "cover", box(st), ("bounds",), leaf)
    what = "|Δ| ≤ δ" if not st.sta else "|Δ| ≤ δ, |R0| ≤ R̄0, |R1| ≤ R̄1, δ_t and δ_z"
    return "rigorous", (f"every written expression is defined and {what} on every one of {leaves} leaf boxes "
                        "covering Λ's box (arb)")


def _theta(st: Instance) -> fmpq:
    m, k = st.d["mu_max"], st.d["constants"]
    theta: fmpq = m ** 2 * k["drift"] + m * k["loop"]
    return theta


def _gain(st: Instance) -> tuple[str, str]:
    d, g = st.d, st.d["gains"]
    if not st.sta:
        if not g["rho"] > d["constants"]["delta"]:
            raise reject(f"ρ = {g['rho']} is not above δ = {d['constants']['delta']}: the perturbation can "
                         "hold s away from 0")
        return "exact", f"ρ = {number(g['rho'])} > δ = {number(d['constants']['delta'])}"
    if not 0 < d["eta"] < 1 or not 0 < g["mu"] <= d["mu_max"]:
        raise reject(f"expected 0 < η < 1 and 0 < μ ≤ μ_max, found η = {d['eta']}, μ = {g['mu']}, "
                     f"μ_max = {d['mu_max']}")
    p, theta = d["P_s"], _theta(st)
    m = fmpq_mat(2, 2, [2 * p[0, 1], p[1, 1], p[1, 1], 0])
    for sign in (1, -1):
        covers.definite((1 - d["eta"]) * scaled_identity(2) + sign * theta * m,
                        f"(1 − η)·I {'+' if sign > 0 else '−'} Θ̄·M ⪰ 0 fails (Θ̄ = μ_max²·R̄0 + μ_max·R̄1 = "
                        f"{theta})", semidefinite=True)
    return "exact", (f"for every μ ≤ μ_max = {number(d['mu_max'])}: μ²|Δ̇| ≤ Θ̄ = {number(theta)} and "
                     f"(1 − η)·I ± Θ̄·M ⪰ 0 with η = {number(d['eta'])}: V̇_μ ≤ −η|ζ|²/(μ|ζ1|)")


def _claims(st: Instance, claims: dict[str, object], path: str) -> tuple[str, str]:
    d, g = st.d, st.d["gains"]
    mine: dict[str, object] = {"s_max": d["level"], **d["constants"]}
    if not st.sta:  # the exact reaching-time bound c/(ρ − δ) (none when ρ ≤ δ)
        margin = g["rho"] - d["constants"]["delta"]
        mine["reaching_time"] = None if margin <= 0 else d["level"] / margin
    else:
        mine.update({"P_s": d["P_s"], "k": _k(st), "v_max": d["zeta_bound"] / g["mu"], "mu_max": d["mu_max"],
                     "eta": d["eta"]})
    readers: dict[str, Callable[[object, str], object]] = {
        k: partial(sc.rationals, nrows=2, ncols=2) if k == "P_s" else sc.rational
        for k in LAWS[d["law"]][4] if not (st.sta and k == "reaching_time")}
    table = ob.Claims(lambda _: mine, readers, "", {"P_s": "claims.P_s: not the instantiation's P_s"})
    ob.claims_match(table, st, claims, path)
    if st.sta:  # reaching_time, last: an upper bound of the irrational 2μ(λ̄_s·k)^(1/2)/η
        claimed = sc.rational(claims["reaching_time"], join(path, "reaching_time"))
        t2 = 4 * g["mu"] ** 2 * d["lambda_max"] * _k(st)
        if claimed < 0 or claimed ** 2 * d["eta"] ** 2 < t2:
            raise reject(f"claims.reaching_time: {claimed} is below 2μ(λ̄_s·k)^(1/2)/η = ({t2})^(1/2)/η")
    return "exact", f"the claims {list(LAWS[d['law']][4])} follow exactly from the instantiation"


def _set_text(st: Instance, first: str) -> str:
    """Λ in words: ``first`` (the set of s, or of V_μ), then each block's {yᵀPy ≤ r}."""
    parts = [first]
    for b in st.blocks():
        rows = "; ".join(", ".join(str(x) for x in row) for row in b.P.tolist())
        parts.append(f"{{yᵀPy ≤ {number(b.level)} for y = ({', '.join(b.states)}), P = [{rows}]}}")
    return " ∩ ".join(parts)


def _statement(st: Instance) -> tuple[str, str]:
    d, g = st.d, st.d["gains"]
    converging = [x for b in d["iss"] for x in b.states]
    tend = (", ".join(converging) + (" tends" if len(converging) == 1 else " tend") + " to 0") if converging \
        else "no other state is claimed to converge"
    values = {"s": d["sliding_text"], "c": number(d["level"]), "delta": number(d["constants"]["delta"]),
              "Delta": d["perturbation_text"], "converging": tend,
              "T": number(sc.rational(st.claims["reaching_time"], "claims.reaching_time"))}
    if not st.sta:
        values.update(rho=number(g["rho"]), set=_set_text(st, f"{{|s| ≤ {number(d['level'])}}}"))
        return fill("sliding_mode", FIRST_ORDER, values)
    p = d["P_s"]
    values.update({"set": _set_text(st, f"{{V_μ ≤ {number(_k(st))}}}"), "mu": number(g["mu"]),
                   "mu_range": "(0, ∞)" if _theta(st) == 0 else f"(0, {number(d['mu_max'])}]",
                   "v": d["integral"], "beta": "" if g["beta"] == 1 else f"{number(g['beta'])}·",
                   "over_beta": "" if g["beta"] == 1 else f"/{number(g['beta'])}",
                   "v_max": number(d["zeta_bound"] / g["mu"]),
                   "P_s": f"[{p[0, 0]}, {p[0, 1]}; {p[1, 0]}, {p[1, 1]}]",
                   "alphas": f"α1 = {number(g['alpha1'])}, α2 = {number(g['alpha2'])}"})
    return fill("sliding_mode", SUPER_TWISTING, values)


def _block(x: object, path: str, states: Sequence[str], iss: bool) -> Block:
    keys = ("states", "P", "level", "bounds") + (("A", "B", "q", "lambda_max") if iss else ())
    f, sp = sc.fields(x, path, keys), join(path, "states")
    names_ = [sc.identifier(y, join(sp, i)) for i, y in enumerate(sc.array(f["states"], sp, len(states)))]
    unknown = [y for y in names_ if y not in states]
    if not names_ or unknown:
        raise FormatError(f"{sp}: expected states of the system, found {unknown or 'none'}")
    n = len(names_)

    def vector(key: str) -> list[fmpq]:
        vp = join(path, key)
        return [sc.rational(v, join(vp, i)) for i, v in enumerate(sc.array(f[key], vp, n, n))]

    p, bounds = sc.symmetric(f["P"], join(path, "P"), n), vector("bounds")
    block = Block(names_, p, sc.rational(f["level"], join(path, "level")), bounds)
    if iss:
        block.A, block.B = sc.rationals(f["A"], join(path, "A"), n, n), vector("B")
        block.q, block.lambda_max = (sc.rational(f[k], join(path, k)) for k in ("q", "lambda_max"))
    return block


def instantiate(cert: Mapping[str, object], system: System, path: str) -> Instance:
    """The certificate's instantiation as read (FormatError names the first problem)."""
    ip = join(path, "instantiation")
    inst = sc.fields(cert["instantiation"], ip, KEYS)
    law = _law_name(cert, path)
    if system.fast:
        raise FormatError("sliding_mode is about an ordinary system, not a singularly perturbed one")
    allowed = [name for name, _ in system.parameters] + list(system.states)
    texts = {k: sc.string(inst[k], join(ip, k)) for k in ("sliding", "perturbation")}

    def state(key: str) -> str:
        x = sc.identifier(inst[key], join(ip, key))
        if x not in system.states:
            raise FormatError(f"{join(ip, key)}: '{x}' is not a state of the system")
        return x

    gains = sc.rational_fields(inst["gains"], join(ip, "gains"), LAWS[law][1])
    constants = sc.rational_fields(inst["constants"], join(ip, "constants"), LAWS[law][2])
    level = sc.rational(inst["level"], join(ip, "level"))
    bad = [k for k, v in {**gains, "level": level}.items() if v <= 0]
    if bad:
        raise FormatError(f"{ip}: {bad} must be positive")
    d: dict[str, Any] = {
        "law": law, "sliding": sc.expression(texts["sliding"], join(ip, "sliding"), allowed),
        "sliding_text": texts["sliding"], "perturbation_text": texts["perturbation"],
        "perturbation": sc.expression(texts["perturbation"], join(ip, "perturbation"), allowed),
        "state": state("state"), "integral": state("integral") if law == "super_twisting" else None,
        "gains": gains, "constants": constants, "level": level, "cover": inst["cover"]}
    if law == "first_order" and inst["integral"] is not None:
        raise FormatError(f"{join(ip, 'integral')}: the first-order law has no integral state (null)")
    for key, iss in (("exogenous", False), ("iss", True)):
        bp = join(ip, key)
        d[key] = [_block(b, join(bp, i), system.states, iss)
                  for i, b in enumerate(sc.array(inst[key], bp, len(system.states)))]
    for key in _STA_ONLY:
        kp = join(ip, key)
        if law == "first_order" and inst[key] is not None:
            raise FormatError(f"{kp}: the first-order law has none (null)")
        if law == "super_twisting":
            d[key] = sc.rationals(inst[key], kp, 2, 2) if key == "P_s" else sc.rational(inst[key], kp)
    if law == "super_twisting" and d["P_s"].transpose() != d["P_s"]:
        raise FormatError(f"{join(ip, 'P_s')}: the matrix is not symmetric")
    seen = [d["state"], *([d["integral"]] if d["integral"] is not None else []),
            *(x for b in d["exogenous"] + d["iss"] for x in b.states)]
    twice = sorted({x for x in seen if seen.count(x) > 1})
    left = [x for x in system.states if x not in seen]
    if twice or left:
        raise FormatError(f"{ip}: each state must be the sliding state, the integral state or in one block: "
                          f"{'in two places: ' + str(twice) if twice else 'in none: ' + str(left)}")
    return Instance(system, closed_loop(system), d)


_CHECKS: dict[str, Callable[[Instance], tuple[str, str]]] = {
    "partition": _partition, "sliding_identity": _sliding_identity, "integral_identity": _integral_identity,
    "exogenous": _exogenous, "iss": _iss, "P_s": _p_s, "bounds": _bounds, "gain": _gain}


def _law_name(cert: Mapping[str, object], path: str) -> str:
    """The certificate's law, which selects its theorem, obligations and claims (``LAWS``)."""
    inst = cert.get("instantiation")
    law = inst.get("law") if isinstance(inst, dict) else None
    if not isinstance(law, str) or law not in LAWS:
        raise FormatError(f"{join(path, 'instantiation.law')}: expected one of {list(LAWS)}, found "
                          f"{sc.describe(law)}")
    return law


def _spec(cert: Mapping[str, object], system: System, path: str) -> ob.Spec:
    """The shape of the certificate: its law's obligations and claims."""
    _, _, _, order, claim_keys = LAWS[_law_name(cert, path)]
    return KEYS, claim_keys, order


def _make(cert: Mapping[str, object], system: System, path: str, theorem: str,
          claims: dict[str, object]) -> Instance:
    law = _law_name(cert, path)
    if theorem != LAWS[law][0]:
        raise FormatError(f"{join(path, 'theorem.name')}: the {law} law instantiates '{LAWS[law][0]}'")
    return replace(instantiate(cert, system, path), claims=claims)


KIND = ob.Kind(_spec, _make, _CHECKS, _claims, _statement, theorem=True)
