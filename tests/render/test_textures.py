"""Constant texture evaluation (Maya-style networks must not render black) and warnings."""

from __future__ import annotations

import numpy as np

import vrtools
from vrtools.render.compile import compile_scene
from vrtools.render.codes import Warnings
from vrtools.render.textures import TextureEvaluator

NETWORK = """
TexAColorOp amount {
  color_a=AColor(0.5, 0.5, 0.5, 1);
  mult_a=0.8;
  color_b=AColor(0.1, 0.2, 0.3, 1);
}
TexChecker checker {
  white_color=AColor(1, 1, 1, 1);
  black_color=AColor(0, 0, 0, 1);
}
BRDFDiffuse maya@brdf {
  color=Color(0, 0, 0);
  color_tex=amount;
}
"""


def test_texacolorop_outputs_and_modes() -> None:
    scene = vrtools.loads(NETWORK)
    warnings = Warnings()
    tex = TextureEvaluator(scene, warnings)
    np.testing.assert_allclose(tex.color(vrtools.PluginRef("amount")), [0.4, 0.4, 0.4])        # mode 0: result_a
    np.testing.assert_allclose(tex.color(vrtools.OutputRef("amount", "sum")), [0.5, 0.6, 0.7])
    np.testing.assert_allclose(tex.color(vrtools.OutputRef("amount", "product")), [0.04, 0.08, 0.12])
    np.testing.assert_allclose(tex.color(vrtools.OutputRef("amount", "red")), [0.4, 0.4, 0.4])
    np.testing.assert_allclose(tex.color(vrtools.PluginRef("checker")), [0.5, 0.5, 0.5])
    assert warnings.messages == ["TexChecker checker: rendered as the average of its two colours"]
    assert [(d.code, d.pointer, d.loc.line) for d in warnings.diagnostics] == [("VRR01", "TexChecker@checker", 7)]
    assert tex.color(vrtools.PluginRef("missing")) is None


def test_brdfdiffuse_color_tex_wins_over_color() -> None:
    text = NETWORK + """
MtlSingleBRDF maya@mtl {
  brdf=maya@brdf;
}
GeomStaticMesh tri@mesh {
  vertices=ListVector(Vector(-1,-1,-5), Vector(1,-1,-5), Vector(0,1,-5));
  faces=ListInt(0,1,2);
}
Node tri@node {
  geometry=tri@mesh;
  material=maya@mtl;
}
RenderView cam {
  fov=1;
}
SunLight sun {
  intensity_multiplier=0.5;
}
Mystery lens {
  x=1;
}
"""
    cs = compile_scene(vrtools.loads(text), width=8, height=8)
    np.testing.assert_allclose(cs.materials["diffuse"][0], [0.4, 0.4, 0.4])
    joined = "\n".join(cs.warnings.messages)
    assert "Mystery lens: not a plugin vrtools knows" in joined


def test_exr_has_albedo_normal_depth_and_variance_layers(tmp_path) -> None:
    import OpenImageIO as oiio
    from vrtools.render import render_file, write_outputs
    from ..conftest import FIXTURES
    out = tmp_path / "c.exr"
    write_outputs(render_file(str(FIXTURES / "render" / "cornell.vrscene"), spp=2, width=24, height=24), [str(out)])
    buf = oiio.ImageBuf(str(out))
    names = list(buf.spec().channelnames)
    assert names[:4] == ["R", "G", "B", "A"]
    for layer in ("albedo.R", "N.R", "N.G", "N.B", "Z", "variance.R"):
        assert layer in names, names
    px = np.asarray(buf.get_pixels(oiio.FLOAT))
    n = px[..., [names.index("N.R"), names.index("N.G"), names.index("N.B")]]
    lengths = np.linalg.norm(n, axis=2)
    assert np.allclose(lengths[lengths > 0], 1.0, atol=1e-3)     # unit normals where something was hit
    z = px[..., names.index("Z")]
    far = np.finfo(np.float32).max
    assert (z > 0).all() and (z < far).mean() > 0.9                    # the box fills the frame
    assert np.array_equal(z == far, px[..., 3] == 0) and np.isfinite(z).all()   # nothing hit: farthest
    assert [p.name for p in tmp_path.iterdir()] == ["c.exr"]          # no temporary left behind


# -- spatially varying textures ---------------------------------------------------------------------

from vrtools import Color, PluginRef, Transform, TypedList  # noqa: E402
from vrtools.render import render_scene  # noqa: E402
from vrtools.render.textures import Hits, sample_image  # noqa: E402
from vrtools.vray.bitmap import srgb_to_linear  # noqa: E402

