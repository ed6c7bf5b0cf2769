"""Engine: selection, config files, suppressions, fixes, and the no-decode guarantee."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from vrtools.lint import RULES, ConfigError, LintConfig, apply_fixes, lint_file, lint_text
from vrtools.lint import config as lint_config
from vrtools.lint.context import LintContext
from vrtools.lint.engine import plan_fixes
from vrtools.parse.scene import dumps

from ..conftest import VALID

BAD = ("RenderView v {\n  fov=\"x\";\n  colour=1;\n}\n"
       "SettingsImageSampler s {\n  dmc_show_samples=0;\n}\n")


def codes(text: str, cfg: LintConfig) -> list[str]:
    return [d.code for d in lint_text(text, cfg, "t.vrscene").diagnostics]


def test_select_ignore_extend_select_by_code_prefix_and_name() -> None:
    assert set(codes(BAD, LintConfig(select=["VR10"]))) == {"VR103", "VR102", "VR108"}
    assert codes(BAD, LintConfig(select=["VR1"], ignore=["VR102", "not-in-facts"])) == ["VR103"]
    assert codes(BAD, LintConfig(select=["VR103"], extend_select=["VR108"])) == ["VR103", "VR108"]


def test_a_retired_code_in_a_config_selects_nothing_and_is_no_error(tmp_path: Path) -> None:
    (tmp_path / "vrtool.toml").write_text('[lint]\nselect = ["VR1"]\nignore = ["VR107", "VR102"]\n')
    cfg = lint_config.discover(str(tmp_path))
    assert codes(BAD, cfg) == ["VR103", "VR108"]


def test_severity_override_and_options_from_toml(tmp_path: Path) -> None:
    (tmp_path / "vrtool.toml").write_text('[lint]\nselect = ["VR1"]\nignore = ["VR102"]\n'
                                          '[lint.severity]\nVR108 = "error"\n')
    cfg = lint_config.discover(str(tmp_path))
    diags = lint_text(BAD, cfg, "t.vrscene").diagnostics
    assert [(d.code, d.severity.value) for d in diags] == [("VR103", "error"), ("VR108", "error")]


def test_pyproject_table_and_per_file_ignores(tmp_path: Path) -> None:
    (tmp_path / "pyproject.toml").write_text(
        '[tool.vrtool.lint]\nselect = ["VR1"]\n[tool.vrtool.lint.per-file-ignores]\n"legacy/*.vrscene" = ["VR108"]\n')
    (tmp_path / "legacy").mkdir()
    for name in ("legacy/a.vrscene", "b.vrscene"):
        (tmp_path / name).write_text(BAD)
    cfg = lint_config.discover(str(tmp_path / "legacy"))
    assert "VR108" not in [d.code for d in lint_file(str(tmp_path / "legacy/a.vrscene"), cfg).diagnostics]
    assert "VR108" in [d.code for d in lint_file(str(tmp_path / "b.vrscene"), cfg).diagnostics]


@pytest.mark.parametrize("toml, message", [
    ('[lint]\nselekt = ["VR1"]\n', "unknown key 'selekt'"),
    ('[lint]\nselect = ["VR999"]\n', "unknown rule selector 'VR999'"),
    ('[lint]\nselect = "VR1"\n', "'select' must be a list of strings"),
    ('[lint.severity]\nVR101 = "fatal"\n', "severity of 'VR101' is 'fatal'"),
    ('[lint.options.VR101]\nfoo = 1\n', "rule VR101 has no option 'foo'"),
    ('[tools]\n', "unknown table 'tools'"),
    ('[lint\n', "not valid TOML"),
])
def test_bad_config_is_a_clear_error(tmp_path: Path, toml: str, message: str) -> None:
    (tmp_path / "vrtool.toml").write_text(toml)
    with pytest.raises(ConfigError, match=message):
        lint_config.discover(str(tmp_path))


def test_noqa_on_the_line_and_disable_enable_regions() -> None:
    text = ("RenderView v {\n  fov=\"x\";  // vrtool: noqa VR103\n  colour=1;\n}\n"
            "// vrtool: disable VR102\nBRDFVRayMtl m {\n  colr=1;\n}\n// vrtool: enable VR102\n"
            "BRDFVRayMtl n {\n  colr=1;\n}\n")
    diags = lint_text(text, LintConfig(select=["VR1", "VR9"]), "t.vrscene").diagnostics
    assert [(d.code, d.loc.line) for d in diags] == [("VR102", 3), ("VR102", 11)]


def test_a_directive_inside_a_string_literal_suppresses_nothing() -> None:
    text = ('RenderView v {\n  fov="// vrtool: noqa VR103";\n  colour=1;  // vrtool: noqa VR102\n}\n'
            'BRDFVRayMtl m {\n  colr="// vrtool: disable";\n}\n'
            '#include "x// vrtool: disable.vrscene"\n')
    diags = lint_text(text, LintConfig(select=["VR102", "VR103", "VR901"]), "t.vrscene").diagnostics
    assert [(d.code, d.loc.line) for d in diags] == [("VR103", 2), ("VR102", 6)]  # and no VR901 for the strings


def test_directives_come_from_comments_anywhere_but_not_from_block_comments() -> None:
    text = ("RenderView v {\n  fov=List(1, // vrtool: noqa VR103\n    2);\n"
            "  colour=1;  /* // vrtool: noqa VR102 */\n}\n")
    diags = lint_text(text, LintConfig(select=["VR102", "VR103"]), "t.vrscene").diagnostics
    assert [(d.code, d.loc.line) for d in diags] == [("VR102", 4)]


def test_comment_tokens_of_the_syntax_tree() -> None:
    from vrtools.lint.suppress import comments
    from vrtools.parse.scene import loads
    text = ('// head\n#include "a//b.vrscene"\nRenderView v { // c1\n  fov /* = */ = "/* no */";\n'
            '  l=List("//", interpolate((1, "//x")));/*b*/\n}\n// end')
    doc = loads(text).documents[0]
    assert [text[a:b] for a, b in comments(doc)] == ["// head", "// c1", "/* = */", "/*b*/", "// end"]


def test_schema_backed_rules_take_code_name_and_severity_from_the_checker() -> None:
    import inspect
    import sys
    from vrtools.schema import checker
    assert len(checker.CODES) == 11
    for c in checker.CODES:
        r = RULES[c.code]
        assert (r.code, r.name, r.severity) == (c.code, c.name, c.severity)
        code = inspect.getsource(sys.modules[r.check.__module__]).split('"""', 2)[2]  # below the docstring
        assert f'"{c.code}"' not in code and f'"{c.name}"' not in code, r.check.__module__


