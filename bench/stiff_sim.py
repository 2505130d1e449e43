"""certify's stiff integration against a plain RK45 baseline, side by side, on Example 1 of seed 001.

Example 1 (systems/implicit_scalar.sys) is singularly perturbed: ẋ = f(x, u), ε u̇ = g(x, u), with a fast
Newton flow whose eigenvalue is about −1/ε. At ε = 1e-4, from (x, u) = (0.3, 0.8) over t ∈ [0, 10]:

- **certify**: ``certify.simulate.numeric.integrate``, the path every ``simulate`` scenario takes (LSODA
  with the analytic Jacobian, generated once per system, and the singular-manifold check at every step);
- **RK45**: scipy's explicit Runge–Kutta 4(5) on the same generated right-hand side, with the same rtol
  and atol, stepped until the horizon or a wall-time limit (``--limit``), whichever comes first.

Both are timed as the best of ``--repeats`` runs (code generation is done once before, and reported
apart). The script prints the wall times, right-hand-side (and Jacobian) evaluations, the final states
and their difference, and the ratio RK45 / certify. It exits 1 if the final states differ by more than
``AGREEMENT`` (relative to the horizon's state scale, see below) when both reached the horizon.

    .venv/bin/python bench/stiff_sim.py [--epsilon 1e-4] [--repeats 5] [--limit 120]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import sympy
from scipy.integrate import RK45

import certify
from certify.simulate import codegen, numeric

SYSTEM = Path(__file__).resolve().parents[1] / "systems" / "implicit_scalar.sys"
START = np.array([0.3, 0.8])
HORIZON = 10.0
#: The final states must agree within this many times ``ATOL + RTOL·|x(T)|`` (local tolerances; the global
#: error of either method is a modest multiple of them on this contracting system).
AGREEMENT = 100.0


def certify_run(dyn: codegen.Dynamics) -> tuple[np.ndarray, int, int, str]:
    """certify's scenario integration: final state, rhs and Jacobian evaluations, early-stop note."""
    run = numeric.integrate(dyn, START, HORIZON)
    return run.X[:, -1], run.nfev, run.njev, run.note


def rk45_run(dyn: codegen.Dynamics, limit: float) -> tuple[np.ndarray, int, float]:
    """RK45 on the same right-hand side and tolerances: final state, rhs evaluations, time reached."""
    rhs, _ = dyn.functions()
    solver = RK45(rhs, 0.0, START, HORIZON, rtol=numeric.RTOL, atol=numeric.ATOL)
    deadline = time.perf_counter() + limit
    while solver.status == "running" and time.perf_counter() < deadline:
        solver.step()
    if solver.status == "failed":
        raise SystemExit(f"RK45 failed at t = {solver.t:.6g}")
    return solver.y, solver.nfev, float(solver.t)


def best(fn, repeats: int) -> tuple[float, object]:
    """Best wall time of ``repeats`` calls of ``fn`` and the last result."""
    times, out = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - start)
    return min(times), out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--epsilon", type=str, default="1/10000", help="ε as an exact rational (default 1/10000)")
    ap.add_argument("--repeats", type=int, default=5, help="timed runs of each method (best is reported)")
    ap.add_argument("--limit", type=float, default=120.0, help="wall-time limit of one RK45 run, seconds")
    args = ap.parse_args(argv)
    epsilon = sympy.Rational(args.epsilon)

    system = certify.load(SYSTEM)
    start = time.perf_counter()
    dyn = codegen.dynamics(system, None, epsilon)
    numeric.integrate(dyn, START, 1e-9)  # compiles the generated code once (not timed below)
    setup = time.perf_counter() - start

    t_cert, (x_cert, nfev_cert, njev_cert, note) = best(lambda: certify_run(dyn), args.repeats)
    t_rk, (x_rk, nfev_rk, reached) = best(lambda: rk45_run(dyn, args.limit), args.repeats)

    print(f"Example 1 of seed 001 at eps = {float(epsilon):g}, from (x, u) = (0.3, 0.8) over t in "
          f"[0, {HORIZON:g}]; rtol = {numeric.RTOL:g}, atol = {numeric.ATOL:g}; best of {args.repeats}")
    print(f"code generation (once per system, not timed below): {setup:.3f} s\n")
    rows = [("method", "wall time", "rhs evals", "jac evals", "t reached", "x(T)", "u(T)"),
            ("certify (LSODA + analytic Jacobian)", f"{t_cert:.4f} s", str(nfev_cert), str(njev_cert),
             f"{HORIZON:g}" if not note else note, f"{x_cert[0]:.9e}", f"{x_cert[1]:.9e}"),
            ("scipy RK45", f"{t_rk:.4f} s", str(nfev_rk), "0", f"{reached:.6g}", f"{x_rk[0]:.9e}",
             f"{x_rk[1]:.9e}")]
    widths = [max(len(r[k]) for r in rows) for k in range(len(rows[0]))]
    for r in rows:
        print("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)))
    print(f"\nratio RK45 / certify: wall time {t_rk / t_cert:.0f}x, "
          f"rhs evaluations {nfev_rk / nfev_cert:.0f}x")
    if reached < HORIZON:
        print(f"RK45 stopped at its time limit of {args.limit:g} s at t = {reached:.6g} < {HORIZON:g}: "
              "the ratio is a lower bound and the final states are not comparable")
        return 0
    if note:
        print(f"certify stopped early: {note}")
        return 1
    diff = np.abs(x_cert - x_rk)
    bound = AGREEMENT * (numeric.ATOL + numeric.RTOL * np.abs(x_rk))
    print(f"|difference of the final states|: {diff[0]:.3e} (x), {diff[1]:.3e} (u); allowed "
          f"{bound[0]:.1e}, {bound[1]:.1e} ({AGREEMENT:g} x (atol + rtol |x(T)|))")
    if np.any(diff > bound):
        print("the two methods DISAGREE beyond the tolerance")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
