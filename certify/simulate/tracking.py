"""The simulation double-check of a ``model_following`` certificate on the plant: evidence, never proof.

The certificate speaks about the chains ξ̇ = Aξ + B(v + Δ) that the linearizing law u = α(x, v) gives (a
hypothesis its kernel does not check; a ``linearizing_law`` certificate proves the chains on the extended
plant). :func:`tracking_check` integrates the extended plant itself (:class:`TrackingClaim`: the plant with
the extension's law ψ, the law α, the chart ξ(x)) under both loops of the certificate:

- **model following** (N plant states and the model's N): ξ̇* = Aξ* + B·v*, v* = −K(ξ* − ξ_set),
  v = v* − K_ε(ξ(x) − ξ*), u = α(x, v); the model starts at the plant's ξ(x(0));
- **high gain**: v = −K_ε(ξ(x) − ξ_set), u = α(x, v);

on the nominal plant, where the chains hold with Δ = 0, and on a mismatched one (``claim.mismatch``, e.g.
gravity off by 2 %; the law keeps the nominal values), where Δ ≠ 0 is not bounded by anything checked.

Starts: the initial error box |e_i(0)| ≤ w_i, its vertices first (the coordinates of width 0 at 0),
then uniform points of a seeded generator (the evidence's ``samples`` counts those run, ``skipped`` the
others); each is the plant state x0 with ξ(x0) = ξ_set + e0, solved by ``scipy.optimize.root`` from the
equilibrium. A start is skipped (and counted, with its reason) when the solve fails, or when a
denominator (in the state) of the plant, the law or the chart has a different sign at x0 than at the
equilibrium (x0 is then not in the part of the domain the equilibrium is in: for the crane, a rope
length ≤ 0). A run stops where such a denominator changes sign or the right-hand side is not finite (an
observation: the law is undefined there, so the chains' hypothesis ends).

Integration: LSODA (rtol 1e-8, atol 1e-10, finite-difference Jacobian where it switches to BDF) over
``HORIZON_DECAYS`` time constants of the slowest LQR chain mode (−max Re eig(A − BK)), capped at
``HORIZON_CAP``; v and e are evaluated at every step and on a uniform grid of ``GRID`` points.

Counterexamples (nominal plant only): max_t |v_j| > M_j (model following) or > H_j (high gain), |v_j(0)|
> h_j (high gain), each beyond the relative tolerance ``V_RTOL``; or the error above κ·e^(−σt)·‖D⁻¹e(0)‖
+ r beyond ``E_RTOL`` of it plus ``E_ATOL`` (the integration's error on the largest coordinate of ξ, times
``E_FACTOR``): e = ξ(x) − ξ* for model following (e(0) = 0, so ‖e‖ ≤ r), e = ξ(x) − ξ_set for high gain.
Observed (both plants): each loop's max |v_j|, the tracking error ‖ξ(x) − ξ_set‖ at the end and its
maximum, the input energy ∫|v|² dt (the peaking metric), and h_j attained at the vertices. The evidence's
``controllers`` table has one row per plant and loop, with maxima over its starts: ``max_abs_v`` (per j,
beside its certified ``bound``), ``max_tracking_error``, ``max_end_tracking_error``, ``max_loop_error``
(the loop's own error: ‖ξ − ξ*‖ for model following), ``max_input_energy`` and ``stopped`` (runs that
left the law's domain).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from itertools import product
from typing import Any

import numpy as np
import scipy.optimize
import sympy
from scipy.integrate import LSODA, OdeSolution

from certify.certified_sets import MAX_OBSERVATIONS, SimulationEvidence, TrackingClaim
from certify.dsl.model import System
from certify.kernel.linalg import chains
from certify.simulate import codegen, plots
from certify.simulate.numeric import ATOL, RTOL

__all__ = ["Model", "build_model", "envelope", "field", "function", "steps", "tracking_check"]

HORIZON_DECAYS = 5.0
HORIZON_CAP = 100.0
GRID = 2001
#: Peaks: a counterexample beyond ``bound·(1 + V_RTOL)``.
V_RTOL = 1e-6 + 100 * RTOL
#: Envelope: a counterexample beyond ``bound·(1 + E_RTOL) + E_FACTOR·(ATOL + RTOL·max|ξ|)``.
E_RTOL = 1e-6
E_FACTOR = 100.0
#: A start's chart residual must be below this, relative to 1 + |ξ_set + e0|.
SOLVE_RTOL = 1e-9
LOOPS = ("model_following", "high_gain")
TESTED = ("counterexample (nominal plant, where the chains hold with Δ = 0): max |v_j| above M_j (model "
          "following) or H_j (high gain), |v_j(0)| above h_j, or the error above κ·e^(−σt)·‖D⁻¹e(0)‖ + r "
          "(e = ξ − ξ* for model following, ξ − ξ_set for high gain); observed only (both plants): max |v|, "
          "tracking error, input energy ∫|v|² dt")


def function(args: list[sympy.Symbol], exprs: list[sympy.Expr]) -> Callable[..., Any]:
    """Scalar code for ``exprs`` (math module: one state at a time is much faster than numpy), generated
    once per process (:func:`certify.simulate.codegen.scalar`)."""
    return codegen.scalar(args, exprs)


class _Undefined(Exception):
    """The right-hand side is not finite (a math domain error or an overflow)."""


@dataclass
class Model:
    """The claim's expressions as code, per plant, and its numbers in floats."""

    n: int
    plants: dict[str, Callable[..., Any]]
    chart: Callable[..., Any]
    chart_grid: Callable[[np.ndarray], np.ndarray]
    law: Callable[..., Any]
    guards: Callable[..., Any]
    guard_text: list[str]
    guard_sign: np.ndarray
    xstar: np.ndarray
    set_point: np.ndarray
    K: np.ndarray
    K_eps: np.ndarray
    scaling: np.ndarray
    last: np.ndarray  # the index of each chain's last coordinate
    kappa: float
    sigma: float
    r: float
    widths: np.ndarray
    M: np.ndarray
    H: np.ndarray
    h: np.ndarray
    horizon: float


