"""Sun and sky: SunLight as a physically based directional light with a small disk, TexSky as radiance.

Units. V-Ray's sun and sky are radiometric "image units" in which one unit is 683 lm (the luminous
efficacy of 555 nm light), so a radiance of 1 is 683 cd/m^2 and an irradiance of 1 is 683 lx. A noon sun
(~100 000 lx) gives a horizontal white surface ~146 units: hence V-Ray's advice to lower
``intensity_multiplier`` (~0.01-0.03) when no physical camera exposes the image.

Sun (approximated, warned "colours approximated in RGB"): the extraterrestrial normal illuminance
E0 = 128 000 lx (the solar illuminance constant) is attenuated per RGB channel at one wavelength each
(650, 550, 450 nm) by Preetham et al. 1999's transmittances (Rayleigh, Angstrom aerosol from turbidity,
ozone with ``ozone`` in cm), with the Kasten relative air mass. Water vapour and mixed gases (infrared
absorbers) are ignored. The disk has the sun's angular radius 0.2666 deg times ``size_multiplier`` and a
uniform radiance E / solid angle.

Sky (``TexSky``): 0 Preetham et al. (Perez distribution of Y, x, y with the paper's zenith values;
xyY -> linear sRGB), 1 CIE clear, 2 CIE overcast (luminance-only, rendered white, scaled so that the
horizontal illuminance from the sky equals ``horiz_illum`` lx), 3 Hosek and 4/5 PRG rendered as
Preetham (warned). Below the horizon: a Lambertian ground of ``ground_albedo`` lit by sky + sun,
blended with the horizon colour over ``blend_angle`` degrees. The sun disk is not part of the sky texture
(the SunLight draws it). The sky is scaled by the ``intensity_multiplier`` of its SunLight when
``sun`` is set (the guide: all sky parameters come from the Sun unless ``sun_dir_only``), else by its own.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..parse import Scene
from ..vray.params import PluginView
from .bsdf import norm3
from .codes import APPROXIMATED, UNSUPPORTED_PARAMETER, Warnings

LUMENS_PER_UNIT = 683.0                      # V-Ray's photometric unit: 1 unit = 683 lm
SUN_E0_LX = 128_000.0                        # extraterrestrial solar normal illuminance (lx)
SUN_ANGULAR_RADIUS = np.radians(0.2666)      # mean solar semi-diameter
RGB_WAVELENGTH_UM = np.array([0.65, 0.55, 0.45])
OZONE_K = np.array([0.060, 0.090, 0.004])    # ozone absorption (1/cm) at those wavelengths (Chappuis band)
LUMA = np.array([0.2126, 0.7152, 0.0722])    # Rec.709 luminance
XYZ_TO_SRGB = np.array([[3.2404542, -1.5371385, -0.4985314],
                        [-0.9692660, 1.8760108, 0.0415560],
                        [0.0556434, -0.2040259, 1.0572252]])


@dataclass
class SunParams:
    to_sun: np.ndarray            # unit vector towards the sun (the transform's +Z; light travels along -Z)
    up: np.ndarray                # unit zenith
    turbidity: float = 3.0
    ozone: float = 0.35
    intensity_multiplier: float = 1.0
    size_multiplier: float = 1.0
    filter_color: np.ndarray | None = None
    color_mode: int = 0
    invisible: bool = False
    sky_model: int = 0
    horiz_illum: float = 25000.0
    ground_albedo: np.ndarray | None = None
    blend_angle: float = 5.7391706
    horizon_offset: float = 0.0

    @property
    def cos_zenith(self) -> float:
        return float(np.dot(self.to_sun, self.up))


def _unit(v: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v / n if n > 1e-12 else fallback


def air_mass(cos_zenith: np.ndarray | float) -> np.ndarray:
    """Kasten's relative optical air mass (as in Preetham et al.); inf below ~4 deg under the horizon."""
    c = np.clip(np.asarray(cos_zenith, np.float64), -1.0, 1.0)
    zen_deg = np.degrees(np.arccos(c))
    with np.errstate(invalid="ignore", divide="ignore"):
        den = c + 0.15 * np.power(np.maximum(93.885 - zen_deg, 1e-9), -1.253)
    return np.where((zen_deg < 93.885) & (den > 0), 1.0 / np.maximum(den, 1e-300), np.inf)


