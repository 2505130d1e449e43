"""model_following certificates written by hand: one chain of length 1 whose every constant has a closed form
(derived in the comments and computed here with Fractions, not by the kernel's code), a chain of length 2
with the textbook P of ẍ = −2x − 3ẋ, each verified; every obligation tampered and rejected at that
obligation with its message; a bad format rejected at ``schema`` alone."""

from __future__ import annotations

import copy
import math
from fractions import Fraction
from typing import Any

import pytest
from helpers import assert_rejected, assert_verified, failing_obligation, tamper

from certify.kernel import model_following as mf
from certify.kernel import obligations as ob
from certify.kernel import system_hash, verify_document
from certify.kernel.schema import read_system

Doc = dict[str, Any]
ORDER = ["equilibrium", "scaling", "P_bounds", "decrease", "coupling", "eps_star", "bounds", "peaking"]
THEOREM = "Model-following control with a time-scaled high gain"


def system(states: list[str]) -> Doc:
    """ẋ = u per state, at rest at the origin (the kind checks only that its equilibrium is one)."""
    return {"name": "s", "parameters": [], "states": states, "inputs": ["u"], "outputs": [],
            "dynamics": [[x, "u"] for x in states], "fast": [], "perturbation": None, "feedback": [],
            "regions": [], "equilibria": [{"name": "origin", "state": [[x, "0"] for x in states],
                                           "input": [["u", "0"]]}]}


def s(x: Fraction | int | None) -> str | None:
    """A rational as the certificate writes it."""
    if x is None:
        return None
    x = Fraction(x)
    return str(x.numerator) if x.denominator == 1 else f"{x.numerator}/{x.denominator}"


def document(sys: Doc, inst: Doc, claims: Doc) -> Doc:
    cert = {"id": "model_following@origin", "kind": "model_following", "name": None,
            "theorem": {"name": THEOREM, "citation": "seed 002 §3.2"}, "instantiation": inst,
            "claims": claims,
            "obligations": [{"name": o, "method": "rigorous" if o == "peaking" else "exact", "hint": {}}
                            for o in ORDER]}
    return {"format": "certify-certificate", "version": 2, "source": None, "system_hash": system_hash(sys),
            "system": sys, "certificates": [cert]}


# ---- one chain of length 1: ẋ = v + Δ, |Δ| ≤ δ + L·|e| -----------------------------------------------------
# By hand, for K = [k], P = [p], P_M = [m] and the box |e(0)| ≤ w: A = 0, B = 1, D = [1], so K_ε = k/ε and
# A − BK = −k; Q = −2·(−k)·p = 2kp, so the largest λ with Q ≥ 2λp is λ = k and the largest q is q = 2kp;
# p_min = p_max = p, β = |PB| = p, κ = √(p_max/p_min) = 1. Then ε* = q/(2Lβ) = k/L, and
# σ = (1 − 2Lβε/q)·λ/ε = (1 − Lε/k)·k/ε = k/ε − L (the worst rate of ė = −(k/ε)e + L|e|), and
# r = βδ/(σ·p_min) = δ/σ (the rest point of ė = −(k/ε)e + δ + L·e). The peaks: g(P) = k²/p, g(P_M) = k²/m,
# c(P_M, w) = m·w², c(P, D⁻¹w) = p·w², W = βδ/(σ√p_min) = √p·r, so M = √(m·w²·k²/m) + (k/√p)·√p·r/ε =
# k·w + (k/ε)·r (the model's input ≤ k·w, the process loop's ≤ (k/ε)·r), H = (k/ε)·(w + r), h = (k/ε)·w.

def scalar_hand(k: Fraction, eps: Fraction, lipschitz: Fraction, delta: Fraction,
                w: Fraction) -> dict[str, Any]:
    """The claims of the scalar case, by the closed forms above."""
    sigma = k / eps - lipschitz
    r = delta / sigma
    return {"eps_star": k / lipschitz if lipschitz else None, "decay_rate": sigma, "ultimate_bound": r,
            "overshoot": Fraction(1), "peak_model_following": [k * w + k / eps * r],
            "peak_high_gain": [k / eps * (w + r)], "peak_high_gain_start": [k / eps * w]}


