"""vrtool compare: metrics with known answers (identical images, a uniform gain, an exact RMSE and
relMSE, SSIM of constant images), resolution and exposure matching, non-finite pixels, the heatmap,
and the CLI's exit codes (1 over a threshold, 2 for images that cannot be compared)."""

from __future__ import annotations

import importlib.util
import json

import numpy as np
import pytest

from vrtools.render.compare import CompareError, box_resize, compare_images, heatmap, ssim

from ..runner import run_vrtool

oiio = pytest.importorskip("OpenImageIO")
HAVE_FLIP = importlib.util.find_spec("flip_evaluator") is not None


def _image(h: int = 32, w: int = 48, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:h, 0:w] / max(h, w)
    base = np.stack([0.2 + xx, 0.5 * yy + 0.1, 0.3 + 0.2 * np.sin(6 * xx)], axis=2)
    return base * (1 + 0.05 * rng.standard_normal((h, w, 1)))


def _write(path, img: np.ndarray) -> str:
    h, w = img.shape[:2]
    spec = oiio.ImageSpec(w, h, 3, oiio.FLOAT)
    out = oiio.ImageOutput.create(str(path))
    out.open(str(path), spec)
    out.write_image(np.ascontiguousarray(img, np.float32))
    out.close()
    return str(path)


def test_identical_images() -> None:
    a = _image()
    c = compare_images(a, a.copy())
    assert c.rmse == 0 and c.relmse == 0 and c.mean_ratio == 1 and c.exposure == 1
    assert c.ssim == pytest.approx(1.0, abs=1e-12)
    assert all(ch.mean_ratio == 1 and ch.rmse == 0 for ch in c.channels)
    if HAVE_FLIP:
        assert c.flip == pytest.approx(0.0, abs=1e-6)


def test_uniform_gain_shows_in_the_mean_ratio_and_the_exposure_match() -> None:
    a = _image()
    c = compare_images(a, 1.1 * a)
    assert c.mean_ratio == pytest.approx(1.1) and all(ch.mean_ratio == pytest.approx(1.1) for ch in c.channels)
    assert c.exposure == pytest.approx(1 / 1.1) and c.rmse == pytest.approx(0.0, abs=1e-12)
    raw = compare_images(a, 1.1 * a, match_exposure=False)
    assert raw.exposure == 1.0
    assert raw.rmse == pytest.approx(0.1 * np.sqrt((a * a).mean()), rel=1e-9)


def test_exact_rmse_and_relmse() -> None:
    a = np.full((8, 8, 3), 0.5)
    b = a + 0.1 * np.where((np.indices((8, 8)).sum(axis=0) % 2)[..., None] == 0, 1.0, -1.0)   # a checkerboard
    c = compare_images(a, b, match_exposure=False)
    assert c.rmse == pytest.approx(0.1) and c.relmse == pytest.approx(0.01 / (0.25 + 0.01))
    assert c.mean_ratio == pytest.approx(1.0)


def test_ssim_of_constant_images_is_the_luminance_term() -> None:
    for x, y in ((0.2, 0.2), (0.2, 0.4), (0.0, 1.0)):
        got = ssim(np.full((20, 20), x), np.full((20, 20), y))
        assert got == pytest.approx((2 * x * y + 1e-4) / (x * x + y * y + 1e-4), rel=1e-9)
    a = np.random.default_rng(1).random((40, 40))
    noisy = [ssim(a, np.clip(a + s * np.random.default_rng(2).standard_normal(a.shape), 0, 1)) for s in (0.02, 0.1, 0.3)]
    assert 1 > noisy[0] > noisy[1] > noisy[2]