def sun_transmittance(cos_zenith: float, turbidity: float, ozone: float) -> np.ndarray:
    """RGB transmittance of the direct sun beam (Rayleigh, aerosol, ozone); 0 when the sun has set."""
    m = float(air_mass(cos_zenith))
    if not np.isfinite(m) or cos_zenith <= 0.0:
        return np.zeros(3)
    lam = RGB_WAVELENGTH_UM
    beta = max(0.04608 * turbidity - 0.04586, 0.0)
    tau_r = np.exp(-0.008735 * lam ** -4.08 * m)
    tau_a = np.exp(-beta * lam ** -1.3 * m)
    tau_o = np.exp(-OZONE_K * max(ozone, 0.0) * m)
    return tau_r * tau_a * tau_o


def sun_normal_irradiance(p: SunParams, *, with_multiplier: bool = True) -> np.ndarray:
    """RGB irradiance on a surface facing the sun, in V-Ray units (lx / 683), colour mode applied."""
    e = SUN_E0_LX / LUMENS_PER_UNIT * sun_transmittance(p.cos_zenith, p.turbidity, p.ozone)
    f = np.ones(3) if p.filter_color is None else np.asarray(p.filter_color, np.float64)
    if p.color_mode == 1:      # direct: the filter colour at the zenith sun's brightness, any elevation
        e0 = SUN_E0_LX / LUMENS_PER_UNIT * sun_transmittance(1.0, p.turbidity, p.ozone)
        e = f * float(LUMA @ e0)
    elif p.color_mode == 2:    # override: filter colour's hue at the elevation's brightness
        lf = float(LUMA @ f)
        e = f * (float(LUMA @ e) / lf if lf > 0 else 0.0)
    else:                      # filter
        e = e * f
    return e * (p.intensity_multiplier if with_multiplier else 1.0)


def sun_disk(p: SunParams) -> tuple[float, float]:
    """(angular radius, solid angle) of the sun disk."""
    r = float(np.clip(SUN_ANGULAR_RADIUS * max(p.size_multiplier, 1e-3), 1e-6, np.pi / 2))
    return r, 2.0 * np.pi * (1.0 - np.cos(r))


# -- sky models --------------------------------------------------------------------------------

def _perez(cos_t: np.ndarray, gamma: np.ndarray, c: tuple[float, float, float, float, float],
           cos_g: np.ndarray | None = None) -> np.ndarray:
    """Perez et al.'s sky distribution; ``cos_g`` = cos(gamma) when the caller has it."""
    a, b, cc, d, e = c
    cg = np.cos(gamma) if cos_g is None else cos_g
    return (1.0 + a * np.exp(b / np.maximum(cos_t, 1e-3))) * (1.0 + cc * np.exp(d * gamma) + e * cg * cg)


# Perez coefficients (A..E) of Y, x, y as linear functions of turbidity: (slope, intercept) pairs
_PEREZ_LIN = {
    "Y": ((0.1787, -1.4630), (-0.3554, 0.4275), (-0.0227, 5.3251), (0.1206, -2.5771), (-0.0670, 0.3703)),
    "x": ((-0.0193, -0.2592), (-0.0665, 0.0008), (-0.0004, 0.2125), (-0.0641, -0.8989), (-0.0033, 0.0452)),
    "y": ((-0.0167, -0.2608), (-0.0950, 0.0092), (-0.0079, 0.2102), (-0.0441, -1.6537), (-0.0109, 0.0529)),
}


