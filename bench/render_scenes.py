"""Render speed on real scenes: the corpus scenes under ../shared/corpus/vrscene (skipped cleanly when
the corpus is absent) and the ``vrtool demo`` scene, at a fixed size, spp and seed.

Prints a table (scene, size, spp, wall seconds, Mrays/s, CPU seconds of both render threads;
``--repeat`` keeps the fastest wall time of several runs, as the machine may be shared).
``--save DIR`` keeps each image as .npy;
``--compare DIR`` reports how far each image is from the one saved there (a speed change must not
change the expected image: with the same seed the difference should be at float rounding level,
or, where random numbers are consumed differently, within the noise).

    .venv/bin/python bench/render_scenes.py [--width 320] [--spp 16] [--seed 0] [--repeat 3] [--markdown]
    .venv/bin/python bench/render_scenes.py --only hazelden --profile   # pyinstrument, one scene
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from vrtools.parse import load  # noqa: E402
from vrtools.render import compile_scene, default_jobs, render_compiled, tune_malloc  # noqa: E402

CORPUS = os.path.normpath(os.path.join(ROOT, "..", "shared", "corpus", "vrscene"))

#: corpus scenes with geometry and lights (the blender_exporter presets are settings-only blocks)
SCENES = [
    "hazelden/nested_dielectric_glass_cups.vrscene",
    "domemaster/DomemasterStereo_Boxworld_center.vrscene",
    "domemaster/LatLongStereo_Boxworld_right.vrscene",
    "domemaster/vray2_DomemasterStereo.vrscene",
    "fabric/test.vrscene",
]


def demo_scene(folder: str) -> str:
    """The ``vrtool demo`` scene (OBJ -> .vrmesh proxy, rectangle light, dome) written into ``folder``."""
    from pathlib import Path

    from vrtools.convert.pipeline import convert
    from vrtools.demo import build_scene, write_plinth_obj
    from vrtools.parse import dump
    out = Path(folder)
    write_plinth_obj(out / "plinth.obj")
    convert([str(out / "plinth.obj")], str(out / "plinth.vrmesh"))
    path = out / "demo.vrscene"
    dump(build_scene("plinth.vrmesh", width=320, height=240), path)
    return str(path)


def scene_list(tmp: str, only: list[str] | None, corpus: str = CORPUS) -> list[tuple[str, str]]:
    """(label, path) of every scene to render: the corpus scenes present, then the demo."""
    found = []
    if os.path.isdir(corpus):
        for rel in SCENES:
            path = os.path.join(corpus, rel)
            if os.path.exists(path):
                found.append((os.path.splitext(os.path.basename(rel))[0], path))
    else:
        print(f"# corpus not found at {corpus}: rendering the demo scene only", file=sys.stderr)
    found.append(("demo", demo_scene(tmp)))
    if only:
        found = [(k, p) for k, p in found if any(o in k or o in p for o in only)]
    return found


def render_one(path: str, width: int, spp: int, seed: int, profile: bool = False, jobs: int = 1):
    """Compile and render ``path``; returns (image, summary, compile seconds)."""
    t0 = time.perf_counter()
    cs = compile_scene(load(path), width=width, base_dir=os.path.dirname(path))
    t_compile = time.perf_counter() - t0
    if profile:   # in this process: pyinstrument samples the thread it starts in
        jobs = 1
        from pyinstrument import Profiler
        prof = Profiler(interval=0.002)
        prof.start()
    cpu0 = _cpu()
    res = render_compiled(cs, spp=spp, seed=seed, jobs=jobs)
    res.summary.cpu_s = _cpu() - cpu0   # every process's CPU time: less disturbed by other load
    if profile:
        prof.stop()
        print(prof.output_text(unicode=False, color=False, show_all=False))
    return res.image, res.summary, t_compile


def _cpu() -> float:
    """CPU seconds of this process and of its finished worker processes."""
    import resource
    a, b = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return a.ru_utime + a.ru_stime + b.ru_utime + b.ru_stime


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--width", type=int, default=320)
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--corpus", default=CORPUS, help="folder of the corpus scenes (default: %(default)s)")
    ap.add_argument("--only", nargs="*", help="scenes whose label or path contains one of these")
    ap.add_argument("--save", help="folder to keep each image in (.npy)")
    ap.add_argument("--compare", help="folder of images saved before: print the difference")
    ap.add_argument("--repeat", type=int, default=1, help="render each scene this many times, keep the fastest")
    ap.add_argument("--profile", action="store_true", help="pyinstrument each render")
    ap.add_argument("--markdown", action="store_true")
    ap.add_argument("--jobs", type=int, default=default_jobs(), help="worker processes (default: one per core)")
    args = ap.parse_args()
    tune_malloc()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, path in scene_list(tmp, args.only, args.corpus):
            img, s, tc = render_one(path, args.width, args.spp, args.seed, args.profile, args.jobs)
            for _ in range(args.repeat - 1):   # the machine may be shared: the fastest run is the least disturbed
                _, s2, _ = render_one(path, args.width, args.spp, args.seed, jobs=args.jobs)
                s = s2 if s2.time_s < s.time_s else s
            diff = ""
            if args.compare and os.path.exists(os.path.join(args.compare, label + ".npy")):
                ref = np.load(os.path.join(args.compare, label + ".npy"))
                scale = max(float(np.abs(ref).mean()), 1e-12)
                diff = (f"max|d|/mean {np.abs(img - ref).max() / scale:.2e}, "
                        f"mean d/mean {(img.mean() - ref.mean()) / scale:+.2e}")
            if args.save:
                os.makedirs(args.save, exist_ok=True)
                np.save(os.path.join(args.save, label + ".npy"), img)
            rows.append((label, f"{s.width}x{s.height}", s.spp, s.time_s, s.mrays_per_s, s.cpu_s, tc, diff))
            print(f"# {label}: {s.line()} compile {tc:.2f} s {diff}", file=sys.stderr)
    if args.markdown:
        print("| scene | size | spp | seconds | Mrays/s | CPU s |")
        print("|---|---|---:|---:|---:|---:|")
        for label, size, spp, t, mr, cpu, *_ in rows:
            print(f"| {label} | {size} | {spp} | {t:.2f} | {mr:.2f} | {cpu:.2f} |")
    else:
        print(f"{'scene':<36} {'size':>9} {'spp':>4} {'seconds':>8} {'Mrays/s':>8} {'CPU s':>7} {'compile':>8}  diff")
        for label, size, spp, t, mr, cpu, tc, diff in rows:
            print(f"{label:<36} {size:>9} {spp:>4} {t:>8.2f} {mr:>8.2f} {cpu:>7.2f} {tc:>8.2f}  {diff}")


if __name__ == "__main__":
    main()