def scalar(k: str = "2", eps: str = "1/4", lipschitz: str = "4", delta: str = "1", w: str = "2",
           p: str = "1/4", m: str = "1") -> Doc:
    """The scalar certificate with every constant at its closed form (the defaults: σ = 4, r = 1/4, ε* =
    1/2, M = 6, H = 18, h = 16; every square root is of a dyadic square, so balls hold them exactly)."""
    kf, ef, lf, df, wf, pf = (Fraction(x) for x in (k, eps, lipschitz, delta, w, p))
    hand = scalar_hand(kf, ef, lf, df, wf)
    inst = {"equilibrium": "origin", "relative_degree": [1], "gain": [[k]], "epsilon": eps,
            "high_gain": [[s(kf / ef)]], "perturbation": {"delta": delta, "lipschitz": lipschitz},
            "P": [[p]], "P_model": [[m]],
            "constants": {"lambda": k, "q": s(2 * kf * pf), "p_min": p, "p_max": p, "beta": p},
            "overshoot": "1", "initial_error": [w],
            "peaks": {"model_following": [s(x) for x in hand["peak_model_following"]],
                      "high_gain": [s(x) for x in hand["peak_high_gain"]]}}
    claims = {key: [s(x) for x in v] if isinstance(v, list) else s(v) for key, v in hand.items()}
    return document(system(["x"]), inst, claims)


def instance(doc: Doc) -> mf.Instance:
    """The kernel's reading of the document's certificate."""
    sys = read_system(doc["system"])
    return mf.instantiate(doc["certificates"][0], sys, "certificates[0]")


def fr(x: Any) -> Any:
    """The kernel's fmpq (or a list of them, or None) as Fractions."""
    if isinstance(x, list):
        return [fr(v) for v in x]
    return None if x is None else Fraction(int(x.p), int(x.q))


def verdict(doc: Doc) -> Any:
    v = verify_document(doc)
    assert v.error is None, v.error
    return v.certificates[0]


def test_scalar_chain_constants_are_the_closed_forms() -> None:
    doc = scalar()
    assert_verified(doc)
    st = instance(doc)
    assert (fr(st.eps_star), fr(st.decay_rate), fr(st.ultimate_bound)) == (Fraction(1, 2), 4, Fraction(1, 4))
    assert fr(st.start) == [16] and {k: fr(v) for k, v in st.peaks.items()} == {"model_following": [6],
                                                                                "high_gain": [18]}
    c = verdict(doc)
    obs = {o.name: o.detail for o in c.obligations}
    assert "σ = (1 − 2Lβε/q)·λ/ε = 4, r = β·δ/(σ·p_min) = 0.25" in obs["bounds"]
    assert "ε = 0.25 < ε* = q/(2Lβ) = 0.5" in obs["eps_star"]
    assert "h = (16)" in obs["peaking"]
    assert "high-gain input(s) 1 exceed at t = 0 every value the model-following input takes" in c.statement
    assert "every ε in (0, 0.5)" in c.statement and "‖e(t)‖ ≤ 1·e^(−4·t)·‖D⁻¹e(0)‖ + 0.25" in c.statement


@pytest.mark.parametrize("case", [
    # σ = 2 − 1 = 1, r = 1/2, ε* = 1, M = 1 + 2·1/2 = 2 = h: the peak is not proved above M
    {"k": "1", "eps": "1/2", "lipschitz": "1", "delta": "1/2", "w": "1", "p": "1", "m": "4"},
    # no perturbation: ε* none (every ε in (0, 1]), σ = 4, r = 0, M = 2, H = h = 4
    {"k": "2", "eps": "1/2", "lipschitz": "0", "delta": "0", "w": "1", "p": "1", "m": "1"},
    # a wide box and a small P: σ = 16 − 8, r = 3/8, M = 4·8 + 16·3/8 = 38, H = 16·(8 + 3/8) = 134, h = 128
    {"k": "4", "eps": "1/4", "lipschitz": "8", "delta": "3", "w": "8", "p": "1/16", "m": "1/4"}])
