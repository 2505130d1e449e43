"""Seed 001: Example 1's ε* and critical delay from kernel-verified certificates, the constants of §4.3.2, and
Example 2's Tables 1 and 2, recomputed from the numbers printed beside them, with conditions (37) and (39)
at points of Table 1's regions for θ1 a line and θ1 an angle."""

from __future__ import annotations

import math
from collections.abc import Callable
from fractions import Fraction

from flint import acb_mat, arb, arb_mat

from certify.dsl.parser import parse
from certify.kernel import numbers as nb
from certify.kernel.closedloop import closed_loop
from certify.kernel.evaluate import evaluate, evaluate_parameters
from certify.kernel.schema import read_system
from certify.reproduce.claim import (
    SEED_001,
    SYSTEMS_DIR,
    Claim,
    Evaluate,
    Outcome,
    Printed,
    follows,
    from_proof,
    outward,
    pending,
    printed_range,
    row,
    within,
)
from certify.results import CertificateResult

#: Example 1 of seed 001 (24)–(26), and its classical computation-delay loop (28).
SYSTEMS = {
    "Example 1": """
system seed001_example1
source "seed 001, Example 1 (24)-(26): the control law computed online by the Newton flow"
perturbation eps
state x
fast u
der x = u + (1 + u^4)*x
der u = -(u + (2 + u^4)*x)/(1 + 4*u^3*x)
equilibrium origin: x = 0, u = 0
certificate singular_perturbation at origin
""",
    "Example 1, delay model (28)": """
system seed001_delay
source "seed 001, (28): the linearized loop of Example 1 with the exact control law delayed by T"
state x
input u
der x = x + u
feedback u = -2*x
certificate delay_margin
""",
}


#: Example 2's two regions of study (seed 001 §5, Tables 1 and 2; θ1 free, the estimate in the same box).
REGION_1 = "region 1: |θ2|, |θ4| ≤ 0.5, 0.3π ≤ θ3 ≤ 0.7π"
REGION_2 = "region 2: |θ2|, |θ4| ≤ 1, 0.2π ≤ θ3 ≤ 0.8π"
#: Table 1 of seed 001 as printed: Theorem 2's constants and p*, ε* per region of study (the authors'
#: local nonlinear programming), keyed by the claim names of the nonlinear certificate.
TABLE_1 = {
    REGION_1: {
        "alpha1": "0.4030772", "alpha2": "0.1532493", "beta1": "37.0494662", "beta2": "13.8329242",
        "gamma": "512.5024606", "p_star": "0.7281392", "eps_star": "0.0002399"},
    REGION_2: {
        "alpha1": "0.1740433", "alpha2": "0.0237532", "beta1": "87.7230993", "beta2": "33.4230647",
        "gamma": "2931.9748298", "p_star": "0.72410959", "eps_star": "0.0000012"},
}
#: Table 2 of seed 001 as printed: the level c per region of study and range of θ3R (−π/4 < θ1R < π/4).
TABLE_2 = {
    REGION_1: {"0.35π < θ3R < 0.65π": "0.0014541", "0.45π < θ3R < 0.55π": "0.0160932"},
    REGION_2: {"0.35π < θ3R < 0.65π": "0.0097079", "0.45π < θ3R < 0.55π": "0.0347817"},
}
SYMBOLS = {"alpha1": "α1", "alpha2": "α2", "beta1": "β1", "beta2": "β2", "gamma": "γ", "p_star": "p*",
           "eps_star": "ε*"}

NOT_CERTIFIED_YET = ("not recomputed: Theorem 2's conditions as the seed states them, (37)–(39) with "
                     "φ = |θ̂ − θ|, fail on this region for the law as written, with θ1 a line ((37): the row "
                     "'α2 in condition (37)') and with θ1 an angle ((39): the row 'β1 with θ1 an angle'), "
                     "so no constants of them can be certified there; systems/arm_ik.sys "
                     "certifies Theorem 2 for the arm on smaller regions around the reference, with "
                     "W = |A(θ̂) − A(θ)|² and φ = |A(θ̂) − A(θ)|, whose constants are not comparable with "
                     "these")
FROM_CERTIFIED = ("not recomputed: it needs this region's certified α1 … γ, which Theorem 2 admits there for "
                  "this law with θ1 neither a line nor an angle (the rows 'α2 in condition (37)', 'β1 with "
                  "θ1 an angle'); its consistency with the published constants is the row 'of the printed …'")
