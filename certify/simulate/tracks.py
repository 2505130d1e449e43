"""Tracked scenarios (``track`` lines): the plant following a reference trajectory under the loops of a
``model_following`` certificate; evidence, never proof.

A track gives the plant's initial state (the extension's states, if any, start at 0), a horizon, a
reference y_d(t) of the chained outputs (its derivatives taken by sympy from the parsed expression, ξ_d(t)
= (y_d, ẏ_d, …, y_d^(r_i−1)) per chain) and optionally a parameter mismatch (the plant's values; the laws
keep the nominal ones) and input disturbances d(t) (added to what the plant receives; ψ of a dynamic
extension reads the commanded inputs). Three controllers, with K, K_ε of the certificate:

- ``mfc_plant``: model following, the model ξ* started at the plant's ξ(x(0)): v* = y_d^(r) − K(ξ* − ξ_d),
  ξ̇* = Aξ* + Bv*, v = v* − K_ε(ξ(x) − ξ*), u = α(x, v);
- ``mfc_desired``: the same with ξ*(0) = ξ_d(0) (then ξ* ≡ ξ_d, and the loop is high gain's);
- ``high_gain``: v = y_d^(r) − K_ε(ξ(x) − ξ_d).

Each loop's error e (ξ − ξ* for model following, ξ − ξ_d for high gain) obeys ė = (A − BK_ε)e + BΔ
whatever the reference, so the certificate's bound ‖e(t)‖ ≤ κ·e^(−σt)·‖D⁻¹e(0)‖ + r applies while
‖Δ‖ ≤ δ + L·‖e‖. On the nominal plant Δ = 0 wherever the law is defined (the chains, proved by a
``linearizing_law`` certificate). Otherwise Δ is measured along the run: ρ = ξ̇ − Aξ − Bv = ∂ξ/∂x·(f(x, u)
− f_nominal(x, u)) by a central difference, Δ = ρ at the chains' last coordinates; the hypothesis held when
the rest of ρ (a perturbation the theorem does not cover) is below ``UNMATCHED_RTOL`` and ‖Δ‖ ≤ δ + L‖e‖ at
every grid time. A certificate with a certified mismatch (its ``mismatch`` block: the kernel bounds Δ on
every coordinate of the chains on a box X) covers a track whose plant is that mismatch, with no disturbance:
there the hypothesis held when the state is in X at every grid time. Where it held, an error above the
bound (beyond the tolerances of :mod:`certify.simulate.tracking`) is a counterexample; where it did not,
the error is observed only.

Per controller: max and final ‖y − y_d‖, max |u_j| (applied) and |v_j|, the input energy ∫‖u‖² dt (the
peaking metric), max |x_i| of the watched states (the track's ``watching``, default every state of the
system), the loop error's maximum, the bound at t = 0, and the largest ratio of the error to the bound
with its tolerance (below 1: inside). A system with ``limit`` lines gets each run checked against them
(:func:`certify.simulate.limits.limit_check`), and a system with bodies and obstacles gets each run's
clearance to every obstacle, or to those the track's ``avoiding`` names
(:func:`certify.simulate.clearance.check`, the check of a ``simulate`` scenario, with the speed
bound from the closed loop's rates along the run): a run that leaves the limits or collides makes the check
not verified, as a scenario does. Bodies that move in the x-y plane (an arm's) get the figure's arm layout:
the outputs with their limits, the end effector's path among the obstacles and the clearance over time.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy
from scipy.integrate import OdeSolution

from certify.certified_sets import TrackingClaim
from certify.dsl.model import TIME, System, Track
from certify.simulate import plots
from certify.simulate.geometry import dense_states
from certify.simulate.limits import limit_check
from certify.simulate.numeric import ATOL, RTOL, Integration
from certify.simulate.tracking import (
    E_FACTOR,
    E_RTOL,
    GRID,
    Model,
    build_model,
    envelope,
    field,
    function,
    steps,
)

__all__ = ["CONTROLLERS", "track_check"]

CONTROLLERS = {"mfc_plant": "MFC, model at plant", "mfc_desired": "MFC, model on reference",
               "high_gain": "high gain"}
#: The part of ρ = ξ̇ − Aξ − Bv off the chains' last coordinates counts as 0 below this, times 1 + ‖ξ‖.
UNMATCHED_RTOL = 1e-6
#: The central difference's step, relative to (1 + ‖x‖)/‖f − f_nominal‖.
DIFFERENCE_STEP = 1e-6


@dataclass
class _Track:
    """A track's code: the plant, the reference's ξ_d and y_d^(r), the applied inputs and the outputs."""

    model: Model
    plant: Callable[..., Any]
    applied: Callable[..., Any]
    outputs: Callable[..., Any]
    reference: Callable[..., Any]
    nominal: bool
    x0: np.ndarray
    horizon: float
    watched: list[int]
    watched_names: list[str]
    delta: float
    lipschitz: float
    region: np.ndarray | None  # X (lower and upper rows) when the track's plant is the certified mismatch


def _setup(system: System, claim: TrackingClaim, track: Track) -> _Track:
    model = build_model(system, claim)
    nominal = system.parameter_values()
    by_name = {p.name: p.symbol for p in system.parameters}
    values = {**nominal, **{by_name[k]: v.xreplace(nominal) for k, v in track.mismatch.items()}}
    added = {sympy.Symbol(u, real=True): d.xreplace(nominal) for u, d in track.disturbance.items()}
    subs = {u: u + added.get(u, 0) for u in system.inputs}
    if claim.extension is not None:
        extended, psi = claim.extension
        subs[extended] = psi + added.get(extended, 0)
    states, inputs, k = list(claim.states), list(claim.inputs), len(system.states)
    rates = [rate.xreplace(subs).xreplace(values) for rate in system.dynamics] + list(claim.rhs[k:])
    reference = system.references[track.reference]
    derivatives: list[sympy.Expr] = []
    tops: list[sympy.Expr] = []
    for y, r in zip(reference.value, claim.relative_degree, strict=True):
        y = y.xreplace(nominal)
        orders = [sympy.diff(y, TIME, j) for j in range(r + 1)]
        derivatives += orders[:-1]
        tops.append(orders[-1])
    watched = list(track.watching) or [s.name for s in system.states]
    names = [s.name for s in states]
    x0 = np.zeros(len(states))
    for j, s in enumerate(system.states):
        x0[j] = float(track.initial[s.name].xreplace(nominal))
    plant = {k: v.xreplace(nominal) for k, v in track.mismatch.items()}
    certified = claim.region is not None and not track.disturbance and plant == claim.mismatch
    region = np.array([[float(claim.region[x][i]) for x in states] for i in (0, 1)]) \
        if certified and claim.region is not None else None
    return _Track(model=model, plant=function([TIME, *states, *inputs], rates),
                  applied=function([TIME, *states, *inputs],
                                   [subs[u].xreplace(values) for u in system.inputs]),
                  outputs=function(states, [e.xreplace(values) for _, e in system.outputs]),
                  reference=function([TIME], [*derivatives, *tops]),
                  nominal=not track.mismatch and not track.disturbance, x0=x0,
                  horizon=float(track.horizon.xreplace(nominal)),
                  watched=[names.index(w) for w in watched], watched_names=watched,
                  delta=float(claim.delta), lipschitz=float(claim.lipschitz), region=region)


def _reference(tr: _Track, t: float) -> tuple[np.ndarray, np.ndarray]:
    """ξ_d(t) and y_d^(r)(t)."""
    values = np.array(tr.reference(t), dtype=float)
    N = len(tr.model.set_point)
    return values[:N], values[N:]


@dataclass
class _Run:
    """One controller's run on the grid."""

    t: np.ndarray
    x: np.ndarray  # the plant's states (n × G)
    y: np.ndarray  # outputs
    yd: np.ndarray  # the reference's outputs
    v: np.ndarray
    u: np.ndarray  # applied inputs
    error: np.ndarray  # ‖e‖ of the loop's error
    bound: np.ndarray  # κ·e^(−σt)·‖D⁻¹e(0)‖ + r
    allowed: np.ndarray  # the bound with the integration's tolerance
    delta: np.ndarray | None  # ‖Δ‖ (None: nominal, Δ = 0)
    unmatched: float
    note: str
    left: float | None  # the first grid time the state is outside the certified mismatch's X (None: never)
    steps: list[float]  # the integrator's step times
    dense: Callable[[np.ndarray], np.ndarray]  # times (m,) to the plant's and the model's states
    rhs: Callable[[float, np.ndarray], np.ndarray]  # the closed loop's right-hand side


