"""Environment lighting: importance sampling, the spherical-map convention, textured domes,
SettingsEnvironment GI, sun and sky. Tolerances come from sample counts or the render's variance."""

from __future__ import annotations

import os

import numpy as np
import pytest

from vrtools import Color, PluginRef, Transform
from vrtools.render import render_scene
from vrtools.render.environment import dir_to_uv, image_environment, uv_to_dir
from vrtools.render.sky import LUMENS_PER_UNIT, Sky, SunParams, sun_normal_irradiance

from .scenes import add_mesh, base, color, furnace
from .stats import Z, chi2_crit
CORPUS = "/work/shared/corpus/vrscene/domemaster"


def _sphere_grid(n_theta: int, n_phi: int) -> tuple[np.ndarray, np.ndarray]:
    """Midpoint quadrature over the sphere: unit directions and their solid angles."""
    th = (np.arange(n_theta) + 0.5) * np.pi / n_theta
    ph = (np.arange(n_phi) + 0.5) * 2 * np.pi / n_phi
    t, p = np.meshgrid(th, ph, indexing="ij")
    d = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], -1).reshape(-1, 3)
    dw = (np.sin(t) * (np.pi / n_theta) * (2 * np.pi / n_phi)).reshape(-1)
    return d, dw


def _table(h: int = 8, w: int = 16, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    img = rng.lognormal(0.0, 1.0, (h, w, 3))
    img[1] = 0.0                      # a black row: must get (almost) no samples
    img[5, 3] = 40.0                  # a hot texel
    return img


def test_equirect_convention():
    """u = 0.5 looks along +X, u = 0.25 along +Y, u = 0.75 along -Y, the seam is -X, top row +Z."""
    u = np.array([0.5, 0.25, 0.75, 0.0, 0.3])
    v = np.array([0.5, 0.5, 0.5, 0.5, 0.0])
    d = uv_to_dir(u, v)
    np.testing.assert_allclose(d[:4], [[1, 0, 0], [0, 1, 0], [0, -1, 0], [-1, 0, 0]], atol=1e-12)
    np.testing.assert_allclose(d[4], [0, 0, 1], atol=1e-12)
    rng = np.random.default_rng(1)
    q = rng.normal(size=(100, 3))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    np.testing.assert_allclose(uv_to_dir(*dir_to_uv(q)), q, atol=1e-12)


@pytest.mark.parametrize("up", [None, np.array([0.3, 0.2, 0.93])])
def test_pdf_integrates_to_one(up):
    env = image_environment(_table(), up=up)
    d, dw = _sphere_grid(8 * 24, 16 * 24)          # 24 x 24 quadrature points per texel
    total = float((env.pdf(d) * dw).sum())
    assert abs(total - 1.0) < 2e-3, total
    if up is not None:                             # nothing sampled where the hemisphere is empty
        below = d @ (up / np.linalg.norm(up)) < -0.6     # farther than a texel diagonal
        assert env.pdf(d[below]).max() == 0.0


def test_sample_histogram_chi_square_and_pdf_consistency():
    env = image_environment(_table())
    n = 200_000
    rng = np.random.default_rng(7)
    wi, pdf = env.sample(rng.random(n), rng.random(n))
    np.testing.assert_allclose(np.linalg.norm(wi, axis=1), 1.0, atol=1e-9)
    np.testing.assert_allclose(pdf, env.pdf(wi), rtol=1e-6)     # sample() and pdf() agree
    u, v = dir_to_uv(wi)
    h, w = 8, 16
    cells = np.clip((v * h).astype(int), 0, h - 1) * w + np.clip((u * w).astype(int), 0, w - 1)
    obs = np.bincount(cells, minlength=h * w)
    d, dw = _sphere_grid(h * 16, w * 16)
    ud, vd = dir_to_uv(d)
    cd = np.clip((vd * h).astype(int), 0, h - 1) * w + np.clip((ud * w).astype(int), 0, w - 1)
    expected = n * np.bincount(cd, weights=env.pdf(d) * dw, minlength=h * w)
    big = expected > 5
    chi2 = float((((obs - expected) ** 2)[big] / expected[big]).sum())
    assert chi2 < chi2_crit(int(big.sum()) - 1), chi2
    assert obs[w:2 * w].sum() < 1e-2 * n          # the black row gets only the small floor


def _write_exr(path: str, img: np.ndarray) -> None:
    import OpenImageIO as oiio
    spec = oiio.ImageSpec(img.shape[1], img.shape[0], 3, oiio.FLOAT)
    out = oiio.ImageOutput.create(path)
    out.open(path, spec)
    out.write_image(np.ascontiguousarray(img, np.float32))
    out.close()


def _add_env_bitmap(s, path: str, name: str = "envtex", uvw: np.ndarray | None = None) -> PluginRef:
    s.add("BitmapBuffer", f"{name}_buf", {"file": path, "color_space": 0})
    params = {"mapping_type": "spherical"}
    if uvw is not None:
        from vrtools.parse import Matrix
        params["uvw_matrix"] = Matrix(uvw)
    s.add("UVWGenEnvironment", f"{name}_uvw", params)
    s.add("TexBitmap", name, {"bitmap": PluginRef(f"{name}_buf"), "uvwgen": PluginRef(f"{name}_uvw")})
    return PluginRef(name)


def _frame(n: np.ndarray) -> np.ndarray:
    a = np.array([1.0, 0, 0]) if abs(n[0]) < 0.9 else np.array([0, 1.0, 0])
    t1 = np.cross(a, n)
    t1 /= np.linalg.norm(t1)
    return np.stack([t1, np.cross(n, t1), n], axis=1)       # columns: t1, t2, n


@pytest.mark.parametrize("via", ["dome", "gi"])
def test_bright_texel_lights_plane_from_its_direction(tmp_path, via):
    h, w, row, col, L = 8, 16, 2, 4, 50.0
    img = np.zeros((h, w, 3))
    img[row, col] = L
    path = str(tmp_path / "one.exr")
    _write_exr(path, img)
    n = uv_to_dir(np.array([(col + 0.5) / w]), np.array([(row + 0.5) / h]))[0]   # texel centre direction
    fr = _frame(n)
    s = base(8, 8, gi=True, cam=Transform(fr, tuple(5 * n)), ortho_width=1.0)
    quad = np.array([[-2, -2, 0], [2, -2, 0], [2, 2, 0], [-2, 2, 0]]) @ fr.T
    add_mesh(s, "plane", quad, np.array([0, 1, 2, 0, 2, 3]), "BRDFDiffuse", {"color": color(0.5)})
    tex = _add_env_bitmap(s, path)
    if via == "dome":
        s.add("LightDome", "dome", {"use_dome_tex": 1, "dome_tex": tex, "dome_spherical": 1, "invisible": 1})
    else:
        s.add("SettingsEnvironment", "env", {"gi_tex": tex, "bg_color": Color(0, 0, 0)})
    res = render_scene(s, spp=16, seed=3)
    # expected: rho/pi * L * integral over the texel of cos(angle to n), by fine quadrature
    d, dw = _sphere_grid(h * 64, w * 64)
    u, v = dir_to_uv(d)
    inside = ((v * h).astype(int) == row) & ((u * w).astype(int) == col)
    e = L * float((np.maximum(d[inside] @ n, 0.0) * dw[inside]).sum())
    expected = 0.5 / np.pi * e
    mean = res.image.mean(axis=(0, 1))
    se = np.sqrt(res.variance.sum(axis=(0, 1))) / res.image.shape[0] / res.image.shape[1]
    assert np.all(np.abs(mean - expected) <= Z * se + 0.01 * expected), (mean, expected, se)
    # a mirrored (u -> 1 - u) convention would light the plane at cos ~ 0.06 of this
    assert expected > 0.5 / np.pi * L * 0.1


def _ball_mean(res, rho: float) -> tuple[float, float, np.ndarray, np.ndarray]:
    img = res.image.mean(axis=2)
    alb = res.aovs["albedo"].mean(axis=2)
    ball = alb > rho - 1e-9                       # every sample of the pixel hit the ball
    sky = alb == 0.0                              # no sample did
    n = ball.sum()
    return float(img[ball].mean()), float(np.sqrt(res.variance.mean(axis=2)[ball].sum()) / n), img[sky], ball


@pytest.mark.parametrize("brdf_type,brdf,rho,expected", [
    ("BRDFDiffuse", {"color": color(0.8)}, 0.8, 0.4),                 # convex diffuse: rho * L exactly
    ("BRDFVRayMtl", {"diffuse": color(1.0), "reflect": color(1.0), "reflect_glossiness": 0.6,
                     "fresnel": 1, "fresnel_ior": 1.5, "fresnel_ior_lock": 0}, 1.0, None),
])
def test_textured_constant_dome_equals_constant_dome(tmp_path, brdf_type, brdf, rho, expected):
    path = str(tmp_path / "grey.exr")
    _write_exr(path, np.full((8, 16, 3), 0.5))
    res_c = render_scene(furnace(brdf_type, brdf, dome=0.5, size=16), spp=16, seed=4)
    s = furnace(brdf_type, brdf, dome=1.0, size=16)
    tex = _add_env_bitmap(s, path)
    dome = s["dome"]
    dome["use_dome_tex"] = 1
    dome["dome_tex"] = tex
    res_t = render_scene(s, spp=16, seed=5)
    mc, sc, skyc, _ = _ball_mean(res_c, rho)
    mt, st, skyt, _ = _ball_mean(res_t, rho)
    np.testing.assert_allclose(skyc, 0.5, atol=1e-9)                 # the dome itself
    np.testing.assert_allclose(skyt, 0.5, atol=1e-9)
    assert abs(mt - mc) <= Z * np.hypot(sc, st) + 1e-3, (mt, mc, sc, st)
    if expected is not None:
        assert abs(mc - expected) <= Z * sc + 1e-3, (mc, sc)
        assert abs(mt - expected) <= Z * st + 1e-3, (mt, st)


def test_uvw_matrix_rotates_the_map(tmp_path):
    img = np.zeros((8, 16, 3))
    img[2, 4] = 1.0
    env = image_environment(img)
    rot = np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]])     # 90 deg about Z
    d0 = uv_to_dir(np.array([4.5 / 16]), np.array([2.5 / 8]))
    env_r = image_environment(img, rot=rot)
    assert env.radiance(d0)[0, 0] == 1.0
    assert env_r.radiance(d0 @ rot)[0, 0] == 1.0            # world dir r^T d0 maps to the texel


