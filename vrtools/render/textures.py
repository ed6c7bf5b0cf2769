"""Texture networks compiled into small NumPy-vectorised evaluators over the hits' UVW.

``TextureEvaluator.node(value)`` turns a parameter value (a colour, a number or a texture
reference) into a ``Tex`` tree that ``eval(hits)`` evaluates for many hits at once; a subtree
whose inputs are all constant folds to a ``Const`` so that untextured materials pay nothing.
``TextureEvaluator.color(value)`` is the old constant path (the tree's average), kept for the
parameters the renderer does not texture.

Rendered: TexBitmap + BitmapBuffer (OpenImageIO, loaded once per file; bilinear or nearest
lookup, ``tile``, ``placement_type`` crop/place, ``color_mult``/``color_offset``, ``invert``,
``alpha_from_intensity``, ``default_color`` outside the texture, ``nouvw_color`` where the mesh
has no such channel; texels decoded as :mod:`vrtools.vray.bitmap` says: ``transfer_function`` when
written, else ``color_space``), TexChecker over UV, TexAColorOp (all outputs below),
TexAColor/TexFloat/TexInt, UVWGenChannel (``uvw_channel``, ``uvw_transform``, ``wrap_u/v/w``
tile/mirror, ``crop_u/v/w``, a nested ``uvwgen``) and UVWGenMayaPlace2dTexture (``repeat``,
``offset``, ``rotate_uv``, ``mirror``, ``wrap``).

Approximated, each with a warning naming the plugin: BitmapBuffer ``filter_type`` mip-map and
area filters (there are no ray differentials: a plain bilinear lookup, averaged by the pixel's
samples), Maya placement ``coverage``/``translate_frame``/``rotate_frame``/``stagger``/noise,
TexBitmap/TexChecker UV noise and ``jitter``, and every other texture or UVW generator
(UVWGenPlanar, UVWGenObject, TexFresnel...): the constant mean as before.
Checker convention (an assumption: no public statement found): with UV in [0, 1) there are
2 x 2 cells, ``white_color`` where floor(2u) + floor(2v) is even.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from .._fsutil import not_a_regular_file
from ..parse import AColor, Color, OutputRef, PluginRef, Scene
from ..parse.values import key_times
from ..vray.bitmap import Transfer, transfer
from ..vray.params import PluginView
from .codes import (APPROXIMATED, INCOMPLETE_SCENE, UNREADABLE_INPUT, UNSUPPORTED_PARAMETER, UNSUPPORTED_PLUGIN,
                    Warnings)

_MODES = {0: "result_a", 1: "result_b", 2: "product", 3: "sum", 4: "difference", 5: "power", 6: "division",
          7: "minimum", 8: "maximum", 9: "absolute_difference", 22: "average"}
FIRST_CHANNEL = -1   # "the first channel the mesh has" (UVWGenChannel uvw_channel=-1, or no uvwgen at all)


MAX_IMAGE_BYTES = 4 << 30   # a texture bigger than this when decoded to float is refused (warned), not read


def check_image_size(width: int, height: int, channels: int) -> None:
    """Raise ValueError when an image's header promises more pixels than a render can hold."""
    need = int(width) * int(height) * max(int(channels), 1) * 4
    if width <= 0 or height <= 0:
        raise ValueError(f"the header says {width}x{height} pixels")
    if need > MAX_IMAGE_BYTES:
        raise ValueError(f"{width}x{height}x{channels} pixels would need {need / 2 ** 30:.1f} GiB as float")


def _view(plugin: Any, time: float | None) -> PluginView:
    """A view of a texture-network plugin at the render's ``time`` that does not report: a texture
    parameter the evaluator cannot use falls back to its default silently (the texture's mean or a
    warning about the texture as a whole says what is rendered)."""
    return PluginView(plugin, time)


#: The BitmapBuffer parameters :func:`vrtools.vray.bitmap.transfer` reads (at their first keys).
TRANSFER_PARAMS = ("transfer_function", "color_space", "gamma")


