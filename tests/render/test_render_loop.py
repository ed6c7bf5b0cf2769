"""The render loop: rounds whose ends depend on the sampling settings only, pixels traced in pass
order by any runner, so that the image is the same bit for bit for any split -- one process or
several, any chunk size, any tiling (render_tile) -- and the chunking's bookkeeping loses or
doubles no sample."""

from __future__ import annotations

import os

import numpy as np
import pytest

import vrtools
import vrtools.render as R
import vrtools.render.parallel as P
from vrtools.render import compile_scene, render_compiled, render_tile
from vrtools.render.bsdf import affine2, cos_sin_2pi, finite3, max3, mean3, outer, rows, to_world
from vrtools.render.integrator import PassStats
from vrtools.render.sampling import Sampling

CORNELL = os.path.join(os.path.dirname(__file__), "..", "..", "fixtures", "render", "cornell.vrscene")


def _same(a: R.RenderResult, b: R.RenderResult) -> None:
    assert np.array_equal(a.image, b.image) and np.array_equal(a.variance, b.variance)
    assert np.array_equal(a.spp, b.spp)
    for key in a.aovs:
        assert np.array_equal(a.aovs[key], b.aovs[key]), key
    assert a.summary.rays == b.summary.rays          # the ray counter is exact across processes


def test_image_does_not_depend_on_processes_or_chunks(monkeypatch: pytest.MonkeyPatch) -> None:
    cs = compile_scene(vrtools.load(CORNELL), width=48, height=40)
    one = render_compiled(cs, spp=6, seed=4)
    assert one.image.mean() > 0 and not np.array_equal(one.image, render_compiled(cs, spp=6, seed=5).image)
    monkeypatch.setattr(P, "CHUNK", 997)              # odd chunks cut passes and pixels anywhere
    _same(one, render_compiled(cs, spp=6, seed=4))
    monkeypatch.setattr(P, "CHUNK", 262144)
    monkeypatch.setattr(P, "WAVE", 300)               # short waves: the round is cut into 8 pieces
    runner = P.ProcessRunner(cs, 64, 4, 2, 48 * 40)    # two forked workers, whatever the render's size
    monkeypatch.setattr(P, "make_runner", lambda *a, **k: runner)
    monkeypatch.setattr(R, "make_runner", lambda *a, **k: runner)
    _same(one, render_compiled(cs, spp=6, seed=4, jobs=2))


def test_runners_report_progress_within_a_round(monkeypatch: pytest.MonkeyPatch) -> None:
    """A fixed-spp render is one round: both runners say how much of it is done as chunks (this
    process) or pieces (workers) finish, rising to 1, and the render's progress callback hears it."""
    cs = compile_scene(vrtools.load(CORNELL), width=32, height=24)
    pixels = np.arange(32 * 24)
    monkeypatch.setattr(P, "CHUNK", 1000)
    local: list[float] = []
    P.LocalRunner(cs, 64, 1).run(pixels, 0, 5, local.append)
    assert local == sorted(local) and len(local) == 4 and local[-1] == 1.0     # 3840 samples, 4 chunks
    monkeypatch.setattr(P, "WAVE", 64)                # short waves: 14 pieces
    runner = P.ProcessRunner(cs, 64, 1, 2, pixels.size)
    try:
        pieces: list[float] = []
        runner.run(pixels, 0, 5, pieces.append)
    finally:
        runner.close()
    assert len(pieces) == len(P.round_pieces(pixels.size, 5, 2)) - 1 > 2
    assert pieces == sorted(pieces) and pieces[-1] == 1.0
    calls: list[tuple[str, float, str]] = []
    render_compiled(cs, spp=5, seed=1, progress=lambda *a: calls.append(a))
    sampling = [f for stage, f, _ in calls if stage == "sampling"]
    assert len(sampling) >= 4 and sampling == sorted(sampling) and 0 < sampling[0] < sampling[-1] < 1


