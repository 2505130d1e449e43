"""Model-following certificates (``model_following``): the process loop's time-scaled high gain against a
bounded perturbation, and the peaking bounds of model following against high gain (seed 002 §3.2).

The chains, the LQR gain K and the time-scaled gain K_ε = K·D⁻¹/ε come from the linearizing law of the same
outputs (``certify.generators.linearizing_law``, with the request's ``extend``, ``Q``, ``R`` and
``high_gain = epsilon``). P is the robust Lyapunov LMI's (``certify.solvers.lmi.robust_lyapunov``: the
largest q/(2‖PB‖) at a fraction of A − BK's decay rate, the fraction of :data:`FRACTIONS` with the largest
σ), rounded; λ, q, p_min, p_max, β and κ are the float values rounded to 6 digits, outwards, until the
kernel's exact test holds, and ε*, σ and r follow from them exactly. P_M is the peak LMI's
(``peak_lyapunov``), rounded; the peaking bounds M_j and H_j are rounded up from floats (the kernel checks
them with balls). With the option ``mismatch`` (a parameter, its plant value ``actual``, the ``region`` X
and ``extension_box``), the certificate gets a ``mismatch`` block: the bounds m of Δ on X are the kernel's
own enclosures rounded up, and P is the mismatch LMI's (``mismatch_lyapunov``: the smallest r = γ/(σ·s),
not the largest ε*), see :func:`_mismatched`.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Callable, Iterator
from fractions import Fraction
from typing import Any

import numpy as np
import scipy.linalg
import sympy

from certify.certified_sets import TrackingClaim
from certify.dsl import CertificateRequest, System, from_kernel
from certify.dsl.requests import number, numbers, request_error
from certify.generators import linearizing_law
from certify.generators.base import Generated, GenerationFailed, certificate_id
from certify.generators.exact import rational_string, rounded
from certify.generators.lmi import DENOMINATORS, decrease
from certify.kernel import model_following
from certify.kernel import numbers as nb
from certify.kernel import schema as sc
from certify.kernel.errors import FormatError, Undecidable
from certify.kernel.linalg import chains
from certify.kernel.obligations import Outcome
from certify.kernel.statements import MODEL_FOLLOWING
from certify.solvers.lmi import max_decay_rate, mismatch_lyapunov, peak_lyapunov, robust_lyapunov
from certify.solvers.rounding import is_psd_exact, round_matrix

CITATION = ("seed 002 §3.2 (model-following control, (3.14)-(3.18)); H. K. Khalil, Nonlinear Systems, 3rd "
            "ed., Lemma 3.4 (comparison lemma) and §9.2 (ultimate boundedness of perturbed systems)")
_LAW_OPTIONS = ("outputs", "extend", "Q", "R")
_MISMATCH_OPTIONS = ("mismatch", "actual", "region", "extension_box")
MISMATCH_FRACTIONS = (0.25, 0.5, 0.75)  # of A − BK's decay rate, required of P under a mismatch
MISMATCH_ROUNDINGS = 8  # the first denominators of DENOMINATORS tried for it (the smallest r is kept)
FRACTIONS = (0.1, 0.25, 0.5)  # of A − BK's decay rate, required of P in the LMI (σ is the best of them)

Matrix = list[list[Fraction]]


def _linearizing_request(request: CertificateRequest) -> CertificateRequest:
    """The ``linearizing_law`` request whose designs are this one's K and K_ε."""
    options = {k: v for k, v in request.options.items() if k in _LAW_OPTIONS}
    options["high_gain"] = request.options["epsilon"]
    locs = {k: v for k, v in request.option_locs.items() if k in options or k == "epsilon"}
    if "epsilon" in locs:
        locs["high_gain"] = locs.pop("epsilon")
    return dataclasses.replace(request, kind="linearizing_law", options=options, option_locs=locs, name=None)


