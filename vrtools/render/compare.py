"""Compare two renders of one scene (``vrtool compare A B``): a validation render against V-Ray's own
image, or a render against the last known-good one in CI.

A is the reference, B the image under test. The images are brought to one resolution (the larger
box-filtered down to the smaller; their aspect ratios must agree) and, unless asked not to, to one
exposure (B scaled by mean luminance(A) / mean luminance(B): the factor is reported, so a render
that is uniformly too bright or too dark shows there and in the per-channel mean ratios, which are
measured before the exposure match). Then, per channel and over RGB:

- mean ratio: mean(B) / mean(A), before the exposure match (a bias shows here first);
- RMSE: sqrt(mean((B - A)^2));
- relative MSE: mean((B - A)^2 / (A^2 + 0.01)) (the definition of the renderer-validation
  literature: errors relative to the reference's brightness, with 0.01 keeping black pixels finite);
- a perceptual metric: SSIM (Wang et al. 2004: 11 x 11 Gaussian window, sigma 1.5, K1 = 0.01,
  K2 = 0.03) of the luminance after the sRGB display curve (clipped to [0, 1]), written with NumPy;
  and NVIDIA's FLIP (mean error, 0 = identical) when the ``flip-evaluator`` package is installed
  (HDR-FLIP for linear images, LDR-FLIP when both are 8-bit).

Pixels that are not finite in either image are left out and counted. :func:`heatmap` gives a
false-colour image of the per-pixel relative error (|B - A| / (A + 0.01) of the luminance, 0 black
... ``scale`` and above white, through an inferno-like ramp).
"""

from __future__ import annotations

import os
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from .output import write_atomically

REC709 = np.array([0.2126, 0.7152, 0.0722])
RELMSE_EPS = 0.01


class CompareError(ValueError):
    """The images cannot be compared (unreadable, or of different aspect ratios)."""


@dataclass
class ChannelStats:
    name: str
    mean_a: float
    mean_b: float
    mean_ratio: float        # mean(B) / mean(A) before the exposure match (nan when A's mean is 0)
    rmse: float
    relmse: float


@dataclass
class Comparison:
    a: str
    b: str
    width: int               # the compared resolution
    height: int
    size_a: tuple[int, int]
    size_b: tuple[int, int]
    exposure: float          # the factor B was multiplied by (1.0 without the exposure match)
    channels: list[ChannelStats]
    rmse: float              # over R, G and B
    relmse: float
    mean_ratio: float
    ssim: float
    flip: float | None       # None when flip-evaluator is not installed
    nonfinite: int           # pixels left out: not finite in A or B
    notes: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["size_a"], d["size_b"] = list(self.size_a), list(self.size_b)
        return d

    def exceeded(self, max_rmse: float | None = None, max_relmse: float | None = None,
                 max_flip: float | None = None, min_ssim: float | None = None) -> list[str]:
        """The thresholds this comparison fails, as messages (empty: it passes)."""
        out = []
        if max_rmse is not None and not self.rmse <= max_rmse:
            out.append(f"RMSE {self.rmse:.6g} exceeds --max-rmse {max_rmse:g}")
        if max_relmse is not None and not self.relmse <= max_relmse:
            out.append(f"relMSE {self.relmse:.6g} exceeds --max-relmse {max_relmse:g}")
        if max_flip is not None:
            if self.flip is None:
                out.append("--max-flip needs the flip-evaluator package (pip install flip-evaluator)")
            elif not self.flip <= max_flip:
                out.append(f"FLIP {self.flip:.6g} exceeds --max-flip {max_flip:g}")
        if min_ssim is not None and not self.ssim >= min_ssim:
            out.append(f"SSIM {self.ssim:.6g} is below --min-ssim {min_ssim:g}")
        return out

    def lines(self) -> list[str]:
        """The text report."""
        exp = "" if self.exposure == 1.0 else f", B x{self.exposure:.5g} to A's exposure"
        size = f"{self.width}x{self.height}"
        if self.size_a != self.size_b:
            size += f" (A {self.size_a[0]}x{self.size_a[1]}, B {self.size_b[0]}x{self.size_b[1]})"
        out = [f"compare: {self.a} (reference) with {self.b}: {size}{exp}",
               f"{'channel':<8}{'mean A':>12}{'mean B':>12}{'B/A':>9}{'RMSE':>12}{'relMSE':>12}"]
        for c in self.channels:
            out.append(f"{c.name:<8}{c.mean_a:>12.6g}{c.mean_b:>12.6g}{c.mean_ratio:>9.4f}{c.rmse:>12.6g}"
                       f"{c.relmse:>12.6g}")
        flip = f", FLIP {self.flip:.4f}" if self.flip is not None else ", FLIP n/a (pip install flip-evaluator)"
        out.append(f"RGB: mean ratio {self.mean_ratio:.4f}, RMSE {self.rmse:.6g}, relMSE {self.relmse:.6g}, "
                   f"SSIM {self.ssim:.4f}{flip}")
        if self.nonfinite:
            out.append(f"{self.nonfinite} pixel(s) not finite in A or B were left out")
        out += self.notes
        return out


