"""Loading decodes nothing; reading one value decodes only that value."""

from __future__ import annotations

import vrtools
from vrtools.parse.info import scene_info

from ..conftest import VALID, corpus_files, needs_corpus


def _decoded(scene: vrtools.Scene) -> list[str]:
    return [f"{p.label}.{e.param.name}" for p in scene.plugins for e in p.entries() if e.param.is_decoded]


def test_load_and_info_decode_no_value() -> None:
    scene = vrtools.load(VALID / "payloads.vrscene")
    assert _decoded(scene) == []
    info = scene_info(scene)
    assert (info.vertices, info.triangles) == (24, 36)  # from payload headers
    assert _decoded(scene) == []


def test_reading_a_value_decodes_only_it() -> None:
    scene = vrtools.load(VALID / "payloads.vrscene")
    v = scene["cube@mesh_zipb"]["vertices"]
    assert v.shape == (8, 3)
    assert _decoded(scene) == ["cube@mesh_zipb.vertices"]
    assert scene["cube@mesh_zipb"]["vertices"] is v  # cached
    assert not v.flags.writeable


def test_all_three_encodings_decode_to_the_same_arrays() -> None:
    scene = vrtools.load(VALID / "payloads.vrscene")
    a, b, c = (scene[f"cube@mesh_{k}"] for k in ("zipc", "zipb", "hex"))
    assert (a["vertices"] == b["vertices"]).all() and (a["vertices"] == c["vertices"]).all()
    assert (a["faces"] == b["faces"]).all() and (a["faces"] == c["faces"]).all()
    assert a["faces"].dtype.name == "int32" and a["vertices"].dtype.name == "float32"
    assert c["normals"].shape == (0, 3)
    uv = a["map_channels"][0]
    assert uv[0] == 1 and uv[1].shape == (4, 3) and uv[2].shape == (36,)
    t = scene["cube@node"]["transform"]
    assert t.matrix.array.tolist() == [[2, 0, 0], [0, 1, 0], [0, 0, 2]]
    assert t.offset.tolist() == [0, -260.5543, 0]


# ---- plain blocks: what the reader's fast scan proved about a block ---------------------------

def _plain_plugins_decode(scene: vrtools.Scene) -> int:
    """Every value of every plain plugin decodes (the promise VR003 relies on to skip them);
    returns how many plain plugins there were."""
    plain = [p for p in scene.plugins if p.plain]
    for p in plain:
        for e in p.entries():
            scene.decode(e)
    return len(plain)


def test_plain_blocks_are_the_fast_scanned_ones_and_decode() -> None:
    scene = vrtools.loads('A a { x=1; c=Color(1, 2, 3); s="t"; r=b; }\n'
                          'B b { v=ListInt(1, 2); }\n'
                          'C c { f=ListFloatHex("0000803F"); }\n'
                          'D d { t=Transform(Matrix(Vector(1, 0, 0), Vector(0, 1, 0), Vector(0, 0, 1)), Vector(0, 0, 0)); }\n')
    assert [p.plain for p in scene.plugins] == [True, False, False, True]
    assert _plain_plugins_decode(scene) == 2


def test_an_edit_makes_a_block_not_plain() -> None:
    scene = vrtools.loads("A a { x=1; }\n")
    plugin = scene["a"]
    assert plugin.plain
    plugin["x"] = 2
    assert not plugin.plain


@needs_corpus
def test_plain_plugins_of_real_files_decode() -> None:
    files = corpus_files("vrscene", "*.vrscene")
    assert files
    total = sum(_plain_plugins_decode(vrtools.load(f, recover=True)) for f in files)
    assert total > 0