def check_request(system: System, request: CertificateRequest) -> None:
    """Refuse, before any work, a request that cannot be answered as written (an InputError on its line)."""
    if not system.inputs:
        raise request_error(request, "'model_following' needs at least one input")
    if system.feedback:
        raise request_error(request, "'model_following' designs both loops itself: the system must have no "
                                     "feedback laws")
    if request.at is None:
        raise request_error(request, "'model_following' needs 'at EQUILIBRIUM': the set point of the chains")
    linearizing_law.check_request(system, _linearizing_request(request))
    given = [k for k in _MISMATCH_OPTIONS if k in request.options]
    if given and "mismatch" not in given:
        raise request_error(request, f"'{given[0]}' describes a model mismatch: give 'mismatch' too")
    if "mismatch" in given:
        name, region = request.options["mismatch"], request.options.get("region")
        if name not in {p.name for p in system.parameters}:
            raise request_error(request, f"mismatch = \"{name}\" names no parameter of the system")
        if "actual" not in given or not isinstance(region, str):
            raise request_error(request, "a mismatch needs 'actual' (the plant's value) and 'region' (the "
                                         "box X of the states, a declared region)")
        if region not in system.regions:
            raise request_error(request, f"no region '{region}' is declared")
        missing = [s.name for s in system.states if s.name not in system.regions[region].bounds]
        if missing:
            raise request_error(request, f"region '{region}' must bound every state, not only some: "
                                         f"{', '.join(missing)} unbounded")
        if number(system, request, "delta"):
            raise request_error(request, "with a mismatch, delta must be 0: the kernel bounds the mismatch")


def _matrix(rows: list[list[str]]) -> Matrix:
    """A certificate's matrix of rational strings as Fractions."""
    return [[Fraction(x) for x in row] for row in rows]


def _strings(m: Matrix) -> list[list[str]]:
    """A matrix of Fractions as the certificate's rational strings."""
    return [[rational_string(x) for x in row] for row in m]


def _floats(m: Matrix) -> np.ndarray:
    """A matrix of Fractions in floats."""
    return np.array([[float(x) for x in row] for row in m])


def _product(x: Matrix, y: Matrix) -> Matrix:
    """x·y, exactly."""
    return [[sum((x[i][t] * y[t][j] for t in range(len(y))), Fraction(0)) for j in range(len(y[0]))]
            for i in range(len(x))]


def _proved(x: float, up: bool, holds: Callable[[Fraction], bool]) -> Fraction:
    """The 6-digit rational next to ``x`` (above it when ``up``) that ``holds``, moving outwards by a
    millionth until it does (the float is a guess, the exact test decides)."""
    q = rounded(x, up)
    for _ in range(60):
        if holds(q):
            return q
        q = rounded(float(q) * (1 + 1e-6) ** (1 if up else -1) + (1e-300 if up else 0), up)
    raise GenerationFailed(f"no rational near {x:.6g} passes the kernel's exact test")


def _shifted(m: Matrix, k: Fraction, p: Matrix) -> Matrix:
    """m − k·p, exactly (with m = −(AᵀP + PA): −(AᵀP + PA + k·P), :func:`decrease` at α = k/2)."""
    return [[x - k * y for x, y in zip(row, prow, strict=True)] for row, prow in zip(m, p, strict=True)]


def _psd(m: Matrix, k: Fraction, sign: int) -> bool:
    """sign·(m − k·I) ⪰ 0, exactly."""
    return is_psd_exact([[sign * (x - k * int(i == j)) for j, x in enumerate(row)]
                         for i, row in enumerate(m)])


def _widths(system: System, request: CertificateRequest, r: list[int]) -> list[Fraction]:
    """The initial error box: one half-width per coordinate of the chains, or one per derivative order of
    a chain (the same for every chain)."""
    w = numbers(system, request, "initial_error") or []
    if len(w) == sum(r):
        return w
    if all(len(w) == ri for ri in r):
        return [x for _ in r for x in w]
    raise GenerationFailed(f"initial_error has {len(w)} half-widths: it needs {sum(r)}, or one per "
                           f"derivative of each chain (the relative degrees are {r})")


def _closed(a: Matrix, b: Matrix, k: Matrix) -> Matrix:
    """A − BK, exactly."""
    bk = _product(b, k)
    return [[x - y for x, y in zip(ra, rb, strict=True)] for ra, rb in zip(a, bk, strict=True)]


