"""An attacker holds the certificate file, system and hash included: every false claim, impossible value or
absurd size below must come out rejected or inconclusive (never verified), with the failing step named,
quickly, and without an exception escaping ``verify_document``.

The first group is the holes this audit found and fixed (each test fails on the kernel before the fix);
then the attacks the kernel already stopped; then the refusals of absurd sizes; then a seeded mutation
fuzz of the real certificates in proofs/.
"""

from __future__ import annotations

import copy
import json
import random
import re
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from helpers import (
    assert_not_verified,
    assert_rejected,
    assert_verified,
    diag,
    failing,
    inst,
    interval,
    kalman,
    kalman_system,
    lasalle,
    lmi,
    roa,
    sos,
    tamper,
)
from helpers import lyapunov_document as document
from helpers import lyapunov_pendulum as pendulum
from helpers import lyapunov_system as system

from certify.kernel import evaluate, parse_expression, system_hash, verify, verify_document
from certify.kernel import numbers as nb
from certify.kernel.expr import names

Doc = dict[str, Any]
ORIGIN_X = [{"name": "o", "state": [["x", "0"]], "input": []}]


def one_state_lmi(f: str, a: str, alpha: str = "0", theorem: str = "Lyapunov indirect method") -> Doc:
    doc = document(system(["x"], [f], equilibria=ORIGIN_X), "lyapunov_lmi",
                   {"A": [[a]], "P": [["1"]], "decay_rate": alpha},
                   {"P": [["1"]], "decay_rate": alpha, "exponentially_stable": True}, "o")
    doc["certificates"][0]["theorem"]["name"] = theorem
    return doc


def claims(doc: Doc) -> Doc:
    return doc["certificates"][0]["claims"]  # type: ignore[no-any-return]


def quick(doc: object, limit: float = 5.0) -> Any:
    """verify_document, which must not raise; the time guard is loose (each refusal below takes well under
    a second, and without its fix would take minutes, hours or crash the process): not a benchmark."""
    start = time.perf_counter()
    verdict = verify_document(doc)
    assert time.perf_counter() - start < limit
    assert verdict.verdict != "verified"
    return verdict


# ---- holes found and fixed -----------------------------------------------------------------------------
def test_negative_decay_rate_does_not_prove_stability() -> None:
    # ẋ = x is unstable; with α = -2, −(AᵀP + PA + 2αP) = −(2 − 4) = 2 > 0 held and "exponentially_stable:
    # true" verified. AᵀP + PA ≺ −2αP only bounds the growth; stability needs α ≥ 0.
    doc = one_state_lmi("x", "1", "-2", "Lyapunov theorem for linear systems")
    assert_rejected(doc, "lyapunov_decrease", "decay_rate = -2 is not ≥ 0")
    assert_verified(one_state_lmi("-x", "-1", "1/2", "Lyapunov theorem for linear systems"))


@pytest.mark.parametrize("f", ["-x + x^(3/2)", "-x + x^sqrt(2)", "-x + (x^2)^(3/4)"])
def test_non_integer_power_at_zero_has_no_jacobian(f: str) -> None:
    # x^(3/2) is undefined for x < 0: there is no linearization at x* = 0, but the forward-mode derivative
    # (3/2)·0^(1/2) = 0 gave A = -1 and a verified "exponentially stable"
    assert_rejected(one_state_lmi(f, "-1"), "linearization", "not differentiable where its base is 0")
    up = {"name": "o", "state": [["x", "0"], ["y", "0"]], "input": [["u", "0"]]}
    sys = kalman_system("k", [["x", "y + x^(3/2)"], ["y", "u"]], ["x", "y"], ["u"], equilibria=[up])
    doc = {"format": "certify-certificate", "version": 2, "source": None, "system_hash": system_hash(sys),
           "system": sys,
           "certificates": [kalman([["0", "1"], ["0", "0"]], [["0"], ["1"]], [0, 1], [0, 1], 2, "o")]}
    assert_rejected(doc, "linearization", "not differentiable")
    assert_verified(one_state_lmi("-x + x^2", "-1"))  # an integer power is fine


