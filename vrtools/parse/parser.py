"""Text to lossless syntax tree: a recursive-descent reader in the shape of tomli's, that keeps spans.

Big payloads are never decoded here: a hex list's string is matched by one C-level regex, its
alphabet and header checked, and the typed numeric text lists are validated by a single regex each.
Recovering mode (for lint) records every error, keeps the unreadable text as :class:`Broken`
spans and goes on, so every block that can be read is returned and nothing is dropped.

Scale: most blocks of a scene (materials, nodes, settings of plain values) are matched by one
regex each (``_FAST_BLOCK``, a strict subset of the grammar) and their parameters are read on
first access; the reader makes no object for whitespace, and pauses the cyclic garbage collector
while it builds the tree. A scene of 10^6 small plugins loads in a few seconds and ~400 bytes each.

Error messages quote at most a short token of the text (``errors.short``), and nothing at all of a
text that does not look like a .vrscene (:func:`looks_like_scene`: a scene path can be a link to
any file), whose recovering read stops at its first error.
"""

from __future__ import annotations

import difflib
import re
import sys

from ..collector import collector_paused
from . import codecs
from . import syntax as _syntax
from .errors import VrsceneError, quote, short
from .names import IDENT as _IDENT
from .names import IDENT_PATTERN, NAME_PATTERN, NUMBER_PATTERN
from .names import NAME as _NAME
from .names import NUMBER as _NUMBER
from .syntax import (Block, Broken, Document, Include, Param, VCall, VName, VNode, VNumber, VString,
                     VTextList, VTuple)

_TRIVIA = re.compile(r"(?:[ \t\r\n\f\v\ufeff]+|//[^\n]*|/\*(?:[^*]|\*(?!/))*\*/)*")
_NUM_PATTERN = NUMBER_PATTERN
_INCLUDE = re.compile(r'#include[ \t]+"([^"\n]*)"')
_BLOCK_HEADER = re.compile(IDENT_PATTERN + r"(?:[ \t]+" + NAME_PATTERN + r")?[ \t\r\n]*\{")
_HEX_CALLS = frozenset({"ListIntHex", "ListFloatHex", "ListVectorHex", "ListColorHex", "TransformHex"})

_N = _NUM_PATTERN
_TRIPLE = r"\(\s*" + _N + r"\s*,\s*" + _N + r"\s*,\s*" + _N + r"\s*\)"
_FAST_LISTS = {
    "ListInt": re.compile(r"\(\s*(?:[-+]?\d+\s*(?:,\s*[-+]?\d+\s*)*)?\)", re.ASCII),
    "ListFloat": re.compile(r"\(\s*(?:" + _N + r"\s*(?:,\s*" + _N + r"\s*)*)?\)", re.ASCII),
    "ListVector": re.compile(r"\(\s*(?:Vector" + _TRIPLE + r"\s*(?:,\s*Vector" + _TRIPLE + r"\s*)*)?\)", re.ASCII),
    "ListColor": re.compile(r"\(\s*(?:Color" + _TRIPLE + r"\s*(?:,\s*Color" + _TRIPLE + r"\s*)*)?\)", re.ASCII),
}
#: Deepest nesting of List(...), (...) and interpolate(...) accepted (real files nest 4 or 5 deep).
MAX_DEPTH = 100
# Value constructors: name -> (min args, max args or None); checked at load.
CONSTRUCTORS: dict[str, tuple[int, int | None]] = {
    "Color": (3, 3), "AColor": (4, 4), "Vector": (3, 3), "Matrix": (3, 3), "Transform": (2, 2),
    "TransformHex": (1, None), "List": (0, None), "ListInt": (0, None), "ListFloat": (0, None),
    "ListVector": (0, None), "ListColor": (0, None), "ListString": (0, None), "ListIntHex": (1, None),
    "ListFloatHex": (1, None), "ListVectorHex": (1, None), "ListColorHex": (1, None),
    "interpolate": (1, None),
}
_NUMERIC_ARGS = {"Color", "AColor", "Vector"}


