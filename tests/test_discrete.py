"""Discrete-time systems x⁺ = f(x, u) (``next`` lines): the DSL, the kernel's fixed-point and Stein checks on
hand-built certificates (each derived in its comment), tampered certificates, and python-control's
discrete-time cases (dlyap, dlqr, dare, ctrb) compared with certify's answers."""

from __future__ import annotations

import copy
from fractions import Fraction
from typing import Any

import numpy as np
import pytest
from helpers import assert_rejected, assert_verified, lyapunov_system, run_here, tamper

import certify
from certify.dsl import parse
from certify.dsl.kinds import TRUSTED_DISCRETE
from certify.dsl.transformer import DISCRETE_KINDS
from certify.errors import InputError
from certify.interop import system_text
from certify.kernel import system_hash, verify_document
from certify.kernel.statements import DISCRETE_SOS, STEIN, STEIN_INDIRECT

Doc = dict[str, Any]
STEIN_OBLIGATIONS = ["equilibrium", "linearization", "P_positive_definite", "stein_decrease"]


# ---------------------------------------------------------------------------------------------- DSL

BASE = "system s\nstate x, y\n"


@pytest.mark.parametrize(("text", "line", "column", "words"), [
    (BASE + "next x = y\nder y = -y\n", 4, 5, "either continuous-time (der) or discrete-time (next), not "
                                             "both: state 'x' has a 'next' line at line 3"),
    (BASE + "der x = y\nnext y = -y\n", 4, 6, "state 'x' has a 'der' line at line 3"),
    (BASE + "next x = y\nnext x = -y\nnext y = 0\n", 4, 6, "duplicate 'next' for state 'x'"),
    (BASE + "next [x, y] = [y, x, 1]\n", 3, 15, "next of 2 states needs a vector of length 2"),
    (BASE + "next x = y\n", 2, 10, "state 'y' has no 'next y = ...' equation"),
    (BASE + "next [x, y] = [y/2, 0]\ncertificate lasalle\n", 4, 13,
     "'certificate lasalle' is about continuous time (der x = ...), and this system is discrete-time"),
    (BASE + "next [x, y] = [y/2, 0]\ncertificate delay_margin\n", 4, 13,
     "ask for kalman, observability, lyapunov_lmi, sos_lyapunov, region_of_attraction"),
    (BASE + "next [x, y] = [y/2, 0]\nsimulate a: from x = 1, y = 0 for 5/2\n", 4, 10,
     "the horizon of scenario 'a' must be a positive whole number N with 1 ≤ N ≤ 1000"),
    ("system s\nstate x\nfast z\nperturbation eps\nnext [x, z] = [x, z]\nsimulate a: from x = 1, z = 0 "
     "for 2 with eps = 1\n", 3, 6, "a discrete-time system (next x = ...) has no fast states"),
])
def test_dsl_mistakes_point_at_their_token(text: str, line: int, column: int, words: str) -> None:
    with pytest.raises(InputError) as info:
        parse(text, "bad.sys")
    assert (info.value.line, info.value.column) == (line, column), str(info.value)
    assert words in info.value.message, str(info.value)


