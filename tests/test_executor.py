"""The executor: local processes and Dask give the same ordered results; a failing or crashing task
fails alone; a worker killed mid-task is retried elsewhere; Dask missing names its extra."""

from __future__ import annotations

import os
import pickle
import sys
import threading
import time
from importlib.util import find_spec
from pathlib import Path
from typing import Any, Iterator

import pytest

from vrtools.executor import (CHUNK_SECONDS, CHUNKS_PER_SLOT, ENV_VAR, LOCAL_CLUSTER_CONFIG, MAX_CHUNK,
                              PROBES_PER_SLOT, DaskExecutor, Executor, LocalExecutor, SchedulerError, TaskFailed,
                              chunk_limit, chunk_sizes, executor_for)

HAVE_DASK = find_spec("distributed") is not None
needs_dask = pytest.mark.skipif(not HAVE_DASK, reason="distributed is not installed (pip install 'vrtools[dask]')")


# ---- task functions: module level, so that worker processes import them by name ------------

def _square_late(arg: tuple[int, int]) -> int:
    """``i * i``, the earlier items finishing last (so completion order is not input order)."""
    i, n = arg
    time.sleep(0.005 * (n - i))
    return i * i


def _fail_on_three(i: int) -> int:
    if i == 3:
        raise ValueError(f"item {i} is bad")
    return i + 100


def _lock_on_one(i: int) -> Any:
    """Item 1 returns what cannot be pickled back to the client."""
    return threading.Lock() if i == 1 else i


def _crash(arg: tuple[str, str, int]) -> int:
    """``ok``: returns; ``once``: kills its own process the first time (the marker file says it ran
    before); ``always``: kills its process every time."""
    mode, marker, value = arg
    if mode == "once" and not os.path.exists(marker):
        Path(marker).touch()
        os._exit(17)
    if mode == "always":
        os._exit(17)
    return value * 2


def _wait_for(arg: tuple[int, str]) -> bool:
    """Item 0 returns at once; the others wait (10 s at most) for the file the test creates after
    it has received result 0, so the batch can only end well if results stream."""
    i, go = arg
    if i == 0:
        return True
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        if os.path.exists(go):
            return True
        time.sleep(0.01)
    return False


def _size(arg: tuple[int, bytes]) -> tuple[int, int, int]:
    i, blob = arg
    return i, len(blob), blob[i]


def _pid_then_sleep(arg: tuple[int, float]) -> int:
    i, seconds = arg
    if i > 0:
        time.sleep(seconds)     # ended by the executor before this (local pool)
    return os.getpid()


# ---- fixtures ------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def cluster() -> Iterator[Any]:
    """A real LocalCluster (worker processes, loopback, 2 workers of 1 thread), reached by address."""
    if not HAVE_DASK:
        pytest.skip("distributed is not installed (pip install 'vrtools[dask]')")
    from distributed import LocalCluster
    lc = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address="127.0.0.1:0")
    try:
        yield lc
    finally:
        lc.close()


@pytest.fixture
def tcp(cluster: Any) -> Iterator[DaskExecutor]:
    """An executor on the cluster through the tcp:// path, with both workers up."""
    assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
    with executor_for(cluster.scheduler_address) as ex:
        assert isinstance(ex, DaskExecutor)
        ex.client.wait_for_workers(2, timeout=30)
        yield ex


KINDS = ["jobs=1", "jobs=2", pytest.param("local:2", marks=needs_dask)]


@pytest.fixture(scope="module")
def local2() -> Iterator[DaskExecutor]:
    """One ``local:2`` executor for the tests below (starting a cluster costs about a second)."""
    with executor_for("local:2") as ex:
        assert isinstance(ex, DaskExecutor)
        yield ex


