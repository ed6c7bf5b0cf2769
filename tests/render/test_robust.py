"""Numerics and plumbing: Fresnel, GGX sampling, scale invariance, reproducibility, warnings, CLI entry."""

from __future__ import annotations

import importlib.util
import os

import numpy as np
import pytest

import vrtools
from vrtools import Color, PluginRef, Transform
from vrtools.render import render_file, render_scene, write_outputs
from vrtools.render.bsdf import cosine_sample, fresnel_dielectric, ggx_d, ggx_sample_h

from .scenes import add_mesh, base, color, plane
from .stats import chi2_crit

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _cornell():
    spec = importlib.util.spec_from_file_location("make_cornell", os.path.join(ROOT, "fixtures/render/make_cornell.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_fresnel_normal_grazing_brewster_tir():
    n = 1.5
    assert fresnel_dielectric(np.array([1.0]), np.array([n]))[0] == pytest.approx(((n - 1) / (n + 1)) ** 2, rel=1e-12)
    assert fresnel_dielectric(np.array([1e-9]), np.array([n]))[0] == pytest.approx(1.0, abs=1e-6)
    tb = np.arctan(n)  # Brewster: p-polarised reflectance vanishes, F = Rs / 2
    ti = np.arcsin(np.sin(tb) / n)
    rs = ((np.cos(tb) - n * np.cos(ti)) / (np.cos(tb) + n * np.cos(ti))) ** 2
    assert fresnel_dielectric(np.array([np.cos(tb)]), np.array([n]))[0] == pytest.approx(rs / 2, rel=1e-9)
    # from inside: total internal reflection beyond the critical angle
    crit = np.arcsin(1 / n)
    assert fresnel_dielectric(np.array([np.cos(crit + 0.01)]), np.array([1 / n]))[0] == 1.0
    assert fresnel_dielectric(np.array([np.cos(crit - 0.01)]), np.array([1 / n]))[0] < 1.0


def _chi2_stat(cos_samples, pdf_cos, bins=40):
    """Chi-square of cos(theta) samples against a pdf over cos(theta) (azimuth is uniform by construction)."""
    edges = np.linspace(0, 1, bins + 1)
    obs, _ = np.histogram(cos_samples, edges)
    fine = np.linspace(0, 1, bins * 4096 + 1)
    mid = 0.5 * (fine[1:] + fine[:-1])
    exp = (pdf_cos(mid) * np.diff(fine)).reshape(bins, 4096).sum(axis=1) * len(cos_samples)
    keep = exp > 5
    return float((((obs - exp) ** 2) / exp)[keep].sum()), int(keep.sum()) - 1


@pytest.mark.parametrize("alpha", [None, 0.05, 0.3, 0.8])
def test_chi2_sampling_cosine_and_ggx(alpha):
    rng = np.random.default_rng(11)
    n = 400_000
    u1, u2 = rng.random(n), rng.random(n)
    if alpha is None:
        c = cosine_sample(u1, u2)[:, 2]
        pdf = lambda x: 2 * x                                # cos-weighted: p(cos) = 2 cos
    else:
        a = np.full(n, alpha)
        c = ggx_sample_h(u1, u2, a)[:, 2]
        pdf = lambda x: ggx_d(x, np.full_like(x, alpha)) * x * 2 * np.pi   # D cos dOmega, dOmega = 2 pi dcos
    stat, dof = _chi2_stat(c, pdf)
    crit = chi2_crit(dof)
    assert stat < crit, (stat, crit, dof)


def test_scale_invariance_no_nan_no_leaks():
    mk = _cornell()
    ref = render_scene(mk.build(width=32, height=32), spp=16, seed=3)
    for scale, off in ((1e-3, (0, 0, 0)), (1e5, (0, 0, 0)), (1.0, (1e5, -3e4, 2e5)), (1e-3, (1e3, 0, 0))):
        res = render_scene(mk.build(scale=scale, offset=off, width=32, height=32), spp=16, seed=3)
        assert res.summary.nonfinite == 0 and np.isfinite(res.image).all()
        # the same camera rays and random numbers: equal up to float round-off driven path changes
        diff = abs(res.image.mean() - ref.image.mean()) / ref.image.mean()
        assert diff < 0.02, (scale, off, diff)


def test_camera_1e6_away():
    mk = _cornell()
    fov0 = np.radians(39.3077)
    means = []
    for dist in (1e3, 1e6):
        s = mk.build(width=32, height=32)
        s["camera"]["transform"] = Transform(np.eye(3), (0, 0, dist))
        s["camera"]["fov"] = float(2 * np.arctan(np.tan(fov0 / 2) * 3.9 / dist))
        res = render_scene(s, spp=16, seed=5)
        assert res.summary.nonfinite == 0 and res.image.max() > 0
        means.append(res.image.mean())
    assert abs(means[0] - means[1]) / means[0] < 0.03, means


def test_reproducible_with_seed():
    mk = _cornell()
    a = render_scene(mk.build(width=16, height=16), spp=4, seed=9).image
    b = render_scene(mk.build(width=16, height=16), spp=4, seed=9).image
    c = render_scene(mk.build(width=16, height=16), spp=4, seed=10).image
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_degenerate_and_sliver_triangles_no_nan():
    s = base(16, 16, cam=Transform(np.eye(3), (0, 0, 3)))
    v, f = plane(2.0)
    add_mesh(s, "floor", v, f, "BRDFDiffuse", {"color": color(0.8)}, Transform(np.eye(3), (0, 0, -1)))
    v2 = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 0, 0], [1, 1e-7, 0], [1, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0]],
                  np.float32)
    add_mesh(s, "junk", v2, np.arange(9), "BRDFVRayMtl", {"reflect": color(1.0), "reflect_glossiness": 0.7})
    s.add("LightOmni", "L", {"transform": Transform(np.eye(3), (0, 0, 2)), "intensity": 5.0})
    res = render_scene(s, spp=8, seed=0)
    assert res.summary.nonfinite == 0 and np.isfinite(res.image).all() and res.image.max() > 0