def _gains(k: Matrix, p: Matrix) -> list[float]:
    """√(K_j·P⁻¹·K_jᵀ) in floats."""
    inv = np.linalg.inv(_floats(p))
    return [math.sqrt(float(row @ inv @ row)) for row in _floats(k)]


def _normalised(p_float: np.ndarray) -> Iterator[Matrix]:
    """P scaled to entries ≤ 1 and rounded, on the denominators of :data:`DENOMINATORS` in turn."""
    for denominator in DENOMINATORS:
        yield round_matrix(p_float / np.abs(p_float).max(), denominator)


def _model_matrix(a: Matrix, b: Matrix, k: Matrix, widths: list[Fraction]) -> Matrix:
    """P_M ≻ 0 with (A − BK)ᵀP_M + P_M(A − BK) ⪯ 0 exactly, from the LMI whose ellipsoid through the box's
    corner keeps |K_j x| smallest (the model loop's peak), rounded."""
    exact = _closed(a, b, k)
    closed = _floats(exact)
    p_float = peak_lyapunov(closed, _floats(k), np.array([float(w) for w in widths]))
    if p_float is not None:  # + μ·P0 (A_clᵀP0 + P0·A_cl = −I) lifts the solver's slightly violated decrease
        p0 = scipy.linalg.solve_continuous_lyapunov(closed.T, -np.eye(len(closed)))
        worst = np.linalg.eigvalsh(-(closed.T @ p_float + p_float @ closed))[0]
        p_float = p_float + (10 * max(0.0, -worst) + 1e-6 * np.abs(p_float).max() / np.abs(p0).max()) * p0
        for p in _normalised(p_float):
            if is_psd_exact(p, strict=True) and is_psd_exact(decrease(exact, p, Fraction(0))):
                return p
    raise GenerationFailed("no Lyapunov matrix P_M of A − BK for the model loop's peak was found and proved")


def _level(p: Matrix, widths: list[Fraction]) -> float:
    """Σ|P_ij|·w_i·w_j, the kernel's bound of eᵀPe on the box."""
    return float(sum(abs(p[i][j]) * wi * wj for i, wi in enumerate(widths) for j, wj in enumerate(widths)))


def _rate(c: dict[str, Fraction], lipschitz: Fraction, eps: Fraction) -> Fraction:
    """σ = (1 − 2Lβε/q)·λ/ε, the kernel's decay rate (≤ 0: ε is not below ε*)."""
    return (1 - 2 * lipschitz * c["beta"] * eps / c["q"]) * c["lambda"] / eps


def _proved_constants(exact: Matrix, b: Matrix, p: Matrix) -> dict[str, Fraction] | None:
    """λ, q, p_min, p_max and β of the rounded P for the closed loop ``exact`` = A − BK, from their float
    values, each proved exactly as the kernel will; ``None`` when P or Q = −((A − BK)ᵀP + P(A − BK)) is not
    definite in floats or a proof fails."""
    closed, pf, minus_q = _floats(exact), _floats(p), decrease(exact, p, Fraction(0))
    eig, q_low = np.linalg.eigvalsh(pf), np.linalg.eigvalsh(_floats(minus_q))[0]
    if eig[0] <= 0 or q_low <= 0:
        return None
    pb = _product(p, b)
    pbpb = [[sum((row[i] * row[j] for row in pb), Fraction(0)) for j in range(len(b[0]))]
            for i in range(len(b[0]))]  # BᵀP²B
    low, high = 1 - 1e-6, 1 + 1e-6
    try:
        return {"lambda": _proved(max_decay_rate(closed, pf) * low, False,
                                  lambda x: x > 0 and is_psd_exact(_shifted(minus_q, 2 * x, p))),
                "q": _proved(q_low * low, False, lambda x: x > 0 and _psd(minus_q, x, 1)),
                "p_min": _proved(eig[0] * low, False, lambda x: x > 0 and _psd(p, x, 1)),
                "p_max": _proved(eig[-1] * high, True, lambda x: _psd(p, x, -1)),
                "beta": _proved(float(np.linalg.norm(_floats(pb), 2)) * high, True,
                                lambda x: _psd(pbpb, x ** 2, -1))}
    except GenerationFailed:
        return None


