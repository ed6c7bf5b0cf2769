"""Hypothesis property tests of the .vrscene reader and writer.

1. Generated scene text (odd names, name-less and repeated blocks, every value kind, payloads in
   all three encodings, comments between tokens, tabs, CRLF) round-trips byte for byte, decodes,
   and decodes to the values the text denotes.
2. Python values written by ``format_value`` read back equal (at float32 precision); the writer
   never writes text that reads back as something else.
3. Editing a parsed scene changes only the edited plugin's text.
4. Every payload codec round-trips and agrees with an independent reference implementation; bad
   payloads raise only ``CodecError``.
5. Random bytes and text, token soup, and mutations of the real corpus files raise nothing but
   ``VrsceneError``; the recovering reader never raises and keeps every character.

Everything is derandomized so CI is deterministic. No test here measures time (the reader's speed
on large and pathological input is measured as a ratio in bench/parse.py, not capped in the suite).
"""

from __future__ import annotations

import base64
import functools
import os
import re
import struct
import tempfile
import zlib
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, note, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import vrtools
from vrtools import (AColor, Color, Interpolated, Matrix, OutputRef, PluginRef, String, Transform,
                     TypedList, Vector, VrsceneError)
from vrtools.parse import codecs
from vrtools.parse.codecs import CodecError
from vrtools.parse.values import values_equal
from vrtools.parse.writer import format_value

CORPUS = (Path(__file__).resolve().parents[2] / "../shared/corpus").resolve()
CORPUS_FILES = sorted((CORPUS / "vrscene").rglob("*.vrscene")) if (CORPUS / "vrscene").is_dir() else []


def _settings(n: int) -> settings:
    return settings(max_examples=n, derandomize=True, database=None, deadline=None, print_blob=False,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                           HealthCheck.filter_too_much, HealthCheck.large_base_example])


# ---- independent reference encoders (written from the format notes, not from vrtools) ----------

B41 = "ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789abcde"


def ref_sizes(raw_len: int, packed_len: int) -> str:
    return struct.pack("<II", raw_len, packed_len).hex().upper()


def ref_zipc(raw: bytes, level: int = 6) -> str:
    stream = zlib.compress(raw, level)
    return "ZIPC" + ref_sizes(len(raw), len(stream)) + base64.b64encode(stream).decode("ascii")


