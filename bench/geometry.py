"""The cost of the clearance check per integration step, against the integration's own, on the two-link arm.

The scenario is ``from_rest`` of systems/arm_computed_torque.sys (the two-link arm under computed torque,
from θ = (-1, 1/2) at rest to the reference (1/2, π/2) over t ∈ [0, 10]), integrated as every ``simulate``
scenario is: ``certify.simulate.numeric.integrate`` (LSODA, analytic Jacobian, the singular-manifold check
at every step). Its links are capsules of radius ``RADIUS`` in the vertical xy plane (link 1 from the
shoulder at the origin at angle θ1, link 2 from the elbow at θ1 + θ3); the obstacles are a table below
the arm, a wall beside it and a lamp (a sphere) above it, all clear of this motion. The check is
``certify.simulate.geometry.Scene.sweep``, poses from the integrator's dense output (``solve_ivp(method=
"LSODA")`` with the same tolerances and Jacobian, which takes the same steps), with the speed bound
``(l1 + l2 + r) max|θ1'| + (l2 + r) max|θ3'|`` of every point of the links (the rates' maxima over 20 001
dense samples, times 1.1: a bench's bound, not a proved one).

Four sweeps are timed: **contact** (``accuracy = inf``: only what proves no contact) and **minimum**
(``accuracy = 1e-4``: the minimum clearance too, to 1e-4 m, then polished), each **on the steps** (the
grid is the integrator's step times) and **from [0, T]** (the grid is the two ends: the step rule's
bisection alone places the samples, at most v_max·Δt apart where the clearance is small, far apart where
it is large). The script prints the integration's time per step, each sweep's time per step and
clearance evaluations, and the ratio sweep / integration (the overhead of the clearance check on the
scenario), best of ``--repeats`` runs; it exits 1 if a sweep is not clear.

    .venv/bin/python bench/geometry.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import sympy
from scipy.integrate import solve_ivp
from stiff_sim import best  # one timer for the benches (bench/ is on sys.path when a script runs)

import certify
from certify.simulate import codegen, numeric
from certify.simulate.geometry import Box, Capsule, Scene, Sphere, dense_motion

SYSTEM = Path(__file__).resolve().parents[1] / "systems" / "arm_computed_torque.sys"
RADIUS = 0.05
L1 = L2 = 1.0
OBSTACLES = [
    Box((1.2, 0.05, 0.5), "table", translation=(1.3, -1.55, 0.0)),
    Box((0.05, 1.5, 0.5), "wall", translation=(2.25, 0.0, 0.0)),
    Sphere(0.2, "lamp", translation=(-1.2, 1.3, 0.0)),
]


def kinematics(states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The two links' poses for states ``(4, m)`` (θ1, θ1', θ3, θ3'): capsule axes (local z) along them."""
    a1, a2 = states[0], states[0] + states[2]
    m = a1.size
    rotations = np.zeros((m, 2, 3, 3))
    translations = np.zeros((m, 2, 3))
    elbow = L1 * np.stack([np.cos(a1), np.sin(a1)], axis=1)
    for k, (angle, base, length) in enumerate(((a1, np.zeros((m, 2)), L1), (a2, elbow, L2))):
        c, s = np.cos(angle), np.sin(angle)
        rotations[:, k, 2, 0] = 1.0                           # x' = (0, 0, 1)
        rotations[:, k, 0, 1], rotations[:, k, 1, 1] = s, -c   # y' = z' × x'
        rotations[:, k, 0, 2], rotations[:, k, 1, 2] = c, s    # z' along the link
        translations[:, k, :2] = base + length / 2 * np.stack([c, s], axis=1)
    return rotations, translations


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5, help="timed runs of each step (best is reported)")
    args = ap.parse_args(argv)

    system = certify.load(SYSTEM)
    scenario = system.scenarios[0]
    values = system.parameter_values()
    x0 = np.array([float(sympy.sympify(scenario.initial[s.name]).xreplace(values)) for s in system.states])
    horizon = float(sympy.sympify(scenario.horizon).xreplace(values))
    dyn = codegen.dynamics(system, scenario.inputs, scenario.epsilon)
    numeric.integrate(dyn, x0, 1e-9)  # compiles the generated code once (not timed below)
    rhs, jac = dyn.functions()

    t_int, run = best(lambda: numeric.integrate(dyn, x0, horizon), args.repeats)
    sol = solve_ivp(rhs, (0.0, horizon), x0, method="LSODA", jac=jac, rtol=numeric.RTOL, atol=numeric.ATOL,
                    dense_output=True)
    steps = sol.t.size - 1
    fine = sol.sol(np.linspace(0.0, horizon, 20_001))
    v_max = 1.1 * ((L1 + L2 + RADIUS) * np.abs(fine[1]).max() + (L2 + RADIUS) * np.abs(fine[3]).max())

    moving = [Capsule(RADIUS, L1, "link 1"), Capsule(RADIUS, L2, "link 2")]
    start = time.perf_counter()
    scene = Scene(moving, OBSTACLES)
    t_build = time.perf_counter() - start
    motion = dense_motion(sol.sol, kinematics)
    rows = []
    for grid_label, grid in (("on the steps", sol.t), ("from [0, T]", np.array([0.0, horizon]))):
        for label, accuracy in (("contact", np.inf), ("minimum", 1e-4)):
            t_sweep, sweep = best(lambda a=accuracy, g=grid: scene.sweep(motion, g, v_max, accuracy=a),
                                  args.repeats)
            rows.append((f"{label} {grid_label}", accuracy, t_sweep, sweep))

    print(f"{system.name} scenario {scenario.name}: {horizon:g} s, LSODA rtol = {numeric.RTOL:g}, "
          f"atol = {numeric.ATOL:g}; {steps} steps ({run.nfev} rhs, {run.njev} Jacobian evaluations); "
          f"best of {args.repeats}")
    print(f"scene: 2 capsule links, {len(OBSTACLES)} obstacles (fcl imported and its objects built once: "
          f"{t_build * 1e3:.2f} ms); v_max = {v_max:.4g} m/s\n")
    table = [("", "wall time", "per step", "evaluations", "min clearance", "lower bound", "ratio")]
    table.append(("integration (numeric.integrate)", f"{t_int * 1e3:.2f} ms", f"{t_int / steps * 1e6:.1f} us",
                  str(run.nfev), "", "", "1"))
    for label, accuracy, t_sweep, sweep in rows:
        what = f"sweep, {label}" + (f" (accuracy {accuracy:g})" if np.isfinite(accuracy) else "")
        table.append((what, f"{t_sweep * 1e3:.2f} ms", f"{t_sweep / steps * 1e6:.1f} us",
                      str(sweep.evaluations),
                      f"{sweep.minimum.value:.6g} ({sweep.minimum.body}/{sweep.minimum.obstacle})",
                      f"{sweep.lower_bound:.6g}", f"{t_sweep / t_int:.2f}"))
    widths = [max(len(r[k]) for r in table) for k in range(len(table[0]))]
    for r in table:
        print("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)))
    for label, _, t_sweep, sweep in rows:
        print(f"\nclearance check ({label}) / integration: {t_sweep / t_int:.2f} "
              f"({100 * t_sweep / t_int:.0f} % added to the scenario)", end="")
        if not sweep.clear:
            print(f"\nthe sweep is not clear: contact {sweep.contact}, unresolved {sweep.unresolved}")
            return 1
    print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
