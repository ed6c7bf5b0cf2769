"""`vrtool convert IN... OUT/` on vrtools' executor: the same bytes with every executor, a bad file
or a task whose worker always dies fails alone, a worker killed mid-task is run again and leaves no
temporary file, Dask missing names its extra, and the scheduler can come from the environment."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Callable, Iterator

import numpy as np
import pytest

from vrtools.convert import batch
from vrtools.convert.batch import ConvertJob, convert_job
from vrtools.executor import ENV_VAR, LocalExecutor

from ..remote_like import RemoteLikeExecutor
from ..runner import run_vrtool

trimesh = pytest.importorskip("trimesh")

BAD_OBJ = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"          # a face naming vertex 9 of 3


# ---- meshes --------------------------------------------------------------------------------

def grid_mesh(n: int, seed: int) -> Any:
    """An n x n grid of vertices (2 (n-1)^2 triangles), a different height field per seed."""
    rng = np.random.default_rng(seed)
    x, y = np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 1, n))
    z = 0.1 * np.sin(x * rng.uniform(3, 9)) * np.cos(y * rng.uniform(3, 9))
    i = np.arange(n * n).reshape(n, n)
    a, b, c, d = i[:-1, :-1].ravel(), i[:-1, 1:].ravel(), i[1:, :-1].ravel(), i[1:, 1:].ravel()
    faces = np.concatenate([np.stack([a, b, d], 1), np.stack([a, d, c], 1)])
    return trimesh.Trimesh(np.stack([x.ravel(), y.ravel(), z.ravel()], 1), faces, process=False)


def small_inputs(folder: Path) -> list[Path]:
    """A few small meshes as OBJ and PLY, and between them one bad OBJ (``c_bad.obj``)."""
    folder.mkdir()
    meshes = {"a_box.obj": trimesh.creation.box(extents=(1, 2, 3)), "b_ball.ply": trimesh.creation.icosphere(2),
              "d_tube.obj": trimesh.creation.cylinder(0.5, 2.0, sections=24), "e_grid.ply": grid_mesh(20, 1)}
    for name, mesh in meshes.items():
        mesh.export(folder / name)
    (folder / "c_bad.obj").write_text(BAD_OBJ)
    return sorted(folder.iterdir())


def files_of(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


# ---- a Dask cluster for the module -----------------------------------------------------------

@pytest.fixture(scope="module")
def cluster() -> Iterator[Any]:
    """A LocalCluster of 2 worker processes (1 thread each) on the loopback, and a client of it."""
    distributed = pytest.importorskip("distributed")
    lc = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address="127.0.0.1:0")     # never a fixed port: a user may run a cluster
    client = distributed.Client(lc, set_as_default=False)
    try:
        yield lc, client
    finally:
        client.close()
        lc.close()


# ---- same bytes, a bad file fails alone -------------------------------------------------------

def test_every_executor_writes_the_same_bytes_and_a_bad_file_fails_alone(tmp_path: Path,
                                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("distributed")
    monkeypatch.delenv(ENV_VAR, raising=False)
    inputs = small_inputs(tmp_path / "in")
    good = [p for p in inputs if p.name != "c_bad.obj"]
    runs: dict[str, tuple[dict[str, bytes], list[str], str]] = {}
    for name, how in {"jobs1": ["--jobs", "1"], "jobs2": ["--jobs", "2"], "local2": ["--scheduler", "local:2"]}.items():
        out = tmp_path / name
        code, stdout, err = run_vrtool("convert", str(tmp_path / "in" / "*"), f"{out}/", *how)
        assert code == 2, (name, err)
        assert f"{tmp_path / 'in' / 'c_bad.obj'}:4: face 'f 1 2 9' refers to vertex 9" in err, (name, err)
        assert "1 of 5 input(s) failed" in err
        assert sorted(files_of(out)) == sorted(f"{p.stem}.vrmesh" for p in good), name
        summaries = [line.split(":")[0] for line in stdout.splitlines() if not line.startswith("  ")]
        assert summaries == [str(out / f"{p.stem}.vrmesh") for p in good], name     # in input order
        runs[name] = (files_of(out), summaries, err)
    reference = runs["jobs1"][0]
    for name, (written, _, _) in runs.items():
        assert written == reference, f"{name} wrote other bytes than --jobs 1"
    assert "running on a local Dask cluster" in runs["local2"][2]


def test_json_names_the_error_and_no_retry(tmp_path: Path) -> None:
    small_inputs(tmp_path / "in")
    code, stdout, _ = run_vrtool("convert", str(tmp_path / "in" / "*"), f"{tmp_path / 'out'}/", "--jobs", "2",
                                 "--format", "ply", "--json")
    data = json.loads(stdout)
    assert code == 2 and data["retried"] == []
    assert [Path(r["output"]).name for r in data["results"]] == ["a_box.ply", "b_ball.ply", "d_tube.ply", "e_grid.ply"]
    assert len(data["errors"]) == 1 and "c_bad.obj:4:" in data["errors"][0]


def test_two_inputs_writing_one_output_are_refused(tmp_path: Path) -> None:
    (tmp_path / "a.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    trimesh.creation.box().export(tmp_path / "a.ply")
    code, _, err = run_vrtool("convert", tmp_path / "a.obj", tmp_path / "a.ply", f"{tmp_path / 'out'}/")
    assert code == 2 and "would both be converted to" in err and "a.vrmesh" in err
    assert list((tmp_path / "out").iterdir()) == []


# ---- a task whose worker always dies fails alone ------------------------------------------------

def _dies_on_b(job: ConvertJob) -> Any:
    """The batch's task, except that converting ``b.obj`` kills its worker process, every time."""
    if Path(job.inputs[0]).name == "b.obj":
        os._exit(17)
    return convert_job(job)


