"""The campaign of a sliding-mode claim (``claim="sliding"``): evidence, never proof.

A sliding-mode certificate says: the set Λ = {V ≤ c} ∩ {g_i ≤ l_i} (the ISS and exogenous blocks'
sets) is invariant, s (and, for the super-twisting law, w = βv + Δ) reach 0 within the reaching
time T_r and stay there, and the converging states tend to 0. :func:`campaign` draws starts in Λ
(uniform by rejection in the box, a quarter at 0.99 of its boundary along rays from 0, by
:mod:`certify.simulate.sampling`), integrates all of them at once with the fixed-step RK4 of
:func:`certify.simulate.numeric.rk4_step` (sign evaluated per stage; h from
:func:`~certify.simulate.numeric.fixed_steps`), evaluates everything at every step, and tests:

1. **Invariance.** A start leaves Λ when g(x_k) > l + ε_g for g = V or a constraint. Every ``sign``
   of the closed loop must be ±sign(s); with it replaced by σ the right-hand side is affine,
   f = f0 + σ·f1, so f jumps by 2·f1 across s = 0. Where sign switches inside a step RK4 evaluates
   some stages with the wrong sign; each such stage's slope is off by at most |2 f1|, the stage
   weights sum to 1, so the step's end is off by at most 2h|f1| and g by about 2h|∇g·f1|. A
   trajectory may cross s = 0 a few times before it slides, so ε_g = 2·2h·max|∇g·f1| (maximum over
   the campaign's step points) + 10⁻⁶·l (rounding). A block without sign in its states (ISS,
   exogenous: f1 has no component there) gets the rounding term only: its flow is continuous along
   the trajectory, and its set strictly (ISS) or exactly (exogenous, which RK4 contracts) invariant.
2. **Reaching.** The sliding band is {V ≤ ε}; a start with V not ≤ ε by T_r·(1 + 1 %) + h (the
   reach is seen at a step) contradicts the reaching time.

   - First-order law (V = a|s|, ṡ = ṡ0 + σ·ṡ1, ṡ1 = −ρ): let A1 = max(|ṡ0| + |ṡ1|) ≥ |ṡ|. s is linear
     in x, so RK4's stage values of s are s_k + θ·h·(a previous stage's slope), and s_{k+1} is s_k plus
     h times a weighted mean of the stage slopes. If |s_k| > h·A1, every stage sees sign(s_k): |s|
     falls by at least h(ρ − δ) and does not cross 0. If |s_k| ≤ h·A1, the first stage sees
     sign(s_k), so |s_{k+1}| ≤ |s_k| + (5/6)·h·A1 ≤ (11/6)·h·A1. So |s| ≤ (11/6)·h·A1 is invariant
     once entered, and entered by |s0|/(ρ − δ) + h. The band is |s| ≤ 2·h·A1 (A1 is measured at step
     points; the argument needs it at stage points, within h of them), ε = 2a·h·A1. On the relay
     ṡ = −sign(s) RK4 is exact until the band: s = s0 − t, reaching |s| = 2h at |s0| − 2h.
   - Super-twisting (V = a|s| + b·w|s|^(1/2)sign(s) + c·w², ṡ = −k1|s|^(1/2)sign(s) + w,
     ẇ = −k2·sign(s) + Δ̇): the dilation (s, w, t, h) → (κ²s, κw, κt, κh) maps the discrete system
     to itself, so its attractor is |s| ≤ λ_s·h², |w| ≤ λ_w·h with λ's set by the gains (and by the
     ratio k1²/k2, which the dilation keeps). The band is S = h²(k1² + K), W = 2h(K + k1√K), with
     k1² = max ṡ1²/|s| and K = max(|ẇ0| + |ẇ1|) ≥ k2 + |Δ̇| over the step points, and
     ε = aS + |b|W√S + cW², the largest V on |s| ≤ S, |w| ≤ W; a, b, c are fitted to V at 256 points
     of the box (least squares, checked to 10⁻⁸: V must have this form). These constants are
     measured, not derived: past the deadline (RK4, h from 3·10⁻⁴ to 1.6·10⁻³, |Δ̇| up to 0.9 k2)
     |s| ≤ 0.26 S for k1²/k2 from 1/8 to 900, |w| ≤ 0.17 W for k1²/k2 ≤ 9, 0.51 W at 100 and 0.73 W at
     900. A stay bound above 1/10 of the level (there the attractor fills the set) is warned about.
3. **Staying.** After its first step with V ≤ ε a start must keep V ≤ 2ε (V̇ < 0 holds only outside
   the discrete attractor, so V may overshoot ε once inside).

Observed only (asymptotic): the converging states within 10⁻² of their largest initial size over
the campaign at the horizon T (default T_r·(1 + 1 %) + max(T_r, 5)).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import sympy

from certify.certified_sets import MAX_OBSERVATIONS, RULES
from certify.dsl.model import System
from certify.simulate import codegen, numeric, plots
from certify.simulate.sampling import (
    BOUNDARY_FRACTION,
    BOUNDARY_LEVEL,
    Samples,
    box_cap,
    directions,
    level_point,
    ray_radii,
)

if TYPE_CHECKING:
    from certify.certified_sets import CertifiedSet

#: The reaching time is tested at ``T_r (1 + REACH_MARGIN) + h``.
REACH_MARGIN = 0.01
#: After reaching ``V <= eps`` a trajectory must keep ``V <= STAY_FACTOR * eps``; a stay bound above
#: ``COARSE`` times the level is warned about (the band is then no test).
STAY_FACTOR = 2.0
COARSE = 0.1
#: First-order band ``|s| <= RELAY_BAND * h * A1``; super-twisting ``S = STA_S h^2 (k1^2 + K)``,
#: ``W = STA_W h (K + k1 sqrt K)`` (module docstring).
RELAY_BAND = 2.0
STA_S, STA_W = 1.0, 2.0
#: Set allowance: ``JUMP_FACTOR * 2h max|grad g . f1| + SET_RTOL * l``.
JUMP_FACTOR = 2.0
SET_RTOL = 1e-6
#: Default horizon: the reaching deadline plus ``max(T_r, SETTLE)``.
SETTLE = 5.0
#: A converging state is at 0 by the horizon within this fraction of the campaign's largest start.
CONVERGE_RTOL = 1e-2
#: V must equal its form in (s, w), fitted at this many points of the box, to this relative accuracy.
FIT_POINTS = 256
FIT_RTOL = 1e-8
#: Rejection sampling: points drawn per batch, and at most this many in all.
DRAW_BATCH = 4096
DRAW_LIMIT = 1_000_000
#: Steps integrated between two evaluations of the diagnostics; points kept per trajectory for plots.
BLOCK = 256
PLOT_POINTS = 601

Field = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class _Model:
    """The claim's expressions as code, parameters substituted (see `_ROWS` for ``diag``)."""

    names: list[str]
    dyn: codegen.Dynamics
    diag: codegen.Code
    sets: codegen.Code
    converging: codegen.Code
    n_converging: int
    levels: np.ndarray
    set_text: list[str]
    box: np.ndarray
    reaching_time: float
    sta: bool


