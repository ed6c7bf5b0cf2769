"""Suppression comments inside scenes: ``// vrtool: noqa VR301`` on a line, and
``// vrtool: disable VR301`` ... ``// vrtool: enable VR301`` around a region (codes optional:
without codes, every rule). Prefixes such as ``VR3`` work as in ``--select``.

Directives are read from the comments of the lossless syntax tree (:func:`comments`), never from
raw text: a ``// vrtool: noqa`` inside a string literal is part of the string and suppresses
nothing. A directive lives in a line comment (``//`` to the end of the line), possibly after other
comment text on that line; a block comment ``/* ... */`` holds none.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Iterator

from ..diagnostics import Diagnostic, SourceLoc
from ..parse.syntax import Block, Broken, Document, Include, VCall, VString, VTuple

_DIRECTIVE = re.compile(r"//[ \t]*vrtool:[ \t]*(noqa|disable|enable)\b([^\n]*)")
_CODE = re.compile(r"VR\d{1,3}")
#: In text the reader could not parse: strings (as the reader reads them: to the same quote, or
#: to the end of the span when unclosed) and comments; nothing else matters for directives.
_BROKEN_TOKENS = re.compile(r"\"[^\"]*\"?|'[^']*'?|//[^\n]*|/\*(?:[^*]|\*(?!/))*(?:\*/)?")


def _opaque_spans(doc: Document) -> list[tuple[int, int, bool]]:
    """(start, end, broken) of the tree's spans where a '/' does not start a comment, in order:
    string literals, ``#include`` lines, and unparsable (``Broken``) text (``broken`` True: it is
    scanned for strings and comments by :data:`_BROKEN_TOKENS`). Outside these spans the grammar
    has no '/' (names, numbers and punctuation hold none), so every '/' there opens a comment."""
    spans: list[tuple[int, int, bool]] = []
    for item in doc.items:
        t = type(item)
        if t is Include or t is Broken:
            spans.append((item.start, item.end, t is Broken))
        elif t is Block:
            assert isinstance(item, Block)
            if item.new_text is not None or item.start < 0:
                continue  # created through the API: not part of the text
            inner: list[tuple[int, int, bool]] = [(b.start, b.end, True) for b in item.broken]
            for param in item.params:
                if param.start < 0 or param.value is None:
                    continue  # added through the API: its text is not in the document
                stack: list[object] = [param.value]
                while stack:
                    node = stack.pop()
                    nt = type(node)
                    if nt is VString:
                        inner.append((node.start, node.end, False))  # type: ignore[attr-defined]
                    elif nt is VCall:
                        stack.extend(node.args)  # type: ignore[attr-defined]
                    elif nt is VTuple:
                        stack.extend(node.items)  # type: ignore[attr-defined]
            if inner:
                spans.extend(sorted(inner))
    return spans


def _code_comments(text: str, start: int, end: int) -> Iterator[tuple[int, int]]:
    """Comments in ``text[start:end]``, a stretch of tokens and trivia holding no string."""
    find = text.find
    i = find("/", start, end)
    while i != -1:
        if text.startswith("//", i, end):
            stop = find("\n", i, end)
            stop = end if stop == -1 else stop
            yield i, stop
        elif text.startswith("/*", i, end):
            stop = find("*/", i + 2, end)
            stop = end if stop == -1 else stop + 2
            yield i, stop
        else:
            stop = i + 1  # a lone '/': only in text the reader rejected
        i = find("/", stop, end)


def comments(doc: Document) -> Iterator[tuple[int, int]]:
    """(start, end) offsets of every comment of ``doc``, in order: ``//`` line comments (without
    the newline) and ``/* */`` block comments, from the syntax tree's trivia (see
    :func:`_opaque_spans`)."""
    text = doc.text
    pos = 0
    for start, end, broken in _opaque_spans(doc):
        if start < pos:
            continue  # cannot happen for a tree the reader built; never scan a span twice
        yield from _code_comments(text, pos, start)
        if broken:
            for m in _BROKEN_TOKENS.finditer(text, start, end):
                if text.startswith("/", m.start()):
                    yield m.span()
        pos = end
    yield from _code_comments(text, pos, len(text))


@dataclass
class Suppression:
    kind: str                    # "noqa" or "disable"
    codes: tuple[str, ...]       # empty: all codes
    loc: SourceLoc
    first_line: int
    last_line: int               # inclusive; a region left open runs to the end of the file
    used: set[str] = field(default_factory=set)

    def covers(self, code: str) -> bool:
        return not self.codes or any(code.startswith(c) for c in self.codes)


def parse_suppressions(doc: Document) -> list[Suppression]:
    """Every noqa line and disable/enable region of one document."""
    found: list[Suppression] = []
    if not doc.has_directives:  # the parser saw no comment holding "vrtool:": nothing to walk
        return found
    open_regions: list[Suppression] = []
    last_line = doc.text.count("\n") + 1
    text = doc.text
    for start, end in comments(doc):
        if not text.startswith("//", start):
            continue  # a block comment holds no directive
        m = _DIRECTIVE.search(text, start, end)
        if m is None:
            continue
        loc = doc.loc(m.start())
        codes = tuple(_CODE.findall(m.group(2)))
        kind = m.group(1)
        if kind == "noqa":
            found.append(Suppression("noqa", codes, loc, loc.line, loc.line))
        elif kind == "disable":
            region = Suppression("disable", codes, loc, loc.line, last_line)
            open_regions.append(region)
            found.append(region)
        else:
            for region in reversed(open_regions):
                if not codes or set(codes) & set(region.codes) or not region.codes:
                    region.last_line = loc.line
                    open_regions.remove(region)
                    break
    return found


def apply_suppressions(diags: list[Diagnostic], suppressions: dict[str, list[Suppression]]) -> list[Diagnostic]:
    """Drop suppressed diagnostics, marking the suppressions that were used."""
    kept = []
    for d in diags:
        hit = None
        if d.loc is not None:
            for s in suppressions.get(d.loc.path or "", []):
                if s.first_line <= d.loc.line <= s.last_line and s.covers(d.code):
                    hit = s
                    break
        if hit is None:
            kept.append(d)
        else:
            hit.used.add(d.code)
    return kept
