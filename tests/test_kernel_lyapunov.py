"""Lyapunov certificates written by hand (every Gram matrix and P derived in the comments): each verified,
and each tampering rejected (or left inconclusive, never verified) at the obligation that fails."""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import Any

import pytest
from flint import fmpq, fmpq_mat
from helpers import (
    P_LMI,
    TRIG,
    V_PEND,
    assert_not_verified,
    assert_rejected,
    assert_verified,
    diag,
    hand_cover,
    inertia,
    inst,
    interval,
    lasalle,
    lmi,
    roa,
    sos,
    tamper,
)
from helpers import lyapunov_document as document
from helpers import lyapunov_pendulum as pendulum
from helpers import lyapunov_system as system

from certify.kernel import Undecidable, verify_document
from certify.kernel.algebra import Algebra
from certify.kernel.closedloop import closed_loop
from certify.kernel.expr import parse_expression
from certify.kernel.linalg import ldlt_failing_pivot
from certify.kernel.lyapunov import interval_leaf, lie_derivative
from certify.kernel.obligations import Outcome
from certify.kernel.schema import read_system

Doc = dict[str, Any]


# ---- lyapunov_lmi: der x = v; der v = u; feedback u = -2x - 3v, so A = [[0, 1], [-2, -3]] -------------
# The document written by hand, derived in its comments: helpers.lmi.


def test_lmi_verified() -> None:
    assert_verified(lmi())
    assert_verified(lmi("1/10"))
    assert ldlt_failing_pivot(fmpq_mat([[fmpq(3, 4), fmpq(-1, 20)], [fmpq(-1, 20), fmpq(19, 20)]])) is None


def test_lmi_tampered() -> None:
    assert_rejected(lmi("1/2"), "lyapunov_decrease", "pivot 0", "-1/4")
    doc = tamper(lmi(), lambda d: inst(d).update(P=[["1/4", "1/4"], ["1/4", "1/4"]]))
    assert_rejected(doc, "P_positive_definite", "pivot 1", "0 ≤ 0")
    doc = tamper(lmi(), lambda d: inst(d).update(P=[["-1", "0"], ["0", "1"]]))
    assert_rejected(doc, "P_positive_definite", "pivot 0 of its LDLᵀ is -1")
    assert_rejected(lmi(a=[["0", "1"], ["-2", "-4"]]), "linearization", "A[1][1] = -3")
    doc = tamper(lmi(), lambda d: inst(d).update(P=[["5/4", "1/4"], ["1/5", "1/4"]]))
    assert_rejected(doc, "schema", "not symmetric")
    doc = tamper(lmi("1/10"), lambda d: d["certificates"][0]["claims"].update(decay_rate="1/5"))
    assert_rejected(doc, "claims.decay_rate")
    doc = tamper(lmi(), lambda d: d["certificates"][0]["claims"].update(exponentially_stable=1))
    assert_rejected(doc, "claims.exponentially_stable", "the integer 1")
    assert_verified(tamper(lmi(), lambda d: d["certificates"][0]["claims"].update(P=[["10/8", "1/4"],
                                                                                      ["1/4", "1/4"]])))


def test_lmi_unstable_never_verified() -> None:
    # u = 2x - 3v: A = [[0, 1], [2, -3]] has an eigenvalue > 0, so no P can pass; this one fails
    assert_rejected(lmi(a=[["0", "1"], ["2", "-3"]], feedback="2*x - 3*v"), "lyapunov_decrease")
    doc = tamper(lmi(), lambda d: d["system"].update(feedback=[]))
    assert_rejected(doc, "equilibrium", "no feedback law")


def test_lmi_null_needs_linear_closed_loop() -> None:
    assert_rejected(lmi(feedback="-2*x - 3*v - x^3"), "equilibrium", "affine")
    origin = {"name": "origin", "state": [["x", "0"], ["v", "0"]], "input": [["u", "0"]]}

    def named(d: Doc) -> None:
        d["system"]["equilibria"] = [origin]
        d["system"]["feedback"] = [["u", "-2*x - 3*v - x^3"]]
        inst(d)["equilibrium"] = "origin"
        d["certificates"][0]["theorem"]["name"] = "Lyapunov indirect method"
    assert_verified(tamper(lmi(), named))
    doc = tamper(lmi(), lambda d: d["certificates"][0]["theorem"].update(name="Lyapunov's hope"))
    assert_rejected(doc, "schema", "Lyapunov indirect method")


