"""`vrtool lint`: formats, exit codes, --fix/--diff, folders, --list-rules, docs, pre-commit hook."""

from __future__ import annotations

import json
import re
import shlex
import subprocess
import sys
from pathlib import Path


from vrtools.lint.report import rules_markdown

from ..conftest import REPO, VALID
from ..runner import run_vrtool

BAD = "RenderView v {\n  fov=\"x\";\n}\nSettingsRaycaster s {\n  embreeUse=0;\n}\n"


def run(*args: str, cwd: Path | None = None) -> tuple[int, str, str]:
    return run_vrtool("lint", *args, cwd=cwd)


def test_text_output_and_exit_codes(tmp_path: Path) -> None:
    f = tmp_path / "s.vrscene"
    f.write_text(BAD)
    code, out, _ = run("--select", "VR103,VR309", str(f), cwd=tmp_path)
    assert code == 1
    assert out.splitlines()[:2] == [
        f"{f}:2:7: VR103 parameter 'fov' of 'RenderView' takes a number, found a string",
        f"{f}:5:13: VR309 'SettingsRaycaster.embreeUse' is 0: the guide recommends 1, Embree makes ray "
        "tracing faster [*]"]
    assert out.splitlines()[-1] == "Found 2 findings; 1 fixable with --fix."
    assert run("--select", "VR103", "--exit-zero", str(f), cwd=tmp_path)[0] == 0
    assert run("--select", "VR309", str(f), cwd=tmp_path)[0] == 0               # warnings pass by default
    assert run("--select", "VR309", "--fail-on", "warning", str(f), cwd=tmp_path)[0] == 1
    clean = tmp_path / "clean.vrscene"
    clean.write_text("RenderView v {\n  fov=0.8;\n}\n")
    assert run("--select", "VR1", str(clean), cwd=tmp_path)[0] == 0


def test_unreadable_input_and_bad_usage_exit_2(tmp_path: Path) -> None:
    code, _, err = run(str(tmp_path / "missing.vrscene"), cwd=tmp_path)
    assert code == 2 and "file does not exist" in err
    assert run("--select", "NOPE", str(VALID / "crlf.vrscene"), cwd=tmp_path)[0] == 2
    assert run("--unsafe-fixes", str(VALID / "crlf.vrscene"), cwd=tmp_path)[0] == 2


def test_json_sarif_github(tmp_path: Path) -> None:
    f = tmp_path / "s.vrscene"
    f.write_text(BAD)
    _, out, _ = run("--select", "VR103", "--output-format", "json", str(f), cwd=tmp_path)
    (d,) = json.loads(out)
    assert (d["code"], d["line"], d["column"], d["pointer"]) == ("VR103", 2, 7, "RenderView@v/fov")
    assert (d["end_line"], d["end_column"], d["url"]) == (2, 10, "docs/rules.md#vr103")
    _, out, _ = run("--select", "VR103,VR309", "--output-format", "sarif", str(f), cwd=tmp_path)
    sarif = json.loads(out)
    assert sarif["version"] == "2.1.0"
    run0 = sarif["runs"][0]
    ids = [r["id"] for r in run0["tool"]["driver"]["rules"]]
    assert ids == ["VR103", "VR309"] and run0["tool"]["driver"]["rules"][0]["help"]["text"].startswith("VR103")
    res = run0["results"][0]
    assert res["ruleId"] == "VR103" and res["level"] == "error" and res["ruleIndex"] == 0
    assert res["locations"][0]["physicalLocation"]["region"] == {"startLine": 2, "startColumn": 7,
                                                                 "endLine": 2, "endColumn": 10}
    assert res["locations"][0]["physicalLocation"]["artifactLocation"] == {"uri": f.as_uri()}
    assert run0["invocations"] == [{"executionSuccessful": True}]
    assert run0["results"][1]["level"] == "warning"
    _, out, _ = run("--select", "VR103", "--output-format", "github", str(f), cwd=tmp_path)
    assert out.startswith(f"::error file={f},line=2,col=7,title=VR103 wrong-type::parameter 'fov'")


