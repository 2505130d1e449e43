"""Adversarial inputs (issue 17): each is bad input, refused fast, as one located line; and ``verify``
compares a certificate with its project's system file by default.

Every crafted file is real ``.sys`` text written to a temporary folder. The expected positions are
those of the offending token in that text (found here with ``str.index``), and the timings are measured
around ``certify check`` run in this process, so that they time certify's work rather than Python's
start-up (each input used to run for 30 s or more, or to end in a traceback).
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest
from helpers import ROOT, SYSTEMS, run_here, sha256_of_system

from certify.cli import main
from certify.dsl import parse
from certify.errors import InputError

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
def test_the_command_says_one_line_without_a_traceback(case: str, tmp_path: Path,
                                                       capfd: pytest.CaptureFixture[str]) -> None:
    text, *_ = INPUTS[case]
    (tmp_path / "bad.sys").write_text(text, encoding="utf-8")
    proc = run_here(capfd, "check", "bad.sys", cwd=tmp_path)
    assert proc.returncode == 2 and proc.stdout == ""
    assert len(proc.stderr.splitlines()) == 1 and proc.stderr.startswith("bad.sys:")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.sys"]


def test_samples_has_a_range(tmp_path: Path, capfd: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "ok.sys").write_text("system ok\nstate x\nder x = -x\n", encoding="utf-8")
    proc = run_here(capfd, "check", "ok.sys", "--samples", "1000000000", cwd=tmp_path)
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


# ------------------------------------------------------- B: verify compares with systems/NAME.sys


@pytest.fixture()
def project(tmp_path: Path) -> Path:
    """A project with the pendulum's system file and, in proofs/, its committed certificate (about that
    file) and a rehashed one about the pendulum's linearization under the pendulum's name."""
    (tmp_path / "systems").mkdir()
    (tmp_path / "proofs").mkdir()
    (tmp_path / "systems" / "pendulum.sys").write_text((SYSTEMS / "pendulum.sys").read_text())
    committed = (ROOT / "proofs" / "pendulum.cert.json").read_text()
    (tmp_path / "proofs" / "pendulum.cert.json").write_text(committed)
    doc = json.loads(committed)
    doc["system"]["dynamics"] = [["th", "w"], ["w", "-th - w"]]
    doc["system_hash"] = sha256_of_system(doc["system"])
    (tmp_path / "proofs" / "swapped.cert.json").write_text(json.dumps(doc))
    return tmp_path


def _hashes(project: Path) -> tuple[str, str]:
    """The hash of the swapped certificate's system and of the pendulum's own, by hashlib alone."""
    swapped = json.loads((project / "proofs" / "swapped.cert.json").read_text())
    own = json.loads((project / "proofs" / "pendulum.cert.json").read_text())
    return sha256_of_system(swapped["system"]), sha256_of_system(own["system"])


def test_a_rehashed_swap_is_rejected_by_default(project: Path, capfd: pytest.CaptureFixture[str]) -> None:
    swapped, own = _hashes(project)
    proc = run_here(capfd, "verify", "proofs/swapped.cert.json", cwd=project)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    line, = [x for x in proc.stderr.splitlines() if "rejected" in x]
    assert swapped in line and own in line and "systems/pendulum.sys" in line
    assert "system checked against systems/pendulum.sys" in proc.stdout


def test_the_certificate_s_own_project_is_found_from_elsewhere(project: Path, tmp_path_factory,
                                                               capfd: pytest.CaptureFixture[str]) -> None:
    elsewhere = tmp_path_factory.mktemp("elsewhere")  # no systems/ here: the proofs' sibling is used
    proc = run_here(capfd, "verify", str(project / "proofs" / "swapped.cert.json"), "--json", cwd=elsewhere)
    assert proc.returncode == 1
    system, = json.loads(proc.stdout)["systems"]
    assert system["verdict"] == "rejected" and "another system" in system["error"]
    assert str(project / "systems" / "pendulum.sys") in system["system_check"]


def test_no_system_check_accepts_with_a_note_and_loads_no_front_end(project: Path) -> None:
    code = ("import sys\nfrom certify.cli import main\n"
            "rc = main(['verify', 'proofs/swapped.cert.json', '--no-system-check'])\n"
            "loaded = [m for m in ('numpy', 'scipy', 'sympy', 'cvxpy') if m in sys.modules]\n"
            "sys.stderr.write('LOADED=' + ','.join(loaded) + '\\n')\nsys.exit(rc)\n")
    proc = subprocess.run([sys.executable, "-c", code], cwd=project, capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "system not compared with a system file" in proc.stdout
    assert "LOADED=\n" in proc.stderr


def test_without_a_system_file_the_kernel_alone_runs_and_says_so(project: Path, tmp_path_factory,
                                                                 capfd: pytest.CaptureFixture[str]) -> None:
    alone = tmp_path_factory.mktemp("alone")
    (alone / "pendulum.cert.json").write_text((project / "proofs" / "swapped.cert.json").read_text())
    proc = run_here(capfd, "verify", "pendulum.cert.json", cwd=alone)
    assert proc.returncode == 0
    assert "system not compared: no systems/pendulum.sys" in proc.stdout


def test_the_unmodified_certificate_is_bound_to_its_file(project: Path,
                                                         capfd: pytest.CaptureFixture[str]) -> None:
    proc = run_here(capfd, "verify", "proofs/pendulum.cert.json", cwd=project)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "system checked against systems/pendulum.sys" in proc.stdout


def test_system_and_no_system_check_exclude_each_other(project: Path,
                                                       capfd: pytest.CaptureFixture[str]) -> None:
    proc = run_here(capfd, "verify", "proofs/pendulum.cert.json", "--no-system-check", "--system",
                    "systems/pendulum.sys", cwd=project)
    assert proc.returncode == 2 and len(proc.stderr.splitlines()) == 1


def test_the_committed_proofs_verify_against_their_files(capfd: pytest.CaptureFixture[str]) -> None:
    proofs = sorted(str(p.relative_to(ROOT)) for p in (ROOT / "proofs").glob("*.cert.json"))
    proc = run_here(capfd, "verify", *proofs, "--json", cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    systems = json.loads(proc.stdout)["systems"]
    assert len(systems) == len(proofs)
    for system in systems:
        assert system["verdict"] == "verified"
        assert system["system_check"] == f"system checked against systems/{system['name']}.sys"