def test_lmi_interval_jacobian() -> None:
    # der x = v; der v = -k*x - 3*v with k = √4 (rational) and k = √(4 + 1/10^6) (an interval in A)
    def build(k: str, a10: Any) -> Doc:
        sys = system(["x", "v"], ["v", "-k*x - 3*v"], parameters=[["k", k]])
        return document(sys, "lyapunov_lmi", {"A": [["0", "1"], [a10, "-3"]], "P": P_LMI, "decay_rate": "0"},
                        {"P": P_LMI, "decay_rate": "0", "exponentially_stable": True})
    assert_verified(build("sqrt(4)", "-2"))
    doc = build("sqrt(4 + 1/1000000)", ["-2000001/1000000", "-2"])
    assert_verified(doc)
    assert verify_document(doc).certificates[0].obligations[3].method == "rigorous"


# ---- sos_lyapunov: f = (-x + y - x³, -x - y - y³), V = x² + y² ------------------------------------------
# The document written by hand, derived in its comments: helpers.sos.


def test_sos_verified() -> None:
    assert_verified(sos())
    q = lie_derivative(sos()["system"], "x^2 + y^2")
    assert str(q[0]) == "-2*x0^4 - 2*x0^2 - 2*x1^4 - 2*x1^2" and q[1].is_one()


def test_sos_tampered() -> None:
    assert_rejected(sos("x^2 + 2*y^2"), "V_positive", "positivity: V − ε‖x‖² − zᵀQz = 1*y^2")
    doc = tamper(sos(), lambda d: inst(d)["decrease"].update(gram=diag("1", "1", "2", "-1", "2")))
    assert_rejected(doc, "V_decreasing", "decrease: −∇V·f_cl − ε‖x‖² − zᵀQz = 1*x^2*y^2 ≠ 0")
    # a Gram matrix with a negative eigenvalue whose identity holds: x²y² = (xy)² written as 2·x²·y² - (xy)²
    # needs 2x⁴ + 2y⁴ = zᵀQz with Q[x², y²] = 1 (2x²y²) and Q[xy, xy] = -2: eigenvalues of [[2,1],[1,2]], -2
    gram = [["1", "0", "0", "0", "0"], ["0", "1", "0", "0", "0"], ["0", "0", "2", "0", "1"],
            ["0", "0", "0", "-2", "0"], ["0", "0", "1", "0", "2"]]
    doc = tamper(sos(), lambda d: inst(d)["decrease"].update(gram=gram))
    assert_rejected(doc, "V_decreasing", "not positive semidefinite", "pivot 3")
    doc = tamper(sos(), lambda d: inst(d)["decrease"].update(gram=diag("1", "1", "2", "0", "3")))
    assert_rejected(doc, "V_decreasing", "-1*y^4")
    assert_rejected(sos("x^2 + y^2 + 1"), "polynomial", "V(x*) = 1")
    assert_rejected(sos("x^2 + sin(y)^2"), "polynomial", "not a polynomial")
    assert_rejected(sos("x^2 + y^2 + pi*x^4"), "polynomial", "not a polynomial")
    # equal to x² + y² wherever it is defined, but undefined at x = 1
    assert_rejected(sos("(x^3 + x*y^2 - x^2 - y^2)/(x - 1)"), "polynomial", "not a polynomial")
    doc = tamper(sos(), lambda d: inst(d).update(epsilon="0"))
    assert_rejected(doc, "polynomial", "epsilon = 0")
    doc = tamper(sos(), lambda d: d["certificates"][0]["claims"].update(degree=4))
    assert_rejected(doc, "claims.degree", "has degree 2")


def test_sos_zero_pivot_rule() -> None:
    assert ldlt_failing_pivot(fmpq_mat([[0, 0], [0, 1]]), semidefinite=True) is None
    assert ldlt_failing_pivot(fmpq_mat([[0, 1], [1, 1]]), semidefinite=True) == (0, 0)
    assert ldlt_failing_pivot(fmpq_mat([[0, 0], [0, 1]])) == (0, 0)