def _preetham_coeffs(t: float) -> dict[str, tuple[float, float, float, float, float]]:
    return {k: tuple(a * t + b for a, b in v) for k, v in _PEREZ_LIN.items()}  # type: ignore[misc]


def _preetham_zenith(t: float, theta_s: float) -> tuple[float, float, float]:
    """Zenith luminance (cd/m^2) and chromaticity x, y (Preetham et al. 1999, appendix)."""
    chi = (4.0 / 9.0 - t / 120.0) * (np.pi - 2.0 * theta_s)
    yz = max(((4.0453 * t - 4.9710) * np.tan(chi) - 0.2155 * t + 2.4192) * 1000.0, 0.0)
    tv = np.array([t * t, t, 1.0])
    th = np.array([theta_s ** 3, theta_s ** 2, theta_s, 1.0])
    mx = np.array([[0.00166, -0.00375, 0.00209, 0.0], [-0.02903, 0.06377, -0.03202, 0.00394],
                   [0.11693, -0.21196, 0.06052, 0.25886]])
    my = np.array([[0.00275, -0.00610, 0.00317, 0.0], [-0.04214, 0.08970, -0.04153, 0.00516],
                   [0.15346, -0.26756, 0.06670, 0.26688]])
    return yz, float(tv @ mx @ th), float(tv @ my @ th)


def _xyY_to_rgb(x: np.ndarray, y: np.ndarray, Y: np.ndarray) -> np.ndarray:
    y = np.maximum(y, 1e-6)
    xyz = np.stack([x * Y / y, Y, (1.0 - x - y) * Y / y], axis=1)
    return np.maximum(xyz @ XYZ_TO_SRGB.T, 0.0)


