"""The system as written is defined on every box a kind reasons about (certify/kernel/domain.py).

The exact algebra reduces e2/e2 to 1, and the sliding-mode identities never meet an exogenous block's rates,
so a right-hand side undefined on a surface crossing Λ could verify. Each attack below edits a committed
proof's embedded system (rehashed, as an attacker would) so that every identity still holds exactly, and the
kernel must leave the certificate unverified at ``bounds``, naming the written expression and the box. A
control edit that is defined everywhere ((e1² + 1)/(e1² + 1)) still verifies, and with the new check
switched off the attacks do verify: the check, not something else, stops them.
"""

from __future__ import annotations

import json
import math
from typing import Any

import pytest
from flint import arb, fmpq
from helpers import PROOFS, tamper

from certify.kernel import domain, sliding
from certify.kernel.errors import DomainError, Undecidable
from certify.kernel.expr import parse_expression
from certify.kernel.obligations import Outcome
from certify.kernel.verify import verify_document

Doc = dict[str, Any]


def proof(name: str) -> Doc:
    return json.loads((PROOFS / f"{name}.cert.json").read_text())  # type: ignore[no-any-return]


def ball(lo: float, hi: float) -> arb:
    return arb(fmpq(*lo.as_integer_ratio())).union(arb(fmpq(*hi.as_integer_ratio())))


# ---- the primitive ------------------------------------------------------------------------------------
@pytest.mark.parametrize("text, box", [
    ("1/(2*e1 - 1)", {"e1": (0.0, 1.0)}),            # the pole e1 = 1/2 is inside
    ("e2/e2", {"e2": (-1.0, 1.0)}),                  # reduced to 1 by the algebra, undefined at e2 = 0
    ("log(x)", {"x": (0.0, 1.0)}),                   # log 0
    ("sqrt(x)", {"x": (-0.25, 1.0)}),                # a negative argument
    ("x^(1/3)", {"x": (-1.0, 1.0)}),                 # a real power of a negative number
    ("tan(x)", {"x": (1.0, 2.0)}),                   # the pole π/2 ≈ 1.5708
    ("x^(-2)", {"x": (-1.0, 1.0)}),
])
def test_undefined_somewhere_on_the_box(text: str, box: dict[str, tuple[float, float]]) -> None:
    env = {x: ball(*b) for x, b in box.items()}
    with pytest.raises((Undecidable, DomainError)):
        domain.enclosure(parse_expression(text), env)
    with pytest.raises(Outcome) as e:
        domain.defined_on({"f": parse_expression(text)}, env, "the box B")
    assert e.value.verdict == "inconclusive" and "f (as written)" in e.value.detail and "the box B" in \
        e.value.detail


@pytest.mark.parametrize("text, fn", [
    ("sqrt(abs(s))*sign(s)", lambda s: math.copysign(math.sqrt(abs(s)), s)),   # the super-twisting term
    ("abs(s)^(1/2)", lambda s: math.sqrt(abs(s))),
    ("(s^2 + 1)/(s^2 + 1)", lambda s: 1.0),
    ("log(abs(s) + 1) - exp(s)", lambda s: math.log(abs(s) + 1) - math.exp(s)),
    ("sign(s)", lambda s: float((s > 0) - (s < 0))),
])
def test_total_functions_are_defined_across_zero(text: str, fn: Any) -> None:
    """Defined at every point of [−1, 1] (sign and abs are total; a root of abs is defined at 0), and the
    enclosure holds the values computed in floats at sample points, s = 0 included."""
    v = domain.enclosure(parse_expression(text), {"s": ball(-1.0, 1.0)})
    for s in (-1.0, -0.3, 0.0, 1e-9, 0.5, 1.0):
        assert arb(fn(s)).union(arb(fn(s))).overlaps(arb(v) if isinstance(v, fmpq) else v), (text, s)


# ---- sliding_mode: the attacks ------------------------------------------------------------------------
def rate(doc: Doc, state: str, written: str) -> Doc:
    def change(d: Doc) -> None:
        d["system"]["dynamics"] = [[x, written if x == state else f] for x, f in d["system"]["dynamics"]]
    return tamper(doc, change)


def written(doc: Doc, state: str) -> str:
    return next(f for x, f in doc["system"]["dynamics"] if x == state)


PHI = "(1 + 1/(2*e1 - 1))"  # the speed-up: undefined and unbounded on e1 = 1/2, inside the e-disk


def sped_up(doc: Doc) -> Doc:
    """ė1 = e2·φ, ė2 = −e1·φ: e1² + e2² is still conserved exactly."""
    return rate(rate(doc, "e1", f"e2*{PHI}"), "e2", f"-e1*{PHI}")


