"""Time against error for vrtools.render on the Cornell box (fixtures/render/cornell.vrscene),
against Mitsuba 3 (scalar_rgb, and llvm_ad_rgb when LLVM is available) at the same sample counts.

The reference is Mitsuba at --ref-spp (box filter, black non-reflecting light surface, unbounded
depth), rendered in --ref-parts independent parts whose spread measures its own noise; that noise
is taken off every image's mean squared error (it adds to all of them alike and pulls every ratio
towards 1). Reports wall time, RMSE (and the raw one), RMSE without the light's edge pixels,
relMSE, the image mean against the reference mean (bias), and Mrays/s for ours. Every timed
render, ours and Mitsuba's, is run --best-of times, in interleaved rounds (every render once, then
every render again: a drifting VM shifts them all alike), and its fastest time kept.

    .venv/bin/python bench/render.py [--spp 4 16 64] [--ref-spp 1024] [--variants scalar_rgb ...]
    .venv/bin/python bench/render.py --scaling [--scaling-spp 32] [--repeat 3] [--jobs 2]   # 1 vs N processes

``--thresholds T...`` adds our adaptive renders (``--noise-threshold T``, V-Ray's threshold model, at
most ``--adaptive-max-spp`` samples a pixel): the render a user gets by asking for a noise level
instead of a sample count. Equal time is then judged at Mitsuba's own points: our RMSE interpolated
(log-log) at the time Mitsuba took for each of its sample counts, against Mitsuba's RMSE there.

llvm_ad_rgb: Mitsuba 3.9's LLVM back end needs libLLVM 19 (Debian's ``libllvm19``, then
``DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1``); with only LLVM 14/15 ("Cannot
select fminimum") Mitsuba 3.5.2 with Dr.Jit 0.4.6 runs instead. Put that in a venv of its own and
name its interpreter after the variant:

    make bench-deps      # or by hand:
    python3 -m venv bench/_data/mitsuba35
    bench/_data/mitsuba35/bin/pip install mitsuba==3.5.2 drjit==0.4.6 numpy
    .venv/bin/python bench/render.py --variants scalar_rgb llvm_ad_rgb@bench/_data/mitsuba35/bin/python
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import subprocess
import sys
import tempfile
import time

from typing import Any, Callable

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "bench"))

import vrtools  # noqa: E402
from _machine import control, independent  # noqa: E402
from vrtools.render import compile_scene, default_jobs, render_compiled, render_scene, tune_malloc  # noqa: E402

SCENE = os.path.join(ROOT, "fixtures", "render", "cornell.vrscene")


def render_mitsuba(variant: str, spp: int, seed: int = 0, python: str | None = None) -> tuple[np.ndarray, float]:
    """Mitsuba's image and render time, through bench/_mitsuba_worker.py in a process of its own
    (under ``python``, another interpreter with its own Mitsuba, or this one): Dr.Jit's threads and
    memory then never share a process with our renders, whose worker processes are forked. JIT
    variants (llvm_*) are timed on a second, warm render so that kernel compilation is not counted."""
    warm = variant.startswith(("llvm", "cuda"))
    if python is None:
        if importlib.util.find_spec("mitsuba") is None:
            raise SystemExit("bench/render.py needs Mitsuba 3: run `make bench-deps` (or .venv/bin/pip install -e '.[bench]')")
        python = sys.executable
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "img.npy")
        cmd = [python, os.path.join(ROOT, "bench", "_mitsuba_worker.py"), variant, str(spp), str(seed), out]
        run = subprocess.run(cmd + (["--warm"] if warm else []), capture_output=True, text=True)
        if run.returncode != 0:
            raise SystemExit(f"Mitsuba {variant} under {python} failed:\n{run.stderr[-2000:]}")
        return np.load(out), float(run.stdout.split()[-1])


def metrics(img: np.ndarray, ref: np.ndarray, mask: np.ndarray, ref_var: np.ndarray) -> tuple[float, float, float, float]:
    """(RMSE, RMSE without the light's edge, relMSE, raw RMSE) of ``img`` against the reference
    ``ref``. A reference has noise of its own, which adds its variance to every image's mean squared
    error alike and pulls all ratios towards 1; ``ref_var`` (per pixel and channel, the variance of
    the reference's mean, estimated from its independent parts) is taken off: for an image
    independent of the reference, E[(img - ref)^2] = E[(img - truth)^2] + Var(ref). The raw RMSE
    is returned too."""
    err = (img - ref) ** 2
    floor = 1e-12
    rmse = float(np.sqrt(max(err.mean() - ref_var.mean(), floor)))
    rmse_m = float(np.sqrt(max(err[mask].mean() - ref_var[mask].mean(), floor)))
    rel = float(((err - ref_var) / (ref ** 2 + 0.01)).mean())
    return rmse, rmse_m, rel, float(np.sqrt(err.mean()))


LABELS = {"ours": "vrtools.render", "adaptive": "vrtools.render, noise threshold", "scalar_rgb": "Mitsuba 3 scalar_rgb", "llvm_ad_rgb": "Mitsuba 3 llvm_ad_rgb"}


def plot(rows: list[tuple], path: str, title: str = "Cornell box 256x256: error against render time") -> None:
    """A log-log plot of RMSE against wall time, one line per renderer, each point labelled with its
    samples per pixel (matplotlib: the ``bench`` extra)."""
    try:
        import matplotlib
    except ImportError:
        raise SystemExit("--plot needs matplotlib: .venv/bin/pip install -e '.[bench]'") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.4), dpi=100)
    for name in dict.fromkeys(r[0] for r in rows):
        pts = sorted((r[2], r[3], r[1]) for r in rows if r[0] == name)
        t, e, spp = zip(*pts)
        ax.plot(t, e, marker="o", label=LABELS.get(name, name))
        for x, y, n in pts:
            ax.annotate(f"{n}", (x, y), textcoords="offset points", xytext=(4, 4), fontsize=7)
    from matplotlib.ticker import FuncFormatter
    ax.set_xscale("log")
    ax.set_yscale("log")
    def minor(v: float, _: object) -> str:       # label 2x and 5x between the decades, as plain numbers
        lead = round(v / 10 ** np.floor(np.log10(v)), 6)
        return f"{v:g}" if lead in (2.0, 5.0) else ""
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        axis.set_minor_formatter(FuncFormatter(minor))
    ax.set_xlabel("wall time per image (s, log scale)")
    ax.set_ylabel("RMSE against the reference (log scale)")
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(title="renderer (labels: spp)", fontsize=8, title_fontsize=8)
    fig.tight_layout()
    fig.savefig(path, metadata={"Software": None})    # no matplotlib version/date stamp in the file
    plt.close(fig)


Run = tuple[np.ndarray, float, Any]
"""One timed render: its image, its time, and our summary (None for Mitsuba's)."""


def interleaved(renders: list[Callable[[], Run]], times: int) -> list[Run]:
    """Every render run ``times`` times in interleaved rounds (each once, then each again) and its
    fastest run kept (the image is the same every time: same seed). A VM whose speed drifts during
    the run then slows every renderer's points alike, instead of whichever ran in a slow spell: in
    one run with ours all first and Mitsuba's after, our renders took 1.7x their usual time."""
    best: list[Run | None] = [None] * len(renders)
    for _ in range(max(1, times)):
        for i, render in enumerate(renders):
            run = render()
            if best[i] is None or run[1] < best[i][1]:   # type: ignore[index]
                best[i] = run
    return best  # type: ignore[return-value]


def _ours(res: Any) -> Run:
    return res.image, res.summary.time_s, res.summary


def scaling(spp: int, repeat: int, jobs_list: list[int]) -> None:
    """Wall time of the Cornell box at ``spp`` on 1 and more worker processes, alternated
    ``repeat`` times (the fastest kept: the machine may be shared), CPU time of all processes, the
    speed-up against 1 process, and whether the images are the same bit for bit. Beside each, a
    control: the same number of processes running pure-Python arithmetic, which shows how far the
    machine itself lets 2 busy processes go (a shared VM's cores are not always two whole cores),
    and the same render traced by independent processes sharing nothing (:func:`independent`)."""
    import resource

    def cpu() -> float:
        a, b = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
        return a.ru_utime + a.ru_stime + b.ru_utime + b.ru_stime
    cs = compile_scene(vrtools.load(SCENE))
    best: dict[int, tuple[float, float]] = {}
    ctrl: dict[int, float] = {}
    alone: dict[int, float] = {}
    images: dict[int, np.ndarray] = {}
    for _ in range(repeat):
        for jobs in jobs_list:
            c0, t0 = cpu(), time.perf_counter()
            res = render_compiled(cs, spp=spp, seed=1, jobs=jobs)
            wall, used = time.perf_counter() - t0, cpu() - c0
            if jobs not in best or wall < best[jobs][0]:
                best[jobs] = (wall, used)
            images[jobs] = res.image
            ctrl[jobs] = min(ctrl.get(jobs, float("inf")), control(jobs))
            alone[jobs] = min(alone.get(jobs, float("inf")), independent(cs, spp, jobs))
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"scaling: Cornell box 256x256, {spp} spp, best of {repeat} (load average {load:.2f} at the end)")
    print(f"{'processes':>10}{'wall s':>9}{'cpu s':>9}{'speed-up':>10}{'same image':>12}{'control s':>11}{'control speed-up':>18}"
          f"{'independent s':>15}{'independent speed-up':>22}")
    w1, c1, a1 = best[jobs_list[0]][0], ctrl[jobs_list[0]], alone[jobs_list[0]]
    for jobs in jobs_list:
        wall, used = best[jobs]
        same = np.array_equal(images[jobs], images[jobs_list[0]])
        # the control does ``jobs`` times the work of one process
        print(f"{jobs:>10}{wall:>9.2f}{used:>9.2f}{w1 / wall:>10.2f}{'yes' if same else 'NO':>12}"
              f"{ctrl[jobs]:>11.2f}{jobs * c1 / ctrl[jobs]:>18.2f}{alone[jobs]:>15.2f}{a1 / alone[jobs]:>22.2f}")
    print("control: pure-Python arithmetic, no memory traffic; independent: the same passes traced by processes "
          "that share nothing (their own tracer and BVH), the ceiling of any split over processes")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--spp", type=int, nargs="+", default=[4, 16, 64])
    ap.add_argument("--ref-spp", type=int, default=1024)
    ap.add_argument("--best-of", type=int, default=2,
                    help="Time every render (ours and Mitsuba's) this many times and keep the fastest.")
    ap.add_argument("--ref-parts", type=int, default=4,
                    help="Render the reference as this many independent parts (seeds): their spread "
                         "measures the reference's own noise, which is taken off every RMSE.")
    ap.add_argument("--variants", nargs="*", default=["scalar_rgb"],
                    help="Mitsuba variants; VARIANT@PYTHON runs it under another interpreter")
    ap.add_argument("--plot", default=None, help="Write the time-against-RMSE curve as a PNG here.")
    ap.add_argument("--jobs", type=int, default=default_jobs(), help="Worker processes for our renders.")
    ap.add_argument("--scaling", action="store_true",
                    help="Only measure the speed-up on 1 and --jobs processes (no Mitsuba needed).")
    ap.add_argument("--scaling-spp", type=int, default=32)
    ap.add_argument("--target-rmse", type=float, default=0.01, help="Report the time each renderer needs for it.")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--thresholds", type=float, nargs="*", default=[],
                    help="Also render ours adaptively at these noise thresholds (e.g. 0.08 0.04 0.02 0.01).")
    ap.add_argument("--adaptive-max-spp", type=int, default=4096)
    args = ap.parse_args()
    tune_malloc()   # as `vrtool render` does
    if args.scaling:
        scaling(args.scaling_spp, args.repeat, sorted({1, args.jobs}))
        return
    specs = [(v.split("@", 1)[0], v.split("@", 1)[1] if "@" in v else None) for v in args.variants]
    args.variants = [v for v, _ in specs]
    pythons = dict(specs)
    ref_variant = args.variants[0] if args.variants else "scalar_rgb"
    parts = [render_mitsuba(ref_variant, args.ref_spp // args.ref_parts, seed=12345 + i, python=pythons.get(ref_variant))
             for i in range(args.ref_parts)]
    stack = np.stack([img for img, _ in parts])
    ref, t_ref = stack.mean(axis=0), sum(t for _, t in parts)
    ref_var = stack.var(axis=0, ddof=1) / args.ref_parts     # the variance of the reference's own mean
    # the light's edge pixels dominate the squared error: also report RMSE without them
    lum = ref.mean(axis=2)
    light = lum > 5.0
    edge = np.zeros_like(light)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            edge |= np.roll(np.roll(light, dy, 0), dx, 1)
    mask = ~edge
    print(f"reference: Mitsuba {args.variants[0] if args.variants else 'scalar_rgb'} {args.ref_spp} spp in "
          f"{args.ref_parts} independent parts, {t_ref:.1f} s, mean {ref.mean():.5f}, its own noise RMSE "
          f"{np.sqrt(ref_var.mean()):.4f} (taken off every RMSE below; 'raw' keeps it), "
          f"masked {mask.mean() * 100:.1f}% of pixels kept")
    print(f"{'renderer':<22}{'spp':>6}{'time s':>9}{'RMSE':>10}{'raw':>8}{'RMSE mask':>11}{'relMSE':>10}{'mean/ref':>10}"
          f"{'Mrays/s':>9}")
    rows = []
    scene = vrtools.load(SCENE)
    # (row name, label, spp (None: adaptive, its mean spp), render): ours fixed and adaptive, Mitsuba's
    renders: list[tuple[str, str, int | None, Callable[[], Run]]] = []
    for spp in args.spp:
        renders.append(("ours", "vrtools.render", spp,
                        lambda spp=spp: _ours(render_scene(scene, spp=spp, seed=1, jobs=args.jobs))))
    for th in args.thresholds:
        renders.append(("adaptive", "vrtools.render t=" + format(th, "g"), None,
                        lambda th=th: _ours(render_scene(scene, noise_threshold=th, spp=args.adaptive_max_spp,
                                                         seed=1, jobs=args.jobs))))
    for variant in args.variants:
        for spp in args.spp:
            renders.append((variant, "mitsuba " + variant, spp,
                            lambda v=variant, spp=spp: (*render_mitsuba(v, spp, seed=7, python=pythons[v]), None)))
    for (name, label, spp, _), (img, t, s) in zip(renders, interleaved([r[3] for r in renders], args.best_of)):
        r = metrics(img, ref, mask, ref_var)
        n = s.mean_spp if spp is None else spp
        rows.append((name, round(n), t, *r))
        speed = f"{s.mrays_per_s:>9.2f}" if s is not None else f"{'':>9}"
        print(f"{label:<22}{n:>6.0f}{t:>9.2f}{r[0]:>10.4f}{r[3]:>8.4f}{r[1]:>11.4f}{r[2]:>10.5f}"
              f"{img.mean() / ref.mean():>10.4f}{speed}")
    # equal-time ratio: interpolate log RMSE against log time for each renderer
    ours = [(t, e) for n, _, t, e, *_ in rows if n == "ours"]
    for variant in args.variants:
        theirs = [(t, e) for n, _, t, e, *_ in rows if n == variant]
        lt, le = np.log([t for t, _ in theirs]), np.log([e for _, e in theirs])
        slope, icpt = np.polyfit(lt, le, 1)
        for t, e in ours:
            print(f"equal time {t:.2f} s: our RMSE / Mitsuba {variant} RMSE = {e / np.exp(icpt + slope * np.log(t)):.2f}")
    # at Mitsuba's own points: each of our curves (log-log fit) at the time Mitsuba took
    ours_names = ["ours"] + (["adaptive"] if args.thresholds else [])
    fits, spans = {}, {}
    for name in ours_names:
        pts = [(t, e) for n, _, t, e, *_ in rows if n == name]
        fits[name] = np.polyfit(np.log([t for t, _ in pts]), np.log([e for _, e in pts]), 1)
        spans[name] = (min(t for t, _ in pts), max(t for t, _ in pts))

    def at(name: str, t: float, e: float) -> str:
        lo, hi = spans[name]
        outside = " (extrapolated: measured %.2f-%.2f s)" % (lo, hi) if not lo <= t <= hi else ""
        return f"{LABELS[name]} {np.exp(np.polyval(fits[name], np.log(t))) / e:.2f}{outside}"
    for variant in args.variants:
        for n, spp, t, e, *_ in rows:
            if n == variant:
                ratios = ", ".join(at(name, t, e) for name in ours_names)
                print(f"at Mitsuba {variant} {spp} spp ({t:.2f} s): our RMSE / theirs = {ratios}")
    # time to a target RMSE: the log-log fit of each renderer's (time, RMSE) points, solved for it
    for name in [*ours_names, *args.variants]:
        pts = [(t, e) for n, _, t, e, *_ in rows if n == name]
        slope, icpt = np.polyfit(np.log([t for t, _ in pts]), np.log([e for _, e in pts]), 1)
        print(f"time to RMSE {args.target_rmse:g}: {LABELS.get(name, name)} "
              f"{np.exp((np.log(args.target_rmse) - icpt) / slope):.1f} s (fit RMSE ~ t^{slope:.2f})")
    if args.plot:
        plot(rows, args.plot)
        print(f"plot: {args.plot} (RMSE against wall time, log-log, one labelled line per renderer)")
    # converged mean: ours at the largest spp against the reference
    big = render_scene(scene, spp=max(args.spp), seed=99, jobs=args.jobs).image
    print(f"bias check: our mean / Mitsuba reference mean = {big.mean() / ref.mean():.4f} (per channel "
          f"{np.round(big.mean(axis=(0, 1)) / ref.mean(axis=(0, 1)), 4).tolist()})")


if __name__ == "__main__":
    main()
