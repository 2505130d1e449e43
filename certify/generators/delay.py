"""Delay-margin certificates: the largest delay T* of the feedback law u = k(x) keeping the linearization
at x* stable, from the imaginary-axis crossings of p(s) + q(s)e^{−sT}.

The polynomials p, q and F(w) = |p(j√w)|² − |q(j√w)|² are the kernel's
(:mod:`certify.kernel.delay`); this module isolates the positive roots of F by rational intervals
(python-flint's complex roots, then checked by Sturm counts) and rounds the kernel's enclosure of T*
outwards to about ten significant digits. A floating-point T* (numpy) is kept as evidence.
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

import numpy as np
import sympy
from flint import fmpq, fmpq_mat, fmpq_poly

from certify.dsl import CertificateRequest, System
from certify.generators.base import Generated, GenerationFailed, certificate_id
from certify.generators.closed_loop import eigenvalue_text, equilibrium_state, request_error, where
from certify.generators.exact import matrix_entries, rational_string
from certify.generators.kalman import linearization
from certify.generators.singular import positive_roots
from certify.kernel.delay import crossing, crossing_polynomial, quasi_polynomial
from certify.kernel.numbers import bounds
from certify.kernel.roots import count_roots, hurwitz_failure

THEOREM = {
    "name": "Delay margin by imaginary-axis crossings",
    "citation": "For a retarded quasi-polynomial p(s) + q(s)e^{−sT} with p + q Hurwitz, the roots stay in "
    "Re s < 0 until the least T > 0 at which one reaches the imaginary axis at s = jω, |p(jω)| = |q(jω)| "
    "(K. Walton, J. E. Marshall, IEE Proc. D 134 (1987) 101–107; K. Gu, V. L. Kharitonov, J. Chen, Stability "
    "of Time-Delay Systems, Birkhäuser 2003, §2.3); seed 001, the computation-delay comparison (28)",
}
OBLIGATIONS = ("equilibrium", "linearization", "stable_without_delay", "crossings", "delay_margin")
DIGITS = 10  # significant digits of the claimed enclosure of T*


def _fmpq_mat(m: sympy.Matrix) -> fmpq_mat:
    return fmpq_mat(m.rows, m.cols, [fmpq(int(e.p), int(e.q)) for e in m])


def _isolate(f: fmpq_poly) -> list[tuple[fmpq, fmpq]]:
    """Rational intervals (lo, hi], each holding exactly one positive root of ``f``, in increasing order."""
    out = []
    for r in positive_roots(f):
        width = Fraction(r) * Fraction(1, 10**12)
        lo, hi = Fraction(r) - width, Fraction(r) + width
        interval = fmpq(lo.numerator, lo.denominator), fmpq(hi.numerator, hi.denominator)
        if count_roots(f, *interval) != 1:
            raise GenerationFailed(f"could not isolate the crossing ω² ≈ {r:.12g} of F(w) = {f.str(var='w')}")
        out.append(interval)
    if count_roots(f, fmpq(0), None) != len(out):
        raise GenerationFailed(f"the positive roots of F(w) = {f.str(var='w')} were not all found")
    return out


def _outwards(lo: fmpq, hi: fmpq) -> list[str]:
    """[lo, hi] widened to decimals of about ``DIGITS`` significant digits."""
    unit = Fraction(10) ** (math.floor(math.log10(float(hi))) - DIGITS + 1)
    a = Fraction(int(lo.p), int(lo.q)) / unit
    b = Fraction(int(hi.p), int(hi.q)) / unit
    return [rational_string(math.floor(a) * unit), rational_string(math.ceil(b) * unit)]


def _float_margin(p: fmpq_poly, q: fmpq_poly, roots: list[tuple[fmpq, fmpq]]) -> float | None:
    """T* in floating point (numpy), as evidence."""
    times = []
    for lo, _ in roots:
        w = math.sqrt(float(lo))
        ratio = complex(np.polyval([float(c) for c in q.coeffs()[::-1]], 1j * w)
                        / np.polyval([float(c) for c in p.coeffs()[::-1]], 1j * w))
        times.append((math.pi + np.angle(ratio)) / w)
    return min(times) if times else None


def generate(system: System, request: CertificateRequest) -> Generated:
    """The ``delay_margin`` certificate at the requested equilibrium (null: a linear system)."""
    if system.fast:
        raise request_error(request, "delay_margin is about ẋ = f(x, u), but the system is singularly "
                                     "perturbed")
    if len(system.inputs) != 1 or system.inputs[0].name not in system.feedback:
        raise request_error(request, "delay_margin needs exactly one input, with a feedback law "
                                     "('feedback u = ...')")
    if request.at is None and not system.is_linear():
        raise request_error(request, "'certificate delay_margin' on a nonlinear system needs "
                                     "'at EQUILIBRIUM'")
    a, b = linearization(system, request.at)
    law = sympy.Matrix([system.feedback[system.inputs[0].name]]).xreplace(system.parameter_values())
    k = law.jacobian(list(system.states)).xreplace(equilibrium_state(system, request))
    if not all(e.is_Rational for e in (*a, *b, *k)):
        raise GenerationFailed(f"the linearization at {where(request)} is not rational: the kernel decides "
                               "the crossings exactly only for rational A, B, K")
    p, q = quasi_polynomial(_fmpq_mat(a), _fmpq_mat(b), _fmpq_mat(k))
    if hurwitz_failure(p + q) is not None:
        raise GenerationFailed(f"the loop at {where(request)} is not stable without delay (eigenvalues of "
                               f"A + BK: {eigenvalue_text(np.array((a + b * k).evalf(), dtype=float))})")
    f = crossing_polynomial(p, q)
    roots = _isolate(f)
    margin = None
    if roots:
        ends = [bounds(crossing(f, lo, hi, p, q)[1]) for lo, hi in roots]
        margin = _outwards(min(e[0] for e in ends), min(e[1] for e in ends))
    crossings = [[rational_string(Fraction(int(x.p), int(x.q))) for x in r] for r in roots]
    certificate = {
        "id": certificate_id(request),
        "kind": "delay_margin",
        "theorem": THEOREM,
        "instantiation": {"equilibrium": request.at, "A": matrix_entries(a), "B": matrix_entries(b),
                          "K": matrix_entries(k), "crossings": crossings, "delay_margin": margin},
        "claims": {"delay_margin": "inf" if margin is None else margin},
        "obligations": [{"name": o, "method": "exact" if o != "delay_margin" else "rigorous", "hint": {}}
                        for o in OBLIGATIONS],
    }
    evidence: dict[str, Any] = {"p": p.str(var="s"), "q": q.str(var="s"), "F": f.str(var="w"),
                                "float_delay_margin": _float_margin(p, q, roots)}
    return Generated(certificate, evidence)
