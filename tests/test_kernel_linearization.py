"""linearizing_law certificates: the crane after the seed's dynamic extension, the single link and the
computed-torque arm, each fact recomputed by another route (sympy's own Lie derivatives evaluated at random
states, the Chang–Letov polynomial of the LQR poles, the ε-scaling of high-gain poles, hand gains), and
tampered certificates rejected at the obligation that fails."""

from __future__ import annotations

import copy
import math
from fractions import Fraction
from typing import Any

import numpy as np
import pytest
import sympy
from helpers import SYSTEMS, document

from certify.dsl import load, parse
from certify.errors import InputError
from certify.generators import linearizing_law, validate
from certify.generators.base import GenerationFailed
from certify.kernel import linearization
from certify.kernel import schema as sc
from certify.kernel.verify import verify_document

G0 = 9813 / 1000


def _generated(system: Any) -> dict[str, Any]:
    request = next(r for r in system.certificates if r.kind == "linearizing_law")
    return document(system, linearizing_law.generate(system, request).certificate)


def _verdict(doc: dict[str, Any]) -> Any:
    (c,) = verify_document(doc).certificates
    return c


def _failing(doc: dict[str, Any]) -> tuple[str, str, str]:
    """(verdict, first obligation that did not verify, its detail)."""
    c = _verdict(doc)
    bad = next(o for o in c.obligations if o.verdict != "verified")
    return c.verdict, bad.name, bad.detail


@pytest.fixture(scope="module")
def crane() -> tuple[Any, dict[str, Any]]:
    system = load(SYSTEMS / "crane.sys")
    return system, _generated(system)


@pytest.fixture(scope="module")
def link() -> tuple[Any, dict[str, Any]]:
    system = load(SYSTEMS / "single_link.sys")
    return system, _generated(system)


@pytest.fixture(scope="module")
def arm() -> tuple[Any, dict[str, Any]]:
    system = load(SYSTEMS / "arm_computed_torque.sys")
    return system, _generated(system)


def _instantiation(doc: dict[str, Any]) -> dict[str, Any]:
    inst: dict[str, Any] = doc["certificates"][0]["instantiation"]
    return inst


def _crane_extended_sympy(system: Any, inst: dict[str, Any]) -> tuple[list, list, list, sympy.Matrix]:
    """The extended crane by sympy from the certificate's ψ (parsed by sympy, not by the kernel):
    states, inputs, outputs, dynamics."""
    names = {s.name: s for s in system.states} | {u.name: u for u in system.inputs}
    nu, dnu, w3 = sympy.symbols("nu dnu w3")
    names |= {"nu": nu, "dnu": dnu, "w3": w3}
    psi = sympy.sympify(inst["extension"]["law"].replace("^", "**"), locals=names)
    values = system.parameter_values()
    u3 = names["u3"]
    f = [e.xreplace(values).subs(u3, psi) for e in system.dynamics] + [dnu, w3]
    x = list(system.states) + [nu, dnu]
    u = [names["u1"], names["u2"], w3]
    y = [e.xreplace(values) for _, e in system.outputs]
    return x, u, y, sympy.Matrix(f)


