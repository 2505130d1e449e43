"""Higher-order super-twisting certificates (docs/formats.md, ``host``): Theorem 1 of Laghrouche, Harmouche
and Chitour (seed 002, §4.2.1 and appendix C, with its constants re-derived) for an explicit homogeneous pair
(u0, V1), and the tolerance of Theorem 2 to a perturbation of the integral channel.

The system is the chain ż_i = z_{i+1} (i < r), ż_r = k_P·u0(z) + k_I·ξ, ξ̇ = −k_I·∂_rV1(z), with
V1 = I^e. Weights p_1 … p_{r+1} in arithmetic progression of step κ < 0 with p_1 + (r + 1)κ = 0 (so
q = p_{r+1} = −κ); I is homogeneous of degree 2q/e and u0 of degree q, for the dilation z_i ↦ λ^{p_i}z_i.

Exact part, per orthant σ of the z-signs: with z_j = σ_j·t_j^{D_j} (t_j ≥ 0, D_j the least common denominator
of the powers of |z_j|), |z_j| = t_j^{D_j} and sign(z_j) = σ_j, every expression becomes a polynomial in the
t_j, ξ and atoms (a non-integer power of a polynomial, or sign(P)·|P|^a); the kernel checks the three rates as
identities there, with ∂_rI computed from I's monomials (C¹: every exponent of t_j is 0 or at least D_j, and
∂_jI agrees across t_j = 0 between the two orthants), and the degrees monomial by monomial (a sin, cos, tan,
exp or log of a non-constant argument has none). The written expressions are read with their domain: no
denominator may vanish (z/z is not 1 at z = 0), and every power's base is > 0 off z = 0 (Orthant.defined).
On each face z_S = 0 (sign(z_j) = 0 there, not σ_j) the written expressions must be the orthant's at t_S = 0
(Orthant.on_faces): sign(z)² − 1 is 0 in every orthant but −1 on z = 0.

Interval part (homogeneity extends each inequality from the unit sphere N = 1 of the homogeneous norm
N = max_i |x_i|^{1/p_i} to every point but the origin), on covers of the faces |z_j| = 1 (z-sphere) and of
|z_j| = 1 or |ξ| = 1 ((z, ξ)-sphere), orthant by orthant:

    I > 0,   L = Σ_{i<r} ∂_iV1·z_{i+1} + k_P·∂_rV1·u0 ≤ −c·V1^{1/2},   u0² ≤ Z2·V1,   |z_r·∂_rV1| ≤ Z1·V1,
    |z_r·ξ| ≤ Zm·V^{3/2},   |∂_ξW| ≤ Zξ·V,   Ẇ⁺ ≤ −d·W^{2/3},   Ẇ⁺ + δ*·|∂_ξW| ≤ −(d/2)W^{2/3}

(V = V1 + ξ²/2, W = V^{3/2} − A·z_r·ξ, ∂_ξW = (3/2)V^{1/2}ξ − A·z_r), and exactly c, A, d, δ* > 0 and
A·Zm ≤ 1/2. Why (the kernel trusts this argument, docs/formats.md): V̇ = L, and Ẇ = (3/2)V^{1/2}L −
A(k_P·u0·ξ + k_I·ξ²) + A·k_I·z_r·∂_rV1 ≤ Ẇ⁺ off S = {z = 0}, where Ẇ⁺ = V1^{1/2}(−(3/2)c·V^{1/2} +
A·k_P·Z2^{1/2}|ξ| + A·k_I·Z1·V1^{1/2}) − A·k_I·ξ² (the bounds above, at every z ≠ 0 by homogeneity) or, on a
box where I > 0, Ẇ's own enclosure; Ẇ⁺ and W^{2/3} have the degree 2p_{r+1}, so Ẇ ≤ −d·W^{2/3} everywhere
off S, ½V^{3/2} ≤ W ≤ (3/2)V^{3/2} (A·Zm ≤ 1/2), and W reaches 0 within 3W(0)^{1/3}/d; with ξ̇ perturbed by
|ρ(t)| ≤ δ ≤ δ*, Ẇ gains ∂_ξW·ρ ≤ δ*·|∂_ξW| (of the degree 2p_{r+1} too; Zξ·V bounds it, Zξ is reported),
so Ẇ ≤ −(d/2)W^{2/3}. W is continuous, C¹ off S, and trajectories meet S ∖ {0} only at isolated times (there
ż_r = k_I·ξ ≠ 0).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property, partial, reduce
from typing import Any

from flint import fmpq, fmpq_mpoly

from certify.kernel import covers
from certify.kernel import numbers as nb
from certify.kernel import obligations as ob
from certify.kernel import schema as sc
from certify.kernel.algebra import Algebra, Quo
from certify.kernel.closedloop import closed_loop, identity, require_ordinary
from certify.kernel.domain import nonnegative_power
from certify.kernel.errors import DomainError, FormatError, Undecidable
from certify.kernel.evaluate import evaluate, evaluate_parameters
from certify.kernel.expr import Call, Expr, Name, Neg, Num, Pow, Prod, Sum, map_children, names, nodes
from certify.kernel.numbers import Value
from certify.kernel.obligations import reject, undecided
from certify.kernel.schema import System, join
from certify.kernel.statements import HOST, fill, number

KEYS = ("chain", "integral", "weights", "gains", "inner", "root", "u0", "constants", "z_covers", "zxi_covers")
CONSTANTS = ("c", "Z1", "Z2", "Zm", "Zxi", "A", "d", "delta_star")
ORDER = ("weights", "structure", "homogeneity", "smooth", "z_sphere", "zxi_sphere", "constants")
CLAIMS = CONSTANTS
RATES = ("c", "d", "delta_star")  # the constants the leaves bound from above (left + k·right ≤ 0)
MAX_CHAIN = 4


@dataclass(frozen=True)
class Atom:
    """A non-polynomial factor of an orthant form: base^q (base > 0 where read) or sign(base)·|base|^q."""

    base: Expr
    q: fmpq
    signed: bool


@dataclass(frozen=True)
class Instance:
    """A ``host`` instantiation as read, and what several obligations compute from it once."""

    system: System
    f: tuple[Expr, ...]  # the closed loop
    chain: list[str]
    xi: str
    weights: list[fmpq]
    gains: dict[str, fmpq]
    constants: dict[str, fmpq]
    root: fmpq
    texts: dict[str, str]  # I and u0 as written (the statement quotes them)
    inner: Expr
    u0: Expr
    trees: dict[str, object]  # z_covers and zxi_covers

    @property
    def r(self) -> int:
        return len(self.chain)

    @cached_property
    def params(self) -> dict[str, Value]:
        return evaluate_parameters(self.system.parameters)

    @cached_property
    def written(self) -> dict[str, Expr]:
        """I, u0 and the rates as written, under the names the details give them."""
        return {"inner": self.inner, "u0": self.u0,
                **{f"the rate of {x}": self.f[self.system.states.index(x)] for x in (*self.chain, self.xi)}}

    @cached_property
    def t(self) -> list[str]:
        """The names of the orthant coordinates t_j."""
        return [self.system.fresh(f"t_{z}") for z in self.chain]

    @cached_property
    def powers(self) -> list[int]:
        """D_j: the least common denominator of the exponents of |z_j| (1 when none)."""
        def den(node: Expr, z: str) -> int:
            if isinstance(node, Pow) and _is_abs_of(node.base, z):
                return int(_exponent(node, self.params).q)
            return 2 if isinstance(node, Call) and node.func == "sqrt" and _is_abs_of(node.arg, z) else 1
        exprs = [*self.f, self.inner, self.u0]
        return [math.lcm(*(den(node, z) for e in exprs for node in nodes(e))) for z in self.chain]

    @cached_property
    def orthants(self) -> list[Orthant]:
        return [Orthant(self, s) for s in itertools.product((1, -1), repeat=self.r)]


def _is_abs_of(node: Expr, z: str) -> bool:
    return isinstance(node, Call) and node.func == "abs" and isinstance(node.arg, Name) and node.arg.id == z


def _exponent(node: Pow, params: Mapping[str, Value]) -> fmpq:
    if names(node.exponent) - set(params):
        raise Undecidable("a power whose exponent depends on the states")
    e = evaluate(node.exponent, params)
    if not isinstance(e, fmpq):
        raise Undecidable("a power whose exponent is not rational")
    return e


@dataclass
class Orthant:
    """One orthant σ of the z-signs, z_j = σ_j·t_j^{D_j} (docs/formats.md, ``host``): its rewriter, its atoms
    and the checks made in it. On a face, t_j = 0 for the chain indices j in ``zero`` (and a σ_j may be 0)."""

    st: Instance
    sigma: tuple[int, ...]
    zero: frozenset[int] = frozenset()
    atoms: list[Atom] = field(default_factory=list)
    keys: dict[tuple[str, str, bool], int] = field(default_factory=dict)
    cache: dict[Any, Any] = field(default_factory=dict)

    @ob.once
    def form(self, key: str) -> Expr:
        """The written expression ``key`` (of ``Instance.written``) in the orthant's coordinates."""
        try:
            return self.rewrite(self.st.written[key])
        except Undecidable as err:
            raise Undecidable(f"σ = {self.sigma}, {key}: {err}") from None

    def inner_power(self) -> Expr:
        """I^(e−1) in the orthant (a monomial of the t_j, or an atom)."""
        q = self.st.root - 1
        exponent: Expr = Prod((("*", Num(abs(int(q.p)))), ("/", Num(int(q.q)))))
        return self.rewrite(Pow(self.st.inner, Neg(exponent) if q < 0 else exponent))

    @ob.once
    def rate_algebra(self) -> tuple[Algebra, list[Quo]]:
        """The algebra of the forms and of I^(e−1) (its atoms registered), and ∂_jI in it: what every leaf of
        the covers evaluates."""
        alg = self.algebra([*(self.form(k) for k in self.st.written), self.inner_power()])
        return alg, [self.d_inner(alg, j) for j in range(self.st.r)]

    def algebra(self, exprs: Sequence[Expr]) -> Algebra:
        variables = [*self.st.t, self.st.xi, *(f"atom{i}_" for i in range(len(self.atoms)))]
        return Algebra(variables, self.st.params, list(exprs))

    def inner_poly(self, alg: Algebra) -> fmpq_mpoly:
        n, dd = alg.convert(self.form("inner"))
        # the generators: 2k of sin/cos, the t_j, ξ, the atoms, π
        if alg.uses(n, slice(0, 2 * alg.k)) or alg.uses(dd, slice(0, 2 * alg.k)):
            raise undecided("I holds a sin or cos: ∂I is read from I's monomials in the t_j only", "exact")
        if not dd.is_constant() or alg.uses(n, slice(2 * alg.k + self.st.r, None)):
            raise reject("I must be a polynomial in |z_j| powers and signs of the chain states only")
        return n * (1 / dd.leading_coefficient())

    def d_inner(self, alg: Algebra, j: int) -> Quo:
        """∂I/∂z_j from I's monomials: c·t^m ↦ c·(m/D)·σ_j·t^{m − D} (exponents m < D are not C¹)."""
        poly, d, z, i = self.inner_poly(alg), self.st.powers[j], self.st.chain[j], 2 * alg.k + j
        terms = {}
        for exps, coef in zip(poly.monoms(), poly.coeffs(), strict=True):
            if 0 < exps[i] < d:
                raise reject(f"I is not C¹ in {z}: a term |{z}|^{fmpq(exps[i], d)}")
            if exps[i]:
                terms[(*exps[:i], exps[i] - d, *exps[i + 1:])] = coef * fmpq(exps[i], d) * self.sigma[j]
        return alg.q(alg.ctx.from_dict(terms))

    def defined(self, alg: Algebra, key: str, e: Expr) -> Quo:
        """``e`` (an orthant form) converted, defined where the theorem reads it (the algebra cancels z/z):
        no denominator met on the way vanishes, and outside ξ̇ no power of a base in the t_j has q < 0. Then
        every base (no ξ in it, homogeneous, > 0 on the z-sphere) is > 0 at every z ≠ 0 of the closed orthant,
        and at z = 0 what on_faces checks; ξ̇ alone may be undefined on z = 0 (docs/formats.md, host: S)."""
        start, out = len(alg.dens), alg.convert(e)
        try:
            alg.defined(alg.dens[start:])
        except Undecidable as err:
            raise undecided(f"σ = {self.sigma}, {key}: {err}", "exact") from None
        negative = [a.q for i, a in enumerate(self.atoms)
                    if f"atom{i}_" in names(e) and a.q < 0 and names(a.base) & set(self.st.t)]
        if negative and key != f"the rate of {self.st.xi}":
            raise undecided(f"σ = {self.sigma}, {key}: a power {negative[0]} < 0 of a base that is 0 at "
                            f"z = 0 (only the rate of {self.st.xi} may be undefined there)", "exact")
        return out

    def on_faces(self) -> None:
        """On each face z_S = 0 (S a non-empty set of chain indices): I, u0 and the rates as written, with
        z_j, |z_j| and sign(z_j) = 0 for j in S, ≡ the orthant forms at t_S = 0 (their values by continuity),
        ξ̇ only off z = 0. A power of the written form must be the orthant form's (base ≥ 0) or signed, and
        only in ξ̇ may a denominator be a monomial in the free t_k (> 0 inside the face)."""
        st, dxi = self.st, f"the rate of {self.st.xi}"
        for s in (c for n in range(1, st.r + 1) for c in itertools.combinations(range(st.r), n)):
            face = Orthant(st, tuple(0 if j in s else x for j, x in enumerate(self.sigma)), frozenset(s))
            mine_rw = Orthant(st, self.sigma, frozenset(s), face.atoms, face.keys)  # σ, the face's atoms
            where = f"σ = {self.sigma}, on " + ", ".join(f"{st.chain[j]} = 0" for j in s)
            for key, e in ((k, e) for k, e in st.written.items() if k != dxi or len(s) < st.r):
                try:
                    mine, known = mine_rw.rewrite(e), len(face.atoms)
                    written = face.rewrite(e)
                    if new := [a for a in face.atoms[known:] if not a.signed]:
                        raise Undecidable(f"the power {new[0].q} of {show(new[0].base)}: not the orthant's "
                                          "there")
                    alg = face.algebra([mine, written])
                    residual, start = alg.convert(mine), len(alg.dens)
                    residual = alg.add(alg.convert(written), alg.neg(residual))
                    alg.defined(d for d in alg.dens[start:] if key != dxi or len(d) != 1
                                or any(d.degrees()[:2 * alg.k] + d.degrees()[2 * alg.k + st.r:]))
                except DomainError as err:
                    raise reject(f"{where}: {key} as written is undefined there: {err}") from None
                except Undecidable as err:
                    raise undecided(f"{where}: {key} as written: {err}", "exact") from None
                identity(alg, residual, f"{where}: {key} as written (sign = 0 there) ≡ its orthant form")

    def transcendental(self, what: str, e: Expr) -> None:
        """Reject a sin, cos, tan, exp or log in ``e`` (as written) whose argument is not constant in the
        orthant (it varies along the rays of the dilation: homogeneous of no degree); a sin/cos of a constant
        one (cos(π·sign(z))) is a constant, of degree 0. Innermost first, so that exp(exp(z)) names exp(z)."""
        for node in reversed(list(nodes(e))):
            if isinstance(node, Call) and node.func not in ("abs", "sign", "sqrt") \
                    and names(node.arg) & set(self.st.chain):
                arg = self.rewrite(node.arg)
                alg = self.algebra([arg])
                if any(alg.uses(p, slice(0, -1)) for p in alg.convert(arg)):
                    raise reject(f"{what} holds the transcendental factor {show(node)}: it is not "
                                 "homogeneous (degrees are read factor by factor)")

    def t_power(self, j: int, k: int) -> Expr:
        if j in self.zero:
            return Num(0 ** k)  # t_j^k at t_j = 0 (k ≥ 0)
        return Pow(Name(self.st.t[j]), Num(k)) if k != 1 else Name(self.st.t[j])

    def atom(self, base: Expr, q: fmpq, signed: bool) -> Expr:
        """The atom base^q (or sign(base)·|base|^q), one per distinct base polynomial, q and kind."""
        base, xi = self.rewrite(base), self.st.xi
        if xi in names(base):
            raise Undecidable(f"the power {q} of {show(base)}: a base in {xi} is checked at {xi} = 0 only")
        if signed and q <= 0:
            raise Undecidable(f"sign(E)·|E|^{q}, E = {show(base)}: an exponent ≤ 0 is undefined at E = 0")
        alg = Algebra([*self.st.t, xi], self.st.params, [base])
        n, d = alg.convert(base)
        alg.defined(alg.dens)  # a denominator inside the base, even one that cancels
        # the base and the arguments of its sin/cos (c_i, s_i are cos, sin of args[i]: sin(1), sin(2) differ)
        key = (f"{n}/{d} " + ";".join(f"{a}/{b}" for a, b in alg.args), str(q), signed)
        if key not in self.keys:
            self.keys[key] = len(self.atoms)
            self.atoms.append(Atom(base, q, signed))
        return Name(f"atom{self.keys[key]}_")

    def signed_pair(self, factors: Sequence[tuple[str, Expr]]) -> list[tuple[str, Expr]] | None:
        """sign(E)·|E|^q (E not a chain state) fused into one atom, when both factors are there."""
        for i, (op, f) in enumerate(factors):
            if op != "*" or not (isinstance(f, Call) and f.func == "sign") or isinstance(f.arg, Name):
                continue
            for j, (op2, g) in enumerate(factors):
                if op2 == "*" and isinstance(g, Pow) and isinstance(g.base, Call) and g.base.func == "abs" \
                        and g.base.arg == f.arg:
                    fused = self.atom(f.arg, _exponent(g, self.st.params), True)
                    rest = [(o, h) for k, (o, h) in enumerate(factors) if k not in (i, j)]
                    return [("*", fused), *[(o, self.rewrite(h)) for o, h in rest]]
        return None

    def rewrite(self, node: Expr) -> Expr:
        """``node`` in the orthant's coordinates."""
        chain, powers = self.st.chain, self.st.powers  # the D_j first, as every rewriting needs them
        if isinstance(node, Name) and node.id in chain:
            j = chain.index(node.id)
            power = self.t_power(j, powers[j])
            return power if self.sigma[j] > 0 else Neg(power)
        if isinstance(node, Prod) and (fused := self.signed_pair(node.factors)) is not None:
            return Prod(tuple(fused))
        if isinstance(node, Num | Name | Neg | Sum | Prod):
            return map_children(node, self.rewrite)
        if isinstance(node, Call):
            if isinstance(node.arg, Name) and node.arg.id in chain and node.func in ("abs", "sign"):
                j = chain.index(node.arg.id)
                return self.t_power(j, powers[j]) if node.func == "abs" else Num(self.sigma[j])
            if node.func == "sqrt":  # √E = E^(1/2)
                return self.rewrite(Pow(node.arg, Prod((("*", Num(1)), ("/", Num(2))))))
            if names(node.arg) & set(self.st.system.states) and node.func in ("abs", "sign"):
                raise Undecidable(f"{node.func} of an expression other than a chain state (write "
                                  "sign(E)*abs(E)^q for a signed power)")
            return Call(node.func, self.rewrite(node.arg))
        assert isinstance(node, Pow)
        q = _exponent(node, self.st.params)
        for j, z in enumerate(chain):
            if _is_abs_of(node.base, z):
                k = q * powers[j]
                if k.q != 1 or k < 0:
                    raise Undecidable(f"|{z}|^{q}: a negative or unexpected power of |{z}|")
                return self.t_power(j, int(k.p))
        if q.q == 1:
            return Pow(self.rewrite(node.base), Num(int(q.p)))
        return self.monomial_power(self.rewrite(node.base), q) or self.atom(node.base, q, False)

    def monomial_power(self, base: Expr, q: fmpq) -> Expr | None:
        """(c·Π t_j^mⱼ)^q = c^q·Π t_j^(q·mⱼ) (the t_j are ≥ 0) when every q·mⱼ is an integer, c > 0 and c^q is
        rational; else None (ξ, which may be negative, is left to an atom)."""
        alg = Algebra([*self.st.t, self.st.xi], self.st.params, [base])
        n, d = alg.convert(base)
        alg.defined(alg.dens)
        if len(n) != 1 or not d.is_constant():
            return None
        (exps,), (coef,) = n.monoms(), n.coeffs()
        base_c = coef / d.leading_coefficient()
        c = fmpq(1) if base_c == 1 else nb.power(base_c, q) if base_c > 0 else None
        powers = [q * m for m in exps[:self.st.r]]
        if not isinstance(c, fmpq) or any(k.q != 1 for k in powers) or any(exps[self.st.r:]):
            return None
        factors = [("*", Pow(Name(t), Num(int(k.p)))) for t, k in zip(self.st.t, powers, strict=True) if k]
        return Prod((("*", Num(int(c.p))), ("/", Num(int(c.q))), *factors))


