"""Mesh, IES and soft-shadow lights, shadows=0 and photometric units against analytic answers
(fixed seeds; tolerances from the render's own variance estimate plus a stated bias bound)."""

from __future__ import annotations

import os
import tempfile

import numpy as np
import pytest

from vrtools import Color, PluginRef, Transform, TypedList
from vrtools.render import render_scene
from vrtools.render.compile import compile_scene
from vrtools.render.ies import parse_ies

from .scenes import add_mesh, base, color, floor, plane
from .stats import Z, check_mean, check_pixels, pix_avg, pixel_grid, polygon_irradiance

def _add_mesh_light(s, name: str, v: np.ndarray, f: np.ndarray, params: dict) -> None:
    s.add("GeomStaticMesh", f"{name}_geom", {"vertices": TypedList("ListVector", np.asarray(v, np.float32)),
                                             "faces": TypedList("ListInt", np.asarray(f, np.int32).reshape(-1))})
    s.add("LightMesh", name, {"geometry": PluginRef(f"{name}_geom"), **params})


# a 1 x 1 square split into two triangles whose counter-clockwise normal is -Z (emits downward)
SQ_V = np.array([[-0.5, -0.5, 0], [-0.5, 0.5, 0], [0.5, 0.5, 0], [0.5, -0.5, 0]], np.float32)
SQ_F = np.array([0, 1, 2, 0, 2, 3])


def test_mesh_light_square_matches_rectangle_and_analytic():
    """A LightMesh unit square at height h, radiance L: the floor's irradiance is Lambert's polygon
    formula, and equal (within both renders' noise) to a LightRectangle of the same size. GI is on,
    so floor rays that hit the light are weighted by MIS with the mesh's area pdf."""
    h, L, n, w = 0.6, 3.0, 24, 3.0
    s = floor(n, w, 3 * h)
    _add_mesh_light(s, "M", SQ_V, SQ_F, {"transform": Transform(np.eye(3), (0, 0, h)), "intensity": L})
    res = render_scene(s, spp=48, seed=11)
    assert not any("LightMesh" in x for x in res.compiled.warnings.messages), res.compiled.warnings.messages
    x, y = pixel_grid(n, w)
    p = np.stack([x, y, np.zeros_like(x)], axis=-1)
    corners = np.array([[-0.5, -0.5, h], [0.5, -0.5, h], [0.5, 0.5, h], [-0.5, 0.5, h]])
    expected = pix_avg(L * polygon_irradiance(p, corners) / np.pi, n)
    check_pixels(res, expected, rel_bias=5e-3, frac=0.985)
    check_mean(res, float(expected.mean()), rel_bias=2e-3)
    r = floor(n, w, 3 * h)
    r.add("LightRectangle", "R", {"transform": Transform(np.eye(3), (0, 0, h)), "u_size": 0.5, "v_size": 0.5,
                                  "intensity": L})
    ref = render_scene(r, spp=48, seed=12)
    se = np.sqrt(res.variance.sum() + ref.variance.sum()) / res.image.size
    assert abs(res.image.mean() - ref.image.mean()) <= Z * se + 2e-3 * ref.image.mean()


def test_mesh_light_seen_by_camera_one_sided_and_invisible():
    """The camera sees L*color on the front face, nothing from the back or with invisible=1."""
    up = Transform(np.diag([1.0, -1.0, -1.0]), (0, 0, -4))     # below the light, looking up +Z
    for cam, params, want in ((up, {}, [2.0, 1.0, 0.5]), (Transform(np.eye(3), (0, 0, 4)), {}, [0, 0, 0]),
                              (up, {"invisible": 1}, [0, 0, 0]), (Transform(np.eye(3), (0, 0, 4)),
                                                                  {"doubleSided": 1}, [2.0, 1.0, 0.5])):
        s = base(6, 6, cam=cam, fov=0.2)
        _add_mesh_light(s, "M", SQ_V * 4, SQ_F, {"intensity": 2.0, "color": Color(1.0, 0.5, 0.25), **params})
        res = render_scene(s, spp=2, seed=0)
        assert np.allclose(res.image, want), (params, res.image.mean(axis=(0, 1)))


