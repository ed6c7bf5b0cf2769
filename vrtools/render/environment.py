"""Environments: radiance along escaping directions, with importance sampling for next-event estimation.

An :class:`Environment` is a constant colour (sampled uniformly over the sphere or the upper
hemisphere) or a radiance function of direction (an equirectangular image, a TexSky) whose sampling
density is a 2D piecewise-constant distribution over a tabulated equirectangular luminance, with the
sin(theta) Jacobian: p(omega) = p(u, v) / (2 pi^2 sin theta).

Spherical (equirectangular) mapping, V-Ray's ``UVWGenEnvironment`` ``mapping_type="spherical"``, in the
map frame (Z up; the map frame is ``uvw_matrix`` applied to world directions): the image's top row is +Z,
its bottom row -Z; the image centre (u = 0.5) looks along +X, u = 0.25 along +Y, u = 0.75 along -Y, and
the seam (u = 0 / 1) is -X, i.e. u = 0.5 - atan2(y, x) / (2 pi), v_from_top = acos(z) / pi. This is the
convention of Blender/Cycles' equirectangular projection, which Chaos' V-Ray for Blender exporter maps to
``spherical`` with no extra rotation; V-Ray's own docs do not state it. Exporters orient maps through
``uvw_matrix`` (V-Ray for Blender writes the inverse dome rotation there when a dome "locks" its texture):
the dome's ``transform`` itself does not rotate the map here.

Approximations (warned): image lookups are nearest-texel (no filtering); other mapping types are
read as spherical; textures other than TexBitmap/TexSky/constants are their constant average.
"""

from __future__ import annotations

import os
from typing import Any, Callable

import numpy as np

from .._fsutil import not_a_regular_file
from ..parse import AColor, Color, Matrix, OutputRef, PluginRef, Scene
from ..vray.bitmap import Transfer
from ..vray.params import PluginView
from .codes import (APPROXIMATED, BAD_VALUE, INCOMPLETE_SCENE, UNREADABLE_INPUT, UNSUPPORTED_PARAMETER,
                    UNSUPPORTED_PLUGIN, Warnings)

LUMA = np.array([0.2126, 0.7152, 0.0722])
_IMAGE_CACHE: dict[tuple[str, float, Transfer], np.ndarray] = {}


# -- equirectangular convention ----------------------------------------------------------------