def test_crane_after_the_extension_has_relative_degree_4_4_4_and_the_closed_form_determinant(crane):
    system, doc = crane
    verdict = _verdict(doc)
    assert verdict.verdict == "verified", [o.detail for o in verdict.obligations]
    inst = _instantiation(doc)
    assert doc["certificates"][0]["claims"]["relative_degree"] == [4, 4, 4]
    assert inst["extension"]["input"] == "u3" and inst["extension"]["states"] == ["nu", "dnu"]
    assert inst["extension"]["output"] == 3 and inst["extension"]["order"] == 2   # y3'' = nu, as the seed
    # By sympy, another route: differentiate y four times along the extended dynamics (inputs held
    # constant), take ∂/∂(u1, u2, w3), evaluate at random states; compare with the hand closed form
    # det = (nu + g0)^2 / (l cos(alpha) cos(beta))^2: the load's vertical acceleration nu = -g0 (free fall,
    # a slack rope) is where the decoupling fails.
    x, u, y, f = _crane_extended_sympy(system, inst)
    derivs = [sympy.Matrix(y)]
    for _ in range(4):
        derivs.append(derivs[-1].jacobian(x) * f)
    a_sym = derivs[4].jacobian(u)
    rng = np.random.default_rng(3)
    names = [s.name for s in x]
    for _ in range(3):
        point = dict(zip(x, rng.uniform(-0.6, 0.6, len(x)), strict=True))
        point[x[names.index("l")]] = rng.uniform(2, 6)
        sub = {**point, **{v: 0 for v in u}}
        a = np.array(a_sym.subs(sub).evalf(), dtype=float)
        rope, al, be, nu = (float(point[x[names.index(k)]]) for k in ("l", "alpha", "beta", "nu"))
        closed = (nu + G0) ** 2 / (rope * math.cos(al) * math.cos(be)) ** 2
        assert np.linalg.det(a) == pytest.approx(closed, rel=1e-8)
        # lower orders: y', y'', y''' do not depend on the inputs (relative degree 4 in every output)
        for k in (1, 2, 3):
            assert np.abs(np.array(derivs[k].jacobian(u).subs(sub).evalf(), dtype=float)).max() < 1e-9
    text = inst["determinant"].replace(" ", "")
    assert "(nu+9813/1000)^2" in text and "l^2" in text


def test_crane_law_gives_three_chains_of_four_integrators_by_sympy(crane):
    """Under the certificate's law u = α(x, v), y'''' = v at random states (sympy, numbers)."""
    system, doc = crane
    inst = _instantiation(doc)
    x, u, y, f = _crane_extended_sympy(system, inst)
    v = sympy.symbols("v1 v2 v3")
    names = {s.name: s for s in x} | {s.name: s for s in v}
    law = [sympy.sympify(t.replace("^", "**"), locals=names) for t in inst["law"]["u"]]
    d4 = sympy.Matrix(y)
    for _ in range(4):
        d4 = d4.jacobian(x) * f
    rng = np.random.default_rng(5)
    for _ in range(2):
        point = dict(zip(x, rng.uniform(-0.5, 0.5, len(x)), strict=True))
        point[x[[s.name for s in x].index("l")]] = rng.uniform(2, 6)
        vs = dict(zip(v, rng.uniform(-1, 1, 3), strict=True))
        at = {**point, **vs}
        inputs = {ui: float(li.subs(at)) for ui, li in zip(u, law, strict=True)}
        got = np.array(d4.subs({**point, **inputs}).evalf(), dtype=float).ravel()
        assert got == pytest.approx([float(vs[s]) for s in v], abs=1e-8)


def _chain_gains(gain: list[list[str]], chain: int, r: int) -> np.ndarray:
    return np.array([float(Fraction(x)) for x in gain[chain][chain * r:(chain + 1) * r]])


def test_crane_lqr_poles_are_the_chang_letov_roots_and_high_gain_scales_them_by_one_over_eps(crane):
    _, doc = crane
    designs = {d["name"]: d for d in _instantiation(doc)["designs"]}
    assert set(designs) == {"lqr", "high_gain"}
    # Chang–Letov: for ξ'''' = u, J = ∫ ξᵀQξ + u², the LQR poles are the left half-plane roots of
    # s^8 − q4 s^6 + q3 s^4 − q2 s^2 + q1 (Q = diag(q1, q2, q3, q4) = diag(0.01, 0.1, 1, 10)).
    expected = sorted(z for z in np.roots([1, 0, -10, 0, 1, 0, -0.1, 0, 0.01]) if z.real < 0)
    chain = np.diag(np.ones(3), 1)
    b = np.array([0, 0, 0, 1.0])
    for i in range(3):
        k = _chain_gains(designs["lqr"]["gain"], i, 4)
        poles = sorted(np.linalg.eigvals(chain - np.outer(b, k)), key=lambda z: (z.real, z.imag))
        assert np.allclose(sorted(poles, key=lambda z: (z.real, z.imag)),
                           sorted(expected, key=lambda z: (z.real, z.imag)), atol=1e-4)
        # high gain with ε = 2/5: K_ε = K·diag(ε^-4, ε^-3, ε^-2, ε^-1), so A − BK_ε = ε^-1 D(A − BK)D^-1
        k_eps = _chain_gains(designs["high_gain"]["gain"], i, 4)
        assert k_eps == pytest.approx(k / np.array([0.4**4, 0.4**3, 0.4**2, 0.4]), rel=1e-12)
    slowest = -max(z.real for z in expected)
    lqr, high = (float(Fraction(designs[n]["decay_rate"])) for n in ("lqr", "high_gain"))
    assert 0.98 * slowest <= lqr < slowest
    assert 0.98 * slowest / 0.4 <= high < slowest / 0.4


