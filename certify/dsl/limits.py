"""The size limits of a system file: a file beyond them is rejected with a message naming the limit.

Kept apart from :mod:`certify.dsl.model` (which re-exports them) because the parser needs
:data:`MAX_FILE_BYTES` before sympy is imported: a file that does not parse is reported without
loading any numerics.
"""

from __future__ import annotations

import re

MAX_FILE_BYTES = 1_000_000
MAX_STATES = 200
MAX_INPUTS = 50
MAX_DIMENSION = 200
#: A system's name names its files (``proofs/NAME.cert.json``, ``reports/NAME.html``): at most this many
#: characters, all of them ASCII letters, digits and ``_`` (the grammar's names), not starting with a digit.
MAX_SYSTEM_NAME = 64
_SYSTEM_NAME = re.compile(rf"[A-Za-z_][A-Za-z0-9_]{{0,{MAX_SYSTEM_NAME - 1}}}")


def is_system_name(name: object) -> bool:
    """Whether ``name`` may name a system, and so its files: see :data:`MAX_SYSTEM_NAME`."""
    return isinstance(name, str) and _SYSTEM_NAME.fullmatch(name) is not None
