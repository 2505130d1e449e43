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
denominator may vanish (z/z is not 1 at z = 0), and every power's base is > 0 off z = 0 (see _defined). On
each face z_S = 0 (sign(z_j) = 0 there, not σ_j) the written expressions must be the orthant's at t_S = 0
(_faces): sign(z)² − 1 is 0 in every orthant but −1 on z = 0.

Interval part (homogeneity extends each inequality from the unit sphere N = 1 of the homogeneous norm
N = max_i |x_i|^{1/p_i} to every point but the origin), on covers of the faces |z_j| = 1 (z-sphere) and of
|z_j| = 1 or |ξ| = 1 ((z, ξ)-sphere), orthant by orthant:

    I > 0,   L = Σ_{i<r} ∂_iV1·z_{i+1} + k_P·∂_rV1·u0 ≤ −c·V1^{1/2},   u0² ≤ Z2·V1,   |z_r·∂_rV1| ≤ Z1·V1,
    |z_r·ξ| ≤ Zm·V^{3/2},   |(3/2)V^{1/2}ξ − A·z_r| ≤ Zξ·V        (V = V1 + ξ²/2).

Then, exactly: A·(k_P²Z2/(2k_I) + k_I·Z1) ≤ c/2, A·Zm ≤ 1/2, d ≤ min(c, A·k_I)·(2/3)^{2/3} and
δ* ≤ d/(2^{5/3}·Zξ). Why (the kernel trusts this argument, docs/formats.md): V̇ = L, so with W = V^{3/2} −
A·z_r·ξ, Ẇ = (3/2)V^{1/2}L − A(k_P·u0·ξ + k_I·ξ²) + A·k_I·z_r·∂_rV1 ≤ −cV1 − (A·k_I/2)ξ² ≤ −min(c, A·k_I)·V
(Young on A·k_P·u0·ξ), ½V^{3/2} ≤ W ≤ (3/2)V^{3/2}, so Ẇ ≤ −d·W^{2/3} and W reaches 0 within 3W(0)^{1/3}/d;
with ξ̇ perturbed by |ρ(t)| ≤ δ ≤ δ*, Ẇ ≤ −(d/2)W^{2/3}. W is continuous, C¹ off S = {z = 0}, and
trajectories meet S ∖ {0} only at isolated times (there ż_r = k_I·ξ ≠ 0).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property, partial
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
from certify.kernel.expr import Call, Expr, Name, Neg, Num, Pow, Prod, Sum, names, nodes
from certify.kernel.numbers import Value
from certify.kernel.obligations import reject, undecided
from certify.kernel.schema import System, join
from certify.kernel.statements import HOST, fill, number
from certify.kernel.verdict import CertificateVerdict

KEYS = ("chain", "integral", "weights", "gains", "inner", "root", "u0", "constants", "z_covers", "zxi_covers")
CONSTANTS = ("c", "Z1", "Z2", "Zm", "Zxi", "A", "d", "delta_star")
ORDER = ("weights", "structure", "homogeneity", "smooth", "z_sphere", "zxi_sphere", "constants")
CLAIMS = CONSTANTS
MAX_CHAIN = 4


@dataclass
class Atom:
    """A non-polynomial factor of an orthant's expression: base^q (base > 0 where evaluated) or
    sign(base)·|base|^q (increasing in base), the base a polynomial in the t_j and ξ."""

    base: Expr
    q: fmpq
    signed: bool


@dataclass
class Orthant:
    """One orthant σ of the z-signs: its rewritten expressions and atoms."""

    sigma: tuple[int, ...]
    atoms: list[Atom] = field(default_factory=list)
    keys: dict[tuple[str, str, bool], int] = field(default_factory=dict)


@dataclass
class Instance:
    system: System
    f: tuple[Expr, ...]
    d: dict[str, Any]
    cache: dict[str, Any] = field(default_factory=dict)

    @property
    def r(self) -> int:
        return len(self.d["chain"])

    @cached_property
    def params(self) -> dict[str, Value]:
        return evaluate_parameters(self.system.parameters)

    def rate(self, x: str) -> Expr:
        return self.f[self.system.states.index(x)]

    @cached_property
    def powers(self) -> list[int]:
        """D_j: the least common denominator of the exponents of |z_j| (1 when none)."""
        exprs, out = [*self.f, self.d["inner"], self.d["u0"]], []
        for z in self.d["chain"]:
            dens = [1]
            for e in exprs:
                for node in nodes(e):
                    if isinstance(node, Pow) and _is_abs_of(node.base, z):
                        dens.append(int(_exponent(node, self.params).q))
                    elif isinstance(node, Call) and node.func == "sqrt" and _is_abs_of(node.arg, z):
                        dens.append(2)
            out.append(math.lcm(*dens))
        return out

    @cached_property
    def orthants(self) -> list[Orthant]:
        return [Orthant(s) for s in itertools.product((1, -1), repeat=self.r)]

    def t_names(self) -> list[str]:
        return [self.system.fresh(f"t_{z}") for z in self.d["chain"]]