class _Fail(Exception):
    """Internal: a parse error at an offset; turned into VrsceneError with line and column."""

    def __init__(self, message: str, offset: int) -> None:
        super().__init__(message)
        self.message = message
        self.offset = offset


def _describe(text: str, pos: int, quoting: bool = True) -> str:
    """How an error message names what it found at ``pos``: a short printable token quoted (see
    :func:`~vrtools.parse.errors.short`), a character or its code point; with ``quoting`` off (a
    file that does not look like a .vrscene), nothing of the text but a control character's code."""
    if pos >= len(text):
        return "end of file"
    ch = text[pos]
    if ch == "\n" or ch == "\r":
        return "end of line"
    if not ch.isprintable() and not ch.isspace():
        return f"character U+{ord(ch):04X}"
    if not quoting:
        return "other text"
    m = _NAME.match(text, pos)
    if m:
        return quote(m.group())
    return repr(ch) if ch.isprintable() else f"character U+{ord(ch):04X}"


#: A line that starts a block or an #include: a text with none in its first part is not a scene.
_SCENE_LINE = re.compile(r"^[ \t\ufeff]*(?:#include[ \t]|" + IDENT_PATTERN + r"(?:[ \t]+" + NAME_PATTERN
                         + r")?[ \t\r\n]*\{)", re.MULTILINE)
_CONTROL = re.compile(r"[\x00-\x08\x0e-\x1f\x7f]")
#: How much of a text is looked at to tell whether it is a .vrscene at all.
SNIFF_CHARS = 1 << 16


def looks_like_scene(text: str) -> bool:
    """Whether a text that fails to parse is a (damaged) .vrscene rather than some other file:
    no control characters (binary data) and a line that opens a block or an #include in its
    first :data:`SNIFF_CHARS` characters. Errors in other files quote none of their text (a scene
    path may be a symbolic link to anything: ``/etc/passwd``, a key file)."""
    head = text[:SNIFF_CHARS]
    return _CONTROL.search(head) is None and _SCENE_LINE.search(head) is not None


class _Abandon(Exception):
    """Internal: the text is not a .vrscene; the recovering reader stops after its first error."""