LEVEL_NOT_YET = ("not recomputed: the level is the minimum of ν = (1 − p*)V + p*W on the boundary of the "
                 "region, over the tracking references, and rests on Table 1's constants, which do not hold "
                 "on the region with θ1 a line (the row 'α2 in condition (37)') nor with θ1 an angle (the "
                 "row 'β1 with θ1 an angle')")


def p_star(beta1: Fraction, beta2: Fraction) -> Fraction:
    """Theorem 2's p* = β1/(β1 + β2): the weight on W in ν = (1 − p)V + pW (seed 001 (8)) that maximises
    ε_p (with the weight on V, as in the seed's §4, it would be β2/(β1 + β2))."""
    return beta1 / (beta1 + beta2)


def eps_star(alpha1: Fraction, alpha2: Fraction, beta1: Fraction, beta2: Fraction,
             gamma: Fraction) -> Fraction:
    """Theorem 2's ε* = α1α2/(α1γ + β1β2) (increasing in α1, α2, decreasing in β1, β2, γ)."""
    return alpha1 * alpha2 / (alpha1 * gamma + beta1 * beta2)


def _gamma_against_product(printed: dict[str, Printed]) -> str:
    """What the printed γ is beside β1·β2 of the printed β1, β2 (an observation, not a claim)."""
    lo, hi = printed_range(lambda b1, b2: b1 * b2, (printed["beta1"], printed["beta2"]))
    g_lo, g_hi = printed["gamma"].interval
    if lo <= g_hi and g_lo <= hi:
        return "; observed: the printed γ equals β1·β2 of the printed β1, β2 to the printed digits"
    gamma = Fraction(printed["gamma"].text)
    gap = gamma - (lo + hi) / 2
    return (f"; observed: the printed γ − β1·β2 of the printed β1, β2 is {float(gap):.2g} "
            f"({float(gap / gamma):.0e} relative), more than their rounding allows (β1·β2 lies in "
            f"{outward(lo, hi, 9)})")


#: The witness of :func:`_alpha2_bound`: θ1 = −π + δ and θ̂1 = π − δ, both inside the region (−π < θ1 < π).
DELTA = Fraction(1, 1000)


def _alpha2_bound(published: str) -> Evaluate:
    """Condition (37) of seed 001, −2|A(θ̂) − A(θ)|² ≤ −α2|θ̂ − θ|² on B_θ × B_θ̂, at the pair θ = (−π + δ,
    0, π/2, 0), θ̂ = (π − δ, 0, π/2, 0) of both regions (l1 = l2 = 1): A(θ̂) ≈ A(θ) while |θ̂ − θ| ≈ 2π, so
    every valid α2 is at most 2|A(θ̂) − A(θ)|²/|θ̂ − θ|² there, computed in ball arithmetic."""
    def evaluate(_: CertificateResult | None) -> Outcome:
        with nb.working_precision():
            d = arb(DELTA.numerator) / DELTA.denominator
            half_pi = arb.pi() / 2
            t, th = [-arb.pi() + d, arb(0), half_pi, arb(0)], [arb.pi() - d, arb(0), half_pi, arb(0)]

            def a(q: list[arb]) -> list[arb]:  # seed 001 (51), l1 = l2 = 1
                c1, s1, c13, s13 = q[0].cos(), q[0].sin(), (q[0] + q[2]).cos(), (q[0] + q[2]).sin()
                return [c1 + c13, -q[1] * s1 - (q[1] + q[3]) * s13, s1 + s13, q[1] * c1 + (q[1] + q[3]) * c13]
            gap = sum(((u - v) * (u - v) for u, v in zip(a(th), a(t), strict=True)), arb(0))
            ratio = 2 * gap / sum(((u - v) * (u - v) for u, v in zip(th, t, strict=True)), arb(0))
            upper = nb.bounds(ratio)[1]  # a rational ≥ every value of the ball
        bound = Fraction(int(upper.p), int(upper.q))
        exponent = math.floor(math.log10(bound)) - 3  # four significant digits, rounded up
        digits = str(math.ceil(bound / Fraction(10) ** exponent))
        shown = f"α2 ≤ {digits[0]}.{digits[1:]}e{exponent + 3}"
        if Fraction(published) <= bound:
            return shown, "reproduced", ""
        return shown, "differs", (
            f"at θ = (−π + {DELTA}, 0, π/2, 0), θ̂ = (π − {DELTA}, 0, π/2, 0), both in the region (θ1 free in "
            "(−π, π)), the arm's end effector is at almost the same place, |A(θ̂) − A(θ)|² = 8 sin² δ, while "
            "|θ̂ − θ| = 2(π − δ): (37) holds only for α2 ≤ 4 sin² δ/(π − δ)², and as δ → 0 for no α2 > 0 at "
            "all. The seed's α2 = 2 min σ²_min(∇A) rests on a mean-value step that needs A to be one-to-one "
            "on the segment from θ to θ̂, which fails once θ1 wraps around")
    return evaluate


