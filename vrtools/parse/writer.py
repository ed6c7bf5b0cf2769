"""Writing: values to V-Ray text, documents back to text (verbatim where unmodified), canonical format.

New numbers are written so that they read back to the same float32 (shortest round-trip form);
transform offsets, which V-Ray keeps as doubles, keep float64 precision. Lists above
:data:`ZIPC_THRESHOLD` elements are written as ZIPC payloads, smaller ones as text.
"""

from __future__ import annotations

from typing import Any, Iterable

import numpy as np

from . import codecs
from .names import PluginBase, check_reference_name
from .syntax import Block, Document, Include, Param, Trivia, VCall, VName, VNode, VNumber, VString, VTextList, VTuple
from .values import (AColor, Color, Interpolated, Matrix, OutputRef, PluginRef, Transform,
                     TypedList, Vector)

#: Lists with more elements than this are written as ZIPC payloads.
ZIPC_THRESHOLD = 64
INDENT = "  "


def format_float32(x: float) -> str:
    """Shortest text that reads back to the same float32; integral values without '.0'."""
    f = np.float32(x)
    if not np.isfinite(f):
        raise ValueError(f"cannot write non-finite number {x!r}: the .vrscene format has no nan/inf")
    s = np.format_float_positional(f, unique=True, trim="-") if 1e-5 <= abs(f) < 1e16 or f == 0 \
        else np.format_float_scientific(f, unique=True, trim="-", exp_digits=2)
    return "0" if s == "-0" and not np.signbit(f) else s


def format_float64(x: float) -> str:
    """Shortest text that reads back to the same double."""
    if not np.isfinite(x):
        raise ValueError(f"cannot write non-finite number {x!r}: the .vrscene format has no nan/inf")
    s = repr(float(x))
    return s[:-2] if s.endswith(".0") else s


def _number(x: Any) -> str:
    if isinstance(x, (bool, np.bool_)):
        return "1" if x else "0"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    return format_float32(float(x))


def _time(t: Any) -> str:
    """Keyframe times keep double precision (V-Ray reads them as doubles)."""
    return str(int(t)) if isinstance(t, (int, np.integer)) else format_float64(float(t))


def _tuple(name: str, values: Iterable[float]) -> str:
    return f"{name}({', '.join(format_float32(v) for v in values)})"


def _string(s: str) -> str:
    quote = getattr(s, "quote", None)
    if quote and quote not in s:
        return f"{quote}{s}{quote}"
    if '"' not in s:
        return f'"{s}"'
    if "'" not in s:
        return f"'{s}'"
    raise ValueError("a .vrscene string cannot hold both ' and \" (the format has no escapes)")


def _matrix(m: Matrix) -> str:
    return "Matrix(" + ", ".join(_tuple("Vector", m.array[:, i]) for i in range(3)) + ")"


def _transform(t: Transform) -> str:
    off = ", ".join(format_float64(v) for v in t.offset)
    return f"Transform({_matrix(t.matrix)}, Vector({off}))"


