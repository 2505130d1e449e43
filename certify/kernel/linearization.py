"""Linearizing-law certificates (docs/formats.md, ``linearizing_law``): a feedback that turns a plant into
chains of integrators, exactly, then the linear error dynamics certified by an LMI.

The plant ẋ = f(x, u) may first be extended dynamically: one input u_k is replaced by a law ψ(x, ν, u_−k)
and ν gets a chain of integrators ν^(q) = w_k, a new input (``extension``; the crane's u3 with ÿ3 = ν,
ν̈ = w3). The named equilibrium is one of the plant as written, f(x*, u*) = 0 exactly (``equilibrium``). On
that (extended) system the kernel checks, composing :mod:`certify.kernel.controlaffine`:

- the vector relative degree (r_1, …, r_m) of the outputs, det A(x) ≡ D(x) for the square decoupling
  matrix and D(x°) ≠ 0 at the certificate's point (``control_affine``, ``lower_orders``, ``determinant``,
  ``rank_at_point``);
- ``law``: either the generated law u = α(x, v) with L_f0^{r_i} h_i + Σ_j A_ij·α_j ≡ v_i (new inputs v),
  or, for a plant whose ``feedback`` laws are part of the system, L_f0^{r_i} h_i + Σ_j A_ij·u_j(x) ≡
  −Σ_k K_ik(ξ_k − ξ*_k) for the one design's gain K;
- ``chart``: Σ r_i = n and the Jacobian of ξ = (h_i, L_f0 h_i, …, L_f0^{r_i−1} h_i)_i is non-singular at
  x° (a ball determinant), so ξ is a coordinate chart near x° and nothing is left as internal dynamics;
- ``designs``: for each gain K (m × n) and rate λ ≥ 0, P ≻ 0 and −((A − BK)ᵀP + P(A − BK) + 2λP) ≻ 0 by
  LDLᵀ, with (A, B) the chains of integrators of lengths r_i.

Conclusion: along every solution, as long as it stays where f and the law are defined, ξ̇_{i,k} = ξ_{i,k+1}
and ξ̇_{i,r_i−1} = v_i; with v = −K(ξ − ξ*), ξ* the outputs' values at the equilibrium with zero
derivatives, e = ξ − ξ* obeys ė = (A − BK)e, so eᵀPe ≤ e^(−2λt)·e(0)ᵀPe(0).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from flint import fmpq, fmpq_mat

from certify.kernel import controlaffine as ca
from certify.kernel import covers, linalg
from certify.kernel import numbers as nb
from certify.kernel import obligations as ob
from certify.kernel import schema as sc
from certify.kernel.algebra import Quo
from certify.kernel.closedloop import closed_loop, identity, require_ordinary
from certify.kernel.equilibrium import at_rest
from certify.kernel.errors import FormatError
from certify.kernel.expr import substitute
from certify.kernel.obligations import reject, undecided
from certify.kernel.schema import System, join
from certify.kernel.statements import LINEARIZING_LAW, equilibrium, fill, number

KEYS = ("outputs", "relative_degree", "extension", "law", "point", "determinant", "equilibrium", "designs")
CLAIMS = ("relative_degree", "decay_rates")
ORDER = ("equilibrium", "extension", "control_affine", "lower_orders", "determinant", "rank_at_point", "law",
         "chart", "designs")
DESIGN = ("name", "gain", "P", "decay_rate")
MAX_DESIGNS, MAX_STATES = 4, 16


class Instance(ca.Instance):
    """:class:`ca.Instance` of the (extended) system, with the chains' coordinates."""

    def chains(self) -> list[tuple[int, int]]:
        """ξ's coordinates in order: (output i, derivative k) for k < r_i."""
        return [(i, k) for i, r in enumerate(self.d["relative_degree"]) for k in range(r)]

    def reference(self) -> list[Quo]:
        """ξ*: each output at the equilibrium's state, its derivatives 0."""
        alg, (state, _) = self.algebra(), self.system.equilibria[self.d["equilibrium"]]
        at = dict(zip(self.system.states, state, strict=False))
        return [alg.convert(substitute(self.d["outputs"][i], at)) if k == 0 else alg.num(fmpq(0))
                for i, k in self.chains()]