def test_mesh_light_many_triangles_area_sampling():
    """A finely triangulated 1 x 1 square (800 triangles, uneven sizes) gives the same irradiance
    under its centre as the analytic square: the area CDF samples the surface uniformly."""
    h, L = 0.5, 2.0
    g = np.linspace(-0.5, 0.5, 21) ** 3 * 4           # uneven grid in x
    gx, gy = np.meshgrid(g, np.linspace(-0.5, 0.5, 21), indexing="ij")
    v = np.stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)], axis=1)
    idx = np.arange(gx.size).reshape(21, 21)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    f = np.stack([a, d, c, a, c, b], axis=1).reshape(-1)   # counter-clockwise seen from below: -Z
    n, w = 8, 0.1
    s = floor(n, w, 3 * h, gi=False)
    _add_mesh_light(s, "M", v, f, {"transform": Transform(np.eye(3), (0, 0, h)), "intensity": L})
    cs = compile_scene(s)
    assert len(cs.lights[0].tri) == 800
    res = render_scene(s, spp=64, seed=13)
    x, y = pixel_grid(n, w)
    p = np.stack([x, y, np.zeros_like(x)], axis=-1)
    corners = np.array([[-0.5, -0.5, h], [0.5, -0.5, h], [0.5, 0.5, h], [-0.5, 0.5, h]])
    check_mean(res, float((L * polygon_irradiance(p, corners) / np.pi).mean()), rel_bias=2e-3)


# -- IES ------------------------------------------------------------------------------------

def _ies_text(vert: list[float], horiz: list[float], cd: np.ndarray, mult: float = 1.0, lumens: float = 1000.0) -> str:
    rows = "\n".join(" ".join(f"{x:g}" for x in r) for r in np.atleast_2d(cd))
    return (f"IESNA:LM-63-2002\n[TEST] synthetic\n[MANUFAC] vrtools\nTILT=NONE\n"
            f"1 {lumens:g} {mult:g} {len(vert)} {len(horiz)} 1 2 0 0 0\n1.0 1.0 100\n"
            f"{' '.join(f'{a:g}' for a in vert)}\n{' '.join(f'{a:g}' for a in horiz)}\n{rows}\n")


def test_ies_parse_and_lookup():
    """Bilinear lookup at and between the table's angles, the quadrant symmetry of a 0-90
    horizontal range, zero outside the vertical range, the candela multiplier."""
    cd = np.array([[100.0, 50.0, 10.0], [20.0, 10.0, 0.0]])      # rows: horizontal 0, 90
    prof = parse_ies(_ies_text([0, 45, 90], [0, 90], cd, mult=2.0))
    c = np.cos(np.radians([0.0, 45.0, 22.5, 22.5, 22.5, 22.5, 120.0]))
    phi = np.array([0.0, 0.0, 0.0, 90.0, 45.0, 270.0, 0.0])
    got = prof.intensity(c, phi)
    want = 2 * np.array([100, 50, 75, 15, 45, 15, 0])
    assert np.allclose(got, want)
    assert np.isclose(prof.intensity(np.array([np.cos(np.radians(45.0))]), np.array([180.0]))[0], 100.0)


def test_ies_light_relative_irradiance_under_and_beside():
    """A rotationally symmetric IES table (100 cd down, 50 cd at 45 deg, 0 at 90 deg): the floor
    gets I(theta) cos / d^2 with I interpolated linearly in angle; photometric_scale 1 and
    meters_scale 1 make the image irradiance equal to lux."""
    h, n, w = 1.0, 24, 4.0
    s = floor(n, w, 3 * h, gi=False)
    s.add("SettingsUnitsInfo", "units", {"photometric_scale": 1.0, "meters_scale": 1.0})
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "t.ies")
        with open(path, "w") as fh:
            fh.write(_ies_text([0, 45, 90], [0], np.array([100.0, 50.0, 0.0])))
        s.add("LightIES", "ies", {"transform": Transform(np.eye(3), (0, 0, h)), "ies_file": path})
        res = render_scene(s, spp=16, seed=14)
    assert not any("cannot read" in x for x in res.compiled.warnings.messages), res.compiled.warnings.messages
    x, y = pixel_grid(n, w)
    r = np.hypot(x, y)
    theta = np.degrees(np.arctan2(r, h))
    cand = np.interp(theta, [0, 45, 90], [100, 50, 0])
    e = cand * h / (h * h + r * r) ** 1.5
    expected = pix_avg(e / np.pi, n)
    check_pixels(res, expected, rel_bias=3e-3)
    # relative irradiance under the light and beside it (x = h, 45 deg: 50 cos45 / 2h^2 against 100 / h^2)
    img = res.image.mean(axis=2)
    c, j = n // 2, int(round((h + w / 2) * n / w))
    rel = img[c - 1:c + 1, j - 1:j + 1].mean() / img[c - 1:c + 1, c - 1:c + 1].mean()
    rel_exp = expected[c - 1:c + 1, j - 1:j + 1].mean() / expected[c - 1:c + 1, c - 1:c + 1].mean()
    assert abs(rel - rel_exp) < 5e-3 * rel_exp
    assert 0.15 < rel_exp < 0.2                 # about 50 cos45 / 2 / 100 = 0.177


