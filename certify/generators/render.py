"""Quotients of the kernel's exact algebra written back as expressions the kernel's parser reads: how a
generator puts a law or a determinant it computed with the kernel's own Lie derivatives into a certificate.
The text is re-read and re-checked by the kernel; factoring only makes it readable."""

from __future__ import annotations

from flint import fmpq, fmpq_mpoly

from certify.kernel.algebra import Algebra, Quo


def _names(alg: Algebra) -> list[str]:
    """Each generator's text: cos(arg), sin(arg) for the atoms (an argument only uses earlier atoms), then
    the variables and pi."""
    names = ["?"] * (2 * alg.k) + list(alg.states) + ["pi"]
    for i, arg in enumerate(alg.args):
        text = _polynomial(names, arg[0])
        if not arg[1].is_one():
            text = f"({text})/({_polynomial(names, arg[1])})"
        names[2 * i], names[2 * i + 1] = f"cos({text})", f"sin({text})"
    return names


def _number(c: fmpq) -> str:
    return str(c.p) if c.q == 1 else f"{c.p}/{c.q}"


def _polynomial(names: list[str], p: fmpq_mpoly) -> str:
    terms = []
    for exps, c in p.terms():
        factors = [v if e == 1 else f"{v}^{e}" for v, e in zip(names, exps, strict=True) if e]
        if not factors:
            terms.append(_number(c))
        elif c in (1, -1):
            terms.append(("-" if c == -1 else "") + "*".join(factors))
        else:
            terms.append(f"{_number(c)}*" + "*".join(factors))
    text = " + ".join(terms) if terms else "0"
    return text.replace("+ -", "- ")


def polynomial_text(alg: Algebra, p: fmpq_mpoly) -> str:
    """p as a sum of terms, e.g. ``2*l*cos(beta)^2 - 1/3``."""
    return _polynomial(_names(alg), p)


def _factored(alg: Algebra, p: fmpq_mpoly) -> tuple[fmpq, list[str]]:
    """p's rational content and its factors' texts (``(…)^k``)."""
    content, factors = p.factor()
    out = []
    for f, k in factors:
        lead = f.leading_coefficient()  # monic factors: (nu + 9813/1000)^2, not (1000*nu + 9813)^2/10^6
        f, content = f * (1 / lead), content * lead**k
        text = polynomial_text(alg, f)
        if len(f) > 1:
            text = f"({text})"
        out.append(text if k == 1 else f"{text}^{k}")
    return content, out


def simplified(alg: Algebra, q: Quo) -> Quo:
    """n/d with n in normal form (modulo cos² + sin² = 1), the denominator's factors that reduce to a
    constant replaced by it, and those that divide n cancelled: equal to n/d wherever d ≠ 0."""
    n, d = alg.nf(q[0]), alg.one
    content, factors = q[1].factor()
    todo = [(f, k) for f, k in factors]
    while todo:
        f, k = todo.pop()
        g = alg.nf(f)
        if g.is_constant():
            n = n * (1 / g.leading_coefficient()) ** k
            continue
        if len(g) < len(f):  # a shorter normal form: its own factors instead
            c, more = g.factor()
            n = n * (1 / c) ** k
            todo += [(h, j * k) for h, j in more]
            continue
        for _ in range(k):
            quotient, remainder = divmod(n, f)
            if remainder.is_zero():
                n = quotient
            else:
                d = d * f
    return alg.q(n, d * content)


def quotient_text(alg: Algebra, q: Quo, factor: bool = True) -> str:
    """n/d as text, simplified and factored when ``factor``."""
    if not factor:
        num = polynomial_text(alg, q[0])
        return num if q[1].is_one() else f"({num})/({polynomial_text(alg, q[1])})"
    q = simplified(alg, q)
    cn, fn = _factored(alg, q[0])
    cd, fd = _factored(alg, q[1])
    c = cn / cd
    head = [] if c == 1 and fn else [f"({_number(c)})" if c < 0 or c.q != 1 else _number(c)]
    num = "*".join(head + fn) if (head or fn) else "1"
    return num if not fd else f"{num}/({'*'.join(fd)})"


def zero_set(alg: Algebra, q: Quo) -> tuple[list[str], list[str]]:
    """The equations of the zero set of n/d (one per factor of n) and of its poles (one per factor of d),
    after :func:`simplified`."""
    q = simplified(alg, q)
    zeros, poles = ([f"{polynomial_text(alg, f * (1 / f.leading_coefficient()))} = 0"
                     for f, _ in p.factor()[1]] for p in q)
    return zeros, poles
