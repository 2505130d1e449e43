"""Turn the CLI's report dict into view data shared by the HTML and PDF renderers.

Every scalar in the view is a string or a flag (no floats, no ``None``), so the HTML
template and the typst template only lay text out and never format numbers themselves, and the
view serialises to JSON that typst reads as data (never as markup).

Generic values are viewed by `certify.report.values`, plots and simulation evidence by
`certify.report.simulation` (SVG cleaned by `certify.report.svg`), covers by `certify.report.cover` and the
closed loop by `certify.report.closed_loop`.
"""

from __future__ import annotations

import re
from typing import Any

from certify.report.closed_loop import closed_loop_view, dynamics_view
from certify.report.cover import cover_view, family_view, is_cover_key, is_family_key
from certify.report.simulation import plots_view, simulation_view
from certify.report.text import VERDICTS, expression_segments, shorten, verdict_class
from certify.report.values import MAX_INLINE_ITEMS, scalar_text, value_view
from certify.results import headline

_SAFE_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")

#: A headline of a certificate that is not verified is cut to this many characters.
MAX_HEADLINE = 320

_PROVENANCE_LABELS = {
    "certify_version": "certify version",
    "python": "Python",
    "dependencies": "dependencies",
    "certificate_file": "certificate file",
    "certificate_hash": "certificate hash",
    "system_hash": "system hash",
}


def report_name(report: dict[str, Any]) -> str:
    """Return the system name used for the report file names.

    Parameters
    ----------
    report : dict
        The CLI's report dict.

    Returns
    -------
    str
        ``report["system"]["name"]``.

    Raises
    ------
    ValueError
        If the name is missing or could leave the output folder (a path separator, a leading dot).
    """
    name = str((report.get("system") or {}).get("name") or "")
    if not _SAFE_NAME.fullmatch(name):
        raise ValueError(f"report: system name {name!r} is not a safe file name")
    return name


def _pairs(items: Any) -> list[list[Any]]:
    """``[[name, expr], ...]`` as ``[[name, segments], ...]``."""
    return [[str(name), expression_segments(str(expr))] for name, expr in items or []]


def _system_view(system: dict[str, Any], certificates: list[dict[str, Any]]) -> dict[str, Any]:
    """The model section: identification, variables, parameters, equations, closed loop, equilibria."""
    equilibria = [
        {"name": str(eq.get("name") or "—"), "state": _pairs(eq.get("state")),
         "input": _pairs(eq.get("input"))}
        for eq in system.get("equilibria") or []
    ]
    dynamics = dynamics_view(system)
    return {
        "name": str(system.get("name") or ""),
        "title": str(system.get("title") or system.get("name") or "untitled system"),
        "source": str(system.get("source") or ""),
        "file": str(system.get("file") or ""),
        "hash": str(system.get("hash") or ""),
        "states": [str(s) for s in system.get("states") or []],
        "inputs": [str(u) for u in system.get("inputs") or []],
        "parameters": _pairs(system.get("parameters")),
        "equations": _pairs(system.get("equations")),
        "dynamics": dynamics["entries"],
        "lets": dynamics["lets"],
        "closed_loop": closed_loop_view(system, certificates),
        "equilibria": equilibria,
    }


def _monomial(exponents: Any, names: list[str]) -> str:
    """A basis monomial ``[2, 1]`` over the states as ``x1^2*x2`` (``1`` for the constant)."""
    factors = [n if e == 1 else f"{n}^{e}" for n, e in zip(names, exponents, strict=False)
               if isinstance(e, int) and e > 0]
    return "*".join(factors) or "1"


