"""Sliding-mode certificates (``sliding_mode``): the first-order law with a dynamic sliding variable and
the super-twisting law with gain scaling of seed 002 §4 (Theorems 3 and 4), as the kernel states them
(:mod:`certify.kernel.sliding`).

From the options ``sliding`` (s), ``perturbation`` (Δ) and, for the super-twisting law, ``integral`` (v)
and ``mu``, sympy reads the law's gains off ṡ = ∇s·f (the coefficients of sign(s) and |s|^{1/2}·sign(s)),
splits the other states into exogenous blocks (closed linear systems with a conserved quadratic form,
the generators of Δ_t(t)) and one ISS block (ẏ = A·y + B·s), and solves the Lyapunov equations exactly.
The constants δ, δ_t, δ_z, R̄0, R̄1 are the largest of the kernel's own enclosures
(:func:`certify.kernel.sliding.leaf_values`) over a uniform cover of Λ's box, rounded up; μ_max is then
the largest gain scale the kernel's inequality allows with η = 1/2. A hypothesis that fails (ρ ≤ δ at a
point of Λ, or μ above μ_max) is a :class:`GenerationFailed` naming it.
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

import numpy as np
import sympy
from flint import fmpq

from certify.certified_sets import CertifiedSet, SlidingClaim
from certify.dsl import CertificateRequest, System, to_kernel
from certify.dsl.requests import number
from certify.generators.base import Generated, GenerationFailed, certificate_id, read_back
from certify.generators.closed_loop import closed_loop, request_error
from certify.generators.composite import uniform_cover
from certify.generators.exact import rational_string, rounded
from certify.kernel import numbers as nb
from certify.kernel import schema as sc
from certify.kernel import sliding
from certify.kernel.errors import DomainError, Undecidable
from certify.kernel.statements import FIRST_ORDER, SUPER_TWISTING

CITATIONS = {
    FIRST_ORDER: "If ṡ = −ρ·sign(s) + Δ with |Δ| ≤ δ < ρ on a set Λ = {|s| ≤ c} ∩ Ω whose other parts are "
                 "invariant while |s| ≤ c, then Λ is invariant and s reaches 0 within c/(ρ − δ) (seed 002, "
                 "Theorem 3 and appendix D; V. Utkin, Sliding Modes in Control and Optimization, 1992); here "
                 "Ω is a product of conserved exogenous sets and ISS sets {yᵀPy ≤ r} with ẏ = A·y + B·s",
    SUPER_TWISTING: "The super-twisting algorithm ṡ = −(α1/μ)|s|^{1/2}sign(s) + w, ẇ = −(α2/(2μ²))sign(s) + "
                    "Δ̇ with V = ζᵀP_sζ, ζ = (|s|^{1/2}sign(s), μw), A_sᵀP_s + P_sA_s = −I, converges in "
                    "finite time while μ²|Δ̇|·|ζᵀMζ| ≤ (1 − η)|ζ|² (J. A. Moreno, M. Osorio, IEEE TAC 57(4), "
                    "2012; seed 002, Theorem 4, gain scaling μ); here Δ̇ includes the algebraic loop through "
                    "the state the control acts on, bounded on Λ for every μ ≤ μ_max",
}
#: The η of V̇_μ ≤ −η|ζ|²/(μ|ζ1|): half the margin to the limit, half to the reaching time.
ETA = Fraction(1, 2)
#: The gain scales tried, in turn, when the system's law gives no μ (the law is the same at every μ; the
#: kernel's sufficient condition is not).
SCALES = tuple(Fraction(2) ** k for k in (0, -1, 1, -2, 2, -3, 3, -4, 4))
#: The μ_max claimed when Δ̇ has no bound that grows with μ (Δ constant): any μ up to this one.
MU_CAP = 1e6


def _symbol(system: System, value: object, what: str, request: CertificateRequest) -> sympy.Symbol:
    states = list(system.states)
    if value not in states:
        raise request_error(request, f"option {what} must name a state")
    assert isinstance(value, sympy.Symbol)
    return value


def _coefficients(sigma: sympy.Expr, states: list[sympy.Symbol], request: CertificateRequest) -> list[Any]:
    a = [sympy.diff(sigma, x) for x in states]
    linear = sum((c * x for c, x in zip(a, states, strict=True)), sympy.Integer(0))
    if not all(c.is_Rational for c in a) or sympy.expand(sigma - linear) != 0:
        raise request_error(request, "option sliding must be linear in the states (s = Σ aᵢxᵢ, rational aᵢ)")
    return a


def _law(rate: sympy.Expr, sigma: sympy.Expr, sg: sympy.Symbol, rt: sympy.Symbol) -> sympy.Expr:
    """``rate`` with sign(σ) → sg and sqrt(|σ|) → rt (for any argument equal to σ)."""
    def swap(e: sympy.Expr) -> sympy.Expr:
        if isinstance(e, sympy.sign) and sympy.expand(e.args[0] - sigma) == 0:
            return sg
        if isinstance(e, sympy.Pow) and e.exp == sympy.Rational(1, 2) and isinstance(e.base, sympy.Abs) \
                and sympy.expand(e.base.args[0] - sigma) == 0:
            return rt
        return e
    return sympy.expand(rate.replace(lambda e: swap(e) is not e, swap))


def _gains(system: System, request: CertificateRequest, f: list[sympy.Expr], sigma: sympy.Expr,
           delta: sympy.Expr, v: sympy.Symbol | None) -> dict[str, Fraction]:
    """The law's gains read off ṡ (and v̇), with the request's μ."""
    states = list(system.states)
    a = _coefficients(sigma, states, request)
    sg, rt = sympy.Dummy("sign"), sympy.Dummy("root")
    sdot = _law(sum((c * fi for c, fi in zip(a, f, strict=False) if c != 0), sympy.Integer(0)), sigma, sg, rt)
    rest = sympy.expand(sdot - delta)
    if v is None:
        rho = -rest.coeff(sg)
        if sympy.expand(rest + rho * sg) != 0 or not (rho.is_Rational and rho > 0):
            raise request_error(request, "the first-order law needs ṡ = −ρ·sign(s) + Δ with a rational "
                                         f"ρ > 0; here ṡ − Δ = {rest}")
        return {"rho": Fraction(str(rho))}
    k1, beta = -rest.coeff(rt * sg), rest.coeff(v)
    kappa = -_law(f[states.index(v)], sigma, sg, rt).coeff(sg)
    if sympy.expand(rest + k1 * rt * sg - beta * v) != 0 or \
            sympy.expand(_law(f[states.index(v)], sigma, sg, rt) + kappa * sg) != 0 or \
            not all(c.is_Rational and c > 0 for c in (k1, beta, kappa)):
        raise request_error(request, "the super-twisting law needs ṡ = −k1·sqrt(|s|)·sign(s) + β·v + Δ and "
                                     "v̇ = −k2·sign(s) with rational k1, β, k2 > 0 (s as the option sliding)")
    mu = number(system, request, "mu")  # without mu, generate() tries smaller ones too
    k1f, betaf, kappaf = (Fraction(str(c)) for c in (k1, beta, kappa))
    return {"alpha1": mu * k1f, "alpha2": 2 * mu * mu * betaf * kappaf, "mu": mu, "beta": betaf}


def _rescaled(gains: dict[str, Fraction], mu: Fraction) -> dict[str, Fraction]:
    """The same law read at the gain scale μ: α1/μ and α2/(2μ²) are the law's, fixed."""
    ratio = mu / gains["mu"]
    return {**gains, "alpha1": gains["alpha1"] * ratio, "alpha2": gains["alpha2"] * ratio ** 2, "mu": mu}