def _integrate(tr: _Track, loop: str) -> _Run:
    m = tr.model
    x0 = tr.x0
    xi0 = np.array(m.chart(*x0), dtype=float)
    xd0, _ = _reference(tr, 0.0)
    y0 = (x0 if loop == "high_gain" else
          np.concatenate([x0, xi0 if loop == "mfc_plant" else xd0]))
    rhs = field(m, tr.plant, loop, lambda t: _reference(tr, t))
    times, pieces, note = steps(m, rhs, y0, tr.horizon)
    grid = np.linspace(0.0, times[-1], GRID) if pieces else np.zeros(1)
    dense = (dense_states(OdeSolution(times, pieces)) if pieces else
             (lambda ts: np.repeat(y0[:, None], np.size(ts), axis=1)))
    Y = np.asarray(dense(grid)).reshape(y0.size, -1)
    X = Y[:m.n]
    with np.errstate(all="ignore"):
        xi = m.chart_grid(X)
    N = len(m.set_point)
    references = np.array([tr.reference(float(t)) for t in grid], dtype=float).T  # as _reference's
    ref, top = references[:N], references[N:]
    if loop == "high_gain":
        v = top - m.K_eps @ (xi - ref)
        e = xi - ref
    else:
        z = Y[m.n:]
        v = top - m.K @ (z - ref) - m.K_eps @ (xi - z)
        e = xi - z
    commanded = np.array([m.law(*X[:, k], *v[:, k]) for k in range(grid.size)], dtype=float).T
    u = np.array([tr.applied(grid[k], *X[:, k], *commanded[:, k]) for k in range(grid.size)], dtype=float).T
    y = np.array([tr.outputs(*X[:, k]) for k in range(grid.size)], dtype=float).T
    firsts = [0, *(int(i) + 1 for i in m.last[:-1])]
    error = np.linalg.norm(e, axis=0)
    bound = envelope(m, e[:, 0], grid)
    allowed = bound * (1 + E_RTOL) + E_FACTOR * (ATOL + RTOL * float(np.max(np.abs(xi))))
    delta, unmatched = (None, 0.0) if tr.nominal else _perturbation(tr, grid, X, commanded, xi)
    left = None
    if tr.region is not None:
        outside = np.flatnonzero(np.any((X < tr.region[0][:, None]) | (X > tr.region[1][:, None]), axis=0))
        left = float(grid[outside[0]]) if outside.size else None
    return _Run(t=grid, x=X, y=y, yd=ref[firsts], v=v, u=u, error=error, bound=bound, allowed=allowed,
                delta=delta, unmatched=unmatched, note=note, left=left, steps=times, dense=dense, rhs=rhs)


