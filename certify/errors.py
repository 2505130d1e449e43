"""Errors that reach the user as one line and exit code 2."""

from __future__ import annotations


class InputError(Exception):
    """Bad input: a malformed system file, a missing file, an unreadable certificate.

    Printed by the CLI as one line ``file:line:col: message`` (or ``file: message`` when no
    position applies) with exit code 2 and no traceback.

    Parameters
    ----------
    message : str
        What is wrong, in words a user can act on.
    file : str, optional
        The file at fault.
    line, column : int, optional
        1-based position in ``file``.
    """

    def __init__(self, message: str, file: str | None = None, line: int | None = None,
                 column: int | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.file = file
        self.line = line
        self.column = column

    def __reduce__(self) -> tuple[type[InputError], tuple[str, str | None, int | None, int | None]]:
        """Pickled whole (a worker process's error reaches the command with its file and position)."""
        return type(self), (self.message, self.file, self.line, self.column)

    def __str__(self) -> str:
        where = [str(p) for p in (self.file, self.line, self.column) if p is not None]
        return ":".join(where) + ": " + self.message if where else self.message
