"""The render loop's rounds: several passes per wavefront for small images, chunks traced on a
thread pool, results independent of the thread count and of the chunking's bookkeeping."""

from __future__ import annotations

import os

import numpy as np
import pytest

import vrtools
import vrtools.render as R
from vrtools.render import compile_scene, render_compiled
from vrtools.render.bsdf import affine2, cos_sin_2pi, finite3, max3, mean3, outer, rows, to_world
from vrtools.render.integrator import PassStats

CORNELL = os.path.join(os.path.dirname(__file__), "..", "..", "fixtures", "render", "cornell.vrscene")


def test_image_does_not_depend_on_thread_count(monkeypatch: pytest.MonkeyPatch) -> None:
    cs = compile_scene(vrtools.load(CORNELL), width=48, height=40)   # 1920 px: 3 passes = 2 chunks
    images = []
    for threads in (1, 2):
        monkeypatch.setattr(R, "THREADS", threads)
        res = render_compiled(cs, spp=3, seed=4)
        images.append((res.image, res.aovs["depth"], res.summary.rays))
    assert np.array_equal(images[0][0], images[1][0])
    assert np.array_equal(images[0][1], images[1][1])
    assert images[0][2] == images[1][2]      # the ray counter is exact under threads
    assert images[0][0].mean() > 0


def test_every_pixel_gets_every_pass() -> None:
    cs = compile_scene(vrtools.load(CORNELL), width=20, height=12)
    depth = {}
    for spp in (1, 5, 37):      # 37 passes of 240 px: one round of 8880 rays in 2 chunks
        res = render_compiled(cs, spp=spp, seed=1)
        assert res.summary.spp == spp
        assert np.all(res.spp == spp)
        depth[spp] = res.aovs["depth"][..., 0]
    # the AOVs are sums over passes divided by the sample count: the camera distance of a pixel
    # barely depends on the jitter, so a piece added twice or lost would show as a 2x or 0.5x ratio
    seen = depth[1] > 0
    for spp in (5, 37):
        ratio = np.median(depth[spp][seen] / depth[1][seen])
        assert 0.97 < ratio < 1.03, (spp, ratio)