#: Times at which a track's clearance is drawn (up to a contact: fcl may abort on a query deep inside).
CLEARANCE_POINTS = 241


@dataclass
class _Safety:
    """One run's limits and clearance evidence (``None``: the system declares none), the clearance curve
    drawn, and the run as the clearance check's :class:`Integration` (the plant's states only)."""

    limits: dict[str, Any] | None
    clearance: dict[str, Any] | None
    curve: tuple[np.ndarray, np.ndarray]
    integration: Integration


def _safety(system: System, scene: System | None, name: str, run: _Run) -> _Safety:
    """The run's limits (:func:`certify.simulate.limits.limit_check`), when the system declares some, and
    its clearance on ``scene`` (the system with the obstacles the track avoids, :func:`_scene`; ``None``:
    none) by :func:`certify.simulate.clearance.check`, as for a ``simulate`` scenario, with the closed
    loop's rates evaluated along the run."""
    n = len(system.states)
    t_end = float(run.t[-1])

    def plant(ts: np.ndarray) -> np.ndarray:
        return np.asarray(run.dense(np.asarray(ts, dtype=float))).reshape(-1, np.size(ts))[:n]

    def rates(ts: np.ndarray, X: np.ndarray) -> np.ndarray:
        Y = np.asarray(run.dense(ts)).reshape(-1, ts.size)
        return np.array([run.rhs(float(t), Y[:, k])[:n] for k, t in enumerate(ts)]).T

    integration = Integration(t=run.t, X=run.x[:n], note=run.note, t_end=t_end, singular="", nfev=0, njev=0,
                              dense=plant if t_end > 0 else None)
    limits = limit_check(system, name, plant, t_end, run.steps) if system.limits else None
    clearance, curve = None, (np.zeros(0), np.zeros(0))
    if scene is not None:
        from certify.simulate.clearance import check  # noqa: PLC0415 - geometry only here

        try:
            clearance, swept, motion = check(scene, name, rates, integration)
        except ValueError as error:  # no speed bound the clearances agree with: not proved clear
            clearance = {"verdict": "unresolved", "contact": None,
                         "summary": f"scenario {name}: clearance not checked ({error})"}
        else:
            end = t_end if clearance["contact"] is None else clearance["contact"]["time"]
            ts = np.linspace(0.0, end, CLEARANCE_POINTS)
            curve = ts, np.array([c.value for c in swept.along(motion, ts)])
    return _Safety(limits, clearance, curve, integration)