def bitmap_transfer(buf: Any, w: Warnings) -> Transfer:
    """How BitmapBuffer ``buf`` decodes its texels (:func:`vrtools.vray.bitmap.transfer`, which reads
    first keys): when the render has a time and one of those parameters is animated, that is warned
    about rather than taken silently from another frame."""
    if w.time is not None and key_times(buf.get(name) for name in TRANSFER_PARAMS):
        w.add(APPROXIMATED, buf, f"BitmapBuffer {buf.name}: an animated {'/'.join(TRANSFER_PARAMS)} is read at its "
              f"first key, not at frame {w.time:g}")
    return transfer(buf)


# ------------------------------------------------------------------------------------------ hits
@dataclass
class Hits:
    """What a texture needs at N hits: triangle ids and barycentrics; UVW per channel on demand.

    ``tables`` maps a channel index to per-triangle corner UVW (T, 3, 3), NaN on triangles whose
    mesh lacks the channel."""

    prim: np.ndarray
    b1: np.ndarray
    b2: np.ndarray
    tables: dict[int, np.ndarray]
    cache: dict[int, np.ndarray] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.prim)

    def uvw(self, channel: int) -> np.ndarray:
        """(N, 3) interpolated UVW of ``channel`` (NaN where the mesh has no such channel)."""
        if channel not in self.cache:
            tab = self.tables.get(channel)
            if tab is None:
                self.cache[channel] = np.full((len(self.prim), 3), np.nan)
            else:
                # np.take over (T, 3, 3) rows beats fancy indexing; float32 corners promote exactly in
                # the products, so no float64 copy of the gathered corners is made first
                c = np.take(tab, self.prim, axis=0)
                b0 = 1.0 - self.b1 - self.b2
                self.cache[channel] = b0[:, None] * c[:, 0] + self.b1[:, None] * c[:, 1] + self.b2[:, None] * c[:, 2]
        return self.cache[channel]

    def subset(self, sel: np.ndarray) -> "Hits":
        h = Hits(self.prim[sel], self.b1[sel], self.b2[sel], self.tables)
        h.cache = {k: v[sel] for k, v in self.cache.items()}
        return h


# ------------------------------------------------------------------------------------ UVW generators
class UVGen:
    """A UVW generator: ``uvw(hits)`` -> (N, 3), NaN where there is no UVW."""

    channels: frozenset[int] = frozenset()

    def uvw(self, h: Hits) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError


def _wrap(x: np.ndarray, mode: int) -> np.ndarray:
    """0 none, 1 tile (repeat), 2 mirror tile."""
    if mode == 1:
        return x - np.floor(x)
    if mode == 2:
        f = np.mod(x, 2.0)
        return np.where(f > 1.0, 2.0 - f, f)
    return x


class ChannelGen(UVGen):
    """UVWGenChannel: a mesh channel (or a nested generator) through ``uvw_transform``, then wrap/crop."""

    def __init__(self, channel: int, m: np.ndarray, wrap: tuple[int, int, int], crop: tuple[int, int, int],
                 inner: UVGen | None = None) -> None:
        self.channel, self.m, self.wrap, self.crop, self.inner = channel, m, wrap, crop, inner
        self.identity = np.allclose(m, np.eye(4))
        self.channels = inner.channels if inner is not None else frozenset([channel])

    def uvw(self, h: Hits) -> np.ndarray:
        x = self.inner.uvw(h) if self.inner is not None else h.uvw(self.channel)
        if not self.identity:
            x = x @ self.m[:3, :3].T + self.m[:3, 3]
        if any(self.wrap) or any(self.crop):
            x = x.copy()
            for k in range(3):
                x[:, k] = _wrap(x[:, k], self.wrap[k])
                if self.crop[k]:
                    x[(x[:, k] < 0) | (x[:, k] > 1), :] = np.nan
        return x


