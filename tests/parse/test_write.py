"""The edit API end to end: include paths, values copied from another parameter, which documents
changed, and ``Scene.write`` as one transaction (mode, symbolic links, BOM and line endings kept)."""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

import numpy as np
import pytest

import vrtools
from vrtools import _fsutil as fsutil
from vrtools import VrsceneError
from vrtools.parse import codecs, names, parser
from vrtools.parse.writer import format_document

ROOT = '// root\n#include   "lib/part.vrscene"\nNode n {\n  geometry=m;\n  visible=1;\n}\n'
PART = ('GeomStaticMesh m {\n  vertices=ListVector(Vector(0, 0, 0), Vector(1, 0, 0), Vector(0, 1, 0));\n'
        '  faces=ListInt(0,1,2);\n}\n')


def tree(tmp_path: Path) -> Path:
    (tmp_path / "lib").mkdir()
    (tmp_path / "lib" / "part.vrscene").write_text(PART)
    (tmp_path / "s.vrscene").write_text(ROOT)
    return tmp_path / "s.vrscene"


def leftovers(*folders: Path) -> list[str]:
    """Temporaries or kept originals a write left behind."""
    return sorted(p.name for f in folders for p in f.iterdir() if p.name.startswith("."))


# ---- include paths ------------------------------------------------------------------------------

def test_set_path_re_emits_only_the_text_between_the_quotes(tmp_path: Path) -> None:
    scene = vrtools.load(tree(tmp_path))
    inc = scene.includes[0]
    assert (inc.path, inc.edited) == ("lib/part.vrscene", False)
    inc.set_path("/mnt/lib/part.vrscene")
    assert (inc.path, inc.original_path, inc.edited) == ("/mnt/lib/part.vrscene", "lib/part.vrscene", True)
    assert vrtools.dumps(scene) == ROOT.replace("lib/part.vrscene", "/mnt/lib/part.vrscene")  # spacing kept
    assert format_document(scene.root).splitlines()[1] == '#include   "/mnt/lib/part.vrscene"'
    # what the loader read is unchanged: the new path is not followed
    assert inc.loaded and inc.resolved == str(tmp_path / "lib" / "part.vrscene")
    inc.set_path("lib/part.vrscene")
    assert not inc.edited and scene.changed_documents() == []


@pytest.mark.parametrize("bad", ['a"b.vrscene', "a\nb.vrscene", "a\rb"])
def test_set_path_refuses_what_the_line_cannot_hold(tmp_path: Path, bad: str) -> None:
    scene = vrtools.load(tree(tmp_path))
    with pytest.raises(ValueError, match="cannot hold"):
        scene.includes[0].set_path(bad)
    assert scene.changed_documents() == []


def test_an_include_after_edited_and_deleted_blocks(tmp_path: Path) -> None:
    text = 'Node a {\n  visible=1;\n}\n#include "x.vrscene"\nNode b {\n  visible=1;\n}\n#include "y.vrscene"\n'
    scene = vrtools.loads(text, path=str(tmp_path / "s.vrscene"))
    scene["a"]["visible"] = 0
    scene["a"]["objectID"] = 12
    scene.remove("b")
    for inc in scene.includes:
        inc.set_path("lib/" + inc.path)
    assert vrtools.dumps(scene) == ('Node a {\n  visible=0;\n  objectID=12;\n}\n#include "lib/x.vrscene"\n'
                                    '#include "lib/y.vrscene"\n')


# ---- values copied from another parameter -------------------------------------------------------

def test_set_from_a_param_entry_copies_its_text_as_is(tmp_path: Path) -> None:
    src = vrtools.loads('Node a {\n  transform=TransformHex("000000000000803F0000000000000000000000000000803F'
                        '0000000000000000000000000000803F000000000000000000000000000000000000000000000000");\n}\n'
                        'Node b {\n  visible=1;\n}\n')
    entry = src["a"].entries("transform")[0]
    src["b"]["transform"] = entry                      # a new parameter
    out = vrtools.dumps(src)
    assert f'  visible=1;\n  transform={entry.raw};\n}}' in out
    again = vrtools.loads(out)
    np.testing.assert_array_equal(again["b"]["transform"].offset, again["a"]["transform"].offset)
    assert src["b"]["transform"] == src["a"]["transform"]


