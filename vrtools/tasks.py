"""What a feature's batch needs of an executor (:class:`TaskRunner`), in a leaf module so that
convert, lint and render can name it without importing :mod:`vrtools.executor` (the CLI hands
them one; :class:`vrtools.executor.LocalExecutor` and ``DaskExecutor`` provide it)."""

from __future__ import annotations

import os
from typing import Any, Callable, Iterable, Iterator, Protocol


def available_cores() -> int:
    """The cores this process may run on (its CPU affinity where the platform tells it): how many
    workers or threads a batch, a render or a decode may keep busy."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


ProgressFn = Callable[[int, int], None]
"""``on_progress(done, total)``: called in the caller's thread after each task finishes (in
completion order, ``done`` rising by one up to ``total``)."""


class TaskRunner(Protocol):
    """Runs module-level ``fn(item)`` for every item as its own task (see
    :meth:`vrtools.executor.Executor.map_tasks`: results in input order, a failed task reported on
    its own, a task whose worker died run again up to ``retries`` times)."""

    @property
    def slots(self) -> int:
        """How many tasks can run at once."""
        ...

    @property
    def shares_folder(self) -> bool:
        """Whether the tasks run in this process's working folder (else: send absolute paths)."""
        ...

    def describe(self) -> str:
        """One line for the user: where the tasks run."""
        ...

    def shared(self, obj: Any) -> Any:
        """A handle sending ``obj`` once per worker rather than once per task."""
        ...

    def map_tasks(self, fn: Callable[[Any], Any], items: Iterable[Any], *, retries: int = 1,
                  on_progress: ProgressFn | None = None) -> Iterator[Any]:
        """One result per item, in input order (``vrtools.executor.TaskResult``)."""
        ...


def failure_reason(error: Any, done: str, doing: str) -> str:
    """Why a task failed, for the user (``error``: a ``vrtools.executor.TaskError``): ``not {done}: ...``
    when its worker process died on every attempt, else an internal error to report (the task
    raised what a bad input does not: a bug), e.g. ``failure_reason(err, "linted", "linting")``."""
    if getattr(error, "worker_lost", False):
        return f"not {done}: {error.message}"
    return f"internal error while {doing} it: {error} (please report it)"
