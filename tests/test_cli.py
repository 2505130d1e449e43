"""End-to-end tests of the ``certify`` command: check, verify, reproduce, exit codes, outputs."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
import sympy
from helpers import ROOT, SYSTEMS, run, run_here

import certify

#: What `make demo` runs (8 simulated starts per set rather than 48: the campaigns have their own tests,
#: and the proofs do not depend on them).
DEMO = ("check", "systems", "--expect-failure", "systems/expected_failures", "--samples", "8")


@pytest.fixture(scope="module")
def demo(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, subprocess.CompletedProcess[str]]:
    """`make demo`'s command once, in a scratch folder, its stdout and stderr pipes (not a terminal)."""
    work = tmp_path_factory.mktemp("work")
    shutil.copytree(SYSTEMS, work / "systems")
    proc = run(*DEMO, cwd=work)
    assert proc.returncode == 0, proc.stderr
    return work, proc


@pytest.fixture(scope="module")
def checked(demo: tuple[Path, subprocess.CompletedProcess[str]]) -> tuple[Path, dict]:
    """The scratch folder of :func:`demo` and the JSON summary of the proofs it wrote in proofs/ (not the
    expected failures'), as `certify verify --json` reads them back: the kernel's verdicts, claims and
    obligations, which are check's (its human output is what `demo` keeps)."""
    work, _ = demo
    proc = run("verify", *sorted(str(p.relative_to(work)) for p in (work / "proofs").glob("*.cert.json")),
               "--json", cwd=work)
    assert proc.returncode == 0, proc.stderr
    return work, json.loads(proc.stdout)


def test_make_demo_prints_a_line_or_two_per_system(demo, checked):
    """Outside a terminal: per system its line on stdout (and one per certificate that is not verified)
    and what it wrote on stderr, then the summary line and the index: at most 3 lines per system."""
    work, proc = demo
    _, summary = checked
    ordinary = sorted((work / "systems").glob("*.sys"))
    expected = sorted((work / "systems" / "expected_failures").glob("*.sys"))
    out, err = proc.stdout.splitlines(), proc.stderr.splitlines()
    assert len(out) + len(err) <= 3 * len(ordinary + expected), proc.stdout + proc.stderr
    headlines = {s["name"]: s["headline"] for s in summary["systems"]}  # the kernel's, read back
    for path in ordinary + expected:
        shown, name = str(path.relative_to(work)), path.stem
        line, = [x for x in out if x.startswith(f"{name} ({shown}): ")]
        if path in expected:
            assert "expected failure, not verified (as expected): " in line
        else:
            assert line == f"{name} ({shown}): {headlines[name]}"
        proof = f"proofs/expected_failures/{name}" if path in expected else f"proofs/{name}"
        assert f"wrote {proof}.cert.json, reports/{name}.html, reports/{name}.pdf" in err
    total = len(ordinary) + len(expected)
    assert out[-1] == f"{total} systems: {len(ordinary)} verified, {len(expected)} not verified, as expected"
    assert err[-1] == "wrote reports/index.html"


def by_name(summary: dict, name: str) -> dict:
    return next(s for s in summary["systems"] if s["name"] == name)


def test_double_integrator_is_controllable(checked):
    _, summary = checked
    cert = by_name(summary, "double_integrator")["certificates"][0]
    # Hand derivation: C = [B, AB] = [[0, 1], [1, 0]], det C = -1, so rank 2.
    assert cert["kind"] == "kalman" and cert["verdict"] == "verified"
    assert cert["claims"]["rank"] == 2 and cert["claims"]["controllable"] is True
    assert all(o["verdict"] == "verified" for o in cert["obligations"])


def test_uncontrollable_names_mode_two(checked):
    _, summary = checked
    cert = by_name(summary, "uncontrollable")["certificates"][0]
    # Hand derivation: A = diag(1, 2), B = e1: C = [[1, 1], [0, 0]], x2 obeys x2' = 2 x2 whatever u is.
    assert cert["verdict"] == "verified"
    assert cert["claims"]["rank"] == 1 and cert["claims"]["controllable"] is False
    assert cert["claims"]["uncontrollable_modes"] == ["2"]