def test_other_scalar_chains_verify_with_their_closed_forms(case: dict[str, str]) -> None:
    doc = scalar(**case)
    assert_verified(doc)
    st = instance(doc)
    hand = scalar_hand(*(Fraction(case[x]) for x in ("k", "eps", "lipschitz", "delta", "w")))
    assert (fr(st.eps_star), fr(st.decay_rate), fr(st.ultimate_bound), fr(st.start)) == \
        (hand["eps_star"], hand["decay_rate"], hand["ultimate_bound"], hand["peak_high_gain_start"])
    words = verdict(doc).statement
    peaks = hand["peak_high_gain_start"][0] > hand["peak_model_following"][0]
    assert ("high-gain input(s) 1 exceed" in words) == peaks
    assert ("no high-gain input is proved to exceed" in words) == (not peaks)
    assert ("every ε in (0, 1]" in words) == (case["lipschitz"] == "0")


# ---- one chain of length 2: ẍ = v + Δ, K = [2, 3] ----------------------------------------------------------
# A − BK = [[0, 1], [−2, −3]] (poles −1, −2) and P = [[5/4, 1/4], [1/4, 1/4]] solves
# (A − BK)ᵀP + P(A − BK) = −I, so Q = I, q = 1. P's eigenvalues are (3 ± √5)/4 ≈ 0.191, 1.309: p_min = 1/6
# and p_max = 4/3 (P − I/6 and 4/3·I − P have determinant 4/144 > 0); λ = 1/3 < 1/(2·1.309) ≈ 0.382
# (I − 2P/3 has determinant 4/36); PB = (1/4, 1/4), ‖PB‖ = √2/4 ≤ β = 3/8. With L = 2: ε* = q/(2Lβ) = 2/3;
# at ε = 1/2, D = diag(1/2, 1) and K_ε = K·D⁻¹/ε = [8, 6]; σ = (1 − 2·2·3/8·1/2)·(1/3)/(1/2) = 1/6,
# r = βδ/(σ·p_min) = 36·3/8·δ = 27/200 at δ = 1/100; κ = 3 (9 ≥ p_max/p_min = 8). The box |e_1| ≤ 1,
# e_2 = 0 with P_M = P: c(P_M, w) = 5/4, c(P, D⁻¹w) = 5/4·2² = 5; P⁻¹ = [[1, −1], [−1, 5]] so
# g(P) = K·P⁻¹·Kᵀ = 4 − 12 + 45 = 37; W = βδ/(σ√p_min) = (9/400)·√6; M = √(5/4·37) + √37·W/ε =
# √185/2 + (9/200)·√222 ≈ 7.47, H = √37·(√5 + W)/ε = 2·√185 + (9/200)·√222 ≈ 27.9, h = 8·1 > M: the high
# gain peaks.
CHAIN2 = {"eps_star": Fraction(2, 3), "decay_rate": Fraction(1, 6), "ultimate_bound": Fraction(27, 200)}
M2 = math.sqrt(185) / 2 + 9 / 200 * math.sqrt(222)
H2 = 2 * math.sqrt(185) + 9 / 200 * math.sqrt(222)


def up(x: float, scale: int = 10**6) -> str:
    """A rational just above x."""
    return s(Fraction(math.ceil(x * scale), scale))  # type: ignore[return-value]


def chain2(m: str | None = None, h: str | None = None, high_gain: list[str] | None = None,
           p_model: list[list[str]] | None = None) -> Doc:
    m, h = m or up(M2), h or up(H2)
    p = [["5/4", "1/4"], ["1/4", "1/4"]]
    inst = {"equilibrium": "origin", "relative_degree": [2], "gain": [["2", "3"]], "epsilon": "1/2",
            "high_gain": [high_gain or ["8", "6"]], "perturbation": {"delta": "1/100", "lipschitz": "2"},
            "P": p, "P_model": p_model or p,
            "constants": {"lambda": "1/3", "q": "1", "p_min": "1/6", "p_max": "4/3", "beta": "3/8"},
            "overshoot": "3", "initial_error": ["1", "0"],
            "peaks": {"model_following": [m], "high_gain": [h]}}
    claims = {**{key: s(v) for key, v in CHAIN2.items()}, "overshoot": "3", "peak_model_following": [m],
              "peak_high_gain": [h], "peak_high_gain_start": ["8"]}
    return document(system(["x", "v"]), inst, claims)