def build_model(system: System, claim: TrackingClaim) -> Model:
    states, inputs, laws = list(claim.states), list(claim.inputs), list(claim.law_inputs)
    nominal = system.parameter_values()
    by_name = {p.name: p.symbol for p in system.parameters}
    unknown = sorted(set(claim.mismatch) - set(by_name))
    if unknown:
        raise ValueError(f"simulate: the mismatch names no parameter of the system: {', '.join(unknown)}")
    plants = {"nominal": nominal}
    if claim.mismatch:
        plants["mismatch"] = {**nominal, **{by_name[k]: sympy.sympify(v) for k, v in claim.mismatch.items()}}
    code = {name: function([*states, *inputs], [rate.xreplace(values) for rate in claim.rhs])
            for name, values in plants.items()}
    rates = [rate.xreplace(nominal) for rate in claim.rhs]
    guards = codegen.denominators(states, [*rates, *claim.chart, *claim.law])  # those in the state alone
    guards = [d for d in guards if not d.free_symbols - set(states)]
    xstar = np.array([float(claim.equilibrium[x]) for x in states])
    guard = function(states, guards) if guards else (lambda *a: [])
    sign = np.sign(np.array(guard(*xstar), dtype=float))
    if np.any(sign == 0):
        raise ValueError("simulate: a denominator of the plant, the law or the chart is 0 at the equilibrium")
    K = np.array(claim.gain, dtype=float)
    a, b = (np.array(m.tolist(), dtype=float) for m in chains(list(claim.relative_degree)))
    last = [int(np.argmax(b[:, j])) for j in range(b.shape[1])]  # each chain's last coordinate
    slowest = -max(np.linalg.eigvals(a - b @ K).real)
    if not slowest > 0:
        raise ValueError("simulate: A − BK is not Hurwitz")
    floats = (lambda xs: np.array([float(x) for x in xs]))  # noqa: E731
    chart = list(claim.chart)
    return Model(n=len(states), plants=code, chart=function(states, chart),
                  chart_grid=codegen.vector_field(codegen.generate(states, chart), len(chart)),
                  law=function([*states, *laws], list(claim.law)),
                  guards=guard, guard_text=[codegen.expression_text(g) for g in guards], guard_sign=sign,
                  xstar=xstar, set_point=floats(claim.set_point), K=K,
                  K_eps=np.array(claim.high_gain, dtype=float), scaling=floats(claim.scaling),
                  last=np.array(last), kappa=float(claim.overshoot), sigma=float(claim.decay_rate),
                  r=float(claim.ultimate_bound), widths=floats(claim.widths),
                  M=floats(claim.peak_model_following), H=floats(claim.peak_high_gain),
                  h=floats(claim.peak_high_gain_start),
                  horizon=float(min(HORIZON_DECAYS / slowest, HORIZON_CAP)))


