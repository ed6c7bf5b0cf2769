"""Renders with known answers at fixed seeds; tolerances from the estimated variance of the mean."""

from __future__ import annotations

import numpy as np
import pytest

from vrtools import Color, Transform
from vrtools.render import render_scene

from .scenes import add_mesh, base, color, furnace, icosphere, lit_floor
from .stats import Z, check_mean, check_pixels, mean_se, pix_avg, pixel_grid, polygon_irradiance

@pytest.mark.parametrize("brdf_type,brdf", [
    ("BRDFDiffuse", {"color": color(1.0)}),
    ("BRDFVRayMtl", {"diffuse": color(1.0)}),
    ("BRDFVRayMtl", {"diffuse": color(1.0), "reflect": color(1.0), "fresnel": 1, "fresnel_ior": 1.5,
                     "fresnel_ior_lock": 0}),
    ("BRDFVRayMtl", {"diffuse": color(1.0), "reflect": color(0.2), "refract": color(0.5), "refract_ior": 1.4}),
    ("BRDFVRayMtl", {"diffuse": color(0.0), "reflect": color(1.0), "refract": color(1.0), "fresnel": 1,
                     "refract_ior": 1.5}),
    ("BRDFVRayMtl", {"diffuse": color(0.0), "reflect": color(1.0)}),
    ("BRDFMirror", {"color": color(1.0)}),
    ("BRDFGlass", {"color": color(1.0), "ior": 1.5}),
])
def test_white_furnace_lobes(brdf_type, brdf):
    """A lossless material under a uniform dome vanishes: every pixel has the dome's radiance."""
    res = render_scene(furnace(brdf_type, brdf), spp=32, seed=1)
    assert res.summary.nonfinite == 0
    check_mean(res, 0.5, rel_bias=2e-3)
    check_pixels(res, np.full(res.image.shape[:2], 0.5), rel_bias=2e-3)


def test_glossy_ggx_furnace_loses_little_and_never_gains():
    """Single-scattering GGX loses some energy at high roughness but must never exceed the dome."""
    for gloss, lo in ((0.8, 0.97), (0.5, 0.9)):
        res = render_scene(furnace("BRDFVRayMtl", {"diffuse": color(0.0), "reflect": color(1.0),
                                                   "reflect_glossiness": gloss}), spp=32, seed=2)
        mean, se = mean_se(res)
        assert mean <= 0.5 + Z * se
        assert mean >= 0.5 * lo


def test_grey_furnace_diffuse():
    """albedo 0.5 convex sphere in dome L: L * 0.5 on the sphere (one bounce sees only the dome)."""
    s = furnace("BRDFDiffuse", {"color": color(0.5)}, dome=1.0, size=16)
    res = render_scene(s, spp=32, seed=3)
    c = res.image.shape[0] // 2
    mask = np.zeros(res.image.shape[:2], bool)
    mask[c - 3:c + 3, c - 3:c + 3] = True
    check_mean(res, 0.5, rel_bias=2e-3, mask=mask)


@pytest.mark.parametrize("gi,expected", [(True, 1.0), (False, 0.5)])
def test_interior_sphere_point_light(gi, expected):
    """pbrt's test: Kd 0.5 sphere seen from inside, point light of intensity pi at the centre:
    0.5 direct, 1.0 with all bounces. Tessellation (5120 faces) biases direct light by < 0.3%."""
    s = base(16, 16, gi=gi, cam=Transform(np.eye(3), (0, 0, 0)), fov=1.2)
    v, f = icosphere(4)
    add_mesh(s, "ball", v, f, "BRDFDiffuse", {"color": color(0.5)})
    s.add("LightOmni", "pt", {"transform": Transform(np.eye(3), (0, 0, 0)), "intensity": float(np.pi)})
    res = render_scene(s, spp=24, seed=4)
    check_mean(res, expected, rel_bias=4e-3)


