"""VR404 no-render-view."""

from __future__ import annotations

from pathlib import Path

from vrtools.lint import LintConfig, lint_file

from ..helpers import lint, where

SCENE = "// no camera\nGeomStaticMesh m {\n}\nNode n {\n  geometry=m;\n}\nSettingsOutput {\n  img_width=640;\n}\n"


def test_scene_without_a_camera() -> None:
    d = lint(SCENE, "VR404")
    assert where(d) == [("VR404", 1, 1)]
    assert d[0].loc.path == "t.vrscene"
    assert d[0].message == ("the scene has 1 'Node' object and render settings but no 'RenderView' (nor "
                            "'BakeView'): expected exactly one to define the camera")
    two = SCENE + "Node n2 {\n  geometry=m;\n}\n"
    assert lint(two, "VR404")[0].message.startswith("the scene has 2 'Node' objects and render settings")


def test_a_camera_or_a_bake_view_is_enough() -> None:
    assert lint(SCENE + "RenderView cam {\n}\n", "VR404") == []
    assert lint(SCENE + "RenderView cam {\n  dont_affect_settings=1;\n}\n", "VR404") == []
    assert lint(SCENE + "BakeView bake {\n  bake_node=n;\n}\n", "VR404") == []


def test_fragments_are_not_reported() -> None:
    assert lint("GeomStaticMesh m {\n}\nNode n {\n  geometry=m;\n}\n", "VR404") == []    # objects only
    assert lint("SettingsGI {\n  on=1;\n}\n", "VR404") == []                              # settings only
    assert lint("", "VR404") == []


def test_reported_at_the_root_file_when_the_parts_are_included(tmp_path: Path) -> None:
    (tmp_path / "nodes.vrscene").write_text("Node n {\n}\n")
    root = tmp_path / "root.vrscene"
    root.write_text('SettingsGI {\n}\n#include "nodes.vrscene"\n')
    r = lint_file(str(root), LintConfig(select=["VR404"]))
    assert [(d.loc.path, d.loc.line, d.loc.col) for d in r.diagnostics] == [(str(root), 1, 1)]
    (tmp_path / "camera.vrscene").write_text("RenderView cam {\n}\n")
    root.write_text('SettingsGI {\n}\n#include "nodes.vrscene"\n#include "camera.vrscene"\n')
    assert lint_file(str(root), LintConfig(select=["VR404"])).diagnostics == []
    # an include that cannot be read may hold the camera
    root.write_text('SettingsGI {\n}\n#include "nodes.vrscene"\n#include "lost.vrscene"\n')
    assert lint_file(str(root), LintConfig(select=["VR404"])).diagnostics == []


def test_a_missing_render_view_is_a_warning_not_an_error() -> None:
    # V-Ray renders from a default view; the Blender exporter's preview scene gets its camera from Blender
    (d,) = lint("Node n {\n}\nSettingsOutput o {\n}\n", "VR404")
    assert d.severity.value == "warning"
