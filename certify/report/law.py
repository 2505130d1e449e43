"""A long control law in a form a person can read: its terms grouped by the inputs it is affine in.

A generated law (the crane's u = α(x, v), or ψ of a dynamic extension) is a quotient whose numerator is
a long sum, affine in a few variables (the new inputs v_j). Its *factored form* keeps every term of the
certificate's text and only regroups them::

    u1 = (c11·v1 + c13·v3 + b1) / d1,   c11 = …, c13 = …, b1 = …, d1 = …

Nothing is simplified (no algebra: the text is cut at its top-level operators, with the kernel grammar's
tokens), so each coefficient is the sum of the certificate's own terms, and multiplying out gives back
the same terms in another order. A law that is not of that shape (a variable inside a power or a
parenthesis of a term) is shown as it is.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

_TOKEN = re.compile(r"\d+(?:\.\d+)?|[A-Za-z_][A-Za-z0-9_]*|\S")
_BEFORE_UNARY = {"+", "-", "*", "/", "^", "("}
#: Coefficients, rests and denominators at most this long are written in place rather than named.
INLINE_CHARS = 28
INLINE_DENOMINATOR_CHARS = 64


@dataclass(frozen=True)
class Factored:
    """``sign·prefactor·(Σ groups[j].coefficient·groups[j].variable + rest) / denominator``.

    ``sign`` is ``"-"`` or ``""``; ``prefactor``, ``rest`` and ``denominator`` are texts, ``""`` when
    absent; ``groups`` are ``(variable, coefficient)`` pairs in the order of the variables given.
    """

    sign: str
    prefactor: str
    groups: tuple[tuple[str, str], ...]
    rest: str
    denominator: str


def _tokens(text: str) -> list[str]:
    return _TOKEN.findall(text)


def _split(tokens: list[str], ops: set[str]) -> list[tuple[str, list[str]]]:
    """``tokens`` cut at the binary operators ``ops`` of depth 0: ``[(op, piece), ...]``, the first op ``""``
    (a leading unary minus stays in the first piece)."""
    pieces: list[tuple[str, list[str]]] = [("", [])]
    depth = 0
    for k, tok in enumerate(tokens):
        if tok == "(":
            depth += 1
        elif tok == ")":
            depth -= 1
        binary = k > 0 and tokens[k - 1] not in _BEFORE_UNARY
        if depth == 0 and tok in ops and binary:
            pieces.append((tok, []))
        else:
            pieces[-1][1].append(tok)
    return pieces


def _wrapped(tokens: list[str]) -> bool:
    """Whether ``tokens`` is one parenthesis ``( ... )`` around the whole."""
    if len(tokens) < 2 or tokens[0] != "(" or tokens[-1] != ")":
        return False
    depth = 0
    for k, tok in enumerate(tokens):
        depth += {"(": 1, ")": -1}.get(tok, 0)
        if depth == 0 and k < len(tokens) - 1:
            return False
    return True


def _inner(tokens: list[str]) -> list[str]:
    while _wrapped(tokens):
        tokens = tokens[1:-1]
    return tokens


def _is_sum(tokens: list[str]) -> bool:
    return len(_split(tokens, {"+", "-"})) > 1


def factor(text: str, variables: list[str]) -> Factored | None:
    """The factored form of ``text`` in ``variables``, or ``None`` when the law has no such form.

    ``None`` when no term holds a variable, or when a variable occurs in a term other than as one of
    its top-level factors (``v1^2``, ``(v1 + 1)*x``, ``x/v1``).
    """
    tokens = _inner(_tokens(text))
    wanted = set(variables)
    if not wanted & set(tokens):
        return None
    sign, prefactor, denominator = "", [], []
    if _is_sum(tokens):
        numerator = tokens
    else:
        factors = _split(tokens, {"*", "/"})
        sums = [k for k, (op, f) in enumerate(factors) if op != "/" and _is_sum(_inner(f))]
        if len(sums) != 1:
            return None
        numerator = _inner(factors[sums[0]][1])
        for k, (op, f) in enumerate(factors):
            if k == sums[0]:
                continue
            if op == "/":
                denominator.append(f)
            elif _inner(f) == ["-", "1"]:
                sign = "" if sign else "-"
            else:
                prefactor.append(f)
        if wanted & {t for f in [*prefactor, *denominator] for t in f}:
            return None
    groups: dict[str, list[tuple[str, list[str]]]] = {v: [] for v in variables}
    rest: list[tuple[str, list[str]]] = []
    for op, term in _split(numerator, {"+", "-"}):
        op = op or "+"
        if term and term[0] == "-":
            op, term = ("-" if op == "+" else "+"), term[1:]
        found = [v for v in variables if v in term]
        if not found:
            rest.append((op, term))
            continue
        parts = _split(term, {"*", "/"})
        hits = [k for k, (o, f) in enumerate(parts) if o != "/" and f in ([found[0]],)]
        if len(found) > 1 or len(hits) != 1 or sum(t == found[0] for t in term) != 1:
            return None
        kept = [(o, f) for k, (o, f) in enumerate(parts) if k != hits[0]]
        groups[found[0]].append((op, _join_product(kept)))
    return Factored(sign=sign, prefactor="*".join("".join(f) for f in prefactor),
                    groups=tuple((v, _common(ts)) for v, ts in groups.items() if ts),
                    rest=_common(rest), denominator="*".join(_paren("".join(d)) for d in denominator))


def _power(part: list[str]) -> tuple[str, int] | None:
    """A factor as ``(base, integer exponent)``: ``l`` → (l, 1), ``cos(a)^2`` → (cos(a), 2); None for a
    number or anything else."""
    pieces = _split(part, {"^"})
    base = pieces[0][1]
    if not base or base[0][0].isdigit() or base[0] == "-":
        return None
    if not (len(base) == 1 or base[1] == "(" and _wrapped(base[1:])) and not _wrapped(base):
        return None
    if len(pieces) == 1:
        return "".join(base), 1
    if len(pieces) == 2 and len(pieces[1][1]) == 1 and pieces[1][1][0].isdigit():
        return "".join(base), int(pieces[1][1][0])
    return None


def _common(terms: list[tuple[str, list[str]]]) -> str:
    """The sum of ``terms`` with the factors every term has in common taken out in front:
    ``a*b*x - a*y`` → ``a*(b*x - y)`` (powers by their least exponent; numbers and divisors stay)."""
    if len(terms) < 2:
        return _join_sum(terms)
    split = [_split(term, {"*", "/"}) for _, term in terms]
    counts: list[dict[str, int]] = []
    for parts in split:
        found: dict[str, int] = {}
        for op, f in parts:
            power = _power(f) if op != "/" else None
            if power:
                found[power[0]] = found.get(power[0], 0) + power[1]
        counts.append(found)
    common = {b: min(c.get(b, 0) for c in counts) for b in counts[0]}
    common = {b: e for b, e in common.items() if e > 0}
    if not common:
        return _join_sum(terms)
    reduced = []
    for (op, _), parts in zip(terms, split, strict=True):
        left = dict(common)
        kept: list[tuple[str, list[str]]] = []
        for o, f in parts:
            power = _power(f) if o != "/" else None
            if power and left.get(power[0], 0) > 0:
                take = min(left[power[0]], power[1])
                left[power[0]] -= take
                if power[1] > take:
                    rest = power[1] - take
                    kept.append((o, _tokens(power[0] if rest == 1 else f"{power[0]}^{rest}")))
                continue
            kept.append((o, f))
        reduced.append((op, _join_product(kept)))
    front = "*".join(b if e == 1 else f"{b}^{e}" for b, e in common.items())
    return f"{front}*({_join_sum(reduced)})"


def _join_product(parts: list[tuple[str, list[str]]]) -> list[str]:
    """Factors back into one product's tokens (``1`` when none is left)."""
    out: list[str] = []
    for k, (op, f) in enumerate(parts):
        if k == 0 and op == "/":
            out += ["1", "/"]
        elif k:
            out.append(op or "*")
        out += f
    return out or ["1"]