from .scenes import base  # noqa: E402

N = 8   # image size: 8 x 8 pixels over the plane [-1, 1]^2, UV = ((x + 1) / 2, (y + 1) / 2)


def _uv_plane(s: vrtools.Scene, mtl_brdf: dict, channel: int = 1, with_uv: bool = True) -> None:
    v = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    f = np.array([0, 1, 2, 0, 2, 3], np.int32)
    geom = {"vertices": TypedList("ListVector", v), "faces": TypedList("ListInt", f)}
    if with_uv:
        uvw = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float32)
        geom["map_channels"] = [[channel, TypedList("ListVector", uvw), TypedList("ListInt", f)]]
    s.add("GeomStaticMesh", "plane_geom", geom)
    s.add("BRDFVRayMtl", "plane_brdf", mtl_brdf)
    s.add("MtlSingleBRDF", "plane_mtl", {"brdf": PluginRef("plane_brdf")})
    s.add("Node", "plane", {"geometry": PluginRef("plane_geom"), "material": PluginRef("plane_mtl"),
                            "transform": Transform(np.eye(3), (0, 0, 0))})


def _pixel_uv() -> tuple[np.ndarray, np.ndarray]:
    k = (np.arange(N) + 0.5) / N
    return np.meshgrid(k, 1.0 - k)      # u across, v up (row 0 at the top)


def _write(path, pixels: np.ndarray, fmt: str = "float") -> str:
    import OpenImageIO as oiio
    spec = oiio.ImageSpec(pixels.shape[1], pixels.shape[0], pixels.shape[2],
                          oiio.FLOAT if fmt == "float" else oiio.UINT8)
    out = oiio.ImageOutput.create(str(path))
    out.open(str(path), spec)
    out.write_image(pixels.astype(np.float32) if fmt == "float" else pixels.astype(np.uint8))
    out.close()
    return str(path)


def _albedo(s: vrtools.Scene, tmp_path) -> tuple[np.ndarray, list[str]]:
    res = render_scene(s, spp=2, seed=0, base_dir=str(tmp_path))
    return res.aovs["albedo"], res.compiled.warnings.messages


def test_bitmap_texture_per_hit_nearest(tmp_path) -> None:
    """A 4 x 4 float bitmap, nearest lookup: every 2 x 2 pixel block shows exactly its texel."""
    rng = np.random.default_rng(0)
    img = rng.random((4, 4, 3))
    _write(tmp_path / "tex.exr", img)
    s = base(N, N, ortho_width=2.0)
    s.add("BitmapBuffer", "buf", {"file": "tex.exr", "color_space": 0, "filter_type": -1})
    s.add("UVWGenChannel", "uvw", {"uvw_channel": 1})
    s.add("TexBitmap", "bmp", {"bitmap": PluginRef("buf"), "uvwgen": PluginRef("uvw")})
    _uv_plane(s, {"diffuse": PluginRef("bmp")})
    alb, warns = _albedo(s, tmp_path)
    expected = np.repeat(np.repeat(img, 2, axis=0), 2, axis=1)
    np.testing.assert_allclose(alb, expected, atol=1e-6)
    assert not any("average" in m for m in warns), warns


def test_bitmap_srgb_decoding_and_color_mult(tmp_path) -> None:
    """An 8-bit PNG of value 128 with color_space 2 decodes to sRGB^-1(128/255), then
    color_mult/color_offset apply; color_space 1 with gamma 0.4545 raises to 1/0.4545."""
    _write(tmp_path / "grey.png", np.full((2, 2, 3), 128), fmt="uint8")
    for cs_, expect in ((2, srgb_to_linear(np.array(128 / 255))), (1, (128 / 255) ** (1 / 0.4545))):
        s = base(N, N, ortho_width=2.0)
        s.add("BitmapBuffer", "buf", {"file": "grey.png", "color_space": cs_, "gamma": 0.4545})
        s.add("TexBitmap", "bmp", {"bitmap": PluginRef("buf"), "color_mult": Color(1.0, 0.5, 2.0),
                                   "color_offset": Color(0.1, 0.0, 0.0)})
        _uv_plane(s, {"diffuse": PluginRef("bmp")})
        alb, warns = _albedo(s, tmp_path)
        np.testing.assert_allclose(alb[2:6, 2:6], np.broadcast_to(expect * np.array([1.0, 0.5, 2.0]) + [0.1, 0, 0],
                                                                  (4, 4, 3)), atol=2e-6)
        assert any("BitmapBuffer buf: filter_type 1" in m for m in warns)