def _perturbation(tr: _Track, t: np.ndarray, X: np.ndarray, commanded: np.ndarray,
                  xi: np.ndarray) -> tuple[np.ndarray, float]:
    """‖Δ(t)‖ on the grid and the largest unmatched part of ρ relative to 1 + ‖ξ‖ (module docstring)."""
    m = tr.model
    W = np.array([np.subtract(tr.plant(t[k], *X[:, k], *commanded[:, k]),
                              m.plants["nominal"](*X[:, k], *commanded[:, k])) for k in range(t.size)],
                 dtype=float).T
    size = np.linalg.norm(W, axis=0)
    h = DIFFERENCE_STEP * (1 + np.linalg.norm(X, axis=0)) / np.where(size > 0, size, 1.0)
    with np.errstate(all="ignore"):
        rho = (m.chart_grid(X + h * W) - m.chart_grid(X - h * W)) / (2 * h)
    rest = np.delete(rho, m.last, axis=0)
    unmatched = float(np.max(np.linalg.norm(rest, axis=0) / (1 + np.linalg.norm(xi, axis=0))))
    return np.linalg.norm(rho[m.last], axis=0), unmatched


def _g(x: float) -> float:
    return float(f"{x:.6g}")


def _safety_text(safety: _Safety) -> dict[str, str]:
    """The row's ``limits; clearance`` entry (``{}`` when the system declares neither): ``within`` the limits
    or where the run first crossed one, and the least clearance or the first contact."""
    parts = []
    if safety.limits is not None:
        lim = safety.limits
        parts.append("within the limits" if lim["verdict"] == "within" else
                     f"{lim['state']} crosses {lim['limit']:.6g} at t = {lim['time']:.6g}")
    if safety.clearance is not None:
        c = safety.clearance
        contact = c["contact"]
        parts.append(f"clearance {c['clearance']:.4g} at t = {c['time']:.4g} ({c['body']}, {c['obstacle']})"
                     if c["verdict"] == "clear" else "clearance unresolved (grazing)" if contact is None else
                     f"contact at t = {contact['time']:.4g} ({contact['body']}, {contact['obstacle']})")
    return {"limits; clearance": "; ".join(parts)} if parts else {}