class Place2dGen(UVGen):
    """UVWGenMayaPlace2dTexture: rotate_uv about (0.5, 0.5), repeat, offset, mirror, wrap."""

    def __init__(self, channel: int, repeat: tuple[float, float], offset: tuple[float, float], rotate: float,
                 mirror: tuple[bool, bool], wrap: tuple[bool, bool], inner: UVGen | None = None) -> None:
        self.channel, self.repeat, self.offset, self.rotate = channel, repeat, offset, rotate
        self.mirror, self.wrap, self.inner = mirror, wrap, inner
        self.channels = inner.channels if inner is not None else frozenset([channel])

    def uvw(self, h: Hits) -> np.ndarray:
        x = (self.inner.uvw(h) if self.inner is not None else h.uvw(self.channel)).copy()
        if self.rotate:
            c, s = np.cos(self.rotate), np.sin(self.rotate)
            u, v = x[:, 0] - 0.5, x[:, 1] - 0.5
            x[:, 0], x[:, 1] = c * u - s * v + 0.5, s * u + c * v + 0.5
        for k in range(2):
            t = x[:, k] * self.repeat[k] + self.offset[k]
            if self.mirror[k]:
                t = _wrap(t, 2)
            elif self.wrap[k]:
                t = t - np.floor(t)
            else:
                t = np.where((t < 0) | (t > 1), np.nan, t)
            x[:, k] = t
        return x


# ------------------------------------------------------------------------------------------ textures
class Tex:
    """A texture node: ``eval(hits)`` -> (N, 4) RGBA; ``mean`` (4,) is its constant stand-in."""

    mean: np.ndarray
    channels: frozenset[int] = frozenset()
    const = False

    def eval(self, h: Hits) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError


class Const(Tex):
    const = True

    def __init__(self, rgba: Any) -> None:
        a = np.asarray(rgba, np.float64).reshape(-1)
        self.mean = np.concatenate([a[:3], a[3:4] if a.size > 3 else [1.0]]) if a.size >= 3 else np.array(
            [a[0], a[0], a[0], 1.0])

    def eval(self, h: Hits) -> np.ndarray:
        return np.broadcast_to(self.mean, (len(h), 4))


class Func(Tex):
    """An element-wise function of child textures (TexAColorOp outputs, output selection, scaling)."""

    def __init__(self, fn: Callable[..., np.ndarray], *kids: Tex) -> None:
        self.fn, self.kids = fn, kids
        self.channels = frozenset().union(*(k.channels for k in kids))
        self.mean = np.asarray(fn(*(k.mean[None, :] for k in kids)), np.float64).reshape(4)

    def eval(self, h: Hits) -> np.ndarray:
        return self.fn(*(k.eval(h) for k in self.kids))


def func(fn: Callable[..., np.ndarray], *kids: Tex) -> Tex:
    """``Func`` of the children, folded to a ``Const`` when they all are constant."""
    f = Func(fn, *kids)
    return Const(f.mean) if all(k.const for k in kids) else f


def _rgba(rgb: np.ndarray, a: np.ndarray) -> np.ndarray:
    return np.concatenate([rgb, a[:, None] if a.ndim == 1 else a], axis=1)


class Patterned(Tex):
    """Common TexBitmap/TexChecker post-processing: placement, nouvw/default colours, invert,
    alpha source, colour multiplier and offset."""

    def __init__(self, uv: UVGen, common: dict[str, Any]) -> None:
        self.uv, self.c = uv, common
        kids = [common["mult"], common["offset"], common["nouvw"], common["default"]]
        self.channels = uv.channels.union(*(k.channels for k in kids), *(k.channels for k in self.inputs()))

    def inputs(self) -> list[Tex]:
        return []

    def pattern(self, u: np.ndarray, v: np.ndarray, h: Hits) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    def eval(self, h: Hits) -> np.ndarray:
        c = self.c
        x = self.uv.uvw(h)
        u, v = x[:, 0], x[:, 1]
        nouvw = ~np.isfinite(u) | ~np.isfinite(v)
        outside = np.zeros(len(h), bool)
        pt, (pu, pv, pw, ph) = c["placement"]
        if pt == 2:            # place: the texture fills [pu, pu + pw] x [pv, pv + ph]
            u = (u - pu) / (pw if pw else 1.0)
            v = (v - pv) / (ph if ph else 1.0)
            outside |= (u < 0) | (u > 1) | (v < 0) | (v > 1)
        elif pt == 1:          # crop: [pu, pu + pw] x [pv, pv + ph] of the texture fills UV space
            u = pu + (u - np.floor(u)) * pw
            v = pv + (v - np.floor(v)) * ph
        tile = c["tile"]
        if tile in (0, 3):
            outside |= (u < 0) | (u > 1)
        if tile in (0, 2):
            outside |= (v < 0) | (v > 1)
        u = np.where(nouvw, 0.0, u)
        v = np.where(nouvw, 0.0, v)
        out = self.pattern(u, v, h)
        if c["invert"]:
            out = np.concatenate([1.0 - out[:, :3], out[:, 3:]], axis=1)
        af = c["alpha_from"]
        if af == 1:
            out[:, 3] = out[:, :3].mean(axis=1)
        elif af == 2:
            out[:, 3] = 1.0
        mult, off = c["mult"].eval(h), c["offset"].eval(h)
        out = np.concatenate([out[:, :3] * mult[:, :3] + off[:, :3], out[:, 3:] * c["alpha_mult"] + c["alpha_offset"]],
                             axis=1)
        if outside.any():
            out[outside] = c["default"].eval(h)[outside]
        if nouvw.any():
            out[nouvw] = c["nouvw"].eval(h)[nouvw]
        return out


