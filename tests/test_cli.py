"""The vrtool command line: output, exit codes 0/1/2 and errors without tracebacks."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest


from .conftest import INVALID, VALID
from .runner import run_vrtool


run = run_vrtool


def test_info_text_and_json() -> None:
    code, out, _ = run("info", str(VALID / "constructs.vrscene"))
    assert code == 0
    assert "vray_version=5.20.24" in out and "host=V-Ray 5 for Maya 2023" in out
    assert "animation: frames 1 to 10" in out
    code, out, _ = run("info", "--json", str(VALID / "payloads.vrscene"))
    data = json.loads(out)
    assert code == 0 and data["vertices"] == 24 and data["triangles"] == 36
    assert data["plugins_by_type"] == {"GeomStaticMesh": 3, "Node": 1}


def test_info_lists_includes() -> None:
    code, out, _ = run("info", "--json", str(VALID / "includes" / "root.vrscene"))
    data = json.loads(out)
    assert [i["loaded"] for i in data["includes"]] == [True, True, False]
    assert len(data["files"]) == 3


def test_parse_error_is_path_line_col_and_exit_2() -> None:
    path = INVALID / "missing_semicolon.vrscene"
    code, out, err = run("info", str(path))
    assert code == 2
    assert err.strip() == f"{path}:2:12: expected ';' after the value of 'visible', found 'objectID'"
    assert "Traceback" not in err + out


def test_missing_file_exit_2() -> None:
    code, _, err = run("info", "/nonexistent/x.vrscene")
    assert code == 2 and "file does not exist" in err


def test_fmt_check_and_in_place(tmp_path: Path) -> None:
    messy = tmp_path / "messy.vrscene"
    messy.write_text("// keep me\nNode   a{visible= 1;   objectID =2 ;}\nTexChecker t {\n\tcolor1=Color( 1,1 , 1);\n}\n")
    code, out, _ = run("fmt", "--check", str(messy))
    assert code == 1 and "would reformat" in out
    code, out, _ = run("fmt", str(messy))
    assert code == 0
    assert out == ("// keep me\nNode a {\n  visible=1;\n  objectID=2;\n}\n\n"
                   "TexChecker t {\n  color1=Color(1, 1, 1);\n}\n")
    code, _, _ = run("fmt", "--in-place", str(messy))
    assert code == 0 and messy.read_text() == out
    code, _, _ = run("fmt", "--check", str(messy))
    assert code == 0


def test_fmt_diff_shows_what_would_change_and_writes_nothing(tmp_path: Path) -> None:
    messy = tmp_path / "messy.vrscene"
    messy.write_text("// keep me\nNode   a{visible= 1;}")                   # no newline at the end
    clean = tmp_path / "clean.vrscene"
    clean.write_text("Node a {\n  visible=1;\n}\n")
    code, out, _ = run("fmt", "--diff", str(messy), str(clean))
    assert code == 1 and messy.read_text() == "// keep me\nNode   a{visible= 1;}"
    assert out == (f"--- a/{messy}\n+++ b/{messy}\n@@ -1,2 +1,4 @@\n // keep me\n-Node   a{{visible= 1;}}\n"
                   "\\ No newline at end of file\n+Node a {\n+  visible=1;\n+}\n")
    assert run("fmt", "--diff", str(clean)) == (0, "", "")


@pytest.mark.parametrize("flags", [("--check", "--in-place"), ("--diff", "--check"), ("--diff", "--in-place")])
def test_fmt_modes_exclude_each_other(tmp_path: Path, flags: tuple[str, str]) -> None:
    f = tmp_path / "s.vrscene"
    f.write_text("Node   a{visible= 1;}\n")
    code, _, err = run("fmt", *flags, str(f))
    assert code == 2 and f"{flags[0]} and {flags[1]} exclude each other" in err
    assert f.read_text() == "Node   a{visible= 1;}\n"


def test_fmt_keeps_a_blank_line_after_a_top_level_comment_and_a_list_s_layout(tmp_path: Path) -> None:
    """V-Ray's exporters and vrtools' writer put a blank line after the header comment; a List of
    lists stays on one line (vrtools' writer) or one item per line (V-Ray's exporters)."""
    f = tmp_path / "s.vrscene"
    text = ("// header\n\n\n// frame 1\n\nNode a {\n  visible=1;\n}\n\n// about b\nNode b {\n"
            "  map_channels=List(List(1, ListVector(Vector(0, 0, 0)), ListInt(0)));\n}\n")
    f.write_text(text)
    code, out, _ = run("fmt", str(f))
    assert code == 0 and out == text.replace("\n\n\n", "\n\n")
    f.write_text("Node b {\n  map_channels=List(\n  List(1,\n ListInt(0)));\n}\n")
    _, out, _ = run("fmt", str(f))
    assert out == "Node b {\n  map_channels=List(\n    List(\n      1,\n      ListInt(0)\n    )\n  );\n}\n"
    f.write_text(out)
    assert run("fmt", "--check", str(f))[0] == 0


# ---- everything vrtools writes is already canonical -----------------------------------------------

def fmt_check(path: Path) -> None:
    code, out, _ = run("fmt", "--check", str(path))
    assert code == 0, run("fmt", "--diff", str(path))[1]


def test_the_demo_scene_is_canonical(tmp_path: Path) -> None:
    code, out, _ = run("demo", str(tmp_path / "demo"), "--spp", "1")
    assert code == 0, out
    fmt_check(tmp_path / "demo" / "demo.vrscene")


@pytest.mark.parametrize("obj", [
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvt 1 1\nusemtl a\nf 1/1 2/2 3/3\n"
    "usemtl b\nf 2/2 4/4 3/3\n",                                      # UVs (map_channels), two materials
], ids=["plain", "uvs-materials"])
def test_convert_to_vrscene_is_canonical(tmp_path: Path, obj: str) -> None:
    (tmp_path / "x.obj").write_text(obj)
    code, out, err = run("convert", str(tmp_path / "x.obj"), str(tmp_path / "y.vrscene"))
    assert code == 0, out + err
    fmt_check(tmp_path / "y.vrscene")


CANONICAL = ("// a canonical scene\n\nSettingsRaycaster s {\n  embreeUse=0;\n}\n\nSunLight sun {\n"
             "  intensity_multiplier=1;\n}\n\nTexChecker orphan {\n  color1=Color(1, 1, 1);\n}\n\n"
             "BRDFDiffuse d {\n  color=Color(1, 1, 1);\n}\n")


def test_lint_fix_results_are_canonical(tmp_path: Path) -> None:
    f = tmp_path / "s.vrscene"
    f.write_text(CANONICAL)
    fmt_check(f)
    code, out, err = run("lint", "--select", "VR309,VR603", "--fix", str(f))   # one set, one added parameter
    assert "(2 fixed)" in out + err and f.read_text() != CANONICAL
    fmt_check(f)


def test_lint_unsafe_fix_deleting_a_block_is_canonical(tmp_path: Path) -> None:
    f = tmp_path / "s.vrscene"
    f.write_text(CANONICAL)
    code, out, err = run("lint", "--select", "VR204", "--fix", "--unsafe-fixes", str(f))
    assert "orphan" not in f.read_text() and "(1 fixed)" in out + err
    fmt_check(f)


def test_assets_remap_output_is_canonical(tmp_path: Path) -> None:
    scene = tmp_path / "s.vrscene"
    scene.write_text('// shot\n\n#include "Z:/proj/lib.vrscene"\n\nBitmapBuffer b {\n'
                     '  file="Z:/proj/tex/a b.png";\n}\n\nGeomMeshFile p {\n  file="Z:/proj/m.vrmesh";\n}\n')
    fmt_check(scene)
    out_scene = tmp_path / "out.vrscene"
    code, out, err = run("assets", "remap", str(scene), "--map", "Z:/proj=/mnt/some proj", "-o", str(out_scene))
    assert code == 0, out + err
    assert '"/mnt/some proj/tex/a b.png"' in out_scene.read_text()
    fmt_check(out_scene)


def test_fmt_refuses_broken_input_and_leaves_it_alone(tmp_path: Path) -> None:
    bad = tmp_path / "bad.vrscene"
    shutil.copy(INVALID / "missing_semicolon.vrscene", bad)
    before = bad.read_bytes()
    code, _, err = run("fmt", "--in-place", str(bad))
    assert code == 2 and ":2:12:" in err
    assert bad.read_bytes() == before


def test_verify_reports_round_trip() -> None:
    code, out, _ = run("verify", str(VALID / "payloads.vrscene"), str(VALID / "crlf.vrscene"))
    assert code == 0 and out.count(": ok:") == 2


def test_version() -> None:
    code, out, _ = run("--version")
    assert code == 0 and "vrtool" in out


def test_render_writes_several_outputs_from_one_render(tmp_path) -> None:
    """-o twice: one render, a colour-mapped PNG and a linear EXR of the same image."""
    import numpy as np
    import OpenImageIO as oiio
    from click.testing import CliRunner
    from vrtools.cli import main
    scene = Path(__file__).parent.parent / "fixtures" / "render" / "cornell.vrscene"
    png, exr = tmp_path / "a.png", tmp_path / "a.exr"
    r = CliRunner().invoke(main, ["render", str(scene), "-o", str(png), "-o", str(exr), "--width", "16", "--spp", "1", "-q"])
    assert r.exit_code == 0, r.output
    assert f"-> {png}, {exr}" in r.output
    img = np.asarray(oiio.ImageBuf(str(exr)).get_pixels(oiio.FLOAT))
    assert img.shape[:2] == (16, 16) and np.isfinite(img).all() and img[..., :3].mean() > 0
    assert oiio.ImageBuf(str(png)).spec().width == 16


def test_render_half_exr(tmp_path) -> None:
    import OpenImageIO as oiio
    from click.testing import CliRunner
    from vrtools.cli import main
    scene = Path(__file__).parent.parent / "fixtures" / "render" / "cornell.vrscene"
    for flag, fmt in ((["--half"], oiio.HALF), ([], oiio.FLOAT)):
        exr = tmp_path / f"h{len(flag)}.exr"
        r = CliRunner().invoke(main, ["render", str(scene), "-o", str(exr), "--width", "8", "--spp", "1", "-q", *flag])
        assert r.exit_code == 0, r.output
        assert oiio.ImageBuf(str(exr)).spec().format == fmt


# ---- one CLI: the same options, help and exit codes on every command ------------------------------

import click

from vrtools import cli as cli_module

#: Commands whose options their own owners keep to the conventions below: a gap there is reported
#: as an expected failure naming the command, not as a failure of the conventions' test.
OWNED_ELSEWHERE = {"convert", "render", "compare"}


def leaf_commands() -> list[tuple[str, click.Command]]:
    out = []

    def walk(prefix: str, cmd: click.Command) -> None:
        if isinstance(cmd, click.Group):
            for name, sub in sorted(cmd.commands.items()):
                walk(f"{prefix} {name}".strip(), sub)
        else:
            out.append((prefix, cmd))
    walk("", cli_module.main)
    return out


def options(cmd: click.Command) -> list[click.Option]:
    return [p for p in cmd.params if isinstance(p, click.Option)]


def problems(check: str, cmd: click.Command) -> list[str]:
    opts = options(cmd)
    names = {n for o in opts for n in o.opts + o.secondary_opts}
    if check == "help":
        return [f"{o.opts[-1]} has no help" for o in opts if not (o.help or "").strip()]
    if check == "quiet":
        return [] if {"-q", "--quiet"} <= names else ["no -q/--quiet"]
    if check == "output-format":     # machine output: --output-format, with --json as its alias
        if "--json" in names or "--output-format" in names:
            return [] if {"--json", "--output-format"} <= names else ["--json and --output-format not both"]
        return []
    if check == "jobs":
        return ["--jobs without -j"] if "--jobs" in names and "-j" not in names else []
    if check == "finite-float":      # float options refuse nan and inf
        return [f"{o.opts[-1]} is a float option that accepts nan" for o in opts
                if isinstance(o.type, (click.types.FloatParamType, click.FloatRange))
                and not isinstance(o.type, cli_module.FiniteFloat)]
    raise AssertionError(check)


CHECKS = ["help", "quiet", "output-format", "jobs", "finite-float"]


@pytest.mark.parametrize("check", CHECKS)
@pytest.mark.parametrize("name, cmd", leaf_commands(), ids=[n for n, _ in leaf_commands()])
def test_every_command_keeps_the_option_conventions(name: str, cmd: click.Command, check: str) -> None:
    found = problems(check, cmd)
    if found and name.split()[0] in OWNED_ELSEWHERE:
        pytest.xfail(f"vrtool {name} (checked by its owner): {'; '.join(found)}")
    assert not found, f"vrtool {name}: {'; '.join(found)}"


def test_the_group_help_states_exit_codes_and_completion() -> None:
    code, out, _ = run("--help")
    assert code == 0
    for text in ("Exit codes", "0    clean", "1    findings", "2    usage or input errors", "128+N",
                 "_VRTOOL_COMPLETE=bash_source vrtool", "VRTOOL_MAX_DECODED_BYTES"):
        assert text in out, text


def test_shell_completion_script() -> None:
    from click.testing import CliRunner
    r = CliRunner(env={"_VRTOOL_COMPLETE": "bash_source"}).invoke(cli_module.main, [], prog_name="vrtool")
    assert r.exit_code == 0 and "_vrtool_completion" in r.output and "complete " in r.output


@pytest.mark.parametrize("value", ["nan", "NaN", "inf", "-inf", "1e999"])
def test_finite_float_refuses_nan_and_infinity(value: str) -> None:
    from click.testing import CliRunner

    @click.command()
    @click.option("--x", type=cli_module.FiniteFloat(0, min_open=True))
    def cmd(x: float) -> None:
        click.echo(repr(x))
    r = CliRunner().invoke(cmd, ["--x", value])
    assert r.exit_code == 2 and "is not a finite number" in r.output
    assert CliRunner().invoke(cmd, ["--x", "0.5"]).output == "0.5\n"
    r = CliRunner().invoke(cmd, ["--x", "0"])
    assert r.exit_code == 2 and "not in the range x>0" in r.output       # the range still holds


def strict_json(text: str):
    """json.loads that refuses NaN, Infinity and -Infinity (Python's json reads them; JSON has none)."""
    def refuse(name: str) -> None:
        raise ValueError(f"{name} is not JSON")
    return json.loads(text, parse_constant=refuse)


def test_info_json_writes_null_for_values_that_are_not_finite(tmp_path: Path) -> None:
    scene = tmp_path / "inf.vrscene"
    scene.write_text("Node n {\n  visible=interpolate((-1e999, 1), (1e999, 0));\n}\n")
    code, out, _ = run("info", "--output-format", "json", str(scene))
    assert code == 0 and strict_json(out)["frame_range"] == [None, None]
    code, text, _ = run("info", str(scene))
    assert code == 0 and "animation: frames -inf to inf" in text


def test_dumps_json_has_no_nan() -> None:
    import numpy as np
    data = {"a": float("nan"), "b": [1.5, float("inf")], "c": np.float32("nan"), "d": np.array([1.0, np.inf]),
            "e": (True, None, "x", 3), "f": np.int64(7)}
    assert strict_json(cli_module.dumps_json(data)) == {"a": None, "b": [1.5, None], "c": None, "d": [1.0, None],
                                                          "e": [True, None, "x", 3], "f": 7}


@pytest.mark.parametrize("args", [("info", str(VALID / "payloads.vrscene")),
                                  ("verify", str(VALID / "payloads.vrscene")),
                                  ("schema", "--search", "embree"),
                                  ("assets", "list", str(VALID / "payloads.vrscene")),
                                  ("lint", "--select", "VR3", str(VALID / "payloads.vrscene"))])
def test_json_is_an_alias_of_output_format_json(args: tuple[str, ...]) -> None:
    cmd, rest = args[:2] if args[0] == "assets" else args[:1], args[2:] if args[0] == "assets" else args[1:]
    a = run(*cmd, "--json", *rest)
    b = run(*cmd, "--output-format", "json", *rest)
    assert a[:2] == b[:2] and a[0] in (0, 1)
    strict_json(a[1])
    code, _, err = run(*cmd, "--json", "--output-format", "text", *rest)
    assert code == 2 and "--json and --output-format text exclude each other" in err


def test_verify_json_and_quiet(tmp_path: Path) -> None:
    code, out, _ = run("verify", "--output-format", "json", str(VALID / "payloads.vrscene"))
    [entry] = strict_json(out)
    assert code == 0 and entry["ok"] and entry["differs"] == [] and entry["values_decoded"] == 12
    assert run("verify", "-q", str(VALID / "payloads.vrscene")) == (0, "", "")


def test_quiet_drops_status_lines(tmp_path: Path) -> None:
    messy = tmp_path / "m.vrscene"
    messy.write_text("Node   a{visible= 1;}\n")
    assert run("fmt", "--in-place", "-q", str(messy)) == (0, "", "")
    scene = tmp_path / "s.vrscene"
    scene.write_text('BitmapBuffer b {\n  file="Z:/proj/a.png";\n}\n')
    code, out, err = run("assets", "remap", "-q", str(scene), "--map", "Z:/proj=/mnt/proj")
    assert code == 0 and "-> '/mnt/proj/a.png'" in out and err == ""
    code, out, err = run("demo", "-q", "--spp", "1", str(tmp_path / "demo"))
    assert (code, out, err) == (0, "", "") and (tmp_path / "demo" / "demo.png").is_file()


def test_info_skips_frame_comments_that_are_not_numbers(tmp_path: Path) -> None:
    scene = tmp_path / "frames.vrscene"
    scene.write_text("SettingsOutput {}\n// Frame at time 1.2.3\n// Frame at time .\n"
                     "// Frame at time 2.5\n// Frame at time -1\n")
    code, out, err = run("info", "--output-format", "json", str(scene))
    assert code == 0, err
    assert strict_json(out)["frame_range"] == [-1.0, 2.5]
