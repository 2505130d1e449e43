"""sliding_mode certificates generated from the systems of seed 002 §4 (smc_dynamic, sta,
host_r1_perturbed) and from small systems written here: each verified by the kernel, each claim
recomputed by another route (the closed form of P_s, numpy on the ellipse Γ, sympy on the closed loops,
samples of Δ and of its derivative), the expected failures refused, and a malformed ``sliding_mode`` line
named in the file's words."""

from __future__ import annotations

import math
import re
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import sympy
from helpers import (
    SYSTEMS,
    block_bounds,
    claims,
    document,
    fast_text,
    gain_margin,
    generated,
    inst,
    matrix,
    only,
    q,
    reason,
    sta_model,
    vector_field,
)

from certify import cli
from certify.errors import InputError
from certify.generators import GenerationFailed
from certify.kernel import verify_document

Doc = dict[str, Any]
#: docs/formats.md, `sliding_mode`: the obligations of each law, in order, and the theorem it names.
ORDER = {"first_order": ["partition", "sliding_identity", "exogenous", "iss", "bounds", "gain"],
         "super_twisting": ["partition", "sliding_identity", "integral_identity", "exogenous", "iss", "P_s",
                            "bounds", "gain"]}
THEOREM = {"first_order": "Sliding mode with a dynamic sliding variable",
           "super_twisting": "Super-twisting with gain scaling"}


def closed_form_p_s(alpha1: Fraction, alpha2: Fraction) -> list[list[Fraction]]:
    """The solution of A_sᵀP + PA_s = −I, A_s = ½[[−α1, 1], [−α2, 0]] (seed 002 (4.29))."""
    p12 = Fraction(-1)
    return [[(alpha2 + 1) / alpha1, p12], [p12, (alpha1 ** 2 + alpha2 + 1) / (alpha1 * alpha2)]]


def k_of(p: list[list[Fraction]], c: Fraction) -> Fraction:
    return c * (p[0][0] * p[1][1] - p[0][1] ** 2) / p[1][1]


# ---- each generated certificate verifies, with the obligations and theorem of its law ---------------------

@pytest.mark.parametrize("fixture", ["smc_dynamic", "sta", "host_r1_perturbed"])
def test_generated_certificates_verify_with_their_laws_obligations(fixture: str,
                                                                    request: pytest.FixtureRequest):
    _, _, doc = request.getfixturevalue(fixture)
    verdict = verify_document(doc)
    assert verdict.verdict == "verified", verdict.to_dict()
    law = inst(doc)["law"]
    assert law == ("first_order" if fixture == "smc_dynamic" else "super_twisting")
    c = verdict.certificates[0]
    assert [o.name for o in c.obligations] == ORDER[law] + ["claims"]
    assert doc["certificates"][0]["theorem"]["name"] == THEOREM[law]


# ---- hand facts ------------------------------------------------------------------------------------------

def test_p_s_closed_form_solves_the_lyapunov_equation_for_every_gain():
    a1, a2 = sympy.symbols("alpha1 alpha2", positive=True)
    a_s = sympy.Matrix([[-a1, 1], [-a2, 0]]) / 2
    p = sympy.Matrix([[(a2 + 1) / a1, -1], [-1, (a1 ** 2 + a2 + 1) / (a1 * a2)]])
    assert sympy.simplify(a_s.T * p + p * a_s + sympy.eye(2)) == sympy.zeros(2, 2)
    # α1 = 3, α2 = 2: p11 = 3/3, p22 = (9 + 2 + 1)/6.
    assert closed_form_p_s(Fraction(3), Fraction(2)) == [[1, -1], [-1, 2]]


def test_sta_p_s_and_k_are_the_closed_forms(sta):
    _, _, doc = sta
    g = inst(doc)["gains"]
    assert (q(g["alpha1"]), q(g["alpha2"]), q(g["mu"]), q(g["beta"])) == (3, 2, Fraction(1, 5), 1)
    p = closed_form_p_s(Fraction(3), Fraction(2))
    assert [[q(x) for x in row] for row in claims(doc)["P_s"]] == p
    # k = c·det P_s/p22 = 1·(2 − 1)/2.
    assert q(claims(doc)["k"]) == k_of(p, Fraction(1)) == Fraction(1, 2)