#: Each region's bound r on |θ2|, |θ4| and θ3's bounds as fractions of π.
BOUNDS = {REGION_1: (Fraction(1, 2), Fraction(3, 10), Fraction(7, 10)),
          REGION_2: (Fraction(1), Fraction(1, 5), Fraction(4, 5))}
#: The distance (37)–(39) use with θ1 an angle (``angle theta1, theta1h``): θ̂1 − θ1 taken on the circle.
ANGLE = "with θ1 an angle (θ̂1 − θ1 on the circle)"


def jacobian(t: list[arb]) -> arb_mat:
    """∇A(θ) of seed 001 (51), l1 = l2 = 1: rows A's components, columns θ1 … θ4 (the velocity rows are
    ∂/∂θ of the position rows times the rates, so their rate columns repeat the position rows' angles)."""
    s1, c1, s13, c13 = t[0].sin(), t[0].cos(), (t[0] + t[2]).sin(), (t[0] + t[2]).cos()
    w = t[1] + t[3]
    return arb_mat([[-s1 - s13, 0, -s13, 0],
                    [-t[1] * c1 - w * c13, -s1 - s13, -w * c13, -s13],
                    [c1 + c13, 0, c13, 0],
                    [-t[1] * s1 - w * s13, c1 + c13, -w * s13, c13]])


def _alpha2_on_the_circle(region: str, published: str) -> Evaluate:
    """(37) with θ1 an angle: 2|A(θ̂) − A(θ)|² ≥ α2|θ̂ − θ|² with θ̂1 − θ1 on the circle. As θ̂ → θ along
    the least right singular vector of ∇A(θ) the ratio tends to 2σ²_min(∇A(θ)), so every valid α2 is at most
    that; it is computed, in ball arithmetic (Rump's eigenvalue enclosures of ∇AᵀA), at the corner
    θ2 = θ4 = −r, θ3 at its lower bound, where sampling puts the least value over the region."""
    r, lo, _ = BOUNDS[region]

    def evaluate(_: CertificateResult | None) -> Outcome:
        with nb.working_precision():
            j = jacobian([arb(0), -arb(r.numerator) / r.denominator,
                          arb.pi() * lo.numerator / lo.denominator, -arb(r.numerator) / r.denominator])
            eigenvalues = acb_mat(j.transpose() * j).eig(algorithm="rump")
            least = 2 * min((e.real for e in eigenvalues), key=lambda x: float(x.mid()))
            low, high = nb.bounds(least)
        value = (Fraction(int(low.p), int(low.q)), Fraction(int(high.p), int(high.q)))
        shown = f"2σ²_min(∇A) = {outward(*value, 9)} at θ2 = θ4 = −{r}, θ3 = {lo}π"
        p_lo, p_hi = Printed(published).interval
        caveat = ("; that no point of the region has a smaller 2σ²_min(∇A), nor a pair apart a smaller "
                  "ratio, is sampled (tests/test_periodic.py), not certified")
        if p_lo <= value[0] and value[1] <= p_hi:
            return shown, "reproduced", (f"{ANGLE}, the published α2 is the limit of (37)'s ratio at "
                                         f"this corner, to its digits: α2 = 2·min σ²_min(∇A) over the "
                                         f"region{caveat}")
        digits = len(published.split(".")[1])
        cut = math.floor(value[0] * 10**digits) == math.floor(value[1] * 10**digits) == \
            Fraction(published) * 10**digits
        how = (f": the printed {published} is this value truncated, not rounded, to {digits} decimals"
               if cut else "")
        return shown, "differs", f"{ANGLE}, (37)'s ratio tends to this value at the corner{how}{caveat}"
    return evaluate