def test_bitmap_with_both_color_parameters_decodes_alike_on_a_surface_and_a_dome(tmp_path) -> None:
    """One BitmapBuffer writing both ``color_space`` (0, linear) and ``transfer_function`` (2, sRGB)
    decodes the same wherever it is used: ``transfer_function`` decides (V-Ray's precedence, VR310),
    so a surface texture's albedo and the dome the camera sees are both sRGB^-1(128/255)."""
    _write(tmp_path / "grey.png", np.full((2, 4, 3), 128), fmt="uint8")
    expect = float(srgb_to_linear(np.array(128 / 255)))
    both = {"file": "grey.png", "color_space": 0, "transfer_function": 2}
    surface = base(N, N, ortho_width=2.0)
    surface.add("BitmapBuffer", "buf", dict(both))
    surface.add("TexBitmap", "bmp", {"bitmap": PluginRef("buf")})
    _uv_plane(surface, {"diffuse": PluginRef("bmp")})
    alb, _ = _albedo(surface, tmp_path)
    dome = base(4, 4, gi=False)                  # no geometry: every camera ray sees the dome
    dome.add("BitmapBuffer", "buf", dict(both))
    dome.add("UVWGenEnvironment", "uvw", {"mapping_type": "spherical"})
    dome.add("TexBitmap", "bmp", {"bitmap": PluginRef("buf"), "uvwgen": PluginRef("uvw")})
    dome.add("LightDome", "dome", {"use_dome_tex": 1, "dome_tex": PluginRef("bmp"), "dome_spherical": 1})
    sky = render_scene(dome, spp=2, seed=0, base_dir=str(tmp_path)).image
    np.testing.assert_allclose(alb, expect, atol=1e-6)
    np.testing.assert_allclose(sky, expect, atol=1e-6)
    np.testing.assert_allclose(alb.mean(axis=(0, 1)), sky.mean(axis=(0, 1)), atol=1e-6)


def test_checker_over_uv_with_uvw_transform() -> None:
    """uvw_transform scales UV by 2: 4 x 4 checker cells of 2 x 2 pixels, white where
    floor(2u') + floor(2v') is even."""
    s = base(N, N, ortho_width=2.0)
    s.add("UVWGenChannel", "uvw", {"uvw_channel": 1, "uvw_transform": Transform(np.diag([2.0, 2.0, 1.0]), (0, 0, 0))})
    s.add("TexChecker", "chk", {"white_color": Color(0.9, 0.8, 0.7), "black_color": Color(0.1, 0.2, 0.3),
                                "uvwgen": PluginRef("uvw")})
    _uv_plane(s, {"diffuse": PluginRef("chk")})
    alb, warns = _albedo(s, ".")
    u, v = _pixel_uv()
    even = (np.floor(4 * u) + np.floor(4 * v)) % 2 == 0
    expected = np.where(even[..., None], [0.9, 0.8, 0.7], [0.1, 0.2, 0.3])
    np.testing.assert_allclose(alb, expected, atol=1e-6)
    assert not any("average" in m for m in warns), warns


def test_missing_channel_shows_nouvw_color_and_untextured_scenes_pay_nothing() -> None:
    s = base(N, N, ortho_width=2.0)
    s.add("UVWGenChannel", "uvw", {"uvw_channel": 3})
    s.add("TexChecker", "chk", {"uvwgen": PluginRef("uvw"), "nouvw_color": Color(0.25, 0.5, 0.75)})
    _uv_plane(s, {"diffuse": PluginRef("chk")}, channel=1)
    alb, warns = _albedo(s, ".")
    np.testing.assert_allclose(alb, np.broadcast_to([0.25, 0.5, 0.75], alb.shape), atol=1e-9)
    assert any("Node plane: its mesh has no map channel 3" in m for m in warns), warns
    plain = base(N, N, ortho_width=2.0)
    _uv_plane(plain, {"diffuse": Color(0.3, 0.3, 0.3)})
    cs = compile_scene(plain)
    assert cs.uvw == {} and not cs.materials["textures"]