def test_fix_diff_and_statistics(tmp_path: Path) -> None:
    f = tmp_path / "s.vrscene"
    f.write_text(BAD)
    code, out, _ = run("--select", "VR309", "--diff", str(f), cwd=tmp_path)
    assert code == 1 and "-  embreeUse=0;" in out and "+  embreeUse=1;" in out and f.read_text() == BAD
    code, out, _ = run("--select", "VR309", "--statistics", str(f), cwd=tmp_path)
    assert out.splitlines()[0].split() == ["1", "VR309", "embree-off", "[*]", "1", "fixable"]
    code, out, _ = run("--select", "VR309", "--fix", str(f), cwd=tmp_path)
    assert code == 0 and f.read_text() == BAD.replace("embreeUse=0;", "embreeUse=1;")
    assert [p.name for p in tmp_path.iterdir()] == ["s.vrscene"]


def test_folder_lints_roots_and_reports_included_files_once(tmp_path: Path) -> None:
    code, out, _ = run("--select", "VR201", str(VALID / "includes"), cwd=tmp_path)
    assert code == 0, out  # sub/geometry.vrscene and materials.vrscene are covered by root.vrscene


def test_list_rules_and_docs_are_current() -> None:
    code, out, _ = run("--list-rules")
    assert code == 0 and re.search(r"^VR309  \[\*\]  embree-off", out, re.M)
    docs = REPO / "docs" / "rules.md"
    assert docs.read_text() == rules_markdown(), "docs/rules.md is stale: run vrtool lint --list-rules --markdown > docs/rules.md"


def hook(name: str) -> tuple[list[str], str, str]:
    """(the entry as argv with the installed executable, the files regex, the hook's text)."""
    hooks = (REPO / ".pre-commit-hooks.yaml").read_text()
    text = hooks.split(f"\n- id: {name}\n", 1)[1].split("\n- id:", 1)[0]
    entry = re.search(r"^\s*entry:\s*(.+)$", text, re.M).group(1).strip()
    files = re.search(r"^\s*files:\s*(.+)$", text, re.M).group(1).strip()
    assert re.search(r"^\s*language:\s*python\s*$", text, re.M)
    argv = shlex.split(entry)
    return [str(Path(sys.executable).parent / argv[0]), *argv[1:]], files, text


def test_pre_commit_hook_entry_runs_on_a_fixture(tmp_path: Path) -> None:
    (exe, *args), files, text = hook("vrtool-lint")
    assert "entry: vrtool lint\n" in text                                     # unchanged
    assert re.search(files, "scene.vrscene") and not re.search(files, "scene.vrmesh")
    bad = tmp_path / "bad.vrscene"
    bad.write_text(BAD)
    proc = subprocess.run([exe, *args, "--select", "VR1", str(bad)], capture_output=True, text=True)
    assert proc.returncode == 1 and "VR103" in proc.stdout
    good = tmp_path / "good.vrscene"
    good.write_text("RenderView v {\n  fov=0.8;\n}\n")
    proc = subprocess.run([exe, *args, "--select", "VR1", str(good)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_pre_commit_fmt_hook_rewrites_files_like_ruff_format(tmp_path: Path) -> None:
    (exe, *args), files, text = hook("vrtool-fmt")
    assert args == ["fmt", "--in-place"] and re.search(files, "a.vrscene") and not re.search(files, "a.vrmesh")
    messy = tmp_path / "messy.vrscene"
    messy.write_text("Node   a{visible= 1;}\n")
    good = tmp_path / "good.vrscene"
    good.write_text("Node a {\n  visible=1;\n}\n")
    proc = subprocess.run([exe, *args, str(messy), str(good)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr                     # pre-commit fails the hook: files changed
    assert messy.read_text() == good.read_text() and proc.stderr == f"reformatted {messy}\n"
    proc = subprocess.run([exe, *args, str(messy)], capture_output=True, text=True)
    assert proc.returncode == 0 and proc.stderr == ""            # the second run changes nothing