#: Rows of the diagnostics evaluated at every step, then the constraints g_i and their ∇g_i·f1.
_ROWS = ("s", "w", "V", "control", "sdot0", "sdot1", "wdot0", "wdot1", "V_jump")


def _split(expr: sympy.Expr, s: sympy.Expr, sigma: sympy.Symbol) -> tuple[sympy.Expr, sympy.Expr]:
    """``expr = e0 + sigma e1`` with every ``sign`` replaced by ``±sigma`` (module docstring).

    Raises
    ------
    ValueError
        If a ``sign`` is not of a nonzero multiple of ``s``, or ``expr`` is not affine in it.
    """
    def replace(arg: sympy.Expr) -> sympy.Expr:
        ratio = sympy.cancel(arg / s)
        if not (ratio.is_number and ratio != 0):
            raise ValueError(f"simulate: the closed loop has sign({arg}), not a sign of the sliding "
                             f"variable {s}")
        return sympy.sign(ratio) * sigma

    affine = expr.replace(sympy.sign, replace)
    e1 = sympy.diff(affine, sigma)
    if e1.has(sigma):
        raise ValueError(f"simulate: the closed loop is not affine in sign({s}): {expr}")
    return affine.xreplace({sigma: 0}), e1


def _gradient(g: sympy.Expr, states: list[sympy.Symbol]) -> list[sympy.Expr]:
    """∇g, with the DiracDelta of d/dx sign(x) dropped (zero off s = 0)."""
    return [sympy.diff(g, x).replace(sympy.DiracDelta, lambda *args: sympy.Integer(0)) for x in states]