def _weights(st: Instance) -> tuple[str, str]:
    p = st.weights
    kappa = p[1] - p[0]
    if len(p) != st.r + 1 or any(p[i + 1] - p[i] != kappa for i in range(st.r)) or not kappa < 0 \
            or p[0] + (st.r + 1) * kappa != 0 or p[-1] <= 0:
        raise reject(f"the weights {[str(x) for x in p]} are not p_i = p + (i − 1)κ with κ < 0 and "
                     "p + (r + 1)κ = 0")
    missing = [x for x in st.system.states if x not in (*st.chain, st.xi)]
    if missing or st.system.inputs and any(u not in st.system.feedback for u in st.system.inputs):
        raise reject(f"every state must be in the chain or be the integral state (not {missing}), every "
                     "input must have a feedback law")
    return "exact", f"p = {[str(x) for x in p]}: κ = {number(kappa)}, p + (r + 1)κ = 0, α = 1/2"


def _structure(st: Instance) -> tuple[str, str]:
    chain, g = st.chain, st.gains
    for o in st.orthants:
        rw, power = {k: o.form(k) for k in st.written}, o.inner_power()
        alg = o.algebra([*rw.values(), power])
        f = {k: o.defined(alg, k, e) for k, e in rw.items()}
        zs = [alg.mul(alg.num(fmpq(o.sigma[j])), alg.q(alg.x(j) ** st.powers[j])) for j in range(st.r)]
        for i in range(st.r - 1):
            identity(alg, alg.add(f[f"the rate of {chain[i]}"], alg.neg(zs[i + 1])),
                     f"σ = {o.sigma}: ż_{i + 1} ≡ z_{i + 2}")
        target = alg.add(alg.mul(alg.num(g["kP"]), f["u0"]), alg.mul(alg.num(g["kI"]), alg.q(alg.x(st.r))))
        identity(alg, alg.add(f[f"the rate of {chain[-1]}"], alg.neg(target)),
                 f"σ = {o.sigma}: ż_r ≡ k_P·u0 + k_I·ξ")
        dv = alg.mul(alg.mul(alg.num(st.root), alg.convert(power)), o.d_inner(alg, st.r - 1))
        identity(alg, alg.add(f[f"the rate of {st.xi}"], alg.mul(alg.num(g["kI"]), dv)),
                 f"σ = {o.sigma}: ξ̇ ≡ −k_I·∂_rV1 with ∂_rV1 = e·I^(e−1)·∂_rI")
        o.on_faces()
    return "exact", (f"in each of the {2 ** st.r} orthants: ż_i ≡ z_(i+1), ż_r ≡ k_P·u0 + k_I·ξ, "
                     "ξ̇ ≡ −k_I·∂_rV1 (V1 = I^e, ∂_rI from I's monomials); no denominator of I, u0 or a rate "
                     "as written vanishes, and outside ξ̇ every power has an exponent > 0; on every face "
                     "z_S = 0 (sign(z_j) = 0 there) I, u0 and the rates as written are the orthant forms at "
                     "t_S = 0 (ξ̇ off z = 0)")


