"""The certificate file: assembling, serialising and reading ``proofs/NAME.cert.json``."""

from __future__ import annotations

import json
from typing import Any

from certify.kernel import system_hash
from certify.kernel.verify import FORMAT, VERSION


def build_document(canonical_system: dict[str, Any], certificates: list[dict[str, Any]],
                   source: dict[str, str] | None = None) -> dict[str, Any]:
    """The certificate document of docs/formats.md for one system and its certificates; ``source`` is
    ``{"file": BASENAME, "sha256": "sha256:…"}`` of the system file it was checked from (None: none)."""
    return {
        "format": FORMAT,
        "version": VERSION,
        "source": source,
        "system_hash": system_hash(canonical_system),
        "system": canonical_system,
        "certificates": certificates,
    }


def serialize(document: dict[str, Any]) -> str:
    """Deterministic text of a document: sorted keys, indent 1, trailing newline."""
    return json.dumps(document, indent=1, sort_keys=True, ensure_ascii=True) + "\n"
