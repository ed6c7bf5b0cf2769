"""Configuration as ruff finds it: the nearest one upward from each file (an explicit --config wins),
exclude / extend-exclude patterns and .gitignore files when folders are expanded, explicit files
always linted, and clear errors for wrong types and absurd nesting."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from vrtools.lint import ConfigError, LintConfig, lint_paths
from vrtools.lint import config as lint_config
from vrtools.lint.config import ConfigResolver
from vrtools.lint.run import scene_files
from ..runner import run_vrtool

BAD = "RenderView v {\n  fov=\"x\";\n  colour=1;\n}\n"      # VR103 wrong-type, VR102 unknown-parameter
LEGACY = "SettingsImageSampler s {\n  dmc_show_samples=0;\n}\n"   # VR108 not-in-facts


def cli(*args: str, cwd: Path) -> tuple[int, str, str]:
    return run_vrtool("lint", *args, cwd=cwd)


def write(root: Path, files: dict[str, str]) -> Path:
    for name, text in files.items():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text(text)
    return root


def names(paths: list[str], root: Path) -> list[str]:
    return [Path(p).resolve().relative_to(root.resolve()).as_posix() for p in paths]


def codes_by_file(out: str, root: Path) -> dict[str, set[str]]:
    found: dict[str, set[str]] = {}
    for line in out.splitlines():
        if ": VR" in line:
            where, rest = line.split(": ", 1)
            found.setdefault(names([where.rsplit(":", 2)[0]], root)[0], set()).add(rest.split()[0])
    return found


# ---- the nearest configuration per file ---------------------------------------------------------

def test_each_file_gets_the_nearest_config_not_the_current_folder_s(tmp_path: Path) -> None:
    root = write(tmp_path / "proj", {
        "pyproject.toml": '[tool.vrtool.lint]\nselect = ["VR103"]\n',
        "a.vrscene": BAD,
        "legacy/vrtool.toml": '[lint]\nselect = ["VR102"]\n',
        "legacy/b.vrscene": BAD,
        "legacy/deep/c.vrscene": BAD,
        "other/pyproject.toml": '[project]\nname = "x"\n',     # no [tool.vrtool.lint]: keep looking up
        "other/d.vrscene": BAD,
    })
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (elsewhere / "vrtool.toml").write_text('[lint]\nselect = ["VR108"]\n')   # the current folder's: unused
    code, out, _ = cli(str(root), cwd=elsewhere)
    assert code == 1
    assert codes_by_file(out, root) == {"a.vrscene": {"VR103"}, "legacy/b.vrscene": {"VR102"},
                                        "legacy/deep/c.vrscene": {"VR102"}, "other/d.vrscene": {"VR103"}}
    code, out, _ = cli(str(root / "legacy" / "deep" / "c.vrscene"), cwd=root)   # a file alone: its own config
    assert codes_by_file(out, root) == {"legacy/deep/c.vrscene": {"VR102"}}


def test_an_explicit_config_wins_for_every_file_and_the_command_line_for_every_config(tmp_path: Path) -> None:
    root = write(tmp_path / "proj", {
        "vrtool.toml": '[lint]\nselect = ["VR103"]\n',
        "a.vrscene": BAD + LEGACY,
        "legacy/vrtool.toml": '[lint]\nselect = ["VR102"]\n',
        "legacy/b.vrscene": BAD + LEGACY,
        "all.toml": '[lint]\nselect = ["VR1"]\nignore = ["VR108"]\n',
    })
    _, out, _ = cli("--config", str(root / "all.toml"), str(root), cwd=tmp_path)
    assert codes_by_file(out, root) == {"a.vrscene": {"VR102", "VR103"}, "legacy/b.vrscene": {"VR102", "VR103"}}
    _, out, _ = cli("--extend-select", "VR108", "--ignore", "VR103", str(root), cwd=tmp_path)
    assert codes_by_file(out, root) == {"a.vrscene": {"VR108"}, "legacy/b.vrscene": {"VR102", "VR108"}}
    _, out, _ = cli("--select", "VR103", str(root), cwd=tmp_path)
    assert codes_by_file(out, root) == {"a.vrscene": {"VR103"}, "legacy/b.vrscene": {"VR103"}}


def test_the_resolver_reads_each_folder_and_file_once(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    root = write(tmp_path / "proj", {"vrtool.toml": '[lint]\nselect = ["VR1"]\n',
                                     **{f"s{i}/x{j}.vrscene": BAD for i in range(5) for j in range(3)}})
    reads: list[Path] = []
    real = lint_config._read
    monkeypatch.setattr(lint_config, "_read", lambda p: reads.append(p) or real(p))
    resolver = ConfigResolver()
    run = lint_paths(root, resolver)
    assert len(run.inputs) == 15 and reads == [root / "vrtool.toml"]
    assert len(run.configs) == 1 and run.config.select == ["VR1"]
    assert resolver.for_file(root / "s1" / "x1.vrscene") is run.config


def test_a_bad_config_anywhere_stops_the_run_before_anything_is_written(tmp_path: Path) -> None:
    fixable = "SettingsRaycaster s {\n  embreeUse=0;\n}\n"
    root = write(tmp_path / "proj", {"a/a.vrscene": fixable, "b/b.vrscene": fixable,
                                     "b/vrtool.toml": '[lint]\nselekt = ["VR3"]\n'})
    code, _, err = cli("--fix", str(root), cwd=tmp_path)
    assert code == 2 and "unknown key 'selekt'" in err and "vrtool.toml" in err
    assert (root / "a" / "a.vrscene").read_text() == fixable


# ---- exclusion ----------------------------------------------------------------------------------

def test_exclude_and_extend_exclude_are_gitignore_patterns_from_the_config_s_folder(tmp_path: Path) -> None:
    root = write(tmp_path / "proj", {
        "vrtool.toml": '[lint]\nexclude = ["cache/", "/top.vrscene"]\nextend-exclude = ["*.bak.vrscene", "!keep.bak.vrscene"]\n',
        "top.vrscene": BAD, "sub/top.vrscene": BAD,                 # '/top' is anchored to the config's folder
        "cache/c.vrscene": BAD, "sub/cache/c.vrscene": BAD,         # 'cache/' is any folder named cache
        "x.bak.vrscene": BAD, "sub/keep.bak.vrscene": BAD, "ok.vrscene": BAD,
        ".git/x.vrscene": BAD,                                      # exclude replaces the defaults
    })
    got = names(scene_files([root], ConfigResolver()), root)
    assert got == [".git/x.vrscene", "ok.vrscene", "sub/keep.bak.vrscene", "sub/top.vrscene"]
    (root / "vrtool.toml").write_text('[lint]\nextend-exclude = ["cache"]\n')
    got = names(scene_files([root], ConfigResolver()), root)
    assert ".git/x.vrscene" not in got and "top.vrscene" in got and not any("cache" in g for g in got)


def test_gitignore_files_are_respected_as_git_does(tmp_path: Path) -> None:
    repo = write(tmp_path / "repo", {
        ".gitignore": "renders/\n*.tmp.vrscene\n",
        "scenes/.gitignore": "!keep.tmp.vrscene\nlocal.vrscene\n",
        "scenes/a.vrscene": BAD, "scenes/keep.tmp.vrscene": BAD, "scenes/x.tmp.vrscene": BAD,
        "scenes/local.vrscene": BAD, "local.vrscene": BAD, "renders/r.vrscene": BAD,
    })
    (repo / ".git" / "info").mkdir(parents=True)
    (repo / ".git" / "info" / "exclude").write_text("private.vrscene\n")
    (repo / "private.vrscene").write_text(BAD)
    assert names(scene_files([repo]), repo) == ["local.vrscene", "scenes/a.vrscene", "scenes/keep.tmp.vrscene"]
    # expanding a folder inside the repository uses the .gitignore files above it too
    assert names(scene_files([repo / "scenes"]), repo) == ["scenes/a.vrscene", "scenes/keep.tmp.vrscene"]
    (repo / "vrtool.toml").write_text("[lint]\nrespect-gitignore = false\n")
    assert len(scene_files([repo], ConfigResolver())) == 7


def test_named_files_and_folders_are_linted_even_if_excluded(tmp_path: Path) -> None:
    repo = write(tmp_path / "repo", {".gitignore": "renders/\n*.tmp.vrscene\n",
                                     "renders/r.vrscene": BAD, "renders/r.tmp.vrscene": BAD, "x.tmp.vrscene": BAD})
    (repo / ".git").mkdir()
    assert scene_files([repo]) == []
    assert names(scene_files([repo / "x.tmp.vrscene"]), repo) == ["x.tmp.vrscene"]
    # a named folder is expanded; what else the patterns say still holds inside it
    assert names(scene_files([repo / "renders"]), repo) == ["renders/r.vrscene"]
    code, out, _ = cli("--select", "VR103", str(repo / "x.tmp.vrscene"), cwd=repo)
    assert code == 1 and "VR103" in out
    code, _, err = cli(str(repo), cwd=repo)
    assert code == 0 and "no .vrscene files to lint" in err


def test_a_library_config_excludes_too_and_the_default_skips_version_control(tmp_path: Path) -> None:
    root = write(tmp_path / "t", {"a.vrscene": BAD, ".git/b.vrscene": BAD, "node_modules/c.vrscene": BAD,
                                  "gen/d.vrscene": BAD})
    assert names(scene_files([root]), root) == ["a.vrscene", "gen/d.vrscene"]
    cfg = LintConfig(extend_exclude=["gen"], root=str(root))
    assert names(lint_paths(root, cfg).inputs, root) == ["a.vrscene"]


# ---- errors -------------------------------------------------------------------------------------

@pytest.mark.parametrize("name, toml, message", [
    ("pyproject.toml", "[tool.vrtool]\nlint = 5\n", "'tool.vrtool.lint' must be a table, found an integer"),
    ("pyproject.toml", '[tool]\nvrtool = "x"\n', "'tool.vrtool' must be a table, found a string"),
    ("pyproject.toml", "tool = [1]\n", "'tool' must be a table, found an array"),
    ("vrtool.toml", "lint = 5\n", "'lint' must be a table, found an integer"),
    ("vrtool.toml", '[lint]\nexclude = "cache"\n', "'exclude' must be a list of strings, found a string"),
    ("vrtool.toml", "[lint]\nextend-exclude = [1]\n", "'extend-exclude' must be a list of strings, found an integer in it"),
    ("vrtool.toml", '[lint]\nrespect-gitignore = "yes"\n', "'respect-gitignore' must be true or false"),
    ("vrtool.toml", '[lint]\nexclude = ["!"]\n', "pattern '!' is not a valid gitignore pattern"),
    ("vrtool.toml", "[lint]\nseverity = 3\n", "'severity' must map rule codes"),
    ("vrtool.toml", "[lint]\noptions = [1]\n", "'options' must map rule codes to tables, found an array"),
    ("vrtool.toml", '[lint.options]\nVR305 = "x"\n', "'options.VR305' must be a table, found a string"),
    ("vrtool.toml", '[lint]\nexclud = ["x"]\n', "unknown key 'exclud'"),
    ("vrtool.toml", '[lint.options.VR602]\nnear_white = "x"\n', "'options.VR602.near_white' must be a number, found a string"),
    ("vrtool.toml", "[lint.options.VR602]\nnear_white = [1]\n", "'options.VR602.near_white' must be a number, found an array"),
    ("vrtool.toml", "[lint.options.VR602]\nnear_white = true\n", "'options.VR602.near_white' must be a number, found a boolean"),
    ("vrtool.toml", "[lint.options.VR602]\nnear_white = nan\n", "'options.VR602.near_white' must be a finite number, found nan"),
    ("pyproject.toml", "[tool.vrtool.lint.options.VR311]\nmin_resolution = 20.5\n",
     "'options.VR311.min_resolution' must be a whole number, found 20.5"),
    ("vrtool.toml", "x = " + "[" * 5000 + "]" * 5000 + "\n", "nested too deeply"),
    ("pyproject.toml", "[tool.vrtool.lint]\nx = " + "{a=" * 5000 + "1" + "}" * 5000 + "\n", "nested too deeply"),
])
def test_wrong_types_and_deep_nesting_are_config_errors_naming_the_key(tmp_path: Path, name: str, toml: str,
                                                                        message: str) -> None:
    (tmp_path / name).write_text(toml)
    with pytest.raises(ConfigError, match=message.replace("[", r"\[").replace("(", r"\(")):
        lint_config.discover(str(tmp_path))
    (tmp_path / "s.vrscene").write_text(BAD)
    code, out, err = cli(str(tmp_path / "s.vrscene"), cwd=tmp_path)
    assert code == 2 and message.split("'")[-2 if "'" in message else 0] in err and "Traceback" not in out + err


def test_a_deep_but_valid_toml_table_is_no_recursion_error(tmp_path: Path) -> None:
    (tmp_path / "vrtool.toml").write_text("[lint.options.VR305" + ".a" * 5000 + "]\nb = 1\n")
    with pytest.raises(ConfigError, match="has no option 'a'"):
        lint_config.discover(str(tmp_path))


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs on this system")
def test_a_config_that_is_a_fifo_is_refused_without_blocking(tmp_path: Path) -> None:
    fifo = tmp_path / "vrtool.toml"
    os.mkfifo(fifo)
    with pytest.raises(ConfigError, match="is a FIFO, not a regular file"):
        lint_config.load_file(fifo)          # --config: named explicitly
    (tmp_path / "s.vrscene").write_text(BAD)
    code, out, err = cli("--config", str(fifo), str(tmp_path / "s.vrscene"), cwd=tmp_path)
    assert code == 2 and f"{fifo}: is a FIFO, not a regular file" in err
