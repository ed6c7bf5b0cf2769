"""Executor overhead per task, and real batches (convert, a tiled render) on 1 vs 2 workers.

    .venv/bin/python bench/scale.py [--tasks 400] [--workers 2] [--repeat 3] [--scheduler tcp://HOST:PORT]
                                    [--meshes 200] [--tiles 16] [--work-repeat 3] [--markdown]

N trivial tasks (``fn(i) -> i``) through ``vrtools.executor``: in this process (``jobs=1``, the
anchor: the cost of the loop itself), a local pool of ``--workers`` processes, and a Dask
``local:W`` cluster (plus ``--scheduler`` if given: a running cluster). Per task is the steady
state, best of ``--repeat`` batches on a warm executor; start-up (pool or cluster, and the first
batch) is shown on its own. Target: Dask below 50 ms of overhead per task. A Dask batch runs
several small items per task (``vrtools.executor.chunk_sizes``); the ``retries=0`` row, which
is not chunked, shows the cost of one Dask task per item.

A second table shows the cost model of ``shared()``: ``--shared-tasks`` tasks each reading an
``--shared-mb`` MB object, sent per task inside the item against once per worker through a handle.

The workload table runs what ``vrtool convert IN... OUT/`` and ``vrtool render --tiles`` run
(``vrtools.convert.batch.convert_batch``, ``vrtools.render.distributed.render_tiles``): ``--meshes``
generated OBJ meshes (``--mesh-triangles`` each) converted to .vrmesh, and the Cornell box rendered
as ``--tiles`` tiles, each in this process (the anchor), on a local pool of ``--workers`` processes
and on a Dask ``local:W`` cluster. Each row is the whole batch as a user waits for it, the pool's
start and every worker's scene compile included (the cluster's own start is not: a user starts it
once); each row is the best of ``--work-repeat`` runs, each on a new executor, the rows run in
turn (this machine's run times drift by 20% and more during a run). The Dask rows run after the
local ones (a pool forks only while no Dask thread runs), beside a second anchor run they are
compared with. The Dask cluster is run twice: its first batch on cold workers (each imports vrtools and
its libraries; shown, not judged), then on a new cluster whose workers got the same warm-up as
this process before the anchor (``warm_workers``: imports and first calls, not this batch's
scene), as a cluster that has run a batch before is; the local pool forks from this warm process. Speed-up = anchor time / row time; target >= 1.8x on 2 cores for both. The outputs of every
row are checked to be byte-identical (meshes) and bit-identical (image) to the anchor's.

Two rows say what the machine and the anchor allow. "1 process pinned to 1 core" is the anchor
run with this thread's affinity set to one core: a 1-process conversion otherwise compresses
its .vrmesh voxels on threads (``vrtools.tasks.available_cores``) and uses more than one core,
so the parallel rows are shown again against it (1 core to 2). The control rows run the same
pure-Python arithmetic in 1 and in ``--workers`` processes at once: on a VM whose second core is
shared with other guests that ratio, not ``--workers``, is the ceiling of every speed-up here. The
ceiling rows trace the tiled render's passes on 1 and ``--workers`` independent processes that
share nothing (no executor, no tiles): what the machine gives the renderer's NumPy code itself.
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
from contextlib import nullcontext
from typing import Any, Callable

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))

from vrtools.executor import executor_for  # noqa: E402

sys.path.insert(0, HERE)
from _machine import control, independent, one_core  # noqa: E402

TARGET_MS = 50.0


def _noop(i: int) -> int:
    return i


def _length(arg: tuple[int, bytes]) -> int:
    return len(arg[1])


def _batch(ex: Any, fn: Callable[[Any], Any], items: list[Any], retries: int = 1) -> float:
    t = time.perf_counter()
    for r in ex.map_tasks(fn, items, retries=retries):
        r.unwrap()
    return time.perf_counter() - t


def measure(spec: tuple[str | None, int | None], n: int, repeat: int, retries: int = 1) -> tuple[float, float, str]:
    """(start-up seconds, best per-task seconds, description) for one executor (``retries=0``: on
    Dask, one task per item, as chunks are not made then)."""
    scheduler, jobs = spec
    t = time.perf_counter()
    with executor_for(scheduler, jobs) as ex:
        _batch(ex, _noop, list(range(max(1, ex.slots))))           # start the workers
        startup = time.perf_counter() - t
        per_task = min(_batch(ex, _noop, list(range(n)), retries) for _ in range(repeat)) / n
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


def make_meshes(folder: str, count: int, triangles: int) -> list[str]:
    """``count`` OBJ files of a deformed sphere of about ``triangles`` triangles each (UVs too),
    different per file (made once, kept in bench/_data)."""
    import numpy as np
    os.makedirs(folder, exist_ok=True)
    side = max(4, int((triangles / 2) ** 0.5))
    u, v = np.meshgrid(np.linspace(0, 1, side + 1), np.linspace(0, 1, side + 1))
    uv = np.stack([u.ravel(), v.ravel()], 1)
    i = np.arange(side)
    a = (i[:, None] * (side + 1) + i[None, :]).ravel()
    quads = np.stack([a, a + 1, a + side + 2, a + side + 1], 1) + 1
    faces = "".join(f"f {p}/{p} {q}/{q} {r}/{r} {t}/{t}\n" for p, q, r, t in quads.tolist())
    vts = "".join(f"vt {x:.6f} {y:.6f}\n" for x, y in uv.tolist())
    paths = []
    for k in range(count):
        path = os.path.join(folder, f"mesh{k:04d}.obj")
        paths.append(path)
        if os.path.exists(path):
            continue
        theta, phi = uv[:, 0] * 2 * np.pi, uv[:, 1] * np.pi
        r = 1.0 + 0.1 * np.sin((3 + k % 7) * theta) * np.sin((2 + k % 5) * phi)
        pos = np.stack([r * np.sin(phi) * np.cos(theta), r * np.sin(phi) * np.sin(theta), r * np.cos(phi)], 1)
        with open(path + ".tmp", "w") as f:
            f.write("".join(f"v {x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in pos.tolist()) + vts + faces)
        os.replace(path + ".tmp", path)
    return paths


PINNED = "pinned"
"""The scheduler of a spec that runs in this process on one core (``_machine.one_core``)."""


def _pinned(scheduler: str | None) -> Any:
    return one_core() if scheduler == PINNED else nullcontext()


def _real(spec: tuple[str | None, int | None]) -> tuple[str | None, int | None]:
    return ("processes", 1) if spec[0] == PINNED else spec


def convert_row(spec: tuple[str | None, int | None], meshes: list[str], out: str,
                prepare: Callable[[Any], None] = lambda ex: None) -> tuple[float, str]:
    """(seconds for the whole batch, description), the pool's start included (``prepare(ex)``
    runs before the clock starts)."""
    import shutil
    from vrtools.convert.batch import convert_batch, missing_outputs
    shutil.rmtree(out, ignore_errors=True)
    scheduler, jobs = spec
    with _pinned(scheduler), executor_for(*_real(spec)) as ex:
        where = ex.describe()
        prepare(ex)
        t = time.perf_counter()
        items = convert_batch(ex, meshes, out)
        took = time.perf_counter() - t
    bad = [i.error for i in items if not i.ok] + missing_outputs(items)
    if bad:
        raise SystemExit(f"convert batch failed: {bad[:3]}")
    return took, where


def render_row(spec: tuple[str | None, int | None], scene: str, tiles: int, width: int, spp: int,
               prepare: Callable[[Any], None] = lambda ex: None) -> tuple[float, Any, str]:
    """(seconds for the whole tiled render, the result, description)."""
    from vrtools.render.distributed import render_tiles
    scheduler, jobs = spec
    with _pinned(scheduler), executor_for(*_real(spec)) as ex:
        where = ex.describe()
        prepare(ex)
        t = time.perf_counter()
        result = render_tiles(scene, ex, tiles, spp=spp, width=width, height=width, seed=1)
        return time.perf_counter() - t, result, where


def workloads(args: argparse.Namespace, specs: list[tuple[str, tuple[str | None, int | None], bool]],
              anchors: dict[str, Any], control_rows: bool = False) -> list[list[str]]:
    """The batch rows for ``specs``, the first of which is the anchor (one process), and with
    ``control_rows`` the control's (``_machine.control`` on 1 and ``--workers`` processes). The specs
    run in turn ``--work-repeat`` times (interleaved, so that a machine that slows down or speeds
    up during the run shifts every row alike) and each row shows its best run; speed-ups are
    against this call's anchor. The first call's .vrmesh files and image are kept in ``anchors``
    and every later row must equal them. Local pools run before anything starts a Dask client: a
    pool forks its workers only while this process runs one thread (vrtools.executor.start_method),
    as it does in ``vrtool``."""
    import filecmp
    import numpy as np
    rows: list[list[str]] = []
    data = os.path.join(HERE, "_data", "scale")

    def prepare(warm: bool) -> Callable[[Any], None]:
        return (lambda ex: warm_workers(ex, args)) if warm else (lambda ex: None)

    def row(batch: str, name: str, took: float, anchor: float, tasks: int) -> list[str]:
        judged = name != specs[0][0] and not name.endswith(COLD) and name != ONE_CORE   # shown, not judged
        return [batch, name, f"{took:.2f}", f"{took / tasks * 1e3:.1f}", f"{anchor / took:.2f}x" if judged else "",
                ">= 1.8x" if judged else "", ("PASS" if anchor / took >= 1.8 else "FAIL") if judged else ""]

    def batch_rows(batch: str, times: dict[str, list[float]], tasks: int) -> list[list[str]]:
        """Every spec's best run against the anchor's, then the parallel rows against the 1-core run."""
        anchor = min(times[specs[0][0]])
        return ([row(batch, name, min(times[name]), anchor, tasks) for name, _, _ in specs]
                + against_one_core(batch, times, tasks))

    def against_one_core(batch: str, times: dict[str, list[float]], tasks: int) -> list[list[str]]:
        """The parallel rows again, against the 1-core run: the scaling from 1 core to 2."""
        if ONE_CORE not in times:
            return []
        base = min(times[ONE_CORE])
        return [[batch, f"{name}, against 1 core", f"{min(t):.2f}", f"{min(t) / tasks * 1e3:.1f}",
                 f"{base / min(t):.2f}x", "", ""]
                for name, t in times.items() if name not in (specs[0][0], ONE_CORE) and not name.endswith(COLD)]

    if args.meshes:
        meshes = make_meshes(os.path.join(data, f"meshes_{args.mesh_triangles}"), args.meshes, args.mesh_triangles)
        reference = os.path.join(data, "out_anchor")
        times: dict[str, list[float]] = {name: [] for name, _, _ in specs}
        for _ in range(args.work_repeat):
            for name, spec, warm in specs:
                first = "convert" not in anchors
                out = reference if first else os.path.join(data, "out_row")
                times[name].append(convert_row(spec, meshes, out, prepare(warm))[0])
                anchors["convert"] = True
                if not first:
                    names = sorted(os.listdir(reference))
                    _, diff, errors = filecmp.cmpfiles(reference, out, names, shallow=False)
                    if diff or errors or sorted(os.listdir(out)) != names:
                        raise SystemExit(f"{name}: the .vrmesh files differ from the anchor's: {(diff + errors)[:3]}")
        rows += batch_rows(f"convert {args.meshes} meshes ({args.mesh_triangles} tri)", times, args.meshes)
    if args.tiles:
        scene = os.path.join(os.path.dirname(HERE), "fixtures", "render", "cornell.vrscene")
        times = {name: [] for name, _, _ in specs}
        for _ in range(args.work_repeat):
            for name, spec, warm in specs:
                took, result, _ = render_row(spec, scene, args.tiles, args.render_width, args.render_spp, prepare(warm))
                times[name].append(took)
                if "image" not in anchors:
                    anchors["image"] = result.image
                elif not np.array_equal(result.image, anchors["image"]):
                    raise SystemExit(f"{name}: the tiled image differs from the anchor's")
        rows += batch_rows(f"render {args.tiles} tiles ({args.render_width}x{args.render_width}, {args.render_spp} spp)",
                           times, args.tiles)
    if control_rows:
        times = {"1 process": [], f"{args.workers} processes": []}
        for _ in range(args.work_repeat):
            times["1 process"].append(control(1))
            times[f"{args.workers} processes"].append(control(args.workers))
        one = min(times["1 process"])
        for name, t in times.items():
            jobs = 1 if name == "1 process" else args.workers
            rows.append(["control: pure-Python arithmetic, the same work per process", name, f"{min(t):.2f}", "",
                         f"{jobs * one / min(t):.2f}x" if jobs > 1 else "", "", ""])
        if args.tiles:
            rows += render_ceiling_rows(args)
    return rows


def render_ceiling_rows(args: argparse.Namespace) -> list[list[str]]:
    """The tiled render's work (its image at its spp) traced by 1 and by ``--workers`` independent
    processes sharing nothing and starting together (``_machine.independent``: no executor, no
    tiles, no pool start): the speed-up this machine gives the renderer's NumPy code on its own, the
    ceiling of the render rows above."""
    import vrtools
    from vrtools.render import compile_scene
    scene = os.path.join(os.path.dirname(HERE), "fixtures", "render", "cornell.vrscene")
    cs = compile_scene(vrtools.load(scene), width=args.render_width, height=args.render_width)
    times: dict[int, list[float]] = {1: [], args.workers: []}
    for _ in range(args.work_repeat):
        for jobs in times:
            times[jobs].append(independent(cs, args.render_spp, jobs))
    one = min(times[1])
    label = "ceiling: the render's passes on independent processes"
    return [[label, f"{jobs} process{'es' if jobs > 1 else ''}", f"{min(t):.2f}", "",
             f"{one / min(t):.2f}x" if jobs > 1 else "", "", ""] for jobs, t in times.items()]


ANCHOR = "1 process (anchor)"
COLD = ", cold workers (first batch)"
ANCHOR_AGAIN = "1 process (anchor, run again beside the Dask rows)"
ONE_CORE = "1 process pinned to 1 core"


def warm_up(args: argparse.Namespace) -> None:
    """One small conversion and render in this process before anything is timed, so that the
    anchor does not pay the first imports alone (the pools' workers inherit or import them too)."""
    _warm(*_warm_inputs(args))


def _warm_inputs(args: argparse.Namespace) -> tuple[str | None, str | None]:
    mesh = None
    if args.meshes:
        mesh = make_meshes(os.path.join(HERE, "_data", "scale", f"meshes_{args.mesh_triangles}"), 1,
                           args.mesh_triangles)[0]
    scene = os.path.join(os.path.dirname(HERE), "fixtures", "render", "cornell.vrscene") if args.tiles else None
    return mesh, scene


def _warm(mesh: str | None, scene: str | None) -> None:
    """A one-mesh conversion and a 16x16 one-sample render in this process (imports, first calls)."""
    import tempfile
    from vrtools.convert.batch import convert_batch
    from vrtools.render.distributed import render_tiles
    with executor_for("processes", 1) as ex, tempfile.TemporaryDirectory() as tmp:
        if mesh:
            convert_batch(ex, [mesh], tmp)
        if scene:
            render_tiles(scene, ex, 1, spp=1, width=16, height=16)


def warm_workers(ex: Any, args: argparse.Namespace) -> None:
    """The warm-up of :func:`warm_up` in every worker of a Dask executor, as the workers of a
    cluster that has run a batch before have had it (a forked pool's workers start warm). It
    renders another token's scene: no compiled scene is cached for the timed run."""
    if getattr(ex, "kind", "") == "dask":
        ex.client.run(_warm, *_warm_inputs(args))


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
    ap.add_argument("--meshes", type=int, default=200, help="meshes in the convert batch (0: skip)")
    ap.add_argument("--mesh-triangles", type=int, default=20000)
    ap.add_argument("--tiles", type=int, default=16, help="tiles of the render (0: skip)")
    ap.add_argument("--render-width", type=int, default=128)
    ap.add_argument("--render-spp", type=int, default=64)
    ap.add_argument("--work-repeat", type=int, default=3,
                    help="runs of each workload row, each on a new executor; the best is shown")
    ap.add_argument("--no-control", dest="control", action="store_false",
                    help="skip the control rows (pure-Python arithmetic on 1 and --workers processes)")
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args()
    began = time.perf_counter()

    have_dask = find_spec("distributed") is not None
    anchors: dict[str, Any] = {}
    warm_up(args)
    from vrtools.executor import start_method
    pool_start = start_method()
    work = workloads(args, [(ANCHOR, ("processes", 1), False),
                            (ONE_CORE, (PINNED, 1), False),
                            (f"{args.workers} local processes ({pool_start})", ("processes", args.workers), False)],
                     anchors, control_rows=args.control)
    specs: list[tuple[str, tuple[str | None, int | None], bool]] = [
        ("in-process (anchor)", ("processes", 1), False),
        (f"local pool, {args.workers} processes", ("processes", args.workers), False),
    ]
    if have_dask:
        specs.append((f"Dask local:{args.workers}", (f"local:{args.workers}", None), True))
        specs.append((f"Dask local:{args.workers}, one task per item (retries=0)", (f"local:{args.workers}", None), True))
        if args.scheduler:
            specs.append((f"Dask {args.scheduler}", (args.scheduler, None), True))

    rows, anchor = [], None
    for name, spec, is_dask in specs:
        startup, per_task, where = measure(spec, args.tasks, args.repeat, 0 if "retries=0" in name else 1)
        if anchor is None:
            anchor = per_task
        ms = per_task * 1e3
        verdict = ("PASS" if ms < TARGET_MS else "FAIL") if is_dask else ""
        rows.append([name, f"{startup:.2f}", f"{ms:.3f}", f"{per_task / anchor:.0f}x" if anchor else "",
                     f"< {TARGET_MS:.0f} ms" if is_dask else "", verdict])

    shared_rows = []
    shared_specs = [s for s in specs[1:] if "retries=0" not in s[0]]
    for name, spec, _ in shared_specs:
        inline, via = measure_shared(spec, args.shared_tasks, args.shared_mb)
        shared_rows.append([name, f"{inline:.2f}", f"{via:.2f}", f"{inline / via:.1f}x"])

    if have_dask:
        dask = (f"local:{args.workers}", None)
        dask_work = workloads(args, [(ANCHOR_AGAIN, ("processes", 1), False),
                                     (ONE_CORE, (PINNED, 1), False),
                                     (f"Dask local:{args.workers}{COLD}", dask, False),
                                     (f"Dask local:{args.workers}", dask, True)], anchors)
        work = [r for batch in dict.fromkeys(r[0] for r in work + dask_work)
                for r in work + dask_work if r[0] == batch]           # grouped by batch, anchor first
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
    if work:
        print()
        print(f"Workloads: the whole batch, pool start and worker compiles included, best of {args.work_repeat} runs; "
              "outputs identical to the anchor's")
        print()
        print(table(work, ["batch", "executor", "s", "ms per task", "speed-up", "target", "result"], args.markdown))


if __name__ == "__main__":
    main()