#: The witness of :func:`_beta1_on_the_circle`: θ1 = −π + δ, θ̂1 = π − δ, 2δ apart on the circle.
CIRCLE_DELTA = Fraction(1, 1000)


def _rates(point: dict[str, arb]) -> list[arb]:
    """The slow rates θ1' … θ4' of systems/arm_ik.sys (its closed loop as the kernel reads it) at
    ``point``."""
    path = SYSTEMS_DIR / "arm_ik.sys"
    system = read_system(parse(path.read_text(encoding="utf-8"), str(path)).canonical())
    env = {**evaluate_parameters(system.parameters), **point}
    f = closed_loop(system)
    return [nb.to_arb(evaluate(f[system.states.index(x)], env)) for x in ("theta1", "theta2", "theta3",
                                                                           "theta4")]


def _beta1_on_the_circle(published: str) -> Callable[[], Outcome]:
    """(39) with θ1 an angle, (∇V)·[f(θ, u(θ̂)) − f(θ, u(θ))] ≤ β1|θ − θR|·|θ̂ − θ|, at θ = (−π + δ, 0, π/2,
    0), θ̂ = (π − δ, 0, π/2, 0) (θR = (0, π/2), the seed's V of systems/arm_ik.sys): the estimate is 2δ from θ
    on the circle, but the law u(θ̂) uses θ̂1 − θ1R as a number, so the torque differs by ≈ 2π·|k1|·H."""
    def evaluate() -> Outcome:
        with nb.working_precision():
            d = arb(CIRCLE_DELTA.numerator) / CIRCLE_DELTA.denominator
            t = [-arb.pi() + d, arb(0), arb.pi() / 2, arb(0)]
            names = ("theta1", "theta2", "theta3", "theta4")
            true = {x: v for x, v in zip(names, t, strict=True)}
            at = _rates({**true, **{x + "h": v for x, v in true.items()}})
            moved = [arb.pi() - d, *t[1:]]
            off = _rates({**true, **{x + "h": v for x, v in zip(names, moved, strict=True)}})
            p1, p3 = t[0], t[2] - arb.pi() / 2  # θ − θR; the rates are 0
            grad = [3 * p1 + t[1], p1 + t[1], 3 * p3 + t[3], p3 + t[3]]  # ∇V, V = pᵀ(P0 ⊕ P0)p
            lhs = sum((g * (a - b) for g, a, b in zip(grad, off, at, strict=True)), arb(0))
            ratio = lhs / ((p1 * p1 + p3 * p3).sqrt() * 2 * d)
            low = nb.bounds(ratio)[0]
        bound = Fraction(int(low.p), int(low.q))
        shown = f"β1 ≥ {float(bound):.4g} at δ = {CIRCLE_DELTA}"
        if Fraction(published) >= bound:
            return shown, "reproduced", ""
        return shown, "differs", (
            f"{ANGLE}, at θ = (−π + {CIRCLE_DELTA}, 0, π/2, 0), θ̂ = (π − {CIRCLE_DELTA}, 0, π/2, 0) the "
            "estimate is 2δ from θ, yet the computed-torque law uses θ̂1 − θ1R as a number (not through sin, "
            "cos), so f(θ, u(θ̂)) − f(θ, u(θ)) stays ≈ (0, 2π·|k1|, 0, 0) as δ → 0: (39) needs β1 ≳ π/δ for "
            "every δ, no finite β1 and no continuous comparison functions. With θ1 a line, (37) fails "
            "instead (the row 'α2 in condition (37)'): on Table 1's regions Theorem 2 holds for this law "
            "either way for no constants (certify check of arm_ik with 'angle theta1h' stops at 'the rate of "
            "theta2 is not 2π-periodic in theta1h')")
    return evaluate


@from_proof("arm_ik", "singular_perturbation_lyapunov")
def _alpha1_certified(cert: dict[str, object], origin: str) -> Outcome:
    """α1 of arm_ik's kernel-verified certificate: −(PF + FᵀP) ⪰ α1·I with F the reduced loop's, exact."""
    claims = cert["claims"]
    assert isinstance(claims, dict)
    alpha1 = Fraction(claims["alpha1"])
    return f"α1 = {alpha1} ({origin})", "differs", (
        "with the seed's V and ψ = |θ − θR| the reduced loop (θ̂ = θ) is linear, θ'' = k·(θ − θR) + k'·θ', "
        f"so F is constant and the kernel's exact check gives α1 = {alpha1} on every region, Table 1's too "
        "(A0ᵀP0 + P0A0 = −I); the printed α1 is a valid, smaller one, for a ψ the seed does not state")


