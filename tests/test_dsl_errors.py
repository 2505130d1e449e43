"""Parse errors that teach: each common mistake gets its position and a hint of what to write.

The table pairs a mistake with the position a user's editor shows for the offending text (counted by
hand) and the advice the message must contain.
"""

from __future__ import annotations

import subprocess
import sys

import pytest
from helpers import ROOT

from certify.cli import main
from certify.dsl import load, parse
from certify.errors import InputError

H = "system s\nstate x, y\ninput u\n"
T = "der x = y\nder y = -x + u\n"

MISTAKES = [
    # (file text, line, column, what the message says)
    ("system s\nstates x, y\n" + T, 2, 1, "unknown statement 'states'; did you mean 'state'?"),
    ("system s\nState x\nder x = -x\n", 2, 1, "unknown statement 'State'; did you mean 'state'?"),
    (H + "dre x = y\nder y = u\n", 4, 1, "unknown statement 'dre'; did you mean 'der'?"),
    ("system s\nparamter a = 1\nstate x\nder x = -x\n", 2, 1, "did you mean 'parameter'?"),
    ("system s\nparam a = 1\nstate x\nder x = -x\n", 2, 1, "did you mean 'parameter'?"),
    (H + "x = y\nder y = u\n", 4, 1, "a statement starts with a keyword: 'der x = ...'"),
    (H + T + "certificate kalman att o\n", 6, 20, "unexpected 'att'; did you mean 'at'?"),
    (H + "der x = y**2\nder y = u\n", 4, 10, "unexpected '**': use ^ for powers"),
    (H + T + "equilibrium o: x == 0, y = 0, u = 0\n", 6, 18, "unexpected '==': write '=' once"),
    (H + "let k == 2\n" + T, 4, 7, "write '=' once"),
    (H + "der x = 2y\nder y = u\n", 4, 10, "unexpected 'y': write '*' for a product"),
    (H + "der x = (x + 1)(y)\nder y = u\n", 4, 16, "write '*' for a product"),
    (H + "der x = y;\nder y = u\n", 4, 10, "a statement ends at the end of its line (there is no ';')"),
    (H + "der x = \u2212y\nder y = u\n", 4, 9, "unexpected character '\u2212'; write '-'"),
    (H + "der x = y\u00b2\nder y = u\n", 4, 10, "write '^2'"),
    (H + "der x = \u03b8\nder y = u\n", 4, 9, "names are ASCII letters, digits and '_'"),
    ("system s\ntitle 'pendulum'\nstate x\nder x = -x\n", 2, 7, "strings are written in double quotes"),
    (H + "der x = yy\nder y = u\n", 4, 9, "unknown name 'yy'; did you mean 'y'?"),
    (H + "der x = Pi*y\nder y = u\n", 4, 9, "unknown name 'Pi'; did you mean 'pi'?"),
    # one keystroke from a short name: a substitution, a deletion, a swap (difflib's ratio misses them)
    ("system s\nparameter kp = 2\n" + H[9:] + "der x = y\nder y = -kq*x + u\n", 6, 10,
     "unknown name 'kq'; did you mean 'kp'?"),
    ("system s\nparameter kp = 2\n" + H[9:] + "der x = y\nder y = -k_p*x + u\n", 6, 10,
     "unknown name 'k_p'; did you mean 'kp'?"),
    ("system s\nstate x1, x2\nder x1 = x2\nder x2 = -xi\n", 4, 11, "unknown name 'xi'; did you mean 'x1'?"),
    # the names usable there first: in a parameter, the parameter ka rather than the state kb declared before
    ("system s\nstate kb\nparameter ka = 1\nparameter c = 2*kc\nder kb = -kb\n", 4, 17,
     "unknown name 'kc'; did you mean 'ka'?"),
    (H + "der x = e^y\nder y = u\n", 4, 9, "for Euler's number write exp(1)"),
    (H + "der x = sinn(y)\nder y = u\n", 4, 9, "unknown function 'sinn'; did you mean 'sin'?"),
    (H + "der x = ln(y)\nder y = u\n", 4, 9, "unknown function 'ln'; did you mean 'log'?"),
    (H + "der x = pow(y, 2)\nder y = u\n", 4, 9, "unknown function 'pow'; use ^ for powers"),
    (H + "der x = y\nder yy = u\n", 5, 5, "unknown state 'yy'; did you mean 'y'?"),
    (H + T + "feedback uu = -x\n", 6, 10, "unknown input 'uu'; did you mean 'u'?"),
    (H + T + "certificate kalmann\n", 6, 13, "unknown certificate kind 'kalmann'; did you mean 'kalman'?"),
    (H + T + "equilibrium origin: x = 0, y = 0, u = 0\ncertificate kalman at orgin\n", 7, 23,
     "unknown equilibrium 'orgin'; did you mean 'origin'?"),
    (H + "state as\n" + T, 4, 7, "'as' is a reserved word"),
]


@pytest.mark.parametrize(("text", "line", "column", "advice"), MISTAKES, ids=[m[3][:40] for m in MISTAKES])
def test_mistakes_get_a_position_and_advice(text, line, column, advice):
    with pytest.raises(InputError) as info:
        parse(text, "bad.sys")
    exc = info.value
    assert (exc.file, exc.line, exc.column) == ("bad.sys", line, column), str(exc)
    assert advice in exc.message, str(exc)
    assert "\n" not in str(exc)


def test_a_leading_byte_order_mark_is_accepted(tmp_path):
    system = parse("\ufeff" + H + T, "bom.sys")
    assert [s.name for s in system.states] == ["x", "y"]
    path = tmp_path / "bom.sys"
    path.write_bytes(b"\xef\xbb\xbf" + (H + "der x = y +\n").encode())
    with pytest.raises(InputError) as info:  # positions are those an editor shows (no BOM column)
        load(path)
    assert (info.value.line, info.value.column) == (4, 12)


def test_cli_prints_one_line_and_exits_2(tmp_path):
    path = tmp_path / "bad.sys"
    path.write_text(H + "der x = y**2\nder y = u\n", encoding="utf-8")
    proc = subprocess.run([sys.executable, "-m", "certify.cli", "check", str(path), "--proofs",
                           str(tmp_path / "p"), "--no-reports"], capture_output=True, text=True, cwd=ROOT,
                          timeout=120)
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert lines == [f"{path}:4:10: unexpected '**': use ^ for powers, as in x^2"], proc.stderr
    assert not (tmp_path / "p").exists()


def test_cli_main_exits_2_on_a_keyword_typo(tmp_path, capsys):
    path = tmp_path / "bad.sys"
    path.write_text("system s\nstates x, y\n" + T, encoding="utf-8")
    assert main(["check", str(path), "--proofs", str(tmp_path / "p"), "--no-reports"]) == 2
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert lines == [f"{path}:2:1: unknown statement 'states'; did you mean 'state'?"]
