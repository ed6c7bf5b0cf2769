"""Statistics and analytic answers shared by the renderer's tests: tolerances come from the render's
own variance estimate (a z-score bound) plus a stated bias bound, never from "looks about right"."""

from __future__ import annotations

import math

import numpy as np

Z = 4.5  # z-score bound for the handful of checks a test makes


# -- a render against an expected value -----------------------------------------------------------

def check_mean(res, expected: float, rel_bias: float = 0.0, mask=None) -> None:
    """The image mean (per channel, over ``mask``) is ``expected`` within Z standard errors plus
    ``rel_bias`` of it."""
    img, var = res.image, res.variance
    mask = np.ones(img.shape[:2], bool) if mask is None else mask
    n = mask.sum()
    mean = img[mask].mean(axis=0)
    se = np.sqrt(var[mask].sum(axis=0)) / n
    tol = Z * se + rel_bias * abs(expected) + 1e-9
    assert np.all(np.abs(mean - expected) <= tol), (mean, expected, tol)


def check_pixels(res, expected: np.ndarray, rel_bias: float, frac: float = 0.99, mask=None) -> None:
    """At least ``frac`` of the pixels (of ``mask``) are within Z of their own standard error plus
    ``rel_bias`` of the expected (H, W) channel mean."""
    img = res.image.mean(axis=2)
    tol = Z * np.sqrt(np.maximum(res.variance.max(axis=2), 0)) + rel_bias * np.abs(expected) + 1e-9
    ok = np.abs(img - expected) <= tol
    if mask is not None:
        ok = ok[mask]
    assert ok.mean() >= frac, (ok.mean(), np.abs(img - expected).max())


def mean_se(res) -> tuple[float, float]:
    """The mean of the whole image (pixels and channels) and its standard error (the channels taken
    as fully correlated: an upper bound)."""
    mean = res.image.mean()
    se = np.sqrt(res.variance.sum()) / res.image.size * np.sqrt(3)
    return float(mean), float(se)


# -- chi-square ------------------------------------------------------------------------------------

def chi2_crit(k: int, z: float = 3.72) -> float:
    """Wilson-Hilferty upper quantile of chi-square with ``k`` dof (z = 3.72: p ~ 1e-4)."""
    return k * (1 - 2 / (9 * k) + z * np.sqrt(2 / (9 * k))) ** 3


def chi2_pvalue(x2: float, dof: int) -> float:
    """Upper tail of the chi-square distribution (Wilson-Hilferty normal approximation)."""
    z = ((x2 / dof) ** (1 / 3) - (1 - 2 / (9 * dof))) / math.sqrt(2 / (9 * dof))
    return 0.5 * math.erfc(z / math.sqrt(2))


# -- analytic answers on a floor seen by an orthographic camera ------------------------------------

def pixel_grid(n: int, w: float, sub: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """World x, y of sub x sub points inside each pixel of an n x n image w wide (y runs down)."""
    k = (np.arange(n * sub) + 0.5) / (n * sub)
    return np.meshgrid((2 * k - 1) * w / 2, (1 - 2 * k) * w / 2)


def pix_avg(a: np.ndarray, n: int, sub: int = 4) -> np.ndarray:
    """The per-pixel average of values at :func:`pixel_grid` points."""
    return a.reshape(n, sub, n, sub).mean(axis=(1, 3))


def polygon_irradiance(p: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """Lambert's formula: irradiance on an upward (+Z) receiver at points p (.., 3) from a polygon
    of unit radiance."""
    total = np.zeros(p.shape[:-1])
    for i in range(len(corners)):
        a = corners[i] - p
        b = corners[(i + 1) % len(corners)] - p
        a = a / np.linalg.norm(a, axis=-1, keepdims=True)
        b = b / np.linalg.norm(b, axis=-1, keepdims=True)
        c = np.cross(a, b)
        ang = np.arccos(np.clip((a * b).sum(-1), -1, 1))
        total += ang * c[..., 2] / np.maximum(np.linalg.norm(c, axis=-1), 1e-300)
    return 0.5 * np.abs(total)