def _row(tr: _Track, loop: str, run: _Run, counterexamples: list[dict[str, Any]], name: str,
         safety: _Safety) -> dict[str, Any]:
    """The metrics of one controller (module docstring), and its counterexample if any."""
    tracking = np.linalg.norm(run.y - run.yd, axis=0)
    energy = float(np.trapezoid(np.sum(run.u ** 2, axis=0), run.t)) if run.t.size > 1 else 0.0
    if run.delta is None:
        held, hypothesis = True, "Δ = 0 (nominal plant)"
    elif tr.region is not None:
        held = run.left is None and not run.note
        hypothesis = ("held: the certified mismatch, whose Δ the kernel bounds on X, and the state in X at "
                      "every grid time" if held else "did not hold: the state left X" +
                      (f" at t = {run.left:.6g}" if run.left is not None else " (the run stopped)"))
    else:
        room = tr.delta + tr.lipschitz * run.error
        matched = bool(np.all(run.delta <= room))
        held = matched and run.unmatched <= UNMATCHED_RTOL
        hypothesis = (f"{'held' if held else 'did not hold'}: max ‖Δ‖ = {np.max(run.delta):.3g}"
                      f"{' ≤' if matched else ', not ≤'} δ + L‖e‖ (δ = {tr.delta:g}, L = {tr.lipschitz:g}); "
                      f"unmatched part {run.unmatched:.2g}"
                      f"{' (≈ 0)' if run.unmatched <= UNMATCHED_RTOL else ''}")
    above = np.flatnonzero(run.error > run.allowed)
    inside = "yes" if not above.size else "no"
    if above.size and held:
        k = int(above[0])
        counterexamples.append({"index": name, "x0": [float(x) for x in tr.x0], "t": float(run.t[k]),
                                "reason": f"track {name}, {CONTROLLERS[loop]}: ‖e‖ = {run.error[k]:.6g} "
                                          f"above the certified bound {run.bound[k]:.6g} while the "
                                          "hypothesis held"})
    ratio = run.error / np.maximum(run.allowed, 1e-300)
    row = {"controller": CONTROLLERS[loop], "max ‖y − y_d‖": _g(float(np.max(tracking))),
           "final ‖y − y_d‖": _g(float(tracking[-1])), **_safety_text(safety),
           "max |u_j|": [_g(x) for x in np.max(np.abs(run.u), axis=1)],
           "max |v_j|": [_g(x) for x in np.max(np.abs(run.v), axis=1)], "∫‖u‖² dt": _g(energy)}
    for name_w, i in zip(tr.watched_names, tr.watched, strict=True):
        row[f"max |{name_w}|"] = _g(float(np.max(np.abs(run.x[i]))))
    row |= {"max loop error ‖e‖": _g(float(np.max(run.error))), "bound at t = 0": _g(float(run.bound[0])),
            "max ‖e‖/(bound + tol.)": _g(float(np.max(ratio))), "inside the bound": inside,
            "hypothesis on Δ": hypothesis, "stopped": run.note}
    return row


def _scene(system: System, track: Track) -> System | None:
    """The system with the obstacles the track's runs must clear: those it names (``avoiding``), else every
    obstacle of the system (``None`` when it has no bodies or no obstacles)."""
    if not (system.bodies and system.obstacles):
        return None
    avoided = tuple(o for o in system.obstacles if not track.avoiding or o.name in track.avoiding)
    return dataclasses.replace(system, obstacles=avoided)


def _planar(scene: System | None) -> bool:
    """Whether there is a scene to clear and its bodies move in the x-y plane."""
    return scene is not None and not any(
        p[2].free_symbols & set(scene.states) for shape in scene.bodies for p in shape.points)


def _workspace(system: System, scene: System | None, runs: dict[str, _Run], checked: dict[str, _Safety]
               ) -> plots.Workspace | None:
    """The figure's end-effector paths, obstacles, clearance curves and output limits, for a system whose
    bodies move in the x-y plane (an arm's: no body's z depends on the states) among the obstacles the track
    avoids (else ``None``: the crane's layout, its path in 3-D). The reference's path is drawn when every
    output is a state (the reference then gives those states; the others are taken as 0)."""
    if scene is None or not _planar(scene):
        return None
    from certify.simulate.clearance import kinematics  # noqa: PLC0415 - geometry only here

    kin, n, values = kinematics(system), len(system.states), system.parameter_values()
    names = [s.name for s in system.states]
    tips = {CONTROLLERS[k]: kin.positions(r.x[:n])[-1, :2] for k, r in runs.items()}
    outputs = [e for _, e in system.outputs]
    tip_ref = None
    if all(isinstance(e, sympy.Symbol) and e.name in names for e in outputs):
        X = np.zeros((n, runs["high_gain"].t.size))
        for row, e in zip(runs["high_gain"].yd, outputs, strict=True):
            X[names.index(e.name)] = row
        tip_ref = kin.positions(X)[-1, :2]
    bounds = {k: (float(lo.xreplace(values)), float(hi.xreplace(values)))
              for k, (lo, hi) in system.limits.items()}
    limits = [bounds.get(e.name) if isinstance(e, sympy.Symbol) else None for e in outputs]
    obstacles = [plots.Drawn(o.kind, [[float(c.xreplace(values)) for c in p] for p in o.points],
                             [float(v.xreplace(values)) for v in o.size]) for o in scene.obstacles]
    return plots.Workspace(tips=tips, tip_ref=tip_ref, obstacles=obstacles,
                           clearance={CONTROLLERS[k]: s.curve for k, s in checked.items()},
                           limits=limits)


