"""``certify verify``: a certificate bound to its system file, shown safely on any terminal."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from helpers import ROOT, run, run_here, sha256_of_system

from certify.cli import printable


@pytest.fixture(scope="module")
def proofs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Fresh certificates of the pendulum and of the uncontrollable pair, from the current front end."""
    out = tmp_path_factory.mktemp("proofs")
    proc = run("check", "systems/pendulum.sys", "systems/uncontrollable.sys", "--no-reports",
               "--samples", "0", "--proofs", str(out), cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    return out


def _write(doc: dict, path: Path) -> str:
    path.write_text(json.dumps(doc))
    return str(path)


@pytest.fixture(scope="module")
def swapped(proofs: Path) -> tuple[str, dict, dict]:
    """The pendulum's certificate with its plant replaced by the linearization, renamed not, rehashed.

    θ'' + θ' + θ = 0 has the pendulum's Jacobian at the bottom, so the LMI and the cover's Jacobian
    test still pass; only the binding to systems/pendulum.sys can tell the two apart.
    """
    original = json.loads((proofs / "pendulum.cert.json").read_text())
    doc = json.loads((proofs / "pendulum.cert.json").read_text())
    doc["system"]["dynamics"] = [["th", "w"], ["w", "-th - w"]]
    doc["system_hash"] = sha256_of_system(doc["system"])
    return _write(doc, proofs.parent / "swapped.cert.json"), original, doc


def test_swap_is_visible_without_system(swapped, capfd):
    path, _, doc = swapped
    proc = run_here(capfd, "verify", path, "--no-system-check", cwd=ROOT)
    assert "Traceback" not in proc.stderr and proc.returncode == 0
    assert "system not compared with a system file" in proc.stdout
    assert doc["system_hash"] in proc.stdout
    assert "der w = -th - w" in proc.stdout


def test_swap_rejected_by_default_against_systems_of_the_current_folder(swapped, capfd):
    path, original, doc = swapped  # systems/pendulum.sys of ROOT, without --system
    proc = run_here(capfd, "verify", path, cwd=ROOT)
    assert proc.returncode == 1
    line, = [x for x in proc.stderr.splitlines() if "rejected" in x]
    assert doc["system_hash"] in line and sha256_of_system(original["system"]) in line
    assert "system checked against systems/pendulum.sys" in proc.stdout


def test_swap_rejected_against_the_source_file(swapped, capfd):
    path, original, doc = swapped
    proc = run_here(capfd, "verify", path, "--system", "systems/pendulum.sys", cwd=ROOT)
    assert proc.returncode == 1
    line, = [x for x in proc.stderr.splitlines() if "rejected" in x]
    assert doc["system_hash"] in line and sha256_of_system(original["system"]) in line
    assert "dynamics (w)" in line  # the one part that differs, by state


def test_swap_rejected_in_json(swapped, capfd):
    path, _, _ = swapped
    proc = run_here(capfd, "verify", path, "--system", "systems/pendulum.sys", "--json", cwd=ROOT)
    assert proc.returncode == 1
    system, = json.loads(proc.stdout)["systems"]
    assert system["verdict"] == "rejected" and "another system" in system["error"]
    assert {c["verdict"] for c in system["certificates"]} == {"rejected"}
    assert all(not c["headline"].startswith("proved") for c in system["certificates"])


def test_unmodified_certificates_bound_to_their_files(proofs, capfd):
    certs = [str(proofs / "pendulum.cert.json"), str(proofs / "uncontrollable.cert.json")]
    proc = run_here(capfd, "verify", *certs, "--system", "systems/pendulum.sys", "--system",
                    "systems/uncontrollable.sys", cwd=ROOT)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "rejected" not in proc.stdout + proc.stderr


def test_certificate_of_another_system_rejected(proofs, capfd):
    proc = run_here(capfd, "verify", str(proofs / "pendulum.cert.json"), "--system",
                    "systems/uncontrollable.sys", cwd=ROOT)
    assert proc.returncode == 1
    assert "name" in proc.stderr and "dynamics" in proc.stderr


def test_no_system_file_of_that_name(proofs, capfd):
    proc = run_here(capfd, "verify", str(proofs / "pendulum.cert.json"), "--system",
                    "systems/uncontrollable.sys", "--system", "systems/double_integrator.sys", cwd=ROOT)
    assert proc.returncode == 1
    assert "no --system file declares the system 'pendulum'" in proc.stderr


def test_bad_system_files_are_bad_input(proofs, tmp_path, capfd):
    cert = str(proofs / "pendulum.cert.json")
    proc = run_here(capfd, "verify", cert, "--system", "systems/pendulum.sys", "--system",
                    "systems/pendulum.sys", cwd=ROOT)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1
    (tmp_path / "bad.sys").write_text("system s\nstate x\nder x = y\n")
    proc = run_here(capfd, "verify", cert, "--system", str(tmp_path / "bad.sys"), cwd=ROOT)
    assert proc.returncode == 2 and proc.stderr.strip().startswith(f"{tmp_path / 'bad.sys'}:3:")


def test_json_has_statement_and_headline(proofs, capfd):
    proc = run_here(capfd, "verify", str(proofs / "uncontrollable.cert.json"), "--json", cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    system, = json.loads(proc.stdout)["systems"]
    cert, = system["certificates"]
    # Hand derivation: A = diag(1, 2), B = e1, so C = [[1, 1], [0, 0]] has rank 1 < 2.
    assert "not controllable" in cert["statement"]
    assert cert["headline"] == f"proved: {cert['statement']}"
    assert "not controllable" in system["headline"]


def test_help_describes_cert(capfd):
    proc = run_here(capfd, "verify", "--help", cwd=ROOT)
    assert proc.returncode == 0
    assert "CERT" in proc.stdout and "certificate file" in proc.stdout and "--system" in proc.stdout
    assert "Exit codes" in proc.stdout


# Terminal safety: a certificate is data from anyone; what it contains must not drive the terminal.

@pytest.mark.parametrize(("text", "shown"), [
    ("evil\u202eoops", "evil\\u202eoops"),        # RIGHT-TO-LEFT OVERRIDE
    ("a\u2066b\u2069", "a\\u2066b\\u2069"),      # isolates
    ("\u200e\u200f", "\\u200e\\u200f"),            # marks
    ("x\ud800", "x\\ud800"),                       # lone surrogate
    ("\x1b[31mred", "\\x1b[31mred"),               # ANSI escape (C0)
    ("\x9b31m", "\\x9b31m"),                       # CSI (C1)
    ("two\nlines", "two\\nlines"),
    ("λ = 2, V ≤ 2.304, AᵀP", "λ = 2, V ≤ 2.304, AᵀP"),  # ordinary text stays as it is
])
def test_printable(text, shown):
    assert printable(text) == shown


EVIL = "evil\u202eoops\ud800"


@pytest.fixture(scope="module")
def evil(proofs: Path) -> tuple[str, str]:
    """Two tampered certificates: a system named EVIL (rehashed), and a certificate id EVIL."""
    doc = json.loads((proofs / "uncontrollable.cert.json").read_text())
    doc["system"]["name"] = EVIL
    doc["system_hash"] = sha256_of_system(doc["system"])
    named = _write(doc, proofs.parent / "evil_name.cert.json")
    doc["certificates"][0]["id"] = EVIL
    return named, _write(doc, proofs.parent / "evil_id.cert.json")


def test_evil_file_written_as_json_escapes(evil):
    text = Path(evil[0]).read_text()
    assert "\\u202e" in text and "\\ud800" in text and text.isascii()


@pytest.mark.parametrize("which", [0, 1])
@pytest.mark.parametrize("encoding", ["utf-8", "ascii"])
def test_control_characters_escaped_on_the_terminal(evil, which, encoding):
    proc = run("verify", evil[which], cwd=ROOT, env={"PYTHONIOENCODING": encoding})
    out = proc.stdout + proc.stderr
    assert proc.returncode in (0, 1) and "Traceback" not in out
    assert "\u202e" not in out and "\ud800" not in out
    assert "\\u202e" in out and "\\ud800" in out


def test_json_output_stays_valid_and_exact(evil):
    proc = run("verify", evil[0], "--json", cwd=ROOT)
    assert "Traceback" not in proc.stderr and proc.stdout.isascii()
    system, = json.loads(proc.stdout)["systems"]
    assert system["name"] == EVIL


def test_escaped_in_bad_input_messages(tmp_path):
    name = "missing\u202e\udcff.cert.json"  # \udcff: the byte 0xff of a file name that is not UTF-8
    proc = run("verify", name, cwd=tmp_path)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.strip() == "missing\\u202e\\udcff.cert.json: no such file"
