"""The reader's fast scan and deferred parameter bodies build the tree the plain reader builds.

Most blocks of a scene (materials, nodes, settings) are read by one regex match each at load and
their parameters on first access (``Block.params``); everything else goes through the
recursive-descent reader. These tests read the same text both ways (the fast scan switched off
for the reference) and compare every node, span, error and flag, over generated scenes, sloppy
and mutated ones, token soup and the fixtures. They also check the memory-saving layout (no
Trivia objects until asked, one block held without a list) keeps the public surface the same.
Counting, not timing: the scale targets themselves are measured in bench/parse.py.
"""

from __future__ import annotations

import re
from typing import Any, Iterator

import pytest
from hypothesis import given
from hypothesis import strategies as st

import vrtools
from vrtools import VrsceneError
from vrtools.parse import parser
from vrtools.parse.syntax import Block, Broken, Document, Include, Trivia, VCall, VTuple

from ..conftest import INVALID, VALID
from .test_properties import MUTATION, _settings, mutate, scenes, token_soup

_NEVER = re.compile(r"(?!)")


def _node(n: Any) -> Any:
    if n is None:
        return None
    out: list[Any] = [type(n).__name__, n.start, n.end]
    if isinstance(n, VCall):
        out += [n.name, [_node(a) for a in n.args]]
    elif isinstance(n, VTuple):
        out.append([_node(a) for a in n.items])
    elif hasattr(n, "open_paren"):
        out += [n.name, n.open_paren]
    return out


def tree(doc: Document) -> list[Any]:
    """Everything the reader records about a document, as plain data."""
    out: list[Any] = []
    for item in doc.items:
        if isinstance(item, Block):
            out.append(["Block", item.start, item.end, item.type, item.name, item.name_start, item.body_start,
                        item.close, [[p.start, p.end, p.name, p.line_start, _node(p.value)] for p in item.params],
                        [[b.start, b.end, b.message] for b in item.broken]])
        elif isinstance(item, Include):
            out.append(["Include", item.start, item.end, item.path, item.path_start])
        elif isinstance(item, Broken):
            out.append(["Broken", item.start, item.end, item.message])
        else:
            out.append(["Trivia", item.start, item.end])
    return out + [doc.has_directives, [(e.message, e.line, e.col) for e in doc.errors]]


def read(text: str, recover: bool, fast: bool) -> list[Any] | tuple[str, int, int]:
    saved = parser._FAST_BLOCK
    if not fast:
        parser._FAST_BLOCK = _NEVER
    try:
        return tree(parser.parse_document(text, "x.vrscene", recover=recover))
    except VrsceneError as err:
        return (err.message, err.line, err.col)
    finally:
        parser._FAST_BLOCK = saved


def same_both_ways(text: str) -> None:
    for recover in (False, True):
        assert read(text, recover, fast=True) == read(text, recover, fast=False), (recover, text)


@_settings(150)
@given(scenes())
def test_generated_scenes_read_the_same_both_ways(case: Any) -> None:
    same_both_ways(case.text)


@_settings(100)
@given(scenes(max_blocks=3, sloppy=True))
def test_sloppy_scenes_read_the_same_both_ways(case: Any) -> None:
    same_both_ways(case.text)


@_settings(150)
@given(scenes(max_blocks=3), st.data())
def test_mutated_scenes_read_the_same_both_ways(case: Any, data: Any) -> None:
    ops = data.draw(st.lists(MUTATION, min_size=1, max_size=4), label="mutations")
    same_both_ways(mutate(case.text, ops))


@_settings(200)
@given(token_soup())
def test_token_soup_reads_the_same_both_ways(text: str) -> None:
    same_both_ways(text)


SIMPLE = st.sampled_from([
    "1", "-2.5e-3", ".5", "1.", "1e999", '"a;b}"', "'q'", '""', "ref", "a::out", "-", "1abc", "1.2.3",
    "Color(1, 2, 3)", "Color(1,2)", "Color(1,2,3,4)", "AColor(1, 2, 3, 4)", "Vector(0,0,0)", "Vector (1,2,3)",
    "Transform(Matrix(Vector(1,0,0),Vector(0,1,0),Vector(0,0,1)),Vector(1,2,3))",
    "Transform(Matrix(Vector(1,0,0),Vector(0,1,0)),Vector(1,2,3))", "Color(a, 2, 3)", "Colour(1,2,3)",
    "ListInt(1,2)", 'ListIntHex("00000000")', "interpolate((0, 1))", "List(a, 1)", "x(", "Color(1e5x,2,3)",
])
WS = st.sampled_from(["", " ", "\n", "\r\n", "\t", "\n  ", " \f", "\v", "\ufeff", "// c\n", "/* c */", "\u00a0"])


