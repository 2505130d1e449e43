"""The Model section's equations and closed loop, as a person reads them.

The canonical system has every ``let`` inlined, so arm_ik's θ̇2 or the Newton step of its estimator are
thousands of characters. The view therefore shows first what the system file wrote (its ``der``,
``newton`` and ``feedback`` lines, found by `certify.report.source`) and puts the expanded form the kernel
reads behind a ``<details>`` (HTML) or a pointer to the certificate file (PDF) when it is long.

The closed loop is the key information of a closed-loop certificate: every ``feedback`` law as written
(with the lets it uses), and every law a certificate generates (``linearizing_law``: u = α(x, v) and the
ψ of a dynamic extension) in its factored form (`certify.report.law`), each row collapsed when long with
an anchor (``law-K-N``) to its full text.
"""

from __future__ import annotations

from typing import Any

from certify.report.law import factor, skeleton
from certify.report.source import Statement, used_lets
from certify.report.text import expression_segments, verdict_class

#: An equation or law at most this long is shown in full where it stands.
SHORT = 160
#: At most this many characters of an expanded form are put in a report (the certificate has all of it).
MAX_EXPANDED = 6000
#: The PDF shows each named part of a generated law cut to this many characters.
PDF_PART = 240


def _segments(text: str) -> list[dict[str, Any]]:
    return expression_segments(text)


def _cut(text: str, limit: int = MAX_EXPANDED) -> tuple[str, bool]:
    """``text`` cut at ``limit`` characters (at a space when there is one near), and whether it was cut."""
    if len(text) <= limit:
        return text, False
    cut = text.rfind(" ", limit - 80, limit)
    return text[:cut if cut > 0 else limit] + " …", True


def _expanded(text: str, where: str) -> dict[str, Any]:
    """An expanded form: its segments (cut at `MAX_EXPANDED`), length, and where the rest is."""
    shown, cut = _cut(text)
    return {"segments": _segments(shown), "chars": _count(len(text)), "cut": cut, "where": where}


def _count(n: int) -> str:
    """A count as the reports write it: ``2 009``."""
    return f"{n:,}".replace(",", " ")


def _statements(system: dict[str, Any]) -> list[Statement]:
    out = []
    for s in system.get("statements") or []:
        if isinstance(s, dict):
            names = tuple(str(n) for n in s.get("names") or ())
            out.append(Statement(str(s.get("keyword") or ""), names, str(s.get("rhs") or ""),
                                 str(s.get("text") or ""), str(s.get("where") or "")))
    return out


def _let_segments(rhs: str) -> list[dict[str, Any]]:
    """A let's right-hand side, ``expr`` or ``expr with x = a, y = b``, split for display."""
    expr, sep, assignments = rhs.partition(" with ")
    if not sep:
        return _segments(rhs)
    return [*_segments(expr), {"text": " with "}, *_segments(assignments)]


def _let_rows(lets: list[Statement]) -> list[list[Any]]:
    return [[s.names[0] if s.names else "", _let_segments(s.rhs), s.where] for s in lets]


def dynamics_view(system: dict[str, Any]) -> dict[str, Any]:
    """The equations of the Model section and the lets the written lines use.

    Returns
    -------
    dict
        ``entries``: per state (or per ``newton`` line) ``{"kind": "equation" | "newton", "lhs",
        "rhs" (segments: as the kernel reads it, when short), "written" (segments of the file's line,
        when the expanded form is long), "where", "expanded"}``, and ``lets``: ``[[name, segments,
        where], ...]`` of every let a written line uses.
    """
    statements = _statements(system)
    lets = {s.names[0]: s for s in statements if s.keyword == "let" and s.names}
    der = {s.names[0]: s for s in statements if s.keyword in ("der", "next") and len(s.names) == 1}
    newton = [s for s in statements if s.keyword == "newton"]
    eps = str(system.get("perturbation") or "ε")
    shown: list[str] = []
    entries: list[dict[str, Any]] = []
    done: set[str] = set()
    for lhs, rhs in system.get("equations") or []:
        lhs, rhs = str(lhs), str(rhs)
        state = lhs.rsplit(" ", 1)[-1]
        if state in done:
            continue
        block = next((s for s in newton if state in s.names), None)
        if block is not None and len(rhs) > SHORT:
            rows = [[str(left), _expanded(str(right), "system.dynamics")]
                    for left, right in system.get("equations") or []
                    if str(left).rsplit(" ", 1)[-1] in block.names]
            done.update(block.names)
            shown.append(block.rhs)
            entries.append({"kind": "newton", "lhs": f"{eps}·d/dt ({', '.join(block.names)})",
                            "written": _segments(block.rhs), "where": block.where, "rows": rows})
            continue
        done.add(state)
        if len(rhs) <= SHORT:
            entries.append({"kind": "equation", "lhs": lhs, "rhs": _segments(rhs), "written": [], "where": "",
                            "expanded": {}})
            continue
        line = der.get(state)
        written = line.rhs if line is not None and line.rhs != rhs else ""
        if written:
            shown.append(written)
        preview, _ = _cut(rhs, 110)
        entries.append({"kind": "equation", "lhs": lhs, "rhs": [] if written else _segments(preview),
                        "written": _segments(written) if written else [], "where": line.where if line else "",
                        "expanded": _expanded(rhs, "system.dynamics")})
    for law in statements:
        if law.keyword == "feedback":
            shown.append(law.rhs)
    used = used_lets(" ".join(shown), lets)
    return {"entries": entries, "lets": _let_rows(used)}


