"""Cameras: projections (pinhole, spherical panorama, cube 6x1, Domemaster3D dome and latlong with
stereo eyes), thin-lens depth of field and the physical camera's exposure."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vrtools import Color, Transform
from vrtools.render import compile_scene, render_compiled
from vrtools.render.camera import (Camera, Lens, circle_of_confusion, ev_exposure, physical_exposure,
                                   polygon_sample, white_balance_gain)

from .scenes import add_mesh, base, color, plane

CORPUS = Path("/work/shared/corpus/vrscene/domemaster")


def cam(projection: str = "pinhole", *, w: int = 64, h: int = 32, fov: float = np.pi / 2, **kw) -> Camera:
    return Camera(np.zeros(3), np.eye(3), fov, False, 1.0, w, h, projection=projection, **kw)


def rays_at(c: Camera, xs, ys, lens=None) -> tuple[np.ndarray, np.ndarray]:
    """World rays at exact continuous image positions (pixel index 0 + the position as jitter)."""
    xs = np.atleast_1d(np.asarray(xs, np.float64))
    ys = np.broadcast_to(np.atleast_1d(np.asarray(ys, np.float64)), xs.shape)
    z = np.zeros_like(xs)
    return c.generate(z, z, np.stack([xs, ys], axis=1), lens)


def angle(a: np.ndarray, b) -> np.ndarray:
    b = np.asarray(b, np.float64)
    return np.arccos(np.clip(a @ b / np.linalg.norm(b), -1, 1))


# ------------------------------------------------------------------------------------ projections

def test_pinhole_centre_and_edges() -> None:
    c = cam(fov=np.radians(60), w=40, h=20)
    _, d = rays_at(c, [20.0, 0.0, 40.0, 20.0], [10.0, 10.0, 10.0, 0.0])
    np.testing.assert_allclose(d[0], [0, 0, -1], atol=1e-12)
    assert angle(d[1:2], [0, 0, -1])[0] == pytest.approx(np.radians(30), abs=1e-12)
    assert d[1, 0] < 0 and d[2, 0] > 0                       # left edge looks left, right edge right
    vert = np.arctan(np.tan(np.radians(30)) * 20 / 40)       # vertical half-angle from the aspect
    assert angle(d[3:4], [0, 0, -1])[0] == pytest.approx(vert, abs=1e-12) and d[3, 1] > 0


def test_spherical_panorama_covers_360_by_180() -> None:
    s = base(64, 32)
    s.add("SettingsCamera", "sc", {"type": 9, "fov": 2 * np.pi, "height": 180.0})
    c = compile_scene(s).camera
    assert c.projection == "spherical"
    _, d = rays_at(c, [32.0, 0.0, 16.0, 48.0, 32.0, 32.0], [16.0, 16.0, 16.0, 16.0, 0.0, 32.0])
    np.testing.assert_allclose(d[0], [0, 0, -1], atol=1e-12)     # centre: forward
    np.testing.assert_allclose(d[1], [0, 0, 1], atol=1e-12)      # left edge: behind (-180 deg)
    np.testing.assert_allclose(d[2], [-1, 0, 0], atol=1e-12)     # quarter: -90 deg
    np.testing.assert_allclose(d[3], [1, 0, 0], atol=1e-12)      # three quarters: +90 deg
    np.testing.assert_allclose(d[4], [0, 1, 0], atol=1e-12)      # top: zenith
    np.testing.assert_allclose(d[5], [0, -1, 0], atol=1e-12)     # bottom: nadir
    # the middle row's pixel centres step 360/W degrees apart and cover the full circle
    _, row = rays_at(c, np.arange(64) + 0.5, 16.0)
    lon = np.degrees(np.arctan2(row[:, 0], -row[:, 2]))
    np.testing.assert_allclose(np.diff(lon), 360 / 64, atol=1e-9)
    assert lon[0] == pytest.approx(-180 + 360 / 128) and lon[-1] == pytest.approx(180 - 360 / 128)


def test_cube_6x1_faces_and_90_degree_extent() -> None:
    s = base(96, 16)
    s.add("SettingsCamera", "sc", {"type": 10})
    cs = compile_scene(s)
    c = cs.camera
    assert any("cube 6x1 face order" in m for m in cs.warnings.messages)
    _, d = rays_at(c, np.arange(6) * 16 + 8.0, 8.0)
    np.testing.assert_allclose(d, [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]],
                               atol=1e-12)
    # each face spans 90 degrees: its left / right / top edges are 45 degrees off its centre
    for k in range(6):
        _, e = rays_at(c, [k * 16 + 1e-9, (k + 1) * 16 - 1e-9, k * 16 + 8.0], [8.0, 8.0, 0.0])
        np.testing.assert_allclose(angle(e, d[k]), np.radians(45), atol=1e-6)
    # the front face (-Z) is seen as a standard camera: right is +X, up is +Y
    _, f = rays_at(c, [5 * 16 + 12.0, 5 * 16 + 8.0], [8.0, 4.0])
    assert f[0, 0] > 0 and f[1, 1] > 0


@pytest.mark.parametrize("fov_angle", [180.0, 360.0, 220.0])
def test_domemaster_angular_fisheye(fov_angle: float) -> None:
    c = cam("domemaster", w=50, h=50, shader={"fov_angle": fov_angle})
    _, d = rays_at(c, [25.0, 25.0 + 12.5, 25.0, 25.0 + 25 * (1 - 1e-9)], [25.0, 25.0, 12.5, 25.0])
    np.testing.assert_allclose(d[0], [0, 0, -1], atol=1e-12)                       # centre: forward
    half = np.radians(fov_angle) / 2
    assert angle(d[1:2], [0, 0, -1])[0] == pytest.approx(half / 2, abs=1e-9)       # r = 1/2
    assert d[1, 0] > 0 and abs(d[1, 1]) < 1e-12                                    # right of centre: +X
    assert angle(d[2:3], [0, 0, -1])[0] == pytest.approx(half / 2, abs=1e-9) and d[2, 1] > 0  # above: +Y
    assert angle(d[3:4], [0, 0, -1])[0] == pytest.approx(min(half, np.pi), abs=1e-6)  # circle edge: fov/2


def test_domemaster_outside_the_circle_is_black() -> None:
    c = cam("domemaster", w=40, h=40, shader={"fov_angle": 180.0})
    wgt = c.coverage()
    assert wgt[0, 0] == 0 and wgt[-1, -1] == 0 and wgt[0, -1] == 0 and wgt[20, 20] == 1
    yy, xx = np.mgrid[0:40, 0:40] + 0.5
    r = np.hypot(xx - 20, yy - 20) / 20
    assert (wgt[r > 1 + 1 / 20 * 1.5] == 0).all() and (wgt[r < 1 - 1 / 20 * 1.5] == 1).all()
    assert wgt.sum() == pytest.approx(np.pi * 20 ** 2, rel=0.01)       # the circle's area in pixels
    # rendered: a uniform dome light fills the circle, the corners stay exactly zero
    s = base(16, 16)
    s.add("DomemasterStereo", "lens", {"camera": 0, "fov_angle": 180.0})
    s.add("LightDome", "dome", {"color": Color(1, 1, 1), "dome_spherical": 1})
    cs = compile_scene(s)
    assert not any("not a plugin vrtools knows" in m for m in cs.warnings.messages)
    img = render_compiled(cs, spp=1).image
    assert img[0, 0].max() == 0 and img[8, 8].min() == pytest.approx(1.0)


def test_domemaster_every_layer_is_black_outside_the_circle() -> None:
    """Outside the circle no ray is traced: beauty, variance, alpha, albedo and normal are 0 and Z
    is inf (nothing hit) in every pixel there; at the edge the layers are the samples inside (alpha =
    the pixel's covered fraction within the noise of 64 samples)."""
    s = base(32, 32, cam=Transform(np.eye(3), (0, 0, 0)))
    s.add("DomemasterStereo", "lens", {"camera": 0, "fov_angle": 180.0})
    v, f = plane(50.0)
    add_mesh(s, "wall", v, f, "BRDFDiffuse", {"color": color(0.5)}, Transform(np.eye(3), (0, 0, -2)))
    s.add("LightDome", "dome", {"color": Color(1, 1, 1), "dome_spherical": 1})
    cs = compile_scene(s)
    res = render_compiled(cs, spp=64, seed=2)
    cov = cs.camera.coverage()
    out = cov == 0
    assert out.sum() > 150
    for name, layer in (("beauty", res.image), ("variance", res.variance), ("alpha", res.aovs["alpha"]),
                        ("albedo", res.aovs["albedo"]), ("normal", res.aovs["normal"])):
        assert np.all(layer[out] == 0), name
    assert np.all(np.isinf(res.aovs["depth"][out])) and np.all(res.spp[out] == 64)
    yy, xx = np.mgrid[0:32, 0:32] + 0.5
    inside = np.hypot(xx - 16, yy - 16) < 16 - 1.5          # whole pixels inside the circle
    assert np.all(res.aovs["alpha"][inside] == 1) and res.image[inside].min() > 0
    edge = (cov > 0) & (cov < 1)
    a = res.aovs["alpha"][..., 0][edge]
    assert np.abs(a - cov[edge]).max() < 4.5 * np.sqrt(0.25 / 64) + 1 / 16 and abs((a - cov[edge]).mean()) < 0.03


def test_latlong_mono_and_zenith_mode() -> None:
    c = cam("latlong", w=72, h=36, shader={"fov_horiz_angle": 360.0, "fov_vert_angle": 180.0})
    _, d = rays_at(c, [36.0, 0.0, 54.0, 36.0], [18.0, 18.0, 18.0, 0.0])
    np.testing.assert_allclose(d, [[0, 0, -1], [0, 0, 1], [1, 0, 0], [0, 1, 0]], atol=1e-12)
    z = cam("latlong", w=72, h=36, shader={"fov_horiz_angle": 360.0, "fov_vert_angle": 180.0, "zenith_mode": 1})
    _, e = rays_at(z, [36.0, 36.0, 54.0], [0.0, 18.0, 18.0])
    np.testing.assert_allclose(e[0], [0, 0, -1], atol=1e-12)     # top row: the pole on the camera's -Z
    np.testing.assert_allclose(e[1], [0, -1, 0], atol=1e-12)     # middle row: the horizon
    np.testing.assert_allclose(e[2], [1, 0, 0], atol=1e-12)


@pytest.mark.parametrize("proj", ["domemaster", "latlong"])
@pytest.mark.parametrize("eye", [1, 2])
def test_stereo_eyes_offset_and_toed_in(proj: str, eye: int) -> None:
    sep, par = 6.5, 300.0
    c = cam(proj, w=40, h=40, shader={"camera": eye, "separation": sep, "parallax_distance": par,
                                      "fov_angle": 180.0, "poles_corr": 0})
    o, d = rays_at(c, [20.0, 30.0], [20.0, 20.0])
    sign = -1.0 if eye == 1 else 1.0
    np.testing.assert_allclose(o[0], [sign * sep / 2, 0, 0], atol=1e-12)         # half the separation
    want = np.array([-sign * sep / 2, 0, -par])
    np.testing.assert_allclose(d[0], want / np.linalg.norm(want), atol=1e-12)    # toed in to parallax
    mono = cam(proj, w=40, h=40, shader={"fov_angle": 180.0})
    _, dm = rays_at(mono, [30.0], [20.0])
    hit = o[1] + d[1] * par / (d[1] @ dm[0])                                     # along the mono ray
    np.testing.assert_allclose(hit, dm[0] * par, atol=1e-9)      # both eyes converge at the parallax distance
    assert np.linalg.norm(o[1]) == pytest.approx(sep / 2)        # the head turned with the view


# ------------------------------------------------------------------------------------ depth of field

def test_thin_lens_focus_plane_sharp_and_circle_of_confusion() -> None:
    lens = Lens(radius=0.2, focus=5.0)
    c = cam(w=32, h=32, fov=np.radians(40), lens=lens)
    n = 20000
    u = np.random.default_rng(3).random((n, 2))
    o, d = rays_at(c, np.full(n, 21.3), 9.7, lens=u)
    _, d0 = rays_at(cam(w=32, h=32, fov=np.radians(40)), [21.3], [9.7])

    def at_depth(z: float) -> np.ndarray:
        return o + d * ((-z - o[:, 2]) / d[:, 2])[:, None]
    focus = at_depth(5.0)
    np.testing.assert_allclose(focus, np.broadcast_to(d0[0] * 5.0 / -d0[0, 2], focus.shape), atol=1e-12)
    far = at_depth(10.0)
    centre = d0[0] * 10.0 / -d0[0, 2]
    r = np.linalg.norm(far - centre, axis=1)
    coc = circle_of_confusion(lens, 10.0)
    assert coc == pytest.approx(0.2)
    assert r.max() <= coc * (1 + 1e-9) and r.max() > coc * 0.99
    # uniform over the disk: r^2 ~ U(0, coc^2), mean coc^2/2 with standard error coc^2/sqrt(12 n)
    assert abs((r ** 2).mean() - coc ** 2 / 2) < 5 * coc ** 2 / np.sqrt(12 * n)
    assert np.linalg.norm(o[:, :2], axis=1).max() <= 0.2 + 1e-12 and np.allclose(o[:, 2], 0)


def test_polygon_aperture_inside_and_uniform() -> None:
    n, sides, rot = 60000, 6, 0.3
    p = polygon_sample(np.random.default_rng(1).random((n, 2)), sides, rot)
    a = rot + 2 * np.pi * np.arange(sides) / sides
    vert = np.stack([np.cos(a), np.sin(a)], axis=1)
    edge = np.roll(vert, -1, axis=0) - vert
    rel = p[:, None, :] - vert[None, :, :]
    cross = edge[None, :, 0] * rel[..., 1] - edge[None, :, 1] * rel[..., 0]
    assert (cross >= -1e-12).all()                                          # inside every edge
    # uniform density: points in the inscribed circle of radius cos(pi/n) versus the area ratio
    frac = (np.linalg.norm(p, axis=1) < np.cos(np.pi / sides)).mean()
    want = np.pi * np.cos(np.pi / sides) ** 2 / (0.5 * sides * np.sin(2 * np.pi / sides))
    assert abs(frac - want) < 5 * np.sqrt(want * (1 - want) / n)


def test_camera_physical_dof_aperture_in_scene_units() -> None:
    s = base(16, 16)
    s.add("SettingsUnitsInfo", "units", {"meters_scale": 0.01})
    s.add("CameraPhysical", "pc", {"use_dof": 1, "focal_length": 50.0, "f_number": 2.0, "specify_focus": 1,
                                   "focus_distance": 123.0, "exposure": 0})
    lens = compile_scene(s).camera.lens
    assert lens is not None and lens.radius == pytest.approx(1.25) and lens.focus == 123.0  # 25 mm = 2.5 cm
    s2 = base(16, 16)
    s2.add("SettingsCameraDof", "dof", {"on": 1, "aperture": 3.0, "focal_dist": 40.0, "sides_on": 1,
                                        "sides_num": 7, "rotation": 90.0})
    l2 = compile_scene(s2).camera.lens
    assert l2 is not None and l2.radius == 1.5 and l2.focus == 40.0 and l2.blades == 7
    assert l2.rotation == pytest.approx(np.pi / 2)


# ------------------------------------------------------------------------------------ exposure, fov

def test_exposure_factor_formula_and_render_scale() -> None:
    k = physical_exposure(8.0, 1 / 125, 100.0)
    assert k == pytest.approx((1 / 125) * 100 / (120 * 64))
    assert k == pytest.approx(ev_exposure(np.log2(64 * 125 * 100 / 100)))     # same scale as EV100
    wb = np.array([0.5, 0.5, 1.0])
    g = white_balance_gain(wb)
    rec709 = np.array([0.2126, 0.7152, 0.0722])
    assert (g * wb).std() == pytest.approx(0) and rec709 @ (g * wb) == pytest.approx(rec709 @ wb)
    assert g[0] > g[2]                                          # a blue white balance warms the image
    s = base(8, 8)
    s.add("LightDome", "dome", {"color": Color(0.7, 0.7, 0.7), "dome_spherical": 1})
    s.add("CameraPhysical", "pc", {"f_number": 8.0, "shutter_speed": 125.0, "ISO": 100.0, "vignetting": 0.0})
    cs = compile_scene(s)
    np.testing.assert_allclose(cs.exposure, 683.0 * k)          # the film holds image units: 683 cd/m^2 each
    plain = base(8, 8)
    plain.add("LightDome", "dome", {"color": Color(0.7, 0.7, 0.7), "dome_spherical": 1})
    a = render_compiled(cs, spp=2, seed=5).image
    b = render_compiled(compile_scene(plain), spp=2, seed=5).image
    assert b.min() == pytest.approx(0.7)
    np.testing.assert_allclose(a, b * 683.0 * k, rtol=1e-12)
    s["pc"]["exposure"] = 2
    s["pc"]["exposure_value"] = 3.0
    assert compile_scene(s).exposure == pytest.approx(np.full(3, 683.0 / (1.2 * 8)))


def test_physical_camera_exposes_the_sun_in_image_units() -> None:
    """The sunny-16 rule (f/16, 1/100 s, ISO 100 in noon sun) exposes a grey sunlit surface as a mid
    tone: the photographic relation takes cd/m^2, the sun's radiance is in image units of 683 cd/m^2."""
    from vrtools import Vector
    from vrtools.render import render_scene
    from vrtools.render.sky import LUMENS_PER_UNIT, SunParams, sun_normal_irradiance
    from .scenes import add_mesh, color
    s = base(8, 8, gi=False, cam=Transform(np.eye(3), (0, 0, 5)), ortho_width=1.0)
    add_mesh(s, "plane", np.array([[-2, -2, 0], [2, -2, 0], [2, 2, 0], [-2, 2, 0]]), np.array([0, 1, 2, 0, 2, 3]),
             "BRDFDiffuse", {"color": color(0.5)})
    s.add("SunLight", "sun", {"up_vector": Vector(0, 0, 1)})                 # noon sun, intensity 1
    s.add("CameraPhysical", "pc", {"f_number": 16.0, "shutter_speed": 100.0, "ISO": 100.0, "vignetting": 0.0})
    img = render_scene(s, spp=2, seed=0).image
    e = sun_normal_irradiance(SunParams(to_sun=np.array([0.0, 0.0, 1.0]), up=np.array([0.0, 0.0, 1.0])))
    luminance_cd = 0.5 / np.pi * e * LUMENS_PER_UNIT                          # ~1e4 cd/m^2
    np.testing.assert_allclose(img.mean(axis=(0, 1)), luminance_cd * physical_exposure(16.0, 0.01, 100.0),
                               rtol=1e-4)
    assert 0.2 < float(img.mean()) < 1.0, img.mean()                          # a mid tone, neither black nor burnt


def test_vignetting_cos4_and_physical_fov_zoom() -> None:
    s = base(20, 20, fov=np.radians(90))
    s.add("CameraPhysical", "pc", {"vignetting": 1.0, "zoom_factor": 1.0})
    w = compile_scene(s).camera.pixel_weight()
    t = np.tan(np.radians(45))
    corner = np.array([(-1 + 1 / 20) * t, (1 - 1 / 20) * t, -1.0])
    assert w[0, 0] == pytest.approx((1 / np.linalg.norm(corner)) ** 4)
    assert w[10, 10] == pytest.approx(1.0, abs=0.01)
    for k, v in {"specify_fov": 1, "fov": np.radians(60), "zoom_factor": 2.0}.items():
        s["pc"][k] = v
    c = compile_scene(s).camera
    assert np.tan(c.fov / 2) == pytest.approx(np.tan(np.radians(30)) / 2)


def test_other_types_warn_and_named_camera() -> None:
    s = base(8, 8)
    s.add("SettingsCamera", "sc", {"type": 5})
    s.add("RenderView", "cam2", {"transform": Transform(np.eye(3), (1, 2, 3)), "fov": 0.5})
    cs = compile_scene(s, camera="cam2")
    assert any("type 5 rendered as a pinhole" in m for m in cs.warnings.messages)
    assert cs.camera.projection == "pinhole" and cs.camera.fov == 0.5
    np.testing.assert_allclose(cs.camera.origin + cs.center, [1, 2, 3])
    with pytest.raises(ValueError):
        compile_scene(s, camera="nope")


@pytest.mark.skipif(not CORPUS.is_dir(), reason="corpus not present")
@pytest.mark.parametrize("name", ["DomemasterStereo_Boxworld_center", "LatLongStereo_Boxworld_right"])
def test_corpus_lens_shader_scenes_render(name: str) -> None:
    import vrtools
    scene = vrtools.load(str(CORPUS / f"{name}.vrscene"))
    cs = compile_scene(scene, width=24, base_dir=str(CORPUS))
    assert cs.camera.projection == ("domemaster" if name.startswith("Dome") else "latlong")
    assert not any("not a plugin vrtools knows" in m for m in cs.warnings.messages)
    res = render_compiled(cs, spp=2)
    lum = res.image.mean(axis=2)
    hit = np.isfinite(res.aovs["depth"][..., 0]) & (res.aovs["alpha"][..., 0] > 0)
    inside = cs.camera.coverage() == 1
    assert (hit & inside).mean() > 0.3                 # the boxworld geometry is seen
    assert lum[hit & inside].max() > 0 and np.isfinite(lum).all()   # and lit: no longer all zero
    if cs.camera.projection == "domemaster":
        assert lum[0, 0] == 0 and lum[-1, -1] == 0     # outside the dome circle


def test_lens_positions_are_low_discrepancy_over_passes():
    """The render loop's (pixel, lens) samples of one pixel over 256 passes: every 2-D projection
    (pixel, lens, and each pixel dimension against each lens dimension) puts 2 to 7 of the 256
    points in each cell of an 8 x 8 grid; independent samples leave empty cells and reach 9 in a
    typical cell maximum (7 or more in 99% of seeds)."""
    from vrtools.render.parallel import camera_u
    for seed in range(5):
        u = camera_u(seed, np.full(256, 1234 + seed), np.arange(256))
        pix, lens = u[:, :2], u[:, 2:]
        for a in (pix[:, 0], pix[:, 1]):
            for b in (lens[:, 0], lens[:, 1]):
                for pts in (np.stack([a, b], 1), pix, lens):
                    counts = np.histogram2d(pts[:, 0], pts[:, 1], bins=8, range=[[0, 1], [0, 1]])[0]
                    assert 2 <= counts.min() and counts.max() <= 7, (seed, counts)


def test_renderview_clipping_planes():
    """clipping=1: a plane in front of the near clipping plane is not seen (the one behind it is),
    and with the far plane before the back plane the camera sees the background."""
    from vrtools.render import render_scene
    from .scenes import add_mesh, color, plane

    def scene(near: float, far: float):
        s = base(8, 8, ortho_width=1.0)       # camera at z=5 looking down -Z
        v, f = plane(5.0)
        add_mesh(s, "front", v, f, "BRDFLight", {"color": color(1.0)}, Transform(np.eye(3), (0, 0, 3)))
        add_mesh(s, "back", v, f, "BRDFLight", {"color": color(0.25)}, Transform(np.eye(3), (0, 0, 0)))
        s.add("SettingsEnvironment", "env", {"bg_color": color(0.5)})
        s["cam"]["clipping"] = 1
        s["cam"]["clipping_near"] = near
        s["cam"]["clipping_far"] = far
        return s
    img = lambda s: render_scene(s, spp=1, seed=0).image
    np.testing.assert_allclose(img(scene(0.1, 100.0)), 1.0)      # both planes inside: the front one
    np.testing.assert_allclose(img(scene(3.0, 100.0)), 0.25)     # front plane (2 away) clipped
    np.testing.assert_allclose(img(scene(3.0, 4.0)), 0.5)        # back plane (5 away) beyond far
    s = scene(3.0, 100.0)
    s["cam"]["clipping"] = 0
    np.testing.assert_allclose(img(s), 1.0)                      # clipping off: planes ignored