def _errors(model: Model, count: int, seed: int) -> tuple[np.ndarray, int]:
    """``count`` initial errors: the box's vertices first, then uniform points; and the number of vertices."""
    free = np.flatnonzero(model.widths > 0)
    vertices = []
    for signs in product((-1.0, 1.0), repeat=len(free)):
        e = np.zeros(model.n)
        e[free] = np.array(signs) * model.widths[free]
        vertices.append(e)
    vertices = vertices[:count]
    rng = np.random.default_rng(seed)
    rest = (2 * rng.random((count - len(vertices), model.n)) - 1) * model.widths
    return np.concatenate([np.array(vertices).reshape(-1, model.n), rest]), len(vertices)


def _start(model: Model, e0: np.ndarray) -> tuple[np.ndarray | None, str]:
    """The plant state with ξ(x0) = ξ_set + e0, or None and why not."""
    target = model.set_point + e0

    def residual(x: np.ndarray) -> np.ndarray:
        try:
            return np.array(model.chart(*x), dtype=float) - target
        except (ValueError, OverflowError, ZeroDivisionError):
            return np.full(model.n, np.inf)

    sol = scipy.optimize.root(residual, model.xstar, method="hybr", options={"xtol": 1e-13})
    res = residual(sol.x)
    if not (sol.success and np.all(np.isfinite(res))
            and np.max(np.abs(res)) <= SOLVE_RTOL * (1 + np.max(np.abs(target)))):
        return None, f"ξ(x) = ξ_set + e0 not solved from the equilibrium ({sol.message.strip()})"
    signs = np.sign(np.array(model.guards(*sol.x), dtype=float))
    flipped = np.flatnonzero(signs != model.guard_sign)
    if flipped.size:
        return None, (f"the solution of ξ(x) = ξ_set + e0 has {model.guard_text[flipped[0]]} of the other "
                      "sign than at the equilibrium (not in the equilibrium's part of the law's domain)")
    return sol.x, ""


def field(model: Model, plant: Callable[..., Any], loop: str,
          reference: Callable[[float], tuple[np.ndarray, np.ndarray]]
          ) -> Callable[[float, np.ndarray], np.ndarray]:
    """The closed loop's right-hand side: the plant ``plant(t, *x, *u)`` under high gain (``loop ==
    "high_gain"``) or model following (any other loop: the model's N states follow the plant's), toward
    ``reference(t) = (ξ_d(t), y_d^(r)(t))``; :class:`_Undefined` where the plant, the law or the chart is
    not finite."""
    chart, law, n = model.chart, model.law, model.n
    K, K_eps, last = model.K, model.K_eps, model.last

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        x = y[:n]
        try:
            xi = np.array(chart(*x))
            xd, top = reference(t)
            if loop == "high_gain":
                v = top - K_eps @ (xi - xd)
            else:
                z = y[n:]
                v_star = top - K @ (z - xd)
                v = v_star - K_eps @ (xi - z)
            dx = np.array(plant(t, *x, *law(*x, *v)), dtype=float)
        except (ValueError, OverflowError, ZeroDivisionError) as error:
            raise _Undefined(str(error)) from None
        if loop == "high_gain":
            return dx
        dz = np.empty(len(z))
        dz[:-1] = z[1:]
        dz[last] = v_star
        return np.concatenate([dx, dz])

    return rhs


