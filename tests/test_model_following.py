"""The model_following generator against independent facts: the crane's certificate (systems/crane.sys)
verifies, its high-gain start is the hand formula h_j = 10·k_1/ε⁴ of the LQR gain (k_1 also from scipy's
Riccati solution) and exceeds the model-following peak; simulations of the error dynamics with scipy (a
second method) stay below the certified peaks and under κ·e^(−σt)·‖D⁻¹e(0)‖ + r, with and without a
perturbation the hypothesis allows; a request whose ε is not below ε* is inconclusive, naming ε*."""

from __future__ import annotations

from fractions import Fraction
from typing import Any

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg
from helpers import assert_verified, document, generated_document, matrix, only, q, reason

Doc = dict[str, Any]
EPS = Fraction(2, 5)  # systems/crane.sys: epsilon = 2/5
BOX = 10  # initial_error = [10, 0, 0, 0]: 10 m in each load coordinate
LQR_Q, LQR_R = np.diag([0.01, 0.1, 1.0, 10.0]), 1.0  # Q = [1/100, 1/10, 1, 10], R = 1

DOUBLE_INTEGRATOR = """system di
state x, v
input u
der x = v
der v = u
output y = x
equilibrium origin: x = 0, v = 0, u = 0
"""


@pytest.fixture(scope="module")
def crane() -> Doc:
    """The crane's model_following certificate, generated once (about 10 s)."""
    return generated_document("crane", "model_following")


@pytest.fixture(scope="module")
def double_integrator() -> Doc:
    """ÿ = v with a perturbation δ = 1/10, L = 1/2 (an ultimate bound r > 0) from |e_1(0)| ≤ 1."""
    from certify.dsl import parse
    from certify.generators import GENERATORS, validate

    system = parse(DOUBLE_INTEGRATOR + "certificate model_following at origin with Q = [1, 1], "
                   "epsilon = 1/2, delta = 1/10, lipschitz = 1/2, initial_error = [1, 0]\n", "di.sys")
    validate(system)
    (request,) = system.certificates
    return document(system, GENERATORS["model_following"](system, request).certificate)


def cert(doc: Doc) -> Doc:
    return doc["certificates"][0]  # type: ignore[no-any-return]


