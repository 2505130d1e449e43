"""region_of_attraction on discrete-time systems x⁺ = f(x) (issue 25): a hand-built certificate derived in its
comment, the generated level sets of systems/discrete_roa*.sys against their closed-form basins and against
iteration from a grid, and the certificates that must not verify (a level above the basin, a tampered
level, a continuous-time theorem, an unstable fixed point)."""

from __future__ import annotations

import copy
import math
from fractions import Fraction
from typing import Any

import numpy as np
import pytest
import sympy
from helpers import SYSTEMS, assert_rejected, assert_verified, lyapunov_system, only, reason, tamper

from certify import check
from certify.dsl import parse
from certify.kernel import system_hash, verify_document
from certify.kernel.statements import DISCRETE_ROA, DISCRETE_SOS, ROA

Doc = dict[str, Any]
OBLIGATIONS = ["equilibrium", "polynomial", "V_positive", "multiplier_sos", "level_decrease"]

# ------------------------------------------------------------------------------------------ hand-built
# x⁺ = x/2 + x³ and V = x²: V − V(x⁺) = x²·(1 − (1/2 + x²)²) = (3/4)u − u² − u³ with u = x². With
# σ = s·u + u² (w = (x, x²), S = diag(s, 1)), σ·(c − V) = s·c·u + (c − s)·u² − u³, so
#   V − V(x⁺) − ε·u − σ·(c − V) = (3/4 − ε − s·c)·u + (s − 1 − c)·u².
# s = 1 + c zeroes u², and then the coefficient of x² is 3/4 − ε − (1 + c)·c. At c = 2/5, ε = 1/100:
# 3/4 − 1/100 − 14/25 = 9/50 > 0: the Gram matrix [[9/50]] over (x). V − εx² = (99/100)x².
# At c = 101/200 (1 % above 1/2, where V = x² leaves the basin x² < 1/2): 3/4 − 1/100 − (301/200)(101/200)
# = 29600/40000 − 30401/40000 = −801/40000 < 0, and no σ can help (the level set holds the fixed point
# x = 1/√2, where V − V(x⁺) = 0 < ε·x²).


def roa_document(level: str = "2/5", s: str = "7/5", q: str = "9/50", eps: str = "1/100",
                 theorem: str = DISCRETE_ROA, dynamics: str = "x/2 + x^3") -> Doc:
    sys = lyapunov_system(["x"], [dynamics]) | {"time": "discrete"}
    cert = {"id": "region_of_attraction", "kind": "region_of_attraction", "name": None,
            "theorem": {"name": theorem, "citation": "Bof, Carli, Schenato 2018"},
            "instantiation": {"equilibrium": None, "V": "x^2", "level": level, "epsilon": eps,
                              "positivity": {"basis": [[1]], "gram": [["99/100"]]},
                              "multiplier": {"basis": [[1], [2]], "gram": [[s, "0"], ["0", "1"]]},
                              "decrease": {"basis": [[1]], "gram": [[q]]}},
            "claims": {"V": "x^2", "level": level, "degree": 2},
            "obligations": [{"name": o, "method": "exact", "hint": {}} for o in OBLIGATIONS]}
    return {"format": "certify-certificate", "version": 2, "source": None, "system_hash": system_hash(sys),
            "system": sys, "certificates": [cert]}


def test_the_hand_built_certificate_is_verified_with_its_statement() -> None:
    doc = roa_document()
    assert_verified(doc)
    c = verify_document(doc).certificates[0]
    assert c.conclusion == "{V ≤ 0.4} in the region of attraction of the origin"
    assert "forward invariant under the discrete-time closed loop" in c.statement
    assert "V(x_(k+1)) ≤ V(x_k) − 0.01·‖x_k − x*‖²" in c.statement
    level = next(o for o in c.obligations if o.name == "level_decrease")
    assert level.detail.startswith("V − V(f_cl) − ε‖x‖² − σ·(c − V) = zᵀQz exactly")


def test_a_level_above_the_basin_and_a_tampered_certificate_are_rejected_by_name() -> None:
    # c = 101/200 with s = 1 + c: the x² coefficient is −801/40000 (comment above).
    assert_rejected(roa_document("101/200", "301/200", "-801/40000"), "level_decrease", "pivot 0")
    # The verified certificate with its level raised 1 % (2/5 → 101/250) and nothing else: the identity fails.
    assert_rejected(roa_document("101/250"), "level_decrease", "V − V(f_cl) − ε‖x‖² − σ·(c − V)")
    assert_rejected(roa_document(s="-7/5"), "multiplier_sos", "pivot 0")
    doc = tamper(roa_document(), lambda d: d["certificates"][0]["claims"].update(level="1/2"))
    assert_rejected(doc, "claims.level")


