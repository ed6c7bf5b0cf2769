"""Text to lossless syntax tree: a recursive-descent reader in the shape of tomli's, that keeps spans.

Big payloads are never decoded here: a hex list's string is matched by one C-level regex, its
alphabet and header checked, and the typed numeric text lists are validated by a single regex each.
Recovering mode (for lint) records every error, keeps the unreadable text as :class:`Broken`
spans and goes on, so every block that can be read is returned and nothing is dropped.
"""

from __future__ import annotations

import difflib
import re

from . import codecs
from .errors import VrsceneError
from .names import IDENT as _IDENT
from .names import IDENT_PATTERN, NAME_PATTERN, NUMBER_PATTERN
from .names import NAME as _NAME
from .names import NUMBER as _NUMBER
from .syntax import (Block, Broken, Document, Include, Param, Trivia, VCall, VName, VNode,
                     VNumber, VString, VTextList, VTuple)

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


def _describe(text: str, pos: int) -> str:
    """How an error message names what it found at ``pos``."""
    if pos >= len(text):
        return "end of file"
    m = _NAME.match(text, pos)
    if m:
        token = m.group()
        return f"'{token[:40]}{'...' if len(token) > 40 else ''}'"
    ch = text[pos]
    if ch == "\n" or ch == "\r":
        return "end of line"
    return repr(ch) if ch.isprintable() else f"character U+{ord(ch):04X}"