class Image:
    """Texels (H, W, 4), row 0 = top of the image: float32 linear RGBA, or the file's 8-bit values
    with a 256-entry decoding table for RGB (alpha stays linear), a quarter of the memory."""

    def __init__(self, data: np.ndarray, lut: np.ndarray | None = None) -> None:
        self.data, self.lut = data, lut
        self.shape = data.shape

    def texel(self, yi: np.ndarray, xi: np.ndarray) -> np.ndarray:
        t = self.data[yi, xi]
        if self.lut is None:
            return t.astype(np.float64)
        return np.concatenate([self.lut[t[:, :3]], t[:, 3:4] / 255.0], axis=1)

    def mean(self) -> np.ndarray:
        if self.lut is None:
            return self.data.reshape(-1, 4).mean(axis=0, dtype=np.float64)
        flat = self.data.reshape(-1, 4)
        rgb = [float((np.bincount(flat[:, c], minlength=256) * self.lut).sum() / len(flat)) for c in range(3)]
        return np.array(rgb + [flat[:, 3].mean(dtype=np.float64) / 255.0])


class Bitmap(Patterned):
    def __init__(self, img: Image, nearest: bool, uv: UVGen, common: dict[str, Any]) -> None:
        self.img = img
        self.nearest = nearest
        super().__init__(uv, common)
        self.mean = _post_mean(img.mean(), common)

    def pattern(self, u: np.ndarray, v: np.ndarray, h: Hits) -> np.ndarray:
        return sample_image(self.img, u, v, nearest=self.nearest)


class Checker(Patterned):
    def __init__(self, white: Tex, black: Tex, uv: UVGen, common: dict[str, Any]) -> None:
        self.white, self.black = white, black
        super().__init__(uv, common)
        self.mean = _post_mean(0.5 * (white.mean + black.mean), common)

    def inputs(self) -> list[Tex]:
        return [self.white, self.black]

    def pattern(self, u: np.ndarray, v: np.ndarray, h: Hits) -> np.ndarray:
        even = (np.floor(2.0 * u) + np.floor(2.0 * v)) % 2 == 0
        return np.where(even[:, None], self.white.eval(h), self.black.eval(h)).astype(np.float64)


def _post_mean(m: np.ndarray, c: dict[str, Any]) -> np.ndarray:
    m = m.copy()
    if c["invert"]:
        m[:3] = 1.0 - m[:3]
    m[:3] = m[:3] * c["mult"].mean[:3] + c["offset"].mean[:3]
    return m


def sample_image(img: np.ndarray | Image, u: np.ndarray, v: np.ndarray, *, nearest: bool = False) -> np.ndarray:
    """RGBA (N, 4) of a (H, W, 4) image at UV (u right, v up; texel centres at (i + 0.5) / W),
    bilinear (or nearest) with wrap-around at the borders."""
    if not isinstance(img, Image):
        img = Image(np.asarray(img, np.float32))
    hgt, wid = img.shape[:2]
    x = u * wid - 0.5
    y = (1.0 - v) * hgt - 0.5
    if nearest:
        xi = np.mod(np.floor(x + 0.5).astype(np.int64), wid)
        yi = np.mod(np.floor(y + 0.5).astype(np.int64), hgt)
        return img.texel(yi, xi)
    x0, y0 = np.floor(x), np.floor(y)
    fx, fy = (x - x0)[:, None], (y - y0)[:, None]
    x0i, y0i = np.mod(x0.astype(np.int64), wid), np.mod(y0.astype(np.int64), hgt)
    x1i, y1i = np.mod(x0i + 1, wid), np.mod(y0i + 1, hgt)
    top = img.texel(y0i, x0i) * (1 - fx) + img.texel(y0i, x1i) * fx
    bot = img.texel(y1i, x0i) * (1 - fx) + img.texel(y1i, x1i) * fx
    return top * (1 - fy) + bot * fy