def _dot(a: list[sympy.Expr], b: list[sympy.Expr]) -> sympy.Expr:
    return sympy.Add(*(x * y for x, y in zip(a, b, strict=True)))


def _model(system: System, cset: CertifiedSet, inputs: dict[str, sympy.Expr] | None) -> _Model:
    """Split the closed loop at sign(s), and generate the code of everything a step is tested on."""
    claim = cset.sliding
    assert claim is not None and cset.level is not None and cset.box is not None
    values = system.parameter_values()
    states = list(system.states)
    if any(sympy.sympify(cset.equilibrium.get(x, 0)).xreplace(values) != 0 for x in states):
        raise ValueError("simulate: a sliding claim's equilibrium is the origin")
    missing = [x.name for x in states if x not in cset.box]
    if missing:
        raise ValueError(f"simulate: the sliding claim's box gives no bounds for {', '.join(missing)}")
    box = np.array([[float(v) for v in cset.box[x]] for x in states])
    if not (np.all(np.isfinite(box)) and np.all(box[:, 0] <= 0) and np.all(box[:, 1] >= 0)):
        raise ValueError("simulate: the sliding claim's box must be finite and contain the origin")
    s = sympy.sympify(claim.s).xreplace(values)
    w = sympy.Integer(0) if claim.w is None else sympy.sympify(claim.w).xreplace(values)
    V = sympy.sympify(cset.V).xreplace(values)
    constraints = [sympy.sympify(g).xreplace(values) for g, _ in claim.constraints]
    levels = np.array([float(cset.level)] + [float(level) for _, level in claim.constraints])
    if np.any(levels <= 0):
        raise ValueError("simulate: the levels of a sliding claim's set must be positive")
    rates = codegen.closed_loop(system, inputs)
    sigma = sympy.Dummy("sigma")
    f0, f1 = zip(*(_split(rate, s, sigma) for rate in rates), strict=True) if rates else ((), ())
    grad_s, grad_w = _gradient(s, states), _gradient(w, states)
    rows = [s, w, V, sympy.sympify(claim.control).xreplace(values), _dot(grad_s, list(f0)),
            _dot(grad_s, list(f1)), _dot(grad_w, list(f0)), _dot(grad_w, list(f1)),
            _dot(_gradient(V, states), list(f1))]
    rows += constraints + [_dot(_gradient(g, states), list(f1)) for g in constraints]
    converging = [sympy.sympify(x).xreplace(values) for x in claim.converging]
    set_text = [f"V <= {cset.level}"] + [f"{codegen.expression_text(g)} <= {level}" for g, (_, level)
                                         in zip(constraints, claim.constraints, strict=True)]
    return _Model(names=[x.name for x in states], dyn=codegen.dynamics(system, inputs),
                  diag=codegen.generate(states, rows), sets=codegen.generate(states, [V, *constraints]),
                  converging=codegen.generate(states, converging), n_converging=len(converging),
                  levels=levels, set_text=set_text, box=box, reaching_time=float(claim.reaching_time),
                  sta=claim.w is not None)


def _set_field(model: _Model) -> Field:
    """``x -> max(V/c, g_i/l_i)``: at most 1 exactly on the claimed set."""
    values = codegen.vector_field(model.sets, len(model.levels))

    def field(points: np.ndarray) -> np.ndarray:
        with np.errstate(all="ignore"):
            return np.asarray(np.max(values(points) / model.levels[:, None], axis=0))

    return field