def _is_abs_of(node: Expr, z: str) -> bool:
    return isinstance(node, Call) and node.func == "abs" and isinstance(node.arg, Name) and node.arg.id == z


def _exponent(node: Pow, params: Mapping[str, Value]) -> fmpq:
    if names(node.exponent) - set(params):
        raise Undecidable("a power whose exponent depends on the states")
    e = evaluate(node.exponent, params)
    if not isinstance(e, fmpq):
        raise Undecidable("a power whose exponent is not rational")
    return e


class _Rewriter:
    """z_j = σ_j·t_j^{D_j} in one orthant (docs/formats.md, ``host``); on a face, t_j = 0 for the chain states
    ``zero`` (the atoms are then ``o``'s, and ``sigma``, when given, replaces ``o.sigma``: a σ_j may be 0)."""

    def __init__(self, st: Instance, o: Orthant, zero: Sequence[int] = (),
                 sigma: tuple[int, ...] | None = None) -> None:
        self.st, self.o, self.params, self.zero = st, o, st.params, {st.d["chain"][j] for j in zero}
        s = o.sigma if sigma is None else sigma
        self.z = {z: (s[i], st.t_names()[i], st.powers[i]) for i, z in enumerate(st.d["chain"])}

    def t_power(self, z: str, k: int) -> Expr:
        _, t, _ = self.z[z]
        if z in self.zero:
            return Num(0 ** k)  # t_j^k at t_j = 0 (k ≥ 0)
        return Pow(Name(t), Num(k)) if k != 1 else Name(t)

    def atom(self, base: Expr, q: fmpq, signed: bool) -> Expr:
        """The atom base^q (or sign(base)·|base|^q), one per distinct base polynomial, q and kind."""
        base = self(base)
        xi = self.st.d["integral"]
        if xi in names(base):
            raise Undecidable(f"the power {q} of {show(base)}: a base in {xi} is checked at {xi} = 0 only")
        if signed and q <= 0:
            raise Undecidable(f"sign(E)·|E|^{q}, E = {show(base)}: an exponent ≤ 0 is undefined at E = 0")
        alg = Algebra([*self.st.t_names(), self.st.d["integral"]], self.params, [base])
        n, d = alg.convert(base)
        alg.defined(alg.dens)  # a denominator inside the base, even one that cancels
        # the base and the arguments of its sin/cos (c_i, s_i are cos, sin of args[i]: sin(1), sin(2) differ)
        key = (f"{n}/{d} " + ";".join(f"{a}/{b}" for a, b in alg.args), str(q), signed)
        if key not in self.o.keys:
            self.o.keys[key] = len(self.o.atoms)
            self.o.atoms.append(Atom(base, q, signed))
        return Name(f"atom{self.o.keys[key]}_")

    def signed_pair(self, factors: Sequence[tuple[str, Expr]]) -> list[tuple[str, Expr]] | None:
        """sign(E)·|E|^q (E not a chain state) fused into one atom, when both factors are there."""
        for i, (op, f) in enumerate(factors):
            if op != "*" or not (isinstance(f, Call) and f.func == "sign") or isinstance(f.arg, Name):
                continue
            for j, (op2, g) in enumerate(factors):
                if op2 == "*" and isinstance(g, Pow) and isinstance(g.base, Call) and g.base.func == "abs" \
                        and g.base.arg == f.arg:
                    fused = self.atom(f.arg, _exponent(g, self.params), True)
                    rest = [(o, h) for k, (o, h) in enumerate(factors) if k not in (i, j)]
                    return [("*", fused), *[(o, self(h)) for o, h in rest]]
        return None

    def __call__(self, node: Expr) -> Expr:
        if isinstance(node, Name) and node.id in self.z:
            sigma, _, d = self.z[node.id]
            power = self.t_power(node.id, d)
            return power if sigma > 0 else Neg(power)
        if isinstance(node, Num | Name):
            return node
        if isinstance(node, Neg):
            return Neg(self(node.operand))
        if isinstance(node, Sum):
            return Sum(tuple((op, self(e)) for op, e in node.terms))
        if isinstance(node, Prod):
            fused = self.signed_pair(node.factors)
            return Prod(tuple(fused if fused is not None else ((op, self(e)) for op, e in node.factors)))
        if isinstance(node, Call):
            if isinstance(node.arg, Name) and node.arg.id in self.z and node.func in ("abs", "sign"):
                sigma, _, d = self.z[node.arg.id]
                return self.t_power(node.arg.id, d) if node.func == "abs" else Num(sigma)
            if node.func == "sqrt":  # √E = E^(1/2)
                return self(Pow(node.arg, Prod((("*", Num(1)), ("/", Num(2))))))
            if names(node.arg) & (set(self.z) | set(self.st.system.states)) and node.func in ("abs", "sign"):
                raise Undecidable(f"{node.func} of an expression other than a chain state (write "
                                  "sign(E)*abs(E)^q for a signed power)")
            return Call(node.func, self(node.arg))
        assert isinstance(node, Pow)
        q = _exponent(node, self.params)
        for z in self.z:
            if _is_abs_of(node.base, z):
                k = q * self.z[z][2]
                if k.q != 1 or k < 0:
                    raise Undecidable(f"|{z}|^{q}: a negative or unexpected power of |{z}|")
                return self.t_power(z, int(k.p))
        if q.q == 1:
            return Pow(self(node.base), Num(int(q.p)))
        return self.monomial_power(self(node.base), q) or self.atom(node.base, q, False)

    def monomial_power(self, base: Expr, q: fmpq) -> Expr | None:
        """(c·Π t_j^mⱼ)^q = c^q·Π t_j^(q·mⱼ) (the t_j are ≥ 0) when every q·mⱼ is an integer, c > 0 and c^q is
        rational; else None (ξ, which may be negative, is left to an atom)."""
        variables = [*self.st.t_names(), self.st.d["integral"]]
        alg = Algebra(variables, self.params, [base])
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
        factors = [("*", Pow(Name(v), Num(int(k.p))))
                   for v, k in zip(variables, powers, strict=False) if k != 0]
        return Prod((("*", Num(int(c.p))), ("/", Num(int(c.q))), *factors))


