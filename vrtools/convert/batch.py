"""``vrtool convert IN... OUT/``: one conversion per input, each a task on vrtools' executor.

:func:`batch_jobs` makes the jobs (one picklable :class:`ConvertJob` per input), :func:`run_batch`
runs them with an executor's ``map_tasks`` (:mod:`vrtools.executor`: local processes, or Dask) and
yields one :class:`BatchItem` per input, in input order, as soon as it and those before it are
done. A bad input fails its own job, never the batch: :func:`convert_job`, the task, returns the
input error as a message instead of raising, the same in this process and in a worker. The task
writes its outputs itself (atomically, through the writers), so a task run again after its worker
died writes them again, and a killed one leaves no half-written file: only a hidden temporary file,
which :func:`remove_stale_temporaries` removes once the batch is done.

Paths are used as given: relative ones are relative to the working folder of the process running
the task. Local worker processes and a ``local:N`` Dask cluster share this process's folder; the
workers of a remote Dask scheduler have their own, so :func:`run_batch` sends them absolute paths
(``executor.shares_folder`` False), which must name the same files there: shared storage mounted
at the same path (:func:`missing_outputs` finds outputs written somewhere this process cannot see).
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator, Sequence

from ..vray.mesh import MeshError
from .pipeline import ConvertOptions, ConvertResult, convert, convert_frames_per_file, convert_nodes
from ..tasks import TaskRunner, failure_reason

__all__ = ["BatchItem", "ConvertJob", "JobOutcome", "absolute_job", "batch_jobs", "convert_any", "convert_batch", "convert_job",
           "missing_outputs", "remove_stale_temporaries", "run_batch"]


@dataclass(frozen=True)
class ConvertJob:
    """One conversion of a batch: ``inputs`` into ``output``, with ``options``."""

    inputs: tuple[str, ...]
    output: str
    options: ConvertOptions


@dataclass(frozen=True)
class JobOutcome:
    """What :func:`convert_job` returns: the results, or the input error as the message that
    names the file (``path:line: message``), with no results."""

    results: list[ConvertResult] = field(default_factory=list)
    error: str | None = None


@dataclass(frozen=True)
class BatchItem:
    """One job of a batch as the client sees it: its results or its error message, how often it
    was started (more than once when a worker process died under it) and where it ran last."""

    job: ConvertJob
    results: list[ConvertResult]
    error: str | None
    attempts: int = 1
    worker: str | None = None
    worker_lost: bool = False       # failed because its worker process died on every attempt

    @property
    def ok(self) -> bool:
        return self.error is None

    @property
    def retried(self) -> bool:
        """The job was run again because a worker process died while it ran (or beside it)."""
        return self.attempts > 1

    @property
    def input(self) -> str:
        """The input, for messages (the first one when a job has several)."""
        return self.job.inputs[0] if self.job.inputs else self.job.output


def batch_jobs(inputs: Sequence[str], folder: str, options: ConvertOptions | None = None, *,
               fmt: str = "vrmesh") -> list[ConvertJob]:
    """One job per input, writing ``folder/<input stem>.<fmt>``. Two different inputs with the
    same stem (``a.obj``, ``a.ply``) would write one file, the last to finish winning: a
    ValueError naming both, before anything runs (one file named twice is converted twice)."""
    o = options or ConvertOptions()
    jobs: list[ConvertJob] = []
    claimed: dict[str, str] = {}
    for path in inputs:
        output = str(Path(folder) / f"{Path(path).stem}.{fmt}")
        key = os.path.normcase(os.path.abspath(output))
        if key in claimed and os.path.realpath(claimed[key]) != os.path.realpath(path):
            raise ValueError(f"'{claimed[key]}' and '{path}' would both be converted to '{output}': "
                             "rename one, or convert them into different folders")
        claimed[key] = path
        jobs.append(ConvertJob((path,), output, o))
    return jobs


def convert_any(inputs: Sequence[str], output: str, options: ConvertOptions,
                tell: Callable[[str], None] | None = None,
                bar: Callable[[str, float], None] | None = None) -> list[ConvertResult]:
    """One conversion as ``vrtool convert IN... OUT`` does it: ``per_node`` one output per mesh,
    ``one_frame_per_file`` one per frame, else one output. ``tell`` gets a line per step, ``bar``
    the overall fraction (see :func:`vrtools.convert.pipeline.convert`). Raises on bad input."""
    if options.per_node:
        return convert_nodes(list(inputs), output, options, tell)
    if options.one_frame_per_file:
        return convert_frames_per_file(list(inputs), output, options, tell, bar)
    return [convert(list(inputs), output, options, tell, bar)]


def convert_job(job: ConvertJob) -> JobOutcome:
    """The task of a batch (module level: workers import it by name): the job's conversion, its
    input error caught and returned as the message naming the file. The same in this process and
    in a worker, so a bad file is reported and skipped the same way by every executor."""
    try:
        return JobOutcome(convert_any(job.inputs, job.output, job.options))
    except MeshError as err:
        return JobOutcome([], str(err))
    except OSError as err:
        return JobOutcome([], f"vrtool: {err}")


def absolute_job(job: ConvertJob) -> ConvertJob:
    """The job with absolute input and output paths (for workers whose working folder is not
    this process's: the workers of a remote Dask scheduler)."""
    return ConvertJob(tuple(os.path.abspath(p) for p in job.inputs), os.path.abspath(job.output), job.options)


def _failure(job: ConvertJob, error: Any) -> str:
    """The message of a job whose task failed (``error``: a ``TaskError``): its worker died on
    every attempt, or the task raised what a bad input does not (a bug)."""
    where = job.inputs[0] if job.inputs else job.output
    return f"{where}: {failure_reason(error, 'converted', 'converting')}"


def run_batch(executor: TaskRunner, jobs: Sequence[ConvertJob], *, retries: int = 1,
              on_progress: Callable[[int, int], None] | None = None) -> Iterator[BatchItem]:
    """Run ``jobs`` on ``executor`` (see :meth:`vrtools.executor.Executor.map_tasks`) and yield a
    :class:`BatchItem` per job in input order, each as soon as it and those before it are done.
    A job whose worker process died is run again, up to ``retries`` times; one that failed on
    every attempt is an item with its error, like a bad file, and the others go on.
    ``on_progress(done, total)`` follows the tasks as they finish."""
    if not getattr(executor, "shares_folder", True):      # a remote cluster: its workers have their own folder
        jobs = [absolute_job(job) for job in jobs]
    for r in executor.map_tasks(convert_job, list(jobs), retries=retries, on_progress=on_progress):
        job: ConvertJob = r.item
        if r.error is not None:
            yield BatchItem(job, [], _failure(job, r.error), r.attempts, r.worker,
                            bool(getattr(r.error, "worker_lost", False)))
        else:
            outcome: JobOutcome = r.value
            yield BatchItem(job, list(outcome.results), outcome.error, r.attempts, r.worker)


def missing_outputs(items: Iterable[BatchItem]) -> list[str]:
    """The files the items' results name (every file written, an OBJ's .mtl too) that do not
    exist here: a worker on another machine, or in another folder, wrote them where this process
    cannot see them."""
    return [f for item in items for r in item.results for f in (r.files or [r.output]) if not os.path.exists(f)]


def _temporaries_of(output: str) -> re.Pattern[str]:
    """The names the atomic writers give their temporary files (and second names of replaced
    originals) for ``output`` and the files named after it (``OUT_0001``, ``OUT_node``, an OBJ's
    .mtl): ``.NAME.XXXXXXXX.tmp`` / ``.orig`` beside it."""
    stem = re.escape(Path(output).stem)
    return re.compile(rf"\.{stem}(?:[._].*)?\.[a-z0-9_]{{8}}\.(?:tmp|orig)")


def remove_stale_temporaries(items: Iterable[BatchItem]) -> list[str]:
    """Remove the temporary files that worker processes killed in the middle of writing left
    beside the outputs (a killed process cannot remove its own; the job's next attempt wrote its
    outputs anew under other names). Only the folders of jobs that were run again or lost their
    worker are looked at; call it when no task of the batch runs any more. The files removed."""
    removed: list[str] = []
    for item in items:
        if not (item.retried or item.worker_lost):
            continue
        target = os.path.realpath(item.job.output)
        folder, pattern = os.path.dirname(target), _temporaries_of(target)
        try:
            names = sorted(os.listdir(folder))
        except OSError:
            continue
        for name in names:
            path = os.path.join(folder, name)
            if pattern.fullmatch(name) and path not in removed:
                try:
                    os.unlink(path)
                except FileNotFoundError:
                    continue
                removed.append(path)
    return removed


def convert_batch(executor: TaskRunner, inputs: Sequence[str], folder: str, options: ConvertOptions | None = None,
                  *, fmt: str = "vrmesh", retries: int = 1,
                  on_progress: Callable[[int, int], None] | None = None) -> list[BatchItem]:
    """Convert every input into ``folder`` (created when missing) as ``vrtool convert IN... OUT/``
    does, on ``executor``; the items in input order. For scripts and benchmarks::

        with executor_for("local:2") as ex:         # or executor_for(None, jobs)
            items = convert_batch(ex, paths, "out")
            assert all(item.ok for item in items) and not missing_outputs(items)
    """
    Path(folder).mkdir(parents=True, exist_ok=True)
    items = list(run_batch(executor, batch_jobs(inputs, folder, options, fmt=fmt), retries=retries,
                           on_progress=on_progress))
    remove_stale_temporaries(items)
    return items
