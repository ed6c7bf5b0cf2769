"""The one executor of vrtools' batch commands: local worker processes by default, a Dask cluster
with ``--scheduler``.

A batch command builds a list of items, gets an :class:`Executor` from :func:`executor_for` and
runs one module-level function per item with :meth:`Executor.map_tasks`. Results stream back in
input order as :class:`TaskResult`; a task that raises, or whose worker process dies, is reported
failed on its own and never stops the batch. The executor never writes files: tasks write their
outputs themselves, atomically (``vrtools._fsutil.atomic_file``), so a task that is run again after
its worker died simply writes its output again.

Back ends (``executor_for(scheduler, jobs)``; ``scheduler`` defaults to ``$VRTOOL_SCHEDULER``):

- no scheduler (or ``processes``): :class:`LocalExecutor`, a process pool of ``jobs`` workers
  (all cores by default); ``jobs=1`` runs every task in this process, without a pool;
- ``local:N``: :class:`DaskExecutor` on a ``distributed.LocalCluster`` of N worker processes
  (one thread each, listening on 127.0.0.1 only), started and closed by the executor;
- ``tcp://HOST:PORT`` (or ``HOST:PORT``, ``tls://...``): :class:`DaskExecutor` on a running Dask
  scheduler; its workers need the same vrtools installed (checked when connecting).

Dask is optional: ``pip install 'vrtools[dask]'``.
"""

from __future__ import annotations

import functools
import multiprocessing
import os
import pickle
import signal
import sys
import threading
import time
import traceback
import uuid
from collections import deque
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from types import TracebackType
from typing import Any, Callable, Generic, Iterable, Iterator, Protocol, TypeVar, runtime_checkable

from .malloc import tune_malloc
from .signals import Terminated, raise_on_termination
from .tasks import ProgressFn, available_cores

__all__ = [
    "ENV_VAR", "START_METHOD_VAR", "DaskExecutor", "Executor", "LocalExecutor", "SchedulerError", "Shared", "TaskError",
    "TaskFailed", "TaskResult", "WorkerLost", "available_cores", "executor_for", "start_method",
]

#: The environment variable naming the scheduler when no ``--scheduler`` is given.
ENV_VAR = "VRTOOL_SCHEDULER"
#: The environment variable that chooses how local worker processes start (see :func:`start_method`).
START_METHOD_VAR = "VRTOOL_START_METHOD"

T = TypeVar("T")


# ----------------------------------------------------------------------------------------------
# Results and errors

class WorkerLost(Exception):
    """The worker process running a task died (a crash in native code, ``os._exit``, the system
    killing it for memory) on every attempt the task was given."""


class SchedulerError(OSError):
    """The Dask scheduler cannot be reached or used (an OSError: the CLI reports it as an input
    error, exit 2)."""


class TaskFailed(Exception):
    """Raised by :meth:`TaskResult.unwrap` for a failed task; ``result`` is that task's result."""

    def __init__(self, result: TaskResult[Any]) -> None:
        super().__init__(f"task {result.index} failed: {result.error}")
        self.result = result


@dataclass(frozen=True)
class TaskError:
    """Why a task failed: the exception's type name and message, and its traceback as text (empty
    when the worker died and there was no exception)."""

    type: str
    message: str
    traceback: str = ""

    @classmethod
    def from_exception(cls, exc: BaseException) -> TaskError:
        tb = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
        return cls(type(exc).__name__, str(exc), tb)

    @property
    def worker_lost(self) -> bool:
        """The task's worker process died on every attempt (no exception was raised)."""
        return self.type == WorkerLost.__name__

    def __str__(self) -> str:
        return f"{self.type}: {self.message}" if self.message else self.type


@dataclass(frozen=True)
class TaskResult(Generic[T]):
    """The outcome of ``fn(item)`` for the item at ``index`` of the batch: ``value`` when it
    succeeded, ``error`` when it failed. ``attempts`` is how often the task was started (more than
    one when a worker process died under it, see :meth:`Executor.map_tasks`); ``worker`` names
    where the last attempt ran (a Dask worker's address, ``pid N`` for a local process,
    ``in-process`` without a pool)."""

    index: int
    item: Any
    value: T | None = None
    error: TaskError | None = None
    attempts: int = 1
    worker: str | None = None

    @property
    def ok(self) -> bool:
        return self.error is None

    @property
    def retried(self) -> bool:
        """The task was run again because a worker process died under it (or beside it)."""
        return self.attempts > 1

    def unwrap(self) -> T:
        """The value, or :class:`TaskFailed` for a failed task."""
        if self.error is not None:
            raise TaskFailed(self)
        return self.value  # type: ignore[return-value]


def _lost_error(attempts: int, where: Iterable[str] = ()) -> TaskError:
    places = ", ".join(where)
    detail = f" ({places})" if places else ""
    times = "its only attempt" if attempts == 1 else f"each of its {attempts} attempts"
    return TaskError(WorkerLost.__name__,
                     f"the worker process running it died, on {times}{detail}: a crash in native code, "
                     "os._exit, or the system killing it for memory")


def _call(fn: Callable[[Any], Any], item: Any) -> tuple[bool, Any]:
    """``(True, fn(item))``, or ``(False, TaskError)`` when it raises (SystemExit included)."""
    try:
        return True, fn(item)
    except (Exception, SystemExit) as exc:
        return False, TaskError.from_exception(exc)


def _check_fn(fn: Callable[[Any], Any]) -> None:
    qualname = getattr(fn, "__qualname__", None)
    if isinstance(qualname, str) and ("<lambda>" in qualname or "<locals>" in qualname):
        raise TypeError(f"the task function must be a module-level function (it is sent to worker "
                        f"processes by name): got '{qualname}'")
    if not callable(fn):
        raise TypeError(f"the task function must be callable: got {type(fn).__name__}")


def _check_retries(retries: int) -> int:
    if not isinstance(retries, int) or isinstance(retries, bool) or retries < 0:
        raise ValueError(f"retries must be a whole number >= 0: got {retries!r}")
    return retries + 1


