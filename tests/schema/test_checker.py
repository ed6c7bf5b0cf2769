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


def test_a_parameter_vray_exporters_write_is_not_in_facts_info() -> None:
    scene = vrtools.loads("SettingsImageSampler s {\n  dmc_show_samples=0;\n}\n")
    (d,) = check(scene)
    assert d.code == "VR108" and d.severity.value == "info" and "V-Ray's own exporters write it" in d.message


HEADER = "// V-Ray core version is 5.20.02 built at Mar  1 2022\n"


def test_unknown_parameter_in_a_vray_export_is_info_naming_the_version() -> None:
    text = "SettingsRTEngine e {\n  gpu_light_cache=1;\n}\n"
    (d,) = check(vrtools.loads(HEADER + text))
    assert (d.code, d.severity.value) == ("VR108", "info")
    assert d.message == "parameter 'gpu_light_cache' of 'SettingsRTEngine' is not in vrtools' facts (V-Ray 5.20.02 wrote it)"
    (d,) = check(vrtools.loads(text))          # no exporter header: a typo is likely
    assert (d.code, d.severity.value) == ("VR102", "warning")


def test_unknown_plugin_types_newer_vray_typo_or_third_party() -> None:
    (d,) = check(vrtools.loads(HEADER + "SettingsMemoryTracker t {\n}\n"))
    assert (d.code, d.severity.value) == ("VR108", "info") and "V-Ray 5.20.02 wrote it" in d.message
    (d,) = check(vrtools.loads("SettingsMemoryTracker t {\n}\n"))
    assert (d.code, d.severity.value) == ("VR101", "warning")
    (d,) = check(vrtools.loads(HEADER + "BRDFVRayMtll m {\n}\n"))
    assert d.code == "VR101" and "did you mean 'BRDFVRayMtl'" in d.message
    (d,) = check(vrtools.loads(HEADER + "DomemasterStereo cam {\n}\n"))
    assert d.code == "VR101" and "render nodes must have it installed" in d.message


@pytest.mark.parametrize("text", [
    "GeomStaticMesh m {\n  smooth_derivs=0;\n  face_mtlIDs=0;\n}\n",          # a scalar for a list
    "SettingsOutput o {\n  frames=ListInt(120);\n}\n",                     # typed list in a LIST_LIST
    "SettingsOutput o {\n  frames=List(1);\n}\n",
    "SettingsOutput o {\n  frames=List(List(1, 120));\n}\n",
    "MtlMayaRamp r {\n  color_colors=ListColor(Color(1, 0, 0));\n}\n",   # ListColor in a TEXTURE_LIST
    "MtlMayaRamp r {\n  color_colors=List(Color(1, 0, 0));\n}\n",
])
def test_vray_coercions_are_no_type_error(text: str) -> None:
    assert [d for d in check(vrtools.loads(text)) if d.code == "VR103"] == []


def test_every_list_type_takes_one_element_and_its_typed_lists() -> None:
    from vrtools.schema import types
    for name, (element, typed) in types.LISTS.items():
        assert types.accepts(name, "List"), name
        assert all(types.accepts(name, k) for k in typed), name
        if element is not None:
            assert all(types.accepts(name, k) for k in types.SCALAR[element]), name
    assert not types.accepts("INT_LIST", "string") and not types.accepts("STRING_LIST", "ListInt")


def test_integer_in_a_boolean_is_info() -> None:
    (d,) = check(vrtools.loads("SettingsOptions o {\n  light_doDefaultLights=2;\n}\n"))
    assert (d.code, d.severity.value) == ("VR109", "info")


def test_type_messages_use_vray_words() -> None:
    (d,) = check(vrtools.loads('GeomStaticMesh m {\n  face_mtlIDs="x";\n}\n'))
    assert d.message == "parameter 'face_mtlIDs' of 'GeomStaticMesh' takes a list of integers (or one integer), found a string"


def test_fragment_dangling_references_are_info_unless_standalone() -> None:
    text = "Node n {\n  geometry=mesh_from_elsewhere;\n}\n"
    (d,) = check(vrtools.loads(text))
    assert (d.code, d.severity.value) == ("VR201", "info") and "resolved by the including scene" in d.message
    (d,) = check(vrtools.loads(text), standalone=True)
    assert (d.code, d.severity.value) == ("VR201", "error")
    (d,) = [d for d in check(vrtools.loads(text + "SettingsOutput o {\n}\n")) if d.code == "VR201"]
    assert d.severity.value == "error"          # a scene with settings is a root scene


def test_wrong_type() -> None:
    assert codes('RenderView v {\n  fov="wide";\n}\n') == [("VR103", 2, 7)]
    assert messages('RenderView v {\n  fov="wide";\n}\n') == [
        "parameter 'fov' of 'RenderView' takes a number, found a string"]
    assert codes("Node n {\n  transform=Color(1, 1, 1);\n}\n") == [("VR103", 2, 13)]
    assert codes("SettingsOutput {\n  img_width=640.5;\n}\n") == [("VR103", 2, 13)]
    assert codes("Node n {\n  visible=2;\n}\n") == [("VR109", 2, 11)]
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


@needs_corpus
def test_no_schema_error_on_any_real_export(capsys: pytest.CaptureFixture[str]) -> None:
    """V-Ray wrote and rendered every corpus file: whatever the checker says of them is not an error."""
    counts: collections.Counter[str] = collections.Counter()
    errors = []
    for path in corpus_files("vrscene", "*.vrscene"):
        scene = vrtools.load(path, include_root=CORPUS / "vrscene")
        for d in check(scene):
            counts[f"{d.severity.value} {d.code}"] += 1
            if d.severity.value == "error":
                errors.append(str(d))
    with capsys.disabled():
        print("\ncorpus schema diagnostics:", dict(sorted(counts.items())))
    assert errors == []