def test_a_continuous_time_certificate_is_refused_on_a_discrete_system_and_the_reverse() -> None:
    assert_rejected(roa_document(theorem=ROA), "schema", f"'{ROA}' is a continuous-time theorem, but the "
                                                         "system is discrete-time")
    doc = tamper(roa_document(), lambda d: d["system"].pop("time"))
    assert_rejected(doc, "schema", f"'{DISCRETE_ROA}' is a discrete-time theorem, but the system is "
                                   "continuous-time")


def test_the_continuous_time_identity_does_not_pass_for_the_map() -> None:
    # For ẋ = −x + x³ and V = x²: −V̇ = 2x² − 2x⁴; with σ = 2u (S = [[2, 0], [0, 0]]) at c = 1/2, ε = 1/100,
    # −V̇ − εx² − σ·(c − V) = (2 − 1/100 − 1)·x² + (−2 + 2)·x⁴ = (99/100)·x²: a valid continuous-time
    # certificate. Read as the discrete-time map x⁺ = −x + x³, V − V(x⁺) = x² − x²(1 − x²)² = 2x⁴ − x⁶,
    # and the kernel's own composition rejects the same Gram matrices.
    doc = roa_document("1/2", "2", "99/100", dynamics="-x + x^3")
    doc["certificates"][0]["instantiation"]["multiplier"]["gram"] = [["2", "0"], ["0", "0"]]
    continuous = tamper(doc, lambda d: (d["system"].pop("time"), d["certificates"][0].update(
        theorem={"name": ROA, "citation": "Khalil"})))
    assert_verified(continuous)
    assert_rejected(doc, "level_decrease", "V − V(f_cl)")


# ------------------------------------------------------------------------------------------ generated

def generated(name: str) -> tuple[Doc, Any]:
    """The certificate document certify writes for systems/NAME.sys (no simulation) and its one result."""
    result = check(parse((SYSTEMS / f"{name}.sys").read_text(), f"{name}.sys"), samples=0)
    (cert,) = result.certificates
    return copy.deepcopy(result.document), cert


def supremum(eps: Fraction) -> float:
    """The largest c with (4/3)·x²·(1 − (1/2 + x²)²) ≥ ε·x² on {4x²/3 ≤ c}: x² ≤ √(1 − 3ε/4) − 1/2 (hand)."""
    return 4 / 3 * (math.sqrt(1 - 3 * float(eps) / 4) - 1 / 2)


def iterate(f: Any, points: np.ndarray, steps: int) -> np.ndarray:
    for _ in range(steps):
        points = f(points)
    return points


@pytest.mark.parametrize("name", ["discrete_roa", "discrete_roa_rotation"])
def test_the_certified_level_set_lies_in_the_closed_form_basin(name: str) -> None:
    doc, cert = generated(name)
    assert cert.verdict == "verified", reason(cert)
    assert cert.theorem == DISCRETE_ROA
    level, eps = Fraction(cert.claims["level"]), Fraction(doc["certificates"][0]["instantiation"]["epsilon"])
    # V from the linearization's discrete Lyapunov equation: A = 1/2 (or R/2 with R a rotation), so
    # AᵀPA − P = −I at P = 4/3·I (P/4 − P = −I).
    x, y = sympy.symbols("x y")
    v = sympy.sympify(cert.claims["V"].replace("^", "**"))
    assert sympy.expand(v - sympy.Rational(4, 3) * (x**2 + (y**2 if name.endswith("rotation") else 0))) == 0
    # {4‖z‖²/3 ≤ c} lies in the basin ‖z‖² < 1/2 iff c < 2/3; the search gets within 0.1 % of the supremum.
    assert level < Fraction(2, 3)
    assert float(level) > 0.999 * supremum(eps)
    # Raised 1 %, the certificate is rejected at level_decrease.
    raised = str(level * Fraction(101, 100))
    assert_rejected(tamper(doc, lambda d: (d["certificates"][0]["instantiation"].update(level=raised),
                                           d["certificates"][0]["claims"].update(level=raised))),
                    "level_decrease")


