"""``vrtool convert``'s options: help on every one, --info as text and JSON, --up's default, the
preview types, velocities from a named attribute, smoothing."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from vrtools.cli import convert as convert_command
from vrtools.convert.pipeline import ConvertOptions, convert
from vrtools.vray.vrmesh import read_vrmesh

from ..runner import run_vrtool

OBJ = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl red\nf 1/1 2/2 3/3 4/4\n"


def test_every_option_has_help_text() -> None:
    missing = [p.name for p in convert_command.params if getattr(p, "param_type_name", "") == "option"
               and not (p.help or "").strip()]
    assert missing == []
    names = {o for p in convert_command.params for o in getattr(p, "opts", [])}
    for opt in ("-q", "--quiet", "-j", "--jobs", "--output-format", "--json", "--strict", "--smooth-normals",
                "--smooth-angle", "--merge-voxels", "--velocity"):
        assert opt in names


def test_info_is_readable_text_and_json(tmp_path: Path) -> None:
    src = tmp_path / "q.obj"
    src.write_text(OBJ)
    code, out, _ = run_vrtool("convert", "--info", src)
    assert code == 0
    assert out.splitlines()[0] == f"{src}: obj, 1 frame(s), 1 mesh(es)"
    assert "1 polygons (2 triangles), 4 vertices" in out and "materials: red" in out
    assert "bbox: (0, 0, 0) to (1, 1, 0)" in out
    assert "array(" not in out and "[" not in out
    code, out, _ = run_vrtool("convert", "--info", src, "--output-format", "json")
    data = json.loads(out)
    assert data[0]["meshes"][0]["triangles"] == 2 and data[0]["meshes"][0]["materials"] == ["red"]
    assert json.loads(run_vrtool("convert", "--info", src, "--json")[1]) == data
    vrmesh = tmp_path / "q.vrmesh"
    assert run_vrtool("convert", src, vrmesh)[0] == 0
    code, out, _ = run_vrtool("convert", "--info", vrmesh)
    assert code == 0 and "frame 0: 2 triangles, 4 vertices" in out and "materials: 0 red" in out
    assert json.loads(run_vrtool("convert", "--info", vrmesh, "--json")[1])[0]["faces"] == 2


def test_up_default_keeps_the_axes_and_says_so(tmp_path: Path) -> None:
    from vrtools.convert.writers import write_glb
    from vrtools.vray.mesh import TriMesh
    tri = TriMesh(np.array([[0, 0, 0], [1, 0, 0], [0, 2, 0]], np.float32), np.array([[0, 1, 2]], np.int32))
    src = tmp_path / "y.glb"
    write_glb(str(src), tri)
    code, out, _ = run_vrtool("convert", src, tmp_path / "y.vrmesh")
    assert code == 0 and "the file is +Y up and is kept as it is" in out
    assert read_vrmesh(tmp_path / "y.vrmesh").mesh(0).positions[:, 1].max() == pytest.approx(2)
    code, out, _ = run_vrtool("convert", src, tmp_path / "z.vrmesh", "--up", "z")
    assert code == 0 and "up axis: rotated to +Z" in out
    assert read_vrmesh(tmp_path / "z.vrmesh").mesh(0).positions[:, 2].max() == pytest.approx(2)
    code, help_text, _ = run_vrtool("convert", "--help")
    assert "without --up the axes stay as the file has them" in " ".join(help_text.split())


@pytest.mark.parametrize("kind", ["clustering", "face_sampling"])
def test_preview_types(tmp_path: Path, kind: str) -> None:
    n = 40
    lines = [f"v {i} {j} {np.sin(i / 5) * np.cos(j / 5):.5f}" for j in range(n) for i in range(n)]
    lines += [f"f {j * n + i + 1} {j * n + i + 2} {(j + 1) * n + i + 2} {(j + 1) * n + i + 1}"
              for j in range(n - 1) for i in range(n - 1)]
    src = tmp_path / "g.obj"
    src.write_text("\n".join(lines) + "\n")
    out = tmp_path / "g.vrmesh"
    convert([str(src)], str(out), ConvertOptions(preview_faces=300, preview_type=kind))
    faces = read_vrmesh(out).summary()["preview_faces"]
    assert 0 < faces <= 300


def test_velocity_from_a_named_ply_attribute(tmp_path: Path) -> None:
    head = ("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
            "property float velx\nproperty float vely\nproperty float velz\nelement face 1\n"
            "property list uchar int vertex_indices\nend_header\n")
    src = tmp_path / "v.ply"
    src.write_text(head + "0 0 0 24 0 0\n1 0 0 24 0 0\n0 1 0 0 48 0\n3 0 1 2\n")
    out = tmp_path / "v.vrmesh"
    code, text, err = run_vrtool("convert", src, out, "--velocity", "vel")
    assert code == 0, err
    np.testing.assert_allclose(read_vrmesh(out).mesh(0).velocities, [[1, 0, 0], [1, 0, 0], [0, 2, 0]])
    code, text, _ = run_vrtool("convert", src, tmp_path / "w.vrmesh", "--velocity", "nope")
    assert code == 0 and "--velocity nope: no vertex properties" in text


def test_smooth_normals_flag(tmp_path: Path) -> None:
    src = tmp_path / "s.obj"
    src.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0.1\nv 0 1 0\nf 1 2 3\nf 1 3 4\n")
    code, out, _ = run_vrtool("convert", src, tmp_path / "s.vrmesh", "--smooth-normals")
    assert code == 0 and "normals: smoothed at 30 degrees" in out
    assert read_vrmesh(tmp_path / "s.vrmesh").mesh(0).normals is not None


def test_folder_output_is_created_and_quiet_prints_nothing(tmp_path: Path) -> None:
    (tmp_path / "in").mkdir()
    for name in ("a", "b"):
        (tmp_path / "in" / f"{name}.obj").write_text(OBJ)
    code, out, err = run_vrtool("convert", tmp_path / "in", tmp_path / "new" / "deeper", "-j", "2", "-q")
    assert code == 0 and out == "" and err == ""
    assert sorted(p.name for p in (tmp_path / "new" / "deeper").iterdir()) == ["a.vrmesh", "b.vrmesh"]