def _exogenous(f: list[sympy.Expr], states: list[sympy.Symbol], candidates: list[sympy.Symbol]
               ) -> list[sympy.Symbol]:
    """The largest set of ``candidates`` whose rates depend on themselves only."""
    chosen = list(candidates)
    while True:
        keep = [x for x in chosen if f[states.index(x)].free_symbols & set(states) <= set(chosen)]
        if keep == chosen:
            return chosen
        chosen = keep


def _jacobian(rows: list[sympy.Expr], variables: list[sympy.Symbol]) -> sympy.Matrix:
    return sympy.Matrix([[sympy.diff(r, x) for x in variables] for r in rows])


def _conserved(a: sympy.Matrix, request: CertificateRequest) -> sympy.Matrix:
    """A P ≻ 0 with AᵀP + PA = 0 (I when A is skew-symmetric)."""
    n = a.rows
    if a + a.T == sympy.zeros(n, n):
        return sympy.eye(n)
    syms = sympy.symbols(f"p0:{n * (n + 1) // 2}")
    it = iter(syms)
    p = sympy.zeros(n, n)
    for i in range(n):
        for j in range(i, n):
            p[i, j] = p[j, i] = next(it)
    sol = sympy.solve(list(a.T * p + p * a), syms, dict=True)
    if sol:
        cand = p.xreplace(sol[0]).xreplace({s: 1 for s in syms})
        if cand.is_positive_definite:
            return cand
    raise request_error(request, "the exogenous states' linear dynamics conserve no quadratic form eᵀPe "
                                 "(P ≻ 0, AᵀP + PA = 0): a Δ_t generator must be a conservative oscillator")


