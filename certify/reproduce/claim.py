"""What ``certify reproduce`` is made of: a published number as a :class:`Claim`, and how it is evaluated.

Each :class:`Claim` is a number a seed prints (transcribed as the claim to test, never as an expected
value) and a way to recompute it: from a kernel-verified certificate (:func:`equal`, :func:`within`), for
the internal consistency of a published table from the other numbers the seed prints beside it, in exact
rational arithmetic (:func:`follows`), by a function of the system files (:func:`row`), or not yet
(:func:`pending`). The verdict is ``reproduced`` when the recomputed value equals the published one (to
the printed digits), ``differs`` when it does not, and ``not_reproduced`` when certify could not
recompute it (not certified, not computed yet, or not defined by the text); every verdict but
``reproduced`` comes with the reason. One module per seed section lists its claims.
"""

from __future__ import annotations

import functools
import itertools
import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any

from certify.errors import InputError
from certify.results import VERIFIED, CertificateResult

SEED_000, SEED_001, SEED_002 = "seed 000", "seed 001", "seed 002"
SYSTEMS_DIR = Path(__file__).resolve().parents[2] / "systems"
PROOFS_DIR = SYSTEMS_DIR.parent / "proofs"


#: What a claim's evaluation returns: the recomputed value as text, the verdict, and why (empty when
#: there is nothing to add to ``reproduced``).
Outcome = tuple[str, str, str]
Evaluate = Callable[[CertificateResult | None], Outcome]


@dataclass(frozen=True)
class Claim:
    """A published number and how certify recomputes it.

    ``evaluate`` receives the verified certificate of the system of ``example`` in
    ``certify.reproduce.SYSTEMS`` (a seed module's ``SYSTEMS``), or ``None`` when the example has no
    system there: then the claim is recomputed from published numbers alone (internal consistency,
    :func:`follows`) or not recomputed yet (:func:`pending`). To recompute a pending claim from a
    certificate, add its system under the same ``example`` and make ``evaluate`` a :func:`within`.
    """

    source: str
    example: str
    quantity: str
    published: str
    evaluate: Evaluate


def _certified(cert: CertificateResult | None) -> CertificateResult:
    if cert is None:
        raise LookupError("a claim recomputed from a certificate needs its example in SYSTEMS")
    return cert


def equal(recompute: Callable[[CertificateResult], str], published: str) -> Evaluate:
    """An exact claim: reproduced when the recomputed text is the published one."""
    def evaluate(cert: CertificateResult | None) -> Outcome:
        value = recompute(_certified(cert))
        return value, "reproduced" if value == published else "differs", ""
    return evaluate


def computed(evaluate: Callable[[CertificateResult], Outcome]) -> Evaluate:
    """A claim evaluated on its example's verified certificate by ``evaluate``, which gives the whole
    outcome (an exact computation on what the certificate holds, with its own reason)."""
    return lambda cert: evaluate(_certified(cert))


def within(key: str, published: Fraction, slack: Fraction, why: str) -> Evaluate:
    """A published number: reproduced when it lies in the certified enclosure ``claims[key]`` (an
    interval of rationals) widened by ``slack`` (0 for an exact value, half a unit of the last printed
    digit for a decimal); ``why`` explains a difference (derived by hand, see the tests)."""
    def evaluate(cert: CertificateResult | None) -> Outcome:
        claim = _certified(cert).claims[key]
        if claim == "inf":
            return "+inf", "differs", why
        lo, hi = (Fraction(x) for x in claim)
        shown = outward(lo, hi)
        ok = lo - slack <= published <= hi + slack
        return shown, "reproduced" if ok else "differs", "" if ok else why
    return evaluate


def _decimal(units: int, digits: int) -> str:
    """The decimal text of ``units · 10^-digits``."""
    sign, units = "-" if units < 0 else "", abs(units)
    return f"{sign}{units // 10**digits}.{units % 10**digits:0{digits}d}"


def outward(lo: Fraction, hi: Fraction, digits: int = 8) -> str:
    """``[lo, hi]`` in decimals rounded outward, so that the text still encloses the value; a single
    value with a terminating decimal expansion of at most ``digits`` digits is shown exactly."""
    if lo == hi and (lo * 10**digits).denominator == 1:
        return _decimal(int(lo * 10**digits), digits).rstrip("0").rstrip(".")
    low, high = math.floor(lo * 10**digits), math.ceil(hi * 10**digits)
    return f"[{_decimal(low, digits)}, {_decimal(high, digits)}]"


@dataclass(frozen=True)
class Printed:
    """A decimal as a seed prints it; it stands for the interval of half a unit of its last digit."""

    text: str

    @property
    def digits(self) -> int:
        return len(self.text.partition(".")[2])

    @property
    def interval(self) -> tuple[Fraction, Fraction]:
        value, half = Fraction(self.text), Fraction(1, 2 * 10**self.digits)
        return value - half, value + half


def printed_range(formula: Callable[..., Fraction], inputs: tuple[Printed, ...]) -> tuple[Fraction, Fraction]:
    """The exact range of ``formula`` over the box of its inputs' intervals.

    ``formula`` must be monotone in each argument over the box (each one used here is, for positive
    arguments), so that its extremes are at corners of the box, all of which are evaluated exactly.
    """
    values = [formula(*corner) for corner in itertools.product(*(x.interval for x in inputs))]
    return min(values), max(values)


