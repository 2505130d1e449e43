"""The data the HTML and PDF reports are rendered from: built once per checked system.

Reports are committed next to the proofs, so they hold nothing that changes from run to run on the
same inputs: no dates and no timings (those stay in ``CheckResult.timings``). The certificate
file's path is added by `certify.report.write_reports`, which knows where it was written.
"""

from __future__ import annotations

import hashlib
import itertools
import platform
from fractions import Fraction
from importlib import metadata
from typing import Any

import numpy as np
import sympy

from certify.document import serialize
from certify.dsl import System
from certify.dsl.kinds import TRUSTED, TRUSTED_DISCRETE
from certify.report.basin import annotate
from certify.report.source import statements
from certify.results import CertificateResult, CheckResult
from certify.version import __version__

#: Why a certificate of a kind without a certified set was not simulated.
NOT_SIMULATED = {
    "kalman": "a rank condition certifies no set of states to sample trajectories from",
    "observability": "a rank condition certifies no set of states to sample trajectories from",
    "relative_degree": "a relative degree is an identity between Lie derivatives: no set of states to "
                       "sample trajectories from",
    "linearizing_law": "the closed loop of a generated law (new inputs v and, after an extension, new "
                       "states) is not a system of the file: it is checked by its exact identities only; a "
                       "system whose own feedback is the law gets a campaign on eᵀPe",
    "feedback_linearizable": "feedback linearizability is a property of the open-loop vector fields: no set "
                             "of states to sample trajectories from",
    "host": "the claim is global finite-time convergence with a time bound 3·W(0)^(1/3)/d far beyond what a "
            "fixed-step campaign over the sphere can integrate here, and the rate of ξ is written with "
            "I^(e−1), undefined on z = 0; the system's own scenarios are simulated below",
}

DEPENDENCIES = ("python-flint", "sympy", "numpy", "scipy", "cvxpy", "clarabel", "scs", "lark", "Jinja2",
                "typst", "rich", "matplotlib")


def _versions() -> dict[str, str]:
    versions = {}
    for name in DEPENDENCIES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def _untimed(evidence: dict[str, Any]) -> dict[str, Any]:
    """``evidence`` without timings (``seconds``, ``..._seconds``): they differ from run to run."""
    return {k: v for k, v in evidence.items() if k != "seconds" and not k.endswith("_seconds")}


def _statements(system: System) -> list[dict[str, Any]]:
    """The ``der``, ``newton``, ``feedback``, ``output`` and ``let`` lines of the system file and its
    plants."""
    files = [(system.file, system.text), *system.plants]
    return [{"keyword": s.keyword, "names": list(s.names), "rhs": s.rhs, "text": s.text, "where": s.where}
            for file, text in files for s in statements(str(file), text)]


def _simulation(c: CertificateResult) -> dict[str, Any]:
    """The simulation evidence without its timings, or ``{"skipped": reason}``."""
    sim = c.evidence.get("simulation")
    if not sim:
        return {"skipped": NOT_SIMULATED.get(c.kind, "no simulation was run (no certified set, or "
                                                      "simulation turned off)")}
    return _untimed(sim)


def _value(expr: sympy.Expr, system: System) -> float:
    """A region bound or equilibrium coordinate as a float, parameters substituted (for plots)."""
    return float(expr.xreplace(system.parameter_values()))


def _rational(text: Any) -> float:
    """A certificate number ``"p/q"`` as a float (for plots only)."""
    return float(Fraction(str(text)))


def _cover_frames(system: System, c: CertificateResult) -> dict[str, Any]:
    """The box each cover of ``c`` covers, for the report's plot (docs/formats.md, *Covers*).

    Empty when the box cannot be told (an unknown region, a bound that is not a number).
    """
    try:
        return _frames(system, c)
    except (TypeError, ValueError, ZeroDivisionError, KeyError, IndexError, AttributeError,
            np.linalg.LinAlgError):
        return {}


