"""Textures evaluated to one constant colour: what a validation render needs so that Maya-style
shader networks (a BRDF fed by TexAColorOp, a TexBitmap's average) are neither black nor skipped.

Every approximation is reported as a warning naming the plugin. Spatially varying textures are
not rendered; their constant is the mean (bitmaps: the image mean through OpenImageIO).
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from ..parse import AColor, Color, Interpolated, OutputRef, PluginRef, Scene

_MODES = {0: "result_a", 1: "result_b", 2: "product", 3: "sum", 4: "difference", 5: "power", 6: "division",
          7: "minimum", 8: "maximum", 9: "absolute_difference", 22: "average"}


def _value(plugin: Any, name: str) -> Any:
    v = plugin.get(name)
    return v.first() if isinstance(v, Interpolated) else v


class TextureEvaluator:
    """Constant colours of texture references, cached per (plugin, output)."""

    def __init__(self, scene: Scene, warn: Any, base_dir: str = ".") -> None:
        self.scene, self.warn, self.base_dir = scene, warn, base_dir
        self.cache: dict[tuple[str, str | None], np.ndarray | None] = {}

    def color(self, value: Any, depth: int = 0) -> np.ndarray | None:
        """RGB of a plain value or a texture reference; None when it cannot be evaluated."""
        if isinstance(value, (Color, AColor)):
            return np.asarray(value.array, np.float64)[:3]
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return np.full(3, float(value))
        if isinstance(value, (PluginRef, OutputRef)) and depth < 16:
            name = value.name if isinstance(value, PluginRef) else value.plugin
            output = value.output if isinstance(value, OutputRef) else None
            key = (name, output)
            if key not in self.cache:
                plugin = self.scene.get(name)
                self.cache[key] = None if plugin is None else self._plugin(plugin, output, depth + 1)
            return self.cache[key]
        return None

    def _plugin(self, p: Any, output: str | None, depth: int) -> np.ndarray | None:
        t = p.type
        if t == "TexAColorOp":
            a = self.color(_value(p, "color_a"), depth)
            b = self.color(_value(p, "color_b"), depth)
            ma = self.color(_value(p, "mult_a"), depth)
            mb = self.color(_value(p, "mult_b"), depth)
            a = (np.zeros(3) if a is None else a) * (np.ones(3) if ma is None else ma)
            b = (np.zeros(3) if b is None else b) * (np.ones(3) if mb is None else mb)
            out = output or _MODES.get(int(_value(p, "mode") or 0), "result_a")
            ops = {"result_a": a, "result_b": b, "product": a * b, "sum": a + b, "difference": a - b,
                   "division": np.divide(a, b, out=np.zeros(3), where=b != 0), "minimum": np.minimum(a, b),
                   "maximum": np.maximum(a, b), "absolute_difference": np.abs(a - b), "average": (a + b) / 2,
                   "power": np.power(np.maximum(a, 0), b), "intensity": np.full(3, a.mean()),
                   "red": np.full(3, a[0]), "green": np.full(3, a[1]), "blue": np.full(3, a[2])}
            if out in ops:
                return ops[out]
            self.warn(f"TexAColorOp {p.name}: output '{out}' is not evaluated; using result_a")
            return a
        if t in ("TexAColor", "TexFloat", "TexInt"):
            return self.color(_value(p, "texture"), depth)
        if t == "TexChecker":
            w = self.color(_value(p, "white_color"), depth)
            k = self.color(_value(p, "black_color"), depth)
            self.warn(f"TexChecker {p.name}: rendered as the average of its two colours")
            return None if w is None or k is None else (w + k) / 2
        if t == "TexBitmap":
            bitmap = _value(p, "bitmap")
            mean = self._bitmap_mean(self.scene.get(bitmap.name) if isinstance(bitmap, PluginRef) else None, p)
            if mean is None:
                return None
            mult = self.color(_value(p, "color_mult"), depth)
            off = self.color(_value(p, "color_offset"), depth)
            return mean * (np.ones(3) if mult is None else mult) + (np.zeros(3) if off is None else off)
        self.warn(f"{t} {p.name}: this texture is not evaluated")
        return None

    def _bitmap_mean(self, buf: Any, tex: Any) -> np.ndarray | None:
        if buf is None or buf.type != "BitmapBuffer":
            self.warn(f"TexBitmap {tex.name}: no BitmapBuffer")
            return None
        path = str(_value(buf, "file") or "")
        full = path if os.path.isabs(path) else os.path.join(self.base_dir, path)
        if not path or not os.path.isfile(full):
            self.warn(f"BitmapBuffer {buf.name}: file '{path}' not found")
            return None
        try:
            import OpenImageIO as oiio
            img = oiio.ImageBuf(full)
            pixels = np.asarray(img.get_pixels(oiio.FLOAT), dtype=np.float64)
        except Exception as exc:  # noqa: BLE001 - any image library failure is a warning, not a crash
            self.warn(f"BitmapBuffer {buf.name}: cannot read '{path}' ({exc})")
            return None
        rgb = pixels[..., :3].reshape(-1, pixels.shape[-1] if pixels.shape[-1] < 3 else 3)
        if rgb.shape[1] == 1:
            rgb = np.repeat(rgb, 3, axis=1)
        srgb = full.lower().endswith((".png", ".jpg", ".jpeg", ".tga", ".bmp", ".gif"))
        cs = int(_value(buf, "color_space") or 1)
        if srgb and cs == 2:
            rgb = np.where(rgb <= 0.04045, rgb / 12.92, ((rgb + 0.055) / 1.055) ** 2.4)
        elif cs == 1:
            g = float(_value(buf, "gamma") or 1.0)
            rgb = np.power(np.maximum(rgb, 0), 1.0 / g if g > 0 else 1.0)
        self.warn(f"TexBitmap {tex.name}: rendered as the image's average colour")
        return rgb.mean(axis=0)
