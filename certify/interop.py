"""python-control interoperability: a ``StateSpace`` as a certify system, and a system's linearization as a
``StateSpace`` (python-control is optional: ``pip install control``; it is imported only here). A
discrete-time ``StateSpace`` (``dt > 0``, or ``dt = True``: a sampling time left unspecified) is a system of
``next`` lines, and a discrete-time system's linearization a discrete-time ``StateSpace``.

>>> import control, certify
>>> plant = control.ss([[0, 1], [-2, -3]], [[0], [1]], [[1, 0]], [[0]])
>>> result = certify.check(certify.from_control(plant), samples=0)
>>> [(c.id, c.verdict, c.claims["rank"]) for c in result.certificates]
[('kalman', 'verified', 2), ('observability', 'verified', 2)]
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from fractions import Fraction
from typing import Any

from certify.dsl import System, parse

__all__ = ["from_control", "system_text", "to_control"]

#: The kinds asked for by default: what a StateSpace without a feedback gain can be asked.
DEFAULT_KINDS = ("kalman", "observability")
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def _exact(x: Any, what: str) -> Fraction:
    """A matrix entry as the shortest decimal that rounds to the same double (0.1 is 1/10, not its binary
    expansion): the number the user most likely typed."""
    value = complex(x)
    if value.imag != 0:
        raise ValueError(f"{what} = {value} is complex: certify's systems are real")
    return Fraction(repr(float(value.real)))


def _rows(matrix: Any, what: str) -> list[list[Fraction]]:
    return [[_exact(x, f"{what}[{i}][{j}]") for j, x in enumerate(row)]
            for i, row in enumerate(matrix.tolist())]


def _names(labels: Sequence[str], prefix: str, count: int) -> list[str]:
    """python-control's labels where they are identifiers (not ``x[0]``), else ``x0``, ``x1``, …"""
    names = [str(s) for s in labels][:count]
    if len(names) == count and all(_NAME.match(s) for s in names) and len(set(names)) == count:
        return names
    return [f"{prefix}{i}" for i in range(count)]


def _linear(coefficients: list[Fraction], names: list[str]) -> str:
    terms = [f"({c})*{name}" for c, name in zip(coefficients, names, strict=True) if c != 0]
    return " + ".join(terms) or "0"


def system_text(plant: Any, name: str = "plant", gain: Any = None,
                certificates: Sequence[str] | None = None) -> str:
    """The system file (docs/dsl.md) of a python-control ``StateSpace``.

    Parameters
    ----------
    plant : control.StateSpace
        ẋ = Ax + Bu, y = Cx + Du with ``dt = 0`` (continuous time), or x⁺ = Ax + Bu with ``dt > 0`` or
        ``dt = True`` (discrete time: ``next`` lines; the sampling time is a comment of the file, since
        the certificates do not depend on it).
    name : str
        The system's name.
    gain : array_like, optional
        K of a state feedback u = −Kx (m × n), e.g. from ``control.lqr``: the Lyapunov kinds are about
        that closed loop.
    certificates : sequence of str, optional
        The kinds to ask for; by default ``kalman`` (with inputs) and ``observability`` (with outputs),
        and ``lyapunov_lmi`` as well when a gain is given.

    Raises
    ------
    ValueError
        For complex entries, or a gain of the wrong shape.
    """
    import numpy as np

    discrete = plant.dt not in (0, None)
    if not _NAME.match(name):
        raise ValueError(f"system name {name!r} is not an identifier")
    a, b, c, d = (_rows(np.atleast_2d(np.asarray(m)), w) for m, w in
                  ((plant.A, "A"), (plant.B, "B"), (plant.C, "C"), (plant.D, "D")))
    n, m, p = plant.nstates, plant.ninputs, plant.noutputs
    xs, us = _names(plant.state_labels, "x", n), _names(plant.input_labels, "u", m)
    lines = [f"# from python-control: {n} states, {m} inputs, {p} outputs (entries read as the shortest "
             "decimal of each double)", f"system {name}", f"state {', '.join(xs)}"]
    if discrete:
        lines.insert(1, "# discrete time, sampling time " + ("unspecified" if plant.dt is True else
                                                             repr(float(plant.dt))))
    lines += [f"input {', '.join(us)}"] if m else []
    word = "next" if discrete else "der"
    lines += [f"{word} {x} = " + _linear(a[i] + (b[i] if m else []), xs + us) for i, x in enumerate(xs)]
    if p:
        ys = [_linear(c[i] + (d[i] if m else []), xs + us) for i in range(p)]
        lines.append(f"output y = [{', '.join(ys)}]")
    if gain is not None:
        k = _rows(np.atleast_2d(np.asarray(gain, dtype=float)), "K")
        if len(k) != m or any(len(row) != n for row in k):
            raise ValueError(f"the gain must be {m} × {n} (u = −Kx), not {len(k)} × {len(k[0]) if k else 0}")
        lines += [f"feedback {u} = -({_linear(k[j], xs)})" for j, u in enumerate(us)]
    lines.append("equilibrium origin: " + ", ".join(f"{v} = 0" for v in xs + us))
    if certificates is None:
        certificates = [kind for kind, present in (("kalman", m), ("observability", p),
                                                    ("lyapunov_lmi", gain is not None)) if present]
    lines += [f"certificate {kind}" for kind in certificates]
    return "\n".join(lines) + "\n"


def from_control(plant: Any, name: str = "plant", gain: Any = None,
                 certificates: Sequence[str] | None = None) -> System:
    """A python-control ``StateSpace`` (continuous or discrete time) as a certify system, for
    :func:`certify.check`.

    The parameters are :func:`system_text`'s; the system is that text, parsed by certify's grammar (its
    file name is ``<from_control NAME>``).
    """
    return parse(system_text(plant, name, gain, certificates), f"<from_control {name}>")


def to_control(system: System, at: str | None = None, dt: float | bool = True) -> Any:
    """The linearization of ``system`` at the equilibrium ``at`` (the origin when None) as a python-control
    ``StateSpace``: A = ∂f/∂x, B = ∂f/∂u, C = ∂h/∂x, D = ∂h/∂u of the declared outputs (C is 0 × n without
    them), in floats; the system's state, input and output names become its labels. A discrete-time system
    (``next`` lines) gives a discrete-time ``StateSpace`` with sampling time ``dt`` (``True``: unspecified,
    python-control's convention); ``dt`` is ignored for a continuous-time system."""
    import control
    import numpy as np
    import sympy

    from certify.generators.kalman import jacobian_at, linearization

    a, b = linearization(system, at)
    h = sympy.Matrix([e for _, e in system.outputs]) if system.outputs else sympy.zeros(0, 1)
    c, d = (jacobian_at(h, list(v), system, at) for v in (system.states, system.inputs))

    def floats(m: sympy.Matrix) -> Any:
        return np.array(m.evalf(), dtype=float).reshape(m.rows, m.cols)

    return control.ss(floats(a), floats(b), floats(c), floats(d), *([dt] if system.discrete else []),
                      states=[s.name for s in system.states], inputs=[u.name for u in system.inputs] or None,
                      outputs=[name for name, _ in system.outputs] or None)
