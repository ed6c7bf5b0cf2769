"""VR204 orphan-plugin: inputs (textures, BRDFs, materials, UVW generators, geometry) nothing reaches."""

from __future__ import annotations

from vrtools.diagnostics import Severity

from ..helpers import fixed, lint, where

SCENE = """\
Node n {
  geometry=mesh;
  material=mtl;
}

GeomStaticMesh mesh {
}

MtlSingleBRDF mtl {
  brdf=brdf;
}

BRDFDiffuse brdf {
  color_tex=tex::out_alpha;
}

TexChecker tex {
}

TexBitmap lost {
  bitmap=bmp;
  uvwgen=uvw;
}

BitmapBuffer bmp {
  file="a.png";
}

UVWGenChannel uvw {
}

TexAColorOp loop {
  color_a=loop;
}

GeomStaticMesh spare {
}
"""


def test_reports_unreached_inputs_and_chains() -> None:
    d = lint(SCENE, "VR204")
    assert where(d) == [("VR204", 20, 1), ("VR204", 25, 1), ("VR204", 29, 1), ("VR204", 32, 1),
                        ("VR204", 36, 1)]
    assert [x.message for x in d] == [
        "texture 'lost' (TexBitmap) is not used: no plugin refers to it",
        "texture 'bmp' (BitmapBuffer) is not used: only the unused 'lost' refers to it",
        "UVW generator 'uvw' (UVWGenChannel) is not used: only the unused 'lost' refers to it",
        "texture 'loop' (TexAColorOp) is not used: no plugin refers to it",
        "geometry source 'spare' (GeomStaticMesh) is not used: no plugin refers to it",
    ]
    assert {x.severity for x in d} == {Severity.INFO}
    assert d[0].pointer == "TexBitmap@lost"


def test_unsafe_fix_removes_the_blocks() -> None:
    assert fixed(SCENE, "VR204") == SCENE
    assert fixed(SCENE, "VR204", unsafe=True) == (
        "Node n {\n  geometry=mesh;\n  material=mtl;\n}\n\nGeomStaticMesh mesh {\n}\n\n"
        "MtlSingleBRDF mtl {\n  brdf=brdf;\n}\n\nBRDFDiffuse brdf {\n  color_tex=tex::out_alpha;\n}\n\n"
        "TexChecker tex {\n}\n")                       # no blank lines left where the blocks were


def test_every_kind_of_reference_reaches() -> None:
    text = """\
Node n {
  geometry=inst;
  material=interpolate((1, m1), (2, m2));
}
Instancer2 inst {
  instances=List(List(0, mesh));
}
GeomStaticMesh mesh {
}
MtlSingleBRDF m1 {
  brdf=b;
}
MtlMulti m2 {
  mtls_list=List(m1, m3);
}
MtlSingleBRDF m3 {
}
BRDFVRayMtl b {
  diffuse=t::color;
}
TexChecker t {
}
LightDome dome {
  dome_tex=env;
}
TexBitmap env {
}
Asset a {
  texture=by_unknown;
}
TexChecker by_unknown {
}
SettingsEnvironment {
  bg_tex=sky;
}
TexSky sky {
}
Instancer2 loose {
  instances=List(List(0, mesh2));
}
GeomStaticMesh mesh2 {
}
VRayDecal decal {
  material=m4;
}
MtlSingleBRDF m4 {
}
"""
    assert lint(text, "VR204") == []


def test_a_file_without_top_level_plugins_is_a_library() -> None:
    text = "MtlSingleBRDF m {\n  brdf=b;\n}\nBRDFDiffuse b {\n}\nTexChecker t {\n}\nGeomStaticMesh g {\n}\n"
    assert lint(text, "VR204") == []


def test_a_file_without_nodes_is_checked_for_textures_only() -> None:
    text = "LightOmni l {\n}\nMtlSingleBRDF m {\n}\nGeomStaticMesh g {\n}\nTexChecker t {\n}\n"
    d = lint(text, "VR204")
    assert where(d) == [("VR204", 7, 1)]
    assert d[0].message == "texture 't' (TexChecker) is not used: no plugin refers to it"


def test_lists_at_most_three_users() -> None:
    users = "".join(f"TexInvert u{i} {{\n  texture=t;\n}}\n" for i in range(5))
    d = lint("Node n {\n}\nTexChecker t {\n}\n" + users, "VR204")
    assert d[0].message == ("texture 't' (TexChecker) is not used: only the unused 'u0', 'u1', 'u2' and 2 more "
                            "refer to it")
    assert len(d) == 6