class _Reader:
    def __init__(self, text: str, path: str | None, recover: bool) -> None:
        self.text = text
        self.n = len(text)
        self.path = path
        self.recover = recover
        self.errors: list[VrsceneError] = []
        self.doc = Document(text, path, [], self.errors)
        self.depth = 0

    # -- helpers --------------------------------------------------------------------------------
    def skip(self, pos: int) -> int:
        if pos < self.n and self.text[pos] not in _TRIVIA_START:
            return pos  # the common case: no whitespace or comment here
        end = _TRIVIA.match(self.text, pos).end()  # type: ignore[union-attr]
        if not self.doc.has_directives and self.text.find("/", pos, end) != -1 \
                and self.text.find("vrtool:", pos, end) != -1:
            self.doc.has_directives = True  # a suppression comment: lint reads them, others need not
        if self.text.startswith("/*", end):
            raise _Fail("unterminated '/*' comment: expected '*/' before the end of the file", end)
        return end

    def expect(self, pos: int, ch: str, what: str) -> int:
        if pos < self.n and self.text[pos] == ch:
            return pos + 1
        raise _Fail(f"expected {what}, found {_describe(self.text, pos)}", pos)

    def record(self, fail: _Fail) -> None:
        err = self.doc.error(fail.message, fail.offset)
        if not self.recover:
            raise err
        self.errors.append(err)

    # -- file level -----------------------------------------------------------------------------
    def document(self) -> Document:
        text, items = self.text, self.doc.items
        pos = 0
        while True:
            try:
                end = self.skip(pos)
            except _Fail as fail:
                self.record(fail)
                items.append(Broken(fail.offset, self.n, fail.message))
                if pos < fail.offset:
                    items.insert(-1, Trivia(pos, fail.offset))
                break
            if end > pos:
                items.append(Trivia(pos, end))
            pos = end
            if pos >= self.n:
                break
            try:
                if text.startswith("#", pos):
                    item, pos = self.include(pos)
                else:
                    item, pos = self.block(pos)
                items.append(item)
            except _Fail as fail:
                self.record(fail)
                resume = self.resync_top(max(fail.offset, pos + 1))
                items.append(Broken(pos, resume, fail.message))
                pos = resume
        return self.doc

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
            raise _Fail(f"unknown directive {_describe(self.text, pos + 1)}: expected #include", pos)
        return Include(pos, m.end(), m.group(1), m.start(1)), m.end()

    def block(self, pos: int) -> tuple[Block, int]:
        text = self.text
        m = _IDENT.match(text, pos)
        if not m:
            raise _Fail(f"expected a plugin block 'Type name {{' or #include, found {_describe(text, pos)}", pos)
        type_name = m.group()
        p = self.skip(m.end())
        name: str | None = None
        name_start = -1
        if p < self.n and text[p] != "{":
            nm = _NAME.match(text, p)
            if not nm:
                raise _Fail(f"expected a plugin name or '{{' after '{type_name}', found {_describe(text, p)}", p)
            name, name_start = nm.group(), p
            p = self.skip(nm.end())
        label = f"{type_name} {name}" if name else type_name
        p = self.expect(p, "{", f"'{{' to open the block of '{label}'")
        block = Block(pos, -1, type_name, name, name_start, p, -1, [])
        self.body(block, label)
        return block, block.end

    def body(self, block: Block, label: str) -> None:
        text, n = self.text, self.n
        pos = block.body_start
        while True:
            try:
                p = self.skip(pos)
            except _Fail as fail:
                self.record(fail)
                block.broken.append(Broken(fail.offset, n, fail.message))
                block.end = n
                return
            if p >= n:
                self.record(_Fail(f"block '{label}' opened here is not closed: expected '}}' before the end of the file",
                                  block.start))
                block.end = n
                return
            if text[p] == "}":
                block.close, block.end = p, p + 1
                return
            if _BLOCK_HEADER.match(text, p) and text[p - 1] in "\n\r" and not _IDENT_EQ.match(text, p):
                self.record(_Fail(f"block '{label}' opened here is not closed: expected '}}' before the next block", block.start))
                block.end = pos
                return
            try:
                pos = self.param(block, pos, p)
            except _Fail as fail:
                self.record(fail)
                resume = self.resync_param(max(fail.offset, p))
                block.broken.append(Broken(p, resume, fail.message))
                pos = resume

    def resync_param(self, pos: int) -> int:
        """After a bad parameter: just past the next ';', or before a '}' or a line 'name=' ."""
        m = _PARAM_SYNC.search(self.text, pos)
        if not m:
            return self.n
        return m.end() if m.group() == ";" else m.start() + (1 if m.group().startswith("\n") else 0)

    def param(self, block: Block, lead: int, pos: int) -> int:
        text = self.text
        m = _IDENT.match(text, pos)
        if not m:
            raise _Fail(f"expected a parameter name or '}}', found {_describe(text, pos)}", pos)
        name = m.group()
        p = self.skip(m.end())
        p = self.expect(p, "=", f"'=' after parameter name '{name}'")
        p = self.skip(p)
        value, vend = self.value(p)
        p = self.skip(vend)
        if p >= self.n or text[p] != ";":
            raise _Fail(f"expected ';' after the value of '{name}', found {_describe(text, p)}", vend)
        nl = text.rfind("\n", lead, pos)
        line_start = nl + 1 if nl != -1 and not text[nl + 1:pos].strip() else pos
        block.params.append(Param(pos, p + 1, name, value, line_start))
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
            raise _Fail(f"expected a value, found {_describe(text, pos)}", pos)
        name_end = m.end()
        p = self.skip(name_end)
        if p >= self.n or text[p] != "(":
            return VName(pos, name_end), name_end
        name = m.group()
        if name not in CONSTRUCTORS:
            close = difflib.get_close_matches(name, CONSTRUCTORS, n=1)
            hint = f"; did you mean '{close[0]}'" if close else f": expected one of {', '.join(sorted(CONSTRUCTORS))}"
            raise _Fail(f"unknown value type '{name}'{hint}", pos)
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
            raise _Fail(f"expected ',' or ')' in {name}(...), found {_describe(text, p)}", p)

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
                    raise _Fail(f"{name}(...) takes numbers, found {_describe(self.text, a.start)}", a.start)
        elif name == "Matrix":
            for a in args:
                if not (isinstance(a, VCall) and a.name == "Vector"):
                    raise _Fail(f"Matrix(...) takes three Vector(...) columns, found {_describe(self.text, a.start)}", a.start)
        elif name == "Transform":
            m, off = args
            if not (isinstance(m, VCall) and m.name == "Matrix"):
                raise _Fail(f"Transform(...) takes a Matrix(...) first, found {_describe(self.text, m.start)}", m.start)
            if not (isinstance(off, VCall) and off.name == "Vector"):
                raise _Fail(f"Transform(...) takes a Vector(...) offset second, found {_describe(self.text, off.start)}", off.start)
        elif name in _HEX_CALLS:
            self.check_payload(call)
        elif name == "interpolate":
            for a in args:
                if not (isinstance(a, VTuple) and len(a.items) == 2 and isinstance(a.items[0], VNumber)):
                    raise _Fail("interpolate(...) takes (time, value) keys, found "
                                f"{_describe(self.text, a.start)}", a.start)
        elif name in ("ListInt", "ListFloat"):
            for a in args:
                if not isinstance(a, VNumber):
                    raise _Fail(f"{name}(...) takes numbers, found {_describe(self.text, a.start)}", a.start)
                if name == "ListInt" and not _INT.fullmatch(self.text, a.start, a.end):
                    raise _Fail(f"ListInt(...) takes integers, found {_describe(self.text, a.start)}", a.start)
        elif name in ("ListVector", "ListColor"):
            item = name[4:]
            for a in args:
                if not (isinstance(a, VCall) and a.name == item):
                    raise _Fail(f"{name}(...) takes {item}(...) items, found {_describe(self.text, a.start)}", a.start)
        elif name == "ListString":
            for a in args:
                if not isinstance(a, VString):
                    raise _Fail(f"ListString(...) takes strings, found {_describe(self.text, a.start)}", a.start)
        return call

    def check_payload(self, call: VCall) -> None:
        for a in call.args:
            if not isinstance(a, VString):
                raise _Fail(f"{call.name}(...) takes a quoted payload, found {_describe(self.text, a.start)}", a.start)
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
    try:
        p = reader.skip(0)
        node, end = reader.value(p)
        end = reader.skip(end)
        if end != len(text):
            raise _Fail(f"expected the end of the value, found {_describe(text, end)}", end)
    except _Fail as fail:
        reader.record(fail)
        raise AssertionError("unreachable")  # record raises in strict mode
    return reader.doc, node