def test_double_integrator_constants_by_hand() -> None:
    doc = chain2()
    assert_verified(doc)
    st = instance(doc)
    assert (fr(st.eps_star), fr(st.decay_rate), fr(st.ultimate_bound)) == tuple(CHAIN2.values())
    assert fr(st.scaling) == [Fraction(1, 2), 1] and fr(st.start) == [8]
    words = verdict(doc).statement
    assert "high-gain input(s) 1 exceed" in words and "(8)" in words


def test_double_integrator_peaks_just_below_the_closed_forms_are_rejected() -> None:
    below = {"m": s(Fraction(math.floor(M2 * 10**6), 10**6))}
    assert_rejected(chain2(**below), "peaking: M_1 ≥ √(c(P_M, w)·g(P_M)) + √g(P)·W/ε fails")
    below = {"h": s(Fraction(math.floor(H2 * 10**6), 10**6))}
    assert_rejected(chain2(**below), "peaking: H_1 ≥ √g(P)·(√c(P, D⁻¹w) + W)/ε fails")


# ---- every obligation tampered -----------------------------------------------------------------------------

def inst_of(doc: Doc) -> Doc:
    return doc["certificates"][0]["instantiation"]  # type: ignore[no-any-return]


def constants(**changes: str) -> Any:
    return lambda d: inst_of(d)["constants"].update(changes)


def instantiation(**changes: Any) -> Any:
    return lambda d: inst_of(d).update(changes)


def peaks(key: str, value: str) -> Any:
    return lambda d: inst_of(d)["peaks"].update({key: [value]})


def claim(**changes: Any) -> Any:
    return lambda d: d["certificates"][0]["claims"].update(changes)


def dynamics(rate: str) -> Any:
    return lambda d: d["system"]["dynamics"][0].__setitem__(1, rate)