# -------------------------------------------------------------------------------------------- images

def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(c: np.ndarray) -> np.ndarray:
    c = np.clip(c, 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1.0 / 2.4) - 0.055)


def read_image(path: str) -> tuple[np.ndarray, bool]:
    """(linear RGB (H, W, 3) float64, whether the file is 8-bit/display-referred). 8-bit files are
    decoded from sRGB; a grey image is repeated to RGB; alpha and other layers are ignored."""
    from .._fsutil import not_a_regular_file
    why = not_a_regular_file(path)
    if why:
        raise CompareError(f"'{path}' {why}")
    if not os.path.exists(path):
        raise CompareError(f"'{path}': no such file")
    import OpenImageIO as oiio
    inp = oiio.ImageInput.open(path)
    if inp is None:
        raise CompareError(f"cannot read '{path}': {oiio.geterror() or 'not an image'}")
    try:
        spec = inp.spec()
        names = list(spec.channelnames)
        ldr = spec.format.basetype in (oiio.UINT8, oiio.UINT16) and not path.lower().endswith((".exr", ".hdr"))
        px = inp.read_image(oiio.FLOAT)
    finally:
        inp.close()
    if px is None:
        raise CompareError(f"cannot read '{path}'")
    px = np.asarray(px, np.float64).reshape(spec.height, spec.width, spec.nchannels)
    idx = [names.index(c) for c in ("R", "G", "B") if c in names]
    if len(idx) == 3:
        rgb = px[..., idx]
    elif spec.nchannels >= 3:
        rgb = px[..., :3]
    else:
        rgb = np.repeat(px[..., :1], 3, axis=2)
    if ldr:
        rgb = srgb_to_linear(rgb)
    return rgb, ldr


def box_resize(img: np.ndarray, w: int, h: int) -> np.ndarray:
    """``img`` resampled to w x h by area averaging (exact box filter for any ratio >= 1)."""
    H, W = img.shape[:2]
    if (W, H) == (w, h):
        return img

    def weights(n_in: int, n_out: int) -> np.ndarray:
        """(n_out, n_in) fraction of each input cell inside each output cell, rows normalised."""
        edges_out = np.linspace(0.0, n_in, n_out + 1)
        lo = np.maximum(edges_out[:-1, None], np.arange(n_in)[None, :])
        hi = np.minimum(edges_out[1:, None], np.arange(n_in)[None, :] + 1.0)
        m = np.maximum(hi - lo, 0.0)
        return m / m.sum(axis=1, keepdims=True)
    wy, wx = weights(H, h), weights(W, w)
    rows = np.tensordot(wy, img, axes=(1, 0))                        # (h, W, C)
    return np.ascontiguousarray(np.tensordot(rows, wx, axes=(1, 1)).transpose(0, 2, 1))   # (h, w, C)


