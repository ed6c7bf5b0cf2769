"""ply2vrmesh's output options through ``vrtool convert`` (click's CliRunner) and read back with
:func:`vrtools.vray.vrmesh.read_vrmesh`: -mapChannel, -mergeFiles, -oneFramePerFile with
-padding and -frame, -flipVertexNormals / -flipFaceNormals, -vrsceneFrames and
-vrsceneWholeScene."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import vrtools
from vrtools.vray.mesh import MapChannel, TriMesh
from vrtools.convert.pipeline import frame_file_name
from vrtools.vray.vrmesh import read_vrmesh, write_vrmesh
from ..runner import run_vrtool


run = run_vrtool


def quad_obj(path: Path, *, dx: float = 0.0, material: str | None = None, normals: bool = False,
             uv: bool = True) -> Path:
    """A unit square at z = 0 shifted by ``dx`` in x, two triangles facing +z (counter-clockwise
    seen from +z), optionally with per-vertex normals (0, 0, 1), UVs and one ``usemtl``."""
    rows = [f"v {dx + x} {y} 0" for x, y in ((0, 0), (1, 0), (1, 1), (0, 1))]
    if uv:
        rows += ["vt 0 0", "vt 1 0", "vt 1 1", "vt 0 1"]
    if normals:
        rows += ["vn 0 0 1"]
    if material:
        rows.append(f"usemtl {material}")

    def corner(i: int) -> str:
        return f"{i}/{i if uv else ''}/1" if normals else (f"{i}/{i}" if uv else str(i))
    rows += [f"f {corner(1)} {corner(2)} {corner(3)}", f"f {corner(1)} {corner(3)} {corner(4)}"]
    path.write_text("\n".join(rows) + "\n")
    return path


def two_uv_vrmesh(path: Path, frames: int = 1) -> Path:
    """A .vrmesh triangle with two UV sets 'uvA' (u = 0.25) and 'uvB' (u = 0.75), ``frames`` frames
    (frame k shifted by k in x)."""
    out = []
    for k in range(frames):
        pos = np.array([[k, 0, 0], [k + 1, 0, 0], [k, 1, 0]], np.float32)
        chans = [MapChannel(name, np.array([[u, 0, 0], [u, 1, 0], [u, 0.5, 0]], np.float32),
                            np.array([[0, 1, 2]], np.int32)) for name, u in (("uvA", 0.25), ("uvB", 0.75))]
        out.append(TriMesh(pos, np.array([[0, 1, 2]], np.int32), channels=chans, name="tri"))
    write_vrmesh(path, out)
    return path


# ------------------------------------------------------------------------------- --map-channel

@pytest.mark.parametrize("k", [0, 1, 5])
def test_map_channel_numbers_the_uv_sets_from_k_and_keeps_their_names(tmp_path: Path, k: int) -> None:
    src = two_uv_vrmesh(tmp_path / "src.vrmesh")
    out = tmp_path / "out.vrmesh"
    code, stdout, err = run("convert", src, out, "--map-channel", k)
    assert code == 0, err
    vf = read_vrmesh(str(out))
    info = vf.map_channel_info()
    assert [c["index"] for c in info] == [k, k + 1]                      # channel ids 1000+k, 1000+k+1
    assert [c["name"] for c in info] == ["uvA", "uvB"] == vf.frames[0].names.uv_sets
    mesh = vf.mesh()
    np.testing.assert_allclose([c.values[0, 0] for c in mesh.channels], [0.25, 0.75])   # values follow names
    # the .vrscene writer numbers map_channels the same way
    scene_out = tmp_path / "out.vrscene"
    assert run("convert", src, scene_out, "--map-channel", k)[0] == 0
    geom = vrtools.load(scene_out).of_type("GeomStaticMesh")[0]
    assert [int(ch[0]) for ch in geom["map_channels"]] == [k, k + 1]
    assert list(geom["map_channels_names"]) == ["uvA", "uvB"]


def test_map_channel_out_of_range_is_a_usage_error(tmp_path: Path) -> None:
    src = quad_obj(tmp_path / "q.obj")
    code, _, err = run("convert", src, tmp_path / "q.vrmesh", "--map-channel", "-1")
    assert code == 2 and not (tmp_path / "q.vrmesh").exists()


# ------------------------------------------------------------------------------- --merge-files

def test_merge_files_makes_one_frame_with_materials_remapped(tmp_path: Path) -> None:
    a = quad_obj(tmp_path / "a.obj", material="red")
    b = quad_obj(tmp_path / "b.obj", dx=5, material="blue")
    c = quad_obj(tmp_path / "c.obj", dx=10, material="red")
    out = tmp_path / "merged.vrmesh"
    code, stdout, err = run("convert", a, b, c, out, "--merge-files")
    assert code == 0, err
    assert "merge files: 3 inputs merged into one frame" in stdout
    vf = read_vrmesh(str(out))
    assert vf.frame_count == 1
    mesh = vf.mesh()
    assert mesh.triangle_count == 6
    # each triangle's material follows its file: x < 2 and x > 9 are red, 5 <= x <= 6 blue
    centre_x = mesh.positions[mesh.faces].mean(axis=1)[:, 0]
    names = [mesh.material_names[i] for i in mesh.material_ids]
    assert sorted(set(names)) == ["blue", "red"]
    for x, name in zip(centre_x, names):
        assert name == ("blue" if 4 < x < 7 else "red")
    assert [c.name for c in mesh.channels] == ["uv"]                 # the UV set is one merged channel
    # without the flag: one frame per input
    assert run("convert", a, b, c, tmp_path / "anim.vrmesh")[0] == 0
    assert read_vrmesh(str(tmp_path / "anim.vrmesh")).frame_count == 3


def test_merge_files_frame_by_frame_and_mismatched_counts(tmp_path: Path) -> None:
    two = two_uv_vrmesh(tmp_path / "two.vrmesh", frames=2)
    still = quad_obj(tmp_path / "still.obj", dx=10)
    out = tmp_path / "m.vrmesh"
    code, stdout, err = run("convert", two, still, out, "--merge-files")
    assert code == 0, err
    vf = read_vrmesh(str(out))
    assert vf.frame_count == 2
    for k in range(2):
        mesh = vf.mesh(k)
        assert mesh.triangle_count == 3                                  # the triangle + the still quad
        assert mesh.positions[:, 0].min() == pytest.approx(k) and mesh.positions[:, 0].max() == pytest.approx(11)
    three = two_uv_vrmesh(tmp_path / "three.vrmesh", frames=3)
    code, _, err = run("convert", two, three, tmp_path / "bad.vrmesh", "--merge-files")
    assert code == 2 and "the inputs have 2, 3 frames" in err and not (tmp_path / "bad.vrmesh").exists()


# ------------------------------------------------------------------- --one-frame-per-file

def test_frame_file_name() -> None:
    assert frame_file_name("out/anim.vrmesh", 7) == str(Path("out/anim_0007.vrmesh"))
    assert frame_file_name("anim.obj", 12, padding=2) == "anim_12.obj"
    assert frame_file_name("anim.vrmesh", 123, padding=2) == "anim_123.vrmesh"


def test_one_frame_per_file_with_padding_and_first_frame(tmp_path: Path) -> None:
    inputs = [quad_obj(tmp_path / f"f{i}.obj", dx=10 * i) for i in range(3)]
    out = tmp_path / "seq.vrmesh"
    code, stdout, err = run("convert", *inputs, out, "--one-frame-per-file")
    assert code == 0, err
    written = sorted(p.name for p in tmp_path.glob("seq*.vrmesh"))
    assert written == ["seq_0001.vrmesh", "seq_0002.vrmesh", "seq_0003.vrmesh"] and not out.exists()
    for i, name in enumerate(written):
        vf = read_vrmesh(str(tmp_path / name))
        assert vf.frame_count == 1
        assert vf.mesh().positions[:, 0].min() == pytest.approx(10 * i)     # input i in file i
    assert len(stdout.strip().splitlines()) >= 3
    code, _, err = run("convert", *inputs, tmp_path / "p.vrmesh", "--one-frame-per-file", "--padding", "2",
                       "--frame", "7")
    assert code == 0, err
    assert sorted(p.name for p in tmp_path.glob("p_*.vrmesh")) == ["p_07.vrmesh", "p_08.vrmesh", "p_09.vrmesh"]


def test_one_frame_per_file_splits_a_multi_frame_vrmesh(tmp_path: Path) -> None:
    src = two_uv_vrmesh(tmp_path / "anim.vrmesh", frames=3)
    out = tmp_path / "split.vrmesh"
    code, _, err = run("convert", src, out, "--one-frame-per-file", "--frame", "0")
    assert code == 0, err
    for k in range(3):
        vf = read_vrmesh(frame_file_name(str(out), k))
        assert vf.frame_count == 1
        np.testing.assert_allclose(vf.mesh().positions[:, 0].min(), k)
        assert [c["name"] for c in vf.map_channel_info()] == ["uvA", "uvB"]


def test_one_frame_per_file_splits_usd_time_samples(tmp_path: Path) -> None:
    pytest.importorskip("pxr")
    from pxr import Usd, UsdGeom, Vt
    path = tmp_path / "anim.usda"
    stage = Usd.Stage.CreateNew(str(path))
    mesh = UsdGeom.Mesh.Define(stage, "/m")
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)
    for t in (1.0, 2.0):
        mesh.GetPointsAttr().Set(Vt.Vec3fArray.FromNumpy(pts + np.float32(t)), t)
    mesh.GetFaceVertexCountsAttr().Set(Vt.IntArray([3]))
    mesh.GetFaceVertexIndicesAttr().Set(Vt.IntArray([0, 1, 2]))
    stage.Save()
    out = tmp_path / "usd.vrmesh"
    code, _, err = run("convert", path, out, "--one-frame-per-file")
    assert code == 0, err
    for n, t in ((1, 1.0), (2, 2.0)):
        np.testing.assert_allclose(read_vrmesh(frame_file_name(str(out), n)).mesh().positions.min(axis=0),
                                   [t, t, t])


def test_one_frame_per_file_writes_nothing_on_error_and_refuses_append(tmp_path: Path) -> None:
    good = quad_obj(tmp_path / "good.obj")
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nf 1 2 3\n")
    out = tmp_path / "seq.vrmesh"
    code, _, err = run("convert", good, bad, out, "--one-frame-per-file")
    assert code == 2 and "bad.obj" in err
    assert not list(tmp_path.glob("seq*"))                        # frame 1 was written, then removed
    code, _, err = run("convert", good, out, "--one-frame-per-file", "--append")
    assert code == 2 and "--append and --one-frame-per-file" in err


# ------------------------------------------------------------------------------------ normal flips

def _corner_dots(mesh: TriMesh) -> np.ndarray:
    """Dot of each corner's stored normal with its triangle's geometric (winding) normal."""
    p = mesh.positions[mesh.faces]
    geo = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    return np.einsum("tj,tcj->tc", geo, mesh.normals[mesh.normal_faces])


@pytest.mark.parametrize("flag, stored_z, winding_z", [
    (None, 1, 1),
    ("--flip-vertex-normals", -1, 1),      # only the normals turn
    ("--flip-face-normals", 1, -1),        # only the winding turns
    ("--flip-normals", -1, -1),            # both
])
def test_vertex_and_face_normal_flips_are_separate(tmp_path: Path, flag: str | None, stored_z: int,
                                                   winding_z: int) -> None:
    src = quad_obj(tmp_path / "q.obj", normals=True)
    out = tmp_path / "q.vrmesh"
    code, _, err = run("convert", src, out, *([flag] if flag else []))
    assert code == 0, err
    mesh = read_vrmesh(str(out)).mesh()
    np.testing.assert_allclose(mesh.normals[mesh.normal_faces][..., 2], stored_z)
    p = mesh.positions[mesh.faces]
    geo_z = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])[:, 2]
    assert np.all(np.sign(geo_z) == winding_z)
    assert np.all(np.sign(_corner_dots(mesh)) == stored_z * winding_z)
    # UVs follow their corners whatever the winding: every corner's UV is its vertex's (x, y)
    uv = mesh.channels[0]
    np.testing.assert_allclose(uv.values[uv.corners][..., :2], mesh.positions[mesh.faces][..., :2])


def test_flip_vertex_normals_without_normals_says_so(tmp_path: Path) -> None:
    src = quad_obj(tmp_path / "q.obj")
    code, stdout, _ = run("convert", src, tmp_path / "q.vrmesh", "--flip-vertex-normals")
    assert code == 0 and "--flip-vertex-normals: the mesh has no normals to flip" in stdout


# ---------------------------------------------------------------------------------- .vrscene input

TRI = "ListVector(Vector({x},0,0), Vector({x1},0,0), Vector({x},1,0))"
EYE = "Matrix(Vector(1,0,0),Vector(0,1,0),Vector(0,0,1))"


def animated_scene(path: Path) -> Path:
    """A triangle whose vertices have keys at 0, 5 and 10 (shifted by the key time in x), and a
    static triangle whose Node's transform has keys at 1 and 2 (x offset 100 then 200)."""
    keys = ", ".join(f"({t}, {TRI.format(x=t, x1=t + 1)})" for t in (0, 5, 10))
    path.write_text(
        f"GeomStaticMesh moving {{\n  vertices=interpolate({keys});\n  faces=ListInt(0,1,2);\n}}\n"
        f"Node moving@node {{\n  geometry=moving;\n  transform=Transform({EYE}, Vector(0,0,0));\n}}\n"
        f"GeomStaticMesh still {{\n  vertices={TRI.format(x=0, x1=1)};\n  faces=ListInt(0,1,2);\n}}\n"
        f"Node still@node {{\n  geometry=still;\n  transform=interpolate((1, Transform({EYE}, Vector(100,0,0))),"
        f" (2, Transform({EYE}, Vector(200,0,0))));\n}}\n")
    return path


