"""The certificate kinds a ``certificate`` line may ask for: one row per kind, the generator side's registry.

A row says what the kind is (its one-line description), which generator module answers it
(``certify.generators.<module>``, with ``generate`` and optionally ``check_request``), what system it is
about (ẋ = f(x, u), or ẋ = f(x, z), ε·ż = g(x, z)), whether it is about the closed loop (every input
needs a feedback law), and its options: for each, its type (a quoted string, an expression, or a number
with its range, :class:`~certify.dsl.ranges.Number`), whether it is required, and its default. The kernel
has its own table of what it checks (``certify.kernel.verify``); docs/kinds.md says how to add a kind.

This module needs no numerics: the parser reads it before anything else is loaded.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Literal

from certify.dsl.ranges import Number

#: The type of an option whose value is a quoted string, or an expression of the system's names.
STRING, EXPRESSION = "string", "expression"


@dataclass(frozen=True)
class Option:
    """One option of a kind: ``value`` is :data:`STRING`, :data:`EXPRESSION` or a :class:`Number` (its
    range); ``default`` is used when the line does not give it (``None``: the generator decides, e.g. by
    a search, as docs/dsl.md says)."""

    value: Number | str
    required: bool = False
    default: Fraction | str | None = None


@dataclass(frozen=True)
class Kind:
    """One certificate kind (module docstring)."""

    description: str
    generator: str
    about: Literal["ordinary", "singular"]
    closed_loop: bool
    options: Mapping[str, Option] = field(default_factory=dict)


_TINY = Fraction(1, 10**12)
_HUGE = Fraction(10**6)
#: Cuts of a uniform cover: 2^16 = 65 536 boxes, below the kernel's 200 000 leaves of a cover.
_CUTS = Fraction(16)
_SOLVER = Option(STRING, default="clarabel")
_EPSILON = Number(_TINY, Fraction(1), "the margin of the sums of squares")


def _expressions(*names: str, required: bool = False) -> dict[str, Option]:
    return {name: Option(EXPRESSION, required) for name in names}


KINDS: dict[str, Kind] = {
    "kalman": Kind("Kalman rank condition on the linearization (A, B)", "kalman", "ordinary", False),
    "lyapunov_lmi": Kind(
        "quadratic Lyapunov function from a linear matrix inequality", "lmi", "ordinary", True,
        {"delta": Option(Number(_TINY, Fraction(1), "the margin of P ⪰ δI and AᵀP + PA ⪯ −δI with "
                                                    "trace P = n")),
         "solver": _SOLVER}),
    "sos_lyapunov": Kind(
        "polynomial Lyapunov function by sum-of-squares decomposition", "sos_lyapunov", "ordinary", True,
        {"degree": Option(Number(Fraction(2), Fraction(10), "the degree of V", "even"), default=Fraction(2)),
         "epsilon": Option(_EPSILON, default=Fraction(1, 10**3)), "solver": _SOLVER}),
    "region_of_attraction": Kind(
        "Lyapunov sublevel set inside a region, estimating the domain of attraction", "roa", "ordinary", True,
        {**_expressions("V"),
         "multiplier_degree": Option(Number(Fraction(2), Fraction(10), "the degree of the multiplier σ",
                                            "even")),
         "epsilon": Option(_EPSILON, default=Fraction(1, 10**4)), "solver": _SOLVER}),
    "lyapunov_identity": Kind(
        "Lyapunov function whose derivative is an exact identity (sin/cos allowed)", "identity", "ordinary",
        True, _expressions("V", required=True)),
    "lasalle": Kind("LaSalle's invariance principle", "identity", "ordinary", True,
                    _expressions("V", "L", "K", required=True)),
    "interval_lyapunov": Kind(
        "Lyapunov sublevel set of a non-polynomial system by interval branch and bound", "interval",
        "ordinary", True,
        {"region": Option(STRING, required=True),
         "bisections": Option(Number(Fraction(1), Fraction(40), "steps of the bisection on the level of V",
                                     "whole"), default=Fraction(12))}),
    "singular_perturbation": Kind(
        "the supremum ε* of the ε for which a linearized singularly perturbed system is Hurwitz", "singular",
        "singular", True),
    "delay_margin": Kind(
        "the largest delay of a single-input feedback law keeping the linearization stable", "delay",
        "ordinary", True),
    "singular_perturbation_lyapunov": Kind(
        "composite Lyapunov function of a nonlinear singularly perturbed system: constants on a region, ε* "
        "and a level set (seed 001, Theorem 2)", "composite", "singular", True,
        {"region": Option(STRING, required=True), **_expressions("V", "error", "manifold", "reduced"),
         "weight": Option(Number(Fraction(0), Fraction(1), "the weight of W in ν = (1 − d)V + dW; default "
                                 "p*, which makes ε_d = ε*", low_open=True, high_open=True, symbol="d")),
         "bisections": Option(Number(Fraction(0), Fraction(12), "cuts of the region's first partition",
                                     "whole"), default=Fraction(0))}),
    "relative_degree": Kind(
        "vector relative degree of the outputs by exact Lie derivatives, and the rank (or determinant) of "
        "the decoupling matrix", "relative_degree", "ordinary", False, _expressions("outputs")),
    "linearizing_law": Kind(
        "a feedback (after an optional dynamic extension) that makes the outputs chains of integrators, "
        "exactly, and LQR / high-gain designs of the chains with certified decay rates", "linearizing_law",
        "ordinary", False,
        {**_expressions("outputs"), "extend": Option(STRING),
         "Q": Option(Number(Fraction(1, 10**6), _HUGE, "the LQR weights", entries=True, symbol="q")),
         "R": Option(Number(Fraction(1, 10**6), _HUGE, "the LQR input weight"), default=Fraction(1)),
         "high_gain": Option(Number(Fraction(0), Fraction(1), "the high-gain design K·diag(ε^−r, …, ε^−1)",
                                    low_open=True, high_open=True, symbol="ε", floor=Fraction(1, 1000)))}),
    "feedback_linearizable": Kind(
        "full-state feedback linearizability of a single-input control-affine system: the rank of "
        "[g, ad_f g, …] and the involutivity of span{g, …, ad_f^(n−2) g}, with a linearizing output or a "
        "witness bracket (Khalil Thm 13.2)", "feedback_linearizable", "ordinary", False),
    "host": Kind(
        "higher-order super-twisting with an explicit homogeneous pair (u0, V1): finite-time stability with "
        "W = (V1 + ξ²/2)^(3/2) − A·z_r·ξ (seed 002, Theorem 1 of Laghrouche et al.)", "host", "ordinary",
        True,
        {**_expressions("inner", "root", "u0", "integral", "weights", required=True),
         "bisections": Option(Number(Fraction(0), _CUTS, "the first number of cuts of each face's cover",
                                     "whole"), default=Fraction(0))}),
    "sliding_mode": Kind(
        "first-order sliding mode or super-twisting with gain scaling under a time- and state-dependent "
        "perturbation: invariant set, reaching time (seed 002, Theorems 3 and 4)", "sliding", "ordinary",
        True,
        {**_expressions("sliding", "perturbation", required=True), **_expressions("integral"),
         "mu": Option(Number(Fraction(1, 10**6), _HUGE, "the gain scale at which the law is read"),
                      default=Fraction(1)),
         "level": Option(Number(Fraction(1, 10**6), _HUGE, "the bound c of |s|"), default=Fraction(1)),
         "exogenous_level": Option(Number(Fraction(1, 10**6), _HUGE, "the r of {eᵀPe ≤ r}")),
         "bisections": Option(Number(Fraction(0), _CUTS, "cuts of the cover of Λ's box", "whole"),
                              default=Fraction(10))}),
}

#: Each kind's one-line description, in the table's order (what ``certificate`` lines may ask for).
CERTIFICATE_KINDS: dict[str, str] = {name: kind.description for name, kind in KINDS.items()}


def option_spec(kind: str, name: str) -> Option | None:
    """Option ``name`` of ``kind`` as the table declares it, or ``None`` when the kind has no such option."""
    return KINDS[kind].options.get(name) if kind in KINDS else None


def number_spec(kind: str, name: str) -> Number | None:
    """The range of ``kind``'s numeric option ``name``, or ``None`` when it is not a number."""
    spec = option_spec(kind, name)
    return spec.value if spec is not None and isinstance(spec.value, Number) else None