def ref_zipb(raw: bytes, level: int = 6) -> str:
    stream = zlib.compress(raw, level)
    data = stream + b"\0" * (len(stream) % 2)
    out = []
    for i in range(0, len(data), 2):
        w = data[i] | (data[i + 1] << 8)
        out += [B41[w % 41], B41[(w // 41) % 41], B41[w // 1681]]
    return "ZIPB" + ref_sizes(len(raw), len(stream)) + "".join(out)


def ref_unzip(payload: str) -> bytes:
    kind = payload[:4]
    raw_len, packed = struct.unpack("<II", bytes.fromhex(payload[4:20]))
    body = payload[20:]
    if kind == "ZIPC":
        stream = base64.b64decode(body, validate=True)
    else:
        assert kind == "ZIPB" and len(body) % 3 == 0
        d = [B41.index(c) for c in body]
        stream = b"".join(struct.pack("<H", d[i] + 41 * d[i + 1] + 1681 * d[i + 2])
                          for i in range(0, len(d), 3))[:packed]
    assert len(stream) == packed
    raw = zlib.decompress(stream)
    assert len(raw) == raw_len
    return raw


def ref_transform_hex(matrix: np.ndarray, offset: np.ndarray) -> str:
    """9 float32 (three columns), 4 zero bytes, 3 float64."""
    cols = np.asarray(matrix, dtype=np.float32).T.ravel().tolist()
    return struct.pack("<9f4x3d", *cols, *np.asarray(offset, dtype=np.float64).tolist()).hex().upper()


# ---- lexical strategies ----------------------------------------------------------------------------

FLOAT32 = st.floats(width=32, allow_nan=False, allow_infinity=False)
FLOAT64 = st.floats(allow_nan=False, allow_infinity=False)
INT32 = st.integers(-2**31, 2**31 - 1)
_ALNUM = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_"
IDENT = st.builds(str.__add__, st.sampled_from(_ALNUM[:52] + "_"), st.text(_ALNUM, max_size=10))
SEGMENT = st.text(_ALNUM, min_size=1, max_size=6)
COMMENT_TEXT = st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters="\r\n"), max_size=16)
STRING_CHARS = st.one_of(st.sampled_from(list('{}();=,/:@|#*<>"\' \t-+.')),
                         st.characters(blacklist_categories=("Cs",), blacklist_characters="\r\n"))
SPECIAL_NUMBERS = ["0", "-0", "1", "-1", "0.0", "-0.0", "1e-006", "-1.01351e-006", "1.04858e+06",
                   "0.7853982", "100", "20000", "65535", "1.", ".5", "-.25", "3.4028235e+38", "1e-45"]

TYPES = ["Node", "GeomStaticMesh", "BRDFVRayMtl", "TexBitmap", "MtlSingleBRDF", "CameraPhysical",
         "Asset", "UVWGenChannel", "BitmapBuffer"]
SINGLETONS = ["SettingsOutput", "SettingsGI", "SettingsUnitsInfo", "SettingsImageSampler"]
PARAM_NAMES = ["transform", "geometry", "material", "visible", "vertices", "faces", "normals",
               "map_channels", "diffuse", "color", "file", "uvwgen", "img_width", "vfb2_layers",
               "objectID", "bump_tex_float", "user_attributes"]


def lit_value(text: str) -> int | float:
    """What a number literal denotes: an int unless it has a '.' or an exponent."""
    return float(text) if any(c in text for c in ".eE") else int(text)


@st.composite
def int_literal(draw: Any) -> str:
    return draw(st.one_of(INT32.map(str), st.sampled_from(["0", "-0", "1", "100", "255", "-7"])))


@st.composite
def float_literal(draw: Any) -> str:
    f = draw(FLOAT32)
    style = draw(st.sampled_from(["g", "e", "e3", "f", "int", "short"]))
    p = draw(st.integers(1, 9))
    if style == "g":
        return f"{f:.{p}g}"
    if style == "e":
        return f"{f:.{p - 1}e}"
    if style == "e3":   # three-digit exponents, as old exporters write them: 1e-006
        return re.sub(r"e([-+])(\d\d)$", r"e\g<1>0\2", f"{f:.{p - 1}e}")
    if style == "f" and abs(f) < 1e12:
        return f"{f:.{p}f}"
    if style == "int" and abs(f) < 1e9:   # integral values as exporters write them: Vector(0, 100, 0)
        return str(int(f))
    return np.format_float_scientific(np.float32(f), unique=True, trim="-")


NUMBER = st.one_of(int_literal(), float_literal(), st.sampled_from(SPECIAL_NUMBERS))
# For the fuzzers: literals the grammar accepts but whose values do not fit anywhere.
SLOPPY_NUMBER = st.one_of(NUMBER, st.sampled_from([20, 39, 309, 400]).map(lambda n: "9" * n), st.sampled_from(
    ["1e999", "-1e999", "1e-999", "2147483648", "-2147483649", "18446744073709551616", "1.5", "1e5"]))


# Exporters often write a whole list of integral values: Vector(0, 100, 0), 20000, 65535.
SMALL_INTS = st.one_of(st.integers(-1000, 1000), st.integers(10, 99999), st.integers(-99999, -10)).map(str)


def numbers(sloppy: bool) -> st.SearchStrategy[str]:
    return SLOPPY_NUMBER if sloppy else NUMBER


@st.composite
def string_literal(draw: Any) -> tuple[str, String]:
    quote = draw(st.sampled_from(['"', "'"]))
    body = draw(st.one_of(st.text(STRING_CHARS, max_size=24),
                          st.sampled_from(['{"Version":1,"Layers":[{"a":1}]}', "C:\\maps\\wood.png",
                                           "//not a comment", "a;b}c{", ""])))
    body = body.replace(quote, "")
    return f"{quote}{body}{quote}", String(body, quote)


@st.composite
def plugin_name(draw: Any) -> str:
    """Names like pSphereShape1@mesh1@subdivGeometry, ns:obj|shape; never with '::'."""
    first = draw(IDENT)
    rest = draw(st.lists(st.tuples(st.sampled_from("@|:"), SEGMENT), max_size=3))
    return first + "".join(a + b for a, b in rest)


@st.composite
def gap(draw: Any, nls: tuple[str, ...], required: bool = False) -> str:
    """Whitespace and comments between two tokens: a third empty, a third one blank, the rest
    newlines, indentation, // and /* */ comments."""
    if draw(st.integers(0, 999)) >= getattr(nls, "rate", 250):
        return draw(st.sampled_from(["", " ", "\t", "  "] if not required else [" ", "\t", "  "]))
    pieces = []
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(st.integers(0, 5))
        if kind < 2:
            pieces.append(draw(st.sampled_from([" ", "\t", "  ", "    "])))
        elif kind == 2:
            pieces.append(draw(st.sampled_from(nls)) + draw(st.sampled_from(["", "  ", "\t"])))
        elif kind < 5:
            pieces.append("//" + draw(COMMENT_TEXT) + draw(st.sampled_from(nls)))
        else:   # /* */ occurs in no real file, but the format notes say to accept it
            pieces.append("/*" + draw(COMMENT_TEXT).replace("*/", "") + "*/")
    return "".join(pieces)


def _join(draw: Any, nls: tuple[str, ...], items: list[str]) -> str:
    """Items separated by ',' with random gaps on both sides."""
    return "".join((draw(gap(nls)) + "," if i else "") + draw(gap(nls)) + it for i, it in enumerate(items))


def _call(draw: Any, nls: tuple[str, ...], name: str, items: list[str]) -> str:
    return f"{name}({_join(draw, nls, items)}{draw(gap(nls))})"


# ---- value strategies: (text, the value it denotes) -------------------------------------------------

def _split_payload(draw: Any, nls: tuple[str, ...], payload: str) -> str:
    """A quoted payload, sometimes split into adjacent strings (as long payloads are)."""
    cuts = sorted(draw(st.lists(st.integers(0, len(payload)), max_size=2)))
    pieces = [payload[a:b] for a, b in zip([0] + cuts, cuts + [len(payload)])]
    return (draw(gap(nls))).join(f'"{p}"' for p in pieces)


@st.composite
def hex_list_value(draw: Any, nls: tuple[str, ...]) -> tuple[str, np.ndarray]:
    kind = draw(st.sampled_from(["ListIntHex", "ListFloatHex", "ListVectorHex", "ListColorHex"]))
    n = draw(st.integers(0, 40))
    if kind == "ListIntHex":
        arr = draw(hnp.arrays(np.dtype("<i4"), n, elements=INT32))
    else:
        shape = (n, 3) if kind in ("ListVectorHex", "ListColorHex") else (n,)
        arr = draw(hnp.arrays(np.dtype("<f4"), shape, elements=FLOAT32))
    raw = arr.tobytes()
    enc = draw(st.sampled_from(["hex", "hexlower", "zipc", "zipb"]))
    level = draw(st.integers(0, 9))
    payload = {"hex": raw.hex().upper(), "hexlower": raw.hex(), "zipc": ref_zipc(raw, level),
               "zipb": ref_zipb(raw, level)}[enc]
    text = f"{kind}({draw(gap(nls))}{_split_payload(draw, nls, payload)}{draw(gap(nls))})"
    return text, arr.astype(arr.dtype.newbyteorder("="))


@st.composite
def transform_hex_value(draw: Any, nls: tuple[str, ...]) -> tuple[str, Transform]:
    m = draw(hnp.arrays(np.float32, (3, 3), elements=FLOAT32))
    off = draw(hnp.arrays(np.float64, 3, elements=FLOAT64))
    payload = ref_transform_hex(m, off)
    if draw(st.booleans()):
        payload = payload.lower()
    text = f"TransformHex({draw(gap(nls))}{_split_payload(draw, nls, payload)}{draw(gap(nls))})"
    return text, Transform(m, off)


@st.composite
def tuple_value(draw: Any, nls: tuple[str, ...], name: str, sloppy: bool = False,
                number: st.SearchStrategy[str] | None = None) -> tuple[str, Any]:
    cls = {"Color": Color, "AColor": AColor, "Vector": Vector}[name]
    nums = [draw(number if number is not None else numbers(sloppy)) for _ in range(4 if name == "AColor" else 3)]
    text = _call(draw, nls, name, nums)
    return text, None if sloppy else cls(*[lit_value(x) for x in nums])


@st.composite
def matrix_value(draw: Any, nls: tuple[str, ...], sloppy: bool = False) -> tuple[str, Matrix | None]:
    cols = [draw(tuple_value(nls, "Vector", sloppy)) for _ in range(3)]
    return _call(draw, nls, "Matrix", [t for t, _ in cols]), None if sloppy else Matrix([v for _, v in cols])


@st.composite
def transform_value(draw: Any, nls: tuple[str, ...], sloppy: bool = False) -> tuple[str, Transform | None]:
    mt, m = draw(matrix_value(nls, sloppy))
    nums = [draw(numbers(sloppy)) for _ in range(3)]
    return (_call(draw, nls, "Transform", [mt, _call(draw, nls, "Vector", nums)]),
            None if sloppy else Transform(m, [float(x) for x in nums]))


@st.composite
def text_list_value(draw: Any, nls: tuple[str, ...], sloppy: bool = False) -> tuple[str, Any]:
    kind = draw(st.sampled_from(["ListInt", "ListFloat", "ListVector", "ListColor", "ListString"]))
    n = draw(st.one_of(st.integers(0, 6), st.integers(0, 40)))   # real files hold long text lists
    if kind == "ListInt":
        nums = [draw(SLOPPY_NUMBER if sloppy else int_literal()) for _ in range(n)]
        return _call(draw, nls, kind, nums), None if sloppy else np.array([int(x) for x in nums], dtype=np.int32)
    number = draw(st.sampled_from([numbers(sloppy), SMALL_INTS, float_literal()]))
    if kind == "ListFloat":
        nums = [draw(number) for _ in range(n)]
        with np.errstate(over="ignore"):   # a literal beyond float32 reads as inf, as in the library
            expected = None if sloppy else np.array([float(x) for x in nums], dtype=np.float32)
        return _call(draw, nls, kind, nums), expected
    if kind == "ListString":
        items = [draw(string_literal()) for _ in range(n)]
        return _call(draw, nls, kind, [t for t, _ in items]), [v for _, v in items]
    rows = [draw(tuple_value(nls, kind[4:], sloppy, number)) for _ in range(n)]
    if sloppy:
        return _call(draw, nls, kind, [t for t, _ in rows]), None
    arr = np.array([v.array for _, v in rows], dtype=np.float32).reshape(-1, 3)
    return _call(draw, nls, kind, [t for t, _ in rows]), arr


@st.composite
def value(draw: Any, nls: tuple[str, ...], names: list[str], depth: int = 0,
          sloppy: bool = False) -> tuple[str, Any]:
    """(text, the value it denotes). ``sloppy`` (for the fuzzers) allows literals that fit nowhere,
    deeper nesting and constructors with arguments of the wrong kind; its values are None."""
    kinds = ["int", "float", "string", "ref", "outref", "color", "acolor", "vector"]
    if depth < 2:
        kinds += ["matrix", "transform", "transformhex", "hexlist", "list", "map_channels"] + ["textlist"] * 4
    if depth == 0 or sloppy:
        kinds += ["interpolate", "interpolate"]
    if sloppy:
        kinds += ["wrong"] * 3
    kind = draw(st.sampled_from(kinds))
    if kind == "int":
        t = draw(SLOPPY_NUMBER if sloppy else int_literal())
        return t, None if sloppy else int(t)
    if kind == "float":
        t = draw(SLOPPY_NUMBER if sloppy else st.one_of(float_literal(), st.sampled_from(SPECIAL_NUMBERS)))
        return t, None if sloppy else lit_value(t)
    if kind == "string":
        return draw(string_literal())
    if kind in ("ref", "outref"):
        name = draw(st.one_of(st.sampled_from(names), plugin_name()))
        if kind == "ref":
            return name, PluginRef(name)
        out = draw(st.sampled_from(["color", "out_intensity", "out_transparency", "uvw"]))
        return f"{name}::{out}", OutputRef(name, out)
    if kind in ("color", "acolor", "vector"):
        return draw(tuple_value(nls, {"color": "Color", "acolor": "AColor", "vector": "Vector"}[kind], sloppy))
    if kind == "matrix":
        return draw(matrix_value(nls, sloppy))
    if kind == "transform":
        return draw(transform_value(nls, sloppy))
    if kind == "transformhex":
        return draw(transform_hex_value(nls))
    if kind == "textlist":
        return draw(text_list_value(nls, sloppy))
    if kind == "hexlist":
        return draw(hex_list_value(nls))
    if kind == "list":
        items = [draw(value(nls, names, depth + 1, sloppy)) for _ in range(draw(st.integers(0, 4)))]
        return _call(draw, nls, "List", [t for t, _ in items]), [v for _, v in items]
    if kind == "map_channels":
        inner = []
        for i in range(draw(st.integers(0, 2))):
            vt, vv = draw(st.one_of(text_list_value(nls, sloppy), hex_list_value(nls)))
            it, iv = draw(st.one_of(text_list_value(nls, sloppy), hex_list_value(nls)))
            inner.append((_call(draw, nls, "List", [str(i), vt, it]), [i, vv, iv]))
        return _call(draw, nls, "List", [t for t, _ in inner]), [v for _, v in inner]
    if kind == "wrong":   # any constructor, any arguments
        name = draw(st.sampled_from(sorted(CONSTRUCTOR_NAMES)))
        args = [draw(value(nls, names, depth + 1, sloppy))[0] for _ in range(draw(st.integers(0, 5)))]
        return _call(draw, nls, name, args), None
    # interpolate((t, v), ...): keyframes in file order
    keys = []
    for _ in range(draw(st.integers(1, 4))):
        t = draw(st.one_of(int_literal(), float_literal(), st.sampled_from(["0", "20", "1.5", "-0"]),
                           SLOPPY_NUMBER if sloppy else st.nothing()))
        vt, vv = draw(value(nls, names, depth + 1, sloppy))
        keys.append(("(" + _join(draw, nls, [t, vt]) + draw(gap(nls)) + ")", (lit_value(t), vv)))
    return _call(draw, nls, "interpolate", [k for k, _ in keys]), Interpolated(tuple(k for _, k in keys))


CONSTRUCTOR_NAMES = ["Color", "AColor", "Vector", "Matrix", "Transform", "TransformHex", "List", "ListInt",
                     "ListFloat", "ListVector", "ListColor", "ListString", "ListIntHex", "ListFloatHex",
                     "ListVectorHex", "ListColorHex", "interpolate"]


# ---- scene strategy ----------------------------------------------------------------------------

class Layout(tuple):
    """A document's newline choices (the tuple) and, in ``rate``, how many gaps in a thousand hold
    newlines and comments rather than nothing or a blank: some documents are dense, some sparse."""
    rate = 250


@dataclass
class SceneCase:
    text: str
    plugins: list[tuple[str, str | None]]                            # (type, name), first-appearance order
    blocks: list[tuple[str, str | None, list[tuple[str, Any]]]]      # (type, name, [(param, value)])

    def label(self, type_name: str, name: str | None) -> str:
        return name if name is not None else type_name


@st.composite
def scenes(draw: Any, max_blocks: int = 7, sloppy: bool = False) -> SceneCase:
    nls = Layout(draw(st.sampled_from([("\n",), ("\r\n",), ("\n", "\r\n")])))
    nls.rate = draw(st.sampled_from([0, 5, 10, 30, 100, 250, 400]))   # how often gaps hold comments and newlines
    nl = nls[0]
    names = draw(st.lists(plugin_name().filter(lambda s: s not in TYPES + SINGLETONS),
                          min_size=1, max_size=5, unique=True))
    singles = draw(st.lists(st.sampled_from(SINGLETONS), unique=True, max_size=2))
    instances = [(draw(st.sampled_from(TYPES)), n) for n in names] + [(t, None) for t in singles]
    order = draw(st.lists(st.integers(0, len(instances) - 1), min_size=1, max_size=max_blocks))
    out: list[str] = []
    if draw(st.booleans()):
        out.append(f"// Exported by V-Ray Plugins Exporter{nl}// V-Ray core version is 5.20.24 built at"
                   f" Mar 10 2022{nl}// Exported at Thu Jun  2 10:23:45 2022{nl}")
    blocks = []
    for frame, idx in enumerate(order):
        out.append(draw(st.one_of(st.sampled_from([nl, nl + nl, "", " "]), gap(nls))))
        extra = draw(st.sampled_from(["", "", "", "frame", "include"]))
        if extra == "frame":
            out.append(f"// Frame at time {frame}{nl}")
        elif extra == "include":
            path = draw(st.sampled_from(["geom.vrscene", "sub dir/mat.vrscene", "C:/a.vrscene"]))
            out.append(f'{nl}#include "{path}"{nl}')
        type_name, name = instances[idx]
        head = type_name + (draw(gap(nls, required=True)) + name if name is not None else "")
        head += draw(gap(nls)) + "{"
        params = draw(st.lists(st.one_of(st.sampled_from(PARAM_NAMES), IDENT), unique=True, max_size=5))
        body, values = [], []
        for pname in params:
            vt, vv = draw(value(nls, names, sloppy=sloppy))
            lead = draw(st.one_of(st.sampled_from([nl + "  ", nl + "\t", nl + "    ", " "]), gap(nls)))
            eq = draw(st.sampled_from(["=", "= ", " = ", "=\t"])) if draw(st.booleans()) else \
                draw(gap(nls)) + "=" + draw(gap(nls))
            body.append(f"{lead}{pname}{eq}{vt}{draw(gap(nls))};")
            values.append((pname, vv))
        tail = draw(st.one_of(st.sampled_from([nl, " ", "", nl + "  // end" + nl]), gap(nls)))
        out.append(head + "".join(body) + tail + "}")
        blocks.append((type_name, name, values))
    out.append(draw(st.sampled_from([nl, "", nl + nl, nl + "// trailing comment", " \t" + nl])))
    plugins = list(dict.fromkeys((t, n) for t, n, _ in blocks))
    return SceneCase("".join(out), plugins, blocks)


def load_checked(text: str, **kw: Any) -> vrtools.Scene:
    scene = vrtools.loads(text, **kw)
    scene.decode_all()
    return scene


# ---- 1. generated scenes round-trip and decode to what they say ---------------------------------

@_settings(120)
@given(scenes())
def test_generated_scene_round_trips_and_decodes(case: SceneCase) -> None:
    text = case.text
    note(repr(text))
    scene = vrtools.loads(text)
    assert vrtools.dumps(scene) == text
    assert scene.decode_all() == sum(len(v) for _, _, v in case.blocks)
    assert [(p.type, p.name) for p in scene.plugins] == case.plugins
    for type_name, name in case.plugins:
        assert len([b for t, n, b in case.blocks if (t, n) == (type_name, name)]) == len(scene[case.label(type_name, name)].blocks)
    occurrences = Counter((t, n, p) for t, n, values in case.blocks for p, _ in values)
    for type_name, name, values in case.blocks:
        plugin = scene[case.label(type_name, name)]
        assert plugin.type == type_name
        for pname, expected in values:
            if occurrences[(type_name, name, pname)] == 1:
                got = plugin[pname]
                assert values_equal(got, expected), (pname, got, expected)
                if isinstance(expected, String):
                    assert got.quote == expected.quote
    assert vrtools.dumps(scene) == text   # decoding touched nothing


@_settings(60)
@given(st.sampled_from(["ListInt", "ListFloat", "ListVector", "ListColor"]), st.integers(0, 30),
       st.integers(0, 30), st.sampled_from(["// UVTex\n", "/* c */", "//\r\n"]), st.data())
def test_comment_inside_typed_list(kind: str, n: int, at: int, comment: str, data: Any) -> None:
    """Values may hold comments (the corpus has '// UVTex' inside a List): a comment anywhere in a
    long typed text list must be read, and quickly."""
    number = SMALL_INTS if kind != "ListFloat" else data.draw(st.sampled_from([SMALL_INTS, NUMBER]))
    if kind == "ListInt":
        items = [data.draw(SMALL_INTS) for _ in range(n)]
        want = np.array([int(x) for x in items], dtype=np.int32)
    elif kind == "ListFloat":
        items = [data.draw(number) for _ in range(n)]
        want = np.array([float(x) for x in items], dtype=np.float32)
    else:
        rows = [[data.draw(number) for _ in range(3)] for _ in range(n)]
        items = [f"{kind[4:]}({', '.join(r)})" for r in rows]
        want = np.array([[float(x) for x in r] for r in rows], dtype=np.float32).reshape(-1, 3)
    body = "".join((", " if i else "") + (comment if i == at else "") + x for i, x in enumerate(items))
    body += comment if at >= n else ""
    text = f"P p {{\n  x={kind}({body}\n);\n}}\n"
    got = load_checked(text)["p"]["x"]
    assert values_equal(got, want), (text, got)


# ---- 2. values written by format_value read back equal -------------------------------------------

def same(got: Any, want: Any) -> bool:
    """values_equal, with scalar floats compared at float32 precision (the writer's contract)."""
    if isinstance(want, bool):
        return got == int(want)
    if isinstance(want, (int, np.integer)):
        return type(got) is int and got == int(want)
    if isinstance(want, (float, np.floating)):
        return isinstance(got, (int, float)) and bool(np.float32(got) == np.float32(want))
    if isinstance(want, Interpolated):
        return isinstance(got, Interpolated) and len(got.keys) == len(want.keys) and all(
            same(t1, t2) and same(v1, v2) for (t1, v1), (t2, v2) in zip(got.keys, want.keys))
    if isinstance(want, TypedList):
        return same(got, typed_expected(want))
    if isinstance(want, (list, tuple)):
        return isinstance(got, list) and len(got) == len(want) and all(same(a, b) for a, b in zip(got, want))
    if isinstance(want, str):
        return isinstance(got, String) and str(got) == str(want)
    return values_equal(got, want)


def typed_expected(v: TypedList) -> Any:
    if v.kind == "ListString":
        return [str(s) for s in v.items]
    if v.kind == "ListInt":
        return np.asarray(v.items).astype(np.int32)
    arr = np.asarray(v.items, dtype=np.float32)
    return arr.reshape(-1, 3) if v.kind in ("ListVector", "ListColor") else arr.reshape(-1)


def _no_both_quotes(s: str) -> str:
    return s.replace("'", "") if "'" in s and '"' in s else s


REF_NAME = plugin_name()
SIZES = st.one_of(st.integers(0, 8), st.integers(60, 70), st.integers(0, 150))
FLOAT32_ARRAYS = SIZES.flatmap(lambda n: hnp.arrays(np.float32, n, elements=FLOAT32))
VECTOR_ARRAYS = SIZES.flatmap(lambda n: hnp.arrays(np.float32, (n, 3), elements=FLOAT32))
INT32_ARRAYS = SIZES.flatmap(lambda n: hnp.arrays(np.int32, n, elements=INT32))
PY_SCALARS = st.one_of(
    INT32, st.integers(), FLOAT32,
    st.text(max_size=30).map(_no_both_quotes),
    st.builds(String, st.text(max_size=10).map(_no_both_quotes), st.sampled_from(['"', "'"])),
    st.builds(Color, FLOAT32, FLOAT32, FLOAT32),
    st.builds(AColor, FLOAT32, FLOAT32, FLOAT32, FLOAT32),
    st.builds(Vector, FLOAT32, FLOAT32, FLOAT32),
    st.builds(PluginRef, REF_NAME),
    st.builds(OutputRef, REF_NAME, IDENT),
)
MATRICES = hnp.arrays(np.float32, (3, 3), elements=FLOAT32).map(Matrix)
TRANSFORMS = st.builds(Transform, hnp.arrays(np.float32, (3, 3), elements=FLOAT32),
                       hnp.arrays(np.float64, 3, elements=FLOAT64))
ARRAYS = st.one_of(INT32_ARRAYS, FLOAT32_ARRAYS, VECTOR_ARRAYS)
TYPED = st.one_of(
    st.builds(TypedList, st.just("ListColor"), VECTOR_ARRAYS),
    st.builds(TypedList, st.just("ListInt"), st.lists(INT32, max_size=80)),
    st.builds(TypedList, st.just("ListString"), st.lists(st.text(max_size=8).map(_no_both_quotes), max_size=4)),
)
PY_VALUES = st.one_of(
    PY_SCALARS, MATRICES, TRANSFORMS, ARRAYS, TYPED,
    st.lists(st.one_of(PY_SCALARS, ARRAYS), max_size=4),
    st.lists(st.tuples(st.one_of(INT32, FLOAT32), st.one_of(PY_SCALARS, TRANSFORMS, ARRAYS)),
             min_size=1, max_size=3).map(lambda keys: Interpolated(tuple(keys))),
)


def _read_back(written: str) -> Any:
    text = "P p {\n  x=" + written + ";\n}\n"
    return load_checked(text)["p"]["x"]


@_settings(400)
@given(PY_VALUES)
def test_written_values_read_back_equal(v: Any) -> None:
    written = format_value(v)
    note(written[:500])
    got = _read_back(written)
    assert same(got, v), (got, v)
    if isinstance(v, np.ndarray):   # lists above 64 elements are ZIPC payloads, others text
        assert ('Hex("ZIPC' in written) == (len(v) > 64)


# The writer's contract is to refuse what it cannot write faithfully (as it does for strings holding
# both quote kinds and for nan/inf), never to write text that means something else.
ANY_NAME = st.text(min_size=1, max_size=8)
HOSTILE_VALUES = st.one_of(
    st.text(max_size=12),
    st.floats(width=32),
    st.builds(PluginRef, ANY_NAME),
    st.builds(OutputRef, ANY_NAME, ANY_NAME),
    st.builds(Color, st.floats(width=32), FLOAT32, FLOAT32),
    hnp.arrays(np.float32, st.integers(0, 70), elements=st.floats(width=32)),
)


@_settings(300)
@given(HOSTILE_VALUES)
def test_writer_refuses_or_round_trips(v: Any) -> None:
    try:
        written = format_value(v)
    except ValueError:
        return
    try:
        got = _read_back(written)
    except VrsceneError as err:
        raise AssertionError(f"format_value({v!r}) wrote {written!r}, which does not read back: {err}")
    assert same(got, v), f"format_value({v!r}) wrote {written!r}, which reads back as {got!r}"


# ---- 3. editing rewrites only the edited plugin ---------------------------------------------------

def _outside(text: str, spans: list[tuple[int, int]]) -> list[str]:
    """The text between and around the given (sorted) spans."""
    spans = sorted(spans)
    cuts = [0] + [x for s in spans for x in s] + [len(text)]
    return [text[cuts[i]:cuts[i + 1]] for i in range(0, len(cuts), 2)]


@_settings(100)
@given(scenes(max_blocks=5), st.data())
def test_edit_changes_only_the_edited_plugin(case: SceneCase, data: Any) -> None:
    text = case.text
    scene = load_checked(text)
    type_name, name = data.draw(st.sampled_from(case.plugins), label="plugin")
    label = case.label(type_name, name)
    plugin = scene[label]
    existing = plugin.names()
    before = {q: plugin[q] for q in existing}
    spans = [(b.start, b.end) for _, b in plugin.blocks]
    action = data.draw(st.sampled_from(["set", "set", "delete", "add"] if existing else ["set", "add"]), label="action")
    value = data.draw(PY_VALUES, label="value")
    if action == "set":
        param = data.draw(st.one_of(st.sampled_from(existing), IDENT) if existing else IDENT, label="param")
        plugin[param] = value
    elif action == "delete":
        param = data.draw(st.sampled_from(existing), label="param")
        del plugin[param]
    else:
        param = data.draw(IDENT, label="param")
        new_name = "zzAdded@" + data.draw(SEGMENT, label="new name")
        scene.add("TexAColor", new_name, {param: value})
    out = vrtools.dumps(scene)
    note(repr(out))
    scene2 = load_checked(out)
    if action == "add":
        assert out.startswith(text)
        assert same(scene2[new_name][param], value)
        assert [(p.type, p.name) for p in scene2.plugins] == case.plugins + [("TexAColor", new_name)]
        return
    assert [(p.type, p.name) for p in scene2.plugins] == case.plugins
    plugin2 = scene2[label]
    assert len(plugin2.blocks) == len(spans)
    assert _outside(out, [(b.start, b.end) for _, b in plugin2.blocks]) == _outside(text, spans)
    if action == "set":
        assert same(plugin2[param], value), (plugin2[param], value)
    else:
        assert param not in plugin2
    for q, v in before.items():
        if q != param:
            assert values_equal(plugin2[q], v), q


# ---- 4. codecs ---------------------------------------------------------------------------------

RAW = st.one_of(st.binary(max_size=300), st.integers(0, 200).map(lambda n: bytes(n)),
                st.binary(min_size=1, max_size=8).map(lambda b: b * 40))


@_settings(200)
@given(RAW, st.integers(0, 9))
def test_codecs_round_trip_bytes(raw: bytes, level: int) -> None:
    h = codecs.encode_hex(raw)
    assert h == raw.hex().upper()
    assert codecs.decode_hex(h) == raw == codecs.decode_hex(h.lower()) == codecs.decode_payload(h)
    for enc, ref in ((codecs.encode_zipc, ref_zipc), (codecs.encode_zipb, ref_zipb)):
        p = enc(raw)
        assert p[:4] == ("ZIPC" if enc is codecs.encode_zipc else "ZIPB")
        assert codecs.decode_zip(p) == raw == codecs.decode_payload(p)
        assert ref_unzip(p) == raw                 # what vrtools writes, an independent reader reads
        q = ref(raw, level)
        assert codecs.decode_zip(q) == raw         # and what an independent writer writes, vrtools reads
        assert codecs.raw_byte_count(q) == len(raw)
        if raw:
            with pytest.raises(CodecError):
                codecs.decode_zip(q, max_bytes=len(raw) - 1)


def test_zipb_covers_odd_lengths() -> None:
    """Odd raw sizes and odd compressed sizes (the padded final byte) both occur and decode."""
    parities = set()
    for n in range(0, 64):
        raw = bytes(range(n)) * 2 + b"\x01" * (n % 2)
        p = ref_zipb(raw)
        parities.add((len(raw) % 2, codecs.compressed_header(p)[1] % 2))
        assert codecs.decode_zip(p) == raw
        assert ref_unzip(codecs.encode_zipb(raw)) == raw
    assert parities == {(0, 0), (0, 1), (1, 0), (1, 1)}


@_settings(100)
@given(st.one_of(INT32_ARRAYS, FLOAT32_ARRAYS, VECTOR_ARRAYS), st.sampled_from(["hex", "zipc", "zipb"]))
def test_codecs_round_trip_arrays_through_the_reader(arr: np.ndarray, enc: str) -> None:
    raw = arr.astype(arr.dtype.newbyteorder("<")).tobytes()
    payload = {"hex": codecs.encode_hex, "zipc": codecs.encode_zipc, "zipb": codecs.encode_zipb}[enc](raw)
    kind = "ListIntHex" if arr.dtype.kind == "i" else "ListVectorHex" if arr.ndim == 2 else "ListFloatHex"
    got = _read_back(f'{kind}("{payload}")')
    assert values_equal(got, arr)


@_settings(200)
@given(hnp.arrays(np.float32, (3, 3), elements=st.floats(width=32)),
       hnp.arrays(np.float64, 3, elements=st.floats()))
def test_transform_hex_round_trips(m: np.ndarray, off: np.ndarray) -> None:
    h = codecs.encode_transform_hex(m, off)
    assert len(h) == 128 and h == ref_transform_hex(m, off)
    assert h[72:80] == "00000000"   # the padding
    m2, off2 = codecs.decode_transform_hex(h)
    assert m2.dtype == np.float32 and m2.shape == (3, 3) and off2.dtype == np.float64 and off2.shape == (3,)
    assert np.array_equal(m2, m, equal_nan=True) and np.array_equal(off2, off, equal_nan=True)
    assert np.array_equal(codecs.decode_transform_hex(h.lower())[0], m, equal_nan=True)
    # the file's first Vector is the matrix's first column
    assert np.array_equal(m2[:, 0], np.frombuffer(bytes.fromhex(h[:24]), "<f4"), equal_nan=True)


PAYLOAD_ALPHABET = st.sampled_from(list("0123456789ABCDEFabcdefZIPCB=+/eX") + ["\u00e9", " ", '"'])


@st.composite
def broken_payloads(draw: Any) -> str:
    raw = draw(st.binary(max_size=40))
    good = draw(st.sampled_from([codecs.encode_hex(raw), codecs.encode_zipc(raw), codecs.encode_zipb(raw)]))
    how = draw(st.sampled_from(["truncate", "replace", "insert", "random", "header"]))
    if how == "random":
        return draw(st.sampled_from(["", "ZIPC", "ZIPB"])) + draw(st.text(PAYLOAD_ALPHABET, max_size=40))
    if how == "header":
        return good[:4] + draw(st.text(PAYLOAD_ALPHABET, min_size=16, max_size=16)) + good[20:]
    i = draw(st.integers(0, len(good)))
    if how == "truncate":
        return good[:i]
    s = draw(st.text(PAYLOAD_ALPHABET, min_size=1, max_size=3))
    return good[:i] + s + good[i + (len(s) if how == "replace" else 0):]


@_settings(300)
@given(broken_payloads())
def test_bad_payloads_raise_only_codec_error(payload: str) -> None:
    for fn in (codecs.decode_payload, codecs.check_syntax, codecs.raw_byte_count):
        try:
            fn(payload)
        except CodecError as err:
            assert err.offset is None or 0 <= err.offset <= len(payload)
    try:
        codecs.decode_transform_hex(payload)
    except CodecError:
        pass


# ---- 5. no input makes the reader raise anything but VrsceneError --------------------------------

def check_reader(text: str) -> None:
    """Strict: only VrsceneError, with a position inside the text. Recovering: never raises, keeps
    every character, and reports an error exactly when the strict reader refused the text."""
    too_deep = False
    try:
        _check_reader(text)
    except RecursionError:   # re-raised plainly: its varying depth would make Hypothesis call it flaky
        too_deep = True
    if too_deep:
        raise AssertionError("RecursionError: the reader recursed too deep on nested values")


def _check_reader(text: str) -> None:
    strict_failed = False
    try:
        scene = vrtools.loads(text)
    except VrsceneError as err:
        strict_failed = True
        check_error(err, text)
    else:
        assert vrtools.dumps(scene) == text
        try:
            scene.decode_all()
        except VrsceneError as err:
            check_error(err, text)
    scene = vrtools.loads(text, recover=True)
    assert vrtools.dumps(scene) == text
    assert bool(scene.errors) == strict_failed, scene.errors
    for err in scene.errors:
        check_error(err, text)
    try:
        scene.decode_all()
    except VrsceneError as err:
        check_error(err, text)
    # Writing the document item by item (as any edit does) must give back every character.
    probe = "vrtoolsProbe"
    while probe in scene:
        probe += "_"
    scene.add("TexAColor", probe, {"texture": AColor(1, 0, 0, 1)})
    assert vrtools.dumps(scene).startswith(text)


def check_error(err: VrsceneError, text: str) -> None:
    assert isinstance(err.message, str) and err.message
    assert isinstance(err.line, int) and isinstance(err.col, int)
    assert 1 <= err.line <= text.count("\n") + 1, (err.line, str(err))
    assert err.col >= 1, str(err)
    str(err)


@_settings(300)
@given(st.binary(max_size=400))
def test_random_bytes(data: bytes) -> None:
    check_reader(data.decode("utf-8", errors="replace"))
    with tempfile.TemporaryDirectory() as tmp:   # and the file reader, for bytes that are not UTF-8
        path = os.path.join(tmp, "x.vrscene")
        with open(path, "wb") as fh:
            fh.write(data)
        try:
            vrtools.load(path).decode_all()
        except VrsceneError as err:
            assert err.path == path


@_settings(300)
@given(st.text(max_size=200))
def test_random_text(text: str) -> None:
    check_reader(text)


SOUP_TOKENS = [
    "Node", "SettingsOutput", "n@1|a:b", "p", "x", " ", "\t", "\n", "\r\n", "{", "}", "=", ";", "(",
    ")", ",", "::", ":", "@", '"', "'", "//", "/*", "*/", "#include", '#include "a.vrscene"\n', "#",
    "List", "ListInt", "ListFloat", "ListVector", "ListColor", "ListString", "ListIntHex",
    "ListFloatHex", "ListVectorHex", "TransformHex", "Color", "AColor", "Vector", "Matrix",
    "Transform", "interpolate", "0", "-0", "1", "12345678", "99999999999", "1.5", "1e-006",
    "-1.01351e-006", "1.", ".5", "e", "+", "-", '"ZIPC', '"ZIPB', '"ZIPC0000000008000000eAEDAAAAAAE="',
    '"0000803F"', "AAAA", "e7X", "\u00e9", "\u0663", "\x00", "\ufeff", "\u2028",
    "Node n {\n  transform=Transform(Matrix(Vector(1,0,0),Vector(0,1,0),Vector(0,0,1)),Vector(0,0,0));\n}\n",
    "x=ListInt(1,2);", "x=ListFloat(1,2.5,100);", "x=Color(1,0,0);", "x=interpolate((1, 2), (3, 4));",
    'x=ListFloatHex("ZIPC0000000008000000eAEDAAAAAAE=");', "x=List(a, b::out);", "x=TransformHex(\"",
]


@st.composite
def token_soup(draw: Any) -> str:
    out = []
    for _ in range(draw(st.integers(0, 40))):
        tok = draw(st.sampled_from(SOUP_TOKENS))
        count = draw(st.one_of(st.just(1), st.just(1), st.integers(1, 4), st.integers(8, 30), st.integers(200, 1500)))
        out.append(tok * count)
    return "".join(out)


@_settings(300)
@given(token_soup())
def test_token_soup(text: str) -> None:
    check_reader(text)


@_settings(100)
@given(scenes(max_blocks=3, sloppy=True))
def test_sloppy_scenes(case: SceneCase) -> None:
    """Scenes whose numbers fit nowhere (9999...9, 1e999, 1.5 in a ListInt) and constructors
    holding arguments of the wrong kind: an error is fine, any other exception is not."""
    check_reader(case.text)


@pytest.mark.parametrize("depth", [10, 200, 1000, 5000])
@pytest.mark.parametrize("opener, closer", [("List(", ")"), ("(", ")"), ("interpolate((1, ", "))"),
                                            ("List(List(1), ", ")"), ("Color(", ")")])
def test_deep_nesting(opener: str, closer: str, depth: int) -> None:
    """Nesting depth is a property of the input: an error is fine, a RecursionError is not."""
    check_reader("P p {\n  x=" + opener * depth + "1" + closer * depth + ";\n}\n")


@_settings(100)
@given(scenes(max_blocks=3), st.data())
def test_mutated_generated_scenes(case: SceneCase, data: Any) -> None:
    ops = data.draw(st.lists(MUTATION, min_size=1, max_size=4), label="mutations")
    check_reader(mutate(case.text, ops))


@functools.lru_cache(maxsize=None)
def _corpus_text(path: Path) -> tuple[str, np.ndarray]:
    text = path.read_bytes().decode("utf-8")
    codes = np.frombuffer(text.encode("utf-32-le"), dtype="<u4")
    marks = np.flatnonzero(np.isin(codes, [ord(c) for c in '{}()=;,"\'\n:/']))
    return text, marks


MUTATION = st.tuples(
    st.sampled_from(["delete", "insert", "replace", "duplicate", "swap"]),
    st.booleans(),                                   # near a structural character?
    st.integers(0, 2**31), st.integers(-2, 2),       # where
    st.integers(1, 8),                               # how many characters
    st.one_of(st.sampled_from(SOUP_TOKENS), st.text(max_size=4)),   # what to insert
    st.integers(0, 2**31), st.integers(1, 200),      # what to duplicate
)


def mutate(text: str, ops: list[tuple[Any, ...]], marks: np.ndarray | None = None) -> str:
    """Apply drawn edits (the ops, not the big text, are what Hypothesis prints and shrinks)."""
    t = text
    for op, near, where, jitter, k, new, src, dup in ops:
        if near and marks is not None and len(marks):
            pos = min(max(int(marks[where % len(marks)]) + jitter, 0), len(t))
        else:
            pos = where % (len(t) + 1)
        if op == "delete":
            t = t[:pos] + t[pos + k:]
        elif op == "insert":
            t = t[:pos] + new + t[pos:]
        elif op == "replace":
            t = t[:pos] + new + t[pos + k:]
        elif op == "duplicate":
            s = src % (len(t) + 1)
            t = t[:pos] + t[s:s + dup] + t[pos:]
        elif pos + 1 < len(t):
            t = t[:pos] + t[pos + 1] + t[pos] + t[pos + 2:]
    return t


@pytest.mark.skipif(not CORPUS_FILES, reason="../shared/corpus is absent")
@_settings(250)
@given(st.data())
def test_mutated_corpus_files(data: Any) -> None:
    path = data.draw(st.sampled_from(CORPUS_FILES), label="file")
    text, marks = _corpus_text(path)
    ops = data.draw(st.lists(MUTATION, min_size=1, max_size=4), label="mutations")
    mutated = mutate(text, ops, marks)
    note(f"{path}: {len(text)} -> {len(mutated)} characters")
    check_reader(mutated)