def show(e: Expr, tight: int = 0) -> str:
    """``e`` in the kernel grammar, parenthesised where a looser operation (0 sum, 1 product or negation,
    2 power) sits where a tighter one is read."""
    if isinstance(e, Num | Name | Call):
        text, level = (str(e.value) if isinstance(e, Num) else e.id if isinstance(e, Name)
                       else f"{e.func}({show(e.arg)})"), 3
    elif isinstance(e, Pow):
        text, level = f"{show(e.base, 3)}^{show(e.exponent, 3)}", 2
    elif isinstance(e, Neg):
        text, level = f"-{show(e.operand, 2)}", 1
    elif isinstance(e, Prod):
        text, level = show(e.factors[0][1], 1) + "".join(op + show(f, 2) for op, f in e.factors[1:]), 1
    else:
        text, level = show(e.terms[0][1]) + "".join(f" {op} {show(t, 1)}" for op, t in e.terms[1:]), 0
    return f"({text})" if level < tight else text


def _degree(st: Instance, alg: Algebra, q: Quo, what: str, atoms: Sequence[fmpq] | None = None) -> fmpq:
    """The weighted degree of ``q`` (every monomial of one degree), ``atoms`` the degrees of the orthant's
    powers (None for a base, which holds none); a sin/cos of a constant (π only) has degree 0, else none."""
    for i in range(alg.k):
        if any(alg.uses(p, slice(2 * i, 2 * i + 2)) for p in q) and any(alg.uses(p, slice(0, -1))
                                                                      for p in alg.args[i]):
            raise reject(f"{what} holds a sin/cos of {alg.show(alg.args[i][0])}: it is not homogeneous")
    if not q[1].is_constant():
        raise reject(f"{what} is not a polynomial in the orthant's coordinates")
    degrees = [w / d for w, d in zip(st.weights, st.powers, strict=False)] + [st.weights[-1], *(atoms or [])]
    found = set()
    for m in q[0].monoms():
        exps = m[2 * alg.k:2 * alg.k + len(degrees)]
        if atoms is None and any(m[2 * alg.k + len(degrees):-1]):
            raise reject(f"{what} holds a power: nested powers are not read")
        found.add(sum((e * w for e, w in zip(exps, degrees, strict=True)), fmpq(0)))
    if len(found) > 1:
        raise reject(f"{what} is not homogeneous: its terms have the degrees {sorted(str(x) for x in found)}")
    return found.pop() if found else fmpq(0)


