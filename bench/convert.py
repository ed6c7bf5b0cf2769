"""Mesh conversion speed and memory, each against its anchor measured in the same run.

    .venv/bin/python bench/convert.py [--triangles 1000000] [--repeat 3]

Generates (once, into bench/_data/) a grid mesh of about N triangles with UVs and normals as OBJ,
GLB and USD, then reports:
- OBJ read: ours against ``trimesh.load(path, process=False)`` (target: ratio <= 1.0);
- OBJ -> .vrmesh end to end (``pipeline.convert``): seconds per million triangles (target < 3 s)
  and peak memory against the mesh's array size (target < 4x). Peak memory: VmHWM of a fresh
  child running the conversion minus VmHWM of a child that only imports the modules. Array size:
  the ``nbytes`` of the arrays of the MeshData ``read_obj`` returns (positions, corners,
  face_sizes, each map channel's values and corners, normals and normal corners), i.e. the mesh
  as it sits in memory between reading and triangulating;
- GLB and USD reads; .vrmesh size against the same mesh as GLB.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.join(HERE, "_data")


def grid(n_tri: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    side = int(np.sqrt(n_tri / 2)) + 1
    u, v = np.meshgrid(np.linspace(0, 1, side), np.linspace(0, 1, side))
    z = 0.05 * np.sin(6 * u) * np.cos(5 * v)
    pos = np.stack([u * 10, v * 10, z], axis=-1).reshape(-1, 3).astype(np.float32)
    uv = np.stack([u, v], axis=-1).reshape(-1, 2).astype(np.float32)
    i = np.arange(side - 1)
    a = (i[:, None] * side + i[None, :]).reshape(-1)
    quads = np.stack([a, a + 1, a + side + 1, a + side], axis=1)
    tris = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    normals = np.tile(np.array([0, 0, 1], np.float32), (len(pos), 1))
    return pos, tris.astype(np.int64), uv, normals


def write_inputs(n_tri: int) -> dict[str, str]:
    os.makedirs(DATA, exist_ok=True)
    base = os.path.join(DATA, f"grid_{n_tri}")
    paths = {"obj": base + ".obj", "glb": base + ".glb", "usd": base + ".usdc"}
    if all(os.path.exists(p) for p in paths.values()):
        return paths
    pos, tris, uv, nrm = grid(n_tri)
    with open(paths["obj"], "w") as fh:
        fh.write("# bench grid\n")
        np.savetxt(fh, pos, fmt="v %.6f %.6f %.6f")
        np.savetxt(fh, uv, fmt="vt %.6f %.6f")
        np.savetxt(fh, nrm, fmt="vn %.1f %.1f %.1f")
        f = tris + 1
        np.savetxt(fh, np.repeat(f, 3, axis=1), fmt="f %d/%d/%d %d/%d/%d %d/%d/%d")
    import trimesh
    mesh = trimesh.Trimesh(pos, tris, vertex_normals=nrm,
                           visual=trimesh.visual.TextureVisuals(uv=uv), process=False)
    mesh.export(paths["glb"])
    from pxr import Sdf, Usd, UsdGeom, Vt
    stage = Usd.Stage.CreateNew(paths["usd"])
    m = UsdGeom.Mesh.Define(stage, "/grid")
    m.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(pos))
    m.CreateFaceVertexCountsAttr(Vt.IntArray.FromNumpy(np.full(len(tris), 3, np.int32)))
    m.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(tris.reshape(-1).astype(np.int32)))
    st = UsdGeom.PrimvarsAPI(m).CreatePrimvar("st", Sdf.ValueTypeNames.TexCoord2fArray,
                                               UsdGeom.Tokens.vertex)
    st.Set(Vt.Vec2fArray.FromNumpy(uv))
    stage.GetRootLayer().Save()
    return paths


def best(n: int, fn) -> float:
    out = []
    for _ in range(n):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return min(out)


def child_peak(code: str) -> float:
    """Peak RSS (MB) of a fresh child running ``code``, minus an import-only child."""
    def run(body: str) -> float:
        script = ("import resource, sys\n" + body +
                  "\nwith open('/proc/self/status') as f:\n"
                  "    hwm = [l for l in f if l.startswith('VmHWM')][0].split()[1]\n"
                  "print(int(hwm) / 1024)\n")
        out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
        return float(out.stdout.strip().splitlines()[-1])
    base = run("import numpy, vrtools.convert.pipeline, vrtools.convert.readers.obj, vrtools.vray.vrmesh")
    return run("import numpy, vrtools.convert.pipeline, vrtools.convert.readers.obj, vrtools.vray.vrmesh\n"
               + code) - base


def one_polygon(n: int) -> list[tuple]:
    """One OBJ face of ``n`` corners on a circle (the case mapbox-earcut alone is quadratic on:
    300k corners took 89 s), read and triangulated end to end, against one of n/10 corners: the
    ratio of the two times shows the growth (10x for linear, ~11x for n log n, 100x quadratic)."""
    from vrtools.convert.readers.obj import read_obj
    from vrtools.convert.triangulate import triangulate

    def timed(m: int) -> float:
        t = np.linspace(0.0, 2.0 * np.pi, m, endpoint=False)
        path = os.path.join(DATA, f"polygon_{m}.obj")
        with open(path, "w") as fh:
            fh.write("".join(f"v {x:.9g} {y:.9g} 0\n" for x, y in zip(np.cos(t), np.sin(t))))
            fh.write("f " + " ".join(map(str, range(1, m + 1))) + "\n")
        t0 = time.perf_counter()
        tri, _ = triangulate(read_obj(path))
        dt = time.perf_counter() - t0
        assert tri.triangle_count > 0.9 * (m - 2)   # at 1e6 corners some float32 triples are collinear
        return dt

    small, big = timed(n // 10), timed(n)
    return [(f"one {n}-corner OBJ polygon, read + triangulated", f"{big:.3f} s",
             f"{big / small:.1f}x the {n // 10}-corner one ({small:.3f} s)", "< 5 s, ratio ~10-14x",
             big < 5 and big / small < 20)]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--triangles", type=int, default=1_000_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--polygon", type=int, default=1_000_000,
                    help="corners of the one-polygon OBJ (a circle) timed against a tenth of it (0: skip)")
    args = ap.parse_args(argv)
    polygon_rows = one_polygon(args.polygon) if args.polygon else []
    paths = write_inputs(args.triangles)
    import trimesh
    from vrtools.convert.pipeline import ConvertOptions, convert
    from vrtools.convert.readers.obj import read_obj
    from vrtools.convert.readers.gltf import read_gltf
    from vrtools.convert.readers.usd import read_usd
    ours = best(args.repeat, lambda: read_obj(paths["obj"]))
    theirs = best(args.repeat, lambda: trimesh.load(paths["obj"], process=False, force="mesh"))
    mesh = read_obj(paths["obj"])
    tri_count = int((mesh.face_sizes - 2).sum())
    array_mb = sum(a.nbytes for a in (mesh.positions, mesh.corners, mesh.face_sizes)) / 1e6
    array_mb += sum(c.values.nbytes + c.corners.nbytes for c in mesh.channels) / 1e6
    if mesh.normals is not None:
        array_mb += (mesh.normals.nbytes + mesh.normal_corners.nbytes) / 1e6
    out = os.path.join(DATA, "bench_out.vrmesh")
    e2e = best(args.repeat, lambda: convert([paths["obj"]], out, ConvertOptions()))
    peak = child_peak(f"from vrtools.convert.pipeline import convert\nconvert([{paths['obj']!r}], {out!r})")
    glb_t = best(args.repeat, lambda: read_gltf(paths["glb"]))
    usd_t = best(args.repeat, lambda: read_usd(paths["usd"]))
    rows = [
        ("OBJ read, vrtools", f"{ours:.3f} s", f"{ours / theirs:.2f}x trimesh", "<= 1.0x", ours <= theirs),
        ("OBJ read, trimesh.load(process=False) (anchor)", f"{theirs:.3f} s", "", "", None),
        ("OBJ -> .vrmesh end to end", f"{e2e:.3f} s", f"{e2e / tri_count * 1e6:.2f} s per M triangles",
         "< 3 s per M", e2e / tri_count * 1e6 < 3),
        ("  peak memory (fresh child's VmHWM over an import-only child's)", f"{peak:.0f} MB",
         f"{peak / array_mb:.2f}x the mesh arrays ({array_mb:.0f} MB)", "< 4x", peak / array_mb < 4),
        ("GLB read", f"{glb_t:.3f} s", "", "", None),
        ("USD (usdc) read", f"{usd_t:.3f} s", "", "", None),
        (".vrmesh size", f"{os.path.getsize(out) / 1e6:.1f} MB",
         f"{os.path.getsize(out) / os.path.getsize(paths['glb']):.2f}x the GLB "
         f"({os.path.getsize(paths['glb']) / 1e6:.1f} MB)", "", None),
    ]
    rows += polygon_rows
    print(f"mesh: {tri_count} triangles, {len(mesh.positions)} vertices, UVs and normals")
    print("| measurement | value | vs anchor | target | result |")
    print("|---|---|---|---|---|")
    for name, value, rel, target, ok in rows:
        res = "" if ok is None else ("PASS" if ok else "FAIL")
        print(f"| {name} | {value} | {rel} | {target} | {res} |")
    return 0 if all(r[4] is not False for r in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
