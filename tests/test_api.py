"""The Python API (issue 18.10): claims as Python values, a clean namespace, a light ``import certify``.

The values are checked against facts known without certify: ranks and modes worked out by hand from
the system files, the Lyapunov inequality recomputed in exact arithmetic, T* = π/(3√3) and ε* = 1 from
the hand derivations the docs cite; and, for every claim of every committed proof, that the value is
the text read exactly (nothing rounded, nothing left as a rational string).
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from fractions import Fraction
from typing import Any

import pytest
from helpers import PROOFS as PROOF_DIR
from helpers import ROOT

import certify
from certify.results import INTERVAL_CLAIMS, CertificateResult, Interval, claim_value

PROOFS = sorted(PROOF_DIR.glob("*.cert.json")) + sorted((PROOF_DIR / "expected_failures").glob("*.cert.json"))
HEAVY = ("numpy", "scipy", "sympy", "cvxpy", "matplotlib", "jinja2")
PUBLIC = {"load", "check", "write", "__version__", "CheckResult", "CertificateResult", "Interval", "from_control",
          "to_control"}


def _fresh(code: str) -> str:
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                          timeout=120, check=True)
    return proc.stdout.strip()


# --- the namespace ---------------------------------------------------------------------------------

def test_import_certify_loads_no_numerical_library():
    loaded = _fresh("import sys, certify\n"
                    "certify.Interval, certify.CheckResult, certify.CertificateResult, dir(certify)\n"
                    f"print(','.join(m for m in {HEAVY!r} if m in sys.modules))")
    assert loaded == ""


def test_the_import_check_would_see_a_heavy_module():
    # the same probe after certify.load, which needs sympy: the check above is not vacuous
    loaded = _fresh("import sys, certify\ncertify.load('systems/double_integrator.sys')\n"
                    f"print(','.join(m for m in {HEAVY!r} if m in sys.modules))")
    assert "sympy" in loaded.split(",")


def test_dir_shows_the_public_api_only():
    assert set(dir(certify)) == PUBLIC == set(certify.__all__)
    for name in ("os", "TYPE_CHECKING", "annotations", "kernel", "results"):
        assert name not in dir(certify)


def test_dir_stays_public_after_submodules_are_imported():
    names = _fresh("import certify, certify.kernel, certify.results, certify.errors\n"
                   "print(' '.join(dir(certify)))")
    assert set(names.split()) == PUBLIC


def test_every_public_name_resolves():
    for name in certify.__all__:
        assert getattr(certify, name) is not None
    assert certify.Interval is Interval and certify.CertificateResult is CertificateResult
    with pytest.raises(AttributeError, match="no attribute 'nonexistent'"):
        certify.nonexistent  # noqa: B018


# --- claim_value ---------------------------------------------------------------------------------

@pytest.mark.parametrize(("text", "interval", "value"), [
    ("3/2", False, Fraction(3, 2)),
    ("-1", False, Fraction(-1)),
    ("2", False, Fraction(2)),          # a rational in the format, so a Fraction, even when whole
    (2, False, 2),                       # a JSON integer (a count) stays an int
    (True, False, True),
    (None, False, None),
    ("x1^2 + x2^2", False, "x1^2 + x2^2"),   # an expression stays text
    ("1.5", False, "1.5"),                   # not a rational of the format: left as written
    ("1/0", False, "1/0"),
    ("inf", False, "inf"),
    ("inf", True, math.inf),
    (["1/3", "1/2"], True, Interval(Fraction(1, 3), Fraction(1, 2))),
    (["1/3", "1/2"], False, [Fraction(1, 3), Fraction(1, 2)]),   # elsewhere a pair is a vector
    ([["1", "-1/2"], ["-1/2", "3"]], False, [[1, Fraction(-1, 2)], [Fraction(-1, 2), 3]]),
    ({"lqr": "221/1000"}, False, {"lqr": Fraction(221, 1000)}),
])
def test_claim_value(text, interval, value):
    got = claim_value(text, interval)
    assert got == value and type(got) is type(value)


def test_interval_is_a_pair():
    interval = claim_value(["151149947/250000000", "6045997881/10000000000"], interval=True)
    lo, hi = interval
    assert (lo, hi) == (interval.lo, interval.hi) and lo < hi
    assert str(interval) == "[151149947/250000000, 6045997881/10000000000]"


def _text(value: Any) -> Any:
    """The certificate's text of a value, inverting claim_value by another route."""
    if isinstance(value, bool) or value is None or isinstance(value, int):
        return value
    if isinstance(value, Fraction):
        return f"{value.numerator}" if value.denominator == 1 else f"{value.numerator}/{value.denominator}"
    if isinstance(value, Interval):
        return [_text(value.lo), _text(value.hi)]
    if value == math.inf:
        return "inf"
    if isinstance(value, list):
        return [_text(v) for v in value]
    if isinstance(value, dict):
        return {k: _text(v) for k, v in value.items()}
    assert isinstance(value, str)
    assert not value.lstrip("-").replace("/", "").isdigit(), f"a rational left as text: {value!r}"
    return value


def _certificates() -> list[tuple[str, CertificateResult]]:
    out = []
    for path in PROOFS:
        for c in json.loads(path.read_text())["certificates"]:
            out.append((f"{path.name.removesuffix('.cert.json')}:{c['id']}", CertificateResult(
                id=c["id"], kind=c["kind"], theorem="", citation="", verdict="verified",
                claims=c["claims"], obligations=[], instantiation={})))
    return out


