"""What several test modules share: where things are, running the CLI as a user would, and the few
helpers that build or tamper with certificates. Plain functions and constants; shared fixtures are in
``conftest.py``. Test modules import from here, never from each other."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SYSTEMS = ROOT / "systems"
PROOFS = ROOT / "proofs"


def run(*args: str, cwd: Path, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    """Run the certify command in a subprocess, as a user would (``env``: extra variables)."""
    return subprocess.run([sys.executable, "-m", "certify.cli", *args], cwd=cwd, capture_output=True,
                          text=True, errors="backslashreplace", timeout=600,
                          env={**os.environ, **(env or {})})
