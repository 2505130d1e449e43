"""Statements as the system file wrote them, for the reports' Model section.

The canonical system (what the kernel checks) has every ``let`` inlined, so a law written as
``u1 = ... + H11h*v1`` reaches the kernel as a few hundred characters. A reader wants the line of the
file first, then, on demand, what the kernel read. This module finds the ``der``, ``newton``,
``feedback``, ``output`` and ``let`` statements in the text of a system file and its plants, with the
rules of the DSL's post-lexer (certify/dsl/parser.py): a statement ends at a newline, except inside
``(...)`` or ``[...]`` and after a comma; ``#`` starts a comment outside strings. It only cuts text
(nothing is evaluated or re-parsed as an expression), and whitespace runs become one space.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

_HEAD = re.compile(r"(der|next|newton|feedback|output|let)\s+(\[[^\]]*\]|[A-Za-z_]\w*)\s*([=:])\s*(.*)\Z",
                   re.S)
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


@dataclass(frozen=True)
class Statement:
    """One statement: its keyword, the names it defines, its right-hand side and where it is.

    ``rhs`` is the text after ``=`` (or ``:`` for ``newton``), ``text`` the whole statement, ``where``
    ``FILE:LINE`` of its first line.
    """

    keyword: str
    names: tuple[str, ...]
    rhs: str
    text: str
    where: str


def _code(line: str) -> str:
    """``line`` without its comment (a ``#`` outside a string)."""
    quoted = False
    for k, ch in enumerate(line):
        if ch == '"':
            quoted = not quoted
        elif ch == "#" and not quoted:
            return line[:k]
    return line


def _depth(code: str, depth: int) -> int:
    """The bracket depth after ``code`` (strings skipped), from ``depth``; never below 0."""
    quoted = False
    for ch in code:
        if ch == '"':
            quoted = not quoted
        elif not quoted and ch in "([":
            depth += 1
        elif not quoted and ch in ")]":
            depth = max(depth - 1, 0)
    return depth


def statements(file: str, text: str) -> list[Statement]:
    """The ``der`` (or ``next``), ``newton``, ``feedback``, ``output`` and ``let`` statements of one file, in
    order.

    Parameters
    ----------
    file : str
        The file's name as shown (``systems/arm_ik.sys``).
    text : str
        Its text.
    """
    out: list[Statement] = []
    parts: list[str] = []
    first, depth = 0, 0
    for number, line in enumerate(text.splitlines(), 1):
        code = _code(line)
        if not parts and not code.strip():
            continue
        if not parts:
            first = number
        parts.append(code.strip())
        depth = _depth(code, depth)
        if depth or code.rstrip().endswith(","):
            continue
        joined = " ".join(p for p in parts if p)
        parts, depth = [], 0
        found = _HEAD.match(joined)
        if found:
            keyword, names, _, rhs = found.groups()
            out.append(Statement(keyword, tuple(_NAME.findall(names)), " ".join(rhs.split()),
                                 " ".join(joined.split()), f"{file}:{first}"))
    return out


def used_lets(rhs: str, lets: dict[str, Statement]) -> list[Statement]:
    """The ``let`` statements ``rhs`` refers to, directly or through other lets, in the order of the files."""
    seen: set[str] = set()
    todo = [n for n in _NAME.findall(rhs) if n in lets]
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        todo += [n for n in _NAME.findall(lets[name].rhs) if n in lets and n not in seen]
    order = list(lets)
    return [lets[n] for n in sorted(seen, key=order.index)]


__all__ = ["Statement", "statements", "used_lets"]