def _lyapunov(a: sympy.Matrix) -> sympy.Matrix:
    """The exact P of AᵀP + PA = −I."""
    n = a.rows
    syms = sympy.symbols(f"q0:{n * n}")
    p = sympy.Matrix(n, n, syms)
    sol = sympy.solve(list(a.T * p + p * a + sympy.eye(n)) + [p[i, j] - p[j, i] for i in range(n)
                                                              for j in range(n)], syms, dict=True)
    if not sol:
        raise GenerationFailed("the ISS block's A is not Hurwitz: AᵀP + PA = −I has no solution")
    return p.xreplace(sol[0])


def _up(x: float) -> Fraction:
    """A rational above ``x`` (0 stays 0), with room for the float's rounding."""
    return rounded(x * (1 + 1e-9), up=True)


def _sqrt_up(q: Any) -> Fraction:
    """A rational upper bound of √q (q ≥ 0 rational), checked exactly."""
    r = _up(math.sqrt(float(q)))
    while r * r < q:
        r *= Fraction(1000001, 1000000)
    return r


def _lambda_max_up(p: sympy.Matrix) -> Fraction:
    lam = _up(float(max(np.linalg.eigvalsh(np.array(p.evalf(), dtype=float)))))
    while not (sympy.Rational(lam.numerator, lam.denominator) * sympy.eye(p.rows) - p
               ).is_positive_semidefinite:
        lam *= Fraction(1001, 1000)
    return lam


def _matrix(m: sympy.Matrix) -> list[list[str]]:
    return [[rational_string(sympy.Rational(e)) for e in row] for row in m.tolist()]


def _starts(system: System, xs: list[sympy.Symbol], form: sympy.Matrix) -> list[Any]:
    """xᵀ·form·x at the starts of the system's scenarios."""
    out = []
    for sc_ in system.scenarios:
        vec = sympy.Matrix([sympy.nsimplify(sc_.initial[x.name]) if x.name in sc_.initial else 0 for x in xs])
        out.append((vec.T * form * vec)[0, 0])
    return out


def _block(states: list[sympy.Symbol], p: sympy.Matrix, level: Any, extra: dict[str, Any]) -> dict[str, Any]:
    inverse = p.inv()
    bounds = [rational_string(_sqrt_up(sympy.Rational(level) * inverse[i, i])) for i in range(p.rows)]
    return {"states": [x.name for x in states], "P": _matrix(p),
            "level": rational_string(sympy.Rational(level)),
            "bounds": bounds, **extra}


def _enclosures(st: sliding.Instance, boxes: list[Any]) -> dict[str, float]:
    """The largest upper bound of each enclosure over the boxes."""
    out: dict[str, float] = {}
    for box in boxes:
        try:
            with nb.working_precision():
                values = sliding.leaf_values(st, box)
        except (Undecidable, DomainError) as e:
            raise GenerationFailed(f"the perturbation or a rate cannot be enclosed on a box of Λ: {e}"
                                   ) from None
        for key, v in values.items():
            name = key.split(" ")[0]
            out[name] = max(out.get(name, 0.0), float(nb.bounds(nb.apply("abs", v))[1]))
    return out