def test_unknown_material_warns_and_invisible_payload_not_read():
    s = base(8, 8, cam=Transform(np.eye(3), (0, 0, 3)))
    v, f = plane(2.0)
    add_mesh(s, "floor", v, f, "BRDFCarPaint", {}, Transform(np.eye(3), (0, 0, -1)))
    s.add("GeomStaticMesh", "broken", {"vertices": vrtools.TypedList("ListVector", np.zeros((1, 3), np.float32)),
                                       "faces": vrtools.TypedList("ListInt", np.array([0, 5, 9], np.int32))})
    s.add("Node", "hidden", {"geometry": PluginRef("broken"), "visible": 0})
    s.add("LightDome", "dome", {"color": Color(1, 1, 1)})
    res = render_scene(s, spp=2, seed=0)
    msgs = " | ".join(d.message for d in res.warnings)
    assert "BRDFCarPaint floor_brdf" in msgs and "grey diffuse" in msgs
    assert "broken" not in msgs
    carpaint = next(d for d in res.warnings if "BRDFCarPaint" in d.message)
    assert (carpaint.code, carpaint.name, carpaint.pointer) == ("VRR02", "unsupported-plugin", "BRDFCarPaint@floor_brdf")
    assert carpaint.loc is None                   # made in memory: no place in a file


def test_render_file_and_write_outputs_write_png_and_exr(tmp_path):
    mk = _cornell()
    scene_path = tmp_path / "c.vrscene"
    vrtools.dump(mk.build(width=24, height=24), str(scene_path))
    import OpenImageIO as oiio
    res = render_file(str(scene_path), spp=2, seed=1)
    outs = [str(tmp_path / "o.png"), str(tmp_path / "o.exr")]
    assert write_outputs(res, outs) == outs == res.summary.outputs
    summ = res.summary
    assert summ.width == 24 and summ.spp == 2
    line = summ.line()
    assert "24x24" in line and "2 spp" in line and "Mrays/s" in line and "warning" in line
    assert line.endswith(f"-> {outs[0]}, {outs[1]}")
    for out in outs:
        assert oiio.ImageBuf(out).spec().width == 24
    # region + noise threshold + size override
    summ = render_file(str(scene_path), spp=64, noise_threshold=0.5, width=16, height=16, region=(4, 4, 12, 12),
                       camera="camera", seed=0).summary
    assert summ.stopped_by == "noise" and summ.spp < 64 and summ.width == 16
    with pytest.raises(ValueError):
        render_file(str(scene_path), spp=1, camera="nope")