def test_the_cli_refuses_an_unsupported_kind_in_one_line_before_any_work(tmp_path, capfd) -> None:
    (tmp_path / "s.sys").write_text(BASE + "next [x, y] = [y/2, 0]\ncertificate lasalle\n")
    proc = run_here(capfd, "check", "s.sys", cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.startswith("s.sys:4:13: 'certificate lasalle' is about continuous time"), proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and not (tmp_path / "proofs").exists()


def test_the_canonical_system_carries_the_time_domain_and_its_hash_covers_it() -> None:
    discrete = parse(BASE + "next [x, y] = [y/2, 0]\n", "d.sys")
    continuous = parse(BASE + "der [x, y] = [y/2, 0]\n", "c.sys")
    assert discrete.discrete and not continuous.discrete
    assert discrete.canonical()["time"] == "discrete" and "time" not in continuous.canonical()
    assert {k: v for k, v in discrete.canonical().items() if k != "time"} == continuous.canonical()
    assert system_hash(discrete.canonical()) != system_hash(continuous.canonical())


# ----------------------------------------------------------------------------- kernel, hand-built
# x⁺ = x/2, v⁺ = v/4 + u with u = x/4: A = [[1/2, 0], [1/4, 1/4]]. With P = I, AᵀPA = AᵀA =
# [[1/4 + 1/16, 1/16], [1/16, 1/16]] = [[5/16, 1/16], [1/16, 1/16]]. ρ = 3/4: ρ²P − AᵀA =
# [[1/4, −1/16], [−1/16, 1/2]], pivots 1/4 and 1/2 − (1/256)/(1/4) = 31/64 > 0: verified. ρ = 559/1000:
# ρ² = 312481/10⁶ < 5/16 = 312500/10⁶, so pivot 0 is −19/10⁶: the Stein inequality fails by a tiny rational.

def discrete_system(dynamics: list[str], feedback: tuple[str, ...] = ("x/4",),
                    states: tuple[str, ...] = ("x", "v"), inputs: tuple[str, ...] = ("u",),
                    equilibria: list[Doc] | None = None) -> Doc:
    sys = lyapunov_system(list(states), dynamics, inputs, feedback, equilibria=equilibria)
    return sys | {"time": "discrete"}


def stein_document(rho: str = "3/4", p: list[list[str]] | None = None, a: list[list[str]] | None = None,
                   system: Doc | None = None, equilibrium: str | None = None, theorem: str = STEIN) -> Doc:
    sys = system or discrete_system(["x/2", "v/4 + u"])
    p = p or [["1", "0"], ["0", "1"]]
    a = a or [["1/2", "0"], ["1/4", "1/4"]]
    cert = {"id": "lyapunov_lmi" + (f"@{equilibrium}" if equilibrium else ""), "kind": "lyapunov_lmi",
            "name": None, "theorem": {"name": theorem, "citation": "Kalman–Bertram 1960"},
            "instantiation": {"equilibrium": equilibrium, "A": a, "P": p, "contraction": rho},
            "claims": {"P": p, "contraction": rho, "exponentially_stable": True},
            "obligations": [{"name": o, "method": "exact", "hint": {}} for o in STEIN_OBLIGATIONS]}
    return {"format": "certify-certificate", "version": 2, "source": None, "system_hash": system_hash(sys),
            "system": sys, "certificates": [cert]}


def test_stein_certificate_verified_with_its_statement() -> None:
    verdict = verify_document(stein_document())
    assert verdict.verdict == "verified", verdict.to_dict()
    cert = verdict.certificates[0]
    assert cert.conclusion == "the origin globally exponentially stable"
    assert "discrete-time closed loop" in cert.statement and "ρ = 0.75" in cert.statement
    assert "‖x_k − x*‖ ≤ κ·ρ^k·‖x_0 − x*‖" in cert.statement
    assert verdict.dynamics == ["next x = x/2", "next v = v/4 + u"]


def test_stein_tampered() -> None:
    assert_rejected(stein_document("559/1000"), "stein_decrease", "pivot 0", "-19/1000000")
    assert_rejected(stein_document("1/2"), "stein_decrease", "pivot 0")
    assert_rejected(stein_document("11/10"), "stein_decrease", "contraction = 11/10 is not in [0, 1]")
    assert_rejected(stein_document(p=[["1", "1"], ["1", "1"]]), "P_positive_definite", "pivot 1")
    assert_rejected(stein_document(p=[["-1", "0"], ["0", "1"]]), "P_positive_definite", "pivot 0")
    assert_rejected(stein_document(a=[["1/2", "0"], ["1/4", "1/5"]]), "linearization", "A[1][1] = 1/4")
    doc = tamper(stein_document(), lambda d: d["certificates"][0]["claims"].update(contraction="1/2"))
    assert_rejected(doc, "claims.contraction")


def test_an_unstable_discrete_closed_loop_is_never_verified() -> None:
    # u = 3x: A = [[1/2, 0], [3, 1/4]] is still Schur (triangular), so make x grow: x⁺ = 2x has |λ| = 2 and
    # e1ᵀ(ρ²P − AᵀPA)e1 = ρ² − 4 − 9 < 0 for every ρ ≤ 1 and P = I (any P: λ = 2 contradicts AᵀPA ≺ P).
    sys = discrete_system(["2*x", "v/4 + u"], ("3*x",))
    doc = stein_document(system=sys, a=[["2", "0"], ["3", "1/4"]], rho="1")
    assert_rejected(doc, "stein_decrease", "pivot 0")


def test_a_continuous_certificate_is_not_read_for_a_discrete_system_nor_the_reverse() -> None:
    # The continuous LMI certificate of the same matrices: its theorem is about ẋ = Ax.
    cont = tamper(stein_document(), lambda d: d["certificates"][0].update(
        theorem={"name": "Lyapunov theorem for linear systems", "citation": "Khalil"},
        instantiation={"equilibrium": None, "A": [["1/2", "0"], ["1/4", "1/4"]],
                       "P": [["1", "0"], ["0", "1"]], "decay_rate": "0"},
        claims={"P": [["1", "0"], ["0", "1"]], "decay_rate": "0", "exponentially_stable": True},
        obligations=[{"name": o, "method": "exact", "hint": {}}
                     for o in ("equilibrium", "linearization", "P_positive_definite", "lyapunov_decrease")]))
    assert_rejected(cont, "schema", "'Lyapunov theorem for linear systems' is a continuous-time theorem, but "
                                    "the system is discrete-time")
    # The discrete certificate with the system's time domain removed (rehashed): a continuous system.
    doc = tamper(stein_document(), lambda d: d["system"].pop("time"))
    assert_rejected(doc, "schema", f"'{STEIN}' is a discrete-time theorem, but the system is continuous-time")
    # ... and without rehashing, the recorded hash no longer matches.
    doc = copy.deepcopy(stein_document())
    doc["system"].pop("time")
    assert verify_document(doc).error.startswith("system_hash: recorded")
    # Only 'discrete' is a time domain, and a kind about continuous time is refused on a discrete system.
    doc = tamper(stein_document(), lambda d: d["system"].update(time="continuous"))
    assert verify_document(doc).error.startswith("schema: system.time: expected 'discrete'")
    other = tamper(stein_document(), lambda d: d["certificates"][0].update(kind="lasalle"))
    assert_rejected(other, "schema", "lasalle is about continuous time (ẋ = f), but the system is "
                                     "discrete-time")


def test_the_equilibrium_of_a_discrete_system_is_a_fixed_point() -> None:
    # x⁺ = x/2 − 1 (no input): the fixed point is x* = −2 (−1 − 1 = −2); x = 2 has f(2) = 0, the identity
    # of a continuous equilibrium, which is not a fixed point (f(2) = 0 ≠ 2). A = [[1/2]], P = [[1]],
    # ρ = 3/4: ρ² − 1/4 = 5/16 > 0.
    eqs = [{"name": "fixed", "state": [["x", "-2"]], "input": []},
           {"name": "root", "state": [["x", "2"]], "input": []}]
    sys = discrete_system(["x/2 - 1"], (), ("x",), (), eqs)
    doc = stein_document(system=sys, p=[["1"]], a=[["1/2"]], equilibrium="fixed")
    assert_verified(doc)
    (equilibrium, *_) = verify_document(doc).certificates[0].obligations
    assert "f_cl(x*) = x* at equilibrium 'fixed'" in equilibrium.detail
    root = stein_document(system=sys, p=[["1"]], a=[["1/2"]], equilibrium="root")
    assert_rejected(root, "equilibrium", "f_cl,x − x = -2 ≠ 0")
    # The same system read as continuous time (ẋ = x/2 − 1): now 'root' is its equilibrium and 'fixed' not.
    cont = tamper(root, lambda d: d["system"].pop("time"))
    assert_rejected(cont, "schema", "discrete-time theorem")


# x⁺ = x/2, y⁺ = y/2 + x² (x → 0 geometrically, and y with it), V = x² + y² + 2x⁴:
# V(x⁺) − V = (x²/4 − x²) + (y²/4 + x²y + x⁴ − y²) + 2(x⁴/16 − x⁴) = −3x²/4 − 3y²/4 + x²y − 7x⁴/8, so with
# ε = 1/4: V − V(x⁺) − ε‖x‖² = x²/2 + y²/2 − x²y + 7x⁴/8 = zᵀQz over z = [x, y, x²] with
# Q = [[1/2, 0, 0], [0, 1/2, −1/2], [0, −1/2, 7/8]] (pivots 1/2, 1/2, 7/8 − 1/2 = 3/8), and
# V − ε‖x‖² = 3x²/4 + 3y²/4 + 2x⁴ = zᵀ diag(3/4, 3/4, 2) z.
DECREASE = [["1/2", "0", "0"], ["0", "1/2", "-1/2"], ["0", "-1/2", "7/8"]]


def discrete_sos(decrease: list[list[str]] | None = None, dynamics: tuple[str, str] = ("x/2", "y/2 + x^2"),
                 theorem: str = DISCRETE_SOS) -> Doc:
    sys = discrete_system(list(dynamics), (), ("x", "y"), ())
    basis, v = [[1, 0], [0, 1], [2, 0]], "x^2 + y^2 + 2*x^4"
    cert = {"id": "sos_lyapunov", "kind": "sos_lyapunov", "name": None,
            "theorem": {"name": theorem, "citation": "Kalman–Bertram 1960"},
            "instantiation": {"equilibrium": None, "V": v, "epsilon": "1/4",
                              "positivity": {"basis": basis, "gram": [["3/4", "0", "0"], ["0", "3/4", "0"],
                                                                      ["0", "0", "2"]]},
                              "decrease": {"basis": basis, "gram": decrease or DECREASE}},
            "claims": {"V": v, "degree": 4, "globally_asymptotically_stable": True},
            "obligations": [{"name": o, "method": "exact", "hint": {}}
                            for o in ("equilibrium", "polynomial", "V_positive", "V_decreasing")]}
    return {"format": "certify-certificate", "version": 2, "source": None, "system_hash": system_hash(sys),
            "system": sys, "certificates": [cert]}


def test_discrete_sos_certificate_verified_and_tampered() -> None:
    doc = discrete_sos()
    assert_verified(doc)
    assert "V(x_(k+1)) − V(x_k) ≤ −0.25·‖x_k − x*‖²" in verify_document(doc).certificates[0].statement
    # the continuous reading of the same Gram matrices: V̇ = 2x·x/2 + 2y(y/2 + x²) + 8x³·x/2 is not it
    assert_rejected(tamper(doc, lambda d: d["system"].pop("time")), "schema", "discrete-time theorem")
    # 7/8 → 7/8 − 10⁻⁶: the identity fails by that tiny rational in the x⁴ coefficient
    tiny = [row[:] for row in DECREASE]
    tiny[2][2] = "874999/1000000"
    assert_rejected(discrete_sos(tiny), "V_decreasing", "≠ 0")
    # y⁺ = 2y: a map that grows; the identity is not V − V(x⁺) − ε‖x‖² any more
    assert_rejected(discrete_sos(dynamics=("x/2", "2*y + x^2")), "V_decreasing", "≠ 0")
    # a Gram matrix that is not PSD but matches the identity is impossible here; one that is not PSD:
    bad = [["1/2", "0", "0"], ["0", "1/2", "-1"], ["0", "-1", "7/8"]]
    assert_not_verified_at(discrete_sos(bad), "V_decreasing")


def assert_not_verified_at(doc: Doc, step: str) -> None:
    verdict = verify_document(doc)
    bad = [o for o in verdict.certificates[0].obligations if o.verdict != "verified"]
    assert verdict.verdict != "verified" and bad[0].name == step, [o.detail for o in bad]


# ---------------------------------------------------------------- generators, against python-control

def check_text(text: str) -> Any:
    return certify.check(parse(text, "s.sys"), samples=0)


def by_id(result: Any) -> dict[str, Any]:
    return {c.id: c for c in result.certificates}


def rational_rows(rows: list[list[str]]) -> np.ndarray:
    return np.array([[float(Fraction(x)) for x in row] for row in rows])


def test_dlyap_p_is_python_controls_for_the_certified_contraction() -> None:
    control = pytest.importorskip("control")
    a = np.array([[0.5, 0.2], [-0.1, 0.3]])
    plant = control.ss(a, np.zeros((2, 1)), np.eye(2)[:1], [[0]], dt=True)
    text = system_text(plant, "dl", certificates=["lyapunov_lmi"]).replace("input u0\n", "")
    text = text.replace(" + (0)*u0", "").replace(", u0 = 0", "")
    (cert,) = check_text(text).certificates
    assert cert.verdict == "verified", cert.obligations
    rho, p = float(Fraction(cert.claims["contraction"])), rational_rows(cert.claims["P"])
    assert max(abs(np.linalg.eigvals(a))) < rho < 1
    # P is python-control's solution X of (A/ρ)ᵀX(A/ρ) − X + I = 0 (dlyap solves M X Mᵀ − X + Q = 0),
    # rounded to the nearest multiple of 1/d for a denominator d ≥ 4: within 1/8 of it.
    x = control.dlyap((a / rho).T, np.eye(2))
    assert np.abs(p - x).max() <= 1 / 8, (p, x)
    assert np.linalg.eigvalsh(rho**2 * p - a.T @ p @ a).min() > 0


@pytest.mark.parametrize("solver", ["dlqr", "dare"])
def test_dlqr_and_dare_closed_loops_are_verified_stable(solver: str) -> None:
    control = pytest.importorskip("control")
    h = 0.2
    a, b = np.array([[1, h], [0, 1]]), np.array([[h * h / 2], [h]])
    q, r = np.diag([1.0, 0.5]), np.array([[2.0]])
    if solver == "dlqr":
        k, _, poles = control.dlqr(a, b, q, r)
    else:
        _, poles, k = control.dare(a, b, q, r)
    plant = control.ss(a, b, [[1, 0]], [[0]], dt=h)
    result = certify.check(certify.from_control(plant, "lq", gain=k), samples=0)
    cert = by_id(result)["lyapunov_lmi"]
    assert cert.verdict == "verified", cert.obligations
    assert max(abs(np.asarray(poles))) < float(Fraction(cert.claims["contraction"])) < 1
    assert "discrete-time closed loop" in cert.statement
    assert by_id(result)["kalman"].verdict == "verified" and by_id(result)["kalman"].claims["rank"] == 2


def test_an_open_loop_unstable_discrete_system_is_refused_as_unstable() -> None:
    control = pytest.importorskip("control")
    for a in ([[1.1, 0], [0, 0.5]], [[0, -1], [1, 0]]):  # |λ| = 1.1, and a rotation with |λ| = 1
        assert max(abs(control.ss(a, [[0], [0]], [[1, 0]], [[0]], dt=True).poles())) >= 1
        text = "system u\nstate x, y\n" + "".join(
            f"next {s} = ({row[0]})*x + ({row[1]})*y\n" for s, row in zip("xy", a, strict=True))
        (cert,) = check_text(text + "certificate lyapunov_lmi\n").certificates
        assert cert.verdict == "inconclusive" and "not Schur stable" in str(cert.evidence), cert.evidence


def test_a_nonlinear_map_is_stable_at_one_fixed_point_and_not_at_the_other() -> None:
    # x⁺ = x/2 + x²: fixed points 0 and 1/2 (1/4 + 1/4); f' = 1/2 + 2x is 1/2 at 0, 3/2 at 1/2.
    result = check_text("system m\nstate x\nnext x = x/2 + x^2\nequilibrium zero: x = 0\n"
                        "equilibrium half: x = 1/2\ncertificate lyapunov_lmi at zero\n"
                        "certificate lyapunov_lmi at half\n")
    zero, half = by_id(result)["lyapunov_lmi@zero"], by_id(result)["lyapunov_lmi@half"]
    assert zero.verdict == "verified" and zero.theorem == STEIN_INDIRECT
    assert zero.conclusion == "'zero' locally exponentially stable"
    assert half.verdict == "inconclusive" and "1.5" in str(half.evidence)


def test_polynomial_maps_get_discrete_sos_certificates_or_are_refused() -> None:
    import sympy

    x, y = sympy.symbols("x y", real=True)
    result = check_text("system m\nstate x, y\nnext x = x/2\nnext y = y/2 + x^2\n"
                        "certificate sos_lyapunov with degree = 4\n")
    (cert,) = result.certificates
    assert cert.verdict == "verified" and cert.theorem == DISCRETE_SOS, cert.obligations
    # A second route: V(f(x)) − V(x) + ε‖x‖² ≤ 0 and V − ε‖x‖² ≥ 0 on a grid, with sympy's V ∘ f.
    v = sympy.sympify(cert.claims["V"].replace("^", "**"), locals={"x": x, "y": y})
    eps = Fraction(cert.instantiation["epsilon"])
    drop = sympy.lambdify((x, y), v.subs({x: x / 2, y: y / 2 + x**2}, simultaneous=True) - v
                          + eps * (x**2 + y**2))
    positive = sympy.lambdify((x, y), v - eps * (x**2 + y**2))
    grid = np.linspace(-5, 5, 41)
    assert max(drop(a, b) for a in grid for b in grid) <= 1e-12
    assert min(positive(a, b) for a in grid for b in grid) >= -1e-12
    # x⁺ = x/2 + 1 has the fixed point 2 (1 + 1), where V vanishes in the user's coordinates.
    (shifted,) = check_text("system s\nstate x\nnext x = x/2 + 1\nequilibrium two: x = 2\n"
                            "certificate sos_lyapunov at two with degree = 2\n").certificates
    assert shifted.verdict == "verified"
    assert sympy.sympify(shifted.claims["V"].replace("^", "**"), locals={"x": x}).subs(x, 2) == 0
    # [[0, 1], [1/2, 1]] has λ² − λ − 1/2 = 0, λ = (1 ± √3)/2, and (1 + √3)/2 ≈ 1.366 > 1.
    (unstable,) = check_text("system g\nstate x, y\nnext x = y\nnext y = x/2 + y + y^3\n"
                             "certificate sos_lyapunov\n").certificates
    assert unstable.verdict == "inconclusive" and "spectral radius 1.36603" in str(unstable.evidence)


def test_discrete_controllability_rank_is_python_controls() -> None:
    control = pytest.importorskip("control")
    cases = [([[1, 1], [0, 1]], [[1], [0]], ["1"]),  # ctrb = [[1, 1], [0, 0]]: rank 1, mode λ = 1
             ([[0, 1], [0, 0]], [[1], [0]], ["0"]),  # ctrb = [[1, 0], [0, 0]]: rank 1, mode λ = 0
             ([[1, 1], [0, 1]], [[0], [1]], [])]  # ctrb = [[0, 1], [1, 1]]: rank 2
    for a, b, modes in cases:
        rank = int(np.linalg.matrix_rank(control.ctrb(a, b)))
        plant = control.ss(a, b, [[1, 0]], [[0]], dt=True)
        cert = by_id(certify.check(certify.from_control(plant, certificates=["kalman"]), samples=0))["kalman"]
        assert cert.verdict == "verified", cert.obligations
        assert cert.claims["rank"] == rank and cert.claims["uncontrollable_modes"] == modes
        assert cert.theorem == "Kalman rank condition for discrete-time systems"
        assert ("is reachable" in cert.statement) == (rank == 2)
        # x⁺ = (x2 + u, 0): u = −x2 brings every state to 0 in one step although rank is 1
        assert ("still controllable to the origin in n steps" in cert.statement) == (modes == ["0"])


def test_discrete_observability_rank_is_python_controls() -> None:
    control = pytest.importorskip("control")
    a, c = [[1, 1], [0, 0.5]], [[0, 1]]  # y = x1 never sees x0: obsv = [[0, 1], [0, 1/2]], mode λ = 1
    plant = control.ss(a, [[1], [0]], c, [[0]], dt=True)
    cert = by_id(certify.check(certify.from_control(plant, certificates=["observability"]), samples=0))[
        "observability"]
    assert cert.claims["rank"] == int(np.linalg.matrix_rank(control.obsv(a, c))) == 1
    assert cert.claims["unobservable_modes"] == ["1"] and cert.verdict == "verified"
    assert cert.theorem == "Kalman rank condition for observability of discrete-time systems"


def test_an_irrational_discrete_linearization_is_checked_in_ball_arithmetic() -> None:
    # A = [[c, 1/10], [0, −c]] with c = √2/4 ≈ 0.354: irrational, so the Stein inequality is checked with
    # arb balls (rigorous), and the contraction lies above the spectral radius c.
    (cert,) = check_text("system s\nparameter c = sqrt(2)/4\nstate x, y\nnext x = c*x + y/10\n"
                         "next y = -c*y\ncertificate lyapunov_lmi\n").certificates
    assert cert.verdict == "verified", cert.obligations
    assert {o["name"]: o["method"] for o in cert.obligations}["stein_decrease"] == "rigorous"
    assert 2**0.5 / 4 < float(Fraction(cert.claims["contraction"])) < 1


def test_a_kalman_certificate_keeps_its_time_domain() -> None:
    doc = check_text(BASE + "input u\nnext [x, y] = [y, u]\ncertificate kalman\n").document
    assert_verified(doc)
    cont = tamper(doc, lambda d: d["certificates"][0]["theorem"].update(name="Kalman rank condition"))
    assert_rejected(cont, "schema", "'Kalman rank condition' is a continuous-time theorem")


# -------------------------------------------------------------------------------- interop, simulation

def test_from_control_round_trips_a_discrete_state_space() -> None:
    control = pytest.importorskip("control")
    a, b, c, d = [[0.9, 0.1], [0, 0.7]], [[0], [0.5]], [[1, 0]], [[0]]
    for dt in (0.05, True):
        plant = control.ss(a, b, c, d, dt=dt)
        system = certify.from_control(plant, "rt")
        assert system.discrete and "next x0 = (9/10)*x0 + (1/10)*x1" in system_text(plant, "rt")
        back = certify.to_control(system, dt=dt)
        assert back.dt == dt
        for mine, theirs in zip((back.A, back.B, back.C, back.D), (a, b, c, d), strict=True):
            assert np.array_equal(mine, np.array(theirs, dtype=float))
    continuous = certify.to_control(certify.from_control(control.ss(a, b, c, d)))
    assert continuous.dt == 0


def test_the_campaign_iterates_the_map_and_the_scenario_draws_its_iterates() -> None:
    system = certify.load("systems/discrete_double_integrator.sys")
    result = certify.check(system, samples=8)
    cert = by_id(result)["lyapunov_lmi"]
    sim = cert.evidence["simulation"]
    assert sim["method"] == "iteration x_(k+1) = f(x_k, u_k)" and sim["counterexamples"] == []
    assert sim["max_V_ratio"] <= 1 + 1e-12 and sim["converged"] == sim["samples"] == 8
    (scenario,) = result.report["scenarios"]
    h = 0.1
    a_cl = np.array([[1, h], [0, 1]]) - np.array([[h * h / 2], [h]]) @ np.array([[0.92, 1.64]])
    final = np.linalg.matrix_power(a_cl, 120) @ np.array([1.0, 0.0])
    assert scenario["evidence"]["steps"] == 120
    assert np.allclose(list(scenario["evidence"]["final_state"].values()), final, atol=1e-12)
    assert "for 120 steps" in scenario["title"] and "k (step)" in scenario["svg"]
    # the report says what was checked in discrete-time words, for every kind a discrete system may ask
    checked = {c["id"]: c["checked"] for c in result.report["certificates"]}
    assert "ρ²P − AᵀPA ≻ 0" in checked["lyapunov_lmi"] and "AᵀP + PA" not in checked["lyapunov_lmi"]
    assert set(TRUSTED_DISCRETE) == set(DISCRETE_KINDS)