def _starts(model: _Model, count: int, seed: int) -> Samples:
    """Uniform starts in the set by rejection in the box, a quarter at 0.99 of its boundary on rays from 0."""
    rng = np.random.default_rng(seed)
    n = len(model.names)
    F = _set_field(model)
    boundary = int(round(count * BOUNDARY_FRACTION)) if count > 1 else 0
    interior = count - boundary
    lo, hi = model.box[:, 0], model.box[:, 1]
    found, drawn, kept = [], 0, 0
    while kept < interior and drawn < DRAW_LIMIT:
        pts = lo + (hi - lo) * rng.random((DRAW_BATCH, n))
        drawn += DRAW_BATCH
        found.append(pts[F(pts.T) <= 1.0])
        kept += len(found[-1])
    if kept < interior:
        raise ValueError(f"simulate: only {kept} of {drawn} points drawn in the box lie in the sliding "
                         f"claim's set ({interior} needed)")
    origin = np.zeros(n)
    x_b = np.zeros((0, n))
    if boundary:
        dirs = directions(rng, n, boundary)
        radii, _ = ray_radii(F, origin, dirs, 1.0, box_cap(origin, model.box, dirs))
        x_b = level_point(F, origin, dirs, radii, BOUNDARY_LEVEL)
    return Samples(x0=np.concatenate([np.concatenate(found)[:interior], x_b]), boundary=boundary,
                   bounds=model.box.copy())


def starts(system: System, cset: CertifiedSet, count: int, seed: int) -> Samples:
    """The starts of :func:`campaign` (same ``count`` and ``seed``)."""
    return _starts(_model(system, cset, None), count, seed)


def _finite_max(values: np.ndarray) -> float:
    """The largest finite entry (0 if none)."""
    return float(np.max(values[np.isfinite(values)], initial=0.0))


@dataclass
class _Run:
    """Every start integrated: per-step series ``s, w, V, g_i`` (rows, start, step; float32, whose
    relative rounding 6e-8 is below every allowance), the campaign maxima, the states at the end, the
    control at the plot steps, and the first non-finite step per start (-1: none)."""

    h: float
    steps: int
    series: np.ndarray
    maxima: dict[str, float]
    end: np.ndarray
    plot_index: np.ndarray
    plot_control: np.ndarray
    blown: np.ndarray