def test_vrmesh_map_channel(tmp_path) -> None:
    """GeomMeshFile: the .vrmesh UV channel reaches the texture (a checker, as above)."""
    from vrtools.vray.mesh import MapChannel, TriMesh
    from vrtools.vray.vrmesh import read_vrmesh, write_vrmesh
    v = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    f = np.array([[0, 1, 2], [0, 2, 3]], np.int32)
    uv = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float32)
    write_vrmesh(tmp_path / "p.vrmesh", [TriMesh(v, f, channels=[MapChannel("uv", uv, f.copy())])])
    index = read_vrmesh(tmp_path / "p.vrmesh").map_channel_info()[0]["index"]
    s = base(N, N, ortho_width=2.0)
    s.add("GeomMeshFile", "g", {"file": "p.vrmesh"})
    s.add("UVWGenChannel", "uvw", {"uvw_channel": index})
    s.add("TexChecker", "chk", {"white_color": Color(1, 1, 1), "black_color": Color(0, 0, 0),
                                "uvwgen": PluginRef("uvw")})
    s.add("BRDFDiffuse", "b", {"color": PluginRef("chk")})
    s.add("MtlSingleBRDF", "m", {"brdf": PluginRef("b")})
    s.add("Node", "n", {"geometry": PluginRef("g"), "material": PluginRef("m"),
                        "transform": Transform(np.eye(3), (0, 0, 0))})
    alb, _ = _albedo(s, tmp_path)
    u, v_ = _pixel_uv()
    even = (np.floor(2 * u) + np.floor(2 * v_)) % 2 == 0
    np.testing.assert_allclose(alb[..., 0], even.astype(float), atol=1e-6)


def test_bilinear_lookup_and_wrap() -> None:
    img = np.zeros((2, 2, 4), np.float32)
    img[0, 0, 0], img[0, 1, 0], img[1, 0, 0], img[1, 1, 0] = 1.0, 2.0, 3.0, 4.0   # row 0 = top (v = 1)
    u = np.array([0.25, 0.75, 0.5, 0.5, 0.0])
    v = np.array([0.75, 0.75, 0.5, 0.25, 0.75])
    r = sample_image(img, u, v)[:, 0]
    # texel centres; the middle is the average; u = 0 is halfway between the last and the first column (wrap)
    np.testing.assert_allclose(r, [1.0, 2.0, 2.5, 3.5, 1.5])


def test_place2d_repeat_and_hits_interpolation() -> None:
    """UVWGenMayaPlace2dTexture repeat_u/v = 4 on the corpus-style checker; barycentric UV."""
    s = vrtools.loads("")
    s.add("UVWGenMayaPlace2dTexture", "p2d", {"uvw_channel": 0, "repeat_u": 4.0, "repeat_v": 4.0})
    s.add("TexChecker", "chk", {"uvwgen": PluginRef("p2d"), "white_color": Color(1, 1, 1),
                                "black_color": Color(0, 0, 0)})
    warnings = Warnings()
    tex = TextureEvaluator(s, warnings).node(PluginRef("chk"))
    assert tex is not None and not tex.const and tex.channels == {0}
    table = {0: np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]]], np.float32)}
    b1 = np.array([0.05, 0.2, 0.3])
    b2 = np.array([0.05, 0.05, 0.2])
    hits = Hits(np.zeros(3, np.int64), b1, b2, table)
    np.testing.assert_allclose(hits.uvw(0)[:, :2], np.stack([b1, b2], 1))
    got = tex.eval(hits)[:, 0]
    expect = ((np.floor(8 * b1) + np.floor(8 * b2)) % 2 == 0).astype(float)
    np.testing.assert_allclose(got, expect)
    assert warnings.messages == []


def test_corpus_checker_is_spatial() -> None:
    """The domemaster corpus scene's TexChecker (UVWGenMayaPlace2dTexture, repeat 4) is evaluated
    per hit: its channel-0 UVs are carried and no 'average' warning is left."""
    import os
    path = "/work/shared/corpus/vrscene/domemaster/vray2_DomemasterStereo.vrscene"
    if not os.path.isfile(path):
        import pytest
        pytest.skip("corpus not available")
    cs = compile_scene(vrtools.load(path), width=16, height=16, base_dir=os.path.dirname(path))
    assert 0 in cs.uvw and np.isfinite(cs.uvw[0]).any()
    assert not any("TexChecker checker1" in m for m in cs.warnings.messages), cs.warnings.messages


def test_8bit_texels_decode_before_filtering() -> None:
    """8-bit images keep their bytes with a decoding table: bilinear filtering blends decoded
    (linear) values, so halfway between sRGB 0 and 255 is 0.5, not sRGB^-1(0.5)."""
    from vrtools.render.textures import Image
    data = np.zeros((1, 2, 4), np.uint8)
    data[0, 1, :3] = 255
    data[..., 3] = 255
    img = Image(data, srgb_to_linear(np.arange(256) / 255.0))
    got = sample_image(img, np.array([0.5, 0.25, 0.75]), np.array([0.5, 0.5, 0.5]))
    np.testing.assert_allclose(got[:, 0], [0.5, 0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(got[:, 3], 1.0)
    np.testing.assert_allclose(img.mean(), [0.5, 0.5, 0.5, 1.0])