def test_resolution_matching_by_box_filter_and_aspect_check() -> None:
    small = _image(16, 24)
    big = np.repeat(np.repeat(small, 2, axis=0), 2, axis=1)
    np.testing.assert_allclose(box_resize(big, 24, 16), small, rtol=0, atol=1e-14)
    c = compare_images(big, small)
    assert (c.width, c.height, c.size_a, c.size_b) == (24, 16, (48, 32), (24, 16))
    assert c.rmse == pytest.approx(0.0, abs=1e-12)
    odd = box_resize(_image(30, 45), 20, 30)       # a non-integer ratio keeps the mean
    assert odd.shape == (30, 20, 3)
    np.testing.assert_allclose(box_resize(_image(30, 45), 20, 30).mean(axis=(0, 1)), _image(30, 45).mean(axis=(0, 1)))
    with pytest.raises(CompareError, match="aspect ratios differ"):
        compare_images(_image(16, 24), _image(16, 16))


def test_nonfinite_pixels_are_left_out_and_counted() -> None:
    a = _image()
    b = a.copy()
    b[3, 4, 1] = np.nan
    b[5, 6] = np.inf
    c = compare_images(a, b)
    assert c.nonfinite == 2 and c.rmse == pytest.approx(0.0, abs=1e-12) and np.isfinite(c.ssim)


def test_heatmap_is_black_where_equal_and_bright_where_different() -> None:
    a = _image()
    b = a.copy()
    b[10:12, 10:12] *= 3
    img, scale = heatmap(a, b, scale=1.0)
    assert img.shape == a.shape and scale == 1.0
    assert img[0, 0].max() == 0 and img[10, 10].min() > 0.9


def test_cli_compare_exit_codes_json_and_heatmap(tmp_path) -> None:
    a = _write(tmp_path / "a.exr", _image())
    b = _write(tmp_path / "b.exr", _image(seed=1))
    code, out, err = run_vrtool("compare", a, b)
    assert code == 0, err
    assert out.startswith(f"compare: {a} (reference) with {b}: 48x32") and "SSIM" in out and "RMSE" in out
    code, out, err = run_vrtool("compare", a, b, "--output-format", "json", "--max-rmse", "1e-9",
                                "--heatmap", str(tmp_path / "d.png"))
    assert code == 1
    data = json.loads(out)
    assert data["failed"] and not data["passed"] and data["rmse"] > 0 and len(data["channels"]) == 3
    assert oiio.ImageBuf(str(tmp_path / "d.png")).spec().width == 48
    code, _, err = run_vrtool("compare", a, b, "--max-rmse", "1", "--max-relmse", "1", "--min-ssim", "0")
    assert code == 0 and err == ""
    code, _, err = run_vrtool("compare", a, b, "--max-relmse", "1e-12")
    assert code == 1 and "relMSE" in err and "exceeds --max-relmse" in err
    code, _, err = run_vrtool("compare", a, _write(tmp_path / "sq.exr", _image(32, 32)))
    assert code == 2 and "aspect ratios differ" in err
    code, _, err = run_vrtool("compare", a, str(tmp_path / "missing.exr"))
    assert code == 2 and "missing.exr" in err
    code, _, err = run_vrtool("compare", a, str(tmp_path))
    assert code == 2
    code, _, err = run_vrtool("compare", a, b, "--max-rmse", "nan")
    assert code == 2 and "not a finite number" in err


def test_compare_two_renders_of_one_scene(tmp_path) -> None:
    """Two seeds of the Cornell box: unbiased against each other (mean ratio within the noise),
    and a PNG (8-bit sRGB) reads back as linear."""
    from vrtools.render import render_file, write_outputs
    from ..conftest import FIXTURES
    scene = str(FIXTURES / "render" / "cornell.vrscene")
    paths = []
    for seed in (1, 2):
        res = render_file(scene, spp=16, width=32, height=32, seed=seed)
        paths.append(str(tmp_path / f"c{seed}.exr"))
        write_outputs(res, [paths[-1], str(tmp_path / f"c{seed}.png")])
    code, out, _ = run_vrtool("compare", *paths, "--json")
    data = json.loads(out)
    assert code == 0 and abs(data["mean_ratio"] - 1) < 0.05 and 0 < data["rmse"] < 0.2
    code, out, _ = run_vrtool("compare", str(tmp_path / "c1.png"), str(tmp_path / "c2.png"), "--json")
    assert code == 0 and abs(json.loads(out)["mean_ratio"] - 1) < 0.05
