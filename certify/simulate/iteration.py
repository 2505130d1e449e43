"""Discrete-time systems x⁺ = f(x, u): the iterates x_(k+1) = f(x_k, u_k) of a campaign's start (with its
checks) and of a scenario. Evidence, never proof.

There is no integration error: an iterate is f evaluated in floating point. So V(x_(k+1)) > V(x_k) counts
as a rise only beyond the rounding of V, ``v_rtol`` of the running minimum plus ``v_atol`` of V(x_0)
(:class:`certify.simulate.numeric.Check`), and ``8 eps (|ΔV| + |V(x*)|)``: round-off near x* is never a
counterexample. A trajectory not at x* after the N steps is an observation (convergence is geometric, not
finite), as in the continuous campaign.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from certify.simulate.codegen import Code, Dynamics, scalar_field
from certify.simulate.numeric import BLOWUP, Check

#: How the evidence names the scheme.
METHOD = "iteration x_(k+1) = f(x_k, u_k)"
#: Default number of steps: until the slowest linearized mode has shrunk by this factor, capped.
SHRINK = 1e-6
STEPS_CAP = 10_000


def iterate(dyn: Dynamics, x0: np.ndarray, steps: int) -> tuple[np.ndarray, str]:
    """The iterates ``(n, m)``, m ≤ steps + 1, from ``x0``: they stop early (``note`` says why) where f is
    not finite or ``|x|`` exceeds :data:`certify.simulate.numeric.BLOWUP`."""
    f, _ = dyn.functions()
    xs = [np.asarray(x0, dtype=float)]
    note = ""
    for k in range(steps):
        with np.errstate(all="ignore"):
            x = f(float(k), xs[-1])
        if not np.all(np.isfinite(x)) or float(np.linalg.norm(x)) > BLOWUP:
            note = f"stopped at step {k + 1}: " + ("f is not finite" if not np.all(np.isfinite(x))
                                                   else f"|x| > {BLOWUP:.0e}")
            break
        xs.append(x)
    return np.stack(xs, axis=1), note


def default_steps(dyn: Dynamics, xstar: np.ndarray) -> int:
    """Steps until ρ^N ≤ :data:`SHRINK` for the spectral radius ρ of ∂f/∂x at x* (at most
    :data:`STEPS_CAP`)."""
    _, jac = dyn.functions()
    J = jac(0.0, xstar)
    radius = float(np.max(np.abs(np.linalg.eigvals(J)))) if J.size and np.all(np.isfinite(J)) else 1.0
    if not 0 < radius < 1:
        return STEPS_CAP if radius >= 1 else 1
    return min(STEPS_CAP, max(1, int(np.ceil(np.log(SHRINK) / np.log(radius)))))


def trajectory(dyn: Dynamics, v_code: Code, check: Check, x0: np.ndarray) -> dict[str, Any]:
    """Iterate from ``x0`` for ``check.horizon`` steps and check what ``check`` asks at every iterate; the
    result has the keys of :func:`certify.simulate.numeric.trajectory` (``t`` is the step k)."""
    dV = scalar_field(v_code)
    xstar = np.asarray(check.xstar)
    X, note = iterate(dyn, x0, int(check.horizon))
    Y = X - xstar[:, None]
    Vt = dV(Y)
    v0 = float(Vt[0])
    scale, floor = max(v0, 0.0), v0 if v0 > 0 else 1.0
    eps = np.finfo(float).eps
    runmin = np.minimum.accumulate(Vt)
    increase = Vt - runmin
    violations: list[list[Any]] = []
    if check.monotone:
        tol = check.v_rtol * np.maximum(runmin, 0.0) + check.v_atol * scale + 8 * eps * (
            np.abs(Vt) + check.v_star_abs)
        rise = np.flatnonzero(increase > tol)
        if rise.size:
            k = int(rise[0])
            violations.append([f"V increases: from {runmin[k]:.9g} to {Vt[k]:.9g} at step {k} (by "
                               f"{increase[k] / floor:.3g} of V(x0))", float(k)])
    left = False
    if check.level is not None:
        rounding = 8 * eps * (np.abs(Vt) + check.v_star_abs)
        out = np.flatnonzero(Vt > check.level * (1 + check.v_rtol) + rounding)
        if out.size:
            left = True
            violations.append([f"leaves the set: V - V(x*) = {Vt[out[0]]:.6g} > {check.level:.6g} at step "
                               f"{int(out[0])}", float(out[0])])
    dist = float(np.linalg.norm(Y[:, -1]))
    converged = not note and dist <= check.converge_rtol * max(check.radius, 1e-12)
    observations: list[list[Any]] = []
    steps = X.shape[1] - 1
    if note and not violations:
        observations.append([note, float(steps)])
    elif not converged and check.converge:
        observations.append([f"not at x* after {steps} steps: |x_N - x*| = {dist:.6g}, V(x_N)/V(x_0) = "
                             f"{Vt[-1] / floor:.3g}", float(steps)])
    return {
        "x0": [float(v) for v in x0], "violations": violations, "observations": observations,
        "converged": bool(converged), "left": left, "max_V_ratio": float(np.max(Vt) / floor),
        "max_rel_increase": float(np.max(increase) / floor),
        "v0_fraction": float(v0 / check.level) if check.level else 0.0, "nfev": steps, "failure": "",
        "plot": {"t": np.arange(X.shape[1], dtype=float), "x": X, "ratio": Vt / floor},
    }


def run_chunk(task: tuple[Dynamics, Code, Code, Check, np.ndarray]) -> list[dict[str, Any]]:
    """Iterate every initial state of one task (the form of :func:`certify.simulate.numeric.run_chunk`)."""
    dyn, v_code, _, check, x0s = task
    return [trajectory(dyn, v_code, check, x0) for x0 in x0s]
