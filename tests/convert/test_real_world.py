"""Real-world meshes other tools wrote (the sample meshes pymeshlab ships, VCGLIB exports among
them, and ../shared/corpus's OBJ/PLY files): every one trimesh reads with faces converts (exit 0,
repairs noted), and --strict either converts it too or refuses it with exit 2 and a message
naming the file. Skips when neither folder is there; checked by invariants, not an allow-list."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from ..conftest import CORPUS
from ..runner import run_vrtool


def _files() -> list[Path]:
    found: list[Path] = []
    spec = importlib.util.find_spec("pymeshlab")
    if spec is not None and spec.origin:
        found += sorted((Path(spec.origin).parent / "tests" / "sample_meshes").rglob("*.[op][bl][jy]"))
    if CORPUS is not None:
        found += sorted(p for p in Path(CORPUS).rglob("*") if p.suffix.lower() in (".obj", ".ply"))
    return [p for p in found if p.is_file() and p.stat().st_size < 20 << 20]


FILES = _files()


@pytest.mark.skipif(not FILES, reason="no real-world meshes here (pymeshlab's samples, ../shared/corpus)")
@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_what_trimesh_reads_with_faces_converts(tmp_path: Path, path: Path) -> None:
    trimesh = pytest.importorskip("trimesh")
    try:
        mesh = trimesh.load(path, process=False, force="mesh")
    except Exception:                                  # trimesh refuses it: nothing to compare
        pytest.skip("trimesh does not read it")
    if len(getattr(mesh, "faces", [])) == 0:
        pytest.skip("trimesh reads no faces")
    code, _, err = run_vrtool("convert", "-q", path, tmp_path / "out.vrmesh")
    assert code == 0, err
    code, _, err = run_vrtool("convert", "-q", "--strict", path, tmp_path / "strict.glb")
    assert code in (0, 2)
    if code == 2:
        assert str(path) in err and not (tmp_path / "strict.glb").exists()
