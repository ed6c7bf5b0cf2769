"""Images a compositor expects: EXR alpha (coverage) and Z = the farthest value on misses, RGBA PNG with straight
alpha, the EXR's metadata (software, camera matrices, chromaticities, render settings; no capture
date unless asked: the same render writes the same bytes), values beyond a file's range clamped
with a warning."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

import vrtools
from vrtools import Color, Transform
from vrtools.render import render_scene, write_outputs

from .scenes import add_mesh, base, color

oiio = pytest.importorskip("OpenImageIO")


def _half_lamp(bg: Color | None = Color(0.0, 0.0, 0.5), dome: dict | None = None) -> vrtools.Scene:
    """A 16 x 4 orthographic view of an emitter (radiance 0.5) covering x < 0.3 pixel widths right of
    the centre, over SettingsEnvironment's background ``bg`` (or a dome)."""
    s = base(16, 4, cam=Transform(np.eye(3), (0, 0, 5)), ortho_width=16.0, gi=False)
    v = np.array([[-50, -50, 0], [0.3, -50, 0], [0.3, 50, 0], [-50, 50, 0]], np.float32)
    add_mesh(s, "lamp", v, np.array([0, 1, 2, 0, 2, 3]), "BRDFLight", {"color": color(0.5)})
    if bg is not None:
        s.add("SettingsEnvironment", "env", {"bg_color": bg})
    if dome is not None:
        s.add("LightDome", "dome", dome)
    return s


def _read(path) -> tuple[list[str], np.ndarray, dict]:
    buf = oiio.ImageBuf(str(path))
    spec = buf.spec()
    return list(spec.channelnames), np.asarray(buf.get_pixels(oiio.FLOAT)), \
        {a.name: a.value for a in spec.extra_attribs}


def test_exr_alpha_is_coverage_and_z_is_far_on_misses(tmp_path) -> None:
    res = render_scene(_half_lamp(), spp=64, seed=1)
    write_outputs(res, [str(tmp_path / "a.exr")])
    names, px, _ = _read(tmp_path / "a.exr")
    a, z = px[..., names.index("A")], px[..., names.index("Z")]
    assert np.all(a[:, :8] == 1) and np.all(a[:, 9:] == 0)              # the emitter, the background
    assert 0.2 < a[:, 8].mean() < 0.4                                   # the edge pixel: 0.3 covered
    np.testing.assert_allclose(z[:, :9], 5.0, rtol=1e-6)                # distance where something is hit
    assert np.all(z[:, 9:] == np.finfo(np.float32).max)                 # nothing hit: the farthest float
    assert np.all(np.isinf(res.aovs["depth"][:, 9:]))                   # (inf in memory)
    # the EXR's RGB keeps the background (associated alpha with A = 0, as V-Ray writes it)
    np.testing.assert_allclose(px[:, 10:, :3], np.broadcast_to([0, 0, 0.5], (4, 6, 3)), atol=1e-6)


@pytest.mark.parametrize("affect, expected", [(1, 1.0), (0, 0.0)])
def test_a_visible_dome_is_opaque_when_it_affects_alpha(tmp_path, affect: int, expected: float) -> None:
    res = render_scene(_half_lamp(bg=None, dome={"color": color(0.2), "affect_alpha": affect}), spp=4, seed=2)
    assert np.all(res.aovs["alpha"][:, 9:] == expected)
    res = render_scene(_half_lamp(bg=None, dome={"color": color(0.2), "invisible": 1}), spp=4, seed=2)
    assert np.all(res.aovs["alpha"][:, 9:] == 0)                          # an invisible dome is not seen


def test_png_is_rgba_with_straight_alpha(tmp_path) -> None:
    res = render_scene(_half_lamp(), spp=256, seed=3)
    write_outputs(res, [str(tmp_path / "a.png")])
    spec = oiio.ImageInput.open(str(tmp_path / "a.png")).spec()
    assert spec.nchannels == 4 and spec.alpha_channel == 3
    config = oiio.ImageSpec()
    config.attribute("oiio:UnassociatedAlpha", 1)              # the file's values, not premultiplied on read
    raw = oiio.ImageInput.open(str(tmp_path / "a.png"), config)
    raw_px = np.asarray(raw.read_image(oiio.UINT8))
    raw.close()
    assert np.all(raw_px[:, :8, 3] == 255) and np.all(raw_px[:, 9:] == 0)   # background: transparent
    full = raw_px[0, 4, :3].astype(int)
    assert abs(int(raw_px[:, 8, 3].mean()) - round(0.3 * 255)) < 20
    # the edge pixel's colour is the emitter's (the blue background is left out), not a mix
    assert np.all(np.abs(raw_px[:, 8, :3].astype(int) - full) <= 8), (raw_px[:, 8], full)


