"""Syntax nodes to values, on demand. Only this module turns payload text into NumPy arrays."""

from __future__ import annotations

import os
import threading
import warnings
from typing import Any

import numpy as np

from . import codecs
from .errors import VrsceneError
from .parser import payload_text
from .syntax import Document, VCall, VName, VNode, VNumber, VString, VTextList, VTuple
from .values import AColor, Color, Interpolated, Matrix, OutputRef, PluginRef, String, Transform, Vector

#: dtype and row width of each hex list's elements
HEX_LAYOUT: dict[str, tuple[str, int]] = {
    "ListIntHex": ("<i4", 1), "ListFloatHex": ("<f4", 1),
    "ListVectorHex": ("<f4", 3), "ListColorHex": ("<f4", 3),
}


def _number(text: str) -> int | float:
    if "." in text or "e" in text or "E" in text:
        return float(text)
    return int(text)


def _readonly(arr: np.ndarray) -> np.ndarray:
    arr.setflags(write=False)
    return arr


class DecodeBudget:
    """The bytes a whole load may inflate its payloads to, shared by the decoders of all its files.

    A compressed payload may declare gigabytes in a few kilobytes (a zip bomb); the per-payload cap
    alone lets three of them exhaust memory, since decoded values are cached. The budget is
    checked against each payload's declared size before inflating anything."""

    def __init__(self, limit: int) -> None:
        self.limit = limit
        self.spent = 0
        self._lock = threading.Lock()

    @property
    def remaining(self) -> int:
        return max(0, self.limit - self.spent)

    def spend(self, n: int) -> None:
        """Count ``n`` more bytes inflated (safe from several decoding threads)."""
        with self._lock:
            self.spent += n


#: Environment variable overriding the default decode budget, in bytes.
BUDGET_ENV = "VRTOOL_MAX_DECODED_BYTES"
#: The default budget: this many times the scene's text size, at least MIN and at most half the
#: machine's memory (real payloads inflate 1-10x; only a crafted stream reaches 64x).
BUDGET_FACTOR, MIN_BUDGET = 64, 1 << 30