def on_ellipse(p: np.ndarray, level: float, angles: np.ndarray) -> np.ndarray:
    """Points just inside {xᵀPx = level}, one per angle."""
    w, u = np.linalg.eigh(p)
    root = u @ np.diag(w ** -0.5) @ u.T
    return math.sqrt(level) * (1 - 1e-9) * root @ np.vstack([np.cos(angles), np.sin(angles)])


def v_mu(p: np.ndarray, mu: float, s: np.ndarray, w: np.ndarray) -> np.ndarray:
    """V_μ = ζᵀP_sζ with ζ = (⌈s⌋^(1/2), μw)."""
    a, b = np.sign(s) * np.sqrt(np.abs(s)), mu * w
    return p[0, 0] * a * a + 2 * p[0, 1] * a * b + p[1, 1] * b * b  # type: ignore[no-any-return]


def extent(p_s: list[list[str]], k: Fraction) -> tuple[float, float]:
    """max |s| = max ζ1² and max |ζ2| on the boundary ζᵀP_sζ = k, ζ = √k·P_s^(−1/2)·(cos t, sin t) (numpy)."""
    zeta = on_ellipse(matrix(p_s), float(k), np.linspace(0, 2 * np.pi, 200001))
    return float(np.max(zeta[0] ** 2)), float(np.max(np.abs(zeta[1])))


def test_the_ellipse_gamma_reaches_s_max_and_the_bound_of_mu_w(sta):
    _, _, doc = sta
    c, k = q(claims(doc)["s_max"]), q(claims(doc)["k"])
    p = [[q(x) for x in row] for row in claims(doc)["P_s"]]
    det = p[0][0] * p[1][1] - p[0][1] ** 2
    assert k * p[1][1] / det == c == 1  # k·(P_s⁻¹)₁₁
    s_max, mu_w = extent(claims(doc)["P_s"], k)
    assert s_max == pytest.approx(float(c), rel=1e-8)
    bound = float(q(inst(doc)["zeta_bound"]))
    assert mu_w <= bound <= mu_w * (1 + 1e-5)
    assert q(claims(doc)["v_max"]) == q(inst(doc)["zeta_bound"]) / Fraction(1, 5)


def test_at_a_level_below_1_the_bound_of_mu_w_is_not_the_seeds():
    # c = 1/4 with P_s = [[3, −1], [−1, 2]] (α1 = 1, α2 = 2): k = c·5/2 = 5/8, max |μw| = (c·p11/p22)^(1/2)
    # = (3/8)^(1/2) ≈ 0.612, twice the (p11/p22)^(1/2)·c ≈ 0.306 of seed 002 (4.33).
    system, g = generated(STA_OF_HOST.replace("mu = mu,", "mu = mu, level = 1/4,"), "sta_of_host.sys")
    doc = document(system, g.certificate)
    assert verify_document(doc).verdict == "verified"
    assert q(claims(doc)["s_max"]) == Fraction(1, 4) and q(claims(doc)["k"]) == Fraction(5, 8)
    s_max, mu_w = extent(claims(doc)["P_s"], Fraction(5, 8))
    assert s_max == pytest.approx(1 / 4, rel=1e-8) and mu_w == pytest.approx(math.sqrt(3 / 8), rel=1e-8)
    assert mu_w <= float(q(inst(doc)["zeta_bound"])) <= mu_w * (1 + 1e-5)
    assert mu_w > 1.9 * math.sqrt(3 / 2) / 4


def test_first_order_reaching_time_is_c_over_rho_minus_delta(smc_dynamic):
    _, _, doc = smc_dynamic
    rho, delta = q(inst(doc)["gains"]["rho"]), q(claims(doc)["delta"])
    assert rho == 1  # parameter rho = 1 of smc_dynamic.sys
    assert q(claims(doc)["reaching_time"]) == Fraction(1) / (rho - delta)
    assert q(claims(doc)["s_max"]) == 1
    # At c = 1/2 the ISS set needs r > 4·λ̄·|PB|²·c²: a quarter of the threshold at c = 1.
    system, g = generated(fast_text("smc_dynamic.sys").replace("level = 1,", "level = 1/2,"), "smc.sys")
    half = document(system, g.certificate)
    assert verify_document(half).verdict == "verified"
    delta = q(claims(half)["delta"])
    assert q(claims(half)["s_max"]) == Fraction(1, 2)
    assert q(claims(half)["reaching_time"]) == Fraction(1, 2) / (1 - delta)
    (iss,) = inst(half)["iss"]
    assert q(iss["level"]) * q(iss["q"]) ** 2 > 4 * q(iss["lambda_max"]) * Fraction(65, 324) / 4