def check_request(system: System, request: CertificateRequest) -> tuple[Any, ...]:
    """Read a ``sliding_mode`` request (checked before anything runs): s, Δ, v, the gains, z_s, c.

    Raises
    ------
    InputError
        Pointing at the ``certificate`` line: an ``at``, a missing or non-linear ``sliding``, a missing
        ``perturbation`` or one using the integral state, an ``integral`` that is not a state, dynamics
        that do not implement the law, or a ``mu`` or ``level`` that is not a positive rational.
    """
    if request.at is not None:
        raise request_error(request, "'sliding_mode' is about s = 0, not an equilibrium: drop 'at'")
    for key in ("sliding", "perturbation"):
        if key not in request.options or isinstance(request.options[key], str):
            raise request_error(request, f"'sliding_mode' needs {key} = … (an expression)")
    values = system.parameter_values()
    states = list(system.states)
    f = list(closed_loop(system, request))
    sigma = sympy.expand(sympy.sympify(request.options["sliding"]).xreplace(values))
    delta = sympy.sympify(request.options["perturbation"]).xreplace(values)
    v = _symbol(system, request.options["integral"], "integral", request) if "integral" in request.options \
        else None
    if v is not None and v in delta.free_symbols:
        raise request_error(request, "the perturbation must not depend on the integral state")
    gains = _gains(system, request, f, sigma, delta, v)
    a = _coefficients(sigma, states, request)
    acting = [x for x, c in zip(states, a, strict=True) if c != 0 and f[states.index(x)].has(sympy.sign)]
    zs = acting[0] if acting else [x for x, c in zip(states, a, strict=True) if c != 0][-1]
    return f, sigma, delta, v, gains, a, zs, number(system, request, "level")


def generate(system: System, request: CertificateRequest) -> Generated:
    """The ``sliding_mode`` certificate of the law the system's dynamics implement (see
    :func:`check_request`)."""
    f, sigma, delta, v, gains, a, zs, level = check_request(system, request)
    states = list(system.states)
    c = sympy.Rational(level.numerator, level.denominator)
    others = [x for x in states if x not in (zs, v)]
    exo = _exogenous(f, states, [x for x in others if a[states.index(x)] == 0])
    iss = [x for x in others if x not in exo]
    blocks_exo, blocks_iss, constraints = [], [], []
    if exo:
        p = _conserved(_jacobian([f[states.index(x)] for x in exo], exo), request)
        given = number(system, request, "exogenous_level")
        r = sympy.Rational(given.numerator, given.denominator) if given is not None else \
            max([sympy.Integer(1), *_starts(system, exo, p)])
        blocks_exo.append(_block(exo, p, r, {}))
        constraints.append((sympy.expand((sympy.Matrix(exo).T * p * sympy.Matrix(exo))[0, 0]), r))
    if iss:
        jac = _jacobian([f[states.index(x)] for x in iss], states)
        b = jac[:, states.index(zs)] / a[states.index(zs)]
        amat = jac[:, [states.index(x) for x in iss]] - b * sympy.Matrix([[a[states.index(x)] for x in iss]])
        p = _lyapunov(amat)
        lam = _lambda_max_up(p)
        pb2 = ((p * b).T * (p * b))[0, 0]
        need = 4 * sympy.Rational(lam.numerator, lam.denominator) * pb2 * c ** 2
        r = max([need * sympy.Rational(101, 100), *_starts(system, iss, p)])
        r = sympy.Rational(rational_string(_up(float(r))))
        blocks_iss.append(_block(iss, p, r, {"A": _matrix(amat), "B": [rational_string(sympy.Rational(e))
                                                                       for e in b], "q": "1",
                                             "lambda_max": rational_string(lam)}))
        constraints.append((sympy.expand((sympy.Matrix(iss).T * p * sympy.Matrix(iss))[0, 0]), r))
    law = "super_twisting" if v is not None else "first_order"
    base: dict[str, Any] = {
        "law": law, "sliding": to_kernel(sigma), "state": zs.name, "integral": None if v is None else v.name,
        "perturbation": to_kernel(delta), "level": rational_string(level), "exogenous": blocks_exo,
        "iss": blocks_iss, "constants": {k: "1" for k in sliding.LAWS[law][2]}, "P_s": None,
        "lambda_max": None, "zeta_bound": None, "eta": None, "mu_max": None, "cover": "bounds"}
    evidence: dict[str, Any] = {"exogenous": [x.name for x in exo], "iss": [x.name for x in iss],
                                "sliding_state": zs.name}
    scales = [Fraction(0)] if v is None else [gains["mu"]] if "mu" in request.options else SCALES
    for mu in scales:
        try:
            cert = _certificate(system, request, dict(base), gains if v is None else _rescaled(gains, mu),
                                evidence)
            break
        except GenerationFailed:
            if mu == scales[-1]:
                raise
    certified = _certified_set(cert["instantiation"], cert["claims"], sigma, delta, v, constraints, iss,
                               states)
    return Generated(cert, evidence, certified)


