"""Linearizing-law certificates (``linearizing_law``): the feedback that turns the plant into chains of
integrators, generated from the model with the kernel's own exact Lie derivatives, then an LQR (and
high-gain) design for the chains with its decay rate.

- ``extend = "u3"``: the dynamic extension of the seed's crane. The output i whose entry A_ik at the point
  is largest is solved for u_k: ψ = (ν − L_f0^{r_i} h_i − Σ_{j≠k} A_ij u_j)/A_ik, so that y_i^(r_i) = ν;
  chains ν' = dν, …, = w_k of length 1, 2, 3 are tried until the extended outputs have full relative degree
  (Σ r_i = n) and a decoupling matrix that is not singular everywhere.
- The law u = α(x, v) solves A(x)α = v − b(x) by Cramer's rule, b_i = L_f0^{r_i} h_i, and is written
  factored; for a system whose ``feedback`` gives every input, the feedback is the law and its gain K is
  read off at the equilibrium instead.
- Designs: K of each chain from scipy's Riccati solver (``Q``: the weights of one chain, or of every
  coordinate; ``R``: per input), rounded to 6 digits; ``high_gain = ε`` adds K_ε with entries
  K_{i,k}/ε^(r_i−k). For each, λ is 0.99 of the float decay rate, rounded down to 3 digits, and P solves
  (A − BK + λI)ᵀP + P(A − BK + λI) = −I, rounded until the kernel's inequalities hold exactly.
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

import numpy as np
import scipy.linalg
import sympy
from flint import fmpq

from certify.certified_sets import CertifiedSet
from certify.dsl import CertificateRequest, System, to_kernel
from certify.dsl.requests import check_numbers, number, numbers
from certify.generators.base import Generated, GenerationFailed, certificate_id, read_back
from certify.generators.closed_loop import equilibrium_state, request_error
from certify.generators.exact import rational_string, rounded
from certify.generators.lmi import DENOMINATORS, decrease
from certify.generators.relative_degree import orders, output_instance, outputs, points, value_at
from certify.generators.render import quotient_text, zero_set
from certify.kernel import algebra, linearization
from certify.kernel import numbers as nb
from certify.kernel import schema as sc
from certify.kernel.algebra import Quo
from certify.kernel.errors import DomainError, FormatError, Undecidable
from certify.kernel.linalg import chains
from certify.kernel.statements import LINEARIZING_LAW
from certify.solvers.rounding import is_psd_exact, round_matrix

CITATION = ("A. Isidori, Nonlinear Control Systems, 3rd ed., §5.2 (input-output linearization, the "
            "dynamic extension algorithm) and Lemma 4.1.1; seed 002 §3.3.2 and its MATLAB script (3.3)-(3.5)")
CHAIN_NAMES = ("nu", "dnu", "ddnu")


def _fresh(name: str, taken: set[str]) -> str:
    while name in taken:
        name += "_"
    taken.add(name)
    return name


def _draft(texts: list[str], ext: dict[str, Any] | None, law_inputs: list[str] | None,
           point: dict[str, fmpq], eq: str) -> dict[str, Any]:
    """The instantiation before the orders, the law and the designs are known (with the system's feedback,
    a placeholder for the one design whose gain it fixes)."""
    law = None if law_inputs is None else {"inputs": law_inputs, "u": ["0"] * len(law_inputs)}
    n = len(texts)  # Σ r_i while every r_i is 1
    placeholder = {"name": "feedback", "gain": [["0"] * n] * len(texts), "decay_rate": "0",
                   "P": [["1" if i == j else "0" for j in range(n)] for i in range(n)]}
    return {"outputs": texts, "relative_degree": [1] * len(texts), "extension": ext, "law": law,
            "point": {k: str(v) for k, v in point.items()}, "determinant": "1", "equilibrium": eq,
            "designs": [] if law is not None else [placeholder]}


def _extension(canonical: sc.System, texts: list[str], name: str, point: dict[str, fmpq],
               taken: set[str]) -> list[dict[str, Any]]:
    """The candidate extensions of input ``name``, shortest chain first."""
    k, m = canonical.inputs.index(name), len(canonical.inputs)
    chain = [_fresh(c, taken) for c in CHAIN_NAMES]
    st = output_instance(canonical, texts, [1] * len(texts), point, tuple(chain))
    r = orders(st)
    st.d["relative_degree"] = r
    a = st.decoupling()
    sizes = [abs(float(nb.to_arb(value_at(st, row[k], point)).mid())) for row in a]
    i = max(range(len(a)), key=lambda j: sizes[j])
    if not sizes[i] > 0:
        raise GenerationFailed(f"no output's decoupling row involves {name} at the point: nothing to extend")
    alg, n = st.algebra(), st.n
    rest = alg.sum(alg.mul(a[i][j], alg.q(alg.x(n + j))) for j in range(m) if j != k)
    psi = alg.div(alg.add(alg.q(alg.x(n + m)), alg.neg(alg.add(st.lie_f0(i, r[i]), rest))), a[i][k])
    text, new = quotient_text(alg, psi), _fresh(f"w{k + 1}", taken)
    return [{"input": name, "law": text, "states": chain[:q], "input_name": new, "output": i + 1,
             "order": r[i]} for q in (1, 2, 3)]


def _cramer(st: linearization.Instance) -> list[Quo]:
    """α with A(x)α = v − b(x), b_i = L_f0^{r_i} h_i, by Cramer's rule."""
    alg, a, r = st.algebra(), st.decoupling(), st.d["relative_degree"]
    base = st.n + len(st.system.inputs)
    rhs = [alg.add(alg.q(alg.x(base + i)), alg.neg(st.lie_f0(i, ri))) for i, ri in enumerate(r)]
    det = algebra.det(alg, a)
    return [alg.div(algebra.det(alg, [row[:j] + [rhs[i]] + row[j + 1:] for i, row in enumerate(a)]), det)
            for j in range(len(a))]