def follows(formula: Callable[..., Fraction], inputs: tuple[Printed, ...], published: Printed) -> Evaluate:
    """Internal consistency: does ``formula`` of the printed ``inputs`` give the printed ``published``?

    The tolerance rule: reproduced when the exact range of ``formula`` over the inputs' intervals
    (:func:`printed_range`; a single value when there are no inputs) meets the interval of ``published``, that
    is, they agree within half a unit of its last digit plus the propagated rounding of the inputs.
    """
    def evaluate(_: CertificateResult | None) -> Outcome:
        lo, hi = printed_range(formula, inputs)
        shown = outward(lo, hi, published.digits + 3)
        p_lo, p_hi = published.interval
        if lo <= p_hi and p_lo <= hi:
            return shown, "reproduced", ""
        source = "the printed inputs" if inputs else "exact inputs"
        return shown, "differs", _mismatch(lo, hi, published, source)
    return evaluate


def _mismatch(lo: Fraction, hi: Fraction, published: Printed, inputs: str) -> str:
    """Why a recomputed range ``[lo, hi]`` (positive) and a printed decimal disagree, in facts."""
    scale, digits = 10**published.digits, published.digits
    what = (f"from {inputs} the formula gives {outward(lo, hi, digits + 3)}, which the printed "
            f"{published.text} ± {_decimal(5, digits + 1)} does not meet")
    truncated = {math.floor(lo * scale), math.floor(hi * scale)}
    rounded = {math.floor(lo * scale + Fraction(1, 2)), math.floor(hi * scale + Fraction(1, 2))}
    if truncated == {Fraction(published.text) * scale} and len(rounded) == 1:
        return (f"{what}: the printed value is the recomputed one truncated to {digits} decimals; rounded "
                f"it is {_decimal(rounded.pop(), digits)}")
    ratio = Fraction(published.text) * 2 / (lo + hi)
    return f"{what}: the printed value is {float(ratio):.3g} times the recomputed one"


def pending(why: str) -> Evaluate:
    """A published number certify does not recompute (yet): ``not_reproduced``, and ``why``."""
    def evaluate(_: CertificateResult | None) -> Outcome:
        return "(not computed)", "not_reproduced", why
    return evaluate


def row(evaluate: Callable[[], Outcome]) -> Evaluate:
    """A claim's evaluation from one of the functions below; a row computed from the system files is
    ``not_reproduced``, with the one-line reason, if one does not load."""
    def run(_: object) -> Outcome:
        try:
            return evaluate()
        except InputError as e:
            return "(not computed)", "not_reproduced", f"a system file does not load: {e}"
    return run


@functools.lru_cache(maxsize=64)
def _verified(path: Path, kind: str, stamp: tuple[int, int]) -> tuple[dict[str, Any] | None, str]:
    """:func:`verified`, once per version of the file (``stamp``: its modification time and size), since
    several rows read the same proof. Only the certificates of ``kind`` are given to the kernel (each is
    checked on its own against the document's system), so a proof's other, costlier ones are not redone."""
    from certify.kernel.verify import verify_document  # the kernel only, as certify verify

    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
        certificates = [c for c in doc["certificates"] if c.get("kind") == kind]
    except (ValueError, TypeError, KeyError, AttributeError) as e:
        return None, f"{path.name}: not a certificate document ({type(e).__name__}: {e})"
    verdict = verify_document({**doc, "certificates": certificates})
    if verdict.error:
        return None, f"{path.name}: {verdict.error}"
    for raw, checked in zip(certificates, verdict.certificates, strict=True):
        if checked.verdict == VERIFIED:
            return raw, f"{path.name}, verified by the kernel"
    return None, f"{path.name} has no verified {kind} certificate"


def verified(path: Path, kind: str = "sliding_mode") -> tuple[dict[str, Any] | None, str]:
    """The first kernel-verified certificate of ``kind`` in the proof file ``path``, or why there is none."""
    if not path.is_file():
        return None, f"{path.name} is not generated yet"
    stat = path.stat()
    return _verified(path, kind, (stat.st_mtime_ns, stat.st_size))


#: A row's evaluation from a verified certificate (its JSON) and where the certificate came from.
FromProof = Callable[[dict[str, Any], str], Outcome]


def from_proof(name: str, kind: str) -> Callable[[FromProof], Callable[[], Outcome]]:
    """A row computed from the first verified certificate of ``kind`` in ``proofs/NAME.cert.json`` (read
    when the row is evaluated) and where it came from; ``not_reproduced`` when there is none."""
    def wrap(evaluate: FromProof) -> Callable[[], Outcome]:
        @functools.wraps(evaluate)
        def run() -> Outcome:
            cert, origin = verified(PROOFS_DIR / f"{name}.cert.json", kind)
            if cert is None:
                return "(not computed)", "not_reproduced", f"{origin}: its verified certificate is needed"
            return evaluate(cert, origin)
        return run
    return wrap
