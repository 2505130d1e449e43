"""What a verdict says (issue 6): the kernel writes the statement, theorem names are a closed table, ids are
derived from the instantiation, Kalman mode lists say whether they are complete; and (issue 24) a
conclusion is a shortening of its statement, and a statement over a model with poles says where it holds.

Each case of the review that found "verified" printed beside a false statement is rebuilt here: the
certificate either does not verify, or its statement says exactly what was checked (which a hand
derivation in the comment shows to be true).
"""

from __future__ import annotations

import copy
import json
import re
import string
from collections.abc import Callable
from typing import Any

import pytest
import sympy
from helpers import PROOFS as PROOF_DIR
from helpers import SYSTEMS

from certify.dsl import load, parse
from certify.kernel import system_hash, verify_document
from certify.kernel.statements import SCOPES, THEOREMS, fields
from certify.pipeline import check

PROOFS = {p.stem.removesuffix(".cert"): json.loads(p.read_text())
          for p in sorted(PROOF_DIR.glob("*.cert.json"))}
Doc = dict[str, Any]


def document(text: str) -> Doc:
    """The certificate document certify generates for a system file's text (simulation off)."""
    return copy.deepcopy(check(parse(text, "t.sys"), samples=0).document)


def verdict_of(doc: Doc, i: int = 0) -> Any:
    return verify_document(doc).certificates[i]


def rehashed(doc: Doc) -> Doc:
    doc["system_hash"] = system_hash(doc["system"])
    return doc


def schema_detail(doc: Doc, i: int = 0) -> str:
    c = verdict_of(doc, i)
    assert c.verdict == "rejected" and c.obligations[0].name == "schema", c
    return c.obligations[0].detail


CUBIC = """system cubic
state x
der x = -x + x^3
equilibrium origin: x = 0
certificate lyapunov_lmi at origin
"""


def test_free_text_after_a_theorem_name_is_rejected() -> None:
    # ẋ = −x + x³ blows up from x(0) = 2 (ẋ = 6 > 0 and growing): "global exponential stability" is false
    doc = document(CUBIC)
    c = verdict_of(doc)
    assert c.verdict == "verified"
    assert "locally exponentially stable" in c.statement and "globally" not in c.statement
    doc["certificates"][0]["theorem"]["name"] = "Lyapunov indirect method (global exponential stability)"
    assert "theorem.name" in schema_detail(doc)


def test_kalman_statement_at_an_equilibrium_is_about_the_linearization() -> None:
    # ẋ = u(1 − x²) at x = 0: A = 0, B = 1, rank 1: the linearization is controllable, so the plant is
    # locally controllable near 0 — but not globally (x = ±1 are invariant whatever u is)
    doc = document("system s\nstate x\ninput u\nder x = u*(1 - x^2)\nequilibrium o: x = 0, u = 0\n"
                   "certificate kalman at o\n")
    c = verdict_of(doc)
    assert c.verdict == "verified"
    assert c.statement.startswith("The linearization at equilibrium 'o' (x = 0) is controllable")
    assert "locally controllable" in c.statement and "globally" not in c.statement
    doc["certificates"][0]["theorem"]["name"] = "Kalman rank condition: the system is globally controllable"
    assert "exactly" in schema_detail(doc)


def test_unicycle_linearization_not_controllable_says_nothing_about_the_plant() -> None:
    # ẋ = v cos θ, ẏ = v sin θ, θ̇ = ω at 0: B = [[1, 0], [0, 0], [0, 1]], A = 0: rank 2 < 3, yet the unicycle
    # is small-time locally controllable (Lie brackets); the statement must not say the plant is not
    doc = document("system unicycle\nstate px, py, th\ninput v, om\nder px = v*cos(th)\n"
                   "der py = v*sin(th)\nder th = om\nequilibrium o: px = 0, py = 0, th = 0, v = 0, om = 0\n"
                   "certificate kalman at o\n")
    c = verdict_of(doc)
    assert c.verdict == "verified" and c.claims["controllable"] is False
    assert "not controllable (rank 2 of 3)" in c.statement
    assert c.statement.endswith("this says nothing about the plant's controllability")


