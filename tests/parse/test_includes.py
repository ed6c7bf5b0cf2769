"""#include: relative resolution, source file per plugin, repeated includes, roots and no-follow."""

from __future__ import annotations

from pathlib import Path

import pytest

import vrtools

from ..conftest import VALID

ROOT = VALID / "includes" / "root.vrscene"


def test_plugins_know_their_source_file_and_file_order() -> None:
    scene = vrtools.load(ROOT)
    assert [p.name for p in scene.plugins] == ["box@brdf", "box@mtl", "box@mesh", "box@node"]
    assert Path(scene["box@mesh"].path).name == "geometry.vrscene"
    assert Path(scene["box@brdf"].path).name == "materials.vrscene"
    assert Path(scene["box@node"].path).name == "root.vrscene"
    assert scene["box@mesh"]["faces"].tolist() == [0, 1, 2]


def test_a_file_included_twice_is_read_once() -> None:
    scene = vrtools.load(ROOT)
    assert len(scene.documents) == 3
    assert [i.reason for i in scene.includes] == ["", "", "already included"]
    assert len(scene["box@brdf"].blocks) == 1


def test_no_follow_keeps_the_directives_only() -> None:
    scene = vrtools.load(ROOT, follow_includes=False)
    assert [p.name for p in scene.plugins] == ["box@node"]
    assert [i.node.path for i in scene.includes] == ["materials.vrscene", "sub/geometry.vrscene"]
    assert vrtools.dumps(scene) == ROOT.read_text()


def test_include_root_can_be_narrowed() -> None:
    with pytest.raises(vrtools.VrsceneError, match="outside the allowed root"):
        vrtools.load(VALID / "includes" / "sub" / "geometry.vrscene")
    scene = vrtools.load(VALID / "includes" / "sub" / "geometry.vrscene", include_root=VALID)
    assert "box@mtl" in scene


def test_loads_resolves_includes_from_its_path(tmp_path: Path) -> None:
    (tmp_path / "inc.vrscene").write_text("Node n {\n  visible=1;\n}\n")
    text = '#include "inc.vrscene"\n'
    assert "n" not in vrtools.loads(text, path=str(tmp_path / "main.vrscene"))
    scene = vrtools.loads(text, path=str(tmp_path / "main.vrscene"), follow_includes=True)
    assert scene["n"]["visible"] == 1


def test_windows_separators_in_include_paths(tmp_path: Path) -> None:
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "inc.vrscene").write_text("Node n {\n  visible=1;\n}\n")
    (tmp_path / "main.vrscene").write_text('#include "sub\\inc.vrscene"\n')
    assert vrtools.load(tmp_path / "main.vrscene")["n"]["visible"] == 1


def test_symlink_escaping_the_root_is_refused(tmp_path: Path) -> None:
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / "secret.vrscene").write_text("Node s {\n  visible=1;\n}\n")
    proj = tmp_path / "proj"
    proj.mkdir()
    (proj / "link.vrscene").symlink_to(outside / "secret.vrscene")
    (proj / "main.vrscene").write_text('#include "link.vrscene"\n')
    with pytest.raises(vrtools.VrsceneError, match="outside the allowed root"):
        vrtools.load(proj / "main.vrscene")
