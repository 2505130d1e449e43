"""``certify check --workers N`` and ``--dask ADDRESS`` (issue 22): systems certified by a pool of
processes, or on a dask.distributed cluster (a ``LocalCluster`` here), the same files.

With one worker everything runs in the command's process, as before the option existed; with more, each
system is a task of a process pool and writes its own proof and reports atomically. What is written and
printed must not depend on it: the same certificate and report bytes, the same lines in the order the
systems were given, the same exit code. A bad count is one line and exit 2; Ctrl-C stops the workers and
leaves the files already written whole.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from helpers import PROOFS, ROOT, SYSTEMS, run

#: Small systems of several kinds, the slowest first (so that with two workers a later one finishes
#: first), and an expected failure (its proof goes to proofs/expected_failures/).
ORDINARY = ("vanderpol", "double_integrator", "duffing")
EXPECTED = "saddle"


def _files(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` but the check cache's (whose entries record timings), by its path
    relative to it."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and ".certify-cache" not in p.parts}


def _check(tmp: Path, *executor: str) -> subprocess.CompletedProcess[str]:
    """``certify check`` of :data:`ORDINARY` and :data:`EXPECTED` in the empty folder ``tmp``."""
    tmp.mkdir()
    return run("check", *(str(SYSTEMS / f"{name}.sys") for name in ORDINARY), "--expect-failure",
               str(SYSTEMS / "expected_failures" / f"{EXPECTED}.sys"), *executor, cwd=tmp)


@pytest.fixture(scope="module")
def cluster() -> Iterator[Any]:
    """A dask.distributed LocalCluster of two one-thread worker processes (their folder is not the
    command's: they write where the command was told to)."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as local:
        yield local


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory,
         cluster: Any) -> dict[str, tuple[subprocess.CompletedProcess, Path]]:
    """The same check with 1 and with 2 workers and on the cluster, reports included, each in a folder of
    its own."""
    base = tmp_path_factory.mktemp("workers")
    executors = {"1": ("--workers", "1"), "2": ("--workers", "2"),
                 "dask": ("--dask", cluster.scheduler_address)}
    return {name: (_check(base / name, *args), base / name) for name, args in executors.items()}


@pytest.mark.parametrize("other", ["2", "dask"])
def test_one_worker_two_and_a_dask_cluster_write_the_same_bytes(runs: dict, other: str) -> None:
    (one, first), (two, second) = runs["1"], runs[other]
    assert one.returncode == two.returncode == 0, one.stderr + two.stderr
    written = _files(first)
    assert written == _files(second)
    proofs = {f"proofs/{n}.cert.json" for n in ORDINARY} | {f"proofs/expected_failures/{EXPECTED}.cert.json"}
    reports = {f"reports/{n}.{ext}" for n in (*ORDINARY, EXPECTED) for ext in ("html", "pdf")}
    assert set(written) == proofs | reports | {"reports/index.html"}


@pytest.mark.parametrize("executor", ["2", "dask"])
def test_the_proofs_are_the_committed_ones(runs: dict, executor: str) -> None:
    """Whatever the pool or the cluster did, each proof is byte for byte the one the repository holds."""
    _, folder = runs[executor]
    for proof in [f"{n}.cert.json" for n in ORDINARY] + [f"expected_failures/{EXPECTED}.cert.json"]:
        assert (folder / "proofs" / proof).read_bytes() == (PROOFS / proof).read_bytes(), proof


@pytest.mark.parametrize("other", ["2", "dask"])
def test_every_executor_prints_the_same_lines_in_the_order_given(runs: dict, other: str) -> None:
    (one, _), (two, _) = runs["1"], runs[other]
    assert one.stdout == two.stdout and one.stderr == two.stderr
    names = [line.split(" ", 1)[0] for line in two.stdout.splitlines()[:-1] if not line.startswith(" ")]
    assert names == [*ORDINARY, EXPECTED]
    wrote = [line.split("/")[-1].split(".")[0] for line in two.stderr.splitlines()
             if line.startswith("wrote proofs")]
    assert wrote == [*ORDINARY, EXPECTED]
    assert "Traceback" not in two.stderr


def test_an_expected_failure_that_fails_and_one_that_does_not_exit_alike(tmp_path: Path) -> None:
    """A system that verifies given as an expected failure exits 1 with its line, with either executor."""
    for workers in ("1", "2"):
        proc = run("check", str(SYSTEMS / "double_integrator.sys"), "--expect-failure",
                   str(SYSTEMS / "duffing.sys"), "--no-reports", "--samples", "0", "--workers", workers,
                   cwd=tmp_path)
        assert proc.returncode == 1, proc.stderr
        assert f"{SYSTEMS / 'duffing.sys'}: verified, but it is an expected failure" in proc.stderr
        assert "Traceback" not in proc.stderr


