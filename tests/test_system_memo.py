"""The system memo (issue 22, must-show 2): ``certify verify`` compares a certificate with its system file
without loading sympy once that file's canonical system is remembered, and a file that changed in any byte
(its plants' included) is read by the front end again, so a certificate about its old text is rejected."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import PROOFS, ROOT, SYSTEMS, run

from certify import system_memo
from certify.dsl import load

#: What verify must not load once the system files are remembered (issue 22, must-show 2).
HEAVY = {"sympy", "scipy", "cvxpy", "matplotlib"}


def _imported(stderr: str) -> set[str]:
    """The top-level packages ``python -X importtime`` reports as imported."""
    return {m.group(1).split(".")[0] for m in re.finditer(r"^import time:.*\|\s+(\S+)\s*$", stderr, re.M)}


def _verify_with_importtime(memo: Path, *paths: str) -> tuple[subprocess.CompletedProcess[str], set[str]]:
    """``python -X importtime -m certify verify PATHS`` in the project, with the memo at ``memo``."""
    proc = subprocess.run([sys.executable, "-X", "importtime", "-m", "certify", "verify", *paths], cwd=ROOT,
                          capture_output=True, text=True, timeout=600,
                          env={**os.environ, "XDG_CACHE_HOME": str(memo)})
    return proc, _imported(proc.stderr)


@pytest.mark.slow
def test_verify_of_every_proof_loads_no_sympy_once_the_systems_are_remembered(tmp_path: Path) -> None:
    proofs = sorted(str(p.relative_to(ROOT)) for p in PROOFS.glob("*.cert.json"))
    first, loaded_first = _verify_with_importtime(tmp_path, *proofs)
    assert first.returncode == 0, first.stdout[-2000:]
    assert "sympy" in loaded_first  # an empty memo: the front end reads each system file once
    second, loaded_second = _verify_with_importtime(tmp_path, *proofs)
    assert second.returncode == 0, second.stdout[-2000:]
    assert second.stdout.splitlines()[-1] == f"{len(proofs)} certificate files: {len(proofs)} verified"
    assert not HEAVY & loaded_second, HEAVY & loaded_second
    assert second.stdout.count("checked against systems/") == len(proofs)


def test_a_check_remembers_its_systems_for_verify(tmp_path: Path) -> None:
    memo = tmp_path / "memo"
    env = {"XDG_CACHE_HOME": str(memo)}
    checked = run("check", "systems/double_integrator.sys", "--no-reports", "--proofs", str(tmp_path / "p"),
                  cwd=ROOT, env=env)
    assert checked.returncode == 0, checked.stderr
    proc, loaded = _verify_with_importtime(memo, "proofs/double_integrator.cert.json")
    assert proc.returncode == 0, proc.stdout
    assert "checked against systems/double_integrator.sys" in proc.stdout
    assert not HEAVY & loaded, loaded


def test_a_check_without_the_cache_remembers_nothing(tmp_path: Path) -> None:
    memo = tmp_path / "memo"
    checked = run("check", "systems/double_integrator.sys", "--no-reports", "--no-cache", "--proofs",
                  str(tmp_path / "p"), cwd=ROOT, env={"XDG_CACHE_HOME": str(memo)})
    assert checked.returncode == 0, checked.stderr
    assert not memo.exists()


@pytest.fixture
def project(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A copy of two_link_arm.sys (which uses a plant) and its proof, the memo in ``tmp_path/memo``."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "memo"))
    root = tmp_path / "project"
    shutil.copytree(SYSTEMS / "plants", root / "systems" / "plants")
    shutil.copy(SYSTEMS / "two_link_arm.sys", root / "systems")
    (root / "proofs").mkdir()
    shutil.copy(PROOFS / "two_link_arm.cert.json", root / "proofs")
    return root


def test_recall_gives_what_the_front_end_builds_and_misses_on_any_change(project: Path) -> None:
    path = project / "systems" / "two_link_arm.sys"
    plant = project / "systems" / "plants" / "two_link_arm.plant"
    assert system_memo.recall(path) is None
    system = load(path)
    system_memo.remember(system)
    assert system_memo.recall(path) == system.canonical()
    assert system_memo.recall(project / "elsewhere.sys") is None
    text = plant.read_text(encoding="utf-8")
    plant.write_text(text + "# a comment changes the plant's bytes\n", encoding="utf-8")
    assert system_memo.recall(path) is None  # the plant changed: read again
    plant.write_text(text, encoding="utf-8")
    assert system_memo.recall(path) == system.canonical()
    path.write_text("\ufeff" + path.read_text(encoding="utf-8"), encoding="utf-8")
    assert system_memo.recall(path) == system.canonical()  # a byte order mark is not the text
    path.write_text(path.read_text(encoding="utf-8") + "\n", encoding="utf-8")
    assert system_memo.recall(path) is None


def test_verify_rejects_a_proof_of_the_old_text_after_a_remembered_file_changed(project: Path) -> None:
    env = {"XDG_CACHE_HOME": str(project.parent / "memo")}
    first = run("verify", "proofs/two_link_arm.cert.json", cwd=project, env=env)
    assert first.returncode == 0, first.stdout
    assert any(system_memo.memo_dir().iterdir())
    plant = project / "systems" / "plants" / "two_link_arm.plant"
    text = plant.read_text(encoding="utf-8")
    plant.write_text(text.replace("g = 981/100", "g = 980665/100000"), encoding="utf-8")
    second = run("verify", "proofs/two_link_arm.cert.json", cwd=project, env=env)
    assert second.returncode == 1, second.stdout
    assert "the certificate is about another system than systems/two_link_arm.sys" in second.stderr
    assert "parameters (g)" in second.stderr


def test_a_malformed_or_unwritable_memo_is_a_miss_not_an_error(project: Path) -> None:
    path = project / "systems" / "two_link_arm.sys"
    system = load(path)
    system_memo.remember(system)
    (entry,) = system_memo.memo_dir().iterdir()
    for broken in ("{", '{"plants": 3, "canonical": {}}', '{"plants": [], "canonical": []}', "[]"):
        entry.write_text(broken, encoding="utf-8")
        assert system_memo.recall(path) is None
    shutil.rmtree(system_memo.memo_dir())
    system_memo.memo_dir().parent.mkdir(parents=True, exist_ok=True)
    system_memo.memo_dir().write_text("a file where the folder would be", encoding="utf-8")
    system_memo.remember(system)  # skipped: nothing raised
    assert system_memo.recall(path) is None
