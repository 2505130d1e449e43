"""Bad option values are bad input, for every kind and option of the request table (issue 18.7).

For each kind and each of its numeric options in :data:`certify.dsl.requests.NUMBERS`: a value above its
range, one below it, and values of the wrong type (a quoted string, a vector for a number or a number
for a vector, a state where a constant is needed, a fraction for a whole number, an odd number for an
even one); for every option of every kind in :data:`~certify.dsl.requests.OPTIONS`: the other type (a
quoted string for an expression, an expression for a string). Each must exit 2 with one line on stderr
at the option's value, ``file:line:col: option NAME ...``, print nothing on stdout and write nothing (not
even a folder). ``certify check`` runs in this process (``certify.cli.main``): the request table is read
before any solver loads, so each case takes a fraction of a second.

The ranges are read from the table, so a new option is tested as soon as it is in the table; what is
asserted (the exit code, the position found with ``str.index`` in the file's text, nothing written) does
not come from the table.
"""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import pytest

from certify.cli import main
from certify.dsl.kinds import KINDS
from certify.dsl.requests import NUMBERS, OPTIONS, REQUIRED, STRING_OPTIONS, Number

#: A closed loop with two states, a parameter, an equilibrium and a region: every kind about ẋ = f(x, u)
#: gets as far as its options on it.
ORDINARY = """system opt
parameter k = 1
state x1, x2
input u
der x1 = x2
der x2 = -x1 - x2 + u
feedback u = -k*x1
equilibrium origin: x1 = 0, x2 = 0, u = 0
region box: x1 in [-1, 1], x2 in [-1, 1]
"""
#: A singularly perturbed system without inputs, for the kinds about ẋ = f(x, z), ε·ż = g(x, z).
SINGULAR = """system opt
perturbation eps
state x
fast z
der x = z
der z = -z - x
equilibrium origin: x = 0, z = 0
region box: x in [-1, 1], z in [-1, 1]
"""
SINGULAR_KINDS = {"singular_perturbation", "singular_perturbation_lyapunov"}
#: Variables without dynamics, for the kinds about a polynomial (no equilibrium: no 'at').
POLYNOMIAL = """system opt
variable x1, x2
region box: x1 in [-1, 1], x2 in [-1, 1]
"""


def _text(q: Fraction) -> str:
    return str(q.numerator) if q.denominator == 1 else f"{q.numerator}/{q.denominator}"


def _inside(spec: Number) -> str:
    """A number inside the range: its high end when closed, else the middle."""
    return _text(spec.high if not spec.high_open else spec.low + (spec.high - spec.low) / 2)


def _required(kind: str, name: str) -> str:
    """A value of the required option ``name`` of its type (a number inside its range for a number)."""
    spec = NUMBERS.get(kind, {}).get(name)
    if spec is not None:
        return f"{name} = [{_inside(spec)}]" if spec.entries else f"{name} = {_inside(spec)}"
    return f'{name} = "box"' if name in STRING_OPTIONS else f"{name} = x1"


def _system(kind: str, option: str, value: str) -> tuple[str, str]:
    """The text of a system asking ``kind`` with ``option = value`` last (the required options before it,
    each of its type, a number inside its range: only their type and range are checked before the
    option's), and ``option = value`` as written."""
    others = [_required(kind, n) for n in sorted(REQUIRED.get(kind, frozenset()) - {option})]
    written = f"{option} = {value}"
    text = ORDINARY + f"certificate {kind} at origin with {', '.join([*others, written])}\n"
    if kind in SINGULAR_KINDS:
        body = text.removeprefix(ORDINARY).replace("x1", "x")
        return SINGULAR + body, written.replace("x1", "x")
    if KINDS[kind].about == "polynomial":
        return POLYNOMIAL + text.removeprefix(ORDINARY).replace(" at origin", ""), written
    return text, written


def _outside(spec: Number) -> list[str]:
    """Numbers just outside the range: at an open end or one past a closed one (two for an even number,
    which stays even), and half the floor inside an open end that has one."""
    past = Fraction(2 if spec.kind == "even" else 1)
    above = spec.high if spec.high_open else spec.high + past
    below = spec.floor / 2 if spec.floor is not None else spec.low if spec.low_open else spec.low - past
    return [f"[{_text(v)}, 1]" if spec.entries else _text(v) for v in (above, below)]