def test_single_link_chain_feedback_linearization_then_lmi(link):
    system, doc = link
    verdict = _verdict(doc)
    assert verdict.verdict == "verified", [o.detail for o in verdict.obligations]
    (design,) = _instantiation(doc)["designs"]
    # Hand: u = -k1 (q - qd) - k2 w + (g/l) sin q cancels the gravity term: q'' = -k1 (q - qd) - k2 q',
    # so K = [k1, k2] = [1, 2]; e'' + 2e' + e = 0 has the double pole -1, so any certified rate is < 1.
    assert design["gain"] == [["1", "2"]]
    assert 0.9 <= float(Fraction(design["decay_rate"])) < 1
    assert doc["certificates"][0]["claims"]["relative_degree"] == [2]


def test_computed_torque_arm_is_two_double_integrators_with_det_one_over_det_m(arm):
    system, doc = arm
    verdict = _verdict(doc)
    assert verdict.verdict == "verified", [o.detail for o in verdict.obligations]
    inst = _instantiation(doc)
    (design,) = inst["designs"]
    assert design["gain"] == [["1", "2", "0", "0"], ["0", "0", "1", "2"]]    # v = -Kp e - Kd e', per joint
    assert doc["certificates"][0]["claims"]["relative_degree"] == [2, 2]
    # Hand: A = M^-1, det A = 1/det M with det M = H11 H33 - H13^2 for the seed's masses and lengths:
    # m = l = 1, lc = 1/2, I = 1/12 give H11 = 5/3 + cos th3, H13 = 1/3 + cos(th3)/2, H33 = 1/3.
    th3 = sympy.Symbol("theta3")
    h11, h13, h33 = sympy.Rational(5, 3) + sympy.cos(th3), sympy.Rational(1, 3) + sympy.cos(th3) / 2, \
        sympy.Rational(1, 3)
    det = sympy.sympify(inst["determinant"].replace("^", "**"), locals={"theta3": th3})
    for t in (0.3, 1.1, 2.9):
        assert float(det.subs(th3, t)) == pytest.approx(float(1 / (h11 * h33 - h13**2).subs(th3, t)))


PENDULUM = """system pendulum_fl
parameter g = 981/100
state q, w
input u
der q = w
der w = -g*sin(q) - w/10 + u
output y = q
equilibrium down: q = 0, w = 0, u = 0
certificate linearizing_law at down
"""


def test_a_plant_without_feedback_gets_a_generated_law_and_an_lqr_design(tmp_path):
    """The general case on a system not in systems/: α = (v − L_f² h)/L_g L_f h = v + g sin q + w/10."""
    system = parse(PENDULUM, "pendulum_fl.sys")
    doc = _generated(system)
    assert _verdict(doc).verdict == "verified"
    inst = _instantiation(doc)
    (law,) = inst["law"]["u"]
    q, w, v1 = sympy.symbols("q w v1")
    expr = sympy.sympify(law.replace("^", "**"), locals={"q": q, "w": w, "v1": v1})
    for point in ((0.3, -0.2, 0.7), (1.2, 0.5, -1.0)):
        values = dict(zip((q, w, v1), point, strict=True))
        assert float(expr.subs(values)) == pytest.approx(point[2] + 9.81 * math.sin(point[0]) + point[1] / 10)
    # LQR with Q = I, R = 1 on the double integrator: K = [1, √3] (hand: the ARE gives x12 = 1, x22 = √3)
    (design,) = inst["designs"]
    assert [float(Fraction(x)) for x in design["gain"][0]] == pytest.approx([1, math.sqrt(3)], abs=1e-5)


