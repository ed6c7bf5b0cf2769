"""BitmapBuffer colour decoding: which transfer function turns a bitmap's texels into linear colour,
with which gamma, and the decoding formulas (sRGB written once).

V-Ray's precedence: ``transfer_function`` (0 linear, 1 gamma corrected, 2 sRGB, 3 auto) decides
when the file writes it, as current V-Ray exporters do; else the older ``color_space`` (0 linear,
1 gamma corrected, 2 sRGB), which has no auto. Auto is linear for float images and sRGB for
integer ones. Gamma corrected decodes a texel ``c`` as ``c ** (1 / gamma)`` (``gamma`` 0.4545
undoes a 2.2 encoding). A mode outside its parameter's values decodes as linear. Every feature
that reads a bitmap's colours (render's surface textures and environments, lint's VR310) asks
here, so a bitmap decodes the same wherever it is used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..parse.scene import Plugin
from ..parse.values import OutputRef, PluginRef, first_key
from ..schema import default_for

LINEAR, GAMMA, SRGB, AUTO = 0, 1, 2, 3
TRANSFER_FUNCTION, COLOR_SPACE = "transfer_function", "color_space"
#: The modes each parameter takes (its enum in V-Ray's plugin description).
MODES: dict[str, tuple[int, ...]] = {TRANSFER_FUNCTION: (LINEAR, GAMMA, SRGB, AUTO), COLOR_SPACE: (LINEAR, GAMMA, SRGB)}


def transfer_parameter(buf: Plugin) -> str:
    """The parameter that decides how ``buf`` decodes: ``transfer_function`` when the file writes
    it, else ``color_space`` (set or at its default)."""
    return TRANSFER_FUNCTION if TRANSFER_FUNCTION in buf else COLOR_SPACE


def decoding(param: str, mode: int, is_float: bool) -> int:
    """What ``param`` = ``mode`` does to an image's texels: LINEAR, GAMMA or SRGB (AUTO resolved
    for a float or an integer image; a mode outside the parameter's values is LINEAR)."""
    if mode not in MODES.get(param, ()):
        return LINEAR
    if mode == AUTO:
        return LINEAR if is_float else SRGB
    return mode


def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    """The sRGB electro-optical transfer function (IEC 61966-2-1), element-wise."""
    return np.where(c <= 0.04045, c / 12.92, ((np.maximum(c, 0) + 0.055) / 1.055) ** 2.4)


def decode(c: np.ndarray, how: int, gamma: float) -> np.ndarray:
    """Texel values ``c`` (0..1 for integer images) as linear colour, for a :func:`decoding` result."""
    if how == SRGB:
        return srgb_to_linear(c)
    if how == GAMMA and gamma > 0 and gamma != 1.0:
        return np.power(np.maximum(c, 0), 1.0 / gamma)
    return c


@dataclass(frozen=True)
class Transfer:
    """How one BitmapBuffer decodes: the deciding parameter, its mode and ``gamma`` (first keys when
    animated; a texture or a non-number reads as the default, 1)."""

    param: str
    mode: int
    gamma: float

    def decoding(self, is_float: bool) -> int:
        """LINEAR, GAMMA or SRGB for a float or an integer image (:func:`decoding`)."""
        return decoding(self.param, self.mode, is_float)

    def decode(self, c: np.ndarray, is_float: bool) -> np.ndarray:
        """Texel values of a float or an integer image as linear colour."""
        return decode(c, self.decoding(is_float), self.gamma)


def _number(buf: Plugin, name: str, fallback: float) -> float:
    """A parameter's first key as a finite number: stored, else the schema default, else ``fallback``."""
    v = first_key(buf.get(name))
    if v is None:
        v = default_for(buf.type, name)
    if isinstance(v, (PluginRef, OutputRef)) or v is None:
        return fallback
    try:
        x = float(v)
    except (TypeError, ValueError):
        return fallback
    return x if math.isfinite(x) else fallback


def transfer(buf: Plugin) -> Transfer:
    """How BitmapBuffer ``buf`` decodes its file (module docstring)."""
    param = transfer_parameter(buf)
    return Transfer(param, int(_number(buf, param, GAMMA)), _number(buf, "gamma", 1.0))

