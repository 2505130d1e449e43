"""``certify reproduce``: recompute the published results of the source documents, number by number.

Each :class:`Claim` is a number a seed prints (transcribed here as the claim to test, never as an
expected value) and a way to recompute it: from a kernel-verified certificate, or, for the internal
consistency of a published table, from the other numbers the seed prints beside it, in exact rational
arithmetic. The verdict is ``reproduced`` when the recomputed value equals the published one (to the
printed digits), ``differs`` when it does not, and ``not_reproduced`` when certify could not
recompute it (not certified, not computed yet, or not defined by the text); every verdict but
``reproduced`` comes with the reason.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from functools import partial
from typing import Any

from flint import arb, fmpq, fmpq_mat

from certify.dsl import parse
from certify.kernel import numbers as nb
from certify.pipeline import check
from certify.reproduce import crane, sliding
from certify.results import VERIFIED, CertificateResult

SEED_000, SEED_001, SEED_002 = "seed 000", "seed 001", "seed 002"

#: The systems the claims are recomputed on: the two linear examples of seed 000 §2.5 as the seed states
#: them (A, B), and Example 1 of seed 001 (24)–(26) with its classical computation-delay loop (28).
SYSTEMS = {
    "Ex. 2.10": """
system seed000_double_integrator
source "seed 000, Example 2.10"
state q, v
input u
let A = [[0, 1], [0, 0]]
let B = [[0], [1]]
der [q, v] = A*[q, v] + B*u
certificate kalman
""",
    "Ex. 2.11": """