@pytest.fixture
def executor(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> Iterator[Any]:
    """The executor named by the test's ``kind`` parameter, through the factory."""
    monkeypatch.delenv(ENV_VAR, raising=False)
    kind = request.param
    if kind == "local:2":
        yield request.getfixturevalue("local2")
        return
    with executor_for("processes" if kind == "jobs=1" else None, 1 if kind == "jobs=1" else 2) as ex:
        assert isinstance(ex, LocalExecutor)
        yield ex


# ---- results -------------------------------------------------------------------------------

@pytest.mark.parametrize("executor", KINDS, indirect=True)
def test_same_ordered_results(executor: Any) -> None:
    n = 8
    seen: list[tuple[int, int]] = []
    results = list(executor.map_tasks(_square_late, [(i, n) for i in range(n)],
                                      on_progress=lambda d, t: seen.append((d, t))))
    assert [r.index for r in results] == list(range(n))
    assert [r.value for r in results] == [i * i for i in range(n)]
    assert all(r.ok and not r.retried and r.attempts == 1 for r in results)
    assert [r.item for r in results] == [(i, n) for i in range(n)]
    assert seen == [(d, n) for d in range(1, n + 1)]


@pytest.mark.parametrize("executor", KINDS, indirect=True)
def test_exception_fails_only_that_task(executor: Any) -> None:
    results = list(executor.map_tasks(_fail_on_three, range(6)))
    bad = results[3]
    assert not bad.ok and bad.value is None and bad.attempts == 1
    assert bad.error is not None and bad.error.type == "ValueError"
    assert bad.error.message == "item 3 is bad" and str(bad.error) == "ValueError: item 3 is bad"
    assert "_fail_on_three" in bad.error.traceback and not bad.error.worker_lost
    with pytest.raises(TaskFailed, match="item 3 is bad"):
        bad.unwrap()
    assert [r.unwrap() for r in results if r.index != 3] == [100, 101, 102, 104, 105]


@pytest.mark.parametrize("executor", KINDS[1:], indirect=True)   # in-process nothing is pickled
def test_result_that_cannot_be_sent_back_fails_its_task(executor: Any) -> None:
    results = list(executor.map_tasks(_lock_on_one, range(3)))
    assert [r.value for r in results] == [0, None, 2]
    error = results[1].error
    assert error is not None and error.type == "TypeError" and "pickle" in error.message


@pytest.mark.parametrize("executor", KINDS[1:], indirect=True)   # in-process, item 1 would wait for itself
def test_results_stream_in_order(executor: Any, tmp_path: Path) -> None:
    go = tmp_path / "go"
    stream = executor.map_tasks(_wait_for, [(i, str(go)) for i in range(2)])
    first = next(stream)                  # must come while item 1 is still waiting
    assert first.index == 0 and first.value is True
    go.touch()
    rest = list(stream)
    assert [(r.index, r.value) for r in rest] == [(1, True)]


@pytest.mark.parametrize("executor", KINDS, indirect=True)
def test_shared_object_reaches_every_task(executor: Any) -> None:
    blob = bytes(range(256)) * 64
    handle = executor.shared(blob)
    assert len(pickle.dumps(handle)) < 200          # a task carries the token, never the bytes
    results = [r.unwrap() for r in executor.map_tasks(_size, [(i, handle) for i in range(5)])]
    again = [r.unwrap() for r in executor.map_tasks(_size, [(7, handle)])]   # a second batch reuses it
    assert results == [(i, len(blob), i) for i in range(5)] and again == [(7, len(blob), 7)]


def test_shared_handle_of_another_executor_is_refused() -> None:
    with LocalExecutor(1) as a, LocalExecutor(1) as b:
        handle = a.shared(b"x")
        with pytest.raises(LookupError, match="another executor"):
            b.map_tasks(_size, [(0, handle)])


# ---- the factory and its errors ----------------------------------------------------------

def test_factory_reads_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(ENV_VAR, "processes")
    with executor_for(None, 3) as ex:
        assert isinstance(ex, LocalExecutor) and isinstance(ex, Executor)
        assert ex.slots == 3 and ex.dashboard_link is None and ex.describe() == "3 local processes"
        assert list(ex.map_tasks(_fail_on_three, [])) == []        # nothing to do: no pool started
    monkeypatch.setenv(ENV_VAR, "nowhere")
    with pytest.raises(ValueError, match="unknown scheduler 'nowhere'"):
        executor_for(None, None)
    monkeypatch.delenv(ENV_VAR)
    with executor_for(None, None) as ex:
        assert isinstance(ex, LocalExecutor) and ex.slots >= 1


@pytest.mark.parametrize("text, message", [("local:0", "local:N"), ("local:x", "local:N"),
                                           ("http://host:1", "tcp://HOST:PORT")])
def test_bad_scheduler_is_a_value_error(text: str, message: str, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)      # said before Dask is even looked for
    with pytest.raises(ValueError, match=message):
        executor_for(text, None)


def test_bad_arguments() -> None:
    with pytest.raises(ValueError, match="jobs"):
        LocalExecutor(0)
    with LocalExecutor(1) as ex:
        with pytest.raises(TypeError, match="module-level"):
            ex.map_tasks(lambda x: x, [1])
        with pytest.raises(ValueError, match="retries"):
            ex.map_tasks(_fail_on_three, [1], retries=-1)
        assert [r.worker for r in ex.map_tasks(_fail_on_three, [1])] == ["in-process"]
    with pytest.raises(RuntimeError, match="closed"):
        ex.map_tasks(_fail_on_three, [1])


def test_missing_extra_names_it(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)      # `import distributed` fails
    with pytest.raises(ModuleNotFoundError) as info:
        executor_for("local:2", None)
    assert "pip install 'vrtools[dask]'" in str(info.value) and info.value.name == "distributed"
    from vrtools.cli import missing_extra_message
    assert "vrtools[dask]" in (missing_extra_message(info.value) or "")
    with executor_for(None, 1) as ex:        # the local executor does not need it
        assert [r.value for r in ex.map_tasks(_fail_on_three, [0])] == [100]


@needs_dask
def test_unreachable_scheduler() -> None:
    import socket
    with socket.socket() as s:                 # a free loopback port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with pytest.raises(SchedulerError, match=f"cannot reach the Dask scheduler at 'tcp://127.0.0.1:{port}'"):
        DaskExecutor(f"127.0.0.1:{port}", connect_timeout=1)


# ---- a real cluster through its tcp:// address ---------------------------------------------

@needs_dask
def test_tcp_cluster(tcp: DaskExecutor, cluster: Any) -> None:
    assert tcp.slots == 2
    assert (tcp.dashboard_link or "").startswith("http://127.0.0.1:")
    assert cluster.scheduler_address in tcp.describe()
    results = list(tcp.map_tasks(_square_late, [(i, 6) for i in range(6)]))
    assert [r.value for r in results] == [i * i for i in range(6)]
    assert {r.worker for r in results} <= set(tcp.client.nthreads())


@needs_dask
def test_killed_worker_is_retried_elsewhere(tcp: DaskExecutor, tmp_path: Path) -> None:
    marker = str(tmp_path / "ran-once")
    items = [("ok", "", 1), ("once", marker, 2), ("ok", "", 3), ("ok", "", 4)]
    results = list(tcp.map_tasks(_crash, items, retries=1))
    assert [r.value for r in results] == [2, 4, 6, 8]
    once = results[1]
    assert once.ok and once.retried and once.attempts == 2
    # a task that finished on the killed worker before its result was fetched is computed again:
    # under load that can happen to a neighbour, never more than once (one worker was killed once)
    assert all(r.ok and r.attempts <= 2 for r in results if r.index != 1)


@needs_dask
def test_task_that_always_kills_its_worker_fails_alone(tcp: DaskExecutor) -> None:
    items = [("ok", "", 1), ("always", "", 2), ("ok", "", 3), ("ok", "", 4), ("ok", "", 5)]
    results = list(tcp.map_tasks(_crash, items, retries=1))
    bad = results[1]
    assert not bad.ok and bad.error is not None and bad.error.worker_lost
    assert bad.error.type == "WorkerLost" and bad.attempts >= 2   # under load a crash beside it may add one
    assert "died, on each of its" in bad.error.message
    assert [r.value for r in results if r.index != 1] == [2, 6, 8, 10]
    tcp.client.wait_for_workers(2, timeout=30)      # the nannies have started new workers


@needs_dask
def test_no_retries_means_one_start(tcp: DaskExecutor, tmp_path: Path) -> None:
    """The scheduler would run the task again (its allowed-failures is 3): the executor refuses."""
    items = [("once", str(tmp_path / "ran-once"), 1), ("ok", "", 2)]
    results = list(tcp.map_tasks(_crash, items, retries=0))
    bad = results[0]
    assert not bad.ok and bad.error is not None and bad.error.worker_lost and bad.attempts == 1
    assert "died, on its only attempt" in bad.error.message
    assert results[1].value == 4
    tcp.client.wait_for_workers(2, timeout=30)


# ---- a Dask batch cut into chunks ------------------------------------------------------------

@pytest.mark.parametrize("total, slots", [(1, 2), (7, 2), (40, 2), (200, 2), (1000, 100), (5, 1)])
def test_chunks_cover_the_batch_largest_first(total: int, slots: int) -> None:
    sizes = chunk_sizes(total, slots)
    assert sum(sizes) == total and all(s >= 1 for s in sizes)
    assert sizes == sorted(sizes, reverse=True)                    # large first, single items last
    assert sizes[0] == min(MAX_CHUNK, max(1, total // (slots * CHUNKS_PER_SLOT)))
    assert sizes[-1] == 1
    if total >= slots * CHUNKS_PER_SLOT * MAX_CHUNK * 2:
        assert len(sizes) < total / 4                              # the per-task cost is paid per chunk


@needs_dask
def _settings(keys: list[str]) -> list[Any]:
    import dask
    return [dask.config.get(k) for k in keys]


@needs_dask
def test_local_cluster_runs_with_its_quiet_settings(local2: DaskExecutor, cluster: Any) -> None:
    """The local:N cluster's workers run with LOCAL_CLUSTER_CONFIG (no stack sampler, slower health
    checks: the cluster's own processes share the cores with its workers); a cluster given by
    address keeps its own settings. (The scheduler runs in this process and read them as it
    started; this process's configuration is left as it was.)"""
    import dask
    keys = sorted(LOCAL_CLUSTER_CONFIG)
    want = [LOCAL_CLUSTER_CONFIG[k] for k in keys]
    on_workers = local2.client.run(_settings, keys)
    assert len(on_workers) == 2 and all(v == want for v in on_workers.values())
    assert _settings(keys) != want                       # this process's own configuration is untouched
    assert dask.config.get("distributed.worker.profile.enabled") is True
    with executor_for(cluster.scheduler_address) as ex:
        assert all(v != want for v in ex.client.run(_settings, keys).values())


def test_no_chunks_without_a_retry(local2: DaskExecutor) -> None:
    """With one attempt a lost chunk would leave its other items none: every item is its own task."""
    results, tasks = _task_count(local2, _crash, [("ok", "", k) for k in range(40)], retries=0)
    assert [r.value for r in results] == [2 * k for k in range(40)] and tasks == 40


def test_chunks_hold_what_fits_in_their_time() -> None:
    assert chunk_limit([]) == 1                                   # nothing measured: no chunks
    assert chunk_limit([0.001] * 4) == MAX_CHUNK
    assert chunk_limit([CHUNK_SECONDS / 3] * 4) == 3
    assert chunk_limit([2.0, 3.0, 0.001]) == 1                    # frames: one a task
    assert chunk_sizes(40, 2, most=3)[0] == 3 and chunk_sizes(40, 2, most=1) == [1] * 40


def _expected_tasks(total: int, slots: int, limit: int = MAX_CHUNK) -> int:
    probes = PROBES_PER_SLOT * slots
    return probes + len(chunk_sizes(total - probes, slots, limit))


def _sleep_then(arg: tuple[float, int]) -> int:
    seconds, value = arg
    time.sleep(seconds)
    return value


@pytest.fixture
def full_chunks(monkeypatch: pytest.MonkeyPatch) -> None:
    """Chunks of MAX_CHUNK items whatever the probes measured: on a busy machine a trivial item
    can take 30 ms, which would make smaller chunks (the client sizes them, in this process)."""
    import vrtools.executor
    monkeypatch.setattr(vrtools.executor, "CHUNK_SECONDS", 1e6)


def _task_count(ex: DaskExecutor, fn: Any, items: list[Any], **options: Any) -> tuple[list[Any], int]:
    from distributed import get_task_stream
    with get_task_stream(client=ex.client) as stream:
        results = list(ex.map_tasks(fn, items, **options))
    return results, len([t for t in stream.data if "anchor" not in str(t.get("key"))])


@needs_dask
def test_a_large_batch_runs_as_fewer_tasks(local2: DaskExecutor, full_chunks: None) -> None:
    items = [("ok", "", k) for k in range(40)]
    results, tasks = _task_count(local2, _crash, items)
    assert [r.index for r in results] == list(range(40)) and [r.value for r in results] == [2 * k for k in range(40)]
    assert all(r.ok and r.attempts == 1 and r.worker in local2.client.nthreads() for r in results)
    assert tasks == _expected_tasks(40, 2) < 40


@needs_dask
def test_items_longer_than_a_chunk_are_never_chunked(local2: DaskExecutor) -> None:
    items = [(CHUNK_SECONDS * 1.2, k) for k in range(10)]
    results, tasks = _task_count(local2, _sleep_then, items)
    assert [r.value for r in results] == list(range(10)) and tasks == 10


@needs_dask
def test_an_item_that_kills_its_chunk_once_is_run_again_alone(tcp: DaskExecutor, tmp_path: Path,
                                                               full_chunks: None) -> None:
    marker = str(tmp_path / "ran-once")
    items = [("ok", "", k) for k in range(40)]
    items[6] = ("once", marker, 6)                 # in the first chunk after the 4 probes (items 4-7)
    results = list(tcp.map_tasks(_crash, items, retries=1))
    assert [r.value for r in results] == [2 * k for k in range(40)]
    assert results[6].ok and results[6].attempts == 2 and results[6].retried
    assert all(r.attempts <= 2 for r in results)   # the chunk's lost start counts once for its items
    tcp.client.wait_for_workers(2, timeout=30)


@needs_dask
def test_an_item_that_always_kills_its_chunk_fails_alone(tcp: DaskExecutor, full_chunks: None) -> None:
    items = [("ok", "", k) for k in range(40)]
    items[5] = ("always", "", 5)                   # in the first chunk after the probes
    results = list(tcp.map_tasks(_crash, items, retries=1))
    bad = results[5]
    assert not bad.ok and bad.error is not None and bad.error.worker_lost and bad.attempts >= 2
    assert [r.value for r in results if r.index != 5] == [2 * k for k in range(40) if k != 5]
    tcp.client.wait_for_workers(2, timeout=30)


@needs_dask
def test_chunks_carry_shared_handles(local2: DaskExecutor, full_chunks: None) -> None:
    blob = bytes(range(256)) * 16
    handle = local2.shared(blob)
    results, tasks = _task_count(local2, _size, [(i, handle) for i in range(40)])
    assert [r.unwrap() for r in results] == [(i, len(blob), i) for i in range(40)] and tasks < 40


@needs_dask
def test_a_failing_item_in_a_chunk_fails_alone(local2: DaskExecutor, full_chunks: None) -> None:
    results = list(local2.map_tasks(_fail_on_three, list(range(40))))
    assert not results[3].ok and results[3].error is not None and "item 3 is bad" in results[3].error.message
    assert [r.value for r in results if r.index != 3] == [i + 100 for i in range(40) if i != 3]


@needs_dask
def test_interrupt_closes_the_local_cluster() -> None:
    with pytest.raises(KeyboardInterrupt):
        with executor_for("local:2") as ex:
            cluster = ex._cluster
            for _ in ex.map_tasks(_pid_then_sleep, [(i, 1.0) for i in range(3)]):
                raise KeyboardInterrupt        # Ctrl-C while items 1 and 2 sleep in the workers
    assert cluster.status.name == "closed" and ex.client is None


# ---- local pool: a crashing process ---------------------------------------------------------

def test_local_pool_survives_a_crash(tmp_path: Path) -> None:
    marker = str(tmp_path / "ran-once")
    items = [("ok", "", 1), ("once", marker, 2), ("always", "", 3), ("ok", "", 4), ("ok", "", 5)]
    with LocalExecutor(2) as ex:
        results = list(ex.map_tasks(_crash, items, retries=1))
        assert [r.value for r in ex.map_tasks(_crash, [("ok", "", 9)])] == [18]   # the pool works on
    assert [r.index for r in results] == list(range(5))
    assert results[1].ok and results[1].value == 4   # retried or not depends on which task crashed beside it
    bad = results[2]
    assert not bad.ok and bad.error is not None and bad.error.worker_lost and bad.attempts >= 2
    assert [r.value for r in results if r.index not in (1, 2)] == [2, 8, 10]


def test_interrupt_stops_local_workers() -> None:
    pids: list[int] = []
    with pytest.raises(KeyboardInterrupt):
        with LocalExecutor(2) as ex:
            for r in ex.map_tasks(_pid_then_sleep, [(i, 60.0) for i in range(3)]):
                pids.append(r.unwrap())
                raise KeyboardInterrupt        # Ctrl-C while items 1 and 2 sleep in the workers
    assert pids
    for pid in pids:                           # the worker that ran item 0 is gone
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)


def _start_method_here(_: int) -> str:
    import multiprocessing
    return multiprocessing.get_start_method(allow_none=True) or ""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="fork is chosen on Linux only")
def test_a_single_threaded_process_forks_its_workers_else_uses_a_forkserver(monkeypatch: pytest.MonkeyPatch) -> None:
    from vrtools import executor as E
    monkeypatch.delenv(E.START_METHOD_VAR, raising=False)
    monkeypatch.setattr(E.threading, "active_count", lambda: 1)
    assert E.start_method() == "fork"
    monkeypatch.setattr(E.threading, "active_count", lambda: 3)     # e.g. a Dask client's threads
    assert E.start_method() == "forkserver"
    monkeypatch.setenv(E.START_METHOD_VAR, "spawn")
    assert E.start_method() == "spawn"
    monkeypatch.setenv(E.START_METHOD_VAR, "vfork")
    with pytest.raises(ValueError, match="VRTOOL_START_METHOD='vfork': expected one of"):
        LocalExecutor(2)


@pytest.mark.parametrize("method", ["fork", "forkserver"])
def test_both_start_methods_run_the_same_batch(method: str, monkeypatch: pytest.MonkeyPatch) -> None:
    import multiprocessing
    if method not in multiprocessing.get_all_start_methods():
        pytest.skip(f"no {method} here")
    monkeypatch.setenv("VRTOOL_START_METHOD", method)
    with LocalExecutor(2) as ex:
        results = list(ex.map_tasks(_square_late, [(i, 6) for i in range(6)]))
        assert [r.value for r in results] == [i * i for i in range(6)]
        assert all(r.worker != "in-process" and r.worker != f"pid {os.getpid()}" for r in results)
        assert ex._ctx.get_start_method() == method
