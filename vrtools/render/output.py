"""Images out: linear EXR (float or half) and a colour-mapped 8-bit PNG through OpenImageIO.

Colour mapping (SettingsColorMapping): type 0 linear c * dark_mult; type 6 Reinhard
c * (1 + c * burn) / (1 + c) with burn = bright_mult (1 = linear, 0 = c / (1 + c)), after dark_mult.
Gamma: with adaptation_only 0 and gamma != 1 the mapped value is raised to 1/gamma; otherwise
(gamma 1, or adaptation_only 2 as the guide recommends) the PNG gets the sRGB curve, like the VFB.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from . import RenderResult


def color_map(img: np.ndarray, cm: dict[str, float]) -> np.ndarray:
    c = np.maximum(np.nan_to_num(img, nan=0.0, posinf=0.0, neginf=0.0), 0.0) * cm.get("dark_mult", 1.0)
    if int(cm.get("type", 0)) == 6:
        burn = cm.get("bright_mult", 1.0)
        c = c * (1.0 + c * burn) / (1.0 + c)
    c = np.clip(c, 0.0, 1.0)
    gamma = cm.get("gamma", 1.0)
    if "clamp_level" in cm:        # clamp_output: colours clamped after the mapping, before gamma
        c = np.minimum(c, max(cm["clamp_level"], 0.0))
    if int(cm.get("adaptation_only", 0)) == 0 and abs(gamma - 1.0) > 1e-6 and gamma > 0:
        return c ** (1.0 / gamma)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1.0 / 2.4) - 0.055)


def write_image(path: str, img: np.ndarray, cm: dict[str, float], *, half: bool = False,
                aovs: dict[str, np.ndarray] | None = None) -> None:
    import OpenImageIO as oiio
    ext = os.path.splitext(path)[1].lower()
    h, w = img.shape[:2]
    if ext in (".exr", ".hdr", ".tif", ".tiff"):
        chans = [img.astype(np.float32)]
        names = ["R", "G", "B"]
        if ext == ".exr" and aovs:
            for k, a in aovs.items():
                a = a.reshape(h, w, -1).astype(np.float32)
                chans.append(a)
                names += [f"{k}.{c}" for c in "RGB"[:a.shape[2]]] if a.shape[2] > 1 else [k]
        data = np.ascontiguousarray(np.concatenate(chans, axis=2))
        fmt = oiio.HALF if (half and ext == ".exr") else oiio.FLOAT
        spec = oiio.ImageSpec(w, h, data.shape[2], fmt)
        spec.channelnames = tuple(names)
        if ext == ".exr":
            spec.attribute("compression", "zip")
    else:
        data = np.ascontiguousarray((color_map(img, cm) * 255.0 + 0.5).astype(np.uint8))
        spec = oiio.ImageSpec(w, h, 3, oiio.UINT8)
    # written beside the target under a temporary name, then renamed: never a half-written image
    folder, base = os.path.split(os.path.abspath(path))
    tmp = os.path.join(folder, f".{base}.{os.getpid()}.tmp{ext}")
    out = oiio.ImageOutput.create(tmp)
    if out is None:
        raise OSError(f"cannot write {path}: {oiio.geterror()}")
    try:
        try:
            if not out.open(tmp, spec):
                raise OSError(f"cannot write {path}: {out.geterror()}")
            if not out.write_image(data):
                raise OSError(f"cannot write {path}: {out.geterror()}")
        finally:
            out.close()
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_outputs(result: "RenderResult", paths: list[str], *, half: bool = False) -> list[str]:
    """Write one render to every path: .exr as linear float (16-bit half with ``half``) with albedo,
    N, Z and variance layers; .hdr/.tif linear RGB; .png/.jpg/... colour-mapped by the scene's
    SettingsColorMapping. Returns the paths, also kept in ``result.summary.outputs`` (its line names them)."""
    for out in paths:
        aovs = {"albedo": result.aovs["albedo"], "N": result.aovs["normal"], "Z": result.aovs["depth"],
                "variance": result.variance} if out.lower().endswith(".exr") else None
        write_image(out, result.image, result.compiled.color_mapping, aovs=aovs, half=half)
        result.summary.outputs.append(out)
    return list(paths)
