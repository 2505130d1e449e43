"""Simulation double-check: evidence for a certified claim, never proof.

:func:`double_check` samples initial states inside a certified set ``{V <= c}`` (or a box, for a
global claim), integrates the closed loop with LSODA and the analytic Jacobian, and checks along
each trajectory that V does not increase beyond integration error, that the set stays invariant
and that the state converges to x*. Any violation is a counterexample. :func:`scenario_plots`
draws the system file's ``simulate`` scenarios.

Numeric code is generated once per expression (``sympy.lambdify`` with ``cse=True``) and cached
by a hash of the expression; tasks for a process pool carry that source, so ``workers > 1`` gives
results identical to ``workers = 1``.
"""

from __future__ import annotations

import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy

from certify.dsl.model import System
from certify.simulate import numeric, plots
from certify.simulate.numeric import ATOL, METHOD, RTOL, Check
from certify.simulate.sampling import Samples, quadratic, sample

__all__ = ["CertifiedSet", "SimulationEvidence", "double_check", "sample_set", "scenario_plots"]

#: Default horizon: this many time constants of the slowest linearised mode, capped.
HORIZON_TIME_CONSTANTS = 20.0
HORIZON_CAP = 200.0
#: A box half-width used for a global claim without a box.
DEFAULT_HALF_WIDTH = 1.0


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
        The claim is about ``{V <= level}``; ``None`` means a global claim.
    box : dict or None
        State symbol to ``(lo, hi)``: the sampling and plot box when ``level`` is None (default
        x* ± 1 per state), otherwise an optional bound intersected with the set.
    strict : bool
        True: V decreases and trajectories converge (asymptotic stability); False: V is only
        non-increasing (LaSalle), and a trajectory that has not converged is not a counterexample.
    """

    V: sympy.Expr
    equilibrium: dict[sympy.Symbol, sympy.Expr]
    level: sympy.Rational | None
    box: dict[sympy.Symbol, tuple[float, float]] | None
    strict: bool = True


@dataclass
class SimulationEvidence:
    """What a simulation campaign observed.

    Attributes
    ----------
    evidence : dict
        JSON-able numbers and strings: ``samples``, ``horizon``, ``method``,
        ``max_relative_V_increase``, ``left_set``, ``converged``, ``counterexamples``
        (``[{"index", "x0", "reason", "t"}, ...]``), ``seconds``, ... Everything but ``seconds``
        is a deterministic function of the inputs and the seed.
    plots : list of dict
        ``{"title", "svg"}`` per plot.
    contradicts : bool
        Whether any counterexample was found.
    """

    evidence: dict[str, Any]
    plots: list[dict[str, str]]
    contradicts: bool


@dataclass
class _Campaign:
    """Everything numeric one campaign needs, prepared once in the parent process."""

    dyn: numeric.Dynamics
    v_code: numeric.Code
    V: Any
    xstar: np.ndarray
    v_star: float
    level: float | None
    samples: Samples
    warnings: list[str]


def _box_array(system: System, cset: CertifiedSet, xstar: np.ndarray) -> np.ndarray | None:
    """The box as rows ``[lo, hi]`` per state; states it omits are unbounded (or x* ± 1, global)."""
    if cset.box is None and cset.level is not None:
        return None
    half = DEFAULT_HALF_WIDTH if cset.level is None else np.inf
    box = np.stack([xstar - half, xstar + half], axis=1)
    for k, s in enumerate(system.states):
        if cset.box and s in cset.box:
            lo, hi = cset.box[s]
            box[k] = float(lo), float(hi)
            if not box[k, 0] <= xstar[k] <= box[k, 1]:
                raise ValueError(f"simulate: x* is outside the box in {s}")
    return box


def _prepare(system: System, cset: CertifiedSet, samples: int, seed: int,
             inputs: dict[str, sympy.Expr] | None) -> _Campaign:
    """Generate the numeric code, evaluate x* and draw the initial states."""
    values = system.parameter_values()
    states = list(system.states)
    try:
        xstar = np.array([float(sympy.sympify(cset.equilibrium[s]).xreplace(values)) for s in states])
    except KeyError as missing:
        raise ValueError(f"simulate: the equilibrium gives no value for state {missing}") from None
    dyn = numeric.dynamics(system, inputs)
    V_expr = sympy.sympify(cset.V).xreplace(values)
    v_code = numeric.generate(states, V_expr)
    V = numeric.scalar_field(v_code)
    v_star = float(V(xstar[:, None])[0])
    level = None if cset.level is None else float(cset.level)
    box = _box_array(system, cset, xstar)
    drawn = sample(V, quadratic(V_expr, states), xstar, level, box, samples, seed)
    warnings = list(drawn.warnings)
    rhs, _ = dyn.functions()
    residual = float(np.linalg.norm(rhs(0.0, xstar)))
    if residual > 1e-8 * (1 + float(np.linalg.norm(xstar))):
        warnings.append(f"x* is not an equilibrium of the simulated closed loop: |f(x*)| = {residual:.6g}")
    return _Campaign(dyn=dyn, v_code=v_code, V=V, xstar=xstar, v_star=v_star, level=level,
                     samples=drawn, warnings=warnings)


def sample_set(system: System, cset: CertifiedSet, *, samples: int = 48, seed: int = 0) -> np.ndarray:
    """The initial states :func:`double_check` uses, one per row (same ``samples`` and ``seed``)."""
    return _prepare(system, cset, samples, seed, None).samples.x0


def _default_horizon(camp: _Campaign) -> float:
    """``20 / decay`` of the slowest mode of the linearisation at x*, capped at `HORIZON_CAP`."""
    _, jac = camp.dyn.functions()
    J = jac(0.0, camp.xstar)
    if not np.all(np.isfinite(J)):
        return HORIZON_CAP
    decay = -float(np.max(np.linalg.eigvals(J).real)) if J.size else 0.0
    return HORIZON_CAP if decay <= HORIZON_TIME_CONSTANTS / HORIZON_CAP else HORIZON_TIME_CONSTANTS / decay


def double_check(system: System, cset: CertifiedSet, *, samples: int = 48, horizon: float | None = None,
                 seed: int = 0, workers: int = 1,
                 inputs: dict[str, sympy.Expr] | None = None) -> SimulationEvidence:
    """Sample initial states in the certified set and check V, invariance and convergence.

    Parameters
    ----------
    system : System
        The plant; each input follows ``inputs`` if given there, else its feedback law, else 0.
    cset : CertifiedSet
        The certified set and claim.
    samples : int
        Number of initial states; a quarter of them near the boundary (V = 0.99 c) or, for a
        global claim, on the faces of the box.
    horizon : float or None
        Integration time; default 20 time constants of the linearisation at x*, at most 200.
    seed : int
        Seed of the sampler; equal seeds give equal evidence (``seconds`` aside).
    workers : int
        Processes; ``> 1`` uses a process pool, with results identical to ``workers = 1``.
    inputs : dict or None
        Constant values for inputs by name (e.g. the equilibrium's u* for an open-loop claim).

    Returns
    -------
    SimulationEvidence
    """
    start = time.perf_counter()
    camp = _prepare(system, cset, samples, seed, inputs)
    T = float(horizon) if horizon is not None else _default_horizon(camp)
    x0s = camp.samples.x0
    radius = float(np.max(np.linalg.norm(x0s - camp.xstar, axis=1), initial=0.0))
    check = Check(horizon=T, xstar=tuple(float(v) for v in camp.xstar), v_star=camp.v_star,
                  level=None if camp.level is None else camp.level - camp.v_star, strict=cset.strict,
                  radius=radius)
    chunk = max(1, -(-len(x0s) // (4 * max(workers, 1))))
    tasks = [(camp.dyn, camp.v_code, check, x0s[i:i + chunk]) for i in range(0, len(x0s), chunk)]
    if workers > 1 and len(tasks) > 1:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            chunks = list(pool.map(numeric.run_chunk, tasks))
    else:
        chunks = [numeric.run_chunk(task) for task in tasks]
    results = [r for part in chunks for r in part]

    counterexamples = []
    for k, r in enumerate(results):
        if r["violations"]:
            reasons = "; ".join(v[0] for v in r["violations"])
            counterexamples.append({"index": k, "x0": r["x0"], "reason": reasons,
                                    "t": min(v[1] for v in r["violations"])})
    failures = [f"sample {k}: {r['failure']}" for k, r in enumerate(results) if r["failure"]]
    evidence: dict[str, Any] = {
        "samples": len(results),
        "boundary_samples": camp.samples.boundary,
        "set": "global: sampled in a box" if camp.level is None else f"V <= {cset.level}",
        "claim": "V decreases, x -> x*" if cset.strict else "V non-increasing (LaSalle)",
        "method": f"{METHOD}, analytic Jacobian",
        "rtol": RTOL,
        "atol": ATOL,
        "horizon": T,
        "seed": seed,
        "max_initial_V_fraction": max((r["v0_fraction"] for r in results), default=0.0),
        "max_V_ratio": max((r["max_V_ratio"] for r in results), default=0.0),
        "max_relative_V_increase": max((r["max_rel_increase"] for r in results), default=0.0),
        "left_set": sum(r["left"] for r in results),
        "converged": sum(r["converged"] for r in results),
        "convergence_tol": check.converge_rtol * max(radius, 1e-12),
        "rhs_evaluations": sum(r["nfev"] for r in results),
        "counterexamples": counterexamples,
    }
    warnings = camp.warnings + failures
    slow = sum(r["slow"] for r in results)
    if slow:
        warnings.append(f"{slow} trajectories are not within the convergence tolerance at the horizon "
                        "but V is still falling (V(T) < 0.9 V(T/2)); a longer horizon may settle them")
    if warnings:
        evidence["warnings"] = warnings
    bad = [bool(r["violations"]) for r in results]
    figures = plots.campaign_plots([s.name for s in system.states], camp.V, camp.xstar, camp.level,
                                   camp.samples.bounds, results, bad)
    evidence["seconds"] = round(time.perf_counter() - start, 3)
    return SimulationEvidence(evidence=evidence, plots=figures, contradicts=bool(counterexamples))


def scenario_plots(system: System) -> list[dict[str, str]]:
    """One plot of the states over time per ``simulate`` scenario of ``system``.

    Inputs the scenario lists are held at its constants; the others follow their feedback law,
    else 0 (docs/dsl.md).
    """
    values = system.parameter_values()
    names = [s.name for s in system.states]
    out = []
    for sc in system.scenarios:
        dyn = numeric.dynamics(system, sc.inputs)
        x0 = np.array([float(sympy.sympify(sc.initial[n]).xreplace(values)) for n in names])
        T = float(sympy.sympify(sc.horizon).xreplace(values))
        t, X, note = numeric.integrate(dyn, x0, T)
        start = ", ".join(f"{n} = {v:.6g}" for n, v in zip(names, x0, strict=True))
        held = ", ".join(f"{u} = {float(sympy.sympify(v).xreplace(values)):.6g}"
                         for u, v in sc.inputs.items())
        title = f"scenario {sc.name}: from {start} for {T:.6g}" + (f" with {held}" if held else "")
        out.append(plots.scenario_plot(title, names, t, X, note))
    return out