def test_smc_delta_is_at_least_the_supremum_of_delta_on_the_box(smc_dynamic):
    # |Δ| = |e1/2 + sin(z1)/5| is largest at e1 = b_e1, z1 = b_z1 (sin increases on [0, b_z1], b_z1 < π/2).
    _, _, doc = smc_dynamic
    b_e1, b_z1 = block_bounds(doc)["e1"], block_bounds(doc)["z1"]
    assert 1 <= b_e1 and 0 < b_z1 < math.pi / 2
    supremum = float(b_e1) / 2 + math.sin(float(b_z1)) / 5
    assert supremum <= float(q(claims(doc)["delta"])) <= supremum + 1e-4 < 1


def test_sta_constants_bound_samples_of_delta_and_of_its_derivative(sta):
    _, _, doc = sta
    coords, quantities = sta_model()
    b = block_bounds(doc)
    box = [float(b[x]) for x in ("z1", "om", "e1", "e2")] + [1.0, float(q(inst(doc)["zeta_bound"]))]
    rng = np.random.default_rng(7)
    points = rng.uniform(-1, 1, (200000, 6)) * np.array(box)
    points = np.vstack([points, np.array(box) * np.sign(rng.uniform(-1, 1, (4096, 6)))])  # corners
    for key, expr in quantities.items():
        values = np.abs(sympy.lambdify(coords, expr, "numpy")(*points.T) * np.ones(len(points)))
        constant = float(q(claims(doc)[key.split(" ")[0]]))
        assert values.max() <= constant, key
    # Hand values at points of the box, which the constants must reach (kernel tamper tests use them).
    assert float(q(claims(doc)["delta_t"])) >= 1 / 2 and float(q(claims(doc)["delta_z"])) >= 1 / 5


def test_sta_mu_max_satisfies_the_gain_inequality_and_the_true_root_bounds_it(sta):
    _, _, doc = sta
    c = claims(doc)
    mu_max, eta = q(c["mu_max"]), q(c["eta"])
    assert Fraction(1, 5) <= mu_max and 0 < eta < 1
    p = [[q(x) for x in row] for row in c["P_s"]]
    r0, r1 = float(q(c["drift"])), float(q(c["loop"]))
    theta = float(mu_max) ** 2 * r0 + float(mu_max) * r1
    assert gain_margin(p, eta, theta) >= 0
    # (1 − η)I ± ΘM ⪰ 0 ⟺ Θ·ρ(M) ≤ 1 − η, and M's eigenvalues are p12 ± (p12² + p22²)^(1/2): with
    # p12 = −1, p22 = 2, ρ(M) = 1 + √5. Θ(μ) = μ²R̄0 + μR̄1 = (1 − η)/ρ(M) at the positive root μ*.
    limit = float(1 - eta) / (1 + math.sqrt(5))
    root = (-r1 + math.sqrt(r1 * r1 + 4 * r0 * limit)) / (2 * r0)
    assert float(mu_max) <= root
    assert gain_margin(p, eta, (1.01 * root) ** 2 * r0 + 1.01 * root * r1) < 0
    assert gain_margin(p, eta, root ** 2 * r0 + root * r1) == pytest.approx(0, abs=1e-12)


def test_sta_reaching_time_bounds_the_hand_formula(sta):
    _, _, doc = sta
    c, i = claims(doc), inst(doc)
    # T = 2μ(λ̄_s·k)^(1/2)/η with λ̄_s ≥ λmax(P_s) = (3 + √5)/2.
    lam = q(i["lambda_max"])
    assert (3 + math.sqrt(5)) / 2 <= lam <= (3 + math.sqrt(5)) / 2 * (1 + 1e-5)
    t = 2 * (1 / 5) * math.sqrt(float(lam) * 0.5) / 0.5
    assert t <= float(q(c["reaching_time"])) <= t * (1 + 1e-5)


