"""Kalman certificates written by hand: each verified, and each tampering rejected at the right step."""

from __future__ import annotations

import copy
import json
import re
from collections.abc import Callable
from typing import Any

import pytest
from helpers import (
    SQRT2,
    double_integrator,
    ex211,
    failing,
    irrational,
    kalman,
    kalman_document,
    kalman_system,
)
from helpers import kalman_pendulum as pendulum

from certify.kernel import (
    FormatError,
    ObligationVerdict,
    system_hash,
    verify_document,
    verify_file,
)

Doc = dict[str, Any]


def tamper(doc: Doc, change: Callable[[Doc], object], rehash: bool = True) -> Doc:
    """``doc`` changed; the attacker rehashes the system and keeps ids consistent with the equilibria (so
    that the obligation under test, not the schema, decides)."""
    out = copy.deepcopy(doc)
    change(out)
    if rehash:
        out["system_hash"] = system_hash(out["system"])
    for c in out.get("certificates", []):
        eq = c.get("instantiation", {}).get("equilibrium") if isinstance(c, dict) else None
        if isinstance(c, dict) and c.get("kind") == "kalman" and c.get("id", "").startswith("kalman"):
            c["id"] = f"kalman@{eq}" if eq else "kalman"
    return out


def at(equilibrium: str | None) -> Callable[[Doc], None]:
    """Move the first certificate to ``equilibrium``, with the theorem that goes with it."""
    def change(d: Doc) -> None:
        cert(d)["instantiation"]["equilibrium"] = equilibrium
        cert(d)["theorem"]["name"] = "Kalman rank condition" + (
            " for the linearization at an equilibrium" if equilibrium else "")
    return change


def cert(doc: Doc) -> Doc:
    return doc["certificates"][0]  # type: ignore[no-any-return]


def assert_rejected(doc: Doc, step: str, *words: str) -> None:
    verdict, bad = failing(doc)
    assert verdict == "rejected"
    assert bad[0].verdict == "rejected" and bad[0].name == re.split("[.:]", step)[0]
    assert bad[0].detail.startswith(step), bad[0].detail
    for w in words:
        assert w in bad[0].detail, bad[0].detail


@pytest.mark.parametrize("build", [double_integrator, ex211, pendulum, irrational])
def test_hand_written_certificates_verify(build: Callable[[], Doc]) -> None:
    verdict = verify_document(build())
    assert verdict.verdict == "verified", verdict.to_dict()
    assert all(o.verdict == "verified" for c in verdict.certificates for o in c.obligations)
    assert verdict.certificates[0].obligations[-1].name == "claims"
    assert json.loads(json.dumps(verdict.to_dict()))["verdict"] == "verified"


def test_methods_and_details() -> None:
    obligations = {o.name: o for o in verify_document(irrational()).certificates[0].obligations}
    assert obligations["linearization"].method == "rigorous"
    assert obligations["rank_lower_bound"].method == "rigorous"
    assert "≠ 0" in obligations["rank_lower_bound"].detail
    di = {o.name: o for o in verify_document(double_integrator()).certificates[0].obligations}
    assert di["rank_lower_bound"].method == "exact" and "is -1" in di["rank_lower_bound"].detail
    assert "system itself" in di["equilibrium"].detail
    pend = {o.name: o for o in verify_document(pendulum()).certificates[0].obligations}
    assert "linearization there" in pend["equilibrium"].detail
    modes = {o.name: o for o in verify_document(ex211()).certificates[0].obligations}["uncontrollable_modes"]
    assert "all the uncontrollable modes" in modes.detail


def test_equilibrium_named_on_linear_system() -> None:
    doc = tamper(double_integrator(), at("origin"))
    assert verify_document(doc).verdict == "verified"


def test_changed_number_in_a() -> None:
    doc = tamper(double_integrator(), lambda d: cert(d)["instantiation"]["A"][0].__setitem__(1, "2"))
    assert_rejected(doc, "linearization", "A[0][1]", "the certificate says it equals 2")


def test_zero_minor_is_rejected() -> None:
    doc = tamper(ex211(), lambda d: cert(d)["obligations"][2]["hint"].update(rows=[1]))
    assert_rejected(doc, "rank_lower_bound: minor rows [1] cols [0] of the controllability matrix is 0")
    doc = tamper(double_integrator(), lambda d: cert(d)["obligations"][2]["hint"].update(cols=[0, 0]))
    assert_rejected(doc, "rank_lower_bound", "repeated index")