def test_sos_unstable_rejected() -> None:
    # x' = x, V = x²: V̇ = 2x², so -V̇ - εx² = -3x² with ε = 1, which no Gram matrix ⪰ 0 gives
    sys = system(["x"], ["x"])
    doc = document(sys, "sos_lyapunov", {"V": "x^2", "epsilon": "1",
                                         "positivity": {"basis": [[1]], "gram": [["0"]]},
                                         "decrease": {"basis": [[1]], "gram": [["-3"]]}},
                   {"V": "x^2", "degree": 2, "globally_asymptotically_stable": True})
    assert_rejected(doc, "V_decreasing", "pivot 0 of its LDLᵀ is -3")
    doc = tamper(doc, lambda d: inst(d)["decrease"].update(gram=[["3"]]))
    assert_rejected(doc, "V_decreasing", "-6*x^2")
    doc = tamper(doc, lambda d: inst(d).update(equilibrium="nowhere"))
    assert_rejected(doc, "equilibrium", "no equilibrium")


def test_sos_at_a_point_that_is_not_an_equilibrium() -> None:
    # x* may be away from the origin (the identities are then in x − x*), but it must be an equilibrium:
    # ẋ = −x + … is −1 + … ≠ 0 at x = 1
    eq = {"name": "one", "state": [["x", "1"], ["y", "0"]], "input": []}
    doc = tamper(sos(), lambda d: (d["system"].update(equilibria=[eq]), inst(d).update(equilibrium="one")))
    assert_rejected(doc, "equilibrium", "≠ 0 at equilibrium 'one'")


# ---- region_of_attraction: x' = -x + x³, V = x², ε = 1/10 ---------------------------------------------
# The document written by hand, derived in its comments: helpers.roa.


def test_roa() -> None:
    assert_verified(roa())
    assert_rejected(roa("2"), "level_decrease", "-3*x^2")
    assert_rejected(roa("2", "-21/10"), "level_decrease", "not positive semidefinite")
    doc = tamper(roa(), lambda d: inst(d)["multiplier"].update(gram=[["-2"]]))
    assert_rejected(doc, "multiplier_sos", "pivot 0")
    assert_rejected(roa("0", "19/10"), "polynomial", "level = 0")
    doc = tamper(roa(), lambda d: d["certificates"][0]["claims"].update(level="1"))
    assert_rejected(doc, "claims.level")


# ---- lyapunov_identity: pendulum with a linearizing law ------------------------------------------------
# The document written by hand, derived in its comments: helpers.lyapunov_pendulum.


def test_identity_pendulum() -> None:
    assert_verified(pendulum())
    assert verify_document(pendulum()).certificates[0].obligations[2].method == "exact"


def test_identity_with_sin2_plus_cos2() -> None:
    # S[0][0] = 1/2 + sin²th + cos²th ≡ 3/2: S has atoms, so S_cover splits [-1, 1]² (cos, sin) once
    s = [["1/2 + sin(th)^2 + cos(th)^2", "1/2"], ["1/2", "1"]]
    doc = pendulum(s=s, cover=[0, "positive", "positive"], atoms=TRIG)
    assert_verified(doc)
    obl = {o.name: o for o in verify_document(doc).certificates[0].obligations}
    assert "2 boxes" in obl["S_positive_definite"].detail and obl["S_positive_definite"].method == "rigorous"
    # V written with the same atoms: V = (1/2 + sin² + cos²)th² + th·w + w²
    doc = pendulum(v="(1/2 + sin(th)^2 + cos(th)^2)*th^2 + th*w + w^2", s=s, cover="positive", atoms=TRIG)
    assert_verified(doc)
    assert_rejected(pendulum(s=s, atoms=["cos(th)"]), "S_positive_definite", "S_atoms does not list")
    assert_rejected(pendulum(s=s, atoms=TRIG + ["sin(pi/6)"]), "S_positive_definite", "distinct sin/cos")
    assert_rejected(pendulum(s=s, atoms=TRIG + ["sin(th*1)"]), "S_positive_definite", "distinct")
    assert_rejected(pendulum(s=s, atoms=["th"]), "schema", "sin(…) and cos(…) calls only")
    assert_verified(pendulum(s=s, atoms=TRIG + ["cos(2*th)"], cover=[2, "positive", "positive"]))
    # S[0][0] = sin² + cos² - 1/2 ≡ 1/2: S = [[1/2, 1/2], [1/2, 1]] is PD, but V_form fails
    doc = pendulum(s=[["sin(th)^2 + cos(th)^2 - 1/2", "1/2"], ["1/2", "1"]], atoms=TRIG)
    assert_rejected(doc, "V_form", "the residual is 1*th^2")
    # on the box of the atoms, 1/2 + sin² + cos² ranges over [1/2, 5/2]: not proved PD when it is -1 + ...
    doc = pendulum(v="(sin(th)^2 + cos(th)^2 + 1/2)*th^2 + th*w + w^2",
                   s=[["sin(th)^2 + cos(th)^2 + 1/2", "1/2"], ["1/2", "1"]], atoms=TRIG,
                   cover=[1, "positive", [5, "positive", "positive"]])
    assert_rejected(doc, "S_positive_definite", "S_cover[2]: expected a leaf label or [d, left, right]")