TAMPERED = [
    # the set point is not at rest: ẋ = u + 1 at x = 0, u = 0; ẋ = u·x/x is undefined there
    ("equilibrium", dynamics("u + 1"), ["f_x = 1", "equilibrium 'origin'"]),
    ("equilibrium", dynamics("u*x/x"), ["division by zero"]),
    # K_ε = 5 is not k/ε = 8
    ("scaling", instantiation(high_gain=[["5"]]), ["entry [0][0] of ε·D⁻¹(A − B·K_ε)·D − (A − B·K) is 0.75",
                                                   "K_ε is not the time-scaled K·D⁻¹/ε"]),
    ("P_bounds", constants(p_min="1/3"), ["P − p_min·I is not positive semidefinite"]),
    ("P_bounds", constants(p_max="1/5"), ["p_max·I − P is not positive semidefinite"]),
    ("P_bounds", constants(p_min="0"), ["p_min = 0 is not > 0"]),
    ("P_bounds", constants(p_min="-1/4"), ["is not > 0"]),
    # Q = 1, P = 1/4: Q − 2λP = 1 − λ/2 < 0 at λ = 3; Q − q = 1 − 2 < 0
    ("decrease", constants(**{"lambda": "3"}), ["Q − 2λ·P", "is not positive semidefinite"]),
    ("decrease", constants(q="2"), ["Q − q·I is not positive semidefinite"]),
    ("decrease", constants(**{"lambda": "0"}), ["λ = 0 and q = 1 are not both > 0"]),
    ("decrease", instantiation(P_model=[["-1"]]), ["P_M is not positive definite"]),
    ("decrease", instantiation(P_model=[["0"]]), ["P_M is not positive definite"]),
    # ‖PB‖ = 1/4 > 1/5
    ("coupling", constants(beta="1/5"), ["β²·I − BᵀP²B is not positive semidefinite"]),
    ("coupling", constants(beta="-1/4"), ["β = -0.25 is not ≥ 0"]),
    # ε = ε* = 1/2 (K_ε = k/ε = 4, so that the scaling holds), and L = 8: ε* = 1/4 = ε
    ("eps_star", instantiation(epsilon="1/2", high_gain=[["4"]]),
     ["ε = 0.5 is not below ε* = q/(2Lβ) = 0.5"]),
    ("eps_star", instantiation(perturbation={"delta": "1", "lipschitz": "8"}),
     ["ε = 0.25 is not below ε* = q/(2Lβ) = 0.25"]),
    # κ² p_min ≥ p_max fails: κ = 1/2, or a looser (still true) p_max = 1/2 with κ = 1
    ("bounds", instantiation(overshoot="1/2"), ["the overshoot κ = 0.5 is not ≥ √(p_max/p_min)"]),
    ("bounds", constants(p_max="1/2"), ["the overshoot κ = 1 is not ≥ √(p_max/p_min)"]),
    ("bounds", instantiation(overshoot="-1"), ["the overshoot κ = -1 is not ≥ √(p_max/p_min)"]),
    # M = 6 and H = 18 exactly, so a millionth less is below the bound
    ("peaking", peaks("model_following", "5999999/1000000"), ["M_1 ≥ √(c(P_M, w)·g(P_M)) + √g(P)·W/ε fails"]),
    ("peaking", peaks("high_gain", "17999999/1000000"), ["H_1 ≥ √g(P)·(√c(P, D⁻¹w) + W)/ε fails"]),
    # a wider box: M = 2·3 + 8/4 = 8 > 6, H = 8·(3 + 1/4) = 26 > 18
    ("peaking", instantiation(initial_error=["3"]), ["M_1", "fails"]),
    # claims
    ("claims.decay_rate", claim(decay_rate="5"), ["claimed 5, but the instantiation gives 4"]),
    ("claims.eps_star", claim(eps_star=None), ["claimed None"]),
    ("claims.eps_star", claim(eps_star="1/3"), ["claimed 1/3"]),
    ("claims.ultimate_bound", claim(ultimate_bound="1/5"), ["claimed 1/5"]),
    ("claims.overshoot", claim(overshoot="2"), ["claimed 2"]),
    ("claims.peak_model_following", claim(peak_model_following=["7"]), ["[6]"]),
    ("claims.peak_high_gain", claim(peak_high_gain=["19"]), ["[18]"]),
    ("claims.peak_high_gain_start", claim(peak_high_gain_start=["15"]), ["[16]"]),
]


@pytest.mark.parametrize("step, change, words", TAMPERED, ids=[f"{t[0]}-{i}" for i, t in enumerate(TAMPERED)])
def test_each_tampering_is_rejected_at_its_obligation(step: str, change: Any, words: list[str]) -> None:
    doc = tamper(scalar(), change)
    assert_rejected(doc, step, *words)
    name, detail = failing_obligation(doc)
    assert name == step.split(".")[0] and detail.startswith(step)


def test_double_integrator_scaling_without_d_is_rejected() -> None:
    # K_ε = K/ε = [4, 6] (no D⁻¹): ε·D⁻¹(A − BK_ε)D − (A − BK) = [[0, 0], [1, 0]]
    assert_rejected(chain2(high_gain=["4", "6"]), "scaling", "entry [1][0]", "is 1, not 0")
    # K_ε = K·D⁻¹ (no 1/ε): [4, 3]
    assert_rejected(chain2(high_gain=["4", "3"]), "scaling", "entry [1][0]")


def test_double_integrator_model_matrix_must_be_a_lyapunov_matrix() -> None:
    # P_M = I: (A − BK)ᵀ + (A − BK) = [[0, −1], [−1, −6]] has determinant −1, so it is not ⪯ 0
    assert_rejected(chain2(p_model=[["1", "0"], ["0", "1"]]), "decrease",
                    "−((A − BK)ᵀP_M + P_M(A − BK)) is not positive semidefinite")