def test_vrscene_frames_one_frame_per_key_time_in_the_range(tmp_path: Path) -> None:
    src = animated_scene(tmp_path / "anim.vrscene")
    out = tmp_path / "moving.vrmesh"
    code, stdout, err = run("convert", src, out, "--node", "moving", "--vrscene-frames", "0-5")
    assert code == 0, err
    assert "frames at key times 0, 5" in stdout
    vf = read_vrmesh(str(out))
    assert vf.frame_count == 2
    for k, t in enumerate((0, 5)):
        np.testing.assert_allclose(np.sort(vf.mesh(k).positions[:, 0]), [t, t, t + 1])
    code, _, err = run("convert", src, out, "--node", "moving", "--vrscene-frames", "3-20")
    assert code == 0, err
    assert [read_vrmesh(str(out)).mesh(k).positions[:, 0].min() for k in range(2)] == [5, 10]
    code, _, err = run("convert", src, tmp_path / "none.vrmesh", "--node", "moving", "--vrscene-frames", "20-30")
    assert code == 2 and "no key time in 20-30" in err and "animated at 0, 5, 10" in err
    code, _, err = run("convert", src, out, "--vrscene-frames", "5-1")
    assert code == 2 and "the end is before the start" in err


def test_vrscene_frames_follow_baked_node_transforms(tmp_path: Path) -> None:
    src = animated_scene(tmp_path / "anim.vrscene")
    out = tmp_path / "still.vrmesh"
    code, _, err = run("convert", src, out, "--node", "still@node", "--apply-transform", "--vrscene-frames", "0-2")
    assert code == 0, err
    vf = read_vrmesh(str(out))
    assert [vf.mesh(k).positions[:, 0].min() for k in range(vf.frame_count)] == [100, 200]
    # without baking, the static mesh has no key at all
    code, _, err = run("convert", src, out, "--node", "still", "--vrscene-frames", "0-2")
    assert code == 2 and "not animated" in err