def _integrate(model: _Model, x0s: np.ndarray, horizon: float) -> _Run:
    """RK4 with a fixed step from every start at once, diagnostics evaluated on blocks of steps."""
    steps = numeric.fixed_steps(horizon)
    h = horizon / steps
    n, m, ng = len(model.names), len(x0s), len(model.levels) - 1
    f = codegen.load(model.dyn.f)
    diag = codegen.vector_field(model.diag, len(_ROWS) + 2 * ng)
    stride = max(1, steps // PLOT_POINTS)
    plot_index = np.unique(np.append(np.arange(0, steps + 1, stride), steps))
    series = np.empty((3 + ng, m, steps + 1), dtype=np.float32)
    plot_control = np.empty((m, len(plot_index)))
    maxima = dict.fromkeys(("A1", "k1sq", "K", "V_jump", *(f"g{i}_jump" for i in range(ng))), 0.0)
    blown = np.full(m, -1)
    block = np.empty((n, BLOCK, m))

    def flush(first: int, count: int) -> None:
        pts = block[:, :count]
        with np.errstate(all="ignore"):
            d = diag(pts.reshape(n, -1)).reshape(-1, count, m)
            s, w, V, control, s0, s1, w0, w1, v_jump = d[:len(_ROWS)]
            g, g_jump = d[len(_ROWS):len(_ROWS) + ng], d[len(_ROWS) + ng:]
            maxima["A1"] = max(maxima["A1"], _finite_max(np.abs(s0) + np.abs(s1)))
            maxima["k1sq"] = max(maxima["k1sq"], _finite_max(np.where(s != 0, s1**2 / np.abs(s), np.nan)))
            maxima["K"] = max(maxima["K"], _finite_max(np.abs(w0) + np.abs(w1)))
            maxima["V_jump"] = max(maxima["V_jump"], _finite_max(np.abs(v_jump)))
            for i in range(ng):
                maxima[f"g{i}_jump"] = max(maxima[f"g{i}_jump"], _finite_max(np.abs(g_jump[i])))
        rows = np.concatenate([np.stack([s, w, V]), g])
        series[:, :, first:first + count] = rows.transpose(0, 2, 1)
        here = plot_index[(plot_index >= first) & (plot_index < first + count)]
        plot_control[:, np.searchsorted(plot_index, here)] = control[here - first].T

    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        out = np.empty_like(x)
        for i, value in enumerate(f(*x)):
            out[i] = value  # broadcasts a constant entry
        return out

    X = x0s.T.astype(float)
    fill, first = 0, 0
    for k in range(steps + 1):
        if k:
            with np.errstate(all="ignore"):
                X = numeric.rk4_step(rhs, (k - 1) * h, X, h)
                size = np.abs(X).max(axis=0, initial=0.0)
                bad = ~(np.all(np.isfinite(X), axis=0) & (size <= numeric.BLOWUP))
            blown[bad & (blown < 0)] = k
            X[:, bad] = np.nan
        block[:, fill] = X
        fill += 1
        if fill == BLOCK or k == steps:
            flush(first, fill)
            first, fill = first + fill, 0
    return _Run(h=h, steps=steps, series=series, maxima=maxima, end=X, plot_index=plot_index,
                plot_control=plot_control, blown=blown)


def _form(s: np.ndarray, w: np.ndarray, V: np.ndarray, sta: bool) -> tuple[float, float, float]:
    """``(a, b, c)`` with ``V = a|s| + b w |s|^(1/2) sign(s) + c w^2`` (``b = c = 0``, first order).

    Raises
    ------
    ValueError
        If V is not of that form to `FIT_RTOL`.
    """
    ok = np.isfinite(s) & np.isfinite(w) & np.isfinite(V)
    s, w, V = s[ok], w[ok], V[ok]
    features = [np.abs(s)] + ([w * np.sqrt(np.abs(s)) * np.sign(s), w**2] if sta else [])
    A = np.stack(features, axis=1)
    coef = np.linalg.lstsq(A, V, rcond=None)[0] if len(V) else np.zeros(A.shape[1])
    if not len(V) or np.max(np.abs(A @ coef - V)) > FIT_RTOL * max(1.0, float(np.max(np.abs(V)))):
        shape = ("p11|s| + 2 p12 mu w |s|^(1/2) sign(s) + p22 mu^2 w^2" if sta else "a multiple of |s|")
        raise ValueError(f"simulate: the sliding claim's V is not {shape} in its s and w")
    a, b, c = (*(float(x) for x in coef), 0.0, 0.0)[:3]
    return a, b, c


def _band(model: _Model, run: _Run, form: tuple[float, float, float]) -> dict[str, Any]:
    """The sliding band ``{V <= eps}`` of the module docstring, with its |s| and |w| sizes."""
    a, b, c = form
    h, mx = run.h, run.maxima
    if not model.sta:
        S = float(RELAY_BAND * h * mx["A1"])
        return {"V": a * S, "s": S, "w": None, "stay": STAY_FACTOR * a * S,
                "rule": f"|s| <= {RELAY_BAND:g} h max|s'| (first-order law)"}
    k1sq, K = mx["k1sq"], mx["K"]
    S = float(STA_S * h**2 * (k1sq + K))
    W = float(STA_W * h * (K + np.sqrt(k1sq * K)))
    eps = float(a * S + abs(b) * W * np.sqrt(S) + c * W**2)
    return {"V": eps, "s": S, "w": W, "stay": STAY_FACTOR * eps,
            "rule": f"|s| <= {STA_S:g} h^2 (k1^2 + K), |w| <= {STA_W:g} h (K + k1 sqrt K), "
                    f"k1^2 = {k1sq:.6g}, K = {K:.6g} (super-twisting)"}


def _first(mask: np.ndarray) -> int | None:
    hits = np.flatnonzero(mask)
    return int(hits[0]) if hits.size else None


def _verdicts(model: _Model, run: _Run, x0s: np.ndarray, band: dict[str, Any], allowance: np.ndarray,
              horizon: float, deadline: float) -> list[dict[str, Any]]:
    """Per start: ``violations`` and ``observations`` (``[[reason, t], ...]``), ``reach`` (time or None),
    ``left``, ``left_band``, ``after`` (max |s|, |w| after reaching), ``converged``."""
    h = run.h
    t_of = np.arange(run.steps + 1) * h
    with np.errstate(all="ignore"):
        ends = codegen.vector_field(model.converging, model.n_converging)(run.end)
        starts_c = codegen.vector_field(model.converging, model.n_converging)(x0s.T)
    scale = max(_finite_max(np.abs(starts_c)), 1e-12)
    out = []
    for j in range(len(x0s)):
        s, w, V = run.series[0, j], run.series[1, j], run.series[2, j]
        violations: list[list[Any]] = []
        observations: list[list[Any]] = []
        exits = [(k, i) for i in range(len(model.levels))
                 if (k := _first(~(run.series[2 + i, j] <= model.levels[i] + allowance[i]))) is not None]
        hit = min(exits) if exits else None
        if hit is not None:
            k, i = hit
            value = run.series[2 + i, j, k]
            what = ("the integration diverged" if run.blown[j] >= 0 and k >= run.blown[j]
                    else f"{model.set_text[i]} fails: {value:.9g} > {model.levels[i]:.9g} + allowance "
                         f"{allowance[i]:.3g}")
            violations.append([f"leaves the set: {what}", float(t_of[k])])
        k_r = _first(V <= band["V"])
        reach = None if k_r is None else float(t_of[k_r])
        if reach is None or reach > deadline:
            when = "not by the horizon" if reach is None else f"only at t = {reach:.6g}"
            reason = (f"s{' and w' if model.sta else ''} not in the sliding band V <= {band['V']:.3g} by the "
                      f"certified reaching time: {when}, deadline {deadline:.6g}")
            (violations if horizon >= deadline else observations).append(
                [reason, deadline if horizon >= deadline else horizon])
        after: tuple[float, float] = (np.nan, np.nan)
        left_band = False
        if k_r is not None:
            k_out = _first(~(V[k_r:] <= band["stay"]))
            if k_out is not None:
                left_band = True
                violations.append([f"leaves the sliding band after reaching it at t = {reach:.6g}: V = "
                                   f"{V[k_r + k_out]:.3g} > {band['stay']:.3g}", float(t_of[k_r + k_out])])
            after = (_finite_max(np.abs(s[k_r:])), _finite_max(np.abs(w[k_r:])))
        size = _finite_max(np.abs(ends[:, j])) if np.all(np.isfinite(ends[:, j])) else np.inf
        converged = size <= CONVERGE_RTOL * scale
        if not converged and not violations:
            observations.append([f"converging states not at 0 by the horizon: max |x_i(T)| = {size:.6g}",
                                 horizon])
        out.append({"x0": [float(v) for v in x0s[j]], "violations": violations, "observations": observations,
                    "reach": reach, "left": hit is not None, "left_band": left_band, "after": after,
                    "converged": bool(converged)})
    return out


def campaign(system: System, cset: CertifiedSet, *, samples: int, horizon: float | None, seed: int,
             inputs: dict[str, sympy.Expr] | None) -> tuple[dict[str, Any], list[dict[str, str]], bool]:
    """Test a sliding claim by simulation (module docstring).

    Parameters
    ----------
    system : System
        The plant (inputs follow ``inputs``, else their feedback law, else 0).
    cset : CertifiedSet
        A ``"sliding"`` claim: ``V``, ``level``, ``box`` and ``sliding`` given.
    samples : int
        Number of starts, a quarter at 0.99 of the set's boundary.
    horizon : float or None
        Integration time; default the reaching deadline plus ``max(T_r, SETTLE)``. Shorter than the
        deadline, a start not yet in the band is an observation.
    seed : int
        Seed of the sampler; equal seeds give equal evidence (``seconds`` aside).
    inputs : dict or None
        Constant values for inputs by name.

    Returns
    -------
    tuple
        The evidence dict, the plots and whether a counterexample was found.

    Raises
    ------
    ValueError
        If the claim cannot be tested (a sign not of s, V not of the law's form, an empty set).
    """
    start = time.perf_counter()
    model = _model(system, cset, inputs)
    drawn = _starts(model, samples, seed)
    x0s = drawn.x0
    T_r = model.reaching_time
    late_by = T_r * (1 + REACH_MARGIN)
    T = float(horizon) if horizon is not None else late_by + max(T_r, SETTLE)
    if numeric.fixed_steps(T) > numeric.STEPS_CAP:
        reason = (f"the horizon {T:.6g} needs {numeric.fixed_steps(T)} fixed steps of a discontinuous "
                  f"right-hand side, more than the cap {numeric.STEPS_CAP}")
        return {"skipped": reason}, [], False
    lo, hi = model.box[:, 0], model.box[:, 1]
    probe = lo + (hi - lo) * np.random.default_rng(seed).random((FIT_POINTS, len(model.names)))
    with np.errstate(all="ignore"):
        s, w, V = codegen.vector_field(model.diag, len(_ROWS) + 2 * (len(model.levels) - 1))(probe.T)[:3]
    form = _form(s, w, V, model.sta)
    run = _integrate(model, x0s, T)
    deadline = late_by + run.h
    sampled = run.series[:, :, run.plot_index]
    band = _band(model, run, form)
    jumps = np.array([run.maxima["V_jump"], *(run.maxima[f"g{i}_jump"] for i in range(len(model.levels) - 1))
                      ])
    allowance = JUMP_FACTOR * 2 * run.h * jumps + SET_RTOL * model.levels
    results = _verdicts(model, run, x0s, band, allowance, T, deadline)

    def entries(key: str) -> list[dict[str, Any]]:
        return [{"index": k, "x0": r["x0"], "reason": "; ".join(v[0] for v in r[key]),
                 "t": min(v[1] for v in r[key])} for k, r in enumerate(results) if r[key]]

    counterexamples, observed = entries("violations"), entries("observations")
    reached = [r["reach"] for r in results if r["reach"] is not None]
    after = np.array([r["after"] for r in results if r["reach"] is not None]).reshape(-1, 2)
    past = run.series[:2, :, int(np.ceil(deadline / run.h)):]
    late = [_finite_max(np.abs(part)) if part.size else None for part in past]
    box_text = ", ".join(f"{x} in [{lo:.6g}, {hi:.6g}]" for x, (lo, hi) in zip(model.names, model.box,
                                                                                strict=True))
    evidence: dict[str, Any] = {
        "claim": "sliding",
        "law": "super_twisting" if model.sta else "first_order",
        "set": " and ".join(model.set_text) + f", sampled within {box_text}",
        "tested": RULES["sliding"].tested,
        "samples": len(results),
        "boundary_samples": drawn.boundary,
        "method": numeric.fixed_method(run.h),
        "step": run.h,
        "horizon": T,
        "seed": seed,
        "reaching_time": T_r,
        "reaching_deadline": deadline,
        "sliding_band": {"V": band["V"], "abs_s": band["s"], "abs_w": band["w"], "stay": band["stay"],
                         "rule": band["rule"]},
        "set_allowance": dict(zip(model.set_text, (float(a) for a in allowance), strict=True)),
        "reached": len(reached),
        "max_reaching_time": max(reached, default=None),
        "max_abs_s_after_reaching": _finite_max(after[:, 0]) if len(after) else None,
        "max_abs_w_after_reaching": (_finite_max(after[:, 1]) if len(after) else None) if model.sta else None,
        "max_abs_s_after_deadline": late[0],
        "max_abs_w_after_deadline": late[1] if model.sta else None,
        "left_set": sum(r["left"] for r in results),
        "left_band": sum(r["left_band"] for r in results),
        "converged": sum(r["converged"] for r in results),
        "rhs_evaluations": 4 * run.steps * len(results),
        "counterexamples": counterexamples,
        "observations": observed[:MAX_OBSERVATIONS],
    }
    warnings = [f"sample {j}: the integration diverged at t = {k * run.h:.6g}"
                for j, k in enumerate(run.blown) if k >= 0]
    if band["stay"] > COARSE * model.levels[0]:
        warnings.append(f"the step h = {run.h:.3g} is coarse for these gains: the sliding band's stay bound "
                        f"{band['stay']:.3g} exceeds {COARSE:g} of the level {model.levels[0]:.6g}, so "
                        "reaching and staying are hardly tested (a shorter horizon gives a smaller step)")
    if observed:
        warnings.append(f"{len(observed)} of {len(results)} trajectories: an observation, not a "
                        "counterexample (convergence is asymptotic, or the horizon ends before the deadline)")
    if warnings:
        evidence["warnings"] = warnings
    t = run.plot_index * run.h
    envelope = np.maximum.reduceat(run.series[2], run.plot_index, axis=1)  # max of V from each plot step on
    traces = plots.SlidingTraces(t=t, s=sampled[0], w=sampled[1] if model.sta else None, V=envelope,
                                 control=run.plot_control)
    drawn_set = plots.SlidingSet(level=float(model.levels[0]), form=form, band=band["V"], stay=band["stay"],
                                 deadline=deadline)
    figures = plots.sliding_plots(traces, drawn_set, results)
    evidence["seconds"] = round(time.perf_counter() - start, 3)
    return evidence, figures, bool(counterexamples)
