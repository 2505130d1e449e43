"""Help in error messages: the likely intended word, and what to write instead of a common mistake.

Used by the parser for syntax errors (keyword typos, ``**``, ``==``, a missing ``*``, look-alike
Unicode characters) and by the transformer for unknown names, functions, kinds and equilibria.
"""

from __future__ import annotations

import difflib
import unicodedata
from collections.abc import Iterable

#: Characters that look like (or are typed for) one the language has, and what to write instead.
LOOKALIKES = {
    "\u2212": "'-'", "\u2013": "'-'", "\u2014": "'-'", "\u00d7": "'*'", "\u00b7": "'*'", "\u22c5": "'*'",
    "\u2219": "'*'", "\u00f7": "'/'", "\u201c": "'\"'", "\u201d": "'\"'", "\u201e": "'\"'", "\u00b2": "'^2'",
    "\u00b3": "'^3'", "\u03c0": "'pi'", "\u00a0": "a plain space", "\u2009": "a plain space", "{": "'['",
    "}": "']'",
}
#: Function names from other languages, and what certify calls them (``^``: the operator).
FUNCTION_ALIASES = {"ln": "log", "sgn": "sign", "fabs": "abs", "pow": "^", "power": "^", "inv": "inverse",
                    "eye": "identity", "trans": "transpose"}
#: Statement keywords from other languages.
STATEMENT_ALIASES = {"param": "parameter", "params": "parameter", "const": "parameter",
                     "constant": "parameter", "var": "state", "def": "let", "define": "let",
                     "include": "use", "import": "use"}


def edits(a: str, b: str) -> int:
    """The number of single-character insertions, deletions, substitutions and swaps of two neighbours
    that turn ``a`` into ``b`` (optimal string alignment distance)."""
    previous2: list[int] = []
    previous = list(range(len(b) + 1))
    for i, ca in enumerate(a, 1):
        current = [i]
        for j, cb in enumerate(b, 1):
            best = min(previous[j] + 1, current[j - 1] + 1, previous[j - 1] + (ca != cb))
            if i > 1 and j > 1 and ca == b[j - 2] and a[i - 2] == cb:
                best = min(best, previous2[j - 2] + 1)
            current.append(best)
        previous2, previous = previous, current
    return previous[-1]


def did_you_mean(word: str, candidates: Iterable[str]) -> str:
    """``; did you mean 'x'?`` for the candidate closest to ``word`` (case aside), or ``""``.

    A typo of a short name is one keystroke (``kq`` for ``kp``, ``k_p`` for ``kp``, ``xi`` for ``x1``),
    which difflib's ratio does not see (``kq`` and ``kp`` share only half their letters): a candidate one
    edit away (:func:`edits`; two for words of six letters or more) is suggested first, the closest by
    difflib's ratio among them; else difflib's closest above 0.6. A one-letter word gets no suggestion
    from edits (every one-letter name is one edit away).
    """
    by_lower = {c.lower(): c for c in candidates}
    key = word.lower()
    if len(key) >= 2:
        limit = 2 if len(key) >= 6 else 1
        near = [c for c in by_lower if c != key and edits(key, c) <= limit]
        if near:
            best = min(near, key=lambda c: (edits(key, c), -difflib.SequenceMatcher(None, key, c).ratio()))
            return f"; did you mean '{by_lower[best]}'?"
    close = difflib.get_close_matches(key, list(by_lower), n=1, cutoff=0.6)
    return f"; did you mean '{by_lower[close[0]]}'?" if close else ""


def character(char: str, expected: Iterable[str]) -> str:
    """What to write instead of an unexpected character (``""`` when there is no advice).

    ``expected`` are the terminal names the parser accepts there.
    """
    if char in LOOKALIKES:
        return f"; write {LOOKALIKES[char]}"
    if char == ";":
        return "; a statement ends at the end of its line (there is no ';')"
    if char == "'":
        return ("; strings are written in double quotes" if "STRING" in expected
                else "; names are ASCII letters, digits and '_'")
    if char == '"':
        return "; a string is \"...\" on one line"
    if char.isalpha() or char.isdigit():
        name = unicodedata.name(char, "")
        return f" ({name.lower()}); names are ASCII letters, digits and '_'" if name else ""
    return ""