def test_a_task_whose_worker_always_dies_fails_alone(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(ENV_VAR, raising=False)
    monkeypatch.setattr(batch, "convert_job", _dies_on_b)     # run_batch sends it to the workers by name
    folder = tmp_path / "in"
    folder.mkdir()
    for name in ("a", "b", "c"):
        trimesh.creation.box().export(folder / f"{name}.obj")
    code, stdout, err = run_vrtool("convert", str(folder / "*.obj"), f"{tmp_path / 'out'}/", "--jobs", "2",
                                   "--json")
    assert code == 2, err
    data = json.loads(stdout)
    assert [Path(r["output"]).name for r in data["results"]] == ["a.vrmesh", "c.vrmesh"]
    [message] = data["errors"]
    assert message.startswith(f"{folder / 'b.obj'}: not converted: the worker process running it died"), message
    assert message in err
    assert sorted(os.listdir(tmp_path / "out")) == ["a.vrmesh", "c.vrmesh"]


def _output_vanishes(job: ConvertJob) -> Any:
    """The batch's task, except that the output disappears afterwards, as when a worker of a remote
    scheduler writes to a disk the client does not see."""
    outcome = convert_job(job)
    os.remove(job.output)
    return outcome


def test_an_output_missing_after_the_batch_is_an_error(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(ENV_VAR, raising=False)
    monkeypatch.setattr(batch, "convert_job", _output_vanishes)
    folder = tmp_path / "in"
    folder.mkdir()
    for name in ("a", "b"):
        trimesh.creation.box().export(folder / f"{name}.obj")
    code, _, err = run_vrtool("convert", str(folder / "*.obj"), f"{tmp_path / 'out'}/", "--jobs", "2")
    assert code == 2
    for name in ("a", "b"):
        assert f"vrtool: {tmp_path / 'out' / name}.vrmesh: a worker reported writing it, but it does not exist here" \
            in err
    assert "2 output(s) missing" in err


def test_stale_temporaries_of_jobs_run_again_are_removed_and_nothing_else(tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    job = ConvertJob(("m1.ply",), str(out / "m1.vrmesh"), batch.ConvertOptions())
    stale = [".m1.vrmesh.abcd1234.tmp", ".m1_0001.vrmesh.zz_9zz99.tmp", ".m1.vrmesh.0123abcd.orig"]
    kept = ["m1.vrmesh", ".m2.vrmesh.abcd1234.tmp", ".m1.vrmesh.tmp", "m1.vrmesh.abcd1234.tmp"]
    for name in stale + kept:
        (out / name).write_bytes(b"x")
    assert batch.remove_stale_temporaries([batch.BatchItem(job, [], None, attempts=1)]) == []
    removed = batch.remove_stale_temporaries([batch.BatchItem(job, [], None, attempts=2)])
    assert sorted(removed) == sorted(str(out / n) for n in stale)
    assert sorted(os.listdir(out)) == sorted(kept)


# ---- a worker killed in the middle of a task --------------------------------------------------

@pytest.fixture(scope="module")
def big_batch(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, bytes]]:
    """Six meshes of 180k triangles each (a few tenths of a second to convert), and their
    conversion in this process, one after the other: the bytes every other run must write."""
    root = tmp_path_factory.mktemp("big")
    folder = root / "in"
    folder.mkdir()
    for seed in range(6):
        grid_mesh(300, seed).export(folder / f"m{seed}.ply")
    code, _, err = run_vrtool("convert", str(folder / "*.ply"), f"{root / 'reference'}/", "--jobs", "1")
    assert code == 0, err
    return folder, files_of(root / "reference")


def _parents() -> dict[int, int]:
    """pid -> parent pid of every process."""
    out = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as fh:
                    out[int(entry)] = int(fh.read().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                pass
    return out


def _descendants(pid: int) -> list[int]:
    parents = _parents()
    found, frontier = [], [pid]
    while frontier:
        kids = [p for p, pp in parents.items() if pp in frontier]
        found += kids
        frontier = kids
    return found


def _writing_into(pid: int, folder: Path) -> bool:
    """Whether process ``pid`` holds a temporary file of ``folder`` open (an atomic writer at work)."""
    try:
        fds = os.listdir(f"/proc/{pid}/fd")
    except OSError:
        return False
    for fd in fds:
        try:
            target = Path(os.readlink(f"/proc/{pid}/fd/{fd}"))
        except OSError:
            continue
        if target.parent == folder and target.name.startswith(".") and target.name.endswith(".tmp"):
            return True
    return False


def _stopped(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] in "Tt"
    except OSError:
        return True     # gone


def kill_one_writer(proc: subprocess.Popen[str], out: Path, candidates: Callable[[], list[int]]) -> int | None:
    """While ``proc`` runs, SIGKILL the first candidate process caught writing into ``out``: it is
    stopped first and checked again, so the process killed is certainly in the middle of a task.
    The pid killed, or None when the batch ended first."""
    while proc.poll() is None:
        for pid in candidates():
            if not _writing_into(pid, out):
                continue
            try:
                os.kill(pid, signal.SIGSTOP)
                deadline = time.monotonic() + 5
                while not _stopped(pid) and time.monotonic() < deadline:
                    time.sleep(0.001)
                if _writing_into(pid, out):
                    os.kill(pid, signal.SIGKILL)
                    return pid
                os.kill(pid, signal.SIGCONT)
            except ProcessLookupError:
                pass
        time.sleep(0.002)
    return None


def vrtool_process(*args: str) -> subprocess.Popen[str]:
    env = {k: v for k, v in os.environ.items() if k != ENV_VAR}
    return subprocess.Popen([sys.executable, "-m", "vrtools.cli", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)


@pytest.mark.parametrize("where", ["processes", "dask"])
def test_a_worker_killed_mid_task_is_run_again_and_leaves_no_temporary(
        where: str, big_batch: tuple[Path, dict[str, bytes]], tmp_path: Path, request: pytest.FixtureRequest) -> None:
    folder, reference = big_batch
    if where == "dask":
        cluster, client = request.getfixturevalue("cluster")
        client.wait_for_workers(2, timeout=60)
        how = ["--scheduler", cluster.scheduler_address]
    else:
        how = ["--jobs", "2"]
    for attempt in range(3):       # again only if the batch ended before a worker was caught writing
        out = tmp_path / f"out{attempt}"
        out.mkdir()
        proc = vrtool_process("convert", str(folder / "*.ply"), f"{out}/", *how, "--json")
        if where == "dask":
            pids = sorted(client.run(os.getpid).values())
            candidates: Callable[[], list[int]] = lambda: pids            # noqa: E731
        else:
            candidates = lambda: _descendants(proc.pid)                    # noqa: E731
        try:
            killed = kill_one_writer(proc, out, candidates)
            stdout, stderr = proc.communicate(timeout=300)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.communicate()
        if killed is not None:
            break
    else:
        pytest.fail("no worker was ever caught writing an output in three batches")
    assert proc.returncode == 0, stderr
    assert files_of(out) == reference           # every output, byte for byte, and nothing else (no .tmp)
    data = json.loads(stdout)
    assert data["errors"] == [] and len(data["results"]) == len(reference)
    assert data["retried"], "the killed worker's task was not reported run again"
    inputs = {str(p) for p in folder.iterdir()}
    for entry in data["retried"]:
        assert entry["input"] in inputs and entry["attempts"] >= 2
        assert f"note: {entry['input']} was converted again after a worker process died" in stderr


# ---- which executor: the environment, bad values, Dask missing ---------------------------------

def test_a_bad_scheduler_in_the_environment_is_a_usage_error(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    small_inputs(tmp_path / "in")
    monkeypatch.setenv(ENV_VAR, "nowhere")
    code, _, err = run_vrtool("convert", str(tmp_path / "in" / "*"), f"{tmp_path / 'out'}/")
    assert code == 2 and "$VRTOOL_SCHEDULER: unknown scheduler 'nowhere'" in err


def test_the_scheduler_comes_from_the_environment(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                  cluster: Any) -> None:
    lc, client = cluster
    client.wait_for_workers(2, timeout=60)
    small_inputs(tmp_path / "in")
    (tmp_path / "in" / "c_bad.obj").unlink()
    monkeypatch.setenv(ENV_VAR, lc.scheduler_address)
    code, _, err = run_vrtool("convert", str(tmp_path / "in" / "*"), f"{tmp_path / 'out'}/")
    assert code == 0, err
    assert f"running on the Dask cluster at {lc.scheduler_address}" in err
    assert len(os.listdir(tmp_path / "out")) == 4


@pytest.mark.parametrize("value", ["nowhere", "local:0", "ftp://host:1"])
def test_a_bad_scheduler_is_a_usage_error(tmp_path: Path, value: str) -> None:
    small_inputs(tmp_path / "in")
    code, _, err = run_vrtool("convert", str(tmp_path / "in" / "*"), f"{tmp_path / 'out'}/", "--scheduler", value)
    assert code == 2 and "--scheduler" in err and value in err


def test_dask_missing_names_the_extra(tmp_path: Path) -> None:
    blocker = tmp_path / "blocker" / "distributed"
    blocker.mkdir(parents=True)
    (blocker / "__init__.py").write_text("raise ImportError('distributed is blocked by this test')\n")
    small_inputs(tmp_path / "in")
    env = {**{k: v for k, v in os.environ.items() if k != ENV_VAR},
           "PYTHONPATH": os.pathsep.join([str(blocker.parent), os.environ.get("PYTHONPATH", "")])}
    r = subprocess.run([sys.executable, "-m", "vrtools.cli", "convert", str(tmp_path / "in" / "*"),
                        f"{tmp_path / 'out'}/", "--scheduler", "local:2"], capture_output=True, text=True, env=env,
                       timeout=120)
    assert r.returncode == 2, r.stderr
    assert "pip install 'vrtools[dask]'" in r.stderr and "Traceback" not in r.stderr


def test_a_remote_clusters_workers_get_absolute_paths(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from vrtools.convert.batch import convert_batch, missing_outputs
    trimesh = pytest.importorskip("trimesh")
    (tmp_path / "in").mkdir()
    trimesh.creation.box().export(tmp_path / "in" / "box.obj")
    monkeypatch.chdir(tmp_path)
    with RemoteLikeExecutor(1) as ex:
        items = convert_batch(ex, ["in/box.obj"], "out")
    job = RemoteLikeExecutor.seen[0]
    assert os.path.isabs(job.inputs[0]) and os.path.isabs(job.output)
    assert job.output == str(tmp_path / "out" / "box.vrmesh")
    assert all(item.ok for item in items) and not missing_outputs(items)
    with LocalExecutor(1) as ex:                     # a local one keeps the paths as given
        assert convert_batch(ex, ["in/box.obj"], "out")[0].job.output == os.path.join("out", "box.vrmesh")


def test_one_conversion_says_jobs_and_scheduler_do_not_apply(tmp_path: Path) -> None:
    trimesh.creation.box().export(tmp_path / "box.obj")
    code, _, err = run_vrtool("convert", tmp_path / "box.obj", tmp_path / "box.vrmesh", "--scheduler", "local:2")
    assert code == 0 and "--jobs and --scheduler apply to batches" in err and (tmp_path / "box.vrmesh").exists()
    code, _, err = run_vrtool("convert", tmp_path / "box.obj", tmp_path / "b2.vrmesh")
    assert code == 0 and "apply to batches" not in err