def _sun(elev_deg: float, **kw) -> SunParams:
    e = np.radians(elev_deg)
    return SunParams(to_sun=np.array([np.cos(e), 0.0, np.sin(e)]), up=np.array([0.0, 0.0, 1.0]), **kw)


def test_cie_overcast_horizontal_illuminance_and_zenith_ratio():
    sky = Sky(_sun(40.0, sky_model=2, horiz_illum=25000.0), intensity_multiplier=1.0)
    d, dw = _sphere_grid(400, 800)
    upper = d[:, 2] > 0
    e = (sky.radiance(d[upper]) * (d[upper, 2] * dw[upper])[:, None]).sum(axis=0)
    np.testing.assert_allclose(e, 25000.0 / LUMENS_PER_UNIT, rtol=2e-3)
    zen = sky.radiance(np.array([[0.0, 0, 1]]))[0, 0]
    hor = sky.radiance(np.array([[0.0, 1, 0]]))[0, 0]
    assert abs(zen / hor - 3.0) < 2e-3, zen / hor
    clear = Sky(_sun(40.0, sky_model=1, horiz_illum=12000.0))
    e2 = (clear.radiance(d[upper]) * (d[upper, 2] * dw[upper])[:, None]).sum(axis=0)
    np.testing.assert_allclose(e2, 12000.0 / LUMENS_PER_UNIT, rtol=5e-3)


