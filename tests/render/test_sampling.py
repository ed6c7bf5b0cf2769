"""The scene's own sampling settings: SettingsImageSampler / SettingsRTEngine / SettingsDMCSampler
to samples per pixel, noise threshold and time limit (subdivs squared), the stop reason named in
the summary, endless settings refused, SettingsOutput's region, and the Filter* plugins applied by
filter importance sampling (known answers on a sharp edge, unbiased weights)."""

from __future__ import annotations

import numpy as np
import pytest

import vrtools
from vrtools import Transform
from vrtools.render import EndlessRender, compile_scene, render_compiled, render_scene
from vrtools.render.codes import Warnings
from vrtools.render.sampling import (DEFAULT_SPP, PixelFilter, Sampling, command_line, scene_filter,
                                     scene_sampling)

from ..runner import run_vrtool
from .scenes import add_mesh, base, color, plane
from .stats import Z, chi2_crit


def _settings(**plugins: dict) -> vrtools.Scene:
    s = vrtools.loads("")
    for kind, params in plugins.items():
        s.add(kind, kind.lower(), params)
    return s


def _sampling(rt_engine: bool = False, **plugins: dict) -> tuple[Sampling, Warnings]:
    w = Warnings()
    return scene_sampling(_settings(**plugins), w, rt_engine=rt_engine), w


def test_subdivs_are_squared_for_every_sampler_type() -> None:
    s, _ = _sampling(SettingsImageSampler={"type": 0, "fixed_subdivs": 3})
    assert (s.min_spp, s.max_spp, s.noise_threshold, s.time_limit) == (9, 9, None, None)
    assert s.source("max_spp") == "SettingsImageSampler settingsimagesampler.fixed_subdivs=3 (9 spp)"
    s, _ = _sampling(SettingsImageSampler={"type": 1, "dmc_minSubdivs": 2, "dmc_maxSubdivs": 5, "dmc_threshold": 0.02})
    assert (s.min_spp, s.max_spp, s.noise_threshold) == (4, 25, 0.02)
    assert "dmc_threshold=0.02" in s.source("noise_threshold")
    s, _ = _sampling(SettingsImageSampler={"type": 3, "progressive_minSubdivs": 1, "progressive_maxSubdivs": 10,
                                           "progressive_threshold": 0.005, "progressive_maxTime": 1.5})
    assert (s.min_spp, s.max_spp, s.noise_threshold, s.time_limit) == (1, 100, 0.005, 90.0)   # minutes -> s
    s, w = _sampling(SettingsImageSampler={"type": 2, "subdivision_minRate": 0, "subdivision_maxRate": 2})
    assert (s.min_spp, s.max_spp, s.noise_threshold) == (1, 16, 0.15)
    assert any(d.code == "VRR01" and "type 2" in d.message for d in w.diagnostics)
    # schema defaults for what the file leaves out: the adaptive sampler's 1..4 subdivs, 0.01
    s, _ = _sampling(SettingsImageSampler={"type": 1})
    assert (s.min_spp, s.max_spp, s.noise_threshold) == (1, 16, 0.01)


def test_dmc_sampler_sets_the_first_noise_check_and_subdivs_mult_is_named() -> None:
    s, w = _sampling(SettingsImageSampler={"type": 1, "dmc_maxSubdivs": 8},
                     SettingsDMCSampler={"adaptive_min_samples": 8, "subdivs_mult": 2.0})
    assert s.first_check == 8 and s.check_at() == 8
    assert any(d.code == "VRR03" and "subdivs_mult=2" in d.message for d in w.diagnostics)
    s, w = _sampling(SettingsImageSampler={"type": 1, "dmc_minSubdivs": 6, "dmc_maxSubdivs": 8})
    assert s.check_at() == 36                  # never before the minimum samples
    s, _ = _sampling(SettingsImageSampler={"type": 1, "dmc_minSubdivs": 1, "dmc_maxSubdivs": 2})
    assert s.check_at() == 4                   # never past the maximum


