"""Checking a certificate document: format, version, schema, system hash, then each certificate by kind."""

from __future__ import annotations

import json
import os
from decimal import Decimal
from pathlib import Path

from certify.kernel import (
    clearance_tube,
    composite,
    delay,
    host,
    involutive,
    kalman,
    lie,
    linearization,
    lyapunov,
    model_following,
    nonnegative,
    singular,
    sliding,
)
from certify.kernel import schema as sc
from certify.kernel.errors import FormatError, Undecidable
from certify.kernel.numbers import budget, working_precision
from certify.kernel.obligations import Kind
from certify.kernel.verdict import DocumentVerdict, certificate, document, obligation

FORMAT, VERSION, MAX_FILE_BYTES = "certify-certificate", 2, 64 << 20


#: The kinds this kernel checks, each a row of its kind module (docs/kinds.md: adding a kind is a row here and
#: one in statements.THEOREMS).
KINDS: dict[str, Kind] = {
    "kalman": kalman.KIND, "observability": kalman.OBSERVABILITY,
    **dict.fromkeys(lyapunov.SPEC, lyapunov.KIND),
    "singular_perturbation": singular.KIND, "delay_margin": delay.KIND,
    "singular_perturbation_lyapunov": composite.KIND, "sliding_mode": sliding.KIND, "host": host.KIND,
    "relative_degree": lie.KIND, "linearizing_law": linearization.KIND,
    "feedback_linearizable": involutive.KIND, "model_following": model_following.KIND,
    "clearance_tube": clearance_tube.KIND, "sos": nonnegative.KIND}


def _envelope(doc: object) -> tuple[sc.System, list[dict[str, object]]]:
    """The parsed system and the certificates; FormatError messages start with the failing step."""
    try:
        d = sc.fields(doc, "", ("format", "version", "source", "system_hash", "system", "certificates"))
    except FormatError as e:
        raise FormatError(f"schema: {e}") from None
    if d["format"] != FORMAT:
        raise FormatError(f"format: expected '{FORMAT}', found {sc.describe(d['format'])}")
    if type(d["version"]) is not int or d["version"] != VERSION:
        raise FormatError(f"version: this kernel reads version {VERSION}, found {sc.describe(d['version'])}")
    try:
        sc.reject_floats(doc)
        if d["source"] is not None:  # where the system was read from: shown, not checked (docs/formats.md)
            src = sc.fields(d["source"], "source", ("file", "sha256"))
            sc.string(src["file"], "source.file"), sc.string(src["sha256"], "source.sha256")
        system = sc.read_system(d["system"], "system")
        recorded = sc.string(d["system_hash"], "system_hash")
        certs = sc.array(d["certificates"], "certificates", sc.MAX_ITEMS)
        ids = []
        for i, c in enumerate(certs):  # the envelope only; each checker reads the rest of its kind
            p = sc.join("certificates", i)
            f = sc.fields(c, p, ("id", "kind"), c.keys() if isinstance(c, dict) else ())
            ids.append(sc.string(f["id"], sc.join(p, "id")))
            sc.string(f["kind"], sc.join(p, "kind"))
            if ids[-1] in ids[:-1]:
                raise FormatError(f"{p}.id: duplicate id '{ids[-1]}'")
    except (FormatError, Undecidable) as e:  # Undecidable: the work budget is spent reading the system
        raise FormatError(f"schema: {e}") from None
    actual = sc.system_hash(d["system"])  # type: ignore[arg-type]
    if recorded != actual:
        raise FormatError(f"system_hash: recorded {recorded} but the embedded system hashes to {actual}")
    return system, certs  # type: ignore[return-value]


def verify_document(doc: object) -> DocumentVerdict:
    """Check a parsed certificate document (docs/formats.md).

    Parameters
    ----------
    doc : object
        The parsed JSON; any float in it is rejected.

    Returns
    -------
    DocumentVerdict
        ``rejected`` with ``error`` naming the step (``schema``, ``format``, ``version``, ``system_hash``)
        when the document itself is bad; else one verdict per certificate (an unknown kind is rejected).
    """
    raw = doc.get("system") if isinstance(doc, dict) else None
    name = raw.get("name") if isinstance(raw, dict) else None
    with working_precision(), budget():  # the work of one document is bounded (numbers.MAX_WORK)
        try:
            system, certs = _envelope(doc)
        except FormatError as e:
            return document(name if isinstance(name, str) else "", [], str(e))
        verdicts = []
        for i, c in enumerate(certs):
            cid, kind = str(c["id"]), str(c["kind"])
            if kind in KINDS:
                verdicts.append(KINDS[kind].check(c, system, sc.join("certificates", i)))
            else:
                detail = f"kind: unknown certificate kind '{kind}' (this kernel checks {', '.join(KINDS)})"
                verdicts.append(certificate(cid, kind, "", ("", ""), {},
                                            [obligation("kind", "exact", "rejected", detail)]))
    word = "next" if system.discrete else "der"
    dynamics = [f"{system.perturbation}*der {x} = {f}" if x in system.fast else f"{word} {x} = {f}"
                for x, f in zip(system.states, system.dynamics_text, strict=True)]
    return document(system.name, verdicts, None, str(doc["system_hash"]), dynamics)  # type: ignore[index]


def _unique(pairs: list[tuple[str, object]]) -> dict[str, object]:
    if len({k for k, _ in pairs}) < len(pairs):
        raise ValueError("duplicate key in an object")
    return dict(pairs)


def _no_constant(name: str) -> object:
    raise ValueError(f"{name} is not allowed")


def verify_file(path: str | os.PathLike[str]) -> DocumentVerdict:
    """Read a certificate file (UTF-8 JSON) and :func:`verify_document` it.

    Floats are read as ``Decimal`` so that they are rejected with their text; NaN, Infinity and duplicate
    keys are refused.

    Raises
    ------
    FormatError
        If the file cannot be read or is not JSON (with ``line`` and ``column`` when known).
    """
    try:
        if os.path.getsize(path) > MAX_FILE_BYTES:
            raise FormatError(f"file larger than {MAX_FILE_BYTES} bytes")
        text = Path(path).read_bytes().decode("utf-8")
    except OSError as e:
        raise FormatError(f"cannot read the file: {e.strerror}") from None
    except UnicodeDecodeError as e:
        raise FormatError(f"not UTF-8 text (byte {e.start})") from None
    try:
        doc = json.loads(text, parse_float=Decimal, parse_constant=_no_constant, object_pairs_hook=_unique)
    except json.JSONDecodeError as e:
        raise FormatError(f"invalid JSON: {e.msg}", e.lineno, e.colno) from None
    except (ValueError, RecursionError) as e:
        raise FormatError(f"invalid JSON: {e}") from None
    return verify_document(doc)