@dataclass
class _Run:
    """One loop from one start: the grid, v and the errors on it, and why it stopped early ("" if not)."""

    t: np.ndarray
    v: np.ndarray
    process: np.ndarray  # ‖e‖ of the loop's own error (ξ − ξ* or ξ − ξ_set)
    tracking: np.ndarray  # ‖ξ − ξ_set‖
    xi_max: float
    note: str


def steps(model: Model, rhs: Callable[[float, np.ndarray], np.ndarray], y0: np.ndarray, horizon: float
          ) -> tuple[list[float], list[Any], str]:
    """LSODA from ``y0`` to ``horizon``: the step times, their dense outputs, and why it stopped early
    (``""`` if not): the right-hand side undefined, the solver failing, or the plant's state (its first
    ``model.n`` coordinates) leaving the equilibrium's part of the law's domain."""
    solver = LSODA(rhs, 0.0, y0, horizon, rtol=RTOL, atol=ATOL)
    times, pieces, note = [0.0], [], ""
    signs = [float(s) for s in model.guard_sign]
    while solver.status == "running":
        t_old = solver.t
        try:
            message = solver.step()
        except _Undefined as error:
            note = f"the right-hand side is undefined after t = {t_old:.6g} ({error})"
            break
        if solver.status == "failed":
            note = f"integration failed at t = {solver.t:.6g}: {message}"
            break
        if solver.t <= t_old:
            continue
        y = solver.y
        kept = all(g * s > 0 for g, s in zip(model.guards(*y[:model.n]), signs, strict=True))
        if not (kept and np.isfinite(y).all()):  # a guard 0, NaN or of the other sign; or y not finite
            flipped = np.sign(np.array(model.guards(*y[:model.n]), dtype=float)) != model.guard_sign
            k = int(np.flatnonzero(flipped)[0]) if np.any(flipped) else -1
            what = model.guard_text[k] if k >= 0 else "the state"
            note = f"left the law's domain ({what} changed sign) in ({t_old:.6g}, {solver.t:.6g}]"
            break
        times.append(solver.t)
        pieces.append(solver.dense_output())
    return times, pieces, note


def _integrate(model: Model, plant: str, loop: str, x0: np.ndarray) -> _Run:
    y0 = x0 if loop == "high_gain" else np.concatenate([x0, np.array(model.chart(*x0))])
    f, fixed = model.plants[plant], (model.set_point, np.zeros(len(model.last)))
    rhs = field(model, lambda t, *args: f(*args), loop, lambda t: fixed)
    times, pieces, note = steps(model, rhs, y0, model.horizon)
    grid = np.linspace(0.0, times[-1], GRID) if pieces else np.zeros(1)
    grid = np.unique(np.concatenate([grid, times]))
    Y = OdeSolution(times, pieces)(grid) if pieces else y0[:, None]
    with np.errstate(all="ignore"):  # no warning where the chart is not finite
        xi = model.chart_grid(Y[:model.n])
    tracking_error = xi - model.set_point[:, None]
    if loop == "high_gain":
        v, process = -model.K_eps @ tracking_error, tracking_error
    else:
        z = Y[model.n:]
        v = -model.K @ (z - model.set_point[:, None]) - model.K_eps @ (xi - z)
        process = xi - z
    return _Run(t=grid, v=v, process=np.linalg.norm(process, axis=0),
                tracking=np.linalg.norm(tracking_error, axis=0), xi_max=float(np.max(np.abs(xi))), note=note)


