"""Constant texture evaluation (Maya-style networks must not render black) and warnings."""

from __future__ import annotations

import numpy as np

import vrtools
from vrtools.render.compile import compile_scene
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
    warnings: list[str] = []
    tex = TextureEvaluator(scene, warnings.append)
    np.testing.assert_allclose(tex.color(vrtools.PluginRef("amount")), [0.4, 0.4, 0.4])        # mode 0: result_a
    np.testing.assert_allclose(tex.color(vrtools.OutputRef("amount", "sum")), [0.5, 0.6, 0.7])
    np.testing.assert_allclose(tex.color(vrtools.OutputRef("amount", "product")), [0.04, 0.08, 0.12])
    np.testing.assert_allclose(tex.color(vrtools.OutputRef("amount", "red")), [0.4, 0.4, 0.4])
    np.testing.assert_allclose(tex.color(vrtools.PluginRef("checker")), [0.5, 0.5, 0.5])
    assert warnings == ["TexChecker checker: rendered as the average of its two colours"]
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
    assert [light.kind for light in cs.lights] == ["direct"]
    np.testing.assert_allclose(cs.lights[0].radiance, [0.5, 0.5, 0.5])
    joined = "\n".join(cs.warnings.items)
    assert "SunLight sun: approximated as a directional light" in joined
    assert "Mystery lens: not a plugin vrtools knows" in joined


def test_exr_has_albedo_normal_depth_and_variance_layers(tmp_path) -> None:
    import OpenImageIO as oiio
    from vrtools.render import cli_render
    from ..conftest import FIXTURES
    out = tmp_path / "c.exr"
    cli_render(str(FIXTURES / "render" / "cornell.vrscene"), str(out), spp=2, width=24, height=24, quiet=True)
    buf = oiio.ImageBuf(str(out))
    names = list(buf.spec().channelnames)
    assert names[:3] == ["R", "G", "B"]
    for layer in ("albedo.R", "N.R", "N.G", "N.B", "Z", "variance.R"):
        assert layer in names, names
    px = np.asarray(buf.get_pixels(oiio.FLOAT))
    n = px[..., [names.index("N.R"), names.index("N.G"), names.index("N.B")]]
    lengths = np.linalg.norm(n, axis=2)
    assert np.allclose(lengths[lengths > 0], 1.0, atol=1e-3)     # unit normals where something was hit
    z = px[..., names.index("Z")]
    assert (z > 0).mean() > 0.9 and np.isfinite(z).all()            # the box fills the frame
    assert [p.name for p in tmp_path.iterdir()] == ["c.exr"]          # no temporary left behind
