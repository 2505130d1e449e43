"""What several test modules share: where things are, running the CLI as a user would, building
certificates (cached, so that each is generated once per process) and reading them, and reading the
reports. Plain functions and constants; shared fixtures are in ``conftest.py``. Test modules import from
here, never from each other."""

from __future__ import annotations

import copy
import functools
import hashlib
import json
import os
import re
import subprocess
import sys
import zlib
from collections.abc import Callable, Iterator
from fractions import Fraction
from html.parser import HTMLParser
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # numpy, sympy and the generators are imported where they are used: a module that needs
    # only ROOT or run does not load them
    import numpy as np
    import pytest
    import sympy

    from certify.dsl import System
    from certify.generators.base import Generated
    from certify.results import CertificateResult

Doc = dict[str, Any]
ROOT = Path(__file__).resolve().parents[1]
SYSTEMS = ROOT / "systems"
PROOFS = ROOT / "proofs"


def run(*args: str, cwd: Path, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    """Run the certify command in a subprocess, as a user would (``env``: extra variables)."""
    return subprocess.run([sys.executable, "-m", "certify.cli", *args], cwd=cwd, capture_output=True,
                          text=True, errors="backslashreplace", timeout=600,
                          env={**os.environ, **(env or {})})


def run_here(capfd: pytest.CaptureFixture[str], *args: str, cwd: Path = ROOT,
             env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    """:func:`run` in this process, through ``certify.cli.main``, for the tests a subprocess proves
    nothing more for (no interpreter startup, import, signal or terminal encoding under test): the same
    exit code, and what the command wrote to the standard output and error (file descriptors, as a
    subprocess's pipes would see them), without starting Python and importing certify again."""
    from certify.cli import main

    saved = {name: os.environ.get(name) for name in env or {}}
    here = Path.cwd()
    capfd.readouterr()
    try:
        os.environ.update(env or {})
        os.chdir(cwd)
        try:
            code = main(list(args))
        except SystemExit as stop:  # argparse: a usage error, --help, --version
            code = stop.code if isinstance(stop.code, int) else int(stop.code is not None)
    finally:
        os.chdir(here)
        for name, value in saved.items():
            if value is None:
                del os.environ[name]
            else:
                os.environ[name] = value
    out, err = capfd.readouterr()
    return subprocess.CompletedProcess(["certify", *args], code, out, err)


def sha256_of_system(system: dict) -> str:
    """The system hash as docs/formats.md defines it, computed here with hashlib alone."""
    text = json.dumps(system, sort_keys=True, separators=(",", ":"), ensure_ascii=True)
    return "sha256:" + hashlib.sha256(text.encode("ascii")).hexdigest()


# ---------------------------------------------------------------- certificates

def only(text: str, name: str = "s.sys") -> CertificateResult:
    """The one certificate of the system ``text``, checked without simulation."""
    from certify import check
    from certify.dsl import parse

    (cert,) = check(parse(text, name), samples=0).certificates
    return cert


def reason(cert: CertificateResult) -> str:
    """The details of the obligations of ``cert`` that are not verified, in one line."""
    return " ".join(o["detail"] for o in cert.obligations if o["verdict"] != "verified")


def document(system: System, certificate: Doc) -> Doc:
    """The document certify.pipeline writes for ``certificate``, after a round trip through JSON."""
    from certify.document import build_document

    return json.loads(json.dumps(build_document(system.canonical(), [certificate])))  # type: ignore[no-any-return]


@functools.cache
def generated_document(name: str, kind: str = "host") -> Doc:
    """The document certify.pipeline writes for the ``kind`` certificate of systems/NAME.sys (JSON round
    trip); cached, so that each certificate is generated once per process."""
    from certify.dsl import load
    from certify.generators import GENERATORS, validate

    system = load(SYSTEMS / f"{name}.sys")
    validate(system)
    request = next(r for r in system.certificates if r.kind == kind)
    return document(system, GENERATORS[kind](system, request).certificate)


def committed_document(name: str, kind: str = "host") -> Doc:
    """What :func:`generated_document` returns, read from the committed proofs/NAME.cert.json instead of
    generated afresh (its ``kind`` certificate, no source file): test_cli.py's
    ``test_outputs_written_and_deterministic`` (slow) checks that the generators write these proofs byte
    for byte, and test_host.py's ``test_the_committed_host_r2_is_what_the_generator_writes`` this reading."""
    doc = json.loads((PROOFS / f"{name}.cert.json").read_text(encoding="utf-8"))
    return {**doc, "source": None, "certificates": [c for c in doc["certificates"] if c["kind"] == kind]}


@functools.cache
def reproduced() -> tuple[Doc, ...]:
    """The rows of ``certify.reproduce.reproduce_all()``; computed once per process, on first use (not
    when pytest collects the modules that read them: every xdist worker collects every module)."""
    from certify.reproduce import reproduce_all

    return tuple(reproduce_all())


def reproduced_rows(source: str) -> list[Doc]:
    """The rows of :func:`reproduced` whose source begins ``seed SOURCE`` (``"001"``,
    ``"001, Example 2"``)."""
    return [r for r in reproduced() if r["source"].startswith(f"seed {source}")]


def q(x: Any) -> Fraction:
    """A number of a certificate (``"p/q"``, an int) as a Fraction."""
    return Fraction(str(x))


def inst(doc: Doc) -> Doc:
    """The instantiation of a document's first certificate."""
    return doc["certificates"][0]["instantiation"]  # type: ignore[no-any-return]


def claims(doc: Doc) -> Doc:
    """The claims of a document's first certificate."""
    return doc["certificates"][0]["claims"]  # type: ignore[no-any-return]


def matrix(rows: list[list[str]]) -> np.ndarray:
    """A certificate's matrix of rationals in floats."""
    import numpy as np

    return np.array([[float(q(x)) for x in row] for row in rows])


# ---------------------------------------------------------------- kernel: documents written by hand, verdicts

# The kernel tests' certificates written by hand (lyapunov, kalman, singular_perturbation systems and the
# example documents several modules verify), tampering as an attacker would, and reading the verdicts.

def _system_hash(system: Doc) -> str:
    from certify.kernel import system_hash

    return system_hash(system)


def _verify(doc: Doc) -> Any:
    """``certify.kernel.verify_document`` (the kernel is imported where it is used)."""
    from certify.kernel import verify_document

    return verify_document(doc)


IDENTITY = ["equilibrium", "V_form", "S_positive_definite", "derivative_identity", "D_definite"]


LYAPUNOV_OBLIGATIONS = {
    "lyapunov_lmi": ["equilibrium", "linearization", "P_positive_definite", "lyapunov_decrease"],
    "sos_lyapunov": ["equilibrium", "polynomial", "V_positive", "V_decreasing"],
    "region_of_attraction": ["equilibrium", "polynomial", "V_positive", "multiplier_sos", "level_decrease"],
    "lyapunov_identity": IDENTITY,
    "lasalle": IDENTITY + ["invariance"],
    "interval_lyapunov": ["equilibrium", "P_positive_definite", "level_in_region", "cover"],
}


LYAPUNOV_THEOREMS = {"lyapunov_lmi": "Lyapunov theorem for linear systems",
                     "sos_lyapunov": "Lyapunov direct method (global)",
                     "region_of_attraction": "Lyapunov sublevel-set estimate of the region of attraction",
                     "lyapunov_identity": "Lyapunov direct method (exact identity)",
                     "lasalle": "LaSalle invariance principle",
                     "interval_lyapunov": "Lyapunov sublevel-set estimate of the region of attraction"}


def lyapunov_system(states: list[str], dynamics: list[str], inputs: tuple[str, ...] = (),
                    feedback: tuple[str, ...] = (), parameters: list[list[str]] | None = None,
                    equilibria: list[Doc] | None = None, regions: list[Doc] | None = None) -> Doc:
    return {"name": "s", "parameters": parameters or [], "states": states, "inputs": list(inputs),
            "outputs": [], "dynamics": [[x, f] for x, f in zip(states, dynamics, strict=True)],
            "fast": [], "perturbation": None, "equilibria": equilibria or [], "regions": regions or [],
            "feedback": [[u, k] for u, k in zip(inputs, feedback, strict=True)]}


def lyapunov_document(sys: Doc, kind: str, inst: Doc, claims: Doc, equilibrium: str | None = None) -> Doc:
    cert = {"id": kind + (f"@{equilibrium}" if equilibrium else ""), "kind": kind, "name": None,
            "theorem": {"name": LYAPUNOV_THEOREMS[kind], "citation": "Khalil 2002"},
            "instantiation": {"equilibrium": equilibrium, **inst}, "claims": claims,
            "obligations": [{"name": o, "method": "exact", "hint": {}} for o in LYAPUNOV_OBLIGATIONS[kind]]}
    return {"format": "certify-certificate", "version": 2, "source": None, "system_hash": _system_hash(sys),
            "system": sys, "certificates": [cert]}


def tamper(doc: Doc, change: Callable[[Doc], object]) -> Doc:
    """``doc`` changed; the attacker rehashes the system and keeps the id consistent with the
    equilibrium (so that the obligation under test, not the schema, decides)."""
    out = copy.deepcopy(doc)
    change(out)
    out["system_hash"] = _system_hash(out["system"])
    for c in out["certificates"]:
        eq = c["instantiation"].get("equilibrium")
        c["id"] = c["kind"] + (f"@{eq}" if eq else "") + (f":{c['name']}" if c.get("name") else "")
    return out


def failing(doc: Doc) -> tuple[str, list[Any]]:
    verdict = _verify(doc)
    assert verdict.error is None, verdict.error
    c = verdict.certificates[0]
    return c.verdict, [o for o in c.obligations if o.verdict != "verified"]


def assert_verified(doc: Doc) -> None:
    verdict = _verify(doc)
    assert verdict.verdict == "verified", verdict.to_dict()
    assert [o.name for o in verdict.certificates[0].obligations][-1] == "claims"


def assert_rejected(doc: Doc, step: str, *words: str) -> None:
    verdict, bad = failing(doc)
    assert verdict == "rejected", [o.detail for o in bad]
    first = next(o for o in bad if o.verdict == "rejected")
    assert first.name == re.split("[.:]", step)[0] and first.detail.startswith(step), first.detail
    for w in words:
        assert w in first.detail, first.detail


def assert_not_verified(doc: Doc, step: str) -> str:
    verdict, bad = failing(doc)
    assert verdict in ("rejected", "inconclusive") and bad[0].name == step, [o.detail for o in bad]
    return verdict


# P = [[5/4, 1/4], [1/4, 1/4]]: PA = [[-1/2, 1/2], [-1/2, -1/2]], AᵀP + PA = -I. P's pivots 5/4, 1/5.
# α = 1/10: -(AᵀP + PA + 2αP) = I - P/5 = [[3/4, -1/20], [-1/20, 19/20]], pivots 3/4, 19/20 - 1/300 > 0.
# α = 1/2: I - P = [[-1/4, -1/4], [-1/4, 3/4]], pivot 0 is -1/4: rejected. (λmax P = (3 + √5)/4.)
P_LMI = [["5/4", "1/4"], ["1/4", "1/4"]]


def lmi(alpha: str = "0", a: list[list[str]] | None = None, feedback: str = "-2*x - 3*v") -> Doc:
    sys = lyapunov_system(["x", "v"], ["v", "u"], ("u",), (feedback,))
    a = a or [["0", "1"], ["-2", "-3"]]
    return lyapunov_document(sys, "lyapunov_lmi", {"A": a, "P": P_LMI, "decay_rate": alpha},
                    {"P": P_LMI, "decay_rate": alpha, "exponentially_stable": True})


# V̇ = 2x(-x + y - x³) + 2y(-x - y - y³) = -2x² - 2y² - 2x⁴ - 2y⁴. ε = 1:
# V - ‖x‖² = 0 = zᵀ0z over [x, y]; -V̇ - ‖x‖² = x² + y² + 2x⁴ + 2y⁴ = zᵀ diag(1, 1, 2, 0, 2) z over
# [x, y, x², xy, y²].
BASIS = [[1, 0], [0, 1], [2, 0], [1, 1], [0, 2]]


def diag(*d: str) -> list[list[str]]:
    return [[d[i] if i == j else "0" for j in range(len(d))] for i in range(len(d))]


def sos(v: str = "x^2 + y^2", f: tuple[str, str] = ("-x + y - x^3", "-x - y - y^3")) -> Doc:
    sys = lyapunov_system(["x", "y"], list(f))
    return lyapunov_document(sys, "sos_lyapunov", {
        "V": v, "epsilon": "1", "positivity": {"basis": [[1, 0], [0, 1]], "gram": diag("0", "0")},
        "decrease": {"basis": BASIS, "gram": diag("1", "1", "2", "0", "2")}},
        {"V": v, "degree": 2, "globally_asymptotically_stable": True})


# V̇ = -2x² + 2x⁴; with σ = 2x² (basis [x], S = [[2]]): -V̇ - εx² - σ(c - x²) = (2 - ε - 2c)x² + 0·x⁴.
# c = 1/2: Q = [[9/10]] over [x]. (σ constant cannot work: the x⁴ coefficient would be -2.) For c = 2 the
# same Grams leave the residual (2 - 1/10 - 4)x² - 9/10 x² ≠ 0, and no Q ⪰ 0 exists: (2 - ε - 2c) < 0.
def roa(level: str = "1/2", q: str = "9/10") -> Doc:
    sys = lyapunov_system(["x"], ["-x + x^3"])
    return lyapunov_document(sys, "region_of_attraction", {
        "V": "x^2", "level": level, "epsilon": "1/10", "positivity": {"basis": [[1]], "gram": [["9/10"]]},
        "multiplier": {"basis": [[1]], "gram": [["2"]]}, "decrease": {"basis": [[1]], "gram": [[q]]}},
        {"V": "x^2", "level": level, "degree": 2})


# der th = w; der w = -sin(th) + u; u = sin(th) - th - w: f_cl = (w, -th - w), A = [[0, 1], [-1, -1]].
# AᵀP + PA = -I gives P = [[3/2, 1/2], [1/2, 1]]: PA = [[-1/2, 1], [-1, -1/2]], PA + (PA)ᵀ = -I.
# V = (3/2)th² + th·w + w², V̇ = -(th² + w²): D = I over [th, w].
V_PEND = "3/2*th^2 + th*w + w^2"


TRIG = ["cos(th)", "sin(th)"]


def lyapunov_pendulum(v: str = V_PEND, s: list[list[str]] | None = None, d: list[list[str]] | None = None,
                      cover: Any = "positive", atoms: list[str] | None = None) -> Doc:
    sys = lyapunov_system(["th", "w"], ["w", "-sin(th) + u"], ("u",), ("sin(th) - th - w",))
    s = s or [["3/2", "1/2"], ["1/2", "1"]]
    return lyapunov_document(sys, "lyapunov_identity", {
        "V": v, "V_form": s, "S_atoms": atoms or [], "S_cover": cover,
        "decrease": {"states": ["th", "w"], "D": d or diag("1", "1")}},
        {"V": v, "Vdot": "-(th^2 + w^2)", "method": "exact identity"})


# double integrator with PD: q' = v, v' = u, u = -q - v. V = q²/2 + v²/2, V̇ = v(-q - v) + qv = -v².
# w = [v], D = [[1]]; at v = 0, v' = -q: L = [[1]], K = [[1]] (L·v' = -q = -K·q).
def lasalle(k: str = "1", l_: str = "1", feedback: str = "-q - v") -> Doc:
    sys = lyapunov_system(["q", "v"], ["v", "u"], ("u",), (feedback,))
    return lyapunov_document(sys, "lasalle", {
        "V": "q^2/2 + v^2/2", "V_form": diag("1/2", "1/2"), "S_atoms": [], "S_cover": "positive",
        "decrease": {"states": ["v"], "D": [["1"]]}, "invariance": {"L": [[l_]], "K": [[k]]}},
        {"V": "q^2/2 + v^2/2", "Vdot": "-v^2", "method": "LaSalle"})


# variable inertia: V = q²/2 + (2 + cos q)v²/2, S = diag(1/2, (2 + cos q)/2), and
# v' = (-q - v + sin(q)v²/2)/(2 + cos q): V̇ = qv + (2 + cos q)v·v' - sin(q)v³/2 = qv - qv - v² = -v².
# At v = 0, v' = -q/(2 + cos q): L = [[2 + cos q]], K = [[1]]. S_cover splits the atom cos q at 0.
def inertia(l_: str = "2 + cos(q)", cover: Any = (0, "positive", "positive")) -> Doc:
    sys = lyapunov_system(["q", "v"], ["v", "(-q - v + sin(q)*v^2/2)/(2 + cos(q))"])
    return lyapunov_document(sys, "lasalle", {
        "V": "q^2/2 + (2 + cos(q))*v^2/2", "V_form": [["1/2", "0"], ["0", "(2 + cos(q))/2"]],
        "S_atoms": ["cos(q)"], "S_cover": list(cover) if isinstance(cover, tuple) else cover,
        "decrease": {"states": ["v"], "D": [["1"]]}, "invariance": {"L": [[l_]], "K": [["1"]]}},
        {"V": "q^2/2 + (2 + cos(q))*v^2/2", "Vdot": "-v^2", "method": "LaSalle"})


# A = [[0, 1], [-1, -1]] at the origin: P = [[3/2, 1/2], [1/2, 1]] as above (AᵀP + PA = -I).
# P⁻¹ = (1/(3/2 - 1/4))·[[1, -1/2], [-1/2, 3/2]] = [[4/5, -2/5], [-2/5, 6/5]].
# level c = 1/10 in the box [-1, 1]²: c·(P⁻¹)₁₁ = 2/25 ≤ 1, c·(P⁻¹)₂₂ = 3/25 ≤ 1.
REGION = [{"name": "box", "bounds": [["th", "-1", "1"], ["w", "-1", "1"]]}]


P_PEND = [["3/2", "1/2"], ["1/2", "1"]]


def interval(level: str = "1/10", cover: Any = None) -> Doc:
    sys = lyapunov_system(["th", "w"], ["w", "-sin(th) - w"], regions=REGION)
    return lyapunov_document(sys, "interval_lyapunov", {"P": P_PEND, "level": level, "region": "box",
                                               "cover": hand_cover() if cover is None else cover},
                    {"P": P_PEND, "level": level, "region": "box"})


def hand_cover() -> Any:
    """[-1, 1]² split twice each way (16 boxes of side 1/2). The 4 touching the origin are linear: they
    contain x* (at a corner) and cos th ≥ cos(1/2) there, so JᵀP + PJ = -I + (1 - cos th)[[1, 1], [1, 0]]
    ≺ 0. The 12 others are outside: V = (3/2)(th + w/3)² + (5/6)w², e.g. on [1/2, 1] × [-1/2, 0],
    th + w/3 ≥ 1/3 so V ≥ 1/6 > 1/10; on [-1/2, 0] × [1/2, 1], V ≥ (5/6)/4 > 1/10."""
    def quadrant(inner_th: int, inner_w: int) -> Any:  # the index (1 or 2) of the half next to 0
        rows = ["outside", "outside"]
        rows[inner_w - 1] = "linear"
        inner = [1, *rows]
        outer = [1, "outside", "outside"]
        return [0, inner, outer] if inner_th == 1 else [0, outer, inner]
    return [0, [1, quadrant(2, 2), quadrant(2, 1)], [1, quadrant(1, 2), quadrant(1, 1)]]


def singular_system(states: list[str], fast: list[str], dynamics: list[str],
                    equilibria: list[Doc] | None = None, parameters: list[list[str]] | None = None) -> Doc:
    return {"name": "s", "parameters": parameters or [], "states": states, "inputs": [], "outputs": [],
            "dynamics": [[x, f] for x, f in zip(states, dynamics, strict=True)], "fast": fast,
            "perturbation": "eps" if fast else None, "equilibria": equilibria or [], "feedback": [],
            "regions": []}


def failing_obligation(doc: Doc, verdict: str = "rejected") -> tuple[str, str]:
    """The first obligation of the first certificate that is not verified, as (name, detail); the
    certificate's verdict and that obligation's are ``verdict``."""
    c = _verify(doc).certificates[0]
    obs = {o.name: (o.verdict, o.detail) for o in c.obligations}
    bad = [(name, detail) for name, (v, detail) in obs.items() if v != "verified"]
    assert c.verdict == verdict and bad and obs[bad[0][0]][0] == verdict, obs
    return bad[0]


def obligation(doc: Doc, name: str) -> tuple[str, str]:
    """The verdict and detail of one obligation, and the certificate is not verified unless it is."""
    c = _verify(doc).certificates[0]
    o = next(o for o in c.obligations if o.name == name)
    assert o.verdict == "verified" or c.verdict != "verified"
    return o.verdict, o.detail


def kalman_system(name: str, dynamics: list[list[str]], states: list[str], inputs: list[str],
           parameters: list[list[str]] | None = None, equilibria: list[Doc] | None = None) -> Doc:
    return {"name": name, "parameters": parameters or [], "states": states, "inputs": inputs, "outputs": [],
            "dynamics": dynamics, "fast": [], "perturbation": None, "equilibria": equilibria or [],
            "feedback": [], "regions": []}


def kalman(a: list[list[Any]], b: list[list[Any]], rows: list[int], cols: list[int], n: int,
           equilibrium: str | None = None, null: list[list[str]] | None = None,
           quotient: list[list[str]] | None = None, modes: tuple[str, ...] = ()) -> Doc:
    obligations: list[Doc] = [
        {"name": "equilibrium", "method": "exact", "hint": {}},
        {"name": "linearization", "method": "exact", "hint": {}},
        {"name": "rank_lower_bound", "method": "exact", "hint": {"rows": rows, "cols": cols}}]
    if null is not None:
        obligations.append({"name": "rank_upper_bound", "method": "exact",
                            "hint": {"left_null_vectors": null}})
    if quotient is not None:
        obligations.append({"name": "uncontrollable_modes", "method": "exact",
                            "hint": {"quotient": quotient}})
    theorem = "Kalman rank condition" + (" for the linearization at an equilibrium" if equilibrium else "")
    return {"id": f"kalman@{equilibrium}" if equilibrium else "kalman", "kind": "kalman", "name": None,
            "theorem": {"name": theorem, "citation": "Kalman, Ho, Narendra 1963"},
            "instantiation": {"equilibrium": equilibrium, "A": a, "B": b},
            "claims": {"n": n, "rank": len(rows), "controllable": len(rows) == n,
                       "uncontrollable_modes": list(modes), "modes_complete": len(modes) == n - len(rows)},
            "obligations": obligations}


def kalman_document(sys: Doc, *certs: Doc) -> Doc:
    return {"format": "certify-certificate", "version": 2, "source": None, "system_hash": _system_hash(sys),
            "system": sys, "certificates": list(certs)}


KALMAN_ORIGIN = {"name": "origin", "state": [["q", "0"], ["v", "0"]], "input": [["u", "0"]]}


def double_integrator() -> Doc:
    sys = kalman_system("double_integrator", [["q", "v"], ["v", "u"]], ["q", "v"], ["u"],
                        equilibria=[KALMAN_ORIGIN])
    return kalman_document(sys, kalman([["0", "1"], ["0", "0"]], [["0"], ["1"]], [0, 1], [0, 1], 2))


def ex211() -> Doc:
    sys = kalman_system("ex211", [["x1", "x1 + u"], ["x2", "2*x2"]], ["x1", "x2"], ["u"])
    return kalman_document(sys, kalman([["1", "0"], ["0", "2"]], [["1"], ["0"]], [0], [0], 2,
                                       null=[["0", "1"]],
                                       quotient=[["2"]], modes=("2",)))


def kalman_pendulum() -> Doc:
    up = {"name": "up", "state": [["th", "pi"], ["w", "0"]], "input": [["u", "0"]]}
    sys = kalman_system("pendulum", [["th", "w"], ["w", "-(g/l)*sin(th) + u"]], ["th", "w"], ["u"],
                        [["g", "981/100"], ["l", "1"]], [up])
    return kalman_document(sys, kalman([["0", "1"], ["981/100", "0"]], [["0"], ["1"]], [0, 1], [0, 1], 2,
                                       "up"))


SQRT2 = ["1414213562/1000000000", "1414213563/1000000000"]


def irrational(k: str = "sqrt(2)", entry: Any = SQRT2) -> Doc:
    sys = kalman_system("irrational", [["q", "v"], ["v", "k*u"]], ["q", "v"], ["u"], [["k", k]])
    return kalman_document(sys, kalman([["0", "1"], ["0", "0"]], [["0"], [entry]], [0, 1], [0, 1], 2))


# ---------------------------------------------------------------- sliding modes (seed 002 §4)

def fast_text(path: str, bisections: int = 4) -> str:
    """The text of ``systems/PATH`` with ``bisections = N`` on its certificate line (a cover of 2ᴺ
    leaves instead of 2¹⁰: the same theorem, cheaper bounds)."""
    text = (SYSTEMS / path).read_text()
    out, count = re.subn(r"^(certificate sliding_mode with .*)$", rf"\1, bisections = {bisections}", text,
                         flags=re.M)
    assert count == 1
    return out


def generated(text: str, name: str) -> tuple[System, Generated]:
    """The system of ``text`` and its first certificate, generated by the sliding_mode generator."""
    from certify.dsl import parse
    from certify.generators import validate
    from certify.generators.sliding import generate

    system = parse(text, name)
    validate(system)
    return system, generate(system, system.certificates[0])


@functools.cache
def made(path: str, bisections: int = 4) -> tuple[System, Generated, Doc]:
    """The system of systems/PATH, its sliding_mode certificate generated on a cover of 2ᴺ leaves
    (:func:`fast_text`) and its document; cached, so that each is generated once per process."""
    system, g = generated(fast_text(path, bisections), path)
    return system, g, document(system, g.certificate)


def block_bounds(doc: Doc) -> dict[str, Fraction]:
    """The box bound bᵢ of each block state."""
    blocks = inst(doc)["exogenous"] + inst(doc)["iss"]
    return {x: q(b) for blk in blocks for x, b in zip(blk["states"], blk["bounds"], strict=True)}


def gain_margin(p: list[list[Fraction]], eta: Fraction, theta: float) -> float:
    """The least eigenvalue of (1 − η)I + Θ·M and of (1 − η)I − Θ·M, M = [[2p12, p22], [p22, 0]] (numpy)."""
    import numpy as np

    m = np.array([[2 * float(p[0][1]), float(p[1][1])], [float(p[1][1]), 0.0]])
    eye = np.eye(2) * float(1 - eta)
    return float(min(np.linalg.eigvalsh(eye + theta * m).min(), np.linalg.eigvalsh(eye - theta * m).min()))


def sta_model() -> tuple[list[sympy.Symbol], dict[str, sympy.Expr]]:
    """sta.sys written out again (L = H = G = 1, F = −2, α1 = 3, α2 = 2, μ = 1/5), and the quantities the
    constants bound, derived from docs/formats.md with sympy: Δ, R0, R1, Σ_e ∂_eΔ·f_e and ∂Δ/∂z1, ∂Δ/∂z2,
    ∂Δ/∂om, as functions of (z1, om, e1, e2, s, ζ2) with z2 = s − z1 − om."""
    import sympy

    z1, z2, om, e1, e2, s, zeta2 = sympy.symbols("z1 z2 om e1 e2 s zeta2", real=True)
    delta = e1 / 2 + sympy.sin(z1) / 5 + sympy.sin(z2) / 10
    rates = {z1: z2, om: z1 - 2 * om, e1: e2, e2: -e1}  # the states other than z_s = z2 and v
    a = {z1: 1, om: 1, e1: 0, e2: 0}  # s = z1 + z2 + om: a_z2 = 1
    r0 = sum((sympy.diff(delta, x) - sympy.diff(delta, z2) * a[x]) * f for x, f in rates.items())
    r1 = sympy.diff(delta, z2) * (-3 * sympy.sqrt(sympy.Abs(s)) * sympy.sign(s) + zeta2)
    out = {"delta": delta, "drift": r0, "loop": r1,
           "delta_t": sympy.diff(delta, e1) * e2 + sympy.diff(delta, e2) * (-e1),
           **{f"delta_z {x}": sympy.diff(delta, x) for x in (z1, z2, om)}}
    return [z1, om, e1, e2, s, zeta2], {k: v.subs(z2, s - z1 - om) for k, v in out.items()}


def vector_field(doc: Doc) -> dict[str, sympy.Expr]:
    """The closed loop of a document's embedded system, in sympy, parameters substituted."""
    import sympy

    functions = {"abs": sympy.Abs, "sign": sympy.sign, "sqrt": sympy.sqrt, "sin": sympy.sin}
    values: dict[sympy.Symbol, sympy.Expr] = {}
    for name, value in doc["system"]["parameters"]:
        values[sympy.Symbol(name)] = sympy.sympify(value.replace("^", "**"), locals=functions).subs(values)
    return {x: sympy.sympify(f.replace("^", "**"), locals=functions).subs(values)
            for x, f in doc["system"]["dynamics"]}


# ---------------------------------------------------------------- host (higher-order super-twisting)

#: docs/formats.md, ``host``: the claims, the eight constants.
CLAIMS = ["c", "Z1", "Z2", "Zm", "Zxi", "A", "d", "delta_star"]


def pair(z1: np.ndarray, z2: np.ndarray) -> dict[str, np.ndarray]:
    """I, V1, ∂1V1, ∂2V1 and u0 of host_r2.sys by hand (∂V1 = 0 where I = 0).

    kP = kI = 1: I = 3z1² + 3·sign(z1)|z1|^(4/3)·z2 + |z2|³, ∂1I = 6z1 + 4|z1|^(1/3)·z2,
    ∂2I = P = 3·sign(z1)|z1|^(4/3) + 3z2|z2|, V1 = I^(1/3), ∂iV1 = I^(−2/3)·∂iI/3, u0 = −3·sign(P)|P|^(1/4).
    """
    import numpy as np

    a1, s1 = np.abs(z1), np.sign(z1)
    inner = 3 * z1 ** 2 + 3 * s1 * a1 ** (4 / 3) * z2 + np.abs(z2) ** 3
    p = 3 * s1 * a1 ** (4 / 3) + 3 * z2 * np.abs(z2)
    scale = np.divide(1, 3 * inner ** (2 / 3), out=np.zeros_like(inner), where=inner > 0)
    return {"I": inner, "V1": inner ** (1 / 3), "g1": scale * (6 * z1 + 4 * a1 ** (1 / 3) * z2),
            "g2": scale * p, "u0": -3 * np.sign(p) * np.abs(p) ** 0.25}


# ---------------------------------------------------------------- reports: a kalman report, a DOM, PDF text

def kalman_report() -> dict[str, Any]:
    """The double integrator, controllable at the origin."""
    return {
        "system": {
            "name": "double_integrator", "title": "Double integrator", "source": "seed 000, Example 2.10",
            "file": "systems/double_integrator.sys", "hash": "sha256:" + "ab" * 32,
            "states": ["q", "v"], "inputs": ["u"],
            "parameters": [["g", "981/100"]],
            "equations": [["d/dt q", "v"], ["d/dt v", "u-g*q^2"]],
            "equilibria": [{"name": "origin", "state": [["q", "0"], ["v", "0"]], "input": [["u", "0"]]}],
        },
        "verdict": "verified",
        "certificates": [{
            "id": "kalman@origin", "kind": "kalman", "theorem": "Kalman rank condition",
            "citation": "R. E. Kalman, Y. C. Ho, K. S. Narendra (1963); seed 000, Theorem 2.5",
            "verdict": "verified",
            "instantiation": {"equilibrium": "origin", "A": [["0", "1"], ["0", "0"]], "B": [["0"], ["1"]]},
            "claims": {"n": 2, "rank": 2, "controllable": True, "uncontrollable_modes": []},
            "obligations": [
                {"name": "equilibrium", "method": "exact", "verdict": "verified", "detail": "f(x*, u*) = 0"},
                {"name": "linearization", "method": "exact", "verdict": "verified", "detail": "A, B match"},
                {"name": "rank_lower_bound", "method": "exact", "verdict": "verified",
                 "detail": "minor rows [0, 1] cols [0, 1] = -1"},
            ],
            "evidence": {"float_rank": 2, "singular_values": [1.0, 1.0], "condition_number": 1.0,
                         "warnings": []},
            "trusted": "The Kalman rank condition (theorem, cited).",
        }],
        "provenance": {
            "certify_version": "0.1.0", "python": "3.11.7",
            "dependencies": {"python-flint": "0.9.0", "sympy": "1.14.0"},
            "certificate_file": "proofs/double_integrator.cert.json",
            "certificate_hash": "sha256:" + "cd" * 32,
            "system_hash": "sha256:" + "ab" * 32,
        },
    }


class Node:
    """One element: tag, attributes, children (nodes and text)."""

    def __init__(self, tag: str, attrs: dict[str, str]) -> None:
        self.tag, self.attrs = tag, attrs
        self.children: list[Node | str] = []

    def classes(self) -> set[str]:
        return set(self.attrs.get("class", "").split())

    def text(self) -> str:
        return "".join(c if isinstance(c, str) else c.text() for c in self.children)

    def iter(self) -> Iterator[Node]:
        for c in self.children:
            if isinstance(c, Node):
                yield c
                yield from c.iter()

    def find_all(self, tag: str, cls: str | None = None, **attrs: str) -> list[Node]:
        return [n for n in self.iter() if n.tag == tag and (cls is None or cls in n.classes())
                and all(n.attrs.get(k.replace("_", "-")) == v for k, v in attrs.items())]

    def find(self, tag: str, cls: str | None = None, **attrs: str) -> Node:
        found = self.find_all(tag, cls, **attrs)
        assert found, f"no <{tag} class={cls} {attrs}>"
        return found[0]


class TreeBuilder(HTMLParser):
    VOID = {"meta", "br", "hr", "img", "input", "link", "wbr"}

    def __init__(self) -> None:
        super().__init__()
        self.root = Node("#root", {})
        self.stack = [self.root]

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        node = Node(tag, {k: v or "" for k, v in attrs})
        self.stack[-1].children.append(node)
        if tag not in self.VOID:
            self.stack.append(node)

    def handle_endtag(self, tag: str) -> None:
        assert self.stack[-1].tag == tag, f"</{tag}> closes <{self.stack[-1].tag}>"
        self.stack.pop()

    def handle_data(self, data: str) -> None:
        self.stack[-1].children.append(data)


def parse_html(html: str) -> Node:
    """The DOM of a page; every element closed."""
    builder = TreeBuilder()
    builder.feed(html)
    builder.close()
    assert builder.stack == [builder.root], "unclosed elements"
    return builder.root


def _search(pattern: bytes, data: bytes) -> re.Match[bytes]:
    match = re.search(pattern, data, re.S)
    assert match, pattern
    return match


def _stream(body: bytes) -> bytes:
    head, _, rest = body.partition(b"stream")
    rest = rest[2:] if rest.startswith(b"\r\n") else rest[1:]
    data = rest[: int(_search(rb"/Length (\d+)", head)[1])]
    return zlib.decompress(data) if b"/FlateDecode" in head else data


def _cmap(data: bytes) -> dict[bytes, str]:
    table: dict[bytes, str] = {}
    for block in re.findall(rb"beginbfchar(.*?)endbfchar", data, re.S):
        for src, dst in re.findall(rb"<([0-9A-Fa-f]+)>\s*<([0-9A-Fa-f]+)>", block):
            table[bytes.fromhex(src.decode())] = bytes.fromhex(dst.decode()).decode("utf-16-be")
    for block in re.findall(rb"beginbfrange(.*?)endbfrange", data, re.S):
        for lo, hi, dst in re.findall(rb"<([0-9A-Fa-f]+)>\s*<([0-9A-Fa-f]+)>\s*<([0-9A-Fa-f]+)>", block):
            width, start = len(lo) // 2, int(dst, 16)
            for i, code in enumerate(range(int(lo, 16), int(hi, 16) + 1)):
                table[code.to_bytes(width, "big")] = chr(start + i)
    return table


_ESCAPES = {b"n": b"\n", b"r": b"\r", b"t": b"\t", b"b": b"\b", b"f": b"\f"}


# A literal string may hold balanced unescaped parentheses (glyph ids 0x28, 0x29): two levels here.
_LEVEL0 = rb"(?:\\.|[^\\()])*"


_LEVEL1 = rb"(?:\\.|[^\\()]|\(" + _LEVEL0 + rb"\))*"


_LITERAL = rb"\((?:\\.|[^\\()]|\(" + _LEVEL1 + rb"\))*\)"


_CONTENT = re.compile(rb"/([^\s/\[\]()<>]+)\s+[\d.]+\s+Tf|" + _LITERAL + rb"|<[0-9A-Fa-f]*>|\bET\b", re.S)


def _literal(token: bytes) -> bytes:
    return re.sub(rb"\\([0-7]{1,3}|.)", lambda m: bytes([int(m[1], 8)]) if m[1][:1].isdigit()
                  else _ESCAPES.get(m[1], m[1]), token[1:-1], flags=re.S)


def pdf_text(pdf: bytes) -> str:
    """Text of a typst PDF: each page's content decoded through its fonts' ToUnicode maps.

    typst subsets fonts and writes glyph ids, so the text is only readable through the maps.
    """
    objects = {int(m[1]): m[2] for m in re.finditer(rb"(\d+) 0 obj(.*?)endobj", pdf, re.S)}
    out: list[str] = []
    for body in objects.values():
        if not re.search(rb"/Type\s*/Page\b", body):
            continue
        resources = objects[int(_search(rb"/Resources (\d+) 0 R", body)[1])]
        fonts: dict[bytes, dict[bytes, str]] = {}
        for name, ref in re.findall(rb"/(\w+) (\d+) 0 R", _search(rb"/Font\s*<<(.*?)>>", resources)[1]):
            to_unicode = re.search(rb"/ToUnicode (\d+) 0 R", objects[int(ref)])
            fonts[name] = _cmap(_stream(objects[int(to_unicode[1])])) if to_unicode else {}
        cmap: dict[bytes, str] = {}
        for ref in re.findall(rb"(\d+) 0 R", _search(rb"/Contents\s*(\[[^\]]*\]|\d+ 0 R)", body)[1]):
            for m in _CONTENT.finditer(_stream(objects[int(ref)])):
                token = m[0]
                if m[1]:
                    cmap = fonts.get(m[1], {})
                elif token == b"ET":
                    out.append("\n")
                else:
                    raw = _literal(token) if token[:1] == b"(" else bytes.fromhex(token[1:-1].decode())
                    if len(raw) % 2 or not cmap:
                        out.append(raw.decode("latin-1"))
                    else:
                        out.append("".join(cmap.get(raw[i:i + 2], "?") for i in range(0, len(raw), 2)))
    return "".join(out)


def page_streams(pdf: bytes) -> bytes:
    """Every page's content streams, decompressed and joined."""
    objects = {int(m[1]): m[2] for m in re.finditer(rb"(\d+) 0 obj(.*?)endobj", pdf, re.S)}
    out = []
    for body in objects.values():
        if re.search(rb"/Type\s*/Page\b", body):
            for ref in re.findall(rb"(\d+) 0 R", _search(rb"/Contents\s*(\[[^\]]*\]|\d+ 0 R)", body)[1]):
                out.append(_stream(objects[int(ref)]))
    return b"\n".join(out)


def squeeze(text: str) -> str:
    """``text`` without any whitespace: line breaks and run splits do not matter then."""
    return "".join(text.split())


VANDERPOL_GRAM = [
    ["2818783387/209715200000", "9907243/671088640", "0", "0", "0"],
    ["9907243/671088640", "27396291329/1677721600000", "0", "0", "0"],
    ["0", "0", "2693679/4194304", "2317893/8388608", "-52453123/100663296"],
    ["0", "0", "2317893/8388608", "12427517/100663296", "-7377111/33554432"],
    ["0", "0", "-52453123/100663296", "-7377111/33554432", "7162111/16777216"],
]


#: Two double integrators y'' = u with a model_following certificate at rest (11 lines): the head of the
#: track tests' systems, which add their references, tracks and geometry.
PLANAR_CHAINS = """system planar
state q1, v1, q2, v2
input u1, u2
der q1 = v1
der v1 = u1
der q2 = v2
der v2 = u2
output y = [q1, q2]
equilibrium rest: q1 = 0, v1 = 0, q2 = 0, v2 = 0, u1 = 0, u2 = 0
certificate model_following at rest with Q = [1, 1], R = 1, epsilon = 1/2, delta = 0, lipschitz = 1/100,
    initial_error = [1, 0]
"""