def _table_1(region: str, table: dict[str, str]) -> list[Claim]:
    """Table 1's rows for one region: p* and ε* from the printed constants, then every printed number as
    the claim a certificate of the region is to recompute."""
    example, printed = f"Example 2, Table 1, {region}", {k: Printed(v) for k, v in table.items()}
    constants = ("alpha1", "alpha2", "beta1", "beta2", "gamma")
    consistency = [
        Claim(SEED_001, example, "p* = β1/(β1 + β2) of the printed β1, β2 (the weight on W in (8))",
              table["p_star"], follows(p_star, (printed["beta1"], printed["beta2"]), printed["p_star"])),
        Claim(SEED_001, example, "ε* = α1α2/(α1γ + β1β2) of the printed α1, α2, β1, β2, γ", table["eps_star"],
              follows(eps_star, tuple(printed[k] for k in constants), printed["eps_star"])),
        Claim(SEED_001, example, "α2 in condition (37), −2|A(θ̂) − A(θ)|² ≤ −α2|θ̂ − θ|², on the region",
              table["alpha2"], _alpha2_bound(table["alpha2"])),
    ]
    circle = [
        Claim(SEED_001, example, f"α2 {ANGLE}, in condition (37)", table["alpha2"],
              _alpha2_on_the_circle(region, table["alpha2"])),
        Claim(SEED_001, example, f"β1 {ANGLE}, in condition (39), the seed's V", table["beta1"],
              row(_beta1_on_the_circle(table["beta1"]))),
        Claim(SEED_001, example, "α1 with the seed's V, ψ = |θ − θR| (kernel-verified)", table["alpha1"],
              row(_alpha1_certified)),
    ]
    why = {k: NOT_CERTIFIED_YET for k in constants} | {"p_star": FROM_CERTIFIED, "eps_star": FROM_CERTIFIED}
    why["gamma"] += _gamma_against_product(printed)
    return consistency + circle + [Claim(SEED_001, example, f"{SYMBOLS[k]}, certified over the region", value,
                                         pending(why[k])) for k, value in table.items()]


def _table_2(region: str, levels: dict[str, str]) -> list[Claim]:
    return [Claim(SEED_001, f"Example 2, Table 2, {region}", f"level c for −π/4 < θ1R < π/4, {references}",
                  value, pending(LEVEL_NOT_YET)) for references, value in levels.items()]


#: Seed 001 §4.3.2 (Example 1): the bound of the region on u, |u| ≤ 0.88, and the paper's 2 + 0.88².
U_BOUND = Fraction(88, 100)
K = 2 + U_BOUND**2
EXAMPLE_1 = "Example 1, constants (§4.3.2)"


def _coefficient_bound(symbol: str) -> Evaluate:
    """Whether the paper's ``symbol`` = 2(2 + 0.88²) bounds 2∂h/∂x = 2(2 + u⁴) over |u| ≤ 0.88, the
    coefficient it stands for in ∇ₓW·f = 2(2 + u⁴)h² − 2(2 + u⁴)xh (W = h², f = u + (1 + u⁴)x = h − x)."""
    def evaluate(_: CertificateResult | None) -> Outcome:
        # 2(2 + u⁴) has the one critical point u = 0 (its derivative is 8u³): the supremum is at an end
        sup = max(2 * (2 + u**4) for u in (-U_BOUND, Fraction(0), U_BOUND))
        shown = f"sup 2(2 + u⁴) = 2(2 + 0.88⁴) = {outward(sup, sup)}"
        paper = f"{symbol} = 2(2 + 0.88²) = {outward(2 * K, 2 * K)}"
        if 2 * K < sup:
            return shown, "differs", f"{paper} is below the supremum: not a bound"
        return shown, "reproduced", f"valid, not tight: {paper} exceeds the supremum, since 0.88² > 0.88⁴"
    return evaluate