def test_iteration_from_a_grid_of_the_certified_set_converges_and_outside_the_basin_diverges() -> None:
    _, cert = generated("discrete_roa")
    radius = math.sqrt(3 * float(Fraction(cert.claims["level"])) / 4)
    grid = np.linspace(-radius, radius, 2001)
    assert np.all(np.abs(iterate(lambda x: x / 2 + x**3, grid, 400)) < 1e-12)
    outside = np.array([-0.7072, 0.7072])  # just beyond ±1/√2 ≈ ±0.70711
    assert np.all(np.abs(iterate(lambda x: np.minimum(np.abs(x / 2 + x**3), 1e6), outside, 400)) >= 1e6)

    _, cert = generated("discrete_roa_rotation")
    r = math.sqrt(3 * float(Fraction(cert.claims["level"])) / 4)
    xs, ys = np.meshgrid(np.linspace(-r, r, 201), np.linspace(-r, r, 201))
    inside = xs**2 + ys**2 <= r**2
    z = np.stack([xs[inside], ys[inside]])

    def rotation(z: np.ndarray) -> np.ndarray:
        gain = 1 / 2 + z[0] ** 2 + z[1] ** 2
        return gain * np.stack([(3 * z[0] - 4 * z[1]) / 5, (4 * z[0] + 3 * z[1]) / 5])

    assert np.all(np.hypot(*iterate(rotation, z, 400)) < 1e-12)


def test_an_unstable_fixed_point_is_never_verified() -> None:
    # x⁺ = x/2 + 2x³ has the fixed point x = 1/2 (1/4 + 1/4), where f'(x) = 1/2 + 6x² = 2: unstable.
    text = ("system s\nstate x\nnext x = x/2 + 2*x^3\nequilibrium half: x = 1/2\n"
            "certificate region_of_attraction at half\n")
    cert = only(text)
    assert cert.verdict != "verified"
    assert "not Schur stable" in str(cert.evidence), cert.evidence
    # x⁺ = 2x + x³ at 0 (f'(0) = 2): V − V(x⁺) = −3x² − 4x⁴ − x⁶, so with σ = s·x² + x⁴ the target's x²
    # coefficient is −3 − ε − s·c < 0 whatever s ≥ 0, c and ε > 0 are: the kernel refuses every attempt.
    for level, s, q in (("2/5", "7/5", "9/50"), ("1/100", "0", "0"), ("1/100", "1", "-30101/10000")):
        assert_rejected(roa_document(level, s, q, dynamics="2*x + x^3"), "level_decrease")


def test_a_globally_attracted_map_gets_the_global_theorem() -> None:
    # x⁺ = x/2: V = 4x²/3 (P/4 − P = −1) has V − V(x⁺) = x², ≥ εx² on the whole line.
    cert = only("system s\nstate x\nnext x = x/2\ncertificate region_of_attraction\n")
    assert cert.verdict == "verified", reason(cert)
    assert cert.theorem == DISCRETE_SOS
    assert cert.conclusion.endswith("its region of attraction is the whole state space")


def test_a_given_v_is_sized_in_discrete_time() -> None:
    # V = x² on x⁺ = x/2 + x³: V − V(x⁺) = x²(1 − (1/2 + x²)²) ≥ εx² while x² ≤ √(1 − ε) − 1/2, just below the
    # basin's 1/2 (hand; ε = 1/10⁴, the kind's default).
    cert = only("system s\nstate x\nnext x = x/2 + x^3\ncertificate region_of_attraction with V = x^2\n")
    assert cert.verdict == "verified", reason(cert)
    level = Fraction(cert.claims["level"])
    assert 0.999 * (math.sqrt(1 - 1e-4) - 1 / 2) < level < Fraction(1, 2)


def test_a_searched_v_on_a_discrete_system_is_one_line_and_exit_2(tmp_path, capfd) -> None:
    """``degree`` searches V by alternating on V̇, a continuous-time quantity: refused before any work."""
    from helpers import run_here

    request = "certificate region_of_attraction at origin"
    text = (SYSTEMS / "discrete_roa.sys").read_text().replace(request, f"{request} with degree = 4")
    path = tmp_path / "bad.sys"
    path.write_text(text)
    line = next(i for i, s in enumerate(text.splitlines(), 1) if "degree = 4" in s)
    proc = run_here(capfd, "check", str(path), "--proofs", str(tmp_path / "p"), "--no-reports", cwd=tmp_path)
    (message,) = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and message.startswith(f"{path}:{line}:")
    assert "option degree (a searched V) is for continuous-time systems" in message
    assert not (tmp_path / "p").exists()
