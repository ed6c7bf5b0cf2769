"""Executor overhead per task: local process pool and Dask against the in-process anchor.

    .venv/bin/python bench/scale.py [--tasks 400] [--workers 2] [--repeat 3] [--scheduler tcp://HOST:PORT] [--markdown]

N trivial tasks (``fn(i) -> i``) through ``vrtools.executor``: in this process (``jobs=1``, the
anchor: the cost of the loop itself), a local pool of ``--workers`` processes, and a Dask
``local:W`` cluster (plus ``--scheduler`` if given: a running cluster). Per task is the steady
state, best of ``--repeat`` batches on a warm executor; start-up (pool or cluster, and the first
batch) is shown on its own. Target: Dask below 50 ms of overhead per task.

A second table shows the cost model of ``shared()``: ``--shared-tasks`` tasks each reading an
``--shared-mb`` MB object, sent per task inside the item against once per worker through a handle.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import time
from datetime import datetime, timezone
from importlib.util import find_spec
from typing import Any, Callable

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))

from vrtools.executor import executor_for  # noqa: E402

TARGET_MS = 50.0


def _noop(i: int) -> int:
    return i


def _length(arg: tuple[int, bytes]) -> int:
    return len(arg[1])


def _batch(ex: Any, fn: Callable[[Any], Any], items: list[Any]) -> float:
    t = time.perf_counter()
    for r in ex.map_tasks(fn, items):
        r.unwrap()
    return time.perf_counter() - t


def measure(spec: tuple[str | None, int | None], n: int, repeat: int) -> tuple[float, float, str]:
    """(start-up seconds, best per-task seconds, description) for one executor."""
    scheduler, jobs = spec
    t = time.perf_counter()
    with executor_for(scheduler, jobs) as ex:
        _batch(ex, _noop, list(range(max(1, ex.slots))))           # start the workers
        startup = time.perf_counter() - t
        per_task = min(_batch(ex, _noop, list(range(n))) for _ in range(repeat)) / n
        return startup, per_task, ex.describe()


def measure_shared(spec: tuple[str | None, int | None], n: int, mb: float) -> tuple[float, float]:
    """(seconds with the object in every item, seconds with one shared handle), warm executor."""
    scheduler, jobs = spec
    blob = os.urandom(int(mb * 1e6))
    with executor_for(scheduler, jobs) as ex:
        _batch(ex, _noop, list(range(max(1, ex.slots))))
        inline = _batch(ex, _length, [(i, blob) for i in range(n)])
        t = time.perf_counter()
        handle = ex.shared(blob)
        _batch(ex, _length, [(i, handle) for i in range(n)])
        via_handle = time.perf_counter() - t        # the scatter (Dask) or new pool (local) included
        return inline, via_handle


def git_rev() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=HERE, capture_output=True,
                              text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "?"


def table(rows: list[list[str]], header: list[str], markdown: bool) -> str:
    if markdown:
        lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        lines += ["| " + " | ".join(r) + " |" for r in rows]
        return "\n".join(lines)
    widths = [max(len(str(x)) for x in col) for col in zip(header, *rows)]
    fmt = "  ".join(f"{{:<{w}}}" for w in widths)
    return "\n".join(fmt.format(*r) for r in [header, *rows])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--tasks", type=int, default=400)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--scheduler", help="also measure a running Dask cluster (tcp://HOST:PORT)")
    ap.add_argument("--shared-mb", type=float, default=8.0)
    ap.add_argument("--shared-tasks", type=int, default=40)
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args()
    began = time.perf_counter()

    have_dask = find_spec("distributed") is not None
    specs: list[tuple[str, tuple[str | None, int | None], bool]] = [
        ("in-process (anchor)", ("processes", 1), False),
        (f"local pool, {args.workers} processes", ("processes", args.workers), False),
    ]
    if have_dask:
        specs.append((f"Dask local:{args.workers}", (f"local:{args.workers}", None), True))
        if args.scheduler:
            specs.append((f"Dask {args.scheduler}", (args.scheduler, None), True))

    rows, anchor = [], None
    for name, spec, is_dask in specs:
        startup, per_task, where = measure(spec, args.tasks, args.repeat)
        if anchor is None:
            anchor = per_task
        ms = per_task * 1e3
        verdict = ("PASS" if ms < TARGET_MS else "FAIL") if is_dask else ""
        rows.append([name, f"{startup:.2f}", f"{ms:.3f}", f"{per_task / anchor:.0f}x" if anchor else "",
                     f"< {TARGET_MS:.0f} ms" if is_dask else "", verdict])

    shared_rows = []
    shared_specs = [s for s in specs[1:]]
    for name, spec, _ in shared_specs:
        inline, via = measure_shared(spec, args.shared_tasks, args.shared_mb)
        shared_rows.append([name, f"{inline:.2f}", f"{via:.2f}", f"{inline / via:.1f}x"])

    print("# Executor overhead: bench/scale.py")
    print()
    print(f"- date: {datetime.now(timezone.utc).replace(microsecond=0).isoformat()}")
    print(f"- machine: {os.cpu_count()} cores, Linux {platform.release()}, Python {platform.python_version()}"
          + (f", distributed {__import__('distributed').__version__}" if have_dask else ", no distributed"))
    print(f"- vrtools git {git_rev()}; command: {' '.join([os.path.relpath(sys.executable), *sys.argv])}")
    print(f"- {args.tasks} trivial tasks per batch, best of {args.repeat} warm batches; start-up = executor "
          f"start + one first batch; total wall time {time.perf_counter() - began:.0f} s")
    if not have_dask:
        print("- distributed is not installed (pip install 'vrtools[dask]'): Dask rows skipped")
    print()
    print(table(rows, ["executor", "start-up s", "per task ms", "vs anchor", "target", "result"], args.markdown))
    print()
    print(f"shared(): {args.shared_tasks} tasks each reading a {args.shared_mb:g} MB object "
          "(handle column includes sending it once per worker)")
    print()
    print(table(shared_rows, ["executor", "in every item s", "shared handle s", "speed-up"], args.markdown))


if __name__ == "__main__":
    main()