def test_a_copied_payload_is_not_decoded_to_be_copied() -> None:
    good = codecs.encode_zipc(np.arange(300, dtype="<i4").tobytes())
    bad = good[:30] + ("A" if good[30] != "A" else "B") + good[31:]   # a header that reads, a body that does not
    mesh = vrtools.loads(f'GeomStaticMesh m {{\n  faces=ListIntHex("{bad}");\n}}\n')
    other = vrtools.loads("GeomStaticMesh n {\n  faces=ListInt(0,1,2);\n}\n")
    other["n"]["faces"] = mesh["m"].entries("faces")[0]   # from another scene, undecodable: copied anyway
    assert vrtools.dumps(other) == f'GeomStaticMesh n {{\n  faces=ListIntHex("{bad}");\n}}\n'
    assert other["n"].count("faces") == 300             # from the payload header, as for a value read
    with pytest.raises(VrsceneError, match="not a valid zlib stream"):
        other["n"]["faces"]                                 # decoded (and failing) only when read


def test_a_copied_value_reads_from_its_source_text_even_after_the_source_changes() -> None:
    scene = vrtools.loads("Node a {\n  objectID=7;\n}\nNode b {\n  objectID=1;\n}\n")
    scene["b"]["objectID"] = scene["a"].entries("objectID")[0]
    scene["a"]["objectID"] = 9
    assert (scene["a"]["objectID"], scene["b"]["objectID"]) == (9, 7)
    assert vrtools.dumps(scene) == "Node a {\n  objectID=9;\n}\nNode b {\n  objectID=7;\n}\n"


def test_set_entry_rewrites_one_occurrence_where_it_is() -> None:
    text = "Node n {\n  visible=interpolate((1, 1));\n}\nNode n {\n  visible=interpolate((2, 0));\n}\n"
    scene = vrtools.loads(text)
    node = scene["n"]
    first, second = node.entries("visible")
    node.set_entry(second, vrtools.Interpolated(((2, 1),)))
    assert vrtools.dumps(scene) == text.replace("((2, 0))", "((2, 1))")
    assert node["visible"].keys == ((1, 1), (2, 1))
    node.set_entry(first, second)                      # a ParamEntry works here too
    assert vrtools.dumps(scene).count("interpolate((2, 1))") == 2
    with pytest.raises(ValueError, match="not a live parameter"):
        scene.add("Node", "other").set_entry(first, 1)


# ---- changed documents --------------------------------------------------------------------------

def test_changed_documents_lists_only_what_the_edits_change(tmp_path: Path) -> None:
    scene = vrtools.load(tree(tmp_path))
    assert scene.changed_documents() == []
    scene["n"]["visible"] = 1                          # the same text as read: no change
    assert scene.changed_documents() == []
    scene["m"]["faces"] = np.array([0, 2, 1], np.int32)
    (change,) = scene.changed_documents()
    assert change.document is scene.documents[1] and change.path == str(tmp_path / "lib" / "part.vrscene")
    assert change.old == PART and change.new == PART.replace("ListInt(0,1,2)", "ListInt(0,2,1)")
    scene.includes[0].set_path("lib/../lib/part.vrscene")
    assert [c.document for c in scene.changed_documents()] == scene.documents  # the root first


# ---- Scene.write: one transaction ----------------------------------------------------------------

def test_write_writes_every_changed_document(tmp_path: Path) -> None:
    root = tree(tmp_path)
    scene = vrtools.load(root)
    assert scene.write() == []                         # nothing changed: nothing written
    scene["m"]["faces"] = np.array([0, 2, 1], np.int32)
    scene.includes[0].set_path("lib/./part.vrscene")
    assert scene.write() == [str(root), str(tmp_path / "lib" / "part.vrscene")]
    assert root.read_text() == ROOT.replace("lib/part", "lib/./part")
    assert vrtools.load(root)["m"]["faces"].tolist() == [0, 2, 1]
    assert leftovers(tmp_path, tmp_path / "lib") == []