def _homogeneity(st: Instance) -> tuple[str, str]:
    q = st.weights[-1]
    for o in st.orthants:
        rw = {k: o.form(k) for k in st.written}
        for what, e in (("I", st.inner), ("u0", st.u0)):
            o.transcendental(what, e)
        alg = o.algebra([*rw.values(), *(a.base for a in o.atoms)])
        atoms = [a.q * _degree(st, alg, alg.convert(a.base), f"the base {show(a.base)} of a power {a.q}")
                 for a in o.atoms]  # every power of the orthant, the rates' too (see Orthant.defined)
        m = _degree(st, alg, alg.convert(rw["inner"]), "I", atoms)
        if m * st.root != 2 * q:
            raise reject(f"V1 = I^{st.root} has degree {m * st.root}, not 2·p_(r+1) = {2 * q}")
        du = _degree(st, alg, alg.convert(rw["u0"]), "u0", atoms)
        if du != q:
            raise reject(f"u0 has degree {du}, not p_r + κ = {q}")
    return "exact", (f"I is homogeneous of degree {number(2 * q / st.root)} (V1 of degree "
                     f"{number(2 * q)}) and u0 of degree {number(q)}, monomial by monomial in every orthant, "
                     "and every power's base is homogeneous")


def _smooth(st: Instance) -> tuple[str, str]:
    for o in st.orthants:
        alg = o.algebra([o.form("inner")])
        for j in range(st.r):
            flipped = tuple(-s if k == j else s for k, s in enumerate(o.sigma))
            other = next(x for x in st.orthants if x.sigma == flipped)
            alg2 = other.algebra([other.form("inner")])
            for what, mine, theirs in (
                    ("I", o.inner_poly(alg), other.inner_poly(alg2)),
                    (f"∂I/∂{st.chain[j]}", o.d_inner(alg, j)[0], other.d_inner(alg2, j)[0])):
                if str(mine.subs({2 * alg.k + j: 0})) != str(theirs.subs({2 * alg2.k + j: 0})):  # at t_j = 0
                    raise reject(f"{what} differs across {st.chain[j]} = 0 between the orthants "
                                 f"{o.sigma} and {flipped}: I is not C¹")
    return "exact", ("I is C¹: every power of |z_j| in it is 0 or at least 1, and I and ∂_jI agree across "
                     "z_j = 0")