def _constants(a: Matrix, b: Matrix, k: Matrix, fraction: float) -> tuple[Matrix, dict[str, Fraction]] | None:
    """P from the robust Lyapunov LMI at ``fraction`` of A − BK's float decay rate, rounded, with λ, q,
    p_min, p_max and β proved exactly; ``None`` when the LMI or a rounding fails."""
    exact = _closed(a, b, k)
    closed = _floats(exact)
    rate = -max(np.linalg.eigvals(closed).real)
    p_float = robust_lyapunov(closed, _floats(b), fraction * rate) if rate > 0 else None
    if p_float is None:
        return None
    for p in _normalised(p_float):
        c = _proved_constants(exact, b, p)
        if c is not None:
            return p, c
    return None


def _best_constants(a: Matrix, b: Matrix, k: Matrix, lipschitz: Fraction,
                    eps: Fraction) -> tuple[Matrix, dict[str, Fraction]]:
    """The P and constants of :data:`FRACTIONS` with the largest σ at ``eps``, which must be below ε*."""
    found = [x for x in (_constants(a, b, k, f) for f in FRACTIONS) if x is not None]
    if not found:
        raise GenerationFailed("no Lyapunov matrix P of A − BK with ‖PB‖ bounded was found and proved")
    p, c = max(found, key=lambda pc: _rate(pc[1], lipschitz, eps))
    lb = lipschitz * c["beta"]
    if lb and not 2 * lb * eps < c["q"]:
        raise GenerationFailed(f"ε = {float(eps):.6g} is not below ε* = q/(2Lβ) = "
                               f"{float(c['q'] / (2 * lb)):.6g}: the theorem gives no bound at this ε")
    return p, c


def _bounds(c: dict[str, Fraction], delta: Fraction, lipschitz: Fraction, eps: Fraction,
            mismatch: dict[str, Any] | None) -> dict[str, str | None]:
    """The claims ε*, σ, r and κ as the kernel computes them (κ: the 6-digit rational ≥ √(p_max/p_e), p_e
    = p_min, or s² under a mismatch, where r = γ/(σ·s))."""
    lb = lipschitz * c["beta"]
    sigma = _rate(c, lipschitz, eps)
    p_e = c["p_min"] if mismatch is None else Fraction(mismatch["sqrt_p_e"]) ** 2
    kappa = _proved(math.sqrt(c["p_max"] / p_e) * (1 + 1e-9), True, lambda x: x ** 2 * p_e >= c["p_max"])
    bound = c["beta"] * delta / (sigma * c["p_min"]) if mismatch is None else \
        Fraction(mismatch["gamma"]) / (sigma * Fraction(mismatch["sqrt_p_e"]))
    return {"eps_star": rational_string(c["q"] / (2 * lb)) if lb else None,
            "decay_rate": rational_string(sigma), "ultimate_bound": rational_string(bound),
            "overshoot": rational_string(kappa)}


def _peaks(k: Matrix, p: Matrix, p_model: Matrix, w: float, eps: Fraction, widths: list[Fraction],
           r: list[int]) -> dict[str, list[Fraction]]:
    """M_j = √(c(P_M, w)·g_j(P_M)) + √g_j(P)·W/ε and H_j = √g_j(P)·(√c(P, D⁻¹w) + W)/ε, rounded up."""
    scaling = [eps ** (ri - 1 - j) for ri in r for j in range(ri)]
    scaled = [x / d for x, d in zip(widths, scaling, strict=True)]
    c0, c_eps = math.sqrt(_level(p_model, widths)), math.sqrt(_level(p, scaled))
    g, g_model = (_gains(k, m) for m in (p, p_model))
    return {"model_following": [rounded((gm * c0 + gj * w / float(eps)) * (1 + 1e-6), up=True)
                                for gm, gj in zip(g_model, g, strict=True)],
            "high_gain": [rounded(gj * (c_eps + w) / float(eps) * (1 + 1e-6), up=True) for gj in g]}


