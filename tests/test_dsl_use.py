"""``use "PLANT.plant"``: a plant model shared by system files, read as if its lines were written in place.

The reference for "the same system" is independent of the ``use`` code: the same lines written out in
one file by hand, and, for the arm, the system files as they were before the model moved to a plant
(read from git at the commit before that change). Error positions are counted by hand.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
from pathlib import Path

import pytest
from helpers import ROOT, run_here

from certify import cli
from certify.dsl import load, parse
from certify.errors import InputError

#: The last commit with the arm model written out in systems/two_link_arm.sys and arm_pd_gravity.sys.
BEFORE_USE = "0483a505ab606a868c6bd297ee3e921dce34c336"

PLANT = """\
# a damped oscillator with an input
parameter k = 2
parameter c = 1/2
state x, v
input u
let spring = -k*x
der x = v
der v = spring - c*v + u
output p = [x, v]
"""
CONTROLLED = """\
system osc
use "plants/osc.plant"
parameter kd = 3
feedback u = -kd*v
equilibrium origin: x = 0, v = 0, u = 0
certificate lyapunov_lmi at origin
"""


def files(root: Path, texts: dict[str, str]) -> None:
    """Write ``texts`` (path relative to ``root``: content) under ``root``."""
    for name, text in texts.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")


def error(path: str) -> str:
    """The one-line error of loading ``path``."""
    with pytest.raises(InputError) as info:
        load(path)
    return str(info.value)


def test_use_gives_the_system_of_the_lines_written_in_place(tmp_path, monkeypatch):
    files(tmp_path, {"osc.sys": CONTROLLED, "plants/osc.plant": PLANT})
    monkeypatch.chdir(tmp_path)
    used = load("osc.sys")
    inline = parse(CONTROLLED.replace('use "plants/osc.plant"\n', PLANT), "osc.sys")
    assert used.canonical() == inline.canonical()
    assert used.f() == inline.f() and used.lets == inline.lets and used.feedback == inline.feedback
    assert [c.kind for c in used.certificates] == ["lyapunov_lmi"]
    assert used.plants == [("plants/osc.plant", PLANT)]
    assert used.parameters[0].loc.file == "plants/osc.plant" and used.parameters[0].loc.line == 2


def test_a_plant_uses_plants_relative_to_its_own_folder(tmp_path, monkeypatch):
    spring = "parameter k = 2\nstate x, v\n"
    damper = 'use "../common/spring.plant"\nparameter c = 1/2\ninput u\nder x = v\nder v = -k*x - c*v + u\n'
    files(tmp_path, {"sys/s.sys": 'system s\nuse "plants/damper.plant"\n',
                     "sys/plants/damper.plant": damper, "sys/common/spring.plant": spring})
    monkeypatch.chdir(tmp_path)
    system = load("sys/s.sys")
    by_hand = parse("system s\n" + spring + damper.split("\n", 1)[1], "sys/s.sys")
    assert system.canonical() == by_hand.canonical()
    assert [p for p, _ in system.plants] == ["sys/plants/damper.plant", "sys/common/spring.plant"]


def test_source_sha256_covers_the_system_file_then_its_plants(tmp_path, monkeypatch):
    files(tmp_path, {"osc.sys": CONTROLLED, "plants/osc.plant": PLANT,
                     "plain.sys": "system p\nstate x\nder x = -x\n"})
    monkeypatch.chdir(tmp_path)
    both = (tmp_path / "osc.sys").read_bytes() + (tmp_path / "plants/osc.plant").read_bytes()
    assert load("osc.sys").source_sha256() == "sha256:" + hashlib.sha256(both).hexdigest()
    plain = (tmp_path / "plain.sys").read_bytes()
    assert load("plain.sys").source_sha256() == "sha256:" + hashlib.sha256(plain).hexdigest()


ERRORS = [
    # (files, the file loaded, the whole error line)
    ({"s.sys": 'system s\nuse "plants/none.plant"\n'}, "s.sys",
     "s.sys:2:5: cannot use 'plants/none.plant': no such file"),
    ({"s.sys": 'system s\nuse "d.plant"\n', "d.plant/x": ""}, "s.sys",
     "s.sys:2:5: cannot use 'd.plant': is a folder, not a file"),
    ({"s.sys": 'system s\nuse "p/a.plant"\n', "p/a.plant": 'use "b.plant"\n', "p/b.plant": 'use "a.plant"\n'},
     "s.sys", "p/b.plant:1:5: plants used in a cycle: p/a.plant uses p/b.plant uses p/a.plant"),
    ({"s.sys": 'system s\nuse "a.plant"\n', "a.plant": 'state x\nuse "a.plant"\n'}, "s.sys",
     "a.plant:2:5: plants used in a cycle: a.plant uses a.plant"),
    ({"s.sys": 'system s\nuse "a.plant"\nuse "a.plant"\n', "a.plant": "state x\nder x = -x\n"}, "s.sys",
     "s.sys:3:5: 'a.plant' is already used in s.sys:2:5: a plant is used once"),
    ({"s.sys": 'system s\nuse "a.sys"\n'}, "s.sys",
     "s.sys:2:5: a plant file's name ends in '.plant': use \"a.sys\" names no plant file"),
    ({"s.sys": 'system s\nuse "p/arm.plant"\nstate x, q1\n', "p/arm.plant": "parameter m = 1\n\nstate q1\n"},
     "s.sys", "s.sys:3:10: duplicate name 'q1': already declared as a state in p/arm.plant:3:7"),
    ({"s.sys": 'system s\nlet q1 = 2\nuse "arm.plant"\n', "arm.plant": "parameter q1 = 1\n"}, "s.sys",
     "arm.plant:1:11: duplicate name 'q1': already declared as a let in s.sys:2:5"),
    ({"s.sys": 'system s\nuse "a.plant"\nder x = x\n', "a.plant": "state x\nder x = -x\n"}, "s.sys",
     "s.sys:3:5: duplicate 'der' for state 'x' (first in a.plant:2:5)"),
    ({"s.sys": 'system s\nuse "a.plant"\n', "a.plant": "state x\n\nder x = x**2\n"}, "s.sys",
     "a.plant:3:10: unexpected '**': use ^ for powers, as in x^2"),
    ({"s.sys": 'system s\nuse "a.plant"\n', "a.plant": "state x\nder x = -k*x\n"}, "s.sys",
     "a.plant:2:10: unknown name 'k'"),
    ({"s.sys": 'system s\nuse "a.plant"\n', "a.plant": "state x, y\nder x = -x\n"}, "s.sys",
     "a.plant:1:10: state 'y' has no 'der y = ...' equation"),
    ({"a.plant": "state x\nder x = -x\n"}, "a.plant",
     "a.plant:1:1: missing 'system NAME' line; a .plant file is not a system: 'use' it in one"),
    ({"s.sys": 'system s\ninclude "a.plant"\n'}, "s.sys",
     "s.sys:2:1: unknown statement 'include'; did you mean 'use'?"),
    ({"s.sys": "system s\nstate use\n"}, "s.sys",
     "s.sys:2:7: 'use' is a reserved word and cannot be used as a name"),
]


@pytest.mark.parametrize(("texts", "loaded", "line"), ERRORS, ids=[e[2].split(": ")[1][:40] for e in ERRORS])
def test_errors_name_the_file_line_and_column(tmp_path, monkeypatch, texts, loaded, line):
    files(tmp_path, texts)
    monkeypatch.chdir(tmp_path)
    assert error(loaded) == line


def test_an_invalid_byte_in_a_plant_is_at_its_position_in_the_plant(tmp_path, monkeypatch):
    files(tmp_path, {"s.sys": 'system s\nuse "a.plant"\n'})
    (tmp_path / "a.plant").write_bytes(b"state x\nder x = \xff\n")
    monkeypatch.chdir(tmp_path)
    assert error("s.sys") == "a.plant:2:9: not valid UTF-8 text"


FORBIDDEN = ["system t", 'title "t"', 'source "t"', "fast z", "perturbation eps", "newton [x]: x",
             "feedback u = -x", "equilibrium o: x = 0, u = 0", "region r: x in [-1, 1]", "certificate kalman",
             "simulate s: from x = 1 for 1"]


@pytest.mark.parametrize("statement", FORBIDDEN)
def test_a_plant_holds_only_the_model(tmp_path, monkeypatch, statement):
    files(tmp_path, {"s.sys": 'system s\nuse "a.plant"\n',
                     "a.plant": f"state x\ninput u\nder x = -x + u\n{statement}\n"})
    monkeypatch.chdir(tmp_path)
    keyword = statement.split()[0]
    assert error("s.sys") == (f"a.plant:4:1: a plant file cannot hold a '{keyword}' line (only parameter, "
                              "state, input, let, der, next, output, use, body, obstacle and limit): "
                              "write it in the system file that uses the plant")


def test_check_reports_a_missing_plant_in_one_line(tmp_path, capfd):
    files(tmp_path, {"s.sys": 'system s\n\nuse "plants/gone.plant"\n'})
    proc = run_here(capfd, "check", "s.sys", cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.strip() == "s.sys:3:5: cannot use 'plants/gone.plant': no such file"
    assert not (tmp_path / "proofs").exists()


def _before(path: str) -> str:
    """The text of ``path`` at :data:`BEFORE_USE` (skips without the repository's history)."""
    proc = subprocess.run(["git", "show", f"{BEFORE_USE}:{path}"], cwd=ROOT, capture_output=True, text=True)
    if proc.returncode != 0:
        pytest.skip(f"no git history here ({proc.stderr.strip()})")
    return proc.stdout


@pytest.mark.parametrize("name", ["two_link_arm", "arm_pd_gravity"])
def test_the_arm_systems_are_the_systems_they_were(name, monkeypatch):
    monkeypatch.chdir(ROOT)
    path = f"systems/{name}.sys"
    now = load(path)
    assert "systems/plants/two_link_arm.plant" in [p for p, _ in now.plants]
    before = parse(_before(path), path)
    canonical = now.canonical()
    canonical.pop("geometry", None)  # arm_pd_gravity has the work cell's geometry since, for its scenario
    assert canonical == before.canonical()
    lets = {k: v for k, v in now.lets.items() if k != "elbow" or "elbow" in before.lets}
    assert lets == before.lets and now.feedback == before.feedback
    for asked in (lambda s: [(c.kind, c.at, c.options, c.name) for c in s.certificates],
                  lambda s: [(c.name, c.initial, c.horizon, c.inputs, c.epsilon) for c in s.scenarios]):
        # all but the lines they are at (arm_pd_gravity's set-point sequence is added after its scenario)
        assert asked(now)[:len(asked(before))] == asked(before)


def test_checking_the_folders_of_make_demo_finds_no_plant(monkeypatch):
    monkeypatch.chdir(ROOT)
    folders = ["systems/", "systems/expected_failures/"]  # the folders `make demo` checks
    found = {str(p) for p in cli._system_files(folders)}
    assert found == {f + name for f in folders for name in os.listdir(f) if name.endswith(".sys")}
    assert list((ROOT / "systems" / "plants").glob("*.plant"))
    assert not any("plant" in p for p in found)