def test_identity_tampered() -> None:
    assert_rejected(pendulum(d=diag("1", "2")), "derivative_identity", "1*w^2")
    assert_rejected(pendulum(d=[["1", "2"], ["2", "1"]]), "derivative_identity")
    doc = tamper(pendulum(), lambda d: inst(d)["decrease"].update(states=["th", "th"]))
    assert_rejected(doc, "schema", "distinct states")
    doc = tamper(pendulum(), lambda d: inst(d)["decrease"].update(states=["w"], D=[["1"]]))
    assert_rejected(doc, "derivative_identity")
    assert_rejected(pendulum(v=V_PEND + " + th^3"), "V_form", "1*th^3")
    doc = tamper(pendulum(), lambda d: d["system"].update(feedback=[["u", "sin(th) - th"]]))
    assert_rejected(doc, "derivative_identity")
    doc = tamper(pendulum(), lambda d: d["certificates"][0]["claims"].update(Vdot="-(th^2 + 2*w^2)"))
    assert_rejected(doc, "claims.Vdot")
    doc = tamper(pendulum(), lambda d: d["certificates"][0]["claims"].update(method="LaSalle"))
    assert_rejected(doc, "claims.method")
    doc = pendulum(v="th^3 + th*w + w^2", s=[["th", "1/2"], ["1/2", "1"]])
    assert_rejected(doc, "S_positive_definite", "outside sin/cos")


def test_identity_undecided_atoms_are_inconclusive() -> None:
    # sin(2th) = 2 sin th cos th is true but not in the ideal: the residual is not 0 in normal form and no
    # witness shows it non-zero, so the kernel does not decide (never verified, never falsely rejected)
    sys = system(["th", "w"], ["w", "-th - w + sin(2*th) - 2*sin(th)*cos(th)"])
    decrease = {"states": ["th", "w"], "D": diag("1", "1")}
    doc = document(sys, "lyapunov_identity", {"V": V_PEND, "V_form": [["3/2", "1/2"], ["1/2", "1"]],
                                              "S_atoms": [], "S_cover": "positive", "decrease": decrease},
                   {"V": V_PEND, "Vdot": "-(th^2 + w^2)", "method": "exact identity"})
    assert assert_not_verified(doc, "derivative_identity") == "inconclusive"
    # a false trigonometric identity is rejected by a witness point
    doc = tamper(doc, lambda d: d["system"]["dynamics"][1].__setitem__(1, "-th - w + sin(2*th) - sin(th)"))
    assert_rejected(doc, "derivative_identity", "fails")
    # exp of a state is outside the algebra
    doc = tamper(doc, lambda d: d["system"]["dynamics"][1].__setitem__(1, "-th - w + exp(th) - exp(th)"))
    assert assert_not_verified(doc, "derivative_identity") == "inconclusive"


# ---- lasalle -----------------------------------------------------------------------------------------
# The documents written by hand, derived in their comments: helpers.lasalle and helpers.inertia.


