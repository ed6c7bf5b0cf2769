#!/usr/bin/env python3
"""Parse/decode/write throughput of vrtools on the real corpus and on a generated ~200 MB scene.

Measurements (``time.perf_counter``, best of N, N = 3 by default; data sets under 50 MB, whose
runs take milliseconds, use best of ``--small-repeat`` = 10; MB = 10**6 bytes of .vrscene text):

* anchor **raw read**: read the file bytes and decode them to ``str``.
* anchor **inflate floor**: on text already in memory, find every hex-list payload (``str.find``
  of ``Hex(`` plus a regex for the opening quote) and decode it alone: base64 + ``zlib.decompress``
  for ZIPC, base-41 + zlib for ZIPB, ``bytes.fromhex`` for plain hex and TransformHex. Nothing
  else: no parsing, no arrays.
* anchor **raw write**: encode the text to UTF-8, write it, fsync and rename (the least an atomic
  write costs); timed alternately with the dump so both see the same disk.
* **lazy load**: ``vrtools.load(path)`` (payloads not decoded).      target: >= 100 MB/s
* **load + decode_all**: ``load`` then ``Scene.decode_all()``.       target: <= 2x inflate floor
  (also shown: ``decode_all`` alone, after a lazy load).
* **unmodified write**: ``vrtools.dump(scene, path)`` of a loaded, unedited scene (checked
  byte-identical), and ``vrtools.dumps`` for reference.
* **peak memory**: peak RSS (``VmHWM``, i.e. ``ru_maxrss`` of the child's own image) of a fresh
  child after load + decode_all, minus that of a child that only imports vrtools and numpy,
  against the total ``nbytes`` of all decoded arrays.           target: <= 2x decoded arrays
  (judged on the generated scene; on the text-heavy corpus the ratio is shown for information).

Corpus files are loaded one by one with ``follow_includes=False``, so every file counts once.

**Many small plugins** (``--plugins N``, default 10^6; issue 13's scale case): a generated scene of N
``BRDFDiffuse`` blocks of one ``color=Color(...)`` each (about 58 MB for 10^6), against the raw read
of the same file. Lazy load: ``load(path)``, best of ``--plugins-repeat`` (default 3), target < 5 s;
peak memory: the VmHWM of a fresh child after the load, target < 500 MB in all (the import-only
child's VmHWM shown too). Per-plugin time and bytes are printed.

The generated scene (GeomStaticMesh plugins of noisy displaced grids with vertices, normals,
faces, faceNormals and a UV map channel, written by vrtools' own ZIPC writer, plus Node plugins
and a few materials) is cached in ``bench/_data/`` and only generated when absent.

    .venv/bin/python bench/parse.py                 # corpus + 200 MB scene, readable table
    .venv/bin/python bench/parse.py --size-mb 20    # quick run
    .venv/bin/python bench/parse.py --markdown      # the tables of bench/RESULTS.md
    .venv/bin/python bench/parse.py --profile       # + pyinstrument reports in bench/_data/
    .venv/bin/python bench/parse.py --no-corpus --no-synthetic   # only the 10^6-plugin scene
"""

from __future__ import annotations

import argparse
import binascii
import datetime as _dt
import gc
import glob
import json
import os
import platform
import re
import resource
import shutil
import subprocess
import sys
import time
import zlib
from dataclasses import dataclass, field
from typing import Any, Callable

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

import numpy as np  # noqa: E402

import vrtools  # noqa: E402
from vrtools import Interpolated, PluginRef, Transform, TypedList  # noqa: E402

DEFAULT_CORPUS = os.path.normpath(os.path.join(ROOT, "..", "shared", "corpus", "vrscene"))
DEFAULT_DATA = os.path.join(HERE, "_data")
MB = 1e6
GEN_VERSION = 1  # bump when the generator changes, so a stale cache is not reused

PLUGINS_GEN_VERSION = 1
TARGET_LAZY_MBPS = 100.0
TARGET_PLUGINS_SECONDS = 5.0
TARGET_PLUGINS_MB = 500.0
TARGET_DECODE_RATIO = 2.0
TARGET_MEMORY_RATIO = 2.0


# ---- the synthetic scene ---------------------------------------------------------------------------