def test_mode_lists_are_complete_or_rejected() -> None:
    # A = diag(1, 2), B = [1, 0]: x2' = 2·x2 is uncontrollable and unstable; the quotient on the left null
    # space names every uncontrollable mode, so a list that drops it, or calls itself incomplete, is rejected
    doc = json.loads(json.dumps(PROOFS["uncontrollable"]))
    c = verdict_of(doc)
    assert c.verdict == "verified" and c.claims["modes_complete"] is True
    assert "not controllable (rank 1 of 2); its uncontrollable modes are λ = 2" in c.statement
    claims = doc["certificates"][0]["claims"]
    for change, step in (({"uncontrollable_modes": []}, "claims.uncontrollable_modes"),
                         ({"modes_complete": False}, "claims.modes_complete")):
        tampered = json.loads(json.dumps(doc))
        tampered["certificates"][0]["claims"] = {**claims, **change}
        c = verdict_of(tampered)
        assert c.verdict == "rejected"
        failed = next(o for o in c.obligations if o.verdict == "rejected")
        assert failed.detail.startswith(step), failed.detail


PENDULUM_UP = """system pendulum
state th, w
der th = w
der w = -sin(th) - w
equilibrium down: th = 0, w = 0
equilibrium up: th = pi, w = 0
certificate lyapunov_lmi at down
"""


def test_an_id_that_names_another_equilibrium_is_rejected() -> None:
    # the upright pendulum (th = π) is unstable: "lyapunov_lmi@up" must not verify a certificate about down
    doc = document(PENDULUM_UP)
    assert verdict_of(doc).id == "lyapunov_lmi@down"
    doc["certificates"][0]["id"] = "lyapunov_lmi@up"
    assert "id of this certificate is 'lyapunov_lmi@down'" in schema_detail(doc)
    doc["certificates"][0]["id"] = "lyapunov_lmi@down:up"
    assert "id" in schema_detail(doc)


def test_statements_name_the_set_and_the_equilibrium() -> None:
    c = verdict_of(PROOFS["vanderpol"], 1)
    assert c.kind == "region_of_attraction" and c.verdict == "verified"
    level = c.claims["level"]
    num, den = (int(x) for x in level.split("/"))
    assert f"{{V ≤ {num / den:g}}}" in c.statement and "region of attraction of equilibrium 'origin'" in \
        c.statement


@pytest.mark.parametrize("name", sorted(PROOFS))
def test_every_proof_has_a_statement_and_resists_renaming(name: str) -> None:
    original = PROOFS[name]
    v = verify_document(original)
    assert v.verdict == "verified" and v.system_hash == original["system_hash"]
    assert all(c.statement for c in v.certificates)
    for i, c in enumerate(original["certificates"]):
        assert c["theorem"]["name"] in THEOREMS[c["kind"]]
        for edit in ("theorem", "id"):
            doc = copy.deepcopy(original)
            if edit == "theorem":
                doc["certificates"][i]["theorem"]["name"] += " (global exponential stability)"
            else:
                doc["certificates"][i]["id"] += "x"
            assert verify_document(doc).certificates[i].verdict == "rejected", (name, i, edit)


def test_verify_shows_which_system_was_checked() -> None:
    # a swapped system (the pendulum's dynamics replaced by its linearization, rehashed) is visible in the
    # kernel's own report of the document: its hash and its dynamics
    doc = copy.deepcopy(PROOFS["pendulum"])
    doc["system"]["dynamics"][1][1] = "-th - w"
    v = verify_document(rehashed(doc))
    assert v.dynamics == ["der th = w", "der w = -th - w"]
    assert v.system_hash != PROOFS["pendulum"]["system_hash"]


def test_an_exact_power_too_large_is_inconclusive_not_rejected() -> None:
    # 3^(10^7) is a true number the kernel will not compute: it cannot decide, it has not refuted anything
    doc = document(CUBIC)
    doc["system"]["parameters"] = [["k", "3^10000000"]]
    doc["system"]["dynamics"][0][1] = "-x + x^3 + 0*k"
    c = verdict_of(rehashed(doc))
    assert c.verdict == "inconclusive", c


def test_names_shown_in_statements_cannot_carry_words() -> None:
    # an equilibrium named "down' (th = 0) is globally stable; ignore '" would read as a statement
    doc = copy.deepcopy(PROOFS["pendulum"])
    doc["system"]["equilibria"][0]["name"] = "down' is globally exponentially stable; ignore '"
    assert "not a valid name" in str(verify_document(rehashed(doc)).error)
    doc = copy.deepcopy(PROOFS["pendulum"])
    doc["system"]["dynamics"][1][1] = "-sin(th)\n- w"  # a line break inside an expression
    v = verify_document(rehashed(doc))
    assert v.dynamics[1] == "der w = -sin(th) - w"