def test_rt_engine_and_defaults() -> None:
    rt = {"max_sample_level": 200, "noise_threshold": 0.02, "max_render_time": 0.5}
    ims = {"type": 0, "fixed_subdivs": 2}
    s, _ = _sampling(SettingsImageSampler=ims, SettingsRTEngine=rt)
    assert s.max_spp == 4                      # production (V-Ray Standalone's default) wins
    s, _ = _sampling(True, SettingsImageSampler=ims, SettingsRTEngine=rt)
    assert (s.max_spp, s.noise_threshold, s.time_limit) == (200, 0.02, 30.0)    # not squared
    s, _ = _sampling(SettingsRTEngine=rt)      # only an RT engine: follow it
    assert s.max_spp == 200 and "SettingsRTEngine" in s.origin
    s, _ = _sampling()
    assert s.max_spp == DEFAULT_SPP and "no SettingsImageSampler" in s.source("max_spp")


def test_endless_settings_are_refused_unless_a_limit_is_given(tmp_path) -> None:
    endless = {"type": 3, "progressive_maxSubdivs": 0, "progressive_threshold": 0, "progressive_maxTime": 0}
    s, _ = _sampling(SettingsImageSampler=endless)
    assert s.endless
    assert _sampling(True, SettingsRTEngine={"max_sample_level": 0, "noise_threshold": 0,
                                              "max_render_time": 0})[0].endless
    assert not _sampling(SettingsImageSampler={**endless, "progressive_threshold": 0.01})[0].endless
    scene = base(8, 8)
    add_mesh(scene, "floor", *plane(), "BRDFDiffuse", {"color": color(0.5)}, Transform(np.eye(3), (0, 0, -1)))
    scene.add("SettingsImageSampler", "ims", endless)
    with pytest.raises(EndlessRender, match=r"never stops .*SettingsImageSampler ims.*give a limit with --spp or --time"):
        render_scene(scene)
    assert render_scene(scene, spp=2).summary.spp == 2
    assert render_scene(scene, time_limit=0.05).summary.stopped_by in ("time", "spp")
    path = tmp_path / "endless.vrscene"
    vrtools.dump(scene, str(path))
    code, _, err = run_vrtool("render", str(path), "-o", str(tmp_path / "e.exr"), "-q")
    assert code == 2 and "never stops" in err and "--spp or --time" in err, err
    code, out, err = run_vrtool("render", str(path), "-o", str(tmp_path / "e.exr"), "-q", "--spp", "1")
    assert code == 0, err


def test_command_line_replaces_the_scene_stop_conditions() -> None:
    scene = Sampling(min_spp=4, max_spp=256, noise_threshold=0.01, first_check=8, origin="scene")
    s = command_line(spp=16, base=scene)
    assert (s.min_spp, s.max_spp, s.noise_threshold, s.time_limit) == (1, 16, None, None)
    assert s.source("max_spp") == "--spp 16" and s.first_check == 8
    assert command_line(base=scene) is None
    s = command_line(min_spp=9, base=scene)
    assert (s.min_spp, s.max_spp, s.noise_threshold) == (9, 256, 0.01)
    s = command_line(noise_threshold=0.05, time_limit=2.0)
    assert (s.max_spp, s.noise_threshold, s.time_limit) == (None, 0.05, 2.0)
    for bad in ({"spp": 0}, {"time_limit": float("nan")}, {"noise_threshold": -1.0}):
        with pytest.raises(ValueError):
            command_line(**bad)


def _lit_floor(**sampler) -> vrtools.Scene:
    s = base(16, 16, cam=Transform(np.eye(3), (0, 0, 3)), ortho_width=2.0)
    add_mesh(s, "floor", *plane(), "BRDFDiffuse", {"color": color(0.5)})
    s.add("LightDome", "dome", {"color": color(1.0)})
    if sampler:
        s.add("SettingsImageSampler", "ims", sampler)
    return s


