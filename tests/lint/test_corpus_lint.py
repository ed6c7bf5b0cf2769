"""Invariants that hold for every real V-Ray export in ../shared/corpus (and for the ones nobody here
has seen): V-Ray wrote and rendered these files, so

- no error-severity finding from any rule, linted alone or as a folder (as ``vrtool lint`` does),
  and ``lint_paths`` on the folder gives the CLI's findings;
- ``--fix`` and ``--fix --unsafe-fixes`` never fail, converge (a second run changes nothing), and
  leave files ``vrtool verify`` accepts;
- safe fixes delete no parameter and no plugin (V-Ray reads what V-Ray wrote).

No list of expected codes per file: the corpus grows, and these must hold on any real export.
"""

from __future__ import annotations

import collections
import json
import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner

import vrtools
from vrtools.cli import main
from vrtools.lint import LintConfig, lint_file, lint_paths
from vrtools.lint.report import as_json

from ..conftest import CORPUS, corpus_files, needs_corpus

pytestmark = needs_corpus
SCENES = corpus_files("vrscene", "*.vrscene")


def _errors(diagnostics) -> list[str]:
    return [str(d) for d in diagnostics if d.severity.value == "error"]


def test_no_error_on_any_real_export_linted_alone(capsys: pytest.CaptureFixture[str]) -> None:
    counts: collections.Counter[str] = collections.Counter()
    errors = []
    for path in SCENES:
        result = lint_file(str(path), LintConfig(select=["ALL"]))
        counts.update(f"{d.severity.value} {d.code}" for d in result.diagnostics)
        errors += _errors(result.diagnostics)
    with capsys.disabled():
        print("\ncorpus lint findings per severity and rule:", dict(sorted(counts.items())))
    assert errors == []


def test_the_corpus_folder_lints_with_exit_0_and_the_library_agrees() -> None:
    r = CliRunner().invoke(main, ["lint", "--select", "ALL", "--output-format", "json", str(CORPUS / "vrscene")])
    assert r.exit_code == 0, r.output[-3000:]
    run = lint_paths(CORPUS / "vrscene", LintConfig(select=["ALL"]))
    assert run.unreadable == [] and run.exit_code() == 0
    assert json.loads(r.stdout) == json.loads(as_json(run.diagnostics))


def _params(root: Path) -> set[tuple[str, str, str]]:
    """(file, plugin, parameter) of every parameter of every file below ``root``."""
    out = set()
    for path in root.rglob("*.vrscene"):
        scene = vrtools.load(path, follow_includes=False, recover=True)
        for plugin in scene.live_plugins():
            out.update((str(path.relative_to(root)), plugin.label, e.param.name) for e in plugin.entries())
    return out


@pytest.mark.parametrize("unsafe", [False, True], ids=["fix", "unsafe-fixes"])
def test_fixes_converge_verify_and_never_raise(tmp_path: Path, unsafe: bool) -> None:
    root = tmp_path / "vrscene"
    shutil.copytree(CORPUS / "vrscene", root)
    before = _params(root)
    args = ["lint", "--select", "ALL", "--fix", "--exit-zero", "-q", *(["--unsafe-fixes"] if unsafe else [])]
    first = CliRunner().invoke(main, [*args, str(root)])
    assert first.exit_code == 0, first.output[-3000:]
    after_first = {p.read_bytes() for p in sorted(root.rglob("*.vrscene"))}
    second = CliRunner().invoke(main, [*args, str(root)])
    assert second.exit_code == 0, second.output[-3000:]
    assert {p.read_bytes() for p in sorted(root.rglob("*.vrscene"))} == after_first, "a second --fix changed files"
    verify = CliRunner().invoke(main, ["verify", *map(str, sorted(root.rglob("*.vrscene")))])
    assert verify.exit_code == 0, verify.output[-3000:]
    if not unsafe:
        assert before - _params(root) == set(), "a safe fix deleted parameters V-Ray wrote"