Face = tuple[Orthant, int | None, int, list[int]]


def faces(st: Instance, with_xi: bool) -> list[Face]:
    """The faces in the order of the covers: (orthant, the chain index at |z_j| = 1 or None for ξ = side,
    side, the free chain indices): |z_j| = 1 for each j and orthant, then (with ξ) ξ = ±1 for each orthant."""
    out: list[Face] = [(o, j, 1, [k for k in range(st.r) if k != j])
                       for j in range(st.r) for o in st.orthants]
    return out + [(o, None, side, list(range(st.r))) for o in st.orthants for side in (1, -1) if with_xi]


def _point(st: Instance, free: list[int], box: covers.Box) -> tuple[list[Value], dict[str, Value]]:
    """The t balls of a face's box (1 at its |z_j| = 1) and the environment: parameters, the t_j, ξ = 0."""
    balls = dict(zip(free, covers.balls(box), strict=False))
    t: list[Value] = [balls.get(k, fmpq(1)) for k in range(st.r)]
    return t, {**st.params, **dict(zip(st.t, t, strict=True)), st.xi: fmpq(0)}


def _rates(st: Instance, o: Orthant, t: list[Value], env: dict[str, Value]) -> dict[str, Value]:
    """At the t balls of a box of the orthant ``o`` (``env`` as ``_point`` gives it; I > 0 there, else
    Undecidable): V1, V̇1 = L, u0, ∂_rV1 and z_r."""
    alg, grads = o.rate_algebra()
    inner = evaluate(o.form("inner"), env)
    if nb.sign(inner) != 1:
        raise Undecidable("I is not proved positive on this box")
    for i, a in enumerate(o.atoms):
        b = evaluate(a.base, env)
        if a.signed:  # sign(b)·|b|^q, increasing in b
            ends = [(x, nb.power(nb.apply("abs", x), a.q)) for x in nb.bounds(b)]
            lo, hi = (e if x >= 0 else nb.neg(e) for x, e in ends)
            env[f"atom{i}_"] = covers.balls([(lo, hi)])[0]
        else:
            if nb.sign(b) != 1:
                raise Undecidable(f"the base of a power {a.q} is not proved positive")
            env[f"atom{i}_"] = nb.power(b, a.q)
    full = alg.point([*t, fmpq(0), *(env[f"atom{i}_"] for i in range(len(o.atoms)))])
    ie1 = nb.mul(st.root, nb.power(inner, st.root - 1))
    u0 = evaluate(o.form("u0"), env)
    g = [nb.mul(ie1, nb.div(alg.value(n, full), alg.value(d, full))) for n, d in grads]
    z = [nb.mul(fmpq(s), nb.power(x, fmpq(d))) for s, x, d in zip(o.sigma, t, st.powers, strict=True)]
    lie = nb.add(covers.dot(g[:-1], z[1:]), nb.mul(st.gains["kP"], nb.mul(g[-1], u0)))
    return {"v1": nb.power(inner, st.root), "lie": lie, "u0": u0, "g": g[-1], "zr": z[-1]}


