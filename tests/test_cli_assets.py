"""`vrtool assets list` and `remap` through the CLI: output, exit codes and written files."""

from __future__ import annotations

import json
from pathlib import Path

from click.testing import CliRunner

from vrtools.cli import main
from .runner import run_vrtool

SCENE = ('BitmapBuffer tex {\n  file="Z:\\proj\\tex\\wood.png";\n}\n'
         'GeomMeshFile proxy {\n  file="mesh.vrmesh";\n}\n')


def run(*args: str) -> tuple[int, str, str]:
    return run_vrtool("assets", *args)


def test_list_missing_and_remap_then_check(tmp_path: Path) -> None:
    scene = tmp_path / "s.vrscene"
    scene.write_text(SCENE)
    (tmp_path / "mesh.vrmesh").write_bytes(b"vrmesh\0")
    (tmp_path / "proj" / "tex").mkdir(parents=True)
    (tmp_path / "proj" / "tex" / "wood.png").write_bytes(b"png")
    code, out, _ = run("list", "--json", str(scene))
    (report,) = json.loads(out)
    assert code == 0 and report["missing"] == 1
    assert {a["path"]: a["exists"] for a in report["assets"]} == {"Z:\\proj\\tex\\wood.png": False, "mesh.vrmesh": True}
    assert run("list", "--missing", str(scene))[0] == 1
    out_scene = tmp_path / "linux.vrscene"
    code, out, err = run("remap", str(scene), "--map", f"Z:\\proj={tmp_path}/proj", "-o", str(out_scene), "--check")
    assert code == 0, err
    assert f'file="{tmp_path}/proj/tex/wood.png";' in out_scene.read_text()
    assert out_scene.read_text().replace(f'{tmp_path}/proj/tex/wood.png', "X") == SCENE.replace("Z:\\proj\\tex\\wood.png", "X")
    assert scene.read_text() == SCENE   # the source is untouched
    assert run("list", "--missing", str(out_scene))[0] == 0


def test_bad_map_is_a_usage_error(tmp_path: Path) -> None:
    scene = tmp_path / "s.vrscene"
    scene.write_text(SCENE)
    code, _, err = run("remap", str(scene), "--map", "no-equals-sign")
    assert code == 2 and "=" in err


def test_a_failed_in_place_write_is_an_input_error_naming_the_file(tmp_path: Path, monkeypatch) -> None:
    import errno
    import vrtools._fsutil as fsutil
    scene = tmp_path / "s.vrscene"
    scene.write_text(SCENE)
    real = fsutil.os.replace

    def replace(src: str, dst: str) -> None:
        if src.endswith(".tmp"):
            raise OSError(errno.EROFS, "Read-only file system")
        real(src, dst)
    monkeypatch.setattr(fsutil.os, "replace", replace)
    code, _, err = run("remap", str(scene), "--map", "Z:\\proj=/mnt/proj", "--in-place")
    assert code == 2 and err.strip() == f"{scene}: cannot write: Read-only file system"
    assert scene.read_text() == SCENE and [p.name for p in tmp_path.iterdir()] == ["s.vrscene"]


def test_info_lists_the_file_parameters(tmp_path: Path) -> None:
    scene = tmp_path / "s.vrscene"
    scene.write_text(SCENE + 'BitmapBuffer off {\n  file="off.png";\n  load_file=0;\n}\n')
    r = CliRunner().invoke(main, ["info", "--json", str(scene)])
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["assets"] == [
        {"plugin": "tex", "param": "file", "path": "Z:\\proj\\tex\\wood.png", "loc": f"{scene}:2:3"},
        {"plugin": "proxy", "param": "file", "path": "mesh.vrmesh", "loc": f"{scene}:5:3"},
        {"plugin": "off", "param": "file", "path": "off.png", "loc": f"{scene}:8:3"},   # listed, though not read
    ]
    text = CliRunner().invoke(main, ["info", str(scene)]).stdout
    assert "  assets:\n    Z:\\proj\\tex\\wood.png  (tex.file)\n    mesh.vrmesh  (proxy.file)\n" in text
