"""Adversarial inputs (issue 17): each is bad input, refused fast, as one located line; and ``verify``
compares a certificate with its project's system file by default.

Every crafted file is real ``.sys`` text written to a temporary folder. The expected positions are
those of the offending token in that text (found here with ``str.index``), and the timings are measured
around ``certify check`` run in this process, so that they time certify's work rather than Python's
start-up (each input used to run for 30 s or more, or to end in a traceback).
"""

from __future__ import annotations

import re
import time
from pathlib import Path

import pytest
from test_cli import ROOT, run

from certify.cli import main
from certify.dsl import parse
from certify.errors import InputError

SYSTEMS = ROOT / "systems"
#: The issue's demand: refused in under 2 s.
LIMIT = 2.0


def _with_option(name: str, kind: str, option: str) -> str:
    """``systems/NAME.sys`` with ``, OPTION`` at the end of its (one-line) ``certificate KIND`` request."""
    text = (SYSTEMS / name).read_text(encoding="utf-8")
    changed, count = re.subn(rf"^(certificate {kind}\b.*)$", rf"\1, {option}", text, count=1,
                             flags=re.MULTILINE)
    assert count == 1
    return changed


def _replaced(name: str, old: str, new: str) -> str:
    text = (SYSTEMS / name).read_text(encoding="utf-8")
    assert text.count(old) == 1
    return text.replace(old, new)


def _nested_lets(levels: int) -> str:
    return "system nest\nstate x, y\nder x = -x\nder y = -y\nlet f0 = x + y\n" + "".join(
        f"let f{i + 1} = f{i}*f{i} with x = f{i}, y = f{i}\n" for i in range(levels))


def _position(text: str, token: str, after: str = "") -> tuple[int, int]:
    """1-based line and column of the first ``token`` after the first ``after`` in ``text``."""
    start = text.index(after) if after else 0
    offset = text.index(token, start)
    line = text.count("\n", 0, offset) + 1
    return line, offset - (text.rfind("\n", 0, offset) + 1) + 1


LONG = "a" * 300
INPUTS = {
    # A.1: a name that cannot name a file (OSError "File name too long" when proofs/NAME.cert.json is written)
    "long_name": (f"system {LONG}\nstate x\nder x = -x\nequilibrium o: x = 0\n"
                  "certificate lyapunov_lmi at o\n", LONG, "", "at most 64 characters"),
    # A.2: six nested substitutions (sympy's xreplace ran for over 40 s); refused at the let whose written
    # form first passes 100 000 nodes: f_k has L_k leaves, L_0 = 2 and L_(k+1) = 2·L_k² (8, 128, 32 768,
    # 2^31), so at f4 = f3*f3 with ...
    "nested_lets": (_nested_lets(6), "f3*f3", "", "too large"),
    # the same growth through exponents, which the written size does not see: 2^(2·200^k) coefficients
    "nested_powers": (_nested_lets(6).replace("let f0 = x + y", "let f0 = (2*x + 2*y)^100"), "f0*f0", "",
                      "too large to compute exactly"),
    "huge_power": ("system p\nstate x\nder x = -(2*x)^(10^9)\n", "^(10^9)", "", "power too large"),
    "huge_parameter_power": ("system p\nparameter n = 10^9\nstate x\nder x = -(2*x)^n\n", "^n", "",
                             "power too large"),
    # A.3: a perturbation whose stiff integration never ends; a horizon of 10^5 periods of an oscillator
    "tiny_eps": (_replaced("implicit_scalar.sys", "for 10 with eps = 1/10\n", "for 10 with eps = 10^-300\n"),
                 "eps = 10^-300", "", "10^-12 ≤ eps ≤ 1000"),
    "long_horizon": ("system osc\nstate x, y\nder x = y\nder y = -x\n"
                     "simulate s: from x = 1, y = 0 for 10^5\n", "10^5", "", "0 < T ≤ 1000"),
    # A.4: a cover cut 100 000 times (RecursionError, shown as a warning), a negative count, error = 0
    "host_bisections": (_with_option("host_r1.sys", "host", "bisections = 100000"), "100000", "",
                        "0 ≤ bisections ≤ 16"),
    "sliding_bisections": (_with_option("host_r1.sys", "sliding_mode", "bisections = 100000"), "100000", "",
                           "0 ≤ bisections ≤ 16"),
    "negative_bisections": (_with_option("host_r1.sys", "host", "bisections = -3"), "-3", "", "not -3"),
    "interval_bisections": (_with_option("pendulum.sys", "interval_lyapunov", "bisections = 0"), "0",
                            "bisections = ", "1 ≤ bisections ≤ 40"),
    "error_zero": (_with_option("implicit_scalar.sys", "singular_perturbation_lyapunov", "error = 0"), "0",
                   "error = ", "∂q/∂z is singular everywhere"),
    "sos_degree": ("system c\nstate x\nder x = -x^3 - x\nequilibrium o: x = 0\n"
                   "certificate sos_lyapunov at o with degree = 3\n", "3", "degree = ", "even whole number"),
    "lmi_delta": ("system l\nstate x\nder x = -x\nequilibrium o: x = 0\n"
                  "certificate lyapunov_lmi at o with delta = 10^-300\n", "10^-300", "",
                  "10^-12 ≤ delta ≤ 1"),
}