def _frames(system: System, c: CertificateResult) -> dict[str, Any]:
    inst = c.instantiation
    names = [s.name for s in system.states]
    boxed = c.kind in ("interval_lyapunov", "singular_perturbation_lyapunov")
    if boxed and isinstance(inst.get("region"), str):
        region = system.regions.get(inst["region"])
        if region is None or not all(n in region.bounds for n in names):
            return {}
        box = [[_value(region.bounds[n][0], system), _value(region.bounds[n][1], system)] for n in names]
        frame: dict[str, Any] = {"names": names, "box": box}
        at = inst.get("equilibrium")
        if c.kind == "singular_perturbation_lyapunov":
            return {"cover": frame, "faces": _fast_faces(system, inst, box)}
        if at in system.equilibria and "P" in inst and "level" in inst:
            state = system.equilibria[at].state
            frame["ellipsoid"] = {"center": [_value(state[n], system) for n in names],
                                  "P": [[_rational(x) for x in row] for row in inst["P"]],
                                  "level": _rational(inst["level"])}
        return {"cover": frame}
    if c.kind in ("lyapunov_identity", "lasalle") and isinstance(inst.get("S_atoms"), list):
        atoms = [str(a) for a in inst["S_atoms"]]
        return {"S_cover": {"names": atoms, "box": [[-1.0, 1.0]] * len(atoms)}}
    if c.kind == "sliding_mode":
        return {"cover": _sliding_frame(names, inst)}
    if c.kind == "host" and isinstance(inst.get("chain"), list):
        return _host_frames([str(z) for z in inst["chain"]], str(inst.get("integral") or "xi"))
    return {}


def _sliding_frame(names: list[str], inst: dict[str, Any]) -> dict[str, Any]:
    """The box of a sliding-mode cover: every block state in state order, then s, then ζ2
    (docs/formats.md)."""
    bounds: dict[str, Any] = {}
    for block in [*(inst.get("exogenous") or []), *(inst.get("iss") or [])]:
        bounds.update(zip(block["states"], block["bounds"], strict=True))
    coords = [n for n in names if n in bounds]
    box = [[-_rational(bounds[n]), _rational(bounds[n])] for n in coords]
    box.append([-_rational(inst["level"]), _rational(inst["level"])])
    coords.append("s")
    if inst.get("law") == "super_twisting":
        box.append([-_rational(inst["zeta_bound"]), _rational(inst["zeta_bound"])])
        coords.append("ζ2")
    return {"names": coords, "box": box}


def _signs(sigma: tuple[int, ...], chain: list[str]) -> str:
    return ", ".join(f"{z} {'≥' if s > 0 else '≤'} 0" for z, s in zip(chain, sigma, strict=True))


def _host_frames(chain: list[str], xi: str) -> dict[str, Any]:
    """The faces the HOST covers cover, in the certificate's order (docs/formats.md, ``host``): each face
    |z_j| = 1 of the homogeneous unit sphere per orthant (the other t_k in [0, 1]), and for the (z, ξ)-sphere
    the same with ξ in [−1, 1], then ξ = ±1 per orthant (every t in [0, 1])."""
    r = len(chain)
    orthants = list(itertools.product((1, -1), repeat=r))
    t = [f"t({z})" for z in chain]
    z_faces, zxi_faces = [], []
    for j in range(r):
        for sigma in orthants:
            free = [t[k] for k in range(r) if k != j]
            label = f"|{chain[j]}| = 1; {_signs(sigma, chain)}"
            z_faces.append({"label": label, "names": free, "box": [[0.0, 1.0]] * len(free)})
            zxi_faces.append({"label": label, "names": [*free, xi],
                              "box": [[0.0, 1.0]] * len(free) + [[-1.0, 1.0]]})
    for sigma in orthants:
        for side in (1, -1):
            zxi_faces.append({"label": f"{xi} = {side}; {_signs(sigma, chain)}", "names": t,
                              "box": [[0.0, 1.0]] * r})
    note = (f"t(z) = |z|^(1/D) for the least common denominator D of the exponents of |z|; "
            f"the orthant fixes the signs of {', '.join(chain)}")
    sphere = "One cover per face of the homogeneous unit sphere of"
    return {"z_covers": {"family": z_faces, "what": f"{sphere} z, per orthant; {note}."},
            "zxi_covers": {"family": zxi_faces, "what": f"{sphere} (z, {xi}), per orthant; {note}."}}


def _fast_faces(system: System, inst: dict[str, Any], box: list[list[float]]) -> dict[str, Any]:
    """The faces of the box around {ν ≤ c} where a fast state is at a bound, in the certificate's order:
    slow states over E = {(1 − d)·V ≤ c}, x*_i ± √(c·(P⁻¹)ᵢᵢ/(1 − d)), fast ones over the region."""
    names = [s.name for s in system.states]
    fast = [k for k, s in enumerate(system.states) if s in system.fast]
    slow = [k for k in range(len(names)) if k not in fast]
    at = system.equilibria.get(str(inst.get("equilibrium")))
    level_box = [list(b) for b in box]
    if at is not None:
        p = np.array([[_rational(x) for x in row] for row in inst["P"]], dtype=float)
        scale = _rational(inst["level"]) / (1 - _rational(inst["weight"]))
        pinv = np.linalg.inv(p)
        for i, k in enumerate(slow):
            centre, half = _value(at.state[names[k]], system), float(np.sqrt(scale * pinv[i, i]))
            level_box[k] = [centre - half, centre + half]
    faces = []
    for k in fast:
        for end, word in ((0, "lower"), (1, "upper")):
            face = [list(b) for b in level_box]
            face[k] = [box[k][end], box[k][end]]
            faces.append({"label": f"{names[k]} at its {word} bound {box[k][end]:.4g}", "names": names,
                          "box": face})
    return {"family": faces, "what": "One cover per face where a fast state is at a bound of the region; the "
                                     "slow states range over {(1 − d)·V ≤ c}, the other fast states over the "
                                     "region."}