def test_sun_irradiance_falls_towards_horizon_and_noon_level():
    elevs = [90, 60, 30, 15, 5, 2]
    normal = np.array([sun_normal_irradiance(_sun(e)) for e in elevs])
    horiz = normal * np.sin(np.radians(elevs))[:, None]
    assert np.all(np.diff(normal @ [0.2126, 0.7152, 0.0722]) < 0)
    assert np.all(np.diff(horiz, axis=0) < 0)
    noon = float(normal[0] @ [0.2126, 0.7152, 0.0722])
    assert 100.0 < noon < 160.0, noon              # ~0.9 x 128 klx / 683 lm per unit
    red_blue = normal[:, 0] / normal[:, 2]
    assert np.all(np.diff(red_blue) > 0)           # redder towards the horizon
    assert np.all(sun_normal_irradiance(_sun(-3)) == 0)


def test_sunlight_on_plane_matches_irradiance():
    s = base(8, 8, gi=False, cam=Transform(np.eye(3), (0, 0, 5)), ortho_width=1.0)
    add_mesh(s, "plane", np.array([[-2, -2, 0], [2, -2, 0], [2, 2, 0], [-2, 2, 0]]), np.array([0, 1, 2, 0, 2, 3]),
             "BRDFDiffuse", {"color": color(0.5)})
    s.add("SunLight", "sun", {"intensity_multiplier": 0.01, "up_vector": __import__("vrtools").Vector(0, 0, 1)})
    res = render_scene(s, spp=4, seed=0)
    e = sun_normal_irradiance(_sun(90.0, intensity_multiplier=0.01))
    np.testing.assert_allclose(res.image.mean(axis=(0, 1)), 0.5 / np.pi * e, rtol=1e-4)
    assert not any("SunLight" in x and "approximated as a directional" in x for x in res.compiled.warnings.messages)