def _example_1_eps_star(_: CertificateResult | None) -> Outcome:
    """Theorem 2's ε* with the printed β1 = 2, β2 = γ = 2(2 + 0.88²), beside the printed
    α2/(4(2 + 0.88²)); α1 is not legible in the seed's text."""
    beta1, beta2 = Fraction(2), 2 * K
    gamma, coefficient = beta2, 1 / (4 * K)
    # ε*/α2 = α1/(α1γ + β1β2) increases strictly with α1: one α1 gives the printed coefficient
    alpha1 = beta1 * beta2 * coefficient / (1 - gamma * coefficient)
    formula = f"α1·α2/({outward(gamma, gamma)}·α1 + {outward(beta1 * beta2, beta1 * beta2)})"
    return (formula, "not_reproduced",
            "α1 is not legible in the OCR text (the lines after β1 = 2 read '= 5.55 2 -' and '= 5.55 2'); "
            "with the printed β1, β2, γ, Theorem 2's ε* = α1α2/(α1γ + β1β2) is the printed α2/(4(2 + 0.88²)) "
            f"exactly when α1 = {alpha1}")


PUBLISHED = [
    Claim(SEED_001, EXAMPLE_1, "γ = 2(2 + 0.88²) as a decimal", "5.55",
          follows(lambda: 2 * K, (), Printed("5.55"))),
    Claim(SEED_001, EXAMPLE_1, "β2 = 2(2 + 0.88²) as a decimal", "5.55",
          follows(lambda: 2 * K, (), Printed("5.55"))),
    Claim(SEED_001, EXAMPLE_1, "4(2 + 0.88²) in ε*(α2) = α2/(4(2 + 0.88²)) ≈ α2/11.09", "11.09",
          follows(lambda: 4 * K, (), Printed("11.09"))),
    Claim(SEED_001, EXAMPLE_1, "ε*(α2) from Theorem 2's formula and the printed constants",
          "α2/(4(2 + 0.88²))", _example_1_eps_star),
    Claim(SEED_001, EXAMPLE_1, "γ bounds 2∂h/∂x = 2(2 + u⁴), the coefficient of h² in ∇ₓW·f, over |u| ≤ 0.88",
          "2(2 + 0.88²)", _coefficient_bound("γ")),
    Claim(SEED_001, EXAMPLE_1, "β2 bounds 2∂h/∂x = 2(2 + u⁴), the coefficient of |x||h| in ∇ₓW·f, over "
          "|u| ≤ 0.88", "2(2 + 0.88²)", _coefficient_bound("β2")),
    Claim(SEED_001, EXAMPLE_1, "the number printed after ε*(α2)", "0.2649",
          pending("the OCR text has lost the left-hand side of its line, so the seed does not say what "
                  "0.2649 is: there is no definition to recompute, and none is fitted to the number")),
    *(claim for region, table in TABLE_1.items() for claim in _table_1(region, table)),
    *(claim for region, levels in TABLE_2.items() for claim in _table_2(region, levels)),
    *(Claim(SEED_001, "Example 2, §5 text", f"ε* of {name} in {unit} (Table 1: {table['eps_star']} s per "
            "logical time unit)", f"{text} {unit}",
            follows(lambda e, scale=scale: scale * e, (Printed(table["eps_star"]),), Printed(text)))
      for (name, unit, scale, text), table in zip((("region 1", "ms", 1000, "0.23"),
                                                   ("region 2", "µs", 10**6, "1.2")), TABLE_1.values(),
                                                  strict=True)),
]

CLAIMS = [
    Claim(SEED_001, "Example 1", "ε* of the linearization (§4.3.1: stable for ε < 1)", "1",
          within("eps_star", Fraction(1), Fraction(0),
                 "the first positive root of the linearization's Hurwitz conditions is not 1")),
    Claim(SEED_001, "Example 1, delay model (28)", "critical delay T* (Nyquist: T > ln 2 ≈ 0.7)",
          "ln 2 ≈ 0.693", within("delay_margin", Fraction(693147, 10**6), Fraction(1, 2000),
                                 "s − 1 + 2e^{−sT} has its imaginary-axis crossing at |jω − 1| = 2, so "
                                 "ω = √3 and ωT = π/3: T* = π/(3√3) ≈ 0.6046 < ln 2 ≈ 0.693, so the loop "
                                 "is already unstable for delays between the two")),
    *PUBLISHED,
]