def test_vrtool_render_cli_writes_png_and_prints_the_summary(tmp_path) -> None:
    from click.testing import CliRunner
    from vrtools.cli import main
    from ..conftest import FIXTURES
    out = tmp_path / "c.png"
    r = CliRunner().invoke(main, ["render", str(FIXTURES / "render" / "cornell.vrscene"), "-o", str(out),
                                  "--spp", "2", "--width", "32", "--height", "32", "-q"])
    assert r.exit_code == 0, r.output
    assert r.stdout.startswith("render: 32x32, 2 spp,") and out.stat().st_size > 0
    bad = CliRunner().invoke(main, ["render", str(FIXTURES / "render" / "cornell.vrscene"), "-o", str(out),
                                    "--camera", "nope", "-q"])
    assert bad.exit_code == 2 and "nope" in bad.stderr


def test_render_progress_off_a_terminal_writes_nothing(tmp_path) -> None:
    """Without -q but with stderr not a terminal (a CI log, a pipe), `vrtool render` draws no bar:
    stderr holds the warnings and nothing else -- no carriage return ever reaches a log."""
    from click.testing import CliRunner
    from vrtools.cli import main
    s = base(16, 16)
    add_mesh(s, "floor", *plane(), "BRDFCarPaint", {})              # one warning to print
    scene_path = tmp_path / "w.vrscene"
    vrtools.dump(s, str(scene_path))
    r = CliRunner().invoke(main, ["render", str(scene_path), "-o", str(tmp_path / "w.exr"), "--spp", "4"])
    assert r.exit_code == 0, r.output
    assert "\r" not in r.stderr and "\r" not in r.stdout
    assert r.stderr.splitlines() == [
        "warning: BRDFCarPaint floor_brdf: material type BRDFCarPaint is not supported; rendered as grey diffuse (0.5)",
        "warning: scene: no supported, enabled light; the image shows only emission and background"]
    assert r.stdout.startswith("render: 16x16, 4 spp,") and "2 warnings" in r.stdout


def test_render_progress_on_a_terminal_ends_at_one(tmp_path) -> None:
    """The progress callback gets non-decreasing fractions below 1 while sampling and 1 once, at the
    end; drawn by vrtools.progress on a terminal, the bar ends its line."""
    import io
    from vrtools.progress import ProgressBar
    calls: list[tuple[str, float, str]] = []
    s = base(16, 16)
    add_mesh(s, "floor", *plane(), "BRDFDiffuse", {"color": color(0.5)})
    s.add("LightDome", "dome", {"color": Color(1, 1, 1)})
    render_scene(s, spp=8, seed=0, progress=lambda *a: calls.append(a))
    fractions = [f for _, f, _ in calls]
    assert fractions == sorted(fractions) and fractions.count(1.0) == 1 and calls[-1][:2] == ("done", 1.0)
    assert calls[0] == ("compiling", 0.0, "")
    assert all(stage == "sampling" and "spp" in detail for stage, _, detail in calls[1:-1])

    class Tty(io.StringIO):
        def isatty(self) -> bool:
            return True
    tty = Tty()
    render_scene(s, spp=8, seed=0, progress=ProgressBar("render", tty, interval=0.0))
    assert tty.getvalue().startswith("\rrender  compiling") and tty.getvalue().endswith("\n")
    assert "done" in tty.getvalue().rsplit("\r", 1)[1] and "100%" in tty.getvalue().rsplit("\r", 1)[1]


def test_color_mapping_clamp_output_and_legacy_warnings():
    """clamp_output clamps the display image at clamp_level (before the display curve);
    linearWorkflow=1 and affect_background=0 are named as ignored."""
    from vrtools.render import color_map
    from vrtools.render.compile import compile_scene
    img = np.full((1, 2, 3), 0.8)
    img[0, 1] = 0.3
    out = color_map(img, {"type": 0, "gamma": 1.0, "clamp_level": 0.5})
    srgb = lambda c: 1.055 * c ** (1 / 2.4) - 0.055
    np.testing.assert_allclose(out[0, 0], srgb(0.5))
    np.testing.assert_allclose(out[0, 1], srgb(0.3))
    s = base(4, 4)
    s.add("SettingsColorMapping", "cm", {"clamp_output": 1, "clamp_level": 0.5, "linearWorkflow": 1,
                                         "affect_background": 0})
    cs = compile_scene(s)
    assert cs.color_mapping["clamp_level"] == 0.5
    joined = "\n".join(cs.warnings.messages)
    assert "linearWorkflow=1" in joined and "affect_background=0" in joined