def test_every_obligation_has_a_tampering() -> None:
    assert {t[0].split(".")[0] for t in TAMPERED} == {*ORDER, "claims"} and ORDER == list(mf.ORDER)


# ---- bad format: one rejected schema verdict ---------------------------------------------------------------

def drop(key: str) -> Any:
    return lambda d: inst_of(d).pop(key)


SCHEMA = [
    (drop("P_model"), "P_model"),
    (drop("peaks"), "peaks"),
    (lambda d: inst_of(d)["constants"].pop("beta"), "beta"),
    (instantiation(perturbation={"delta": "-1", "lipschitz": "4"}), "must be ≥ 0"),
    (instantiation(perturbation={"delta": "1", "lipschitz": "-4"}), "must be ≥ 0"),
    (instantiation(initial_error=["-2"]), "must be ≥ 0"),
    (instantiation(equilibrium="nowhere"), "the system declares no equilibrium 'nowhere'"),
    (instantiation(epsilon="0"), "ε = 0 is not in (0, 1]"),
    (instantiation(epsilon="2", high_gain=[["1"]]), "ε = 2 is not in (0, 1]"),
    (instantiation(P=[["1", "0"], ["0", "1"]]), "P"),
    (instantiation(initial_error=["1", "1"]), "initial_error"),
    (peaks("high_gain", "x"), "high_gain"),
    (instantiation(epsilon=["1/4"]), "epsilon"),
    (lambda d: d["certificates"][0]["obligations"].pop(), "obligations"),
    (lambda d: d["certificates"][0]["claims"].pop("decay_rate"), "decay_rate"),
    (lambda d: d["certificates"][0]["theorem"].update(name="Lyapunov direct method"), "instantiates"),
    (lambda d: d["system"].update(fast=["x"], perturbation="eps"), "model_following is about ẋ = f(x, u)"),
]


@pytest.mark.parametrize("change, words", SCHEMA)
def test_bad_format_is_one_schema_rejection(change: Any, words: str) -> None:
    doc = tamper(scalar(), change)
    c = verdict(doc)
    assert [(o.name, o.verdict) for o in c.obligations] == [("schema", "rejected")], c.obligations
    assert words in c.obligations[0].detail, c.obligations[0].detail


def test_the_statement_is_empty_only_when_the_schema_fails() -> None:
    good, bad = verdict(scalar()), verdict(tamper(scalar(), drop("P")))
    assert good.statement and good.conclusion.startswith("for the chains (1) toward 'origin', along")
    assert "for every ε in (0, 0.5) the error is ultimately bounded" in good.conclusion
    assert (bad.statement, bad.conclusion) == ("", "")
    assert copy.deepcopy(scalar()) == scalar()  # the builder is pure: each test gets a fresh document


# ---- a declared model mismatch, bounded by the kernel on a region -----------------------------------------
# One chain of length 1 from a plant with a parameter: ẋ = u − g·x, g = 2 in the laws and g_p = 5/2 in the
# plant, output y = x (no extension). Δ = ∂x/∂x·(f_plant − f) = −(g_p − g)·x, so on X = [−9/10, 9/10] the
# exact sup of |Δ| is |g_p − g|·9/10 = 9/20, below the declared m = 1/2. With K = [2], ε = 1/4, L = δ = 0
# and P = [1/4]: λ = k = 2, σ = k/ε = 8;
# γ ≥ √c(P, D⁻¹m) = √(p·m²) = m/2 = 1/4 and s² ≤ p (P ⪰ s²·D², D = [1]): s = 1/2; r = γ/(σ·s) = m·ε/k =
# 1/16, the rest point of ė = −(k/ε)e + m. κ = 1 (κ²s² = p_max). Peaks (W = γ/σ = √p·r, as in the
# closed forms above): M = k·w + (k/ε)·r = 4 + 1/2, H = (k/ε)·(w + r) = 8·(2 + 1/16) = 33/2, h = 16.
MISMATCH_R = Fraction(1, 16)
MISMATCH_ORDER = [*ORDER[:5], "mismatch", *ORDER[5:]]


