"""The simulation campaign of a certified set: evidence for a certified claim, never proof.

:func:`double_check` samples initial states where the certificate's statement applies, integrates
the closed loop with LSODA and the analytic Jacobian, and tests only what the statement says.

What is tested is derived from :attr:`certify.certified_sets.CertifiedSet.claim` alone (the table is
:data:`certify.certified_sets.RULES`):

============  ===============================  ==============================  ===================
claim         initial states                   counterexample                  observation
============  ===============================  ==============================  ===================
``global``    the box (default x* ± 1)         V rises                         not at x* by T
``sublevel``  ``{V ≤ c}`` (∩ box), a quarter   V rises; x leaves ``{V ≤ c}``   not at x* by T
              at V − V(x*) = 0.99 (c − V(x*))
``lasalle``   the box (default x* ± 1)         V rises                         (none)
``local``     the ball ``|x − x*| ≤ r``, a     (none)                          not at x* by T
              quarter on its sphere
``sliding``   ``{V ≤ c}`` ∩ constraints in     x leaves the set; s (and w)     converging states
              the box, a quarter at 0.99 of    not at 0 by the reaching time;  not at 0 by T
              its boundary                     s leaves the sliding band
============  ===============================  ==============================  ===================

A discrete-time system (x⁺ = f(x, u)) is iterated instead, for N steps (by default until the slowest
linearized mode has shrunk by 10⁻⁶), and V is checked at every iterate (:mod:`certify.simulate.iteration`).

A ``sliding`` claim (a sliding-mode certificate) is integrated by fixed-step RK4 and tested by
:mod:`certify.simulate.sliding`, whose docstring derives its allowances from the step and the gains
(and says which constants are measured).

A counterexample is a measured event that contradicts the statement at a finite time: V rising
beyond integration error along a trajectory where the statement says V̇ ≤ 0, or a trajectory
leaving a set it says is invariant. Only counterexamples make a campaign ``contradict``.
Convergence is asymptotic, so a trajectory not at x* by the horizon T (``|x(T) − x*| >
10^-3 · max|x0 − x*|``), or leaving the sampled neighbourhood without V rising, contradicts
nothing: it is an ``observation``, reported with its count.

A ``local`` claim (exponential stability from the linearization, Lyapunov's indirect method)
holds in *some* neighbourhood of x* of unknown size and says nothing about V at any fixed
radius, so nothing is a counterexample to it: a local campaign never ``contradicts``. Its
starts lie within ``r = 10^-k · max(1, |x*|_∞)`` for the smallest ``k`` in 3..6 at which
``|f(x0) − J(x0 − x*)| ≤ 1 % · |J(x0 − x*)|`` at every start (J the Jacobian at x*): close
enough that the linear rate dominates; the claimed property observed is x(t) → x*.

V is compared along a trajectory beyond integration error only (see
:class:`certify.simulate.numeric.Check`), so round-off near x* is never a counterexample.

Numeric code is generated once per expression (``sympy.lambdify`` with ``cse=True``) and cached
by a hash of the expression; tasks for a process pool carry that source, so ``workers > 1`` gives
results identical to ``workers = 1``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy

from certify.certified_sets import MAX_OBSERVATIONS, RULES, CertifiedSet, SimulationEvidence
from certify.dsl.model import System
from certify.simulate import codegen, iteration, numeric, plots, sliding
from certify.simulate.numeric import ATOL, METHOD, RTOL, Check
from certify.simulate.sampling import Quadratic, Samples, ball, quadratic, sample

__all__ = ["double_check", "sample_set"]

#: Default horizon: this many time constants of the slowest linearised mode, capped.
HORIZON_TIME_CONSTANTS = 20.0
HORIZON_CAP = 200.0
#: A box half-width used for a global claim without a box.
DEFAULT_HALF_WIDTH = 1.0
#: Local claims: start radii tried, times max(1, |x*|), and how linear f must be at the starts.
LOCAL_RADII = tuple(10.0 ** -k for k in range(3, 7))
LOCAL_LINEARITY = 0.01
Field = Callable[[np.ndarray], np.ndarray]


@dataclass
class _Campaign:
    """Everything numeric one campaign needs, prepared once in the parent process."""

    dyn: codegen.Dynamics
    v_code: codegen.Code
    grad_code: codegen.Code
    V: Field
    xstar: np.ndarray
    v_star: float
    level: float | None
    samples: Samples
    where: str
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


def _box_text(system: System, box: np.ndarray) -> str:
    """``x1 in [lo, hi], ...`` (bounded states only)."""
    rows = zip(system.states, box, strict=True)
    return ", ".join(f"{s.name} in [{lo:.6g}, {hi:.6g}]" for s, (lo, hi) in rows
                     if np.isfinite(lo) or np.isfinite(hi))


def _about(field: Field, xstar: np.ndarray) -> Field:
    """``x -> field(x - x*)`` for ``(n, ...)`` points."""
    def shifted(points: np.ndarray) -> np.ndarray:
        points = np.asarray(points, dtype=float)
        return field(points - xstar.reshape((-1,) + (1,) * (points.ndim - 1)))
    return shifted


def _local_starts(dyn: codegen.Dynamics, xstar: np.ndarray, count: int, seed: int) -> tuple[Samples, str]:
    """Starts of a local campaign by the module's rule: the largest radius where f is nearly linear."""
    rhs, jac = dyn.functions()
    J, f_star = jac(0.0, xstar), rhs(0.0, xstar)
    scale = max(1.0, float(np.abs(xstar).max(initial=0.0)))
    for radius in LOCAL_RADII:
        drawn = ball(xstar, radius * scale, count, seed)
        linear = (drawn.x0 - xstar) @ J.T
        remainder = np.array([rhs(0.0, x) for x in drawn.x0]) - f_star - linear
        if np.all(np.linalg.norm(remainder, axis=1) <= LOCAL_LINEARITY * np.linalg.norm(linear, axis=1)):
            break
    else:
        drawn.warnings.append(f"f is not within {LOCAL_LINEARITY:.0%} of its linearization even "
                              f"{radius * scale:.3g} from x*")
    where = (f"local: {count} starts within {radius * scale:.3g} of x* (the largest 10^-k max(1, |x*|), "
             f"k = 3..6, at which f is within {LOCAL_LINEARITY:.0%} of its linearization at every start)")
    return drawn, where


