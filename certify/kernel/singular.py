"""Linear singular-perturbation certificates (docs/formats.md, ``singular_perturbation``).

Slow states x, fast states z: ẋ = f(x, z), ε ż = g(x, z), inputs replaced by their feedback laws. At x*
the kernel recomputes the Jacobian (blocks A11 = ∂f/∂x, A12 = ∂f/∂z, A21 = ∂g/∂x, A22 = ∂g/∂z) and
checks, exactly: A22 invertible, A22 and A0 = A11 − A12·A22⁻¹·A21 Hurwitz, and an enclosure [a, b] of
ε* = sup{ē : A(ε) = [[A11, A12], [A21/ε, A22/ε]] is Hurwitz for every ε in (0, ē)}. With m fast states,
ε^m·det(sI − A(ε)) = det([[sI − A11, −A12], [−A21, εsI − A22]]) has leading coefficient ε^m > 0, so A(ε)
is Hurwitz iff its Hurwitz determinants Δ₁(ε), …, Δ_N(ε), polynomials in ε, are all > 0.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property

from flint import fmpq, fmpq_mat, fmpq_poly

from certify.kernel import obligations as ob
from certify.kernel import roots
from certify.kernel import schema as sc
from certify.kernel.closedloop import ClosedLoop, check_equilibrium, closed_loop, time_scales
from certify.kernel.errors import FormatError
from certify.kernel.linalg import charge_elimination, charge_product, matrices
from certify.kernel.obligations import reject, undecided
from certify.kernel.schema import System, join
from certify.kernel.statements import SINGULAR, equilibrium, fill, number

KEYS = ("equilibrium", "A11", "A12", "A21", "A22", "eps_star")
ORDER = ("equilibrium", "linearization", "A22_invertible", "A22_hurwitz", "reduced_hurwitz", "eps_star")


def hurwitz_conditions(j: fmpq_mat, fast: Sequence[bool]) -> list[fmpq_poly]:
    """Δ₁(ε), …, Δ_N(ε) of ε^m·det(sI − A(ε)), A(ε) the Jacobian ``j`` with its ``fast`` rows divided by ε,
    each divided by its largest power of ε (which keeps its sign on ε > 0); of degree ≤ N·m in ε, each is
    interpolated exactly from its values at ε = 1, …, N·m + 1 (the Hurwitz determinants there)."""
    n, m = j.nrows(), sum(fast)
    samples = []
    for e in range(1, n * m + 2):
        eps = fmpq(e)
        a = fmpq_mat(n, n, [j[r, c] / eps if fast[r] else j[r, c] for r in range(n) for c in range(n)])
        charge_elimination(a)
        coeffs = [c * eps**m for c in a.charpoly().coeffs()[::-1]]
        samples.append((eps, roots.hurwitz_determinants(coeffs)))
    return [roots.positive_part(roots.interpolate([(e, d[k]) for e, d in samples])) for k in range(n)]


@dataclass(frozen=True)
class Instance:
    """One certificate: the closed loop at x* (shared with the Lyapunov kinds), the fast states, the rows and
    columns of A11 … A22 in the Jacobian, the certificate's blocks and its bracket of ε* (``None``: +∞)."""

    c: ClosedLoop
    fast: list[int]
    parts: dict[str, tuple[list[int], list[int]]]
    blocks: dict[str, list[list[sc.Number]]]
    bracket: tuple[fmpq, fmpq, str] | None

    @cached_property
    def exact(self) -> dict[str, fmpq_mat]:
        """The kernel's J, A11, A12, A21, A22 as rational matrices (inconclusive when irrational)."""
        j = matrices(self.c.jacobian)[0]
        if not isinstance(j, fmpq_mat):
            raise undecided("needs a rational linearization, but the Jacobian at x* has irrational entries")
        return {"J": j, **{label: fmpq_mat(len(rows), len(cols), [j[r, c] for r in rows for c in cols])
                           for label, (rows, cols) in self.parts.items()}}


def _linearization(st: Instance) -> tuple[str, str]:
    jac, methods = st.c.jacobian, []
    for label, (rows, cols) in st.parts.items():
        methods.append(ob.compare(label, [[jac[r][c] for c in cols] for r in rows], st.blocks[label]))
    return ("exact" if set(methods) == {"exact"} else "rigorous"), (
        "∂f/∂x, ∂f/∂z, ∂g/∂x, ∂g/∂z of the closed loop at x*, recomputed by forward-mode differentiation, "
        "match A11, A12, A21, A22 (exact entries equal; interval entries contain the kernel's enclosure)")


def _a22_invertible(st: Instance) -> tuple[str, str]:
    a22 = st.exact["A22"]
    charge_elimination(a22)
    det = a22.det()
    if det == 0:
        raise reject("det A22 = 0: the boundary layer has no isolated root z = h(x)")
    return "exact", f"det A22 = {number(det)} ≠ 0 (exact)"


def _hurwitz(label: str, m: fmpq_mat) -> tuple[str, str]:
    charge_elimination(m)
    p = m.charpoly()
    failure = roots.hurwitz_failure(p)
    if failure is not None:
        raise reject(f"{label} is not Hurwitz: its characteristic polynomial {p.str(var='s')} has the "
                     f"Hurwitz determinant Δ_{failure[0]} = {number(failure[1])} ≤ 0")
    return "exact", (f"the characteristic polynomial {p.str(var='s')} of {label} has every Hurwitz "
                     "determinant > 0 (exact Routh–Hurwitz), so every eigenvalue has Re λ < 0")