def _plots(c: CertificateResult) -> list[dict[str, str]]:
    """The certificate's plots: for ``singular_perturbation_lyapunov`` first ε*(α2) = α1α2/(α1γ + β1β2)
    over 0 < α2 ≤ the certified α2 (every smaller α2 satisfies the boundary-layer condition too), then the
    simulation's."""
    if c.kind != "singular_perturbation_lyapunov" or c.verdict != "verified":
        return c.plots
    from certify.simulate.plots import bound_plot  # matplotlib: only for this plot

    k = {key: _rational(c.claims[key]) for key in ("alpha1", "alpha2", "beta1", "beta2", "gamma")}
    alpha2 = np.linspace(0.0, k["alpha2"], 101)
    eps = k["alpha1"] * alpha2 / (k["alpha1"] * k["gamma"] + k["beta1"] * k["beta2"])
    curve = bound_plot("ε* as a function of α2 (the other constants as certified); the dot is the "
                       "certificate's α2", "α2", "ε*(α2)", alpha2, eps,
                       (k["alpha2"], float(eps[-1])), f"certified: ε* = {float(eps[-1]):.6g}")
    return [curve, *c.plots]


def _equations(canonical: dict[str, Any]) -> list[list[str]]:
    """``[left-hand side, right-hand side]`` per state: ``d/dt x``, or ``eps·d/dt z`` for a fast state, or
    ``next x`` (x⁺) on a discrete-time system."""
    fast, eps = set(canonical["fast"]), canonical["perturbation"]
    plain = "next" if canonical.get("time") == "discrete" else "d/dt"
    return [[f"{eps}·d/dt {x}" if x in fast else f"{plain} {x}", rhs] for x, rhs in canonical["dynamics"]]


def system_data(system: System, canonical: dict[str, Any], system_hash: str = "") -> dict[str, Any]:
    """The report's ``system`` part: the canonical system (what the kernel checks) beside the lines of the
    file it came from (``statements``: its ``der``, ``newton``, ``feedback``, ``output`` and ``let``
    lines)."""
    return {"name": system.name, "title": system.title, "source": system.source,
            "file": system.file, "hash": system_hash,
            "states": canonical["states"], "inputs": canonical["inputs"],
            "parameters": canonical["parameters"], "equations": _equations(canonical),
            "perturbation": canonical["perturbation"], "feedback": canonical["feedback"],
            "statements": _statements(system), "equilibria": canonical["equilibria"]}


def report_data(system: System, result: CheckResult) -> dict[str, Any]:
    """The data the HTML and PDF reports are rendered from (see certify.report)."""
    canonical = result.document["system"]
    text = serialize(result.document)
    trusted = TRUSTED_DISCRETE if system.discrete else TRUSTED
    areas, basin_plots = annotate(system, result.certificates)
    return {
        "system": system_data(system, canonical, result.document["system_hash"]),
        "verdict": result.verdict,
        "headline": result.summary().get("headline", ""),
        "certificates": [{**c.summary(), "citation": c.citation, "instantiation": c.instantiation,
                          "evidence": {**_untimed({k: v for k, v in c.evidence.items() if k != "simulation"}),
                                       **areas.get(c.id, {})},
                          "trusted": trusted.get(c.kind, ("", ""))[0],
                          "checked": trusted.get(c.kind, ("", ""))[1],
                          "cover_frames": _cover_frames(system, c),
                          "plots": basin_plots.get(c.id, []) + _plots(c),
                          "simulation": _simulation(c)} for c in result.certificates],
        "provenance": {
            "certify_version": __version__,
            "python": ".".join(platform.python_version_tuple()[:2]),
            "dependencies": _versions(),
            "certificate_hash": "sha256:" + hashlib.sha256(text.encode()).hexdigest(),
            "system_hash": result.document["system_hash"],
        },
    }
