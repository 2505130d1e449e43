"""The check cache (``.certify-cache/``, issue 22): a second check of an unchanged system writes and prints
the same without generating; a changed system, ``--no-cache``, an unreadable entry or a cached proof the
kernel does not verify as recorded is checked afresh."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from helpers import PROOFS, SYSTEMS

import certify.pipeline
from certify.cache import CACHE_DIR
from certify.cli import main

NAME = "vanderpol"  # a quadratic V and a region of attraction: a level the kernel checks


def _files(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and CACHE_DIR.name not in p.parts}


def _check(capsys: pytest.CaptureFixture[str], *extra: str) -> tuple[int, str, str]:
    code = main(["check", f"{NAME}.sys", "--workers", "1", "--samples", "4", *extra])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def project(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A folder with the system file, as the working folder."""
    shutil.copy(SYSTEMS / f"{NAME}.sys", tmp_path)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def _no_generation(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """Record every system the pipeline is asked to check (none, on a cache hit)."""
    checked: list[str] = []
    real = certify.pipeline.check

    def recording(system, *args, **kwargs):  # noqa: ANN001, ANN002, ANN003, ANN202 — a spy
        checked.append(system.name)
        return real(system, *args, **kwargs)

    monkeypatch.setattr(certify.pipeline, "check", recording)
    return checked


def test_a_second_check_writes_and_prints_the_same_without_generating(
        project: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    first = _check(capsys)
    assert first[0] == 0
    written = _files(project)
    assert set(written) == {f"proofs/{NAME}.cert.json", f"reports/{NAME}.html", f"reports/{NAME}.pdf",
                            f"{NAME}.sys"}
    (project / "proofs" / f"{NAME}.cert.json").unlink()  # a lost output comes back from the cache
    checked = _no_generation(monkeypatch)
    assert _check(capsys) == first
    assert checked == []
    assert _files(project) == written


def test_a_changed_system_file_is_checked_afresh(project: Path, capsys: pytest.CaptureFixture[str],
                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    _check(capsys)
    path = project / f"{NAME}.sys"
    path.write_text(path.read_text(encoding="utf-8") + "# a comment changes the source hash\n",
                    encoding="utf-8")
    checked = _no_generation(monkeypatch)
    assert _check(capsys)[0] == 0
    assert checked == [NAME]


def test_no_cache_neither_reads_nor_fills_it(project: Path, capsys: pytest.CaptureFixture[str],
                                             monkeypatch: pytest.MonkeyPatch) -> None:
    assert _check(capsys, "--no-cache")[0] == 0
    assert not (project / CACHE_DIR).exists()
    _check(capsys)
    checked = _no_generation(monkeypatch)
    assert _check(capsys, "--no-cache")[0] == 0
    assert checked == [NAME]


def _entry(project: Path) -> Path:
    (entry,) = (project / CACHE_DIR).iterdir()
    return entry


def test_a_cached_proof_the_kernel_rejects_is_a_miss(project: Path, capsys: pytest.CaptureFixture[str],
                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    """The cached proof's level raised above what the multiplier certifies: the kernel no longer verifies
    it, so the cache's record (verified) is not used and the system is checked afresh, the right proof
    written."""
    first = _check(capsys)
    proof = _entry(project) / "0"
    document = json.loads(proof.read_text(encoding="utf-8"))
    (cert,) = [c for c in document["certificates"] if c["kind"] == "region_of_attraction"]
    cert["instantiation"]["level"] = cert["claims"]["level"] = "3"
    proof.write_text(json.dumps(document), encoding="utf-8")
    checked = _no_generation(monkeypatch)
    assert _check(capsys) == first
    assert checked == [NAME]
    proof = f"{NAME}.cert.json"
    assert (project / "proofs" / proof).read_bytes() == (PROOFS / proof).read_bytes()


def test_a_summary_claiming_more_than_the_kernel_says_is_a_miss(
        project: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    """A recorded statement the kernel does not write again (an entry edited by hand) is not printed."""
    _check(capsys)
    summary_file = _entry(project) / "summary.json"
    summary = json.loads(summary_file.read_text(encoding="utf-8"))
    summary["summary"]["certificates"][0]["statement"] = "everything is stable"
    summary_file.write_text(json.dumps(summary), encoding="utf-8")
    checked = _no_generation(monkeypatch)
    code, out, _ = _check(capsys)
    assert code == 0 and checked == [NAME] and "everything is stable" not in out


@pytest.mark.parametrize("damage", ["garbage", "missing file"])
def test_an_unreadable_entry_is_a_miss_not_an_error(project: Path, capsys: pytest.CaptureFixture[str],
                                                    monkeypatch: pytest.MonkeyPatch, damage: str) -> None:
    first = _check(capsys)
    entry = _entry(project)
    if damage == "garbage":
        (entry / "summary.json").write_text("{not json", encoding="utf-8")
    else:
        (entry / "1").unlink()
    checked = _no_generation(monkeypatch)
    assert _check(capsys) == first
    assert checked == [NAME]