def test_no_alpha_when_settings_output_says_so(tmp_path) -> None:
    s = _half_lamp()
    s["out"]["img_noAlpha"] = 1
    res = render_scene(s, spp=2, seed=0)
    write_outputs(res, [str(tmp_path / "n.exr"), str(tmp_path / "n.png")])
    assert "A" not in _read(tmp_path / "n.exr")[0]
    assert oiio.ImageBuf(str(tmp_path / "n.png")).spec().nchannels == 3


def test_exr_metadata_documents_the_render_and_has_no_date(tmp_path) -> None:
    cam = Transform(np.array([[0.0, 0, -1], [0, 1, 0], [1, 0, 0]]), (10.0, 2.0, -3.0))   # looks down +X
    s = base(40, 20, cam=cam, fov=np.radians(60.0))
    s.add("LightDome", "dome", {"color": color(1.0)})
    res = render_scene(s, spp=2, seed=7)
    paths = [str(tmp_path / "m1.exr"), str(tmp_path / "m2.exr")]
    write_outputs(res, paths[:1])
    write_outputs(render_scene(s, spp=2, seed=7), paths[1:])
    digest = [hashlib.sha256(open(p, "rb").read()).hexdigest() for p in paths]
    assert digest[0] == digest[1]                         # the same render, the same bytes: no date
    _, _, meta = _read(paths[0])
    assert "DateTime" not in meta and "capDate" not in meta
    assert meta["software"].startswith("vrtools ")
    np.testing.assert_allclose(meta["chromaticities"], [0.64, 0.33, 0.30, 0.60, 0.15, 0.06, 0.3127, 0.3290],
                               atol=1e-6)
    assert meta["vrtools:spp"] == 2 and meta["vrtools:seed"] == 7 and meta["vrtools:stoppedBy"] == "spp: --spp 2"
    assert meta["vrtools:pixelFilter"] == "1-pixel box" and "max 2 spp" in meta["vrtools:sampling"]
    w2c = np.array(meta["worldToCamera"], np.float64).reshape(4, 4)       # row vectors: p' = p M
    ahead = np.array([15.0, 2.0, -3.0, 1.0])                            # 5 units along the view (+X)
    np.testing.assert_allclose(ahead @ w2c, [0, 0, -5, 1], atol=1e-5)
    np.testing.assert_allclose(np.array([10.0, 2.0, -3.0, 1.0]) @ w2c, [0, 0, 0, 1], atol=1e-5)
    ndc = np.array(meta["worldToNDC"], np.float64).reshape(4, 4)
    t = np.tan(np.radians(30.0))
    for world, expected in (([15.0, 2.0, -3.0], (0, 0)),                          # the centre
                            ([15.0, 2.0, -3.0 + 5 * t], (1, 0)),                  # the right edge (+Z world)
                            ([15.0, 2.0 + 5 * t * 0.5, -3.0], (0, 1))):           # the top edge
        p = np.array([*world, 1.0]) @ ndc
        np.testing.assert_allclose(p[:2] / p[3], expected, atol=1e-5)
    write_outputs(res, [str(tmp_path / "t.exr")], timestamp=True)
    assert "DateTime" in _read(tmp_path / "t.exr")[2]


def test_values_beyond_the_file_range_are_clamped_with_a_warning(tmp_path) -> None:
    s = _half_lamp(bg=None)
    s["lamp_brdf"]["color"] = Color(1e5, 1e5, 1e5)
    res = render_scene(s, spp=4, seed=0)
    write_outputs(res, [str(tmp_path / "h.exr")], half=True)
    names, px, _ = _read(tmp_path / "h.exr")
    z = px[..., names.index("Z")]
    assert px[..., :3].max() == 65504.0 and (z == 65504.0).any() and np.isfinite(z).all()   # misses: farthest half
    clamped = [d for d in res.warnings if d.code == "VRR07"]
    assert clamped and "beyond the half range" in clamped[0].message and "h.exr" in clamped[0].message