def test_float_where_a_rational_belongs(tmp_path: Any) -> None:
    doc = tamper(double_integrator(), lambda d: cert(d)["instantiation"]["A"][1].__setitem__(0, 0.5))
    verdict = verify_document(doc)
    assert verdict.verdict == "rejected" and verdict.certificates == []
    assert verdict.error == ("schema: certificates[0].instantiation.A[1][0]: expected an exact rational "
                             "string, found the float 0.5")
    path = tmp_path / "float.cert.json"
    path.write_text(json.dumps(doc).replace("0.5", "0.50"))
    assert "found the float 0.50" in str(verify_file(path).error)
    good = tmp_path / "good.cert.json"
    good.write_text(json.dumps(double_integrator(), indent=1, sort_keys=True) + "\n")
    assert verify_file(good).verdict == "verified"


def test_wrong_system_hash() -> None:
    doc = tamper(double_integrator(), lambda d: d.update(system_hash="sha256:" + "12ab" * 16), rehash=False)
    verdict = verify_document(doc)
    assert verdict.verdict == "rejected"
    assert str(verdict.error).startswith("system_hash: recorded sha256:12ab")
    assert system_hash(doc["system"]) in str(verdict.error)


def test_modified_dynamics_with_the_old_hash() -> None:
    def change(d: Doc) -> None:
        d["system"]["dynamics"][1][1] = "2*u"
    doc = tamper(double_integrator(), change, rehash=False)
    assert str(verify_document(doc).error).startswith("system_hash:")
    rehashed = tamper(double_integrator(), change)
    assert_rejected(rehashed, "linearization", "B[1][0]")


def test_claim_rank_two_on_ex211() -> None:
    doc = tamper(ex211(), lambda d: cert(d)["claims"].update(rank=2))
    assert_rejected(doc, "claims.rank", "claimed 2", "1 ≤ rank ≤ 1")
    doc = tamper(ex211(), lambda d: cert(d)["claims"].update(controllable=True))
    assert_rejected(doc, "claims.controllable")
    doc = tamper(ex211(), lambda d: cert(d)["claims"].update(uncontrollable_modes=["1"]))
    assert_rejected(doc, "claims.uncontrollable_modes")
    doc = tamper(ex211(), lambda d: cert(d)["claims"].update(n=3))
    assert_rejected(doc, "claims.n")


def test_rank_below_n_needs_the_upper_bound() -> None:
    # without rank_upper_bound: rank ≤ 2 only, and the modes have no W to be computed on
    doc = tamper(ex211(), lambda d: cert(d)["obligations"].pop(3))
    verdict, bad = failing(doc)
    assert verdict == "rejected"
    assert [o.verdict for o in bad] == ["inconclusive", "rejected"]
    assert "left null vectors" in bad[0].detail and bad[1].detail.startswith("claims.rank: "), bad
    assert "1 ≤ rank ≤ 2" in bad[1].detail


def test_fake_left_null_vector() -> None:
    doc = tamper(ex211(), lambda d: cert(d)["obligations"][3]["hint"].update(left_null_vectors=[["1", "0"]]))
    assert_rejected(doc, "rank_upper_bound", "left null vector 0")
    doc = tamper(ex211(), lambda d: cert(d)["obligations"][3]["hint"].update(
        left_null_vectors=[["0", "1"], ["0", "2"]]))
    assert_rejected(doc, "rank_upper_bound", "linearly dependent")


def test_wrong_quotient() -> None:
    # W = [0, 1] and A = diag(1, 2): WA = [0, 2] = 2·W, so Ā = [2]; Ā = [1] would name the controllable mode 1
    def change(d: Doc) -> None:
        cert(d)["obligations"][4]["hint"]["quotient"] = [["1"]]
        cert(d)["claims"]["uncontrollable_modes"] = ["1"]
    assert_rejected(tamper(ex211(), change), "uncontrollable_modes", "WA ≠ ĀW")


def test_quotient_of_the_wrong_size_is_a_schema_error() -> None:
    doc = tamper(ex211(), lambda d: cert(d)["obligations"][4]["hint"].update(
        quotient=[["2", "0"], ["0", "2"]]))
    verdict, bad = failing(doc)
    assert verdict == "rejected" and "quotient" in bad[0].detail


def two_oscillators(second: str = "-x2 + u") -> Doc:
    """x1'' = −x1 + u, x2'' = −x2 + u: the difference x1 − x2 is an undamped oscillator u cannot reach."""
    sys = kalman_system("oscillators", [["x1", "v1"], ["v1", "-x1 + u"], ["x2", "v2"], ["v2", second]],
                        ["x1", "v1", "x2", "v2"], ["u"])
    a = [["0", "1", "0", "0"], ["-1", "0", "0", "0"], ["0", "0", "0", "1"], ["0", "0", "-1", "0"]]
    # C = [B AB A²B A³B] has columns (0,1,0,1), (1,0,1,0), …: rank 2 (rows 0, 1); W = rows of x1 − x2, v1 − v2
    return kalman_document(sys, kalman(a, [["0"], ["1"], ["0"], ["1"]], [0, 1], [0, 1], 4,
                                       null=[["1", "0", "-1", "0"], ["0", "1", "0", "-1"]],
                                       quotient=[["0", "1"], ["-1", "0"]], modes=("i", "-i")))