def test_a_failed_write_leaves_every_original_byte_identical(tmp_path: Path,
                                                               monkeypatch: pytest.MonkeyPatch) -> None:
    root = tree(tmp_path)
    lib = tmp_path / "lib"
    scene = vrtools.load(root)
    scene["n"]["visible"] = 0                           # the root changes (its folder is writable)
    scene["m"]["faces"] = np.array([0, 2, 1], np.int32)  # and the include (its folder is not)
    lib.chmod(0o555)
    if os.geteuid() == 0:                               # permissions do not bind root: refuse as the OS would
        real = fsutil.tempfile.mkstemp

        def mkstemp(*args, **kwargs):  # type: ignore[no-untyped-def]
            if os.path.samefile(kwargs.get("dir", "."), lib):
                raise PermissionError(errno.EACCES, "Permission denied")
            return real(*args, **kwargs)
        monkeypatch.setattr(fsutil.tempfile, "mkstemp", mkstemp)
    try:
        with pytest.raises(VrsceneError, match="cannot write: Permission denied") as err:
            scene.write()
    finally:
        lib.chmod(0o755)
    assert err.value.path == str(lib / "part.vrscene") and err.value.kind == "write"
    assert root.read_bytes() == ROOT.encode() and (lib / "part.vrscene").read_bytes() == PART.encode()
    assert leftovers(tmp_path, lib) == []               # the root's temporary was removed too


def test_a_failed_rename_puts_back_what_was_already_replaced(tmp_path: Path,
                                                              monkeypatch: pytest.MonkeyPatch) -> None:
    root = tree(tmp_path)
    lib = tmp_path / "lib"
    scene = vrtools.load(root)
    scene["n"]["visible"] = 0
    scene["m"]["faces"] = np.array([0, 2, 1], np.int32)
    real = os.replace
    calls: list[str] = []

    def replace(src: str, dst: str) -> None:
        calls.append(dst)
        if dst == str(lib / "part.vrscene") and src.endswith(".tmp"):
            raise OSError(errno.ENOSPC, "No space left on device")
        real(src, dst)
    monkeypatch.setattr(fsutil.os, "replace", replace)
    with pytest.raises(VrsceneError, match="No space left") as err:
        scene.write()
    monkeypatch.undo()
    assert err.value.path == str(lib / "part.vrscene")
    assert calls == [str(root), str(lib / "part.vrscene"), str(root)]   # the root was put back
    assert root.read_bytes() == ROOT.encode() and (lib / "part.vrscene").read_bytes() == PART.encode()
    assert leftovers(tmp_path, lib) == []
    assert scene.write() == [str(root), str(lib / "part.vrscene")]      # the edits are still there


def test_a_read_only_file_keeps_its_mode(tmp_path: Path) -> None:
    path = tmp_path / "s.vrscene"
    path.write_text("Node n {\n  visible=1;\n}\n")
    path.chmod(0o444)
    scene = vrtools.load(path)
    scene["n"]["visible"] = 0
    assert scene.write() == [str(path)]                 # asked to write in place: written, mode kept
    assert stat.S_IMODE(path.stat().st_mode) == 0o444
    assert path.read_text() == "Node n {\n  visible=0;\n}\n"
    other = tmp_path / "g.vrscene"
    other.write_text("Node g {\n  visible=1;\n}\n")
    other.chmod(0o640)
    scene = vrtools.load(other)
    scene["g"]["visible"] = 0
    scene.write()
    assert stat.S_IMODE(other.stat().st_mode) == 0o640


def test_a_symbolic_link_is_written_through(tmp_path: Path) -> None:
    real = tmp_path / "store" / "s.vrscene"
    real.parent.mkdir()
    real.write_text("Node n {\n  visible=1;\n}\n")
    link = tmp_path / "link.vrscene"
    link.symlink_to(real)
    scene = vrtools.load(link)
    scene["n"]["visible"] = 0
    assert scene.write() == [str(link)]
    assert link.is_symlink() and os.readlink(link) == str(real)
    assert real.read_text() == "Node n {\n  visible=0;\n}\n"
    assert leftovers(tmp_path, real.parent) == []