def test_lasalle() -> None:
    assert_verified(lasalle())
    assert_verified(inertia())
    assert_verified(inertia(cover="positive"))  # 1/2 + [-1, 1]/2 > 0 on the whole box already


def test_lasalle_tampered() -> None:
    assert_rejected(lasalle(k="0"), "invariance", "row 0", "-1*q")
    assert_rejected(lasalle(k="0", l_="0"), "invariance", "K has rank 0 < 1")
    assert_rejected(lasalle(l_="2"), "invariance", "row 0")
    assert_rejected(inertia(l_="1"), "invariance", "row 0")
    assert_rejected(lasalle(feedback="-q"), "derivative_identity")
    doc = tamper(lasalle(), lambda d: inst(d)["decrease"].update(D=[["0"]]))
    assert_rejected(doc, "derivative_identity")
    doc = tamper(lasalle(), lambda d: inst(d)["invariance"].update(K=[["1", "0"]]))
    assert_rejected(doc, "schema", "expected 1 elements")
    # S(x) with cos q in it is not PD on its atom box: (cos q)/2 ranges over [-1/2, 1/2]
    doc = tamper(inertia(), lambda d: inst(d).update(V="q^2/2 + cos(q)*v^2/2",
                                                      V_form=[["1/2", "0"], ["0", "cos(q)/2"]]))
    assert_not_verified(doc, "S_positive_definite")


def test_lasalle_denominators_must_not_vanish() -> None:
    sys = lambda d: d["system"]["dynamics"][1].__setitem__(1, "(-q - v + sin(q)*v^2/2)/(1 + cos(q))")  # noqa: E731
    assert assert_not_verified(tamper(inertia(), sys), "derivative_identity") in ("inconclusive", "rejected")


# ---- interval_lyapunov: damped pendulum th' = w, w' = -sin th - w (no input) ---------------------------
# The document and its cover written by hand, derived in their comments: helpers.interval, helpers.hand_cover.


def adaptive_cover(doc: Doc, box: list[tuple[fmpq, fmpq]], depth: int = 0) -> Any:
    """A generator's cover, built by asking the kernel's own leaf check (so the test shows the API)."""
    sys, cert = read_system(doc["system"]), doc["certificates"][0]["instantiation"]
    p = fmpq_mat([[fmpq(*map(int, (x + "/1").split("/")[:2])) for x in row] for row in cert["P"]])
    for label in ("outside", "decrease") + (("linear",) if box[0][1] - box[0][0] <= fmpq(1, 4) else ()):
        try:
            interval_leaf(label, list(box), "", closed_loop(sys), sys.states, {}, [fmpq(0)] * 2, p,
                          fmpq(1, 10))
            return label
        except (Outcome, Undecidable):
            pass
    d = depth % 2
    lo, hi = box[d]
    left, right = list(box), list(box)
    left[d], right[d] = (lo, (lo + hi) / 2), ((lo + hi) / 2, hi)
    return [d, adaptive_cover(doc, left, depth + 1), adaptive_cover(doc, right, depth + 1)]


def leaves(tree: Any) -> list[str]:
    return [tree] if isinstance(tree, str) else leaves(tree[1]) + leaves(tree[2])


def test_interval_verified() -> None:
    doc = interval()
    assert_verified(doc)
    obl = {o.name: o for o in verify_document(doc).certificates[0].obligations}
    assert "16 leaf boxes" in obl["cover"].detail and obl["cover"].method == "rigorous"
    assert "lies inside" in obl["level_in_region"].detail
    cover = adaptive_cover(doc, [(fmpq(-1), fmpq(1))] * 2)
    assert {"outside", "linear", "decrease"} <= set(leaves(cover))
    assert_verified(interval(cover=cover))


def test_interval_level_too_large_never_verified() -> None:
    # c = 10: the ellipsoid {V ≤ 10} leaves the box (c·(P⁻¹)₂₂ = 12 > 1), and V ≤ 3.5 < 10 on the whole
    # box, so a single 'outside' leaf is provably false
    assert_rejected(interval("10"), "level_in_region", "fails")
    obligations = verify_document(interval("10", "outside")).certificates[0].obligations
    cover = {o.name: o for o in obligations}["cover"]
    assert cover.verdict == "rejected" and "on the box [-1, 1] × [-1, 1] V ≤ 10 everywhere" in cover.detail
    # c = 1/2 fits the region, but the outside boxes of the hand cover now meet {V ≤ 1/2}
    assert assert_not_verified(interval("1/2"), "cover") in ("rejected", "inconclusive")
    assert_not_verified(interval("1/10", "decrease"), "cover")


