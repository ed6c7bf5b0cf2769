"""The one parse exception type and the offset-to-line/column index behind its positions."""

from __future__ import annotations

from bisect import bisect_right

from ..diagnostics import SourceLoc


class VrsceneError(Exception):
    """A problem in .vrscene input, with the file, 1-based line and column, and what was expected.

    ``str(err)`` is ``path:line:col: message`` so that editors and CI annotate the right place.
    """

    def __init__(self, message: str, path: str | None = None, line: int = 0, col: int = 0,
                 kind: str = "syntax") -> None:
        super().__init__(message)
        self.message = message
        self.path = path
        self.line = line
        self.col = col
        self.kind = kind  # "syntax", "include" or "payload": lets the linter file it under a rule

    @property
    def loc(self) -> SourceLoc:
        return SourceLoc(self.path, self.line, self.col)

    def __str__(self) -> str:
        if self.line <= 0:  # a whole-file problem (missing, unreadable): no position to give
            return f"{self.path or '<string>'}: {self.message}"
        return f"{self.loc}: {self.message}"

    def __reduce__(self):  # keep pickling (multiprocessing) working with the extra fields
        return (type(self), (self.message, self.path, self.line, self.col, self.kind))


#: The longest piece of the user's text an error message quotes whole; longer tokens are cut.
QUOTE_LIMIT = 64


def short(token: str) -> str:
    """A token of the user's text as a message may hold it: whole when short and printable, else
    its first characters and its length. Messages end up in reports that are uploaded (SARIF, CI
    annotations), so they quote no more of a file than it takes to find the place."""
    if len(token) <= QUOTE_LIMIT and token.isprintable():
        return token
    head = "".join(c if c.isprintable() else "?" for c in token[:QUOTE_LIMIT - 8])
    return f"{head}... ({len(token)} characters)"


def quote(token: str) -> str:
    """``short(token)`` in single quotes."""
    return f"'{short(token)}'"


class LineIndex:
    """Maps character offsets of one text to 1-based (line, column); built on first use."""

    def __init__(self, text: str) -> None:
        self._text = text
        self._starts: list[int] | None = None

    def _build(self) -> list[int]:
        text = self._text
        starts = [0]
        find = text.find
        pos = find("\n")
        while pos != -1:
            starts.append(pos + 1)
            pos = find("\n", pos + 1)
        return starts

    def line_col(self, offset: int) -> tuple[int, int]:
        if self._starts is None:
            self._starts = self._build()
        line = bisect_right(self._starts, offset)
        return line, offset - self._starts[line - 1] + 1
