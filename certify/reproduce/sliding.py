"""Seed 002 §4 (sliding modes with a state-dependent perturbation) and its appendices C and D, recomputed.

The rows follow :mod:`certify.reproduce.claim`: each printed formula is a claim, recomputed from its
definitions in exact arithmetic (sympy over symbolic gains, rationals, and ``arb`` balls only for the
square roots and eigenvalues that are irrational), with a verdict and the reason. The numbers are those
of ``systems/smc_dynamic.sys`` and ``systems/sta.sys``, read from their parameters: the seed's (4.19)–(4.21)
with s = L·z1 + z2 + H·ω, ω' = G·z1 + F·ω, and the super-twisting gains α1, α2, μ; Theorem 4's gain
bounds take δ, δ_t, δ_z, μ_max and the invariant set from sta.sys's certificate once the kernel verifies
it (:func:`sta_data`). `CLAIMS` lists the rows.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from functools import cache, partial

import sympy
from flint import arb

from certify.dsl import load
from certify.kernel import numbers as nb
from certify.reproduce.claim import SEED_002, SYSTEMS_DIR, Claim, Outcome, outward, pending, row, verified

#: sta.sys's certificate, read (and re-checked by the kernel) for Theorem 4's constants once generated.
STA_PROOF = SYSTEMS_DIR.parent / "proofs" / "sta.cert.json"
HOST_PROOF = SYSTEMS_DIR.parent / "proofs" / "host_r2.cert.json"
#: Stand-ins for the constants of sta.sys's certificate while there is none: bounds of Δ = e1/2 + sin(z1)/5
#: + sin(z2)/10 valid everywhere on the oscillator's unit circle, |e1|, |e2| ≤ 1.
STAND_IN = {"delta": Fraction(4, 5), "delta_t": Fraction(1, 2), "delta_z": Fraction(1, 5)}
ALPHA1, ALPHA2 = sympy.symbols("alpha1 alpha2", positive=True)


@cache
def parameters(name: str) -> dict[str, Fraction]:
    """The exact parameters of ``systems/NAME.sys``."""
    system = load(SYSTEMS_DIR / f"{name}.sys")
    return {str(k): _rational(v) for k, v in system.parameter_values().items()}


def _rational(x: sympy.Expr) -> Fraction:
    return Fraction(int(x.p), int(x.q))


def _ball(x: Fraction) -> arb:
    return arb(x.numerator) / x.denominator


def _enclose(x: arb, digits: int = 6) -> str:
    """An outward-rounded decimal enclosure of the ball ``x`` (computed at the kernel's precision)."""
    lo, hi = nb.bounds(x)
    return outward(Fraction(int(lo.p), int(lo.q)), Fraction(int(hi.p), int(hi.q)), digits)


def lyapunov(a: sympy.Matrix) -> sympy.Matrix:
    """The symmetric P with AᵀP + PA = −I, solved exactly (entries may be symbolic)."""
    n = a.rows
    names = sympy.symbols(f"p0:{n * n}")
    p = sympy.Matrix(n, n, lambda i, j: names[min(i, j) * n + max(i, j)])
    unknowns = sorted(p.free_symbols, key=str)
    (solution,) = sympy.solve(list(a.T * p + p * a + sympy.eye(n)), unknowns, dict=True)
    return sympy.simplify(p.subs(solution))


def sta_matrix() -> sympy.Matrix:
    """A_s of (4.29): ½[[−α1, 1], [−α2, 0]] (the STA in ζ = (⌈s⌋^{1/2}, μv))."""
    return sympy.Rational(1, 2) * sympy.Matrix([[-ALPHA1, 1], [-ALPHA2, 0]])


@cache
def _p_s_symbolic() -> sympy.ImmutableMatrix:
    return sympy.ImmutableMatrix(lyapunov(sta_matrix()))


def p_s(alpha1: Fraction | None = None, alpha2: Fraction | None = None) -> sympy.Matrix:
    """P_s of (4.29), symbolic in α1, α2 > 0 or at the given gains."""
    p = sympy.Matrix(_p_s_symbolic())
    return p if alpha1 is None else p.subs({ALPHA1: alpha1, ALPHA2: alpha2})


def p_s_row() -> Outcome:
    """(4.29): P_s solved exactly for symbolic α1, α2 > 0, its residual re-checked, and P_s ≻ 0."""
    p = p_s()
    residual = sympy.simplify(sta_matrix().T * p + p * sta_matrix() + sympy.eye(2))
    det = sympy.factor(sympy.simplify(p.det()))
    shown = (f"p11 = {sympy.factor(p[0, 0])}, p12 = {p[0, 1]}, p22 = {sympy.factor(p[1, 1])}; "
             f"det P_s = {det}").replace("alpha", "α").replace("**", "^")
    positive = bool(p[0, 0].is_positive and det.is_positive)
    if residual != sympy.zeros(2, 2) or p[0, 1] != -1 or not positive:
        return shown, "differs", "the Lyapunov equation does not give p12 = −1 with P_s ≻ 0"
    return shown, "reproduced", ("p12 = −1 is not a choice: entry (2, 2) of A_sᵀP_s + P_sA_s = −I reads "
                                 "p12 = −1; P_s ≻ 0 for every α1, α2 > 0 (p11 > 0, det P_s > 0)")


def _level_set(c: Fraction) -> tuple[Fraction, sympy.Matrix]:
    """k(c) of (4.32) and P_s⁻¹ at sta.sys's gains."""
    gains = parameters("sta")
    p = p_s(gains["alpha1"], gains["alpha2"])
    return _rational(p.det() / p[1, 1]) * c, p.inv()


#: The level c of Γ_{c,μ}, symbolic.
C_LEVEL = sympy.Symbol("c", positive=True)


@cache
def _symbolic_maxima() -> tuple[sympy.Expr, sympy.Expr]:
    """max |s| = k(c)·(P_s⁻¹)_11 and (μ·max |v|)² = k(c)·(P_s⁻¹)_22 on Γ_{c,μ}, for symbolic α1, α2, c."""
    p = p_s()
    k = p.det() / p[1, 1] * C_LEVEL
    return sympy.simplify(k * p.inv()[0, 0]), sympy.simplify(k * p.inv()[1, 1])


def s_max_row(c: Fraction) -> Outcome:
    """(4.32)–(4.33): max |s| = max ζ1² over ζᵀP_sζ ≤ k is k·(P_s⁻¹)_11 (for all gains, and at sta.sys's)."""
    general = _symbolic_maxima()[0]
    k, inverse = _level_set(c)
    s_max = k * _rational(inverse[0, 0])
    shown = f"k = {k}, max |s| = k·(P_s⁻¹)_11 = {s_max}"
    if general != C_LEVEL or s_max != c:
        return shown, "differs", f"max |s| over Γ is {general}, not c"
    return shown, "reproduced", ("(P_s⁻¹)_11 = p22/det P_s, so max ζ1² = c exactly for every α1, α2; and "
                                 "s = ζ1|ζ1| takes every value of [−c, c] on Γ, which is (4.33)")


def v_bound(c: Fraction, mu: Fraction) -> Outcome:
    """The printed |v| ≤ (1/μ)·sqrt(p11/p22)·c of (4.33) against max |v| = sqrt(k·(P_s⁻¹)_22)/μ on Γ."""
    gains = parameters("sta")
    p = p_s(gains["alpha1"], gains["alpha2"])
    k, inverse = _level_set(c)
    ratio = _rational(p[0, 0] / p[1, 1])
    printed_sq, true_sq = ratio * c**2 / mu**2, k * _rational(inverse[1, 1]) / mu**2  # both squared, exact
    with nb.working_precision():
        printed, true = _ball(printed_sq).sqrt(), _ball(true_sq).sqrt()
        shown = f"max |v| = ({true_sq})^(1/2) ∈ {_enclose(true)}; printed bound ∈ {_enclose(printed)}"
    p11, p22 = p_s()[0, 0], p_s()[1, 1]
    ratio_sq = sympy.simplify(p11 / p22 * C_LEVEL**2 / _symbolic_maxima()[1])  # (printed/max)², all gains
    if ratio_sq != C_LEVEL:
        return shown, "not_reproduced", f"(printed/max)² = {ratio_sq}, not c: the notes below do not apply"
    if printed_sq == true_sq:
        return shown, "reproduced", "at c = 1 the printed bound is the maximum"
    if printed_sq > true_sq:
        return shown, "reproduced", (f"valid, not tight: the true maximum is sqrt(c·p11/p22)/μ, the printed "
                                     f"bound is sqrt(c) = {c}^(1/2) times it")
    zeta1_sq = k * _rational(inverse[0, 1]) ** 2 / _rational(inverse[1, 1])  # ζ* = (k/(P⁻¹)_22)^½·P⁻¹e2
    return shown, "differs", (
        f"not an upper bound for c < 1: the point ζ* = (k/(P_s⁻¹)_22)^(1/2)·P_s⁻¹e2 of ∂Γ is s = {zeta1_sq}, "
        f"v = ({true_sq})^(1/2) > ({printed_sq})^(1/2); the maximum is sqrt(c·p11/p22)/μ, the printed "
        "bound sqrt(p11/p22)·c/μ is sqrt(c) times it")


@cache
def iss_block(name: str = "smc_dynamic") -> tuple[sympy.ImmutableMatrix, ...]:
    """A, B of (4.21)'s (z1, ω) block for systems/NAME.sys (ż1 = z2 = s − L·z1 − H·ω), and P of (4.22)."""
    q = parameters(name)
    a = sympy.Matrix([[-q["L"], -q["H"]], [q["G"], q["F"]]])
    return sympy.ImmutableMatrix(a), sympy.ImmutableMatrix([1, 0]), sympy.ImmutableMatrix(lyapunov(a))


def _eigen(p: sympy.Matrix) -> tuple[arb, arb]:
    """λmin, λmax of a rational symmetric 2×2 matrix, as balls (call at working precision)."""
    tr, det = _ball(_rational(p.trace())), _ball(_rational(p.det()))
    root = (tr * tr - 4 * det).sqrt()
    return (tr - root) / 2, (tr + root) / 2


def _a_values(name: str = "smc_dynamic") -> tuple[arb, arb, Fraction, Fraction, Fraction]:
    """(4.23)'s and (4.34)'s a, ‖PB‖², det P and BᵀP³B (call at working precision)."""
    _, b, p = iss_block(name)
    pb_sq, det, p3 = (_rational(x) for x in ((b.T * p * p * b)[0], p.det(), (b.T * p**3 * b)[0]))
    lam_min, lam_max = _eigen(p)
    norm = _ball(pb_sq).sqrt()
    return 2 * lam_min * norm, 2 * lam_max.sqrt() * norm, pb_sq, det, p3


def least_a() -> arb | None:
    """The least a for which V̇ = −|y|² + 2yᵀPB·s ≤ 0 on all of {V = (ac)²} for every |s| ≤ c (call at
    working precision); ``None`` if the root below is not provably above λmax(P).

    V̇ > 0 exactly on the open disks |y ∓ c·PB| < c‖PB‖, so the least level is the maximum of V = yᵀPy
    over the closed disk: at its maximiser Py = ν(y − c·PB) with ν > λmax(P) (the trust-region condition
    of a global maximum), i.e. y = cν(νI − P)⁻¹PB with |P(νI − P)⁻¹PB| = ‖PB‖; cleared of the determinant
    this is a quartic in ν, whose largest real root is isolated in rationals.
    """
    _, b, p = iss_block()
    pb, nu = p * b, sympy.Symbol("nu")
    m = nu * sympy.eye(2) - p
    gap = p * m.adjugate() * pb
    poly = sympy.Poly(sympy.expand((gap.T * gap)[0] - (pb.T * pb)[0] * m.det() ** 2), nu)
    (lo, hi), _ = max(poly.intervals(eps=sympy.Rational(1, 10**40)), key=lambda root: root[0][0])
    root = _ball(_rational(lo)).union(_ball(_rational(hi)))
    if not root > _eigen(p)[1]:
        return None
    q = [[_ball(_rational(x)) for x in row] for row in p.tolist()]
    v = [_ball(_rational(x)) for x in pb]
    m11, m12, m22 = root - q[0][0], -q[0][1], root - q[1][1]
    scale = root / (m11 * m22 - m12 * m12)
    y = [scale * (m22 * v[0] - m12 * v[1]), scale * (m11 * v[1] - m12 * v[0])]
    level = q[0][0] * y[0] * y[0] + 2 * q[0][1] * y[0] * y[1] + q[1][1] * y[1] * y[1]
    return level.sqrt()


def a_min_row() -> Outcome:
    """(4.23): is {V ≤ (ac)²} invariant while |s| ≤ c with a = 2λmin(P)‖PB‖? A witness on its boundary.

    At y = t·PB, s = c: V̇ = −|y|² + 2yᵀPB·s = t(2c − t)‖PB‖², positive for 0 < t < 2c, and V(y) =
    t²·BᵀP³B; on the boundary t² = a²c²/BᵀP³B = 4λmin²‖PB‖²c²/BᵀP³B ≤ 4·det(P)·‖PB‖²c²/BᵀP³B (since
    λmin² ≤ λminλmax), a rational bound below 4c².
    """
    with nb.working_precision():
        a, _, pb_sq, det, p3 = _a_values()
        t_bound = det * pb_sq / p3  # (t/2c)² ≤ this, exactly
        t = a / _ball(p3).sqrt()  # t/c on the boundary
        shown = f"a = {_enclose(a)}; witness y = t·PB, s = c, t = {_enclose(t)}·c: V̇ > 0"
    if t_bound >= 1:
        return shown, "not_reproduced", "the witness y = t·PB does not apply here (t ≥ 2c)"
    return shown, "differs", (
        f"with this a the set is not invariant: P = {iss_block()[2].tolist()} (AᵀP + PA = −I), and at "
        f"y = t·PB, s = c on the boundary V = (ac)², V̇ = t(2c − t)‖PB‖² > 0, because (t/2c)² = "
        f"λmin²‖PB‖²/BᵀP³B ≤ det P·‖PB‖²/BᵀP³B = {t_bound} < 1. (4.23) has λmin where (4.34) has "
        "λmax^(1/2)")


def a_max_row() -> Outcome:
    """(4.34): a = 2λmax^{1/2}(P)‖PB‖ suffices: on V = (ac)², |y|² ≥ V/λmax = 4‖PB‖²c², so |y| ≥ 2‖PB‖|s|
    and V̇ ≤ −|y|(|y| − 2‖PB‖|s|) ≤ 0."""
    with nb.working_precision():
        a_min, a_max, *_ = _a_values()
        least = least_a()
        shown = f"a = {_enclose(a_max)} (the a of (4.23) is {_enclose(a_min)})"
        sharp = "" if least is None else ("; sufficient, not the least: V̇ ≤ 0 on all of {V = (ac)²} for "
                                          f"every |s| ≤ c exactly when a ≥ {_enclose(least)}")
    return shown, "reproduced", ("on the boundary V = (ac)², |y|² ≥ V/λmax(P) = 4‖PB‖²c², so |y| ≥ 2‖PB‖|s| "
                                 "and V̇ = −|y|² + 2yᵀPB·s ≤ −|y|(|y| − 2‖PB‖|s|) ≤ 0 while |s| ≤ c: "
                                 "{V ≤ c_ω²} is invariant for every c_ω ≥ ac" + sharp)


def d7_row() -> Outcome:
    """(D.7): 2‖PB‖ = λmax^{−1/2}(P)·a holds for (4.34)'s a; (D.8) defines a as in (4.23)."""
    with nb.working_precision():
        a_min, _, pb_sq, _, _ = _a_values()
        lam_max = _eigen(iss_block()[2])[1]
        two_pb, scaled = 2 * _ball(pb_sq).sqrt(), a_min / lam_max.sqrt()
        shown = f"2‖PB‖ = {_enclose(two_pb)}; λmax^(−1/2)·a with (D.8)'s a = {_enclose(scaled)}"
        smaller = bool(scaled < two_pb)
    if not smaller:
        return shown, "not_reproduced", "the two sides are not provably different at the kernel's precision"
    return shown, "differs", ("(D.7) is the identity a = 2λmax^(1/2)‖PB‖ of (4.34), which the argument (D.9) "
                              "needs; (D.8) then defines a = 2λmin(P)‖PB‖ as (4.23) does, and with that a "
                              "λmax^(−1/2)·a = 2‖PB‖·λmin/λmax^(1/2) is smaller than 2‖PB‖")


def d3_row() -> Outcome:
    """(D.3): the derivative of V0 = s²/2 along ṡ = −ρ·sign(s) + Δ, printed as −ρ|s| + Δ ≤ −(ρ − δ)|s| < 0."""
    s, rho, delta = sympy.symbols("s rho delta", real=True)
    perturbation = sympy.Symbol("Delta", real=True)
    rate = sympy.expand(s * (-rho * sympy.sign(s) + perturbation)).subs(s * sympy.sign(s), sympy.Abs(s))
    printed = -rho * sympy.Abs(s) + perturbation
    shown = str(rate).replace("rho", "ρ").replace("Delta", "Δ")
    if sympy.simplify(rate - printed) == 0:
        return shown, "reproduced", ""
    # the printed right-hand side at |s| = 1/2, Δ = δ, against its bound −(ρ − δ)|s|
    excess = sympy.simplify((printed - (-(rho - delta) * sympy.Abs(s))).subs({s: sympy.Rational(1, 2),
                                                                            perturbation: delta}))
    return shown, "differs", ("V̇0 = s·ṡ = −ρ|s| + sΔ: the printed −ρ|s| + Δ lacks the factor s, and its "
                              f"bound fails (at s = 1/2, Δ = δ it exceeds −(ρ − δ)|s| by "
                              f"{str(excess).replace('delta', 'δ')}); with sΔ the bound −(ρ − δ)|s| holds, "
                              "as |sΔ| ≤ δ|s|")


#: Appendix C (Theorem 1's proof) with α = 1/2: the facts recomputed symbolically.
K_P, K_I, A_, U0, XI, ZR, DV1 = sympy.symbols("k_p k_I A u0 xi z_r dV1", real=True)


def c9_row() -> Outcome:
    """(C.9): the terms of Ẇ from −A·z_r·ξ, with ż_r = k_p·u0 + k_I·ξ and ξ̇ = −k_I·∂_rV1."""
    terms = sympy.expand(-A_ * ((K_P * U0 + K_I * XI) * XI + ZR * (-K_I * DV1)))
    printed = -A_ * K_P * U0 * XI + A_ * K_I * XI * DV1 - A_ * K_I * XI**2 / 2
    shown = str(terms).replace("xi", "ξ").replace("**", "^").replace("dV1", "∂_rV1")
    if sympy.expand(terms - printed) == 0:
        return shown, "reproduced", ""
    return shown, "differs", ("the derivative of −A·z_r·ξ is −A·k_p·u0·ξ − A·k_I·ξ² + A·k_I·z_r·∂_rV1: the "
                              "printed (C.9) has ξ·∂_rV1 for z_r·∂_rV1 and ξ²/2 for ξ²; (C.13) has the "
                              "recomputed terms (bounded by their absolute value), so the proof goes on "
                              "from the right expression")


def _gram_pivots(m: sympy.Matrix) -> list[sympy.Expr]:
    """The LDLᵀ pivots of a symmetric 2×2 matrix."""
    return [m[0, 0], m[1, 1] - m[0, 1] ** 2 / m[0, 0]]


def c14_row() -> Outcome:
    """(C.14): −A k_p u0 ξ − A k_I ξ² ≤ A k_p² u0²/k_I − ½ A k_I ξ² for A, k_I > 0.

    RHS − LHS = (A/k_I)·(x² + xy + ½y²) in x = k_p·u0, y = k_I·ξ: true iff the Gram matrix is ⪰ 0;
    with a free coefficient C of x² (or 1 − β of y²) the sharp constants are where its determinant is 0.
    """
    x, y, c, beta = sympy.symbols("x y C beta", real=True)
    gap = sympy.expand((A_ * K_P**2 * U0**2 / K_I - A_ * K_I * XI**2 / 2)
                       - (-A_ * K_P * U0 * XI - A_ * K_I * XI**2))
    form = sympy.expand(gap * K_I / A_).subs({U0: x / K_P, XI: y / K_I})
    gram = sympy.Matrix([[form.coeff(x, 2), form.coeff(x, 1).coeff(y, 1) / 2],
                         [form.coeff(x, 1).coeff(y, 1) / 2, form.coeff(y, 2)]])
    pivots = _gram_pivots(gram)
    best_c = sympy.solve(sympy.Matrix([[c, gram[0, 1]], [gram[0, 1], gram[1, 1]]]).det(), c)[0]
    best_beta = sympy.solve(sympy.Matrix([[gram[0, 0], gram[0, 1]], [gram[0, 1], 1 - beta]]).det(), beta)[0]
    shown = f"RHS − LHS = (A/k_I)·({form}) with x = k_p·u0, y = k_I·ξ; LDLᵀ pivots {pivots}"
    if not all(p > 0 for p in pivots):
        return shown, "differs", "the Gram matrix of RHS − LHS is not positive semidefinite"
    return shown, "reproduced", (
        f"true (x² + xy + ½y² = (x + y/2)² + y²/4), and loose: the Gram matrix is positive definite, so "
        f"the coefficient 1 of A·k_p²·u0²/k_I can be {best_c} (keeping −½A·k_I·ξ²), or −½A·k_I·ξ² can be "
        f"−{best_beta}·A·k_I·ξ² (keeping 1)")


def c48_row() -> Outcome:
    """(C.48)'s step '(3/2)^{1/(2−α)} < 3/2 ⟹ (3/2)V ≤ (3/2)^{1/(2−α)}V' (α = 1/2, V > 0): compare cubes."""
    lhs_cubed, rhs_cubed = Fraction(3, 2) ** 3, Fraction(3, 2) ** 2  # ((3/2)^(2/3))³ = 9/4
    shown = f"(3/2)³ = {lhs_cubed} > ((3/2)^(2/3))³ = {rhs_cubed}: (3/2)V > (3/2)^(2/3)V"
    if lhs_cubed <= rhs_cubed:
        return shown, "reproduced", ""
    return shown, "differs", ("the step is reversed: (3/2)^(2/3) < 3/2 gives (3/2)^(2/3)V ≤ (3/2)V, which is "
                              "what the conclusion W^(2/3) ≤ (3/2)V of (C.48) needs, so the conclusion holds")


def rate(published: Fraction, name: str) -> Outcome:
    """(C.46)–(C.52): the best d with Ẇ ≤ −d·W^{2/3} from W ≤ (3/2)V^{3/2} and Ẇ ≤ −A·k_I·V (α = 1/2).

    V ≥ ((2/3)W)^{2/3}, so Ẇ ≤ −A·k_I·(2/3)^{2/3}·W^{2/3}, and equality in both inequalities shows no
    larger d follows from them: d/(A·k_I) = (4/9)^{1/3}, compared through cubes.
    """
    best_cubed = Fraction(4, 9)
    with nb.working_precision():
        shown = (f"best d of the two inequalities = (2/3)^(2/3)·A·k_I ∈ "
                 f"{_enclose(_ball(best_cubed).root(3), 4)}·A·k_I")
    if published**3 > best_cubed:
        return shown, "differs", f"{name} is larger than the two inequalities give"
    with nb.working_precision():
        factor = _enclose(_ball(best_cubed).root(3) / _ball(published), 3)
    return shown, "reproduced", (f"valid, not tight: {name} = {published}·A·k_I is below the best d of the "
                                 f"two inequalities, which is {factor} times larger (for the W of "
                                 "host_r1.sys and host_r2.sys the kernel checks Ẇ ≤ −d·W^(2/3) directly, up "
                                 "to 2·A·k_I: Ẇ = −A·k_I·ξ² and W^(2/3) = ξ²/2 at z = 0)")


def _u_max(level: arb, c: Fraction, a: sympy.Matrix, p: sympy.Matrix) -> arb:
    """(4.38)'s U_max: max of |z2| + |u0| (‖Az1 + Bz2‖ = |ż1| = |z2| for the double integrator) over
    Φ = {|s| ≤ c, yᵀPy ≤ level}, y = (z1, ω), with z2 = s − L·z1 − H·ω and u0 = −L·z2 − H(G·z1 + F·ω),
    where A = [[−L, −H], [G, F]] is the (z1, ω) block's matrix.

    |z2| + |u0| is the largest of σ1·z2 + σ2·u0 over signs σ; each is linear, (q_s, g)·(s, y), and its
    maximum over Φ is |q_s|·c + (level·gᵀP⁻¹g)^{1/2} (call at working precision).
    """
    lv, h, g_, f = -a[0, 0], -a[0, 1], a[1, 0], a[1, 1]
    z2 = sympy.Matrix([1, -lv, -h])  # coefficients of (s, z1, ω)
    u0 = -lv * z2 + sympy.Matrix([0, -h * g_, -h * f])
    values = []
    for form in (z2 + u0, z2 - u0):  # the signs σ and −σ give the same maximum
        g = form[1:, 0]
        reach = (level * _ball(_rational((g.T * p.inv() * g)[0]))).sqrt()
        values.append(_ball(abs(_rational(form[0])) * c) + reach)
    return values[0].max(values[1])


@dataclass(frozen=True)
class StaData:
    """What Theorem 4's gains are evaluated with: the gains, level c, the (z1, ω) block's A and ISS set
    {yᵀPy ≤ level} (``None``: the infimum (ac)² of (4.34)), the bounds δ, δ_t, δ_z of Assumption 2 and the
    certified μ_max."""

    alpha1: Fraction
    alpha2: Fraction
    mu: Fraction
    c: Fraction
    a: sympy.Matrix
    p: sympy.Matrix
    level: Fraction | None
    constants: dict[str, Fraction]
    mu_max: Fraction | None
    origin: str


@cache
def sta_data() -> StaData:
    """sta.sys's certificate (proofs/sta.cert.json) when the kernel verifies it, else the file's parameters
    with the stand-ins :data:`STAND_IN` and c = 1."""
    cert, origin = verified(STA_PROOF)
    if cert is None:
        q = parameters("sta")
        a, _, p = iss_block("sta")
        return StaData(q["alpha1"], q["alpha2"], q["mu"], Fraction(1), a, p, None, STAND_IN, None,
                       f"{origin}: stand-in bounds valid on the whole unit circle of the oscillator")
    inst, claims = cert["instantiation"], cert["claims"]
    gains = {k: Fraction(v) for k, v in inst["gains"].items()}
    (block,) = inst["iss"]
    a, p = (sympy.Matrix([[sympy.Rational(x) for x in r] for r in block[k]]) for k in ("A", "P"))
    return StaData(gains["alpha1"], gains["alpha2"], gains["mu"], Fraction(inst["level"]), a, p,
                   Fraction(block["level"]), {k: Fraction(claims[k]) for k in STAND_IN},
                   Fraction(claims["mu_max"]), origin)


def _gains(d: StaData) -> dict[str, arb]:
    """U_max, μ0, γ and μ1 of (4.38), (4.43)–(4.44) (call at working precision); P0B0 of (4.43), which the
    seed does not define, read as P_sB_s."""
    delta, delta_t, delta_z = (_ball(d.constants[k]) for k in ("delta", "delta_t", "delta_z"))
    p = p_s(d.alpha1, d.alpha2)
    k = _rational(p.det() / p[1, 1]) * d.c
    if d.level is None:
        _, a_max, *_ = _a_values("sta")
        level = (a_max * _ball(d.c)) ** 2
    else:
        level = _ball(d.level)
    u_max = _u_max(level, d.c, d.a, d.p)
    psbs = _ball(_rational(p[0, 1] ** 2 + p[1, 1] ** 2)).sqrt()
    mu0 = (_ball(k) / _eigen(p)[0]).sqrt() / (delta * psbs)
    gamma = (mu0 * (delta_t + delta_z * u_max + delta_z * delta)
             + delta_z * (_ball(d.alpha1) + _ball(_rational(p[0, 0] / p[1, 1])).sqrt()) * _ball(d.c).sqrt())
    mu1 = 1 / (2 * gamma * psbs)
    return {"level": level, "u_max": u_max, "mu0": mu0, "gamma": gamma, "mu1": mu1}


def _used(d: StaData) -> str:
    level = "c_ω² = (ac)², the infimum (4.34) allows" if d.level is None else f"c_ω² = {d.level}"
    return (f"c = {d.c}, {level}, δ = {d.constants['delta']}, δ_t = {d.constants['delta_t']}, δ_z = "
            f"{d.constants['delta_z']} ({d.origin})")


def u_max_row() -> Outcome:
    d = sta_data()
    with nb.working_precision():
        g = _gains(d)
        shown = f"U_max = {_enclose(g['u_max'], 4)} with c_ω² ∈ {_enclose(g['level'], 4)}"
    return shown, "reproduced", ("Φ = {|s| ≤ c, V(z1, ω) ≤ c_ω²} does not involve μ (Lemma 1, by (4.33)), "
                                 "and |z2| + |u0| is a maximum of linear forms of (s, z1, ω) on it; "
                                 f"{_used(d)}")


def mu0_row() -> Outcome:
    d = sta_data()
    with nb.working_precision():
        shown = f"μ0 = {_enclose(_gains(d)['mu0'], 4)} with P0B0 read as P_sB_s"
    return shown, "not_reproduced", ("P0B0 is not defined in the seed; read as P_sB_s, ‖P_sB_s‖ = "
                                     f"(p12² + p22²)^(1/2); {_used(d)}")


def theorem_4_row() -> Outcome:
    """Theorem 4's μ < min(μ0, μ1) beside the certified μ_max (the kernel proves every μ ≤ μ_max)."""
    d = sta_data()
    with nb.working_precision():
        g = _gains(d)
        bound = g["mu0"].min(g["mu1"])
        shown = (f"min(μ0, μ1) = {_enclose(bound, 4)} (μ0 = {_enclose(g['mu0'], 4)}, γ = "
                 f"{_enclose(g['gamma'], 4)}, μ1 = {_enclose(g['mu1'], 4)})")
        covers_mu = bool(_ball(d.mu) < bound)
        inside = None if d.mu_max is None else bool(bound <= _ball(d.mu_max))
        outside = d.mu_max is not None and bool(bound > _ball(d.mu_max))
    certified = d.mu_max is not None and d.mu <= d.mu_max
    used = (f"P0B0 read as P_sB_s, {_used(d)}. sta.sys's μ = {d.mu} "
            + ("satisfies the seed's condition" if covers_mu else "does not satisfy the seed's condition")
            + (", and is certified (μ ≤ μ_max)" if certified else ""))
    if d.mu_max is None:
        return shown, "not_reproduced", f"no certificate of sta.sys, so no μ_max to compare with; {used}"
    if inside:
        return shown, "reproduced", (f"every μ < min(μ0, μ1) is at most the certified μ_max = {d.mu_max}, "
                                     f"for which the kernel proves the super-twisting inequality; {used}")
    if not outside:
        return shown, "not_reproduced", f"min(μ0, μ1) and μ_max = {d.mu_max} are not told apart; {used}"
    return shown, "not_reproduced", (f"the kernel certifies μ ≤ μ_max = {d.mu_max} only: the μ in (μ_max, "
                                     f"min(μ0, μ1)) are claimed by the seed and not certified; {used}")


def host_gain_row() -> Outcome:
    """Theorem 5, (4.58)/(4.60): μ ≤ 1 + ξ_max·δ̄/((k_p − 1)·V_Umax) with V_Umax = −max|∂_rV1·u0| < 0; the
    theorem says k_P ≥ 1 ensures that this bound is positive."""
    k_p = sympy.Symbol("k_p", positive=True)
    x, m = sympy.symbols("X M", positive=True)  # X = ξ_max·δ̄ > 0, M = max|∂_rV1·u0| > 0
    bound = 1 + x / ((k_p - 1) * (-m))
    (threshold,) = sympy.solve(sympy.Eq(bound, 0), k_p)
    shown = f"for k_p > 1, bound = {sympy.simplify(bound)} > 0 iff k_p > {threshold}".replace("X", "ξ_max·δ̄")
    shown = shown.replace("M", "|V_Umax|")
    if sympy.simplify(threshold - 1) == 0:
        return shown, "reproduced", ""
    return shown, "differs", ("k_P ≥ 1 does not make the bound positive: it is 1 − ξ_max·δ̄/((k_p − 1)"
                              "|V_Umax|), undefined at k_p = 1 and positive only for k_p > 1 + "
                              "ξ_max·δ̄/|V_Umax| (as the remark after (4.58) says, k_p must be large enough)")


#: §4.2.1's homogeneity: weights p_i = p + (i − 1)κ of the dilations, and the standing assumption
#: p + (r + 1)κ = 0 of Theorem 2 onwards.
P_0, KAPPA, R = sympy.symbols("p kappa r")


def weight(i: sympy.Expr) -> sympy.Expr:
    """p_i = p + (i − 1)κ."""
    return P_0 + (i - 1) * KAPPA


def degrees(lhs: sympy.Expr, rhs: sympy.Expr, assumed: bool, note: str = "") -> Outcome:
    """Whether ``lhs = rhs`` in p, κ, r, identically or (``assumed``) when p + (r + 1)κ = 0; ``note`` is
    said when they are equal."""
    gap = sympy.simplify(lhs - rhs)
    if assumed:
        gap = sympy.simplify(gap.subs(P_0, -(R + 1) * KAPPA))
    shown = (f"{sympy.simplify(lhs)} − ({sympy.simplify(rhs)}) = {gap}"
             + (" when p = −(r + 1)κ" if assumed else " identically"))
    shown = shown.replace("kappa", "κ").replace("**", "^")
    if gap == 0:
        return shown, "reproduced", note
    return shown, "differs", f"the two sides differ by {gap}".replace("kappa", "κ")


def _scaled_chain(shift: int) -> tuple[list[sympy.Expr], list[sympy.Expr]]:
    """ẏ and (J_r y + (u_λ + Δ_λ)e_r) for y(t) = diag(λ^{r−1+shift}, …, λ^{shift})·z(t/λ), r = 3, along
    ż = J_r z + (u + Δ)e_r, with u_λ(t) = u(t/λ), Δ_λ(t) = Δ(t/λ)."""
    t, lam = sympy.symbols("t lambda", positive=True)
    r, tau = 3, t / lam
    z = [sympy.Function(f"z{i + 1}") for i in range(r)]
    drive = sympy.Function("u")(tau) + sympy.Function("Delta")(tau)  # u_λ + Δ_λ
    rates = {z[i]: z[i + 1](tau) for i in range(r - 1)} | {z[-1]: drive}  # ż_i at τ, by (4.1)
    y = [lam ** (r - 1 - i + shift) * z[i](tau) for i in range(r)]

    def rate(e: sympy.Expr) -> sympy.Expr:  # the chain rule's z_i'(t/λ) replaced by the right-hand side
        return e.replace(lambda x: isinstance(x, sympy.Subs), lambda x: rates[x.expr.expr.func])

    return [sympy.simplify(rate(sympy.diff(yi, t))) for yi in y], [*y[1:], drive]


def time_scaling_row() -> Outcome:
    """(4.12): does y(t) = D_λ z(t/λ), D_λ = diag(λ^{r−1}, …, λ, 1), give ẏ = J_r y + (u_λ + Δ_λ)e_r?"""
    dy, printed = _scaled_chain(0)
    last = str(sympy.factor(dy[-1]))
    for name, short in {"Delta(t/lambda)": "Δ_λ", "u(t/lambda)": "u_λ", "lambda": "λ"}.items():
        last = last.replace(name, short)
    shown = f"ẏ_i = y_(i+1) for i < r = 3; ẏ_r = {last}"
    if all(sympy.simplify(a - b) == 0 for a, b in zip(dy, printed, strict=True)):
        return shown, "reproduced", ""
    shifted = all(sympy.simplify(a - b) == 0 for a, b in zip(*_scaled_chain(1), strict=True))
    return shown, "differs", (
        "ẏ_r(t) = ż_r(t/λ)/λ = (u_λ + Δ_λ)/λ: the printed (4.12) loses the factor 1/λ"
        + ("; with D_λ = diag(λ^r, …, λ) instead, (4.12) holds as printed (and |Δ̇_λ| ≤ δ_t/λ)" if shifted
           else ""))


def alpha_row() -> Outcome:
    """§4.3.1's α = 1 + κ/(2p_{r+1}) = 1/2 when p + (r + 1)κ = 0."""
    return degrees(1 + KAPPA / (2 * weight(R + 1)), sympy.Rational(1, 2), True,
                   "§4.2.1 prints 1 + κ/(2p_r + 1), read as 2p_(r+1) (the OCR of a subscript): literally it "
                   "is 1/2 only at κ = 1/2, which κ < 0 excludes")


def dv1_degree_row() -> Outcome:
    """§4.2.1: ∂_rV1 has degree deg V1 − p_r = 2p_{r+1} − p_r, printed as p + (r + 1)κ."""
    return degrees(2 * weight(R + 1) - weight(R), P_0 + (R + 1) * KAPPA, False)


def xi_degree_row() -> Outcome:
    """(4.16): deg |∂_ξW| = deg W − p_{r+1} = 3p_{r+1} − p_{r+1} against deg W^{2/3} = (2/3)·3p_{r+1}."""
    return degrees(3 * weight(R + 1) - weight(R + 1), sympy.Rational(2, 3) * 3 * weight(R + 1), False)


def c8_row() -> Outcome:
    """(C.8): deg W = 2(2 − α)p_{r+1} (α = 1/2) against deg(z_r·ξ) = p_r + p_{r+1}."""
    return degrees(3 * weight(R + 1), weight(R) + weight(R + 1), True,
                   "only when p + (r + 1)κ = 0: then z_r·ξ has the degree of V^(3/2), so W is homogeneous")


def host_row() -> Outcome:
    """Theorem 1 for r = 2 with the explicit pair of host_r2.sys: the constants A and d the kernel verified
    (appendix C re-derived, docs/formats.md), against (C.52)'s d = A·k_I/4."""
    cert, origin = verified(HOST_PROOF, "host")
    if cert is None:
        return "(not computed)", "not_reproduced", f"{origin}: the HOST certificate of host_r2.sys is needed"
    k = {key: Fraction(v) for key, v in cert["claims"].items()}
    k_i = Fraction(cert["instantiation"]["gains"]["kI"])
    shown = (f"A = {float(k['A']):.6g}, d = {float(k['d']):.6g}, c = {float(k['c']):.6g} "
             f"(V̇1 ≤ −c·V1^(1/2) on the unit sphere), δ* = {float(k['delta_star']):.6g}")
    note = (f"{origin}: for r = 2 the explicit C¹ pair I = 3z1² + 3sign(z1)|z1|^(4/3)z2 + |z2|³, "
            "V1 = I^(1/3), u0 = −3⌈∂I/∂z2⌋^(1/4) has V1's decrease of Proposition 1 (item 2 holds by "
            "construction, ∂_2V1·u0 = −I^(−2/3)|∂I/∂z2|^(5/4) ≤ 0, and the re-derived proof does not need "
            "it), "
            "and Theorem 1 holds with these A and d (Ẇ ≤ −d·W^(2/3) checked on the (z, ξ)-sphere, appendix C "
            f"re-derived; no d above 2·A·k_I = {float(2 * k['A'] * k_i):.6g} holds for this W, at z = 0); "
            "(C.52)'s A·k_I/4 = "
            f"{float(k['A'] * k_i / 4):.6g} is valid too, but smaller")
    return shown, "reproduced", note


#: Seed 002 §4 and its appendices C and D: the formulas of the sliding-mode theorems.
CLAIMS = [
    Claim(SEED_002, "§4.2.3, (4.29)", "P_s solves A_sᵀP_s + P_sA_s = −I with p12 = −1, α1, α2 > 0",
          "p12 = −1", row(p_s_row)),
    Claim(SEED_002, "§4.2.3, (4.32)–(4.33), sta.sys", "max |s| over Γ_{c,μ} = {V_μ ≤ k(c)}, "
          "k(c) = (p11p22 − p12²)c/p22, c = 1", "|s| ≤ c",
          row(lambda: s_max_row(Fraction(1)))),
    *(Claim(SEED_002, "§4.2.3, (4.33), sta.sys", f"|v| over Γ_{{c,μ}} at c = {c}, μ = {mu}",
            "|v| ≤ (1/μ)·sqrt(p11/p22)·c", row(partial(v_bound, c, mu)))
      for c in (Fraction(1, 4), Fraction(1), Fraction(4)) for mu in (Fraction(1, 4), Fraction(1))),
    Claim(SEED_002, "§4.2.2, (4.23), smc_dynamic.sys", "{V ≤ (ac)²} invariant while |s| ≤ c, (z1, ω) block",
          "a = 2λmin(P)‖PB‖", row(a_min_row)),
    Claim(SEED_002, "§4.2.3, (4.34), smc_dynamic.sys", "{V ≤ (ac)²} invariant while |s| ≤ c, (z1, ω) block",
          "a = 2λmax^(1/2)(P)‖PB‖", row(a_max_row)),
    Claim(SEED_002, "appendix D, (D.7)–(D.8), smc_dynamic.sys", "‖z1‖ ≤ 2‖PB‖|s| = λmax^(−1/2)(P)·a|s|",
          "2‖PB‖ = λmax^(−1/2)(P)·a, a = 2λmin(P)‖PB‖", row(d7_row)),
    Claim(SEED_002, "appendix D, (D.3)", "V̇0 for V0 = s²/2, ṡ = −ρ·sign(s) + Δ",
          "V̇0 = −ρ|s| + Δ ≤ −(ρ − δ)|s|", row(d3_row)),
    Claim(SEED_002, "§4.2.3, (4.38), sta.sys", "U_max ≥ ‖Az1 + Bz2‖ + |u0| on Φ_{c,c_ω}, independent of μ",
          "∃ U_max", row(u_max_row)),
    Claim(SEED_002, "§4.2.3, (4.43), sta.sys", "μ0 = (δ‖P0B0‖)⁻¹(k(c)/λmin(P_s))^(1/2), c = 1",
          "μ0", row(mu0_row)),
    Claim(SEED_002, "§4.2.3, Theorem 4, (4.44), sta.sys", "every μ < min(μ0, μ1) makes Λ invariant, s → 0 "
          "in finite time", "μ < min(μ0, μ1)", row(theorem_4_row)),
    Claim(SEED_002, "§4.2.1, (4.12)", "ẏ for y(t) = D_λz(t/λ), u_λ(t) = u(t/λ), Δ_λ(t) = Δ(t/λ), r = 3",
          "ẏ = J_r y + (u_λ + Δ_λ)e_r", row(time_scaling_row)),
    Claim(SEED_002, "§4.2.1, §4.3.1", "α when p + (r + 1)κ = 0, p_i = p + (i − 1)κ",
          "α = 1 + κ/(2p_(r+1)) = 1/2", row(alpha_row)),
    Claim(SEED_002, "§4.2.1", "degree of ∂_rV1 (V1 of degree 2p_(r+1))", "p + (r + 1)κ",
          row(dv1_degree_row)),
    Claim(SEED_002, "§4.2.1, (4.16)", "degree of |∂_ξW| beside that of W^(2/3) (W of degree 3p_(r+1))",
          "3p_(r+1) − p_(r+1) = 2p_(r+1)", row(xi_degree_row)),
    Claim(SEED_002, "appendix C, (C.8)", "degree of W = V^(2−α) − A·z_r·ξ, α = 1/2",
          "2(2 − α)p_(r+1) = p_r + p_(r+1)", row(c8_row)),
    Claim(SEED_002, "§4.3.1, Theorem 5, (4.60)", "k_P ≥ 1 ensures a positive bound μ ≤ 1 + ξ_max·δ̄/((k_p − 1)"
          "V_Umax), V_Umax = −max|∂_rV1·u0|", "k_P ≥ 1", row(host_gain_row)),
    Claim(SEED_002, "appendix C, (C.9)", "the terms of Ẇ from −A·z_r·ξ",
          "−A·k_p·u0·ξ + A·k_I·ξ·∂_rV1 − A·k_I·ξ²/2", row(c9_row)),
    Claim(SEED_002, "appendix C, (C.14)", "Young: −A k_p u0 ξ − A k_I ξ² ≤ A k_p² u0²/k_I − ½A k_I ξ²",
          "true", row(c14_row)),
    Claim(SEED_002, "appendix C, (C.22)", "A (and so d = A·k_I/4) explicitly", "A ≤ min(V_m/(2Z_m), "
          "c·k_I·V_m^1/(2(k_p²Z_m^2 + k_I²Z_m^2)), c/(2k_I))",
          pending("needs an explicit u0 and V1 (Proposition 1 only asserts they exist), whose extrema V_m, "
                  "Z_m, Z_m^1, Z_m^2, V_m^1 the seed does not give. Also as printed: the second bound has "
                  "Z_m^2 twice where (C.28)–(C.29) need k_I²·Z_m^1 for the |z_r∂_rV1| term, and V_m, "
                  "V_m^1 are minima over unit balls, which contain the origin (so they are 0): they must be "
                  "over the unit spheres")),
    Claim(SEED_002, "§4.2.1, Theorem 1, host_r2.sys", "W = (V1 + ξ²/2)^(2−α) − A·z_r·ξ with "
          "Ẇ ≤ −d·W^(1/(2−α)) for a pair (u0, V1) of Proposition 1, r = 2", "A, d > 0 exist",
          row(host_row)),
    Claim(SEED_002, "appendix C, (C.48)", "the step (3/2)^(1/(2−α)) < 3/2 ⟹ (3/2)V ≤ (3/2)^(1/(2−α))V",
          "(3/2)V ≤ (3/2)^(2/3)V", row(c48_row)),
    Claim(SEED_002, "appendix C, (C.50)", "d in Ẇ ≤ −d·W^(1/(2−α)), α = 1/2", "d = 2A·k_I/3",
          row(lambda: rate(Fraction(2, 3), "(C.50)'s d"))),
    Claim(SEED_002, "appendix C, (C.46), (C.52)", "d in Ẇ ≤ −d·W^(1/(2−α)), α = 1/2", "d = A·k_I/4",
          row(lambda: rate(Fraction(1, 4), "(C.52)'s d"))),
]