def _certificate(system: System, request: CertificateRequest, inst: dict[str, Any],
                 gains: dict[str, Fraction], evidence: dict[str, Any]) -> dict[str, Any]:
    """The certificate at the gains' scale μ: P_s, the cover and its constants, μ_max and the claims."""
    law = inst["law"]
    theorem = SUPER_TWISTING if law == "super_twisting" else FIRST_ORDER
    inst["gains"] = {k: rational_string(g) for k, g in gains.items()}
    c = sympy.Rational(inst["level"])
    if law == "super_twisting":
        a1, a2 = (sympy.Rational(gains[k].numerator, gains[k].denominator) for k in ("alpha1", "alpha2"))
        ps = _lyapunov(sympy.Matrix([[-a1, 1], [-a2, 0]]) / 2)
        k = c * ps.det() / ps[1, 1]
        inst.update(P_s=_matrix(ps), lambda_max=rational_string(_lambda_max_up(ps)),
                    zeta_bound=rational_string(_sqrt_up(k * ps.inv()[1, 1])), eta=rational_string(ETA),
                    mu_max="1")
    cert = {"id": certificate_id(request), "kind": "sliding_mode", "name": request.name,
            "theorem": {"name": theorem, "citation": CITATIONS[theorem]}, "instantiation": inst, "claims": {},
            "obligations": [{"name": o, "method": "rigorous", "hint": {}} for o in sliding.LAWS[law][3]]}
    st = read_back(sliding.instantiate, cert, sc.read_system(system.canonical()))
    tree, boxes = uniform_cover(sliding.box(st), int(number(system, request, "bisections")))
    est = _enclosures(st, boxes)
    constants = {key: _up(est[key]) for key in sliding.LAWS[law][2]}
    inst.update(constants={key: rational_string(q) for key, q in constants.items()}, cover=tree)
    evidence.update(enclosures=est, leaves=len(boxes))
    if law == "first_order" and gains["rho"] <= constants["delta"]:
        raise GenerationFailed(_too_strong(st, boxes, gains["rho"], constants["delta"]))
    cert["claims"] = _first_order(inst, gains, constants) if law == "first_order" else \
        _super_twisting(inst, gains, constants, evidence)
    return cert


def _too_strong(st: sliding.Instance, boxes: list[Any], rho: Fraction, delta: Fraction) -> str:
    """Why ρ > δ was not proved: a point of Λ (a leaf's midpoint inside every block's set) where |Δ| ≥ ρ
    if there is one, else the bound that the cover found."""
    inside = st.block_states()
    best: tuple[float, dict[str, float]] = (-1.0, {})
    for box in boxes:
        mid = [nb.div(nb.add(lo, hi), fmpq(2)) for lo, hi in box[:len(inside) + 1]]
        point = dict(zip(inside, mid, strict=False))
        if any(sum(b.P[i, j] * point[x] * point[y] for i, x in enumerate(b.states)
                   for j, y in enumerate(b.states)) > b.level for b in st.blocks()):
            continue
        value = float(abs(nb.to_arb(sliding.leaf_values(st, [(m, m) for m in mid])["delta"]).mid()))
        if value > best[0]:
            best = (value, {**{x: float(m) for x, m in point.items()}, "s": float(mid[-1])})
    if best[0] >= rho:
        where = ", ".join(f"{x} = {v:.4g}" for x, v in best[1].items())
        return (f"ρ = {rho} is not above |Δ|: at the point {where} of Λ, |Δ| = {best[0]:.6g}, so the "
                "hypothesis ρ > δ of the theorem fails")
    return (f"ρ = {rho} is not above δ = {float(delta):.6g}, the bound of |Δ| on Λ found by the cover (the "
            f"largest |Δ| at the cover's points is {best[0]:.6g}): a finer cover (option bisections) may "
            "lower δ")


def _first_order(inst: dict[str, Any], gains: dict[str, Fraction], constants: dict[str, Fraction]
                 ) -> dict[str, str]:
    c = Fraction(inst["level"])
    t = c / (gains["rho"] - constants["delta"])
    return {"s_max": rational_string(c), "delta": rational_string(constants["delta"]),
            "reaching_time": rational_string(t)}


