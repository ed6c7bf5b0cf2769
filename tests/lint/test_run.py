"""`lint_paths`: a whole lint run as a library call, and the CLI agreeing with it (findings, fixes,
included files, de-duplication, unreadable inputs, conflicts, --standalone, exit codes)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path


from vrtools.diagnostics import Severity
from vrtools.lint import RULES, LintConfig, LintRun, Rule, lint_file, lint_paths
from vrtools.lint import config as lint_config
from vrtools.lint.config import ConfigResolver
from vrtools.lint.context import LintContext
from vrtools.lint import report
from vrtools.lint.report import as_json

from ..conftest import VALID
from ..runner import run_vrtool

SHARED = "SettingsRaycaster s {\n  embreeUse=0;\n}\n"          # VR309, a safe fix
ROOT_A = '#include "shared.vrscene"\nRenderView v {\n  fov="x";\n}\n'    # VR103
ROOT_B = '#include "shared.vrscene"\nRenderView w {\n  fov=0.8;\n}\n'
CONFIG = '[lint]\nselect = ["VR103", "VR309"]\n'


def make_tree(root: Path) -> Path:
    """Two root files including one shared file (with a fixable finding), and a config."""
    root.mkdir()
    (root / "a.vrscene").write_text(ROOT_A)
    (root / "b.vrscene").write_text(ROOT_B)
    (root / "shared.vrscene").write_text(SHARED)
    (root / "vrtool.toml").write_text(CONFIG)
    return root


def cli(*args: str, cwd: Path) -> tuple[int, str, str]:
    return run_vrtool("lint", *args, cwd=cwd)


def config(root: Path) -> LintConfig:
    return lint_config.load_file(root / "vrtool.toml")


def test_a_folder_gives_the_cli_s_findings_with_included_files_once(tmp_path: Path) -> None:
    root = make_tree(tmp_path / "t")
    run = lint_paths(root, config(root))
    assert [Path(f.path).name for f in run.files] == ["a.vrscene", "b.vrscene"]     # shared is part of both
    assert [(d.code, Path(d.loc.path).name) for d in run.diagnostics] == [("VR103", "a.vrscene"),
                                                                           ("VR309", "shared.vrscene")]
    assert [d.code for r in run.results for d in r.diagnostics] == ["VR103", "VR309", "VR309"]  # de-duplicated above
    code, out, _ = cli("--output-format", "json", str(root), cwd=root)
    assert json.loads(out) == json.loads(as_json(run.diagnostics))
    assert code == run.exit_code() == 1
    assert run.exit_code(exit_zero=True) == 0
    assert run.exit_code("warning") == 1 and len(run.failing("warning")) == 2


def test_the_includes_fixture_folder_agrees_with_the_cli(tmp_path: Path) -> None:
    cfg = LintConfig(select=["ALL"])
    run = lint_paths(VALID / "includes", cfg)
    assert [Path(f.path).name for f in run.files] == ["root.vrscene"]
    # the configuration is the nearest one upward from the files (none here), not the current folder's
    (tmp_path / "vrtool.toml").write_text('[lint]\nselect = ["VR309"]\n')
    code, out, _ = cli("--output-format", "json", str(VALID / "includes"), cwd=tmp_path)
    assert json.loads(out) == json.loads(as_json(run.diagnostics)) and code == run.exit_code()
    assert json.loads(out) == json.loads(as_json(lint_paths(VALID / "includes", ConfigResolver()).diagnostics))
    code, out, _ = cli("--config", str(tmp_path / "vrtool.toml"), "--output-format", "json", str(VALID / "includes"),
                       cwd=tmp_path)
    assert {d["code"] for d in json.loads(out)} <= {"VR309"}


def test_fix_from_the_library_and_the_cli_write_the_same_files(tmp_path: Path) -> None:
    lib, cmd = make_tree(tmp_path / "lib"), make_tree(tmp_path / "cmd")
    run = lint_paths(lib, config(lib), fix=True)
    assert run.fixed == 1                           # the shared file is fixed once, not once per root
    assert [Path(w).name for w in run.written] == ["shared.vrscene"]
    assert (lib / "shared.vrscene").read_text() == SHARED.replace("embreeUse=0", "embreeUse=1")
    assert [d.code for d in run.diagnostics] == ["VR103"]                   # linted again after fixing
    code, out, err = cli("--fix", str(cmd), cwd=cmd)
    assert code == run.exit_code() == 1
    assert out.splitlines()[-1] == "Found 1 finding (1 fixed)."
    assert {p.name: p.read_bytes() for p in lib.iterdir()} == {p.name: p.read_bytes() for p in cmd.iterdir()}
    assert sorted(p.name for p in lib.iterdir()) == ["a.vrscene", "b.vrscene", "shared.vrscene", "vrtool.toml"]


def test_diff_writes_nothing_and_shows_each_change_once(tmp_path: Path) -> None:
    root = make_tree(tmp_path / "t")
    run = lint_paths(root, config(root), diff=True)
    (change,) = run.diffs                           # both roots would make it: shown once
    assert Path(change.path).name == "shared.vrscene" and change.new == SHARED.replace("=0", "=1")
    assert "-  embreeUse=0;\n+  embreeUse=1;\n" in change.unified()
    assert (root / "shared.vrscene").read_text() == SHARED and run.written == []
    assert run.exit_code() == 1 and run.exit_code(exit_zero=True) == 0
    code, out, _ = cli("--diff", str(root), cwd=root)
    assert (code, out) == (1, change.unified())


def test_unreadable_input_is_in_the_run_and_exits_2(tmp_path: Path) -> None:
    good = tmp_path / "good.vrscene"
    good.write_text("RenderView v {\n  fov=0.8;\n}\n")
    missing = tmp_path / "missing.vrscene"
    run = lint_paths([missing, good], LintConfig(select=["VR1"]))
    (bad,) = run.unreadable
    assert bad.path == str(missing) and bad.message == "file does not exist"
    assert str(bad) == f"{missing}: file does not exist"
    assert [Path(f.path).name for f in run.files] == ["good.vrscene"] and run.diagnostics == []
    assert run.exit_code() == 2 and run.exit_code(exit_zero=True) == 2
    assert run.diagnostics.unreadable == run.unreadable              # the reporters see them too
    assert json.loads(as_json(run.diagnostics))[-1]["path"] == str(missing)
    code, out, err = cli("--select", "VR1", str(missing), str(good), cwd=tmp_path)
    assert code == 2 and "All checks passed." not in out + err
    assert err.splitlines() == [f"{missing}: file does not exist", "Found 0 findings; 1 file could not be read."]


def test_standalone_makes_a_fragment_s_dangling_references_errors(tmp_path: Path) -> None:
    frag = tmp_path / "frag.vrscene"
    frag.write_text("Node n {\n  geometry=mesh_1;\n}\n")
    cfg = LintConfig(select=["VR201"])
    (d,) = lint_paths(frag, cfg).diagnostics
    assert d.severity is Severity.INFO and "linted as a fragment" in d.message
    run = lint_paths(frag, cfg, standalone=True)
    (d,) = run.diagnostics
    assert d.severity is Severity.ERROR and d.message.endswith("which is not defined")
    assert run.exit_code() == 1 and cfg.standalone is False                 # the caller's config is untouched
    assert lint_file(str(frag), LintConfig(select=["VR201"], standalone=True)).diagnostics == [d]
    assert cli("--select", "VR201", str(frag), cwd=tmp_path)[0] == 0
    code, out, _ = cli("--select", "VR201", "--standalone", str(frag), cwd=tmp_path)
    assert code == 1 and out.startswith(f"{frag}:2:12: VR201 parameter 'geometry' of 'n' refers to 'mesh_1'")


def test_conflicting_fixes_are_recorded_and_neither_is_written(tmp_path: Path, monkeypatch) -> None:
    def rival(ctx: LintContext):
        for p in ctx.plugins("SettingsRaycaster"):
            yield ctx.finding("rival", p, "embreeUse", fix=LintContext.set_fix(p, "embreeUse", 2, safe=True))
    monkeypatch.setitem(RULES, "VR998", Rule("VR998", "test-rival", Severity.WARNING, "rival", rival))
    f = tmp_path / "s.vrscene"
    f.write_text(SHARED)
    run = lint_paths(f, LintConfig(select=["VR309", "VR998"]), fix=True)
    (c,) = run.conflicts
    assert str(c) == (f"{f}: fixes conflict, neither applied: 'set s.embreeUse=1' and 'set s.embreeUse=2'")
    assert run.fixed == 0 and run.written == [] and f.read_text() == SHARED


def test_paths_are_expanded_once_and_an_empty_folder_is_an_empty_run(tmp_path: Path) -> None:
    root = make_tree(tmp_path / "t")
    run = lint_paths([root / "a.vrscene", root, str(root / "a.vrscene")], config(root))
    assert [Path(p).name for p in run.inputs] == ["a.vrscene", "b.vrscene", "shared.vrscene"]
    (tmp_path / "empty").mkdir()
    empty = lint_paths(tmp_path / "empty")
    assert isinstance(empty, LintRun) and empty.inputs == [] and empty.exit_code() == 0
    shutil.rmtree(root)


# ---- what a folder run reads, and what its reports may quote ------------------------------------

PASSWD = ("root:x:0:0:root:/root:/bin/bash\n"
          "zelda:x:1000:1000:Zelda Secret,,,:/home/zelda:/bin/zsh\n")
SECRETS = ["root:x", "0:0:root", "/root", "zelda", "Zelda Secret", "/bin/bash", "zsh"]


def _tree_with_links(tmp_path: Path) -> tuple[Path, Path]:
    """A folder ``p`` with a scene, a link to a passwd-like file outside ``p``, and a link to the
    scene inside ``p`` (found once)."""
    outside = tmp_path / "etc" / "passwd"
    outside.parent.mkdir()
    outside.write_text(PASSWD)
    root = tmp_path / "p"
    (root / "sub").mkdir(parents=True)
    (root / "good.vrscene").write_text(SHARED)
    (root / "x.vrscene").symlink_to(outside)
    (root / "sub" / "same.vrscene").symlink_to(root / "good.vrscene")
    return root, outside


def test_a_folder_run_does_not_follow_links_out_of_the_folder(tmp_path: Path) -> None:
    root, outside = _tree_with_links(tmp_path)
    run = lint_paths(root, LintConfig(select=["ALL"]))
    assert [Path(p).name for p in run.inputs] == ["good.vrscene"]
    assert [(Path(s.path).name, s.target) for s in run.skipped] == [("x.vrscene", str(outside))]
    assert str(run.skipped[0]) == f"{root / 'x.vrscene'}: skipped, a symbolic link out of the linted folder"
    assert run.unreadable == [] and "VR309" in [d.code for d in run.diagnostics]   # the real scene is linted
    followed = lint_paths(root, LintConfig(select=["ALL"]), follow_symlinks=True)
    assert sorted(Path(p).name for p in followed.inputs) == ["good.vrscene", "x.vrscene"]
    # a link into a folder is not entered either way
    (tmp_path / "q").mkdir()
    (tmp_path / "q" / "in").symlink_to(root, target_is_directory=True)
    assert lint_paths(tmp_path / "q").inputs == []


def test_the_cli_says_which_links_it_skipped_and_follows_them_when_asked(tmp_path: Path) -> None:
    root, outside = _tree_with_links(tmp_path)
    code, out, err = run_vrtool("lint", root, "--output-format", "json", "--select", "VR001")
    assert f"vrtool: note: {root / 'x.vrscene'}: skipped, a symbolic link out of the linted folder" in err
    assert code == 0 and not any(secret in out for secret in SECRETS)
    code, out, err = run_vrtool("lint", root, "--output-format", "json", "--select", "VR001", "--follow-symlinks")
    assert "skipped" not in err and code == 1                      # linted: the passwd file is no scene (VR001)
    assert [d["code"] for d in json.loads(out)] == ["VR001"]
    code, _, err = run_vrtool("lint", root, "-q", "--select", "VR001")
    assert "skipped" not in err                                    # -q: only the findings


def test_no_report_quotes_a_file_that_is_not_a_scene(tmp_path: Path) -> None:
    root, _ = _tree_with_links(tmp_path)
    named = root / "x.vrscene"                  # named explicitly: linted, as asked
    run = lint_paths([named, root], LintConfig(select=["ALL"]))
    (d,) = [d for d in run.diagnostics if d.loc and d.loc.path == str(named)]
    assert (d.code, d.loc.line, d.loc.col) == ("VR001", 1, 1)
    assert d.message == ("expected a plugin block 'Type name {' or #include, found other text: this does not "
                         "look like a .vrscene file")
    reports = [as_json(run.diagnostics), report.sarif(run.diagnostics, root=tmp_path), report.text(run.diagnostics),
               report.github(run.diagnostics)]
    for code_out in (cli(str(named), cwd=tmp_path), cli("--output-format", "sarif", str(named), cwd=tmp_path),
                     cli(str(root), cwd=tmp_path)):
        reports += [code_out[1], code_out[2]]
    for text in reports:
        assert not [s for s in SECRETS if s in text.replace(str(tmp_path), "")], text