class _Ordered:
    """Results arriving in any order, handed out in input order (each as soon as it and every
    result before it are there)."""

    def __init__(self, total: int, on_progress: ProgressFn | None) -> None:
        self.total = total
        self.done = 0
        self.next = 0
        self.ready: dict[int, TaskResult[Any]] = {}
        self.on_progress = on_progress

    def add(self, result: TaskResult[Any]) -> None:
        self.ready[result.index] = result
        self.done += 1
        if self.on_progress is not None:
            self.on_progress(self.done, self.total)

    def flush(self) -> Iterator[TaskResult[Any]]:
        while self.next in self.ready:
            result = self.ready.pop(self.next)
            self.next += 1
            yield result

    @property
    def finished(self) -> bool:
        return self.next >= self.total


# ----------------------------------------------------------------------------------------------
# Shared objects

_MISSING = object()
_SHARED: dict[str, Any] = {}          # in a local worker process: token -> object, set at start-up


class Shared:
    """A handle to a large object sent once per worker rather than once per task; made by
    :meth:`Executor.shared`. Put it in an item (the item itself, an element of a tuple or list
    item, or a value of a dict item) and ``fn`` receives the object in its place. Pickling a
    handle sends its token only, never the object."""

    __slots__ = ("token", "_owner", "_obj", "_future")

    def __init__(self, token: str, owner: int, obj: Any = _MISSING, future: Any = None) -> None:
        self.token = token
        self._owner = owner
        self._obj = obj
        self._future = future

    def __reduce__(self) -> tuple[Any, ...]:
        return (Shared, (self.token, self._owner))

    def __repr__(self) -> str:
        return f"Shared({self.token[:8]})"


def _substitute(item: Any, replace: Callable[[Shared], Any]) -> Any:
    """``item`` with each :class:`Shared` handle in it (itself, one level into a tuple, list or
    dict) replaced by ``replace(handle)``; the item itself when it holds none."""
    if isinstance(item, Shared):
        return replace(item)
    if type(item) in (tuple, list):
        if any(isinstance(x, Shared) for x in item):
            return type(item)(replace(x) if isinstance(x, Shared) else x for x in item)
    elif type(item) is dict:
        if any(isinstance(x, Shared) for x in item.values()):
            return {k: replace(v) if isinstance(v, Shared) else v for k, v in item.items()}
    return item


def _from_worker_cache(handle: Shared) -> Any:
    try:
        return _SHARED[handle.token]
    except KeyError:
        raise LookupError(f"shared object {handle!r} is not known to this worker: it was made by "
                          "another executor") from None


# ----------------------------------------------------------------------------------------------
# The protocol

@runtime_checkable
class Executor(Protocol):
    """What a batch command needs from an executor. Use it as a context manager: leaving the
    block (also by Ctrl-C or an error) stops the workers and frees what they hold."""

    kind: str
    """``local`` or ``dask``."""

    @property
    def dashboard_link(self) -> str | None:
        """The Dask dashboard's address, for the CLI to print; None without one."""

    @property
    def slots(self) -> int:
        """How many tasks can run at once (pool size, or the cluster's threads)."""

    @property
    def shares_folder(self) -> bool:
        """Whether the tasks run in this process's working folder, on this machine (local
        processes, ``local:N``): relative paths mean the same there. False for a remote scheduler,
        whose workers have their own: batch commands send them absolute paths."""

    def describe(self) -> str:
        """One line for the user: where the tasks run."""

    def shared(self, obj: Any) -> Shared:
        """A handle sending ``obj`` once per worker rather than once per task."""

    def map_tasks(self, fn: Callable[[Any], T], items: Iterable[Any], *, retries: int = 1,
                  on_progress: ProgressFn | None = None) -> Iterator[TaskResult[T]]:
        """Run ``fn(item)`` for every item, each as its own task, and yield one :class:`TaskResult`
        per item in input order, each as soon as it and every item before it are done. A generator:
        consume it inside the executor's ``with`` block; leaving it early cancels what has not run.

        - ``fn`` is a module-level function (workers import it by name); items and results are
          pickled, so keep them small and send big inputs once with :meth:`shared`.
        - A task that raises (SystemExit too) gives a result with ``error`` (type name, message,
          traceback text) and the batch goes on. An exception is never retried: it would recur.
        - A worker process that dies under a task (a crash in native code, ``os._exit``, killed for
          memory) makes the task run again, on another worker, up to ``retries`` times: ``attempts``
          counts its starts, ``retried`` says it ran more than once. A task whose every attempt
          ended with its worker's death fails with ``error.type == "WorkerLost"``; the others finish.
        - ``on_progress(done, total)`` is called in this thread after each task finishes.
        - Bad arguments raise here, before any task runs: TypeError for a lambda or nested function,
          ValueError for ``retries < 0``, LookupError for a handle of another executor."""

    def close(self) -> None:
        """Stop the workers (idempotent)."""

    def __enter__(self) -> Executor: ...

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None: ...


class _Base:
    kind = "base"

    def __enter__(self: Any) -> Any:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self._close(interrupted=exc_type is not None)

    def close(self) -> None:
        self._close(interrupted=False)

    def _close(self, interrupted: bool) -> None:  # pragma: no cover - overridden
        raise NotImplementedError

    @property
    def dashboard_link(self) -> str | None:
        return None

    def _check_open(self) -> None:
        if getattr(self, "_closed", False):
            raise RuntimeError("the executor is closed")

    def _prepare(self, fn: Callable[[Any], Any], items: Iterable[Any], retries: int,
                 resolve: Callable[[Shared], Any]) -> tuple[list[Any], int]:
        """The checks every ``map_tasks`` makes before any task runs (see :meth:`Executor.map_tasks`):
        ``(items as a list, attempts allowed per task)``."""
        self._check_open()
        _check_fn(fn)
        max_attempts = _check_retries(retries)
        items = list(items)
        for item in items:                      # a handle of another executor: say so now
            _substitute(item, resolve)
        return items, max_attempts


