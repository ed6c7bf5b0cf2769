"""Light plugins to light descriptions (:class:`LightDesc`) in V-Ray's conventions.

Photometric units (``units`` 1-4) are converted approximately: 1 W = 683 lm (the photopic peak;
V-Ray's spectral handling is not modelled), lumen-based quantities times SettingsUnitsInfo
``photometric_scale`` give image units, lengths are converted to metres with ``meters_scale``;
luminous power is spread over the full sphere for omni and spot lights (lm / 4 pi sr) and over
the emitting area and hemisphere(s) for area lights (lm / (pi A)). LightIES reads the candela
table of its IES file (see ies.py) and converts it the same way.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._fsutil import not_a_regular_file
from ..parse import Scene
from .geometry import mesh_of
from .safety import written_transform_is_finite
from ..vray.params import PluginView
from .codes import (APPROXIMATED, BAD_VALUE, INCOMPLETE_SCENE, UNREADABLE_INPUT, UNSUPPORTED_PARAMETER,
                    UNSUPPORTED_PLUGIN, Warnings)

LM_PER_W = 683.0
MAX_IES_BYTES = 64 << 20    # an LM-63 file is a few kilobytes; anything near this is not one


@dataclass
class LightDesc:
    kind: str                 # omni, spot, direct, rect, sphere, dome
    name: str
    radiance: np.ndarray      # (3,) intensity*color: I for omni/spot, E for direct, L for area/dome
    position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    axes: np.ndarray = field(default_factory=lambda: np.eye(3))  # columns: u (half), v (half), emission dir
    radius: float = 0.0
    decay: float = 2.0
    double_sided: bool = False
    invisible: bool = False
    disc: bool = False
    spherical: bool = False
    cone: tuple[float, float, int] = (np.pi, 0.0, 0)  # half cone angle, penumbra, falloff type
    tri: np.ndarray | None = None   # mesh: (K, 3, 3) triangle corners relative to ``position``
    ies: Any = None                 # ies: IESProfile (candela); radiance holds the unit conversion
    shadow_radius: float = 0.0      # omni/spot/ies: soft-shadow radius (intensity stays a point's)
    shadows: bool = True            # False: shadow rays are not traced (nothing occludes it)
    env: Any = None                 # dome: environment.Environment (radiance, importance sampling)
    env_spec: Any = None            # dome: what mirror bounces see (None: ``env``)
    affect_alpha: bool = True       # dome: seen by the camera, it makes the alpha opaque (V-Ray's affect_alpha)



def scene_lights(scene: Scene, w: Warnings, up: np.ndarray, base_dir: str = ".") -> list[LightDesc]:
    out: list[LightDesc] = []
    kinds = {"LightOmni": "omni", "LightOmniMax": "omni", "LightSpot": "spot", "LightSpotMax": "spot",
             "LightDirect": "direct", "LightDirectMax": "direct", "LightRectangle": "rect",
             "LightSphere": "sphere", "LightDome": "dome", "SunLight": "sun", "LightMesh": "mesh",
             "LightIES": "ies", "LightIESMax": "ies"}
    unsupported = ("LightAmbient", "LightAmbientMax")
    ui = scene.of_type("SettingsUnitsInfo")
    uv = w.view(ui[0]) if ui else None
    ms = uv.number("meters_scale", 1.0) if uv else 1.0
    ps = uv.number("photometric_scale", 0.001) if uv else 0.001
    for p in scene.of_type(*unsupported):
        w.add(UNSUPPORTED_PLUGIN, p, f"{p.type} {p.name}: light type not supported; it does not light the scene")
    for p in scene.of_type(*kinds):
        kind = kinds[p.type]
        v = w.view(p)
        if not v.flag("enabled", 1):
            continue
        units = v.integer("units", 0)
        for tex in ("use_rect_tex", "use_tex"):            # use_dome_tex: environment.py
            if p.get(tex) is not None and v.flag(tex, 0):
                w.add(UNSUPPORTED_PARAMETER, p, f"{p.type} {p.name}: {tex} is not rendered; using the flat colour", tex)
        shadows = v.flag("shadows", 1)
        for flag in ("affectDiffuse", "affectSpecular"):
            if not v.flag(flag, 1):
                w.add(UNSUPPORTED_PARAMETER, p, f"{p.type} {p.name}: {flag}=0 is ignored (the light reaches every "
                      "lobe)", flag)
        if not written_transform_is_finite(v):
            w.add(BAD_VALUE, p, f"{p.type} {p.name}: 'transform' is not finite; the light is left out", "transform")
            continue
        m = v.transform()
        if p.type == "SunLight":
            col = np.zeros(3)                                  # set from sky.py below
        elif kind == "ies":
            col = v.color("filter_color", (1, 1, 1))
        else:
            col = v.color("color", (1, 1, 1)) * v.number("intensity", 1.0)
        d = LightDesc(kind, p.name, col, position=m[:3, 3].copy(), shadows=shadows)
        if kind in ("omni", "spot", "ies"):
            d.decay = v.number("decay", 2.0)
            d.shadow_radius = max(v.number("shadowRadius", 0.0), 0.0)   # scene units, not scaled
            ax = m[:3, 2]
            d.axes = np.stack([m[:3, 0], m[:3, 1], -ax / max(np.linalg.norm(ax), 1e-300)], axis=1)
            if kind == "ies" and not _ies_light(v, d, w, base_dir, ms, ps):
                continue
            if kind == "spot":
                d.cone = (0.5 * v.number("coneAngle", 1.0), v.number("penumbraAngle", 0.0),
                          v.integer("falloffType", 0))
                if v.number("dropOff", 0.0) != 0.0:
                    w.add(UNSUPPORTED_PARAMETER, p, f"{p.type} {p.name}: dropOff is ignored", "dropOff")
        elif kind == "direct":
            z = m[:3, 2]
            d.axes = np.eye(3)
            d.axes[:, 2] = -z / max(np.linalg.norm(z), 1e-300)   # direction of travel: local -Z
        elif kind == "rect":
            u = m[:3, 0] * v.number("u_size", 1.0)
            vv = m[:3, 1] * v.number("v_size", 1.0)
            n = -np.cross(m[:3, 0], m[:3, 1])
            n /= max(np.linalg.norm(n), 1e-300)
            if np.dot(n, m[:3, 2]) > 0:  # emit along local -Z even for mirrored matrices
                n = -n
            d.axes = np.stack([u, vv, n], axis=1)
            d.double_sided = v.flag("doubleSided", 0)
            d.invisible = v.flag("invisible", 0)
            d.disc = v.flag("is_disc", 0)
            if v.flag("noDecay", 0):
                w.add(UNSUPPORTED_PARAMETER, p, f"LightRectangle {p.name}: noDecay is ignored (physical falloff)",
                      "noDecay")
            if v.number("directional", 0.0) > 0:
                w.add(UNSUPPORTED_PARAMETER, p, f"LightRectangle {p.name}: directional is ignored (Lambertian "
                      "emitter)", "directional")
        elif kind == "sphere":
            scale = float(np.cbrt(abs(np.linalg.det(m[:3, :3]))))
            d.radius = v.number("radius", 1.0) * scale
            d.invisible = v.flag("invisible", 0)
            if v.flag("noDecay", 0):
                w.add(UNSUPPORTED_PARAMETER, p, f"LightSphere {p.name}: noDecay is ignored (physical falloff)",
                      "noDecay")
        elif kind == "mesh":
            if not _mesh_light(scene, v, m, d, w, base_dir):
                continue
        elif kind == "sun":
            if not _sun_light(v, d, w):
                continue
        elif kind == "dome":
            d.spherical = v.flag("dome_spherical", 0)
            d.invisible = v.flag("invisible", 0)
            d.affect_alpha = v.flag("affect_alpha", 1)
            d.axes = np.eye(3)
            d.axes[:, 2] = up
        if units and kind in ("direct", "dome", "ies", "sun"):
            w.add(UNSUPPORTED_PARAMETER, p, f"{p.type} {p.name}: units {units} do not apply to this light; treated "
                  "as 0 (image units)", "units")
        elif units:
            d.radiance = d.radiance * _units_factor(p, d, units, ms, ps, w)
        if np.max(d.radiance) <= 0:
            continue
        out.append(d)
    domes = [d for d in out if d.kind == "dome"]
    if len(domes) > 1:
        w.add(INCOMPLETE_SCENE, scene.get(domes[0].name),
              f"LightDome: {len(domes)} dome lights; only {domes[0].name} is used")
        out = [d for d in out if d.kind != "dome" or d is domes[0]]
    return out


def light_area(d: LightDesc) -> float:
    """Emitting area (scene units^2) of an area light; 0 for point and infinite lights."""
    if d.kind == "rect":
        U, V = d.axes[:, 0], d.axes[:, 1]
        return float(np.pi * np.linalg.norm(U) * np.linalg.norm(V) if d.disc else 4.0 * np.linalg.norm(np.cross(U, V)))
    if d.kind == "sphere":
        return 4.0 * np.pi * d.radius ** 2
    if d.kind == "mesh" and d.tri is not None:
        e = np.cross(d.tri[:, 1] - d.tri[:, 0], d.tri[:, 2] - d.tri[:, 0])
        return float(0.5 * np.linalg.norm(e, axis=1).sum())
    return 0.0


def _units_factor(p: Any, d: LightDesc, units: int, ms: float, ps: float, w: Warnings) -> float:
    """Multiplier from V-Ray's photometric units (1 lm, 2 lm/m^2/sr, 3 W, 4 W/m^2/sr) to image
    units: W -> lm by 683, lm-based values times photometric_scale, lengths in metres."""
    if units not in (1, 2, 3, 4):
        w.add(BAD_VALUE, p, f"{p.type} {p.name}: units {units} unknown; treated as 0 (image units)", "units")
        return 1.0
    w.add(APPROXIMATED, p, f"{p.type} {p.name}: photometric units {units} converted approximately (1 W = 683 lm, "
          f"photometric_scale {ps:g}, meters_scale {ms:g}; no spectral model)", "units")
    lm = LM_PER_W if units in (3, 4) else 1.0
    if d.kind in ("omni", "spot"):
        if units in (2, 4):
            w.add(APPROXIMATED, p, f"{p.type} {p.name}: units {units} (per m^2 per sr) on a point light read as per "
                  "sr", "units")
            per_sr = 1.0
        else:
            per_sr = 1.0 / (4.0 * np.pi)        # power spread over the whole sphere
        return lm * per_sr * ps / ms ** d.decay
    if units in (2, 4):                         # luminance / radiance: independent of lengths
        return lm * ps
    sides = 2.0 if d.double_sided else 1.0
    area_m2 = light_area(d) * ms * ms
    if area_m2 <= 0:
        return 0.0
    return lm * ps / (np.pi * area_m2 * sides)  # power of a Lambertian emitter = pi L A


def _mesh_light(scene: Scene, v: PluginView, m: np.ndarray, d: LightDesc, w: Warnings, base_dir: str) -> bool:
    """Fill a LightMesh description: its geometry's triangles under the light's transform."""
    p = v.plugin
    g = v.value("geometry")
    name = getattr(g, "name", getattr(g, "plugin", None))
    if name is None or name not in scene:
        w.add(INCOMPLETE_SCENE, p, f"LightMesh {p.name}: no geometry; it does not light the scene", "geometry")
        return False
    mesh = mesh_of(scene, scene[name], w, base_dir)
    if mesh is None or not len(mesh[1]):
        w.add(INCOMPLETE_SCENE, p, f"LightMesh {p.name}: its geometry has no triangles; it does not light the scene",
              "geometry")
        return False
    vtx, f = mesh[0], mesh[1]
    vw = vtx @ m[:3, :3].T + m[:3, 3]
    tri = vw[f]
    c = tri.reshape(-1, 3).mean(axis=0)
    d.position = c
    d.tri = tri - c
    d.radius = float(np.linalg.norm(d.tri.reshape(-1, 3), axis=1).max())
    d.double_sided = v.flag("doubleSided", 0)
    d.invisible = v.flag("invisible", 0)
    if v.flag("lightPortal", 0):
        w.add(APPROXIMATED, p, f"LightMesh {p.name}: lightPortal is rendered as a normal light", "lightPortal")
    if v.flag("noDecay", 0):
        w.add(UNSUPPORTED_PARAMETER, p, f"LightMesh {p.name}: noDecay is ignored (physical falloff)", "noDecay")
    return True


def _ies_light(v: PluginView, d: LightDesc, w: Warnings, base_dir: str, ms: float, ps: float) -> bool:
    """Fill a LightIES description: the IES candela table, power override, unit conversion.
    The light is a point light at its position; the table is looked up in its local frame."""
    from .ies import IESError, parse_ies
    p = v.plugin
    path = str(v.value("ies_file") or "")
    full = path if os.path.isabs(path) else os.path.join(base_dir, path)
    try:
        why = not_a_regular_file(full)          # a FIFO would block, /dev/zero fill the memory
        if why:
            raise IESError(why)
        if os.path.getsize(full) > MAX_IES_BYTES:
            raise IESError(f"{os.path.getsize(full)} bytes is too big for a photometric file")
        with open(full, encoding="latin-1") as fh:
            prof = parse_ies(fh.read())
    except (OSError, IESError) as exc:
        w.add(UNREADABLE_INPUT, p, f"{p.type} {p.name}: cannot read IES file {path!r} ({exc}); it does not light "
              "the scene", "ies_file")
        return False
    for note in prof.notes:
        w.add(APPROXIMATED, p, f"{p.type} {p.name}: {note}", "ies_file")
    power = v.number("power", 0.0)
    if power > 0:
        flux = prof.flux()
        prof.candela = prof.candela * (power / flux if flux > 0 else 0.0)
    if v.flag("rescale_max_intensty", 0):
        top = float(prof.candela.max())
        prof.candela = prof.candela * (v.number("new_max_intensity", 1.0) / top if top > 0 else 0.0)
    shape = v.integer("ies_light_shape", -1)
    if shape > 0 or v.flag("soft_shadows", 0):
        w.add(APPROXIMATED, p, f"{p.type} {p.name}: rendered as a point light (ies_light_shape / soft_shadows "
              "ignored)")
    w.add(APPROXIMATED, p, f"{p.type} {p.name}: candela converted approximately to image units (x photometric_scale "
          f"{ps:g}, distances in metres by meters_scale {ms:g})")
    d.ies = prof
    d.radiance = d.radiance * ps / (ms * ms)
    return True


def _sun_light(v: PluginView, d: LightDesc, w: Warnings) -> bool:
    """Fill a SunLight description (sky.py): kind "sun", travel direction axes[:, 2], disk angular
    radius in ``radius``, uniform disk radiance E / solid angle in ``radiance``; False below the horizon."""
    from .sky import sun_disk, sun_normal_irradiance, sun_params, warn_sun
    sp = sun_params(v, w)
    warn_sun(v, sp, w)
    e = sun_normal_irradiance(sp)
    if e.max() <= 0:
        w.add(INCOMPLETE_SCENE, v.plugin, f"SunLight {v.plugin.name}: the sun is below the horizon; it does not "
              "light the scene")
        return False
    r, omega = sun_disk(sp)
    d.axes = np.eye(3)
    d.axes[:, 2] = -sp.to_sun
    d.radius = r
    d.radiance = e / omega
    d.invisible = sp.invisible
    return True