def test_singular_p_raised_zero_division() -> None:
    # P = 0 made level_in_region (P⁻¹) and the cover (P = UᵀDU) divide by 0: ZeroDivisionError escaped
    for p in ([["0", "0"], ["0", "0"]], [["1", "1"], ["1", "1"]]):
        doc = tamper(interval(), lambda d, p=p: inst(d).update(P=p))
        verdict, bad = failing(doc)
        assert verdict == "rejected" and bad[0].name == "P_positive_definite"
        assert {o.name: o.verdict for o in bad}["level_in_region"] == "inconclusive"


def test_unknown_equilibrium_of_lasalle_raised_key_error() -> None:
    doc = tamper(lasalle(), lambda d: inst(d).update(equilibrium="nowhere"))
    assert_rejected(doc, "equilibrium", "no equilibrium 'nowhere'")


def test_vdot_claim_must_be_defined_everywhere() -> None:
    # −(th² + w²)·th/th equals −wᵀDw wherever it is defined, but it is undefined at th = 0
    doc = tamper(pendulum(), lambda d: claims(d).update(Vdot="-(th^2 + w^2)*th/th"))
    assert assert_not_verified(doc, "claims") == "inconclusive"


@pytest.mark.parametrize("where", ["version", "claims", "method", "cover"])
def test_huge_integers_are_described_not_printed(where: str) -> None:
    # str() of an int above 4300 digits raises ValueError in Python 3.11: it escaped from error messages
    huge = 10**5000
    doc = lmi("1/10") if where != "cover" else interval()
    if where == "version":
        doc["version"] = huge
    elif where == "claims":
        claims(doc)["decay_rate"] = huge
    elif where == "method":
        doc["certificates"][0]["obligations"][0]["method"] = huge
    else:
        inst(doc)["cover"] = [huge, "outside", "outside"]
    verdict = quick(doc)
    text = " ".join([verdict.error or ""] + [o.detail for c in verdict.certificates for o in c.obligations])
    assert "an integer of 16610 bits" in text or "0 ≤ d < 2" in text


# ---- attacks the kernel already stopped (kept as regression tests) --------------------------------------
def test_claims_must_equal_the_instantiation() -> None:
    assert_rejected(tamper(roa(), lambda d: claims(d).update(level="1/4")), "claims.level")
    assert_rejected(tamper(interval(), lambda d: claims(d).update(level="1/20")), "claims.level")
    assert_rejected(tamper(interval(), lambda d: claims(d).update(region="other")), "claims.region")
    assert_rejected(tamper(lmi(), lambda d: claims(d).update(P=[["5/4", "1/4"], ["1/4", "1/3"]])), "claims.P")
    assert_rejected(tamper(sos(), lambda d: claims(d).update(V="x^2 + 2*y^2")), "claims.V")
    assert_rejected(tamper(sos(), lambda d: claims(d).update(globally_asymptotically_stable=False)),
                    "claims.globally_asymptotically_stable")


@pytest.mark.parametrize("build, theorem", [
    (sos, "Lyapunov sublevel-set estimate of the region of attraction"), (lmi, "Lyapunov direct method"),
    (roa, "Lyapunov direct method"), (pendulum, "LaSalle invariance principle"),
    (lasalle, "Lyapunov direct method"), (interval, "Kalman rank condition")])
def test_theorem_must_match_the_kind(build: Callable[[], Doc], theorem: str) -> None:
    doc = tamper(build(), lambda d: d["certificates"][0]["theorem"].update(name=theorem))
    assert_rejected(doc, "schema", "instantiates")