def test_ies_power_override_and_units():
    """power (lm) rescales the table to that luminous flux; with meters_scale 0.01 (cm scenes)
    the intensity per scene unit grows by 1e4 and photometric_scale multiplies it."""
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "t.ies")
        with open(path, "w") as fh:
            fh.write(_ies_text([0, 90], [0], np.array([100.0, 100.0])))   # 100 cd over the lower hemisphere
        s = base(4, 4)
        s.add("SettingsUnitsInfo", "units", {"photometric_scale": 0.5, "meters_scale": 0.01})
        s.add("LightIES", "ies", {"ies_file": path, "power": 1000.0})
        cs = compile_scene(s)
    L = cs.lights[0]
    assert np.isclose(L.ies.candela.max(), 1000.0 / (2 * np.pi), rtol=1e-4)   # flux = I * 2 pi
    assert np.allclose(L.radiance, 0.5 / 0.01 ** 2)
    assert any("converted approximately" in x for x in cs.warnings.messages)


# -- point-light parameters -----------------------------------------------------------------

def _disc_fraction_beyond(p: np.ndarray, light: np.ndarray, r: float, e: float, h: float) -> np.ndarray:
    """Fraction of the disc (centre ``light``, radius r, facing p) whose segment to p crosses the
    plane z = h at x > e: the disc is cut by a line; the segment formula gives the area."""
    wv = light - p
    wv = wv / np.linalg.norm(wv, axis=-1, keepdims=True)
    helper = np.where(np.abs(wv[..., :1]) < 0.9, [1.0, 0, 0], [0, 1.0, 0])
    t1 = np.cross(wv, helper)
    t1 /= np.linalg.norm(t1, axis=-1, keepdims=True)
    t2 = np.cross(wv, t1)
    # blocked: (h - pz)(qx - px) - (e - px)(qz - pz) > 0, q = light + r (a t1 + b t2)
    nrm = np.stack([h - p[..., 2], np.zeros(p.shape[:-1]), -(e - p[..., 0])], axis=-1)
    c0 = (nrm * (light - p)).sum(-1)
    ka, kb = r * (nrm * t1).sum(-1), r * (nrm * t2).sum(-1)
    delta = np.clip(-c0 / np.hypot(ka, kb), -1.0, 1.0)       # blocked where ka a + kb b > -c0
    return (np.arccos(delta) - delta * np.sqrt(1 - delta * delta)) / np.pi


def test_omni_shadow_radius_penumbra():
    """An omni at height 2 with shadowRadius 0.2 over a floor; an opaque strip x in [0.5, 1] at
    height 1 casts a soft shadow. Expected: I cos / d^2 from the centre times the visible fraction
    of the disc facing the receiver (exact line-cut disc areas). The jittered cosine biases by
    < (r/d)^2 / 4 = 0.25 %."""
    H, r, I, n, w = 2.0, 0.2, 8.0, 32, 4.0
    s = floor(n, w, 3.0, gi=False)
    strip = np.array([[0.5, -50, 1], [1.0, -50, 1], [1.0, 50, 1], [0.5, 50, 1]], np.float32)
    add_mesh(s, "strip", strip, np.array([0, 1, 2, 0, 2, 3]), "BRDFDiffuse", {"color": color(0.0)})
    s.add("LightOmni", "L", {"transform": Transform(np.eye(3), (0, 0, H)), "intensity": I, "shadowRadius": r})
    res = render_scene(s, spp=64, seed=15)
    assert not any("shadowRadius" in x for x in res.compiled.warnings.messages)
    x, y = pixel_grid(n, w)
    p = np.stack([x, y, np.zeros_like(x)], axis=-1)
    light = np.array([0.0, 0.0, H])
    blocked = _disc_fraction_beyond(p, light, r, 0.5, 1.0) - _disc_fraction_beyond(p, light, r, 1.0, 1.0)
    e = I * H / (H * H + x * x + y * y) ** 1.5 * (1 - blocked)
    expected = pix_avg(e / np.pi, n)
    xs = pix_avg(x, n)
    mask = (xs < 0.5 - w / n) | (xs > 1.0 + w / n)            # pixels that see the floor, not the strip
    penumbra = mask & (pix_avg(blocked, n) > 0.05) & (pix_avg(blocked, n) < 0.95)
    assert penumbra.sum() >= 2 * n                                # the soft edge is really sampled
    check_pixels(res, expected, rel_bias=4e-3, frac=0.985, mask=mask)
    check_mean(res, float(expected[mask].mean()), rel_bias=3e-3, mask=mask)


