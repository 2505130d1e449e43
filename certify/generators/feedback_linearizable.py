"""Feedback-linearizability certificates (``feedback_linearizable``): yes or no, decided with the kernel's
own exact brackets (:mod:`certify.kernel.involutive`), written as texts by :mod:`certify.generators.render`.

det G ≡ 0 gives *no* by rank. Otherwise a pair i < j ≤ n − 2 whose det[g, …, ad^(n−2) g, [ad^i g, ad^j g]]
is not identically 0 is a witness (*no*), at the first point (the equilibrium of ``at`` when rational,
then small rational points) where it and det G are proved non-zero; when every such determinant is ≡ 0
the answer is *yes*, at the first point where det G is non-zero, with a linearizing output h when one of
the declared outputs, a state, or a sum or difference of two states has relative degree n there.
"""

from __future__ import annotations

import itertools
from typing import Any

from flint import fmpq

from certify.dsl import CertificateRequest, System, to_kernel
from certify.generators.base import Generated, GenerationFailed, certificate_id
from certify.generators.closed_loop import request_error
from certify.generators.relative_degree import points as candidate_points
from certify.generators.relative_degree import value_at
from certify.generators.render import quotient_text
from certify.kernel import algebra, involutive
from certify.kernel import numbers as nb
from certify.kernel import schema as sc
from certify.kernel.algebra import Quo
from certify.kernel.errors import DomainError, FormatError, Undecidable
from certify.kernel.obligations import Outcome
from certify.kernel.statements import FEEDBACK_LINEARIZATION

CITATION = ("H. K. Khalil, Nonlinear Systems, 3rd ed., Theorem 13.2; A. Isidori, Nonlinear Control Systems, "
            "3rd ed., Theorem 4.2.3; seed 000, Theorem 5.7 (its condition 2 read as the involutivity of "
            "span{g, …, ad_f^(n−2) g}, not of all n fields)")


def _draft(request: CertificateRequest, point: dict[str, fmpq]) -> dict[str, Any]:
    return {"equilibrium": request.at, "linearizable": "yes", "point": {k: str(v) for k, v in point.items()},
            "determinant": "0", "output": None, "witness": None}


def _instance(canonical: sc.System, inst: dict[str, Any]) -> involutive.Instance:
    return involutive.instantiate({"instantiation": inst}, canonical, "certificate")


def _non_zero_at(st: involutive.Instance, qs: list[Quo], point: dict[str, fmpq]) -> bool:
    """Whether every q is proved non-zero at ``point``."""
    try:
        return all(nb.sign(value_at(st, q, point)) not in (0, None) for q in qs)
    except (DomainError, Undecidable):
        return False


def _zero(st: involutive.Instance, q: Quo, what: str) -> bool:
    z = st.algebra().zero(q)
    if z is None:
        raise GenerationFailed(f"cannot decide whether {what} is identically 0")
    return z


def _output(canonical: sc.System, system: System, inst: dict[str, Any]) -> str | None:
    """The first candidate h of relative degree n at the point, by the kernel's own ``output`` check."""
    x = [s.name for s in system.states]
    candidates: list[str] = [to_kernel(e) for _, e in system.outputs] + x + \
        [f"{a} {op} {b}" for a, b in itertools.combinations(x, 2) for op in "+-"]
    for h in candidates:
        try:
            involutive.CHECKS["output"](_instance(canonical, dict(inst, output=h)))
            return h
        except (Outcome, FormatError, Undecidable, DomainError):
            continue
    return None


def check_request(system: System, request: CertificateRequest) -> None:
    """Refuse, before any work, a request that cannot be answered as written (an InputError on its line)."""
    if len(system.inputs) != 1:
        raise request_error(request, "'feedback_linearizable' is about a system with exactly one input")
    if len(system.states) > involutive.MAX_STATES:
        raise request_error(request, f"'feedback_linearizable' checks at most {involutive.MAX_STATES} states")


def generate(system: System, request: CertificateRequest) -> Generated:
    """The ``feedback_linearizable`` certificate of a single-input control-affine system."""
    if system.fast:
        raise request_error(request, "'feedback_linearizable' is about an ordinary system")
    check_request(system, request)
    n = len(system.states)
    canonical = sc.read_system(system.canonical())
    points = candidate_points(system, request)
    try:
        st = _instance(canonical, _draft(request, points[0]))
        alg = st.algebra()
        det = algebra.det(alg, [st.ad(k) for k in range(n)])
        inst = _draft(request, points[0])
        if _zero(st, det, "det G"):
            inst.update(linearizable="no")
        else:
            witnesses = [((i, j), algebra.det(alg, [*st.span(), involutive.bracket(alg, st.ad(i), st.ad(j))]))
                         for i, j in itertools.combinations(range(n - 1), 2)]
            needed: list[tuple[tuple[int, int] | None, list[Quo]]] = [
                (ij, [det, w]) for ij, w in witnesses
                if not _zero(st, w, f"det[D_(n−1), [ad^{ij[0]} g, ad^{ij[1]} g]]")] or [(None, [det])]
            found = [(p, ij) for p in points for ij, qs in needed if _non_zero_at(st, qs, p)]
            if not found:
                raise GenerationFailed("det G (and the witness determinant) are not proved non-zero at any "
                                       "of the points tried")
            point, ij = found[0]
            inst.update(point={k: str(v) for k, v in point.items()}, determinant=quotient_text(alg, det))
            if ij is not None:
                i, j = ij
                texts = [quotient_text(alg, q) for q in involutive.bracket(alg, st.ad(i), st.ad(j))]
                inst.update(linearizable="no", witness={"i": i, "j": j, "bracket": texts})
            else:
                inst.update(output=_output(canonical, system, inst))
    except (FormatError, Undecidable, DomainError) as e:
        raise GenerationFailed(f"the brackets cannot be computed exactly: {e}") from None
    cert = {"id": certificate_id(request), "kind": "feedback_linearizable", "name": request.name,
            "theorem": {"name": FEEDBACK_LINEARIZATION, "citation": CITATION}, "instantiation": inst,
            "claims": {"linearizable": inst["linearizable"]},
            "obligations": [{"name": o, "method": "exact", "hint": {}} for o in involutive.ORDER]}
    return Generated(cert, {"points_tried": len(points)}, None)