def test_round_passes_limits() -> None:
    big = R.CHUNK * R.ROUND_CHUNKS
    assert R._round_passes(big, 100, False, 0) == 1               # a full image: one pass per round
    assert R._round_passes(big // 8, 100, False, 0) == 8          # small: several passes per wavefront
    assert R._round_passes(big // 8, 3, False, 0) == 3            # never more than the passes left
    assert R._round_passes(16, 1000, True, 10) == R.MIN_ADAPTIVE_SPP - 10   # stops at the first check
    assert R._round_passes(16, 1000, True, 40) == 10              # then at most a quarter more
    assert R._round_passes(16, 1000, True, 17) == 4
    assert R._round_passes(16, 1000, False, 0, timed=True) == 1      # time limit: grow by a quarter
    assert R._round_passes(16, 1000, False, 40, timed=True) == 10


class _EchoTracer:
    """Stands in for Tracer: radiance and depth = the pixel's index, to check that every piece of
    a round lines pixels up with their own values."""

    def trace(self, px, py, rng, stats, aov, camera_u, wave=None):  # type: ignore[no-untyped-def]
        stats.paths += len(px)
        pix = py * 7 + px
        aov["depth"][:, 0] = pix
        return np.stack([pix.astype(float), camera_u[:, 0], np.zeros(len(px))], axis=1)


def test_round_pieces_line_up() -> None:
    w, h = 7, 5
    shift = np.zeros((w * h, 2))
    active = np.array([0, 3, 4, 10, 11, 12, 20, 34])
    k = 700                                   # 5600 rays: two chunks, cut inside a pass
    pieces = R._trace_round(_EchoTracer(), active, 0, k, w, shift, shift, 0, None)  # type: ignore[arg-type]
    seen = np.zeros(w * h, int)
    paths = 0
    for pix, vals, aov, st in pieces:
        assert len(np.unique(pix)) == len(pix)        # Film.add needs unique pixels
        assert np.array_equal(vals[:, 0], pix) and np.array_equal(aov["depth"][:, 0], pix)
        seen[pix] += 1
        paths += st.paths
    assert np.all(seen[active] == k) and seen.sum() == k * active.size
    assert paths == k * active.size


def test_column_helpers_match_numpy() -> None:
    rng = np.random.default_rng(0)
    a = rng.normal(size=(1000, 3))
    a[5, 1] = np.nan
    a[7, 2] = np.inf
    x, y = rng.random(1000), rng.random(1000)
    c, u, v = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
    np.testing.assert_array_equal(max3(a), a.max(axis=1))
    np.testing.assert_allclose(mean3(a[8:]), a[8:].mean(axis=1), rtol=1e-14)
    np.testing.assert_array_equal(finite3(a), np.isfinite(a).all(axis=1))
    i = rng.integers(0, 1000, 300)
    np.testing.assert_array_equal(rows(a, i), a[i])
    np.testing.assert_array_equal(outer(x, u), x[:, None] * u)
    np.testing.assert_array_equal(outer(x > 0.5, u), np.where((x > 0.5)[:, None], u, 0.0))
    np.testing.assert_allclose(affine2(c, x, u, y, v), c + x[:, None] * u + y[:, None] * v, rtol=0, atol=1e-14)
    n = a[8:] / np.linalg.norm(a[8:], axis=1, keepdims=True)
    local = np.array([0.0, 0.0, 1.0]) + 0 * n
    np.testing.assert_allclose(to_world(local, n), n, atol=1e-15)
    loc = rng.normal(size=n.shape)
    np.testing.assert_allclose(np.linalg.norm(to_world(loc, n), axis=1), np.linalg.norm(loc, axis=1), rtol=1e-13)
    assert PassStats().paths == 0


def test_cos_sin_2pi_matches_numpy() -> None:
    u = np.concatenate([np.random.default_rng(1).random(20000),
                        [0.0, 0.25, 0.5, 0.75, 1.0, 1e-300, 0.5 - 1e-16, 0.5 + 1e-16, 1.0 - 1e-16]])
    c, s = cos_sin_2pi(u)
    np.testing.assert_allclose(c, np.cos(2 * np.pi * u), rtol=0, atol=5e-16)
    np.testing.assert_allclose(s, np.sin(2 * np.pi * u), rtol=0, atol=5e-16)


def test_pixel_slice_only_for_consecutive_runs() -> None:
    from vrtools.render.film import pixel_slice
    assert pixel_slice(np.arange(5, 9)) == slice(5, 9)
    for pix in ([0, 2, 1, 3], [3, 4, 6], [0, 1, 1, 2][:3], [7]):
        got = pixel_slice(np.array(pix))
        if isinstance(got, slice):
            assert list(range(got.start, got.stop)) == pix
        else:
            assert list(got) == pix


def test_cosine_sample_world_is_the_composition() -> None:
    from vrtools.render.bsdf import cosine_sample, cosine_sample_world
    rng = np.random.default_rng(2)
    n = rng.normal(size=(500, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    u1, u2 = rng.random(500), rng.random(500)
    np.testing.assert_allclose(cosine_sample_world(u1, u2, n), to_world(cosine_sample(u1, u2), n), rtol=0, atol=1e-15)


@pytest.mark.parametrize("wave", [None, 97])
def test_regenerated_waves_keep_known_answers(monkeypatch: pytest.MonkeyPatch, wave: int | None) -> None:
    """Path regeneration (tiny waves: many refills per call) keeps a white furnace vanishing into
    its dome and the rectangle light's analytic irradiance on a floor."""
    from vrtools import Transform
    from .scenes import color, furnace, lit_floor
    from .stats import check_mean, check_pixels, pix_avg, pixel_grid, polygon_irradiance
    if wave is not None:
        monkeypatch.setattr(R, "WAVE", wave)
    res = R.render_scene(furnace("BRDFDiffuse", {"color": color(1.0)}, size=16), spp=16, seed=21)
    assert res.summary.nonfinite == 0
    check_mean(res, 0.5, rel_bias=2e-3)
    check_pixels(res, np.full(res.image.shape[:2], 0.5), rel_bias=2e-3)
    h, a, b, L, n, w = 0.7, 0.5, 0.3, 3.0, 16, 3.0
    s = lit_floor("LightRectangle", {"transform": Transform(np.eye(3), (0, 0, h)), "u_size": a, "v_size": b,
                                     "intensity": L, "invisible": 1}, h, n, w)
    res = R.render_scene(s, spp=32, seed=22)
    x, y = pixel_grid(n, w)
    p = np.stack([x, y, np.zeros_like(x)], axis=-1)
    corners = np.array([[-a, -b, h], [a, -b, h], [a, b, h], [-a, b, h]])
    expected = pix_avg(L * polygon_irradiance(p, corners) / np.pi, n, 4)
    check_pixels(res, expected, rel_bias=5e-3, frac=0.98)
    check_mean(res, float(expected.mean()), rel_bias=2e-3)


def test_regenerated_camera_rays_skip_invisible_lights(monkeypatch: pytest.MonkeyPatch) -> None:
    """Inside a closed diffuse sphere paths live for many bounces, so refilled camera rays share
    waves with bounce rays. An invisible double-sided rectangle light in view must stay invisible
    to those camera rays (seen, its pixels would gain L = 2) while lighting the sphere like it does
    in one wave without regeneration: the two images agree within their noise."""
    from vrtools import Transform
    from .scenes import add_mesh, base, color, icosphere

    def scene() -> vrtools.Scene:
        s = base(16, 16, cam=Transform(np.eye(3), (0, 0, 0)), fov=1.2)
        v, f = icosphere(3)
        add_mesh(s, "ball", v, f, "BRDFDiffuse", {"color": color(0.5)})
        s.add("LightRectangle", "L", {"transform": Transform(np.eye(3), (0, 0, -0.5)), "u_size": 0.2,
                                      "v_size": 0.2, "intensity": 2.0, "invisible": 1, "doubleSided": 1})
        return s
    one = R.render_scene(scene(), spp=32, seed=23)              # 8192 samples per round: one wave
    monkeypatch.setattr(R, "WAVE", 97)
    many = R.render_scene(scene(), spp=32, seed=24)
    c = slice(6, 10)                                             # pixels that look through the light
    assert many.image[c, c].max() < one.image.max() + 1.0     # L = 2 would show
    for a, b in ((one, many), (many, one)):
        diff = a.image.mean() - b.image.mean()
        se = np.sqrt(a.variance.sum() + b.variance.sum()) / a.image.size
        assert abs(diff) <= 4.5 * se, (diff, se)


def test_hit_lights_splits_mixed_waves() -> None:
    """Exact: in one wave, camera rays pass an invisible light, bounce rays hit it."""
    from vrtools import Transform
    from vrtools.render.integrator import Tracer
    from .scenes import base
    s = base(4, 4)
    s.add("LightRectangle", "L", {"transform": Transform(np.eye(3), (0, 0, -2)), "u_size": 1.0, "v_size": 1.0,
                                  "intensity": 2.0, "invisible": 1, "doubleSided": 1})
    tr = Tracer(compile_scene(s))
    o = np.zeros((6, 3))
    d = np.tile([0.0, 0.0, -1.0], (6, 1))
    cam = np.array([True, False, True, False, False, True])
    tl, le, lp = tr._hit_lights(o, d, np.full(6, np.inf), cam)
    np.testing.assert_array_equal(np.isfinite(tl), ~cam)
    assert np.all(tl[~cam] == tl[1]) and tl[1] > 0       # (world rebased by the compiler)
    np.testing.assert_allclose(le[~cam], 2.0)
    assert np.all(le[cam] == 0)
    for flag in (True, False):      # unmixed waves: one call with the wave's flag
        tl, _, _ = tr._hit_lights(o, d, np.full(6, np.inf), np.full(6, flag))
        assert np.all(np.isfinite(tl) != flag)