def physical_memory() -> int:
    """The machine's memory in bytes (8 GiB where it cannot be asked)."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, ValueError, OSError):
        return 8 << 30


def default_budget(text_bytes: int) -> int:
    """The decode budget of a load whose files hold ``text_bytes`` characters (see BUDGET_ENV)."""
    configured = os.environ.get(BUDGET_ENV, "").strip()
    if configured:
        try:
            return max(0, int(configured))
        except ValueError:
            raise ValueError(f"{BUDGET_ENV}={configured!r}: expected a whole number of bytes") from None
    return max(MIN_BUDGET, min(BUDGET_FACTOR * text_bytes, physical_memory() // 2))


class Decoder:
    """Decodes nodes of one document; ``max_payload_bytes`` bounds every inflate, and ``budget``
    (shared by a load's files) the total."""

    def __init__(self, doc: Document, max_payload_bytes: int = codecs.DEFAULT_MAX_PAYLOAD_BYTES,
                 budget: DecodeBudget | None = None) -> None:
        self.doc = doc
        self.text = doc.text
        self.max_payload_bytes = max_payload_bytes
        self.budget = budget

    def fail(self, message: str, offset: int) -> VrsceneError:
        err = self.doc.error(message, offset)
        err.kind = "payload"
        return err

    def value(self, node: VNode) -> Any:
        text = self.text
        if isinstance(node, VNumber):
            return _number(text[node.start:node.end])
        if isinstance(node, VString):
            return String(text[node.start + 1:node.end - 1], text[node.start])
        if isinstance(node, VName):
            raw = text[node.start:node.end]
            plugin, sep, output = raw.partition("::")
            return OutputRef(plugin, output) if sep else PluginRef(raw)
        if isinstance(node, VTextList):
            return self.text_list(node)
        if isinstance(node, VTuple):
            return tuple(self.value(i) for i in node.items)
        return self.call(node)

    def call(self, node: VCall) -> Any:
        name, args = node.name, node.args
        if name in ("Color", "AColor", "Vector"):
            nums = [float(self.text[a.start:a.end]) for a in args]  # text -> float: 9...9 is inf, not an error
            return {"Color": Color, "AColor": AColor, "Vector": Vector}[name](*nums)
        if name == "Matrix":
            return Matrix([self.call(a) for a in args])  # type: ignore[arg-type]
        if name == "Transform":
            m, off = args
            return Transform(self.call(m), np.array([float(self.text[a.start:a.end])  # type: ignore[union-attr]
                                                      for a in off.args]))  # type: ignore[union-attr]
        if name == "TransformHex":
            try:
                matrix, offset = codecs.decode_transform_hex(payload_text(self.text, node))
            except codecs.CodecError as exc:
                raise self.fail(f"bad TransformHex payload: {exc}", node.args[0].start) from None
            return Transform(matrix, offset)
        if name in HEX_LAYOUT:
            return self.hex_list(node)
        if name == "interpolate":
            return Interpolated(tuple((_number(self.text[k.items[0].start:k.items[0].end]),  # type: ignore[union-attr]
                                       self.value(k.items[1])) for k in args))  # type: ignore[union-attr]
        if name == "ListInt":
            ints = [int(self.text[a.start:a.end]) for a in args]
            bad = next((i for i, v in enumerate(ints) if not -2**31 <= v < 2**31), None)
            if bad is not None:
                raise self.fail("ListInt value outside the 32-bit integer range", args[bad].start)
            return _readonly(np.array(ints, dtype=np.int32))
        if name == "ListFloat":
            return _readonly(np.array([float(self.text[a.start:a.end]) for a in args], dtype=np.float32))
        if name in ("ListVector", "ListColor"):
            rows = [[float(self.text[x.start:x.end]) for x in a.args] for a in args]  # type: ignore[union-attr]
            return _readonly(np.array(rows, dtype=np.float32).reshape(-1, 3))
        if name == "ListString":
            return [self.value(a) for a in args]
        return [self.value(a) for a in args]  # List(...)

    def text_list(self, node: VTextList) -> np.ndarray:
        body = self.text[node.open_paren + 1:node.end - 1]
        vectors = node.name in ("ListVector", "ListColor")
        if vectors:
            body = body.replace("Vector(", "").replace("Color(", "").replace(")", "")
        if not body.strip():
            arr = np.zeros((0,), dtype=np.int32 if node.name == "ListInt" else np.float32)
            return _readonly(arr.reshape(0, 3) if vectors else arr)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            try:  # the fast scanner already validated the text: this cannot stop early
                arr = np.fromstring(body, sep=",", dtype=np.float64)
            except (ValueError, DeprecationWarning) as exc:
                raise self.fail(f"malformed {node.name}: {exc}", node.start) from None
        if node.name == "ListInt":
            if arr.size and (arr.max() > 2**31 - 1 or arr.min() < -2**31):
                raise self.fail("ListInt value outside the 32-bit integer range", node.start)
            return _readonly(arr.astype(np.int32))
        arr = arr.astype(np.float32)
        return _readonly(arr.reshape(-1, 3) if vectors else arr)

    def hex_list(self, node: VCall) -> np.ndarray:
        dtype, width = HEX_LAYOUT[node.name]
        payload = payload_text(self.text, node)
        budget = self.budget
        if budget is not None:
            try:
                need = codecs.raw_byte_count(payload)
            except codecs.CodecError:
                need = 0                     # malformed: decode_payload below says how
            if need > budget.remaining:
                raise self.fail(f"{node.name} payload declares {need} bytes, more than the {budget.remaining} "
                                f"left of this scene's decode budget ({budget.limit} bytes in all; raise it with "
                                f"{BUDGET_ENV} or load(max_decoded_bytes=...))", node.start)
        try:
            raw = codecs.decode_payload(payload, max_bytes=self.max_payload_bytes)
        except codecs.CodecError as exc:
            first = node.args[0]
            at = first.start + 1 + (exc.offset or 0) if len(node.args) == 1 else first.start
            raise self.fail(f"bad {node.name} payload: {exc}", at) from None
        if budget is not None:
            budget.spend(len(raw))
        item = 4 * width
        if len(raw) % item:
            raise self.fail(f"{node.name} payload holds {len(raw)} bytes, not a multiple of {item}", node.start)
        arr = np.frombuffer(raw, dtype=dtype).astype(dtype[1:] if dtype[0] == "<" else dtype, copy=False)
        return arr.reshape(-1, 3) if width == 3 else arr


#: The calls whose arguments may be hex lists (a map channel's ``List(List(1, ListVectorHex(...),
#: ListIntHex(...)))``, an animated ``interpolate((t, ListVectorHex(...)))``); the typed lists
#: (``ListInt``, ``ListVector``, ...) and the constructors hold numbers only.
PAYLOAD_CONTAINERS = frozenset({"List", "interpolate"})


def may_hold_payloads(node: VNode | None) -> bool:
    """A value that is, or may hold, a hex list (None: a copied value, whose source may)."""
    kind = type(node)
    return node is None or kind is VTuple or kind is VCall and (
        node.name in HEX_LAYOUT or node.name in PAYLOAD_CONTAINERS)  # type: ignore[union-attr]


def declared_bytes(doc: Document, node: VNode, *, compressed_only: bool = False) -> int:
    """The raw bytes the payloads in a value declare (read from their headers: nothing is
    inflated; a malformed header counts 0, its decoding will say what is wrong); with
    ``compressed_only``, only the ZIPB/ZIPC ones."""
    kind = type(node)
    if kind is VCall:
        if node.name in HEX_LAYOUT:  # type: ignore[union-attr]
            args = node.args  # type: ignore[union-attr]
            first = args[0] if args else None
            head = doc.text[first.start + 1:min(first.end - 1, first.start + 1 + 20)] if first is not None else ""
            if len(head) < 20 and len(args) > 1:           # a header split over string pieces
                head = payload_text(doc.text, node)[:20]  # type: ignore[arg-type]
            try:
                if codecs.payload_kind(head) == "hex":        # its size is its length: no copy of it
                    return 0 if compressed_only else sum(a.end - a.start - 2 for a in args) // 2
                return codecs.raw_byte_count(head)
            except codecs.CodecError:
                return 0
        if node.name in PAYLOAD_CONTAINERS:  # type: ignore[union-attr]
            return sum(declared_bytes(doc, a, compressed_only=compressed_only)
                       for a in node.args)  # type: ignore[union-attr]
        return 0                        # ListInt(...), Color(...): numbers only
    if kind is VTuple:
        return sum(declared_bytes(doc, i, compressed_only=compressed_only)
                   for i in node.items)  # type: ignore[union-attr]
    return 0


def element_count(doc: Document, node: VNode) -> int | None:
    """Number of elements of a list value without decoding it (from a payload's header or length).

    Returns None for non-list values. For ``interpolate`` it counts the first key's value.
    """
    text = doc.text
    if isinstance(node, VCall) and node.name == "interpolate" and node.args:
        key = node.args[0]
        return element_count(doc, key.items[1]) if isinstance(key, VTuple) else None
    if isinstance(node, VCall) and node.name in HEX_LAYOUT:
        width = HEX_LAYOUT[node.name][1]
        try:
            return codecs.raw_byte_count(payload_text(text, node)) // (4 * width)
        except codecs.CodecError:
            return None
    if isinstance(node, VTextList):
        body = text[node.open_paren + 1:node.end - 1]
        if not body.strip():
            return 0
        if node.name in ("ListVector", "ListColor"):
            return body.count("(")
        return body.count(",") + 1
    if isinstance(node, VCall) and node.name.startswith("List"):
        return len(node.args)
    return None


def key_times(doc: Document, node: VNode | None) -> list[float]:
    """Keyframe times of an ``interpolate`` value, read from the syntax alone (nothing decoded)."""
    if not (isinstance(node, VCall) and node.name == "interpolate"):
        return []
    return [_number(doc.text[k.items[0].start:k.items[0].end]) for k in node.args  # type: ignore[union-attr]
            if isinstance(k, VTuple)]


def value_kind(doc: Document, node: VNode) -> str:
    """What a value is, from its syntax alone: 'int', 'float', 'string', 'ref', 'outref', 'tuple',
    or the constructor name ('Color', 'ListIntHex', 'List', 'interpolate', ...)."""
    if isinstance(node, VNumber):
        lit = doc.text[node.start:node.end]
        return "float" if ("." in lit or "e" in lit or "E" in lit) else "int"
    if isinstance(node, VString):
        return "string"
    if isinstance(node, VName):
        return "outref" if "::" in doc.text[node.start:node.end] else "ref"
    if isinstance(node, VTuple):
        return "tuple"
    return node.name


def key_values(node: VNode) -> list[VNode]:
    """The value nodes behind a parameter: each key's value for ``interpolate``, else the node."""
    if type(node) is VCall and node.name == "interpolate":  # type: ignore[union-attr]
        return [k.items[1] for k in node.args if isinstance(k, VTuple) and len(k.items) == 2]
    return [node]


def references(doc: Document, node: VNode) -> list[tuple[str, str | None, int]]:
    """(plugin, output or None, offset) of every reference inside a value, from the syntax alone."""
    kind = type(node)
    if kind is VNumber or kind is VString or kind is VTextList or (kind is VCall and node.name in HEX_LAYOUT):
        return []  # the common leaves: no reference possible
    out: list[tuple[str, str | None, int]] = []
    stack = [node]
    while stack:
        n = stack.pop()
        if isinstance(n, VName):
            plugin, sep, output = doc.text[n.start:n.end].partition("::")
            out.append((plugin, output if sep else None, n.start))
        elif isinstance(n, VCall):
            stack.extend(reversed(n.args))
        elif isinstance(n, VTuple):
            stack.extend(reversed(n.items))
    return out