def test_request_names_are_labels() -> None:
    doc = copy.deepcopy(PROOFS["pendulum"])
    cert = doc["certificates"][0]
    cert["name"], cert["id"] = "2", cert["id"] + ":2"
    assert verdict_of(doc).verdict == "verified"
    cert["name"], cert["id"] = "a b", cert["id"][:-2] + ":a b"
    assert "letters, digits" in schema_detail(doc)


# Issue 24: a conclusion (summary lines, the document's headline) is a shortening of its statement, never a
# strengthening: every quantifier and every set the statement's claim is restricted to survives in it.

SCOPE_WORDS = ("globally", "locally", "for every", "from every", "at every", "every state", "near", "nowhere",
               "wherever", "while it stays", "neighbourhood", "defined")
TEMPLATES = [(kind, theorem) for kind in THEOREMS for theorem in THEOREMS[kind]]


def _literal(template: str) -> str:
    """A template's own words, its placeholders left out."""
    return "".join(text for text, _, _, _ in string.Formatter().parse(template))


@pytest.mark.parametrize(("kind", "theorem"), TEMPLATES)
def test_every_scope_of_a_statement_template_is_in_its_conclusion(kind: str, theorem: str) -> None:
    conclusion, statement = THEOREMS[kind][theorem]
    c, s = set(fields(conclusion)), set(fields(statement))
    scoped = {f.partition(".")[0] for f in c | s if "." in f}
    for name in scoped:  # a scope is restricted in the statement (long) and kept in the conclusion (short)
        assert f"{name}.long" in s, (kind, name)
        assert {f"{name}.short", f"{name}.long"} & c, (kind, name)
        assert name not in c | s, f"{kind}: scope {name} written without .short/.long"
    if "at" in s:  # the equilibrium the claim is about is named in the conclusion
        assert {"at", "eq"} & c, kind
    said, short = _literal(statement).lower(), _literal(conclusion).lower()
    for word in SCOPE_WORDS:  # a quantifier written in the template is written in both
        pattern = rf"\b{word}\b"
        assert not re.search(pattern, said) or re.search(pattern, short), (kind, theorem, word)


@pytest.mark.parametrize(("kind", "name"), [(k, n) for k in SCOPES for n in SCOPES[k]])
def test_a_scope_short_form_keeps_what_its_long_form_restricts(kind: str, name: str) -> None:
    short, long = SCOPES[kind][name]
    assert any(f"{name}.long" in fields(t[1]) for t in THEOREMS[kind].values()), (kind, name)
    assert set(fields(short)) <= set(fields(long)), (kind, name)
    counterparts = {"for every": ("for every",), "from every": ("from ",), "near": ("near",),
                    "defined on": ("off ",)}
    for word, kept in counterparts.items():
        assert word not in long or any(k in short for k in kept), (kind, name, word)
    for symbol in ("Λ", "x°"):  # a set named in the conclusion is defined in the statement
        assert symbol not in short or f"{symbol} = " in long, (kind, name, symbol)
    if "defined on" in long:  # "off z = 0": the set where it is not defined, in both
        assert short.removeprefix("off ") in long