def _wrong_type(spec: Number) -> list[str]:
    """Values of another type than the option's: a quoted string, a vector for a number (a number for a
    vector), a state, a fraction for a whole number and an odd number for an even one."""
    inside = _inside(spec)
    values = [f'"{inside}"', inside if spec.entries else f"[{inside}, {inside}]", "x1"]
    if spec.kind in ("whole", "even"):
        values.append(_text(spec.low + Fraction(1, 2)))
    if spec.kind == "even":
        values.append(_text(spec.low + 1))
    return values


NUMERIC_CASES = [(kind, name, value) for kind, options in NUMBERS.items() for name, spec in options.items()
                 for value in [*_outside(spec), *_wrong_type(spec)]]
TYPE_CASES = [(kind, name, "x1" if name in STRING_OPTIONS else '"x1"') for kind, names in OPTIONS.items()
              for name in sorted(names)]


def _check_refused(kind: str, option: str, value: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
                   ) -> str:
    """Run ``certify check`` on the system; assert exit 2, one located line, nothing written; the line."""
    text, written = _system(kind, option, value)
    path = tmp_path / "opt.sys"
    path.write_text(text, encoding="utf-8")
    proofs, reports = tmp_path / "proofs", tmp_path / "reports"
    code = main(["check", str(path), "--proofs", str(proofs), "--reports", str(reports), "--samples", "0"])
    out, err = capsys.readouterr()
    offset = text.index(written) + len(option) + len(" = ")
    line = text.count("\n", 0, offset) + 1
    column = offset - (text.rfind("\n", 0, offset) + 1) + 1
    assert code == 2, err
    assert err.startswith(f"{path}:{line}:{column}: "), err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert out == "" and not proofs.exists() and not reports.exists()
    return err


def test_every_kind_with_options_is_covered() -> None:
    assert {kind for kind, *_ in NUMERIC_CASES} == set(NUMBERS)
    assert {(kind, name) for kind, name, _ in TYPE_CASES} == {(k, n) for k, ns in OPTIONS.items() for n in ns}


@pytest.mark.parametrize(("kind", "option", "value"), NUMERIC_CASES)
def test_a_number_outside_its_range_or_of_another_type_is_bad_input(kind, option, value, tmp_path, capsys):
    err = _check_refused(kind, option, value, tmp_path, capsys)
    assert f"option {option} must be " in err


@pytest.mark.parametrize(("kind", "option", "value"), TYPE_CASES)
def test_an_option_of_the_other_type_is_bad_input(kind, option, value, tmp_path, capsys):
    err = _check_refused(kind, option, value, tmp_path, capsys)
    assert f"option {option} must be " in err
    assert "quoted string" in err


def test_the_inside_values_pass_the_table() -> None:
    """The control: each number the cases above are built around is accepted, so the refusals are
    about the values and not about the systems they sit in."""
    from certify.dsl import parse
    from certify.dsl.requests import check_requests

    for kind, options in NUMBERS.items():
        for name, spec in options.items():
            inside = _inside(spec)
            text, _ = _system(kind, name, f"[{inside}, 1]" if spec.entries else inside)
            check_requests(parse(text, "opt.sys"))


def test_a_quoted_number_says_what_a_valid_value_is(tmp_path, capsys):
    err = _check_refused("lyapunov_lmi", "delta", '"big"', tmp_path, capsys)
    # the range in words, and no advice to write the unquoted word (delta = big is an unknown name)
    assert "10^-12 ≤ delta ≤ 1" in err and 'not the quoted string "big"' in err
    assert "write delta = big" not in err


def test_an_unknown_solver_is_bad_input(tmp_path, capsys):
    # it used to be a generator failure: exit 1, a proof written, "please report it"
    err = _check_refused("lyapunov_lmi", "solver", '"mosek"', tmp_path, capsys)
    assert '"clarabel"' in err and '"scs"' in err and '"mosek"' in err


def test_the_solvers_named_are_the_backends() -> None:
    from certify.dsl.requests import STRING_CHOICES
    from certify.solvers.backends import BACKENDS

    assert STRING_CHOICES["solver"] == BACKENDS