def test_render_follows_the_scene_and_names_what_stopped_it() -> None:
    res = render_scene(_lit_floor(type=0, fixed_subdivs=2), seed=1)
    assert res.summary.spp == 4 and np.all(res.spp == 4)
    assert res.summary.stopped_by == "spp"
    assert res.summary.stop_setting == "SettingsImageSampler ims.fixed_subdivs=2 (4 spp)"
    assert "(stopped by spp: SettingsImageSampler ims.fixed_subdivs=2 (4 spp))" in res.summary.line()
    # adaptive: every pixel gets the minimum, none more than the maximum; a lenient threshold stops
    # pixels early (a diffuse floor under a uniform dome converges fast)
    res = render_scene(_lit_floor(type=1, dmc_minSubdivs=2, dmc_maxSubdivs=16, dmc_threshold=0.05), seed=2)
    assert res.summary.stopped_by == "noise" and "dmc_threshold=0.05" in res.summary.stop_setting
    assert res.spp.min() >= 16 and res.spp.max() < 256          # first check at adaptive_min_samples (16)
    # the command line overrides, and says so
    res = render_scene(_lit_floor(type=0, fixed_subdivs=2), spp=3, seed=1)
    assert res.summary.spp == 3 and res.summary.stop_setting == "--spp 3"


def test_settings_output_region_is_rendered_alone() -> None:
    s = _lit_floor(type=0, fixed_subdivs=1)
    s["out"]["rgn_left"], s["out"]["rgn_top"], s["out"]["rgn_width"], s["out"]["rgn_height"] = 4.0, 2.0, 8.0, 6.0
    cs = compile_scene(s)
    assert cs.region == (4, 2, 12, 8)
    res = render_compiled(cs, seed=0)
    inside = np.zeros((16, 16), bool)
    inside[2:8, 4:12] = True
    assert np.all(res.spp[inside] == 1) and np.all(res.spp[~inside] == 0)
    assert np.all(res.image[~inside] == 0) and res.image[inside].min() > 0
    assert res.summary.region == (4, 2, 12, 8)
    assert compile_scene(s, width=32).region == (8, 4, 24, 16)         # scaled with an overridden size
    s["out"]["rgn_width"] = 16.0
    s["out"]["rgn_height"] = 16.0
    s["out"]["rgn_left"] = s["out"]["rgn_top"] = 0.0
    assert compile_scene(s).region is None                              # the whole image


# -- filters ---------------------------------------------------------------------------------------

def _filter(kind: str, **params) -> tuple[PixelFilter | None, Warnings]:
    w = Warnings()
    s = _settings(**{kind: params})
    return scene_filter(s, w), w


@pytest.mark.parametrize("kind", ["FilterBox", "FilterArea", "FilterTriangle", "FilterGaussian", "FilterLanczos",
                                  "FilterSinc", "FilterCatmullRom", "FilterMitNet", "FilterCookVariable"])
def test_filter_samples_follow_the_kernel_with_unit_mean_weight(kind: str) -> None:
    f, w = _filter(kind)
    assert f is not None
    exact = kind in ("FilterBox", "FilterArea")
    assert any(d.code == "VRR01" for d in w.diagnostics) != exact      # the standard kernels are warned
    rng = np.random.default_rng(5)
    n = 200_000
    pos, wt = f.sample(rng.random((n, 2)))
    off = pos - 0.5
    assert np.abs(off).max() <= f.radius + 1e-9
    if wt is None:
        assert not f.negative
    else:
        assert f.negative and abs(wt.mean() - 1.0) < Z * wt.std() / np.sqrt(n)
    if f.shape == "separable":   # chi-square of one axis against |kernel|
        edges = np.linspace(-f.radius, f.radius, 41)
        obs, _ = np.histogram(off[:, 0], edges)
        fine = np.linspace(-f.radius, f.radius, 40 * 256 + 1)
        mid = 0.5 * (fine[1:] + fine[:-1])
        dens = np.abs(f.kernel(mid)) * np.diff(fine)
        exp = dens.reshape(40, 256).sum(axis=1) / dens.sum() * n
        keep = exp > 5
        stat = float((((obs - exp) ** 2) / exp)[keep].sum())
        assert stat < chi2_crit(int(keep.sum()) - 1), stat


def test_no_filter_plugin_is_the_one_pixel_box_and_bad_sizes_fall_back() -> None:
    assert scene_filter(_settings(), Warnings()) is None
    f, w = _filter("FilterBox", size=-1.0)
    assert f is not None and f.radius == 1.5 and any(d.code == "VRR04" for d in w.diagnostics)
    w = Warnings()
    s = _settings(FilterBox={"size": 0.5}, FilterArea={"size": 1.0})
    assert scene_filter(s, w).shape == "box" and any("2 image filter plugins" in m for m in w.messages)