def test_complex_modes_are_named_and_complete() -> None:
    # by hand: (x1 − x2)'' = −(x1 − x2), eigenvalues ±i, and n − rank = 2 of them: the list is complete
    c = verify_document(two_oscillators()).certificates[0]
    assert c.verdict == "verified"
    assert c.claims["modes_complete"] is True and sorted(c.claims["uncontrollable_modes"]) == ["-i", "i"]
    assert "its uncontrollable modes are λ = i, λ = -i" in c.statement
    doc = tamper(two_oscillators(), lambda d: cert(d)["claims"].update(uncontrollable_modes=["i", "i"]))
    assert_rejected(doc, "claims.uncontrollable_modes", "shows ['i', '-i']")


def test_defective_mode_counts_twice() -> None:
    # A = [[2, 1], [0, 2]], B = 0: a Jordan block, one eigenvector only, but both modes are uncontrollable
    sys = kalman_system("jordan", [["x1", "2*x1 + x2 + 0*u"], ["x2", "2*x2"]], ["x1", "x2"], ["u"])
    doc = kalman_document(sys, kalman([["2", "1"], ["0", "2"]], [["0"], ["0"]], [], [], 2,
                                      null=[["1", "0"], ["0", "1"]], quotient=[["2", "1"], ["0", "2"]],
                                      modes=("2", "2")))
    c = verify_document(doc).certificates[0]
    assert c.verdict == "verified" and c.claims["modes_complete"] is True, c.obligations
    doc = tamper(doc, lambda d: cert(d)["claims"].update(uncontrollable_modes=["2"]))
    assert_rejected(doc, "claims.uncontrollable_modes")


def test_non_equilibrium_point() -> None:
    def change(d: Doc) -> None:
        d["system"]["equilibria"][0]["state"][1][1] = "1"
        at("origin")(d)
    assert_rejected(tamper(double_integrator(), change), "equilibrium", "f_q = 1 ≠ 0")
    doc = tamper(double_integrator(), at("nowhere"))
    assert_rejected(doc, "equilibrium", "no equilibrium 'nowhere'")


def test_null_equilibrium_needs_affine_dynamics() -> None:
    doc = tamper(pendulum(), at(None))
    assert_rejected(doc, "equilibrium", "affine", "f_w")


def test_unknown_kind() -> None:
    verdict = verify_document(tamper(double_integrator(), lambda d: cert(d).update(kind="lyapunov")))
    assert verdict.verdict == "rejected"
    detail = verdict.certificates[0].obligations[0].detail
    assert detail.startswith("kind: unknown certificate kind 'lyapunov'")


def test_interval_not_containing_the_true_value() -> None:
    assert_rejected(irrational(entry=["1", "14/10"]), "linearization", "B[1][0]")
    above = irrational(entry=["1415/1000", "1416/1000"])
    assert_rejected(above, "linearization", "says it lies in [283/200, 177/125]", "B[1][0]")


def test_overlapping_interval_is_inconclusive() -> None:
    lo = "1414213562373095048801688724209698078569671/" + "1" + "0" * 42  # inside the kernel's ball
    verdict, bad = failing(irrational(entry=[lo, "2"]))
    assert verdict == "inconclusive" and bad[0].name == "linearization"
    assert "cannot decide" in bad[0].detail


def test_exact_entry_for_irrational_value() -> None:
    assert_rejected(irrational(entry="1"), "linearization", "the certificate says it equals 1")
    assert verify_document(irrational(k="sqrt(9/4)", entry="3/2")).verdict == "verified"


def test_minor_enclosure_containing_zero_is_inconclusive() -> None:
    verdict, bad = failing(irrational(k="sqrt(2)^2 - 2", entry=["-1/1000", "1/1000"]))
    assert verdict == "inconclusive"
    assert bad[0].name == "rank_lower_bound" and "contains 0" in bad[0].detail


