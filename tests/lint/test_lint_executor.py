"""`vrtool lint` on vrtools' executor: worker processes and a Dask cluster print what linting in
this process prints (JSON, SARIF, text, GitHub, --statistics), in the same order, with the same
exit code; an unreadable file stays unreadable, an included file stays part of its root, a worker
dying on a file fails that file alone, --fix stays in this process, Dask missing names its extra."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any, Iterator

import pytest

from vrtools.executor import ENV_VAR, LocalExecutor
from vrtools.lint import LintConfig, lint_paths
from vrtools.lint import run as lint_run
from vrtools.lint.config import ConfigResolver
from vrtools.lint.run import LintJob, lint_task, worth_a_pool

from ..conftest import CORPUS, FIXTURES
from ..remote_like import RemoteLikeExecutor
from ..runner import run_vrtool

SCENES = FIXTURES / "scenes"       # valid and invalid scenes: an unreadable one, and includes


def folders() -> list[str]:
    """The fixtures' scenes, and the real-world corpus when it is there."""
    found = [str(SCENES)]
    if (CORPUS / "vrscene").is_dir():
        found.append(str(CORPUS / "vrscene"))
    return found


@pytest.fixture(autouse=True)
def _no_scheduler_from_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(ENV_VAR, raising=False)


def test_the_inputs_hold_what_the_comparison_needs() -> None:
    run = lint_paths(folders(), ConfigResolver())
    assert [Path(u.path).name for u in run.unreadable] == ["not_utf8.vrscene"]
    assert len(run.files) < len(run.inputs) - len(run.unreadable)      # included files are part of a root
    assert any(run.diagnostics.end(d) is not None for d in run.diagnostics)   # ends to carry over


@pytest.mark.parametrize("how", [["--jobs", "2"], ["--scheduler", "local:2"]], ids=["jobs2", "local2"])
@pytest.mark.parametrize("fmt", ["json", "sarif"])
def test_workers_and_dask_print_what_this_process_prints(fmt: str, how: list[str]) -> None:
    if "--scheduler" in how:
        pytest.importorskip("distributed")
    here = run_vrtool("lint", "--output-format", fmt, "--jobs", "1", *folders())
    assert here[0] == 2 and "not_utf8.vrscene" in here[1]           # the unreadable file is in the report
    code, stdout, err = run_vrtool("lint", "--output-format", fmt, *how, *folders())
    assert (code, stdout) == here[:2]
    assert [line for line in err.splitlines() if not line.startswith("vrtool: running on")] == here[2].splitlines()


@pytest.mark.parametrize("args", [[], ["--statistics"], ["--output-format", "github"], ["--fail-on", "info"]],
                         ids=["text", "statistics", "github", "fail-on"])
def test_worker_processes_print_what_this_process_prints(args: list[str]) -> None:
    assert run_vrtool("lint", *args, "--jobs", "2", *folders()) == run_vrtool("lint", *args, "--jobs", "1", *folders())


def test_the_library_run_is_the_same_on_an_executor() -> None:
    here = lint_paths(folders(), ConfigResolver())
    with LocalExecutor(2) as ex:
        there = lint_paths(folders(), ConfigResolver(), executor=ex)
    assert there.inputs == here.inputs and [f.path for f in there.files] == [f.path for f in here.files]
    assert list(there.diagnostics) == list(here.diagnostics)
    assert [there.diagnostics.end(d) for d in there.diagnostics] == [here.diagnostics.end(d) for d in here.diagnostics]
    assert [str(u) for u in there.unreadable] == [str(u) for u in here.unreadable]
    assert there.exit_code() == here.exit_code()
    assert all(f.result.scene is None for f in there.files)          # the scenes stayed in the workers
    fixable = [d for d in there.diagnostics if d.fix is not None]
    if fixable:
        with pytest.raises(RuntimeError, match="worker process"):
            fixable[0].fix.apply()


def test_a_configuration_sent_to_a_worker_selects_the_registry_s_rules(tmp_path: Path) -> None:
    scene = tmp_path / "s.vrscene"
    scene.write_text("// vrtool: noqa VR301\nRenderView v {\n  fov=0.8;\n}\n")      # an unused suppression
    cfg = LintConfig()
    cfg.rules_for(str(scene))                   # fills the configuration's cache of rules
    [code] = [d.code for d in lint_task(LintJob(str(scene), cfg)).result.diagnostics if d.code == "VR901"]
    import pickle
    assert [d.code for d in lint_task(pickle.loads(pickle.dumps(LintJob(str(scene), cfg)))).result.diagnostics
            if d.code == "VR901"] == [code]


# ---- a worker dying on one file ----------------------------------------------------------------