def _super_twisting(inst: dict[str, Any], gains: dict[str, Fraction], constants: dict[str, Fraction],
                    evidence: dict[str, Any]) -> dict[str, str]:
    ps = [[Fraction(x) for x in row] for row in inst["P_s"]]
    m = np.array([[2 * ps[0][1], ps[1][1]], [ps[1][1], 0]], dtype=float)
    theta = float(1 - ETA) / max(abs(np.linalg.eigvalsh(m)))
    r0, r1 = float(constants["drift"]), float(constants["loop"])
    denominator = r1 + math.sqrt(r1 * r1 + 4 * r0 * theta)  # the root of r0·μ² + r1·μ = θ, no cancellation
    root = min(2 * theta / denominator, MU_CAP) if denominator > 0 else MU_CAP
    mu_max = rounded(root * (1 - 1e-6), up=False)
    evidence["mu_max_float"] = root
    if gains["mu"] > mu_max:
        raise GenerationFailed(f"μ = {gains['mu']} is above μ_max = {float(mu_max):.6g}, the largest gain "
                               "scale for which the bounds on Λ prove the super-twisting inequality "
                               f"(η = {ETA}): the perturbation's derivative is too large for the law's gains")
    inst["mu_max"] = rational_string(mu_max)
    c = Fraction(inst["level"])
    k = c * (ps[0][0] * ps[1][1] - ps[0][1] ** 2) / ps[1][1]
    lam, mu = Fraction(inst["lambda_max"]), gains["mu"]
    t = _sqrt_up(4 * mu * mu * lam * k / (ETA * ETA))
    return {"P_s": inst["P_s"], "k": rational_string(k), "s_max": inst["level"],
            "v_max": rational_string(Fraction(inst["zeta_bound"]) / mu),
            **{key: rational_string(q) for key, q in constants.items()}, "mu_max": inst["mu_max"],
            "eta": inst["eta"], "reaching_time": rational_string(t)}


def _certified_set(inst: dict[str, Any], claims: dict[str, Any], sigma: sympy.Expr, delta: sympy.Expr,
                   v: sympy.Symbol | None, constraints: list[Any], iss: list[sympy.Symbol],
                   states: list[sympy.Symbol]) -> CertifiedSet:
    """What the simulation double-check samples: Λ, and what the statement claims there."""
    def q(x: Any) -> sympy.Rational:
        return sympy.Rational(str(x))
    gains = inst["gains"]
    phi = sympy.sqrt(sympy.Abs(sigma)) * sympy.sign(sigma)
    if v is None:
        big_v, level, w = sympy.Abs(sigma), q(inst["level"]), None
        control = -q(gains["rho"]) * sympy.sign(sigma)
    else:
        ps = [[q(x) for x in row] for row in inst["P_s"]]
        mu, beta = q(gains["mu"]), q(gains["beta"])
        w = beta * v + delta
        big_v = ps[0][0] * sympy.Abs(sigma) + 2 * ps[0][1] * mu * w * phi + ps[1][1] * mu ** 2 * w ** 2
        level = q(claims["k"])
        control = -q(gains["alpha1"]) / mu * phi + beta * v
    half = {x: float(Fraction(b)) for blk in inst["exogenous"] + inst["iss"]
            for x, b in zip(blk["states"], blk["bounds"], strict=True)}
    a = {x.name: float(sympy.diff(sigma, x)) for x in states}
    zs = inst["state"]
    half[zs] = (float(Fraction(inst["level"])) + sum(abs(a[x]) * b for x, b in half.items())) / abs(a[zs])
    if v is not None:  # |βv| ≤ |βv + Δ| + |Δ|
        half[v.name] = (float(Fraction(claims["v_max"])) + float(Fraction(claims["delta"]))) / float(beta)
    box = {x: (-half[x.name], half[x.name]) for x in states}
    claim = SlidingClaim(s=sigma, w=w, constraints=tuple((e, q(r)) for e, r in constraints),
                         reaching_time=q(claims["reaching_time"]), control=control,
                         converging=tuple(iss))
    return CertifiedSet(V=big_v, equilibrium={x: sympy.Integer(0) for x in states}, level=level,
                        box=box, claim="sliding", sliding=claim)