def z_enclosures(st: Instance, face: Face, box: covers.Box) -> dict[str, tuple[Value, Value]]:
    """On one box of a z-sphere face (I > 0 there), the pairs (left, right) that ``z_sphere`` compares: V̇1
    against −c·V1^(1/2) (as (V̇1, V1^(1/2))), u0² against Z2·V1, |z_r·∂_rV1| against Z1·V1."""
    p = _rates(st, face[0], *_point(st, face[3], box))
    v1 = p["v1"]
    return {"c": (p["lie"], nonnegative_power(v1, fmpq(1, 2))), "Z2": (nb.mul(p["u0"], p["u0"]), v1),
            "Z1": (nb.apply("abs", nb.mul(p["zr"], p["g"])), v1)}


def zxi_parts(st: Instance, face: Face, box: covers.Box) -> dict[str, Any]:
    """On one box of a (z, ξ)-sphere face, what ``zxi_enclosures`` combines with the constants: ξ, ξ², V,
    V^(1/2), V^(3/2), V1^(1/2), z_r and ``_rates`` (None where I > 0 is not proved on the box)."""
    o, fixed, side, free = face
    xi = covers.balls(box[-1:])[0] if fixed is not None else fmpq(side)
    t, env = _point(st, free, box[:len(free)])
    # V1 = I^e where z may be 0: I ≥ 0 everywhere (> 0 on the z-sphere, as z_sphere checks, and homogeneous)
    v1 = nonnegative_power(evaluate(o.form("inner"), env), st.root)
    xi2 = nonnegative_power(nb.apply("abs", xi), fmpq(2))
    big_v = nb.add(v1, nb.div(xi2, fmpq(2)))
    zr = nb.mul(fmpq(o.sigma[-1]), nb.power(t[-1], fmpq(st.powers[-1])))
    try:
        rates: dict[str, Value] | None = _rates(st, o, t, env)
    except Undecidable:
        rates = None  # z may be 0 on the box: the bounds alone
    return {"xi": xi, "xi2": xi2, "V": big_v, "root_v": nonnegative_power(big_v, fmpq(1, 2)),
            "v32": nonnegative_power(big_v, fmpq(3, 2)), "s": nonnegative_power(v1, fmpq(1, 2)), "zr": zr,
            "rates": rates}