def brunovsky(r: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """The chains of integrators of lengths r, written here (not the kernel's)."""
    n = sum(r)
    a, b, start = np.zeros((n, n)), np.zeros((n, len(r))), 0
    for j, rj in enumerate(r):
        a[start:start + rj - 1, start + 1:start + rj] += np.eye(rj - 1)
        b[start + rj - 1, j] = 1
        start += rj
    return a, b


def test_crane_certificate_verifies(crane: Doc) -> None:
    assert_verified(crane)
    c = cert(crane)
    assert c["kind"] == "model_following" and c["instantiation"]["relative_degree"] == [4, 4, 4]
    assert q(c["instantiation"]["epsilon"]) == EPS


def test_crane_high_gain_start_is_the_hand_formula_and_peaks(crane: Doc) -> None:
    c = cert(crane)
    gain = c["instantiation"]["gain"]
    # the LQR of one chain of four (Q, R of the request), from the Riccati equation: K = R⁻¹BᵀS
    a, b = brunovsky([4])
    s = scipy.linalg.solve_continuous_are(a, b, LQR_Q, np.array([[LQR_R]]))
    k_riccati = (b.T @ s / LQR_R)[0]
    assert abs(k_riccati[0] - 0.1) < 1e-9  # k_1 = √(q_1/R) for a chain of integrators
    for j in range(3):
        k1 = q(gain[j][4 * j])
        assert abs(float(k1) - k_riccati[0]) < 1e-6
        assert np.allclose(matrix([gain[j][4 * j:4 * j + 4]])[0], k_riccati, rtol=1e-5)
        # K_ε = K·diag(ε^−4, …, ε^−1): from the box |e_1| ≤ 10, the high gain's |v_j(0)| is 10·k_1/ε⁴
        h = q(c["claims"]["peak_high_gain_start"][j])
        assert h == BOX * k1 / EPS ** 4 == Fraction(625, 16)
        # the peaking theorem: above every value the model-following input takes
        assert h > q(c["claims"]["peak_model_following"][j])
        assert q(c["claims"]["peak_high_gain"][j]) >= h
    from certify.kernel import verify_document

    statement = verify_document(crane).certificates[0].statement
    assert "high-gain input(s) 1, 2, 3 exceed at t = 0 every value the model-following input" in statement


def simulate(a: np.ndarray, b: np.ndarray, k: np.ndarray, e0: np.ndarray, horizon: float,
             lipschitz: float = 0.0, delta: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """ė = (A − BK)e + BΔ with Δ = (δ + L·‖e‖)·u, u the unit vector along Bᵀe (it pushes the last
    coordinate of each chain outwards: a perturbation the hypothesis ‖Δ‖ ≤ δ + L‖e‖ allows); times and
    states on a grid."""
    closed = a - b @ k

    def rhs(_: float, e: np.ndarray) -> np.ndarray:
        push = b.T @ e
        norm = np.linalg.norm(push)
        direction = push / norm if norm > 1e-12 else np.ones(b.shape[1]) / np.sqrt(b.shape[1])
        return closed @ e + b @ ((delta + lipschitz * np.linalg.norm(e)) * direction)
    t = np.linspace(0.0, horizon, 4001)
    sol = scipy.integrate.solve_ivp(rhs, (0.0, horizon), e0, t_eval=t, method="DOP853", rtol=1e-10,
                                    atol=1e-12)
    assert sol.success, sol.message
    return sol.t, sol.y.T


def check_simulations(doc: Doc, horizon: float) -> dict[str, float]:
    """Both loops simulated from the box's corner, nominal and perturbed: the certified peaks and the
    certified envelope hold on the time grid; the simulated maxima of |v| (to compare the loops)."""
    c = cert(doc)
    inst, claims = c["instantiation"], c["claims"]
    r = inst["relative_degree"]
    a, b = brunovsky(r)
    k, k_eps = matrix(inst["gain"]), matrix(inst["high_gain"])
    eps = float(q(inst["epsilon"]))
    widths = np.array([float(q(w)) for w in inst["initial_error"]])
    d = np.array([eps ** (ri - 1 - i) for ri in r for i in range(ri)])
    sigma, bound, kappa = (float(q(claims[key])) for key in ("decay_rate", "ultimate_bound", "overshoot"))
    mfc, hg = (np.array([float(q(x)) for x in claims[key]])
               for key in ("peak_model_following", "peak_high_gain"))
    delta, lipschitz = (float(q(inst["perturbation"][key])) for key in ("delta", "lipschitz"))
    seen = {"high_gain": 0.0, "model_following": 0.0}
    for perturbed in (False, True):
        pert = {"lipschitz": lipschitz, "delta": delta} if perturbed else {}
        # high gain: v = −K_ε e, from the corner e(0) = w
        t, e = simulate(a, b, k_eps, widths, horizon, **pert)
        v = e @ k_eps.T
        assert np.all(np.abs(v) <= hg * (1 + 1e-9)), (np.abs(v).max(axis=0), hg)
        envelope = kappa * np.exp(-sigma * t) * np.linalg.norm(widths / d) + bound
        assert np.all(np.linalg.norm(e, axis=1) <= envelope * (1 + 1e-7) + 1e-9)
        seen["high_gain"] = max(seen["high_gain"], float(np.abs(v).max()))
        # model following: the model's error from e(0) under v* = −K e*, the process loop's from 0
        _, model = simulate(a, b, k, widths, horizon)
        t, tilde = simulate(a, b, k_eps, np.zeros_like(widths), horizon, **pert)
        v = model @ k.T + tilde @ k_eps.T
        assert np.all(np.abs(v) <= mfc * (1 + 1e-9)), (np.abs(v).max(axis=0), mfc)
        assert np.all(np.linalg.norm(tilde, axis=1) <= bound * (1 + 1e-7) + 1e-9)
        seen["model_following"] = max(seen["model_following"], float(np.abs(v).max()))
    return seen


def test_crane_simulations_stay_within_the_certified_bounds(crane: Doc) -> None:
    seen = check_simulations(crane, 120.0)
    # the peaking, seen in the simulation: |v(0)| = 39.06 under high gain, below 1.75 under model following
    assert seen["high_gain"] >= 625 / 16 - 1e-9 and seen["model_following"] < 1.75


def test_double_integrator_verifies_and_simulations_stay_within_its_bounds(double_integrator: Doc) -> None:
    assert_verified(double_integrator)
    c = cert(double_integrator)
    # the LQR of ÿ = v with Q = I, R = 1 is K = [1, √3] (rounded to 6 digits); K_ε = [1/ε², √3/ε] at ε = 1/2
    k = matrix(c["instantiation"]["gain"])[0]
    assert np.allclose(k, [1, np.sqrt(3)], rtol=1e-5)
    assert np.allclose(matrix(c["instantiation"]["high_gain"])[0], [4, 2 * np.sqrt(3)], rtol=1e-5)
    assert q(c["claims"]["ultimate_bound"]) > 0 and q(c["claims"]["peak_high_gain_start"][0]) == 4
    check_simulations(double_integrator, 40.0)


def test_epsilon_above_eps_star_is_inconclusive_naming_it() -> None:
    text = DOUBLE_INTEGRATOR + ("certificate model_following at origin with Q = [1, 1], epsilon = 1/2, "
                                "lipschitz = 100, initial_error = [1, 0]\n")
    result = only(text, "di.sys")
    assert result.verdict == "inconclusive", reason(result)
    assert "ε = 0.5 is not below ε* = q/(2Lβ) = " in reason(result)
    assert "the theorem gives no bound at this ε" in reason(result)


# ---- a gravity mismatch bounded by the kernel: the pendulum ẍ = u − g·sin x, g = 2 in the law, 11/5 in
# the plant. The law u = v + g·sin x gives ẍ = v exactly in the model; in the plant ẍ = v − (11/5 − 2)·sin x:
# Δ = (0, −sin(x)/5), matched (the chart is (x, ẋ): ∂x/∂x·f-change = 0), and on |x| ≤ 1/2 its exact sup is
# sin(1/2)/5 ≈ 0.0959; |sin x| ≤ |x| bounds it by 1/10.
PENDULUM = """system pendulum
parameter g = 2
state x, v
input u
der x = v
der v = u - g*sin(x)
output y = x
equilibrium origin: x = 0, v = 0, u = 0
region near: x in [-1/2, 1/2], v in [-1, 1]
region part: x in [-1/2, 1/2]
"""
MISMATCH = ("certificate model_following at origin with Q = [1, 1], epsilon = 1/2, delta = 0, lipschitz = 0, "
            "initial_error = [1/10, 0], mismatch = \"g\", actual = 11/5, region = \"near\"\n")


@pytest.fixture(scope="module")
def pendulum() -> Doc:
    from certify.dsl import parse
    from certify.generators import GENERATORS, validate

    system = parse(PENDULUM + MISMATCH, "pendulum.sys")
    validate(system)
    (request,) = system.certificates
    return document(system, GENERATORS["model_following"](system, request).certificate)


def test_pendulum_mismatch_is_bounded_by_the_sup_of_its_delta(pendulum: Doc) -> None:
    assert_verified(pendulum)
    block = cert(pendulum)["instantiation"]["mismatch"]
    assert block["region"] == {"x": ["-1/2", "1/2"], "v": ["-1", "1"]}
    bound = [q(b) for b in block["bounds"]]
    assert bound[0] == 0 and np.sin(0.5) / 5 <= bound[1] <= Fraction(1, 10) * (1 + Fraction(1, 10**5))


def test_pendulum_under_the_mismatch_stays_within_the_certified_bound(pendulum: Doc) -> None:
    # a second method: the plant ẍ = u − (11/5)·sin x under u = v + 2·sin x, v = −K_ε(x, ẋ), integrated
    # by scipy from e(0) = (1/10, 0); while it stays in X (checked here), ‖e(t)‖ ≤ κe^(−σt)‖D⁻¹e(0)‖ + r
    c = cert(pendulum)
    claims, inst = c["claims"], c["instantiation"]
    k_eps = matrix(inst["high_gain"])[0]
    kappa, sigma, r = (float(q(claims[key])) for key in ("overshoot", "decay_rate", "ultimate_bound"))
    assert claims["eps_star"] is None and r > 0

    def rhs(_: float, e: np.ndarray) -> np.ndarray:
        u = -k_eps @ e + 2 * np.sin(e[0])
        return np.array([e[1], u - 2.2 * np.sin(e[0])])
    t = np.linspace(0.0, 20.0, 4001)
    sol = scipy.integrate.solve_ivp(rhs, (0.0, 20.0), [0.1, 0.0], t_eval=t, method="DOP853", rtol=1e-10,
                                    atol=1e-12)
    assert np.all(np.abs(sol.y[0]) <= 0.5) and np.all(np.abs(sol.y[1]) <= 1)  # in X
    envelope = kappa * np.exp(-sigma * t) * np.linalg.norm([0.1 / 0.5, 0]) + r
    assert np.all(np.linalg.norm(sol.y, axis=0) <= envelope)
    # the error settles at the rest point of ẍ = −K_ε(x, ẋ) − sin(x)/5 (x ≈ 0), inside r
    assert np.linalg.norm(sol.y[:, -1]) <= r


@pytest.mark.parametrize("option, message", [
    ('mismatch = "g", actual = 11/5, region = "near"', None),
    ('mismatch = "h", actual = 11/5, region = "near"', 'mismatch = "h" names no parameter of the system'),
    ('mismatch = "g", region = "near"', "a mismatch needs 'actual'"),
    ('mismatch = "g", actual = 11/5, region = "far"', "no region 'far' is declared"),
    ('mismatch = "g", actual = 11/5, region = "part"', "region 'part' must bound every state"),
    ('actual = 11/5, region = "near"', "'actual' describes a model mismatch: give 'mismatch' too"),
    ('mismatch = "g", actual = 11/5, region = "near"', "with a mismatch, delta must be 0"),
])
def test_a_bad_mismatch_request_is_input_error(option: str, message: str | None) -> None:
    from certify.dsl import parse
    from certify.errors import InputError
    from certify.generators.model_following import check_request

    text = MISMATCH.replace('mismatch = "g", actual = 11/5, region = "near"', option)
    text = text.replace("delta = 0", "delta = 1/10") if message and "delta" in message else text
    system = parse(PENDULUM + text, "pendulum.sys")
    if message is None:
        check_request(system, system.certificates[0])
        return
    with pytest.raises(InputError, match=message):
        check_request(system, system.certificates[0])


def test_an_unquoted_mismatch_is_one_line_of_input_error() -> None:
    from certify.dsl import parse
    from certify.errors import InputError

    with pytest.raises(InputError, match='option mismatch must be a quoted string naming the parameter'):
        parse(PENDULUM + MISMATCH.replace('mismatch = "g"', "mismatch = g"), "pendulum.sys")
