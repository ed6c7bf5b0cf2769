"""Cameras: RenderView + SettingsCamera projections, Domemaster3D lens shaders, thin-lens depth of field
and the physical camera's exposure.

Camera space is V-Ray's: -Z is the view direction, +Y up, +X right; image y runs down.

What is rendered, and what is approximated (each approximation warns, naming the plugin):

- SettingsCamera ``type`` 0 (standard) and 8 (pinhole): pinhole with RenderView's horizontal fov (or
  SettingsCamera's own ``fov`` when it is set and not -1), orthographic when RenderView asks for it.
- ``type`` 9, spherical panorama: equirectangular, the horizontal angle is the fov, the vertical angle
  SettingsCamera ``height`` in degrees (capped at 180). ``type`` 1 (spherical): the same mapping with
  square angular pixels (vertical angle = fov * height / width) -- an approximation of V-Ray's
  spherical camera. ``type`` 10, cube 6x1: six 90-degree square faces side by side in the order
  +X, -X, +Y, -Y, +Z, -Z of camera space, each seen from inside (not mirrored); the side faces keep
  camera +Y up, the +Y face has camera +Z up and the -Y face camera -Z up. V-Ray's face order is not
  documented in the reference: this layout is an assumption (warned). Other types: pinhole (warned).
- DomemasterStereo / LatLongStereo (the open-source Domemaster3D lens shaders by Andrew Hazelden and
  Roberto Ziche): their published V-Ray formulas -- angular fisheye of ``fov_angle`` in the inscribed
  circle (no ray outside it: every layer is black there; the edge is anti-aliased by the samples inside), and
  latitude-longitude with ``fov_horiz_angle`` / ``fov_vert_angle``, ``zenith_mode``, ``zenith_fov``,
  flips, neck offset and the stereo eyes (``camera`` 1/2: half the separation along the head's right
  axis, rotated with the head and toed in to ``parallax_distance``; LatLong's pole fade
  ``poles_corr`` 45..85 degrees by default). The map inputs (``separation_map``, ``head_turn_map``,
  ``head_tilt_map``) are fixed at 1, 1, 0.5 exactly as the published V-Ray port does; other values warn.
- Depth of field: a thin lens focused on the plane at the focus distance (pinhole projection only),
  sampled with the concentric disk map or uniformly over a regular polygon (bokeh blades). CameraPhysical:
  lens diameter = focal_length / f_number in millimetres, converted to scene units with
  SettingsUnitsInfo ``meters_scale``; focus = ``focus_distance`` if ``specify_focus`` else
  ``target_distance``. SettingsCameraDof: ``aperture`` taken as the lens diameter in scene units
  (an assumption: V-Ray's documentation only says "size"), ``focal_dist``, ``sides_num``/``rotation``.
  Angle units are assumptions (warned when non-zero): SettingsCameraDof ``rotation`` in degrees,
  CameraPhysical ``blades_rotation`` in radians. ``center_bias``, ``anisotropy``, bitmap apertures:
  warned, not rendered.
- CameraPhysical exposure: V-Ray's own calibration constant is not published; the standard
  saturation-based photographic relation (ISO 12232, q = 0.65: L_sat = 78 / (q S) * N^2 / t) is used.
  That relation takes luminance in cd/m^2, while the film holds V-Ray image units, in which a radiance
  of 1 is 683 cd/m^2 (``sky.LUMENS_PER_UNIT``, the unit the SunLight and TexSky are calibrated in), so
  the image is multiplied by 683 * t * ISO / (120 * f_number^2) (EV mode: 683 / (1.2 * 2^EV)): at
  f/8, 1/300 s, ISO 100 that is x0.0296, the same order as the sun's intensity_multiplier of
  0.01-0.03 that V-Ray recommends when no physical camera exposes a sunlit scene. Then by the
  white balance gain (1 / white_balance, normalised to keep Rec.709 luminance: only the hue counts) and
  by natural vignetting cos^4(theta), blended by ``vignetting``. Warned as an approximation.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from .bsdf import cos_sin_2pi, norm3
from ..vray.params import PluginView
from .codes import APPROXIMATED, BAD_VALUE, INCOMPLETE_SCENE, UNSUPPORTED_PARAMETER, UNSUPPORTED_PLUGIN, Warnings
from .sky import LUMENS_PER_UNIT

LENS_SHADERS = ("DomemasterStereo", "LatLongStereo")
PROJECTIONS = ("pinhole", "spherical", "cube", "domemaster", "latlong")
REC709 = np.array([0.2126, 0.7152, 0.0722])
CUBE_FACES = np.array([  # forward, right, up (camera space), faces left to right
    [[1, 0, 0], [0, 0, 1], [0, 1, 0]],
    [[-1, 0, 0], [0, 0, -1], [0, 1, 0]],
    [[0, 1, 0], [1, 0, 0], [0, 0, 1]],
    [[0, -1, 0], [1, 0, 0], [0, 0, -1]],
    [[0, 0, 1], [-1, 0, 0], [0, 1, 0]],
    [[0, 0, -1], [1, 0, 0], [0, 1, 0]],
], dtype=np.float64)
SATURATION_K = 78.0 / 0.65   # ISO 12232 saturation-based speed: 120 (cd s / m^2)
CD_PER_IMAGE_UNIT = LUMENS_PER_UNIT   # luminance (cd/m^2) of an image-unit radiance of 1 (sky.py)


@dataclass
class Lens:
    """A thin lens in the camera's x-y plane, focused on the plane z = -focus (camera space)."""
    radius: float               # scene units
    focus: float                # scene units along the view axis
    blades: int = 0             # 0: round aperture, else a regular polygon with this many sides
    rotation: float = 0.0       # polygon rotation, radians


