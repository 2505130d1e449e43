"""The empirical critical ε of a singularly perturbed system from one start: evidence, never proof.

:func:`epsilon_sweep` integrates ẋ = f, ε ż = g from one initial state over a grid of ε (1, 2, 5 per
decade) and classifies each run: ``converged`` (reached the horizon within ``CONVERGE_RTOL`` of a
declared equilibrium, relative to the start's distance from it), ``singular`` (a denominator of the
right-hand side reached 0: :func:`certify.simulate.numeric.integrate`), ``stopped`` (blow-up or solver
failure) or ``not converged``; a run that did not converge says what was observed (still approaching at
the horizon, at what rate, or not approaching). The empirical critical ε is the largest grid value up to
which every run converged. It says what these runs did, nothing about ε between grid points or from
other starts; a run that did not converge by a finite horizon is not a counterexample to anything.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import sympy

from certify.dsl.model import System
from certify.simulate import codegen, numeric

#: The ε grid: 1, 2, 5 per decade, from 1e-3 to 10.
GRID = tuple(m * sympy.Rational(10) ** k for k in range(-3, 2) for m in (1, 2, 5) if m * 10.0 ** k <= 10)
#: A run converged if it ends within this fraction of its start's distance from an equilibrium.
CONVERGE_RTOL = 1e-3


def _outcome(run: numeric.Integration, equilibria: list[np.ndarray], x0: np.ndarray) -> tuple[str, str]:
    """``converged``, ``singular``, ``stopped`` or ``not converged`` (module docstring), and for a run that
    reached the horizon without converging, what it did there (else ``""``)."""
    if run.singular:
        return "singular", ""
    if run.note:
        return "stopped", ""
    end = run.X[:, -1]
    ratio = min(float(np.linalg.norm(end - xs)) / max(float(np.linalg.norm(x0 - xs)), 1e-12)
                for xs in equilibria)
    if ratio <= CONVERGE_RTOL:
        return "converged", ""
    if ratio >= 1:
        return "not converged", (f"not closer to an equilibrium at the horizon t = {run.t_end:.3g} than at "
                                 f"the start ({ratio:.3g} times the start's distance)")
    rate = -math.log(ratio) / run.t_end
    return "not converged", (f"still approaching an equilibrium at the horizon t = {run.t_end:.3g}: its "
                             f"distance fell to {ratio:.2g} of the start's, about e^(−{rate:.2g}·t), a slow "
                             f"mode that would need t ≈ {math.log(1 / CONVERGE_RTOL) / rate:.3g}")


def epsilon_sweep(system: System, x0: np.ndarray, horizon: float, inputs: dict[str, sympy.Expr],
                  grid: tuple[sympy.Expr, ...] = GRID) -> dict[str, Any]:
    """Integrate ``system`` from ``x0`` for each ε of ``grid`` (increasing) and find the critical ε.

    Returns
    -------
    dict
        ``grid`` (floats), ``runs`` (``[{"epsilon", "outcome", "t_end", "stopped", "observed"}, ...]``),
        ``critical_epsilon`` (the largest ε up to which every run converged; ``None`` if the first did
        not), ``first_failure`` (the next ε of the grid and its outcome, ``None`` if all converged)
        and ``meaning`` (what the number is evidence of).
    """
    names = [s.name for s in system.states]
    equilibria = [np.array([float(v) for v in system.equilibrium_point(name)[0].values()])
                  for name in system.equilibria]
    runs = []
    for eps in grid:
        run = numeric.integrate(codegen.dynamics(system, inputs, eps), x0, horizon, points=2)
        outcome, observed = _outcome(run, equilibria, x0)
        runs.append({"epsilon": float(eps), "outcome": outcome, "t_end": run.t_end, "stopped": run.note,
                     "observed": observed})
    failed = next((k for k, r in enumerate(runs) if r["outcome"] != "converged"), None)
    good = runs if failed is None else runs[:failed]
    start = ", ".join(f"{n} = {v:.6g}" for n, v in zip(names, x0, strict=True))
    return {
        "start": start,
        "horizon": horizon,
        "grid": [float(e) for e in grid],
        "runs": runs,
        "critical_epsilon": good[-1]["epsilon"] if good else None,
        "first_failure": None if failed is None else {k: runs[failed][k] for k in ("epsilon", "outcome",
                                                                                     "stopped", "observed")},
        "meaning": (f"evidence, not proof: from {start}, every grid value of {system.perturbation} up to "
                    f"critical_epsilon converged to an equilibrium by t = {horizon:.6g} without hitting a "
                    "singular manifold; nothing is said between grid points or from other starts"),
    }