def test_inputs_without_feedback_have_no_closed_loop() -> None:
    def open_loop(d: Doc) -> None:
        d["system"]["inputs"], d["system"]["dynamics"][0][1] = ["u"], d["system"]["dynamics"][0][1] + " + u"
    for build in (sos, roa, pendulum, lasalle, interval):
        doc = build()
        doc["system"]["feedback"] = []
        assert_rejected(tamper(doc, open_loop), "equilibrium", "no feedback law")


def test_feedback_laws_use_only_parameters_and_states() -> None:
    for law in ("u", "-q - v + u"):
        doc = tamper(lasalle(), lambda d, law=law: d["system"]["feedback"][0].__setitem__(1, law))
        verdict = quick(doc)
        assert verdict.error.startswith("schema: system.feedback[0][1]: unknown name 'u'")


def test_equilibrium_null_needs_a_linear_system() -> None:
    doc = document(system(["x"], ["-x + x^3"]), "lyapunov_lmi",
                   {"A": [["-1"]], "P": [["1"]], "decay_rate": "0"},
                   {"P": [["1"]], "decay_rate": "0", "exponentially_stable": True})
    assert_rejected(doc, "equilibrium", "affine")
    assert_rejected(one_state_lmi("-x + x^3", "-1", theorem="Lyapunov theorem for linear systems"),
                    "equilibrium", "affine")


@pytest.mark.parametrize("f", ["-x + abs(x)", "-x + sign(x)*x^2", "-x + sqrt(x^2)", "-x + x*abs(x)",
                               "-x + x^2*sin(1/x)", "-x + exp(-1/x^2)", "-x + x^x"])
def test_non_smooth_vector_fields_have_no_linearization(f: str) -> None:
    assert_not_verified(one_state_lmi(f, "-1"), "equilibrium" if "/x" in f or "x^x" in f else "linearization")


@pytest.mark.parametrize("v, step", [
    ("3/2*th^2 + th*w + w^2 + 0/th", "derivative_identity"),  # undefined at th = 0
    ("3/2*th^2*(1 + cos(th))/(1 + cos(th)) + th*w + w^2", "derivative_identity"),  # undefined at th = π
    ("3/2*th^2 + th*w + w^2 + exp(th) - exp(th)", "V_form"), ("3/2*th^2 + th*w + w^2 + log(th^2 + 1) - "
                                                              "log(th^2 + 1)", "V_form"),
    ("3/2*th^2 + th*w + w^2 + 1", "V_form"),  # V(x*) ≠ 0
    ("(3/2 + th^2)*th^2 + th*w + w^2", "S_positive_definite")])  # S = th² is not bounded by an atom
def test_identity_v_must_be_a_defined_quadratic_form(v: str, step: str) -> None:
    s = [["3/2 + th^2", "1/2"], ["1/2", "1"]] if "3/2 + th^2" in v else None
    doc = tamper(pendulum(v=v, s=s), lambda d: claims(d).update(V=v))
    assert_not_verified(doc, step)


def test_exact_algebra_needs_rational_parameters() -> None:
    doc = tamper(sos(), lambda d: (d["system"].update(parameters=[["k", "sqrt(2)"]]),
                                   d["system"]["dynamics"][0].__setitem__(1, "-k*x + y - x^3")))
    assert assert_not_verified(doc, "polynomial") == "inconclusive"
    target = {"name": "t", "state": [["q", "sqrt(2)"], ["v", "0"]], "input": [["u", "0"]]}
    doc = tamper(lasalle(feedback="-(q - sqrt(2)) - v"), lambda d: (d["system"].update(equilibria=[target]),
                                                                    inst(d).update(equilibrium="t")))
    verdict, bad = failing(doc)
    details = {o.name: o.detail for o in bad}
    assert verdict == "inconclusive" and "needs rational parameters" in details["V_form"]


def test_vector_field_undefined_inside_the_sublevel_set() -> None:
    pole = "-sin(th) - w + 0/(th - 1/10)"  # undefined at th = 1/10, inside {V ≤ c}
    doc = tamper(interval(), lambda d: d["system"]["dynamics"][1].__setitem__(1, pole))
    assert assert_not_verified(doc, "cover") == "inconclusive"
    sos_pole = ("-x + y - x^3 + 0/x", "-x - y - y^3")
    assert_rejected(sos(f=sos_pole), "equilibrium", "division by zero")