def _inner_power(st: Instance, o: Orthant) -> Expr:
    """I^(e−1) in orthant σ (a monomial of the t_j, or an atom)."""
    q = st.d["root"] - 1
    exponent: Expr = Prod((("*", Num(abs(int(q.p)))), ("/", Num(int(q.q)))))
    return _Rewriter(st, o)(Pow(st.d["inner"], Neg(exponent) if q < 0 else exponent))


def _rewritten(st: Instance, o: Orthant, key: str, e: Expr) -> Expr:
    k = f"rw {o.sigma} {key}"
    if k not in st.cache:
        try:
            st.cache[k] = _Rewriter(st, o)(e)
        except Undecidable as err:
            raise Undecidable(f"σ = {o.sigma}, {key}: {err}") from None
    out: Expr = st.cache[k]
    return out


def _algebra(st: Instance, o: Orthant, exprs: Sequence[Expr]) -> Algebra:
    variables = [*st.t_names(), st.d["integral"], *(f"atom{i}_" for i in range(len(o.atoms)))]
    return Algebra(variables, st.params, list(exprs))


def _rewrite_all(st: Instance, o: Orthant) -> dict[str, Expr]:
    exprs = {"inner": st.d["inner"], "u0": st.d["u0"],
             **{f"the rate of {x}": st.rate(x) for x in (*st.d["chain"], st.d["integral"])}}
    return {k: _rewritten(st, o, k, e) for k, e in exprs.items()}


def _inner_poly(st: Instance, o: Orthant, alg: Algebra) -> fmpq_mpoly:
    n, dd = alg.convert(_rewritten(st, o, "inner", st.d["inner"]))
    # the generators: 2k of sin/cos, the t_j, ξ, the atoms, π
    if alg.uses(n, slice(0, 2 * alg.k)) or alg.uses(dd, slice(0, 2 * alg.k)):
        raise undecided("I holds a sin or cos: ∂I is read from I's monomials in the t_j only", "exact")
    if not dd.is_constant() or alg.uses(n, slice(2 * alg.k + st.r, None)):
        raise reject("I must be a polynomial in |z_j| powers and signs of the chain states only")
    return n * (1 / dd.leading_coefficient())


def _d_inner(st: Instance, o: Orthant, alg: Algebra, j: int) -> Quo:
    """∂I/∂z_j from I's monomials: c·t^m ↦ c·(m/D)·σ_j·t^{m − D} (exponents m < D are not C¹)."""
    poly, d = _inner_poly(st, o, alg), st.powers[j]
    out = alg.ctx.constant(0)
    for exps, coef in zip(poly.monoms(), poly.coeffs(), strict=True):
        m = exps[alg.k * 2 + j]
        if m == 0:
            continue
        if m < d:
            raise reject(f"I is not C¹ in {st.d['chain'][j]}: a term |{st.d['chain'][j]}|^{fmpq(m, d)}")
        rest = list(exps)
        rest[alg.k * 2 + j] = m - d
        out += alg.ctx.from_dict({tuple(rest): coef * fmpq(m, d) * o.sigma[j]})
    return alg.q(out)


def _weights(st: Instance) -> tuple[str, str]:
    p = st.d["weights"]
    kappa = p[1] - p[0]
    if len(p) != st.r + 1 or any(p[i + 1] - p[i] != kappa for i in range(st.r)) or not kappa < 0 \
            or p[0] + (st.r + 1) * kappa != 0 or p[-1] <= 0:
        raise reject(f"the weights {[str(x) for x in p]} are not p_i = p + (i − 1)κ with κ < 0 and "
                     "p + (r + 1)κ = 0")
    missing = [x for x in st.system.states if x not in (*st.d["chain"], st.d["integral"])]
    if missing or st.system.inputs and any(u not in st.system.feedback for u in st.system.inputs):
        raise reject(f"every state must be in the chain or be the integral state (not {missing}), every "
                     "input must have a feedback law")
    return "exact", f"p = {[str(x) for x in p]}: κ = {number(kappa)}, p + (r + 1)κ = 0, α = 1/2"