def _match_size(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    (ha, wa), (hb, wb) = a.shape[:2], b.shape[:2]
    if (ha, wa) == (hb, wb):
        return a, b
    if abs(wa * hb - wb * ha) > max(wa, wb):      # aspect ratios differ by more than a pixel
        raise CompareError(f"cannot compare a {wa}x{ha} image with a {wb}x{hb} one: their aspect ratios differ")
    w, h = min(wa, wb), min(ha, hb)
    return box_resize(a, w, h), box_resize(b, w, h)


# ------------------------------------------------------------------------------------------- metrics

def _gauss_blur(x: np.ndarray, sigma: float = 1.5, radius: int = 5) -> np.ndarray:
    """Separable Gaussian blur with reflected borders (the SSIM window)."""
    k = np.exp(-0.5 * (np.arange(-radius, radius + 1) / sigma) ** 2)
    k /= k.sum()
    for axis in (0, 1):
        pad = [(0, 0)] * x.ndim
        pad[axis] = (radius, radius)
        xp = np.pad(x, pad, mode="reflect" if x.shape[axis] > radius else "edge")
        out = np.zeros_like(x)
        n = x.shape[axis]
        for i, kv in enumerate(k):
            sl = [slice(None)] * x.ndim
            sl[axis] = slice(i, i + n)
            out += kv * xp[tuple(sl)]
        x = out
    return x


def ssim(a: np.ndarray, b: np.ndarray, mask: np.ndarray | None = None) -> float:
    """Mean SSIM of two (H, W) images with values in [0, 1] (over ``mask`` when given)."""
    c1, c2 = 0.01 ** 2, 0.03 ** 2
    mu_a, mu_b = _gauss_blur(a), _gauss_blur(b)
    saa = _gauss_blur(a * a) - mu_a * mu_a
    sbb = _gauss_blur(b * b) - mu_b * mu_b
    sab = _gauss_blur(a * b) - mu_a * mu_b
    m = ((2 * mu_a * mu_b + c1) * (2 * sab + c2)) / ((mu_a ** 2 + mu_b ** 2 + c1) * (saa + sbb + c2))
    return float(m[mask].mean() if mask is not None else m.mean())


def flip_error(a: np.ndarray, b: np.ndarray, ldr: bool) -> float | None:
    """NVIDIA FLIP's mean error of test ``b`` against reference ``a`` (linear RGB), or None when the
    flip-evaluator package is not installed."""
    try:
        import flip_evaluator
    except ImportError:
        return None
    if ldr:
        _, mean, _ = flip_evaluator.evaluate(np.ascontiguousarray(linear_to_srgb(a), np.float32),
                                             np.ascontiguousarray(linear_to_srgb(b), np.float32), "LDR",
                                             inputsRGB=True, applyMagma=False)
    else:
        _, mean, _ = flip_evaluator.evaluate(np.ascontiguousarray(np.maximum(a, 0.0), np.float32),
                                             np.ascontiguousarray(np.maximum(b, 0.0), np.float32), "HDR",
                                             applyMagma=False)
    return float(mean)


def compare_images(a: np.ndarray, b: np.ndarray, *, name_a: str = "A", name_b: str = "B",
                   match_exposure: bool = True, ldr: bool = False, use_flip: bool = True) -> Comparison:
    """Compare linear RGB images ``a`` (the reference) and ``b``; see the module docstring."""
    size_a, size_b = (a.shape[1], a.shape[0]), (b.shape[1], b.shape[0])
    a, b = _match_size(np.asarray(a, np.float64), np.asarray(b, np.float64))
    h, w = a.shape[:2]
    ok = np.isfinite(a).all(axis=2) & np.isfinite(b).all(axis=2)
    nonfinite = int((~ok).sum())
    if not ok.any():
        raise CompareError("no pixel is finite in both images")
    a = np.where(ok[..., None], a, 0.0)
    b = np.where(ok[..., None], b, 0.0)
    means_a, means_b = a[ok].mean(axis=0), b[ok].mean(axis=0)
    lum_a, lum_b = float(means_a @ REC709), float(means_b @ REC709)
    k = 1.0
    notes = []
    if match_exposure:
        if lum_b > 0 and lum_a > 0:
            k = lum_a / lum_b
        elif lum_b != lum_a:
            notes.append("exposure not matched: one image is black")
    bk = b * k
    err = (bk - a) ** 2
    rel = err / (a * a + RELMSE_EPS)

    def ratio(x: float, y: float) -> float:
        return x / y if y != 0 else (1.0 if x == 0 else float("nan"))
    chans = [ChannelStats(c, float(means_a[i]), float(means_b[i]), ratio(float(means_b[i]), float(means_a[i])),
                          float(np.sqrt(err[..., i][ok].mean())), float(rel[..., i][ok].mean()))
             for i, c in enumerate("RGB")]
    disp_a = linear_to_srgb(a @ REC709)
    disp_b = linear_to_srgb(bk @ REC709)
    return Comparison(a=name_a, b=name_b, width=w, height=h, size_a=size_a, size_b=size_b, exposure=k,
                      channels=chans, rmse=float(np.sqrt(err[ok].mean())), relmse=float(rel[ok].mean()),
                      mean_ratio=ratio(float(means_b.sum()), float(means_a.sum())),
                      ssim=ssim(disp_a, disp_b, ok if nonfinite else None),
                      flip=flip_error(a, bk, ldr) if use_flip else None, nonfinite=nonfinite, notes=notes)


def compare_files(path_a: str, path_b: str, *, match_exposure: bool = True, use_flip: bool = True,
                  heatmap_path: str | None = None, heatmap_scale: float | None = None) -> Comparison:
    """Read and compare two image files (A the reference); with ``heatmap_path`` also write the
    false-colour difference image (see :func:`heatmap`)."""
    from .safety import quiet_numpy
    with quiet_numpy():
        return _compare_files(path_a, path_b, match_exposure, use_flip, heatmap_path, heatmap_scale)


def _compare_files(path_a: str, path_b: str, match_exposure: bool, use_flip: bool, heatmap_path: str | None,
                   heatmap_scale: float | None) -> Comparison:
    a, ldr_a = read_image(path_a)
    b, ldr_b = read_image(path_b)
    res = compare_images(a, b, name_a=path_a, name_b=path_b, match_exposure=match_exposure, ldr=ldr_a and ldr_b,
                         use_flip=use_flip)
    if heatmap_path is not None:
        a2, b2 = _match_size(a, b)
        img, scale = heatmap(a2, b2 * res.exposure, heatmap_scale)
        write_png(heatmap_path, img)
        res.notes.append(f"heatmap: {heatmap_path} (relative luminance error |B - A| / (A + 0.01): black 0, "
                         f"white {scale:.4g} and above)")
    return res


# ------------------------------------------------------------------------------------------ heatmap

# an inferno-like ramp: black, purple, red, orange, yellow, white
_RAMP = np.array([[0.0, 0.0, 0.0], [0.26, 0.04, 0.41], [0.73, 0.21, 0.33], [0.98, 0.55, 0.04],
                  [0.98, 0.9, 0.35], [1.0, 1.0, 1.0]])


def heatmap(a: np.ndarray, b: np.ndarray, scale: float | None = None) -> tuple[np.ndarray, float]:
    """(false-colour (H, W, 3) in [0, 1], the error mapped to white): the per-pixel relative
    luminance error |B - A| / (A + 0.01); ``scale`` default: the 99th percentile (at least 1e-6),
    so a few fireflies do not wash the rest out. Non-finite pixels are white."""
    la, lb = a @ REC709, b @ REC709
    with np.errstate(invalid="ignore", over="ignore"):
        e = np.abs(lb - la) / (np.abs(la) + RELMSE_EPS)
    finite = np.isfinite(e)
    if scale is None:
        scale = float(np.percentile(e[finite], 99)) if finite.any() else 1.0
    scale = max(scale, 1e-6)
    t = np.clip(np.where(finite, e, scale) / scale, 0.0, 1.0) * (len(_RAMP) - 1)
    i = np.minimum(t.astype(int), len(_RAMP) - 2)
    f = (t - i)[..., None]
    return _RAMP[i] * (1 - f) + _RAMP[i + 1] * f, scale


def write_png(path: str, img: np.ndarray) -> None:
    """An 8-bit RGB PNG of display values in [0, 1], written to a temporary name and renamed."""
    import OpenImageIO as oiio
    h, w = img.shape[:2]
    data = np.ascontiguousarray((np.clip(img, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8))
    spec = oiio.ImageSpec(w, h, 3, oiio.UINT8)
    spec.attribute("DateTime", "")
    write_atomically(path, spec, data, os.path.splitext(path)[1] or ".png")


__all__ = ["ChannelStats", "CompareError", "Comparison", "box_resize", "compare_files", "compare_images",
           "flip_error", "heatmap", "read_image", "ssim"]
