"""One big polygon triangulated, by shape: the work against a circle of as many corners (the anchor).

    .venv/bin/python bench/polygons.py [--corners 1000000] [--shapes circle star7 star50 star200 random]

Each shape is a ring of ``--corners`` corners around the origin, radius ``1 + a sin(k t)`` (a k-lobe
star) or ``1 + 0.5 u`` with u uniform (a random-radius ring: every corner a spike or a notch).
``split_triangulate`` cuts it by diagonals until the pieces are small, then ear-clips the pieces
(mapbox-earcut, quadratic in a piece's corners): the table gives the time, the work (the pieces'
squared sizes summed, over the corners; the circle's is the anchor) and checks the result (the
triangles' areas add up to the polygon's, none flipped). Target of issue 13: one 10^6-corner
polygon in < 5 s, O(n log n).
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from vrtools.convert.triangulate import split_triangulate  # noqa: E402

SHAPES = {"circle": (0.0, 0), "star7": (0.5, 7), "star50": (0.5, 50), "star200": (0.6, 200), "random": None}


def ring(n: int, shape: str) -> np.ndarray:
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    spec = SHAPES[shape]
    r = 1 + 0.5 * np.random.default_rng(0).random(n) if spec is None else 1 + spec[0] * np.sin(spec[1] * t)
    return np.stack([r * np.cos(t), r * np.sin(t)], axis=1)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--corners", type=int, default=1_000_000)
    ap.add_argument("--shapes", nargs="+", default=list(SHAPES), choices=list(SHAPES))
    args = ap.parse_args()
    print(f"| shape ({args.corners} corners) | seconds | work (sum of pieces^2 / n) | vs circle | largest piece | "
          "check | target < 5 s |")
    print("|---|---|---|---|---|---|---|")
    anchor = None
    for shape in ["circle", *[s for s in args.shapes if s != "circle"]]:
        flat = ring(args.corners, shape)
        pieces: list[int] = []
        t0 = time.perf_counter()
        tris = split_triangulate(flat, pieces)
        took = time.perf_counter() - t0
        work = sum(p * p for p in pieces) / args.corners
        anchor = anchor or work
        a, b, c = flat[tris[:, 0]], flat[tris[:, 1]], flat[tris[:, 2]]
        area = 0.5 * ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]))
        x, y = flat[:, 0], flat[:, 1]
        polygon = 0.5 * (np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
        ok = (area > 0).all() and abs(area.sum() - polygon) <= 1e-9 * polygon and len(tris) == args.corners - 2
        print(f"| {shape} | {took:.2f} | {work:.0f} | {work / anchor:.1f}x | {max(pieces)} | "
              f"{'ok' if ok else 'BAD'} | {'PASS' if took < 5 else 'FAIL'} |", flush=True)


if __name__ == "__main__":
    main()
