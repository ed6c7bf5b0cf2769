"""Images out: linear EXR (float or half) with alpha, AOV layers and metadata, and a colour-mapped 8-bit
RGBA PNG, through OpenImageIO.

Colour mapping (SettingsColorMapping): type 0 linear c * dark_mult; type 6 Reinhard
c * (1 + c * burn) / (1 + c) with burn = bright_mult (1 = linear, 0 = c / (1 + c)), after dark_mult.
Gamma: with adaptation_only 0 and gamma != 1 the mapped value is raised to 1/gamma; otherwise
(gamma 1, or adaptation_only 2 as the guide recommends) the PNG gets the sRGB curve, like the VFB.

Alpha is the fraction of a pixel's samples that see geometry, a light, or a visible dome that
affects alpha (LightDome ``affect_alpha``); the environment background is transparent. The EXR's
RGB keeps the background with A = 0 (associated alpha, as V-Ray writes it); the PNG is straight
(unassociated) alpha: its colour is the foreground alone divided by the coverage. SettingsOutput
``img_noAlpha`` writes no alpha. Values beyond the file's number range (float32, or half with
``half``) are clamped to its largest finite value, with a warning (``VRR07``). Z is +inf where
nothing was hit in memory (RenderResult.aovs["depth"]); the EXR stores the largest finite value of
its channel type there instead (3.4028235e38 in float, 65504 in half: "infinitely far"), which
every reader accepts.

EXR metadata (docs/render-sampling.md has the camera conventions): ``software``,
``worldToCamera`` and ``worldToNDC`` (OpenEXR's standard M44f attributes, Imath's row-vector
convention: p' = p M; NDC x, y in [-1, 1] across the image, y up; worldToNDC only for the pinhole
and orthographic cameras), ``chromaticities`` (linear Rec.709 / sRGB primaries, D65), and the
render's settings as ``vrtools:*`` attributes (spp, seed, stop reason, sampling, filter). No capture
date (``capDate``) unless asked (``timestamp``): the same render gives the same bytes.
"""

from __future__ import annotations

import os
import time
from typing import TYPE_CHECKING, Any

import numpy as np

from ..diagnostics import Diagnostic
from .codes import CLAMPED
from .safety import quiet_numpy

if TYPE_CHECKING:
    from . import RenderResult

REC709_CHROMATICITIES = (0.64, 0.33, 0.30, 0.60, 0.15, 0.06, 0.3127, 0.3290)   # R, G, B, white (D65) x, y
FLOAT32_MAX = float(np.finfo(np.float32).max)
HALF_MAX = 65504.0
ALPHA_FORMATS = (".png", ".tga")   # 8-bit formats written with alpha (JPEG has none)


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


