"""Batched ray queries over embreex (float32, robust BVH), split over 2 threads for big batches
(unless the caller already queries from several threads: ``split`` None). Queries are safe from
several threads at once once the BVH is built (:meth:`Accel.build`); each thread's rays are
counted on their own (:attr:`Accel.rays`)."""

from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np

SPLIT = 16384


class Accel:
    def __init__(self, tri: np.ndarray, split: int | None = SPLIT) -> None:
        self.n = len(tri)
        self.split = split   # batches of at least this many rays run on 2 threads; None: never
        self.scene = None
        self.pool = ThreadPoolExecutor(max_workers=2)
        self._counts = threading.local()   # queries may come from several render threads
        if self.n:
            from embreex import mesh_construction, rtcore, rtcore_scene
            self.device = rtcore.EmbreeDevice()
            self.scene = rtcore_scene.EmbreeScene(self.device)
            mesh_construction.TriangleMesh(self.scene, np.ascontiguousarray(tri, dtype=np.float32))

    @property
    def rays(self) -> int:
        """Rays queried so far by the calling thread (a tracer shared by threads counts each one's own)."""
        return getattr(self._counts, "n", 0)

    @rays.setter
    def rays(self, n: int) -> None:
        self._counts.n = n

    def _add(self, n: int) -> None:
        self.rays = self.rays + n

    def build(self) -> None:
        """Build the BVH now (embree builds it on the first query, which must not race another)."""
        o, d = np.zeros((1, 3)), np.array([[0.0, 0.0, 1.0]])
        before = self.rays
        self.intersect(o, d)
        self.occluded(o, d, np.ones(1))
        self.rays = before

    def _run(self, fn, n: int):  # type: ignore[no-untyped-def]
        if self.split is None or n < self.split:
            return [fn(0, n)]
        h = n // 2
        return [f.result() for f in [self.pool.submit(fn, 0, h), self.pool.submit(fn, h, n)]]

    def intersect(self, o: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """primitive id (-1 miss), barycentric u, v, distance t (inf on a miss); d must be unit length."""
        n = len(o)
        self._add(n)
        if self.scene is None or n == 0:
            return (np.full(n, -1, np.int32), np.zeros(n), np.zeros(n), np.full(n, np.inf))
        o32 = np.ascontiguousarray(o, dtype=np.float32)
        d32 = np.ascontiguousarray(d, dtype=np.float32)

        def fn(a: int, b: int):  # type: ignore[no-untyped-def]
            return self.scene.run(o32[a:b], d32[a:b], output=1)
        parts = self._run(fn, n)
        prim = np.concatenate([p["primID"] for p in parts])
        u = np.concatenate([p["u"] for p in parts]).astype(np.float64)
        v = np.concatenate([p["v"] for p in parts]).astype(np.float64)
        t = np.concatenate([p["tfar"] for p in parts]).astype(np.float64)
        t[prim < 0] = np.inf
        return prim, u, v, t

    def occluded(self, o: np.ndarray, d: np.ndarray, tmax: np.ndarray) -> np.ndarray:
        """True where something blocks the segment [0, tmax)."""
        n = len(o)
        self._add(n)
        if self.scene is None or n == 0:
            return np.zeros(n, bool)
        o32 = np.ascontiguousarray(o, dtype=np.float32)
        d32 = np.ascontiguousarray(d, dtype=np.float32)
        dist = np.ascontiguousarray(np.minimum(tmax, 1e30), dtype=np.float32)

        def fn(a: int, b: int):  # type: ignore[no-untyped-def]
            return self.scene.run(o32[a:b], d32[a:b], dists=dist[a:b].copy(), query="OCCLUDED")
        return np.concatenate(self._run(fn, n)) == 0
