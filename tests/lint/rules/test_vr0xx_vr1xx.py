"""VR0xx (syntax, includes, payloads) and the schema-backed VR1xx/VR20x rules."""

from __future__ import annotations

from pathlib import Path

from vrtools.lint import LintConfig, lint_file

from ...conftest import INVALID, VALID
from ..helpers import fixed, lint, where


def test_vr001_reports_every_syntax_error() -> None:
    text = "Node a {\n  visible=1\n  objectID=3;\n}\nNode b {\n  visible=Colour(1,1,1);\n}\n"
    d = lint(text, "VR001")
    assert where(d) == [("VR001", 2, 12), ("VR001", 6, 11)]
    assert d[0].message == "expected ';' after the value of 'visible', found 'objectID'"
    assert lint("Node a {\n  visible=1;\n}\n", "VR001") == []


def test_vr002_include_cycle() -> None:
    r = lint_file(str(INVALID / "cycle" / "a.vrscene"), LintConfig(select=["VR002"]))
    assert [d.code for d in r.diagnostics] == ["VR002"] and "include cycle" in r.diagnostics[0].message
    assert lint_file(str(VALID / "includes" / "root.vrscene"), LintConfig(select=["VR002"])).diagnostics == []


def test_vr003_bad_payload_decodes_only_when_selected() -> None:
    path = str(INVALID / "zipc_size_mismatch.vrscene")
    r = lint_file(path, LintConfig(select=["VR003"]))
    assert where(r.diagnostics) == [("VR003", 3, 25)]
    r = lint_file(path, LintConfig(select=["VR1", "VR2"]))
    assert not any(e.param.is_decoded for p in r.scene.plugins for e in p.entries())


def test_vr101_to_vr203_come_from_the_schema_checker() -> None:
    text = ("BRDFVrayMtl x {\n}\n"
            "RenderView v {\n  fov=\"x\";\n  colour=1;\n}\n"
            "Node n {\n  geometry=zz;\n}\n")
    assert where(lint(text, "VR101")) == [("VR101", 1, 1)]
    assert where(lint(text, "VR102")) == [("VR102", 5, 3)]
    assert where(lint(text, "VR103")) == [("VR103", 4, 7)]
    assert where(lint(text, "VR201")) == [("VR201", 8, 12)]
    assert lint(text, "VR104") == lint(text, "VR106") == []


def test_vr108_a_parameter_vray_writes_is_info_and_never_removed() -> None:
    text = "SettingsImageSampler s {\n  type=1;\n  dmc_show_samples=0;\n  dmc_minSubdivs=1;\n}\n"
    (d,) = lint(text, "VR108")
    assert (d.code, d.loc.line, d.severity.value, d.fix) == ("VR108", 3, "info", None)
    assert fixed(text, "VR108") == text


def test_vr002_an_include_outside_the_root_is_a_warning_in_a_scene_and_info_in_a_fragment(tmp_path) -> None:
    from vrtools.lint import LintConfig, lint_file
    (tmp_path / "sub").mkdir()
    (tmp_path / "x.vrscene").write_text("BRDFDiffuse d {\n}\n")
    frag = tmp_path / "sub" / "frag.vrscene"
    frag.write_text('#include "../x.vrscene"\nMtlSingleBRDF m {\n  brdf=d;\n}\n')
    (d,) = lint_file(str(frag), LintConfig(select=["VR002"])).diagnostics
    assert d.severity.value == "info" and "V-Ray follows it" in d.message
    frag.write_text('#include "../x.vrscene"\nSettingsOutput o {\n}\n')
    (d,) = lint_file(str(frag), LintConfig(select=["VR002"])).diagnostics
    assert d.severity.value == "warning"
