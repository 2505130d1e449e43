"""The check cache: a system's outputs by the content hash of everything that makes them.

``certify check`` keeps, in ``.certify-cache/`` of its working folder (ignored by git, safe to delete), what
each system's check wrote (its proof and reports) and printed, under a key that hashes the system file and
the plants it uses, the options of the run, the files certify itself is made of and the versions of the
packages it runs on. A second check of an unchanged system then writes the same bytes without generating,
simulating or rendering again. The cache never changes a verdict: before a cached proof is used the kernel
re-checks it, and unless it gives every certificate the verdict and statement the cached summary records,
the entry is a miss and the system is checked afresh.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import shutil
import sys
import tempfile
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

#: The cache's folder, in the command's working folder.
CACHE_DIR = Path(".certify-cache")
#: The layout of an entry; a change of it is a miss for every older entry.
FORMAT = "certify-cache 1"
_SUMMARY = "summary.json"


@functools.cache
def fingerprint() -> str:
    """The sha256 of certify's own files (every file of the package but bytecode), of the Python version and
    of the versions of the packages certify depends on: what the outputs depend on besides their inputs."""
    digest = hashlib.sha256(f"{FORMAT}\n{sys.version}\n".encode())
    package = Path(__file__).parent
    for path in sorted(p for p in package.rglob("*") if p.is_file() and "__pycache__" not in p.parts):
        digest.update(f"{path.relative_to(package).as_posix()}\n".encode())
        digest.update(path.read_bytes())
    for requirement in sorted(metadata.requires("certify") or []):
        name = requirement.split(";")[0].split("==")[0].split("[")[0].strip()
        try:
            digest.update(f"{name}=={metadata.version(name)}\n".encode())
        except metadata.PackageNotFoundError:
            digest.update(f"{name} missing\n".encode())
    return digest.hexdigest()


def key(source_sha256: str, options: dict[str, Any]) -> str:
    """The cache key of one system's check: its source (the system file followed by the plants it uses,
    :meth:`certify.dsl.System.source_sha256`), the run's ``options`` (JSON values: the file names, the
    folders written, the samples…) and :func:`fingerprint`."""
    text = json.dumps({"source": source_sha256, "options": options, "certify": fingerprint()},
                      sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


@dataclass(frozen=True)
class Entry:
    """A cached check: what it printed (``summary``: the JSON the command prints and whatever else it keeps)
    and the files it wrote, by their paths relative to the command's working folder, in the entry's folder."""

    summary: dict[str, Any]
    folder: Path

    def file(self, index: int) -> Path:
        """The cached copy of the ``index``-th file written (:func:`store` order)."""
        return self.folder / str(index)


def load(root: Path, entry_key: str) -> Entry | None:
    """The entry ``entry_key`` in ``root``'s cache, or None (none, or unreadable: a miss, never an error)."""
    folder = root / CACHE_DIR / entry_key
    try:
        summary = json.loads((folder / _SUMMARY).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    entry = Entry(summary, folder)
    files = summary.get("files")
    if not isinstance(files, list) or not all(entry.file(i).is_file() for i in range(len(files))):
        return None
    return entry


def store(root: Path, entry_key: str, summary: dict[str, Any], files: list[Path]) -> None:
    """Keep ``summary`` and copies of ``files`` (paths under ``root``, recorded in ``summary["files"]`` as
    given) under ``entry_key``; atomically: the entry's folder is renamed into place once whole, and a
    cache that cannot be written is skipped (it only costs the next run time)."""
    cache = root / CACHE_DIR
    try:
        cache.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=f".{entry_key}.", dir=cache))
    except OSError:
        return
    try:
        for index, path in enumerate(files):
            shutil.copyfile(root / path, staging / str(index))
        (staging / _SUMMARY).write_text(json.dumps({**summary, "files": [str(p) for p in files]}),
                                        encoding="utf-8")
        target = cache / entry_key
        shutil.rmtree(target, ignore_errors=True)
        os.replace(staging, target)
    except OSError:
        shutil.rmtree(staging, ignore_errors=True)