def zxi_enclosures(st: Instance, face: Face, box: covers.Box, k: Mapping[str, fmpq],
                   parts: Mapping[str, Any] | None = None) -> dict[str, tuple[Value, Value]]:
    """On one box of a (z, ξ)-sphere face, the pairs that ``zxi_sphere`` compares: (|z_r·ξ|, V^(3/2)) for Zm,
    (|∂_ξW|, V) for Zξ, (Ẇ⁺, W^(2/3)) for d and (Ẇ⁺ + (d/2)W^(2/3), |∂_ξW|) for δ*, with
    ∂_ξW = (3/2)V^(1/2)ξ − A·z_r and Ẇ⁺ the least upper bound on the box of Ẇ from c, Z1, Z2 (at every z ≠ 0)
    and, where I > 0 on the box, of Ẇ itself; from the box's ``zxi_parts`` (computed when not given)."""
    q = zxi_parts(st, face, box) if parts is None else parts
    xi, xi2, big_v, root_v, v32, s, zr, p = (q[x] for x in ("xi", "xi2", "V", "root_v", "v32", "s", "zr",
                                                             "rates"))
    a, kp, ki = k["A"], st.gains["kP"], st.gains["kI"]
    dxi = nb.apply("abs", nb.sub(nb.mul(fmpq(3, 2), nb.mul(root_v, xi)), nb.mul(a, zr)))  # |∂_ξW|
    w23 = nonnegative_power(nb.sub(v32, nb.mul(a, nb.mul(zr, xi))), fmpq(2, 3))  # W > 0: A·Zm ≤ 1/2
    # Ẇ = (3/2)V^(1/2)·V̇1 − A(k_P·u0·ξ + k_I·ξ²) + A·k_I·z_r·∂_rV1 ≤ s·(−(3/2)c·V^(1/2) + A·k_P·Z2^(1/2)·|ξ| +
    # A·k_I·Z1·s) − A·k_I·ξ² with s = V1^(1/2) (s once outside: the bracket is < 0 near z = 0)
    root_z2 = nonnegative_power(k["Z2"], fmpq(1, 2))
    bracket = reduce(nb.add, [nb.mul(fmpq(-3, 2) * k["c"], root_v), nb.mul(a * ki * k["Z1"], s),
                              nb.mul(nb.mul(a * kp, root_z2), nb.apply("abs", xi))])
    bound = nb.sub(nb.mul(s, bracket), nb.mul(a * ki, xi2))
    upper = nb.bounds(bound)[1]
    try:
        if p is not None:
            exact = reduce(nb.add, [nb.mul(fmpq(3, 2), nb.mul(root_v, p["lie"])), nb.mul(-a * ki, xi2),
                            nb.mul(-a * kp, nb.mul(p["u0"], xi)), nb.mul(a * ki, nb.mul(p["zr"], p["g"]))])
            upper = min(upper, nb.bounds(exact)[1])
    except Undecidable:
        pass  # an enclosure too large to bound: the bounds alone
    return {"Zm": (nb.apply("abs", nb.mul(zr, xi)), v32),
            "Zxi": (dxi, big_v), "d": (upper, w23),
            "delta_star": (nb.add(upper, nb.mul(k["d"] / 2, w23)), dxi)}


_WHAT = {"c": "V̇1 ≤ −c·V1^(1/2)", "Z2": "u0² ≤ Z2·V1", "Z1": "|z_r·∂_rV1| ≤ Z1·V1",
         "Zm": "|z_r·ξ| ≤ Zm·V^(3/2)", "Zxi": "|(3/2)V^(1/2)ξ − A·z_r| ≤ Zξ·V", "d": "Ẇ ≤ −d·W^(2/3)",
         "delta_star": "Ẇ + δ*·|∂_ξW| ≤ −(d/2)·W^(2/3)"}


def _leaf(st: Instance, face: Face, with_xi: bool, label: str, box: covers.Box, path: str) -> None:
    k, (o, fixed, side, _) = st.constants, face
    where = f"σ = {o.sigma}, " + (f"|{st.chain[fixed]}| = 1" if fixed is not None else f"ξ = {side}") + \
        f", box {covers.show_box(box)}"
    pairs = zxi_enclosures(st, face, box, k) if with_xi else z_enclosures(st, face, box)
    for key, (left, right) in pairs.items():  # left + k·right ≤ 0 for c, d, δ*; left ≤ Z·right for a Z
        a, b = (nb.add(left, nb.mul(k[key], right)), fmpq(0)) if key in RATES else \
            (left, nb.mul(k[key], right))
        covers.at_most(a, b, f"{_WHAT[key]} at {where}")