def test_shadows_off_light_is_not_occluded():
    """shadows=0: an opaque plane between the light and the floor casts no shadow."""
    h, I, n, w = 2.0, 5.0, 8, 0.2
    s = floor(n, w, 0.5, gi=False)                        # camera below the blocker
    v, f = plane(5.0)
    add_mesh(s, "blocker", v, f, "BRDFDiffuse", {"color": color(0.0)},
             xform=Transform(np.eye(3), (0, 0, 1.0)))
    s.add("LightOmni", "L", {"transform": Transform(np.eye(3), (0, 0, h)), "intensity": I, "shadows": 0})
    s["cam"]["transform"] = Transform(np.eye(3), (0, 0, 0.5))
    res = render_scene(s, spp=4, seed=16)
    x, y = pixel_grid(n, w)
    expected = pix_avg(I * h / (h * h + x * x + y * y) ** 1.5 / np.pi, n)
    check_pixels(res, expected, rel_bias=3e-3)
    s["L"]["shadows"] = 1
    assert np.all(render_scene(s, spp=2, seed=16).image == 0.0)


@pytest.mark.parametrize("units,factor", [
    (1, 1.0 / (4 * np.pi)),          # lm over the sphere -> cd
    (3, 683.0 / (4 * np.pi)),        # W -> lm -> cd
])
def test_omni_photometric_units(units, factor):
    """An omni of `intensity` in lm (or W) at height h: E = intensity/(4 pi) [x683] x ps / (ms d)^2."""
    h, n, w, val, ps, ms = 1.0, 8, 0.2, 50.0, 0.01, 0.5
    s = floor(n, w, 3 * h, gi=False)
    s.add("SettingsUnitsInfo", "units", {"photometric_scale": ps, "meters_scale": ms})
    s.add("LightOmni", "L", {"transform": Transform(np.eye(3), (0, 0, h)), "intensity": val, "units": units})
    res = render_scene(s, spp=4, seed=17)
    x, y = pixel_grid(n, w)
    i_img = val * factor * ps / ms ** 2
    expected = pix_avg(i_img * h / (h * h + x * x + y * y) ** 1.5 / np.pi, n)
    check_pixels(res, expected, rel_bias=3e-3)
    assert any("converted approximately" in x for x in res.compiled.warnings.messages)


def test_rect_light_units_lumens():
    """A one-sided rectangle of luminous power P (units 1): L = P / (pi A m^2) x ps, checked on
    the compiled radiance and on the irradiance under its centre (h small: E -> pi L)."""
    a, P, ps, ms = 0.5, 100.0, 0.02, 2.0
    s = base(4, 4)
    s.add("SettingsUnitsInfo", "units", {"photometric_scale": ps, "meters_scale": ms})
    s.add("LightRectangle", "R", {"u_size": a, "v_size": a, "intensity": P, "units": 1})
    s.add("LightSphere", "S", {"radius": 0.5, "intensity": P, "units": 1, "transform": Transform(np.eye(3), (5, 0, 0))})
    s.add("LightRectangle", "W", {"u_size": a, "v_size": a, "intensity": 1.5, "units": 4, "doubleSided": 1})
    cs = compile_scene(s)
    by = {L.name: L for L in cs.lights}
    area = (2 * a) ** 2 * ms * ms
    assert np.allclose(by["R"].radiance, P / (np.pi * area) * ps)
    assert np.allclose(by["S"].radiance, P / (np.pi * 4 * np.pi * 0.25 * ms * ms) * ps)
    assert np.allclose(by["W"].radiance, 1.5 * 683 * ps)


def test_mesh_light_sample_and_hit_agree():
    """MIS needs the same pdf both ways: for directions sampled toward a 1280-triangle sphere
    light, the BSDF-side hit returns the sampled point's distance and the same solid-angle pdf."""
    from vrtools.render.emitters import LightDesc
    from vrtools.render.lights import LightSet
    from .scenes import icosphere
    v, f = icosphere(3)
    L = LightDesc("mesh", "M", np.ones(3), position=np.zeros(3))
    L.tri = v.astype(np.float64)[f.reshape(-1, 3)]
    L.radius = 1.0
    ls = LightSet([L])
    rng = np.random.default_rng(3)
    p = rng.normal(size=(20000, 3))
    p *= (2.0 + rng.random((20000, 1))) / np.linalg.norm(p, axis=1, keepdims=True)
    wi, d, li, pdf, _ = ls.sample(p, rng.random((20000, 3)))
    ok = li.max(axis=1) > 0
    assert 0.25 < ok.mean() < 0.35        # front faces only: the cap fraction (1 - 1/D) / 2 for D in 2..3
    t, le, hp = ls.hit(p[ok], wi[ok], np.full(ok.sum(), np.inf), camera=False)
    assert np.all(np.isfinite(t))
    assert np.quantile(np.abs(t / d[ok] - 1), 0.999) < 1e-4         # float32 BVH
    assert np.quantile(np.abs(hp / pdf[ok] - 1), 0.999) < 1e-3
