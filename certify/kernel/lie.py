"""Relative-degree certificates (docs/formats.md, ``relative_degree``): Lie derivatives of outputs along a
control-affine system, recomputed exactly.

For ẋ = f(x, u) affine in the inputs, f = f0(x) + Σ_j g_j(x)·u_j (f0 = f at u = 0, g_j = ∂f/∂u_j, and
∂²f/∂u_j∂u_k ≡ 0 checked), and outputs y_i = h_i(x), the kernel computes L_{f0}^k h_i and
L_{g_j}L_{f0}^k h_i in the exact rational-trigonometric algebra and checks, as identities,
L_{g_j}L_{f0}^k h_i ≡ 0 for every j and k < r_i − 1. The decoupling matrix A_ij(x) = L_{g_j}L_{f0}^{r_i−1}h_i
then has: rank ≥ ρ at the certificate's point x° (a ρ×ρ minor whose ball excludes 0), rank ≤ ρ everywhere
(every (ρ+1)×(ρ+1) minor ≡ 0, when ρ < m), and, when A is square, det A(x) ≡ the certificate's expression D.

Conclusion: y_i^{(k)} = L_{f0}^k h_i for k < r_i and y_i^{(r_i)} = L_{f0}^{r_i}h_i + Σ_j A_ij(x)u_j wherever
f is defined, and no row of A is identically 0 (r_i is the least such order). When ρ = m = the number of
outputs, the vector relative degree is (r_1, …, r_m) at every x with D(x) ≠ 0 (an open set holding x°),
and nowhere on {D = 0}: it is not defined there. When ρ < m, the decoupling matrix is singular everywhere
(the relative degree is not defined anywhere) and has rank ρ at x° — the witness that a dynamic extension
is needed.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

from certify.kernel import controlaffine as ca
from certify.kernel import obligations as ob
from certify.kernel import schema as sc
from certify.kernel.algebra import det, minors, submatrix
from certify.kernel.closedloop import identity, require_ordinary
from certify.kernel.errors import FormatError
from certify.kernel.schema import System, join
from certify.kernel.statements import RELATIVE_DEGREE, fill, number

KEYS = ("outputs", "relative_degree", "point", "rank", "determinant")
CLAIMS = ("relative_degree", "rank")
ORDER = ("control_affine", "lower_orders", "rank_at_point", "rank_everywhere", "determinant")


def _rank_everywhere(st: ca.Instance) -> tuple[str, str]:
    alg, a, rank = st.algebra(), st.decoupling(), st.d["rank"]
    if rank == min(len(a), len(a[0])):
        return "exact", "A has full rank at the point: no upper bound is needed"
    for rows, cols in minors(a, rank + 1):
        identity(alg, det(alg, submatrix(a, rows, cols)),
                 f"the minor of rows {[i + 1 for i in rows]}, columns {[j + 1 for j in cols]} of A ≡ 0")
    return "exact", f"every {rank + 1}×{rank + 1} minor of A ≡ 0: rank A(x) ≤ {rank} at every x"


_CHECKS: dict[str, Callable[[ca.Instance], tuple[str, str]]] = {
    "control_affine": ca.control_affine, "lower_orders": ca.lower_orders, "rank_at_point": ca.rank_at_point,
    "rank_everywhere": _rank_everywhere, "determinant": ca.determinant}


_CLAIMS = ob.Claims(lambda st: st.d, {"relative_degree": ca.orders,
                                      "rank": lambda raw, path: sc.integer(raw, path, 0, ca.MAX_OUTPUTS)},
                     "the claims are the instantiation's relative degree and rank",
                     {"rank": "claims.rank: not the instantiation's {mine}"})


def _statement(st: ca.Instance) -> tuple[str, str]:
    d, m = st.d, len(st.d["outputs"])
    where = ", ".join(f"{x} = {number(d['point'][x])}" for x in st.system.states)
    if d["rank"] == m and d["determinant_text"] is not None:
        short, long = ca.regular_set(st)
        if not ca.constant_determinant(st):
            long += f" (an open set holding the point {where}), and at no state of its zero set"
    elif d["rank"] == m:
        defined = ca.where_defined(st, " and")
        short = f"where A(x) has rank {m}{defined[0]}"
        long = f"at every state where A(x) has rank {m}{defined[1]} (an open set holding the point {where})"
    else:
        defined = ca.where_defined(st, " where")
        short = f"nowhere: decoupling matrix of rank at most {d['rank']} at every x{defined[0]}"
        long = (f"nowhere: A(x) has rank at most {d['rank']} at every x{defined[1]} (rank {d['rank']} at "
                f"{where}), so the decoupling matrix is singular and a dynamic extension is needed")
    values: dict[str, str | tuple[str, str]] = {
        "outputs": ", ".join(d["outputs_text"]), "r": ", ".join(str(x) for x in d["relative_degree"]),
        "extent": (short, long), "rank": str(d["rank"])}
    return fill("relative_degree", RELATIVE_DEGREE, values)


def instantiate(cert: Mapping[str, object], system: System, path: str) -> ca.Instance:
    ip = join(path, "instantiation")
    inst = sc.fields(cert["instantiation"], ip, KEYS)
    require_ordinary(system, "relative_degree")
    allowed = [name for name, _ in system.parameters] + list(system.states)
    op = join(ip, "outputs")
    texts = [sc.string(e, join(op, i)) for i, e in enumerate(sc.array(inst["outputs"], op, ca.MAX_OUTPUTS))]
    if not texts or not system.inputs:
        raise FormatError(f"{op}: relative_degree needs at least one output and one input")
    r = ca.orders(inst["relative_degree"], join(ip, "relative_degree"), len(texts))
    point = sc.rational_fields(inst["point"], join(ip, "point"), system.states)
    dp = join(ip, "determinant")
    det_text = None if inst["determinant"] is None else sc.string(inst["determinant"], dp)
    return ca.Instance(system, {
        "outputs": [sc.expression(t, join(op, i), allowed) for i, t in enumerate(texts)],
        "outputs_text": texts, "relative_degree": r, "point": point,
        "rank": sc.integer(inst["rank"], join(ip, "rank"), 0, ca.MAX_OUTPUTS), "determinant_text": det_text,
        "determinant": None if det_text is None else sc.expression(det_text, dp, allowed)})


KIND = ob.Kind((KEYS, CLAIMS, ORDER), instantiate, _CHECKS, _CLAIMS, _statement)