def envelope(model: Model, e0: np.ndarray, t: np.ndarray) -> np.ndarray:
    """κ·e^(−σt)·‖D⁻¹e(0)‖ + r."""
    return model.kappa * np.exp(-model.sigma * t) * float(np.linalg.norm(e0 / model.scaling)) + model.r


def _violations(model: Model, loop: str, run: _Run, e0: np.ndarray) -> list[list[Any]]:
    """``[[reason, t], ...]`` of one nominal run."""
    out: list[list[Any]] = []
    bound, name = (model.M, "M") if loop == "model_following" else (model.H, "H")
    peaks = np.max(np.abs(run.v), axis=1)
    for j, (peak, b) in enumerate(zip(peaks, bound, strict=True)):
        if peak > b * (1 + V_RTOL):
            k = int(np.argmax(np.abs(run.v[j])))
            out.append([f"{loop}: |v_{j + 1}| = {peak:.9g} > {name}_{j + 1} = {b:.9g}", float(run.t[k])])
        if loop == "high_gain" and abs(run.v[j, 0]) > model.h[j] * (1 + V_RTOL):
            out.append([f"high_gain: |v_{j + 1}(0)| = {abs(run.v[j, 0]):.9g} > h_{j + 1} = {model.h[j]:.9g}",
                        0.0])
    e_start = np.zeros(model.n) if loop == "model_following" else e0
    allowed = (envelope(model, e_start, run.t) * (1 + E_RTOL) + E_FACTOR * (ATOL + RTOL * run.xi_max))
    above = np.flatnonzero(run.process > allowed)
    if above.size:
        k = int(above[0])
        out.append([f"{loop}: ‖e‖ = {run.process[k]:.6g} above the certified envelope {allowed[k]:.6g}",
                    float(run.t[k])])
    return out


def _energy(run: _Run) -> float:
    return float(np.trapezoid(np.sum(run.v ** 2, axis=0), run.t)) if run.t.size > 1 else 0.0


def _floats(xs: np.ndarray) -> list[float]:
    return [float(x) for x in xs]


