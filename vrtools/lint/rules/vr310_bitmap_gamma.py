"""VR310 bitmap-gamma: an 8-bit texture is read without gamma decoding.

Finds ``BitmapBuffer`` plugins whose ``file`` is an 8-bit integer image (by extension: ``.png``,
``.jpg``/``.jpeg``/``.jpe``, ``.tga``, ``.bmp``, ``.gif``) read neither as sRGB
(``color_space=2``; ``transfer_function`` 2 or 3, auto, in current V-Ray, which takes
precedence when written) nor with inverse gamma (``color_space=1`` and ``gamma`` about 0.4545).
Both ``color_space`` (overlay) and ``gamma`` (schema) default to 1, so a BitmapBuffer that
leaves them out is reported. TIFF files are not checked: they are as often 16-bit or float
(linear) as 8-bit, which the name does not tell. Textures used only as data are not reported
either: when every path from the bitmap (through ``TexBitmap`` and other textures) ends in a
float slot (``reflect_glossiness``, ``out_alpha``, ...) or a bump, normal or displacement slot,
linear reading is right. A path through a gamma-converting texture (``TexMaxGamma``,
``MayaGamma``, ``TexOCIO``) is taken as decoded there.

Why: Integer image formats store gamma-encoded colors; without decoding them to linear the
texture renders washed out and the lighting computed with it is wrong (guide 6.8.1, 6.8.2:
"Most integer formats will require setting color_space=1 and gamma=0.454545. When
color_space=2, sRGB decoding is performed").

Example: ``BitmapBuffer b { file="wood.jpg"; }`` (defaults: color_space 1, gamma 1).
Fix: set ``transfer_function=2`` (sRGB), the parameter current V-Ray reads first (unsafe fix: the
texture looks different). A bitmap that nothing uses is not reported (it renders nowhere).
"""

from __future__ import annotations

from collections import defaultdict
from typing import Iterator

from ...diagnostics import Severity
from ...parse.decode import references
from ...parse.scene import Plugin
from ...parse.values import first_key
from ...vray.bitmap import GAMMA, MODES, SRGB, TRANSFER_FUNCTION, decoding, transfer_parameter
from ..context import LintContext
from ..rule import Finding, rule
from ._settings import is_ref, number, numbers
from ._usage import is_unused

EIGHT_BIT = (".png", ".jpg", ".jpeg", ".jpe", ".tga", ".bmp", ".gif")
#: parameter -> its modes that decode an 8-bit (integer) image as sRGB (transfer_function's auto too)
DECODED = {param: {m for m in modes if decoding(param, m, is_float=False) == SRGB}
           for param, modes in MODES.items()}
INVERSE_GAMMA, GAMMA_TOLERANCE = 1 / 2.2, 0.01
DATA_TYPES = frozenset({"FLOAT", "FLOAT_TEXTURE", "INT", "INT_TEXTURE", "BOOL", "VECTOR", "VECTOR_TEXTURE"})
DATA_WORDS = ("bump", "normal", "displace")
GAMMA_TEXTURES = frozenset({"TexMaxGamma", "MayaGamma", "TexOCIO"})
FOLLOW = frozenset({"TEXTURE", "UVWGEN"})
MAX_DEPTH = 16

Edge = tuple[Plugin, str, "str | None"]


def users(ctx: LintContext) -> dict[str, list[Edge]]:
    """Plugin name -> (plugin, parameter, output) of every reference to it (from the syntax only)."""
    found: dict[str, list[Edge]] = defaultdict(list)
    for p in ctx.plugins():
        for e in p.entries():
            if e.param.value is not None:
                for name, output, _ in references(e.document, e.param.value):
                    found[name].append((p, e.param.name, output))
    return found


def colour_use(ctx: LintContext, graph: dict[str, list[Edge]], name: str, seen: set[str], depth: int = 0) -> bool:
    """Whether some path from plugin ``name`` ends in a color slot (or nowhere known)."""
    edges = graph.get(name, [])
    if not edges or depth > MAX_DEPTH:
        return True
    source = ctx.scene.get(name)
    outputs = ctx.spec(source).outputs if source is not None and ctx.spec(source) is not None else {}
    for user, param, output in edges:
        if output is not None and outputs.get(output) in DATA_TYPES:
            continue
        spec = ctx.spec(user)
        ptype = spec.params[param].type if spec is not None and param in spec.params else None
        if ptype in DATA_TYPES or any(w in param.lower() for w in DATA_WORDS):
            continue
        if user.type in GAMMA_TEXTURES:
            continue
        if spec is not None and spec.category in FOLLOW:
            if user.label in seen:
                continue
            seen.add(user.label)
            if colour_use(ctx, graph, user.label, seen, depth + 1):
                return True
            continue
        return True
    return False


def _state(ctx: LintContext, p: Plugin) -> tuple[str, str, list[str]] | None:
    """(parameter to fix, where to report, description) when the bitmap is not decoded; else None."""
    param = transfer_parameter(p)
    values = numbers(ctx.value(p, param))
    if not values or is_ref(ctx.value(p, param)):
        return None
    if all(v in DECODED[param] for v in values):
        return None
    gammas = numbers(ctx.value(p, "gamma"))
    if all(v == GAMMA for v in values) and gammas and all(abs(g - INVERSE_GAMMA) <= GAMMA_TOLERANCE for g in gammas):
        return None

    def part(name: str) -> str:
        v = ctx.value(p, name)
        shown = f"{number(first_key(v)):g}" if number(first_key(v)) is not None else str(v)
        return f"{name} {shown}" + ("" if name in p else " (default)")

    described = [part(param)]
    where = param if param in p else None
    if any(v == GAMMA for v in values):
        described.append(part("gamma"))
        if where is None and "gamma" in p:
            where = "gamma"
    return param, where or "", described


@rule("VR310", "bitmap-gamma", Severity.WARNING, "an 8-bit texture is read without gamma decoding", fix="unsafe")
def check(ctx: LintContext) -> Iterator[Finding]:
    bitmaps = ctx.plugins("BitmapBuffer")
    if not bitmaps:
        return
    graph: dict[str, list[Edge]] | None = None
    for p in bitmaps:
        path = ctx.stored(p, "file")
        if not isinstance(path, str) or not path.lower().endswith(EIGHT_BIT):
            continue
        state = _state(ctx, p)
        if state is None:
            continue
        if graph is None:
            graph = users(ctx)
        if not graph.get(p.label) or is_unused(ctx, p) or not colour_use(ctx, graph, p.label, {p.label}):
            continue
        param, where, described = state
        base = path.replace("\\", "/").rsplit("/", 1)[-1]
        yield ctx.finding(f"'{p.label}' reads the 8-bit image '{base}' with {' and '.join(described)}, so its "
                          f"colors are not decoded to linear: the guide says to use color_space=2 (sRGB) or "
                          f"color_space=1 with gamma=0.4545", p, where or None,
                          fix=ctx.set_fix(p, TRANSFER_FUNCTION, SRGB, safe=False))