@pytest.mark.parametrize("case", INPUTS)
def test_refused_fast_as_one_located_line(case: str, tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    text, token, after, words = INPUTS[case]
    path = tmp_path / "bad.sys"
    path.write_text(text, encoding="utf-8")
    proofs, reports = tmp_path / "proofs", tmp_path / "reports"
    start = time.monotonic()
    code = main(["check", str(path), "--proofs", str(proofs), "--reports", str(reports), "--samples", "0"])
    elapsed = time.monotonic() - start
    out, err = capsys.readouterr()
    assert code == 2, err
    line, column = _position(text, token, after)
    assert err.startswith(f"{path}:{line}:{column}: "), err
    assert words in err and err.count("\n") == 1 and "Traceback" not in err
    assert out == "" and not proofs.exists() and not reports.exists()  # nothing written, not even a folder
    assert elapsed < LIMIT, f"{elapsed:.2f} s"


@pytest.mark.parametrize("case", ["long_name", "host_bisections", "tiny_eps"])
def test_the_command_says_one_line_without_a_traceback(case: str, tmp_path: Path) -> None:
    text, *_ = INPUTS[case]
    (tmp_path / "bad.sys").write_text(text, encoding="utf-8")
    proc = run("check", "bad.sys", cwd=tmp_path)
    assert proc.returncode == 2 and proc.stdout == ""
    assert len(proc.stderr.splitlines()) == 1 and proc.stderr.startswith("bad.sys:")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.sys"]


def test_samples_has_a_range(tmp_path: Path) -> None:
    (tmp_path / "ok.sys").write_text("system ok\nstate x\nder x = -x\n", encoding="utf-8")
    proc = run("check", "ok.sys", "--samples", "1000000000", cwd=tmp_path)
    assert proc.returncode == 2 and len(proc.stderr.splitlines()) == 1
    assert "must be from 0 to 10000" in proc.stderr and "Traceback" not in proc.stderr


def test_the_limits_are_inclusive() -> None:
    # a 64-character name, a horizon of 1000, eps = 10^-12, 16 cuts: all accepted
    name = "b" * 64
    assert parse(f"system {name}\nstate x\nder x = -x\n", "ok.sys").name == name
    text = _replaced("implicit_scalar.sys", "for 10 with eps = 1/10\n", "for 1000 with eps = 10^-12\n")
    assert parse(text, "ok.sys").scenarios[0].horizon == 1000
    from certify.generators import validate

    validate(parse(_with_option("host_r1.sys", "host", "bisections = 16"), "ok.sys"))


def test_an_option_of_parameters_is_checked_at_their_values() -> None:
    from certify.generators import validate

    text = _with_option("host_r1.sys", "host", "bisections = k")
    text = text.replace("\ncertificate host", "\nparameter k = 17\ncertificate host", 1)
    with pytest.raises(InputError, match=r"0 ≤ bisections ≤ 16 \(.*\), not 17"):
        validate(parse(text, "s.sys"))