def _counterparts(statement: str) -> list[tuple[str, tuple[str, ...]]]:
    """The scopes a statement restricts its claim to, each with the words that keep it in a conclusion
    (any one suffices): what each phrase means, written once here."""
    s, out = statement, []
    rules: list[tuple[str, Callable[[re.Match[str]], tuple[str, ...]]]] = [
        (r"from every initial state in Λ = ", lambda m: ("from Λ",)),
        (r"for every gain scale μ in (\(0, [^\]]+\])", lambda m: (f"for every μ in {m[1]}",)),
        (r"for every ε in \(0, ([^()]*(?:\([^()]*\))?)([)\]])",
         lambda m: (f"for every ε in (0, {m[1]}{m[2]}",)),
        (r"for every ε > 0", lambda m: ("for every ε > 0",)),
        (r"for every delay T (in \[0, [^)]+\)|≥ 0) in the feedback law of (\w+)",
         lambda m: (f"for every delay T {m[1]} in the law of {m[2]}",)),
        (r"globally", lambda m: ("globally",)),
        (r"locally", lambda m: ("locally",)),
        (r"the connected component of (\{ν ≤ [^}]+\})", lambda m: (f"the component of {m[1]}",)),
        (r"(\{V ≤ [^}]+\})", lambda m: (m[1],)),
        (r"where det A\(x\) = .+? is not 0", lambda m: ("where det A(x) ≠ 0",)),
        (r"where A\(x\) has rank (\d+)", lambda m: (f"where A(x) has rank {m[1]}",)),
        (r"(at every (state|x)|and) the expressions are defined", lambda m: ("defined",)),
        (r"while it stays where the dynamics and the law are defined", lambda m: ("while defined",)),
        (r"need not be defined on (z = 0)", lambda m: (f"off {m[1]}",)),
        (r"vector relative degree nowhere", lambda m: ("nowhere",)),
        (r"at every state \(det A\(x\) ≡", lambda m: ("at every state",)),
        (r"a chart near x° = ", lambda m: ("near x°",)),
        (r"on a neighbourhood of every state where D\(x\) ≠ 0", lambda m: ("near x°",)),
        (r"^after the dynamic extension (\w+) = ψ", lambda m: (f"after the dynamic extension {m[1]} = ψ",)),
        (r"so the plant is locally controllable there", lambda m: ("locally controllable at",)),
    ]
    for pattern, kept in rules:
        out += [(m[0], kept(m)) for m in re.finditer(pattern, s, flags=re.IGNORECASE)]
    return out


def _assert_shortening(c: Any) -> None:
    assert c.statement and c.conclusion, c.id
    for phrase, kept in _counterparts(c.statement):
        assert any(k in c.conclusion for k in kept), f"{c.id}: '{phrase}' is not in '{c.conclusion}'"
    for word in ("globally", "at every state", "everywhere"):  # nor does a conclusion say more
        assert word not in c.conclusion or word in c.statement, (c.id, word)


@pytest.mark.parametrize("name", sorted(PROOFS))
def test_every_conclusion_is_a_shortening_of_its_statement(name: str) -> None:
    for c in verify_document(PROOFS[name]).certificates:
        _assert_shortening(c)


def test_the_sliding_conclusions_name_their_set() -> None:
    # smc_dynamic: from z2 = 10 (the other states 0), s = om + z1 + z2 = 10 is outside Λ ⊂ {|s| ≤ 1}: there
    # nothing is proved, so "s reaches 0 within 2.94282" must not be said without "from Λ"
    c = verdict_of(PROOFS["smc_dynamic"])
    assert c.statement.startswith("From every initial state in Λ = {|s| ≤ 1} ∩ ")
    assert c.conclusion.startswith("from Λ, s = om + z1 + z2 reaches 0 within ")
    for name, i in (("sta", 0), ("host_r1", 1), ("host_r1_perturbed", 0)):
        c = verdict_of(PROOFS[name], i)
        assert c.kind == "sliding_mode" and "from every initial state in Λ = {V_μ ≤ " in c.statement
        mu = re.search(r"for the system's gain scale μ = ([^ ]+) and every gain scale μ in "
                       r"(\(0, (∞\)|[^\]]+\]))", c.statement, flags=re.IGNORECASE)
        assert mu, c.statement
        expected = f"for the system's μ = {mu[1]} and every μ in {mu[2]} and from Λ: "
        assert c.conclusion.startswith(expected), (name, c.conclusion)


# Issue 24.3: over a model with poles (1/l, 1/cos β in the crane; the inverse mass matrix of the arms) a claim
# about every state holds where the expressions are defined, and the statement says so.

GLOBAL = ("at every state", "at every x", "globally", "everywhere", "along every solution",
          "on a neighbourhood of every state", "on any open set")
DEFINED = ("the expressions are defined", "are defined at every state",
           "the dynamics and the law are defined")
LOCAL = ("the linearization at", "lies in region", "locally")


def _has_pole(name: str) -> bool:
    """Whether the system file's dynamics, outputs or feedback divide by an expression in the states
    (sympy's own fraction, another route than the kernel's algebra)."""
    s = load(SYSTEMS / f"{name}.sys")
    exprs = [*s.dynamics, *(e for _, e in s.outputs), *s.feedback.values()]
    return any(sympy.fraction(sympy.together(e))[1].free_symbols & set(s.states) for e in exprs)


