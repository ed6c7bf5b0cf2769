"""Lint speed against parse speed, measured in the same run.

    .venv/bin/python bench/lint.py [--size-mb 200] [--plugins 1000000] [--repeat 3] [--markdown] [--noise-only]

For the corpus and the generated scene of bench/parse.py (created on first use in bench/_data/):
lazy parse time (the anchor: ``load(recover=True)`` as the linter reads), lint time with only
the rules that need no geometry (target: within 1.5x of the anchor), and lint time with every rule
(which decodes all geometry; no target, shown against the parse+decode time).

``lint --fix`` (``lint_paths(copy, fix=True)``, what ``vrtool lint --fix`` runs, on a fresh copy of
the file each time; the copy is not timed) on the generated scene and on bench/parse.py's scene of
``--plugins`` small plugins (10^6 by default; 0 skips it): with every rule (the default selection)
and with the rules without geometry, each against the lazy parse (target: within 3x), and its
peak memory (VmHWM of a fresh child running it).

Noise is a watched number too: the findings of every rule over the whole corpus (each file linted
alone, as a user would), per severity and code. V-Ray wrote every corpus file, so an error there is
a false error; ``--noise-only`` prints just that table.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from typing import Callable

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import parse as parse_bench  # noqa: E402  (bench/parse.py: the generator and corpus finder)

from collections import Counter  # noqa: E402

from vrtools.lint import RULES, LintConfig, lint_file, lint_paths, lint_scene  # noqa: E402
from vrtools.parse import load  # noqa: E402

TARGET = 1.5
TARGET_FIX = 3.0


def best(n: int, fn: Callable[[], object]) -> float:
    times = []
    for _ in range(n):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def measure(name: str, paths: list[str], repeat: int) -> list[list[str]]:
    size = sum(os.path.getsize(p) for p in paths)
    non_geo = LintConfig(select=[c for c, r in RULES.items() if not r.needs_geometry])
    every = LintConfig(select=["ALL"])

    def parse_only() -> None:
        for p in paths:
            load(p, recover=True)

    def parse_decode() -> None:
        for p in paths:
            load(p, recover=True).decode_all()

    def lint_with(cfg: LintConfig) -> Callable[[], None]:
        def run() -> None:
            for p in paths:
                lint_scene(load(p, recover=True), cfg, p)
        return run

    t_parse = best(repeat, parse_only)
    t_decode = best(repeat, parse_decode)
    t_lint = best(repeat, lint_with(non_geo))
    t_all = best(repeat, lint_with(every))
    ratio = t_lint / t_parse
    mb = size / 1e6
    return [
        [name, "lazy parse (anchor)", f"{t_parse:.3f}", f"{mb / t_parse:.1f}", "", "", ""],
        [name, "lint, rules without geometry", f"{t_lint:.3f}", f"{mb / t_lint:.1f}", f"{ratio:.2f}x parse",
         f"<= {TARGET}x", "PASS" if ratio <= TARGET else "FAIL"],
        [name, "parse + decode all (anchor)", f"{t_decode:.3f}", f"{mb / t_decode:.1f}", "", "", ""],
        [name, "lint, every rule", f"{t_all:.3f}", f"{mb / t_all:.1f}", f"{t_all / t_decode:.2f}x parse+decode",
         "", ""],
    ]


def _fix_copy(path: str, work: str) -> str:
    """A fresh copy of ``path`` in ``work`` for a --fix run (which rewrites it)."""
    dest = os.path.join(work, os.path.basename(path))
    shutil.copyfile(path, dest)
    return dest


def non_geometry() -> LintConfig:
    return LintConfig(select=[c for c, r in RULES.items() if not r.needs_geometry])


def measure_fix(name: str, path: str, repeat: int, memory: bool, t_parse: float | None = None,
                unsafe: bool = False) -> list[list[str]]:
    """``lint --fix`` of one file (a fresh copy each run), every rule and rules without geometry
    (and with ``unsafe``, every rule with ``--unsafe-fixes``: a fix applied, the file written and
    linted again), against the lazy parse of the same file; and the peak memory of the every-rule
    run."""
    size = os.path.getsize(path)
    mb = size / 1e6
    rows = []
    with tempfile.TemporaryDirectory(dir=os.path.dirname(path)) as work:
        if t_parse is None:
            t_parse = best(repeat, lambda: load(path, recover=True))
            rows.append([name, "lazy parse (anchor)", f"{t_parse:.3f}", f"{mb / t_parse:.1f}", "", "", ""])
        variants = [("lint --fix, every rule (the default)", LintConfig(), False),
                    ("lint --fix, rules without geometry", non_geometry(), False)]
        if unsafe:
            variants.append(("lint --fix --unsafe-fixes, every rule", LintConfig(), True))
        for label, cfg, unsafe_fixes in variants:
            times = []
            fixed = 0
            for _ in range(repeat):
                copy = _fix_copy(path, work)
                t = time.perf_counter()
                run = lint_paths(copy, cfg, fix=True, unsafe_fixes=unsafe_fixes)
                times.append(time.perf_counter() - t)
                fixed = run.fixed
                del run
            if unsafe_fixes:
                label = f"{label} ({fixed} fix{'es' if fixed != 1 else ''} applied)"
            t_fix = min(times)
            ratio = t_fix / t_parse
            rows.append([name, label, f"{t_fix:.3f}", f"{mb / t_fix:.1f}", f"{ratio:.2f}x parse",
                         f"<= {TARGET_FIX:g}x", "PASS" if ratio <= TARGET_FIX else "FAIL"])
        if memory:
            base = _child_peak(["baseline"])
            peak = _child_peak(["fix", _fix_copy(path, work)])
            rows.append([name, "lint --fix, every rule: peak RSS (MB)", f"{peak / 1e6:.1f}", "",
                         f"{peak / size:.2f}x file size (import alone {base / 1e6:.0f} MB)", "", ""])
    return rows


def _child_peak(args: list[str]) -> int:
    res = subprocess.run([sys.executable, os.path.abspath(__file__), "--child", *args],
                         capture_output=True, text=True, check=False)
    if res.returncode:
        raise RuntimeError(f"memory child {args[0]} failed:\n{res.stderr}")
    return json.loads(res.stdout.strip().splitlines()[-1])["maxrss_bytes"]


def _child(args: list[str]) -> None:
    if args[0] == "fix":
        lint_paths(args[1], LintConfig(), fix=True)
    print(json.dumps({"maxrss_bytes": parse_bench._peak_rss_self()}))


def noise(paths: list[str]) -> tuple[list[list[str]], int]:
    """Rows (severity, code, name, findings, files) over ``paths`` with every rule, and the errors."""
    counts: Counter[tuple[str, str, str]] = Counter()
    files: dict[tuple[str, str, str], set[str]] = {}
    for path in paths:
        for d in lint_file(path, LintConfig(select=["ALL"])).diagnostics:
            key = (d.severity.value, d.code, d.name)
            counts[key] += 1
            files.setdefault(key, set()).add(path)
    order = {"error": 0, "warning": 1, "info": 2}
    rows = [[sev, code, name, str(n), str(len(files[(sev, code, name)]))]
            for (sev, code, name), n in sorted(counts.items(), key=lambda kv: (order[kv[0][0]], kv[0][1]))]
    return rows, sum(n for (sev, _, _), n in counts.items() if sev == "error")


def table(head: list[str], rows: list[list[str]], markdown: bool) -> None:
    if markdown:
        print("| " + " | ".join(head) + " |")
        print("|" + "---|" * len(head))
        for r in rows:
            print("| " + " | ".join(r) + " |")
    else:
        widths = [max(len(x) for x in col) for col in zip(head, *rows)]
        for r in [head, *rows]:
            print("  ".join(x.ljust(w) for x, w in zip(r, widths)).rstrip())


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size-mb", type=float, default=200.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--markdown", action="store_true")
    ap.add_argument("--noise-only", action="store_true", help="only the findings per severity and code")
    ap.add_argument("--plugins", type=int, default=10**6,
                    help="plugins in bench/parse.py's many-small-plugins scene (default 10^6; 0 skips it)")
    ap.add_argument("--plugins-repeat", type=int, default=1, help="best of N on the plugins scene (default 1)")
    ap.add_argument("--no-fix", action="store_true", help="skip the lint --fix rows")
    ap.add_argument("--no-memory", action="store_true", help="skip the peak-memory children")
    ap.add_argument("--child", nargs="+", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        _child(args.child)
        return 0
    rows = []
    corpus = parse_bench.corpus_files(parse_bench.DEFAULT_CORPUS)
    if corpus:
        noise_rows, errors = noise(corpus)
        print(f"findings over the corpus ({len(corpus)} files, every rule, each file alone; errors: {errors}):")
        table(["severity", "code", "rule", "findings", "files"], noise_rows, args.markdown)
        print()
        if args.noise_only:
            return 0 if errors == 0 else 1
    if corpus:
        rows += measure(f"corpus ({len(corpus)} files)", corpus, max(args.repeat, 5))
    gen = parse_bench.ensure_synthetic(parse_bench.DEFAULT_DATA, args.size_mb, log=lambda m: print(m, file=sys.stderr))
    name = f"generated {args.size_mb:g} MB"
    gen_rows = measure(name, [gen], args.repeat)
    rows += gen_rows
    if not args.no_fix:
        rows += measure_fix(name, gen, args.repeat, not args.no_memory, t_parse=float(gen_rows[0][2]), unsafe=True)
    if args.plugins > 0:
        ppath = parse_bench.ensure_plugins(parse_bench.DEFAULT_DATA, args.plugins,
                                           log=lambda m: print(m, file=sys.stderr))
        pname = f"{args.plugins} small plugins"
        t_parse = best(args.plugins_repeat, lambda: load(ppath, recover=True))
        t_lint = best(args.plugins_repeat, lambda: lint_scene(load(ppath, recover=True), non_geometry(), ppath))
        mb = os.path.getsize(ppath) / 1e6
        rows += [[pname, "lazy parse (anchor)", f"{t_parse:.3f}", f"{mb / t_parse:.1f}", "", "", ""],
                 [pname, "lint, rules without geometry", f"{t_lint:.3f}", f"{mb / t_lint:.1f}",
                  f"{t_lint / t_parse:.2f}x parse", "", ""]]
        if not args.no_fix:
            rows += measure_fix(pname, ppath, args.plugins_repeat, not args.no_memory, t_parse=t_parse)
    table(["data set", "measurement", "seconds", "MB/s", "vs anchor", "target", "result"], rows, args.markdown)
    return 0 if all(r[6] != "FAIL" for r in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