def test_interval_linear_leaf_without_xstar() -> None:
    cover = hand_cover()
    cover[2][2][2][1] = "linear"  # the box [1/2, 1] × [-1/2, 0] does not contain x*
    assert_rejected(interval(cover=cover), "cover", "cover[2][2][2][1]", "lo ≤ x*_th fails (1/2 > 0)")


def test_covers_malformed() -> None:
    good = hand_cover()
    assert_rejected(interval(cover=[2, good, good]), "cover", "cover: expected a leaf label or [d, left")
    assert_rejected(interval(cover=[True, good, good]), "cover", "0 ≤ d < 2")
    assert_rejected(interval(cover=[0, good]), "cover")
    assert_rejected(interval(cover=[0, "maybe", good]), "cover", "cover[1]: unknown leaf label 'maybe'")
    deep: Any = "outside"
    for _ in range(41):
        deep = [0, deep, "outside"]
    assert_rejected(interval(cover=deep), "cover", "deeper than 40")
    doc = tamper(interval(), lambda d: inst(d).update(region="nowhere"))
    assert_rejected(doc, "level_in_region", "no region 'nowhere'")
    doc = tamper(interval(), lambda d: d["system"]["regions"][0]["bounds"].pop())
    assert_rejected(doc, "level_in_region", "does not bound")


# ---- the exact algebra ---------------------------------------------------------------------------------
def test_normal_form_is_unique() -> None:
    exprs = [parse_expression(t) for t in ("sin(a)", "cos(a)", "sin(b)", "cos(b)")]
    alg = Algebra(["a", "b"], {}, exprs)
    sa, ca, sb, cb = (alg.convert(e)[0] for e in exprs)
    rel_a, rel_b = ca**2 + sa**2 - 1, cb**2 + sb**2 - 1
    r = ca * sa * sb**3 + sa**2 * cb - 7 * sb + 1  # already reduced: no cos² anywhere
    assert alg.nf(r) == r
    for mult_a, mult_b in [(sa * cb**3, ca), (ca**4 * sb, sb**2 * ca), (alg.x(0) ** 2, -ca * cb)]:
        p = r + mult_a * rel_a + mult_b * rel_b
        assert p != r and alg.nf(p) == r
        assert not any(e[0] >= 2 or e[2] >= 2 for e, _ in alg.nf(p).terms())
    assert alg.nf(sa**2 + ca**2).is_one() and alg.nf(ca**2).is_zero() is False


def test_atoms_are_keyed_by_their_reduced_argument() -> None:
    exprs = [parse_expression(t) for t in ("sin(2*a)", "sin(a*2)", "sin((a^2 - 1)/(a - 1) - 1)", "sin(a)")]
    alg = Algebra(["a"], {}, exprs)
    q = [alg.convert(e) for e in exprs]
    assert q[0] == q[1] and q[2] == q[3] and q[0] != q[3] and len(alg.args) == 2


def test_closed_loop_and_chain_rule() -> None:
    sys = read_system(system(["th", "w"], ["w", "-sin(th) + u"], ("u",), ("sin(th) - th - w",)))
    f = closed_loop(sys)
    alg = Algebra(sys.states, {}, f + (parse_expression("cos(th^2)"),))
    v = alg.convert(parse_expression("cos(th^2)"))
    d = alg.derivative(v, 0)  # -sin(th²)·2th
    assert alg.show(d[0]) == "-2*sin#0*th" and d[1].is_one()
    lie = alg.lie(alg.convert(parse_expression("w^2/2 + 1 - cos(th)")), [alg.convert(e) for e in f])
    # V̇ = sin th·w + w·(-sin th + sin th - th - w)
    assert alg.show(alg.nf(lie[0])) == "1*sin#1*w + -1*th*w + -1*w^2"


