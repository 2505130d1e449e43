"""The data the HTML and PDF reports are rendered from: built once per checked system."""

from __future__ import annotations

import hashlib
import platform
from datetime import UTC, datetime
from importlib import metadata
from typing import Any

from certify import __version__
from certify.document import serialize
from certify.dsl import System
from certify.results import CheckResult

#: What the reports say is trusted rather than checked, per certificate kind.
TRUSTED = {
    "kalman": "Trusted: the Kalman rank theorem (and, at an equilibrium, the linearization principle), "
              "as cited. Checked by the kernel: the equilibrium, the Jacobians, and the rank of the "
              "controllability matrix, exactly or with rigorous intervals.",
    "lyapunov_lmi": "Trusted: Lyapunov's theorem for linear systems (and, at an equilibrium of a "
                    "nonlinear system, the indirect method), as cited. Checked by the kernel: the "
                    "equilibrium, the Jacobian A, P ≻ 0 and −(AᵀP + PA + 2αP) ≻ 0 by exact LDLᵀ.",
    "sos_lyapunov": "Trusted: Lyapunov's direct method, as cited. Checked by the kernel: V(0) = 0, both "
                    "polynomial identities coefficient by coefficient, and both Gram matrices ⪰ 0 exactly.",
    "region_of_attraction": "Trusted: the sublevel-set estimate of the region of attraction, as cited. "
                            "Checked by the kernel: both SOS identities with the multiplier, and every "
                            "Gram matrix ⪰ 0, in exact rational arithmetic.",
    "lyapunov_identity": "Trusted: Lyapunov's direct method, as cited. Checked by the kernel: V as a "
                         "quadratic form with S ≻ 0, and V̇ = −wᵀDw as an exact identity (trigonometric "
                         "terms handled exactly).",
    "lasalle": "Trusted: LaSalle's invariance principle, as cited. Checked by the kernel: V as a quadratic "
               "form with S(x) ≻ 0 (rigorous intervals on a cover), V̇ = −wᵀDw ≤ 0 exactly, and the "
               "invariance identity on {V̇ = 0}.",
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


def report_data(system: System, result: CheckResult) -> dict[str, Any]:
    """The data the HTML and PDF reports are rendered from (see certify.report)."""
    canonical = result.document["system"]
    text = serialize(result.document)
    return {
        "system": {"name": system.name, "title": system.title, "source": system.source,
                   "file": system.file, "hash": result.document["system_hash"],
                   "states": canonical["states"], "inputs": canonical["inputs"],
                   "parameters": canonical["parameters"], "equations": canonical["dynamics"],
                   "equilibria": canonical["equilibria"]},
        "verdict": result.verdict,
        "certificates": [{**c.summary(), "citation": c.citation, "instantiation": c.instantiation,
                          "evidence": {k: v for k, v in c.evidence.items() if k != "simulation"},
                          "trusted": TRUSTED.get(c.kind, ""), "plots": c.plots,
                          "simulation": c.evidence.get("simulation", {})} for c in result.certificates],
        "provenance": {
            "certify_version": __version__, "python": platform.python_version(),
            "dependencies": _versions(), "certificate_file": f"proofs/{system.name}.cert.json",
            "certificate_hash": "sha256:" + hashlib.sha256(text.encode()).hexdigest(),
            "system_hash": result.document["system_hash"],
            "generated": datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
            "timings": {k: round(v, 4) for k, v in result.timings.items()},
        },
    }


