"""IES LM-63 photometric files: parsing and candela lookup for LightIES.

Supported: type C photometry (the usual one; types A and B are read as C with a warning), TILT=NONE
(TILT=INCLUDE data is skipped with a warning, TILT=<file> is ignored with a warning), the candela
multiplier and ballast factor, and the four horizontal symmetries of the format (a single plane:
rotationally symmetric; 0-90: quadrant symmetric; 0-180: bilateral; 0-360: full). The candela
table is interpolated bilinearly in (vertical, horizontal) angle; directions outside the
vertical range of the file get 0.

Angles: vertical 0 deg is the nadir (the light's local -Z axis, where V-Ray's IES lights point),
180 deg the zenith; horizontal angles run from the local +X axis towards +Y.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


class IESError(ValueError):
    pass


@dataclass
class IESProfile:
    vertical: np.ndarray       # (V,) degrees, increasing
    horizontal: np.ndarray     # (H,) degrees, increasing
    candela: np.ndarray        # (H, V) candela, multiplier and ballast factor applied
    lumens: float              # the file's lamp lumens (n_lamps x lumens per lamp; <= 0 absolute)
    notes: list[str]

    def intensity(self, cos_down: np.ndarray, phi_deg: np.ndarray) -> np.ndarray:
        """Candela toward directions with cos(angle from nadir) ``cos_down`` and horizontal angle
        ``phi_deg`` (any range)."""
        theta = np.degrees(np.arccos(np.clip(cos_down, -1.0, 1.0)))
        v, h, c = self.vertical, self.horizontal, self.candela
        phi = np.mod(phi_deg, 360.0)
        last = h[-1]
        if len(h) == 1:
            phi = np.zeros_like(phi)
        elif abs(last - 90.0) < 1e-6:
            p = np.mod(phi, 180.0)
            phi = np.where(p > 90.0, 180.0 - p, p)
        elif abs(last - 180.0) < 1e-6:
            phi = np.where(phi > 180.0, 360.0 - phi, phi)
        out_v = (theta < v[0] - 1e-9) | (theta > v[-1] + 1e-9)
        iv, fv = _bracket(v, theta)
        if len(h) == 1:
            col = c[0]
            val = col[iv] * (1 - fv) + col[np.minimum(iv + 1, len(v) - 1)] * fv
        else:
            ih, fh = _bracket(h, phi)
            ih1 = np.minimum(ih + 1, len(h) - 1)
            iv1 = np.minimum(iv + 1, len(v) - 1)
            a = c[ih, iv] * (1 - fv) + c[ih, iv1] * fv
            b = c[ih1, iv] * (1 - fv) + c[ih1, iv1] * fv
            val = a * (1 - fh) + b * fh
        return np.where(out_v, 0.0, val)

    def flux(self, n_theta: int = 360, n_phi: int = 720) -> float:
        """Luminous flux (lm) of the interpolated distribution: the integral of I over the sphere
        (midpoint rule)."""
        t = (np.arange(n_theta) + 0.5) * np.pi / n_theta
        p = (np.arange(n_phi) + 0.5) * 360.0 / n_phi
        T, P = np.meshgrid(t, p, indexing="ij")
        i = self.intensity(np.cos(T), P)
        return float((i * np.sin(T)).sum() * (np.pi / n_theta) * (2 * np.pi / n_phi))


def _bracket(x: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Index of the interval of sorted ``x`` holding each ``q`` (clamped) and the fraction in it."""
    if len(x) == 1:
        return np.zeros(q.shape, np.int64), np.zeros(q.shape)
    i = np.clip(np.searchsorted(x, q, side="right") - 1, 0, len(x) - 2)
    span = x[i + 1] - x[i]
    f = np.where(span > 0, (q - x[i]) / np.where(span > 0, span, 1.0), 0.0)
    return i, np.clip(f, 0.0, 1.0)


def parse_ies(text: str) -> IESProfile:
    """Parse the text of an LM-63 (1986, 1991, 1995, 2002) file."""
    lines = text.replace("\r", "\n").split("\n")
    notes: list[str] = []
    k = next((i for i, ln in enumerate(lines) if ln.strip().upper().startswith("TILT")), None)
    if k is None:
        raise IESError("no TILT= line")
    tilt = lines[k].split("=", 1)[1].strip().upper() if "=" in lines[k] else "NONE"
    try:
        nums = [float(t) for t in " ".join(lines[k + 1:]).replace(",", " ").split()]
    except ValueError as exc:
        raise IESError(f"non-numeric data after TILT ({exc})") from None
    if not np.isfinite(nums).all():
        raise IESError("a number after TILT is not finite")
    pos = 0
    if tilt == "INCLUDE":
        if len(nums) < 2:
            raise IESError("truncated TILT=INCLUDE data")
        n_tilt = int(nums[1])
        pos = 2 + 2 * n_tilt
        notes.append("TILT=INCLUDE data is ignored (lamp tilt not applied)")
    elif tilt != "NONE":
        notes.append(f"TILT={tilt} (a separate tilt file) is ignored")
    head = nums[pos:pos + 13]
    if len(head) < 13:
        raise IESError("truncated header")
    n_lamps, lm_lamp, mult, nv, nh, ptype = head[0], head[1], head[2], int(head[3]), int(head[4]), int(head[5])
    ballast = head[10]
    pos += 13
    if nv < 1 or nh < 1:
        raise IESError(f"bad angle counts {nv} x {nh}")
    need = nv + nh + nv * nh
    body = nums[pos:pos + need]
    if len(body) < need:
        raise IESError(f"truncated candela data ({len(body)} of {need} values)")
    v = np.asarray(body[:nv])
    h = np.asarray(body[nv:nv + nh])
    c = np.asarray(body[nv + nh:], dtype=np.float64).reshape(nh, nv) * mult * (ballast if ballast > 0 else 1.0)
    if ptype != 1:
        notes.append(f"photometric type {ptype} (not C) is read as type C")
    if np.any(np.diff(v) < 0) or np.any(np.diff(h) < 0):
        raise IESError("angles are not increasing")
    return IESProfile(v, h, c, float(n_lamps * lm_lamp), notes)