# ----------------------------------------------------------------------------------------------
# Local processes

_NOTES: Any = None      # in a local worker process: the queue of notes to the parent, set at start-up


def _pool_init(shared: dict[str, Any], notes: Any) -> None:
    """A local worker process starting: Ctrl-C is the parent's business (it stops the pool);
    SIGTERM unwinds the running task so that its atomic writers remove their temporaries."""
    global _NOTES
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    raise_on_termination()
    tune_malloc()       # a worker of ours runs NumPy-heavy tasks only (see vrtools.malloc)
    _SHARED.clear()
    _SHARED.update(shared)
    _NOTES = notes
    notes.put(("pid", os.getpid()))


def _pool_call(fn: Callable[[Any], Any], index: int, item: Any) -> tuple[bool, Any, str]:
    """One task in a local worker process. It tells the parent it has started (a pipe write that
    is complete before ``fn`` runs), so that a crash is blamed on the tasks that were running,
    never on those that were only queued."""
    _NOTES.put(("start", index, os.getpid()))
    try:
        ok, payload = _call(fn, _substitute(item, _from_worker_cache))
    except Terminated as stop:      # the parent is stopping the pool: the task has unwound
        os._exit(stop.exit_code)
    return ok, payload, f"pid {os.getpid()}"


def start_method() -> str:
    """How a local pool starts its worker processes, decided when it starts: ``fork`` on Linux
    while this process runs one Python thread (the workers begin with every module and object
    already here: no import, no scene compiled again; a 16-tile render on 2 workers 1.93x against
    1.53x through a forkserver, bench/RESULTS.md), else ``forkserver`` (forking a process that runs
    other threads can copy a lock another thread holds), ``spawn`` where there is neither.
    ``$VRTOOL_START_METHOD`` (fork, forkserver, spawn) decides instead."""
    methods = multiprocessing.get_all_start_methods()
    asked = os.environ.get(START_METHOD_VAR, "").strip()
    if asked:
        if asked not in methods:
            raise ValueError(f"${START_METHOD_VAR}={asked!r}: expected one of {', '.join(methods)}")
        return asked
    if sys.platform.startswith("linux") and "fork" in methods and threading.active_count() == 1:
        return "fork"
    return "forkserver" if "forkserver" in methods else "spawn"