def test_point_light_over_plane_cos_over_d2():
    h, inten, n, w = 1.0, 7.0, 32, 4.0
    s = lit_floor("LightOmni", {"transform": Transform(np.eye(3), (0, 0, h)), "intensity": inten}, h, n, w)
    res = render_scene(s, spp=16, seed=5)
    x, y = pixel_grid(n, w)
    e = inten * h / (h * h + x * x + y * y) ** 1.5           # I cos / d^2
    expected = pix_avg(e / np.pi, n, 4)
    # delta light: only the pixel jitter varies; the variance estimate bounds it per pixel
    check_pixels(res, expected, rel_bias=3e-3)
    check_mean(res, float(expected.mean()), rel_bias=1e-3)


@pytest.mark.parametrize("disc", [False])
def test_rectangle_light_irradiance_analytic(disc):
    h, a, b, L, n, w = 0.7, 0.5, 0.3, 3.0, 24, 3.0
    s = lit_floor("LightRectangle", {"transform": Transform(np.eye(3), (0, 0, h)), "u_size": a, "v_size": b,
                                     "intensity": L, "invisible": 1, "is_disc": int(disc)}, h, n, w)
    res = render_scene(s, spp=64, seed=6)
    x, y = pixel_grid(n, w)
    p = np.stack([x, y, np.zeros_like(x)], axis=-1)
    corners = np.array([[-a, -b, h], [a, -b, h], [a, b, h], [-a, b, h]])
    expected = pix_avg(L * polygon_irradiance(p, corners) / np.pi, n, 4)
    check_pixels(res, expected, rel_bias=5e-3, frac=0.985)
    check_mean(res, float(expected.mean()), rel_bias=2e-3)


def test_rectangle_light_one_sided_and_visible():
    """Emits along local -Z only; the camera sees radiance = intensity * color on its face."""
    s = base(8, 8, cam=Transform(np.eye(3), (0, 0, -3)) , fov=0.3)   # looking down -Z from below: back side
    s.add("LightRectangle", "L", {"transform": Transform(np.eye(3), (0, 0, -5)), "u_size": 2.0, "v_size": 2.0,
                                  "intensity": 2.0, "color": Color(1.0, 0.5, 0.25)})
    res = render_scene(s, spp=2, seed=0)
    assert np.allclose(res.image, 0.0)
    s2 = base(8, 8, cam=Transform(np.diag([1.0, -1.0, -1.0]), (0, 0, -8)), fov=0.3)  # looking up +Z at its face
    s2.add("LightRectangle", "L", {"transform": Transform(np.eye(3), (0, 0, -5)), "u_size": 2.0, "v_size": 2.0,
                                   "intensity": 2.0, "color": Color(1.0, 0.5, 0.25)})
    res2 = render_scene(s2, spp=2, seed=0)
    assert np.allclose(res2.image, [2.0, 1.0, 0.5])


def test_sphere_light_irradiance():
    """A sphere light of radiance L irradiates a facing point at distance d like pi L r^2 / d^2."""
    h, r, L, n, w = 2.0, 0.3, 5.0, 16, 0.2
    s = lit_floor("LightSphere", {"transform": Transform(np.eye(3), (0, 0, h)), "radius": r, "intensity": L,
                                  "invisible": 1}, h, n, w)
    s["cam"]["transform"] = Transform(np.eye(3), (0, 0, 1.0))
    res = render_scene(s, spp=32, seed=7)
    e = np.pi * L * r * r / (h * h)   # exact on the axis; the 0.2-wide view varies < 0.5 %
    check_mean(res, e / np.pi, rel_bias=5e-3)


def test_directional_light():
    s = lit_floor("LightDirect", {"transform": Transform(np.eye(3), (0, 0, 1)), "intensity": 2.0}, 1.0, 8, 1.0)
    res = render_scene(s, spp=2, seed=0)
    assert np.allclose(res.image, 2.0 / np.pi, rtol=1e-6)