def straight_alpha(img: np.ndarray, alpha: np.ndarray, background: np.ndarray | None) -> np.ndarray:
    """The foreground colour un-premultiplied by the coverage: (image - transparent background) / alpha,
    0 where alpha is 0."""
    fg = img - background if background is not None else img
    a = alpha.reshape(alpha.shape[0], alpha.shape[1], 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(a > 0, fg / np.where(a > 0, a, 1.0), 0.0)


def camera_matrices(result: "RenderResult") -> dict[str, np.ndarray]:
    """``worldToCamera`` and (pinhole or orthographic only) ``worldToNDC`` as (4, 4) row-vector
    matrices (Imath: p' = p M) in the scene's world coordinates."""
    cs = result.compiled
    cam = cs.camera
    r = np.asarray(cam.axes, np.float64)                # columns: right, up, back
    origin = np.asarray(cam.origin, np.float64) + cs.center
    w2c = np.eye(4)                                     # column-vector form first
    w2c[:3, :3] = r.T
    w2c[:3, 3] = -r.T @ origin
    out = {"worldToCamera": w2c.T}
    aspect = cam.height / cam.width
    if cam.projection == "pinhole" and not cam.orthographic:
        t = float(np.tan(0.5 * cam.fov))
        proj = np.array([[1 / t, 0, 0, 0], [0, 1 / (t * aspect), 0, 0], [0, 0, 0, 1], [0, 0, -1, 0]])
        out["worldToNDC"] = (proj @ w2c).T              # z_ndc = 1 / distance along the view axis
    elif cam.projection == "pinhole":
        half = 0.5 * cam.ortho_width
        proj = np.diag([1 / half, 1 / (half * aspect), 1.0, 1.0])
        out["worldToNDC"] = (proj @ w2c).T
    return out


def exr_metadata(result: "RenderResult", *, timestamp: bool = False) -> list[tuple[str, str, Any]]:
    """(name, OIIO type, value) of the EXR header attributes this render writes."""
    from ..version import __version__
    s = result.summary
    attrs: list[tuple[str, str, Any]] = [("software", "string", f"vrtools {__version__}")]
    for name, m in camera_matrices(result).items():
        if np.isfinite(m).all():
            attrs.append((name, "matrix", tuple(float(x) for x in m.reshape(-1))))
    attrs.append(("chromaticities", "float[8]", REC709_CHROMATICITIES))
    attrs += [("vrtools:spp", "int", int(s.spp)), ("vrtools:meanSpp", "float", float(s.mean_spp)),
              ("vrtools:seed", "int", int(s.seed)),
              ("vrtools:stoppedBy", "string", f"{s.stopped_by}: {s.stop_setting}" if s.stop_setting else s.stopped_by),
              ("vrtools:sampling", "string", s.sampling), ("vrtools:pixelFilter", "string", s.pixel_filter),
              ("vrtools:projection", "string", result.compiled.camera.projection),
              ("vrtools:warnings", "int", len(s.warnings))]
    if s.scene:
        attrs.append(("vrtools:scene", "string", s.scene))
    if s.region is not None:
        attrs.append(("vrtools:region", "int[4]", tuple(int(v) for v in s.region)))
    if s.frame is not None:
        attrs.append(("vrtools:frame", "float", float(s.frame)))
    if timestamp:
        attrs.append(("DateTime", "string", time.strftime("%Y:%m:%d %H:%M:%S")))
        attrs.append(("vrtools:renderTime", "float", float(s.time_s)))
    return attrs


def _clamp(data: np.ndarray, names: list[str], limit: float, what: str) -> tuple[np.ndarray, list[str]]:
    """``data`` with finite values beyond +-limit clamped there (infinite depth stays infinite: it
    means "nothing hit"); the messages say how many values of which layers."""
    notes = []
    big = np.isfinite(data) & (np.abs(data) > limit)
    if big.any():
        per = big.reshape(-1, big.shape[-1]).sum(axis=0)
        layers = sorted({n.split(".")[0] for n, k in zip(names, per) if k})
        notes.append(f"image: {int(per.sum())} value(s) of {', '.join(layers)} beyond the {what} range clamped to "
                     f"+-{limit:.6g}")
        data = np.where(big, np.copysign(limit, data), data)
    return data, notes


def write_image(path: str, img: np.ndarray, cm: dict[str, float], *, half: bool = False,
                aovs: dict[str, np.ndarray] | None = None, alpha: np.ndarray | None = None,
                background: np.ndarray | None = None, metadata: list[tuple[str, str, Any]] | None = None
                ) -> list[str]:
    """Write one image: .exr/.hdr/.tif linear (the EXR with ``alpha`` as A, the ``aovs`` as layers
    and ``metadata``), anything else colour-mapped 8-bit (RGBA with ``alpha``: straight alpha,
    ``background`` left out). Returns notes on values clamped to the file's range."""
    import OpenImageIO as oiio
    ext = os.path.splitext(path)[1].lower()
    h, w = img.shape[:2]
    notes: list[str] = []
    if ext in (".exr", ".hdr", ".tif", ".tiff"):
        chans = [np.asarray(img, np.float64)]
        names = ["R", "G", "B"]
        if ext == ".exr" and alpha is not None:
            chans.append(alpha.reshape(h, w, 1))
            names.append("A")
        if ext == ".exr" and aovs:
            for k, a in aovs.items():
                a = np.asarray(a, np.float64).reshape(h, w, -1)
                chans.append(a)
                names += [f"{k}.{c}" for c in "RGB"[:a.shape[2]]] if a.shape[2] > 1 else [k]
        data = np.concatenate(chans, axis=2)
        use_half = half and ext == ".exr"
        limit = HALF_MAX if use_half else FLOAT32_MAX
        if "Z" in names:      # nothing hit: the farthest value the file holds (some readers refuse inf)
            z = names.index("Z")
            data[..., z] = np.where(np.isposinf(data[..., z]), limit, data[..., z])
        data, notes = _clamp(data, names, limit, "half" if use_half else "float32")
        data = np.ascontiguousarray(data.astype(np.float32))
        spec = oiio.ImageSpec(w, h, data.shape[2], oiio.HALF if use_half else oiio.FLOAT)
        spec.channelnames = tuple(names)
        if "A" in names:
            spec.alpha_channel = names.index("A")
        if "Z" in names:
            spec.z_channel = names.index("Z")
        if ext == ".exr":
            spec.attribute("compression", "zip")
            for name, kind, value in metadata or []:
                spec.attribute(name, oiio.TypeDesc(kind), value)
    else:
        rgb = img if alpha is None else straight_alpha(img, alpha, background)
        data = (color_map(rgb, cm) * 255.0 + 0.5).astype(np.uint8)
        nch = 3
        if alpha is not None:
            a8 = (np.clip(alpha.reshape(h, w, 1), 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)
            data = np.concatenate([data, a8], axis=2)
            nch = 4
        data = np.ascontiguousarray(data)
        spec = oiio.ImageSpec(w, h, nch, oiio.UINT8)
        if nch == 4:
            spec.alpha_channel = 3
            spec.attribute("oiio:UnassociatedAlpha", 1)     # written as given, not un-premultiplied again
    if not any(name == "DateTime" for name, _, _ in metadata or []):
        spec.attribute("DateTime", "")         # OpenImageIO would add the time of writing (capDate)
    write_atomically(path, spec, data, ext)
    return notes


def write_outputs(result: "RenderResult", paths: list[str], *, half: bool = False,
                  timestamp: bool = False) -> list[str]:
    """Write one render to every path: .exr as linear float (16-bit half with ``half``) with
    alpha, Z (the channel type's largest value where nothing is hit), N, albedo and variance layers and the metadata above
    (a capture date only with ``timestamp``); .hdr/.tif linear RGB; .png/.jpg/... colour-mapped by
    the scene's SettingsColorMapping, PNG with straight alpha. Returns the paths, also kept in
    ``result.summary.outputs`` (its line names them); values clamped to a file's range are warned
    about in ``result.summary.warnings``."""
    with quiet_numpy():
        return _write_all(result, paths, half, timestamp)


def _write_all(result: "RenderResult", paths: list[str], half: bool, timestamp: bool) -> list[str]:
    alpha = result.aovs.get("alpha") if result.compiled.save_alpha else None
    for out in paths:
        is_exr = out.lower().endswith(".exr")
        aovs = {"Z": result.aovs["depth"], "N": result.aovs["normal"], "albedo": result.aovs["albedo"],
                "variance": result.variance} if is_exr else None
        ext = os.path.splitext(out)[1].lower()
        notes = write_image(out, result.image, result.compiled.color_mapping, aovs=aovs, half=half,
                            alpha=alpha if (is_exr or ext in ALPHA_FORMATS) else None,
                            background=result.aovs.get("background"),
                            metadata=exr_metadata(result, timestamp=timestamp) if is_exr else None)
        for note in notes:
            d = Diagnostic(CLAMPED.code, CLAMPED.name, CLAMPED.severity, f"{note} in '{out}'", None, None)
            result.summary.warnings.append(d)
        result.summary.outputs.append(out)
    return list(paths)


def write_atomically(path: str, spec: Any, data: np.ndarray, ext: str) -> None:
    """Write ``data`` with OpenImageIO under a temporary name beside ``path`` ending in ``ext``
    (which picks the format), then rename it: never a half-written image."""
    import OpenImageIO as oiio
    folder, base = os.path.split(os.path.abspath(path))
    tmp = os.path.join(folder, f".{base}.{os.getpid()}.tmp{ext}")
    out = oiio.ImageOutput.create(tmp)
    if out is None:
        raise OSError(f"cannot write {path}: {oiio.geterror()}")
    try:
        try:
            if not out.open(tmp, spec) or not out.write_image(data):
                raise OSError(f"cannot write {path}: {out.geterror()}")
        finally:
            out.close()
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