class LocalExecutor(_Base):
    """Tasks in ``jobs`` local worker processes (all cores by default), started on first use
    (:func:`start_method`) and reused by later batches; ``jobs=1`` runs every task in this
    process, one after the other, with no pool and no copies.

    A worker process that dies breaks the whole pool (``concurrent.futures`` ends every task in
    flight): the pool is started again, the tasks that had not started yet are sent again as
    they were, and those that were running are run again one at a time, so that the one that
    crashes its process is found. Only a crash while a task ran alone is blamed on it; a task
    fails (:class:`WorkerLost`) once it has been running at ``retries + 1`` crashes, at least one of
    them alone. A task in-process (``jobs=1``) has no such protection: a crash ends the command."""

    kind = "local"

    def __init__(self, jobs: int | None = None) -> None:
        if jobs is None:
            jobs = available_cores()
        if not isinstance(jobs, int) or isinstance(jobs, bool) or jobs < 1:
            raise ValueError(f"jobs must be a whole number >= 1: got {jobs!r}")
        self.jobs = jobs
        start_method()                          # a bad $VRTOOL_START_METHOD: say so now
        self._ctx: Any = None                   # the pool's multiprocessing context (start_method, at its start)
        self._shared: dict[str, Any] = {}
        self._pool: ProcessPoolExecutor | None = None
        self._pool_tokens: frozenset[str] = frozenset()
        self._notes: Any = None                 # the pool's queue of notes from its workers
        self._pids: set[int] = set()            # the pool's worker processes
        self._started: set[int] = set()         # the items whose current attempt has started
        self._closed = False

    @property
    def slots(self) -> int:
        return self.jobs

    @property
    def shares_folder(self) -> bool:
        return True

    def describe(self) -> str:
        return "in this process" if self.jobs == 1 else f"{self.jobs} local processes"

    def shared(self, obj: Any) -> Shared:
        """A handle to ``obj``. In-process the task gets ``obj`` itself. With a pool every worker
        process receives every shared object once, when it starts (pickled into its start-up
        arguments: one copy per worker process, one pickling per process); a task carries only the
        token. Sharing an object after the pool has started makes the next batch start a new pool
        (a fraction of a second per process)."""
        self._check_open()
        token = uuid.uuid4().hex
        self._shared[token] = obj
        return Shared(token, id(self), obj)

    def _resolve(self, handle: Shared) -> Any:
        if handle._owner != id(self) or handle.token not in self._shared:
            raise LookupError(f"shared object {handle!r} was made by another executor")
        return self._shared[handle.token]

    def map_tasks(self, fn: Callable[[Any], T], items: Iterable[Any], *, retries: int = 1,
                  on_progress: ProgressFn | None = None) -> Iterator[TaskResult[T]]:
        """See :meth:`Executor.map_tasks`: ``fn(item)`` for every item, results in input order."""
        items, max_attempts = self._prepare(fn, items, retries, self._resolve)
        if self.jobs == 1:
            return self._in_process(fn, items, on_progress)
        try:
            pickle.dumps(fn)
        except Exception as exc:
            raise TypeError(f"the task function cannot be sent to worker processes: {exc}") from exc
        return self._pooled(fn, items, max_attempts, on_progress)

    def _in_process(self, fn: Callable[[Any], Any], items: list[Any],
                    on_progress: ProgressFn | None) -> Iterator[TaskResult[Any]]:
        for index, item in enumerate(items):
            ok, payload = _call(fn, _substitute(item, self._resolve))
            if on_progress is not None:
                on_progress(index + 1, len(items))
            yield (TaskResult(index, item, value=payload, worker="in-process") if ok
                   else TaskResult(index, item, error=payload, worker="in-process"))

    def _ensure_pool(self) -> ProcessPoolExecutor:
        tokens = frozenset(self._shared)
        if self._pool is not None and self._pool_tokens != tokens:
            self._stop_pool(terminate=False)    # a new shared object: new processes receive it
        if self._pool is None:
            self._ctx = multiprocessing.get_context(start_method())
            self._notes = self._ctx.SimpleQueue()
            self._pids, self._started = set(), set()
            self._pool = ProcessPoolExecutor(max_workers=self.jobs, mp_context=self._ctx, initializer=_pool_init,
                                             initargs=(dict(self._shared), self._notes))
            self._pool_tokens = tokens
        return self._pool

    def _read_notes(self) -> None:
        notes = self._notes
        while notes is not None and not notes.empty():
            note = notes.get()
            if note[0] == "pid":
                self._pids.add(note[1])
            else:
                self._started.add(note[1])

    def _pooled(self, fn: Callable[[Any], Any], items: list[Any], max_attempts: int,
                on_progress: ProgressFn | None) -> Iterator[TaskResult[Any]]:
        n = len(items)
        out = _Ordered(n, on_progress)
        attempts = [0] * n          # starts
        crashes = [0] * n           # pool breaks while the task was running
        alone = [0] * n             # ... of which while it was the only task running
        todo = deque(range(n))
        suspects: deque[int] = deque()      # running at a break beside others: rerun one at a time
        inflight: dict[Future[Any], int] = {}
        window = 2 * self.jobs

        def finish(fut: Future[Any], i: int) -> bool:
            """Record a finished future; False when the pool broke under it."""
            exc = fut.exception()
            if isinstance(exc, BrokenProcessPool):
                return False
            if exc is not None:          # the pool could not send the task or its result back
                out.add(TaskResult(i, items[i], error=TaskError.from_exception(exc), attempts=max(1, attempts[i])))
            else:
                ok, payload, worker = fut.result()
                out.add(TaskResult(i, items[i], value=payload if ok else None, error=None if ok else payload,
                                   attempts=attempts[i], worker=worker))
            return True

        try:
            while not out.finished:
                pool = self._ensure_pool()
                lane, limit = (suspects, 1) if suspects else (todo, window)
                while lane and len(inflight) < limit:
                    i = lane[0]
                    try:
                        fut = pool.submit(_pool_call, fn, i, items[i])
                    except BrokenProcessPool:
                        break                       # the futures in flight say why
                    lane.popleft()
                    self._started.discard(i)
                    inflight[fut] = i
                if not inflight:                    # broken with nothing in flight: start afresh
                    self._stop_pool(terminate=True)
                    continue
                finished, _ = wait(inflight, return_when=FIRST_COMPLETED)
                self._read_notes()
                lost: list[int] = []
                for f in finished:
                    i = inflight.pop(f)
                    attempts[i] += i in self._started
                    if not finish(f, i):
                        lost.append(i)
                if lost:                            # every other task in flight is ended too
                    rest, _ = wait(inflight)
                    self._read_notes()
                    for f in rest:
                        i = inflight.pop(f)
                        attempts[i] += i in self._started
                        if not finish(f, i):
                            lost.append(i)
                    running = sorted(i for i in lost if i in self._started)
                    todo.extendleft(sorted((i for i in lost if i not in self._started), reverse=True))
                    self._stop_pool(terminate=True)
                    for i in running:
                        crashes[i] += 1
                        alone[i] += len(running) == 1
                        if crashes[i] >= max_attempts and alone[i]:
                            out.add(TaskResult(i, items[i], error=_lost_error(attempts[i]), attempts=attempts[i]))
                        else:
                            suspects.append(i)
                yield from out.flush()
        finally:
            for fut in inflight:
                fut.cancel()

    def _stop_pool(self, terminate: bool) -> None:
        pool, notes, self._pool = self._pool, self._notes, None
        if pool is None:
            return
        if terminate:
            self._read_notes()
            procs = [p for p in multiprocessing.active_children() if p.pid in self._pids]
            for p in procs:
                p.terminate()               # SIGTERM: the running task unwinds, then the process exits
            for p in procs:
                p.join(5)
                if p.is_alive():
                    p.kill()
                    p.join(1)
        pool.shutdown(wait=True, cancel_futures=True)
        self._notes = None
        if notes is not None:
            notes.close()

    def _close(self, interrupted: bool) -> None:
        self._closed = True
        self._stop_pool(terminate=interrupted)
        self._shared.clear()


# ----------------------------------------------------------------------------------------------
# Dask

LOCAL_CLUSTER_CONFIG: dict[str, Any] = {
    "distributed.worker.profile.enabled": False,          # a 10 ms stack sampler in every worker
    "distributed.admin.tick.interval": "500ms",           # event-loop health checks, 20 ms by default
    "distributed.admin.system-monitor.interval": "2s",    # the dashboard's CPU/memory plots, 0.5 s
    "distributed.worker.memory.monitor-interval": "1s",   # each nanny's look at its worker's memory, 0.1 s
}
"""Dask settings of the ``local:N`` cluster vrtools starts itself, whose scheduler, nannies and
client share the machine's cores with its workers. Idle, the cluster of 2 workers used 4.4-6.8%
of a core with Dask's defaults and 1.0% with these (psutil over 5 s); a 200-mesh convert and a
16-tile render on it ran 4-6% faster in every run of an interleaved A/B (bench/RESULTS.md, Scale,
2026-12-25). They cost the dashboard its profile page and slow its system plots. A cluster given by
address keeps its own configuration."""


def _import_distributed() -> Any:
    """The ``distributed`` module, or a ModuleNotFoundError naming the extra that installs it."""
    try:
        import distributed
    except ImportError as exc:
        raise ModuleNotFoundError(
            "running on a Dask cluster needs the optional 'dask' dependencies "
            "(module 'distributed' is not installed): pip install 'vrtools[dask]'",
            name="distributed") from exc
    return distributed