@pytest.mark.parametrize("change, step, words", [
    (lambda d: inst(d)["positivity"].update(basis=[[1, 0], [0, -1]]), "schema", "not in [0, 1000]"),
    (lambda d: inst(d)["positivity"].update(basis=[[1, 0], [0, 1, 0]]), "schema", "expected 2 elements"),
    (lambda d: inst(d)["positivity"].update(gram=[["0", "1"], ["0", "0"]]), "schema", "not symmetric"),
    (lambda d: inst(d)["positivity"].update(gram=[["0"]]), "schema", "expected 2 elements"),
    (lambda d: inst(d)["decrease"].update(basis=[[10**9, 0]] * 5), "schema", "not in [0, 1000]"),
    (lambda d: inst(d).update(epsilon="-1"), "polynomial", "epsilon = -1 is not > 0"),
])
def test_sos_schema_and_values(change: Callable[[Doc], object], step: str, words: str) -> None:
    assert_rejected(tamper(sos(), change), step, words)


def test_intervals_covers_and_regions() -> None:
    doc = tamper(lmi(), lambda d: inst(d).update(A=[["0", "1"], ["-2", ["-2", "-4"]]]))
    assert_rejected(doc, "schema", "lo -2 > hi -4")
    assert_rejected(interval("0"), "level_in_region", "level = 0 is not > 0")
    doc = tamper(interval(), lambda d: d["system"]["regions"][0]["bounds"].pop(0))
    assert_rejected(doc, "level_in_region", "does not bound")
    cover = copy.deepcopy(interval()["certificates"][0]["instantiation"]["cover"])
    cover[1][1][1][1] = "linear"  # [-1, -1/2] × [-1, -1/2]: far from x*
    assert_rejected(interval(cover=cover), "cover", "x*_th ≤ hi fails")
    # the same cover on a region of half the size: its boxes no longer are the ones the labels were for
    doc = tamper(interval(), lambda d: d["system"].update(regions=[{"name": "box", "bounds": [
        ["th", "-1/2", "1/2"], ["w", "-1/2", "1/2"]]}]))
    assert_not_verified(doc, "cover")


def test_identity_and_lasalle_data() -> None:
    assert_rejected(pendulum(d=[["1", "0"], ["0", "0"]]), "derivative_identity")  # D ⪰ 0 only
    doc = tamper(pendulum(), lambda d: inst(d)["decrease"].update(states=["w"], D=[["1"]]))
    assert_rejected(doc, "derivative_identity")
    doc = tamper(pendulum(d=[["1", "0"], ["0", "0"]]), lambda d: claims(d).update(Vdot="-th^2"))
    assert_not_verified(doc, "derivative_identity")
    assert_rejected(lasalle(k="0"), "invariance")  # K with a zero column
    doc = tamper(lasalle(), lambda d: inst(d)["decrease"].update(D=[["0"]]))
    assert_rejected(doc, "derivative_identity")
    s = [["1/4 + cos(th)", "1/2"], ["1/2", "1"]]  # indefinite where cos th < 0
    v = "(1/4 + cos(th))*th^2 + th*w + w^2"
    for atoms in ([], ["sin(th)"], ["cos(th)", "cos(th)"], ["cos(pi)"], ["cos(th)"], ["cos(th + 0*w)"]):
        for cover in ("positive", [0, "positive", [0, "positive", "positive"]]):
            doc = tamper(pendulum(v=v, s=s, atoms=atoms, cover=cover if atoms else "positive"),
                         lambda d: claims(d).update(V=v))
            assert_not_verified(doc, "S_positive_definite")