def _dies_on_payloads(job: LintJob) -> Any:
    """The lint task, except that linting ``payloads.vrscene`` kills its worker process."""
    if Path(job.path).name == "payloads.vrscene":
        os._exit(17)
    return lint_task(job)


def test_a_worker_dying_on_a_file_fails_that_file_alone(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(lint_run, "lint_task", _dies_on_payloads)      # sent to the workers by name
    code, stdout, err = run_vrtool("lint", "--output-format", "json", "--jobs", "2", str(SCENES / "valid"))
    monkeypatch.undo()
    here = json.loads(run_vrtool("lint", "--output-format", "json", "--jobs", "1", str(SCENES / "valid"))[1])
    assert code == 2
    entries = json.loads(stdout)
    [lost] = [e for e in entries if e["kind"] == "unreadable"]
    assert Path(lost["path"]).name == "payloads.vrscene" and "worker process" in lost["message"]
    assert lost["message"] in err
    assert [e for e in entries if e["kind"] == "finding"] == \
        [e for e in here if not e["path"].endswith("payloads.vrscene")]


# ---- fixes stay here; the default; which executor ----------------------------------------------

def test_fix_with_jobs_runs_in_this_process_and_agrees(tmp_path: Path) -> None:
    results = []
    for jobs in ("1", "2"):
        tree = tmp_path / f"t{jobs}"
        shutil.copytree(SCENES / "valid", tree)
        code, stdout, _ = run_vrtool("lint", "--fix", "--unsafe-fixes", "--jobs", jobs, ".", cwd=tree)
        results.append((code, stdout, {p.relative_to(tree): p.read_bytes() for p in sorted(tree.rglob("*"))
                                       if p.is_file()}))
    assert results[0] == results[1]


def test_small_inputs_stay_in_this_process_by_default(tmp_path: Path) -> None:
    files = lint_run.scene_files(folders())
    assert not worth_a_pool(files[:1], min_bytes=0)                    # one file: never a pool
    assert not worth_a_pool(files, min_bytes=sum(os.path.getsize(f) for f in files) + 1)
    assert worth_a_pool(files, min_bytes=sum(os.path.getsize(f) for f in files))
    assert not worth_a_pool(lint_run.scene_files([str(SCENES)]))       # the fixtures: a few kB


@pytest.mark.parametrize("value", ["nowhere", "local:x"])
def test_a_bad_scheduler_is_a_usage_error(value: str) -> None:
    code, _, err = run_vrtool("lint", "--scheduler", value, str(SCENES / "valid"))
    assert code == 2 and "--scheduler" in err and value in err


def test_a_bad_scheduler_in_the_environment_is_honoured(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(ENV_VAR, "nowhere")
    code, _, err = run_vrtool("lint", str(SCENES / "valid"))
    assert code == 2 and "$VRTOOL_SCHEDULER: unknown scheduler 'nowhere'" in err
    code, _, _ = run_vrtool("lint", "--exit-zero", str(SCENES / "valid" / "crlf.vrscene"))    # one file: here
    assert code == 0


@pytest.fixture(scope="module")
def blocked_dask(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, str]]:
    """An environment in which ``import distributed`` fails."""
    root = tmp_path_factory.mktemp("blocker")
    (root / "distributed").mkdir()
    (root / "distributed" / "__init__.py").write_text("raise ImportError('distributed is blocked by this test')\n")
    yield {**{k: v for k, v in os.environ.items() if k != ENV_VAR},
           "PYTHONPATH": os.pathsep.join([str(root), os.environ.get("PYTHONPATH", "")])}


def test_dask_missing_names_the_extra(blocked_dask: dict[str, str]) -> None:
    r = subprocess.run([sys.executable, "-m", "vrtools.cli", "lint", "--scheduler", "local:2", str(SCENES / "valid")],
                       capture_output=True, text=True, env=blocked_dask, timeout=120)
    assert r.returncode == 2, r.stderr
    assert "pip install 'vrtools[dask]'" in r.stderr and "Traceback" not in r.stderr


def test_a_remote_clusters_workers_get_absolute_paths(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from vrtools.lint.run import lint_paths
    (tmp_path / "s").mkdir()
    for name in ("a", "b"):
        (tmp_path / "s" / f"{name}.vrscene").write_text("SettingsOutput {\n  img_width=64;\n}\n")
    monkeypatch.chdir(tmp_path)
    with RemoteLikeExecutor(1) as ex:
        run = lint_paths(["s"], executor=ex)
    assert [job.path for job in RemoteLikeExecutor.seen] == [str(tmp_path / "s" / "a.vrscene"), str(tmp_path / "s" / "b.vrscene")]
    assert len(run.files) == 2 and not run.unreadable