def _frames(scene: System | None, name: str, checked: dict[str, _Safety]) -> list[dict[str, Any]]:
    """The frame strip of the first run that collides, else (for planar bodies, :func:`_workspace`) of the
    model-following run with the model at the plant's state: the bodies over the obstacles, up to the
    contact."""
    hit = [k for k, s in checked.items() if s.clearance is not None and s.clearance["contact"] is not None]
    if scene is None or not hit and not _planar(scene):
        return []
    from certify.simulate.clearance import scenario_frames  # noqa: PLC0415 - geometry only here

    loop = hit[0] if hit else "mfc_plant"
    safety = checked[loop]
    if safety.integration.dense is None:
        return []
    assert safety.clearance is not None
    contact = safety.clearance["contact"]
    return [scenario_frames(scene, f"{name}, {CONTROLLERS[loop]}", safety.integration,
                            None if contact is None else contact["time"])]


def track_check(system: System, claim: TrackingClaim, track: Track) -> dict[str, Any]:
    """Simulate one track under the three controllers (module docstring).

    Returns
    -------
    dict
        ``rows`` (one metrics dict per controller), ``table`` (the same transposed: one dict per metric,
        a column per controller, as the report shows it; ``stopped`` only when a run stopped early),
        ``counterexamples`` (``[{"index", "x0", "t", "reason"}]``: the error above the bound where the
        hypothesis held), ``plot`` (``{"title", "svg"}``),
        ``plots`` (it, then a frame strip of the bodies when they are planar or a run collides),
        ``collisions`` and ``out_of_limits`` (a line per run that collides or leaves the limits) and
        ``seconds``.
    """
    began = time.perf_counter()
    tr = _setup(system, claim, track)
    runs = {loop: _integrate(tr, loop) for loop in CONTROLLERS}
    scene = _scene(system, track)
    checked = {loop: _safety(system, scene, f"{track.name}, {CONTROLLERS[loop]}", run)
               for loop, run in runs.items()}
    counterexamples: list[dict[str, Any]] = []
    rows = [_row(tr, loop, run, counterexamples, track.name, checked[loop]) for loop, run in runs.items()]
    collisions, out_of_limits = ([f"track {found['summary'].removeprefix('scenario ')}"
                                  for found in (getattr(s, key) for s in checked.values())
                                  if found is not None and found["verdict"] not in ("within", "clear")]
                                 for key in ("clearance", "limits"))
    plant = ", ".join([*(f"{k} = {v}" for k, v in track.mismatch.items()),
                       *(f"{k} += {v}" for k, v in track.disturbance.items())]) or "nominal plant"
    plot = plots.track_plot(
        f"track {track.name}: following {track.reference} for {tr.horizon:g} ({plant}), evidence, not proof: "
        "the path against the reference, the largest applied input of each controller (high gain peaks), the "
        "watched states, each loop's error under the certificate's bound κ·e^(−σt)·‖D⁻¹e(0)‖ + r (values "
        "below 10⁻¹² drawn at it), and the tracking error",
        {CONTROLLERS[k]: (r.t, r.y, r.u, r.x[tr.watched], r.error, r.bound,
                          np.linalg.norm(r.y - r.yd, axis=0)) for k, r in runs.items()},
        runs["high_gain"].t, runs["high_gain"].yd, tr.watched_names, _workspace(system, scene, runs, checked))
    table = [{"metric": key, **{row["controller"]: row[key] for row in rows}}
             for key in rows[0] if key != "controller" and (key != "stopped" or any(r[key] for r in rows))]
    return {"rows": rows, "table": table, "counterexamples": counterexamples, "plot": plot,
            "plots": [plot, *_frames(scene, track.name, checked)],
            "collisions": collisions, "out_of_limits": out_of_limits,
            "seconds": round(time.perf_counter() - began, 3)}