def _prepare(system: System, cset: CertifiedSet, samples: int, seed: int,
             inputs: dict[str, sympy.Expr] | None, epsilon: sympy.Expr | None) -> _Campaign:
    """Generate the numeric code, evaluate x* and draw the initial states."""
    values = system.parameter_values()
    states = list(system.states)
    try:
        exact = {s: sympy.sympify(cset.equilibrium[s]).xreplace(values) for s in states}
    except KeyError as missing:
        raise ValueError(f"simulate: the equilibrium gives no value for state {missing}") from None
    xstar = np.array([float(exact[s]) for s in states])
    dyn = codegen.dynamics(system, inputs, epsilon)
    offsets, dV, v_star_exact = codegen.centred(sympy.sympify(cset.V).xreplace(values), states, exact)
    v_code = codegen.generate(offsets, dV)
    grad_code = codegen.generate(offsets, [sympy.diff(dV, y) for y in offsets])
    V = _about(codegen.scalar_field(v_code), xstar)
    v_star = float(v_star_exact)
    level = None if cset.level is None else float(cset.level) - v_star
    if level is not None and level < 0:
        raise ValueError(f"simulate: x* is not in the set: V(x*) = {v_star:.6g} > c = "
                         f"{float(cset.level):.6g}")
    if cset.claim == "local":
        drawn, where = _local_starts(dyn, xstar, samples, seed)
    else:
        box = _box_array(system, cset, xstar)
        q = quadratic(dV, offsets)
        quad = None if q is None else Quadratic(P=q.P, centre=q.centre + xstar, minimum=q.minimum)
        drawn = sample(V, quad, xstar, level, box, samples, seed)
        where = (f"V <= {cset.level}" if cset.level is not None else f"{cset.claim}: sampled in a box")
        if box is not None and _box_text(system, box):
            where += (" within " if cset.level is not None else " ") + _box_text(system, box)
    warnings = list(drawn.warnings)
    rhs, _ = dyn.functions()
    residual = float(np.linalg.norm(rhs(0.0, xstar) - (xstar if system.discrete else 0.0)))
    if residual > 1e-8 * (1 + float(np.linalg.norm(xstar))):
        at = "|f(x*) − x*|" if system.discrete else "|f(x*)|"
        warnings.append(f"x* is not an equilibrium of the simulated closed loop: {at} = {residual:.6g}")
    return _Campaign(dyn=dyn, v_code=v_code, grad_code=grad_code, V=V, xstar=xstar, v_star=v_star,
                     level=level, samples=drawn, where=where, warnings=warnings)