def _defined(st: Instance, o: Orthant, alg: Algebra, key: str, e: Expr) -> Quo:
    """``e`` (the orthant's form of a written expression) converted, defined where the theorem reads it (the
    domain of the written expression is part of ``structure``: the algebra cancels (ξ − 1)/(ξ − 1) and z/z):
    every denominator met on the way vanishes nowhere (Algebra.defined), and outside ξ̇ every power
    base^q has q > 0. That suffices for the powers: a base holds no ξ and a signed one has q > 0 (the
    rewriter), every base is homogeneous (``homogeneity``) and > 0 on the z-sphere (``z_sphere`` evaluates
    every power of the orthant), so it is > 0 at every z ≠ 0 of the closed orthant, and at z = 0 it is 0 or a
    positive constant: on the faces z_j = 0 as the orthant form reads it, which _faces checks against the
    written form; ξ̇ alone may be undefined on z = 0 (docs/formats.md, host: the argument's S)."""
    start = len(alg.dens)
    out = alg.convert(e)
    try:
        alg.defined(alg.dens[start:])
    except Undecidable as err:
        raise undecided(f"σ = {o.sigma}, {key}: {err}", "exact") from None
    negative = [a.q for i, a in enumerate(o.atoms)
                if f"atom{i}_" in names(e) and a.q < 0 and names(a.base) & set(st.t_names())]
    if negative and key != f"the rate of {st.d['integral']}":
        raise undecided(f"σ = {o.sigma}, {key}: a power {negative[0]} < 0 of a base that is 0 at z = 0 (only "
                        f"the rate of {st.d['integral']} may be undefined there)", "exact")
    return out


def _faces(st: Instance, o: Orthant) -> None:
    """On each face z_S = 0 of orthant σ (S a non-empty set of chain indices): I, u0 and the rates as written,
    z_j, |z_j| and sign(z_j) = 0 for j in S, ≡ their orthant forms at t_S = 0 (whose values the identities
    of ``structure`` then give, by continuity); ξ̇ only where some z_k ≠ 0 (it may be undefined on z = 0).
    Every power of the written form is one of the orthant form's (bases ≥ 0 there) or signed, and only in ξ̇
    may a denominator be a monomial in the free t_k (> 0 inside the face)."""
    chain, dxi = st.d["chain"], f"the rate of {st.d['integral']}"
    exprs = {"inner": st.d["inner"], "u0": st.d["u0"],
             **{f"the rate of {x}": st.rate(x) for x in (*chain, st.d["integral"])}}
    for s in (c for n in range(1, st.r + 1) for c in itertools.combinations(range(st.r), n)):
        face = Orthant(tuple(0 if j in s else x for j, x in enumerate(o.sigma)))
        where = f"σ = {o.sigma}, on " + ", ".join(f"{chain[j]} = 0" for j in s)
        for key, e in ((k, e) for k, e in exprs.items() if k != dxi or len(s) < st.r):
            try:
                mine, known = _Rewriter(st, face, s, o.sigma)(e), len(face.atoms)
                written = _Rewriter(st, face, s)(e)
                if new := [a for a in face.atoms[known:] if not a.signed]:
                    raise Undecidable(f"the power {new[0].q} of {show(new[0].base)}: not the orthant's there")
                alg = _algebra(st, face, [mine, written])
                residual, start = alg.convert(mine), len(alg.dens)
                residual = alg.add(alg.convert(written), alg.neg(residual))
                alg.defined(d for d in alg.dens[start:] if key != dxi or len(d) != 1
                            or any(d.degrees()[:2 * alg.k] + d.degrees()[2 * alg.k + st.r:]))
            except DomainError as err:
                raise reject(f"{where}: {key} as written is undefined there: {err}") from None
            except Undecidable as err:
                raise undecided(f"{where}: {key} as written: {err}", "exact") from None
            identity(alg, residual, f"{where}: {key} as written (sign = 0 there) ≡ its orthant form")


