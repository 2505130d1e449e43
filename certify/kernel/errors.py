"""The kernel's exceptions (the kernel imports nothing from the rest of certify)."""

from __future__ import annotations


class FormatError(ValueError):
    """A document, file or expression that does not follow docs/formats.md: ``message`` says what and where
    (a JSON path or an expression column); ``line`` and ``column`` (1-based) locate it in a JSON file."""

    def __init__(self, message: str, line: int | None = None, column: int | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.line = line
        self.column = column


class DomainError(ArithmeticError):
    """A value that is provably undefined: division by 0, log of 0, sqrt of a negative number…"""


class Undecidable(ArithmeticError):
    """A question the kernel cannot decide at its working precision (e.g. the sign of a ball around 0)."""