class _Reader:
    def __init__(self, text: str, path: str | None, recover: bool, doc: Document | None = None) -> None:
        self.text = text
        self.n = len(text)
        self.path = path
        self.recover = recover
        self.doc = doc if doc is not None else Document(text, path, [], [])
        self.errors: list[VrsceneError] = self.doc.errors
        self.depth = 0
        self._scene_like: bool | None = None   # asked at the first error only
        self.top = 0                           # where the top-level item being read starts

    @property
    def scene_like(self) -> bool:
        if self._scene_like is None:
            self._scene_like = looks_like_scene(self.text)
        return self._scene_like

    def found(self, pos: int) -> str:
        """What an error message says was found at ``pos``."""
        return _describe(self.text, pos, self.scene_like)

    # -- helpers --------------------------------------------------------------------------------
    def skip(self, pos: int) -> int:
        if pos < self.n and self.text[pos] not in _TRIVIA_START:
            return pos  # the common case: no whitespace or comment here
        end = _TRIVIA.match(self.text, pos).end()  # type: ignore[union-attr]
        if end > pos:
            self.note_directives(pos, end)
        if self.text.startswith("/*", end):
            raise _Fail("unterminated '/*' comment: expected '*/' before the end of the file", end)
        return end

    def expect(self, pos: int, ch: str, what: str) -> int:
        if pos < self.n and self.text[pos] == ch:
            return pos + 1
        raise _Fail(f"expected {what}, found {self.found(pos)}", pos)

    def record(self, fail: _Fail) -> None:
        """Report an error: raise it (strict) or keep it and go on (recovering). In a text that
        does not look like a .vrscene the message quotes nothing of it, and the recovering reader
        stops there: the rest is one unreadable span, reported once."""
        message, offset = fail.message, fail.offset
        if not self.scene_like:   # said of the item's start: not even the error's column tells a token's length
            offset = self.top
            found = _describe(self.text, offset, False)
            message = f"expected a plugin block 'Type name {{' or #include, found {found}" + (
                "" if found.startswith("character U+") else ": this does not look like a .vrscene file")
        err = self.doc.error(message, offset)
        if not self.recover:
            raise err
        self.errors.append(err)
        if not self.scene_like:
            raise _Abandon()

    # -- file level -----------------------------------------------------------------------------
    def document(self) -> Document:
        """Read the whole text. The reader builds one small object per plugin block and none for
        the whitespace between them; the cyclic garbage collector, which would walk those objects
        over and over while millions of them are made, is paused meanwhile (nothing here makes
        garbage cycles)."""
        with collector_paused():
            try:
                return self._document()
            except _Abandon:
                self.doc.nodes.append(Broken(self.top, self.n, self.errors[-1].message))
                return self.doc

    def _document(self) -> Document:
        text, nodes, n, doc = self.text, self.doc.nodes, self.n, self.doc
        fast = _FAST_BLOCK.match
        intern = sys.intern
        pos = 0
        m = fast(text, pos)
        while True:
            # the common case: a run of blocks the fast scan proves well-formed (whitespace only
            # between and inside them); their parameters are read when first asked for
            while m is not None:
                end = m.end()
                type_name, name = m.group(1, 2)
                nodes.append(Block(m.start(1), end, intern(type_name), name, doc))
                pos = end
                m = fast(text, pos)
            self.top = pos
            try:
                end = self.skip(pos)          # comments, a byte order mark, ...
            except _Fail as fail:
                self.record(fail)
                nodes.append(Broken(fail.offset, n, fail.message))
                break
            if end >= n:
                break
            if end > pos:
                pos = end
                m = fast(text, pos)
                if m is not None:
                    continue
            self.top = pos
            try:
                if text.startswith("#", pos):
                    item, pos = self.include(pos)
                else:
                    item, pos = self.block(pos)
                nodes.append(item)
            except _Fail as fail:
                self.record(fail)
                resume = self.resync_top(max(fail.offset, pos + 1))
                nodes.append(Broken(pos, resume, fail.message))
                pos = resume
            m = fast(text, pos)
        return doc

    def note_directives(self, start: int, end: int) -> None:
        """Set ``has_directives`` when the trivia ``text[start:end]`` holds a ``vrtool:`` comment."""
        if not self.doc.has_directives and self.text.find("/", start, end) != -1 \
                and self.text.find("vrtool:", start, end) != -1:
            self.doc.has_directives = True  # a suppression comment: lint reads them, others need not

    def resync_top(self, pos: int) -> int:
        """The start of the next line that opens a block or an include, or the end of the text."""
        pattern = re.compile(r"\n(?=[ \t]*(?:#include|" + _BLOCK_HEADER.pattern + "))")
        m = pattern.search(self.text, pos)
        return m.end() if m else self.n

    def include(self, pos: int) -> tuple[Include, int]:
        m = _INCLUDE.match(self.text, pos)
        if not m:
            if self.text.startswith("#include", pos):
                raise _Fail('expected #include "path" with the path in double quotes on one line', pos)
            raise _Fail(f"unknown directive {self.found(pos + 1)}: expected #include", pos)
        return Include(pos, m.end(), m.group(1), m.start(1)), m.end()

    def block(self, pos: int) -> tuple[Block, int]:
        text = self.text
        m = _IDENT.match(text, pos)
        if not m:
            raise _Fail(f"expected a plugin block 'Type name {{' or #include, found {self.found(pos)}", pos)
        type_name = sys.intern(m.group())
        p = self.skip(m.end())
        name: str | None = None
        if p < self.n and text[p] != "{":
            nm = _NAME.match(text, p)
            if not nm:
                raise _Fail(f"expected a plugin name or '{{' after {quote(type_name)}, found {self.found(p)}", p)
            name = nm.group()
            p = self.skip(nm.end())
        label = f"{short(type_name)} {short(name)}" if name else short(type_name)
        p = self.expect(p, "{", f"'{{' to open the block of '{label}'")
        params: list[Param] = []
        broken: list[Broken] = []
        end, closed = self.body(p, pos, label, params, broken)
        block = Block(pos, end, type_name, name, self.doc, params, closed=closed)
        block.broken = broken
        return block, end

    def body(self, pos: int, block_start: int, label: str, params: list[Param],
             broken: list[Broken]) -> tuple[int, bool]:
        """Read parameters from ``pos`` (just after the '{') into ``params``; returns the end of the
        block and whether a '}' closed it."""
        text, n = self.text, self.n
        while True:
            try:
                p = self.skip(pos)
            except _Fail as fail:
                self.record(fail)
                broken.append(Broken(fail.offset, n, fail.message))
                return n, False
            if p >= n:
                self.record(_Fail(f"block '{label}' opened here is not closed: expected '}}' before the end of the file",
                                  block_start))
                return n, False
            if text[p] == "}":
                return p + 1, True
            if _BLOCK_HEADER.match(text, p) and text[p - 1] in "\n\r" and not _IDENT_EQ.match(text, p):
                self.record(_Fail(f"block '{label}' opened here is not closed: expected '}}' before the next block", block_start))
                return pos, False
            try:
                pos = self.param(params, pos, p)
            except _Fail as fail:
                self.record(fail)
                resume = self.resync_param(max(fail.offset, p))
                broken.append(Broken(p, resume, fail.message))
                pos = resume

    def resync_param(self, pos: int) -> int:
        """After a bad parameter: just past the next ';', or before a '}' or a line 'name=' ."""
        m = _PARAM_SYNC.search(self.text, pos)
        if not m:
            return self.n
        return m.end() if m.group() == ";" else m.start() + (1 if m.group().startswith("\n") else 0)

    def param(self, params: list[Param], lead: int, pos: int) -> int:
        text = self.text
        m = _IDENT.match(text, pos)
        if not m:
            raise _Fail(f"expected a parameter name or '}}', found {self.found(pos)}", pos)
        name = m.group()
        p = self.skip(m.end())
        p = self.expect(p, "=", f"'=' after parameter name {quote(name)}")
        p = self.skip(p)
        value, vend = self.value(p)
        p = self.skip(vend)
        if p >= self.n or text[p] != ";":
            raise _Fail(f"expected ';' after the value of {quote(name)}, found {self.found(p)}", vend)
        nl = text.rfind("\n", lead, pos)
        line_start = nl + 1 if nl != -1 and not text[nl + 1:pos].strip() else pos
        params.append(Param(pos, p + 1, name, value, line_start))
        return p + 1

    # -- values ---------------------------------------------------------------------------------
    def value(self, pos: int) -> tuple[VNode, int]:
        text = self.text
        if pos >= self.n:
            raise _Fail("expected a value, found end of file", pos)
        ch = text[pos]
        if ch == '"' or ch == "'":
            end = text.find(ch, pos + 1)
            if end == -1:
                raise _Fail(f"unterminated string: expected a closing {ch} before the end of the file", pos)
            return VString(pos, end + 1), end + 1
        m = _NUMBER.match(text, pos)
        if m:
            return VNumber(pos, m.end()), m.end()
        m = _NAME.match(text, pos)
        if not m:
            if ch == "(":
                return self.tuple(pos)
            raise _Fail(f"expected a value, found {self.found(pos)}", pos)
        name_end = m.end()
        p = self.skip(name_end)
        if p >= self.n or text[p] != "(":
            return VName(pos, name_end), name_end
        name = m.group()
        if name not in CONSTRUCTORS:
            close = difflib.get_close_matches(name, CONSTRUCTORS, n=1)
            hint = f"; did you mean '{close[0]}'" if close else f": expected one of {', '.join(sorted(CONSTRUCTORS))}"
            raise _Fail(f"unknown value type {quote(name)}{hint}", pos)
        if name in _NUMERIC_ARGS:
            nm = _NUMBER_ARGS.match(text, p)
            if nm:  # Color/AColor/Vector of plain numbers: one regex instead of the argument loop
                spans = [nm.span(i) for i in range(1, 5) if nm.start(i) != -1]
                call = VCall(pos, nm.end(), name, [VNumber(a, b) for a, b in spans])
                return self.check_call(call), nm.end()
        fast = _FAST_LISTS.get(name)
        if fast is not None:
            fm = fast.match(text, p)
            if fm:
                return VTextList(pos, fm.end(), name, p), fm.end()
        args, end = self.arguments(p, name)
        return self.check_call(VCall(pos, end, name, args)), end

    def arguments(self, pos: int, name: str) -> tuple[list[VNode], int]:
        self.depth += 1
        try:
            return self._arguments(pos, name)
        finally:
            self.depth -= 1

    def _arguments(self, pos: int, name: str) -> tuple[list[VNode], int]:
        if self.depth > MAX_DEPTH:
            raise _Fail(f"values nested deeper than {MAX_DEPTH} levels: expected a flatter value", pos)
        text = self.text
        args: list[VNode] = []
        p = self.skip(pos + 1)
        if p < self.n and text[p] == ")":
            return args, p + 1
        hex_call = name in _HEX_CALLS
        while True:
            node, p = self.value(p)
            args.append(node)
            p = self.skip(p)
            if p < self.n and text[p] == ",":
                p = self.skip(p + 1)
                continue
            if p < self.n and text[p] == ")":
                return args, p + 1
            if hex_call and p < self.n and text[p] in "\"'":
                continue  # a payload split into adjacent strings
            raise _Fail(f"expected ',' or ')' in {name}(...), found {self.found(p)}", p)

    def tuple(self, pos: int) -> tuple[VTuple, int]:
        items, end = self.arguments(pos, "(...)")
        return VTuple(pos, end, items), end

    def check_call(self, call: VCall) -> VCall:
        """Arity and argument kinds of value constructors, and payload syntax of hex lists."""
        name, args = call.name, call.args
        low, high = CONSTRUCTORS[name]
        if len(args) < low or (high is not None and len(args) > high):
            want = f"{low}" if low == high else f"at least {low}"
            raise _Fail(f"{name}(...) takes {want} arguments, found {len(args)}", call.start)
        if name in _NUMERIC_ARGS:
            for a in args:
                if not isinstance(a, VNumber):
                    raise _Fail(f"{name}(...) takes numbers, found {self.found(a.start)}", a.start)
        elif name == "Matrix":
            for a in args:
                if not (isinstance(a, VCall) and a.name == "Vector"):
                    raise _Fail(f"Matrix(...) takes three Vector(...) columns, found {self.found(a.start)}", a.start)
        elif name == "Transform":
            m, off = args
            if not (isinstance(m, VCall) and m.name == "Matrix"):
                raise _Fail(f"Transform(...) takes a Matrix(...) first, found {self.found(m.start)}", m.start)
            if not (isinstance(off, VCall) and off.name == "Vector"):
                raise _Fail(f"Transform(...) takes a Vector(...) offset second, found {self.found(off.start)}", off.start)
        elif name in _HEX_CALLS:
            self.check_payload(call)
        elif name == "interpolate":
            for a in args:
                if not (isinstance(a, VTuple) and len(a.items) == 2 and isinstance(a.items[0], VNumber)):
                    raise _Fail("interpolate(...) takes (time, value) keys, found "
                                f"{self.found(a.start)}", a.start)
        elif name in ("ListInt", "ListFloat"):
            for a in args:
                if not isinstance(a, VNumber):
                    raise _Fail(f"{name}(...) takes numbers, found {self.found(a.start)}", a.start)
                if name == "ListInt" and not _INT.fullmatch(self.text, a.start, a.end):
                    raise _Fail(f"ListInt(...) takes integers, found {self.found(a.start)}", a.start)
        elif name in ("ListVector", "ListColor"):
            item = name[4:]
            for a in args:
                if not (isinstance(a, VCall) and a.name == item):
                    raise _Fail(f"{name}(...) takes {item}(...) items, found {self.found(a.start)}", a.start)
        elif name == "ListString":
            for a in args:
                if not isinstance(a, VString):
                    raise _Fail(f"ListString(...) takes strings, found {self.found(a.start)}", a.start)
        return call

    def check_payload(self, call: VCall) -> None:
        for a in call.args:
            if not isinstance(a, VString):
                raise _Fail(f"{call.name}(...) takes a quoted payload, found {self.found(a.start)}", a.start)
        first = call.args[0]
        if len(call.args) == 1:
            payload, base = self.text[first.start + 1:first.end - 1], first.start + 1
            try:
                codecs.check_syntax(payload)
            except codecs.CodecError as exc:
                raise _Fail(f"bad {call.name} payload: {exc}", base + (exc.offset or 0)) from None
            if call.name == "TransformHex" and len(payload) != codecs.TRANSFORM_HEX_LEN:
                raise _Fail(f"TransformHex needs {codecs.TRANSFORM_HEX_LEN} hex digits, found {len(payload)}", first.start)
        else:
            try:
                codecs.check_syntax(payload_text(self.text, call))
            except codecs.CodecError as exc:
                raise _Fail(f"bad {call.name} payload: {exc}", first.start) from None