def _instantiation_entry(key: str, value: Any, frames: dict[str, Any], kind: str, index: int,
                         states: list[str]) -> dict[str, Any]:
    """An instantiation value's view: covers are summarised (one, or a list of them, over their frames),
    a Gram hint names its monomials, a generated law points to the closed loop where it is shown."""
    frame = frames.get(key)
    if is_cover_key(key) and isinstance(value, list | str):
        return cover_view(value, frame)
    if is_family_key(key) and isinstance(value, list):
        family = frame if isinstance(frame, dict) else {}
        return family_view(value, family.get("family"), str(family.get("what") or ""))
    if kind == "linearizing_law" and key in ("law", "extension") and isinstance(value, dict):
        if key == "law":
            chars = sum(len(str(u)) for u in value.get("u") or [])
            count = f"{chars:,}".replace(",", " ")
            text = (f"u = α(x, v) with new inputs {', '.join(str(v) for v in value.get('inputs') or [])} "
                    f"({count} characters): shown in its factored form under Closed loop")
            return {"type": "link", "text": text, "href": f"#law-{index + 1}-1"}
        states = [str(x) for x in value.get("states") or []] or ["ν"]
        text = (f"{value.get('input')} = ψ, solved from y{value.get('output')}^({value.get('order')}) = "
                f"{states[0]}, with the chain {', '.join(states)} → {value.get('input_name')} (a new input): "
                "shown under Closed loop")
        return {"type": "link", "text": text, "href": f"#law-{index + 1}-psi"}
    if kind == "model_following" and key == "mismatch" and isinstance(value, dict):
        region = value.get("region") if isinstance(value.get("region"), dict) else {}
        ext = value.get("extension")
        return value_view({
            **{k: value[k] for k in ("parameter", "actual", "bounds", "gamma", "sqrt_p_e") if k in value},
            "region": ", ".join(f"{x} ∈ [{', '.join(map(str, b))}]" for x, b in region.items()),
            "outputs, extension": f"{len(value.get('outputs') or [])} outputs"
            + (f", {ext.get('input')} = ψ" if isinstance(ext, dict) else "") + " (the linearizing law's)"})
    if isinstance(value, dict) and set(value) == {"basis", "gram"} and isinstance(value["basis"], list):
        monomials = [expression_segments(_monomial(e, states)) for e in value["basis"][:MAX_INLINE_ITEMS]]
        left = max(len(value["basis"]) - MAX_INLINE_ITEMS, 0)
        return {"type": "gram", "monomials": monomials, "more": str(left),
                "gram": value_view(value["gram"], 1)}
    return value_view(value)


def _certificate_view(cert: dict[str, Any], index: int = 0,
                      states: list[str] | None = None) -> dict[str, Any]:
    """One certificate card; ``theorem`` may be a name or the file's ``{"name", "citation"}``.

    ``cert["cover_frames"]`` (optional) maps an instantiation key holding a cover to the box it
    covers (see `certify.report.cover.cover_view`). A claim equal to the instantiation's entry of
    the same name is listed in ``claims_as_instantiated`` rather than shown twice.
    """
    theorem = cert.get("theorem")
    citation = cert.get("citation")
    if isinstance(theorem, dict):
        citation = citation or theorem.get("citation")
        theorem = theorem.get("name")
    evidence = dict(cert.get("evidence") or {})
    warnings = evidence.pop("warnings", None) or []
    obligations = [
        {"name": str(ob.get("name") or ""), "method": str(ob.get("method") or ""),
         "verdict": str(ob.get("verdict") or "unknown"), "class": verdict_class(ob.get("verdict")),
         "detail": str(ob.get("detail") or "")}
        for ob in cert.get("obligations") or []
    ]
    verdict = str(cert.get("verdict") or "unknown")
    statement = str(cert.get("statement") or "")
    frames = cert.get("cover_frames") or {}
    instantiation = cert.get("instantiation") or {}
    claims = cert.get("claims") or {}
    as_instantiated = [str(k) for k, v in claims.items() if k in instantiation and instantiation[k] == v]
    return {
        "id": str(cert.get("id") or ""),
        "kind": str(cert.get("kind") or ""),
        "theorem": str(theorem or ""),
        "citation": str(citation or ""),
        "verdict": verdict,
        "class": verdict_class(verdict),
        "statement": statement,
        "headline": _card_headline(cert, verdict, statement),
        "instantiation": [[str(k), _instantiation_entry(str(k), v, frames, str(cert.get("kind") or ""), index,
                                                         states or [])]
                          for k, v in instantiation.items()],
        "claims": [[str(k), value_view(v)] for k, v in claims.items() if k not in as_instantiated],
        "claims_as_instantiated": as_instantiated,
        "obligations": obligations,
        "evidence": [[str(k), value_view(v)] for k, v in evidence.items()],
        "warnings": [scalar_text(w) for w in warnings],
        "trusted": str(cert.get("trusted") or ""),
        "checked": str(cert.get("checked") or ""),
        "simulation": simulation_view(cert.get("simulation"), cert.get("verdict")),
        "plots": plots_view(cert.get("plots"), f"c{index}p"),
    }