def dir_to_uv(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Map-frame unit directions (n, 3) to (u, v_from_top) in [0, 1)."""
    u = np.mod(0.5 - np.arctan2(d[:, 1], d[:, 0]) / (2.0 * np.pi), 1.0)
    v = np.arccos(np.clip(d[:, 2], -1.0, 1.0)) / np.pi
    return u, v


def uv_to_dir(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Inverse of :func:`dir_to_uv`."""
    return _uv_to_dir_sin(u, v)[0]


def _uv_to_dir_sin(u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`uv_to_dir` and sin(theta) = sin(pi v): phi = pi (1 - 2u) gives cos phi = -cos 2 pi u,
    sin phi = sin 2 pi u, and theta = 2 pi (v / 2), all through ``cos_sin_2pi`` (no np.sin/np.cos)."""
    from .bsdf import cos_sin_2pi
    cu, su = cos_sin_2pi(u)
    ct, st = cos_sin_2pi(0.5 * v)
    out = np.empty((len(u), 3))
    np.multiply(st, -cu, out=out[:, 0])
    np.multiply(st, su, out=out[:, 1])
    out[:, 2] = ct
    return out, st


# -- 2D piecewise-constant distribution -------------------------------------------------------

class Distribution2D:
    """Sampling (u, v) in [0,1)^2 proportionally to a non-negative (H, W) table (rows = v)."""

    def __init__(self, weights: np.ndarray) -> None:
        w = np.maximum(np.asarray(weights, np.float64), 0.0)
        self.h, self.w = w.shape
        row = w.sum(axis=1)
        self.total = float(row.sum())
        self.func = w
        self.marg_cdf = np.concatenate([[0.0], np.cumsum(row)]) / max(self.total, 1e-300)
        safe = np.where(row > 0, row, 1.0)[:, None]
        cond = np.concatenate([np.zeros((self.h, 1)), np.cumsum(w, axis=1)], axis=1) / safe
        cond[row == 0] = np.linspace(0.0, 1.0, self.w + 1)
        self.cond_cdf = cond
        # rows laid end to end, each shifted by 2*row, so one searchsorted serves every row
        self._flat = (cond + 2.0 * np.arange(self.h)[:, None]).reshape(-1)

    def sample(self, u1: np.ndarray, u2: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(u, v, pdf over the unit square)."""
        r = np.clip(_search_right(self.marg_cdf, u2) - 1, 0, self.h - 1)
        c0, c1 = self.marg_cdf[r], self.marg_cdf[r + 1]
        fv = np.where(c1 > c0, (u2 - c0) / np.where(c1 > c0, c1 - c0, 1.0), 0.5)
        key = u1 + 2.0 * r
        row0 = r * (self.w + 1)
        k = _search_right(self._flat, key) - 1 - row0
        c = np.clip(k, 0, self.w - 1)
        flat = self.cond_cdf.reshape(-1)   # flat gathers: cheaper than [r, c] pairs
        d0, d1 = flat[row0 + c], flat[row0 + c + 1]
        fu = np.where(d1 > d0, (u1 - d0) / np.where(d1 > d0, d1 - d0, 1.0), 0.5)
        u = (c + np.clip(fu, 0.0, 1.0 - 1e-12)) / self.w
        v = (r + np.clip(fv, 0.0, 1.0 - 1e-12)) / self.h
        return u, v, self.pdf(u, v)

    def pdf(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        if self.total <= 0:
            return np.zeros(len(u))
        c = np.clip((u * self.w).astype(np.int64), 0, self.w - 1)
        r = np.clip((v * self.h).astype(np.int64), 0, self.h - 1)
        return self.func.reshape(-1)[r * self.w + c] * (self.w * self.h) / self.total


def _search_right(a: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``np.searchsorted(a, x, side="right")`` with the needles searched in sorted order: the
    binary search then reuses its previous bound (measured 2-3x faster for 16k random needles,
    sort included); the same indices."""
    if len(x) < 64:
        return np.searchsorted(a, x, side="right")
    o = np.argsort(x)
    out = np.empty(len(x), np.int64)
    out[o] = np.searchsorted(a, x[o], side="right")
    return out


def _box_downsample(img: np.ndarray, max_w: int) -> np.ndarray:
    """Mean-downsample an (H, W, ...) table so that W <= max_w (H scaled alike)."""
    h, w = img.shape[:2]
    if w <= max_w:
        return img
    nw = max(1, max_w)
    nh = max(1, round(h * nw / w))
    re = np.linspace(0, h, nh + 1).astype(np.int64)[:-1]
    ce = np.linspace(0, w, nw + 1).astype(np.int64)[:-1]
    rs = np.add.reduceat(img, re, axis=0)
    rc = np.diff(np.append(re, h)).reshape((-1,) + (1,) * (img.ndim - 1))
    s = np.add.reduceat(rs / rc, ce, axis=1)
    cc = np.diff(np.append(ce, w)).reshape((1, -1) + (1,) * (img.ndim - 2))
    return s / cc


# -- environments ------------------------------------------------------------------------------

class Environment:
    """Radiance at infinity: a constant, or ``fn(world dirs) -> (n, 3)`` with a tabulated sampler.

    ``rot`` maps world directions to the map frame (rows of an orthonormal matrix); ``up`` (world),
    when given, restricts the environment to the hemisphere dot(d, up) > 0.
    """

    def __init__(self, *, color: np.ndarray | None = None, fn: Callable[[np.ndarray], np.ndarray] | None = None,
                 table: np.ndarray | None = None, rot: np.ndarray | None = None, up: np.ndarray | None = None,
                 name: str = "") -> None:
        self.name = name
        self.const = None if color is None else np.asarray(color, np.float64).reshape(3)
        self.fn = fn
        self.rot = np.eye(3) if rot is None else np.asarray(rot, np.float64)
        self.up = None if up is None else np.asarray(up, np.float64) / max(float(np.linalg.norm(up)), 1e-300)
        self.dist: Distribution2D | None = None
        self.table = None if table is None else np.asarray(table, np.float64)
        if self.const is None:
            if table is None:
                raise ValueError("a non-constant environment needs a luminance table")
            self.dist = Distribution2D(self._weights(np.asarray(table, np.float64)))

    @property
    def is_constant(self) -> bool:
        return self.const is not None

    def is_black(self) -> bool:
        if self.const is not None:
            return bool(self.const.max() <= 0)
        return self.dist is None or self.dist.total <= 0

    def _weights(self, lum: np.ndarray) -> np.ndarray:
        """Sampling weights per table texel: luminance x sin(theta), a small floor so that every texel
        that may carry radiance keeps a positive density, zero for texels wholly below the hemisphere."""
        h, w = lum.shape
        lum = np.maximum(lum, 0.0)
        lum = lum + 1e-3 * max(float(lum.mean()), 1e-30)
        th = (np.arange(h) + 0.5) / h * np.pi
        wt = lum * np.sin(th)[:, None]
        if self.up is not None:
            uu, vv = np.meshgrid(np.arange(w + 1) / w, np.arange(h + 1) / h)
            corners = uv_to_dir(uu.reshape(-1), vv.reshape(-1)) @ self.rot     # map -> world
            above = (corners @ self.up > 0).reshape(h + 1, w + 1)
            uc, vc = np.meshgrid((np.arange(w) + 0.5) / w, (np.arange(h) + 0.5) / h)
            cen = (uv_to_dir(uc.reshape(-1), vc.reshape(-1)) @ self.rot) @ self.up > 0
            keep = above[:-1, :-1] | above[1:, :-1] | above[:-1, 1:] | above[1:, 1:] | cen.reshape(h, w)
            wt = np.where(keep, wt, 0.0)
        return wt

    def _mask(self, d: np.ndarray) -> np.ndarray:
        return np.ones(len(d), bool) if self.up is None else d @ self.up > 0

    def radiance(self, d: np.ndarray) -> np.ndarray:
        """RGB radiance along unit world directions (n, 3)."""
        if self.const is not None:
            out = np.broadcast_to(self.const, (len(d), 3)).copy()
        else:
            out = np.asarray(self.fn(d), np.float64)  # type: ignore[misc]
        if self.up is not None:
            out[~self._mask(d)] = 0.0
        return out

    def sample(self, u1: np.ndarray, u2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Directions (world) and their solid-angle pdf."""
        if self.dist is None:
            z = 1.0 - 2.0 * u1 if self.up is None else u1
            r = np.sqrt(np.maximum(0.0, 1.0 - z * z))
            phi = 2.0 * np.pi * u2
            loc = np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)
            if self.up is None:
                return loc, np.full(len(u1), 1.0 / (4.0 * np.pi))
            from .bsdf import to_world
            return to_world(loc, np.broadcast_to(self.up, (len(u1), 3))), np.full(len(u1), 1.0 / (2.0 * np.pi))
        u, v, puv = self.dist.sample(u1, u2)
        dm, st = _uv_to_dir_sin(u, v)
        pdf = np.where(st > 1e-9, puv / (2.0 * np.pi * np.pi * np.maximum(st, 1e-9)), 0.0)
        return dm @ self.rot, pdf

    def pdf(self, d: np.ndarray) -> np.ndarray:
        """Solid-angle pdf of :meth:`sample` producing world direction ``d``."""
        if self.dist is None:
            if self.up is None:
                return np.full(len(d), 1.0 / (4.0 * np.pi))
            return np.where(self._mask(d), 1.0 / (2.0 * np.pi), 0.0)
        u, v = dir_to_uv(d @ self.rot.T)
        st = np.sin(np.pi * v)
        return np.where(st > 1e-9, self.dist.pdf(u, v) / (2.0 * np.pi * np.pi * np.maximum(st, 1e-9)), 0.0)

    def scaled(self, k: np.ndarray, up: np.ndarray | None = None, name: str | None = None) -> "Environment":
        """The same environment times the RGB ``k``, optionally restricted to the hemisphere about ``up``
        (the sampler is kept; it is re-masked when restricted)."""
        k = np.asarray(k, np.float64).reshape(3)
        e = Environment.__new__(Environment)
        e.name = self.name if name is None else name
        e.rot, e.table = self.rot, self.table
        e.up = self.up if up is None else np.asarray(up, np.float64) / max(float(np.linalg.norm(up)), 1e-300)
        e.const = None if self.const is None else self.const * k
        fn = self.fn
        e.fn = None if fn is None else (lambda d: fn(d) * k)  # type: ignore[misc]
        e.dist = self.dist
        if self.dist is not None and up is not None:
            e.dist = Distribution2D(e._weights(self.table))  # type: ignore[arg-type]
        if k.max() <= 0:
            e.const, e.fn, e.dist = np.zeros(3), None, None
        return e


def image_environment(img: np.ndarray, rot: np.ndarray | None = None, up: np.ndarray | None = None,
                      max_table: int = 512, name: str = "") -> Environment:
    """An equirectangular image (H, W, 3) as an environment (nearest-texel radiance)."""
    img = np.asarray(img, np.float64)
    h, w = img.shape[:2]
    flat = img.reshape(-1, 3)
    r_ = np.eye(3) if rot is None else np.asarray(rot, np.float64)

    def fn(d: np.ndarray) -> np.ndarray:
        u, v = dir_to_uv(d @ r_.T)
        c = np.clip((u * w).astype(np.int64), 0, w - 1)
        r = np.clip((v * h).astype(np.int64), 0, h - 1)
        return flat[r * w + c]

    table = _box_downsample(img @ LUMA, max(int(max_table), 1))
    return Environment(fn=fn, table=table, rot=r_, up=up, name=name)


def function_environment(fn: Callable[[np.ndarray], np.ndarray], rot: np.ndarray | None = None,
                         up: np.ndarray | None = None, res: tuple[int, int] = (96, 192),
                         name: str = "") -> Environment:
    """A radiance function as an environment, its sampler tabulated at texel centres (``res`` = H, W)."""
    h, w = res
    r_ = np.eye(3) if rot is None else np.asarray(rot, np.float64)
    uc, vc = np.meshgrid((np.arange(w) + 0.5) / w, (np.arange(h) + 0.5) / h)
    d = uv_to_dir(uc.reshape(-1), vc.reshape(-1)) @ r_
    table = (np.asarray(fn(d), np.float64) @ LUMA).reshape(h, w)
    return Environment(fn=fn, table=table, rot=r_, up=up, name=name)


# -- scene values -> environments --------------------------------------------------------------

def _orthonormal(m: np.ndarray, uvw: Any, w: Warnings) -> np.ndarray:
    u, s, vt = np.linalg.svd(m)
    r = u @ vt
    if np.max(np.abs(s - 1.0)) > 1e-3:
        w.add(APPROXIMATED, uvw, f"UVWGenEnvironment {uvw.name}: uvw_matrix is not a rotation; its scale/shear is "
              "ignored", "uvw_matrix")
    return r


def load_image(path: str, buf: Any, w: Warnings) -> np.ndarray | None:
    """Linear RGB float64 (H, W, 3) of a BitmapBuffer's file (cached per file and colour settings),
    decoded as :mod:`vrtools.vray.bitmap` says (``transfer_function`` when written, else
    ``color_space``), exactly as a surface texture of the same bitmap is."""
    from .textures import bitmap_transfer
    tf = bitmap_transfer(buf, w)
    key = (os.path.abspath(path), os.path.getmtime(path), tf)
    if key in _IMAGE_CACHE:
        return _IMAGE_CACHE[key]
    try:
        import OpenImageIO as oiio
        from .textures import check_image_size
        ib = oiio.ImageBuf(path)
        spec = ib.spec()
        check_image_size(spec.width, spec.height, spec.nchannels)
        px = np.asarray(ib.get_pixels(oiio.FLOAT), dtype=np.float64)
        if px.ndim < 2 or px.size == 0 or ib.has_error:
            raise ValueError(ib.geterror() or "no pixels")
        is_float = spec.format.basetype in (oiio.FLOAT, oiio.HALF, oiio.DOUBLE)
    except Exception as exc:  # noqa: BLE001 - an unreadable image is a warning, not a crash
        w.add(UNREADABLE_INPUT, buf, f"BitmapBuffer {buf.name}: cannot read '{path}' ({exc}); the environment shows "
              "its fallback colour", "file")
        return None
    if px.ndim == 2:
        px = px[:, :, None]
    rgb = np.repeat(px[..., :1], 3, axis=2) if px.shape[2] < 3 else px[..., :3]
    rgb = np.ascontiguousarray(tf.decode(rgb, is_float))
    _IMAGE_CACHE[key] = rgb
    return rgb


class EnvResolver:
    """Turns texture-slot values of SettingsEnvironment / LightDome into environments."""

    def __init__(self, scene: Scene, w: Warnings, base_dir: str = ".") -> None:
        self.scene, self.w, self.base_dir = scene, w, base_dir
        self.cache: dict[Any, Environment | None] = {}

    def resolve(self, val: Any, who: str, owner: Any = None, max_table: int = 512) -> Environment | None:
        """An environment for a colour / texture value (``who``: the slot as messages name it, of the
        plugin ``owner``), or None when absent or black."""
        if isinstance(val, (Color, AColor)):
            c = np.asarray(val.array, np.float64)[:3]
            return Environment(color=c, name=who) if c.max() > 0 else None
        if isinstance(val, (int, float)) and not isinstance(val, bool):
            return Environment(color=np.full(3, float(val)), name=who) if val > 0 else None
        if isinstance(val, OutputRef):
            self.w.add(APPROXIMATED, owner, f"{who}: output '{val.output}' of {val.plugin} read as its main colour")
            val = PluginRef(val.plugin)
        if not isinstance(val, PluginRef):
            return None
        key = (val.name, max_table)
        if key not in self.cache:
            self.cache[key] = self._plugin(val, who, owner, max_table)
        return self.cache[key]

    def _plugin(self, ref: PluginRef, who: str, owner: Any, max_table: int) -> Environment | None:
        p = self.scene.get(ref.name)
        if p is None:
            self.w.add(INCOMPLETE_SCENE, owner, f"{who}: texture {ref.name} is not in the scene; ignored")
            return None
        if p.type == "TexSky":
            from .sky import sky_from_plugin
            sky = sky_from_plugin(self.scene, p, self.w)
            rot = _frame_rows(sky.up)
            return function_environment(sky.radiance, rot=rot, name=f"TexSky {p.name}")
        if p.type == "TexBitmap":
            env = self._bitmap(p, max_table)
            if env is not None:
                return env
        return self._constant(p, ref, who, owner)

    def _bitmap(self, p: Any, max_table: int) -> Environment | None:
        w, v = self.w, self.w.view(p)
        buf_ref = v.value("bitmap")
        buf = self.scene.get(buf_ref.name) if isinstance(buf_ref, PluginRef) else None
        if buf is None or buf.type != "BitmapBuffer":
            w.add(INCOMPLETE_SCENE, p, f"TexBitmap {p.name}: no BitmapBuffer; using its constant colour", "bitmap")
            return None
        path = str(w.view(buf).value("file") or "")
        full = path if os.path.isabs(path) else os.path.join(self.base_dir, path)
        why = not_a_regular_file(full) if path else None
        if why:
            w.add(UNREADABLE_INPUT, buf, f"BitmapBuffer {buf.name}: file '{path}' {why}; the environment shows its "
                  "fallback colour", "file")
            return None
        if not path or not os.path.isfile(full):
            w.add(UNREADABLE_INPUT, buf, f"BitmapBuffer {buf.name}: file '{path}' not found", "file")
            return None
        img = load_image(full, buf, w)
        if img is None:
            return None
        mult = _const_color(v, "color_mult", (1, 1, 1), w)
        off = _const_color(v, "color_offset", (0, 0, 0), w)
        img = img * mult + off
        if v.integer("placement_type", 0) != 0:
            w.add(UNSUPPORTED_PARAMETER, p, f"TexBitmap {p.name}: placement_type is ignored in an environment",
                  "placement_type")
        rot = np.eye(3)
        uvw_ref = v.value("uvwgen")
        uvw = self.scene.get(uvw_ref.name) if isinstance(uvw_ref, PluginRef) else None
        if uvw is None or uvw.type != "UVWGenEnvironment":
            w.add(APPROXIMATED, p, f"TexBitmap {p.name}: environment lookup without a UVWGenEnvironment; mapped "
                  "spherically", "uvwgen")
        else:
            uv = w.view(uvw)
            mt = str(uv.value("mapping_type") or "spherical")
            if mt != "spherical":
                w.add(APPROXIMATED, uvw, f"UVWGenEnvironment {uvw.name}: mapping_type '{mt}' rendered as 'spherical'",
                      "mapping_type")
            m = uv.value("uvw_matrix")
            if isinstance(m, Matrix):
                rot = _orthonormal(np.asarray(m.array, np.float64), uvw, w)
            t = uv.value("uvw_transform")
            if t is not None and hasattr(t, "to_4x4") and not np.allclose(t.to_4x4(), np.eye(4)):
                w.add(UNSUPPORTED_PARAMETER, uvw, f"UVWGenEnvironment {uvw.name}: uvw_transform is ignored",
                      "uvw_transform")
        w.add(APPROXIMATED, p, f"TexBitmap {p.name}: environment map looked up at the nearest texel (no filtering)")
        return image_environment(img, rot=rot, max_table=max_table, name=f"TexBitmap {p.name}")

    def _constant(self, p: Any, ref: PluginRef, who: str, owner: Any) -> Environment | None:
        try:
            from .textures import TextureEvaluator
            c = TextureEvaluator(self.scene, self.w, self.base_dir).color(ref)
        except Exception as exc:  # noqa: BLE001 - a texture helper failure must not stop the render
            self.w.add(UNREADABLE_INPUT, p, f"{who}: texture {p.type} {p.name} could not be evaluated ({exc}); ignored")
            return None
        if c is None:
            self.w.add(UNSUPPORTED_PLUGIN, p, f"{who}: texture {p.type} {p.name} is not rendered in the environment")
            return None
        c = np.asarray(c, np.float64)[:3]
        self.w.add(APPROXIMATED, p, f"{who}: {p.type} {p.name} rendered as its constant colour "
                   f"{tuple(round(float(x), 3) for x in c)}")
        return Environment(color=c, name=f"{p.type} {p.name}") if c.max() > 0 else None


def _frame_rows(up: np.ndarray) -> np.ndarray:
    """A rotation (rows) taking world directions to a map frame whose Z is ``up``."""
    z = up / max(float(np.linalg.norm(up)), 1e-300)
    a = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(a, z)
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z])


def _const_color(view: PluginView, name: str, fallback: tuple[float, float, float], w: Warnings) -> np.ndarray:
    """A TexBitmap's colour multiplier or offset as a constant (an environment image is not textured)."""
    v = view.value(name)
    if isinstance(v, (Color, AColor)):
        return np.asarray(v.array, np.float64)[:3]
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return np.full(3, float(v))
    if v is not None:
        p = view.plugin
        w.add(BAD_VALUE, p, f"TexBitmap {p.name}: {name} is a texture; using {fallback}", name)
    return np.asarray(fallback, np.float64)


class EnvironmentSettings:
    """SettingsEnvironment: what camera rays (bg), diffuse/glossy bounces (gi) and mirror bounces
    (reflect) see when they escape, each None when black."""

    def __init__(self, bg: Environment | None = None, gi: Environment | None = None,
                 reflect: Environment | None = None, refract: Environment | None = None) -> None:
        self.bg, self.gi, self.reflect, self.refract = bg, gi, reflect, refract


def settings_environment(scene: Scene, w: Warnings, base_dir: str = ".") -> EnvironmentSettings:
    """Read SettingsEnvironment's slots (``*_tex`` when set, else ``*_color``; times ``*_tex_mult``)."""
    envs = scene.of_type("SettingsEnvironment")
    if not envs:
        return EnvironmentSettings()
    p = envs[0]
    v = w.view(p)
    res = EnvResolver(scene, w, base_dir)
    out: dict[str, Environment | None] = {}
    for slot in ("bg", "gi", "reflect", "refract"):
        if not v.flag(f"use_{slot}", 1):
            out[slot] = None
            continue
        who = f"SettingsEnvironment {p.name}: {slot}"
        if slot in ("reflect", "refract") and f"{slot}_tex" not in p and f"{slot}_color" not in p:
            # not written at all: the hosts' "override off" (reflections see the background)
            out[slot] = out["bg"]
            if out["bg"] is not None:
                w.add(APPROXIMATED, p, f"SettingsEnvironment{' ' + p.name if p.name else ''}: {slot} slot not set; "
                      f"{slot}ion rays see the background (as V-Ray's hosts do when the override is off: an "
                      "assumption)")
            continue
        tex = v.value(f"{slot}_tex") if f"{slot}_tex" in p else None
        if isinstance(tex, (PluginRef, OutputRef)):
            env = res.resolve(tex, who, p)
            mult = v.number(f"{slot}_tex_mult", 1.0)
            out[slot] = env.scaled(np.full(3, mult)) if env is not None and mult != 1.0 else env
        else:   # a constant in the texture slot wins when it is not black, else the colour
            env = res.resolve(tex, who, p) if tex is not None else None
            out[slot] = env if env is not None else res.resolve(v.value(f"{slot}_color"), who, p)
    gll = v.value("global_light_level")
    if isinstance(gll, (Color, AColor)) and not np.allclose(np.asarray(gll.array)[:3], 1.0):
        w.add(UNSUPPORTED_PARAMETER, p, f"SettingsEnvironment {p.name}: global_light_level is ignored",
              "global_light_level")
    if "environment_volume" in p and v.value("environment_volume"):
        w.add(UNSUPPORTED_PARAMETER, p, f"SettingsEnvironment {p.name}: environment_volume is not rendered",
              "environment_volume")
    return EnvironmentSettings(**out)


__all__ = ["Distribution2D", "EnvResolver", "Environment", "EnvironmentSettings", "attach_environments",
           "dir_to_uv", "function_environment", "image_environment", "load_image", "settings_environment", "uv_to_dir"]


def attach_environments(scene: Scene, lights: list[Any], es: EnvironmentSettings, w: Warnings,
                        base_dir: str, up: np.ndarray, gi_on: bool) -> None:
    """Give each LightDome its Environment (``dome_tex`` when ``use_dome_tex``, x ``intensity``;
    else ``color`` x ``intensity``; the upper hemisphere about the scene up unless ``dome_spherical``),
    and, with GI on and no dome, add SettingsEnvironment's gi slot as an invisible dome (one light-
    sampling path for both), whose mirror bounces see the reflect slot."""
    from .emitters import LightDesc
    res = EnvResolver(scene, w, base_dir)
    domes = [L for L in lights if L.kind == "dome"]
    settings = (scene.of_type("SettingsEnvironment") or [None])[0]
    for L in domes:
        p = scene.get(L.name)
        hemi = None if L.spherical else up
        env = None
        v = w.view(p) if p is not None else None
        if v is not None and v.flag("use_dome_tex", 0) and "dome_tex" in p:
            tex_res = max(v.integer("tex_resolution", 512), 1)
            env = res.resolve(v.value("dome_tex"), f"LightDome {p.name}: dome_tex", p, max_table=tex_res)
            if env is None:
                w.add(INCOMPLETE_SCENE, p, f"LightDome {p.name}: dome_tex could not be rendered; using color x "
                      "intensity", "dome_tex")
            else:
                env = env.scaled(np.full(3, v.number("intensity", 1.0)), up=hemi,
                                 name=f"LightDome {p.name}")
                col = v.value("color")
                if isinstance(col, (Color, AColor)) and not np.allclose(np.asarray(col.array)[:3], 1.0):
                    w.add(UNSUPPORTED_PARAMETER, p, f"LightDome {p.name}: color is not applied to dome_tex (only "
                          "intensity scales it)", "color")
                rot = v.transform()[:3, :3]
                rot = rot / np.maximum(np.linalg.norm(rot, axis=0, keepdims=True), 1e-300)
                if not np.allclose(rot, np.eye(3), atol=1e-6):
                    w.add(UNSUPPORTED_PARAMETER, p, f"LightDome {p.name}: its transform does not rotate dome_tex "
                          "(V-Ray orients environment maps through UVWGenEnvironment uvw_matrix)", "transform")
        L.env = env if env is not None else Environment(color=L.radiance, up=hemi, name=f"LightDome {L.name}")
    if domes and es.gi is not None:
        w.add(APPROXIMATED, settings, f"SettingsEnvironment: the gi environment is replaced by {domes[0].kind} light "
              f"{domes[0].name} for lighting")
    if domes or not gi_on or es.gi is None:
        if not domes and es.gi is not None and not gi_on:
            w.add(INCOMPLETE_SCENE, settings, "SettingsEnvironment: gi environment does not light the scene "
                  "(SettingsGI is off)")
        return
    d = LightDesc("dome", "SettingsEnvironment gi", np.ones(3), spherical=True, invisible=True)
    d.env = es.gi
    d.env_spec = es.reflect if es.reflect is not None else Environment(color=np.zeros(3))
    if es.refract is not es.reflect:
        w.add(APPROXIMATED, settings, "SettingsEnvironment: refract slot differs from reflect; every "
              "mirror/refraction bounce sees the reflect environment")
    if es.reflect is not es.gi:
        w.add(APPROXIMATED, settings, "SettingsEnvironment: reflect environment is seen by mirror bounces only; "
              "glossy bounces see the gi environment")
    lights.append(d)