def mismatched(rate: str = "u - g*x", actual: str = "5/2", region: list[str] | None = None,
               bounds: str = "1/2", gamma: str = "1/4", root: str = "1/2") -> Doc:
    """The scalar certificate of the comment above, its system with the parameter g and the rate ``rate``."""
    doc = scalar(k="2", eps="1/4", lipschitz="0", delta="0", w="2", p="1/4", m="1")
    sys = system(["x"])
    sys["parameters"], sys["dynamics"] = [["g", "2"]], [["x", rate]]
    cert = doc["certificates"][0]
    inst_of(doc)["mismatch"] = {"parameter": "g", "actual": actual, "outputs": ["x"], "extension": None,
                                "region": {"x": region or ["-9/10", "9/10"]}, "bounds": [bounds],
                                "gamma": gamma, "sqrt_p_e": root}
    hand = {"ultimate_bound": s(MISMATCH_R), "peak_model_following": ["9/2"], "peak_high_gain": ["33/2"]}
    cert["claims"].update(hand)
    inst_of(doc)["peaks"] = {"model_following": ["9/2"], "high_gain": ["33/2"]}
    cert["obligations"] = [{"name": o, "method": "rigorous" if o in ("peaking", "mismatch") else "exact",
                            "hint": {}} for o in MISMATCH_ORDER]
    return {**doc, "system": sys, "system_hash": system_hash(sys)}


def test_mismatch_bound_is_the_closed_form() -> None:
    doc = mismatched()
    assert_verified(doc)
    st = instance(doc)
    assert (fr(st.decay_rate), fr(st.ultimate_bound), fr(st.eps_star)) == (8, MISMATCH_R, None)
    c = verdict(doc)
    obs = {o.name: o.detail for o in c.obligations}
    assert "|Δ_c| ≤ m = (0.5) on X" in obs["mismatch"] and "r = γ/(σ·s) = 0.0625" in obs["bounds"]
    assert "with g = 2.5 in the plant (2 in the laws), while the state stays in X" in c.conclusion
    assert "ultimately bounded" in c.conclusion and "X = {x ∈ [-0.9, 0.9]}" in c.statement


def test_a_chain_of_length_2_perturbed_below_its_end() -> None:
    # q̇ = w + (g − 2)·q, ẇ = u with g = 2 in the laws: the chart is (q, w + (g − 2)·q) = (q, w), and the
    # plant's g_p = 9/4 adds Δ = ((g_p − g)·q, 0): off the chain's end. On X = [−9/10, 9/10] × [−1, 1],
    # |Δ_1| ≤ 9/40 < 1/4 and |Δ_1| reaches 9/40 > 22/100. With the
    # double integrator's P, K of chain2 and ε = 1/2 (D = diag(1/2, 1)): D⁻¹m = (1/2, 0), c(P, D⁻¹m) =
    # 5/4·1/4 = 5/16 ≤ γ² = (3/5)²; σ = λ/ε = 2/3; P ⪰ s²·D² fails at s = 1/2 (P − D²/4 = [[19/16, 1/4],
    # [1/4, 0]] has determinant −1/16 < 0) and holds at s = 2/5 (P − 4D²/25 = [[124/100, 1/4], [1/4, 9/100]]
    # has determinant 0.1116 − 0.0625 > 0 and a positive diagonal); r = γ/(σ·s) = (3/5)/((2/3)·(2/5)) = 9/4.
    doc = chain2()
    sys = system(["q", "w"])
    sys["parameters"], sys["dynamics"] = [["g", "2"]], [["q", "w + (g - 2)*q"], ["w", "u"]]
    inst = inst_of(doc)
    inst["perturbation"] = {"delta": "0", "lipschitz": "0"}
    inst["mismatch"] = {"parameter": "g", "actual": "9/4", "outputs": ["q"], "extension": None,
                        "region": {"q": ["-9/10", "9/10"], "w": ["-1", "1"]}, "bounds": ["1/4", "0"],
                        "gamma": "3/5", "sqrt_p_e": "2/5"}
    st = instance({**doc, "system": sys})
    assert fr(st.decay_rate) == Fraction(2, 3) and fr(st.ultimate_bound) == Fraction(9, 4)
    assert mf._mismatch(st)[0] == "rigorous"
    inst["mismatch"]["bounds"] = ["22/100", "0"]
    with pytest.raises(ob.Outcome, match="|Δ_1| ≤ m_1 on X fails"):
        mf._mismatch(instance({**doc, "system": sys}))
    inst["mismatch"] |= {"bounds": ["1/4", "0"], "sqrt_p_e": "1/2"}
    with pytest.raises(ob.Outcome, match="P − s²·D² is not positive semidefinite"):
        mf._mismatch(instance({**doc, "system": sys}))