def _float_rank_by_finite_differences(system: certify.dsl.System, equilibrium: str) -> int:
    """A second method: central differences of the numerically evaluated dynamics, then an SVD rank."""
    state, inputs = system.equilibrium_point(equilibrium)
    variables = [*system.states, *system.inputs]
    f = sympy.lambdify(variables, system.f().subs(system.parameter_values()), "numpy")
    point = np.array([float(state.get(v, inputs.get(v, 0))) for v in variables])
    h = 1e-6
    columns = []
    for k in range(len(variables)):
        step = np.zeros(len(variables))
        step[k] = h
        columns.append((np.array(f(*(point + step)), dtype=float).ravel()
                        - np.array(f(*(point - step)), dtype=float).ravel()) / (2 * h))
    jac = np.array(columns).T
    n = len(system.states)
    a, b = jac[:, :n], jac[:, n:]
    c = np.hstack([np.linalg.matrix_power(a, k) @ b for k in range(n)])
    return int(np.linalg.matrix_rank(c / np.abs(c).max(axis=0, initial=1.0), tol=1e-6))


@pytest.mark.parametrize("name", ["crane", "two_link_arm"])
def test_linearizations_report_exact_ranks(checked, name):
    _, summary = checked
    system = certify.load(str(SYSTEMS / f"{name}.sys"))
    cert = by_name(summary, system.name)["certificates"][0]
    assert cert["verdict"] == "verified"
    assert cert["claims"]["n"] == len(system.states)
    assert cert["claims"]["rank"] == _float_rank_by_finite_differences(system, system.certificates[0].at)


def test_outputs_written_and_deterministic(checked):
    work, summary = checked
    for system in summary["systems"]:
        for suffix in (".html", ".pdf"):
            assert (work / "reports" / f"{system['name']}{suffix}").stat().st_size > 0
    first = {p.name: p.read_bytes() for p in (work / "proofs").glob("*.cert.json")}
    assert len(first) == len(summary["systems"])
    # Determinism across runs and processes: byte for byte the committed proofs, written by `make demo`
    # in another process with 48 simulated starts per set (proofs hold no simulation evidence).
    committed = {p.name: p.read_bytes() for p in (ROOT / "proofs").glob("*.cert.json")}
    assert committed == first


class _Cards(HTMLParser):
    """Collects the certificate cards of a report page: their verdict class and their text."""

    def __init__(self) -> None:
        super().__init__()
        self.cards: list[dict] = []
        self.depth = 0

    VOID = {"br", "hr", "img", "meta", "link", "input", "wbr", "col"}

    def handle_starttag(self, tag, attrs):
        classes = (dict(attrs).get("class") or "").split()
        if tag in self.VOID:
            return
        if self.depth:
            self.depth += 1
        elif "cert" in classes:
            verdict = next(c.removeprefix("verdict-") for c in classes if c.startswith("verdict-"))
            self.cards.append({"verdict": verdict, "text": ""})
            self.depth = 1

    def handle_endtag(self, tag):
        if self.depth:
            self.depth -= 1

    def handle_data(self, data):
        if self.depth:
            self.cards[-1]["text"] += data


def test_reports_show_every_certificate(checked):
    work, summary = checked
    for system in summary["systems"]:
        page = (work / "reports" / f"{system['name']}.html").read_text()
        parser = _Cards()
        parser.feed(page)
        assert [c["verdict"] for c in parser.cards] == [c["verdict"] for c in system["certificates"]]
        for card, cert in zip(parser.cards, system["certificates"], strict=True):
            assert cert["id"] in card["text"] and cert["theorem"] in card["text"]
            if "method" in cert["claims"]:  # the route (exact identity, LaSalle) is labelled
                assert cert["claims"]["method"] in card["text"]
        pdf = (work / "reports" / f"{system['name']}.pdf").read_bytes()
        assert pdf.startswith(b"%PDF") and b"%%EOF" in pdf[-1024:]