# ---- simulated: Euler steps from the boundary of Λ stay in Λ, and s is 0 by the time T ------------------

def gamma(doc: Doc) -> tuple[np.ndarray, float, float]:
    """P_s, k and the claimed reaching time T."""
    c = claims(doc)
    return matrix(c["P_s"]), float(q(c["k"])), float(q(c["reaching_time"]))


def test_simulated_sta_solutions_stay_in_lambda_and_slide_by_time_t(sta):
    # sta.sys: ż1 = z2, ż2 = −z2 − (z1 − 2om) − 15⌈s⌋^(1/2) + v + Δ, ȯm = z1 − 2om, v̇ = −25 sign(s)
    # (α1/μ = 15, α2/(2μ²) = 25), Δ = e1/2 + sin(z1)/5 + sin(z2)/10; from ∂Γ × ∂{yᵀPy ≤ r} × the unit circle.
    _, _, doc = sta
    rng, n = np.random.default_rng(3), 200
    p, k, t_end = gamma(doc)
    (block,) = inst(doc)["iss"]
    p_y, r = matrix(block["P"]), float(q(block["level"]))
    zeta = on_ellipse(p, k, rng.uniform(0, 2 * np.pi, n))
    s = np.sign(zeta[0]) * zeta[0] ** 2
    z1, om = on_ellipse(p_y, r, rng.uniform(0, 2 * np.pi, n))
    phase = rng.uniform(0, 2 * np.pi, n)
    e1, e2, z2 = np.cos(phase), np.sin(phase), s - z1 - om

    def delta(z1: Any, z2: Any, e1: Any) -> Any:
        return e1 / 2 + np.sin(z1) / 5 + np.sin(z2) / 10
    v = zeta[1] / 0.2 - delta(z1, z2, e1)
    dt, v_max, y_max = 5e-5, 0.0, 0.0
    for i in range(int(t_end / dt) + 1):
        s = z1 + z2 + om
        sign = np.sign(s)
        ds = -15 * np.sqrt(np.abs(s)) * sign + v + delta(z1, z2, e1)
        rates = (z2, -z2 - (z1 - 2 * om) + ds, z1 - 2 * om, -25 * sign, e2, -e1)
        z1, z2, om, v, e1, e2 = (x + dt * f for x, f in zip((z1, z2, om, v, e1, e2), rates, strict=True))
        if i % 20 == 0:
            y = np.vstack([z1, om])
            v_max = max(v_max, float(v_mu(p, 0.2, z1 + z2 + om, v + delta(z1, z2, e1)).max()))
            y_max = max(y_max, float(np.einsum("in,ij,jn->n", y, p_y, y).max()))
    assert v_max <= k * (1 + 1e-4) and y_max <= r * (1 + 1e-4)
    assert float(np.abs(z1 + z2 + om).max()) < 1e-4


def test_simulated_host_solutions_stay_in_gamma_and_slide_by_time_t(host_r1_perturbed):
    # host_r1_perturbed.sys: ż = −2|z|^(1/2)sign(z) + 2ξ + e1/5 + sin(z)/10, ξ' = −2 sign(z);
    # w = 2ξ + Δ, μ = 1/2.
    _, _, doc = host_r1_perturbed
    rng, n = np.random.default_rng(4), 200
    p, k, t_end = gamma(doc)
    zeta = on_ellipse(p, k, rng.uniform(0, 2 * np.pi, n))
    z = np.sign(zeta[0]) * zeta[0] ** 2
    phase = rng.uniform(0, 2 * np.pi, n)
    e1, e2 = np.cos(phase), np.sin(phase)
    xi = (zeta[1] / 0.5 - e1 / 5 - np.sin(z) / 10) / 2
    dt, v_max = 2e-4, 0.0
    for i in range(int(t_end / dt) + 1):
        sign = np.sign(z)
        rates = (-2 * np.sqrt(np.abs(z)) * sign + 2 * xi + e1 / 5 + np.sin(z) / 10, -2 * sign, e2, -e1)
        z, xi, e1, e2 = (x + dt * f for x, f in zip((z, xi, e1, e2), rates, strict=True))
        if i % 20 == 0:
            v_max = max(v_max, float(v_mu(p, 0.5, z, 2 * xi + e1 / 5 + np.sin(z) / 10).max()))
    assert v_max <= k * (1 + 1e-4) and float(np.abs(z).max()) < 1e-4