def _structure(st: Instance) -> tuple[str, str]:
    chain, xi, g = st.d["chain"], st.d["integral"], st.d["gains"]
    for o in st.orthants:
        rw = _rewrite_all(st, o)
        power = _inner_power(st, o)
        alg = _algebra(st, o, [*rw.values(), power])
        f = {k: _defined(st, o, alg, k, e) for k, e in rw.items()}
        zs = [alg.mul(alg.num(fmpq(o.sigma[j])), alg.q(alg.x(j) ** st.powers[j])) for j in range(st.r)]
        for i in range(st.r - 1):
            identity(alg, alg.add(f[f"the rate of {chain[i]}"], alg.neg(zs[i + 1])),
                     f"σ = {o.sigma}: ż_{i + 1} ≡ z_{i + 2}")
        xiq = alg.q(alg.x(st.r))
        target = alg.add(alg.mul(alg.num(g["kP"]), f["u0"]), alg.mul(alg.num(g["kI"]), xiq))
        identity(alg, alg.add(f[f"the rate of {chain[-1]}"], alg.neg(target)),
                 f"σ = {o.sigma}: ż_r ≡ k_P·u0 + k_I·ξ")
        dv = alg.mul(alg.mul(alg.num(st.d["root"]), alg.convert(power)), _d_inner(st, o, alg, st.r - 1))
        identity(alg, alg.add(f[f"the rate of {xi}"], alg.mul(alg.num(g["kI"]), dv)),
                 f"σ = {o.sigma}: ξ̇ ≡ −k_I·∂_rV1 with ∂_rV1 = e·I^(e−1)·∂_rI")
        _faces(st, o)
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


def _transcendental(st: Instance, o: Orthant, what: str, e: Expr) -> None:
    """Reject a sin, cos, tan, exp or log in ``e`` (as written) whose argument is not constant in orthant σ
    (a polynomial argument that is not constant varies along the rays of the dilation, so the factor is
    homogeneous of no degree); a sin/cos of a constant one (cos(π·sign(z))) is a constant, of degree 0.
    Innermost first, so that exp(exp(z)) names exp(z)."""
    for node in reversed(list(nodes(e))):
        if isinstance(node, Call) and node.func not in ("abs", "sign", "sqrt") \
                and names(node.arg) & set(st.d["chain"]):
            arg = _Rewriter(st, o)(node.arg)
            alg = _algebra(st, o, [arg])
            if any(alg.uses(p, slice(0, -1)) for p in alg.convert(arg)):
                raise reject(f"{what} holds the transcendental factor {show(node)}: it is not homogeneous "
                             "(degrees are read factor by factor)")


def _degree(st: Instance, alg: Algebra, q: Quo, what: str, atoms: Sequence[fmpq] | None = None) -> fmpq:
    """The weighted degree of ``q`` (a polynomial, every monomial of one degree), ``atoms`` the degrees of
    the orthant's powers (None: ``q`` is a base, which holds none); a sin/cos generator has degree 0 when
    its argument is constant (only π), and no degree otherwise."""
    for i in range(alg.k):
        if any(alg.uses(p, slice(2 * i, 2 * i + 2)) for p in q) and any(alg.uses(p, slice(0, -1))
                                                                      for p in alg.args[i]):
            raise reject(f"{what} holds a sin/cos of {alg.show(alg.args[i][0])}: it is not homogeneous")
    if not q[1].is_constant():
        raise reject(f"{what} is not a polynomial in the orthant's coordinates")
    degrees = [st.d["weights"][j] / st.powers[j] for j in range(st.r)] + [st.d["weights"][-1]]
    degrees += atoms or []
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
    q = st.d["weights"][-1]
    for o in st.orthants:
        rw = _rewrite_all(st, o)
        for what, e in (("I", st.d["inner"]), ("u0", st.d["u0"])):
            _transcendental(st, o, what, e)
        alg = _algebra(st, o, [*rw.values(), *(a.base for a in o.atoms)])
        atoms = [a.q * _degree(st, alg, alg.convert(a.base), f"the base {show(a.base)} of a power {a.q}")
                 for a in o.atoms]  # every power of the orthant, the rates' too (see _defined)
        m = _degree(st, alg, alg.convert(rw["inner"]), "I", atoms)
        if m * st.d["root"] != 2 * q:
            raise reject(f"V1 = I^{st.d['root']} has degree {m * st.d['root']}, not 2·p_(r+1) = {2 * q}")
        du = _degree(st, alg, alg.convert(rw["u0"]), "u0", atoms)
        if du != q:
            raise reject(f"u0 has degree {du}, not p_r + κ = {q}")
    return "exact", (f"I is homogeneous of degree {number(2 * q / st.d['root'])} (V1 of degree "
                     f"{number(2 * q)}) and u0 of degree {number(q)}, monomial by monomial in every orthant, "
                     "and every power's base is homogeneous")


def _restricted(p: fmpq_mpoly, alg: Algebra, j: int) -> fmpq_mpoly:
    """``p`` at t_j = 0: its monomials without t_j."""
    index = 2 * alg.k + j
    terms = {m: c for m, c in zip(p.monoms(), p.coeffs(), strict=True) if m[index] == 0}
    return alg.ctx.from_dict(terms) if terms else alg.ctx.constant(0)