def sample_set(system: System, cset: CertifiedSet, *, samples: int = 48, seed: int = 0,
               epsilon: sympy.Expr | None = None) -> np.ndarray:
    """The initial states :func:`double_check` uses, one per row (same ``samples``, ``seed``, ``epsilon``)."""
    if cset.claim == "sliding":
        return sliding.starts(system, cset, samples, seed).x0
    return _prepare(system, cset, samples, seed, None, epsilon).samples.x0


def _default_horizon(camp: _Campaign) -> float:
    """``20 / decay`` of the slowest mode of the linearisation at x*, capped at `HORIZON_CAP`."""
    _, jac = camp.dyn.functions()
    J = jac(0.0, camp.xstar)
    if not np.all(np.isfinite(J)):
        return HORIZON_CAP
    decay = -float(np.max(np.linalg.eigvals(J).real)) if J.size else 0.0
    return HORIZON_CAP if decay <= HORIZON_TIME_CONSTANTS / HORIZON_CAP else HORIZON_TIME_CONSTANTS / decay


def _region(camp: _Campaign, cset: CertifiedSet) -> plots.Region:
    """How the plots draw the sampled region."""
    bounds = camp.samples.bounds
    if cset.claim == "sublevel":
        return plots.Region("level", bounds, f"V = c = {float(cset.level):.6g}", camp.level)
    if cset.claim == "local":
        return plots.Region("ball", bounds, f"starts within {(bounds[0, 1] - bounds[0, 0]) / 2:.3g} of x* "
                                            "(local claim)")
    return plots.Region("box", bounds, f"sampling box ({cset.claim} claim)")