system seed000_uncontrollable
source "seed 000, Example 2.11"
state x1, x2
input u
let A = [[1, 0], [0, 2]]
let B = [[1], [0]]
der [x1, x2] = A*[x1, x2] + B*u
certificate kalman
""",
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


#: What a claim's evaluation returns: the recomputed value as text, the verdict, and why (empty when
#: there is nothing to add to ``reproduced``).
Outcome = tuple[str, str, str]
Evaluate = Callable[[CertificateResult | None], Outcome]


@dataclass(frozen=True)
class Claim:
    """A published number and how certify recomputes it.

    ``evaluate`` receives the verified certificate of ``SYSTEMS[example]``, or ``None`` when the
    example has no system there: then the claim is recomputed from published numbers alone (internal
    consistency, :func:`follows`) or not recomputed yet (:func:`pending`). To recompute a pending claim
    from a certificate, add its system under the same ``example`` and make ``evaluate`` a
    :func:`within`.
    """

    source: str
    example: str
    quantity: str
    published: str
    evaluate: Evaluate


def _certified(cert: CertificateResult | None) -> CertificateResult:
    if cert is None:
        raise LookupError("a claim recomputed from a certificate needs its example in SYSTEMS")
    return cert


def equal(recompute: Callable[[CertificateResult], str], published: str) -> Evaluate:
    """An exact claim: reproduced when the recomputed text is the published one."""
    def evaluate(cert: CertificateResult | None) -> Outcome:
        value = recompute(_certified(cert))
        return value, "reproduced" if value == published else "differs", ""
    return evaluate


def within(key: str, published: Fraction, slack: Fraction, why: str) -> Evaluate:
    """A published number: reproduced when it lies in the certified enclosure ``claims[key]`` (an
    interval of rationals) widened by ``slack`` (0 for an exact value, half a unit of the last printed
    digit for a decimal); ``why`` explains a difference (derived by hand, see the tests)."""
    def evaluate(cert: CertificateResult | None) -> Outcome:
        claim = _certified(cert).claims[key]
        if claim == "inf":
            return "+inf", "differs", why
        lo, hi = (Fraction(x) for x in claim)
        shown = _outward(lo, hi)
        ok = lo - slack <= published <= hi + slack
        return shown, "reproduced" if ok else "differs", "" if ok else why
    return evaluate


def _decimal(units: int, digits: int) -> str:
    """The decimal text of ``units · 10^-digits``."""
    sign, units = "-" if units < 0 else "", abs(units)
    return f"{sign}{units // 10**digits}.{units % 10**digits:0{digits}d}"


def _outward(lo: Fraction, hi: Fraction, digits: int = 8) -> str:
    """``[lo, hi]`` in decimals rounded outward, so that the text still encloses the value; a single
    value with a terminating decimal expansion of at most ``digits`` digits is shown exactly."""
    if lo == hi and (lo * 10**digits).denominator == 1:
        return _decimal(int(lo * 10**digits), digits).rstrip("0").rstrip(".")
    low, high = math.floor(lo * 10**digits), math.ceil(hi * 10**digits)
    return f"[{_decimal(low, digits)}, {_decimal(high, digits)}]"


@dataclass(frozen=True)
class Printed:
    """A decimal as a seed prints it; it stands for the interval of half a unit of its last digit."""

    text: str

    @property
    def digits(self) -> int:
        return len(self.text.partition(".")[2])

    @property
    def interval(self) -> tuple[Fraction, Fraction]:
        value, half = Fraction(self.text), Fraction(1, 2 * 10**self.digits)
        return value - half, value + half


def _range(formula: Callable[..., Fraction], inputs: tuple[Printed, ...]) -> tuple[Fraction, Fraction]:
    """The exact range of ``formula`` over the box of its inputs' intervals.

    ``formula`` must be monotone in each argument over the box (each one used here is, for positive
    arguments), so that its extremes are at corners of the box, all of which are evaluated exactly.
    """
    values = [formula(*corner) for corner in itertools.product(*(x.interval for x in inputs))]
    return min(values), max(values)


def follows(formula: Callable[..., Fraction], inputs: tuple[Printed, ...], published: Printed) -> Evaluate:
    """Internal consistency: does ``formula`` of the printed ``inputs`` give the printed ``published``?

    The tolerance rule: reproduced when the exact range of ``formula`` over the inputs' intervals
    (:func:`_range`; a single value when there are no inputs) meets the interval of ``published``, that
    is, they agree within half a unit of its last digit plus the propagated rounding of the inputs.
    """
    def evaluate(_: CertificateResult | None) -> Outcome:
        lo, hi = _range(formula, inputs)
        shown = _outward(lo, hi, published.digits + 3)
        p_lo, p_hi = published.interval
        if lo <= p_hi and p_lo <= hi:
            return shown, "reproduced", ""
        source = "the printed inputs" if inputs else "exact inputs"
        return shown, "differs", _mismatch(lo, hi, published, source)
    return evaluate


def _mismatch(lo: Fraction, hi: Fraction, published: Printed, inputs: str) -> str:
    """Why a recomputed range ``[lo, hi]`` (positive) and a printed decimal disagree, in facts."""
    scale, digits = 10**published.digits, published.digits
    what = (f"from {inputs} the formula gives {_outward(lo, hi, digits + 3)}, which the printed "
            f"{published.text} ± {_decimal(5, digits + 1)} does not meet")
    truncated = {math.floor(lo * scale), math.floor(hi * scale)}
    rounded = {math.floor(lo * scale + Fraction(1, 2)), math.floor(hi * scale + Fraction(1, 2))}
    if truncated == {Fraction(published.text) * scale} and len(rounded) == 1:
        return (f"{what}: the printed value is the recomputed one truncated to {digits} decimals; rounded "
                f"it is {_decimal(rounded.pop(), digits)}")
    ratio = Fraction(published.text) * 2 / (lo + hi)
    return f"{what}: the printed value is {float(ratio):.3g} times the recomputed one"


def pending(why: str) -> Evaluate:
    """A published number certify does not recompute (yet): ``not_reproduced``, and ``why``."""
    def evaluate(_: CertificateResult | None) -> Outcome:
        return "(not computed)", "not_reproduced", why
    return evaluate


def _matrix(entries: list[list[Any]]) -> fmpq_mat:
    return fmpq_mat([[fmpq(*map(int, e.split("/"))) if "/" in e else fmpq(int(e)) for e in row]
                     for row in entries])


def _controllability(cert: CertificateResult) -> fmpq_mat:
    a = _matrix(cert.instantiation["A"])
    b = _matrix(cert.instantiation["B"])
    blocks, block = [], b
    for _ in range(a.nrows()):
        blocks.append(block)
        block = a * block
    return fmpq_mat([[blk[i, j] for blk in blocks for j in range(blk.ncols())] for i in range(a.nrows())])


def _show(matrix: fmpq_mat) -> str:
    return "[" + ", ".join("[" + ", ".join(str(matrix[i, j]) for j in range(matrix.ncols())) + "]"
                           for i in range(matrix.nrows())) + "]"


def _rank(c: CertificateResult) -> str:
    return str(c.claims["rank"])


def _controllable(c: CertificateResult) -> str:
    return "yes" if c.claims["controllable"] else "no"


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
                     "φ = |θ̂ − θ|, fail on this region (the row 'α2 in condition (37)' gives a point), so no "
                     "constants of them can be certified there; systems/arm_ik.sys certifies Theorem 2 for "
                     "the arm on smaller regions around the reference, with W = |A(θ̂) − A(θ)|² and "
                     "φ = |A(θ̂) − A(θ)|, whose constants are not comparable with these")
FROM_CERTIFIED = ("not recomputed yet: it needs this region's certified α1 … γ (those rows); its consistency "
                  "with the published constants is the row 'of the printed …'")
LEVEL_NOT_YET = ("not recomputed: the level is the minimum of ν = (1 − p*)V + p*W on the boundary of the "
                 "region, over the tracking references, and rests on Table 1's constants, which do not hold "
                 "on the region (the row 'α2 in condition (37)')")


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
    lo, hi = _range(lambda b1, b2: b1 * b2, (printed["beta1"], printed["beta2"]))
    g_lo, g_hi = printed["gamma"].interval
    if lo <= g_hi and g_lo <= hi:
        return "; observed: the printed γ equals β1·β2 of the printed β1, β2 to the printed digits"
    gamma = Fraction(printed["gamma"].text)
    gap = gamma - (lo + hi) / 2
    return (f"; observed: the printed γ − β1·β2 of the printed β1, β2 is {float(gap):.2g} "
            f"({float(gap / gamma):.0e} relative), more than their rounding allows (β1·β2 lies in "
            f"{_outward(lo, hi, 9)})")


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
    why = {k: NOT_CERTIFIED_YET for k in constants} | {"p_star": FROM_CERTIFIED, "eps_star": FROM_CERTIFIED}
    why["gamma"] += _gamma_against_product(printed)
    return consistency + [Claim(SEED_001, example, f"{SYMBOLS[k]}, certified over the region", value,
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
        shown = f"sup 2(2 + u⁴) = 2(2 + 0.88⁴) = {_outward(sup, sup)}"
        paper = f"{symbol} = 2(2 + 0.88²) = {_outward(2 * K, 2 * K)}"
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
    formula = f"α1·α2/({_outward(gamma, gamma)}·α1 + {_outward(beta1 * beta2, beta1 * beta2)})"
    return (formula, "not_reproduced",
            "α1 is not legible in the OCR text (the lines after β1 = 2 read '= 5.55 2 -' and '= 5.55 2'); "
            "with the printed β1, β2, γ, Theorem 2's ε* = α1α2/(α1γ + β1β2) is the printed α2/(4(2 + 0.88²)) "
            f"exactly when α1 = {alpha1}")


SEED_001_PUBLISHED = [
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


#: Seed 002 §3.3 and its MATLAB script: the crane's relative degree, dynamic extension and linear designs,
#: from systems/crane.sys's certificates and the model (:mod:`certify.reproduce.crane`).
SEED_002_CRANE = [
    Claim(SEED_002, "§3.3.2, script (3.2), crane.sys", "vector relative degree of the load position y",
          "[2, 2, 2]", sliding.row(crane.relative_degree_row)),
    Claim(SEED_002, "script (3.2), crane.sys", "decoupling matrix α(x) = L_g L_f h", "singular ∀x",
          sliding.row(crane.singular_row)),
    Claim(SEED_002, "(3.28), crane.sys", "Jacobian of the load position over θ = (α, β)",
          "J_l = [[0, lCβ], [lCβCα, −lSβSα], [lCβSα, lSβCα]]", sliding.row(crane.jacobian_row)),
    Claim(SEED_002, "(3.33)–(3.35), crane.sys", "the model's accelerations against Newton–Euler with the "
          "rope force eliminated", "m·J_lᵀJ_l·θ̈ = −m·J_lᵀ·ÿ(t) + m·J_lᵀ·g",
          sliding.row(crane.newton_euler_row)),
    Claim(SEED_002, "(3.32)–(3.33), crane.sys", "rope direction Q = (r_t − r_l)/‖r_t − r_l‖, QᵀJ_l = 0",
          "Q = [Sβ, CβSα, CβCα]", sliding.row(crane.rope_direction_row)),
    Claim(SEED_002, "(3.36)–(3.37), crane.sys", "u3 solving ÿ3 − ν = 0", "u3 = ψ(x, ν)",
          sliding.row(crane.psi_row)),
    Claim(SEED_002, "script (3.3), first step, crane.sys", "one integrator ν̇ = w3", "not enough",
          sliding.row(crane.one_integrator_row)),
    Claim(SEED_002, "§3.3.2, script (3.3), crane.sys", "relative degree after ν̈ = w3", "[4, 4, 4]",
          sliding.row(crane.extended_row)),
    Claim(SEED_002, "§3.2.6, script (HIGH GAIN), crane.sys", "error dynamics under K̃ = K·D⁻¹ε⁻¹, ε = 0.4",
          "eigenvalues × 1/ε", sliding.row(crane.high_gain_row)),
]

#: Seed 002 §4 and its appendices C and D: the formulas of the sliding-mode theorems, recomputed from their
#: definitions by :mod:`certify.reproduce.sliding` on systems/smc_dynamic.sys and systems/sta.sys.
SEED_002_PUBLISHED = [
    Claim(SEED_002, "§4.2.3, (4.29)", "P_s solves A_sᵀP_s + P_sA_s = −I with p12 = −1, α1, α2 > 0",
          "p12 = −1", sliding.row(sliding.p_s_row)),
    Claim(SEED_002, "§4.2.3, (4.32)–(4.33), sta.sys", "max |s| over Γ_{c,μ} = {V_μ ≤ k(c)}, "
          "k(c) = (p11p22 − p12²)c/p22, c = 1", "|s| ≤ c",
          sliding.row(lambda: sliding.s_max_row(Fraction(1)))),
    *(Claim(SEED_002, "§4.2.3, (4.33), sta.sys", f"|v| over Γ_{{c,μ}} at c = {c}, μ = {mu}",
            "|v| ≤ (1/μ)·sqrt(p11/p22)·c", sliding.row(partial(sliding.v_bound, c, mu)))
      for c in (Fraction(1, 4), Fraction(1), Fraction(4)) for mu in (Fraction(1, 4), Fraction(1))),
    Claim(SEED_002, "§4.2.2, (4.23), smc_dynamic.sys", "{V ≤ (ac)²} invariant while |s| ≤ c, (z1, ω) block",
          "a = 2λmin(P)‖PB‖", sliding.row(sliding.a_min_row)),
    Claim(SEED_002, "§4.2.3, (4.34), smc_dynamic.sys", "{V ≤ (ac)²} invariant while |s| ≤ c, (z1, ω) block",
          "a = 2λmax^(1/2)(P)‖PB‖", sliding.row(sliding.a_max_row)),
    Claim(SEED_002, "appendix D, (D.7)–(D.8), smc_dynamic.sys", "‖z1‖ ≤ 2‖PB‖|s| = λmax^(−1/2)(P)·a|s|",
          "2‖PB‖ = λmax^(−1/2)(P)·a, a = 2λmin(P)‖PB‖", sliding.row(sliding.d7_row)),
    Claim(SEED_002, "appendix D, (D.3)", "V̇0 for V0 = s²/2, ṡ = −ρ·sign(s) + Δ",
          "V̇0 = −ρ|s| + Δ ≤ −(ρ − δ)|s|", sliding.row(sliding.d3_row)),
    Claim(SEED_002, "§4.2.3, (4.38), sta.sys", "U_max ≥ ‖Az1 + Bz2‖ + |u0| on Φ_{c,c_ω}, independent of μ",
          "∃ U_max", sliding.row(sliding.u_max_row)),
    Claim(SEED_002, "§4.2.3, (4.43), sta.sys", "μ0 = (δ‖P0B0‖)⁻¹(k(c)/λmin(P_s))^(1/2), c = 1",
          "μ0", sliding.row(sliding.mu0_row)),
    Claim(SEED_002, "§4.2.3, Theorem 4, (4.44), sta.sys", "every μ < min(μ0, μ1) makes Λ invariant, s → 0 "
          "in finite time", "μ < min(μ0, μ1)", sliding.row(sliding.theorem_4_row)),
    Claim(SEED_002, "§4.2.1, (4.12)", "ẏ for y(t) = D_λz(t/λ), u_λ(t) = u(t/λ), Δ_λ(t) = Δ(t/λ), r = 3",
          "ẏ = J_r y + (u_λ + Δ_λ)e_r", sliding.row(sliding.time_scaling_row)),
    Claim(SEED_002, "§4.2.1, §4.3.1", "α when p + (r + 1)κ = 0, p_i = p + (i − 1)κ",
          "α = 1 + κ/(2p_(r+1)) = 1/2", sliding.row(sliding.alpha_row)),
    Claim(SEED_002, "§4.2.1", "degree of ∂_rV1 (V1 of degree 2p_(r+1))", "p + (r + 1)κ",
          sliding.row(sliding.dv1_degree_row)),
    Claim(SEED_002, "§4.2.1, (4.16)", "degree of |∂_ξW| beside that of W^(2/3) (W of degree 3p_(r+1))",
          "3p_(r+1) − p_(r+1) = 2p_(r+1)", sliding.row(sliding.xi_degree_row)),
    Claim(SEED_002, "appendix C, (C.8)", "degree of W = V^(2−α) − A·z_r·ξ, α = 1/2",
          "2(2 − α)p_(r+1) = p_r + p_(r+1)", sliding.row(sliding.c8_row)),
    Claim(SEED_002, "§4.3.1, Theorem 5, (4.60)", "k_P ≥ 1 ensures a positive bound μ ≤ 1 + ξ_max·δ̄/((k_p − 1)"
          "V_Umax), V_Umax = −max|∂_rV1·u0|", "k_P ≥ 1", sliding.row(sliding.host_gain_row)),
    Claim(SEED_002, "appendix C, (C.9)", "the terms of Ẇ from −A·z_r·ξ",
          "−A·k_p·u0·ξ + A·k_I·ξ·∂_rV1 − A·k_I·ξ²/2", sliding.row(sliding.c9_row)),
    Claim(SEED_002, "appendix C, (C.14)", "Young: −A k_p u0 ξ − A k_I ξ² ≤ A k_p² u0²/k_I − ½A k_I ξ²",
          "true", sliding.row(sliding.c14_row)),
    Claim(SEED_002, "appendix C, (C.22)", "A (and so d = A·k_I/4) explicitly", "A ≤ min(V_m/(2Z_m), "
          "c·k_I·V_m^1/(2(k_p²Z_m^2 + k_I²Z_m^2)), c/(2k_I))",
          pending("needs an explicit u0 and V1 (Proposition 1 only asserts they exist), whose extrema V_m, "
                  "Z_m, Z_m^1, Z_m^2, V_m^1 the seed does not give. Also as printed: the second bound has "
                  "Z_m^2 twice where (C.28)–(C.29) need k_I²·Z_m^1 for the |z_r∂_rV1| term, and V_m, "
                  "V_m^1 are minima over unit balls, which contain the origin (so they are 0): they must be "
                  "over the unit spheres")),
    Claim(SEED_002, "§4.2.1, Theorem 1, host_r2.sys", "W = (V1 + ξ²/2)^(2−α) − A·z_r·ξ with "
          "Ẇ ≤ −d·W^(1/(2−α)) for a pair (u0, V1) of Proposition 1, r = 2", "A, d > 0 exist",
          sliding.row(sliding.host_row)),
    Claim(SEED_002, "appendix C, (C.48)", "the step (3/2)^(1/(2−α)) < 3/2 ⟹ (3/2)V ≤ (3/2)^(1/(2−α))V",
          "(3/2)V ≤ (3/2)^(2/3)V", sliding.row(sliding.c48_row)),
    Claim(SEED_002, "appendix C, (C.50)", "d in Ẇ ≤ −d·W^(1/(2−α)), α = 1/2", "d = 2A·k_I/3",
          sliding.row(lambda: sliding.rate(Fraction(2, 3), "(C.50)'s d"))),
    Claim(SEED_002, "appendix C, (C.46), (C.52)", "d in Ẇ ≤ −d·W^(1/(2−α)), α = 1/2", "d = A·k_I/4",
          sliding.row(lambda: sliding.rate(Fraction(1, 4), "(C.52)'s d"))),
]

CLAIMS = [
    Claim(SEED_000, "Ex. 2.10", "controllability matrix C = [B AB]", "[[0, 1], [1, 0]]",
          equal(lambda c: _show(_controllability(c)), "[[0, 1], [1, 0]]")),
    Claim(SEED_000, "Ex. 2.10", "det(C)", "-1", equal(lambda c: str(_controllability(c).det()), "-1")),
    Claim(SEED_000, "Ex. 2.10", "rank(C)", "2", equal(_rank, "2")),
    Claim(SEED_000, "Ex. 2.10", "controllable", "yes", equal(_controllable, "yes")),
    Claim(SEED_000, "Ex. 2.11", "controllability matrix C = [B AB]", "[[1, 1], [0, 0]]",
          equal(lambda c: _show(_controllability(c)), "[[1, 1], [0, 0]]")),
    Claim(SEED_000, "Ex. 2.11", "rank(C)", "1", equal(_rank, "1")),
    Claim(SEED_000, "Ex. 2.11", "controllable", "no", equal(_controllable, "no")),
    Claim(SEED_000, "Ex. 2.11", "uncontrollable mode (x2(t) = e^{2t} x2(0))", "2",
          equal(lambda c: ", ".join(c.claims["uncontrollable_modes"]) or "none", "2")),
    Claim(SEED_001, "Example 1", "ε* of the linearization (§4.3.1: stable for ε < 1)", "1",
          within("eps_star", Fraction(1), Fraction(0),
                 "the first positive root of the linearization's Hurwitz conditions is not 1")),
    Claim(SEED_001, "Example 1, delay model (28)", "critical delay T* (Nyquist: T > ln 2 ≈ 0.7)",
          "ln 2 ≈ 0.693", within("delay_margin", Fraction(693147, 10**6), Fraction(1, 2000),
                                 "s − 1 + 2e^{−sT} has its imaginary-axis crossing at |jω − 1| = 2, so "
                                 "ω = √3 and ωT = π/3: T* = π/(3√3) ≈ 0.6046 < ln 2 ≈ 0.693, so the loop "
                                 "is already unstable for delays between the two")),
    *SEED_001_PUBLISHED,
    *SEED_002_CRANE,
    *SEED_002_PUBLISHED,
]


def reproduce_all(progress: Any = None) -> list[dict[str, str]]:
    """Recompute every claim; returns the ``claims`` list of ``certify reproduce --json``."""
    certificates: dict[str, CertificateResult] = {}
    task = progress.add_task("recomputing", total=len(SYSTEMS)) if progress else None
    for example, text in SYSTEMS.items():
        result = check(parse(text, f"<{example}>"), samples=0)
        certificates[example] = result.certificates[0]
        if progress:
            progress.advance(task)
    rows = []
    for claim in CLAIMS:
        cert = certificates.get(claim.example)
        if cert is not None and cert.verdict != VERIFIED:
            recomputed, verdict, note = f"({cert.verdict})", "not_reproduced", "the kernel did not verify it"
        else:
            recomputed, verdict, note = claim.evaluate(cert)
        rows.append({"source": f"{claim.source}, {claim.example}", "quantity": claim.quantity,
                     "published": claim.published, "recomputed": recomputed, "verdict": verdict,
                     "note": note})
    return rows