# (proof, state, factor): one per law and block type: the sliding state, an ISS block, an exogenous block,
# the integral state; the factor vanishes inside the box of the cover (every bound there is symmetric).
CANCELLED = [("smc_dynamic", "z2", "e2/e2"), ("smc_dynamic", "z1", "om/om"), ("smc_dynamic", "e1", "e1/e1"),
             ("sta", "v", "(e2 - 1/2)/(e2 - 1/2)"), ("sta", "om", "z1/z1"), ("sta", "e2", "e1/e1"),
             ("host_r1_perturbed", "xi", "e2/e2"), ("host_r1_perturbed", "z", "(xi - 1)/(xi - 1)")]


def attacks() -> list[tuple[str, str, Doc]]:
    out = [("smc_dynamic", "e1", sped_up(proof("smc_dynamic"))), ("sta", "e1", sped_up(proof("sta")))]
    for name, state, factor in CANCELLED:
        doc = proof(name)
        out.append((name, state, rate(doc, state, f"({written(doc, state)})*{factor}")))
    return out


def sliding_verdict(doc: Doc) -> Any:
    verdict = verify_document(doc)
    return next(c for c in verdict.certificates if c.kind == "sliding_mode")


@pytest.mark.parametrize("name, state, doc", attacks(), ids=lambda x: x if isinstance(x, str) else "")
def test_written_dynamics_undefined_in_the_set_do_not_verify(name: str, state: str, doc: Doc) -> None:
    c = sliding_verdict(doc)
    assert c.verdict == "inconclusive", c.to_dict()
    bad = [o for o in c.obligations if o.verdict != "verified"]
    assert [o.name for o in bad] == ["bounds"], [(o.name, o.detail) for o in bad]
    assert f"the rate of {state} (as written) is not proved defined on the box [" in bad[0].detail


#: the attacks the kernel verified before the check (the others met an evaluation of the rate on a box)
BEFORE = {("smc_dynamic", "e1"), ("smc_dynamic", "z2"), ("smc_dynamic", "z1"), ("sta", "v"),
          ("host_r1_perturbed", "xi"), ("host_r1_perturbed", "z")}


@pytest.mark.parametrize("name, state, doc", [a for a in attacks() if a[:2] in BEFORE],
                         ids=lambda x: x if isinstance(x, str) else "")
def test_the_attacks_verify_without_the_check(monkeypatch: pytest.MonkeyPatch, name: str, state: str,
                                              doc: Doc) -> None:
    """Without the definedness check these certificates verify: the attack is real (every identity holds
    exactly, and the bounds are about Δ alone), and the new check is what stops it."""
    monkeypatch.setattr(sliding, "_defined", lambda st, box: None)
    assert sliding_verdict(doc).verdict == "verified"


def test_a_factor_defined_everywhere_still_verifies() -> None:
    doc = proof("smc_dynamic")
    assert sliding_verdict(rate(doc, "e2", f"({written(doc, 'e2')})*(e1^2 + 1)/(e1^2 + 1)")).verdict == \
        "verified"


# ---- "equilibrium" is checked where it is said ----------------------------------------------------------
def moved(doc: Doc, name: str, state: str, value: str) -> Doc:
    def change(d: Doc) -> None:
        eq = next(e for e in d["system"]["equilibria"] if e["name"] == name)
        eq["state"] = [[x, value if x == state else v] for x, v in eq["state"]]
    return tamper(doc, change)


def by_kind(doc: Doc, kind: str) -> Any:
    return next(c for c in verify_document(doc).certificates if c.kind == kind)


# Hand derivations: the crane at α = 1 (at rest otherwise, u = 0) has α̈ = −g·sin(1)/(l·cos 0) ≠ 0; the single
# link at w = 6 has q̇ = w = 6 ≠ 0; the arm at θ2 = 1 has θ̇1 = θ2 = 1 ≠ 0.
@pytest.mark.parametrize("name, eq, state, value, rate", [
    ("crane", "hanging", "alpha", "1", "f_dalpha"), ("single_link", "target", "w", "6", "f_q"),
    ("arm_computed_torque", "target", "theta2", "1", "f_theta1")])
def test_linearizing_law_at_a_point_that_is_not_an_equilibrium(name: str, eq: str, state: str, value: str,
                                                                rate: str) -> None:
    c = by_kind(moved(proof(name), eq, state, value), "linearizing_law")
    first = next(o for o in c.obligations if o.verdict != "verified")
    assert (c.verdict, first.name, first.verdict) == ("rejected", "equilibrium", "rejected"), first.detail
    assert f"{rate} = " in first.detail and f"equilibrium '{eq}'" in first.detail


def test_the_committed_equilibria_are_checked() -> None:
    for name in ("crane", "single_link", "arm_computed_torque"):
        c = by_kind(proof(name), "linearizing_law")
        assert c.verdict == "verified" and c.obligations[0].name == "equilibrium"
        assert "f(x*, u*) = 0" in c.obligations[0].detail


