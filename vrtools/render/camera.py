"""RenderView camera: camera-to-world transform looking down -Z with +Y up, horizontal fov."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Camera:
    origin: np.ndarray      # (3,) float64, world (rebased by the compiler)
    axes: np.ndarray        # (3, 3) float64, orthonormal columns: right, up, back (+Z; view is -Z)
    fov: float              # horizontal field of view, radians
    orthographic: bool
    ortho_width: float
    width: int
    height: int

    def generate(self, px: np.ndarray, py: np.ndarray, jitter: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rays through pixel (px, py) + jitter in [0, 1)^2 (a 1-pixel box filter); y runs down."""
        sx = 2.0 * (px + jitter[:, 0]) / self.width - 1.0
        sy = 1.0 - 2.0 * (py + jitter[:, 1]) / self.height
        aspect = self.height / self.width
        n = px.shape[0]
        if self.orthographic:
            half = 0.5 * self.ortho_width
            local_o = np.stack([sx * half, sy * half * aspect, np.zeros(n)], axis=1)
            local_d = np.broadcast_to(np.array([0.0, 0.0, -1.0]), (n, 3))
            o = self.origin + local_o @ self.axes.T
            d = np.ascontiguousarray(local_d @ self.axes.T)
        else:
            t = np.tan(0.5 * self.fov)
            local_d = np.stack([sx * t, sy * t * aspect, -np.ones(n)], axis=1)
            d = local_d @ self.axes.T
            d /= np.linalg.norm(d, axis=1, keepdims=True)
            o = np.broadcast_to(self.origin, (n, 3)).copy()
        return o, d


def camera_axes(matrix: np.ndarray) -> np.ndarray:
    """Orthonormal right/up/back from a camera matrix (columns), dropping scale and shear."""
    m = np.asarray(matrix, dtype=np.float64)
    back = m[:, 2] / max(np.linalg.norm(m[:, 2]), 1e-300)
    up = m[:, 1] - back * np.dot(m[:, 1], back)
    up /= max(np.linalg.norm(up), 1e-300)
    right = np.cross(up, back)
    if np.dot(right, m[:, 0]) < 0:  # a mirrored camera matrix: keep its handedness for x
        right = -right
    return np.stack([right, up, back], axis=1)