def _equilibrium(st: Instance) -> tuple[str, str]:
    """The named equilibrium is one of the plant as written (before any extension): f(x*, u*) = 0, each
    input given by the system's feedback law where it has one."""
    return at_rest(st.d["plant"], st.d["equilibrium"], closed_loop(st.d["plant"]))


def _extension(st: Instance) -> tuple[str, str]:
    ext = st.d["extension"]
    if ext is None:
        return "exact", "no dynamic extension"
    alg, n = st.algebra(), st.n
    f = [alg.convert(e) for e in st.system.dynamics]
    y = alg.convert(st.d["outputs"][ext["output"]])
    for step in range(ext["order"]):
        for j in range(len(st.system.inputs)):
            identity(alg, alg.derivative(y, n + j),
                     f"∂y_{ext['output'] + 1}^({step})/∂{st.system.inputs[j]} ≡ 0")
        y = alg.lie(y, f)
    nu = alg.q(alg.x(st.system.states.index(ext["states"][0])))
    identity(alg, alg.add(y, alg.neg(nu)), f"y_{ext['output'] + 1}^({ext['order']}) ≡ {ext['states'][0]}")
    return "exact", (f"with {ext['input']} = ψ, y_{ext['output'] + 1}^({ext['order']}) ≡ {ext['states'][0]} "
                     "exactly (its lower derivatives do not depend on the inputs)")


def _law(st: Instance) -> tuple[str, str]:
    alg, a, r, law = st.algebra(), st.decoupling(), st.d["relative_degree"], st.d["law"]
    if law is None:
        (k,) = [_gain(st, d) for d in st.d["designs"]]
        u = [alg.convert(st.system.feedback[x]) for x in st.system.inputs]
        xi, ref = [st.lie_f0(i, j) for i, j in st.chains()], st.reference()
        target = [alg.neg(alg.sum(alg.mul(alg.num(k[i, c]), alg.add(xi[c], alg.neg(ref[c])))
                                  for c in range(len(xi)) if k[i, c] != 0)) for i in range(len(r))]
        said = "−Σ_k K_ik(ξ_k − ξ*_k), the design's gain, under the system's feedback"
    else:
        u = [alg.convert(e) for e in law["u"]]
        target = [alg.q(alg.x(st.n + len(st.system.inputs) + i)) for i in range(len(r))]
        said = f"v_i = {', '.join(law['inputs'])} under the generated law u = α(x, v)"
    for i, ri in enumerate(r):
        drive = alg.sum(alg.mul(a[i][j], u[j]) for j in range(len(u)))
        identity(alg, alg.add(alg.add(st.lie_f0(i, ri), drive), alg.neg(target[i])),
                 f"y_{i + 1}^({ri}) under the law ≡ its target")
    return "exact", f"y_i^(r_i) = L_f0^(r_i) h_i + Σ_j A_ij·u_j ≡ {said} for every output (exact identities)"


def _chart(st: Instance) -> tuple[str, str]:
    alg, coords = st.algebra(), st.chains()
    if len(coords) != st.n:
        raise reject(f"Σ r_i = {len(coords)} ≠ n = {st.n}: the outputs leave internal dynamics")
    point = st.point()
    rows = [[st.value(alg.derivative(st.lie_f0(i, k), s), point) for s in range(st.n)] for i, k in coords]
    (jac,) = linalg.matrices(rows)
    det = linalg.minor(jac, range(st.n), range(st.n))
    if nb.sign(det) in (0, None):
        raise undecided(f"the Jacobian of ξ at the point is not proved non-singular (det ∈ {nb.show(det)})")
    return ob.method_of([det]), (f"Σ r_i = n = {st.n} and det ∂ξ/∂x = {nb.show(det)} ≠ 0 at the point: ξ "
                                 "is a chart near it")


def _gain(st: Instance, d: Mapping[str, Any]) -> fmpq_mat:
    """The design's K, rejected unless it has one column per coordinate of the chains."""
    k = fmpq_mat(d["gain"])
    if k.ncols() != len(st.chains()):
        raise reject(f"design {d['name']}: K has {k.ncols()} columns, the chains {len(st.chains())} "
                     "coordinates")
    return k


