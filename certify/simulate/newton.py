"""Where the Newton estimators of a scenario ended: evidence, never proof.

A ``newton`` line makes fast states z follow ε ż = −(∂h/∂z)⁻¹ h(x, z) (a
:class:`certify.dsl.model.NewtonBlock`). At the end of a scenario :func:`final` reports, per block,
the residual |h| and, when the fast states estimate slow states one-to-one (h vanishes identically at
z = x, as h = A(z) − A(x) does), the estimate error |z − x|.

While the plant moves the estimate lags a root by O(ε), so |h| alone does not say which root it is
following. :func:`final` therefore continues the estimator's own flow with the plant frozen at its final
state: along the Newton flow h(z(s)) = (1 − s)·h(z(0)), so z(1) is the root the estimate is heading for.
That root far from the plant's state is a wrong solution: for h = A(θ̂) − A(θ) of an arm, the other
inverse-kinematics branch.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import sympy

from certify.dsl.model import NewtonBlock, System
from certify.simulate import codegen, numeric

#: The continued flow reached a root when |h| (2-norm) is at most this there.
ROOT_TOL = 1e-9
#: A root is the plant's state when it is within this times max(1, |x|) of it.
ESTIMATE_RTOL = 1e-3
#: Runge–Kutta steps along s in [0, 1], then Newton steps to polish the root.
CONTINUATION_STEPS = 32
POLISH_STEPS = 4

Vector = Callable[[np.ndarray], np.ndarray]


def _functions(system: System, block: NewtonBlock, state: np.ndarray) -> tuple[Vector, Vector]:
    """h and ∂h/∂z as functions of z alone, every other state held at ``state``."""
    values = system.parameter_values()
    states = list(system.states)
    residual = sympy.Matrix([h.xreplace(values) for h in block.residual])
    h_fn = codegen.load(codegen.generate(states, residual))
    j_fn = codegen.load(codegen.generate(states, residual.jacobian(list(block.states))))
    where = [states.index(z) for z in block.states]
    m = len(where)

    def full(z: np.ndarray) -> np.ndarray:
        point = state.copy()
        point[where] = z
        return point

    return (lambda z: np.asarray(h_fn(*full(z)), dtype=float).reshape(m),
            lambda z: np.asarray(j_fn(*full(z)), dtype=float).reshape(m, m))


def continued_root(h: Vector, jac: Vector, z0: np.ndarray) -> np.ndarray | None:
    """The root of ``h`` the Newton flow reaches from ``z0``: z(1) of dz/ds = −J(z)⁻¹ h(z0) (so that
    h(z(s)) = (1 − s) h(z0)), by classical Runge–Kutta steps, then polished by Newton's method.

    Returns ``None`` when J is singular on the way or no root within ``ROOT_TOL`` is reached.
    """
    h0 = h(z0)

    def velocity(_: float, z: np.ndarray) -> np.ndarray:
        return -np.linalg.solve(jac(z), h0)

    z, ds = np.asarray(z0, dtype=float).copy(), 1.0 / CONTINUATION_STEPS
    try:
        for k in range(CONTINUATION_STEPS):
            z = numeric.rk4_step(velocity, k * ds, z, ds)
        for _ in range(POLISH_STEPS):
            z = z - np.linalg.solve(jac(z), h(z))
    except np.linalg.LinAlgError:
        return None
    return z if np.all(np.isfinite(z)) and float(np.linalg.norm(h(z))) <= ROOT_TOL else None


def final(system: System, state: np.ndarray, t_end: float) -> list[dict[str, Any]]:
    """Per ``newton`` block of ``system``, where its estimate is at ``state`` (the scenario's end).

    Returns
    -------
    list of dict
        ``states`` (names), ``residual`` (|h|), ``estimates`` (names of the estimated slow states, or
        ``None``), ``estimate_error`` (|z − x|, or ``None``), ``root`` (the root the estimate is heading
        for, module docstring, or ``None``), ``root_error`` (|root − x|, or ``None``), ``outcome``
        (``"true root"``, ``"another root"``, ``"a root"`` when there is no x to compare with, or
        ``"no root"``) and ``note``, one sentence.
    """
    index = {s: k for k, s in enumerate(system.states)}
    out = []
    for block in system.newton:
        h, jac = _functions(system, block, state)
        z = state[[index[s] for s in block.states]]
        residual = float(np.linalg.norm(h(z)))
        root = continued_root(h, jac, z)
        x = None if block.estimates is None else state[[index[s] for s in block.estimates]]
        error = None if x is None else float(np.linalg.norm(z - x))
        root_error = None if x is None or root is None else float(np.linalg.norm(root - x))
        names = ", ".join(s.name for s in block.states)
        now = f"At t = {t_end:.6g} the estimate {names} has |h| = {residual:.3g}"
        if error is not None:
            now += f" and estimate error |z − x| = {error:.3g}"
        if root is None:
            outcome, where = "no root", "continuing its Newton flow with the plant frozen reaches no root"
        elif root_error is None:
            outcome, where = "a root", "continuing its Newton flow with the plant frozen reaches a root of h"
        elif root_error <= ESTIMATE_RTOL * max(1.0, float(np.linalg.norm(x))):
            outcome, where = "true root", ("it is converging to the plant's state (the root its Newton "
                                           f"flow reaches with the plant frozen is {root_error:.1g} from it)")
        else:
            outcome, where = "another root", ("it is converging to another root of h, "
                                              f"{root_error:.3g} from the plant's state (where its Newton "
                                              "flow leads with the plant frozen): a wrong solution")
        out.append({"states": [s.name for s in block.states], "residual": residual,
                    "estimates": None if block.estimates is None else [s.name for s in block.estimates],
                    "estimate_error": error, "root": None if root is None else [float(v) for v in root],
                    "root_error": root_error, "outcome": outcome, "note": f"{now}; {where}"})
    return out