@pytest.mark.parametrize("bad, message", [
    (lambda s: s["feedback"][0].__setitem__(0, "v"), "once each"),
    (lambda s: s["feedback"].__setitem__(0, ["u", "u"]), "unknown name 'u'"),
    (lambda s: s["regions"][0]["bounds"].append(["q", "0", "1"]), "bounds a state twice"),
    (lambda s: s["regions"][0]["bounds"].__setitem__(0, ["u", "0", "1"]), "non-state"),
    (lambda s: s["regions"][0]["bounds"][0].__setitem__(1, "q"), "unknown name 'q'"),
    (lambda s: s.pop("regions"), "missing key 'regions'"),
])
def test_feedback_and_regions_schema(bad: Callable[[Doc], object], message: str) -> None:
    box = [{"name": "box", "bounds": [["q", "-1", "1"]]}]
    s = system(["q", "v"], ["v", "u"], ("u",), ("-q - v",), regions=box)
    read_system(s)
    bad(s)
    with pytest.raises(Exception, match=re.escape(message)):
        read_system(s)


def test_lyapunov_schema() -> None:
    doc = tamper(lmi(), lambda d: d["certificates"][0]["obligations"].reverse())
    assert_rejected(doc, "schema", "in this order")
    doc = tamper(lmi(), lambda d: d["certificates"][0]["obligations"].pop())
    assert_rejected(doc, "schema", "'lyapunov_decrease'], in this order")
    doc = tamper(lmi(), lambda d: inst(d).pop("decay_rate"))
    assert_rejected(doc, "schema", "missing key 'decay_rate'")
    doc = tamper(sos(), lambda d: inst(d)["positivity"].update(basis=[[1, 0, 0], [0, 1, 0]]))
    assert_rejected(doc, "schema", "positivity.basis[0]: expected 2 elements")
    doc = tamper(sos(), lambda d: inst(d)["positivity"].update(basis=[[1, 0]]))
    assert_rejected(doc, "schema", "positivity.gram: expected 1 elements")
    doc = tamper(sos(), lambda d: inst(d).update(V="x^2 + z"))
    assert_rejected(doc, "schema", "unknown name 'z'")
    doc = tamper(pendulum(), lambda d: inst(d).update(V_form=[["3/2", "th"], ["1/2", "1"]]))
    assert_rejected(doc, "schema", "S is not symmetric")
    doc = tamper(lasalle(), lambda d: d["certificates"][0]["theorem"].update(name="Lyapunov direct method"))
    assert_rejected(doc, "schema", "LaSalle invariance principle")
    doc = tamper(sos(), lambda d: d["certificates"][0]["obligations"][1].update(hint={"trust": "me"}))
    assert_rejected(doc, "schema", "unknown key 'trust'")


def test_exact_values_at_an_irrational_point() -> None:
    # u = -(q - 1/2) - 2w + (g/l)sin q cancels gravity: f_cl(x*) at q = 1/2 is -sin(1/2) + sin(1/2), a ball
    # around 0 for arb but exactly 0 in the algebra; A = [[0, 1], [-1, -2]] exactly, P solves AᵀP + PA = -I
    target = {"name": "target", "state": [["q", "1/2"], ["w", "0"]], "input": [["u", "981/100*sin(1/2)"]]}
    sys = system(["q", "w"], ["w", "-(g/l)*sin(q) + u"], ("u",), ("-(q - 1/2) - 2*w + (g/l)*sin(q)",),
                 [["g", "981/100"], ["l", "1"]], [target])
    p = [["3/2", "1/2"], ["1/2", "1/2"]]
    doc = document(sys, "lyapunov_lmi", {"A": [["0", "1"], ["-1", "-2"]], "P": p, "decay_rate": "0"},
                   {"P": p, "decay_rate": "0", "exponentially_stable": True}, "target")
    doc["certificates"][0]["theorem"]["name"] = "Lyapunov indirect method"
    assert_verified(doc)
    methods = [o.method for o in verify_document(doc).certificates[0].obligations]
    assert methods[:4] == ["exact"] * 4
    wrong = tamper(doc, lambda d: d["system"]["feedback"][0].__setitem__(1, "-(q - 1/2) - 2*w + sin(q)"))
    assert_not_verified(wrong, "equilibrium")
