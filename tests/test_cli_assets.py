"""`vrtool assets list` and `remap` through the CLI: output, exit codes and written files."""

from __future__ import annotations

import json
from pathlib import Path

from click.testing import CliRunner

from vrtools.cli import main

SCENE = ('BitmapBuffer tex {\n  file="Z:\\proj\\tex\\wood.png";\n}\n'
         'GeomMeshFile proxy {\n  file="mesh.vrmesh";\n}\n')


def run(*args: str) -> tuple[int, str, str]:
    r = CliRunner().invoke(main, ["assets", *args])
    return r.exit_code, r.stdout, r.stderr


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