# --- tampering: each obligation rejected by name -----------------------------------------------------


def _tamper(doc: dict[str, Any], edit: Any) -> dict[str, Any]:
    out = copy.deepcopy(doc)
    edit(out["certificates"][0])
    return out


def test_tampered_extension_law_is_rejected_at_extension(crane):
    _, doc = crane

    def edit(c: dict[str, Any]) -> None:
        law = c["instantiation"]["extension"]["law"]
        assert "+ nu)" in law
        c["instantiation"]["extension"]["law"] = law.replace("+ nu)", "+ 2*nu)", 1)
    verdict, name, detail = _failing(_tamper(doc, edit))
    assert verdict == "rejected" and name == "extension" and "nu" in detail


def test_a_lower_relative_degree_is_rejected_at_lower_orders(crane):
    _, doc = crane

    def edit(c: dict[str, Any]) -> None:
        c["instantiation"]["relative_degree"] = [3, 4, 4]
        c["claims"]["relative_degree"] = [3, 4, 4]
    verdict, name, _ = _failing(_tamper(doc, edit))
    assert verdict == "rejected" and name == "lower_orders"


def test_a_higher_relative_degree_is_rejected_at_lower_orders(link):
    _, doc = link

    def edit(c: dict[str, Any]) -> None:
        c["instantiation"]["relative_degree"] = [3]
        c["claims"]["relative_degree"] = [3]
    verdict, name, detail = _failing(_tamper(doc, edit))
    assert verdict == "rejected" and name == "lower_orders" and "≡ 0" in detail


def test_a_wrong_determinant_is_rejected(crane):
    _, doc = crane

    def edit(c: dict[str, Any]) -> None:
        c["instantiation"]["determinant"] = c["instantiation"]["determinant"].replace("^2", "", 1)
    verdict, name, _ = _failing(_tamper(doc, edit))
    assert verdict == "rejected" and name == "determinant"


def test_a_point_where_the_determinant_vanishes_is_not_verified(crane):
    _, doc = crane

    def edit(c: dict[str, Any]) -> None:
        c["instantiation"]["point"]["nu"] = "-9813/1000"     # free fall: det A = 0
    verdict, name, _ = _failing(_tamper(doc, edit))
    assert verdict != "verified" and name == "rank_at_point"


def test_an_output_of_the_extension_s_states_is_refused(crane):
    """ξ* (the outputs at the equilibrium) must be a constant: an output may not use ν, whose value at the
    set point the plant's equilibrium does not fix."""
    _, doc = crane

    def edit(c: dict[str, Any]) -> None:
        c["instantiation"]["outputs"][0] = "a + l*sin(beta) + nu"
    c = _verdict(_tamper(doc, edit))
    assert c.verdict == "rejected" and "unknown name 'nu'" in c.obligations[0].detail


def test_a_tampered_law_is_rejected_at_law(crane):
    _, doc = crane

    def edit(c: dict[str, Any]) -> None:
        u = c["instantiation"]["law"]["u"]
        u[1] = u[1].replace("v2", "(v2 + 1/1000)", 1)
    verdict, name, detail = _failing(_tamper(doc, edit))
    assert verdict == "rejected" and name == "law" and "y_" in detail


def test_a_gain_that_is_not_the_feedback_s_is_rejected_at_law(link):
    _, doc = link

    def edit(c: dict[str, Any]) -> None:
        c["instantiation"]["designs"][0]["gain"] = [["1", "3"]]
    verdict, name, _ = _failing(_tamper(doc, edit))
    assert verdict == "rejected" and name == "law"