@pytest.mark.parametrize(("name", "cert"), _certificates(), ids=[n for n, _ in _certificates()])
def test_every_committed_claim_reads_back_exactly(name, cert):
    values = cert.values
    assert list(values) == list(cert.claims)
    assert _text(values) == cert.claims, name
    for key, value in values.items():
        if isinstance(value, Fraction):
            assert value == Fraction(cert.claims[key])


def test_the_interval_claims_occur_in_the_proofs():
    """Every (kind, claim) the table calls an interval is one in some committed proof (the table is not
    stale), and each reads as an Interval with lo ≤ hi."""
    seen = set()
    for _, cert in _certificates():
        for key in INTERVAL_CLAIMS.get(cert.kind, ()):
            if key in cert.claims:
                value = cert.values[key]
                assert isinstance(value, Interval) and value.lo <= value.hi
                seen.add((cert.kind, key))
    assert seen == {(kind, key) for kind, keys in INTERVAL_CLAIMS.items() for key in keys}


def _committed(name: str, certificate_id: str) -> CertificateResult:
    return dict(_certificates())[f"{name}:{certificate_id}"]


def test_delay_margin_encloses_pi_over_3_sqrt_3():
    # s − 1 + 2e^{−sT}: the crossing has |jω − 1| = 2, ω = √3, θ = π/3, so T* = π/(3√3) (seed 001 (28))
    margin = _committed("implicit_scalar_delay", "delay_margin").values["delay_margin"]
    assert isinstance(margin, Interval)
    assert margin.lo <= math.pi / (3 * math.sqrt(3)) <= margin.hi
    assert margin.hi - margin.lo < Fraction(1, 10**8)


def test_linear_eps_star_brackets_one():
    # Example 1 of seed 001: Δ₁ = Δ₂ = 1 − ε by hand, so ε* = 1
    eps = _committed("implicit_scalar", "singular_perturbation@origin").values["eps_star"]
    assert isinstance(eps, Interval) and eps.lo <= 1 <= eps.hi


def test_uncontrollable_mode_is_the_fraction_two():
    # A = diag(1, 2), B = (1, 0): [B AB] = [[1, 1], [0, 0]] has rank 1; x2' = 2 x2 is untouched by u
    values = _committed("uncontrollable", "kalman").values
    assert values["rank"] == 1 and type(values["rank"]) is int
    (mode,) = values["uncontrollable_modes"]
    assert mode == 2 and type(mode) is Fraction
    assert values["controllable"] is False


# --- through certify.check ------------------------------------------------------------------------

@pytest.fixture(scope="module")
def double_integrator():
    return certify.check(certify.load(ROOT / "systems" / "double_integrator.sys"), samples=0)


def test_double_integrator_rank_is_the_int_two(double_integrator):
    # A = [[0, 1], [0, 0]], B = (0, 1): [B AB] = [[0, 1], [1, 0]], determinant −1, so rank 2 = n
    (kalman,) = double_integrator.certificates
    values = kalman.values
    assert values["n"] == 2 and type(values["n"]) is int
    assert values["rank"] == 2 and type(values["rank"]) is int
    assert values["controllable"] is True and values["uncontrollable_modes"] == []


def test_json_summary_keeps_the_text(double_integrator):
    summary = double_integrator.summary()
    assert json.loads(json.dumps(summary)) == summary
    assert summary["certificates"][0]["claims"] == double_integrator.certificates[0].claims


@pytest.fixture(scope="module")
def first():
    return certify.check(certify.load(ROOT / "docs" / "examples" / "first.sys"), samples=0)


def _matmul(a: list[list[Fraction]], b: list[list[Fraction]]) -> list[list[Fraction]]:
    return [[sum((a[i][k] * b[k][j] for k in range(len(b))), Fraction(0)) for j in range(len(b[0]))]
            for i in range(len(a))]


def test_first_system_lmi_holds_in_exact_arithmetic(first):
    """The walkthrough's pendulum: th'' = −sin th + u, u = −2 th − w. Linearized at 0 by hand,
    A = [[0, 1], [−3, −1]] (eigenvalues (−1 ± i√11)/2). The claimed P and α must satisfy P ≻ 0 and
    AᵀP + PA + 2αP ≺ 0, checked here with 2×2 leading minors; and α < 1/2 = −Re λ."""
    lmi = next(c for c in first.certificates if c.kind == "lyapunov_lmi")
    assert lmi.verdict == "verified"
    P, alpha = lmi.values["P"], lmi.values["decay_rate"]
    assert all(type(x) is Fraction for row in P for x in row) and type(alpha) is Fraction
    assert P == [[Fraction(t) for t in row] for row in lmi.claims["P"]]
    assert alpha == Fraction(lmi.claims["decay_rate"])
    A = [[Fraction(0), Fraction(1)], [Fraction(-3), Fraction(-1)]]
    At = [list(r) for r in zip(*A, strict=True)]
    PA, AtP = _matmul(P, A), _matmul(At, P)
    M = [[AtP[i][j] + PA[i][j] + 2 * alpha * P[i][j] for j in range(2)] for i in range(2)]
    assert P[0][1] == P[1][0] and P[0][0] > 0 and P[0][0] * P[1][1] - P[0][1] ** 2 > 0
    assert M[0][0] < 0 and M[0][0] * M[1][1] - M[0][1] * M[1][0] > 0
    assert 0 < alpha < Fraction(1, 2)


def test_first_system_kalman_rank_two(first):
    # linearized at 0: A = [[0, 1], [−1, 0]] (open loop), B = (0, 1): [B AB] = [[0, 1], [1, 0]]
    kalman = next(c for c in first.certificates if c.kind == "kalman")
    assert kalman.values["rank"] == 2 and type(kalman.values["rank"]) is int and kalman.values["controllable"]