def test_kalman_claims_follow_the_kernels_own_matrices() -> None:
    sys = kalman_system("k", [["x", "y"], ["y", "0*u"]], ["x", "y"], ["u"])
    doc = {"format": "certify-certificate", "version": 2, "source": None, "system_hash": system_hash(sys),
           "system": sys,
           "certificates": [kalman([["0", "1"], ["0", "0"]], [["0"], ["1"]], [0, 1], [0, 1], 2)]}
    verdict, bad = failing(doc)
    assert verdict == "rejected" and bad[0].name == "linearization"
    sys = kalman_system("k", [["x", "y"], ["y", "u*x"]], ["x", "y"], ["u"])
    doc["system"], doc["system_hash"] = sys, system_hash(sys)
    assert_rejected(doc, "equilibrium", "affine")


# ---- absurd sizes are refused quickly -------------------------------------------------------------------
def test_polynomial_blow_up_is_refused() -> None:
    # a 40-character V whose expansion has C(50, 10) ≈ 10¹⁰ terms: FLINT aborted the process (no memory)
    xs = [f"x{i}" for i in range(10)]
    unit = [[int(i == j) for j in range(10)] for i in range(10)]
    v = f"({' + '.join(xs)} + 1)^40"
    doc = document(system(xs, [f"-{x}" for x in xs]), "sos_lyapunov", {
        "V": v, "epsilon": "1", "positivity": {"basis": unit, "gram": diag(*["1"] * 10)},
        "decrease": {"basis": unit, "gram": diag(*["1"] * 10)}},
        {"V": v, "degree": 40, "globally_asymptotically_stable": True})
    obligations = {o.name: o for o in quick(doc).certificates[0].obligations}
    assert obligations["polynomial"].verdict == "inconclusive"
    assert "more than 1000000 terms" in obligations["polynomial"].detail


def test_substitution_blow_up_is_refused() -> None:
    # f = u + u + … (30 000 times) with a law of 30 000 terms: 9·10⁸ nodes once substituted
    law, f = "+".join(["x"] * 30_000), "+".join(["u"] * 30_000)
    doc = document(system(["x"], [f], ("u",), (law,)), "lyapunov_lmi",
                   {"A": [["1"]], "P": [["1"]], "decay_rate": "0"},
                   {"P": [["1"]], "decay_rate": "0", "exponentially_stable": True})
    assert "more than 1000000 nodes" in quick(doc).certificates[0].obligations[0].detail


def test_exact_rationals_that_grow_are_refused() -> None:
    # k₀ = 2^(10⁶), kᵢ = kᵢ₋₁²: thirty squarings would need 2^30 million bits
    params = [["k0", "(2^1000)^1000"]] + [[f"k{i}", f"k{i - 1}*k{i - 1}"] for i in range(1, 30)]
    doc = tamper(lmi(), lambda d: d["system"].update(parameters=params))
    assert "more than 1048576 bits" in quick(doc).certificates[0].obligations[0].detail
    for v in ("x^1000000000", "x^(10^900)", "x^2 + y^2 + 0^(10^900)"):
        assert_not_verified(tamper(sos(), lambda d, v=v: inst(d).update(V=v)), "polynomial")
    doc = tamper(lmi(), lambda d: d["system"].update(parameters=[["k", "9" * 1000 + "^" + "9" * 1000]]))
    assert assert_not_verified(doc, "equilibrium") == "inconclusive"  # a limit, not a refutation


def test_huge_documents_are_refused_before_any_work() -> None:
    tree: Any = "outside"
    for _ in range(24):  # 2²⁴ leaves (shared: no JSON file holds them, but verify_document takes objects)
        tree = [0, tree, tree]
    assert "more than 1000000 JSON values" in quick(interval(cover=tree)).error
    assert "more than 1000000 JSON values" in quick(interval(cover=["outside"] * 10**7)).error
    deep: Any = "outside"
    for _ in range(100_000):
        deep = [0, deep, "outside"]
    assert "nested deeper than 64" in quick(interval(cover=deep)).error
    assert "at most 100000 characters" in quick(tamper(lmi(), lambda d: d["system"].update(
        parameters=[["k", "9" * 10**6]]))).error
    assert_rejected(tamper(lmi(), lambda d: inst(d).update(P=[["1" * 10**6, "0"], ["0", "1"]])), "schema")