def test_internal_dynamics_are_rejected_at_chart() -> None:
    """y = x1 of x1' = x2, x2' = u, x3' = -x3 has relative degree 2 < n = 3: not a full linearization."""
    system = parse("""system internal
state x1, x2, x3
input u
der x1 = x2
der x2 = u
der x3 = -x3
output y = x1
equilibrium origin: x1 = 0, x2 = 0, x3 = 0, u = 0
certificate relative_degree
""", "internal.sys")
    request = system.certificates[0]
    with pytest.raises(GenerationFailed, match="relative degree"):
        linearizing_law.generate(system, type(request)(**{**request.__dict__, "kind": "linearizing_law",
                                                           "at": "origin"}))
    pend = parse(PENDULUM, "p.sys")
    doc = _generated(pend)
    doc["system"] = system.canonical()
    doc["system_hash"] = sc.system_hash(system.canonical())
    inst = _instantiation(doc)
    inst["outputs"], inst["point"] = ["x1"], {"x1": "0", "x2": "0", "x3": "0"}
    inst["law"] = {"inputs": ["v1"], "u": ["v1"]}
    inst["equilibrium"], inst["determinant"] = "origin", "1"
    inst["designs"][0]["gain"] = [["1", "2"]]
    doc["certificates"][0]["id"] = "linearizing_law@origin"
    verdict, name, detail = _failing(doc)
    assert verdict == "rejected" and name == "chart" and "internal dynamics" in detail


@pytest.mark.parametrize("what", ["P", "rate"])
def test_a_tampered_design_is_rejected_at_designs(crane, what):
    _, doc = crane

    def edit(c: dict[str, Any]) -> None:
        d = c["instantiation"]["designs"][1]
        if what == "P":
            d["P"][0][0] = "0"
        else:
            d["decay_rate"] = "7/10"      # above the slowest pole 0.559 of the high-gain loop
            c["claims"]["decay_rates"]["high_gain"] = "7/10"
    verdict, name, detail = _failing(_tamper(doc, edit))
    assert verdict == "rejected" and name == "designs" and "high_gain" in detail


def test_claims_must_be_the_instantiation_s(crane):
    _, doc = crane

    def edit(c: dict[str, Any]) -> None:
        c["claims"]["decay_rates"]["lqr"] = "1/2"
    c = _verdict(_tamper(doc, edit))
    assert c.verdict == "rejected"


@pytest.mark.parametrize(("line", "message"), [
    ('certificate linearizing_law at down with extend = "u9"', "extend"),
    ("certificate linearizing_law", "needs 'at"),
    ("certificate linearizing_law at down with high_gain = 2", "0 < ε < 1"),
    ("certificate linearizing_law at down with R = 0", "R must be a positive"),
    ("certificate linearizing_law at down with Q = [1, -1]", "Q must be positive"),
    ("certificate linearizing_law at down with outputs = [q, w]", "2 outputs for 1 inputs"),
])
def test_bad_requests_are_input_errors_on_the_certificate_line(line, message):
    """Refused by validate before any work (the CLI's exit 2), and by the generator called directly."""
    text = PENDULUM.replace("certificate linearizing_law at down", line)
    system = parse(text, "p.sys")
    for call in (lambda: validate(system), lambda: linearizing_law.generate(system, system.certificates[0])):
        with pytest.raises(InputError, match=message) as info:
            call()
        assert info.value.line == text.splitlines().index(line) + 1


def test_a_feedback_law_for_some_inputs_only_is_refused():
    text = """system two
state x1, x2
input u1, u2
der x1 = u1
der x2 = u2
feedback u1 = -x1
output y = [x1, x2]
equilibrium origin: x1 = 0, x2 = 0, u1 = 0, u2 = 0
certificate linearizing_law at origin
"""
    with pytest.raises(InputError, match="for every input .* or for none"):
        validate(parse(text, "two.sys"))


