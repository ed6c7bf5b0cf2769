"""The lossless syntax tree: every node is a span of its document's text.

Nothing here copies source text: a node holds offsets, and ``Document.text[start:end]`` is its exact
source, whitespace and comments included. Writing an unmodified document concatenates its items'
spans, which gives the input back byte for byte.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Union

from ..diagnostics import SourceLoc
from .errors import LineIndex, VrsceneError


# ---- values -------------------------------------------------------------------------------------

@dataclass(slots=True)
class VNumber:
    """An int or float literal."""
    start: int
    end: int


@dataclass(slots=True)
class VString:
    """A quoted string; the span includes the quotes."""
    start: int
    end: int


@dataclass(slots=True)
class VName:
    """A bare plugin reference, or ``plugin::output`` when the text holds ``::``."""
    start: int
    end: int


@dataclass(slots=True)
class VCall:
    """``Name(arg, ...)``: Color, Vector, Transform, List, ListIntHex, interpolate, ..."""
    start: int
    end: int
    name: str
    args: list["VNode"]


@dataclass(slots=True)
class VTuple:
    """A parenthesised ``(time, value)`` key inside ``interpolate``."""
    start: int
    end: int
    items: list["VNode"]


@dataclass(slots=True)
class VTextList:
    """A typed numeric text list (ListInt, ListFloat, ListVector, ListColor) already validated by
    the fast scanner; its numbers are parsed on first access, never at load."""
    start: int
    end: int
    name: str
    open_paren: int


VNode = Union[VNumber, VString, VName, VCall, VTuple, VTextList]


# ---- items --------------------------------------------------------------------------------------

@dataclass(slots=True)
class Trivia:
    """Whitespace and comments between items."""
    start: int
    end: int


@dataclass(slots=True)
class Include:
    """``#include "path"``; ``path`` is the text between the quotes."""
    start: int
    end: int
    path: str
    path_start: int


@dataclass(slots=True)
class Broken:
    """Text the recovering reader could not parse, kept verbatim so nothing is dropped."""
    start: int
    end: int
    message: str


@dataclass(slots=True)
class Param:
    """``name=value;`` inside a block. ``line_start`` is where its line begins (for deletion)."""
    start: int
    end: int
    name: str
    value: VNode | None
    line_start: int
    new_text: str | None = None   # set when edited or added: the replacement ``name=value;``
    deleted: bool = False
    decoded: object = field(default=None, repr=False)
    is_decoded: bool = False

    @property
    def is_new(self) -> bool:
        return self.start < 0


@dataclass(slots=True)
class Block:
    """``Type name { ... }``; ``name`` is None for a name-less settings block.

    ``close`` is the offset of the closing brace, or -1 when the block was not closed (recovering
    reader). ``broken`` holds unparsable parameter text kept verbatim.
    """
    start: int
    end: int
    type: str
    name: str | None
    name_start: int
    body_start: int
    close: int
    params: list[Param]
    broken: list[Broken] = field(default_factory=list)
    new_text: str | None = None      # a block created through the API
    deleted: bool = False
    dirty: bool = False


Item = Union[Trivia, Include, Block, Broken]


class Document:
    """One parsed file: its exact text, its items in order, and the errors a recovering read found."""

    def __init__(self, text: str, path: str | None, items: list[Item], errors: list[VrsceneError]) -> None:
        self.text = text
        self.path = path
        self.items = items
        self.errors = errors
        self.lines = LineIndex(text)
        self.appended: list[Block] = []   # blocks created through the API, written at the end
        self.has_directives = False       # a comment holds "vrtool:" (set by the parser)

    def loc(self, offset: int) -> SourceLoc:
        line, col = self.lines.line_col(offset)
        return SourceLoc(self.path, line, col)

    def error(self, message: str, offset: int) -> VrsceneError:
        line, col = self.lines.line_col(offset)
        return VrsceneError(message, self.path, line, col)

    @property
    def blocks(self) -> list[Block]:
        return [item for item in self.items if isinstance(item, Block)] + self.appended

    @property
    def includes(self) -> list[Include]:
        return [item for item in self.items if isinstance(item, Include)]

    @property
    def modified(self) -> bool:
        return bool(self.appended) or any(
            isinstance(i, Block) and (i.dirty or i.deleted) for i in self.items)

    def source(self, node: object) -> str:
        """Exact source text of a node."""
        return self.text[node.start:node.end]  # type: ignore[attr-defined]