def test_vrscene_frames_with_one_frame_per_file(tmp_path: Path) -> None:
    src = animated_scene(tmp_path / "anim.vrscene")
    out = tmp_path / "m.vrmesh"
    code, _, err = run("convert", src, out, "--node", "moving", "--vrscene-frames", "0-10",
                       "--one-frame-per-file", "--frame", "0", "--padding", "3")
    assert code == 0, err
    for k, t in enumerate((0, 5, 10)):
        assert read_vrmesh(str(tmp_path / f"m_{k:03d}.vrmesh")).mesh().positions[:, 0].min() == t


def whole_scene(path: Path) -> Path:
    """Mesh 'm' instanced by two Nodes (x + 0 with material red, x + 10 with blue), a hidden Node
    (x + 20), a mesh no Node uses ('orphan', at x = 50) and a Node with a proxy geometry."""
    def node(name: str, geom: str, dx: float, mtl: str, extra: str = "") -> str:
        return (f"Node {name} {{\n  geometry={geom};\n  material={mtl};\n"
                f"  transform=Transform({EYE}, Vector({dx},0,0));\n{extra}}}\n")
    path.write_text(
        "BRDFDiffuse red@brdf {\n  color=Color(1,0,0);\n}\nMtlSingleBRDF red {\n  brdf=red@brdf;\n}\n"
        "BRDFDiffuse blue@brdf {\n  color=Color(0,0,1);\n}\nMtlSingleBRDF blue {\n  brdf=blue@brdf;\n}\n"
        f"GeomStaticMesh m {{\n  vertices={TRI.format(x=0, x1=1)};\n  faces=ListInt(0,1,2);\n}}\n"
        f"GeomStaticMesh orphan {{\n  vertices={TRI.format(x=50, x1=51)};\n  faces=ListInt(0,1,2);\n}}\n"
        "GeomMeshFile proxy {\n  file=\"elsewhere.vrmesh\";\n}\n"
        + node("a", "m", 0, "red") + node("b", "m", 10, "blue") + node("hidden", "m", 20, "red", "  visible=0;\n")
        + node("p", "proxy", 30, "red"))
    return path