@pytest.mark.parametrize("adaptive", [False, True])
def test_tiles_are_the_whole_image_bit_for_bit(adaptive: bool) -> None:
    """Any tiling (odd sizes, one pixel wide) of a fixed-spp or adaptive render gives the whole
    render's pixels exactly: noise is judged at round ends that do not depend on the tile."""
    cs = compile_scene(vrtools.load(CORNELL), width=40, height=24)
    kw = {"spp": 64, "noise_threshold": 0.05} if adaptive else {"spp": 5}
    whole = render_compiled(cs, seed=7, **kw)
    if adaptive:
        assert whole.summary.stopped_by == "noise" or whole.spp.min() < 64
    got = {k: np.zeros_like(v) for k, v in [("image", whole.image), ("spp", whole.spp), *whole.aovs.items()]}
    for tile in [(0, 0, 17, 9), (17, 0, 40, 9), (0, 9, 1, 24), (1, 9, 40, 24)]:
        t = render_tile(cs, tile, seed=7, **kw)
        x0, y0, x1, y1 = tile
        got["image"][y0:y1, x0:x1] = t.image
        got["spp"][y0:y1, x0:x1] = t.spp
        for key, a in t.aovs.items():
            got[key][y0:y1, x0:x1] = a
    assert np.array_equal(got["image"], whole.image) and np.array_equal(got["spp"], whole.spp)
    for key in whole.aovs:
        assert np.array_equal(got[key], whole.aovs[key]), key


def test_every_pixel_gets_every_pass() -> None:
    cs = compile_scene(vrtools.load(CORNELL), width=20, height=12)
    depth = {}
    for spp in (1, 5, 37):
        res = render_compiled(cs, spp=spp, seed=1)
        assert res.summary.spp == spp
        assert np.all(res.spp == spp)
        depth[spp] = res.aovs["depth"][..., 0]
    # the AOVs are sums over passes divided by the sample count: the camera distance of a pixel
    # barely depends on the jitter, so a piece added twice or lost would show as a 2x or 0.5x ratio
    seen = np.isfinite(depth[1])
    for spp in (5, 37):
        ratio = np.median(depth[spp][seen] / depth[1][seen])
        assert 0.97 < ratio < 1.03, (spp, ratio)


