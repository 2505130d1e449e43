"""Strict reading of certificate JSON; canonical JSON and the system hash."""

from __future__ import annotations

import hashlib
import json
from decimal import Decimal
from typing import Any

import pytest
from flint import fmpq

from certify.kernel import FormatError, canonical_json, read_system, system_hash
from certify.kernel.schema import integer, number, rational, reject_floats


def test_rationals() -> None:
    assert rational("-3/4", "x") == fmpq(-3, 4) and rational("981/100", "x") == fmpq(981, 100)
    assert rational("7", "x") == 7
    for bad in ["3/0", "1.5", "+1", " 1", "1/-2", "1e3", "", "0x10", "1\n"]:
        with pytest.raises(FormatError):
            rational(bad, "a.b[0]")
    message = r"^a\.b\[0\]: expected an exact rational string, found the float 0.5$"
    with pytest.raises(FormatError, match=message):
        rational(0.5, "a.b[0]")
    with pytest.raises(FormatError, match="found the integer 1"):
        rational(1, "x")


def test_intervals() -> None:
    assert number(["1", "3/2"], "x") == (fmpq(1), fmpq(3, 2))
    with pytest.raises(FormatError, match="lo 2 > hi 1"):
        number(["2", "1"], "x")
    with pytest.raises(FormatError, match="expected 2 elements"):
        number(["1"], "x")
    with pytest.raises(FormatError, match=r"x\[1\]"):
        number(["1", 2.0], "x")


def test_booleans_are_not_integers() -> None:
    assert integer(3, "n", 0, 10) == 3
    with pytest.raises(FormatError, match="found the boolean true"):
        integer(True, "n", 0, 10)
    with pytest.raises(FormatError, match="not in"):
        integer(11, "n", 0, 10)


def test_floats_anywhere_are_found_with_their_path() -> None:
    reject_floats({"a": [1, "x", {"b": None, "c": True}]})
    first = r"^a\[2\]\.c: expected an exact rational string, found the float 0.25$"
    with pytest.raises(FormatError, match=first):
        reject_floats({"a": [1, "x", {"b": None, "c": 0.25}], "z": 1.0})
    with pytest.raises(FormatError, match="found the float 1.50"):
        reject_floats(json.loads('{"a": 1.50}', parse_float=Decimal))
    with pytest.raises(FormatError, match="not a JSON value"):
        reject_floats({"a": (1, 2)})
    deep: list[object] = []
    for _ in range(70):
        deep = [deep]
    with pytest.raises(FormatError, match="nested deeper than 64"):
        reject_floats(deep)


def test_canonical_json_and_hash() -> None:
    obj = {"b": [1, "é"], "a": {"d": None, "c": True}}
    assert canonical_json(obj) == '{"a":{"c":true,"d":null},"b":[1,"\\u00e9"]}'
    digest = hashlib.sha256(canonical_json(obj).encode()).hexdigest()
    assert system_hash(obj) == "sha256:" + digest
    assert system_hash({**obj, "b": [2, "é"]}) != system_hash(obj)


def base() -> dict[str, Any]:
    return {"name": "s", "parameters": [["g", "981/100"], ["w", "sqrt(g)"]], "states": ["q", "v"],
            "inputs": ["u"], "outputs": [["y", "q"]], "dynamics": [["q", "v"], ["v", "-w^2*q + u"]],
            "fast": [], "perturbation": None,
            "equilibria": [{"name": "origin", "state": [["q", "0"], ["v", "0"]], "input": [["u", "0"]]}],
            "feedback": [["u", "-g*q - v"]], "regions": [{"name": "box", "bounds": [["q", "-1", "1"]]}]}


def test_read_system() -> None:
    s = read_system(base())
    assert s.states == ("q", "v") and [p[0] for p in s.parameters] == ["g", "w"] and "origin" in s.equilibria


@pytest.mark.parametrize("change, message", [
    (lambda s: s["parameters"].reverse(), "system.parameters[0][1]: unknown name 'g'"),
    (lambda s: s["parameters"].__setitem__(0, ["g", "g + 1"]), "unknown name 'g'"),
    (lambda s: s["dynamics"].reverse(), "system.dynamics: expected the names ['q', 'v'] in this order"),
    (lambda s: s["dynamics"][1].__setitem__(1, "z"), "system.dynamics[1][1]: unknown name 'z'"),
    (lambda s: s["dynamics"][1].__setitem__(1, "u +"), "system.dynamics[1][1]: unexpected end"),
    (lambda s: s["equilibria"][0]["state"][0].__setitem__(1, "v"), "unknown name 'v'"),
    (lambda s: s["inputs"].__setitem__(0, "q"), "'q' is declared twice"),
    (lambda s: s["states"].__setitem__(0, "sin"), "'sin' is not a valid name"),
    (lambda s: s["states"].__setitem__(0, "pi"), "'pi' is not a valid name"),
    (lambda s: s.update(states=[f"x{i}" for i in range(201)]), "more than 200 elements"),
    (lambda s: s.update(extra=1), "unknown key 'extra'"),
    (lambda s: s.pop("equilibria"), "missing key 'equilibria'"),
    (lambda s: s["equilibria"].append(dict(s["equilibria"][0])), "declared twice"),
])
def test_read_system_rejects(change: Any, message: str) -> None:
    s = base()
    change(s)
    with pytest.raises(FormatError) as e:
        read_system(s)
    assert message in str(e.value)