def _grid_mesh(rng: np.random.Generator, nx: int, ny: int) -> dict[str, np.ndarray]:
    """A displaced height-field grid: smooth waves plus fine noise, placed somewhere in the world."""
    u = np.linspace(0.0, 1.0, nx)
    v = np.linspace(0.0, 1.0, ny)
    U, V = np.meshgrid(u, v)
    sx, sy = rng.uniform(20.0, 200.0, 2)
    z = np.zeros_like(U)
    for _ in range(4):
        fx, fy, phase, amp = rng.uniform(0.5, 6.0), rng.uniform(0.5, 6.0), rng.uniform(0, 2 * np.pi), rng.uniform(0.5, 5.0)
        z += amp * np.sin(2 * np.pi * (fx * U + fy * V) + phase)
    z += rng.normal(0.0, 0.05, z.shape)
    ox, oy, oz = rng.uniform(-500.0, 500.0, 3)
    verts = np.stack([U * sx + ox, V * sy + oy, z + oz], -1).reshape(-1, 3).astype(np.float32)
    dzdy, dzdx = np.gradient(z, sy / (ny - 1), sx / (nx - 1))
    n = np.stack([-dzdx, -dzdy, np.ones_like(z)], -1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    normals = n.reshape(-1, 3).astype(np.float32)
    idx = np.arange(nx * ny, dtype=np.int32).reshape(ny, nx)
    a, b, c, d = idx[:-1, :-1], idx[:-1, 1:], idx[1:, 1:], idx[1:, :-1]
    faces = np.stack([a, b, c, a, c, d], -1).reshape(-1).astype(np.int32)
    uvs = np.stack([U, V, np.zeros_like(U)], -1).reshape(-1, 3).astype(np.float32)
    nfaces = faces.size // 3
    return {"vertices": verts, "normals": normals, "faces": faces, "uvs": uvs,
            "mtl_ids": (np.arange(nfaces, dtype=np.int32) // max(1, nfaces // 3)).astype(np.int32),
            "edge_vis": np.full((nfaces + 9) // 10, -1, dtype=np.int32)}


def _random_transform(rng: np.random.Generator) -> Transform:
    angle = rng.uniform(0, 2 * np.pi)
    c, s = np.cos(angle), np.sin(angle)
    scale = rng.uniform(0.5, 2.0)
    m = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) * scale
    return Transform(m, rng.uniform(-1000.0, 1000.0, 3))


def _header_text(n_materials: int) -> str:
    s = vrtools.loads("")
    s.add("SettingsOutput", None, {"img_width": 1920, "img_height": 1080, "img_file": "bench.exr"})
    s.add("RenderView", "renderView", {"transform": Transform(np.eye(3), (0.0, -800.0, 200.0)),
                                        "fov": 0.7853982, "clipping": 0})
    s.add("CameraPhysical", "camera", {"f_number": 8.0, "shutter_speed": 300.0, "ISO": 200.0})
    for k in range(n_materials):
        s.add("BRDFVRayMtl", f"mtl{k}@brdf", {
            "diffuse": vrtools.AColor(0.2 + 0.05 * k % 0.8, 0.5, 0.3, 1.0), "reflect": vrtools.AColor(0.1, 0.1, 0.1, 1.0),
            "reflect_glossiness": 0.8, "fresnel": 1, "fresnel_ior": 1.6,
            "option_reflect_on_back": 0})
        s.add("MtlSingleBRDF", f"mtl{k}@material", {"brdf": PluginRef(f"mtl{k}@brdf"), "allow_negative_colors": 0})
    return ("// Exported by V-Ray Plugins Exporter\n// Synthetic benchmark scene generated by vrtools bench/parse.py\n"
            f"// generator version {GEN_VERSION}\n\n" + vrtools.dumps(s))


def _mesh_text(rng: np.random.Generator, i: int, n_materials: int) -> str:
    # Side lengths log-uniform in [10, 420]: many small meshes, a few big ones (mean ~23k vertices).
    nx, ny = (int(round(x)) for x in np.exp(rng.uniform(np.log(10), np.log(420), 2)))
    m = _grid_mesh(rng, nx, ny)
    s = vrtools.loads("")
    geom = f"object{i}Shape@mesh{i}"
    s.add("GeomStaticMesh", geom, {
        "vertices": m["vertices"], "faces": m["faces"],
        "normals": m["normals"], "faceNormals": m["faces"].copy(),
        "map_channels": [[0, m["uvs"], m["faces"].copy()]],
        "map_channels_names": TypedList("ListString", ["map1"]),
        "edge_visibility": m["edge_vis"], "face_mtlIDs": m["mtl_ids"],
        "primary_visibility": 1, "dynamic_geometry": 0, "smooth_uv": 1,
    })
    for j in range(int(rng.integers(1, 4))):  # instancing: 1 to 3 nodes per mesh
        s.add("Node", f"object{i}Shape@node{j}", {
            "transform": _random_transform(rng), "geometry": PluginRef(geom),
            "material": PluginRef(f"mtl{int(rng.integers(n_materials))}@material"),
            "nsamples": 1, "visible": 1, "objectID": i, "primary_visibility": 1,
        })
    return vrtools.dumps(s)


def synthetic_path(data_dir: str, size_mb: float) -> str:
    tag = f"{size_mb:g}".replace(".", "p")
    return os.path.join(data_dir, f"synthetic_{tag}mb_v{GEN_VERSION}.vrscene")


def ensure_synthetic(data_dir: str, size_mb: float, seed: int = 20240613, log: Callable[[str], None] = print) -> str:
    """The cached synthetic scene, generated (atomically) when absent."""
    path = synthetic_path(data_dir, size_mb)
    if os.path.isfile(path):
        return path
    os.makedirs(data_dir, exist_ok=True)
    target = int(size_mb * MB)
    rng = np.random.default_rng(seed)
    n_materials = 16
    tmp = path + ".tmp"
    t0 = time.perf_counter()
    log(f"generating {path} (~{size_mb:g} MB, once) ...")
    written, i = 0, 0
    with open(tmp, "w", encoding="utf-8", newline="") as fh:
        chunk = _header_text(n_materials)
        fh.write(chunk)
        written += len(chunk)
        while written < target:
            chunk = "\n" + _mesh_text(rng, i, n_materials)
            fh.write(chunk)
            written += len(chunk)
            i += 1
    os.replace(tmp, path)
    log(f"  {i} meshes, {written / MB:.1f} MB in {time.perf_counter() - t0:.1f} s")
    return path


def plugins_path(data_dir: str, n: int) -> str:
    return os.path.join(data_dir, f"plugins_{n}_v{PLUGINS_GEN_VERSION}.vrscene")


def ensure_plugins(data_dir: str, n: int, log: Callable[[str], None] = print) -> str:
    """The cached scene of ``n`` small ``BRDFDiffuse`` blocks, generated (atomically) when absent."""
    path = plugins_path(data_dir, n)
    if os.path.isfile(path):
        return path
    os.makedirs(data_dir, exist_ok=True)
    tmp = path + ".tmp"
    log(f"generating {path} ({n} plugins, once) ...")
    with open(tmp, "w", encoding="utf-8", newline="") as fh:
        fh.write("// Synthetic benchmark scene generated by vrtools bench/parse.py: many small plugins\n\n")
        for i in range(n):
            fh.write(f"BRDFDiffuse brdf{i} {{\n  color=Color({i % 97 / 97:.6g}, 0.5, 0.25);\n}}\n\n")
    os.replace(tmp, path)
    return path


# ---- anchors -----------------------------------------------------------------------------------

_HEX_NAMES = ("ListIntHex", "ListFloatHex", "ListVectorHex", "ListColorHex", "TransformHex")
_OPEN = re.compile(r"\(\s*([\"'])")          # after 'Hex': the opening quote of the payload
_NEXT_PIECE = re.compile(r"[\s,]*([\"'])")    # a payload split into adjacent strings


def payloads(text: str) -> list[str]:
    """Every hex-list payload of a text (split payloads joined), found with str.find and a regex."""
    out: list[str] = []
    find = text.find
    pos = find("Hex(")
    while pos != -1:
        name_start = pos
        while name_start > 0 and text[name_start - 1].isalpha():
            name_start -= 1
        m = _OPEN.match(text, pos + 3) if text[name_start:pos + 3] in _HEX_NAMES else None
        if m is None:
            pos = find("Hex(", pos + 4)
            continue
        start = m.end()
        end = find(m.group(1), start)
        piece = text[start:end]
        nxt = _NEXT_PIECE.match(text, end + 1)
        if nxt is not None:  # rare: "..." "..." pieces
            pieces = [piece]
            while nxt is not None:
                start = nxt.end()
                end = find(nxt.group(1), start)
                pieces.append(text[start:end])
                nxt = _NEXT_PIECE.match(text, end + 1)
            piece = "".join(pieces)
        out.append(piece)
        pos = find("Hex(", end + 1)
    return out


_B41 = np.full(256, 0, dtype=np.uint32)
for _i, _c in enumerate("ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789abcde"):
    _B41[ord(_c)] = _i


def _b41_decode(body: str) -> bytes:
    d = _B41[np.frombuffer(body.encode("ascii"), dtype=np.uint8)].reshape(-1, 3)
    return (d[:, 0] + 41 * d[:, 1] + 1681 * d[:, 2]).astype("<u2").tobytes()


def inflate_floor(texts: list[str]) -> tuple[int, int]:
    """Decode every payload alone; returns (payload count, raw bytes)."""
    count = raw = 0
    for text in texts:
        for p in payloads(text):
            head = p[:4]
            if head == "ZIPC":
                out = zlib.decompress(binascii.a2b_base64(p[20:]), 15, int.from_bytes(bytes.fromhex(p[4:12]), "little"))
            elif head == "ZIPB":
                packed = int.from_bytes(bytes.fromhex(p[12:20]), "little")
                out = zlib.decompress(_b41_decode(p[20:])[:packed], 15, int.from_bytes(bytes.fromhex(p[4:12]), "little"))
            else:
                out = bytes.fromhex(p)
            count += 1
            raw += len(out)
    return count, raw


def zip_sizes(texts: list[str]) -> tuple[int, int]:
    """(raw, compressed) byte totals that the ZIPB/ZIPC payload headers declare."""
    raw = packed = 0
    for text in texts:
        for p in payloads(text):
            if p[:4] in ("ZIPC", "ZIPB"):
                raw += int.from_bytes(bytes.fromhex(p[4:12]), "little")
                packed += int.from_bytes(bytes.fromhex(p[12:20]), "little")
    return raw, packed


def raw_read(paths: list[str]) -> list[str]:
    out = []
    for p in paths:
        with open(p, "rb") as fh:
            out.append(fh.read().decode("utf-8"))
    return out


def raw_write(texts: list[str], out_paths: list[str]) -> None:
    for text, path in zip(texts, out_paths):
        tmp = path + ".rawtmp"
        with open(tmp, "wb") as fh:
            fh.write(text.encode("utf-8"))
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)


# ---- the library -------------------------------------------------------------------------------

def lazy_load(paths: list[str]) -> list[vrtools.Scene]:
    return [vrtools.load(p, follow_includes=False) for p in paths]


def load_decode(paths: list[str]) -> list[vrtools.Scene]:
    scenes = []
    for p in paths:
        s = vrtools.load(p, follow_includes=False)
        s.decode_all()
        scenes.append(s)
    return scenes


def decode_all(scenes: list[vrtools.Scene]) -> int:
    return sum(s.decode_all() for s in scenes)


def dumps_all(scenes: list[vrtools.Scene]) -> list[str]:
    return [vrtools.dumps(s) for s in scenes]


def write_all(scenes: list[vrtools.Scene], out_paths: list[str]) -> None:
    for s, p in zip(scenes, out_paths):
        vrtools.dump(s, p)


def _nbytes(value: Any) -> int:
    if isinstance(value, np.ndarray):
        return value.nbytes
    if isinstance(value, (list, tuple)):
        return sum(_nbytes(v) for v in value)
    if isinstance(value, Interpolated):
        return sum(_nbytes(v) for _, v in value.keys)
    return 0


def decoded_nbytes(scenes: list[vrtools.Scene]) -> int:
    """Total nbytes of every decoded NumPy array (every occurrence; call after decode_all)."""
    return sum(_nbytes(e.param.decoded) for s in scenes for plugin in s for e in plugin.entries())


# ---- timing and memory -------------------------------------------------------------------------

def best_of(n: int, fn: Callable[..., Any], *args: Any) -> float:
    """Shortest of ``n`` timed calls of ``fn(*args)``; each result is dropped before the next call."""
    best = float("inf")
    for _ in range(n):
        gc.collect()
        t = time.perf_counter()
        result = fn(*args)
        dt = time.perf_counter() - t
        best = min(best, dt)
        del result
    return best


def _child(mode: str, paths: list[str], out_dir: str | None) -> None:
    """Run one measurement in this fresh process and print its peak RSS as JSON."""
    info: dict[str, Any] = {"mode": mode}
    if mode == "lazy":
        scenes = lazy_load(paths)
        info["plugins"] = sum(len(sc.plugins) for sc in scenes)
    elif mode == "decode":
        scenes = load_decode(paths)
        info["decoded_bytes"] = decoded_nbytes(scenes)
    elif mode == "write":
        scenes = lazy_load(paths)
        assert out_dir is not None
        write_all(scenes, _out_paths(paths, out_dir))
    elif mode != "baseline":
        raise SystemExit(f"unknown child mode {mode}")
    info["maxrss_bytes"] = _peak_rss_self()
    print(json.dumps(info))


def _peak_rss_self() -> int:
    """This process's peak resident set size in bytes.

    ``VmHWM`` of /proc/self/status where it exists: ``ru_maxrss`` is not usable in a child that
    subprocess starts with vfork/posix_spawn, because Linux keeps the maximum of the memory image
    replaced by exec, which is the (large) parent's. Elsewhere, ``ru_maxrss``.
    """
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    scale = 1 if sys.platform == "darwin" else 1024
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * scale


def peak_rss(mode: str, paths: list[str], out_dir: str | None = None) -> dict[str, Any]:
    cmd = [sys.executable, os.path.abspath(__file__), "--child", mode]
    if out_dir:
        cmd += ["--child-out", out_dir]
    res = subprocess.run(cmd + paths, capture_output=True, text=True, check=False)
    if res.returncode:
        raise RuntimeError(f"memory child '{mode}' failed:\n{res.stderr}")
    return json.loads(res.stdout.strip().splitlines()[-1])


def _out_paths(paths: list[str], out_dir: str) -> list[str]:
    return [os.path.join(out_dir, f"{k:03d}_{os.path.basename(p)}") for k, p in enumerate(paths)]


# ---- one data set ------------------------------------------------------------------------------

@dataclass
class Result:
    name: str
    files: int
    text_bytes: int
    payloads: int = 0
    payload_raw_bytes: int = 0
    zip_raw: int = 0
    zip_packed: int = 0
    decoded_bytes: int = 0
    params: int = 0
    t: dict[str, float] = field(default_factory=dict)
    mem: dict[str, int] = field(default_factory=dict)
    memory_target: bool = True   # whether the memory target is judged on this data set
    repeat: int = 3

    def mbps(self, key: str) -> float:
        return self.text_bytes / MB / self.t[key]


def run_dataset(name: str, paths: list[str], repeat: int, work_dir: str, memory: bool,
                memory_target: bool, log: Callable[[str], None], small_repeat: int = 10) -> Result:
    size = sum(os.path.getsize(p) for p in paths)
    if size < 50 * MB:
        repeat = max(repeat, small_repeat)
    r = Result(name, len(paths), size, memory_target=memory_target, repeat=repeat)
    out_dir = os.path.join(work_dir, f"out_{re.sub(r'[^A-Za-z0-9]+', '_', name)}")
    os.makedirs(out_dir, exist_ok=True)
    outs = _out_paths(paths, out_dir)
    try:
        log(f"[{name}] {len(paths)} file(s), {size / MB:.1f} MB: raw read")
        texts = raw_read(paths)  # also warms the page cache
        r.t["raw_read"] = best_of(repeat, raw_read, paths)
        log(f"[{name}] inflate floor")
        r.payloads, r.payload_raw_bytes = inflate_floor(texts)
        r.zip_raw, r.zip_packed = zip_sizes(texts)
        r.t["floor"] = best_of(repeat, inflate_floor, texts)
        del texts
        log(f"[{name}] lazy load")
        r.t["lazy"] = best_of(repeat, lazy_load, paths)
        log(f"[{name}] load + decode_all")
        r.t["decode"] = best_of(repeat, load_decode, paths)
        log(f"[{name}] decode_all alone (after a lazy load)")
        best = float("inf")
        for _ in range(repeat):
            scenes = lazy_load(paths)
            gc.collect()
            t = time.perf_counter()
            r.params = decode_all(scenes)
            best = min(best, time.perf_counter() - t)
            r.decoded_bytes = decoded_nbytes(scenes)
            del scenes
        r.t["decode_only"] = best
        log(f"[{name}] unmodified write and the raw-write anchor")
        scenes = lazy_load(paths)
        gc.collect()
        r.t["dumps"] = best_of(repeat, dumps_all, scenes)
        # dump and its raw-write anchor alternate, so both see the same disk and page-cache weather
        texts = [sc.root.text for sc in scenes]
        r.t["raw_write"] = r.t["write"] = float("inf")
        for _ in range(repeat):
            r.t["raw_write"] = min(r.t["raw_write"], best_of(1, raw_write, texts, outs))
            r.t["write"] = min(r.t["write"], best_of(1, write_all, scenes, outs))
        del texts
        for src, out in zip(paths, outs):
            with open(src, "rb") as a, open(out, "rb") as b:
                if a.read() != b.read():
                    raise AssertionError(f"unmodified write of {src} is not byte-identical")
        del scenes
        gc.collect()
        if memory:
            log(f"[{name}] peak memory (fresh child per measurement)")
            base = peak_rss("baseline", paths)["maxrss_bytes"]
            r.mem["baseline"] = base
            for mode in ("lazy", "decode", "write"):
                info = peak_rss(mode, paths, out_dir)
                r.mem[mode] = info["maxrss_bytes"] - base
                if mode == "decode":
                    r.mem["decoded_bytes"] = info["decoded_bytes"]
    finally:
        shutil.rmtree(out_dir, ignore_errors=True)
    return r


@dataclass
class PluginsResult:
    """The many-small-plugins data set: raw read (anchor), lazy load, and peak memory."""
    path: str
    plugins: int
    text_bytes: int
    repeat: int
    t_read: float = 0.0
    t_lazy: float = 0.0
    peak: int = 0          # VmHWM of the child after the lazy load, bytes
    baseline: int = 0      # VmHWM of the import-only child, bytes


def run_plugins(path: str, repeat: int, memory: bool, log: Callable[[str], None]) -> PluginsResult:
    size = os.path.getsize(path)
    log(f"[plugins] {size / MB:.1f} MB: raw read")
    raw_read([path])
    r = PluginsResult(path, 0, size, repeat)
    r.t_read = best_of(repeat, raw_read, [path])
    log("[plugins] lazy load")
    r.plugins = len(vrtools.load(path, follow_includes=False).plugins)
    r.t_lazy = best_of(repeat, lazy_load, [path])
    if memory:
        log("[plugins] peak memory (fresh child)")
        r.baseline = peak_rss("baseline", [path])["maxrss_bytes"]
        info = peak_rss("lazy", [path])
        r.peak = info["maxrss_bytes"]
        assert info["plugins"] == r.plugins
    return r


PLUGIN_HEAD = ["data set", "measurement", "value", "per plugin", "vs anchor", "target", "result"]


def plugin_rows(r: PluginsResult) -> list[list[str]]:
    name = f"{r.plugins:,} plugins ({r.text_bytes / MB:.0f} MB)".replace(",", " ")
    rows = [
        [name, "raw read (anchor)", f"{r.t_read:.3f} s", f"{r.t_read / r.plugins * 1e6:.2f} us", "", "", ""],
        [name, "lazy load", f"{r.t_lazy:.3f} s", f"{r.t_lazy / r.plugins * 1e6:.2f} us",
         f"{r.t_lazy / r.t_read:.1f}x raw read", f"< {TARGET_PLUGINS_SECONDS:g} s",
         verdict(r.t_lazy < TARGET_PLUGINS_SECONDS)],
    ]
    if r.peak:
        over = r.peak - r.baseline
        rows.append([name, "peak RSS after lazy load", f"{r.peak / MB:.1f} MB",
                     f"{over / r.plugins:.0f} B over import", f"{r.peak / r.text_bytes:.2f}x file size "
                     f"(import alone {r.baseline / MB:.0f} MB)", f"< {TARGET_PLUGINS_MB:g} MB",
                     verdict(r.peak < TARGET_PLUGINS_MB * MB)])
    return rows


# ---- report ------------------------------------------------------------------------------------

def verdict(ok: bool) -> str:
    return "PASS" if ok else "FAIL"


def rows_for(r: Result) -> list[list[str]]:
    lazy_ok = r.mbps("lazy") >= TARGET_LAZY_MBPS
    dec_ratio = r.t["decode"] / r.t["floor"]
    dec_ok = dec_ratio <= TARGET_DECODE_RATIO

    def row(label: str, key: str, vs: str, target: str = "", result: str = "") -> list[str]:
        return [r.name, label, f"{r.t[key]:.3f}", f"{r.mbps(key):.1f}", vs, target, result]

    return [
        row("raw read (anchor)", "raw_read", ""),
        row("inflate floor (anchor)", "floor", f"{r.payloads} payloads -> {r.payload_raw_bytes / MB:.1f} MB"),
        row("lazy load", "lazy", f"{r.t['lazy'] / r.t['raw_read']:.1f}x raw read",
            f">= {TARGET_LAZY_MBPS:g} MB/s", verdict(lazy_ok)),
        row("load + decode_all", "decode", f"{dec_ratio:.2f}x inflate floor",
            f"<= {TARGET_DECODE_RATIO:g}x floor", verdict(dec_ok)),
        row("  of which decode_all", "decode_only", f"{r.t['decode_only'] / r.t['floor']:.2f}x inflate floor"),
        row("unmodified write (dump)", "write", f"{r.t['write'] / r.t['raw_write']:.2f}x raw write, "
            f"{r.t['write'] / r.t['raw_read']:.1f}x raw read"),
        row("  raw write (anchor)", "raw_write", "encode + write + fsync"),
        row("  dumps() to str", "dumps", "returns the kept source text"),
    ]


def mem_rows(r: Result) -> list[list[str]]:
    if not r.mem:
        return []
    dec = r.mem["decoded_bytes"]
    out = []
    for mode, label in (("lazy", "lazy load"), ("decode", "load + decode_all"), ("write", "load + dump")):
        peak = r.mem[mode]
        target = result = ""
        if mode == "decode":
            ratio = peak / dec if dec else float("inf")
            vs = f"{ratio:.2f}x decoded arrays"
            target = f"<= {TARGET_MEMORY_RATIO:g}x arrays"
            result = verdict(ratio <= TARGET_MEMORY_RATIO) if r.memory_target else "info only"
        else:
            vs = f"{peak / r.text_bytes:.2f}x file size"
        out.append([r.name, label, f"{peak / MB:.1f}", f"{r.text_bytes / MB:.1f}", f"{dec / MB:.1f}", vs, target, result])
    return out


TIME_HEAD = ["data set", "measurement", "seconds", "MB/s", "vs anchor", "target", "result"]
MEM_HEAD = ["data set", "measurement", "peak RSS over baseline (MB)", "file (MB)", "decoded arrays (MB)",
            "ratio", "target", "result"]


def _table(head: list[str], rows: list[list[str]], markdown: bool) -> str:
    if markdown:
        lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
        lines += ["| " + " | ".join(c.replace("|", "\\|") for c in row) + " |" for row in rows]
        return "\n".join(lines)
    widths = [max(len(h), *(len(row[i]) for row in rows)) for i, h in enumerate(head)]
    numeric = {2, 3} if head is TIME_HEAD else {2, 3, 4}
    fmt = lambda row: "  ".join(c.rjust(w) if i in numeric else c.ljust(w) for i, (c, w) in enumerate(zip(row, widths)))  # noqa: E731
    return "\n".join([fmt(head), "  ".join("-" * w for w in widths)] + [fmt(row).rstrip() for row in rows])


def machine() -> str:
    cpu = platform.processor() or "?"
    try:
        with open("/proc/cpuinfo") as fh:
            cpu = next(line.split(":", 1)[1].strip() for line in fh if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    try:
        mem = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30
    except (ValueError, OSError):
        mem = float("nan")
    return (f"{os.cpu_count()} cores ({cpu}), {mem:.0f} GiB RAM, {platform.system()} {platform.release()}, "
            f"Python {platform.python_version()}, NumPy {np.__version__}, zlib {zlib.ZLIB_RUNTIME_VERSION}")


def git_rev() -> str:
    try:
        rev = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True,
                             text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", ROOT, "status", "--porcelain", "--", "vrtools"], capture_output=True,
                               text=True, check=True).stdout.strip()
        return rev + (" (vrtools/ has uncommitted changes)" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "?"


def report(results: list[Result], markdown: bool, command: str, elapsed: float,
           plugins: PluginsResult | None = None) -> tuple[str, bool]:
    time_rows = [row for r in results for row in rows_for(r)]
    memory_rows = [row for r in results for row in mem_rows(r)]
    p_rows = plugin_rows(plugins) if plugins is not None else []
    all_ok = all(row[-1] != "FAIL" for row in time_rows + memory_rows + p_rows)
    head = [f"date: {_dt.datetime.now().astimezone().isoformat(timespec='seconds')}",
            f"machine: {machine()}",
            f"vrtools: {vrtools.__version__}, git {git_rev()}",
            f"command: {command}",
            f"time.perf_counter, best of N runs; MB = 10^6 bytes of .vrscene text; "
            f"total wall time {elapsed:.0f} s"]
    for r in results:
        head.append(f"{r.name}: best of {r.repeat}; {r.files} file(s), {r.text_bytes / MB:.1f} MB text, {r.params} values, "
                    f"{r.payloads} hex payloads, {r.decoded_bytes / MB:.1f} MB decoded arrays, "
                    f"ZIP payloads inflate {r.zip_packed / MB:.1f} -> {r.zip_raw / MB:.1f} MB "
                    f"(zlib ratio {r.zip_raw / max(r.zip_packed, 1):.2f})")
    parts = []
    if markdown:
        parts.append("\n".join(f"- {h}" for h in head))
    else:
        parts.append("\n".join(head))
    if plugins is not None:
        parts[-1] += ("\n- " if markdown else "\n") + (
            f"many small plugins: best of {plugins.repeat}; {plugins.plugins} BRDFDiffuse blocks, "
            f"{plugins.text_bytes / MB:.1f} MB text")
    if time_rows:
        parts.append(_table(TIME_HEAD, time_rows, markdown))
    if memory_rows:
        parts.append(_table(MEM_HEAD, memory_rows, markdown))
    if p_rows:
        parts.append(_table(PLUGIN_HEAD, p_rows, markdown))
    parts.append(f"overall: {'all targets PASS' if all_ok else 'some targets FAIL'}")
    return "\n\n".join(parts), all_ok


def profile(datasets: list[tuple[str, list[str]]], data_dir: str, log: Callable[[str], None]) -> None:
    """pyinstrument reports of lazy load and load + decode_all (needs ``pip install pyinstrument``)."""
    try:
        from pyinstrument import Profiler
    except ImportError:
        log("--profile needs pyinstrument: .venv/bin/pip install pyinstrument")
        return
    for name, paths in datasets:
        size = sum(os.path.getsize(p) for p in paths)
        reps = max(1, min(20, int(50 * MB / size)))  # enough samples on small data sets
        for mode, fn in (("lazy", lazy_load), ("decode", load_decode)):
            prof = Profiler(interval=0.0005)
            prof.start()
            for _ in range(reps):
                fn(paths)
            prof.stop()
            out = os.path.join(data_dir, f"profile_{re.sub(r'[^A-Za-z0-9]+', '_', name)}_{mode}.txt")
            with open(out, "w") as fh:
                fh.write(prof.output_text(unicode=False, color=False))
            log(f"profile of {name} {mode} ({reps} runs): {out}")


# ---- main --------------------------------------------------------------------------------------

def corpus_files(folder: str) -> list[str]:
    if not os.path.isdir(folder):
        return []
    return sorted(glob.glob(os.path.join(folder, "**", "*.vrscene"), recursive=True))


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size-mb", type=float, default=200.0, help="size of the generated scene (default 200)")
    ap.add_argument("-n", "--repeat", type=int, default=3, help="best of N timings (default 3)")
    ap.add_argument("--small-repeat", type=int, default=10,
                    help="best of this many (at least N) on data sets under 50 MB, whose runs take "
                         "milliseconds and are noisy (default 10)")
    ap.add_argument("--markdown", action="store_true", help="print the tables in markdown (for RESULTS.md)")
    ap.add_argument("--corpus", default=DEFAULT_CORPUS, help=f"corpus folder (default {DEFAULT_CORPUS})")
    ap.add_argument("--no-corpus", action="store_true", help="skip the corpus")
    ap.add_argument("--no-synthetic", action="store_true", help="skip the generated scene")
    ap.add_argument("--no-memory", action="store_true", help="skip the peak-memory children")
    ap.add_argument("--plugins", type=int, default=10**6,
                    help="plugins in the many-small-plugins scene (default 10^6; 0 skips it)")
    ap.add_argument("--plugins-repeat", type=int, default=3, help="best of N for the plugins scene (default 3)")
    ap.add_argument("--data-dir", default=DEFAULT_DATA, help="cache folder of the generated scene")
    ap.add_argument("--check", action="store_true", help="exit with status 1 when a target fails")
    ap.add_argument("--profile", action="store_true",
                    help="also profile lazy load and load + decode_all with pyinstrument; reports go to the data dir")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    ap.add_argument("--child-out", help=argparse.SUPPRESS)
    ap.add_argument("paths", nargs="*", help=argparse.SUPPRESS)
    return ap.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if args.child:
        _child(args.child, args.paths, args.child_out)
        return 0
    log = lambda msg: print(msg, file=sys.stderr, flush=True)  # noqa: E731
    t0 = time.perf_counter()
    results: list[Result] = []
    datasets: list[tuple[str, list[str]]] = []
    if not args.no_corpus:
        files = corpus_files(args.corpus)
        if files:
            datasets.append(("corpus", files))
            results.append(run_dataset("corpus", files, args.repeat, args.data_dir, not args.no_memory,
                                       memory_target=False, log=log, small_repeat=args.small_repeat))
        else:
            log(f"corpus folder {args.corpus} is absent or empty: skipped")
    if not args.no_synthetic:
        path = ensure_synthetic(args.data_dir, args.size_mb, log=log)
        datasets.append((f"generated {args.size_mb:g} MB", [path]))
        results.append(run_dataset(f"generated {args.size_mb:g} MB", [path], args.repeat, args.data_dir,
                                   not args.no_memory, memory_target=True, log=log,
                                   small_repeat=args.small_repeat))
    plugins = None
    if args.plugins > 0:
        ppath = ensure_plugins(args.data_dir, args.plugins, log=log)
        plugins = run_plugins(ppath, args.plugins_repeat, not args.no_memory, log)
    if not results and plugins is None:
        log("nothing to measure")
        return 0
    if args.profile:
        profile(datasets, args.data_dir, log)
    argv_shown = sys.argv[1:] if argv is None else argv
    command = " ".join([".venv/bin/python", "bench/parse.py", *argv_shown])
    text, ok = report(results, args.markdown, command, time.perf_counter() - t0, plugins)
    print(text)
    return 0 if ok or not args.check else 1


if __name__ == "__main__":
    sys.exit(main())