def _dask_anchor() -> None:
    """The batch's anchor task on Dask: its key holds the batch's start counts on the scheduler
    (task metadata), dropped with it when the batch ends; being computed, not scattered, a worker
    dying with its result makes the scheduler compute it again rather than forget it."""
    return None


def _dumps(outcome: tuple[bool, Any, str, int, float | None]) -> bytes:
    """A task's outcome as bytes, pickled here on the worker (cloudpickle when pickle cannot), so
    that a result that cannot be sent back fails its task instead of the batch."""
    try:
        return pickle.dumps(outcome, protocol=pickle.HIGHEST_PROTOCOL)
    except Exception:
        pass
    try:
        import cloudpickle
        return cloudpickle.dumps(outcome, protocol=pickle.HIGHEST_PROTOCOL)
    except Exception as exc:
        error = TaskError(type(exc).__name__, f"the task's result cannot be sent back: {exc}")
        return pickle.dumps((False, error, outcome[2], outcome[3], outcome[4]))


def _timed_call(fn: Callable[[Any], Any], item: Any) -> tuple[bool, Any, float]:
    """:func:`_call` and how long it took (the client sizes a batch's chunks by it)."""
    began = time.perf_counter()
    ok, payload = _call(fn, item)
    return ok, payload, time.perf_counter() - began


def _crashed(starts: Iterable[Any]) -> list[str]:
    """The workers of the recorded starts that never finished (their process died under them);
    a start that finished but whose result was lost with its worker afterwards is not one."""
    return [str(worker) for worker, finished in starts if not finished]


class _Starts:
    """The start records of one Dask task (an item or a chunk), kept on the scheduler under the
    batch's anchor as ``[worker, finished]`` pairs: read when the task starts, one added before
    its work runs (:meth:`begin`) and marked finished after (:meth:`finish`), so that a start
    that never finished means a worker that died under it."""

    def __init__(self, anchor: str, key: str) -> None:
        from distributed import get_client, get_worker
        tune_malloc()   # once per worker process: Dask's own malloc setting costs ~20% (see vrtools.malloc)
        self.address: str = get_worker().address
        self.client = get_client()
        self.path = [anchor, key]
        self.records = [list(s) for s in self.client.get_metadata(self.path, default=None) or ()]
        self.crashed = _crashed(self.records)

    def begin(self) -> None:
        self.records.append([self.address, False])
        self.client.set_metadata(self.path, self.records)

    def finish(self) -> None:
        self.records[-1][1] = True
        self.client.set_metadata(self.path, self.records)


def _dask_task(fn: Callable[[Any], Any], max_attempts: int, anchor: str, index: int, item: Any) -> bytes:
    """One attempt of a task on a Dask worker (its starts: :class:`_Starts`). A task that has
    crashed as often as it has attempts is refused without running; one computed again only
    because its finished result was lost with its worker is not refused for that."""
    starts = _Starts(anchor, str(index))
    if len(starts.crashed) >= max_attempts:
        return _dumps((False, _lost_error(len(starts.crashed), starts.crashed), starts.address,
                       len(starts.records), None))
    starts.begin()
    ok, payload, seconds = _timed_call(fn, item)
    starts.finish()
    return _dumps((ok, payload, starts.address, len(starts.records), seconds))


def _dask_chunk(fn: Callable[[Any], Any], anchor: str, key: str, items: list[Any]) -> list[bytes] | None:
    """Several items run one after the other in one task, their outcomes as :func:`_dask_task`
    gives them, the chunk's starts recorded under ``key``. A chunk that crashed before returns
    None without running anything, so that the client sends its items again one by one (each
    counting that crashed start as one of its own)."""
    starts = _Starts(anchor, key)
    if starts.crashed:
        return None
    starts.begin()
    outcomes = []
    for item in items:
        ok, payload, seconds = _timed_call(fn, item)
        outcomes.append(_dumps((ok, payload, starts.address, len(starts.records), seconds)))
    starts.finish()
    return outcomes


def _parse_dask_address(address: str) -> tuple[str, int | None]:
    """``(address, None)`` for a scheduler to connect to, ``("", N)`` for ``local:N``."""
    text = address.strip()
    if text.startswith("local:"):
        count = text[len("local:"):]
        if not count.isdigit() or int(count) < 1:
            raise ValueError(f"scheduler '{address}': expected local:N with N a number of worker processes >= 1")
        return "", int(count)
    scheme, sep, rest = text.partition("://")
    if sep:
        if scheme not in ("tcp", "tls", "ws", "wss") or not rest:
            raise ValueError(f"scheduler '{address}': expected tcp://HOST:PORT, tls://HOST:PORT or local:N")
        return text, None
    host, sep, port = text.rpartition(":")
    if sep and host and port.isdigit():
        return f"tcp://{text}", None
    raise ValueError(f"unknown scheduler '{address}': expected tcp://HOST:PORT (a running Dask scheduler), "
                     "local:N (a Dask cluster of N processes on this machine) or 'processes'")