def test_feedback_linearizable_names_an_equilibrium_only_when_it_is_one() -> None:
    """single_link's certificate taken at x° = 'target' (q = 1/2, w = 0): the equilibrium is named while it is
    one, not once w = 6 is declared (x° moved with it, so that only the word could change)."""
    doc = proof("single_link")
    fl = next(i for i, c in enumerate(doc["certificates"]) if c["kind"] == "feedback_linearizable")

    def at(w: str) -> Any:
        def change(d: Doc) -> None:
            d["certificates"][fl]["instantiation"].update(equilibrium="target", point={"q": "1/2", "w": w})
        return by_kind(tamper(moved(doc, "target", "w", w), change), "feedback_linearizable")
    rest, moving = at("0"), at("6")
    assert rest.verdict == "verified" and "equilibrium 'target'" in rest.statement, rest.statement
    assert moving.verdict == "verified" and "equilibrium" not in moving.statement, moving.statement


# ---- every interval/cover and global kind: a cancelled factor whose surface crosses the set ----------------
# (proof, kind, state, factor, obligation, words): the factor vanishes at a point of the certificate's set off
# its equilibrium (by hand: pendulum V = wᵀPw at th = 1/4, w = 0 is 3/32 < 7.499; upright at th = 3, w = 0:
# 3/2·(π − 3)² < 0.9999; implicit_scalar's box has |u| ≤ 22/25; vanderpol V(0, 1/4) = 1/16 < 2.3; the global
# kinds hold every point).
ACROSS = [("pendulum", "interval_lyapunov", "w", "(th - 1/4)/(th - 1/4)", "cover", "on the box"),
          ("pendulum_upright", "interval_lyapunov", "w", "(th - 3)/(th - 3)", "cover", "on the box"),
          ("implicit_scalar", "singular_perturbation_lyapunov", "x", "(u - 1/10)/(u - 1/10)", "constants",
           "the rate of x (as written) is not proved defined on the box"),
          ("arm_pd_gravity", "lasalle", "theta2", "(theta4 - 1/4)/(theta4 - 1/4)", "derivative_identity",
           "the denominator 1*theta4 + -1/4 may vanish"),
          ("single_link", "lyapunov_identity", "w", "(w - 1/4)/(w - 1/4)", "derivative_identity",
           "the denominator 1*w + -1/4 may vanish"),
          ("vanderpol", "region_of_attraction", "x1", "(x2 - 1/4)/(x2 - 1/4)", "polynomial",
           "not a polynomial"),
          ("duffing", "sos_lyapunov", "x1", "(x2 - 1)/(x2 - 1)", "polynomial", "not a polynomial")]


@pytest.mark.parametrize("name, kind, state, factor, step, words", ACROSS,
                         ids=[f"{a[0]}-{a[1]}" for a in ACROSS])
def test_a_cancelled_factor_crossing_the_set_does_not_verify(name: str, kind: str, state: str, factor: str,
                                                            step: str, words: str) -> None:
    doc = proof(name)
    assert by_kind(doc, kind).verdict == "verified"
    c = by_kind(rate(doc, state, f"({written(doc, state)})*{factor}"), kind)
    bad = [o for o in c.obligations if o.verdict != "verified"]
    assert c.verdict in ("rejected", "inconclusive") and bad[0].name == step and words in bad[0].detail, \
        [(o.name, o.detail) for o in bad]


# ---- the super-twisting gain scales: the system's own μ first, no sentinel ------------------------------
def test_a_perturbation_whose_derivative_vanishes_holds_for_every_mu() -> None:
    """host_r1_perturbed with Δ constant (1/10): Δ̇ = 0, so R̄0 = R̄1 = 0 bound it and the super-twisting
    inequality holds for every μ > 0: the words say (0, ∞), not the μ_max the certificate had to carry."""
    doc = proof("host_r1_perturbed")
    i = next(k for k, c in enumerate(doc["certificates"]) if c["kind"] == "sliding_mode")

    def change(d: Doc) -> None:
        d["system"]["dynamics"] = [[x, f.replace("(e1/5 + sin(z)/10)", "(1/10)")] for x, f in
                                   d["system"]["dynamics"]]
        c = d["certificates"][i]
        c["instantiation"]["perturbation"] = "1/10"
        for key in ("drift", "loop", "delta_t", "delta_z"):
            c["instantiation"]["constants"][key] = c["claims"][key] = "0"
        c["instantiation"]["constants"]["delta"] = c["claims"]["delta"] = "1/10"
    c = by_kind(tamper(doc, change), "sliding_mode")
    assert c.verdict == "verified", [(o.name, o.detail) for o in c.obligations if o.verdict != "verified"]
    assert c.conclusion.startswith("for the system's μ = 0.5 and every μ in (0, ∞) and from Λ"), c.conclusion
