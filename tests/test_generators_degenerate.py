"""Generators on degenerate systems: a clean failure with a reason, never an exception escaping.

Every kind is fed systems that break some assumption (no inputs, dynamics using no state, one state,
inputs without feedback, an equilibrium that is not one, saddles, centres, unstable and rational
right-hand sides). A generator may succeed (the kernel then decides), raise GenerationFailed (an
inconclusive certificate with the reason) or raise InputError (one line pointing into the file).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from certify.dsl import parse
from certify.errors import InputError
from certify.generators import GENERATORS, OPTIONS, GenerationFailed, validate
from certify.pipeline import check

#: name: (body, V for the kinds that need one, the equilibrium e, the region box)
DEGENERATE = {
    "no_inputs": ("state x, y\nder x = -x\nder y = -y\n", "x^2 + y^2", "x = 0, y = 0",
                  "x in [-1, 1], y in [-1, 1]"),
    "no_state_used": ("state x, y\nder x = 0\nder y = 0\n", "x^2 + y^2", "x = 0, y = 0",
                      "x in [-1, 1], y in [-1, 1]"),
    "constant_drift": ("state x\nder x = 1\n", "x^2", "x = 0", "x in [-1, 1]"),
    "one_state": ("state x\ninput u\nder x = -x + u\nfeedback u = -x\n", "x^2", "x = 0, u = 0",
                  "x in [-1, 1]"),
    "inputs_without_feedback": ("state x, y\ninput u\nder x = y\nder y = u\n", "x^2 + y^2",
                                "x = 0, y = 0, u = 0", "x in [-1, 1], y in [-1, 1]"),
    "input_unused": ("state x\ninput u\nder x = -x\nfeedback u = 0\n", "x^2", "x = 0, u = 0",
                     "x in [-1, 1]"),
    "not_an_equilibrium": ("state x, y\nder x = -x + 1\nder y = -y\n", "x^2 + y^2", "x = 0, y = 0",
                           "x in [-1, 1], y in [-1, 1]"),
    "saddle": ("state x, y\nder x = sin(x)\nder y = -y\n", "x^2 + y^2", "x = 0, y = 0",
               "x in [-1, 1], y in [-1, 1]"),
    "centre": ("state x, y\nder x = y\nder y = -x\n", "x^2 + y^2", "x = 0, y = 0",
               "x in [-1, 1], y in [-1, 1]"),
    "lotka_volterra": ("state x, y\nder x = x*(1 - y)\nder y = y*(x - 1)\n", "x^2 + y^2", "x = 1, y = 1",
                       "x in [1/2, 3/2], y in [1/2, 3/2]"),
    "unstable_linear": ("state x, y\nder x = x + y\nder y = 2*y\n", "x^2 + y^2", "x = 0, y = 0",
                        "x in [-1, 1], y in [-1, 1]"),
    "rational_rhs": ("state x\nder x = -x/(1 + x^2)\n", "x^2", "x = 0", "x in [-1, 1]"),
    "equilibrium_on_region_face": ("state x\nder x = -x\n", "x^2", "x = 0", "x in [0, 1]"),
}

#: The options each kind needs to get past its own input checks.
REQUIRED = {"lyapunov_identity": " with V = {V}", "lasalle": " with V = {V}, L = [[1]], K = [[1]]",
            "interval_lyapunov": ' with region = "box"',
            "model_following": " with outputs = [x], epsilon = 1/2, initial_error = [1]"}


def system_file(name: str, kinds: list[str]) -> str:
    body, v, eq, box = DEGENERATE[name]
    lines = [f"certificate {k} at e{REQUIRED.get(k, '').format(V=v)}" for k in kinds]
    return f"system {name}\n{body}equilibrium e: {eq}\nregion box: {box}\n" + "\n".join(lines) + "\n"


def test_every_kind_is_exercised():
    assert set(GENERATORS) == set(OPTIONS)


@pytest.mark.parametrize("kind", sorted(GENERATORS))
@pytest.mark.parametrize("name", sorted(DEGENERATE))
def test_generator_succeeds_or_fails_cleanly(name: str, kind: str):
    system = parse(system_file(name, [kind]), f"{name}.sys")
    try:
        validate(system)
        GENERATORS[kind](system, system.certificates[0])
    except InputError as error:
        assert str(error).startswith(f"{name}.sys:") and "\n" not in str(error), str(error)
    except GenerationFailed as failure:
        assert str(failure) and "\n" not in str(failure)


@pytest.mark.parametrize("name", ["saddle", "centre", "unstable_linear", "lotka_volterra"])
def test_interval_lyapunov_without_a_hurwitz_linearization_is_inconclusive(name: str):
    """The three crashes of issue 8.3 (and 6.6's saddle): inconclusive, with the eigenvalues."""
    result = check(parse(system_file(name, ["interval_lyapunov"]), f"{name}.sys"), samples=0)
    (cert,) = result.certificates
    detail = cert.obligations[0]["detail"]
    assert cert.verdict == "inconclusive" and "not Hurwitz" in detail, detail
    # The linearizations' eigenvalues, by hand: saddle diag(1, −1); centre and Lotka–Volterra at
    # (1, 1) [[0, −1], [1, 0]] (±i); the triangular [[1, 1], [0, 2]] has 1 and 2.
    expected = {"saddle": "−1, 1", "centre": "±1i", "lotka_volterra": "±1i", "unstable_linear": "1, 2"}
    assert f"eigenvalues {expected[name]}" in detail


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(DEGENERATE))
def test_cli_on_degenerate_systems_never_shows_a_traceback(name: str, tmp_path: Path):
    path = tmp_path / f"{name}.sys"
    path.write_text(system_file(name, sorted(GENERATORS)))
    proc = subprocess.run([sys.executable, "-m", "certify.cli", "check", str(path), "--no-reports",
                           "--proofs", str(tmp_path / "proofs"), "--samples", "0"],
                          capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert proc.returncode in (0, 1, 2), proc.stderr
    assert "Traceback" not in proc.stderr, proc.stderr
    if proc.returncode == 2:
        assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr
