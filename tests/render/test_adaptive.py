"""Adaptive sampling's neighbourhood guard (film.NoiseFloor): a pixel is judged no less noisy than
its 3x3 neighbourhood was after the first check, so pixels whose first samples missed a rare bright
path do not stop too dark, and the halo that guard reads beyond a tile keeps tiles independent."""

from __future__ import annotations

import os

import numpy as np

import vrtools
from vrtools.render import compile_scene, render_compiled
from vrtools.render.film import Film, NoiseFloor, halo_pixels

CORNELL = os.path.join(os.path.dirname(__file__), "..", "..", "fixtures", "render", "cornell.vrscene")


def test_halo_is_the_ring_around_the_box_inside_the_image() -> None:
    w, h = 10, 6
    ring = halo_pixels((2, 1, 5, 3), w, h)
    ys, xs = np.divmod(ring, w)
    assert ring.size == 5 * 4 - 3 * 2 and np.all(np.diff(ring) > 0)
    assert set(zip(ys.tolist(), xs.tolist())) == {(y, x) for y in range(0, 4) for x in range(1, 6)} - {
        (y, x) for y in range(1, 3) for x in range(2, 5)}
    assert halo_pixels((0, 0, w, h), w, h).size == 0                  # the whole image has no halo
    corner = halo_pixels((0, 0, 1, 1), w, h)
    assert sorted(corner.tolist()) == [1, w, w + 1]                   # clipped at the image's edges


def _film(values: list[list[float]], n: int) -> Film:
    """A film whose pixels all took ``n`` samples, half of them 0 and half ``2 v`` (mean v)."""
    v = np.asarray(values, float)
    f = Film(v.shape[1], v.shape[0])
    f.n[:] = n
    f.sum[:] = (v.reshape(-1, 1) * n)
    f.sum2[:] = (2 * v.reshape(-1, 1)) ** 2 * n / 2
    return f


def test_a_quiet_pixel_beside_a_noisy_one_is_judged_by_the_neighbour() -> None:
    film = _film([[0.0, 0.0, 0.5], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]], 16)
    guard = NoiseFloor((0, 0, 3, 3), 3, 3)
    guard.settle(film, 16)
    own = film.noise(np.arange(9))
    guarded = guard.noise(film, np.arange(9))
    assert own[4] == 0.0 and guarded[4] == own[2] > 0                # the centre touches the noisy corner
    assert guarded[6] == own[6] == 0.0                                # the far corner does not
    film.n[:] = 64                                                    # four times the samples: half the floor
    assert np.isclose(guard.noise(film, np.arange(9))[4], own[2] / 2)


def test_adaptive_render_is_not_biased_dark() -> None:
    """Threshold 0.04 on the Cornell box: the mean within 0.8% of a fixed 256-spp render's (it was
    1.8-1.9% low when each pixel was judged by its own samples alone; the means' noise is ~0.2%)."""
    cs = compile_scene(vrtools.load(CORNELL), width=48, height=48)
    ref = render_compiled(cs, spp=256, seed=11).image.mean()
    runs = [render_compiled(cs, noise_threshold=0.04, spp=1024, seed=s) for s in (1, 2)]
    means = [r.image.mean() for r in runs]
    assert all(r.spp.min() < r.spp.max() and r.summary.mean_spp < 256 for r in runs)    # they did adapt
    assert abs(np.mean(means) / ref - 1.0) < 0.008, (means, ref)