def face_box(fixed: int | None, free: list[int], with_xi: bool) -> covers.Box:
    """The box a face's cover covers: each free t_k in [0, 1], then ξ in [−1, 1] on a z-face with ξ."""
    box: covers.Box = [(fmpq(0), fmpq(1))] * len(free)
    return box + [(fmpq(-1), fmpq(1))] if with_xi and fixed is not None else box


_SPHERES = {"z_sphere": ("z_covers", False, "on the z-sphere (every face |z_j| = 1, every orthant; {n} leaf "
                         "boxes, arb): I > 0, V̇1 ≤ −c·V1^(1/2), u0² ≤ Z2·V1, |z_r·∂_rV1| ≤ Z1·V1"),
            "zxi_sphere": ("zxi_covers", True, "on the (z, ξ)-sphere ({n} leaf boxes, arb): |z_r·ξ| ≤ "
                           "Zm·V^(3/2), |∂_ξW| = |(3/2)V^(1/2)ξ − A·z_r| ≤ Zξ·V, Ẇ ≤ −d·W^(2/3) and "
                           "Ẇ + δ*·|∂_ξW| ≤ −(d/2)·W^(2/3) (Ẇ bounded through c, Z1, Z2, and where I > 0 "
                           "as itself)")}


def _sphere(name: str, st: Instance) -> tuple[str, str]:
    """Every leaf of the covers of the faces (in the order of ``faces``) checked by ``_leaf``."""
    key, with_xi, words = _SPHERES[name]
    all_faces = faces(st, with_xi)
    trees = sc.array(st.trees[key], key, len(all_faces), len(all_faces))
    n = sum(covers.walk(tree, join(key, i), face_box(face[1], face[3], with_xi), ("bounds",),
                        partial(_leaf, st, face, with_xi))
            for i, (face, tree) in enumerate(zip(all_faces, trees, strict=True)))
    return "rigorous", words.format(n=n)


def _constants(st: Instance) -> tuple[str, str]:
    k = st.constants
    if not all(k[x] > 0 for x in ("c", "A", "d", "delta_star")) or min(k.values()) < 0:
        raise reject("c, A, d and δ* must be positive and the bounds non-negative")
    if k["A"] * k["Zm"] > fmpq(1, 2):
        raise reject("A·Zm ≤ 1/2 fails: W may not lie between V^(3/2)/2 and 3V^(3/2)/2")
    return "exact", "c, A, d, δ* > 0, the bounds ≥ 0 and A·Zm ≤ 1/2 (V^(3/2)/2 ≤ W ≤ 3V^(3/2)/2)"


_CHECKS: dict[str, Callable[[Instance], tuple[str, str]]] = {
    "weights": _weights, "structure": _structure, "homogeneity": _homogeneity, "smooth": _smooth,
    **{name: partial(_sphere, name) for name in _SPHERES}, "constants": _constants}


_CLAIMS = ob.Claims(lambda st: st.constants, dict.fromkeys(CLAIMS, sc.rational),
                    f"the claims {list(CLAIMS)} are the instantiation's constants")


def _statement(st: Instance) -> tuple[str, str]:
    values = {"r": str(st.r), "chain": ", ".join(st.chain), "xi": st.xi, "u0": st.texts["u0"],
              "V1": f"({st.texts['inner']})^({st.root})",
              **{k: number(st.constants[k]) for k in ("A", "d", "c", "delta_star")},
              "weights": ", ".join(str(p) for p in st.weights)}
    return fill("host", HOST, values)


def instantiate(cert: Mapping[str, object], system: System, path: str) -> Instance:
    """The certificate's instantiation as read (FormatError names the first problem)."""
    ip = join(path, "instantiation")
    inst = sc.fields(cert["instantiation"], ip, KEYS)
    require_ordinary(system, "host")
    cp, wp, gp = join(ip, "chain"), join(ip, "weights"), join(ip, "gains")
    chain = [sc.identifier(x, join(cp, i)) for i, x in enumerate(sc.array(inst["chain"], cp, MAX_CHAIN))]
    xi = sc.identifier(inst["integral"], join(ip, "integral"))
    if not chain or len({*chain, xi}) != len(chain) + 1 or any(x not in system.states for x in (*chain, xi)):
        raise FormatError(f"{cp}: expected distinct states of the system for the chain and the integral "
                          "state")
    n = len(chain) + 1
    weights = [sc.rational(x, join(wp, i)) for i, x in enumerate(sc.array(inst["weights"], wp, n, n))]
    gains = sc.rational_fields(inst["gains"], gp, ("kP", "kI"))
    if not all(v > 0 for v in gains.values()):
        raise FormatError(f"{gp}: k_P and k_I must be positive")
    constants = sc.rational_fields(inst["constants"], join(ip, "constants"), CONSTANTS)
    texts = {k: sc.string(inst[k], join(ip, k)) for k in ("inner", "u0")}
    root = sc.rational(inst["root"], join(ip, "root"))
    if not 0 < root:
        raise FormatError(f"{join(ip, 'root')}: the exponent e of V1 = I^e must be positive")
    allowed = [name for name, _ in system.parameters] + chain
    inner, u0 = (sc.expression(texts[k], join(ip, k), allowed) for k in ("inner", "u0"))
    return Instance(system, closed_loop(system), chain, xi, weights, gains, constants, root, texts, inner, u0,
                    {k: inst[k] for k in ("z_covers", "zxi_covers")})


KIND = ob.Kind((KEYS, CLAIMS, ORDER), instantiate, _CHECKS, _CLAIMS, _statement)