def _smooth(st: Instance) -> tuple[str, str]:
    for o in st.orthants:
        alg = _algebra(st, o, [_rewritten(st, o, "inner", st.d["inner"])])
        for j in range(st.r):
            flipped = tuple(-s if k == j else s for k, s in enumerate(o.sigma))
            other = next(x for x in st.orthants if x.sigma == flipped)
            alg2 = _algebra(st, other, [_rewritten(st, other, "inner", st.d["inner"])])
            for what, mine, theirs in (
                    ("I", _inner_poly(st, o, alg), _inner_poly(st, other, alg2)),
                    (f"∂I/∂{st.d['chain'][j]}", _d_inner(st, o, alg, j)[0], _d_inner(st, other, alg2, j)[0])):
                if str(_restricted(mine, alg, j)) != str(_restricted(theirs, alg2, j)):
                    raise reject(f"{what} differs across {st.d['chain'][j]} = 0 between the orthants "
                                 f"{o.sigma} and {flipped}: I is not C¹")
    return "exact", ("I is C¹: every power of |z_j| in it is 0 or at least 1, and I and ∂_jI agree across "
                     "z_j = 0")


def _atom_values(st: Instance, o: Orthant, env: dict[str, Value]) -> None:
    for i, a in enumerate(o.atoms):
        b = evaluate(a.base, env)
        if a.signed:
            lo, hi = nb.bounds(b)
            ends = [nb.power(nb.apply("abs", x), a.q) for x in (lo, hi)]
            ends = [e if x >= 0 else nb.neg(e) for e, x in zip(ends, (lo, hi), strict=True)]
            env[f"atom{i}_"] = covers.balls([(ends[0], ends[1])])[0]
        else:
            if nb.sign(b) != 1:
                raise Undecidable(f"the base of a power {a.q} is not proved positive")
            env[f"atom{i}_"] = nb.power(b, a.q)


def _values(st: Instance, o: Orthant, t: Sequence[Value]) -> dict[str, Value]:
    """On the z-sphere, orthant σ, at the t balls: I (> 0), V1, the z_j, ∂_jV1 = e·I^(e−1)·∂_jI and u0."""
    rw = _rewrite_all(st, o)
    power = _inner_power(st, o)
    alg = _algebra(st, o, [*rw.values(), power])
    env = _point_env(st, t)
    inner = evaluate(rw["inner"], env)
    if nb.sign(inner) != 1:
        raise Undecidable("I is not proved positive on this box")
    _atom_values(st, o, env)
    full = alg.point([*t, fmpq(0), *(env[f"atom{i}_"] for i in range(len(o.atoms)))])
    ie1 = nb.mul(st.d["root"], nb.power(inner, st.d["root"] - 1))
    out = {"I": inner, "V1": nb.power(inner, st.d["root"]), "u0": evaluate(rw["u0"], env)}
    for j in range(st.r):
        n, d = _d_inner(st, o, alg, j)
        out[f"g{j}"] = nb.mul(ie1, nb.div(alg.value(n, full), alg.value(d, full)))
        out[f"z{j}"] = nb.mul(fmpq(o.sigma[j]), nb.power(t[j], fmpq(st.powers[j])))
    return out


def _point_env(st: Instance, t: Sequence[Value]) -> dict[str, Value]:
    return {**st.params, **dict(zip(st.t_names(), t, strict=True)), st.d["integral"]: fmpq(0)}


def _v1_ball(st: Instance, o: Orthant, t: Sequence[Value]) -> Value:
    """V1 = I^e on a box of the (z, ξ)-sphere, where z may be 0: I ≥ 0 everywhere (it is > 0 on the z-sphere,
    which ``z_sphere`` checks, and homogeneous), and t ↦ t^e is increasing."""
    env = _point_env(st, t)
    return nonnegative_power(evaluate(_rewritten(st, o, "inner", st.d["inner"]), env), st.d["root"])


Face = tuple[Orthant, int | None, int, list[int]]


def faces(st: Instance, with_xi: bool) -> list[Face]:
    """The faces in the order of the covers: (orthant, the chain index at |z_j| = 1 or None for ξ = side,
    side, the free chain indices): |z_j| = 1 for each j and orthant, then (with ξ) ξ = ±1 for each orthant."""
    out: list[Face] = [(o, j, 1, [k for k in range(st.r) if k != j])
                       for j in range(st.r) for o in st.orthants]
    if with_xi:
        out += [(o, None, side, list(range(st.r))) for o in st.orthants for side in (1, -1)]
    return out


def _point(st: Instance, fixed: int | None, free: list[int], box: covers.Box) -> list[Value]:
    balls = covers.balls(box)
    t: list[Value] = [fmpq(1)] * st.r
    for k, b in zip(free, balls, strict=False):
        t[k] = b
    return t