@st.composite
def simple_blocks(draw: Any) -> str:
    """Blocks at the edge of what the fast scan accepts: every value kind it knows and their
    near misses, with every kind of whitespace (some it leaves to the reader)."""
    out = []
    for i in range(draw(st.integers(1, 4))):
        out.append(draw(WS))
        head = draw(st.sampled_from(["Node", "SettingsOutput", "BRDFDiffuse", "Node@x", "_T9"]))
        name = draw(st.sampled_from(["", " n", f" b{i}", "\tn@1|a:b", " 5", "\nn", " -"]))
        out.append(head + name + draw(WS) + "{")
        for _ in range(draw(st.integers(0, 4))):
            out.append(draw(WS) + draw(st.sampled_from(["p", "color", "_x9"])) + draw(WS) + "=" + draw(WS)
                       + draw(SIMPLE) + draw(WS) + draw(st.sampled_from([";", ";", ";", "", ",", ";;"])))
        out.append(draw(WS) + draw(st.sampled_from(["}", "}", "}", "", "}}"])))
    return "".join(out) + draw(WS)


@_settings(400)
@given(simple_blocks())
def test_edge_blocks_read_the_same_both_ways(text: str) -> None:
    same_both_ways(text)


def _fixtures() -> Iterator[Any]:
    for folder in (VALID, INVALID):
        yield from sorted(folder.rglob("*.vrscene"))


@pytest.mark.parametrize("path", list(_fixtures()), ids=lambda p: p.name)
def test_fixtures_read_the_same_both_ways(path: Any) -> None:
    same_both_ways(path.read_text(encoding="utf-8", errors="replace"))


def test_simple_blocks_are_scanned_and_their_parameters_read_on_first_access() -> None:
    text = "".join(f"BRDFDiffuse brdf{i} {{\n  color=Color(0.5, 0.5, 0.5);\n  n=1;\n}}\n\n" for i in range(50))
    scene = vrtools.loads(text)
    blocks = scene.root.blocks
    assert len(blocks) == 50 and not any(b.parsed for b in blocks)
    assert scene.root._items is None          # no Trivia objects made by the load
    assert scene["brdf7"]["color"] == vrtools.Color(0.5, 0.5, 0.5)
    assert [b.parsed for b in blocks].count(True) == 1
    assert vrtools.dumps(scene) == text
    assert blocks[3].params[1].name == "n"


def test_trivia_items_cover_the_text() -> None:
    text = "// head\n\nNode a {\n  x=1;\n}\n#include \"b.vrscene\"\n  // tail"
    doc = vrtools.loads(text).root
    items = doc.items
    assert [type(i) for i in items] == [Trivia, Block, Trivia, Include, Trivia]
    assert "".join(text[i.start:i.end] for i in items) == text
    assert doc.items is items                  # built once


def test_a_plugin_of_one_block_and_of_several() -> None:
    scene = vrtools.loads("Node a {\n  x=1;\n}\nNode b {}\nNode a {\n  x=2;\n}\n")
    a, b = scene["a"], scene["b"]
    assert [blk.start for _, blk in a.blocks] == [0, 28]
    assert len(b.blocks) == 1 and b.blocks[0][0] is scene.root
    assert a["x"] == 2
    scene.remove("a")
    assert "a" not in scene and [p.name for p in scene] == ["b"]


def test_block_spans_read_from_the_text() -> None:
    text = "SettingsOutput {\n  x=1;\n}\nNode   n@1  \n{ }\nNode m {\n  x=ListIntHex(\"00000000\");\n}\n"
    doc = vrtools.loads(text).root
    so, n, m = doc.blocks
    assert (so.name_start, so.body_start, so.close, so.end) == (-1, 16, 24, 25)
    assert text[n.name_start:n.name_start + 3] == "n@1" and text[n.body_start - 1] == "{"
    assert text[m.close] == "}" and m.end == m.close + 1 and m.parsed
    scene = vrtools.loads("Node a {\n  x=1;\n", recover=True)
    blk = scene.root.blocks[0]
    assert blk.close == -1 and blk.end == len("Node a {\n  x=1;\n")
    added = scene.add("Node", "c", {"x": 1}).blocks[0][1]
    assert (added.start, added.end, added.close, added.name_start, added.body_start) == (-1, -1, -1, -1, -1)


def test_a_second_read_takes_over_the_decoded_values_of_unchanged_blocks(tmp_path: Any) -> None:
    path = tmp_path / "s.vrscene"
    path.write_text('GeomStaticMesh m {\n  vertices=ListVectorHex("0000803F000000400000404000008040000000000000A040");\n}\n'
                    "Node a {\n  visible=1;\n  geometry=m;\n}\nNode b {\n  visible=1;\n}\n")
    old = vrtools.load(path)
    verts = old["m"]["vertices"]
    old["a"]["visible"] = 0                       # an edit: block a is not taken over
    old["b"]["visible"]                           # decoded, unchanged
    old.write()
    new = vrtools.load(path)
    assert new.reuse_decoded(old) == 2            # m.vertices and b.visible
    assert new["m"]["vertices"] is verts
    assert [e.param.is_decoded for e in new["a"].entries()] == [False, False]
    assert new["a"]["visible"] == 0 and new["b"]["visible"] == 1
    assert new.reuse_decoded(vrtools.loads("Node b {\n  visible=1;\n}\n")) == 0   # other files: nothing
