"""The closed loop f_cl at x*, shared by every kind about a feedback system: f_cl itself, the equilibrium
obligation f_cl(x*) = 0, its Jacobian, the refusal of a singularly perturbed system by an ordinary kind, and
the exact identity check every algebraic obligation uses."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property, partial
from typing import Any

from certify.kernel.algebra import Algebra, Quo
from certify.kernel.equilibrium import at_rest, exactly, point
from certify.kernel.errors import FormatError
from certify.kernel.evaluate import jacobian_at
from certify.kernel.expr import Expr, Num, substitute
from certify.kernel.numbers import Value, show
from certify.kernel.obligations import reject, undecided
from certify.kernel.schema import System


def singular_refusal(kind: str, fast: Sequence[str], perturbation: str | None) -> str:
    """Why a kind about ẋ = f(x, u) (Kalman, the Lyapunov kinds) says nothing about a singularly perturbed
    system ẋ = f(x, z), ε ż = g(x, z), whose fast states' dynamics are g, not ż."""
    return (f"the system is singularly perturbed ({perturbation}·der {', '.join(fast)} = g): {kind} is about "
            "ẋ = f(x, u); use the singular_perturbation kinds")


def require_ordinary(system: System, kind: str) -> None:
    """Raise FormatError (a schema rejection) when ``system`` has fast states (see ``singular_refusal``)."""
    if system.fast:
        raise FormatError(singular_refusal(kind, system.fast, system.perturbation))


def time_scales(system: System, kind: str) -> tuple[list[int], list[int]]:
    """The indices of the slow and of the fast states of a singularly perturbed system (FormatError unless it
    has both): what the singular_perturbation kinds read first."""
    slow = [i for i, x in enumerate(system.states) if x not in system.fast]
    fast = [i for i, x in enumerate(system.states) if x in system.fast]
    if not fast or not slow:
        raise FormatError(f"{kind} needs slow states and fast states (declared 'fast')")
    return slow, fast


def closed_loop(system: System) -> tuple[Expr, ...]:
    """f_cl: the dynamics with every input that has a feedback law replaced by it."""
    sizes: dict[str, int] = {}
    return tuple(substitute(f, dict(system.feedback), sizes) for f in system.dynamics)


@dataclass
class ClosedLoop:
    """One certificate about the closed loop f_cl at x* (the Lyapunov kinds, and singular_perturbation):
    its parsed instantiation and what the obligations compute once."""

    kind: str
    system: System
    linear: bool  # f_cl must be (syntactically) affine: the claim is about the system itself
    d: dict[str, Any]
    f: tuple[Expr, ...] = ()
    cache: dict[str, Any] = field(default_factory=dict)
    theorem: str = ""  # the theorem's name, and the instantiation as written: what the statement quotes
    texts: Mapping[str, object] = field(default_factory=dict)

    @property
    def n(self) -> int:
        return len(self.system.states)

    @cached_property
    def _point(self) -> dict[str, Value]:
        return point(self.system, self.d["equilibrium"])

    def env(self) -> dict[str, Value]:
        """Parameters, and the states (and inputs) at x*."""
        return dict(self._point)

    def params(self) -> dict[str, Value]:
        env = self.env()
        return {name: env[name] for name, _ in self.system.parameters}

    def xstar(self) -> list[Value]:
        env = self.env()
        return [env[x] for x in self.system.states]

    def substituted(self, x: Expr) -> Expr:
        """``x`` with w = x_w − x*_w = 0 for the states of ``decrease``."""
        eq = self.d["equilibrium"]
        values = self.system.equilibria[eq][0] if eq is not None else (Num(0),) * self.n
        return substitute(x, {s: values[self.system.states.index(s)] for s in self.d["decrease"][0]},
                          self.cache.setdefault("sizes", {}))

    @cached_property
    def algebra(self) -> Algebra:
        """The exact algebra of f_cl and the instantiation's expressions."""
        params = self.params()  # first: an unknown equilibrium is a FormatError there
        exprs = list(self.f) + [e for k in ("V", "Vdot") if k in self.d for e in [self.d[k]]]
        exprs += [e for row in self.d.get("V_form", []) for e in row] + list(self.d.get("S_atoms", []))
        if "invariance" in self.d:
            exprs += [self.substituted(e) for row in self.d["invariance"][0] for e in row]
            exprs += [self.substituted(f) for f, x in zip(self.f, self.system.states, strict=True)
                      if x in self.d["decrease"][0]]
        return Algebra(self.system.states, params, exprs)

    def shift(self, x: str) -> Quo:
        """x − x* of one state, in the algebra."""
        alg, j = self.algebra, self.system.states.index(x)
        return alg.q(alg.x(j) - alg.const(self.xstar()[j]))

    def quadratic(self, states: Sequence[str], m: Callable[[int, int], Quo]) -> Quo:
        """Σ m(i, j)·wᵢ·wⱼ with w = x − x* over ``states``."""
        alg, w = self.algebra, [self.shift(s) for s in states]
        return alg.sum(alg.mul(m(i, j), alg.mul(wi, wj)) for i, wi in enumerate(w) for j, wj in enumerate(w))

    @cached_property
    def jacobian(self) -> list[list[Value]]:
        """∂f_cl/∂x at x* (forward mode), a ball made exact where its atoms cancel (:func:`exactly`)."""
        def derivative(i: int, j: int) -> Quo:
            return self.algebra.derivative(self.algebra.convert(self.f[i]), j)
        return [[exactly(self.algebra, self.xstar(), v, partial(derivative, i, j)) for j, v in enumerate(row)]
                for i, row in enumerate(jacobian_at(self.f, self.env(), self.system.states))]


def identity(alg: Algebra, residual: Quo, what: str) -> None:
    """Raise unless ``residual`` ≡ 0 in the exact algebra; ``what`` names the identity."""
    z = alg.zero(residual)
    if z is not True:
        nf = alg.nf(residual[0])
        method = "rigorous" if alg.uses(nf, slice(0, 2 * alg.k)) else "exact"  # a witness point decided
        raise undecided(f"{what}: the residual's normal form {alg.show(nf)} is not 0, but no witness point "
                        "proves it non-zero", "exact") if z is None else \
            reject(f"{what} fails: the residual is {alg.show(nf)}", method)


def check_equilibrium(c: ClosedLoop) -> tuple[str, str]:
    """The ``equilibrium`` obligation of a closed-loop kind: every input has a law and f_cl(x*) = 0 (a fixed
    point f_cl(x*) = x* of a discrete-time system)."""
    s = c.system
    missing = [u for u in s.inputs if u not in s.feedback]
    if missing:
        raise reject(f"input(s) {missing} have no feedback law, so there is no closed loop")
    eq, xs = c.d["equilibrium"], c.xstar()
    where = "the origin" if eq is None else f"equilibrium '{eq}'"
    method, _ = at_rest(s, eq, c.f, [f"f_cl,{x}" for x in s.states], s.states if c.linear else ())
    at = ", ".join(f"{x} = {show(v)}" for x, v in zip(s.states, xs, strict=True))
    star = "x*" if s.discrete else "0"
    linear = (f"; f_cl is affine, so f_cl(x) = {'x* + ' if s.discrete else ''}A(x − x*) exactly: the claim "
              "is about the closed loop itself")
    return method, f"f_cl(x*) = {star} at {where} ({at})" + (linear if c.linear else "")
