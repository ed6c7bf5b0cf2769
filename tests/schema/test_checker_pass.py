"""The one-walk schema pass (``checker.check_pass``): its shortcuts give what the full checks give.

The walk settles common valid values without the full value and reference checks and answers
simple reference lists itself; these tests hold those shortcuts to the general code paths.
"""

from __future__ import annotations

from pathlib import Path

import pytest

import vrtools
from vrtools.parse import load
from vrtools.parse.decode import references
from vrtools.parse.errors import VrsceneError
from vrtools.schema import check, checker

from ..conftest import CORPUS, FIXTURES


def _readable(path: Path) -> bool:
    try:
        load(str(path), recover=True)
    except VrsceneError:     # invalid fixtures that even recovery refuses (include errors, on purpose)
        return False
    return True


def scene_files() -> list[Path]:
    """Every corpus scene (when the corpus is there) and every fixture scene that loads."""
    corpus = sorted((CORPUS / "vrscene").rglob("*.vrscene")) if (CORPUS / "vrscene").is_dir() else []
    return [p for p in corpus + sorted(FIXTURES.rglob("*.vrscene")) if _readable(p)]


def found(text: str) -> list[tuple[str, int, int]]:
    return [(d.code, d.loc.line, d.loc.col) for d in check(vrtools.loads(text, path="t.vrscene"))]


def at(text: str, token: str, nth: int = 1) -> tuple[int, int]:
    """(line, column) of the ``nth`` occurrence of ``token`` in ``text``."""
    pos = -1
    for _ in range(nth):
        pos = text.index(token, pos + 1)
    line = text.count("\n", 0, pos) + 1
    return line, pos - (text.rfind("\n", 0, pos) + 1) + 1


@pytest.mark.parametrize("path", scene_files(), ids=lambda p: p.name)
def test_references_and_graph_match_the_decoder(path: Path) -> None:
    scene = load(str(path), recover=True)
    naive: dict[int, set[str]] = {}
    compared = 0
    for plugin in scene.live_plugins():
        names: set[str] = set()
        for e in plugin.entries():
            if e.param.value is None:
                continue
            want = references(e.document, e.param.value)
            assert checker._references(e.document, e.param.value) == want, (plugin.label, e.param.name)
            names.update(n for n, _, _ in want)
            compared += 1
        naive[id(plugin)] = names
    result = checker.check_pass(scene)
    assert result.outgoing == naive
    assert result.diagnostics == check(load(str(path), recover=True)) or not compared


def test_references_of_names_outputs_lists_and_keys() -> None:
    text = ("Node n {\n  material=interpolate((0, m1), (1, m2::out_color));\n  geometry=g::mesh;\n"
            "  visible=interpolate((0, 1), (1, 0));\n}\nMtlMulti mm {\n  mtls_list=List(a, List(b, c::x), 1);\n}\n")
    scene = vrtools.loads(text, path="t.vrscene")
    for plugin in scene.live_plugins():
        for e in plugin.entries():
            assert checker._references(e.document, e.param.value) == references(e.document, e.param.value)
    graph = checker.check_pass(scene).outgoing
    assert graph[id(scene["n"])] == {"m1", "m2", "g"}
    assert graph[id(scene["mm"])] == {"a", "b", "c"}


def test_interpolate_keys_get_every_value_check() -> None:
    head = "BRDFVRayMtl m {\n  "
    assert found(head + "reflect_glossiness=interpolate((0, 0.5), (1, 1));\n}\n") == []
    cases = [("reflect_glossiness=interpolate((0, 0.5), (1, 1.5));", "VR105", "1.5"),
             ("fresnel=interpolate((0, 1), (1, 2));", "VR109", "2)"),
             ("reflect_subdivs=interpolate((0, 8), (1, 8.5));", "VR103", "8.5"),
             ("brdf_type=interpolate((0, 4), (1, 3));", "VR104", "3)"),
             ("reflect_glossiness=interpolate((0, Color(1, 1, 1)));", "VR103", "Color")]
    for param, code, token in cases:
        text = head + param + "\n}\n"
        assert found(text) == [(code, *at(text, token))], param


def test_references_inside_interpolate_are_checked() -> None:
    text = "Node n {\n  material=interpolate((0, nothere));\n}\n"
    assert found(text) == [("VR201", *at(text, "nothere"))]
    text = "MtlSingleBRDF d {\n}\nNode n {\n  material=interpolate((0, d::nosuch));\n}\n"
    assert found(text) == [("VR203", *at(text, "d::nosuch"))]


def test_bare_references_get_the_type_check() -> None:
    text = "TexChecker t {\n}\nBRDFVRayMtl m {\n  fresnel=t;\n  reflect_glossiness=t::out_intensity;\n}\n"
    assert found(text) == [("VR103", *at(text, "t;"))]
    text = "Node n {\n  material=nothere;\n}\n"
    assert found(text) == [("VR201", *at(text, "nothere"))]
