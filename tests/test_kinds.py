"""The generator side's table of kinds (certify/dsl/kinds.py) against what it describes: the docs, the
generators, the kernel, and its own ranges."""

from __future__ import annotations

import re

import pytest
import sympy
from helpers import ROOT

from certify.dsl.kinds import KINDS
from certify.dsl.ranges import Number
from certify.kernel.statements import THEOREMS


def _dsl_rows() -> dict[str, str]:
    """``kind → options cell`` of the kinds table in docs/dsl.md."""
    rows = {}
    for line in (ROOT / "docs" / "dsl.md").read_text().splitlines():
        m = re.match(r"\| `(\w+)` \|.*\| (.*) \|$", line)
        if m and m.group(1) in KINDS:
            rows[m.group(1)] = m.group(2)
    return rows


def test_every_kind_is_documented_with_every_option():
    rows = _dsl_rows()
    assert set(rows) == set(KINDS)
    for name, kind in KINDS.items():
        documented = set(re.findall(r"`(\w+)`", rows[name]))
        assert set(kind.options) <= documented, (name, set(kind.options) - documented)


@pytest.mark.parametrize("name", sorted(KINDS))
def test_every_kind_has_a_generator_and_kernel_words(name):
    import certify.generators as generators

    assert callable(generators.GENERATORS[name])
    assert THEOREMS[name], name  # the kernel states what a certificate of this kind proves


@pytest.mark.parametrize(("kind", "option"), [(k, o) for k, kind in KINDS.items() for o in kind.options])
def test_every_default_is_a_value_the_request_table_accepts(kind, option):
    spec = KINDS[kind].options[option]
    if spec.default is None:
        return
    if isinstance(spec.value, Number):
        value = sympy.Rational(spec.default.numerator, spec.default.denominator)
        assert spec.value.problem(value, f"option {option}", option) is None
    else:
        assert spec.value == "string" and isinstance(spec.default, str)
    assert not spec.required  # a required option has no default


def test_every_kind_says_what_is_trusted_and_what_was_checked():
    from certify.dsl.kinds import TRUSTED

    assert set(TRUSTED) == set(KINDS)
    assert all(trusted.endswith(".") and checked.endswith(".") for trusted, checked in TRUSTED.values())
