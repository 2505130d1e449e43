"""What a certificate claims about a set, for the simulation to test, and what a simulation observed.

Generators describe the set a verified certificate speaks about as a :class:`CertifiedSet` (with a
:class:`SlidingClaim` for a sliding-mode certificate), and a model-following certificate's bounds on the
plant as a :class:`TrackingClaim`; :mod:`certify.simulate` tests them and returns
:class:`SimulationEvidence`. These types sit below both, so that the generators never import the
simulation. `RULES` says what a campaign may test of each kind of claim (the table of
:mod:`certify.simulate.campaign`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

if TYPE_CHECKING:
    import sympy

__all__ = ["LEVEL_CLAIMS", "MAX_OBSERVATIONS", "RULES", "CertifiedSet", "Claim", "Rule", "SimulationEvidence",
           "SlidingClaim", "TrackingClaim"]

#: At most this many observations are listed (a warning gives the count).
MAX_OBSERVATIONS = 8

Claim = Literal["global", "sublevel", "lasalle", "local", "sliding"]


@dataclass(frozen=True)
class Rule:
    """What a simulation may test of one kind of claim (the table of :mod:`certify.simulate.campaign`)."""

    monotone: bool
    invariant: bool
    converge: bool
    tested: str


RULES: dict[str, Rule] = {
    "global": Rule(monotone=True, invariant=False, converge=True,
                   tested="counterexample: V rises; observed: x -> x* by the horizon"),
    "sublevel": Rule(monotone=True, invariant=True, converge=True,
                     tested="counterexample: V rises or x leaves {V <= c}; observed: x -> x* by the horizon"),
    "lasalle": Rule(monotone=True, invariant=False, converge=False,
                    tested="counterexample: V rises (LaSalle: convergence is not claimed at a finite "
                           "horizon)"),
    "local": Rule(monotone=False, invariant=False, converge=True,
                  tested="observed only: x -> x* from starts near x* (a finite simulation cannot refute a "
                         "local claim, and V may rise before it decays)"),
    "sliding": Rule(monotone=False, invariant=True, converge=True,
                    tested="counterexample: x leaves the set beyond the chattering allowance, s (and w) not "
                           "in the sliding band by the certified reaching time, or s leaving the band after "
                           "reaching it; observed: the converging states at 0 by the horizon"),
}

#: Claims whose set is a sublevel set ``{V <= level}`` (they need ``level``).
LEVEL_CLAIMS = ("sublevel", "sliding")


@dataclass(frozen=True)
class SlidingClaim:
    """What a sliding-mode certificate claims beyond its set ``{V <= level}``.

    Attributes
    ----------
    s : sympy.Expr
        The sliding variable, in the system's state symbols.
    w : sympy.Expr or None
        Super-twisting: ``beta*v + Delta``, which reaches 0 with s; ``None`` for the first-order law.
    constraints : tuple of (sympy.Expr, sympy.Rational)
        The other sets of the claim (ISS and exogenous blocks): ``expr <= level`` each.
    reaching_time : sympy.Rational
        Certified bound on the time for s (and w) to reach 0 from anywhere in the set.
    control : sympy.Expr
        The discontinuous part of the law (``-rho*sign(s)``, or ``-(alpha1/mu)*sqrt|s|*sign(s) +
        beta*v``), drawn along the trajectories.
    converging : tuple of sympy.Symbol
        States claimed to tend to 0 (the ISS blocks' states and s).
    """

    s: sympy.Expr
    w: sympy.Expr | None
    constraints: tuple[tuple[sympy.Expr, sympy.Rational], ...]
    reaching_time: sympy.Rational
    control: sympy.Expr
    converging: tuple[sympy.Symbol, ...]


@dataclass(frozen=True)
class TrackingClaim:
    """What a ``model_following`` certificate claims, set on the plant its chains come from.

    The certificate speaks about the chains ξ̇ = Aξ + B(v + Δ) that the linearizing law gives (a
    hypothesis); this is the plant and the law that give them, for :mod:`certify.simulate.tracking` to
    integrate. Matrices are tuples of rows; numbers are sympy Rationals.

    Attributes
    ----------
    states : tuple of sympy.Symbol
        The extended plant's states: the system's, then the extension's (ν, dν, …).
    inputs : tuple of sympy.Symbol
        The extended plant's inputs (the system's, the extended one replaced by the chain's new input).
    rhs : tuple of sympy.Expr
        The extended plant's right-hand side in ``states``, ``inputs`` and the system's parameter symbols
        (the extended input given by the extension's law ψ, which uses the nominal parameter values).
    law_inputs : tuple of sympy.Symbol
        The chains' inputs v_1, …, v_m.
    law : tuple of sympy.Expr
        The linearizing law: each of ``inputs`` in ``states`` and ``law_inputs`` (nominal parameters).
    chart : tuple of sympy.Expr
        ξ(x): each output and its derivatives up to r_i − 1, Lie derivatives along the extended drift
        (nominal parameters), in ``states``.
    set_point : tuple of sympy.Expr
        ξ*: the outputs at the equilibrium, their derivatives 0.
    equilibrium : dict
        The extended equilibrium state, state symbol to value.
    relative_degree : tuple of int
        r_1, …, r_m (the chains' lengths).
    gain, high_gain : tuple of tuple of sympy.Rational
        K and K_ε = K·D⁻¹/ε (m × N).
    scaling : tuple of sympy.Rational
        D's diagonal, diag(ε^(r_i−1), …, ε, 1) per chain.
    overshoot, decay_rate, ultimate_bound : sympy.Rational
        κ, σ and r of ‖e(t)‖ ≤ κ·e^(−σt)·‖D⁻¹e(0)‖ + r.
    widths : tuple of sympy.Rational
        The initial error box |e_i(0)| ≤ w_i.
    peak_model_following, peak_high_gain, peak_high_gain_start : tuple of sympy.Rational
        M_j, H_j (|v_j(t)| for all t) and h_j (|v_j(0)| at a vertex).
    mismatch : dict
        Parameter name to value: the plant simulated beside the nominal one (the hypothesis on Δ is not
        checked there, so it is observed only); empty for none.
    extension : tuple of (sympy.Symbol, sympy.Expr), or None
        The system's input that the dynamic extension replaces, and its law ψ in ``states`` and
        ``inputs`` (nominal parameters): ``rhs`` is the system's dynamics with that input set to ψ, then
        the extension's chain. ``None`` without an extension. A track
        (:mod:`certify.simulate.tracks`) rebuilds the plant from the system's dynamics with it, so that a
        disturbance acts on the input the plant receives, not on what ψ reads.
    delta, lipschitz : sympy.Rational
        δ and L of the certificate's hypothesis ‖Δ‖ ≤ δ + L·‖e‖ (what a track measures Δ against).
    region : dict or None
        The box X of a certified mismatch, extended state symbol to (lower, upper): ``mismatch`` is then
        the certificate's (the plant's values), whose Δ the kernel bounds on X; ``None`` for none.
    """

    states: tuple[sympy.Symbol, ...]
    inputs: tuple[sympy.Symbol, ...]
    rhs: tuple[sympy.Expr, ...]
    law_inputs: tuple[sympy.Symbol, ...]
    law: tuple[sympy.Expr, ...]
    chart: tuple[sympy.Expr, ...]
    set_point: tuple[sympy.Expr, ...]
    equilibrium: dict[sympy.Symbol, sympy.Expr]
    relative_degree: tuple[int, ...]
    gain: tuple[tuple[sympy.Rational, ...], ...]
    high_gain: tuple[tuple[sympy.Rational, ...], ...]
    scaling: tuple[sympy.Rational, ...]
    overshoot: sympy.Rational
    decay_rate: sympy.Rational
    ultimate_bound: sympy.Rational
    widths: tuple[sympy.Rational, ...]
    peak_model_following: tuple[sympy.Rational, ...]
    peak_high_gain: tuple[sympy.Rational, ...]
    peak_high_gain_start: tuple[sympy.Rational, ...]
    mismatch: dict[str, sympy.Expr]
    extension: tuple[sympy.Symbol, sympy.Expr] | None = None
    delta: sympy.Rational | int = 0
    lipschitz: sympy.Rational | int = 0
    region: dict[sympy.Symbol, tuple[sympy.Rational, sympy.Rational]] | None = None


@dataclass
class CertifiedSet:
    """The set a certificate speaks about, and what it claims there.

    Attributes
    ----------
    V : sympy.Expr
        Lyapunov function in the system's state symbols (parameters may appear).
    equilibrium : dict
        Exact x*, state symbol to expression (parameters may appear).
    level : sympy.Rational or None
        The level c of a ``"sublevel"`` or ``"sliding"`` claim about ``{V <= c}``; ``None`` for every
        other claim.
    box : dict or None
        State symbol to ``(lo, hi)``: the sampling and plot box of a ``"global"`` or ``"lasalle"``
        claim (default x* ± 1 per state), an optional bound intersected with ``{V <= c}`` for a
        ``"sublevel"`` one, the sampling box over every state of a ``"sliding"`` one; a ``"local"``
        claim has none (its starts follow the module's rule).
    epsilon : sympy.Rational or None
        For a singularly perturbed system, the ε at which a claim that holds for a range of ε is tested.
    claim : {"global", "sublevel", "lasalle", "local", "sliding"} or None
        What the kernel's statement says (module docstring). ``None``: ``"sliding"`` when
        ``sliding`` is given, else ``"sublevel"`` when ``level`` is given, else ``"global"``.
    sliding : SlidingClaim or None
        What a ``"sliding"`` claim says besides its set (required by it, refused by the others).

    Raises
    ------
    ValueError
        If the claim is unknown or disagrees with ``level``, ``box`` or ``sliding``.
    """

    V: sympy.Expr
    equilibrium: dict[sympy.Symbol, sympy.Expr]
    level: sympy.Rational | None = None
    box: dict[sympy.Symbol, tuple[float, float]] | None = None
    claim: Claim | None = None
    epsilon: sympy.Expr | None = None
    sliding: SlidingClaim | None = None

    def __post_init__(self) -> None:
        if self.claim is None:
            self.claim = ("sliding" if self.sliding is not None else
                          "sublevel" if self.level is not None else "global")
        if self.claim not in RULES:
            raise ValueError(f"simulate: unknown claim {self.claim!r} (one of {', '.join(RULES)})")
        if (self.level is not None) != (self.claim in LEVEL_CLAIMS):
            needs = "needs" if self.claim in LEVEL_CLAIMS else "has no"
            raise ValueError(f"simulate: a {self.claim} claim {needs} level")
        if (self.sliding is not None) != (self.claim == "sliding"):
            needs = "needs" if self.claim == "sliding" else "has no"
            raise ValueError(f"simulate: a {self.claim} claim {needs} sliding (a SlidingClaim)")
        if self.claim == "sliding" and self.box is None:
            raise ValueError("simulate: a sliding claim needs a box (its sampling box over every state)")
        if self.claim == "local" and self.box is not None:
            raise ValueError("simulate: a local claim has no box (its starts are chosen near x*)")


@dataclass
class SimulationEvidence:
    """What a simulation campaign observed.

    Attributes
    ----------
    evidence : dict
        JSON-able numbers and strings: ``claim``, ``set``, ``tested``, ``samples``, ``horizon``,
        ``method``, ``max_relative_V_increase``, ``left_set``, ``converged``, ``counterexamples``
        (``[{"index", "x0", "reason", "t"}, ...]``), ``observations`` (the same entries, at most
        `MAX_OBSERVATIONS`; ``warnings`` gives the count), ``seconds``, ... Everything but
        ``seconds`` is a deterministic function of the inputs and the seed.
    plots : list of dict
        ``{"title", "svg"}`` per plot.
    contradicts : bool
        Whether any counterexample was found (never for a local claim).
    """

    evidence: dict[str, Any]
    plots: list[dict[str, str]]
    contradicts: bool
