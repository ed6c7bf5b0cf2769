"""The OBJ reader parses the file in pieces of whole logical lines: the result (arrays, names,
notes, line numbers, error messages) must not depend on where the pieces end. Every file here is
read with pieces of 1 byte (each logical line alone), a few odd sizes and one piece."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vrtools.convert.codes import Notes
from vrtools.vray.mesh import MeshError
from vrtools.convert.readers.obj import ObjFile, load_obj

from .test_obj import SQUARE

SIZES = (1, 7, 23, 64, 200)
WHOLE = 1 << 30


def rich_text() -> str:
    """Every statement the reader knows, with continuations, comments, n-gons, negative indices
    and partial UVs/normals/colours spread over 40 repeats (so pieces end everywhere)."""
    rows = ["# header comment", "mtllib missing.mtl", "o first", "g a b"]
    for k in range(40):
        x = float(k)
        rows += [f"v {x} 0 0 1 0.5 0.25" if k % 3 == 0 else f"v {x} 0 0",
                 f"v {x} 1 0   # trailing comment", f"v {x} 1 \\", "   1", f"v {x} 0 1",
                 f"vt {k / 40}", f"vt {k / 40} 0.5", "vn 0 0 1", "vn 0 1 0 \\", ""]
        if k % 5 == 2:
            rows.append(f"usemtl m{k % 3}")
        if k % 4 == 1:
            rows.append("s off" if k % 8 == 1 else f"s {k}")
        if k % 7 == 3:
            rows += [f"o part{k % 2}", "g", "l 1 2", "frobnicate 7"]
        rows += ["f -4 -3 -2 -1",                               # quad, relative
                 "f -4/-2 -3/-1 -2/-2",                         # v/vt, relative
                 "f -4//-1 -3//-2 \\", "  -2//-1 -1//-2",       # v//vn over two lines
                 f"f {4 * k + 1}/{2 * k + 1}/{2 * k + 1} {4 * k + 2}/{2 * k + 2}/{2 * k + 2} "
                 f"{4 * k + 3}/{2 * k + 1}/{2 * k + 2}",        # v/vt/vn, absolute
                 "f -4 -3/-1 -2//-1 -1/-2/-2",                  # mixed forms: partial UVs/normals
                 "  f 1 2 3 4 -1 # a pentagon with an indented f"]
    rows.append("f 1 2 3 \\")                                   # a continuation on the last line
    return "\n".join(rows) + "\n"


def assert_same(a: ObjFile, b: ObjFile) -> None:
    ma, mb = a.mesh, b.mesh
    for attr in ("positions", "face_sizes", "corners", "normals", "normal_corners", "material_ids",
                 "smoothing_groups"):
        x, y = getattr(ma, attr), getattr(mb, attr)
        assert (x is None) == (y is None), attr
        if x is not None:
            assert x.dtype == y.dtype and np.array_equal(x, y), attr
    assert [(c.name, c.kind) for c in ma.channels] == [(c.name, c.kind) for c in mb.channels]
    for ca, cb in zip(ma.channels, mb.channels):
        assert np.array_equal(ca.values, cb.values) and np.array_equal(ca.corners, cb.corners)
    assert (ma.material_names, ma.name) == (mb.material_names, mb.name)
    assert (a.object_names, a.group_names, a.mtllibs, a.notes) == (b.object_names, b.group_names, b.mtllibs,
                                                                  b.notes)
    for attr in ("object_ids", "group_ids", "face_lines"):
        assert np.array_equal(getattr(a, attr), getattr(b, attr)), attr


@pytest.mark.parametrize("newline", ["\n", "\r\n", "\r"])
def test_pieces_do_not_change_the_result(tmp_path: Path, newline: str) -> None:
    path = tmp_path / "rich.obj"
    path.write_bytes(("\ufeff" + rich_text()).replace("\n", newline).encode())
    whole = load_obj(path, chunk_bytes=WHOLE)
    m = whole.mesh
    # the file is what it means to be: every feature present
    assert m.face_count == 6 * 40 + 1 and set(m.face_sizes.tolist()) == {3, 4, 5}
    assert m.channels[0].name == "uv" and m.channels[1].name == "color" and m.normals is not None
    assert m.material_names == ["default", "m2", "m1", "m0"] and m.smoothing_groups.max() == 37
    assert whole.object_names == ["first", "part1", "part0"] and whole.group_names == ["a b", "default"]
    notes = [d.message for d in whole.notes]
    assert any("no texture coordinate" in n for n in notes)
    assert any("no normal" in n for n in notes)
    assert any("no colour" in n for n in notes)
    assert any("frobnicate" in n for n in notes) and any("missing.mtl" in n for n in notes)
    # relative indices resolved against the elements before the line: face 0 is vertices 0..3
    assert m.corners[:4].tolist() == [0, 1, 2, 3] and m.corners[-3:].tolist() == [0, 1, 2]
    assert whole.face_lines[:3].tolist() == [15, 16, 17]
    for size in SIZES:
        assert_same(load_obj(path, chunk_bytes=size), whole)


def test_progress_reports_bytes_up_to_the_file_size(tmp_path: Path) -> None:
    path = tmp_path / "rich.obj"
    path.write_text(rich_text())
    seen: list[tuple[int, int]] = []
    load_obj(path, chunk_bytes=500, progress=lambda done, total: seen.append((done, total)))
    size = path.stat().st_size
    assert len(seen) > 5 and all(t == size for _, t in seen)
    done = [d for d, _ in seen]
    assert done == sorted(done) and done[-1] == size


BIG = "".join(f"v {k} 0 0\nv {k} 1 0\nv {k} 1 1\nf -3 -2 -1\n" for k in range(30))  # 120 lines


@pytest.mark.parametrize("text, line, words", [
    (BIG + "f 1 2 500\n", 121, ["vertex 500", "the file has 90 vertices"]),
    (BIG + "f 1 2 \\\n  500 # far\n", 121, ["'f 1 2     500'", "vertex 500"]),
    (BIG + "f 0 1 2\n", 121, ["start at 1"]),
    (BIG + "f -91 1 2\n", 121, ["vertex -91", "only 90 vertices"]),
    (BIG + "vt 0 0\nf 1/1 2/2 3/1\n", 122, ["texture coordinate 2", "the file has 1"]),
    (BIG + "f 1/1 2/1 3/1\n", 121, ["texture coordinate 1", "has 0"]),
    (BIG + "vn 0 0 1\nf 1//1 2//1 3//-2\n", 122, ["normal -2", "only 1 normal"]),
    (BIG + "v 1 x 0\n", 121, ["malformed vertex", "'v 1 x 0'"]),
    (BIG + "f 1 2 3.5\n", 121, ["malformed face"]),
    (BIG + "v 0 \\\n 0\\\n\n", 121, ["2 numbers"]),
    (BIG + "\n\nf 1 2\n", 123, ["2 corners"]),
    (BIG + "s on\n", 121, ["smoothing"]),
    (BIG + "f 1 /2 3\n", 121, ["'/' must follow"]),
    (BIG.replace("\n", "\r") + "f 1 2 91\r", 121, ["vertex 91", "90 vertices"]),
    ("f 1 2 3\n" + BIG, 1, ["vertex 1", "the file has 90"][:1]),    # forward references are fine ...
])
def test_errors_in_a_later_piece_name_the_file_line(tmp_path: Path, text: str, line: int,
                                                    words: list[str]) -> None:
    path = tmp_path / "m.obj"
    path.write_bytes(text.encode())
    if line == 1:                                 # ... so this one is not an error
        assert load_obj(path, chunk_bytes=16).mesh.corners[:3].tolist() == [0, 1, 2]
        return
    with pytest.raises(MeshError) as whole:
        load_obj(path, chunk_bytes=WHOLE, notes=Notes(strict=True))   # repairs are errors here
    err = whole.value
    assert err.line == line and str(err).startswith(f"{path}:{line}: "), str(err)
    for w in words:
        assert w in err.message, str(err)
    for size in (1, 16, 100, 500):
        with pytest.raises(MeshError) as piece:
            load_obj(path, chunk_bytes=size, notes=Notes(strict=True))
        assert str(piece.value) == str(err)


def test_one_piece_with_the_module_default(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from vrtools.convert.readers import obj
    path = tmp_path / "m.obj"
    path.write_text(SQUARE + "f 1 2 3\nf 1 3 4\n")
    calls: list[int] = []
    monkeypatch.setattr(obj, "CHUNK_BYTES", 20)     # the default is read at call time
    load_obj(path, progress=lambda done, total: calls.append(done))
    assert len(calls) > 1 and calls[-1] == path.stat().st_size