def _edge(kind: str | None, **params) -> vrtools.Scene:
    """A 16 x 4 orthographic view 16 units wide of an emitter (radiance 1) covering x < 0.3 pixel
    widths left of the image centre... i.e. the emitter's edge at x = 0.3 (pixel units from the
    centre), black elsewhere."""
    s = base(16, 4, cam=Transform(np.eye(3), (0, 0, 5)), ortho_width=16.0, gi=False)
    v = np.array([[-50, -50, 0], [0.3, -50, 0], [0.3, 50, 0], [-50, 50, 0]], np.float32)
    add_mesh(s, "lamp", v, np.array([0, 1, 2, 0, 2, 3]), "BRDFLight", {"color": color(1.0)})
    if kind is not None:
        s.add(kind, "aa", params)
    return s


@pytest.mark.parametrize("kind, radius", [(None, 0.5), ("FilterBox", 1.5), ("FilterTriangle", 2.0)])
def test_filtered_edge_matches_the_kernel_integral(kind: str | None, radius: float) -> None:
    """Known answer: a pixel whose centre is at c (pixel units, from the edge) sees the fraction of
    the normalised kernel left of the edge: box (2R wide): clip((R - c) / 2R); tent of radius R:
    its cumulative integral."""
    res = render_scene(_edge(kind, size=radius), spp=256, seed=3)
    centres = np.arange(16) + 0.5 - 8.0 - 0.3          # pixel centres relative to the edge
    if kind == "FilterTriangle":
        t = np.clip(centres / radius, -1, 1)
        left = np.where(t < 0, 1 - 0.5 * (1 + t) ** 2, 0.5 * (1 - t) ** 2)
    else:
        left = np.clip((radius - centres) / (2 * radius), 0, 1)
    got = res.image[:, :, 0].mean(axis=0)
    se = np.sqrt(res.variance[:, :, 0].sum(axis=0)) / 4
    assert np.all(np.abs(got - left) <= Z * se + 2e-3), (got, left)


def test_negative_lobed_filter_keeps_a_flat_image_flat() -> None:
    """Lanczos' negative lobes are samples of negative weight: a uniform emitter filling the view
    still renders as its radiance (within the noise the sign flips add), with no bias."""
    s = _edge("FilterLanczos", size=2.0)
    s["lamp_geom"]["vertices"] = vrtools.TypedList("ListVector", np.array(
        [[-50, -50, 0], [50, -50, 0], [50, 50, 0], [-50, 50, 0]], np.float32))
    res = render_scene(s, spp=64, seed=4)
    mean = res.image[:, :, 0].mean()
    se = np.sqrt(res.variance[:, :, 0].sum()) / res.image[:, :, 0].size
    assert abs(mean - 1.0) <= Z * se + 1e-3 and se > 0


def test_cli_summary_names_the_setting_json_and_refuses_nan(tmp_path) -> None:
    import json
    path = tmp_path / "fixed.vrscene"
    vrtools.dump(_lit_floor(type=0, fixed_subdivs=2), str(path))
    code, out, err = run_vrtool("render", str(path), "-o", str(tmp_path / "f.exr"), "-q")
    assert code == 0, err
    assert out.startswith("render: 16x16, 4 spp,") and "(stopped by spp: SettingsImageSampler ims.fixed_subdivs=2" in out
    code, out, err = run_vrtool("render", str(path), "-o", str(tmp_path / "f.exr"), "--output-format", "json")
    assert code == 0 and err == "", err
    data = json.loads(out)
    assert data["spp"] == 4 and data["stopped_by"] == "spp" and data["seed"] == 0
    assert data["stop_setting"].startswith("SettingsImageSampler ims.fixed_subdivs=2")
    alias = json.loads(run_vrtool("render", str(path), "-o", str(tmp_path / "f.exr"), "--json")[1])
    assert alias.keys() == data.keys()
    assert alias["mean"] == data["mean"]                       # the same seed: the same image
    for opt in ("--time", "--noise-threshold"):
        code, _, err = run_vrtool("render", str(path), "-o", str(tmp_path / "f.exr"), opt, "nan")
        assert code == 2 and "not a finite number" in err
