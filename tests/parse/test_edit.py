"""Editing through the API re-emits only what changed; everything else stays byte for byte."""

from __future__ import annotations

import numpy as np
import pytest

import vrtools
from vrtools.parse import loads
from vrtools.parse.writer import emit_document
from vrtools import Color, PluginRef, Transform, TypedList

from ..conftest import VALID

SRC = (VALID / "constructs.vrscene").read_text()


def fresh() -> vrtools.Scene:
    return vrtools.loads(SRC, path="constructs.vrscene")


def test_set_existing_param_changes_only_that_line() -> None:
    scene = fresh()
    scene["lambert1@brdf"]["fresnel_ior"] = 1.45
    out = vrtools.dumps(scene)
    assert out == SRC.replace("fresnel_ior=1.6;", "fresnel_ior=1.45;")
    assert vrtools.loads(out)["lambert1@brdf"]["fresnel_ior"] == pytest.approx(1.45)


def test_set_keeps_tab_indent_and_spacing_of_neighbours() -> None:
    scene = fresh()
    scene["vraySettingsUnitsInfo"]["meters_scale"] = 1
    assert vrtools.dumps(scene) == SRC.replace("\tmeters_scale= 0.01;", "\tmeters_scale=1;")


def test_add_param_goes_before_the_closing_brace_with_the_block_indent() -> None:
    scene = fresh()
    scene["lambert1@material"]["double_sided"] = True
    out = vrtools.dumps(scene)
    assert "  brdf=lambert1@brdf;\n  double_sided=1;\n}" in out
    assert len(out) == len(SRC) + len("  double_sided=1;\n")
    assert vrtools.loads(out)["lambert1@material"]["double_sided"] == 1


def test_add_param_to_one_line_block() -> None:
    scene = vrtools.loads("Node a { visible=1; }\n")
    scene["a"]["objectID"] = 7
    assert vrtools.dumps(scene) == "Node a { visible=1; objectID=7; }\n"


def test_delete_param_removes_its_line() -> None:
    scene = fresh()
    del scene["lambert1@brdf"]["comment"]
    out = vrtools.dumps(scene)
    assert out == SRC.replace('  comment="double quoted";\n', "")
    with pytest.raises(KeyError):
        del scene["lambert1@brdf"]["comment"]


def test_set_animated_param_replaces_every_frame_block() -> None:
    scene = fresh()
    scene["light@omni"]["intensity"] = 12.5
    out = vrtools.loads(vrtools.dumps(scene))
    assert out["light@omni"]["intensity"] == 12.5
    assert out["light@omni"]["decay"] == 1
    assert len(out["light@omni"].blocks) == 3


def test_add_and_remove_plugins() -> None:
    scene = fresh()
    mesh = scene.add("GeomStaticMesh", "new@mesh", {
        "vertices": np.zeros((200, 3), np.float32) + np.arange(200, dtype=np.float32)[:, None],
        "faces": np.arange(600, dtype=np.int32) % 200,
    })
    scene.add("Node", "new@node", {"geometry": mesh, "material": PluginRef("lambert1@material"),
                                   "transform": Transform(np.eye(3) * 2, (1.0, 2.0, 3.25))})
    scene.remove("light@rect")
    out = vrtools.dumps(scene)
    assert "LightRectangle" not in out
    assert 'ListVectorHex("ZIPC' in out and 'ListIntHex("ZIPC' in out  # big lists as ZIPC
    again = vrtools.loads(out)
    np.testing.assert_array_equal(again["new@mesh"]["vertices"][199], [199, 199, 199])
    assert again["new@node"]["geometry"] == PluginRef("new@mesh")
    np.testing.assert_array_equal(again["new@node"]["transform"].offset, [1, 2, 3.25])
    assert "light@rect" not in again
    # everything before the deleted block is untouched
    cut = SRC.index("LightRectangle")
    assert out[:cut] == SRC[:cut]


def test_small_lists_are_text_and_floats_round_trip_float32() -> None:
    scene = vrtools.loads("")
    values = np.array([0.1, 1 / 3, 1e-7, 123456.789, -0.0], dtype=np.float32)
    scene.add("Test", "t", {"f": TypedList("ListFloat", values), "c": Color(0.1, 0.2, 0.3)})
    out = vrtools.dumps(scene)
    assert "ListFloat(0.1,0.33333334,1e-07,123456.79,-0)" in out
    assert "c=Color(0.1, 0.2, 0.3);" in out
    np.testing.assert_array_equal(vrtools.loads(out)["t"]["f"], values)


def test_add_rejects_bad_names_and_duplicates() -> None:
    scene = fresh()
    with pytest.raises(ValueError, match="already exists"):
        scene.add("Node", "plane@node")
    with pytest.raises(ValueError, match="invalid plugin name"):
        scene.add("Node", "has space")
    with pytest.raises(ValueError, match="no nan/inf"):
        scene["plane@node"]["x"] = float("nan")


def test_strings_choose_a_quote_that_fits() -> None:
    scene = vrtools.loads("")
    scene.add("T", "t", {"a": 'say "hi"', "b": "plain"})
    out = vrtools.dumps(scene)
    assert "a='say \"hi\"';" in out and 'b="plain";' in out
    with pytest.raises(ValueError, match="both"):
        scene["t"]["c"] = "it's \"both\""


def test_dump_refuses_to_lose_edits_in_included_files(tmp_path) -> None:
    root = vrtools.load(VALID / "includes" / "root.vrscene")
    root["box@brdf"]["color"] = Color(1, 0, 0)
    with pytest.raises(ValueError, match="unsaved edits"):
        vrtools.dump(root, tmp_path / "x.vrscene")


@pytest.mark.parametrize("text, left", [
    ("A a {\n}\n\nB b {\n}\n\nC c {\n}\n", "A a {\n}\n\nC c {\n}\n"),       # one blank line stays, not two
    ("B b {\n}\n\nC c {\n}\n", "C c {\n}\n"),                                # none at the top
    ("A a {\n}\n\nB b {\n}\n", "A a {\n}\n"),                                # none at the end
    ("A a {\n}\nB b {\n}\nC c {\n}\n", "A a {\n}\nC c {\n}\n"),              # no blank lines: none made
    ("A a {\n}\r\n\r\nB b {\n}\r\n\r\nC c {\n}\r\n", "A a {\n}\r\n\r\nC c {\n}\r\n"),
    ("A a {\n}\n\n// a note\nB b {\n}\n\nC c {\n}\n", "A a {\n}\n\n// a note\n\nC c {\n}\n"),  # comments stay
])
def test_removing_a_block_leaves_the_layout_fmt_writes(text: str, left: str) -> None:
    scene = loads(text)
    scene.remove(scene["b"])
    assert emit_document(scene.root) == left


def test_write_takes_the_changes_the_caller_already_has(tmp_path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """Emitting a document is the cost of a write: given changed_documents()'s answer, write does
    not emit again, and writes the same bytes."""
    import vrtools
    from vrtools.parse import scene as scene_module
    path = tmp_path / "s.vrscene"
    path.write_text("BRDFDiffuse b {\n  color=Color(0.5, 0.5, 0.5);\n}\n")
    scene = vrtools.load(path)
    scene["b"]["color"] = vrtools.Color(0.25, 0.25, 0.25)
    changes = scene.changed_documents()
    emitted: list[object] = []
    real = scene_module.emit_document
    monkeypatch.setattr(scene_module, "emit_document", lambda doc: emitted.append(doc) or real(doc))
    assert scene.write(changes=changes) == [str(path)] and emitted == []
    assert path.read_text() == changes[0].new and "0.25" in path.read_text()
