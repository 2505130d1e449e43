"""Simulation double-check: evidence for a certified claim, never proof.

:func:`double_check` (:mod:`certify.simulate.campaign`) samples initial states where the certificate's
statement applies and tests what it says; :func:`scenario_plots` (:mod:`certify.simulate.scenarios`)
draws the system file's ``simulate`` scenarios; :func:`tracking_check` (:mod:`certify.simulate.tracking`)
integrates the plant under a model-following certificate's two loops. What a certificate claims and what
a campaign observed are the types of :mod:`certify.certified_sets`. Code is generated once per expression
(:mod:`~certify.simulate.codegen`) and integrated by :mod:`~certify.simulate.numeric`.
"""

from __future__ import annotations

from certify.simulate.campaign import double_check, sample_set
from certify.simulate.scenarios import scenario_plots
from certify.simulate.tracking import tracking_check

__all__ = ["double_check", "sample_set", "scenario_plots", "tracking_check"]
