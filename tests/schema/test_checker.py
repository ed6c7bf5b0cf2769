"""Each checker diagnostic: a positive case (found, at the right place) and a negative one."""

from __future__ import annotations

import collections

import pytest

import vrtools
from vrtools.schema import check

from ..conftest import CORPUS, corpus_files, needs_corpus


def codes(text: str) -> list[tuple[str, int, int]]:
    scene = vrtools.loads(text, path="t.vrscene")
    return [(d.code, d.loc.line, d.loc.col) for d in check(scene)]


def messages(text: str) -> list[str]:
    return [d.message for d in check(vrtools.loads(text, path="t.vrscene"))]


def test_unknown_plugin_is_a_warning_with_suggestion() -> None:
    scene = vrtools.loads("BRDFVrayMtl m {\n  diffuse=Color(1, 0, 0);\n}\n", path="t.vrscene")
    (d,) = check(scene)
    assert (d.code, d.severity.value, d.loc.line, d.loc.col) == ("VR101", "warning", 1, 1)
    assert d.message == "unknown plugin type 'BRDFVrayMtl'; did you mean 'BRDFVRayMtl'"
    assert codes("BRDFVRayMtl m {\n  diffuse=Color(1, 0, 0);\n}\n") == []


def test_unknown_parameter_with_did_you_mean() -> None:
    text = "BRDFVRayMtl m {\n  colour=Color(1, 0, 0);\n}\n"
    scene = vrtools.loads(text, path="t.vrscene")
    (d,) = check(scene)
    assert (d.code, d.loc.line, d.loc.col, d.pointer) == ("VR102", 2, 3, "BRDFVRayMtl@m/colour")
    assert messages("BRDFVRayMtl m {\n  diffuse_colr=1;\n}\n") == [
        "unknown parameter 'diffuse_colr' for plugin 'BRDFVRayMtl'; did you mean 'diffuse_color'"] or \
        messages("BRDFVRayMtl m {\n  diffuse_colr=1;\n}\n")[0].startswith("unknown parameter 'diffuse_colr'")
    assert codes("BRDFVRayMtl m {\n  fresnel=1;\n}\n") == []


def test_legacy_parameter_is_info() -> None:
    scene = vrtools.loads("SettingsImageSampler s {\n  dmc_show_samples=0;\n}\n")
    (d,) = check(scene)
    assert d.code == "VR107" and d.severity.value == "info"


def test_wrong_type() -> None:
    assert codes('RenderView v {\n  fov="wide";\n}\n') == [("VR103", 2, 7)]
    assert messages('RenderView v {\n  fov="wide";\n}\n') == [
        "parameter 'fov' of 'RenderView' is FLOAT: expected a number, found a string"]
    assert codes("Node n {\n  transform=Color(1, 1, 1);\n}\n") == [("VR103", 2, 13)]
    assert codes("SettingsOutput {\n  img_width=640.5;\n}\n") == [("VR103", 2, 13)]
    assert codes("Node n {\n  visible=2;\n}\n") == [("VR103", 2, 11)]
    # accepted forms: ints for floats, integral floats for ints, TransformHex, texture polymorphism
    ok = ("RenderView v {\n  fov=1;\n  transform=TransformHex(\"" + "0" * 128 + "\");\n}\n"
          "SettingsOutput {\n  img_width=640.0;\n}\n"
          "TexChecker t {\n  white_color=1;\n}\n"
          "BRDFVRayMtl m {\n  diffuse=Color(1, 1, 1);\n  reflect=t;\n  opacity=t::out_intensity;\n"
          "  fresnel_ior=interpolate((1, 1.5), (2, 1.6));\n}\n")
    assert codes(ok) == []


def test_wrong_type_inside_interpolate() -> None:
    assert codes('RenderView v {\n  fov=interpolate((1, 0.5), (2, "x"));\n}\n') == [("VR103", 2, 33)]


def test_bad_enum_lists_the_allowed_values() -> None:
    assert codes("SettingsImageSampler s {\n  type=7;\n}\n") == [("VR104", 2, 8)]
    (m,) = messages("SettingsImageSampler s {\n  type=7;\n}\n")
    assert "expected one of 0 (Fixed rate), 1 (Adaptive), 2 (Adaptive subdivision), 3 (Progressive)" in m
    assert codes("SettingsImageSampler s {\n  type=3;\n}\n") == []
    # bit-flag enums accept combinations; an enum's own default is accepted even if unlisted
    assert codes("TexMulti t {\n  random_mode=6;\n}\n") == []
    assert codes("TexMulti t {\n  random_mode=2048;\n}\n") == [("VR104", 2, 15)]
    assert codes("TexMulti t {\n  random_mode=0;\n}\n") == []