def test_covers_are_counted_before_they_are_walked() -> None:
    # 2¹⁸ = 262 144 leaves within the JSON limit: refused before the first leaf is evaluated
    tree: Any = "outside"
    for i in range(18):
        tree = [i % 2, tree, copy.deepcopy(tree) if i < 3 else tree]
    detail = quick(interval(cover=tree)).certificates[0].obligations[3].detail
    assert "more than 200000 leaves" in detail


def test_every_document_has_a_work_budget(monkeypatch: pytest.MonkeyPatch) -> None:
    doc = interval()
    assert_verified(doc)
    monkeypatch.setattr(verify, "budget", lambda: nb.budget(20_000))
    verdict, bad = failing(doc)
    assert verdict == "inconclusive" and all(o.verdict == "inconclusive" for o in bad)
    assert "work than the kernel's budget" in bad[-1].detail
    monkeypatch.setattr(verify, "budget", lambda: nb.budget(1000))  # spent reading the system
    assert "work than the kernel's budget" in quick(doc).error
    nb.charge(10**12)  # outside a document check (a generator calling the kernel's helpers): not counted


# ---- randomized mutations of the real certificates -------------------------------------------------------
PROOFS = {p.name: json.loads(p.read_text()) for p in sorted((Path(__file__).parent.parent / "proofs").glob(
    "*.cert.json"))}
#: Hints, whose changes may leave a certificate true (covers, a Gram basis, the order of states, root
#: brackets, the witness point of a rank).
HINTS = ("cover", "S_cover", "basis", "states", "faces", "z_covers", "zxi_covers", "crossings", "point")


