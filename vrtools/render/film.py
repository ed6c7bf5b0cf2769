"""Per-pixel accumulation: sample sums, squared sums and counts, for the mean and its variance."""

from __future__ import annotations

import numpy as np


def pixel_slice(pix: np.ndarray) -> np.ndarray | slice:
    """``pix`` itself, or the equivalent slice when the pixel indices are one increasing run of
    consecutive integers (a full image): slice updates avoid fancy-index scatters."""
    if pix.size and pix[-1] - pix[0] == pix.size - 1 and np.all(np.diff(pix) == 1):
        return slice(int(pix[0]), int(pix[-1]) + 1)
    return pix


class Film:
    def __init__(self, width: int, height: int) -> None:
        self.width, self.height = width, height
        p = width * height
        self.sum = np.zeros((p, 3))
        self.sum2 = np.zeros((p, 3))
        self.n = np.zeros(p, np.int64)

    def add(self, pix: np.ndarray, values: np.ndarray) -> None:
        """One sample per listed pixel (pixels are unique within a pass)."""
        at = pixel_slice(pix)
        self.sum[at] += values
        self.sum2[at] += values * values
        self.n[at] += 1

    def add_round(self, at: np.ndarray | slice, data: np.ndarray, k: int) -> None:
        """One round of ``k`` passes for the pixels ``at``: ``data`` holds their radiance sums and
        squared sums over those passes in its first 6 columns (parallel.trace_pixels' layout)."""
        self.sum[at] += data[:, 0:3]
        self.sum2[at] += data[:, 3:6]
        self.n[at] += k

    def mean(self) -> np.ndarray:
        n = np.maximum(self.n, 1)[:, None]
        return (self.sum / n).reshape(self.height, self.width, 3)

    def variance(self) -> np.ndarray:
        """Variance of each pixel's mean (per channel), 0 where fewer than 2 samples."""
        n = self.n[:, None].astype(np.float64)
        m = self.sum / np.maximum(n, 1)
        var = np.maximum(self.sum2 / np.maximum(n, 1) - m * m, 0.0) * n / np.maximum(n - 1, 1)
        return np.where(n > 1, var / np.maximum(n, 1), 0.0).reshape(self.height, self.width, 3)

    def noise(self, pix: np.ndarray) -> np.ndarray:
        """Noise of the listed pixels: the standard error of the luminance mean, measured in a
        square-root (gamma 2) space so that dark pixels need an absolute, bright ones a relative accuracy."""
        n = self.n[pix].astype(np.float64)
        lum_s = self.sum[pix].mean(axis=1)
        lum_s2 = self.sum2[pix].mean(axis=1)  # upper bound of E[lum^2] (Cauchy-Schwarz): conservative
        m = lum_s / np.maximum(n, 1)
        var = np.maximum(lum_s2 / np.maximum(n, 1) - m * m, 0.0) * n / np.maximum(n - 1, 1)
        se = np.sqrt(var / np.maximum(n, 1))
        return se / (2.0 * np.sqrt(np.maximum(m, 1e-4)))


def halo_pixels(box: tuple[int, int, int, int], width: int, height: int) -> np.ndarray:
    """The global ids (increasing) of the pixels of a ``width`` x ``height`` image that touch the
    box (x0, y0, x1, y1) from outside: its one-pixel ring, clipped to the image."""
    x0, y0, x1, y1 = box
    ys, xs = np.mgrid[max(y0 - 1, 0):min(y1 + 1, height), max(x0 - 1, 0):min(x1 + 1, width)]
    outside = (ys < y0) | (ys >= y1) | (xs < x0) | (xs >= x1)
    return (ys[outside] * width + xs[outside]).astype(np.int64)


class NoiseFloor:
    """The neighbourhood guard of the noise estimate. A pixel judged by its own samples alone stops
    too early when its first samples happen to miss a rare bright path: its mean and its variance
    come out low together, so adaptive renders are biased dark (1.9% on the Cornell box at
    threshold 0.04). Here each pixel's noise is judged no lower than the largest noise in its 3x3
    neighbourhood after the first noise check's samples (every pixel takes those, whatever else
    happens), scaled by 1/sqrt(n) to the pixel's own sample count: a pixel whose neighbours are
    noisy keeps sampling. The neighbourhood reaches one pixel beyond a tile (its halo, traced for
    those first samples only), so a pixel's samples still do not depend on how the image is split."""

    def __init__(self, box: tuple[int, int, int, int], width: int, height: int) -> None:
        self.box = box
        self.width = width
        self.halo = halo_pixels(box, width, height)
        self.ring = Film(self.halo.size, 1)       # the halo's samples, in the order of ``halo``
        self.floor: np.ndarray | None = None     # per box pixel, at ``at`` samples
        self.at = 0

    def settle(self, film: Film, at: int) -> None:
        """Fix the floor from the box's film and the ring, both at ``at`` samples (the first check)."""
        x0, y0, x1, y1 = self.box
        th, tw = y1 - y0, x1 - x0
        grid = np.full((th + 2, tw + 2), -np.inf)          # -inf: outside the image
        grid[1:-1, 1:-1] = film.noise(np.arange(th * tw)).reshape(th, tw)
        if self.halo.size:
            hy, hx = np.divmod(self.halo, self.width)
            grid[hy - y0 + 1, hx - x0 + 1] = self.ring.noise(np.arange(self.halo.size))
        most = grid[1:-1, 1:-1].copy()
        for dy in (0, 1, 2):
            for dx in (0, 1, 2):
                np.maximum(most, grid[dy:dy + th, dx:dx + tw], out=most)
        self.floor = most.reshape(-1)
        self.at = at

    def noise(self, film: Film, pix: np.ndarray) -> np.ndarray:
        """The guarded noise of the listed box pixels: their own, or the floor if that is larger."""
        own = film.noise(pix)
        if self.floor is None:
            return own
        scale = np.sqrt(self.at / np.maximum(film.n[pix], 1).astype(np.float64))
        return np.maximum(own, self.floor[pix] * scale)