@pytest.mark.skipif(not os.path.isdir(CORPUS), reason="corpus not present")
@pytest.mark.parametrize("name", ["DomemasterStereo_Boxworld_center", "LatLongStereo_Boxworld_right",
                                  "vray2_DomemasterStereo"])
def test_domemaster_corpus_not_black(name):
    from vrtools.parse import load
    scene = load(os.path.join(CORPUS, name + ".vrscene"))
    res = render_scene(scene, width=48, height=48, spp=8, seed=0, base_dir=CORPUS)
    mean = np.array(res.summary.mean)
    print(name, "mean", mean, "nonfinite", res.summary.nonfinite)
    assert np.isfinite(res.image).all()
    assert mean.max() > 1e-3, mean


def test_background_texture_seen_by_camera(tmp_path):
    """A camera looking along +X (u = 0.5, v = 0.5) through a narrow fov sees exactly that texel."""
    img = np.zeros((3, 9, 3))
    img[..., 0] = np.arange(9)[None, :] + 1.0
    img[..., 1] = np.arange(3)[:, None] + 1.0
    path = str(tmp_path / "bg.exr")
    _write_exr(path, img)
    look_x = np.array([[0.0, 0, -1], [-1, 0, 0], [0, 1, 0]])   # columns: cam x, y, z; -z_cam = +X world
    s = base(4, 4, gi=False, cam=Transform(look_x, (0, 0, 0)), fov=0.05)
    s.add("SettingsEnvironment", "env", {"bg_tex": _add_env_bitmap(s, path)})
    res = render_scene(s, spp=2, seed=0)
    np.testing.assert_allclose(res.image[..., 0], 5.0)             # column 4 of 9 (u = 0.5)
    np.testing.assert_allclose(res.image[..., 1], 2.0)             # middle row