# ----------------------------------------------------------------------------------------- evaluator
class TextureEvaluator:
    """Texture references to evaluable ``Tex`` trees (cached per (plugin, output)) and constants."""

    def __init__(self, scene: Scene, w: Warnings, base_dir: str = ".") -> None:
        self.scene, self.w, self.base_dir = scene, w, base_dir
        self.nodes: dict[tuple[str, str | None], Tex | None] = {}
        self.images: dict[str, Image | None] = {}
        self.uvgens: dict[str, UVGen | None] = {}
        self.mean_notes: dict[int, tuple[Any, str]] = {}   # id(Tex) -> (plugin, warning) when only its mean is used

    # the constant path ------------------------------------------------------------------------
    def color(self, value: Any, depth: int = 0) -> np.ndarray | None:
        """RGB of a plain value or a texture reference as one constant (a spatial texture's mean,
        with a warning); None when it cannot be evaluated."""
        t = self.node(value, depth)
        if t is None:
            return None
        if not t.const:
            self._warn_mean(t)
        return t.mean[:3].copy()

    def _warn_mean(self, t: Tex) -> None:
        note = self.mean_notes.get(id(t))
        if note:
            self.w.add(APPROXIMATED, *note)
        for k in getattr(t, "kids", ()):
            if not k.const:
                self._warn_mean(k)

    # the tree path ----------------------------------------------------------------------------
    def node(self, value: Any, depth: int = 0) -> Tex | None:
        """An evaluable texture for a parameter value; None when it cannot be evaluated."""
        if isinstance(value, (Color, AColor)):
            return Const(np.asarray(value.array, np.float64))
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return Const(np.full(3, float(value)))
        if isinstance(value, (PluginRef, OutputRef)) and depth < 16:
            name = value.name if isinstance(value, PluginRef) else value.plugin
            output = value.output if isinstance(value, OutputRef) else None
            key = (name, output)
            if key not in self.nodes:
                plugin = self.scene.get(name)
                self.nodes[key] = None if plugin is None else self._plugin(plugin, output, depth + 1)
            return self.nodes[key]
        return None

    def _or(self, value: Any, depth: int, default: Any) -> Tex:
        t = self.node(value, depth)
        return Const(default) if t is None else t

    def _plugin(self, p: Any, output: str | None, depth: int) -> Tex | None:
        t = p.type
        if t == "TexAColorOp":
            return self._acolorop(p, output, depth)
        if t in ("TexAColor", "TexFloat", "TexInt"):
            return self.node(_view(p, self.w.time).value("texture"), depth)
        if t in ("TexBitmap", "TexChecker"):
            base = self._bitmap(p, depth) if t == "TexBitmap" else self._checker(p, depth)
            return None if base is None else _select(base, output, p, self.w)
        self.w.add(UNSUPPORTED_PLUGIN, p, f"{t} {p.name}: this texture is not evaluated")
        return None

    def _acolorop(self, p: Any, output: str | None, depth: int) -> Tex:
        v = _view(p, self.w.time)
        a = func(lambda x, m: x * m, self._or(v.value("color_a"), depth, (0, 0, 0, 1)),
                 self._or(v.value("mult_a"), depth, (1, 1, 1, 1)))
        b = func(lambda x, m: x * m, self._or(v.value("color_b"), depth, (0, 0, 0, 1)),
                 self._or(v.value("mult_b"), depth, (1, 1, 1, 1)))
        out = output or _MODES.get(v.integer("mode", 0), "result_a")

        def one(fn: Callable[[np.ndarray, np.ndarray], np.ndarray]) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
            def g(x: np.ndarray, y: np.ndarray) -> np.ndarray:
                r = fn(np.asarray(x, np.float64)[:, :3], np.asarray(y, np.float64)[:, :3])
                return _rgba(r, np.ones(len(r)))
            return g

        ops: dict[str, Callable[[np.ndarray, np.ndarray], np.ndarray]] = {
            "result_a": lambda x, y: x, "result_b": lambda x, y: y, "product": lambda x, y: x * y,
            "sum": lambda x, y: x + y, "difference": lambda x, y: x - y,
            "division": lambda x, y: np.divide(x, y, out=np.zeros_like(x), where=y != 0),
            "minimum": np.minimum, "maximum": np.maximum, "absolute_difference": lambda x, y: np.abs(x - y),
            "average": lambda x, y: (x + y) / 2, "power": lambda x, y: np.power(np.maximum(x, 0), y),
            "intensity": lambda x, y: np.repeat(x.mean(axis=1, keepdims=True), 3, axis=1),
            "red": lambda x, y: np.repeat(x[:, :1], 3, axis=1), "green": lambda x, y: np.repeat(x[:, 1:2], 3, axis=1),
            "blue": lambda x, y: np.repeat(x[:, 2:3], 3, axis=1)}
        if out not in ops:
            self.w.add(UNSUPPORTED_PARAMETER, p, f"TexAColorOp {p.name}: output '{out}' is not evaluated; using "
                       "result_a")
            out = "result_a"
        return func(one(ops[out]), a, b)

    def _common(self, p: Any, depth: int) -> dict[str, Any]:
        v = _view(p, self.w.time)
        if v.flag("uv_noise_on", 0) or v.number("jitter", 0):
            self.w.add(UNSUPPORTED_PARAMETER, p, f"{p.type} {p.name}: UV noise / jitter is not rendered")
        return {"mult": self._or(v.value("color_mult"), depth, (1, 1, 1, 1)),
                "offset": self._or(v.value("color_offset"), depth, (0, 0, 0, 0)),
                "nouvw": self._or(v.value("nouvw_color"), depth, (0.5, 0.5, 0.5, 1)),
                "default": self._or(v.value("default_color"), depth, (0, 0, 0, 0)),
                "invert": v.flag("invert", 0), "alpha_from": v.integer("alpha_from_intensity", 0),
                "alpha_mult": v.number("alpha_mult", 1.0), "alpha_offset": v.number("alpha_offset", 0.0),
                "tile": v.integer("tile", 1) if p.type == "TexBitmap" else 1,
                "placement": (v.integer("placement_type", 0),
                              (v.number("u", 0.0), v.number("v", 0.0), v.number("w", 1.0), v.number("h", 1.0)))}

    def _checker(self, p: Any, depth: int) -> Tex | None:
        v = _view(p, self.w.time)
        white = self._or(v.value("white_color"), depth, (1, 1, 1, 1))
        black = self._or(v.value("black_color"), depth, (0, 0, 0, 0))
        uv = self.uvgen(v.value("uvwgen"), p)
        common = self._common(p, depth)
        note = f"TexChecker {p.name}: rendered as the average of its two colours"
        if uv is None:
            return self._mean_only(Checker(white, black, ChannelGen(FIRST_CHANNEL, np.eye(4), (0, 0, 0), (0, 0, 0)),
                                           common), p, note)
        tex = Checker(white, black, uv, common)
        self.mean_notes[id(tex)] = (p, note)
        return tex

    def _bitmap(self, p: Any, depth: int) -> Tex | None:
        v = _view(p, self.w.time)
        ref = v.value("bitmap")
        buf = self.scene.get(ref.name) if isinstance(ref, PluginRef) else None
        if buf is None or buf.type != "BitmapBuffer":
            self.w.add(INCOMPLETE_SCENE, p, f"TexBitmap {p.name}: no BitmapBuffer", "bitmap")
            return None
        img = self._image(buf)
        if img is None:
            return None
        bv = _view(buf, self.w.time)
        ft = bv.integer("filter_type", 1)
        if ft not in (-1, 0):
            self.w.add(APPROXIMATED, buf, f"BitmapBuffer {buf.name}: filter_type {ft} rendered as a bilinear lookup "
                       "without mip-mapping (no ray differentials; the pixel's samples average the texture)",
                       "filter_type")
        if bv.integer("interpolation", 0) not in (0, 3):
            self.w.add(APPROXIMATED, buf, f"BitmapBuffer {buf.name}: interpolation {bv.integer('interpolation', 0)} "
                       "rendered as bilinear", "interpolation")
        uv = self.uvgen(v.value("uvwgen"), p)
        common = self._common(p, depth)
        note = f"TexBitmap {p.name}: rendered as the image's average colour"
        if uv is None:
            return self._mean_only(Bitmap(img, ft == -1, ChannelGen(FIRST_CHANNEL, np.eye(4), (0, 0, 0), (0, 0, 0)),
                                          common), p, note)
        tex = Bitmap(img, ft == -1, uv, common)
        self.mean_notes[id(tex)] = (p, note)
        return tex

    def _mean_only(self, tex: Tex, p: Any, note: str) -> Tex:
        self.w.add(APPROXIMATED, p, note)
        return Const(tex.mean)

    def _image(self, buf: Any) -> Image | None:
        """The BitmapBuffer's pixels as linear RGBA (8-bit files stay 8-bit with a decoding
        table), read once per file and buffer."""
        path = str(_view(buf, self.w.time).value("file") or "")
        full = path if os.path.isabs(path) else os.path.join(self.base_dir, path)
        key = f"{full}|{buf.name}"
        if key in self.images:
            return self.images[key]
        self.images[key] = None
        why = not_a_regular_file(full) if path else None
        if why:
            self.w.add(UNREADABLE_INPUT, buf, f"BitmapBuffer {buf.name}: file '{path}' {why}; the texture shows its "
                       "fallback colour", "file")
            return None
        if not path or not os.path.isfile(full):
            self.w.add(UNREADABLE_INPUT, buf, f"BitmapBuffer {buf.name}: file '{path}' not found", "file")
            return None
        try:
            import OpenImageIO as oiio
            ib = oiio.ImageBuf(full)
            spec = ib.spec()
            check_image_size(spec.width, spec.height, spec.nchannels)
            is_float = spec.format.basetype in (oiio.FLOAT, oiio.HALF, oiio.DOUBLE)
            is_byte = spec.format.basetype == oiio.UINT8
            px = np.asarray(ib.get_pixels(oiio.UINT8 if is_byte else oiio.FLOAT))
            if px.ndim < 2 or px.size == 0 or ib.has_error:
                raise ValueError(ib.geterror() or "no pixels")
        except Exception as exc:  # noqa: BLE001 - any image library failure is a warning, not a crash
            self.w.add(UNREADABLE_INPUT, buf, f"BitmapBuffer {buf.name}: cannot read '{path}' ({exc}); the texture "
                       "shows its fallback colour", "file")
            return None
        if px.ndim == 2:
            px = px[:, :, None]
        nch = px.shape[2]
        rgb = np.repeat(px[:, :, :1], 3, axis=2) if nch < 3 else px[:, :, :3]
        one = 255 if is_byte else 1.0
        alpha = px[:, :, 3:4] if nch >= 4 else (px[:, :, 1:2] if nch == 2 else np.full_like(px[:, :, :1], one))
        tf = bitmap_transfer(buf, self.w)  # transfer_function when written, else color_space (vray.bitmap)

        def decode(c: np.ndarray) -> np.ndarray:
            return tf.decode(c, is_float)
        if is_byte:
            img = Image(np.ascontiguousarray(np.concatenate([rgb, alpha], axis=2), dtype=np.uint8),
                        decode(np.arange(256) / 255.0).astype(np.float64))
        else:
            img = Image(np.ascontiguousarray(np.concatenate([decode(rgb), alpha], axis=2), dtype=np.float32))
        self.images[key] = img
        return img

    def uvgen(self, ref: Any, owner: Any, depth: int = 0) -> UVGen | None:
        """A UVW generator for a texture's ``uvwgen`` (none: the mesh's first channel); None when
        the generator is not supported (the texture then renders as its mean)."""
        if ref is None:
            return ChannelGen(FIRST_CHANNEL, np.eye(4), (0, 0, 0), (0, 0, 0))
        if isinstance(ref, OutputRef):
            ref = PluginRef(ref.plugin)
        if not isinstance(ref, PluginRef) or ref.name not in self.scene or depth > 8:
            return ChannelGen(FIRST_CHANNEL, np.eye(4), (0, 0, 0), (0, 0, 0))
        if ref.name in self.uvgens:
            return self.uvgens[ref.name]
        g = self.scene[ref.name]
        v = _view(g, self.w.time)
        inner_ref = v.value("uvwgen")
        inner = self.uvgen(inner_ref, g, depth + 1) if inner_ref is not None else None
        out: UVGen | None
        if g.type == "UVWGenChannel":
            mat = v.transform("uvw_transform")
            if "uvw_transform_tex" in g and v.texture("uvw_transform_tex") is not None:
                self.w.add(UNSUPPORTED_PARAMETER, g, f"UVWGenChannel {g.name}: a textured uvw_transform_tex is not "
                           "evaluated", "uvw_transform_tex")
            if not np.allclose(v.transform("tex_transform"), np.eye(4)):
                self.w.add(UNSUPPORTED_PARAMETER, g, f"UVWGenChannel {g.name}: tex_transform is ignored",
                           "tex_transform")
            out = ChannelGen(v.integer("uvw_channel", 1), mat,
                             tuple(v.integer(f"wrap_{k}", 0) for k in "uvw"),   # type: ignore[arg-type]
                             tuple(v.integer(f"crop_{k}", 0) for k in "uvw"),   # type: ignore[arg-type]
                             None if inner_ref is None else inner)
        elif g.type == "UVWGenMayaPlace2dTexture":
            def pick(name: str, default: float) -> float:
                tex = v.value(name + "_tex") if name + "_tex" in g else None
                return float(tex) if isinstance(tex, (int, float)) else v.number(name, default)
            odd = [k for k, d in (("coverage_u", 1), ("coverage_v", 1), ("translate_frame_u", 0),
                                  ("translate_frame_v", 0), ("rotate_frame", 0), ("noise_u", 0), ("noise_v", 0))
                   if pick(k, d) != d] + (["stagger"] if v.flag("stagger", 0) else [])
            if odd:
                self.w.add(UNSUPPORTED_PARAMETER, g, f"UVWGenMayaPlace2dTexture {g.name}: {', '.join(odd)} not "
                           "rendered")
            out = Place2dGen(v.integer("uvw_channel", 1), (pick("repeat_u", 1), pick("repeat_v", 1)),
                             (pick("offset_u", 0), pick("offset_v", 0)), pick("rotate_uv", 0),
                             (v.flag("mirror_u", 0), v.flag("mirror_v", 0)),
                             (v.flag("wrap_u", 1), v.flag("wrap_v", 1)),
                             None if inner_ref is None else inner)
        else:
            self.w.add(UNSUPPORTED_PLUGIN, g, f"{g.type} {g.name}: UVW generator not supported; {owner.type} "
                       f"{owner.name} is rendered as its average colour")
            out = None
        self.uvgens[ref.name] = out
        return out


def _select(base: Tex, output: str | None, p: Any, w: Warnings) -> Tex:
    """A TexBitmap/TexChecker output: color (default), out_alpha, out_intensity, out_transparency."""
    if output in (None, "color", "out_color"):
        return base
    fns: dict[str, Callable[[np.ndarray], np.ndarray]] = {
        "out_alpha": lambda x: _rgba(np.repeat(np.asarray(x)[:, 3:4], 3, axis=1), np.ones(len(x))),
        "out_intensity": lambda x: _rgba(np.repeat(np.asarray(x)[:, :3].mean(axis=1, keepdims=True), 3, axis=1),
                                         np.ones(len(x))),
        "out_transparency": lambda x: _rgba(np.repeat(1.0 - np.asarray(x)[:, 3:4], 3, axis=1), np.ones(len(x)))}
    if output not in fns:
        w.add(UNSUPPORTED_PARAMETER, p, f"{p.type} {p.name}: output '{output}' is not evaluated; using its colour")
        return base
    return func(fns[output], base)