def _region(system: System, request: CertificateRequest, law: dict[str, Any]) -> dict[str, list[str]]:
    """X: the declared region's box of the plant's states, and [−b, b] for each extension state (b =
    ``extension_box``)."""
    values = system.parameter_values()
    bounds = system.regions[str(request.options["region"])].bounds
    box = {s.name: [rational_string(Fraction(str(sympy.nsimplify(e.xreplace(values)))))
                    for e in bounds[s.name]] for s in system.states}
    half = number(system, request, "extension_box")
    assert half is not None
    ext = law["extension"]
    return box | {x: [rational_string(-half), rational_string(half)] for x in (ext["states"] if ext else [])}


def _mismatch_constants(p: Matrix, exact: Matrix, b: Matrix, w: list[Fraction], scaling: list[Fraction]
                        ) -> tuple[Matrix, dict[str, Fraction], Fraction, Fraction] | None:
    """P with λ, q, p_min, p_max, β, γ ≥ √c(P, w) and s with P ⪰ s²·D², each proved exactly; ``None`` when
    a proof fails."""
    c = _proved_constants(exact, b, p)
    level = sum((abs(p[i][j]) * wi * wj for i, wi in enumerate(w) for j, wj in enumerate(w)), Fraction(0))
    d_inv = np.diag([1 / float(x) for x in scaling])
    low = float(np.linalg.eigvalsh(d_inv @ _floats(p) @ d_inv)[0])
    if c is None or low <= 0:
        return None

    def scaled(x: Fraction) -> bool:
        return x > 0 and is_psd_exact([[pij - (x * scaling[i]) ** 2 * (i == j) for j, pij in enumerate(row)]
                                       for i, row in enumerate(p)])
    try:
        return (p, c, _proved(math.sqrt(level) * (1 + 1e-9), True, lambda x: x ** 2 >= level),
                _proved(math.sqrt(low) * (1 - 1e-6), False, scaled))
    except GenerationFailed:
        return None


def _mismatched(system: System, request: CertificateRequest, law: dict[str, Any], a: Matrix, b: Matrix,
                k: Matrix, eps: Fraction, lipschitz: Fraction
                ) -> tuple[Matrix, dict[str, Fraction], dict[str, Any]]:
    """P, its constants and the ``mismatch`` block: the bounds m ≥ |Δ_c| on X from the kernel's own
    enclosures (:func:`certify.kernel.model_following.enclosures`), rounded up; P of
    :func:`certify.solvers.lmi.mismatch_lyapunov` at the fraction of :data:`MISMATCH_FRACTIONS` and the
    rounding with the smallest r; γ ≥ √c(P, D⁻¹m) and s with P ⪰ s²·D², each proved exactly as the
    kernel will."""
    r = list(law["relative_degree"])
    block: dict[str, Any] = {
        "parameter": request.options["mismatch"],
        "actual": rational_string(Fraction(number(system, request, "actual") or 0)),
        "outputs": law["outputs"], "extension": law["extension"], "region": _region(system, request, law),
        "bounds": ["0"] * sum(r), "gamma": "0", "sqrt_p_e": "1"}
    try:
        mm = model_following.read_mismatch(block, "mismatch", sc.read_system(system.canonical()), r)
        enclosed = model_following.enclosures(mm, r)
    except (FormatError, Undecidable, Outcome) as e:
        raise GenerationFailed(f"the mismatch is not bounded on the region: {e}") from None
    bounds = [Fraction(0) if nb.sign(v) == 0 else rounded(float(nb.to_arb(v).abs_upper()) * (1 + 1e-6), True)
              for v in enclosed]
    scaling = [eps ** (ri - 1 - j) for ri in r for j in range(ri)]
    w = [x / d for x, d in zip(bounds, scaling, strict=True)]
    exact = _closed(a, b, k)
    closed = _floats(exact)
    rate = -max(np.linalg.eigvals(closed).real)
    found = []
    for fraction in MISMATCH_FRACTIONS:
        p_float = mismatch_lyapunov(closed, np.array([float(x) ** 2 for x in scaling]),
                                    np.array([float(x) for x in w]), fraction * rate)
        proved = (_mismatch_constants(p, exact, b, w, scaling) for p in
                  ([] if p_float is None else itertools.islice(_normalised(p_float), MISMATCH_ROUNDINGS)))
        found += [x for x in proved if x is not None and _rate(x[1], lipschitz, eps) > 0]
    best = min(found, key=lambda x: x[2] / (_rate(x[1], lipschitz, eps) * x[3]), default=None)
    if best is None:
        raise GenerationFailed("no Lyapunov matrix P for the mismatch's ultimate bound was found and proved")
    p, c, gamma, root = best
    return p, c, block | {"bounds": [rational_string(x) for x in bounds], "gamma": rational_string(gamma),
                          "sqrt_p_e": rational_string(root)}


