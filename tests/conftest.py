"""Fixtures several test modules share: certificates generated once per test session (the helpers that
build them are cached, in ``helpers.py``)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import pytest
from helpers import Doc, generated_document, made

if TYPE_CHECKING:  # the generators are imported by the fixtures that use them
    from certify.dsl import System
    from certify.generators.base import Generated

    Made = tuple[System, Generated, Doc]


@pytest.fixture(scope="session")
def smc_dynamic() -> Made:
    """systems/smc_dynamic.sys, its first-order sliding_mode certificate (16 leaves) and its document."""
    return made("smc_dynamic.sys")


@pytest.fixture(scope="session")
def sta() -> Made:
    """systems/sta.sys, its super-twisting sliding_mode certificate (16 leaves) and its document."""
    return made("sta.sys")


@pytest.fixture(scope="session")
def host_r1_perturbed() -> Made:
    """systems/host_r1_perturbed.sys and its super-twisting sliding_mode certificate; 7 cuts: tight enough
    for the gain scale μ = 1/2 (kP = kI = 2)."""
    return made("host_r1_perturbed.sys", 7)


@pytest.fixture(scope="session")
def host_r1() -> Doc:
    """The document of the host certificate of systems/host_r1.sys."""
    return generated_document("host_r1")


@pytest.fixture(scope="session")
def host_r2() -> Doc:
    """The document of the host certificate of systems/host_r2.sys."""
    return generated_document("host_r2")