# ---- host_r1 is the super-twisting algorithm --------------------------------------------------------------

STA_OF_HOST = """
system sta_of_host
# The super-twisting algorithm with alpha1 = mu*kP, alpha2 = 2*mu^2*kI^2, kP = kI = 2, mu = 1/2.
parameter alpha1 = 1
parameter alpha2 = 2
parameter mu = 1/2
state z, v, e1, e2
let Delta = e1/5 + sin(z)/10
der z = -alpha1/mu*sqrt(abs(z))*sign(z) + v + Delta
der v = -alpha2/(2*mu^2)*sign(z)
der e1 = e2
der e2 = -e1
certificate sliding_mode with sliding = z, integral = v, perturbation = Delta, mu = mu, bisections = 7
"""


def test_host_r1_is_the_super_twisting_algorithm_under_v_equal_ki_xi(host_r1_perturbed):
    k_p = k_i = 2  # host_r1_perturbed.sys
    mu = sympy.Rational(1, 2)
    alpha1, alpha2 = mu * k_p, 2 * mu ** 2 * k_i ** 2
    assert (alpha1, alpha2) == (1, 2)
    system, g = generated(STA_OF_HOST, "sta_of_host.sys")
    doc = document(system, g.certificate)
    _, _, host_doc = host_r1_perturbed
    # The two closed loops as embedded in the documents: with v = kI·ξ, ż agrees and v̇ = kI·ξ̇; the
    # oscillator is common.
    sta_f, host_f = vector_field(doc), vector_field(host_doc)
    xi, v = sympy.symbols("xi v")
    assert sympy.expand(sta_f["z"].subs(v, k_i * xi) - host_f["z"]) == 0
    assert sympy.expand(sta_f["v"] - k_i * host_f["xi"]) == 0
    assert (sta_f["e1"], sta_f["e2"]) == (host_f["e1"], host_f["e2"])
    assert sympy.expand(sta_f["v"] + 4 * sympy.sign(sympy.Symbol("z"))) == 0  # α2/(2μ²) = kI² = 4
    # Both certificates verify, with the closed-form P_s of α1 = 1, α2 = 2 and k = c·det P_s/p22.
    for d in (doc, host_doc):
        assert verify_document(d).verdict == "verified"
    p = closed_form_p_s(Fraction(1), Fraction(2))
    assert p == [[3, -1], [-1, 2]]
    for d in (doc, host_doc):
        assert [[q(x) for x in row] for row in claims(d)["P_s"]] == p
        assert q(claims(d)["k"]) == k_of(p, Fraction(1)) == Fraction(5, 2)
    assert inst(host_doc)["gains"] == {"alpha1": "1", "alpha2": "2", "mu": "1/2", "beta": "2"}
    assert inst(doc)["gains"] == {"alpha1": "1", "alpha2": "2", "mu": "1/2", "beta": "1"}


# ---- expected failures ------------------------------------------------------------------------------------

@pytest.mark.parametrize(("path", "words"), [
    ("expected_failures/sta_mu_too_large.sys", "no certificate found: μ = 4 is above μ_max"),
    ("expected_failures/smc_too_strong.sys", "no certificate found: ρ = 1/2 is not above |Δ|"),
])
def test_the_pipeline_proves_nothing_for_the_expected_failures(path: str, words: str):
    cert = only(fast_text(path), path)
    assert cert.verdict == "inconclusive" and words in reason(cert), reason(cert)


def test_the_pipeline_verifies_sta():
    cert = only(fast_text("sta.sys"), "sta.sys")
    assert cert.verdict == "verified", reason(cert)
    assert [o["name"] for o in cert.obligations] == ORDER["super_twisting"] + ["claims"]


def test_sta_mu_too_large_is_not_generated_and_names_mu_max():
    with pytest.raises(GenerationFailed, match=r"μ = 4 is above μ_max"):
        generated(fast_text("expected_failures/sta_mu_too_large.sys"), "sta_mu_too_large.sys")


def test_smc_too_strong_is_not_generated_and_names_rho_not_above_delta():
    witness = r"ρ = 1/2 is not above \|Δ\|: at the point .* of Λ, \|Δ\| = 0\.[5-9]"
    with pytest.raises(GenerationFailed, match=witness):
        generated(fast_text("expected_failures/smc_too_strong.sys"), "smc_too_strong.sys")