def _typed_array(kind: str, arr: np.ndarray) -> str:
    if kind == "ListString":
        return "ListString(" + ", ".join(_string(str(s)) for s in arr) + ")"
    if kind == "ListInt":
        a = np.asarray(arr)
        if a.size and not np.issubdtype(a.dtype, np.integer) and not np.array_equal(a, np.round(a)):
            raise ValueError("ListInt needs integers")
        a = a.astype(np.int64).reshape(-1)
        if a.size and (a.max() > 2**31 - 1 or a.min() < -2**31):
            raise ValueError("ListInt values must fit in 32 bits")
        a = a.astype("<i4")
        if a.size > ZIPC_THRESHOLD:
            return f'ListIntHex("{codecs.encode_zipc(a.tobytes())}")'
        return "ListInt(" + ",".join(str(v) for v in a.tolist()) + ")"
    width = 3 if kind in ("ListVector", "ListColor") else 1
    a = np.asarray(arr, dtype=np.float64)
    if width == 3 and (a.ndim != 2 or a.shape[1] != 3) and a.size % 3 == 0:
        a = a.reshape(-1, 3)
    if width == 3 and (a.ndim != 2 or a.shape[1] != 3):
        raise ValueError(f"{kind} needs an (n, 3) array, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"cannot write non-finite numbers in {kind}: the .vrscene format has no nan/inf")
    a32 = a.astype("<f4")
    if a32.shape[0] > ZIPC_THRESHOLD:
        return f'{kind}Hex("{codecs.encode_zipc(a32.tobytes())}")'
    if width == 1:
        return f"{kind}(" + ",".join(format_float32(v) for v in a32.tolist()) + ")"
    item = kind[4:]
    return f"{kind}(" + ",".join(_tuple(item, row) for row in a32.tolist()) + ")"


def format_value(value: Any) -> str:
    """V-Ray text for a Python value (see :mod:`vrtools.parse.values` for the types)."""
    if isinstance(value, (bool, int, float, np.integer, np.floating, np.bool_)):
        return _number(value)
    if isinstance(value, str):
        return _string(value)
    if isinstance(value, (Color, AColor, Vector)):
        return _tuple(type(value).__name__, value)
    if isinstance(value, Transform):
        return _transform(value)
    if isinstance(value, Matrix):
        return _matrix(value)
    if isinstance(value, PluginRef):
        return check_reference_name(value.name)
    if isinstance(value, OutputRef):
        if not value.output.isidentifier():
            raise ValueError(f"invalid output name {value.output!r}: expected an identifier")
        return f"{check_reference_name(value.plugin)}::{value.output}"
    if isinstance(value, PluginBase):
        if value.name is None:
            raise ValueError(f"cannot reference the name-less '{value.type}' block")
        return check_reference_name(value.name)
    if isinstance(value, Interpolated):
        return "interpolate(" + ", ".join(f"({_time(t)}, {format_value(v)})" for t, v in value.keys) + ")"
    if isinstance(value, TypedList):
        return _typed_array(value.kind, value.items)
    if isinstance(value, np.ndarray):
        if value.dtype.kind in "iu":
            return _typed_array("ListInt", value)
        if value.dtype.kind == "f":
            return _typed_array("ListVector" if value.ndim == 2 else "ListFloat", value)
        raise ValueError(f"cannot write an array of dtype {value.dtype}")
    if isinstance(value, (list, tuple)):
        return "List(" + ", ".join(format_value(v) for v in value) + ")"
    raise TypeError(f"cannot write a value of type {type(value).__name__}")


def format_param(name: str, value: Any) -> str:
    """``name=value;`` for a Python value."""
    return f"{name}={format_value(value)};"


def param_text(name: str, raw: str) -> str:
    """``name=raw;`` for a value's exact text (copied from another parameter as is)."""
    return f"{name}={raw};"


# ---- whole documents ----------------------------------------------------------------------------

def _block_indent(doc: Document, block: Block) -> str:
    for p in block.params:
        if not p.is_new and p.line_start < p.start:
            return doc.text[p.line_start:p.start]
    return INDENT


def _line_end(text: str, pos: int) -> int:
    """End of a deleted parameter's line: trailing blanks, an optional comment and the newline."""
    n = len(text)
    while pos < n and text[pos] in " \t":
        pos += 1
    if text.startswith("//", pos):
        pos = text.find("\n", pos)
        pos = n if pos == -1 else pos
    if text.startswith("\r\n", pos):
        return pos + 2
    return pos + 1 if pos < n and text[pos] == "\n" else pos


def new_block_text(type_name: str, name: str | None, params: list[Param], newline: str = "\n") -> str:
    head = f"{type_name} {name}" if name else type_name
    body = "".join(f"{INDENT}{p.new_text}{newline}" for p in params if not p.deleted)
    return f"{head} {{{newline}{body}}}{newline}"


def emit_block(doc: Document, block: Block) -> str:
    """A block's text: verbatim when untouched, otherwise only its edited parameters re-emitted."""
    text = doc.text
    if block.new_text is not None or block.start < 0:
        return new_block_text(block.type, block.name, block.params, _newline(doc))
    if not block.dirty:
        return text[block.start:block.end]
    out: list[str] = []
    pos = block.start
    indent = _block_indent(doc, block)
    nl = _newline(doc)
    for p in block.params:
        if p.is_new:
            continue
        if p.deleted:
            out.append(text[pos:p.line_start])
            pos = _line_end(text, p.end) if p.line_start < p.start else p.end
        elif p.new_text is not None:
            out.append(text[pos:p.start])
            out.append(p.new_text)
            pos = p.end
    added = [p for p in block.params if p.is_new and not p.deleted]
    if added:
        close = block.close if block.close >= 0 else block.end
        line = text.rfind("\n", block.body_start, close)
        if line != -1 and not text[line + 1:close].strip():
            at = max(pos, line + 1)   # the brace has a line of its own: new lines go just above it
            piece = "".join(f"{indent}{p.new_text}{nl}" for p in added)
        else:                          # a one-line block: new parameters go before the brace
            at = close
            lead = "" if text[close - 1] in " \t" else " "
            piece = lead + " ".join(p.new_text for p in added) + " "  # type: ignore[misc]
        out.append(text[pos:at])
        out.append(piece)
        pos = at
    out.append(text[pos:block.end])
    return "".join(out)


def _newline(doc: Document) -> str:
    i = doc.text.find("\n")
    return "\r\n" if i > 0 and doc.text[i - 1] == "\r" else "\n"


def source_include_path(doc: Document, node: Include) -> str:
    """The path an ``#include`` line holds in the source text (``node.path`` once it is edited)."""
    return doc.text[node.path_start:node.end - 1]


def include_edited(doc: Document, node: Include) -> bool:
    """Whether the include's path was changed since the document was read."""
    return node.path != doc.text[node.path_start:node.end - 1]


def emit_include(doc: Document, node: Include) -> str:
    """An ``#include`` line: verbatim, or with only the text between its quotes replaced."""
    text = doc.text
    if not include_edited(doc, node):
        return text[node.start:node.end]
    return text[node.start:node.path_start] + node.path + text[node.end - 1:node.end]


def document_edited(doc: Document) -> bool:
    """Whether any edit touches the document: a block set, added or removed, or an include's path."""
    if doc.appended:
        return True
    text = doc.text
    for item in doc.nodes:
        kind = type(item)
        if kind is Block:
            if item.dirty or item.deleted:  # type: ignore[union-attr]
                return True
        elif kind is Include and item.path != text[item.path_start:item.end - 1]:  # type: ignore[union-attr]
            return True
    return False


def emit_document(doc: Document) -> str:
    """The document's text with its edits applied; identical to the input when nothing changed."""
    if not document_edited(doc):
        return doc.text
    text = doc.text
    out: list[str] = []
    skip_newline = False     # after a deleted block: the line break that ended it goes too
    pos = 0

    def drop_line_break(chunk: str) -> str:
        return chunk[2:] if chunk.startswith("\r\n") else chunk[1:] if chunk.startswith("\n") else chunk

    def gap(start: int, end: int) -> None:   # whitespace and comments between two nodes
        nonlocal skip_newline
        if end > start:
            chunk = text[start:end]
            if skip_newline:
                chunk = drop_line_break(chunk)
                # a block between two blank lines: one blank line stays, not two (nor one at the top)
                before = _tail(out, 4)
                if chunk.startswith(("\n", "\r\n")) and (not before.strip(" \t") or before.endswith(("\n\n", "\n\r\n"))):
                    chunk = drop_line_break(chunk)
            out.append(chunk)
            skip_newline = False

    for item in doc.nodes:
        gap(pos, item.start)
        pos = item.end
        kind = type(item)
        if kind is Block:
            if item.deleted:  # type: ignore[union-attr]
                skip_newline = True
                continue
            out.append(emit_block(doc, item))  # type: ignore[arg-type]
        elif kind is Include:
            out.append(emit_include(doc, item))  # type: ignore[arg-type]
        else:
            out.append(text[item.start:item.end])
        skip_newline = False
    ended_deleted = skip_newline         # the last node was a deleted block
    gap(pos, len(text))
    nl = _newline(doc)
    if ended_deleted and not text[pos:].strip():   # it was the file's last block: no blank line left at the end
        while len(out) and _tail(out, 2 * len(nl)) == nl + nl:
            last = out.pop()
            if len(last) > len(nl) and last.endswith(nl):
                out.append(last[:-len(nl)])
    # what the separators depend on, kept up to date instead of re-joining the output per block
    has_content = any(piece and not piece.isspace() for piece in out)
    tail = _tail(out, 2 * len(nl))
    for block in doc.appended:
        if block.deleted:
            continue
        sep = ""
        if tail and not tail.endswith("\n"):
            sep += nl
        if has_content and not tail.endswith(nl + nl):
            sep += nl
        text = emit_block(doc, block)
        out += [sep, text]
        tail = (tail + sep + text)[-2 * len(nl):]
        has_content = has_content or not text.isspace()
    return "".join(out)


def _tail(pieces: list[str], n: int) -> str:
    """The last ``n`` characters of the pieces' concatenation, without joining them all."""
    got = ""
    for piece in reversed(pieces):
        got = piece[-n:] + got
        if len(got) >= n:
            return got[-n:]
    return got


# ---- canonical formatting (vrtool fmt) --------------------------------------------------------

def _canonical_value(doc: Document, node: VNode, depth: int) -> str:
    text = doc.text
    src = text[node.start:node.end]
    if isinstance(node, (VNumber, VString, VName)):
        return src
    if "//" in src or "/*" in src:
        return src  # a value holding comments is kept verbatim, so no comment moves or vanishes
    if isinstance(node, VTextList):
        inner = text[node.open_paren + 1:node.end - 1]
        if node.name in ("ListInt", "ListFloat"):
            return f"{node.name}(" + ",".join(x.strip() for x in inner.split(",")) + ")" if inner.strip() else f"{node.name}()"
        return f"{node.name}(" + ",".join(_squash(x) for x in _split_top(inner)) + ")" if inner.strip() else f"{node.name}()"
    if isinstance(node, VTuple):
        return "(" + ", ".join(_canonical_value(doc, i, depth) for i in node.items) + ")"
    assert isinstance(node, VCall)
    args = [_canonical_value(doc, a, depth + 1) for a in node.args]
    if node.name in ("ListIntHex", "ListFloatHex", "ListVectorHex", "ListColorHex", "TransformHex"):
        return f"{node.name}({', '.join(args)})"
    # a List of lists (map_channels) keeps the layout it was written in: on one line as vrtools'
    # writer puts it, or one item per line as V-Ray's exporters do
    multiline = node.name == "List" and "\n" in src and any(
        isinstance(a, (VCall, VTextList)) and (a.name.startswith("List")) for a in node.args)
    if multiline:
        pad = INDENT * (depth + 2)
        return f"{node.name}(\n" + ",\n".join(pad + a for a in args) + "\n" + INDENT * (depth + 1) + ")"
    sep = "," if node.name in ("ListInt", "ListFloat", "ListVector", "ListColor") else ", "
    return f"{node.name}({sep.join(args)})"


def _squash(s: str) -> str:
    """'Vector( 1 ,2, 3 )' -> 'Vector(1, 2, 3)'."""
    s = "".join(s.split())
    name, _, rest = s.partition("(")
    return f"{name}(" + ", ".join(rest.rstrip(")").split(",")) + ")"


def _split_top(inner: str) -> list[str]:
    parts, depth, cur = [], 0, []
    for ch in inner:
        if ch == "(":
            depth += 1
        elif ch == ")":
            depth -= 1
        if ch == "," and depth == 0:
            parts.append("".join(cur))
            cur = []
        else:
            cur.append(ch)
    if "".join(cur).strip():
        parts.append("".join(cur))
    return parts


def _comment_spans(text: str) -> list[tuple[int, int]]:
    """(start, end) of each ``//`` and ``/* */`` comment in a trivia text, in order."""
    spans = []
    i = 0
    while True:
        a = text.find("//", i)
        b = text.find("/*", i)
        if a == -1 and b == -1:
            break
        if b != -1 and (a == -1 or b < a):
            e = text.find("*/", b) + 2
            spans.append((b, e))
        else:
            e = text.find("\n", a)
            e = len(text) if e == -1 else e
            spans.append((a, e))
        i = e
    return spans


def _comment_line(text: str, start: int, end: int) -> str:
    piece = text[start:end]
    return piece if piece.startswith("/*") else piece.rstrip()


def _canonical_comments(doc: Document, start: int, end: int, indent: str) -> list[str]:
    """The comment lines inside a trivia span, each on its own line at ``indent``."""
    text = doc.text[start:end]
    return [indent + _comment_line(text, a, e) for a, e in _comment_spans(text)]


def _top_comments(doc: Document, start: int, end: int) -> tuple[list[str], bool]:
    """A top-level trivia span's comment lines with the blank lines between them kept (one for
    any number), and whether a blank line follows the last comment (V-Ray's exporters put one
    after their header; vrtools' writer too)."""
    text = doc.text[start:end]
    lines: list[str] = []
    prev = None
    for a, e in _comment_spans(text):
        if prev is not None and text.count("\n", prev, a) >= 2:
            lines.append("")
        lines.append(_comment_line(text, a, e))
        prev = e
    return lines, prev is not None and text.count("\n", prev) >= 2


def format_document(doc: Document) -> str:
    """Canonical layout: blocks separated by a blank line, ``  name=value;`` one per line, comments
    kept in place (at the top level with a blank line where the source has one or more), payloads
    and number literals untouched. Idempotent."""
    out: list[str] = []
    prev_was_comment = False
    blank_after_comment = False   # the source has a blank line between the last comment and what follows
    for item in doc.items:
        if isinstance(item, Trivia):
            comments, blank = _top_comments(doc, item.start, item.end)
            if comments:
                if out and not prev_was_comment:
                    out.append("")
                out.extend(comments)
                prev_was_comment, blank_after_comment = True, blank
            continue
        if isinstance(item, Include):
            if out and (not prev_was_comment and not out[-1].startswith("#include")
                        or prev_was_comment and blank_after_comment):
                out.append("")
            out.append(emit_include(doc, item))
            prev_was_comment = False
            continue
        if isinstance(item, Block):
            if out and (not prev_was_comment or blank_after_comment):
                out.append("")
            head = f"{item.type} {item.name}" if item.name else item.type
            out.append(head + " {")
            cursor = item.body_start
            for p in item.params:
                if p.is_new or p.deleted:
                    continue
                out.extend(_canonical_comments(doc, cursor, p.start, INDENT))
                if p.new_text is not None:
                    out.append(INDENT + p.new_text)
                else:
                    out.append(f"{INDENT}{p.name}={_canonical_value(doc, p.value, 0)};")  # type: ignore[arg-type]
                cursor = p.end
            end = item.close if item.close >= 0 else item.end
            out.extend(_canonical_comments(doc, cursor, end, INDENT))
            out.extend(INDENT + p.new_text for p in item.params if p.is_new and not p.deleted and p.new_text)
            out.append("}")
            prev_was_comment = False
            continue
        out.append(doc.text[item.start:item.end])  # Broken: never reformat what could not be read
    for block in doc.appended:
        out.append("")
        out.extend(new_block_text(block.type, block.name, block.params).rstrip("\n").split("\n"))
    return "\n".join(out) + "\n" if out else ""
