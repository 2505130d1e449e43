"""Simulation double-check: evidence for a certified claim, never proof.

:func:`double_check` (:mod:`certify.simulate.campaign`) samples initial states where the certificate's
statement applies and tests what it says; :func:`scenario_plots` (:mod:`certify.simulate.scenarios`)
draws the system file's ``simulate`` scenarios; :func:`tracking_check` (:mod:`certify.simulate.tracking`)
integrates the plant under a model-following certificate's two loops. What a certificate claims and what
a campaign observed are the types of :mod:`certify.certified_sets`. Code is generated once per expression
(:mod:`~certify.simulate.codegen`) and integrated by :mod:`~certify.simulate.numeric`.
"""

from __future__ import annotations

import importlib
from typing import Any

#: The module of each function the package exports: imported on first use, so that a run (or a module
#: such as :mod:`certify.report.data`) that simulates nothing loads neither scipy nor matplotlib.
_MODULES = {"double_check": "campaign", "sample_set": "campaign", "scenario_plots": "scenarios",
            "tracking_check": "tracking"}


def __getattr__(name: str) -> Any:
    """``double_check`` and the others, from their module (imported now); submodules import as usual."""
    if name not in _MODULES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{_MODULES[name]}"), name)


__all__ = ["double_check", "sample_set", "scenario_plots", "tracking_check"]
