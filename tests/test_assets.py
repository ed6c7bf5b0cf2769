"""vrtools.assets: listing the files a scene references, and remapping their path prefixes."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from vrtools import VrsceneError, assets, dumps
from vrtools.assets import list_assets, load_scene, missing, parse_mapping, remap, remap_path, write_remapped
from vrtools.vray import files as vray_files

WIN = "Z:\\proj"


@pytest.fixture(autouse=True)
def _linux_worker(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("VRAY_ASSETS_PATH", raising=False)
    monkeypatch.setattr(vray_files, "on_windows", lambda: False)


ROOT = """\
// exported on a Windows workstation
#include "sub/part.vrscene"
#include "gone.vrscene"
BitmapBuffer wood {
  file="tex/wood.png";
  color_space=2;
}
BitmapBuffer oak {
  file='Z:\\proj\\tex\\oak.png'; // single quotes, Windows path
}
BitmapBuffer skin {
  file="tex/skin.<UDIM>.exr";
}
GeomMeshFile proxy {
  file="Z:/proj/geo/tree.vrmesh";
  anim_speed=1;
}
#include "z:\\PROJ\\lib\\lights.vrscene"
LightIES ies {
  ies_file="profiles/missing.ies";
  intensity=30;
}
BitmapBuffer off {
  file="Z:\\proj\\tex\\unused.png";
  load_file=0;
}
Node keep {
  user_attributes="Z:\\proj\\not_a_file.png";
}
"""

PART = """\
LightIES near {
  ies_file="near.ies";
}
BitmapBuffer far {
  file="Z:\\project\\far.png";
}
"""


@pytest.fixture
def shot(tmp_path: Path) -> Path:
    """A scene folder as the Windows workstation wrote it, plus the Linux-side copy of Z:\\proj."""
    scene = tmp_path / "shot"
    for name in ("tex/wood.png", "tex/skin.1001.exr", "tex/skin.1002.exr", "sub/near.ies"):
        (scene / name).parent.mkdir(parents=True, exist_ok=True)
        (scene / name).write_text("")
    (scene / "sub" / "part.vrscene").write_text(PART)
    (scene / "s.vrscene").write_text(ROOT)
    proj = tmp_path / "mnt" / "proj"
    for name in ("tex/oak.png", "geo/tree.vrmesh"):
        (proj / name).parent.mkdir(parents=True, exist_ok=True)
        (proj / name).write_text("")
    (proj / "lib").mkdir()
    (proj / "lib" / "lights.vrscene").write_text('LightIES lib {\n  ies_file="lib.ies";\n}\n')
    (proj / "lib" / "lib.ies").write_text("")
    return scene


def rows(refs: list[assets.AssetRef]) -> list[tuple]:
    return [(r.kind, r.path, r.exists, r.location.rsplit(os.sep, 1)[-1], r.pattern, r.windows_path) for r in refs]


# ---- list ---------------------------------------------------------------------------------------

def test_list_gives_every_reference_its_place_and_whether_it_exists(shot: Path) -> None:
    refs = list_assets(load_scene(shot / "s.vrscene"))
    assert rows(refs) == [
        ("#include", "sub/part.vrscene", True, "s.vrscene:2:11", False, False),
        ("#include", "gone.vrscene", False, "s.vrscene:3:11", False, False),
        ("BitmapBuffer.file", "tex/wood.png", True, "s.vrscene:5:8", False, False),
        ("BitmapBuffer.file", "Z:\\proj\\tex\\oak.png", False, "s.vrscene:9:8", False, True),
        ("BitmapBuffer.file", "tex/skin.<UDIM>.exr", True, "s.vrscene:12:8", True, False),
        ("GeomMeshFile.file", "Z:/proj/geo/tree.vrmesh", False, "s.vrscene:15:8", False, True),
        ("#include", "z:\\PROJ\\lib\\lights.vrscene", False, "s.vrscene:18:11", False, True),
        ("LightIES.ies_file", "profiles/missing.ies", False, "s.vrscene:20:12", False, False),
        ("LightIES.ies_file", "near.ies", True, "part.vrscene:2:12", False, False),      # beside part
        ("BitmapBuffer.file", "Z:\\project\\far.png", False, "part.vrscene:5:8", False, True),
    ]  # BitmapBuffer 'off' (load_file=0) and Node.user_attributes are not files V-Ray reads
    by_path = {r.path: r for r in refs}
    assert by_path["tex/wood.png"].resolved == str(shot / "tex" / "wood.png")
    assert by_path["sub/part.vrscene"].resolved == str(shot / "sub" / "part.vrscene")
    assert by_path["near.ies"].resolved == str(shot / "sub" / "near.ies")
    udim = by_path["tex/skin.<UDIM>.exr"]
    assert udim.matches == [str(shot / "tex" / "skin.1001.exr"), str(shot / "tex" / "skin.1002.exr")]
    gone = by_path["profiles/missing.ies"]
    assert (gone.resolved, gone.reason, gone.looked) == (None, "missing", [str(shot / "profiles" / "missing.ies")])
    assert by_path["gone.vrscene"].reason == "missing"
    assert by_path["tex/wood.png"].plugin == "wood" and by_path["gone.vrscene"].plugin == "#include"
    assert by_path["gone.vrscene"].param is None and by_path["near.ies"].param == "ies_file"
    assert [r.path for r in missing(refs)] == ["gone.vrscene", "Z:\\proj\\tex\\oak.png", "Z:/proj/geo/tree.vrmesh",
                                               "z:\\PROJ\\lib\\lights.vrscene", "profiles/missing.ies",
                                               "Z:\\project\\far.png"]
    d = by_path["tex/wood.png"].to_dict()
    assert d["kind"] == "BitmapBuffer.file" and d["exists"] is True and d["location"].endswith("s.vrscene:5:8")


def test_list_finds_files_in_vray_assets_path_and_skips_unset_variables(tmp_path: Path,
                                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    lib = tmp_path / "lib"
    lib.mkdir()
    (lib / "stone.png").write_text("")
    monkeypatch.setenv("VRAY_ASSETS_PATH", str(lib))
    monkeypatch.delenv("VRT_UNSET", raising=False)
    (tmp_path / "s.vrscene").write_text('BitmapBuffer a {\n  file="maps/stone.png";\n}\n'
                                        'BitmapBuffer b {\n  file="${VRT_UNSET}/x.png";\n}\n')
    a, b = list_assets(load_scene(tmp_path / "s.vrscene"))
    assert (a.exists, a.resolved) == (True, None)   # found through VRAY_ASSETS_PATH
    assert (b.exists, b.reason) == (False, "unset variable")


def test_a_syntax_error_still_raises(tmp_path: Path) -> None:
    (tmp_path / "bad.vrscene").write_text("BitmapBuffer a {\n  file=;\n}\n")
    with pytest.raises(VrsceneError):
        load_scene(tmp_path / "bad.vrscene")


# ---- path mapping -------------------------------------------------------------------------------

@pytest.mark.parametrize("path, mappings, expected", [
    ("Z:\\proj\\tex\\a.png", [(WIN, "/mnt/proj")], "/mnt/proj/tex/a.png"),
    ("z:/PROJ/tex/a.png", [(WIN, "/mnt/proj")], "/mnt/proj/tex/a.png"),             # drive: any case, any slash
    ("Z:\\proj", [(WIN, "/mnt/proj")], "/mnt/proj"),
    ("Z:\\project\\a.png", [(WIN, "/mnt/proj")], None),                              # whole components only
    ("Z:\\proj\\tex\\a.png", [("Z:\\proj\\", "/mnt/proj/")], "/mnt/proj/tex/a.png"),  # trailing separators
    ("Z:\\proj\\tex\\a.png", [(WIN, "/mnt/proj"), ("Z:\\proj\\tex", "/fast/tex")], "/fast/tex/a.png"),  # longest
    ("\\\\Server\\Share\\a\\b.png", [("\\\\server\\share", "/mnt/share")], "/mnt/share/a/b.png"),  # UNC
    ("/mnt/proj/tex/a.png", [("/mnt/proj", WIN)], "Z:\\proj\\tex\\a.png"),
    ("/mnt/proj/tex/a.png", [("/mnt/proj", "\\\\nas\\proj")], "\\\\nas\\proj\\tex\\a.png"),
    ("/mnt/Proj/tex/a.png", [("/mnt/proj", WIN)], None),                             # POSIX: case matters
    ("/mnt/proj/tex/a.png", [("/", "/data/")], "/data/mnt/proj/tex/a.png"),
    ("tex/a.png", [("tex", "textures")], "textures/a.png"),
    ("${PROJ}/a.png", [("${PROJ}", "/mnt/proj")], "/mnt/proj/a.png"),
])
def test_remap_path(path: str, mappings: list[tuple[str, str]], expected: str | None) -> None:
    assert remap_path(path, mappings) == expected


@pytest.mark.parametrize("spec, message", [
    ("Z:\\proj", "expected FROM=TO"), ("=/mnt/proj", "FROM is empty"), ("Z:\\proj=", "TO is empty"),
    ('Z:\\proj=/mnt/"x"', "cannot hold"),
])
def test_bad_mappings_are_value_errors(spec: str, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        parse_mapping(spec)


def test_mappings_split_at_the_first_equals_and_conflicts_are_refused() -> None:
    assert parse_mapping("Z:\\proj=/mnt/a=b") == ("Z:\\proj", "/mnt/a=b")
    with pytest.raises(ValueError, match="both rewrite"):
        remap_path("x", [("Z:\\proj", "/a"), ("z:/PROJ/", "/b")])


# ---- remap --------------------------------------------------------------------------------------

def unchanged_elsewhere(old: str, new: str, lines: set[int]) -> None:
    """Every line but the changed ones is byte-identical (line endings included)."""
    a, b = old.splitlines(True), new.splitlines(True)
    assert len(a) == len(b)
    assert [x for i, x in enumerate(a, 1) if i not in lines] == [x for i, x in enumerate(b, 1) if i not in lines]
    assert all(a[i - 1] != b[i - 1] for i in lines)


def line_of(location: str) -> int:
    return int(location.rsplit(":", 2)[1])


def test_remap_windows_to_posix_rewrites_exactly_those_strings(shot: Path) -> None:
    proj = shot.parent / "mnt" / "proj"
    scene = load_scene(shot / "s.vrscene")
    changes = remap(scene, [parse_mapping(f"{WIN}={proj}")])
    assert [(c.kind, c.old, c.new, c.location.rsplit(os.sep, 1)[-1]) for c in changes] == [
        ("BitmapBuffer.file", "Z:\\proj\\tex\\oak.png", f"{proj}/tex/oak.png", "s.vrscene:9:8"),
        ("GeomMeshFile.file", "Z:/proj/geo/tree.vrmesh", f"{proj}/geo/tree.vrmesh", "s.vrscene:15:8"),
        ("#include", "z:\\PROJ\\lib\\lights.vrscene", f"{proj}/lib/lights.vrscene", "s.vrscene:18:11"),
        ("BitmapBuffer.file", "Z:\\proj\\tex\\unused.png", f"{proj}/tex/unused.png", "s.vrscene:24:8"),
    ]  # Z:\project\far.png is another folder; Node.user_attributes is not a file parameter
    assert str(changes[0]) == f"{changes[0].location}: BitmapBuffer.file: 'Z:\\proj\\tex\\oak.png' -> '{proj}/tex/oak.png'"
    texts = assets.remapped_documents(scene, changes)
    assert list(texts) == [str(shot / "s.vrscene")]
    old, new = texts[str(shot / "s.vrscene")]
    assert old == ROOT
    unchanged_elsewhere(old, new, {9, 15, 18, 24})
    lines = new.splitlines()
    assert lines[8] == f"  file='{proj}/tex/oak.png'; // single quotes, Windows path"   # quote style kept
    assert lines[14] == f'  file="{proj}/geo/tree.vrmesh";'
    assert lines[17] == f'#include "{proj}/lib/lights.vrscene"'   # only the path, after edited blocks
    assert dumps(scene) == new   # the #include's new path is an edit of the scene, like the parameters

    # every edit shows in the scene right away
    after = {r.path: r for r in list_assets(scene)}
    assert after[f"{proj}/tex/oak.png"].exists and after[f"{proj}/geo/tree.vrmesh"].exists
    assert after[f"{proj}/lib/lights.vrscene"].exists

    out = shot / "linux.vrscene"
    assert write_remapped(scene, changes, out) == [str(out)]
    assert out.read_text() == new and (shot / "s.vrscene").read_text() == ROOT
    reread = list_assets(load_scene(out))
    assert [r.path for r in missing(reread)] == ["gone.vrscene", "profiles/missing.ies", "Z:\\project\\far.png"]
    lib = next(r for r in reread if r.path == "lib.ies")     # the remapped include was read
    assert lib.exists and lib.resolved == str(proj / "lib" / "lib.ies")


def test_remap_posix_to_windows(tmp_path: Path) -> None:
    text = ('BitmapBuffer a {\n  file="/mnt/proj/tex/a.png";\n}\n'
            "LightIES l {\n  ies_file='/mnt/proj/ies/spot.ies';\n}\n"
            '#include "/mnt/proj/lib/l.vrscene"\n'
            'GeomMeshFile g {\n  file="/mnt/other/g.vrmesh";\n}\n')
    path = tmp_path / "s.vrscene"
    path.write_text(text)
    scene = load_scene(path)
    changes = remap(scene, [("/mnt/proj", WIN)])
    assert [(c.new, line_of(c.location)) for c in changes] == [
        ("Z:\\proj\\tex\\a.png", 2), ("Z:\\proj\\ies\\spot.ies", 5), ("Z:\\proj\\lib\\l.vrscene", 7)]
    write_remapped(scene, changes, in_place=True)
    new = path.read_text()
    unchanged_elsewhere(text, new, {2, 5, 7})
    assert [new.splitlines()[i] for i in (1, 4, 6)] == ['  file="Z:\\proj\\tex\\a.png";', "  ies_file='Z:\\proj\\ies\\spot.ies';",
                                       '#include "Z:\\proj\\lib\\l.vrscene"']
    back = load_scene(path)
    assert [r.path for r in list_assets(back)][:3] == ["Z:\\proj\\tex\\a.png", "Z:\\proj\\ies\\spot.ies",
                                                       "Z:\\proj\\lib\\l.vrscene"]
    # and back again: the round trip gives the original text
    changes = remap(back, [(WIN, "/mnt/proj")])
    write_remapped(back, changes, in_place=True)
    assert path.read_text() == text


def test_in_place_rewrites_included_files_and_is_atomic(shot: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    proj = shot.parent / "mnt" / "proj"
    mapping = [(WIN, str(proj)), ("Z:\\project", str(proj))]
    scene = load_scene(shot / "s.vrscene")
    changes = remap(scene, mapping)
    # -o would leave part.vrscene's Windows path behind: refused
    with pytest.raises(ValueError, match="included files would change too"):
        write_remapped(scene, changes, shot / "out.vrscene")
    assert not (shot / "out.vrscene").exists()

    def no_rename(src: str, dst: str) -> None:
        raise OSError("disk full")
    import vrtools._fsutil as fsutil
    monkeypatch.setattr(fsutil.os, "replace", no_rename)
    with pytest.raises(VrsceneError, match="disk full") as err:
        write_remapped(scene, changes, in_place=True)
    assert err.value.path == str(shot / "s.vrscene") and err.value.kind == "write"
    assert (shot / "s.vrscene").read_text() == ROOT                  # untouched
    assert sorted(p.name for p in shot.iterdir() if p.name.endswith(".tmp")) == []   # no temp left behind
    monkeypatch.undo()
    monkeypatch.setattr(vray_files, "on_windows", lambda: False)

    written = write_remapped(scene, changes, in_place=True)
    assert written == [str(shot / "s.vrscene"), str(shot / "sub" / "part.vrscene")]
    part = (shot / "sub" / "part.vrscene").read_text()
    unchanged_elsewhere(PART, part, {5})
    assert part.splitlines()[4] == f'  file="{proj}/far.png";'


def test_check_reports_what_is_still_missing_after_remapping(shot: Path) -> None:
    proj = shot.parent / "mnt" / "proj"
    scene = load_scene(shot / "s.vrscene")
    changes = remap(scene, [(WIN, str(proj))])
    still = missing(list_assets(scene, changes))
    assert [(r.kind, r.path) for r in still] == [
        ("#include", "gone.vrscene"), ("LightIES.ies_file", "profiles/missing.ies"),
        ("BitmapBuffer.file", "Z:\\project\\far.png")]
    assert str(still[1]) == (f"{shot / 's.vrscene'}:20:12: LightIES.ies_file 'profiles/missing.ies': missing: "
                             f"looked for '{shot / 'profiles' / 'missing.ies'}'")


def test_nothing_to_remap_writes_the_file_unchanged(shot: Path) -> None:
    scene = load_scene(shot / "s.vrscene")
    assert remap(scene, [("/nowhere", "/else")]) == []
    write_remapped(scene, [], shot / "copy.vrscene")
    assert (shot / "copy.vrscene").read_text() == ROOT
    with pytest.raises(ValueError, match="either"):
        write_remapped(scene, [], shot / "copy.vrscene", in_place=True)


def test_repeated_blocks_and_keyframes_are_remapped_where_they_are(tmp_path: Path) -> None:
    text = ('BitmapBuffer seq {\n  file=interpolate((1, "Z:\\proj\\a.png"), (2, "Z:\\proj\\b.png"));\n}\n'
            'Node n {\n  visible=1;\n}\n'
            'BitmapBuffer seq {\n  file=interpolate((3, "Z:/proj/c.png"));\n}\n')
    path = tmp_path / "s.vrscene"
    path.write_text(text)
    scene = load_scene(path)
    changes = remap(scene, [(WIN, "/mnt/proj")])
    assert [(c.new, line_of(c.location)) for c in changes] == [
        ("/mnt/proj/a.png", 2), ("/mnt/proj/b.png", 2), ("/mnt/proj/c.png", 8)]
    write_remapped(scene, changes, in_place=True)
    new = path.read_text()
    unchanged_elsewhere(text, new, {2, 8})   # both blocks kept, each rewritten where it is
    assert new.splitlines()[7] == '  file=interpolate((3, "/mnt/proj/c.png"));'


def test_crlf_files_keep_their_line_endings(tmp_path: Path) -> None:
    data = (b'#include "Z:\\proj\\a.vrscene"\r\nBitmapBuffer b {\r\n  file = "Z:\\proj\\b.png";\r\n}\r\n'
            b'#include "Z:\\proj\\c.vrscene"\r\n')
    path = tmp_path / "s.vrscene"
    path.write_bytes(data)
    scene = load_scene(path)
    write_remapped(scene, remap(scene, [(WIN, "/mnt/proj")]), in_place=True)
    assert path.read_bytes() == (b'#include "/mnt/proj/a.vrscene"\r\nBitmapBuffer b {\r\n  file="/mnt/proj/b.png";\r\n'
                                 b'}\r\n#include "/mnt/proj/c.vrscene"\r\n')


def test_an_include_after_a_deleted_plugin_is_remapped(tmp_path: Path) -> None:
    path = tmp_path / "s.vrscene"
    path.write_text('BitmapBuffer b {\n  file="x.png";\n}\n#include "Z:\\proj\\a.vrscene"\n')
    scene = load_scene(path)
    scene.remove("b")
    changes = remap(scene, [(WIN, "/mnt/proj")])   # once refused: the include's place was guessed
    assert assets.remapped_documents(scene, changes) == {
        str(path): (path.read_text(), '#include "/mnt/proj/a.vrscene"\n')}