class Sky:
    """Sky radiance (V-Ray units) along world directions; the ground below the horizon."""

    def __init__(self, p: SunParams, intensity_multiplier: float = 1.0) -> None:
        self.p = p
        self.up = p.up
        self.s = p.to_sun
        self.mult = intensity_multiplier
        self.model = p.sky_model if p.sky_model in (0, 1, 2) else 0
        self.theta_s = float(np.arccos(np.clip(p.cos_zenith, -1.0, 1.0)))
        self.scale = 1.0
        if self.model == 0:
            yz, xz, yzc = _preetham_zenith(p.turbidity, min(self.theta_s, np.pi / 2))
            self.zenith = (yz / LUMENS_PER_UNIT, xz, yzc)
            self.coef = _preetham_coeffs(p.turbidity)
        else:
            self.scale = 1.0
            e_rel = float(self._horizontal(self._sky_raw)[1])     # grey: any channel
            self.scale = (p.horiz_illum / LUMENS_PER_UNIT) / e_rel if e_rel > 0 else 0.0
        self.e_sky = self._horizontal(self._sky_raw)            # unscaled by intensity_multiplier
        sun = SunParams(**{**p.__dict__, "intensity_multiplier": 1.0})
        self.e_sun = sun_normal_irradiance(sun) * max(p.cos_zenith, 0.0)
        alb = np.full(3, 0.2) if p.ground_albedo is None else np.asarray(p.ground_albedo, np.float64)
        self.ground = alb * (self.e_sky + self.e_sun) / np.pi

    def _horizontal(self, fn: Any, n: int = 96) -> np.ndarray:
        """Horizontal irradiance of an upper-hemisphere radiance function (midpoint rule)."""
        th = (np.arange(n) + 0.5) * (np.pi / 2) / n
        ph = (np.arange(2 * n) + 0.5) * (2 * np.pi) / (2 * n)
        t, f = np.meshgrid(th, ph, indexing="ij")
        frame = _frame(self.up, self.s)
        loc = np.stack([np.sin(t) * np.cos(f), np.sin(t) * np.sin(f), np.cos(t)], -1).reshape(-1, 3)
        d = loc @ frame
        w = (np.cos(t) * np.sin(t)).reshape(-1) * (np.pi / 2 / n) * (2 * np.pi / (2 * n))
        return (fn(d) * w[:, None]).sum(axis=0)

    def _sky_raw(self, d: np.ndarray) -> np.ndarray:
        """Sky radiance of upper-hemisphere directions before intensity_multiplier (RGB)."""
        cos_t = np.clip(d @ self.up, 1e-4, 1.0)
        if self.model == 2:      # overcast: no sun angle (gamma) needed
            y = self.scale * (1.0 + 2.0 * cos_t) / 3.0
            return np.repeat(y[:, None], 3, axis=1)
        cos_g = np.clip(d @ self.s, -1.0, 1.0)
        gamma = np.arccos(cos_g)     # cos(gamma) is cos_g itself: no np.cos per direction
        if self.model == 0:
            yz, xz, yzc = self.zenith
            ts, c = self.theta_s, self.coef
            rel = {k: _perez(cos_t, gamma, c[k], cos_g) / _perez(np.array([1.0]), np.array([min(ts, np.pi / 2)]), c[k])
                   for k in ("Y", "x", "y")}
            return _xyY_to_rgb(xz * rel["x"], yzc * rel["y"], yz * rel["Y"])
        ts = self.theta_s     # model 1: CIE clear
        num = (0.91 + 10.0 * np.exp(-3.0 * gamma) + 0.45 * cos_g * cos_g) * (1.0 - np.exp(-0.32 / cos_t))
        den = (0.91 + 10.0 * np.exp(-3.0 * ts) + 0.45 * np.cos(ts) ** 2) * (1.0 - np.exp(-0.32))
        y = self.scale * num / den
        return np.repeat(y[:, None], 3, axis=1)

    def radiance(self, d: np.ndarray) -> np.ndarray:
        """RGB radiance along unit world directions (n, 3)."""
        el = d @ self.up
        out = np.empty((len(d), 3))
        up = el >= 0
        if up.any():
            out[up] = self._sky_raw(d[up])
        dn = ~up
        if dn.any():
            blend = np.radians(max(self.p.blend_angle, 0.0))
            t = np.clip(-np.arcsin(np.clip(el[dn], -1, 0)) / blend, 0.0, 1.0) if blend > 0 else np.ones(dn.sum())
            hor = d[dn] - el[dn, None] * self.up
            hor = hor / np.maximum(norm3(hor), 1e-12)[:, None]     # norm3: np.linalg.norm's sums, faster
            hor = np.where((norm3(hor) > 0.5)[:, None], hor, _frame(self.up, self.s)[0])
            out[dn] = (1.0 - t)[:, None] * self._sky_raw(hor) + t[:, None] * self.ground
        return out * self.mult