_TRIVIA_START = frozenset(" \t\r\n\f\v\ufeff/")
_NUM_GROUP = r"(" + _NUM_PATTERN + r")"
_NUMBER_ARGS = re.compile(r"\(\s*" + _NUM_GROUP + r"\s*,\s*" + _NUM_GROUP + r"\s*,\s*" + _NUM_GROUP
                          + r"(?:\s*,\s*" + _NUM_GROUP + r")?\s*\)", re.ASCII)
_INT = re.compile(r"[-+]?\d+", re.ASCII)
_IDENT_EQ = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\s*=")
_PARAM_SYNC = re.compile(r";|(?=\})|\n(?=[ \t]*[A-Za-z_][A-Za-z0-9_]*[ \t]*=)")


# ---- the fast scan -----------------------------------------------------------------------------
# One regex match per block for the blocks most scenes are made of: parameters whose values are
# numbers, strings, references, Color/AColor/Vector of numbers or Transform(Matrix(...), Vector(...)),
# with only whitespace between tokens inside the block. Every text it accepts the reader above
# accepts too, with the same tree (the same tokens, the same end): it is the grammar restricted to
# those cases, with possessive repeats so that nothing is matched two ways. A block it does not
# accept (a payload, a list, a comment inside, an error) is read by the reader as before.
_FN = NUMBER_PATTERN   # every context below puts ',', ')' or ';' after a number: never a name character
_FW = r"\s*+"
_FV = r"Vector\(" + _FW + _FN + (_FW + "," + _FW + _FN) * 2 + _FW + r"\)"
_FAST_VALUE = ("(?>" + "|".join([   # atomic: the first alternative that matches is the value's reading
    _FN,
    r'"[^"]*+"', r"'[^']*+'",
    r"Color\(" + _FW + _FN + (_FW + "," + _FW + _FN) * 2 + _FW + r"\)",
    r"AColor\(" + _FW + _FN + (_FW + "," + _FW + _FN) * 3 + _FW + r"\)",
    _FV,
    r"Transform\(" + _FW + r"Matrix\(" + _FW + _FV + (_FW + "," + _FW + _FV) * 2 + _FW + r"\)"
    + _FW + "," + _FW + _FV + _FW + r"\)",
    NAME_PATTERN + "+",
]) + ")")
_FAST_BLOCK = re.compile(
    _FW + "(" + IDENT_PATTERN + r")(?:[ \t]++(" + NAME_PATTERN + r"+))?" + _FW + r"\{"
    r"(?:" + _FW + IDENT_PATTERN + _FW + "=" + _FW + _FAST_VALUE + _FW + ";)*+" + _FW + r"\}",
    re.ASCII)