def test_smc_too_strong_perturbation_exceeds_rho_at_a_point_of_lambda(smc_dynamic):
    # smc_too_strong.sys is smc_dynamic.sys with ρ = 1/2 and Δ + 1/5: the same blocks, so the same
    # Λ = {|s| ≤ 1} ∩ {eᵀe ≤ r} ∩ {yᵀPy ≤ r'}. The point s = 0, y = (z1, om) = 0, e = (1, 0) is in it, and
    # there Δ = e1/2 + sin(z1)/5 + 1/5 = 7/10 > ρ = 1/2.
    _, _, doc = smc_dynamic
    (exo,) = inst(doc)["exogenous"]
    assert exo["states"] == ["e1", "e2"] and exo["P"] == [["1", "0"], ["0", "1"]] and q(exo["level"]) >= 1
    z1, e1 = sympy.symbols("z1 e1")
    delta = e1 / 2 + sympy.sin(z1) / 5 + sympy.Rational(1, 5)
    value = delta.subs({z1: 0, e1: 1})
    assert value == sympy.Rational(7, 10) > sympy.Rational(1, 2)
    text = (SYSTEMS / "expected_failures" / "smc_too_strong.sys").read_text()
    assert "parameter rho = 1/2" in text and "let Delta = e1/2 + sin(z1)/5 + 1/5" in text


# ---- a malformed sliding_mode line: one file:line:col message ----------------------------------------------

PLAIN = """system s
parameter k = 2
state z, xi
der z = -2*sqrt(abs(z))*sign(z) + xi + sin(z)/10
der xi = -sign(z)
certificate sliding_mode with {options}
"""


@pytest.mark.parametrize(("options", "words"), [
    ("sliding = z^2, integral = xi, perturbation = sin(z)/10", "option sliding must be linear"),
    ("sliding = z, integral = xi", "perturbation"),
    ("sliding = z, integral = k, perturbation = sin(z)/10", "option integral must name a state"),
    ("sliding = z, integral = q, perturbation = sin(z)/10", "unknown name 'q'"),
    ("sliding = z, integral = xi, perturbation = xi/10", "must not depend on the integral state"),
    ("sliding = z, integral = xi, perturbation = sin(z)/10, level = -1", "option level must be a positive"),
])
def test_a_malformed_sliding_option_is_one_located_line(options: str, words: str):
    with pytest.raises(InputError) as error:
        generated(PLAIN.format(options=options), "s.sys")
    message = str(error.value)
    assert re.match(r"^s\.sys:6:\d+: ", message) and "\n" not in message, message
    assert words in message, message


def test_certify_check_says_a_missing_perturbation_in_one_line(tmp_path: Path,
                                                               monkeypatch: pytest.MonkeyPatch,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "s.sys").write_text(PLAIN.format(options="sliding = z, integral = xi"))
    monkeypatch.chdir(tmp_path)
    assert cli.main(["check", "s.sys", "--no-reports", "--proofs", "p", "--samples", "0"]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("s.sys:6:") and "perturbation" in line, line


def test_a_super_twisting_loop_without_blocks_is_certified():
    # (A regression: with R̄0 = 0, μ_max = (−R̄1 + √(R̄1² + 4R̄0Θ))/(2R̄0) once cancelled to 0.)
    # ṡ = −2|s|^(1/2)sign(s) + ξ + sin(s)/10, ξ' = −sign(s), read at μ = 1/2: α1 = 1, α2 = 1/2, so
    # P_s = [[3/2, −1], [−1, 5]] (closed form), k = 13/10, W̄ = (k·p11/det)^(1/2) = (3/10)^(1/2); R0 ≡ 0,
    # |R1| ≤ (1 + W̄)/10 < 0.155 and ρ(M) = 1 + √26, so μ_max ≥ (1/2)/((1 + √26)·0.155) > 0.52 > 1/2.
    system, g = generated(PLAIN.format(options="sliding = z, integral = xi, perturbation = sin(z)/10, "
                                               "mu = 1/2"), "s.sys")
    assert verify_document(document(system, g.certificate)).verdict == "verified"
