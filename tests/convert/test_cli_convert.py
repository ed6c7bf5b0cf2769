"""`vrtool convert` end to end: formats in and out, frames, options, errors and no partial output."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import vrtools
from vrtools.vray.vrmesh import read_vrmesh
from vrtools.lint import LintConfig, lint_file

from ..conftest import CORPUS
from ..runner import run_vrtool


run = run_vrtool


@pytest.fixture()
def glb(tmp_path: Path) -> Path:
    import trimesh
    box = trimesh.creation.box(extents=(2, 2, 2))
    path = tmp_path / "box.glb"
    box.export(path)
    return path


def test_glb_to_vrmesh_and_back(tmp_path: Path, glb: Path) -> None:
    out = tmp_path / "box.vrmesh"
    code, stdout, _ = run("convert", str(glb), str(out))
    assert code == 0 and stdout.startswith(f"{out}: 12 triangles, 8 vertices, 1 voxels")
    assert "no UVs: add --unwrap" in stdout
    mesh = read_vrmesh(str(out)).mesh()
    assert mesh.triangle_count == 12
    np.testing.assert_allclose(np.abs(mesh.positions), 1.0)
    code, stdout, _ = run("info", str(out), "--json")
    assert code == 0 and json.loads(stdout)["faces"] == 12


def test_unwrap_up_axis_and_scale(tmp_path: Path, glb: Path) -> None:
    out = tmp_path / "box.vrmesh"
    code, stdout, _ = run("convert", str(glb), str(out), "--unwrap", "--up", "z", "--scale", "100")
    assert code == 0 and "up axis: rotated to +Z" in stdout
    mesh = read_vrmesh(str(out)).mesh()
    assert len(mesh.channels) == 1 and mesh.channels[0].name == "unwrap"
    np.testing.assert_allclose(np.abs(mesh.positions), 100.0)


def test_several_inputs_make_frames_and_append_adds_more(tmp_path: Path, glb: Path) -> None:
    out = tmp_path / "anim.vrmesh"
    assert run("convert", str(glb), str(glb), str(out))[0] == 0
    assert read_vrmesh(str(out)).frame_count == 2
    code, stdout, _ = run("convert", str(glb), str(out), "--append")
    assert code == 0 and "append: 2 frame(s) kept, 1 added" in stdout
    assert read_vrmesh(str(out)).frame_count == 3


def test_clean_drops_duplicate_triangles(tmp_path: Path) -> None:
    text = ("GeomStaticMesh m {\n  vertices=ListVector(Vector(0,0,0), Vector(1,0,0), Vector(0,1,0));\n"
            "  faces=ListInt(0,1,2, 1,2,0, 0,2,1);\n}\n")
    src = tmp_path / "dup.vrscene"
    src.write_text(text)
    out = tmp_path / "dup.vrmesh"
    code, stdout, _ = run("convert", str(src), str(out), "--clean")
    assert code == 0 and "clean: dropped 1 duplicate triangle(s)" in stdout
    assert read_vrmesh(str(out)).mesh().triangle_count == 2   # the reversed one is a different face


def test_to_vrscene_passes_lint_and_proxy_node(tmp_path: Path, glb: Path) -> None:
    out = tmp_path / "box.vrscene"
    assert run("convert", str(glb), str(out))[0] == 0
    scene = vrtools.load(out)
    assert scene.of_type("GeomStaticMesh") and scene.of_type("Node") and scene.of_type("BRDFVRayMtl")
    errors = [d for d in lint_file(str(out), LintConfig()).diagnostics if d.severity.value == "error"]
    assert errors == []
    proxy = tmp_path / "proxy.vrscene"
    assert run("convert", str(glb), str(proxy), "--proxy-node", "box.vrmesh")[0] == 0
    assert vrtools.load(proxy).of_type("GeomMeshFile")[0]["file"] == "box.vrmesh"


def test_batch_into_a_folder(tmp_path: Path, glb: Path) -> None:
    outdir = tmp_path / "out"
    outdir.mkdir()
    code, stdout, _ = run("convert", str(glb), str(glb.with_name("box.glb")), str(outdir), "--format", "obj")
    assert code == 0 and (outdir / "box.obj").is_file()


def test_vrscene_node_to_vrmesh_matches_the_source(tmp_path: Path) -> None:
    src = CORPUS / "vrmesh" / "t.vrscene"
    if not src.is_file():
        pytest.skip("../shared/corpus is absent")
    out = tmp_path / "tvs.vrmesh"
    assert run("convert", str(src), str(out))[0] == 0
    ours = read_vrmesh(str(out)).mesh()
    theirs = read_vrmesh(str(CORPUS / "vrmesh" / "tvs.vrmesh")).mesh()
    assert ours.triangle_count == theirs.triangle_count
    assert [c.name for c in ours.channels] == [c.name for c in theirs.channels]
    assert sorted(set(ours.material_ids.tolist())) == sorted(set(theirs.material_ids.tolist())) == [3, 4]


def test_bad_input_is_exit_2_with_no_output(tmp_path: Path) -> None:
    bad = tmp_path / "bad.glb"
    bad.write_bytes(b"glTF\x02\x00\x00\x00garbage")
    out = tmp_path / "x.vrmesh"
    code, _, err = run("convert", str(bad), str(out))
    assert code == 2 and err.startswith(str(bad)) and "Traceback" not in err
    assert not out.exists() and list(tmp_path.iterdir()) == [bad]
    code, _, err = run("convert", str(tmp_path / "missing.obj"), str(out))
    assert code == 2 and "file does not exist" in err
    code, _, err = run("convert", str(bad), str(tmp_path / "x.fbx"))
    assert code == 2 and "unknown output format '.fbx'" in err
    assert run("convert", str(bad))[0] == 2   # no output given


def test_obj_materials_become_brdfvraymtl_with_textures(tmp_path: Path) -> None:
    (tmp_path / "m.mtl").write_text("newmtl red\nKd 0.8 0.1 0.1\nnewmtl wood\nKd 1 1 1\nmap_Kd wood.png\n")
    (tmp_path / "wood.png").write_bytes(b"\x89PNG\r\n\x1a\n")
    (tmp_path / "two.obj").write_text(
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
        "usemtl red\nf 1/1 2/2 3/3\nusemtl wood\nf 1/1 3/3 4/4\n")
    out = tmp_path / "two.vrscene"
    assert run("convert", str(tmp_path / "two.obj"), str(out))[0] == 0
    scene = vrtools.load(out)
    brdfs = {p.name: p for p in scene.of_type("BRDFVRayMtl")}
    assert brdfs["red@brdf"]["diffuse"] == vrtools.Color(0.8, 0.1, 0.1)
    assert brdfs["wood@brdf"]["diffuse"] == vrtools.PluginRef("wood@tex")
    assert scene["wood@bitmap"]["file"].endswith("wood.png") and scene["wood@bitmap"]["color_space"] == 2
    assert scene.of_type("MtlMulti")[0]["ids_list"].tolist() == [0, 1]
    errors = [d for d in lint_file(str(out), LintConfig()).diagnostics if d.severity.value == "error"]
    assert errors == [], errors


def test_per_node_writes_one_proxy_per_gltf_node(tmp_path: Path) -> None:
    import trimesh
    scene = trimesh.Scene()
    scene.add_geometry(trimesh.creation.box(), node_name="boxA", geom_name="boxA",
                       transform=trimesh.transformations.translation_matrix([5, 0, 0]))
    scene.add_geometry(trimesh.creation.icosphere(1), node_name="ball", geom_name="ball")
    src = tmp_path / "two.glb"
    scene.export(src)
    out = tmp_path / "part.vrmesh"
    code, stdout, _ = run("convert", str(src), str(out), "--per-node")
    assert code == 0, stdout
    written = sorted(p.name for p in tmp_path.glob("part_*.vrmesh"))
    assert len(written) == 2 and len(stdout.strip().splitlines()) >= 2
    meshes = {p.name: read_vrmesh(str(p)).mesh() for p in tmp_path.glob("part_*.vrmesh")}
    counts = sorted(m.triangle_count for m in meshes.values())
    assert counts == [12, 80]
    box = next(m for m in meshes.values() if m.triangle_count == 12)
    np.testing.assert_allclose(box.positions.mean(axis=0), [5, 0, 0], atol=1e-5)   # node transform applied


def test_folder_inputs_include_two_part_suffixes(tmp_path) -> None:
    """A folder given as input picks .geo.gz / .bgeo.sc / .abc files, not unrelated .gz or .sc files."""
    from vrtools.cli import _mesh_inputs
    from vrtools.convert.pipeline import is_mesh_input
    names = ["a.obj", "b.bgeo.gz", "c.geo.sc", "d.abc", "notes.txt.gz", "e.sc", "f.txt"]
    for n in names:
        (tmp_path / n).write_bytes(b"")
    got = [p.rsplit("/", 1)[-1] for p in _mesh_inputs((str(tmp_path),))]
    assert got == ["a.obj", "b.bgeo.gz", "c.geo.sc", "d.abc"]
    assert is_mesh_input("X.BGEO.GZ") and not is_mesh_input("x.gz")