def _linearized(canonical: sc.System, inst: dict[str, Any]) -> linearization.Instance:
    st = read_back(linearization.instantiate, {"instantiation": inst}, canonical)
    st.d["relative_degree"] = orders(st)
    return st


def _chains(r: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """The kernel's (A, B) of the chains, in floats."""
    a, b = chains(r)
    return np.array(a.tolist(), dtype=float), np.array(b.tolist(), dtype=float)


def _lqr(r: list[int], system: System, request: CertificateRequest) -> list[list[Fraction]]:
    """K (m × n) of the chains, one Riccati equation per chain, rounded."""
    w = numbers(system, request, "Q") or [Fraction(1)] * max(r)
    rho = number(system, request, "R")
    per_chain = len(w) != sum(r)
    if per_chain and any(len(w) != ri for ri in r):
        raise GenerationFailed(f"Q has {len(w)} weights: it needs {sum(r)}, or one per derivative of each "
                               f"chain (the relative degrees are {r})")
    k_rows, offset = [], 0
    for ri in r:
        a, b = _chains([ri])
        q = np.diag([float(x) for x in (w if per_chain else w[offset:offset + ri])])
        x = scipy.linalg.solve_continuous_are(a, b, q, np.array([[float(rho)]]))
        gains = (b.T @ x / float(rho))[0]
        row = [Fraction(0)] * sum(r)
        for kk in range(ri):
            row[offset + kk] = rounded(float(gains[kk]), up=True)
        k_rows.append(row)
        offset += ri
    return k_rows


def _design(name: str, gain: list[list[Fraction]], r: list[int]) -> tuple[dict[str, Any], list[float]]:
    """P and λ for ė = (A − BK)e, and the real parts of A − BK's float eigenvalues (evidence)."""
    a, b = _chains(r)
    k = np.array([[float(x) for x in row] for row in gain])
    acl = a - b @ k
    real_parts = sorted(float(z.real) for z in np.linalg.eigvals(acl))
    rate = -real_parts[-1]
    if not rate > 0:
        raise GenerationFailed(f"design {name}: A − BK is not Hurwitz (float eigenvalues)")
    scale = Fraction(10) ** (2 - math.floor(math.log10(0.99 * rate)))
    lam = Fraction(math.floor(0.99 * rate * scale)) / scale
    exact = [[Fraction(int(a[i, j])) - sum(Fraction(int(b[i, t])) * gain[t][j] for t in range(len(r)))
              for j in range(len(a))] for i in range(len(a))]
    p_float = scipy.linalg.solve_continuous_lyapunov((acl + float(lam) * np.eye(len(a))).T, -np.eye(len(a)))
    for denominator in DENOMINATORS:
        p = round_matrix(p_float, denominator)
        if is_psd_exact(p, strict=True) and is_psd_exact(decrease(exact, p, lam), strict=True):
            design = {"name": name, "gain": [[rational_string(x) for x in row] for row in gain],
                      "P": [[rational_string(x) for x in row] for row in p],
                      "decay_rate": rational_string(lam)}
            return design, real_parts
    raise GenerationFailed(f"design {name}: no rounding of P proves the decay rate {lam} exactly")


def _feedback_gain(st: linearization.Instance) -> list[list[Fraction]]:
    """K with y^(r) ≡ −K(ξ − ξ*) under the system's feedback, read from the Jacobians at the point."""
    alg, a, r = st.algebra(), st.decoupling(), st.d["relative_degree"]
    u = [alg.convert(st.system.feedback[x]) for x in st.system.inputs]
    drive = [alg.add(st.lie_f0(i, ri), alg.sum(alg.mul(a[i][j], u[j]) for j in range(len(u))))
             for i, ri in enumerate(r)]
    coords = [st.lie_f0(i, k) for i, k in st.chains()]
    point = st.d["point"]

    def jacobian(qs: list[Quo]) -> np.ndarray:
        return np.array([[float(nb.to_arb(value_at(st, alg.derivative(q, s), point)).mid())
                          for s in range(st.n)] for q in qs])
    k = [[Fraction(x).limit_denominator(10**6) for x in row]
         for row in -np.linalg.solve(jacobian(coords).T, jacobian(drive).T).T]
    ref = st.reference()
    for i, row in enumerate(k):  # the kernel's ``law`` identity, tried first for a clear reason
        linear = alg.sum(alg.mul(alg.num(fmpq(c.numerator, c.denominator)),
                                 alg.add(coords[j], alg.neg(ref[j]))) for j, c in enumerate(row) if c)
        residual = alg.add(drive[i], linear)
        if alg.zero(residual) is not True:
            raise GenerationFailed(f"the system's feedback does not make y_{i + 1}^({r[i]}) linear in the "
                                   f"chains: y_{i + 1}^({r[i]}) + K(ξ − ξ*) = {quotient_text(alg, residual)} "
                                   f"with K read off at the point ({[str(c) for c in row]})")
    return k


def check_request(system: System, request: CertificateRequest) -> None:
    """Refuse, before any work, a request that cannot be answered as written (an InputError on its line)."""
    if not system.inputs:
        raise request_error(request, "'linearizing_law' needs at least one input")
    if request.at is None:
        raise request_error(request, "'linearizing_law' needs 'at EQUILIBRIUM': the set point of the chains")
    inputs = {u.name for u in system.inputs}
    if set(system.feedback) not in (set(), inputs):
        raise request_error(request, "'linearizing_law' needs a feedback law for every input (the law to "
                                     "check) or for none (certify generates it)")
    m = len(outputs(system, request))
    if m != len(inputs):
        raise request_error(request, f"{m} outputs for {len(inputs)} inputs: the decoupling matrix must be "
                                     "square")
    extend = request.options.get("extend")
    if extend is not None and (system.feedback or extend not in inputs):
        raise request_error(request, f"extend = \"{extend}\" must name an input of a system without feedback "
                                     f"laws ({', '.join(sorted(inputs))})")
    if system.feedback and set(request.options) & {"extend", "Q", "R", "high_gain"}:
        raise request_error(request, "with the system's feedback laws the gain is read off them: extend, Q, "
                                     "R and high_gain do not apply")
    check_numbers(system, request)  # Q, R and high_gain in their ranges (also when called directly)


def generate(system: System, request: CertificateRequest) -> Generated:
    """The ``linearizing_law`` certificate of the system's outputs (or the option ``outputs``)."""
    check_request(system, request)
    canonical = sc.read_system(system.canonical())
    texts = [to_kernel(e) for e in outputs(system, request)]
    taken = {*canonical.states, *canonical.inputs, *(p for p, _ in canonical.parameters), "pi"}
    feedback = bool(system.feedback)
    extend = request.options.get("extend")
    law_inputs = None if feedback else [_fresh(f"v{i + 1}", taken) for i in range(len(texts))]
    base = points(system, request)
    try:
        candidates = [None] if extend is None else _extension(canonical, texts, extend, base[0], set(taken))
        for ext in candidates:
            extra = {} if ext is None else {s: fmpq(0) for s in ext["states"]}
            pts = [dict(p, **extra) for p in base]
            st = _linearized(canonical, _draft(texts, ext, law_inputs, pts[0], request.at))
            alg, a = st.algebra(), st.decoupling()
            det = algebra.det(alg, a)
            if sum(st.d["relative_degree"]) == st.n and alg.zero(det) is False:
                break
        else:
            if extend is None:
                raise GenerationFailed(
                    f"the outputs have relative degree ({', '.join(map(str, st.d['relative_degree']))}) on "
                    f"{st.n} states{' and a singular decoupling matrix' if alg.zero(det) else ''}: no static "
                    "law makes them chains of integrators with nothing left over; a dynamic extension "
                    "(extend = \"INPUT\") may")
            raise GenerationFailed(f"no extension of {extend} by 1, 2 or 3 integrators gives full relative "
                                   "degree with a regular decoupling matrix")
        point = next((p for p in pts if nb.sign(value_at(st, det, p)) not in (0, None)), None)
        if point is None:
            raise GenerationFailed("the decoupling determinant is 0 at every point tried")
        st.d["point"] = point
        inst = _draft(texts, ext, law_inputs, point, request.at)
        inst["relative_degree"] = st.d["relative_degree"]
        inst["determinant"] = quotient_text(alg, det)
        zeros, poles = zero_set(alg, det)
        r = st.d["relative_degree"]
        if feedback:
            gains = [("feedback", _feedback_gain(st))]
        else:
            inst["law"]["u"] = [quotient_text(alg, q) for q in _cramer(st)]
            gains = [("lqr", _lqr(r, system, request))]
            e = number(system, request, "high_gain")
            if e is not None:
                offsets = [sum(r[:i]) for i in range(len(r))]
                lqr = gains[0][1]
                gains.append(("high_gain", [[x / e ** (r[i] - (c - offsets[i])) if x else x
                                              for c, x in enumerate(row)] for i, row in enumerate(lqr)]))
    except (FormatError, Undecidable, DomainError) as e:
        raise GenerationFailed(f"the Lie derivatives cannot be computed exactly: {e}") from None
    designs = [_design(name, k, r) for name, k in gains]
    inst["designs"] = [d for d, _ in designs]
    cert = {"id": certificate_id(request), "kind": "linearizing_law", "name": request.name,
            "theorem": {"name": LINEARIZING_LAW, "citation": CITATION}, "instantiation": inst,
            "claims": {"relative_degree": r,
                       "decay_rates": {d["name"]: d["decay_rate"] for d in inst["designs"]}},
            "obligations": [{"name": o, "method": "exact", "hint": {}} for o in linearization.ORDER]}
    read_back(linearization.instantiate, cert, canonical)
    certified = _error_lyapunov(system, request, r, inst["designs"][0]["P"]) if feedback else None
    evidence = {"determinant_zero_set": zeros, "determinant_poles": poles,
                "law_characters": sum(len(u) for u in inst["law"]["u"]) if inst["law"] else 0,
                "designs": {d["name"]: {"closed_loop_eigenvalues": eig} for d, eig in designs}}
    return Generated(cert, evidence, certified)


def _error_lyapunov(system: System, request: CertificateRequest, r: list[int],
                    p: list[list[str]]) -> CertifiedSet:
    """V = eᵀPe, e = ξ(x) − ξ*, in the system's symbols, for the campaign of a system whose own feedback is
    the law: the statement says V̇ ≤ −2λV along every solution, so V rising contradicts it (``global``)."""
    values = system.parameter_values()
    x = list(system.states)
    f0 = sympy.Matrix([e.xreplace(values).xreplace({u: 0 for u in system.inputs}) for e in system.dynamics])
    x_star = equilibrium_state(system, request)
    errors = []
    for h, ri in zip(outputs(system, request), r, strict=True):
        h = h.xreplace(values)
        errors.append(h - h.xreplace(x_star))
        for _ in range(ri - 1):
            h = (sympy.Matrix([h]).jacobian(x) * f0)[0]
            errors.append(h)
    e = sympy.Matrix(errors)
    v = (e.T * sympy.Matrix([[sympy.Rational(q) for q in row] for row in p]) * e)[0, 0]
    return CertifiedSet(V=v, equilibrium=x_star, claim="global")