def mismatch(**changes: Any) -> Any:
    return lambda d: inst_of(d)["mismatch"].update(changes)


MISMATCHED = [
    # a bound below the sup |Δ| = 9/20 on X; the plant's g tampered: sup |Δ| = |3 − 2|·9/10 > 1/2
    (mismatch(bounds=["44/100"]), "mismatch", ["|Δ_1| ≤ m_1 on X fails"]),
    (mismatch(actual="3"), "mismatch", ["|Δ_1| ≤ m_1 on X fails"]),
    (mismatch(region={"x": ["1/2", "1"]}), "mismatch",
     ["the region X does not contain the equilibrium: x = 0 is not in [0.5, 1]"]),
    (mismatch(gamma="249/1000"), "mismatch", ["γ = 0.249 is not ≥ √c(P, D⁻¹m) = √0.0625"]),
    (mismatch(sqrt_p_e="51/100"), "mismatch", ["P − s²·D² is not positive semidefinite"]),
    # the plant's rate not affine in g, or its ∂f/∂g through the input
    (lambda d: d["system"].update(dynamics=[["x", "u - g^2*x/2"]]), "mismatch", ["∂²f_1/∂g² ≡ 0 fails"]),
    (lambda d: d["system"].update(dynamics=[["x", "u - g*x - (g - 2)*u"]]), "mismatch",
     ["∂²f_1/∂g∂u ≡ 0 fails"]),
    (claim(ultimate_bound="1/17"), "claims", ["claimed 1/17, but the instantiation gives 0.0625"]),
    # κ ≥ √(p_max/s²) = 1
    (instantiation(overshoot="99/100"), "bounds", ["κ = 0.99 is not ≥ √(p_max/s²)"]),
]


@pytest.mark.parametrize("change, step, words", MISMATCHED)
def test_a_tampered_mismatch_is_rejected_at_its_obligation(change: Any, step: str, words: list[str]) -> None:
    doc = tamper(mismatched(), change)
    doc["system_hash"] = system_hash(doc["system"])
    assert_rejected(doc, step, *words)
    name, _ = failing_obligation(doc)
    assert name == step


@pytest.mark.parametrize("change, words", [
    (mismatch(parameter="h"), "'h' is not a parameter of the system"),
    (instantiation(perturbation={"delta": "1", "lipschitz": "0"}), "with a mismatch δ must be 0"),
    (mismatch(bounds=["-1"]), "its bounds ≥ 0"),
    (mismatch(sqrt_p_e="0"), "s = 0 is not > 0"),
    (mismatch(region={"x": ["1", "-1"]}), "the lower bound is above the upper"),
    (mismatch(region={}), "missing key 'x'"),
    (lambda d: d["certificates"][0]["obligations"].pop(5), "obligations"),
])
def test_a_malformed_mismatch_is_one_schema_rejection(change: Any, words: str) -> None:
    c = verdict(tamper(mismatched(), change))
    assert [(o.name, o.verdict) for o in c.obligations] == [("schema", "rejected")], c.obligations
    assert words in c.obligations[0].detail, c.obligations[0].detail