def test_unused_suppressions_are_reported() -> None:
    text = ("RenderView v {\n  fov=0.8;  // vrtool: noqa VR103\n}\n"
            "BRDFVRayMtl m {\n  colr=1;  // vrtool: noqa\n}\n")
    diags = lint_text(text, LintConfig(select=["VR1", "VR901"]), "t.vrscene").diagnostics
    assert [(d.code, d.loc.line, d.loc.col) for d in diags] == [("VR901", 2, 13)]
    assert diags[0].message == "unused suppression 'noqa' for VR103: no finding here"


def test_fix_changes_only_the_touched_parameter() -> None:
    text = "// keep\nSettingsRaycaster s {\n\tmaxLevels=80;\n\tembreeUse=0;\n\tminLeafSize=0;\n}\n"
    result = lint_text(text, LintConfig(select=["VR309"]), "t.vrscene")
    assert len(apply_fixes(result)) == 1
    assert dumps(result.scene) == text.replace("embreeUse=0", "embreeUse=1")


ORPHAN_WITH_FRESNEL_OFF = """BRDFVRayMtl unused {
  fresnel=0;
  reflect=Color(0.5, 0.5, 0.5);
}
GeomStaticMesh m {
  vertices=ListVector(Vector(0, 0, 0), Vector(1, 0, 0), Vector(0, 1, 0));
  faces=ListInt(0, 1, 2);
}
BRDFDiffuse d {
  color=Color(0.5, 0.5, 0.5);
}
MtlSingleBRDF mtl {
  brdf=d;
}
Node n {
  geometry=m;
  material=mtl;
}
"""


def test_a_fix_on_a_plugin_another_fix_deletes_is_dropped() -> None:
    result = lint_text(ORPHAN_WITH_FRESNEL_OFF, LintConfig(select=["VR204", "VR601"]), "t.vrscene")
    # the material rules skip what VR204 reports (one cause, one finding) ...
    assert [d.code for d in result.diagnostics] == ["VR204"]
    # ... and a fix that edits a plugin another fix deletes is dropped from the plan, not applied
    (orphan,) = result.diagnostics
    edit = LintContext.set_fix(result.scene["unused"], "fresnel", 1, safe=False)
    result.diagnostics.append(replace(orphan, code="VR601", fix=edit))
    plan = plan_fixes(result, unsafe=True)
    assert [f.deletes_plugin for f in plan.apply] == [True] and plan.dropped == [edit]
    apply_fixes(result, unsafe=True)                  # used to raise StopIteration
    assert "unused" not in result.scene


def test_two_fixes_setting_one_value_differently_are_a_conflict_and_neither_applies() -> None:
    result = lint_text("SettingsRaycaster s {\n  embreeUse=0;\n}\n", LintConfig(select=["VR309"]), "t.vrscene")
    (d,) = result.diagnostics
    plugin = result.scene["s"]
    rival = LintContext.set_fix(plugin, "embreeUse", 2, safe=True)
    result.diagnostics.append(replace(d, fix=rival))
    plan = plan_fixes(result)
    assert plan.apply == [] and plan.conflicts == [(d.fix, rival)]
    same = LintContext.set_fix(plugin, "embreeUse", 1, safe=True)
    result.diagnostics[-1] = replace(d, fix=same)
    assert plan_fixes(result).apply == [d.fix]         # the same edit twice is applied once


def test_non_geometry_rules_decode_no_payload() -> None:
    non_geometry = [c for c, r in RULES.items() if not r.needs_geometry]
    assert len(non_geometry) >= 10
    for name in ("payloads.vrscene", "constructs.vrscene"):
        result = lint_file(str(VALID / name), LintConfig(select=non_geometry))
        decoded = [f"{p.label}.{e.param.name}" for p in result.scene.plugins for e in p.entries()
                   if e.param.is_decoded and e.param.value is not None
                   and type(e.param.value).__name__ in ("VCall", "VTextList")
                   and getattr(e.param.value, "name", "").startswith("List")]
        assert decoded == [], decoded


def test_every_rule_is_documented() -> None:
    for code, r in RULES.items():
        assert r.doc.startswith(f"{code} {r.name}: "), code
        for part in ("Why:", "Example:", "Fix:"):
            assert part in r.doc, (code, part)