def z_enclosures(st: Instance, face: Face, box: covers.Box) -> dict[str, tuple[Value, Value]]:
    """On one box of a z-sphere face, the pairs (left, right) that ``z_sphere`` compares: V̇1 against
    −c·V1^(1/2) (as (V̇1, V1^(1/2))), u0² against Z2·V1, |z_r·∂_rV1| against Z1·V1."""
    o, fixed, _, free = face
    v = _values(st, o, _point(st, fixed, free, box))
    r, kp = st.r, st.d["gains"]["kP"]
    lie = covers.dot([v[f"g{i}"] for i in range(r - 1)], [v[f"z{i + 1}"] for i in range(r - 1)])
    lie = nb.add(lie, nb.mul(kp, nb.mul(v[f"g{r - 1}"], v["u0"])))
    return {"c": (lie, nonnegative_power(v["V1"], fmpq(1, 2))), "Z2": (nb.mul(v["u0"], v["u0"]), v["V1"]),
            "Z1": (nb.apply("abs", nb.mul(v[f"z{r - 1}"], v[f"g{r - 1}"])), v["V1"])}


def zxi_enclosures(st: Instance, face: Face, box: covers.Box, a: fmpq) -> dict[str, tuple[Value, Value]]:
    """On one box of a (z, ξ)-sphere face: (|z_r·ξ|, V^(3/2)) for Zm, (|(3/2)V^(1/2)ξ − A·z_r|, V) for Zξ."""
    o, fixed, side, free = face
    xi = covers.balls(box[-1:])[0] if fixed is not None else fmpq(side)
    t = _point(st, fixed, free, box[:len(free)])
    big_v = nb.add(_v1_ball(st, o, t), nb.div(nonnegative_power(nb.apply("abs", xi), fmpq(2)), fmpq(2)))
    j = st.r - 1
    zr = nb.mul(fmpq(o.sigma[j]), nb.power(t[j], fmpq(st.powers[j])))
    dxi = nb.sub(nb.mul(fmpq(3, 2), nb.mul(nonnegative_power(big_v, fmpq(1, 2)), xi)), nb.mul(a, zr))
    return {"Zm": (nb.apply("abs", nb.mul(zr, xi)), nonnegative_power(big_v, fmpq(3, 2))),
            "Zxi": (nb.apply("abs", dxi), big_v)}


def _leaf(st: Instance, face: Face, with_xi: bool, label: str, box: covers.Box, path: str) -> None:
    k = st.d["constants"]
    o, fixed, side, _ = face
    where = f"σ = {o.sigma}, " + (f"|{st.d['chain'][fixed]}| = 1" if fixed is not None else f"ξ = {side}") + \
        f", box {covers.show_box(box)}"
    if not with_xi:
        for key, (left, right) in z_enclosures(st, face, box).items():
            if key == "c":
                covers.at_most(nb.add(left, nb.mul(k["c"], right)), fmpq(0), f"V̇1 ≤ −c·V1^(1/2) at {where}")
            else:
                covers.at_most(left, nb.mul(k[key], right), f"{_WHAT[key]} at {where}")
        return
    for key, (left, right) in zxi_enclosures(st, face, box, k["A"]).items():
        covers.at_most(left, nb.mul(k[key], right), f"{_WHAT[key]} at {where}")


_WHAT = {"Z2": "u0² ≤ Z2·V1", "Z1": "|z_r·∂_rV1| ≤ Z1·V1", "Zm": "|z_r·ξ| ≤ Zm·V^(3/2)",
         "Zxi": "|(3/2)V^(1/2)ξ − A·z_r| ≤ Zξ·V"}


def face_box(fixed: int | None, free: list[int], with_xi: bool) -> covers.Box:
    """The box a face's cover covers: each free t_k in [0, 1], then ξ in [−1, 1] on a z-face with ξ."""
    box: covers.Box = [(fmpq(0), fmpq(1))] * len(free)
    return box + [(fmpq(-1), fmpq(1))] if with_xi and fixed is not None else box


def _walk_faces(st: Instance, key: str, with_xi: bool) -> int:
    all_faces = faces(st, with_xi)
    trees = sc.array(st.d[key], key, len(all_faces), len(all_faces))
    total = 0
    for i, (face, tree) in enumerate(zip(all_faces, trees, strict=True)):
        total += covers.walk(tree, join(key, i), face_box(face[1], face[3], with_xi), ("bounds",),
                             partial(_leaf, st, face, with_xi))
    return total


def _z_sphere(st: Instance) -> tuple[str, str]:
    n = _walk_faces(st, "z_covers", False)
    return "rigorous", (f"on the z-sphere (every face |z_j| = 1, every orthant; {n} leaf boxes, arb): I > 0, "
                        "V̇1 ≤ −c·V1^(1/2), u0² ≤ Z2·V1, |z_r·∂_rV1| ≤ Z1·V1")


def _zxi_sphere(st: Instance) -> tuple[str, str]:
    n = _walk_faces(st, "zxi_covers", True)
    return "rigorous", (f"on the (z, ξ)-sphere ({n} leaf boxes, arb): |z_r·ξ| ≤ Zm·V^(3/2) and "
                        "|(3/2)V^(1/2)ξ − A·z_r| ≤ Zξ·V")


