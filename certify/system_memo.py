"""The canonical systems of system files, remembered by content, so that ``certify verify`` compares a
certificate with its system file without loading the front end (sympy) again.

``certify check`` (unless ``--no-cache``) and ``certify verify`` remember, for each system file the front end
reads, the canonical system it built (:meth:`certify.dsl.System.canonical`) under a key that hashes the
file's absolute path, its text and certify's fingerprint (:func:`certify.cache.fingerprint`: its own files and
the versions it runs on), beside the absolute path and sha256 of each plant the file used. A later read of
the same file gives the remembered system only when the file and every plant still hold the same text;
anything else (no entry, an unreadable or changed file, a malformed entry) is a miss, and the front end reads
the file as before. The front end is deterministic, so a hit is the system it would build.

The memo is kept in the user's cache folder (``$XDG_CACHE_HOME/certify/systems``, by default
``~/.cache/certify/systems``), never in a project: a folder someone hands over cannot bring entries that would
bind a certificate to a system file it is not about. It is safe to delete; a memo that cannot be written is
skipped.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

from certify.atomic import write_atomic
from certify.cache import fingerprint

if TYPE_CHECKING:
    from certify.dsl import System

#: The layout of an entry; a change of it is a miss for every older entry.
FORMAT = "certify-system-memo 1"


def memo_dir() -> Path:
    """The memo's folder: ``$XDG_CACHE_HOME/certify/systems`` (``~/.cache`` for an unset or relative one)."""
    base = os.environ.get("XDG_CACHE_HOME", "")
    return (Path(base) if os.path.isabs(base) else Path.home() / ".cache") / "certify" / "systems"


def _sha256(text: str) -> str:
    """The hex sha256 of ``text`` in UTF-8."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _text_sha256(path: str) -> str | None:
    """The sha256 of a file's text as the front end reads it (UTF-8, without a byte order mark), or None."""
    try:
        return _sha256(Path(path).read_bytes().decode("utf-8").removeprefix("\ufeff"))
    except (OSError, UnicodeDecodeError):
        return None


def _key(path: str, text_sha256: str) -> str:
    """The entry name of the system file at ``path`` whose text hashes to ``text_sha256``."""
    fields = [FORMAT, fingerprint(), os.path.abspath(path), text_sha256]
    return hashlib.sha256(json.dumps(fields).encode("utf-8")).hexdigest()


def recall(path: str | os.PathLike[str]) -> dict[str, Any] | None:
    """The canonical system remembered for the system file at ``path``, or None (a miss, never an error)."""
    name = os.fspath(path)
    text_sha256 = _text_sha256(name)
    if text_sha256 is None:
        return None
    try:
        entry = json.loads((memo_dir() / f"{_key(name, text_sha256)}.json").read_text(encoding="utf-8"))
        plants, canonical = entry["plants"], entry["canonical"]
        unchanged = all(_text_sha256(plant) == sha256 for plant, sha256 in plants)
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return canonical if unchanged and isinstance(canonical, dict) else None


def remember(system: System) -> dict[str, Any]:
    """Remember ``system``'s canonical system under its file's path and text (and its plants'); returns it."""
    canonical = system.canonical()
    entry = {"plants": [[os.path.abspath(plant), _sha256(text)] for plant, text in system.plants],
             "canonical": canonical}
    folder = memo_dir()
    try:
        folder.mkdir(mode=0o700, parents=True, exist_ok=True)
        write_atomic(folder / f"{_key(system.file, _sha256(system.text))}.json",
                     json.dumps(entry, sort_keys=True))
    except OSError:
        pass
    return canonical