class DaskExecutor(_Base):
    """Tasks on a Dask cluster: ``tcp://HOST:PORT`` connects to a running scheduler (its workers need
    the same vrtools), ``local:N`` starts a ``distributed.LocalCluster`` of N worker processes with
    one thread each, on 127.0.0.1 only, and closes it with the executor.

    A worker that dies while running a task (its nanny starts a new one) makes the scheduler run the
    task again on another worker; every start is counted on the scheduler, so ``attempts`` is exact
    and a task that has had ``retries + 1`` starts is refused before running again and reported
    failed (:class:`WorkerLost`) while the others finish. When the scheduler gives up on a task
    first (``distributed.scheduler.allowed-failures``) it is resubmitted until it has had its starts.
    With several threads per worker, a task that crashes its process also ends the tasks running
    beside it, and those count a start too: crash-prone work wants one thread per worker. Results
    are fetched as soon as they are ready; one lost with its worker before that is computed again
    (a start too). A shared object lost with every worker holding it is scattered again and the
    tasks that needed it are sent again (they had not started: no attempt is counted).

    Each Dask task costs a few milliseconds of scheduler and worker time, so a batch of short
    items runs as chunks of consecutive items: the first ``PROBES_PER_SLOT`` items per worker
    thread go alone and are timed, then the others go in chunks of as many as fit in
    :data:`CHUNK_SECONDS` at their median time (:func:`chunk_limit`, at most :data:`MAX_CHUNK`;
    larger chunks first, single items at the end: :func:`chunk_sizes`). Items of a second or more
    (frames, big meshes) are never chunked. A chunk runs once: when its worker dies under it, its items are sent
    again one by one, that lost start counting as an attempt of each (as for a task beside a crash
    in a worker of several threads), and from there on each is counted exactly as above."""

    kind = "dask"

    def __init__(self, address: str, *, connect_timeout: float = 10.0) -> None:
        target, n_workers = _parse_dask_address(address)      # a typo is a typo, Dask or not
        distributed = _import_distributed()
        self._distributed = distributed
        self.address = address.strip()
        self._cluster: Any = None
        self._client: Any = None
        self._shared: dict[str, Shared] = {}
        self._closed = False
        try:
            if n_workers is not None:
                import dask
                with dask.config.set(LOCAL_CLUSTER_CONFIG):    # read by the servers as they start
                    self._cluster = distributed.LocalCluster(
                        n_workers=n_workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                        dashboard_address="127.0.0.1:0", scheduler_port=0)
                self._client = distributed.Client(self._cluster, set_as_default=False)
            else:
                try:
                    self._client = distributed.Client(target, set_as_default=False, timeout=connect_timeout)
                except OSError as exc:
                    raise SchedulerError(f"cannot reach the Dask scheduler at '{target}': {exc}") from exc
            self._check_workers()
        except BaseException:
            self._close(interrupted=True)
            raise

    def _check_workers(self) -> None:
        """Every worker must have this vrtools: without it every task fails to unpickle."""
        from .version import __version__
        try:
            versions = self._client.get_versions(packages=["vrtools"])
        except Exception:               # a cluster that cannot say: the tasks will tell
            return
        wrong = {addr: (info.get("packages") or {}).get("vrtools")
                 for addr, info in (versions.get("workers") or {}).items()}
        wrong = {addr: v for addr, v in wrong.items() if v != __version__}
        if wrong:
            addr, found = sorted(wrong.items())[0]
            has = "has no vrtools installed" if found is None else f"has vrtools {found}"
            raise SchedulerError(f"Dask worker '{addr}' {has}; the workers need the client's vrtools "
                                 f"{__version__} ({len(wrong)} of {len(versions['workers'])} workers differ)")

    @property
    def client(self) -> Any:
        """The ``distributed.Client`` (for the rare caller who needs more than this class gives)."""
        return self._client

    @property
    def dashboard_link(self) -> str | None:
        """The scheduler's dashboard address (its graphical pages need bokeh on the scheduler);
        None when the scheduler serves none."""
        try:
            link = self._client.dashboard_link
        except (AttributeError, KeyError, TypeError):
            return None
        return link or None

    @property
    def slots(self) -> int:
        return int(sum(self._client.nthreads().values()))

    @property
    def shares_folder(self) -> bool:
        """True for ``local:N`` (its workers are this machine's processes, started in this folder);
        False for a scheduler's address, even on this machine: its workers may run anywhere."""
        return self._cluster is not None

    def describe(self) -> str:
        info = self._client.scheduler_info()
        workers = len(info.get("workers", {}))
        where = "a local Dask cluster" if self._cluster is not None else "the Dask cluster"
        return f"{where} at {self._client.scheduler.address} ({workers} workers, {self.slots} threads)"

    def shared(self, obj: Any) -> Shared:
        """A handle to ``obj``, scattered to every worker now (``scatter(broadcast=True)``): one copy
        in each worker's memory, sent once per worker (from here to one, then worker to worker); a
        task carries only its key. A worker that joins later, or replaces one that died, fetches it
        from a peer the first time a task needs it. Freed when the executor closes."""
        self._check_open()
        future = self._client.scatter(obj, broadcast=True, hash=False)
        handle = Shared(future.key, id(self), obj, future)
        self._shared[handle.token] = handle
        return handle

    def _future_of(self, handle: Shared) -> Any:
        mine = self._shared.get(handle.token)
        if mine is None or handle._owner != id(self):
            raise LookupError(f"shared object {handle!r} was made by another executor")
        if mine._future.status != "finished":       # every worker holding it died: send it again
            mine._future = self._client.scatter(mine._obj, broadcast=True, hash=False)
        return mine._future

    def map_tasks(self, fn: Callable[[Any], T], items: Iterable[Any], *, retries: int = 1,
                  on_progress: ProgressFn | None = None) -> Iterator[TaskResult[T]]:
        """See :meth:`Executor.map_tasks`: ``fn(item)`` for every item, results in input order."""
        items, max_attempts = self._prepare(fn, items, retries, self._future_of)
        return self._run(fn, items, max_attempts, on_progress)

    def _run(self, fn: Callable[[Any], Any], items: list[Any], max_attempts: int,
             on_progress: ProgressFn | None) -> Iterator[TaskResult[Any]]:
        if not items:
            return
        base = f"vrtools-{getattr(fn, '__name__', 'task')}-{uuid.uuid4().hex[:12]}"
        anchor = self._client.submit(_dask_anchor, key=f"{base}-anchor", pure=False)
        batch = _DaskBatch(self, fn, base, anchor.key, items, max_attempts, _Ordered(len(items), on_progress))
        try:
            yield from batch.run()
        finally:
            batch.cancel()
            if self._client is not None and self._client.status == "running":
                anchor.release()        # and with it the start counts kept on the scheduler

    def _close(self, interrupted: bool) -> None:
        self._closed = True
        self._shared.clear()
        client, cluster, self._client, self._cluster = self._client, self._cluster, None, None
        if client is not None:
            try:
                client.close(timeout=10)
            except Exception:
                pass
        if cluster is not None:
            try:
                cluster.close(timeout=10)
            except Exception:
                pass