def _designs(st: Instance) -> tuple[str, str]:
    a, b = linalg.chains(st.d["relative_degree"])
    out = []
    for d in st.d["designs"]:
        k, p, rate = _gain(st, d), d["P"], d["decay_rate"]
        if rate < 0:
            raise reject(f"design {d['name']}: decay_rate = {rate} is not ≥ 0")
        acl = a - b * k
        linalg.charge_product(acl, p)
        covers.positive_definite(p, f"design {d['name']}: P")
        covers.positive_definite(-(acl.transpose() * p + p * acl + p * (2 * rate)),
                                 f"design {d['name']}: −((A − BK)ᵀP + P(A − BK) + 2λP)")
        out.append(f"{d['name']}: λ = {number(rate)}")
    return "exact", ("exact LDLᵀ: P ≻ 0 and −((A − BK)ᵀP + P(A − BK) + 2λP) ≻ 0 for " + ", ".join(out)
                     if out else "no design")


_CHECKS = {"equilibrium": _equilibrium, "extension": _extension, "control_affine": ca.control_affine,
           "lower_orders": ca.lower_orders, "determinant": ca.determinant, "rank_at_point": ca.rank_at_point,
           "law": _law, "chart": _chart, "designs": _designs}


_CLAIMS = ob.Claims(lambda st: {"relative_degree": st.d["relative_degree"],
                                 "decay_rates": {d["name"]: d["decay_rate"] for d in st.d["designs"]}},
                     {"relative_degree": ca.orders,  # decay_rates: rationals, named as the designs are
                      "decay_rates": lambda x, p: sc.rational_fields(x, p, x if isinstance(x, dict) else ())},
                     "the claims are the instantiation's relative degree and decay rates")


def _statement(st: Instance) -> tuple[str, str]:
    d, ext = st.d, st.d["extension"]
    where = ", ".join(f"{x} = {number(d['point'][x])}" for x in st.system.states)
    subject = ("", "the outputs") if ext is None else (
        f"after the dynamic extension {ext['input']} = ψ, ",
        f"after the dynamic extension {ext['input']} = ψ (so that y_{ext['output'] + 1}^({ext['order']}) = "
        f"{ext['states'][0]}) with {ext['states'][0]}^({len(ext['states'])}) = {ext['input_name']} a new "
        "input, the outputs")
    along = (", along solutions while defined", "along every solution, while it stays where the dynamics and "
             "the law are defined") if ca.has_poles(st) else ("", "along every solution")
    law = ("the system's feedback gives v = −K(ξ − ξ*)" if d["law"] is None else
           f"under the generated law u = α(x, v) (new inputs {', '.join(d['law']['inputs'])})")
    designs = "; ".join(f"with {x['name']}'s gain, e = ξ − ξ* obeys ė = (A − BK)e and eᵀPe ≤ "
                        f"e^(−2·{number(x['decay_rate'])}·t)·e(0)ᵀPe(0)" for x in d["designs"])
    values: dict[str, str | tuple[str, str]] = {
        "outputs": ", ".join(d["outputs_text"]), "r": ", ".join(str(x) for x in d["relative_degree"]),
        "subject": subject, "extent": ca.regular_set(st), "where": where, "law": law, "along": along,
        "m": str(len(d["relative_degree"])), "designs": designs or "no linear design is claimed",
        **equilibrium(st.system, d["equilibrium"]), "n": str(st.n),
        "rates": ", ".join(f"λ = {number(x['decay_rate'])} ({x['name']})" for x in d["designs"]) or "none"}
    return fill("linearizing_law", LINEARIZING_LAW, values)


def _read_design(x: object, path: str, m: int) -> dict[str, Any]:
    """A design; its size N (P is N × N, K is m × N) is checked against the chains by ``designs``."""
    d = sc.fields(x, path, DESIGN)
    n = len(sc.array(d["P"], join(path, "P"), MAX_STATES))
    p = sc.symmetric(d["P"], join(path, "P"), n)
    return {"name": sc.identifier(d["name"], join(path, "name")), "P": p,
            "gain": sc.grid(d["gain"], join(path, "gain"), m, n, sc.rational),
            "decay_rate": sc.rational(d["decay_rate"], join(path, "decay_rate"))}