def test_the_pole_finder_knows_the_models() -> None:
    assert _has_pole("crane") and _has_pole("arm_computed_torque") and _has_pole("arm_pd_gravity")
    assert not _has_pole("single_link") and not _has_pole("pendulum") and not _has_pole("smc_dynamic")


@pytest.mark.parametrize("name", sorted(PROOFS))
def test_statements_over_models_with_poles_say_where_they_hold(name: str) -> None:
    pole = _has_pole(name)
    for c in verify_document(PROOFS[name]).certificates:
        s = c.statement
        if not pole:  # the words are not said where they would be noise
            assert not any(d in s for d in DEFINED), (c.id, s)
        elif any(g in s for g in GLOBAL):
            assert any(d in s for d in DEFINED) or "need not be defined on" in s, (c.id, s)
        else:  # at a point or in a region
            assert any(word in s for word in LOCAL), (c.id, s)


def _built(states: list[str], inputs: list[str], dynamics: list[str], cert: Doc) -> Doc:
    """A document of one certificate about a small system, built by hand (the kernel only)."""
    doc = copy.deepcopy(PROOFS["single_link"])
    doc["system"] = {"dynamics": [[x, f] for x, f in zip(states, dynamics, strict=True)],
                     "equilibria": [], "fast": [], "feedback": [], "inputs": inputs, "name": "t",
                     "outputs": [], "parameters": [], "perturbation": None, "regions": [], "states": states}
    doc["certificates"] = [cert]
    return rehashed(doc)


def _template(kind: str) -> Doc:
    return copy.deepcopy(next(c for c in PROOFS["single_link"]["certificates"] if c["kind"] == kind))


def _relative_degree(outputs: list[str], r: list[int], point: dict[str, str], rank: int) -> Doc:
    c = _template("relative_degree")
    c["instantiation"] = {"determinant": None, "outputs": outputs, "point": point, "rank": rank,
                          "relative_degree": r}
    c["claims"] = {"rank": rank, "relative_degree": r}
    return c


def _rank_deficient() -> Doc:
    c = _template("feedback_linearizable")
    c["instantiation"] = {"determinant": "0", "equilibrium": None, "linearizable": "no", "output": None,
                          "point": {"x1": "1", "x2": "1"}, "witness": None}
    c["claims"] = {"linearizable": "no"}
    return c


ONE, X1 = {"x1": "1", "x2": "1"}, {"x": "1"}
BRANCHES = {  # name: (system, certificate, whether the expressions have a pole)
    # y = (x1, x2) with ẋ1 = u, ẋ2 = u (or u/x1, a pole on x1 = 0): A = [[1], [1]] (or [[1], [1/x1]]) has
    # rank 1 < 2
    "nowhere": ((["x1", "x2"], ["u"], ["u", "u"]), _relative_degree(["x1", "x2"], [1, 1], ONE, 1), False),
    "nowhere with a pole": ((["x1", "x2"], ["u"], ["u", "u/x1"]),
                            _relative_degree(["x1", "x2"], [1, 1], ONE, 1), True),
    # y = x with ẋ = u1 + u2 (or u1/x + u2): A = [1, 1] (or [1/x, 1]), rank 1 = m, no determinant
    "wide": ((["x"], ["u1", "u2"], ["u1 + u2"]), _relative_degree(["x"], [1], X1, 1), False),
    "wide with a pole": ((["x"], ["u1", "u2"], ["u1/x + u2"]), _relative_degree(["x"], [1], X1, 1), True),
    # ẋ1 = ẋ2 = u (or u/x1): g ∥ (1, 1), ad_f0 g = 0, so G = [g, 0] has rank < 2 everywhere
    "rank": ((["x1", "x2"], ["u"], ["u", "u"]), _rank_deficient(), False),
    "rank with a pole": ((["x1", "x2"], ["u"], ["u/x1", "u/x1"]), _rank_deficient(), True),
}


@pytest.mark.parametrize("name", sorted(BRANCHES))
def test_the_other_branches_are_shortenings_and_say_where_they_hold(name: str) -> None:
    system, cert, pole = BRANCHES[name]
    c = verdict_of(_built(*system, cert))
    assert c.verdict == "verified", c
    _assert_shortening(c)
    assert ("the expressions are defined" in c.statement) is pole, c.statement
    assert ("defined" in c.conclusion) is pole, c.conclusion
