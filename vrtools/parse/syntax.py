"""The lossless syntax tree: every node is a span of its document's text.

Nothing here copies source text: a node holds offsets, and ``Document.text[start:end]`` is its exact
source, whitespace and comments included. Writing an unmodified document concatenates its items'
spans, which gives the input back byte for byte.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Callable, Iterator, Union

from ..diagnostics import SourceLoc
from .errors import LineIndex, VrsceneError

#: Whitespace and comments (the reader's trivia), also used to find a block's name and brace.
_TRIVIA = re.compile(r"(?:[ \t\r\n\f\v\ufeff]+|//[^\n]*|/\*(?:[^*]|\*(?!/))*\*/)*")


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


_DELETED, _DIRTY, _UNCLOSED, _PLAIN = 1, 2, 4, 8
#: Reads the parameters of a block the fast scan deferred: set by the reader (which imports this
#: module, so this module cannot import it).
_read_body: "Callable[[Block], list[Param]] | None" = None


def set_body_reader(read: "Callable[[Block], list[Param]]") -> None:
    """Install the function :attr:`Block.params` calls to read a deferred block (the reader's)."""
    global _read_body
    _read_body = read
_NO_BROKEN: tuple[Broken, ...] = ()


class Block:
    """``Type name { ... }``; ``name`` is None for a name-less settings block.

    ``close`` is the offset of the closing brace, or -1 when the block was not closed (recovering
    reader). ``broken`` holds unparsable parameter text kept verbatim.

    A block is the one object a scene has per plugin, so it is kept small: it holds its start,
    its length, its type and name and its document; ``name_start``, ``body_start`` and ``close``
    are read from the text when asked, and the parameters of a block the reader's fast scan
    validated are parsed on first access of :attr:`params` (the scan proved they parse).
    """

    __slots__ = ("start", "_len", "type", "name", "doc", "_params", "_broken", "new_text", "_flags")

    def __init__(self, start: int, end: int, type: str, name: str | None, doc: "Document | None",
                 params: "list[Param] | None" = None, *, new_text: str | None = None,
                 dirty: bool = False, closed: bool = True) -> None:
        self.start = start
        self._len = end - start
        self.type = type
        self.name = name
        self.doc = doc                # the document whose text holds the block
        self._params = params
        self._broken = _NO_BROKEN
        self.new_text = new_text     # a block created through the API
        # params None: the reader's fast scan accepted the block and defers them (see plain)
        self._flags = (_PLAIN if params is None and closed and not dirty
                       else (_DIRTY if dirty else 0) | (0 if closed else _UNCLOSED))

    # -- span ---------------------------------------------------------------------------------
    @property
    def end(self) -> int:
        return self.start + self._len

    @end.setter
    def end(self, value: int) -> None:
        self._len = value - self.start

    @property
    def close(self) -> int:
        """Offset of the closing brace; -1 when the block is not closed (or not from the text)."""
        return -1 if self._flags & _UNCLOSED or self.start < 0 else self.start + self._len - 1

    @property
    def name_start(self) -> int:
        """Offset of the name; -1 for a name-less block or one created through the API."""
        if self.name is None or self.start < 0:
            return -1
        text = self.doc.text  # type: ignore[union-attr]
        return _TRIVIA.match(text, self.start + len(self.type)).end()  # type: ignore[union-attr]

    @property
    def body_start(self) -> int:
        """Offset just after the opening brace; -1 for a block created through the API."""
        if self.start < 0:
            return -1
        text = self.doc.text  # type: ignore[union-attr]
        head = self.name_start + len(self.name) if self.name is not None else self.start + len(self.type)
        return _TRIVIA.match(text, head).end() + 1  # type: ignore[union-attr]

    # -- state --------------------------------------------------------------------------------
    @property
    def deleted(self) -> bool:
        return bool(self._flags & _DELETED)

    @deleted.setter
    def deleted(self, value: bool) -> None:
        self._flags = self._flags | _DELETED if value else self._flags & ~_DELETED

    @property
    def dirty(self) -> bool:
        return bool(self._flags & _DIRTY)

    @dirty.setter
    def dirty(self, value: bool) -> None:
        self._flags = self._flags | _DIRTY if value else self._flags & ~_DIRTY

    @property
    def plain(self) -> bool:
        """The reader's fast scan accepted the block and no edit has touched it since: its values
        are numbers, strings, references and Color/AColor/Vector/Transform of numbers only (no
        payload, no list), none of which can fail to decode."""
        return self._flags & (_PLAIN | _DIRTY) == _PLAIN

    @property
    def parsed(self) -> bool:
        """Whether the parameters have been read (the fast scan defers them)."""
        return self._params is not None

    @property
    def params(self) -> list[Param]:
        params = self._params
        if params is None:
            params = self._params = _read_body(self)  # type: ignore[misc]
        return params

    @params.setter
    def params(self, value: list[Param]) -> None:
        self._params = value

    @property
    def broken(self) -> "tuple[Broken, ...] | list[Broken]":
        return self._broken

    @broken.setter
    def broken(self, value: "list[Broken]") -> None:
        self._broken = value if value else _NO_BROKEN

    def __repr__(self) -> str:
        return f"Block({self.type} {self.name or ''} @{self.start}:{self.end})"


Item = Union[Trivia, Include, Block, Broken]


class Document:
    """One parsed file: its exact text, its items in order, and the errors a recovering read found.

    The reader keeps only the nodes (blocks, includes, unreadable text); the whitespace and
    comments between them are the gaps, and :attr:`items` gives them as :class:`Trivia` when
    someone asks (built once)."""

    def __init__(self, text: str, path: str | None, nodes: list[Item], errors: list[VrsceneError]) -> None:
        self.text = text
        self.path = path
        self.nodes = nodes                # Block, Include and Broken items in order (no Trivia)
        self.errors = errors
        self.lines = LineIndex(text)
        self.appended: list[Block] = []   # blocks created through the API, written at the end
        self.has_directives = False       # a comment holds "vrtool:" (set by the parser)
        self._items: list[Item] | None = None
        self._body_reader: object = None  # the reader of deferred block bodies (parser's)

    @property
    def items(self) -> list[Item]:
        """Every item in order: the nodes and the :class:`Trivia` between them; together their
        spans cover the text."""
        if self._items is None:
            self._items = list(self._with_trivia())
        return self._items

    def _with_trivia(self) -> Iterator[Item]:
        pos = 0
        for node in self.nodes:
            if node.start > pos:
                yield Trivia(pos, node.start)
            yield node
            pos = node.end
        if pos < len(self.text):
            yield Trivia(pos, len(self.text))

    def loc(self, offset: int) -> SourceLoc:
        line, col = self.lines.line_col(offset)
        return SourceLoc(self.path, line, col)

    def error(self, message: str, offset: int) -> VrsceneError:
        line, col = self.lines.line_col(offset)
        return VrsceneError(message, self.path, line, col)

    @property
    def blocks(self) -> list[Block]:
        return [item for item in self.nodes if type(item) is Block] + self.appended

    @property
    def includes(self) -> list[Include]:
        return [item for item in self.nodes if type(item) is Include]

    @property
    def modified(self) -> bool:
        return bool(self.appended) or any(
            type(i) is Block and i._flags & (_DELETED | _DIRTY) for i in self.nodes)

    def source(self, node: object) -> str:
        """Exact source text of a node."""
        return self.text[node.start:node.end]  # type: ignore[attr-defined]