def test_a_task_that_cannot_write_is_one_line(tmp_path: Path) -> None:
    """``--proofs`` naming a file: each worker's error reaches the command and is told in one line."""
    (tmp_path / "proofs").write_text("not a folder", encoding="utf-8")
    for workers in ("1", "2"):
        proc = run("check", str(SYSTEMS / "double_integrator.sys"), str(SYSTEMS / "duffing.sys"),
                   "--no-reports", "--samples", "0", "--workers", workers, cwd=tmp_path)
        assert proc.returncode == 1
        assert proc.stderr.splitlines() == ["certify: [Errno 17] File exists: 'proofs'"], proc.stderr


@pytest.mark.parametrize("count", ["0", "-1", "two", "1.5"])
def test_a_bad_worker_count_is_one_line_and_exit_2(tmp_path: Path, count: str) -> None:
    proc = run("check", str(SYSTEMS / "double_integrator.sys"), "--workers", count, cwd=tmp_path)
    assert proc.returncode == 2
    (line,) = proc.stderr.splitlines()
    assert line.startswith("certify check: error: argument --workers: "), line
    assert list(tmp_path.iterdir()) == []


def test_the_default_is_the_cores_this_process_may_use(tmp_path: Path,
                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    import certify.cli

    cores = os.process_cpu_count() if hasattr(os, "process_cpu_count") else os.cpu_count()
    assert certify.cli.default_workers() == cores
    asked: list[object] = []
    monkeypatch.setattr(certify.cli, "_run",
                        lambda tasks, workers, dask, err: asked.append((workers, dask)) or [])
    certify.cli.main(["check", str(SYSTEMS / "double_integrator.sys"), "--proofs", str(tmp_path)])
    assert asked == [(cores, None)]


def _start(tmp: Path, names: tuple[str, ...]) -> subprocess.Popen[str]:
    """``certify check`` of the systems ``names`` with two workers, in a process group of its own, with
    SIGINT's default action as under a terminal (a shell's background job, as CI may be, ignores it, and
    the ignoring is inherited)."""
    return subprocess.Popen([sys.executable, "-m", "certify.cli", "check",
                             *(str(SYSTEMS / f"{n}.sys") for n in names), "--no-reports", "--workers", "2"],
                            cwd=tmp, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def _wait_for(path: Path, proc: subprocess.Popen[str]) -> None:
    """Until ``path`` exists (the command still running)."""
    deadline = time.monotonic() + 300
    while not path.exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert path.exists() and proc.poll() is None


def _processes() -> list[tuple[int, str, int, int]]:
    """Every process: its id, state, parent and process group (from /proc)."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        found.append((int(stat.parent.name), fields[0], int(fields[1]), int(fields[2])))
    return found


def _alive(group: int) -> list[int]:
    """The processes of the process group ``group`` that are still running (zombies are not)."""
    return [pid for pid, state, _, pgrp in _processes() if pgrp == group and state != "Z"]


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads process groups from /proc")
def test_ctrl_c_stops_the_workers_and_leaves_the_files_written(tmp_path: Path) -> None:
    """A real SIGINT to the whole process group (as a terminal sends it) once the first proof is written."""
    # host_r2 (about 50 s of covers) is still running when the first proof is written, whatever the
    # speed of the others
    names = ("double_integrator", "cubic_roa", "pendulum", "vanderpol", "host_r2")
    proc = _start(tmp_path, names)
    _wait_for(tmp_path / "proofs" / "double_integrator.cert.json", proc)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130
    assert err.splitlines() == ["certify: interrupted; files written so far are complete, none is partial"]
    for _ in range(50):
        if not _alive(proc.pid):
            break
        time.sleep(0.1)
    assert _alive(proc.pid) == []
    written = sorted(p.name for p in (tmp_path / "proofs").glob("*.cert.json"))
    assert "double_integrator.cert.json" in written and len(written) < len(names)
    for name in written:  # each one whole: the committed proof, byte for byte
        assert (tmp_path / "proofs" / name).read_bytes() == (PROOFS / name).read_bytes()


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads process groups from /proc")
def test_ctrl_c_while_the_workers_start_is_one_line(tmp_path: Path) -> None:
    """SIGINT to the process group at times up to the first proofs, while the spawned workers may still be
    importing: each run stops with the one line, never a worker's traceback (workers start with SIGINT
    blocked; before, one run in about eight of a sweep like this printed one), and exit code 130 or death by
    SIGINT, which a shell shows as 130 too (it happens when the signal comes while the pool starts)."""
    for tenths in range(3, 33, 3):
        proc = _start(tmp_path, ("double_integrator", "cubic_roa", "pendulum"))
        time.sleep(tenths / 10)
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=60)
        if proc.returncode == 0:  # finished first: nothing to interrupt
            continue
        assert proc.returncode in (130, -signal.SIGINT) and err.splitlines() == [
            "certify: interrupted; files written so far are complete, none is partial"], (tenths, err)


@pytest.mark.parametrize("workers", ["1", "2"])
def test_one_worker_or_one_system_runs_in_this_process(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                       workers: str) -> None:
    """No pool is started for one worker, nor for a single system whatever the count."""
    import certify.pipeline
    from certify.cli import main

    def no_pool(*args: object) -> None:
        raise AssertionError("a process pool was started")

    monkeypatch.setattr(certify.pipeline, "run_tasks", no_pool)
    paths = [str(SYSTEMS / "double_integrator.sys")] + [str(SYSTEMS / "duffing.sys")] * (workers == "1")
    assert main(["check", *paths, "--no-reports", "--samples", "0", "--workers", workers,
                 "--proofs", str(tmp_path)]) == 0
    assert len(list(tmp_path.iterdir())) == len(paths)


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads process groups from /proc")
def test_a_worker_killed_is_one_line_and_exit_1(tmp_path: Path) -> None:
    """SIGKILL to the workers once the first proof is written: no traceback, the proof written stays whole."""
    names = ("double_integrator", "cubic_roa", "pendulum", "vanderpol")
    proc = _start(tmp_path, names)
    _wait_for(tmp_path / "proofs" / "double_integrator.cert.json", proc)
    workers = [pid for pid, _, parent, _ in _processes() if parent == proc.pid and
               b"spawn_main" in Path(f"/proc/{pid}/cmdline").read_bytes()]
    assert workers
    for pid in workers:
        os.kill(pid, signal.SIGKILL)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 1
    (line,) = err.splitlines()
    assert line.startswith("certify: a worker process stopped (") and \
        line.endswith("); files written so far are complete, none is partial"), line
    assert (tmp_path / "proofs" / "double_integrator.cert.json").read_bytes() == \
        (PROOFS / "double_integrator.cert.json").read_bytes()


def test_the_help_documents_the_option() -> None:
    proc = run("check", "--help", cwd=ROOT)
    assert "--workers N" in proc.stdout
    assert "one after another in this process" in " ".join(proc.stdout.split())


def test_a_workers_input_error_keeps_its_file_and_position() -> None:
    """What a worker raises reaches the command pickled: the one line it prints must be the same."""
    import pickle

    from certify.errors import InputError

    error = pickle.loads(pickle.dumps(InputError("expected an expression", "s.sys", 3, 13)))
    assert isinstance(error, InputError) and str(error) == "s.sys:3:13: expected an expression"


def test_dask_workers_with_threads_are_refused_before_any_work(tmp_path: Path) -> None:
    """A task is a process's work (matplotlib and the solvers are not thread-safe): exit 2, no file."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=2, processes=True, dashboard_address=None) as local:
        proc = run("check", str(SYSTEMS / "double_integrator.sys"), "--dask", local.scheduler_address,
                   cwd=tmp_path)
    assert proc.returncode == 2
    (line,) = proc.stderr.splitlines()
    assert line.startswith(f"--dask {local.scheduler_address}: worker ") and "runs 2 threads" in line, line
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(("address", "says"), [
    ("nothing://here", "not a dask scheduler address (unknown address scheme 'nothing'"),
    ("tcp://", "not a dask scheduler address (missing port number"),
    ("tcp://127.0.0.1:1", "no dask scheduler answers there (Timed out trying to connect"),
])
def test_a_bad_dask_address_is_one_line_and_exit_2(tmp_path: Path, address: str, says: str) -> None:
    proc = run("check", str(SYSTEMS / "double_integrator.sys"), "--dask", address, cwd=tmp_path)
    assert proc.returncode == 2
    (line,) = proc.stderr.splitlines()
    assert line.startswith(f"--dask {address}: {says}"), line
    assert list(tmp_path.iterdir()) == []


def test_dask_and_workers_together_are_a_usage_error(tmp_path: Path) -> None:
    proc = run("check", "--workers", "2", "--dask", "tcp://127.0.0.1:8786", cwd=tmp_path)
    assert proc.returncode == 2
    assert "argument --dask: not allowed with argument --workers" in proc.stderr


def test_a_worker_of_another_version_is_refused(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                cluster: Any) -> None:
    """The command's certify and the workers' must be the same version: here the command claims another."""
    import certify.pipeline
    import certify.version
    from certify.cli import main

    monkeypatch.setattr(certify.version, "__version__", "0.0.0-other")  # here only: the workers import theirs
    with pytest.raises(certify.errors.InputError, match="runs certify .*, this command 0.0.0-other"):
        certify.pipeline.run_on_dask(print, [1], cluster.scheduler_address, print)
    assert main(["check", str(SYSTEMS / "double_integrator.sys"), "--proofs", str(tmp_path),
                 "--dask", cluster.scheduler_address]) == 2
    assert list(tmp_path.iterdir()) == []