@dataclass
class Camera:
    origin: np.ndarray      # (3,) float64, world (rebased by the compiler)
    axes: np.ndarray        # (3, 3) float64, orthonormal columns: right, up, back (+Z; view is -Z)
    fov: float              # horizontal field of view, radians
    orthographic: bool
    ortho_width: float
    width: int
    height: int
    projection: str = "pinhole"     # one of PROJECTIONS
    vfov: float = np.pi             # vertical angle of the spherical projection, radians
    lens: Lens | None = None        # thin-lens depth of field (pinhole only)
    shader: dict[str, float] = field(default_factory=dict)  # Domemaster3D parameters (numbers)
    vignetting: float = 0.0         # cos^4 falloff amount applied by pixel_weight()
    clip: tuple[float, float] | None = None   # RenderView clipping planes (near, far) along the view axis

    def generate(self, px: np.ndarray, py: np.ndarray, jitter: np.ndarray,
                 lens: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """World rays through pixel (px, py) + jitter in [0, 1)^2 (a 1-pixel box filter); y runs down.
        ``lens`` (N, 2) in [0, 1)^2 places each ray on the thin lens (ignored without depth of field)."""
        xs = np.asarray(px, np.float64) + jitter[:, 0]
        ys = np.asarray(py, np.float64) + jitter[:, 1]
        o_l, d_l = self.local_rays(xs, ys, lens)
        o = self.origin + o_l @ self.axes.T
        d = d_l @ self.axes.T
        d /= norm3(d)[:, None]
        return o, np.ascontiguousarray(d)

    def local_rays(self, xs: np.ndarray, ys: np.ndarray,
                   lens: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Camera-space origins and (unnormalised) directions at continuous image positions (pixels)."""
        n = xs.shape[0]
        w, h = self.width, self.height
        if self.projection == "domemaster":
            return domemaster_rays(xs, ys, w, h, self.shader)
        if self.projection == "latlong":
            return latlong_rays(xs, ys, w, h, self.shader)
        zero = np.zeros((n, 3))
        if self.projection == "spherical":
            return zero, equirect_dirs(xs, ys, w, h, self.fov, self.vfov)
        if self.projection == "cube":
            return zero, cube_dirs(xs, ys, w, h)
        sx = 2.0 * xs / w - 1.0
        sy = 1.0 - 2.0 * ys / h
        aspect = h / w
        if self.orthographic:
            half = 0.5 * self.ortho_width
            o = np.stack([sx * half, sy * half * aspect, np.zeros(n)], axis=1)
            return o, np.broadcast_to(np.array([0.0, 0.0, -1.0]), (n, 3)).copy()
        t = np.tan(0.5 * self.fov)
        d = np.stack([sx * t, sy * t * aspect, -np.ones(n)], axis=1)
        if self.lens is None or lens is None or self.lens.radius <= 0:
            return zero, d
        return thin_lens(d, lens, self.lens)

    def pixel_weight(self) -> np.ndarray:
        """(H, W) film multiplier: the physical camera's vignetting; ones for everything else.
        (The Domemaster circle is not a weight: no ray is traced outside it, see :meth:`inside`.)"""
        wgt = np.ones((self.height, self.width))
        if self.vignetting > 0 and self.projection == "pinhole" and not self.orthographic:
            yy, xx = np.mgrid[0:self.height, 0:self.width] + 0.5
            _, d = self.local_rays(xx.reshape(-1), yy.reshape(-1))
            cos = (-d[:, 2] / np.linalg.norm(d, axis=1)).reshape(self.height, self.width)
            wgt = wgt * (1.0 - self.vignetting * (1.0 - cos ** 4))
        return wgt

    def coverage(self) -> np.ndarray:
        """(H, W) fraction of each pixel that has rays: inside the Domemaster circle (from 4 x 4
        points per pixel); ones for every other projection."""
        if self.projection == "domemaster":
            return dome_coverage(self.width, self.height)
        return np.ones((self.height, self.width))

    def inside(self, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
        """Whether image positions (pixels) have a camera ray: False outside the Domemaster circle."""
        if self.projection != "domemaster":
            return np.ones(np.shape(xs), bool)
        r, _, _ = dome_polar(np.asarray(xs, np.float64), np.asarray(ys, np.float64), self.width, self.height)
        return r < 1.0

    def clip_distances(self, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(near, far) distances along world rays ``d`` of the clipping planes, which lie across the
        view axis at ``clip`` (for pinhole and orthographic cameras; along the ray otherwise)."""
        near, far = self.clip if self.clip is not None else (0.0, np.inf)
        if self.projection == "pinhole" and self.lens is None:
            cos = np.maximum(d @ -self.axes[:, 2], 1e-9)
        else:
            cos = np.ones(len(d))
        return near / cos, far / cos

    def moved(self, offset: np.ndarray) -> "Camera":
        """The same camera with its origin shifted by ``offset`` (the compiler's re-centring)."""
        return replace(self, origin=np.asarray(self.origin, np.float64) + offset)


# ----------------------------------------------------------------------------------------- projections

def equirect_dirs(xs: np.ndarray, ys: np.ndarray, w: int, h: int, hfov: float, vfov: float) -> np.ndarray:
    """Equirectangular: longitude linear in x over ``hfov``, latitude linear in y over ``vfov``."""
    lon = (2.0 * xs / w - 1.0) * 0.5 * hfov
    lat = (1.0 - 2.0 * ys / h) * 0.5 * vfov
    (c, s_lat), (c_lon, s_lon) = _cos_sin(lat), _cos_sin(lon)
    return np.stack([s_lon * c, s_lat, -c_lon * c], axis=1)


def cube_dirs(xs: np.ndarray, ys: np.ndarray, w: int, h: int) -> np.ndarray:
    """Cube 6x1: face k covers x in [k w/6, (k+1) w/6); each face is a 90-degree pinhole view."""
    fw = w / 6.0
    k = np.clip(np.floor(xs / fw).astype(np.int64), 0, 5)
    s = 2.0 * (xs - k * fw) / fw - 1.0
    t = 1.0 - 2.0 * ys / h
    f = CUBE_FACES[k]
    return f[:, 0] + s[:, None] * f[:, 1] + t[:, None] * f[:, 2]


def dome_polar(xs: np.ndarray, ys: np.ndarray, w: int, h: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Domemaster image position -> (r, sin phi, cos phi): r = 1 on the inscribed circle (ellipse for a
    non-square image), phi measured from image-down towards image-right as in the published shader."""
    ry = (xs - 0.5 * w) / (0.5 * w)
    rx = (ys - 0.5 * h) / (0.5 * h)
    r = np.hypot(rx, ry)
    safe = np.where(r > 1e-5, r, 1.0)
    sin_p = np.where(r > 1e-5, ry / safe, 0.0)
    cos_p = np.where(r > 1e-5, rx / safe, 1.0)
    return r, sin_p, cos_p


def dome_coverage(w: int, h: int, sub: int = 4) -> np.ndarray:
    """(H, W) fraction of each pixel inside the domemaster circle, from sub x sub samples per pixel."""
    o = (np.arange(sub) + 0.5) / sub
    ys = (np.arange(h)[:, None] + o[None, :]).reshape(-1)
    xs = (np.arange(w)[:, None] + o[None, :]).reshape(-1)
    inside_y = ((ys - 0.5 * h) / (0.5 * h)) ** 2
    inside_x = ((xs - 0.5 * w) / (0.5 * w)) ** 2
    inside = (inside_y[:, None] + inside_x[None, :]) < 1.0
    return inside.reshape(h, sub, w, sub).mean(axis=(1, 3))


def _cos_sin(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(cos a, sin a) of angles in radians through ``bsdf.cos_sin_2pi`` (one vectorised tan
    instead of NumPy's scalar-loop cos and sin; within a few 1e-16)."""
    return cos_sin_2pi(np.asarray(a, np.float64) * (0.5 / np.pi))


def _rotate(a: np.ndarray, b: np.ndarray, cos: np.ndarray, sin: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotate the pair (a, b) by the angle with the given cosine and sine: (a cos - b sin, b cos + a sin)."""
    return a * cos - b * sin, b * cos + a * sin


def domemaster_rays(xs: np.ndarray, ys: np.ndarray, w: int, h: int,
                    p: dict[str, float]) -> tuple[np.ndarray, np.ndarray]:
    """DomemasterStereo: angular fisheye, theta = r * fov_angle / 2; outside the circle (r >= 1) the
    direction of the circle's edge is returned (the tracer traces no ray there: Camera.inside)."""
    r, sin_p, cos_p = dome_polar(xs, ys, w, h)
    r = np.minimum(r, 1.0 - 1e-9)
    theta = r * np.radians(p.get("fov_angle", 180.0)) / 2.0
    cos_t, sin_t = _cos_sin(theta)
    target = np.stack([sin_p * sin_t, -cos_p * sin_t, -cos_t], axis=1)
    n = xs.shape[0]
    cam = int(p.get("camera", 0))
    org = np.zeros((n, 3))
    ray = target
    if cam in (1, 2):
        ox = (-1.0 if cam == 1 else 1.0) * p.get("separation", 6.5) / 2.0
        oxa = np.full(n, ox)
        zeros = np.zeros(n)
        if int(p.get("tilt_compensation", 0)):
            tilt = np.radians(p.get("forward_tilt", 0.0))
            ty, _ = _rotate(target[:, 1], target[:, 2], np.cos(-tilt), np.sin(-tilt))
            rot = np.arctan2(target[:, 0], -ty)
            if int(p.get("vertical_mode", 0)):
                rot = rot * np.abs(sin_p)
            x, y = _rotate(oxa, zeros, *_cos_sin(rot))
            y, z = _rotate(y, zeros, np.cos(tilt), np.sin(tilt))
        elif int(p.get("vertical_mode", 0)):
            rot = np.arctan2(target[:, 0], -target[:, 2]) * np.abs(sin_p)
            x, z = _rotate(oxa, zeros, *_cos_sin(rot))
            y = zeros
        else:
            x, y = _rotate(oxa, zeros, cos_p, sin_p)  # head rotation = phi
            z = zeros
        org = np.stack([x, y, z], axis=1) + target * p.get("neck_offset", 0.0)
        ray = target * p.get("parallax_distance", 360.0) - org
    return _flip(org, ray, p, y_axis=1)


def latlong_rays(xs: np.ndarray, ys: np.ndarray, w: int, h: int,
                 p: dict[str, float]) -> tuple[np.ndarray, np.ndarray]:
    """LatLongStereo: phi = rx * fov_horiz / 2, theta from ry and fov_vert (zenith_mode puts the pole
    on the camera's -Z axis, zenith_fov makes a hemi-equirectangular image)."""
    rx = 2.0 * xs / w - 1.0
    ry = 1.0 - 2.0 * ys / h
    hf = np.radians(p.get("fov_horiz_angle", 360.0))
    vf = np.radians(p.get("fov_vert_angle", 180.0))
    zen = bool(int(p.get("zenith_mode", 0)))
    flip_y = bool(int(p.get("flip_y", 0)))
    phi = rx * hf / 2.0
    if int(p.get("zenith_fov", 0)):
        if zen:
            theta = -(ry - 1.0) * vf / 2.0 + ((np.pi - vf) if flip_y else 0.0)
        else:
            theta = np.pi / 2 + (ry - 1.0) * vf / 2.0 - ((np.pi - vf) if flip_y else 0.0)
    else:
        theta = np.pi / 2 - ry * vf / 2.0 if zen else ry * vf / 2.0
    (cp, sp), (ct, st) = _cos_sin(phi), _cos_sin(theta)
    if zen:
        target = np.stack([sp * st, -cp * st, -ct], axis=1)
    else:
        target = np.stack([sp * ct, st, -cp * ct], axis=1)
    n = xs.shape[0]
    cam = int(p.get("camera", 0))
    org = np.zeros((n, 3))
    ray = target
    if cam in (1, 2):
        mult = np.ones(n)
        if int(p.get("poles_corr", 1)):
            start = np.radians(p.get("poles_corr_start", 45.0))
            end = max(np.radians(p.get("poles_corr_end", 85.0)), start)
            tt = np.abs(np.pi / 2 - theta) if zen else np.abs(theta)
            fade = np.clip((tt - start) / max(end - start, 1e-12), 0.0, 1.0)
            mult = np.where(tt > start, np.where(tt < end, (np.cos(fade * np.pi) + 1.0) / 2.0, 0.0), 1.0)
        ox = (-1.0 if cam == 1 else 1.0) * p.get("separation", 6.5) * mult / 2.0
        zeros = np.zeros(n)
        if zen:
            x, y = _rotate(ox, zeros, cp, sp)
            org = np.stack([x, y, zeros], axis=1)
        else:
            x, z = _rotate(ox, zeros, cp, sp)
            org = np.stack([x, zeros, z], axis=1)
        org = org + target * p.get("neck_offset", 0.0)
        ray = target * p.get("parallax_distance", 360.0) - org
    return _flip(org, ray, p, y_axis=2 if zen else 1)


def _flip(org: np.ndarray, ray: np.ndarray, p: dict[str, float], y_axis: int) -> tuple[np.ndarray, np.ndarray]:
    """flip_x negates x of origin and direction; flip_y negates the shader's vertical axis."""
    sign = np.ones(3)
    if int(p.get("flip_x", 0)):
        sign[0] = -1.0
    if int(p.get("flip_y", 0)):
        sign[y_axis] = -1.0
    return org * sign, ray * sign


# ------------------------------------------------------------------------------------------ thin lens

def concentric_disk(u: np.ndarray) -> np.ndarray:
    """Shirley-Chiu concentric map of [0, 1)^2 onto the unit disk (area-preserving)."""
    a = 2.0 * u[:, 0] - 1.0
    b = 2.0 * u[:, 1] - 1.0
    first = np.abs(a) > np.abs(b)
    r = np.where(first, a, b)
    with np.errstate(divide="ignore", invalid="ignore"):
        phi = np.where(first, (np.pi / 4) * b / np.where(a != 0, a, 1.0),
                       np.pi / 2 - (np.pi / 4) * a / np.where(b != 0, b, 1.0))
    phi = np.where((a == 0) & (b == 0), 0.0, phi)
    return np.stack([r * np.cos(phi), r * np.sin(phi)], axis=1)


def polygon_sample(u: np.ndarray, sides: int, rotation: float) -> np.ndarray:
    """Uniform points in the regular polygon with ``sides`` vertices on the unit circle: a triangle
    fan picked by the first number, uniform in the triangle with the square-root map."""
    k = np.minimum(np.floor(u[:, 0] * sides), sides - 1)
    u0 = u[:, 0] * sides - k
    a0 = rotation + 2 * np.pi * k / sides
    a1 = a0 + 2 * np.pi / sides
    s = np.sqrt(u0)
    v = u[:, 1]
    x = s * ((1 - v) * np.cos(a0) + v * np.cos(a1))
    y = s * ((1 - v) * np.sin(a0) + v * np.sin(a1))
    return np.stack([x, y], axis=1)


def thin_lens(d: np.ndarray, u: np.ndarray, lens: Lens) -> tuple[np.ndarray, np.ndarray]:
    """Camera-space rays from lens points toward the focus-plane point of the pinhole direction ``d``
    (z = -1 scaled): every lens sample of one image position meets at depth ``lens.focus``."""
    pts = polygon_sample(u, lens.blades, lens.rotation) if lens.blades >= 3 else concentric_disk(u)
    lp = np.zeros((len(d), 3))
    lp[:, :2] = pts * lens.radius
    focus_pt = d * (lens.focus / -d[:, 2:3])
    return lp, focus_pt - lp


def circle_of_confusion(lens: Lens, depth: float) -> float:
    """Radius (scene units, measured at ``depth`` along the view axis) of the spread of the rays of one
    image position: R |depth - focus| / focus."""
    return lens.radius * abs(depth - lens.focus) / lens.focus


# ------------------------------------------------------------------------------------------- exposure

def physical_exposure(f_number: float, shutter_time: float, iso: float) -> float:
    """Multiplier of a photographic exposure for luminance in cd/m^2: t * S / (K N^2) with
    K = 78 / 0.65 = 120 (the saturation-based ISO speed: 1 / (1.2 * 2^EV100), EV100 =
    log2(N^2 / t * 100 / S)). The film's multiplier is this times CD_PER_IMAGE_UNIT."""
    return shutter_time * iso / (SATURATION_K * f_number * f_number)


def ev_exposure(ev100: float) -> float:
    """The multiplier for an exposure value at ISO 100 on the same scale as physical_exposure()."""
    return 1.0 / (1.2 * 2.0 ** ev100)


def white_balance_gain(wb: np.ndarray) -> np.ndarray:
    """Gain that maps the colour ``wb`` to grey of the same Rec.709 luminance (only the hue counts)."""
    wb = np.maximum(np.asarray(wb, np.float64), 1e-6)
    return float(REC709 @ wb) / wb


# ------------------------------------------------------------------------------------- scene reading

@dataclass
class CameraSetup:
    camera: Camera              # origin in world space (not yet re-centred)
    matrix: np.ndarray          # (4, 4) RenderView camera-to-world
    exposure: np.ndarray        # (3,) film multiplier (exposure x white balance)


def _active(scene: Any, kind: str, time: float | None) -> Any:
    """The first plugin of a settings type that affects rendering (dont_affect_settings off at
    ``time``)."""
    for p in scene.of_type(kind):
        if not PluginView(p, time).flag("dont_affect_settings", 0):
            return p
    return None


DOME_DEFAULTS = {"camera": 0, "fov_angle": 180.0, "parallax_distance": 360.0, "separation": 6.5,
                 "forward_tilt": 0.0, "tilt_compensation": 0, "vertical_mode": 0, "separation_map": 1.0,
                 "head_turn_map": 1.0, "head_tilt_map": 0.5, "flip_x": 0, "flip_y": 0, "neck_offset": 0.0}
LATLONG_DEFAULTS = {"camera": 0, "fov_vert_angle": 180.0, "fov_horiz_angle": 360.0, "parallax_distance": 360.0,
                    "separation": 6.5, "zenith_mode": 0, "separation_map": 1.0, "head_tilt_map": 0.5,
                    "flip_x": 0, "flip_y": 0, "poles_corr": 1, "poles_corr_start": 45.0,
                    "poles_corr_end": 85.0, "neck_offset": 0.0, "zenith_fov": 0}
MAP_DEFAULTS = {"separation_map": 1.0, "head_turn_map": 1.0, "head_tilt_map": 0.5}


def _lens_shader(scene: Any, w: Warnings) -> tuple[str, dict[str, float]] | None:
    shaders = scene.of_type(*LENS_SHADERS)
    if not shaders:
        return None
    p = shaders[0]
    if len(shaders) > 1:
        w.add(INCOMPLETE_SCENE, p, f"{p.type} {p.name}: {len(shaders)} lens shaders; using the first")
    dome = p.type == "DomemasterStereo"
    v = w.view(p)
    params = {k: v.number(k, fb) for k, fb in (DOME_DEFAULTS if dome else LATLONG_DEFAULTS).items()}
    for k, fb in MAP_DEFAULTS.items():
        if k in params and abs(params[k] - fb) > 1e-9:
            w.add(UNSUPPORTED_PARAMETER, p, f"{p.type} {p.name}: '{k}' is not modelled; fixed at {fb} as in the "
                  "published V-Ray shader", k)
    for k in p.names():
        if k not in params:
            w.add(UNSUPPORTED_PARAMETER, p, f"{p.type} {p.name}: parameter '{k}' is not modelled", k)
    return ("domemaster" if dome else "latlong"), params


def _view_fov(rv: PluginView | None, sc: PluginView | None, w: Warnings) -> float:
    fov = rv.number("fov", 0.7853982) if rv is not None else 0.7853982
    if sc is not None and "fov" in sc:
        f2 = sc.number("fov", -1.0)
        if f2 >= 0:
            if abs(f2 - fov) > 1e-6:
                w.add(APPROXIMATED, sc.plugin, f"SettingsCamera {sc.plugin.name}: fov {f2:.6g} differs from "
                      f"RenderView's {fov:.6g}; using SettingsCamera's", "fov")
            fov = f2
    return fov


def _dof(scene: Any, pc: PluginView | None, w: Warnings, proj: str, ortho: bool) -> Lens | None:
    dof_p = _active(scene, "SettingsCameraDof", w.time)
    dof = w.view(dof_p) if dof_p is not None else None
    dof_on = dof is not None and dof.flag("on", 0)
    pc_on = pc is not None and pc.flag("use_dof", 0)
    if not (dof_on or pc_on):
        return None
    if proj != "pinhole" or ortho:
        src = (pc if pc_on else dof).plugin   # type: ignore[union-attr]
        w.add(APPROXIMATED, src, f"{src.type} {src.name}: depth of field is rendered for the pinhole camera only; "
              f"this {proj if not ortho else 'orthographic'} view is rendered sharp")
        return None
    if pc_on:
        assert pc is not None
        name = pc.plugin.name
        if dof_on:
            w.add(INCOMPLETE_SCENE, dof_p, f"SettingsCameraDof {dof_p.name}: conflicts with CameraPhysical {name} "
                  "use_dof; using the physical camera's")
        units = _active(scene, "SettingsUnitsInfo", w.time)
        ms = w.view(units).number("meters_scale", 1.0) if units is not None else 1.0
        fl = pc.number("focal_length", 40.0)
        fn = max(pc.number("f_number", 8.0), 1e-3)
        radius = 0.5 * fl / fn / 1000.0 / max(ms, 1e-300)
        focus = pc.number("focus_distance" if pc.flag("specify_focus", 0) else "target_distance", 200.0)
        blades = pc.integer("blades_num", 5) if pc.flag("blades_enable", 0) else 0
        rot = pc.number("blades_rotation", 0.0)
        if blades and rot != 0:
            w.add(APPROXIMATED, pc.plugin, f"CameraPhysical {name}: blades_rotation taken in radians (an assumption)",
                  "blades_rotation")
        for k, fb in (("center_bias", 0.0), ("anisotropy", 0.0), ("optical_vignetting", 0.0),
                      ("bmpaperture_enable", 0)):
            if abs(pc.number(k, fb) - fb) > 1e-9:
                w.add(UNSUPPORTED_PARAMETER, pc.plugin, f"CameraPhysical {name}: '{k}' is not rendered (plain thin "
                      "lens)", k)
        w.add(APPROXIMATED, pc.plugin, f"CameraPhysical {name}: depth of field as a thin lens of diameter "
              f"focal_length / f_number = {2 * radius:.4g} scene units (meters_scale {ms:g}), focused at {focus:g}")
    else:
        assert dof is not None
        name = dof.plugin.name
        radius = 0.5 * dof.number("aperture", 5.0)
        focus = dof.number("focal_dist", 200.0)
        blades = dof.integer("sides_num", 5) if dof.flag("sides_on", 0) else 0
        rot = np.radians(dof.number("rotation", 0.0))
        if blades and rot != 0:
            w.add(APPROXIMATED, dof_p, f"SettingsCameraDof {name}: rotation taken in degrees (an assumption)",
                  "rotation")
        for k in ("center_bias", "anisotropy"):
            if abs(dof.number(k, 0.0)) > 1e-9:
                w.add(UNSUPPORTED_PARAMETER, dof_p, f"SettingsCameraDof {name}: '{k}' is not rendered (plain thin "
                      "lens)", k)
        w.add(APPROXIMATED, dof_p, f"SettingsCameraDof {name}: 'aperture' taken as the lens diameter in scene units "
              "(V-Ray's documentation only says 'size')", "aperture")
    if focus <= 0 or radius <= 0:
        return None
    return Lens(radius=radius, focus=focus, blades=blades, rotation=rot)


def _exposure(scene: Any, pc: PluginView, w: Warnings) -> tuple[np.ndarray, float]:
    """(3,) multiplier of the film (image units) and vignetting amount of the physical camera's
    exposure: the photographic relation for cd/m^2 times CD_PER_IMAGE_UNIT."""
    name = pc.plugin.name
    mode = pc.integer("exposure", 1)
    if mode == 0:
        return np.ones(3), 0.0
    if mode == 2:
        k = ev_exposure(pc.number("exposure_value", 0.0))
    else:
        kind = pc.integer("type", 0)
        units = _active(scene, "SettingsUnitsInfo", w.time)
        frame = w.view(units).number("seconds_scale", 1.0) if units is not None else 1.0
        if kind == 1:
            t = pc.number("shutter_angle", 180.0) / 360.0 * frame
        elif kind == 2:
            t = max(frame - pc.number("latency", 0.0), 0.0)
            w.add(APPROXIMATED, pc.plugin, f"CameraPhysical {name}: video camera exposure time taken as the frame "
                  "time minus latency", "latency")
        else:
            t = 1.0 / max(pc.number("shutter_speed", 300.0), 1e-12)
        k = physical_exposure(max(pc.number("f_number", 8.0), 1e-3), t, pc.number("ISO", 200.0))
    k *= CD_PER_IMAGE_UNIT
    w.add(APPROXIMATED, pc.plugin, f"CameraPhysical {name}: exposure x{k:.4g} from the standard photographic "
          f"relation t*ISO/(120*N^2) for cd/m^2 times {CD_PER_IMAGE_UNIT:g} cd/m^2 per image unit (V-Ray's own "
          "constant is not published), white balance as a hue-only gain, vignetting as cos^4")
    gain = white_balance_gain(pc.color("white_balance", (1.0, 1.0, 1.0)))
    return k * gain, max(pc.number("vignetting", 1.0), 0.0)


def _image_size(scene: Any, w: Warnings, width: int | None, height: int | None) -> tuple[int, int]:
    so_all = scene.of_type("SettingsOutput")
    so = w.view(so_all[0]) if so_all else None
    iw = int(width or (so.integer("img_width", 640) if so else 640))
    ih = int(height or (so.integer("img_height", 480) if so else 480))
    if width and not height and so:
        ih = max(1, round(width * so.number("img_height", 480) / so.number("img_width", 640)))
    if iw <= 0 or ih <= 0:
        raise ValueError(f"bad image size {iw}x{ih}")
    return iw, ih


def camera_from_scene(scene: Any, rv_plugin: Any, w: Warnings, *, width: int | None = None,
                      height: int | None = None) -> CameraSetup:
    """The camera of a scene: RenderView ``rv_plugin`` (None: the default camera), SettingsCamera, a
    Domemaster3D lens shader, CameraPhysical / SettingsCameraDof; image size from SettingsOutput."""
    rv = w.view(rv_plugin) if rv_plugin is not None else None
    cm = rv.transform() if rv is not None else np.eye(4)
    ortho = rv.flag("orthographic", 0) if rv is not None else False
    ow = rv.number("orthographicWidth", 1.0) if rv is not None else 1.0
    iw, ih = _image_size(scene, w, width, height)
    clip = None
    if rv is not None:
        if abs(rv.number("zoom", 1.0) - 1.0) > 1e-9:
            w.add(UNSUPPORTED_PARAMETER, rv_plugin, f"RenderView {rv_plugin.name}: zoom is not rendered", "zoom")
        if rv.flag("clipping", 0):
            clip = (max(rv.number("clipping_near", 0.0), 0.0), rv.number("clipping_far", 1e30))
        if rv.flag("stereo_on", 0):
            w.add(UNSUPPORTED_PARAMETER, rv_plugin, f"RenderView {rv_plugin.name}: stereo rendering is not supported; "
                  "one centred view is rendered", "stereo_on")
    for p in scene.of_type("VRayStereoscopicSettings"):
        w.add(UNSUPPORTED_PLUGIN, p, f"VRayStereoscopicSettings {p.name}: stereo rendering is not supported; one "
              "centred view is rendered")
    sc_p, pc_p = _active(scene, "SettingsCamera", w.time), _active(scene, "CameraPhysical", w.time)
    sc = w.view(sc_p) if sc_p is not None else None
    pc = w.view(pc_p) if pc_p is not None else None
    fov = _view_fov(rv, sc, w)
    proj, vfov, shader = "pinhole", np.pi, {}
    kind = sc.integer("type", 0) if sc is not None else 0
    if sc is not None and sc.flag("override_resolution", 0):
        w.add(UNSUPPORTED_PARAMETER, sc_p, f"SettingsCamera {sc_p.name}: override_resolution is not applied",
              "override_resolution")
    ls = _lens_shader(scene, w)
    if ls is not None:
        proj, shader = ls
        ortho = False
        if kind != 0:
            w.add(APPROXIMATED, sc_p, f"SettingsCamera {sc_p.name}: type {kind} is replaced by the {proj} lens shader",
                  "type")
    elif kind == 9:
        assert sc is not None
        proj = "spherical"
        h_deg = sc.number("height", 400.0)
        if h_deg > 180.0:
            w.add(APPROXIMATED, sc_p, f"SettingsCamera {sc_p.name}: spherical panorama height {h_deg:g} degrees "
                  "capped at 180", "height")
        vfov = np.radians(min(h_deg, 180.0))
    elif kind == 1:
        proj = "spherical"
        vfov = fov * ih / iw
        w.add(APPROXIMATED, sc_p, f"SettingsCamera {sc_p.name}: type 1 (spherical) rendered as an equirectangular "
              "mapping with square angular pixels (an approximation)", "type")
    elif kind == 10:
        proj = "cube"
        w.add(APPROXIMATED, sc_p, f"SettingsCamera {sc_p.name}: cube 6x1 face order +X,-X,+Y,-Y,+Z,-Z (camera space, "
              "seen from inside) is an assumption; V-Ray's order is not documented in the reference", "type")
        if iw != 6 * ih:
            w.add(APPROXIMATED, sc_p, f"SettingsCamera {sc_p.name}: cube 6x1 image is {iw}x{ih}, not 6:1; faces are "
                  "stretched")
    elif kind not in (0, 8):
        w.add(APPROXIMATED, sc_p, f"SettingsCamera {sc_p.name}: type {kind} rendered as a pinhole camera", "type")
    if proj != "pinhole":
        ortho = False
    exposure, vign = np.ones(3), 0.0
    if pc is not None:
        name = pc_p.name
        if pc.flag("specify_fov", 0):
            fov = pc.number("fov", 1.5707964)
        else:
            fw, fl = pc.number("film_width", 36.0), pc.number("focal_length", 40.0)
            f_lens = 2.0 * np.arctan(fw / (2.0 * max(fl, 1e-9)))
            if proj == "pinhole" and abs(f_lens - fov) > 0.01 * fov:
                w.add(INCOMPLETE_SCENE, pc_p, f"CameraPhysical {name}: film_width/focal_length give fov {f_lens:.4g} "
                      f"but the view has {fov:.4g}; using the view's (specify_fov is off)", "specify_fov")
        zoom = pc.number("zoom_factor", 1.0)
        if proj == "pinhole" and zoom > 0 and abs(zoom - 1.0) > 1e-9:
            fov = 2.0 * np.arctan(np.tan(0.5 * fov) / zoom)
        for k in ("distortion", "lens_shift", "horizontal_shift", "horizontal_offset", "vertical_offset"):
            if abs(pc.number(k, 0.0)) > 1e-9:
                w.add(UNSUPPORTED_PARAMETER, pc_p, f"CameraPhysical {name}: '{k}' is not rendered", k)
        if pc.flag("use_moblur", 0):
            w.add(UNSUPPORTED_PARAMETER, pc_p, f"CameraPhysical {name}: camera motion blur is not rendered",
                  "use_moblur")
        exposure, vign = _exposure(scene, pc, w)
        if vign > 0 and (proj != "pinhole" or ortho):
            w.add(APPROXIMATED, pc_p, f"CameraPhysical {name}: vignetting is applied to the pinhole camera only",
                  "vignetting")
    src = pc_p if pc_p is not None and pc.flag("specify_fov", 0) else (sc_p if sc is not None and "fov" in sc
                                                                       and sc.number("fov", -1.0) >= 0 else rv_plugin)
    fov, vfov, ow = _checked_view(fov, vfov, ow, proj, ortho, src, kind, w)
    axes = camera_axes(cm[:3, :3])
    if not np.isfinite(axes).all() or abs(np.linalg.det(axes)) < 0.5:
        if rv_plugin is not None:
            w.add(BAD_VALUE, rv_plugin, f"RenderView {rv_plugin.name}: the transform's rotation is degenerate (its "
                  "axes are zero or parallel); using the identity rotation", "transform")
        axes = np.eye(3)
    lens = _dof(scene, pc, w, proj, ortho)
    cam = Camera(cm[:3, 3].copy(), axes, fov, ortho, ow, iw, ih, projection=proj,
                 vfov=vfov, lens=lens, shader=shader, vignetting=vign)
    if clip is not None:
        if proj != "pinhole" or cam.lens is not None:
            w.add(APPROXIMATED, rv_plugin, f"RenderView {rv_plugin.name}: clipping planes measured along each ray (not "
                  f"the view axis) for a {proj}{' thin-lens' if cam.lens is not None else ''} camera", "clipping")
        cam = replace(cam, clip=clip)
    return CameraSetup(cam, cm, np.asarray(exposure, np.float64))


DEFAULT_FOV = 0.7853982   # RenderView's default, 45 degrees


def _checked_view(fov: float, vfov: float, ow: float, proj: str, ortho: bool, src: Any, kind: int,
                  w: Warnings) -> tuple[float, float, float]:
    """The field of view (and orthographic width) a projection can render: a pinhole needs
    0 < fov < pi (tan(fov / 2) is infinite at pi), a spherical panorama 0 < fov <= 2 pi. Anything else
    is reported, naming the plugin it came from, and replaced by the default (45 degrees)."""
    who = f"{src.type} {src.name}" if src is not None else "the default camera"
    param = "fov" if src is not None else None
    if proj == "pinhole" and ortho:
        if not ow > 0:
            w.add(BAD_VALUE, src, f"{who}: orthographicWidth {ow:g} is not positive; using 1", "orthographicWidth")
            ow = 1.0
    elif proj == "pinhole":
        if not 1e-9 < fov < np.pi - 1e-6:
            w.add(BAD_VALUE, src, f"{who}: fov {fov:.6g} rad is not in (0, pi) for a pinhole camera (at pi the "
                  f"image plane is infinitely wide and the image black); using {DEFAULT_FOV} (45 degrees)", param)
            fov = DEFAULT_FOV
    elif proj == "spherical":
        if not 1e-9 < fov <= 2 * np.pi + 1e-9:
            w.add(BAD_VALUE, src, f"{who}: fov {fov:.6g} rad is not in (0, 2 pi] for a spherical panorama; using "
                  "2 pi", param)
            fov = 2 * np.pi
            if kind == 1:
                vfov = np.pi
        vfov = min(max(vfov, 1e-9), np.pi)
    return fov, vfov, ow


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