def _paths(x: Any, p: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    items = x.items() if isinstance(x, dict) else enumerate(x) if isinstance(x, list) else []
    return [p] + [q for k, v in items for q in _paths(v, p + (k,))]


def _at(doc: Any, p: tuple[Any, ...]) -> Any:
    for k in p:
        doc = doc[k] if isinstance(doc, dict | list) and (k in doc if isinstance(doc, dict) else
                                                         isinstance(k, int) and k < len(doc)) else None
    return doc


def _mutate(doc: Doc, rng: random.Random) -> tuple[Any, ...]:
    """One random change: a digit, a number, a sign, an operator, a swap, a dropped key or element, another
    type; the path changed."""
    p = rng.choice(_paths(doc)[1:])
    parent, v = _at(doc, p[:-1]), _at(doc, p)
    if isinstance(v, str) and rng.random() < 0.8:
        digits = [m.start() for m in re.finditer(r"\d", v)]
        ops = [i for i, c in enumerate(v) if c in "+-*/^"]
        choice = rng.randrange(5)
        if choice == 0 and digits:
            i = rng.choice(digits)
            v = v[:i] + str((int(v[i]) + rng.randint(1, 9)) % 10) + v[i + 1:]
        elif choice == 1 and ops:
            i = rng.choice(ops)
            v = v[:i] + rng.choice("+-*/^") + v[i + 1:]
        elif choice == 2:
            v = v[1:] if v.startswith("-") else "-" + v
        else:
            v = rng.choice([v + "+1", v + "*x", "(" + v + ")^2", "0", "1", v.replace("cos", "sin"), v[:-1]])
    elif isinstance(v, bool):
        v = not v
    elif isinstance(v, int):
        v = rng.choice([v + 1, v - 1, 0, -1, 10**9])
    elif isinstance(v, list) and len(v) >= 2 and rng.random() < 0.5:
        i, j = rng.sample(range(len(v)), 2)
        v = list(v)
        v[i], v[j] = v[j], v[i]
    elif isinstance(parent, dict) and rng.random() < 0.3:
        del parent[p[-1]]
        return p
    elif isinstance(v, list) and v:
        v = v[:-1] if rng.random() < 0.5 else v + [copy.deepcopy(v[-1])]
    else:
        v = rng.choice([None, 0, 1.5, "x", [], {}, True, "-1"])
    parent[p[-1]] = v
    return p


def _meaning(v: Any) -> Any:
    """A value up to rewriting: a number or constant expression by its value, an expression by its tree."""
    if isinstance(v, list):
        return [_meaning(x) for x in v]
    if isinstance(v, dict):
        return {k: _meaning(x) for k, x in v.items()}
    if isinstance(v, str):
        try:
            node = parse_expression(v)
            return str(evaluate(node, {})) if not names(node) else node
        except Exception:
            return ("text", v)
    return (type(v).__name__, v)


def _still_true(original: Doc, p: tuple[Any, ...], mutated: Doc) -> bool:
    """Whether a verified mutant may be genuinely true: the change is outside the claims and the
    instantiation (the system is checked, not trusted; a dropped certificate leaves fewer claims), in a
    hint (a cover tree, the order of a Gram basis or of the states of w, a bracket of a root: other hints
    can be as good),
    without a change of meaning (``"10/8"`` for ``"5/4"``), an equilibrium named for the origin
    replaced by null (the same point), or the components of a composite certificate's error permuted (W,
    ψ and φ are the same)."""
    if p[0] != "certificates" or len(p) < 3 or p[2] not in ("claims", "instantiation") or set(p) & set(HINTS):
        return True
    if _meaning(_at(original, p)) == _meaning(_at(mutated, p)):
        return True
    if p[2:] == ("instantiation", "error") and isinstance(_at(mutated, p), list) and \
            sorted(map(str, _at(mutated, p))) == sorted(map(str, _at(original, p))):
        return True  # W = |q|² and ψ, φ do not change when the error's components are permuted
    if p[2:] == ("instantiation", "equilibrium") and _at(mutated, p) is None:
        eq = next(e for e in original["system"]["equilibria"] if e["name"] == _at(original, p))
        return all(x == "0" for _, x in eq["state"])
    return False


def mutation_fuzz(count: int, seed: int) -> dict[str, int]:
    rng, tally = random.Random(seed), {"verified": 0, "rejected": 0, "inconclusive": 0}
    for _ in range(count):
        name = rng.choice(sorted(PROOFS))
        doc = copy.deepcopy(PROOFS[name])
        p = _mutate(doc, rng)
        if isinstance(doc.get("system"), dict) and rng.random() < 0.9:
            doc["system_hash"] = system_hash(doc["system"])  # the attacker rehashes what they changed
        verdict = verify_document(doc)  # must not raise
        tally[verdict.verdict] += 1
        if verdict.verdict == "verified":
            assert _still_true(PROOFS[name], p, doc), (name, p, _at(PROOFS[name], p), _at(doc, p))
    return tally


def test_mutation_fuzz_of_the_proofs() -> None:
    """200 seeded mutations (about 0.4 s each, most of it re-verifying); ``mutation_fuzz(20_000, seed)`` by
    hand is the larger run."""
    assert PROOFS, "no certificates in proofs/"
    tally = mutation_fuzz(200, seed=2026)
    assert tally["rejected"] > tally["verified"] > 0


def test_fuzz_tells_true_from_false() -> None:
    name, i = next((n, i) for n, d in sorted(PROOFS.items()) for i, c in enumerate(d["certificates"])
                   if "level" in c["claims"])
    doc, level = PROOFS[name], ("certificates", i, "claims", "level")
    num, _, den = _at(doc, level).partition("/")
    for value, true in ((f"{num}0/{den or 1}0", True), (f"{num}1/{den or 1}", False)):
        changed = copy.deepcopy(doc)
        changed["certificates"][i]["claims"]["level"] = value
        assert _still_true(doc, level, changed) is true