def instantiate(cert: Mapping[str, object], system: System, path: str) -> Instance:
    ip = join(path, "instantiation")
    inst = sc.fields(cert["instantiation"], ip, KEYS)
    require_ordinary(system, "linearizing_law")
    params = [name for name, _ in system.parameters]
    ext = ca.read_extension(inst["extension"], join(ip, "extension"), system, params)
    plant, names = system, [*params, *system.states]  # the outputs' names: not the extension's (ξ* constant)
    system = system if ext is None else ca.extended(system, ext)
    op = join(ip, "outputs")
    texts = [sc.string(e, join(op, i)) for i, e in enumerate(sc.array(inst["outputs"], op, ca.MAX_OUTPUTS))]
    if not texts:
        raise FormatError(f"{op}: linearizing_law needs at least one output and one input")
    if len(texts) != len(system.inputs):
        raise FormatError(f"{op}: {len(texts)} outputs for {len(system.inputs)} inputs (the decoupling "
                          "matrix must be square)")
    if ext is not None and ext["output"] >= len(texts):
        raise FormatError(f"{join(join(ip, 'extension'), 'output')}: there are {len(texts)} outputs")
    if len(system.states) > MAX_STATES:
        raise FormatError(f"{ip}: more than {MAX_STATES} states")
    r = ca.orders(inst["relative_degree"], join(ip, "relative_degree"), len(texts))
    point = sc.rational_fields(inst["point"], join(ip, "point"), system.states)
    eq = sc.identifier(inst["equilibrium"], join(ip, "equilibrium"))
    if eq not in system.equilibria:
        raise FormatError(f"{join(ip, 'equilibrium')}: no equilibrium '{eq}'")
    m, dp = len(texts), join(ip, "designs")
    designs = [_read_design(x, join(dp, i), m)
               for i, x in enumerate(sc.array(inst["designs"], dp, MAX_DESIGNS))]
    if len({d["name"] for d in designs}) != len(designs):
        raise FormatError(f"{dp}: two designs share a name")
    allowed = [*params, *system.states]
    law, variables, expressions = None, [], []
    if inst["law"] is None:
        if ext is not None or set(system.feedback) != set(system.inputs) or len(designs) != 1:
            raise FormatError(f"{join(ip, 'law')}: without a generated law, the system's own feedback must "
                              "give every input, with no extension and exactly one design")
        expressions = [system.feedback[u] for u in system.inputs]
    else:
        lp = join(ip, "law")
        g = sc.fields(inst["law"], lp, ("inputs", "u"))
        vp, up = join(lp, "inputs"), join(lp, "u")
        variables = [sc.identifier(v, join(vp, i)) for i, v in enumerate(sc.array(g["inputs"], vp, m, m))]
        if set(variables) & {*allowed, *system.inputs, "pi"} or len(set(variables)) != m:
            raise FormatError(f"{vp}: the law's new inputs must be fresh, distinct names")
        law_texts = [sc.string(e, join(up, i)) for i, e in enumerate(sc.array(g["u"], up, m, m))]
        expressions = [sc.expression(t, join(up, i), [*allowed, *variables]) for i, t in enumerate(law_texts)]
        law = {"inputs": variables, "u": expressions}
    det_text = sc.string(inst["determinant"], join(ip, "determinant"))
    return Instance(system, {
        "outputs": [sc.expression(t, join(op, i), names) for i, t in enumerate(texts)], "plant": plant,
        "outputs_text": texts, "relative_degree": r, "point": point, "determinant_text": det_text, "law": law,
        "determinant": sc.expression(det_text, join(ip, "determinant"), allowed), "extension": ext,
        "rank": m, "equilibrium": eq, "designs": designs, "variables": variables, "expressions": expressions})


KIND = ob.Kind((KEYS, CLAIMS, ORDER), instantiate, _CHECKS, _CLAIMS, _statement)