def test_round_ends_depend_on_the_settings_only() -> None:
    # nothing is judged before the first check: a fixed count is one round, an adaptive render's
    # first round ends at the first check, then each adds at most a quarter
    assert list(R.round_ends(Sampling(max_spp=16))) == [16]
    assert list(R.round_ends(Sampling(max_spp=40))) == [40]
    ends = list(R.round_ends(Sampling(max_spp=1000, noise_threshold=0.01, first_check=12)))
    assert ends[0] == 12 and ends[-1] == 1000
    assert all(b - a <= max(1, a // 4) for a, b in zip(ends, ends[1:]))
    # a time limit is checked at round ends: the rounds double from 1 up to 16 passes
    timed = R.round_ends(Sampling(max_spp=None, time_limit=1.0))
    assert [next(timed) for _ in range(8)] == [1, 2, 4, 8, 16, 20, 25, 31]
    timed_adaptive = list(R.round_ends(Sampling(max_spp=100, noise_threshold=0.01, first_check=12, time_limit=5.0)))
    assert timed_adaptive[:5] == [1, 2, 4, 8, 12] and timed_adaptive[-1] == 100


def test_round_pieces_cover_the_round_and_balance_it() -> None:
    """A round's pixels are cut into contiguous pieces covering each pixel once: one a worker for a
    small round, up to PIECES_PER_JOB a worker for a big one, none shorter than a wave."""
    for a, k, jobs in [(65536, 1, 2), (65536, 32, 2), (65536, 256, 4), (100, 3, 2), (7, 1, 8), (40000, 1, 2),
                       (45760, 16, 2), (17864, 85, 2), (2946, 165, 3), (300000, 1, 2)]:
        edges = P.round_pieces(a, k, jobs)
        assert edges[0] == 0 and edges[-1] == a and np.all(np.diff(edges) > 0)
        pieces = len(edges) - 1
        assert pieces <= jobs * P.PIECES_PER_JOB
        if pieces > 1:
            assert np.diff(edges).min() * k >= P.WAVE
        if pieces >= jobs:
            assert pieces % jobs == 0, (a, k, jobs, pieces)       # equal pieces share out evenly
    assert len(P.round_pieces(65536, 1, 2)) - 1 == 2                   # two waves: one a worker
    assert len(P.round_pieces(65536, 32, 2)) - 1 == 2 * P.PIECES_PER_JOB  # 64 waves: eight a worker
    assert len(P.round_pieces(45760, 16, 2)) - 1 == 4                      # 22 waves: two a worker, not 5


class _EchoTracer:
    """Stands in for Tracer: radiance and depth = the pixel's index, the second channel the pass,
    to check that every chunk lines pixels up with their own values."""

    class accel:
        rays = 0

    def trace(self, px, py, sampler, stats, aov, camera_u, wave=None):  # type: ignore[no-untyped-def]
        stats.paths += len(px)
        pix = py * 7 + px
        aov["depth"][:, 0] = pix
        return np.stack([pix.astype(float), sampler.step.astype(float) - 1.0, np.ones(len(px))], axis=1)


def test_chunks_line_up_with_their_pixels(monkeypatch: pytest.MonkeyPatch) -> None:
    active = np.array([0, 3, 4, 10, 11, 12, 20, 34])
    k = 700
    monkeypatch.setattr(P, "CHUNK", 1999)             # chunks cut inside passes
    s = P.trace_pixels(_EchoTracer(), active, 5, k, 7, 0)  # type: ignore[arg-type]
    np.testing.assert_array_equal(s.data[:, 0], active * k)              # radiance sums
    np.testing.assert_array_equal(s.data[:, 1], np.full(active.size, sum(range(5, 5 + k))))   # passes 5..704
    np.testing.assert_array_equal(s.data[:, 2], k)
    depth_col = 6 + 3 + 3                                                # radiance, squares, albedo, normal
    np.testing.assert_array_equal(s.data[:, depth_col], active * k)
    assert s.stats.paths == k * active.size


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
        monkeypatch.setattr(P, "WAVE", wave)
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
    monkeypatch.setattr(P, "WAVE", 97)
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


def test_path_dimensions_are_uniform_per_sample_and_even_over_passes() -> None:
    """sequence.Sampler: across pixels, one pass's numbers are uniform and independent between
    dimensions (chi-square); over one pixel's 256 passes, the light and BSDF pairs of the first
    bounces, and pairs across bounces, put 2 to 7 points in every cell of an 8 x 8 grid (independent
    numbers leave cells empty); the plain hashed variant is uniform too."""
    from vrtools.render.sequence import BSDF, LIGHT, PAIRS, SLOTS, Sampler
    from .stats import chi2_crit
    n = 200_000
    for ld in (True, False):
        s = Sampler(3, np.arange(n), np.full(n, 17), low_discrepancy=ld)
        u = s.uniform(np.arange(n), np.zeros(n, np.int64), BSDF, 2)
        counts = np.histogram2d(u[:, 0], u[:, 1], bins=16, range=[[0, 1], [0, 1]])[0]
        exp = n / 256
        assert (((counts - exp) ** 2) / exp).sum() < chi2_crit(255)
        v = s.uniform(np.arange(n), np.full(n, 2), LIGHT, 1)[:, 0]
        assert abs(np.corrcoef(u[:, 0], v)[0, 1]) < 5 / np.sqrt(n)
    passes = np.arange(256)
    idx = np.arange(256)

    def chi(pts: np.ndarray) -> float:
        counts = np.histogram2d(pts[:, 0], pts[:, 1], bins=8, range=[[0, 1], [0, 1]])[0]
        return float(((counts - 4) ** 2 / 4).sum())
    cross: dict[bool, list[float]] = {True: [], False: []}
    pairs: dict[bool, list[float]] = {True: [], False: []}
    for pixel in range(12):
        for ld in (True, False):
            s = Sampler(9, np.full(256, pixel * 7919), passes, low_discrepancy=ld)
            dims = [s.uniform(idx, b, slot, 2) for b in range(4) for slot in PAIRS]
            for pts in dims:
                counts = np.histogram2d(pts[:, 0], pts[:, 1], bins=8, range=[[0, 1], [0, 1]])[0]
                if ld:     # the pairs sampled together: no empty or crowded cell
                    assert 1 <= counts.min() and counts.max() <= 8, (pixel, counts)
                pairs[ld].append(chi(pts))
            cross[ld] += [chi(np.stack([dims[i][:, 0], dims[j][:, 1]], 1)) for i in range(8) for j in range(8) if i != j]
    # independent numbers give a chi-square of 63 on average; the pairs sampled together are far
    # more even, the pairs across bounces and kinds more even too
    assert 58 < np.mean(pairs[False]) < 68 and 58 < np.mean(cross[False]) < 68
    assert np.mean(pairs[True]) < 25 and np.mean(cross[True]) < 55, (np.mean(pairs[True]), np.mean(cross[True]))
    assert SLOTS >= 9 and PAIRS == (LIGHT + 1, BSDF + 1)


def test_cli_jobs_write_the_same_bytes(tmp_path) -> None:
    """`vrtool render -j 1` and `-j 2` (a render big enough for worker processes) write the same
    EXR byte for byte: no capture date, the same pixels."""
    from ..runner import run_vrtool
    outs = []
    for jobs in (1, 2):
        out = tmp_path / f"j{jobs}.exr"
        code, stdout, err = run_vrtool("render", CORNELL, "-o", out, "--spp", "16", "-j", jobs, "--json")
        assert code == 0, err
        import json
        assert json.loads(stdout)["jobs"] == jobs
        outs.append(out.read_bytes())
    assert outs[0] == outs[1]


def test_tiles_of_a_scene_share_one_tracer(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every tile a worker renders of one compiled scene uses the same tracer and BVH (building one
    per tile would cost a million-triangle scene ~1.3 s a tile); a new compile gets its own."""
    import vrtools.render.integrator as I
    built: list[int] = []
    real = I.Accel

    def counting(*a, **k):  # type: ignore[no-untyped-def]
        built.append(1)
        return real(*a, **k)
    monkeypatch.setattr(I, "Accel", counting)
    cs = compile_scene(vrtools.load(CORNELL), width=16, height=16)
    for tile in [(0, 0, 8, 8), (8, 0, 16, 8), (0, 8, 8, 16), (8, 8, 16, 16)]:
        render_tile(cs, tile, 1, spp=2)
    render_compiled(cs, spp=2, seed=1)
    assert len(built) == 1 and list(cs.tracers) == [64]
    render_compiled(cs, spp=2, seed=1, max_depth=3)         # another depth: another tracer
    assert len(cs.tracers) == 2
    other = compile_scene(vrtools.load(CORNELL), width=16, height=16)
    render_tile(other, (0, 0, 8, 8), 1, spp=2)
    assert other.tracers[64] is not cs.tracers[64]


def test_threads_sharing_a_tracer_count_their_own_rays() -> None:
    """Tiles traced at once by two threads (a Dask worker of several threads) through the scene's
    one tracer give the pixels and ray counts each gives alone."""
    from concurrent.futures import ThreadPoolExecutor
    cs = compile_scene(vrtools.load(CORNELL), width=48, height=32)
    tiles = [(0, 0, 24, 32), (24, 0, 48, 32)]
    alone = [render_tile(cs, t, 3, spp=8) for t in tiles]
    with ThreadPoolExecutor(2) as pool:
        together = list(pool.map(lambda t: render_tile(cs, t, 3, spp=8), tiles))
    for a, b in zip(alone, together):
        assert a.rays == b.rays > 0 and np.array_equal(a.image, b.image)