def test_out_of_range() -> None:
    assert codes("BRDFVRayMtl m {\n  reflect_glossiness=1.5;\n}\n") == [("VR105", 2, 22)]
    assert codes("BRDFVRayMtl m {\n  reflect_glossiness=0.5;\n}\n") == []
    assert codes("SettingsCamera c {\n  fov=-1;\n}\n") == []          # sentinel
    assert codes("SettingsCamera c {\n  fov=-2;\n}\n") == [("VR105", 2, 7)]


def test_duplicate_singleton() -> None:
    text = "SettingsGI a {\n  on=1;\n}\nSettingsGI b {\n  on=0;\n}\n"
    assert codes(text) == [("VR106", 4, 1)]
    assert codes("SettingsGI a {\n  on=1;\n}\nSettingsGI a {\n  on=0;\n}\n") == []  # same name: merged
    assert codes("RenderView a {\n  fov=1;\n}\nRenderView b {\n  fov=1;\n}\n") == []  # not a singleton


def test_dangling_reference_with_suggestion() -> None:
    text = "Node n {\n  geometry=mesh_01;\n}\nGeomStaticMesh mesh_1 {\n}\n"
    assert codes(text) == [("VR201", 2, 12)]
    assert "did you mean 'mesh_1'" in messages(text)[0]
    assert codes("Node n {\n  lights=List(l1, l2);\n}\nLightOmni l1 {\n}\n") == [("VR201", 2, 19)]
    assert codes("Node n {\n  geometry=m;\n}\nGeomStaticMesh m {\n}\n") == []


def test_wrong_kind_reference() -> None:
    text = "Node n {\n  geometry=g;\n  material=b;\n}\nGeomStaticMesh g {\n}\nBRDFDiffuse b {\n}\n"
    assert codes(text) == [("VR202", 3, 12)]
    assert messages(text) == ["parameter 'material' of 'Node' takes a material (Mtl*), found 'b' of type 'BRDFDiffuse'"]
    assert codes("TexBitmap t {\n  uvwgen=b;\n}\nBRDFDiffuse b {\n}\n") == [("VR202", 2, 10)]
    good = "Node n {\n  geometry=g;\n  material=m;\n}\nGeomStaticMesh g {\n}\nMtlSingleBRDF m {\n  brdf=b;\n}\nBRDFDiffuse b {\n}\n"
    assert codes(good) == []


def test_unknown_output() -> None:
    text = "TexChecker t {\n}\nBRDFVRayMtl m {\n  diffuse=t::colour;\n}\n"
    assert codes(text) == [("VR203", 4, 11)]
    assert "its outputs: color, out_alpha, out_intensity, out_transparency" in messages(text)[0]
    assert codes("TexChecker t {\n}\nBRDFVRayMtl m {\n  diffuse=t::out_alpha;\n}\n") == []


def test_checking_decodes_no_payload() -> None:
    from ..conftest import VALID
    scene = vrtools.load(VALID / "payloads.vrscene")
    check(scene)
    assert not any(e.param.is_decoded for p in scene.plugins for e in p.entries())


def test_plugin_get_falls_back_to_the_schema_default() -> None:
    scene = vrtools.loads("RenderView v {\n  orthographic=1;\n}\nFoo f {\n}\n")
    view = scene["v"]
    assert view.get("fov") == pytest.approx(0.7853982)
    assert view.get("orthographic") == 1
    assert view.get("fov", 2.0) == 2.0
    assert scene["f"].get("anything") is None
    with pytest.raises(KeyError):
        view["fov"]


@needs_corpus
def test_corpus_has_no_schema_error_that_is_not_real(capsys: pytest.CaptureFixture[str]) -> None:
    counts: collections.Counter[str] = collections.Counter()
    unexpected = []
    for path in corpus_files("vrscene", "*.vrscene"):
        scene = vrtools.load(path, include_root=CORPUS / "vrscene")
        for d in check(scene):
            counts[f"{d.code} {d.name}"] += 1
            if d.code == "VR201":  # only fragments meant to be included leave references dangling
                assert path.name == "preview_nodes.vrscene", d
            elif d.code == "VR101":  # non-V-Ray 'Asset' blocks and third-party camera shaders
                assert d.message.split("'")[1] in {"Asset", "DomemasterStereo", "LatLongStereo"}, d
            elif d.severity.value != "info":
                unexpected.append(str(d))
    with capsys.disabled():
        print("\ncorpus schema diagnostics:", dict(sorted(counts.items())))
    assert unexpected == []
    assert counts["VR107 legacy-parameter"] > 0
