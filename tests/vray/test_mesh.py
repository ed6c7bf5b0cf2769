"""vrtools.vray.mesh: GeomStaticMesh parameters read by kind, at a time, named channels, edge
visibility packing, the write direction, and render, convert and lint seeing the same mesh."""

from __future__ import annotations

import numpy as np
import pytest

import vrtools
from vrtools import Interpolated, TypedList, Vector
from vrtools.vray.mesh import (MESH_PARAMS, MapChannel, TriMesh, indices, mesh_sample, mesh_samples,
                               pack_edge_visibility, static_mesh_params, strings, unpack_edge_visibility, vectors)

MESH = """GeomStaticMesh m {
  vertices=ListVector(Vector(0, 0, 0), Vector(1, 0, 0), Vector(1, 1, 0), Vector(0, 1, 0));
  faces=ListInt(0, 1, 2, 0, 2, 3);
  normals=ListVector(Vector(0, 0, 1));
  faceNormals=ListInt(0, 0, 0, 0, 0, 0);
  map_channels=List(List(1, ListVector(Vector(0, 0, 0), Vector(1, 0, 0), Vector(1, 1, 0), Vector(0, 1, 0)),
    ListInt(0, 1, 2, 0, 2, 3)), List(3, ListVector(Vector(0.5, 0.5, 0)), ListInt(0, 0, 0, 0, 0, 0)));
  map_channels_names=ListString("uv");
  face_mtlIDs=ListInt(4, 7);
  edge_visibility=ListInt(%d);
  velocities=ListVector(Vector(0, 0, 1), Vector(0, 0, 1), Vector(0, 0, 1), Vector(0, 0, 1));
}
""" % (0b011110,)


def _plugin(text: str = MESH) -> vrtools.Plugin:
    return vrtools.loads(text)["m"]


def test_sample_reads_every_parameter_by_kind() -> None:
    m = mesh_sample(_plugin())
    assert m.time is None
    assert m.vectors("vertices").shape == (4, 3) and m.vectors("vertices").dtype == np.float32
    np.testing.assert_array_equal(m.ints("faces"), [0, 1, 2, 0, 2, 3])
    np.testing.assert_array_equal(m.ints("face_mtlIDs"), [4, 7])
    np.testing.assert_array_equal(unpack_edge_visibility(m.ints("edge_visibility"), 2), [0b110, 0b011])
    chans = m.channels()
    assert [(c.name, c.index, c.kind) for c in chans] == [("uv", 1, "uv"), ("map3", 3, "uv")]
    assert chans[0].values.shape == (4, 3) and chans[0].corners.shape == (6,)     # corners stay flat


def test_generic_lists_and_typed_lists_read_like_typed_payloads() -> None:
    assert vectors([Vector(1, 2, 3), Vector(4, 5, 6)]).tolist() == [[1, 2, 3], [4, 5, 6]]
    assert vectors([]).shape == (0, 3) and indices([]).shape == (0,)
    assert indices([0, 1, 2]).dtype == np.int32
    assert vectors(np.arange(6, dtype=np.float32)).shape == (2, 3)              # a flat ListFloat of triples
    built = vectors(TypedList("ListVector", [[0, 0, 0], [1, 0, 0]]))           # the writer's wrapper, int items
    assert built is not None and built.dtype.kind == "f" and built.shape == (2, 3)
    np.testing.assert_array_equal(indices(TypedList("ListInt", [0, 1, 2])), [0, 1, 2])
    assert strings("uv") == ["uv"] and strings(["a", "b"]) == ["a", "b"]


@pytest.mark.parametrize("value", ["text", 3, np.array([0.5, 1.5], np.float32), [Vector(0, 0, 0), 1]])
def test_an_int_list_of_another_kind_reads_as_absent(value) -> None:
    """A ListFloat for faces, a string, a mixed list: the schema check's business, absent here."""
    assert indices(value) is None


@pytest.mark.parametrize("value", ["text", np.arange(3, dtype=np.int32), np.zeros(4, np.float32), [Vector(0, 0, 0), 1]])
def test_a_vector_list_of_another_kind_reads_as_absent(value) -> None:
    assert vectors(value) is None


def test_malformed_map_channel_entries() -> None:
    text = MESH.replace("List(3, ListVector(Vector(0.5, 0.5, 0)), ListInt(0, 0, 0, 0, 0, 0))",
                        'List(3, ListVector(Vector(0.5, 0.5, 0))), List("x", ListVector(Vector(0.5, 0.5, 0)), '
                        'ListInt(0, 0, 0, 0, 0, 0)), List(5, ListInt(0), ListInt(0, 0, 0, 0, 0, 0))')
    m = mesh_sample(_plugin(text))
    items, chans = m.channel_items(), m.map_channels()
    assert [i is None for i in items] == [False, True, False, False]             # the second is not a list of 3
    assert [c is None for c in chans] == [False, True, True, True]              # a string index, int uvw
    assert [c.index for c in m.channels()] == [1]


def test_animated_mesh_at_a_time_and_its_distinct_samples() -> None:
    a = np.zeros((3, 3), np.float32)
    b = np.ones((3, 3), np.float32)
    s = vrtools.loads("")
    s.add("GeomStaticMesh", "m", {"vertices": Interpolated(((0.0, TypedList("ListVector", a)),
                                                              (2.0, TypedList("ListVector", b)))),
                                  "faces": Interpolated(((0.0, TypedList("ListInt", np.arange(3, dtype=np.int32))),
                                                         (5.0, TypedList("ListInt", np.arange(3, dtype=np.int32)))))})
    p = s["m"]
    np.testing.assert_array_equal(mesh_sample(p).vectors("vertices"), a)               # no time: first key
    np.testing.assert_array_equal(mesh_sample(p, 3.0).vectors("vertices"), b)          # the key in force
    times = [x.time for x in mesh_samples(p, ("vertices", "faces"))]
    assert times == [0.0, 2.0, 5.0]
    assert [x.time for x in mesh_samples(p, ("vertices",))] == [0.0, 2.0]
    assert [x.time for x in mesh_samples(p, ("velocities",))] == [None]