def _card_headline(cert: dict[str, Any], verdict: str, statement: str) -> str:
    """The card's headline; when not verified, the first failing hypothesis cut to `MAX_HEADLINE` characters
    (the obligations table below has its whole detail)."""
    text = str(cert.get("headline") or headline(verdict, statement, cert.get("obligations") or []))
    if verdict == "verified":
        return text
    return shorten(text, MAX_HEADLINE, " (the obligations below have it all)")


def _provenance_rows(provenance: dict[str, Any]) -> list[list[Any]]:
    """Provenance as ``[label, value]`` rows: known keys first, in a fixed order, then the rest."""
    keys = [k for k in _PROVENANCE_LABELS if k in provenance]
    keys += [k for k in provenance if k not in _PROVENANCE_LABELS]
    return [[_PROVENANCE_LABELS.get(k, str(k)), value_view(provenance[k])] for k in keys]


def build_view(report: dict[str, Any]) -> dict[str, Any]:
    """Prepare the view data of a report.

    Parameters
    ----------
    report : dict
        The CLI's report dict (``system``, ``verdict``, ``certificates``, ``scenarios``,
        ``provenance``, optionally ``headline`` and ``certificate_href``); any part may be missing
        or empty. A certificate may carry ``statement``, ``headline``, ``plots`` (``[{"title",
        "svg"}]``), ``simulation`` (the evidence of certify.simulate, or ``{"skipped": reason}``)
        and ``cover_frames``.

    Returns
    -------
    dict
        ``system`` (with ``dynamics``, ``lets`` and ``closed_loop``: `certify.report.closed_loop`),
        ``verdict``, ``class`` (its style class), ``summary`` (certificates per
        verdict, in words), ``headline`` (``report["headline"]``, else the summary and what was
        proved), ``certificate_file`` and ``certificate_href`` (a link to it), ``certificates``,
        ``scenarios`` (plots), ``contradicted`` (ids of the certificates a simulation contradicts),
        ``provenance`` rows and ``version``; all of it JSON-serialisable, with strings and flags
        as the only scalars.
    """
    system = report.get("system") or {}
    states = [str(x) for x in system.get("states") or []]
    raw = [c if isinstance(c, dict) else {} for c in report.get("certificates") or []]
    certificates = [_certificate_view(c, k, states) for k, c in enumerate(raw)]
    counts = {v: sum(c["class"] == v for c in certificates) for v in (*VERDICTS, "unknown")}
    summary = ", ".join(f"{n} {v}" for v, n in counts.items() if n)
    plural = "" if len(certificates) == 1 else "s"
    summary = f"{len(certificates)} certificate{plural}" + (f": {summary}" if summary else "")
    provenance = report.get("provenance") or {}
    return {
        "system": _system_view(system, raw),
        "verdict": str(report.get("verdict") or "unknown"),
        "class": verdict_class(report.get("verdict")),
        "summary": summary,
        "headline": str(report.get("headline") or _system_headline(summary, certificates)),
        "certificate_file": str(provenance.get("certificate_file") or ""),
        "certificate_href": str(report.get("certificate_href") or ""),
        "certificates": certificates,
        "scenarios": plots_view(report.get("scenarios"), "s"),
        "contradicted": [c["id"] for c in certificates if c["simulation"] and c["simulation"]["contradicts"]],
        "provenance": _provenance_rows(provenance),
        "version": str(provenance.get("certify_version") or ""),
    }


def _system_headline(summary: str, certificates: list[dict[str, Any]]) -> str:
    """The system's summary line when the report has none: the counts, then what was proved."""
    proved = [c["statement"] for c in certificates if c["verdict"] == "verified" and c["statement"]]
    return summary + (f"; proved: {'; '.join(proved)}" if proved else "")