# One parameter of a scanned block: its name, then which kind of value (a number, a string, a
# Color/AColor/Vector, a reference, or another) by the group that matched.
_FAST_PARAM = re.compile(
    _FW + "(" + IDENT_PATTERN + ")" + _FW + "=" + _FW + "(?>"
    "(" + _FN + ")|"
    r"(\"[^\"]*+\"|'[^']*+')|"
    r"((?:A?Color|Vector)(?=\())|"
    "(" + NAME_PATTERN + r"+)(?!\s*+\()|"
    "()"                                  # anything else (Transform): read by the reader's value rule
    ")",
    re.ASCII)
_FAST_END = re.compile(_FW + ";")


def parse_block_body(block: Block) -> list[Param]:
    """The parameters of a block the fast scan accepted (so they parse: no error is possible).

    The common values are built straight from one regex match each; the others (Transform) go
    through the reader's own value rule. The tree is the one the reader builds (the property
    tests compare the two)."""
    doc = block.doc
    assert doc is not None
    text = doc.text
    reader = doc._body_reader
    if reader is None:
        reader = doc._body_reader = _Reader(text, doc.path, False, doc)
    assert isinstance(reader, _Reader)
    params: list[Param] = []
    append = params.append
    match, end_match, numbers = _FAST_PARAM.match, _FAST_END.match, _NUMBER_ARGS.match
    close = block.end - 1
    pos = block.body_start
    try:
        while True:
            m = match(text, pos)
            if m is None:
                break
            start = m.start(1)
            kind = m.lastindex
            if kind == 2:
                a, vend = m.span(2)
                node: VNode = VNumber(a, vend)
            elif kind == 3:
                a, vend = m.span(3)
                node = VString(a, vend)
            elif kind == 5:
                a, vend = m.span(5)
                node = VName(a, vend)
            elif kind == 4:
                a, paren = m.span(4)
                nm = numbers(text, paren)
                if nm is None:
                    node, vend = reader.value(a)
                else:   # the scan checked the arity: Color and Vector take 3 numbers, AColor 4
                    vend = nm.end()
                    regs = nm.regs
                    args: list[VNode] = [VNumber(*regs[1]), VNumber(*regs[2]), VNumber(*regs[3])]
                    if regs[4][0] != -1:
                        args.append(VNumber(*regs[4]))
                    node = VCall(a, vend, text[a:paren], args)
            else:
                node, vend = reader.value(m.end())
            e = end_match(text, vend)
            assert e is not None
            nl = text.rfind("\n", pos, start)
            append(Param(start, e.end(), m.group(1), node, nl + 1 if nl != -1 else start))
            pos = e.end()
    except (_Fail, VrsceneError, AssertionError):
        return _read_block_params(reader, block)
    if _FAST_END_BLOCK.match(text, pos).end() != close:  # type: ignore[union-attr]
        return _read_block_params(reader, block)
    return params


