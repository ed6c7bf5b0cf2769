"""Source locations and diagnostics shared by parse errors, schema checks, lint and convert."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum


@dataclass(frozen=True, order=True)
class SourceLoc:
    """A 1-based position in a source file; ``path`` is None for text without a file."""

    path: str | None
    line: int
    col: int

    def __str__(self) -> str:
        return f"{self.path or '<string>'}:{self.line}:{self.col}"


class Severity(str, Enum):
    """How bad a diagnostic is; ``error`` fails a lint run by default."""

    ERROR = "error"
    WARNING = "warning"
    INFO = "info"


@dataclass(frozen=True)
class Diagnostic:
    """One finding: a stable code, a readable name, where it is and what was expected."""

    code: str
    name: str
    severity: Severity
    message: str
    loc: SourceLoc | None = None
    pointer: str | None = None
    fix: object | None = field(default=None, compare=False)

    def __str__(self) -> str:
        where = f"{self.loc}: " if self.loc else ""
        return f"{where}{self.code} {self.message}"