def _reduced_hurwitz(st: Instance) -> tuple[str, str]:
    e, a22 = st.exact, st.exact["A22"]
    charge_elimination(a22)
    if a22.det() == 0:
        raise undecided("not checked: A22 is singular, so A0 is undefined", "exact")
    charge_product(e["A12"], a22)
    return _hurwitz("A0 = A11 − A12·A22⁻¹·A21", e["A11"] - e["A12"] * a22.inv() * e["A21"])


def _eps_star(st: Instance) -> tuple[str, str]:
    j = st.exact["J"]
    conditions = hurwitz_conditions(j, [i in st.fast for i in range(j.nrows())])
    for k, c in enumerate(conditions, 1):
        if c.is_zero():
            raise reject(f"Δ_{k}(ε) ≡ 0: the linearization is Hurwitz for no ε")
    upper = None if st.bracket is None else st.bracket[0]
    for k, c in enumerate(conditions, 1):
        found, at = roots.count_roots(c, fmpq(0), upper), upper if upper is not None else fmpq(1)
        if found or not c(at) > 0:
            where = f"(0, {upper}]" if upper is not None else "(0, ∞)"
            raise reject(f"Δ_{k}(ε) = {c.str(var='ε')} has {found} root(s) in {where} and the value "
                         f"{number(c(at))} at ε = {at}, so it is not > 0 on all of {where}")
    if st.bracket is None:
        return "exact", (f"none of Δ_1 … Δ_{len(conditions)} has a root in (0, ∞) (Sturm) and each is > 0 at "
                         "ε = 1: the linearization is Hurwitz for every ε > 0, ε* = +∞")
    a, b, name = st.bracket
    d = {f"Delta_{k}": c for k, c in enumerate(conditions, 1)}.get(name)
    if d is None:
        raise reject(f"the failing condition must be one of Delta_1 … Delta_{len(conditions)}, not '{name}'")
    if d(b) > 0:
        raise reject(f"{name}(ε) = {d.str(var='ε')} is {number(d(b))} > 0 at ε = {b}, so it does not show "
                     "the linearization unstable there")
    return "exact", (f"Δ_1 … Δ_{len(conditions)} have no root in (0, {a}] (Sturm) and are > 0 at ε = {a}: "
                     f"the linearization is Hurwitz for every ε in (0, {a}]; {name}({b}) = {number(d(b))} "
                     f"≤ 0, so it is not Hurwitz at ε = {b}: {a} ≤ ε* ≤ {b}")


_CHECKS: dict[str, Callable[[Instance], tuple[str, str]]] = {
    "equilibrium": lambda st: check_equilibrium(st.c), "linearization": _linearization,
    "A22_invertible": _a22_invertible, "A22_hurwitz": lambda st: _hurwitz("A22", st.exact["A22"]),
    "reduced_hurwitz": _reduced_hurwitz, "eps_star": _eps_star}


_CLAIMS = ob.Claims(lambda st: {"eps_star": None if st.bracket is None else st.bracket[:2]},
                     {"eps_star": lambda x, p: None if x == "inf" else sc.pair(x, p)},
                     "the claim eps_star is the bracket that the eps_star obligation checks",
                     {"eps_star": "claims.eps_star: claimed {raw!r}, but the instantiation's bracket is "
                                  "{mine}"}, lambda v: "inf" if v is None else str(v))


def _bracket(x: object, path: str) -> tuple[fmpq, fmpq, str] | None:
    if x is None:
        return None
    d = sc.fields(x, path, ("interval", "condition"))
    lo, hi = sc.pair(d["interval"], join(path, "interval"))
    if not 0 < lo < hi:
        raise FormatError(f"{join(path, 'interval')}: expected 0 < a < b, found [{lo}, {hi}]")
    return lo, hi, sc.string(d["condition"], join(path, "condition"))


def _statement(st: Instance) -> tuple[str, str]:
    system, eq = st.c.system, st.c.d["equilibrium"]
    fast = ", ".join(system.states[i] for i in st.fast)
    values = {**equilibrium(system, eq), "fast": f"{system.perturbation}·der {fast} = g",
              "stability": "locally exponentially stable" if eq is not None else
              "globally exponentially stable (the system is linear as written)"}
    if st.bracket is None:
        values.update(range="every ε > 0", bound=": ε* = +∞")
    else:
        a, b, name = st.bracket
        values.update(range=f"every ε in (0, {number(a)}]", bound=f"; it is not Hurwitz at ε = {number(b)} "
                      f"({name.replace('Delta_', 'Δ_')} ≤ 0 there): ε* ∈ [{number(a)}, {number(b)}]")
    return fill("singular_perturbation", SINGULAR, values)


def instantiate(cert: Mapping[str, object], system: System, path: str) -> Instance:
    inst = sc.fields(cert["instantiation"], join(path, "instantiation"), KEYS)
    slow, fast = time_scales(system, "singular_perturbation")
    ip = join(path, "instantiation")
    eq = None if inst["equilibrium"] is None else sc.string(inst["equilibrium"], join(ip, "equilibrium"))
    c = ClosedLoop("singular_perturbation", system, eq is None, {"equilibrium": eq}, closed_loop(system))
    sizes = {"A11": (slow, slow), "A12": (slow, fast), "A21": (fast, slow), "A22": (fast, fast)}
    blocks = {k: sc.matrix(inst[k], join(ip, k), len(r), len(cl)) for k, (r, cl) in sizes.items()}
    return Instance(c, fast, sizes, blocks, _bracket(inst["eps_star"], join(ip, "eps_star")))


KIND = ob.Kind((KEYS, ("eps_star",), ORDER), instantiate, _CHECKS, _CLAIMS, _statement)