def test_the_feedback_law_s_campaign_tests_the_error_lyapunov_function(link):
    """single_link's law is the system's own feedback, so its campaign samples the box and tests
    V = eᵀPe (no rise, every start converges); a P that is not a Lyapunov matrix of e'' + 2e' + e = 0 is
    contradicted by the same campaign (hand: V = e1² + e2²/100 has V̇ = 1.98·e1·e2 − 0.04·e2², indefinite)."""
    from certify.certified_sets import CertifiedSet
    from certify.simulate import double_check

    system, _ = link
    request = next(r for r in system.certificates if r.kind == "linearizing_law")
    certified = linearizing_law.generate(system, request).certified_set
    assert certified is not None and certified.claim == "global"
    evidence = double_check(system, certified, samples=12)
    assert not evidence.contradicts and evidence.evidence["converged"] == 12
    q, w = system.states
    wrong = CertifiedSet(V=(q - sympy.Rational(1, 2)) ** 2 + w**2 / 100, equilibrium=certified.equilibrium,
                         claim="global")
    assert double_check(system, wrong, samples=12).contradicts


def test_a_feedback_that_does_not_linearize_is_refused_with_the_residual():
    """u = −q − 2w keeps the gravity term: ÿ + K(ξ − ξ*) = −g(sin q − q) with K = [1 + g, 2] at q = 0."""
    text = PENDULUM.replace("equilibrium down", "feedback u = -q - 2*w\nequilibrium down")
    system = parse(text, "pd.sys")
    with pytest.raises(GenerationFailed, match=r"does not make y_1\^\(2\) linear.*sin\(q\) - q"):
        linearizing_law.generate(system, system.certificates[0])


@pytest.mark.parametrize(("rhs", "point", "verdict"), [
    ("1/q + u", {"q": "0", "w": "0"}, "rejected"),                       # x° on a pole of f
    ("u + 0/(sin(2*q) - 2*sin(q)*cos(q))", {"q": "0", "w": "0"}, "rejected"),  # f defined nowhere
    ("u + 0/(sin(2*q) - 2*sin(q)*cos(q))", {"q": "1", "w": "0"}, "inconclusive"),
])
def test_expressions_undefined_at_the_point_are_not_verified(rhs, point, verdict):
    """The written denominators are evaluated at x°, not the reduced quotients: 0/d reduces to 0 and
    sin(2q) and sin(q) are independent atoms, yet sin(2q) − 2 sin(q) cos(q) is 0 at every q (hand)."""
    system = parse(f"""system undefined
state q, w
input u
der q = w
der w = {rhs}
output y = q
equilibrium e: q = 1, w = 0, u = {-1 if "1/q" in rhs else 0}
""", "undefined.sys")
    law = "v1 - 1/q" if "1/q" in rhs else "v1"
    cert = {"id": "linearizing_law@e", "kind": "linearizing_law", "name": None,
            "theorem": {"name": "Exact linearization by feedback, then a quadratic Lyapunov function",
                        "citation": "test"},
            "instantiation": {"outputs": ["q"], "relative_degree": [2], "extension": None,
                              "law": {"inputs": ["v1"], "u": [law]}, "point": point, "determinant": "1",
                              "equilibrium": "e", "designs": []},
            "claims": {"relative_degree": [2], "decay_rates": {}},
            "obligations": [{"name": o, "method": "exact", "hint": {}} for o in linearization.ORDER]}
    c = _verdict(document(system, cert))  # the equilibrium of a system defined nowhere is not checked either
    rank = next(o for o in c.obligations if o.name == "rank_at_point")
    assert (c.verdict, rank.verdict) == (verdict, verdict) and "denominator" in rank.detail, rank.detail


def test_a_defined_system_with_a_pole_says_where_it_holds(tmp_path):
    """With 1/q in f (x° = (1, 0)), the relative degree holds where the expressions are defined, not at every
    state."""
    text = PENDULUM.replace("der w = -g*sin(q) - w/10 + u", "der w = 1/q + u").replace(
        "equilibrium down: q = 0, w = 0, u = 0", "equilibrium down: q = 1, w = 0, u = -1")
    system = parse(text, "pole.sys")
    doc = _generated(system)
    c = _verdict(doc)
    assert c.verdict == "verified" and "where the expressions are defined" in c.statement