def generate(system: System, request: CertificateRequest) -> Generated:
    """The ``model_following`` certificate of the system's outputs (or the option ``outputs``)."""
    check_request(system, request)
    law = linearizing_law.generate(system, _linearizing_request(request)).certificate["instantiation"]
    r = list(law["relative_degree"])
    designs = {d["name"]: d for d in law["designs"]}
    k, k_eps = _matrix(designs["lqr"]["gain"]), _matrix(designs["high_gain"]["gain"])
    eps, delta, lipschitz = (number(system, request, key) for key in ("epsilon", "delta", "lipschitz"))
    assert eps is not None and delta is not None and lipschitz is not None  # required, or defaults
    widths = _widths(system, request, r)
    a, b = (_matrix([[str(x) for x in row] for row in m.tolist()]) for m in chains(r))
    mismatch = None
    if "mismatch" in request.options:
        p, c, mismatch = _mismatched(system, request, law, a, b, k, eps, lipschitz)
        w = float(Fraction(mismatch["gamma"]) / _rate(c, lipschitz, eps))
    else:
        p, c = _best_constants(a, b, k, lipschitz, eps)
        w = float(c["beta"] * delta / _rate(c, lipschitz, eps)) / math.sqrt(c["p_min"])
    bounds = _bounds(c, delta, lipschitz, eps, mismatch)
    p_model = _model_matrix(a, b, k, widths)
    peaks = {key: [rational_string(x) for x in v]
             for key, v in _peaks(k, p, p_model, w, eps, widths, r).items()}
    start = [sum((abs(x) * wi for x, wi in zip(row, widths, strict=True)), Fraction(0)) for row in k_eps]
    inst: dict[str, Any] = {
        "equilibrium": request.at, "relative_degree": r, "gain": designs["lqr"]["gain"],
        "epsilon": rational_string(eps), "high_gain": designs["high_gain"]["gain"],
        "perturbation": {"delta": rational_string(delta), "lipschitz": rational_string(lipschitz)},
        "P": _strings(p), "P_model": _strings(p_model),
        "constants": {key: rational_string(v) for key, v in c.items()},
        "overshoot": bounds["overshoot"],
        "initial_error": [rational_string(x) for x in widths], "peaks": peaks,
        **({} if mismatch is None else {"mismatch": mismatch})}
    claims = {**bounds,
              "peak_model_following": peaks["model_following"], "peak_high_gain": peaks["high_gain"],
              "peak_high_gain_start": [rational_string(x) for x in start]}
    cert = {"id": certificate_id(request), "kind": "model_following", "name": request.name,
            "theorem": {"name": MODEL_FOLLOWING, "citation": CITATION}, "instantiation": inst,
            "claims": claims,
            "obligations": [{"name": o, "method": "rigorous" if o == "peaking" else "exact", "hint": {}}
                            for o in (model_following.ORDER if mismatch is None else
                                      model_following.ORDER_MISMATCH)]}
    closed = _floats(a) - _floats(b) @ _floats(k)
    evidence = {"closed_loop_eigenvalues": sorted(float(z.real) for z in np.linalg.eigvals(closed))}
    return Generated(cert, evidence, tracking=_tracking(system, request, law, inst, claims))


def _rationals(rows: list[list[str]]) -> tuple[tuple[sympy.Rational, ...], ...]:
    return tuple(tuple(sympy.Rational(x) for x in row) for row in rows)


