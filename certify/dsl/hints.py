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


def did_you_mean(word: str, candidates: Iterable[str]) -> str:
    """``; did you mean 'x'?`` for the candidate closest to ``word`` (case aside), or ``""``."""
    by_lower = {c.lower(): c for c in candidates}
    close = difflib.get_close_matches(word.lower(), list(by_lower), n=1, cutoff=0.6)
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
