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


def test_asking_whether_each_plugin_is_unused_reads_the_unused_list_once() -> None:
    """The material rules ask for every plugin they check: a scan of the unused list per question
    made 20,000 unused BRDFs take 5.4 s of lint instead of 0.8 s."""
    import vrtools
    from vrtools.lint.context import LintContext
    from vrtools.lint.rules import _usage

    class Counted(list):  # type: ignore[type-arg]
        reads = 0

        def __iter__(self):  # type: ignore[no-untyped-def]
            Counted.reads += 1
            return super().__iter__()

    text = "Node n { geometry=g; material=m0; }\nGeomPlane g { }\n" + "".join(
        f"BRDFDiffuse m{i} {{ color=Color(0.5, 0.5, 0.5); }}\n" for i in range(200))
    ctx = LintContext(vrtools.loads(text))
    unused = Counted(_usage.unused_plugins(ctx))
    _usage._UNUSED[ctx] = unused
    answers = [_usage.is_unused(ctx, p) for p in ctx.plugins()]
    assert answers == [any(p is u for u in list.__iter__(unused)) for p in ctx.plugins()]
    assert sum(answers) == 199 and Counted.reads == 1