def _join_sum(terms: list[tuple[str, list[str]]]) -> str:
    """Signed terms back into one sum's text, ``a - b + c`` (``""`` when there is none)."""
    text = ""
    for k, (op, term) in enumerate(terms):
        body = "".join(term)
        text += (f"-{body}" if op == "-" else body) if k == 0 else f" {op} {body}"
    return text


def _paren(text: str) -> str:
    """``text`` parenthesised unless it is one atom (a name, a number, a call, a parenthesis)."""
    tokens = _tokens(text)
    single = len(_split(tokens, {"+", "-", "*", "/", "^"})) == 1 and (tokens[:1] != ["-"])
    return text if single or _wrapped(tokens) else f"({text})"


def skeleton(f: Factored, tag: str, variables: list[str]) -> tuple[str, list[tuple[str, str]]]:
    """The one-line form of ``f`` and the named parts it refers to, ``[(name, text), ...]``.

    The coefficient of the j-th of ``variables`` is named ``c{tag}{j}``, the rest ``b{tag}``, the denominator
    ``d{tag}``; short ones are written in place.
    """
    parts: list[tuple[str, str]] = []
    terms = []
    index = {v: j for j, v in enumerate(variables, 1)}
    for variable, coefficient in f.groups:
        j = index.get(variable, 0)
        if coefficient == "1":
            terms.append(variable)
        elif coefficient == "-1":
            terms.append(f"-{variable}")
        elif len(coefficient) <= INLINE_CHARS and not _is_sum(_tokens(coefficient)):
            terms.append(f"{coefficient}·{variable}")
        else:
            parts.append((f"c{tag}{j}", coefficient))
            terms.append(f"c{tag}{j}·{variable}")
    if f.rest:
        if len(f.rest) <= INLINE_CHARS:
            terms.append(f.rest)
        else:
            parts.append((f"b{tag}", f.rest))
            terms.append(f"b{tag}")
    text = terms[0] + "".join(f" - {t[1:]}" if t.startswith("-") else f" + {t}" for t in terms[1:])
    if f.prefactor or f.denominator or f.sign or len(terms) > 1:
        text = f"({text})" if len(terms) > 1 or f.prefactor or f.denominator else text
    if f.prefactor:
        text = f"{_paren(f.prefactor)}·{text}"
    if f.denominator:
        if len(f.denominator) <= INLINE_DENOMINATOR_CHARS:
            text += f" / {_paren(f.denominator)}"
        else:
            parts.append((f"d{tag}", f.denominator))
            text += f" / d{tag}"
    return (f"-{text}" if f.sign else text), parts


__all__ = ["Factored", "factor", "skeleton"]
