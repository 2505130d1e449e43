"""Read and parse system files: lark (LALR) builds the tree, errors become :class:`InputError`.

A file is parsed by lark alone before the tree is turned into a :class:`System` (with sympy, imported
only then): a syntax error is reported without loading any numerics, in a fraction of a second.

Statements end at a newline. A small post-lexer drops newlines (and comments) inside ``(...)`` and
``[...]`` and after a comma, so long expressions, matrices and lists may span lines.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Iterable, Iterator
from importlib import resources
from typing import TYPE_CHECKING

from lark import Lark, Token, Tree
from lark.exceptions import UnexpectedCharacters, UnexpectedInput, UnexpectedToken
from lark.lark import PostLex

from certify.dsl import hints
from certify.dsl.limits import MAX_FILE_BYTES
from certify.errors import InputError

if TYPE_CHECKING:
    from certify.dsl.model import System

MAX_NESTING = 100
_OPEN = {"LPAR": "(", "LSQB": "["}
_CLOSE = {"RPAR", "RSQB"}
_DESCRIBE = {"NAME": "a name", "NUMBER": "a number", "STRING": "a string", "_NL": "end of line",
             "$END": "end of file"}


class _BracketError(Exception):
    """Raised by the post-lexer: an unclosed or too deeply nested bracket."""

    def __init__(self, message: str, token: Token) -> None:
        super().__init__(message)
        self.message = message
        self.token = token


class _Lines(PostLex):
    """Drop newlines inside brackets and after commas; report unclosed and too deeply nested brackets."""

    always_accept = ("_NL", "NAME")

    def process(self, stream: Iterator[Token]) -> Iterator[Token]:
        opened: list[Token] = []
        previous = ""
        for token in stream:
            if token.type in _OPEN:
                opened.append(token)
                if len(opened) > MAX_NESTING:
                    raise _BracketError(f"brackets nested too deeply (more than {MAX_NESTING} levels)", token)
            elif token.type in _CLOSE and opened:
                opened.pop()
            elif token.type == "_NL" and (opened or previous == "COMMA"):
                continue
            previous = token.type
            yield token
        if opened:
            raise _BracketError(f"'{_OPEN[opened[-1].type]}' is never closed", opened[-1])


@functools.cache
def _lark() -> Lark:
    grammar = resources.files("certify.dsl").joinpath("grammar.lark").read_text(encoding="utf-8")
    return Lark(grammar, parser="lalr", propagate_positions=True, maybe_placeholders=True, postlex=_Lines())


def _terminal(name: str) -> str:
    """How a terminal is shown in 'expected ...': ``'='``, ``a name``, ``end of line``."""
    if name in _DESCRIBE:
        return _DESCRIBE[name]
    pattern = _lark().get_terminal(name).pattern
    return f"'{pattern.value}'" if pattern.type == "str" else name


def _token(token: Token) -> str:
    """How an unexpected token is shown: ``'foo'``, ``end of line``."""
    return _DESCRIBE[token.type] if token.type in ("_NL", "$END") else f"'{token}'"


def _accepted(exc: UnexpectedInput, fallback: set[str] | frozenset[str]) -> set[str]:
    """The names of the terminals the parser accepts at the error.

    Errors raised by the contextual lexer carry its terminal set, which always contains the
    newline; the parser state, when lark exposes it, gives the exact set.
    """
    state = getattr(exc, "state", None)
    table = getattr(getattr(state, "parse_conf", None), "states", None)
    if table is None:
        return set(fallback)
    terminals = {t.name for t in _lark().terminals} | {"$END"}
    return {n for n in table[state.position] if n in terminals}


def _expected(names: set[str]) -> str:
    """Accepted terminals as words: ``'='`` or ``one of: ')', '*', ...``."""
    shown = sorted({_terminal(n) for n in names})
    return shown[0] if len(shown) == 1 else "one of: " + ", ".join(shown)


def _keywords(names: set[str]) -> list[str]:
    """The keywords among accepted terminals (``state``, ``at``, ...)."""
    words = []
    for name in names - set(_DESCRIBE):
        pattern = _lark().get_terminal(name).pattern
        if pattern.type == "str" and pattern.value.isalpha():
            words.append(pattern.value)
    return sorted(words)


def _token_help(token: Token, accepted: set[str], text: str) -> tuple[str, int] | None:
    """A message for a recognised mistake at an unexpected token, and the column it points at.

    ``**`` and ``==`` point at their first character; a substitution's ``with`` outside a let says
    where it goes; a keyword typo suggests the closest keyword;
    a name at the start of a line followed by ``=`` is a statement without its keyword; an operand
    written right against an operand (``2x``, ``(a)(b)``) is a missing ``*``.
    """
    start, column = token.start_pos or 0, token.column or 1
    previous = text[start - 1] if start else ""
    if token == "*" and previous == "*":
        return "unexpected '**': use ^ for powers, as in x^2", column - 1
    if token == "=" and previous == "=":
        return "unexpected '==': write '=' once, as in 'x = 0' (there is no comparison)", column - 1
    before = text[text.rfind("\n", 0, start) + 1:start].strip()
    if token == "with" and token.type != "NAME":
        if before.split()[:1] == ["let"]:
            return "a let has one 'with': list every replacement after it, as in 'with x = a, y = b'", column
        return ("'with' replaces names only in a let: write 'let NAME = expr with x = a' and use NAME "
                "here"), column
    keywords = _keywords(accepted)
    if token.type == "NAME" and keywords:
        alias = hints.STATEMENT_ALIASES.get(token.lower()) if not before else None
        hint = f"; did you mean '{alias}'?" if alias else hints.did_you_mean(token, keywords)
        if hint:
            return f"{'unexpected' if before else 'unknown statement'} '{token}'{hint}", column
        if not before and text[token.end_pos:].lstrip(" \t").startswith("="):
            return (f"a statement starts with a keyword: 'der {token} = ...' for the derivative of a state, "
                    f"'let {token} = ...' for a definition, 'parameter {token} = ...' for a constant"), column
    adjacent = previous.isalnum() or previous in (")", "]") or previous == "." and before[-2:-1].isdigit()
    if "STAR" in accepted and token.type in ("NAME", "NUMBER", "LPAR", "LSQB") and adjacent:
        return f"unexpected {_token(token)}: write '*' for a product, as in 2*x", column
    return None


def parse_tree(text: str, filename: str) -> Tree:
    """Parse ``text`` into a lark tree.

    Raises
    ------
    InputError
        For a syntax error, at the offending character or token, with advice for common mistakes
        (:mod:`certify.dsl.hints`).
    """
    try:
        return _lark().parse(text if text.endswith("\n") else text + "\n")
    except _BracketError as exc:
        raise InputError(exc.message, filename, exc.token.line, exc.token.column) from None
    except UnexpectedCharacters as exc:
        accepted = _accepted(exc, exc.allowed or set())
        message = f"unexpected character {exc.char!r}"
        hint = hints.character(exc.char, accepted)
        if hint:
            message += hint
        elif accepted:
            message += f"; expected {_expected(accepted)}"
        raise InputError(message, filename, exc.line, exc.column) from None
    except UnexpectedToken as exc:
        accepted = _accepted(exc, exc.expected)
        line = exc.token.line or 1
        helped = _token_help(exc.token, accepted, text)
        if helped is not None:
            raise InputError(helped[0], filename, line, helped[1]) from None
        message = f"unexpected {_token(exc.token)}; expected {_expected(accepted)}"
        raise InputError(message, filename, line, exc.token.column or 1) from None
    except UnexpectedInput as exc:
        raise InputError(f"syntax error: {exc}", filename, max(exc.line, 1), max(exc.column, 1)) from None


def parse(text: str, filename: str = "<string>") -> System:
    """Parse the text of a system file.

    Parameters
    ----------
    text : str
        The file's content.
    filename : str
        Used in error positions and stored as ``System.file``.

    Returns
    -------
    System

    Raises
    ------
    InputError
        For any problem, as ``file:line:col: message``.
    """
    text, tree = _syntax(text, filename)
    return _build(text, tree, filename)


def _syntax(text: str, filename: str) -> tuple[str, Tree]:
    """The text (without a byte order mark) and its lark tree: the checks that need no sympy."""
    size = len(text.encode("utf-8"))
    if size > MAX_FILE_BYTES:
        raise InputError(f"file too large: {size} bytes (the limit is {MAX_FILE_BYTES})", filename, 1, 1)
    text = text.removeprefix("\ufeff")  # a UTF-8 byte order mark, as some editors write
    return text, parse_tree(text, filename)


def _build(text: str, tree: Tree, filename: str) -> System:
    """The system of a parsed file; sympy and the transformer are imported here, on first use."""
    from certify.dsl.transformer import build_system

    return build_system(tree, text, filename, _plant)


def load(path: str | os.PathLike[str]) -> System:
    """Read and parse a system file (UTF-8, at most ``MAX_FILE_BYTES``), and the plants it uses.

    Raises
    ------
    InputError
        If the file is missing, unreadable, too large, not UTF-8, or not a valid system.
    """
    name = os.fspath(path)
    return parse(_read(name), name)


def load_all(paths: Iterable[str | os.PathLike[str]]) -> list[System]:
    """Read and parse every file, then build each system: a syntax error in any file is reported before
    sympy is imported.

    Parameters
    ----------
    paths : iterable of str or PathLike
        System files.

    Returns
    -------
    list of System
        In the order of ``paths``.

    Raises
    ------
    InputError
        For the first file (in order) that cannot be read or parsed, else the first that is not a valid
        system.
    """
    names = [os.fspath(path) for path in paths]
    parsed = [_syntax(_read(name), name) for name in names]
    return [_build(text, tree, name) for name, (text, tree) in zip(names, parsed, strict=True)]


def _read(name: str) -> str:
    """The text of file ``name``.

    Raises
    ------
    InputError
        If the file is missing, unreadable (no position), too large or not UTF-8 (at a position).
    """
    try:
        with open(name, "rb") as handle:
            data = handle.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise InputError("no such file", name) from None
    except IsADirectoryError:
        raise InputError("is a folder, not a file", name) from None
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror or exc}", name) from None
    if len(data) > MAX_FILE_BYTES:
        raise InputError(f"file too large: more than {MAX_FILE_BYTES} bytes", name, 1, 1)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        column = exc.start - (data.rfind(b"\n", 0, exc.start) + 1) + 1
        raise InputError("not valid UTF-8 text", name, line, column) from None


def _plant(name: str) -> tuple[str, Tree]:
    """The text and the parse tree of plant file ``name`` (a ``use`` line's target)."""
    text = _read(name).removeprefix("\ufeff")
    return text, parse_tree(text, name)
