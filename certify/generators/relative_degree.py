"""Relative-degree certificates (``relative_degree``): the orders r_i, the generic rank of the decoupling
matrix and, when it is square and regular, its determinant, found with the kernel's own exact Lie
derivatives (:mod:`certify.kernel.lie`), the determinant written by :mod:`certify.generators.render`.

r_i is the first k + 1 at which some L_{g_j}L_{f0}^k h_i is not identically 0; the rank ρ is the largest
rank of the decoupling matrix at a few rational points (the equilibrium of ``at`` first), and every
(ρ+1)×(ρ+1) minor must be identically 0 (else ρ grows); the point kept is the first where a ρ×ρ minor is
proved non-zero.
"""

from __future__ import annotations

import random
from typing import Any

import sympy
from flint import fmpq

from certify.dsl import CertificateRequest, System, to_kernel
from certify.generators.base import Generated, GenerationFailed, certificate_id
from certify.generators.closed_loop import request_error
from certify.generators.exact import rational_string
from certify.generators.render import quotient_text
from certify.kernel import controlaffine, lie
from certify.kernel import numbers as nb
from certify.kernel import schema as sc
from certify.kernel.algebra import Quo, det, minors, submatrix
from certify.kernel.errors import DomainError, FormatError, Undecidable
from certify.kernel.statements import RELATIVE_DEGREE

CITATION = ("A. Isidori, Nonlinear Control Systems, 3rd ed., §5.1 (vector relative degree, the decoupling "
            "matrix); seed 000 §5 and seed 002 (3.35): y^(r) = L_f^r h + L_g L_f^(r−1) h·u")
POINTS = 6


def outputs(system: System, request: CertificateRequest) -> list[sympy.Expr]:
    value = request.options.get("outputs")
    if value is None:
        if not system.outputs:
            raise request_error(request, f"'{request.kind}' needs outputs: declare 'output y = ...' or give "
                                         "outputs = [...]")
        return [e for _, e in system.outputs]
    if isinstance(value, sympy.MatrixBase):
        return list(value)
    if isinstance(value, str):
        raise request_error(request, "option outputs must be an expression or a vector [h1, h2, ...]")
    return [sympy.sympify(value)]


def points(system: System, request: CertificateRequest) -> list[dict[str, fmpq]]:
    """The equilibrium of ``at`` (when given), then rational points with small non-zero coordinates."""
    out = []
    if request.at is not None:
        eq = system.equilibria[request.at]
        values = system.parameter_values()
        point = {x.name: sympy.nsimplify(sympy.sympify(eq.state[x.name]).xreplace(values))
                 for x in system.states}
        if all(v.is_Rational for v in point.values()):
            out.append({k: fmpq(int(v.p), int(v.q)) for k, v in point.items()})
    rng = random.Random(0)
    for _ in range(POINTS):
        out.append({x.name: fmpq(rng.randint(1, 9), rng.choice((3, 5, 7))) for x in system.states})
    return out


def _draft(outputs: list[str], r: list[int], point: dict[str, fmpq], rank: int) -> dict[str, Any]:
    return {"outputs": outputs, "relative_degree": r, "point": {k: str(v) for k, v in point.items()},
            "rank": rank, "determinant": None}


def orders(st: controlaffine.Instance) -> list[int]:
    """Each output's relative degree: the first k + 1 at which some L_{g_j}L_{f0}^k h_i is not ≡ 0."""
    alg, n, m, r = st.algebra(), st.n, len(st.system.inputs), []
    for i in range(len(st.d["outputs"])):
        k = 0
        while all(alg.zero(st.lie_g(i, j, k)) is True for j in range(m)):
            k += 1
            if k >= n:
                raise GenerationFailed(f"output {i + 1} has no relative degree: L_g L_f0^k h ≡ 0 for k < {n}")
        r.append(k + 1)
    return r


def output_instance(canonical: sc.System, texts: list[str], r: list[int], point: dict[str, fmpq],
                    variables: tuple[str, ...] = ()) -> controlaffine.Instance:
    """The kernel's Lie-derivative instance of the outputs ``texts`` (no rank or determinant claimed), with
    ``variables`` added to its algebra after the inputs."""
    allowed = [*(p for p, _ in canonical.parameters), *canonical.states]
    return controlaffine.Instance(canonical, {
        "outputs": [sc.expression(t, "outputs", allowed) for t in texts], "outputs_text": texts,
        "relative_degree": r, "point": point, "rank": len(texts), "determinant": None,
        "determinant_text": None, "variables": list(variables)})


def value_at(st: controlaffine.Instance, q: Quo, point: dict[str, fmpq]) -> Any:
    """q at ``point`` (exact or a ball at the kernel's working precision); the point becomes st's."""
    st.d["point"] = point
    with nb.working_precision():
        return st.value(q, st.point())


def _rank_at(st: controlaffine.Instance, point: dict[str, fmpq]) -> int:
    """The largest size of a minor of A proved non-zero at ``point``."""
    a, alg, best = st.decoupling(), st.algebra(), 0
    for size in range(1, min(len(a), len(a[0])) + 1):
        if any(nb.sign(value_at(st, det(alg, submatrix(a, r, c)), point)) not in (0, None)
               for r, c in minors(a, size)):
            best = size
    return best


def generate(system: System, request: CertificateRequest) -> Generated:
    """The ``relative_degree`` certificate of the system's outputs (or the option ``outputs``)."""
    if system.fast:
        raise request_error(request, "'relative_degree' is about an ordinary system")
    if not system.inputs:
        raise request_error(request, "'relative_degree' needs at least one input")
    texts = [to_kernel(e) for e in outputs(system, request)]
    canonical = sc.read_system(system.canonical())
    candidates = points(system, request)
    cert_inst = _draft(texts, [1] * len(texts), candidates[0], 0)
    try:
        st = lie.instantiate({"instantiation": cert_inst}, canonical, "certificate")
        r = orders(st)
        st.d["relative_degree"] = r
        st.cache.pop("decoupling", None)
        ranks = [(_rank_at(st, p), p) for p in candidates]
    except (FormatError, Undecidable, DomainError) as e:
        raise GenerationFailed(f"the Lie derivatives cannot be computed exactly: {e}") from None
    rank, point = max(ranks, key=lambda t: t[0])
    inst = _draft(texts, r, point, rank)
    if rank == len(texts) == len(system.inputs):
        st.d["point"] = point
        inst["determinant"] = quotient_text(st.algebra(), det(st.algebra(), st.decoupling()))
    cert = {"id": certificate_id(request), "kind": "relative_degree", "name": request.name,
            "theorem": {"name": RELATIVE_DEGREE, "citation": CITATION}, "instantiation": inst,
            "claims": {"relative_degree": r, "rank": rank},
            "obligations": [{"name": o, "method": "exact", "hint": {}} for o in lie.ORDER]}
    evidence = {"ranks_at_points": [k for k, _ in ranks],
                "point": {k: rational_string(sympy.Rational(int(v.p), int(v.q))) for k, v in point.items()}}
    return Generated(cert, evidence, None)