#: How often a task that the scheduler cancelled (an input it needed was lost with every worker
#: holding it) is sent again; such a task was not started, so this is apart from its attempts.
_RESENDS = 10
#: A Dask batch is cut into about this many tasks per worker thread (see :func:`chunk_sizes`).
CHUNKS_PER_SLOT = 4
#: The most items one Dask task runs: enough to pay the scheduler's cost per task once for several
#: small items, few enough that progress moves and a worker lost under a chunk loses little work.
MAX_CHUNK = 8
#: How long a chunk should take: chunks hold as many items as fit in it, by the items measured.
CHUNK_SECONDS = 0.25
#: Items per worker thread sent alone first, to measure how long an item takes.
PROBES_PER_SLOT = 2


def chunk_sizes(total: int, slots: int, most: int = MAX_CHUNK) -> list[int]:
    """How ``total`` items of a Dask batch are cut into tasks, in input order: each task takes the
    remaining items divided by ``slots * CHUNKS_PER_SLOT`` (at least one, at most ``most``), so
    larger tasks come first and single items last, and every worker stays busy to the end (guided
    scheduling). Each task costs the scheduler and the workers a few milliseconds; a batch of small
    items pays it per chunk instead of per item."""
    sizes: list[int] = []
    left = total
    while left:
        size = min(max(1, most), max(1, left // (max(1, slots) * CHUNKS_PER_SLOT)))
        sizes.append(size)
        left -= size
    return sizes


def chunk_limit(seconds: list[float]) -> int:
    """The most items a chunk takes when items were measured to take ``seconds`` each: as many as
    fit in :data:`CHUNK_SECONDS` at their median, 1 to :data:`MAX_CHUNK` (1 when none was
    measured: items of seconds or minutes, such as frames, are never chunked)."""
    if not seconds:
        return 1
    median = sorted(seconds)[len(seconds) // 2]
    return max(1, min(MAX_CHUNK, int(CHUNK_SECONDS / median) if median > 0 else MAX_CHUNK))


class _DaskBatch:
    """One ``map_tasks`` on Dask: the futures in flight (each covering one item, or a chunk of
    consecutive items), and what to do with each when it is done."""

    def __init__(self, ex: DaskExecutor, fn: Callable[[Any], Any], base: str, anchor: str, items: list[Any],
                 max_attempts: int, out: _Ordered) -> None:
        self.ex = ex
        self.client = ex._client
        self.distributed = ex._distributed
        self.fn = fn
        self.task = functools.partial(_dask_task, fn, max_attempts, anchor)
        self.anchor = anchor
        self.base = base
        self.items = items
        self.max_attempts = max_attempts
        self.out = out
        self.retries = [0] * len(items)         # sent again after KilledWorker (the scheduler gave up first)
        self.resends = [0] * len(items)         # sent again after a cancellation
        self.live: dict[str, tuple[Any, tuple[int, ...], bool]] = {}  # key -> (future, its items, a chunk?)
        self.ac: Any = None
        self.durations: list[float] = []        # seconds of each item run so far (sizes the chunks)
        self.held: list[int] = []               # items not sent yet: they wait for the probes
        self.slots = max(1, ex.slots)           # worker threads when the batch starts (one scheduler call)

    def submit(self, indices: list[int], suffix: str = "") -> list[Any]:
        """One single-item task per index (the exact attempt counting of :func:`_dask_task`)."""
        args = [_substitute(self.items[i], self.ex._future_of) for i in indices]
        keys = [f"{self.base}-{i}{suffix}" for i in indices]
        futures = self.client.map(self.task, indices, args, key=keys, pure=False, retries=0)
        for i, f in zip(indices, futures):
            self.live[f.key] = (f, (i,), False)
        return futures

    def submit_chunk(self, indices: tuple[int, ...]) -> Any:
        key = f"{self.base}-{indices[0]}-to-{indices[-1]}"
        args = [_substitute(self.items[i], self.ex._future_of) for i in indices]
        future = self.client.submit(_dask_chunk, self.fn, self.anchor, key, args, key=key, pure=False, retries=0)
        self.live[future.key] = (future, indices, True)
        return future

    def first_tasks(self) -> list[Any]:
        """The probes: the first items, each alone, to measure how long an item takes; the others
        are held until :meth:`send_held` (every item at once when no chunk would be made). Never
        chunked when a task gets one attempt (``retries=0``): a chunk lost with its worker counts
        a start for every item in it, which would leave its neighbours no attempt."""
        total, slots = len(self.items), self.slots
        probes = PROBES_PER_SLOT * slots
        if self.max_attempts < 2 or total <= probes + slots:
            return self.submit(list(range(total)))
        self.held = list(range(probes, total))
        return self.submit(list(range(probes)))

    def send_held(self) -> None:
        """Send the held items once a worker's worth of probes is measured (or every probe is
        settled): in chunks of as many items as fit in :data:`CHUNK_SECONDS`."""
        if not self.held:
            return
        slots = self.slots
        probes_live = any(not chunk and indices[0] < PROBES_PER_SLOT * slots
                          for _, indices, chunk in self.live.values())
        if len(self.durations) < slots and probes_live:
            return
        held, self.held = self.held, []
        sizes = chunk_sizes(len(held), slots, chunk_limit(self.durations))
        at = 0
        singles: list[int] = []
        for size in sizes:
            if size == 1:
                singles.append(held[at])
            else:
                self.ac.add(self.submit_chunk(tuple(held[at:at + size])))
            at += size
        for f in self.submit(singles) if singles else []:
            self.ac.add(f)

    def run(self) -> Iterator[TaskResult[Any]]:
        # with_results: each result is fetched in the background as soon as its task is done, so that
        # it is not lost with its worker while the consumer is busy with an earlier one
        self.ac = self.distributed.as_completed(self.first_tasks(), loop=self.client.loop,
                                                with_results=True, raise_errors=False)
        for batch in self.ac.batches():
            for fut, value in batch:
                entry = self.live.get(fut.key)
                if entry is None or entry[0] is not fut:
                    continue
                del self.live[fut.key]
                _, indices, chunk = entry
                if chunk:
                    self.settle_chunk(fut, indices, value)
                else:
                    self.settle(fut, indices[0], value)
                fut.release()
            self.send_held()
            yield from self.out.flush()
            if self.out.finished:
                break

    def starts(self, i: int) -> tuple[int, list[str]]:
        """``(starts, crashed)`` of item ``i`` so far: how often it was started, and the workers
        that died under it (kept on the scheduler under the anchor, see :func:`_dask_task`)."""
        starts = self.client.get_metadata([self.anchor, str(i)], default=None) or ()
        return len(starts), _crashed(starts)

    def read(self, i: int, value: bytes) -> None:
        """Record the outcome a task sent back for item ``i`` (see :func:`_dumps`)."""
        try:
            ok, payload, worker, attempts, seconds = pickle.loads(value)
        except Exception as exc:
            self.out.add(TaskResult(i, self.items[i], attempts=max(1, self.starts(i)[0]), error=TaskError(
                type(exc).__name__, f"the task's result cannot be read here: {exc}")))
            return
        if seconds is not None:
            self.durations.append(seconds)
        self.out.add(TaskResult(i, self.items[i], value=payload if ok else None, error=None if ok else payload,
                                attempts=attempts, worker=worker))

    def settle_chunk(self, fut: Any, indices: tuple[int, ...], value: Any) -> None:
        """A chunk is done: its items' outcomes, or (its worker died under it, or the scheduler
        cancelled it) its items sent again one by one, the chunk's start counted as one of theirs."""
        status = fut.status
        if status == "finished" and isinstance(value, list) and len(value) == len(indices):
            for i, outcome in zip(indices, value):
                self.read(i, outcome)
            return
        if status == "error" and not isinstance(fut.exception(), self.distributed.KilledWorker):
            error = TaskError.from_exception(fut.exception())
            for i in indices:
                self.out.add(TaskResult(i, self.items[i], error=error))
            return
        if status != "finished" and status != "error" and self.client.status != "running":
            raise SchedulerError(f"lost the connection to the Dask scheduler at '{self.client.scheduler.address}'")
        starts = list(self.client.get_metadata([self.anchor, fut.key], default=None) or ())
        if starts:
            for i in indices:
                self.client.set_metadata([self.anchor, str(i)], starts)
        for f in self.submit(list(indices), "-alone"):
            self.ac.add(f)

    def settle(self, fut: Any, i: int, value: Any) -> None:
        """Record the done future of item ``i`` (``value``: its result, or its exception), or send
        the item again."""
        items, out = self.items, self.out
        status = fut.status
        if status == "finished" and isinstance(value, bytes):
            self.read(i, value)
            return
        if status == "error":
            exc = fut.exception()
            if not isinstance(exc, self.distributed.KilledWorker):
                out.add(TaskResult(i, items[i], error=TaskError.from_exception(exc),
                                   attempts=max(1, self.starts(i)[0])))
                return
            started, crashed = self.starts(i)
            if len(crashed) < self.max_attempts and self.retries[i] < self.max_attempts:
                self.retries[i] += 1            # the scheduler gave up before we did: send it again
                self.resubmit(i, f"-k{self.retries[i]}")
                return
            attempts = max(1, started)
            error = _lost_error(len(crashed), crashed) if crashed else TaskError(WorkerLost.__name__, str(exc))
            out.add(TaskResult(i, items[i], error=error, attempts=attempts, worker=crashed[-1] if crashed else None))
            return
        # cancelled: the scheduler forgot it (an input was lost with all its workers), or we lost the scheduler
        if self.client.status != "running":
            raise SchedulerError(f"lost the connection to the Dask scheduler at '{self.client.scheduler.address}'")
        if self.resends[i] < _RESENDS:
            self.resends[i] += 1
            self.resubmit(i, f"-c{self.resends[i]}")
            return
        out.add(TaskResult(i, items[i], error=TaskError("CancelledError", f"the scheduler cancelled the task "
                                                        f"{_RESENDS + 1} times (an input it needed was lost)"),
                           attempts=max(1, self.starts(i)[0])))

    def resubmit(self, i: int, suffix: str) -> None:
        self.ac.add(self.submit([i], suffix)[0])

    def cancel(self) -> None:
        """Cancel what is still in flight (the consumer stopped early, or an error)."""
        pending = [entry[0] for entry in self.live.values()]
        self.live.clear()
        if pending and self.client is not None and self.client.status == "running":
            try:
                self.client.cancel(pending)
            except Exception:
                pass


# ----------------------------------------------------------------------------------------------
# The factory

def executor_for(scheduler: str | None = None, jobs: int | None = None) -> LocalExecutor | DaskExecutor:
    """The executor for a batch command's ``--scheduler`` and ``--jobs``: ``scheduler`` None reads
    ``$VRTOOL_SCHEDULER``; empty or ``processes`` gives a :class:`LocalExecutor` of ``jobs``
    processes (all cores when None), ``local:N`` or ``tcp://HOST:PORT`` a :class:`DaskExecutor`
    (``jobs`` does not apply there). A bad value is a ValueError; Dask not installed is a
    ModuleNotFoundError naming ``vrtools[dask]``; an unreachable scheduler a SchedulerError."""
    if scheduler is None:
        scheduler = os.environ.get(ENV_VAR)
    text = (scheduler or "").strip()
    if not text or text == "processes":
        return LocalExecutor(jobs)
    return DaskExecutor(text)