def _tracking(system: System, request: CertificateRequest, law: dict[str, Any], inst: dict[str, Any],
              claims: dict[str, Any]) -> TrackingClaim:
    """The certificate's bounds set on the plant: the extended plant, the linearizing law and the chart ξ(x)
    (read from the linearizing_law instantiation's kernel texts), for the simulation double-check."""
    values = system.parameter_values()
    ext = law["extension"]
    chain = [sympy.Symbol(name, real=True) for name in (ext["states"] if ext else [])]
    states = [*system.states, *chain]
    symbols = {s.name: s for s in states} | {u.name: u for u in system.inputs}
    symbols |= {p.name: p.symbol for p in system.parameters}
    rates = list(system.dynamics)
    inputs = list(system.inputs)
    extension = None
    if ext is not None:
        new_input = sympy.Symbol(ext["input_name"], real=True)
        symbols[new_input.name] = new_input
        extended = symbols[ext["input"]]
        psi = from_kernel(ext["law"], symbols).xreplace(values)
        rates = [rate.xreplace({extended: psi}) for rate in rates]
        extension = (extended, psi)
        rates += [*chain[1:], new_input]
        inputs = [new_input if u == extended else u for u in inputs]
    law_inputs = [sympy.Symbol(name, real=True) for name in law["law"]["inputs"]]
    symbols |= {v.name: v for v in law_inputs}
    drift = sympy.Matrix([rate.xreplace(values).xreplace({u: 0 for u in inputs}) for rate in rates])
    chart = []
    for text, ri in zip(law["outputs"], law["relative_degree"], strict=True):
        h = from_kernel(text, symbols).xreplace(values)
        for _ in range(ri):
            chart.append(h)
            h = (sympy.Matrix([h]).jacobian(states) * drift)[0, 0]
    state, _ = system.equilibrium_point(request.at)
    equilibrium = {**state, **{x: sympy.Integer(0) for x in chain}}
    r = law["relative_degree"]
    set_point = []
    for i, ri in enumerate(r):
        output = sympy.nsimplify(chart[sum(r[:i])].xreplace(equilibrium))
        set_point += [output] + [sympy.Integer(0)] * (ri - 1)
    eps = sympy.Rational(inst["epsilon"])
    certified = inst.get("mismatch")
    mismatch = ({p.name: p.value * sympy.Rational(102, 100) for p in system.parameters if p.name == "g0"}
                if certified is None else {certified["parameter"]: sympy.Rational(certified["actual"])})
    by_name = {s.name: s for s in states}
    region = None if certified is None else {
        by_name[x]: (sympy.Rational(lo), sympy.Rational(hi)) for x, (lo, hi) in certified["region"].items()}

    def row(key: str) -> tuple[sympy.Rational, ...]:
        return tuple(sympy.Rational(x) for x in claims[key])

    return TrackingClaim(
        states=tuple(states), inputs=tuple(inputs), rhs=tuple(rates), law_inputs=tuple(law_inputs),
        law=tuple(from_kernel(u, symbols).xreplace(values) for u in law["law"]["u"]), chart=tuple(chart),
        set_point=tuple(set_point), equilibrium=equilibrium, relative_degree=tuple(r),
        gain=_rationals(inst["gain"]), high_gain=_rationals(inst["high_gain"]),
        scaling=tuple(eps ** (ri - 1 - j) for ri in r for j in range(ri)),
        overshoot=sympy.Rational(claims["overshoot"]), decay_rate=sympy.Rational(claims["decay_rate"]),
        ultimate_bound=sympy.Rational(claims["ultimate_bound"]),
        widths=tuple(sympy.Rational(x) for x in inst["initial_error"]),
        peak_model_following=row("peak_model_following"), peak_high_gain=row("peak_high_gain"),
        peak_high_gain_start=row("peak_high_gain_start"), mismatch=mismatch, extension=extension,
        delta=sympy.Rational(inst["perturbation"]["delta"]),
        lipschitz=sympy.Rational(inst["perturbation"]["lipschitz"]), region=region)
