"""Unbiased against Mitsuba 3: the Cornell box fixture's image mean, per channel, is Mitsuba's
within 1% (plus the render's own standard error). The image mean is the integral of radiance over
the image plane, so a small render checks it as well as a big one."""

from __future__ import annotations

import numpy as np

import vrtools
from vrtools.render import render_scene

from ..conftest import FIXTURES
from .stats import Z

#: Mitsuba 3.9.1 scalar_rgb, mi.cornell_box() as bench/_mitsuba_worker.py sets it up (box filter,
#: unbounded path depth, a black light surface), 256 x 256 at 2048 spp, seed 12345: the per-channel
#: means of the image (`bench/_mitsuba_worker.py scalar_rgb 2048 12345 ref.npy`; its own standard
#: error is below 1e-4 of the mean).
MITSUBA_MEAN = np.array([0.24149749, 0.1405444, 0.0597176])


def test_cornell_box_mean_is_mitsubas_within_one_percent() -> None:
    res = render_scene(vrtools.load(str(FIXTURES / "render" / "cornell.vrscene")), width=64, height=64, spp=128,
                       seed=11)
    mean = res.image.reshape(-1, 3).mean(axis=0)
    se = np.sqrt(res.variance.reshape(-1, 3).sum(axis=0)) / (64 * 64)
    assert np.all(np.abs(mean - MITSUBA_MEAN) <= 0.01 * MITSUBA_MEAN + Z * se), (mean / MITSUBA_MEAN, se)
    assert np.all(se < 0.005 * MITSUBA_MEAN)            # the check has power: the noise is below 0.5%