def _frame(up: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Rows x, y, z of an orthonormal frame with z = up and x towards the sun's azimuth."""
    x = s - np.dot(s, up) * up
    if np.linalg.norm(x) < 1e-9:
        x = np.cross(up, [1.0, 0.0, 0.0]) if abs(up[0]) < 0.9 else np.cross(up, [0.0, 1.0, 0.0])
    x = x / np.linalg.norm(x)
    return np.stack([x, np.cross(up, x), up])


# -- plugins -----------------------------------------------------------------------------------

def sun_params(v: PluginView, w: Warnings, source: PluginView | None = None) -> SunParams:
    """Parameters of a SunLight (or a TexSky without a sun); ``source`` supplies the non-direction
    parameters when given (a TexSky with ``sun_dir_only``)."""
    up = _unit(v.vector("up_vector", (0, 0, 1)), np.array([0.0, 0.0, 1.0]))
    z = v.transform()[:3, 2]
    to_sun = _unit(z, up)
    q = source if source is not None else v
    sp = SunParams(to_sun=to_sun, up=up,
                   turbidity=float(np.clip(q.number("turbidity", 3.0), 1.8, 20.0)),
                   ozone=q.number("ozone", 0.35),
                   intensity_multiplier=v.number("intensity_multiplier", 1.0),
                   size_multiplier=q.number("size_multiplier", 1.0),
                   filter_color=q.color("filter_color", (1, 1, 1)),
                   color_mode=q.integer("color_mode", 0),
                   invisible=v.flag("invisible", 0),
                   sky_model=q.integer("sky_model", 0),
                   horiz_illum=q.number("horiz_illum", 25000.0),
                   ground_albedo=q.color("ground_albedo", (0.2, 0.2, 0.2)),
                   blend_angle=q.number("blend_angle", 5.7391706),
                   horizon_offset=q.number("horizon_offset", 0.0))
    return sp


def warn_sun(v: PluginView, sp: SunParams, w: Warnings) -> None:
    p = v.plugin
    w.add(APPROXIMATED, p, f"{p.type} {p.name}: colours approximated in RGB (Preetham transmittances at 650/550/450 "
          "nm; water vapour ignored)")
    if v.number("altitude", 0.0) != 0.0 or v.number("night_blueness", 0.0) != 0.0:
        w.add(UNSUPPORTED_PARAMETER, p, f"{p.type} {p.name}: altitude and night_blueness are ignored")
    if v.flag("clouds_on", 0) if p.get("clouds_on") is not None else 0:
        w.add(UNSUPPORTED_PARAMETER, p, f"{p.type} {p.name}: clouds are not rendered", "clouds_on")


def sky_from_plugin(scene: Scene, p: Any, w: Warnings) -> Sky:
    """A TexSky plugin as a :class:`Sky` (sun parameters from its ``sun`` unless ``sun_dir_only``)."""
    v = w.view(p)
    sun = v.follow("sun")
    dir_only = v.flag("sun_dir_only", 0)
    if sun is not None:
        sp = sun_params(w.view(sun), w, source=v if dir_only else None)
    else:
        sp = sun_params(v, w)
    if sp.sky_model == 3:
        w.add(APPROXIMATED, p, f"TexSky {p.name}: sky_model 3 rendered as Preetham", "sky_model")
    elif sp.sky_model in (4, 5):
        w.add(APPROXIMATED, p, f"TexSky {p.name}: sky_model {sp.sky_model} (PRG) rendered as Preetham", "sky_model")
    elif sp.sky_model in (1, 2):
        w.add(APPROXIMATED, p, f"TexSky {p.name}: CIE sky (sky_model {sp.sky_model}) is luminance-only; rendered "
              "white", "sky_model")
    if sp.sky_model in (0, 3, 4, 5):
        w.add(APPROXIMATED, p, f"TexSky {p.name}: colours approximated in RGB (Preetham xyY -> linear sRGB)")
    if sp.filter_color is not None and not np.allclose(sp.filter_color, 1.0):
        w.add(APPROXIMATED, p, f"TexSky {p.name}: filter_color tints the sun only, not the sky", "filter_color")
    if sp.horizon_offset != 0.0:
        w.add(UNSUPPORTED_PARAMETER, p, f"TexSky {p.name}: horizon_offset is ignored", "horizon_offset")
    mult = v.number("intensity_multiplier", 1.0)
    if sun is not None and not dir_only:
        # the guide: "All sky parameters are taken from the Sun plugin, unless sun_dir_only is set"
        if "intensity_multiplier" in p and mult != sp.intensity_multiplier:
            w.add(UNSUPPORTED_PARAMETER, p, f"TexSky {p.name}: intensity_multiplier {mult:g} is not used: with 'sun' "
                  f"set (sun_dir_only off) the sky takes its parameters from SunLight {sun.name} "
                  f"({sp.intensity_multiplier:g})", "intensity_multiplier")
        mult = sp.intensity_multiplier
    return Sky(sp, mult)


__all__ = ["LUMENS_PER_UNIT", "SUN_E0_LX", "Sky", "SunParams", "air_mass", "sky_from_plugin", "sun_disk",
           "sun_normal_irradiance", "sun_params", "sun_transmittance", "warn_sun"]