def test_edge_visibility_round_trip_and_missing_ints_are_visible() -> None:
    bits = np.random.default_rng(0).integers(0, 8, 37)
    packed = pack_edge_visibility(bits)
    assert len(packed) == 4
    np.testing.assert_array_equal(unpack_edge_visibility(packed, 37), bits)
    np.testing.assert_array_equal(unpack_edge_visibility(packed[:3], 37)[30:], np.full(7, 7))


def test_written_params_read_back_as_the_same_mesh() -> None:
    """static_mesh_params (mesh data -> GeomStaticMesh) and mesh_sample (back) agree through a file."""
    v = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float32)
    f = np.array([[0, 1, 2], [0, 2, 3]], np.int32)
    tri = TriMesh(v, f, channels=[MapChannel("uvA", v.copy(), f.copy()), MapChannel("uvB", v[::-1].copy(), f.copy())],
                  material_ids=np.array([2, 5], np.int32), edge_visibility=np.array([3, 6], np.int32),
                  velocities=np.ones((4, 3), np.float32))
    s = vrtools.loads("")
    s.add("GeomStaticMesh", "m", static_mesh_params(tri, first_map_channel=2))
    m = mesh_sample(vrtools.loads(vrtools.dumps(s))["m"])
    np.testing.assert_array_equal(m.vectors("vertices"), v)
    np.testing.assert_array_equal(m.ints("faces"), f.reshape(-1))
    assert [(c.name, c.index) for c in m.channels()] == [("uvA", 2), ("uvB", 3)]
    np.testing.assert_array_equal(m.channels()[1].values, v[::-1])
    np.testing.assert_array_equal(unpack_edge_visibility(m.ints("edge_visibility"), 2), [3, 6])
    np.testing.assert_array_equal(m.ints("face_mtlIDs"), [2, 5])
    assert set(MESH_PARAMS) <= set(static_mesh_params(tri)) | {"normals", "faceNormals"}


def test_render_convert_and_lint_see_the_same_mesh(tmp_path) -> None:
    """The three features read one GeomStaticMesh through this module: the same arrays and channels
    when it is sound; and when a channel's face list is one index short, each says so its own way."""
    from vrtools.convert.vrscene_io import read_vrscene
    from vrtools.lint import LintConfig, lint_file
    from vrtools.render.geometry import mesh_of
    from vrtools.render.codes import Warnings
    from vrtools.vray.mesh import MeshError
    geometry_rules = LintConfig(select=["VR501", "VR502", "VR503", "VR504", "VR505"])
    path = tmp_path / "m.vrscene"
    path.write_text(MESH)
    scene = vrtools.load(path)
    w = Warnings()
    rendered = mesh_of(scene, scene["m"], w, str(tmp_path))
    converted = read_vrscene(str(path))[0]
    assert not w.messages and not lint_file(str(path), geometry_rules).diagnostics
    np.testing.assert_array_equal(rendered[0], converted.positions)
    np.testing.assert_array_equal(rendered[1].reshape(-1), converted.corners)
    np.testing.assert_array_equal(rendered[4], converted.material_ids)
    assert sorted(rendered.channels) == [c.index for c in converted.channels] == [1, 3]
    for c in converted.channels:
        uvw, corners = rendered.channels[c.index]
        np.testing.assert_array_equal(uvw, c.values)
        np.testing.assert_array_equal(corners.reshape(-1), c.corners)
    np.testing.assert_array_equal(converted.edge_visibility, [0b110, 0b011])

    path.write_text(MESH.replace("ListInt(0, 0, 0, 0, 0, 0)));", "ListInt(0, 0, 0, 0, 0)));"))
    scene = vrtools.load(path)
    rendered = mesh_of(scene, scene["m"], w, str(tmp_path))
    assert sorted(rendered.channels) == [1]
    assert w.messages == ["GeomStaticMesh m: map channel 3 cannot be read; it is ignored"]
    with pytest.raises(MeshError, match="map channel 'map3' indices: 5 values for 6 corners"):
        read_vrscene(str(path))
    assert [d.code for d in lint_file(str(path), geometry_rules).diagnostics] == ["VR503"]


def test_a_value_of_the_wrong_kind_is_named_not_coerced(tmp_path) -> None:
    """``face_mtlIDs=ListFloat(...)`` is not an int list (V-Ray does not coerce it; VR103 reports it):
    the sample names it, convert refuses the mesh naming it, render warns and leaves it out."""
    from vrtools.convert.vrscene_io import read_vrscene
    from vrtools.render.geometry import mesh_of
    from vrtools.render.codes import Warnings
    from vrtools.vray.mesh import MeshError
    text = MESH.replace("face_mtlIDs=ListInt(4, 7);", "face_mtlIDs=ListFloat(4, 7);")
    m = mesh_sample(_plugin(text))
    assert m.unreadable() == [("face_mtlIDs", "an int list")] and m.ints("face_mtlIDs") is None
    path = tmp_path / "m.vrscene"
    path.write_text(text)
    with pytest.raises(MeshError, match="'face_mtlIDs' is not an int list"):
        read_vrscene(str(path))
    scene, w = vrtools.load(path), Warnings()
    assert mesh_of(scene, scene["m"], w, str(tmp_path))[4] is None
    assert w.messages == ["GeomStaticMesh m: 'face_mtlIDs' is not an int list; it is ignored"]
