"""Result objects of ``certify.check``: what was proved, what was observed, and how to show it."""

from __future__ import annotations

import html
from dataclasses import dataclass, field
from typing import Any

VERIFIED, REJECTED, INCONCLUSIVE = "verified", "rejected", "inconclusive"


def combine(verdicts: list[str]) -> str:
    """The verdict of a whole: rejected if any part is, verified only if every part is."""
    if REJECTED in verdicts:
        return REJECTED
    return VERIFIED if verdicts and all(v == VERIFIED for v in verdicts) else INCONCLUSIVE


def headline(verdict: str, statement: str, obligations: list[dict[str, str]] | None = None) -> str:
    """What a reader sees first of a certificate: ``proved: STATEMENT`` when the kernel verified it, else
    the first failing hypothesis — the first obligation with the certificate's verdict, whose detail names
    it (``not proved (rejected): equilibrium: f_v = -1 ≠ 0 at …``) — or, without one, what was not proved
    (the reports word report dicts the same way)."""
    if verdict == VERIFIED:
        return f"proved: {statement}" if statement else "verified (no statement recorded)"
    first = next((o for o in obligations or [] if o.get("verdict") == verdict), None)
    if first is not None:
        return f"not proved ({verdict}): {first['detail']}"
    return f"not proved ({verdict}): {statement}" if statement else f"nothing proved ({verdict})"


@dataclass
class CertificateResult:
    """One certificate with the kernel's verdict on it and the floating-point evidence beside it."""

    id: str
    kind: str
    theorem: str
    citation: str
    verdict: str
    claims: dict[str, Any]
    obligations: list[dict[str, str]]
    instantiation: dict[str, Any]
    evidence: dict[str, Any] = field(default_factory=dict)
    plots: list[dict[str, str]] = field(default_factory=list)
    contradicted: bool = False
    statement: str = ""
    conclusion: str = ""

    def summary(self) -> dict[str, Any]:
        """The entry of the ``--json`` summary (``contradicted``: simulation refuted a verified claim)."""
        return {"id": self.id, "kind": self.kind, "theorem": self.theorem, "verdict": self.verdict,
                "statement": self.statement, "conclusion": self.conclusion, "headline": self.headline,
                "claims": self.claims, "obligations": self.obligations, "evidence": self.evidence,
                "contradicted": self.contradicted}

    @property
    def headline(self) -> str:
        """What a reader sees first: ``proved: STATEMENT`` when verified, else what was not proved."""
        return headline(self.verdict, self.statement, self.obligations)

    def __repr__(self) -> str:
        claims = ", ".join(f"{k}={v!r}" for k, v in self.claims.items())
        return f"<{self.id}: {self.verdict} — {claims}>"

    def _repr_html_(self) -> str:
        rows = "".join(
            f"<tr><td>{html.escape(o['name'])}</td><td>{html.escape(o['method'])}</td>"
            f"<td>{html.escape(o['verdict'])}</td><td>{html.escape(o['detail'])}</td></tr>"
            for o in self.obligations)
        claims = "".join(f"<tr><td>{html.escape(k)}</td><td>{html.escape(str(v))}</td></tr>"
                         for k, v in self.claims.items())
        return (f"<div><b>{html.escape(self.id)}</b> ({html.escape(self.theorem)}): "
                f"<b>{html.escape(self.verdict)}</b><table>{claims}</table>"
                f"<table><tr><th>obligation</th><th>method</th><th>verdict</th><th>detail</th></tr>"
                f"{rows}</table></div>")


@dataclass
class CheckResult:
    """The outcome of checking one system: its certificate document and a verdict per certificate.

    Attributes
    ----------
    name, file : str
        The system's name and source file.
    document : dict
        The certificate file's content (what ``write`` saves to ``proofs/NAME.cert.json``).
    certificates : list of CertificateResult
    timings : dict
        Seconds spent parsing, generating and in the kernel.
    report : dict
        The data the HTML and PDF reports are rendered from.
    """

    name: str
    file: str
    document: dict[str, Any]
    certificates: list[CertificateResult]
    timings: dict[str, float]
    report: dict[str, Any] = field(default_factory=dict)

    @property
    def verdict(self) -> str:
        """``verified`` when every certificate is, ``rejected`` when one is, else ``inconclusive``."""
        return combine([c.verdict for c in self.certificates])

    @property
    def contradicted(self) -> bool:
        """Whether simulation contradicted a certificate the kernel verified (a bug in certify)."""
        return any(c.contradicted for c in self.certificates)

    @property
    def headline(self) -> str:
        """The system at a glance: how many certificates the kernel verified, and what they proved in the
        kernel's short words, e.g. ``1 certificate verified; proved: not controllable``."""
        n = len(self.certificates)
        proved = [c.conclusion or c.statement for c in self.certificates if c.verdict == VERIFIED]
        if n == 0:
            return "no certificate: nothing proved"
        count = f"{n} certificate{'s' * (n > 1)} verified" if len(proved) == n else \
            f"{len(proved)} of {n} certificates verified" + "".join(
                f", {k} {v}" for v in (REJECTED, INCONCLUSIVE)
                for k in [sum(c.verdict == v for c in self.certificates)] if k)
        return count + (f"; proved: {', '.join(proved)}" if proved else "; nothing proved")

    @property
    def warnings(self) -> list[str]:
        """Every warning of the evidence (e.g. float and exact ranks that disagree)."""
        return [f"{c.id}: {w}" for c in self.certificates for w in c.evidence.get("warnings", [])]

    def summary(self) -> dict[str, Any]:
        """The entry of the ``--json`` summary."""
        return {"name": self.name, "file": self.file, "verdict": self.verdict, "headline": self.headline,
                "certificates": [c.summary() for c in self.certificates]}

    def __repr__(self) -> str:
        inner = "\n  ".join(repr(c) for c in self.certificates)
        return f"<CheckResult {self.name}: {self.verdict}\n  {inner}>"

    def _repr_html_(self) -> str:
        cards = "".join(c._repr_html_() for c in self.certificates)
        return (f"<div><h3>{html.escape(self.name)}: {html.escape(self.verdict)}</h3>"
                f"<p>{html.escape(self.file)}</p>{cards}</div>")