def _written_laws(system: dict[str, Any]) -> list[dict[str, Any]]:
    """The system's own ``feedback`` laws: the file's line, and what the kernel reads when it differs."""
    statements = _statements(system)
    lines = {s.names[0]: s for s in statements if s.keyword == "feedback" and s.names}
    lets = {s.names[0]: s for s in statements if s.keyword == "let" and s.names}
    out = []
    for name, expanded in system.get("feedback") or []:
        name, expanded = str(name), str(expanded)
        line = lines.get(name)
        written = line.rhs if line is not None else expanded
        differs = " ".join(written.split()) != " ".join(expanded.split())
        out.append({"input": name, "written": _segments(written), "where": line.where if line else "",
                    "lets": _let_rows(used_lets(written, lets)) if line is not None else [],
                    "expanded": _expanded(expanded, "system.feedback") if differs else {}})
    return out


def _law_row(name: str, text: str, variables: list[str], tag: str, anchor: str, path: str) -> dict[str, Any]:
    """One generated law: ``name = skeleton`` with its named parts, and the full text behind them."""
    factored = factor(text, variables)
    parts: list[tuple[str, str]] = []
    if factored is None:
        form = text
    else:
        form, parts = skeleton(factored, tag, variables)
    short = len(text) <= SHORT
    return {"name": name, "skeleton": _segments(form if not short else text), "long": not short,
            "parts": [] if short else [[p, _segments(t), _count(len(t)), _segments(_cut(t, PDF_PART)[0])]
                                       for p, t in parts],
            "full": _expanded(text, path), "anchor": anchor, "factored": factored is not None and not short}


def _generated(certificates: list[dict[str, Any]], inputs: list[str]) -> list[dict[str, Any]]:
    """Laws that certificates generate (``linearizing_law`` with a ``law``), each row with an anchor."""
    out = []
    for k, cert in enumerate(certificates):
        inst = cert.get("instantiation") or {}
        law = inst.get("law")
        if cert.get("kind") != "linearizing_law" or not isinstance(law, dict):
            continue
        new = [str(v) for v in law.get("inputs") or []]
        ext = inst.get("extension") if isinstance(inst.get("extension"), dict) else None
        names = [str(ext.get("input_name")) if ext and u == ext.get("input") else u for u in inputs]
        rows = []
        extension: dict[str, Any] = {}
        if ext is not None:
            states = [str(s) for s in ext.get("states") or []]
            others = [u for u in inputs if u != ext.get("input")]
            chain = " → ".join([*states, str(ext.get("input_name"))])
            extension = {"input": str(ext.get("input")), "states": ", ".join(states),
                         "new_input": str(ext.get("input_name")), "chain": chain,
                         "row": _law_row(f"{ext.get('input')} = ψ", str(ext.get("law") or ""),
                                         [*others, *states[:1]], "ψ", f"law-{k + 1}-psi",
                                         "instantiation.extension.law")}
        for j, text in enumerate(law.get("u") or []):
            name = names[j] if j < len(names) else f"u[{j}]"
            rows.append(_law_row(name, str(text), new, str(j + 1), f"law-{k + 1}-{j + 1}",
                                 f"instantiation.law.u[{j}]"))
        verdict = str(cert.get("verdict") or "unknown")
        out.append({"id": str(cert.get("id") or ""), "card": f"cert-{k + 1}", "verdict": verdict,
                    "class": verdict_class(verdict), "inputs": ", ".join(new), "rows": rows,
                    "extension": extension})
    return out


def closed_loop_view(system: dict[str, Any], certificates: list[dict[str, Any]]) -> dict[str, Any]:
    """The Closed loop part of the Model section.

    Returns
    -------
    dict
        ``laws`` (the file's ``feedback`` laws, `_written_laws`), ``generated`` (laws certificates
        generate, `_generated`) and ``open`` (a sentence when there is neither: what the certificates
        are about).
    """
    inputs = [str(u) for u in system.get("inputs") or []]
    laws = _written_laws(system)
    generated = _generated(certificates, inputs)
    given = {law["input"] for law in laws}
    missing = [u for u in inputs if u not in given]
    if laws or generated:
        note = (f"The closed loop is the dynamics above with {', '.join(sorted(given))} replaced by "
                f"{'its law' if len(given) == 1 else 'their laws'}"
                + (f"; {', '.join(missing)} {'has' if len(missing) == 1 else 'have'} no law in the file."
                   if missing and laws else ".") if laws else "")
    elif inputs:
        note = "No feedback law: the certificates are about the open-loop dynamics, with the inputs free."
    else:
        note = "The system has no inputs: the dynamics above are the closed loop."
    return {"laws": laws, "generated": generated, "note": note}


__all__ = ["SHORT", "closed_loop_view", "dynamics_view"]
