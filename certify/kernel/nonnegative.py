"""Polynomial nonnegativity (docs/formats.md, ``sos``): p ≥ 0 everywhere, or on a box, by exact sums of
squares.

The theorem: a sum of squares zᵀQz (Q ⪰ 0) is ≥ 0 at every point; on the box B = {loᵢ ≤ xᵢ ≤ hiᵢ} every
gᵢ = (xᵢ − loᵢ)(hiᵢ − xᵢ) is ≥ 0, so p = s₀ + Σᵢ σᵢ·gᵢ with s₀ and every σᵢ sums of squares is ≥ 0 on B
(the S-procedure; Putinar's certificate with the box's quadratic modules). p is a polynomial with rational
coefficients in the system's variables (names without dynamics, ``schema.System.variables``); the kernel
converts it itself, forms p − Σᵢ σᵢ·gᵢ, and compares it with zᵀQz coefficient by coefficient; every Gram
matrix is ⪰ 0 by exact LDLᵀ (``gram``). Nothing else is trusted.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

from flint import fmpq, fmpq_mpoly

from certify.kernel import gram
from certify.kernel import obligations as ob
from certify.kernel import schema as sc
from certify.kernel.algebra import MAX_DEGREE, Algebra
from certify.kernel.errors import FormatError
from certify.kernel.evaluate import evaluate, evaluate_parameters
from certify.kernel.obligations import reject
from certify.kernel.schema import System, join
from certify.kernel.statements import SOS, SOS_BOX, fill, number

KEYS = ("p", "region", "multipliers", "sos")
CLAIMS = ("p", "degree", "nonnegative", "region")
ORDER = ("polynomial", "multipliers", "sos")


@dataclass
class Instance:
    """One ``sos`` certificate: p over the variables, the region (``None`` for the whole space), one
    multiplier (basis, Gram) per bound of the region, in its order, and the Gram of p − Σ σᵢ·gᵢ."""

    system: System
    theorem: str
    d: dict[str, Any]
    cache: dict[Any, Any] = field(default_factory=dict)

    @cached_property
    def algebra(self) -> Algebra:
        return Algebra(self.system.variables, evaluate_parameters(self.system.parameters), [self.d["p"]])

    @ob.once
    def p(self) -> fmpq_mpoly:
        """p in the algebra: a polynomial with rational coefficients in the variables, else rejected."""
        alg = self.algebra
        num, den = alg.convert(self.d["p"])
        atoms = alg.uses(num, slice(0, 2 * alg.k)) or alg.uses(num, slice(-1, None))  # sin, cos or π
        if alg.dens or not den.is_one() or atoms:
            raise reject(f"p = {self.d['p_text']} is not a polynomial with rational coefficients in the "
                         "variables")
        return num

    @ob.once
    def bounds(self) -> list[tuple[int, fmpq, fmpq]]:
        """Each bound of the region as (index of its variable, lo, hi), exact rationals."""
        env, region, out = evaluate_parameters(self.system.parameters), self.d["region"], []
        for x, lo_expr, hi_expr in self.system.regions[region] if region is not None else ():
            lo, hi = evaluate(lo_expr, env), evaluate(hi_expr, env)
            if not isinstance(lo, fmpq) or not isinstance(hi, fmpq):
                raise reject(f"the bounds of {x} in region '{self.d['region']}' are not rational")
            out.append((self.system.variables.index(x), lo, hi))
        return out


def _polynomial(st: Instance) -> tuple[str, str]:
    degree, bounds = st.p().total_degree(), st.bounds()
    where = f" and the region's {len(bounds)} bounds are rational" if bounds else ""
    return "exact", f"p is a polynomial of degree {degree} with rational coefficients in the variables{where}"


def _multipliers(st: Instance) -> tuple[str, str]:
    for i, (_, q) in enumerate(st.d["multipliers"]):
        gram.psd(q, f"multipliers[{i}]")
    if not st.d["multipliers"]:
        return "exact", "no region: no multiplier (p itself must be a sum of squares)"
    return "exact", (f"each of the {len(st.d['multipliers'])} multipliers σᵢ = wᵀSᵢw has its Gram matrix ⪰ 0 "
                     "(exact LDLᵀ, zero-pivot rule)")


def _sos(st: Instance) -> tuple[str, str]:
    alg, target = st.algebra, st.p()
    for (j, lo, hi), sigma in zip(st.bounds(), st.d["multipliers"], strict=True):
        g = alg.times(alg.x(j) - alg.const(lo), alg.const(hi) - alg.x(j))
        target = target - alg.times(alg.gram(*sigma), g)
    what = "p − Σᵢ σᵢ·(xᵢ − loᵢ)(hiᵢ − xᵢ)" if st.d["multipliers"] else "p"
    return "exact", gram.sos(alg, "sos", target, st.d["sos"], what)


def _claims(st: Instance) -> dict[str, object]:
    return {"p": st.d["p_text"], "degree": st.p().total_degree(), "nonnegative": True,
            "region": st.d["region"]}


def _statement(st: Instance) -> tuple[str, str]:
    names = st.system.variables
    box = ", ".join(f"{names[j]} in [{number(lo)}, {number(hi)}]" for j, lo, hi in st.bounds())
    return fill("sos", st.theorem, {"variables": ", ".join(names), "p": st.d["p_text"], "n": str(len(names)),
                                    "region": str(st.d["region"]), "box": box})


def _region(x: object, path: str) -> str | None:
    return None if x is None else sc.string(x, path)


def instantiate(cert: Mapping[str, object], system: System, path: str, theorem: str,
                claims: dict[str, object]) -> Instance:
    ip = join(path, "instantiation")
    inst = sc.fields(cert["instantiation"], ip, KEYS)
    if not system.variables:
        raise FormatError("sos is about a polynomial in the system's variables, but it declares none")
    n, allowed = len(system.variables), [name for name, _ in system.parameters] + list(system.variables)
    region = _region(inst["region"], join(ip, "region"))
    if region is not None and region not in system.regions:
        raise FormatError(f"{join(ip, 'region')}: the system has no region '{region}'")
    if region is not None and not {x for x, _, _ in system.regions[region]} <= set(system.variables):
        raise FormatError(f"{join(ip, 'region')}: region '{region}' bounds a name that is not a variable")
    if theorem != (SOS if region is None else SOS_BOX):
        raise FormatError(f"{join(path, 'theorem.name')}: with region {sc.describe(region)} the theorem is "
                          f"'{SOS if region is None else SOS_BOX}'")
    mp, p_text = join(ip, "multipliers"), sc.string(inst["p"], join(ip, "p"))
    listed = sc.array(inst["multipliers"], mp, n, len(system.regions[region]) if region is not None else 0)
    multipliers = [gram.read(m, join(mp, i), n) for i, m in enumerate(listed)]
    return Instance(system, theorem, {
        "p": sc.expression(p_text, join(ip, "p"), allowed), "p_text": p_text, "region": region,
        "multipliers": multipliers, "sos": gram.read(inst["sos"], join(ip, "sos"), n)})


_CLAIMS = ob.Claims(_claims, {"p": sc.string, "degree": lambda raw, p: sc.integer(raw, p, 0, MAX_DEGREE),
                              "nonnegative": sc.boolean, "region": _region},
                    "the claims are the instantiation's p and region, p's degree, and p ≥ 0 (obligations)")
_CHECKS = {"polynomial": _polynomial, "multipliers": _multipliers, "sos": _sos}
KIND = ob.Kind((KEYS, CLAIMS, ORDER), instantiate, _CHECKS, _CLAIMS, _statement, theorem=True, variables=True)