def _read_block_params(reader: "_Reader", block: Block) -> list[Param]:
    """The parameters as the full reader reads the block: for the rare text the one-regex body
    reader does not follow (the reader is the grammar; the fast scan only a shortcut to it)."""
    full, end = reader.block(block.start)
    if end != block.end:
        raise AssertionError(f"block '{block.type} {block.name}' at {block.start}: the fast scan ends it at "
                             f"{block.end}, the reader at {end}")
    return full.params


_FAST_END_BLOCK = re.compile(_FW)
_syntax.set_body_reader(parse_block_body)


def payload_text(text: str, call: VCall) -> str:
    """The payload of a hex call, its string pieces joined without their quotes."""
    if len(call.args) == 1:
        a = call.args[0]
        return text[a.start + 1:a.end - 1]
    return "".join(text[a.start + 1:a.end - 1] for a in call.args)


def parse_document(text: str, path: str | None = None, *, recover: bool = False) -> Document:
    """Parse one file's text. Raises :class:`VrsceneError` at the first error unless ``recover``."""
    return _Reader(text, path, recover).document()


def parse_value_text(text: str) -> tuple[Document, VNode]:
    """Parse a standalone value (for the API and tests); the whole text must be one value."""
    reader = _Reader(text, None, False)
    reader._scene_like = True   # a value, not a file: its errors say what they found
    try:
        p = reader.skip(0)
        node, end = reader.value(p)
        end = reader.skip(end)
        if end != len(text):
            raise _Fail(f"expected the end of the value, found {reader.found(end)}", end)
    except _Fail as fail:
        reader.record(fail)
        raise AssertionError("unreachable")  # record raises in strict mode
    return reader.doc, node