def test_bom_and_crlf_are_kept(tmp_path: Path) -> None:
    path = tmp_path / "s.vrscene"
    data = '\ufeff// win\r\n#include "a.vrscene"\r\nNode n {\r\n  visible=1;\r\n}\r\n'.encode()
    path.write_bytes(data)
    scene = vrtools.load(path, follow_includes=False)
    scene["n"]["visible"] = 0
    scene["n"]["objectID"] = 3
    scene.add("Node", "m", {"visible": 1})
    scene.includes[0].set_path("b.vrscene")
    scene.write()
    out = path.read_bytes()
    assert out.startswith(b"\xef\xbb\xbf// win\r\n#include \"b.vrscene\"\r\n")
    assert out.count(b"\n") == out.count(b"\r\n") and b"objectID=3;\r\n" in out and b"Node m {\r\n" in out
    assert vrtools.load(path, follow_includes=False)["m"]["visible"] == 1


def test_targets_and_in_place(tmp_path: Path) -> None:
    root = tree(tmp_path)
    scene = vrtools.load(root)
    copy = tmp_path / "copy.vrscene"
    assert scene.write({scene.root: copy}, in_place=False) == [str(copy)]   # unchanged, but asked for
    assert copy.read_text() == ROOT
    scene["m"]["faces"] = np.array([0, 2, 1], np.int32)
    with pytest.raises(ValueError, match="in place"):
        scene.write({scene.root: copy}, in_place=False)
    text = vrtools.loads("Node n {\n  visible=1;\n}\n")
    text["n"]["visible"] = 0
    with pytest.raises(ValueError, match="read from text"):
        text.write()
    assert text.write({text.root: tmp_path / "t.vrscene"}) == [str(tmp_path / "t.vrscene")]
    with pytest.raises(ValueError, match="not part of this scene"):
        scene.write({text.root: copy})
    with pytest.raises(ValueError, match="same file"):
        scene.write({scene.root: tmp_path / "lib" / "part.vrscene"})


def test_dump_writes_the_root_and_edited_includes_together(tmp_path: Path) -> None:
    root = tree(tmp_path)
    scene = vrtools.load(root)
    scene["m"]["faces"] = np.array([0, 2, 1], np.int32)
    with pytest.raises(ValueError, match="unsaved edits"):
        vrtools.dump(scene, tmp_path / "out.vrscene")
    vrtools.dump(scene, tmp_path / "out.vrscene", write_includes=True)
    assert (tmp_path / "out.vrscene").read_text() == ROOT
    assert vrtools.load(root)["m"]["faces"].tolist() == [0, 2, 1]


def test_atomic_file_writes_through_a_link_and_keeps_the_mode(tmp_path: Path) -> None:
    real = tmp_path / "real.bin"
    real.write_bytes(b"old")
    real.chmod(0o604)
    link = tmp_path / "link.bin"
    link.symlink_to(real)
    fsutil.atomic_write_bytes(link, b"new")
    assert link.is_symlink() and real.read_bytes() == b"new"
    assert stat.S_IMODE(real.stat().st_mode) == 0o604


# ---- the shared name patterns -------------------------------------------------------------------

def test_the_name_pattern_is_the_readers() -> None:
    assert names.NAME_PATTERN == parser.NAME_PATTERN


@pytest.mark.parametrize("name, ok", [("a@b|c:d.e-f", True), ("1abc", True), ("12", False), ("-1.5e3", False),
                                      ("a::b", False), ("has space", False), ("", False)])
def test_a_name_the_writer_accepts_reads_back_as_a_reference(name: str, ok: bool) -> None:
    if not ok:
        with pytest.raises(ValueError):
            names.check_reference_name(name)
        return
    assert names.check_reference_name(name) == name
    scene = vrtools.loads("Node n {\n  geometry=x;\n}\n")
    scene["n"]["geometry"] = vrtools.PluginRef(name)
    assert vrtools.loads(vrtools.dumps(scene))["n"]["geometry"] == vrtools.PluginRef(name)