def test_vrscene_whole_scene_bakes_every_visible_node(tmp_path: Path) -> None:
    src = whole_scene(tmp_path / "s.vrscene")
    out = tmp_path / "all.vrmesh"
    code, stdout, err = run("convert", src, out, "--vrscene-whole-scene")
    assert code == 0, err
    assert "skipped 1 Node(s) without a GeomStaticMesh: p (GeomMeshFile)" in stdout
    assert "skipped 1 invisible Node(s): hidden" in stdout
    mesh = read_vrmesh(str(out)).mesh()
    assert mesh.triangle_count == 2                                     # nodes a and b, one instance each
    min_x = np.sort(mesh.positions[mesh.faces][:, :, 0].min(axis=1))
    np.testing.assert_allclose(min_x, [0, 10])
    by_x = {round(float(mesh.positions[f][:, 0].min())): mesh.material_names[i]
            for f, i in zip(mesh.faces, mesh.material_ids)}
    assert by_x == {0: "red", 10: "blue"}
    # --apply-transform without --node is not the same: every GeomStaticMesh once, the first user's
    # transform, the orphan included, so the whole scene is an option of its own
    code, _, err = run("convert", src, tmp_path / "apply.vrmesh", "--apply-transform")
    assert code == 0, err
    other = read_vrmesh(str(tmp_path / "apply.vrmesh")).mesh()
    np.testing.assert_allclose(np.sort(other.positions[other.faces][:, :, 0].min(axis=1)), [0, 50])
    code, _, err = run("convert", src, out, "--vrscene-whole-scene", "--node", "a")
    assert code == 2 and "either a --node or the whole scene" in err


def test_vrscene_options_refuse_other_inputs(tmp_path: Path) -> None:
    src = quad_obj(tmp_path / "q.obj")
    code, _, err = run("convert", src, tmp_path / "q.vrmesh", "--vrscene-whole-scene")
    assert code == 2 and "read .vrscene inputs only" in err
    code, _, err = run("convert", src, tmp_path / "q.vrmesh", "--vrscene-frames", "x-y")
    assert code == 2 and "expected A-B" in err