def _constants(st: Instance) -> tuple[str, str]:
    k, g = st.d["constants"], st.d["gains"]
    if not all(k[x] > 0 for x in ("c", "A", "d", "delta_star")) or min(k.values()) < 0:
        raise reject("c, A, d and δ* must be positive and the bounds non-negative")
    if k["A"] * (g["kP"] ** 2 * k["Z2"] / (2 * g["kI"]) + g["kI"] * k["Z1"]) > k["c"] / 2:
        raise reject("A·(k_P²·Z2/(2k_I) + k_I·Z1) ≤ c/2 fails")
    if k["A"] * k["Zm"] > fmpq(1, 2):
        raise reject("A·Zm ≤ 1/2 fails: W may not lie between V^(3/2)/2 and 3V^(3/2)/2")
    m = min(k["c"], k["A"] * g["kI"])
    if 9 * k["d"] ** 3 > 4 * m ** 3:
        raise reject(f"d = {k['d']} is above min(c, A·k_I)·(2/3)^(2/3)")
    if 32 * k["delta_star"] ** 3 * k["Zxi"] ** 3 > k["d"] ** 3:
        raise reject(f"δ* = {k['delta_star']} is above d/(2^(5/3)·Zξ)")
    return "exact", (f"A·(k_P²Z2/(2k_I) + k_I·Z1) ≤ c/2, A·Zm ≤ 1/2, d = {number(k['d'])} ≤ "
                     f"min(c, A·k_I)·(2/3)^(2/3), δ* = {number(k['delta_star'])} ≤ d/(2^(5/3)·Zξ)")


_CHECKS: dict[str, Callable[[Instance], tuple[str, str]]] = {
    "weights": _weights, "structure": _structure, "homogeneity": _homogeneity, "smooth": _smooth,
    "z_sphere": _z_sphere, "zxi_sphere": _zxi_sphere, "constants": _constants}


_CLAIMS = ob.Claims(lambda st: st.d["constants"], dict.fromkeys(CLAIMS, sc.rational),
                     f"the claims {list(CLAIMS)} are the instantiation's constants")


def _statement(st: Instance) -> tuple[str, str]:
    k, d = st.d["constants"], st.d
    values = {"r": str(st.r), "chain": ", ".join(d["chain"]), "xi": d["integral"], "u0": d["u0_text"],
              "V1": f"({d['inner_text']})^({d['root']})", "A": number(k["A"]), "d": number(k["d"]),
              "c": number(k["c"]), "delta_star": number(k["delta_star"]),
              "weights": ", ".join(str(p) for p in d["weights"])}
    return fill("host", HOST, values)


def instantiate(cert: Mapping[str, object], system: System, path: str) -> Instance:
    """The certificate's instantiation as read (FormatError names the first problem)."""
    ip = join(path, "instantiation")
    inst = sc.fields(cert["instantiation"], ip, KEYS)
    require_ordinary(system, "host")
    cp = join(ip, "chain")
    chain = [sc.identifier(x, join(cp, i)) for i, x in enumerate(sc.array(inst["chain"], cp, MAX_CHAIN))]
    xi = sc.identifier(inst["integral"], join(ip, "integral"))
    if not chain or len({*chain, xi}) != len(chain) + 1 or any(x not in system.states for x in (*chain, xi)):
        raise FormatError(f"{cp}: expected distinct states of the system for the chain and the integral "
                          "state")
    wp = join(ip, "weights")
    weights = [sc.rational(x, join(wp, i)) for i, x in enumerate(sc.array(inst["weights"], wp, len(chain) + 1,
                                                                       len(chain) + 1))]
    gp, kp = join(ip, "gains"), join(ip, "constants")
    gains = sc.rational_fields(inst["gains"], gp, ("kP", "kI"))
    if not all(v > 0 for v in gains.values()):
        raise FormatError(f"{gp}: k_P and k_I must be positive")
    constants = sc.rational_fields(inst["constants"], kp, CONSTANTS)
    allowed = [name for name, _ in system.parameters] + chain
    texts = {k: sc.string(inst[k], join(ip, k)) for k in ("inner", "u0")}
    root = sc.rational(inst["root"], join(ip, "root"))
    if not 0 < root:
        raise FormatError(f"{join(ip, 'root')}: the exponent e of V1 = I^e must be positive")
    d: dict[str, Any] = {
        "chain": chain, "integral": xi, "weights": weights, "gains": gains, "constants": constants,
        "root": root, "inner_text": texts["inner"], "u0_text": texts["u0"],
        "inner": sc.expression(texts["inner"], join(ip, "inner"), allowed),
        "u0": sc.expression(texts["u0"], join(ip, "u0"), allowed),
        "z_covers": inst["z_covers"], "zxi_covers": inst["zxi_covers"]}
    return Instance(system, closed_loop(system), d)


def check(cert: Mapping[str, object], system: System, path: str) -> CertificateVerdict:
    """Check one ``host`` certificate found at JSON ``path``."""
    return ob.check_kind(cert, path, (KEYS, CLAIMS, ORDER), lambda *_: instantiate(cert, system, path),
                         _CHECKS, _CLAIMS, _statement)