def tracking_check(system: System, claim: TrackingClaim, *, samples: int = 48, seed: int = 0
                   ) -> SimulationEvidence:
    """Simulate the plant under the certificate's two loops and test its bounds (module docstring).

    Parameters
    ----------
    system : System
        The plant's system (parameter symbols and values).
    claim : TrackingClaim
        The certificate's bounds set on the plant.
    samples : int
        Initial errors tried (vertices of the box first); a start that cannot be mapped to the plant is
        skipped and counted.
    seed : int
        Seed of the random starts; equal seeds give equal evidence (``seconds`` aside).

    Returns
    -------
    SimulationEvidence
        ``contradicts`` when a counterexample was found on the nominal plant.
    """
    began = time.perf_counter()
    model = build_model(system, claim)
    errors, n_vertices = _errors(model, samples, seed)
    counterexamples: list[dict[str, Any]] = []
    observations: list[dict[str, Any]] = []
    skipped: list[dict[str, Any]] = []
    table: dict[tuple[str, str], dict[str, Any]] = {
        (p, loop): {"plant": p, "loop": loop, "runs": 0, "max_abs_v": np.zeros(len(model.last)),
                    "max_tracking_error": 0.0, "max_end_tracking_error": 0.0, "max_loop_error": 0.0,
                    "max_input_energy": 0.0, "stopped": 0}
        for p in model.plants for loop in LOOPS}
    vertex_start = np.zeros(len(model.last))
    runs: dict[int, dict[tuple[str, str], _Run]] = {}
    for index, e0 in enumerate(errors):
        x0, why = _start(model, e0)
        if x0 is None:
            skipped.append({"index": index, "e0": _floats(e0), "reason": why})
            continue
        runs[index] = {}
        violations: list[list[Any]] = []
        for plant in model.plants:
            for loop in LOOPS:
                run = _integrate(model, plant, loop, x0)
                runs[index][plant, loop] = run
                row = table[plant, loop]
                row["runs"] += 1
                row["max_abs_v"] = np.maximum(row["max_abs_v"], np.max(np.abs(run.v), axis=1))
                row["max_tracking_error"] = max(row["max_tracking_error"], float(np.max(run.tracking)))
                row["max_end_tracking_error"] = max(row["max_end_tracking_error"], float(run.tracking[-1]))
                row["max_loop_error"] = max(row["max_loop_error"], float(np.max(run.process)))
                row["max_input_energy"] = max(row["max_input_energy"], _energy(run))
                if run.note:
                    row["stopped"] += 1
                    observations.append({"index": index, "x0": _floats(x0),
                                         "reason": f"{plant} {loop}: {run.note}", "t": float(run.t[-1])})
                if plant == "nominal":
                    violations += _violations(model, loop, run, e0)
                    if loop == "high_gain" and index < n_vertices:
                        vertex_start = np.maximum(vertex_start, np.abs(run.v[:, 0]))
        if violations:
            counterexamples.append({"index": index, "x0": _floats(x0), "e0": _floats(e0),
                                    "reason": "; ".join(v[0] for v in violations),
                                    "t": min(v[1] for v in violations)})
    controllers = [{**row, "max_abs_v": _floats(row["max_abs_v"]),
                    "bound": _floats(model.M if row["loop"] == "model_following" else model.H)}
                   for row in table.values()]
    evidence: dict[str, Any] = {
        "claim": "model_following",
        "tested": TESTED,
        "set": "initial errors |e_i(0)| <= w_i, w = " + ", ".join(f"{w:g}" for w in model.widths),
        "samples": len(runs),
        "vertices": n_vertices,
        "skipped": len(skipped),
        "horizon": model.horizon,
        "seed": seed,
        "method": f"LSODA, rtol {RTOL:g}, atol {ATOL:g} (finite-difference Jacobian)",
        "mismatch": {k: str(v) for k, v in claim.mismatch.items()},
        "high_gain_start_at_vertices": _floats(vertex_start),
        "peak_high_gain_start": _floats(model.h),
        "controllers": controllers,
        "counterexamples": counterexamples,
        "observations": observations[:MAX_OBSERVATIONS],
    }
    warnings = [f"start {s['index']} skipped: {s['reason']}" for s in skipped][:MAX_OBSERVATIONS]
    if len(skipped) > MAX_OBSERVATIONS:
        warnings.append(f"{len(skipped)} starts skipped in all")
    if len(observations) > MAX_OBSERVATIONS:
        warnings.append(f"{len(observations)} runs stopped early in all (observations)")
    if warnings:
        evidence["warnings"] = warnings
    figures = _plots(model, errors, runs, counterexamples) if runs else []
    evidence["seconds"] = round(time.perf_counter() - began, 3)
    return SimulationEvidence(evidence=evidence, plots=figures, contradicts=bool(counterexamples))


def _plots(model: Model, errors: np.ndarray, runs: dict[int, dict[tuple[str, str], _Run]],
           counterexamples: list[dict[str, Any]]) -> list[dict[str, str]]:
    """The peaking plot and the error against its envelope, for the worst start (a counterexample's, else
    the one whose high-gain peak is largest)."""
    if counterexamples:
        worst = counterexamples[0]["index"]
    else:
        worst = max(runs, key=lambda k: float(np.max(np.abs(runs[k]["nominal", "high_gain"].v))))
    mf, hg = runs[worst]["nominal", "model_following"], runs[worst]["nominal", "high_gain"]
    e0 = errors[worst]
    return [plots.peaking_plot(mf.t, mf.v, hg.t, hg.v, model.M, model.h, worst),
            plots.envelope_plot(hg.t, hg.process, envelope(model, e0, hg.t), mf.t, mf.process, mf.tracking,
                                model.r, worst)]