def test_verify_loads_no_numerical_library(checked):
    work, _ = checked
    code = (
        "import sys\n"
        "from certify.cli import main\n"
        "import glob\n"
        "rc = main(['verify', *sorted(glob.glob('proofs/*.cert.json')), '--json', '--no-system-check'])\n"
        "loaded = [m for m in ('numpy', 'scipy', 'sympy', 'cvxpy') if m in sys.modules]\n"
        "sys.stderr.write('LOADED=' + ','.join(loaded) + '\\n')\n"
        "sys.exit(rc)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], cwd=work, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "LOADED=\n" in proc.stderr
    verdicts = json.loads(proc.stdout)
    assert {s["verdict"] for s in verdicts["systems"]} == {"verified"}


def _tampered(work: Path, edit) -> subprocess.CompletedProcess[str]:
    doc = json.loads((work / "proofs" / "double_integrator.cert.json").read_text())
    edit(doc)
    path = work / "tampered.cert.json"
    path.write_text(json.dumps(doc))
    return run("verify", str(path), cwd=work)


def test_tampered_number_rejected(checked):
    work, _ = checked

    def edit(doc):
        doc["certificates"][0]["instantiation"]["A"][0][1] = "2"

    proc = _tampered(work, edit)
    assert proc.returncode == 1
    assert "linearization" in proc.stdout + proc.stderr


def test_float_rejected(checked):
    work, _ = checked

    def edit(doc):
        doc["certificates"][0]["instantiation"]["A"][0][1] = 1.0

    proc = _tampered(work, edit)
    assert proc.returncode == 1
    assert "float" in proc.stdout + proc.stderr


def test_wrong_system_hash_rejected(checked):
    work, _ = checked

    def edit(doc):
        doc["system_hash"] = "sha256:" + "0" * 64

    proc = _tampered(work, edit)
    assert proc.returncode == 1
    assert "system_hash" in proc.stdout + proc.stderr


def test_verify_missing_file_is_bad_input(tmp_path, capfd):
    proc = run_here(capfd, "verify", "nope.cert.json", cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.strip() == "nope.cert.json: no such file"


def test_verify_not_json_is_bad_input(tmp_path, capfd):
    (tmp_path / "bad.cert.json").write_text("{not json")
    proc = run_here(capfd, "verify", "bad.cert.json", cwd=tmp_path)
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr


MALFORMED = {
    "syntax": "system s\nstate x\nder x = (x +\n",
    "unknown_name": "system s\nstate x\nder x = y\n",
    "duplicate": "system s\nstate x, x\nder x = x\n",
    "dimension": "system s\nstate x\nlet M = [[1, 2], [3, 4]]\nder x = M*[x, x, x]\n",
    "divide_by_zero": "system s\nparameter a = 1/(2 - 2)\nstate x\nder x = a*x\n",
    "unknown_option": "system s\nstate x\nder x = -x\ncertificate kalman with foo = 1\n",
}


@pytest.mark.parametrize("kind", sorted(MALFORMED))
def test_malformed_system_one_line_exit_2_nothing_written(tmp_path, kind, capfd):
    (tmp_path / "systems").mkdir()
    shutil.copy(SYSTEMS / "double_integrator.sys", tmp_path / "systems")
    (tmp_path / "systems" / "zz_bad.sys").write_text(MALFORMED[kind])
    proc = run_here(capfd, "check", "systems", cwd=tmp_path)
    assert proc.returncode == 2
    line = proc.stderr.strip()
    assert len(line.splitlines()) == 1 and "Traceback" not in line
    path, row, col, message = line.split(":", 3)
    assert path.endswith("zz_bad.sys") and int(row) >= 1 and int(col) >= 1 and message.strip()
    assert not (tmp_path / "proofs").exists() and not (tmp_path / "reports").exists()


def test_missing_path_is_bad_input(tmp_path, capfd):
    proc = run_here(capfd, "check", "does/not/exist.sys", cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.strip() == "does/not/exist.sys: no such file or folder"


def test_usage_error_exit_2(tmp_path, capfd):
    proc = run_here(capfd, "frobnicate", cwd=tmp_path)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1


def test_version(capfd):
    proc = run_here(capfd, "--version", cwd=ROOT)
    assert proc.returncode == 0 and proc.stdout.strip() == f"certify {certify.__version__}"


def test_python_api_repr():
    result = certify.check(certify.load(str(SYSTEMS / "uncontrollable.sys")))
    assert result.verdict == "verified"
    assert "rank=1" in repr(result) and "verified" in repr(result)
    assert "<table>" in result._repr_html_()