def test_upper_bound_needs_exact_matrices() -> None:
    doc = tamper(irrational(), lambda d: d["system"]["dynamics"][1].__setitem__(1, "k*q"))
    c = cert(doc)
    c["instantiation"].update(A=[["0", "1"], [SQRT2, "0"]], B=[["0"], ["0"]])
    assert verify_document(doc).certificates[0].verdict == "rejected"  # B = 0: the minor is 0
    c["claims"].update(rank=0, controllable=False)
    c["obligations"][2]["hint"] = {"rows": [], "cols": []}
    c["obligations"] += [{"name": "rank_upper_bound", "method": "exact",
                          "hint": {"left_null_vectors": [["1", "0"], ["0", "1"]]}},
                         {"name": "uncontrollable_modes", "method": "exact",
                          "hint": {"quotient": [["0", "1"], [SQRT2, "0"]]}}]
    verdict, bad = failing(doc)
    assert verdict == "inconclusive" and bad[0].name == "rank_upper_bound" and "irrational" in bad[0].detail


def test_missing_keys() -> None:
    doc = tamper(double_integrator(), lambda d: cert(d).pop("claims"))
    assert_rejected(doc, "schema", "missing key 'claims'")
    doc = tamper(double_integrator(), lambda d: d["system"].pop("outputs"))
    assert str(verify_document(doc).error) == "schema: system: missing key 'outputs'"
    doc = tamper(double_integrator(), lambda d: d.pop("system_hash"), rehash=False)
    assert "missing key 'system_hash'" in str(verify_document(doc).error)
    doc = tamper(double_integrator(), lambda d: cert(d)["obligations"][2]["hint"].pop("cols"))
    assert_rejected(doc, "schema", "missing key 'cols'")


def test_obligation_order_and_names() -> None:
    doc = tamper(double_integrator(), lambda d: cert(d)["obligations"].reverse())
    assert_rejected(doc, "schema", "in this order")
    doc = tamper(double_integrator(), lambda d: cert(d)["obligations"][0].update(name="trust_me"))
    assert_rejected(doc, "schema", "unknown obligation 'trust_me'")


def test_theorem_name_must_be_kalman() -> None:
    doc = tamper(double_integrator(), lambda d: cert(d)["theorem"].update(name="Lyapunov's direct method"))
    assert_rejected(doc, "schema", "Kalman rank condition")
    doc = tamper(pendulum(), lambda d: cert(d)["theorem"].update(
        name="Kalman rank condition for the linearization at an equilibrium"))
    assert verify_document(doc).verdict == "verified"


def test_wrong_version_and_format() -> None:
    doc = tamper(double_integrator(), lambda d: d.update(version=1), rehash=False)
    assert str(verify_document(doc).error).startswith("version: this kernel reads version 2, found")
    doc = tamper(double_integrator(), lambda d: d.update(version=True), rehash=False)
    assert verify_document(doc).verdict == "rejected"
    doc = tamper(double_integrator(), lambda d: d.update(format="other"), rehash=False)
    assert str(verify_document(doc).error).startswith("format:")
    assert verify_document([1, 2]).verdict == "rejected"


def test_duplicate_certificate_ids() -> None:
    doc = double_integrator()
    doc["certificates"].append(copy.deepcopy(cert(doc)))
    assert "duplicate id" in str(verify_document(doc).error)


def test_verify_file_errors(tmp_path: Any) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": \n  "x",,}')
    with pytest.raises(FormatError) as e:
        verify_file(bad)
    assert e.value.line == 2 and "invalid JSON" in e.value.message
    bad.write_text('{"a": NaN}')
    with pytest.raises(FormatError, match="NaN"):
        verify_file(bad)
    bad.write_text('{"a": 1, "a": 2}')
    with pytest.raises(FormatError, match="duplicate key"):
        verify_file(bad)
    with pytest.raises(FormatError, match="cannot read"):
        verify_file(tmp_path / "missing.json")


def test_only_the_kernel_constructs_verified() -> None:
    with pytest.raises(ValueError, match="only the kernel"):
        ObligationVerdict("x", "exact", "verified", "")
    assert ObligationVerdict("x", "exact", "rejected", "no").to_dict()["verdict"] == "rejected"
    with pytest.raises(ValueError):
        ObligationVerdict("x", "exact", "maybe", "")


def test_hint_indices() -> None:
    doc = tamper(double_integrator(), lambda d: cert(d)["obligations"][2]["hint"].update(rows=[0, 2]))
    assert_rejected(doc, "rank_lower_bound", "rows[1]: 2 is not in [0, 1]")
    doc = tamper(double_integrator(), lambda d: cert(d)["obligations"][2]["hint"].update(rows=[0]))
    assert_rejected(doc, "rank_lower_bound", "different lengths")


def test_unknown_keys_and_methods() -> None:
    doc = tamper(double_integrator(), lambda d: cert(d).update(note="trust me"))
    assert_rejected(doc, "schema", "unknown key 'note'")
    doc = tamper(double_integrator(), lambda d: cert(d)["obligations"][1].update(method="numeric"))
    assert_rejected(doc, "schema", "method")