def double_check(system: System, cset: CertifiedSet, *, samples: int = 48, horizon: float | None = None,
                 seed: int = 0, workers: int = 1, inputs: dict[str, sympy.Expr] | None = None,
                 epsilon: sympy.Expr | None = None) -> SimulationEvidence:
    """Sample initial states where the claim applies and test what it says (module docstring).

    Parameters
    ----------
    system : System
        The plant; each input follows ``inputs`` if given there, else its feedback law, else 0.
    cset : CertifiedSet
        The certified set and claim.
    samples : int
        Number of initial states; a quarter of them near the boundary (V = 0.99 c), on the faces
        of the box or on the sphere of a local claim's ball.
    horizon : float or None
        Integration time; default 20 time constants of the linearisation at x*, at most 200. On a
        discrete-time system, the number of steps (default :func:`certify.simulate.iteration.default_steps`).
    seed : int
        Seed of the sampler; equal seeds give equal evidence (``seconds`` aside).
    workers : int
        Processes; ``> 1`` uses a process pool, with results identical to ``workers = 1`` (a sliding
        claim's campaign is one vectorised fixed-step integration of every start and ignores it).
    inputs : dict or None
        Constant values for inputs by name (e.g. the equilibrium's u* for an open-loop claim).
    epsilon : sympy expression or None
        The value of ε of a singularly perturbed system (ẋ = f, ε ż = g), which is integrated with
        ż = g/ε. Without one such a system is not simulated: the evidence is only ``skipped``, with
        the reason, and contradicts nothing.

    Returns
    -------
    SimulationEvidence
    """
    epsilon = cset.epsilon if epsilon is None else epsilon
    if system.fast and epsilon is None:
        reason = (f"the system is singularly perturbed ({system.perturbation}·der "
                  f"{', '.join(z.name for z in system.fast)} = g): a campaign needs a value of "
                  f"{system.perturbation}, and none was given")
        return SimulationEvidence(evidence={"skipped": reason}, plots=[], contradicts=False)
    if cset.claim == "sliding":
        found, drawn, contradicts = sliding.campaign(system, cset, samples=samples, horizon=horizon,
                                                     seed=seed, inputs=inputs)
        return SimulationEvidence(evidence=found, plots=drawn, contradicts=contradicts)
    start = time.perf_counter()
    rule = RULES[str(cset.claim)]
    camp = _prepare(system, cset, samples, seed, inputs, epsilon)
    if system.discrete:
        steps = int(horizon) if horizon is not None else iteration.default_steps(camp.dyn, camp.xstar)
        T = float(steps)
    else:
        T = float(horizon) if horizon is not None else _default_horizon(camp)
    x0s = camp.samples.x0
    radius = float(np.max(np.linalg.norm(x0s - camp.xstar, axis=1), initial=0.0))
    check = Check(horizon=T, xstar=tuple(float(v) for v in camp.xstar),
                  level=camp.level if rule.invariant else None, monotone=rule.monotone,
                  converge=rule.converge, radius=radius, v_star_abs=abs(camp.v_star))
    chunk = max(1, -(-len(x0s) // (4 * max(workers, 1))))
    tasks = [(camp.dyn, camp.v_code, camp.grad_code, check, x0s[i:i + chunk])
             for i in range(0, len(x0s), chunk)]
    run = iteration.run_chunk if system.discrete else numeric.run_chunk
    if workers > 1 and len(tasks) > 1:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            chunks = list(pool.map(run, tasks))
    else:
        chunks = [run(task) for task in tasks]
    results = [r for part in chunks for r in part]

    def entries(key: str) -> list[dict[str, Any]]:
        return [{"index": k, "x0": r["x0"], "reason": "; ".join(v[0] for v in r[key]),
                 "t": min(v[1] for v in r[key])} for k, r in enumerate(results) if r[key]]

    counterexamples, observed = entries("violations"), entries("observations")
    failures = [f"sample {k}: {r['failure']}" for k, r in enumerate(results) if r["failure"]]
    evidence: dict[str, Any] = {
        "claim": cset.claim,
        "set": camp.where,
        "tested": rule.tested,
        "samples": len(results),
        "boundary_samples": camp.samples.boundary,
        **({"method": iteration.METHOD, "steps": int(T)} if system.discrete else
           {"method": f"{METHOD}, analytic Jacobian", "rtol": RTOL, "atol": ATOL, "horizon": T}),
        "seed": seed,
        "max_initial_V_fraction": max((r["v0_fraction"] for r in results), default=0.0),
        "max_V_ratio": max((r["max_V_ratio"] for r in results), default=0.0),
        "max_relative_V_increase": max((r["max_rel_increase"] for r in results), default=0.0),
        "left_set": sum(r["left"] for r in results),
        "converged": sum(r["converged"] for r in results),
        "convergence_tol": check.converge_rtol * max(radius, 1e-12),
        "rhs_evaluations": sum(r["nfev"] for r in results),
        "counterexamples": counterexamples,
        "observations": observed[:MAX_OBSERVATIONS],
    }
    warnings = camp.warnings + failures
    if observed:
        why = ("a finite simulation cannot refute a local claim" if cset.claim == "local"
               else "convergence is asymptotic; a longer horizon may settle them")
        warnings.append(f"{len(observed)} of {len(results)} trajectories did not settle at x* by the horizon "
                        f"{T:.6g}: an observation, not a counterexample ({why})")
    if warnings:
        evidence["warnings"] = warnings
    figures = plots.campaign_plots([s.name for s in system.states], camp.V, camp.xstar, _region(camp, cset),
                                   results, discrete=system.discrete)
    evidence["seconds"] = round(time.perf_counter() - start, 3)
    return SimulationEvidence(evidence=evidence, plots=figures, contradicts=bool(counterexamples))
