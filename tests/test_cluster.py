"""The README's "run on a real cluster" recipe, as written: a ``dask scheduler`` and a ``dask worker``
started from the command line (separate processes, loopback only), then ``vrtool convert``,
``vrtool lint`` and ``vrtool render --tiles`` with ``--scheduler tcp://...`` give the same files and
output as the same commands run locally."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("distributed")

ROOT = Path(__file__).resolve().parent.parent
FIXTURES = ROOT / "fixtures"
DASK = shutil.which("dask", path=os.path.dirname(sys.executable)) or shutil.which("dask")


def _vrtool(*args: object, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "vrtools.cli", *map(str, args)], capture_output=True, text=True,
                          env=env, timeout=300)


def _stop(proc: subprocess.Popen[bytes]) -> None:
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(5)


@pytest.fixture(scope="module")
def scheduler(tmp_path_factory: pytest.TempPathFactory):
    """``tcp://127.0.0.1:PORT`` of a scheduler and two one-thread worker processes started with the
    ``dask`` command, as the README says (a scheduler file instead of a fixed port: no clashes)."""
    if DASK is None:
        pytest.skip("the 'dask' command is not installed")
    folder = tmp_path_factory.mktemp("cluster")
    info = folder / "scheduler.json"
    logs = [open(folder / name, "wb") for name in ("scheduler.log", "worker.log")]
    sched = subprocess.Popen([DASK, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                              "--scheduler-file", str(info)], stdout=logs[0], stderr=subprocess.STDOUT)
    workers = None
    try:
        deadline = time.monotonic() + 60
        while not info.exists() or not info.read_text().strip().endswith("}"):
            if time.monotonic() > deadline or sched.poll() is not None:
                pytest.fail("the dask scheduler did not start: " + (folder / "scheduler.log").read_text())
            time.sleep(0.2)
        address = json.loads(info.read_text())["address"]
        workers = subprocess.Popen([DASK, "worker", address, "--nworkers", "2", "--nthreads", "1", "--host",
                                    "127.0.0.1", "--no-dashboard"], stdout=logs[1], stderr=subprocess.STDOUT)
        from distributed import Client
        with Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=90)
        yield address
    finally:
        if workers is not None:
            _stop(workers)
        _stop(sched)
        for log in logs:
            log.close()


def _meshes(folder: Path) -> list[Path]:
    trimesh = pytest.importorskip("trimesh")
    folder.mkdir()
    paths = []
    for k, mesh in enumerate([trimesh.creation.icosphere(3), trimesh.creation.box(), trimesh.creation.torus(1.0, 0.3)]):
        path = folder / f"mesh{k}.obj"
        mesh.export(path)
        paths.append(path)
    return paths


def test_convert_on_a_cluster_writes_the_local_files(scheduler: str, tmp_path: Path) -> None:
    inputs = _meshes(tmp_path / "in")
    local = _vrtool("convert", *inputs, tmp_path / "local", "--jobs", "1")
    assert local.returncode == 0, local.stderr
    remote = _vrtool("convert", *inputs, tmp_path / "remote", "--scheduler", scheduler)
    assert remote.returncode == 0, remote.stderr
    assert f"the Dask cluster at {scheduler}" in remote.stderr        # where the tasks ran
    for path in inputs:
        name = path.stem + ".vrmesh"
        assert (tmp_path / "remote" / name).read_bytes() == (tmp_path / "local" / name).read_bytes()
    assert sorted(os.listdir(tmp_path / "remote")) == sorted(p.stem + ".vrmesh" for p in inputs)   # no temporaries


def test_the_environment_variable_names_the_scheduler(scheduler: str, tmp_path: Path) -> None:
    inputs = _meshes(tmp_path / "in")
    env = {**os.environ, "VRTOOL_SCHEDULER": scheduler}
    done = _vrtool("convert", *inputs, tmp_path / "out", env=env)
    assert done.returncode == 0, done.stderr
    assert f"the Dask cluster at {scheduler}" in done.stderr
    assert len(list((tmp_path / "out").glob("*.vrmesh"))) == len(inputs)


def test_lint_on_a_cluster_prints_the_local_report(scheduler: str) -> None:
    folder = FIXTURES / "scenes"
    local = _vrtool("lint", folder, "--output-format", "json", "--jobs", "1")
    remote = _vrtool("lint", folder, "--output-format", "json", "--scheduler", scheduler, "-q")
    assert remote.returncode == local.returncode
    assert remote.stdout == local.stdout and json.loads(remote.stdout)


def test_a_tiled_render_on_a_cluster_is_the_local_image(scheduler: str, tmp_path: Path) -> None:
    pytest.importorskip("embreex")
    oiio = pytest.importorskip("OpenImageIO")
    scene = FIXTURES / "render" / "cornell.vrscene"
    common = ("--width", 24, "--height", 24, "--spp", 2, "--seed", 3)
    local = _vrtool("render", scene, "-o", tmp_path / "local.exr", *common, "--jobs", 1)
    assert local.returncode == 0, local.stderr
    remote = _vrtool("render", scene, "-o", tmp_path / "remote.exr", *common, "--tiles", 4, "--scheduler", scheduler)
    assert remote.returncode == 0, remote.stderr

    def pixels(path: Path) -> np.ndarray:
        inp = oiio.ImageInput.open(str(path))
        try:
            return inp.read_image(oiio.FLOAT)
        finally:
            inp.close()

    assert np.array_equal(pixels(tmp_path / "remote.exr"), pixels(tmp_path / "local.exr"))
