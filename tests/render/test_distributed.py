"""Renders on vrtools' executor (vrtools.render.distributed): the tiles of one image put together are
the single-process render bit for bit, on local processes and on a real Dask cluster; animated
scenes render at a frame exactly as the same scene with that frame's values written static; every
frame of --frames is a single render at its time, and a frame that fails leaves the others."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Iterator

import numpy as np
import pytest

import vrtools
from vrtools import Color, Interpolated, PluginRef, Transform, TypedList
from vrtools.executor import LocalExecutor
from vrtools.render import compile_scene, render_compiled, render_file, write_outputs
from vrtools.render import distributed as D
from vrtools.render.distributed import (RenderSpec, TileFailed, frame_path, parse_frames, render_frames,
                                        render_tiles, split_tiles, tile_task)

from ..runner import run_vrtool
from .scenes import base, plane

CORNELL = Path(__file__).parent.parent.parent / "fixtures" / "render" / "cornell.vrscene"
SMALL = ("--width", "24", "--height", "20", "--spp", "3", "--seed", "5")    # the CLI's view of SMALL_KW
SMALL_KW: dict[str, Any] = {"width": 24, "height": 20, "spp": 3, "seed": 5}


def read_exr(path: Path) -> np.ndarray:
    """Every channel of an image file as float32 (H, W, C), through OpenImageIO."""
    oiio = pytest.importorskip("OpenImageIO")
    buf = oiio.ImageBuf(str(path))
    assert not buf.has_error, buf.geterror()
    return np.asarray(buf.get_pixels(oiio.FLOAT))


def assert_same(a: Any, b: Any) -> None:
    """Two RenderResults with the same pixels in every layer, bit for bit."""
    assert np.array_equal(a.image, b.image) and np.array_equal(a.variance, b.variance)
    assert np.array_equal(a.spp, b.spp)
    assert a.aovs.keys() == b.aovs.keys()
    for key in a.aovs:
        assert np.array_equal(a.aovs[key], b.aovs[key]), key


# ---------------------------------------------------------------------------------- split_tiles

@pytest.mark.parametrize("box", [(0, 0, 40, 32), (3, 5, 20, 9), (0, 0, 1, 13), (7, 0, 64, 1), (0, 0, 5, 5)])
@pytest.mark.parametrize("n", [1, 2, 3, 5, 7, 16, 25])
def test_split_tiles_covers_the_region_exactly_once(box: tuple[int, int, int, int], n: int) -> None:
    x0, y0, x1, y1 = box
    if n > (x1 - x0) * (y1 - y0):
        with pytest.raises(ValueError, match=f"into {n} tiles: at most"):
            split_tiles(box, n)
        return
    tiles = split_tiles(box, n)
    assert len(tiles) == n and tiles == split_tiles(box, n)
    cover = np.zeros((y1 + 1, x1 + 1), int)
    for tx0, ty0, tx1, ty1 in tiles:
        assert x0 <= tx0 < tx1 <= x1 and y0 <= ty0 < ty1 <= y1
        cover[ty0:ty1, tx0:tx1] += 1
    assert (cover[y0:y1, x0:x1] == 1).all() and cover.sum() == (x1 - x0) * (y1 - y0)
    assert tiles == sorted(tiles, key=lambda t: (t[1], t[0]))        # row-major


def test_split_tiles_are_near_square() -> None:
    tiles = split_tiles((0, 0, 256, 256), 16)
    assert {(t[2] - t[0], t[3] - t[1]) for t in tiles} == {(64, 64)}
    for x1, y1, n in ((400, 100, 4), (100, 400, 4), (300, 200, 7)):
        for tx0, ty0, tx1, ty1 in split_tiles((0, 0, x1, y1), n):
            assert 0.5 <= (tx1 - tx0) / (ty1 - ty0) <= 2.0


@pytest.mark.parametrize("n", [0, -3, 2.5, True])
def test_split_tiles_refuses_a_bad_count(n: Any) -> None:
    with pytest.raises(ValueError, match="whole number >= 1"):
        split_tiles((0, 0, 8, 8), n)


# ---------------------------------------------------------------------------------------- tiles

@pytest.fixture(scope="module")
def dask_cluster() -> Iterator[Any]:
    """One local Dask cluster of two worker processes for the whole module."""
    pytest.importorskip("distributed")
    from vrtools.executor import DaskExecutor
    with DaskExecutor("local:2") as ex:
        yield ex


@pytest.fixture(scope="module")
def reference() -> Any:
    return render_file(str(CORNELL), **SMALL_KW)


@pytest.mark.parametrize("jobs", [1, 2])
def test_tiles_on_local_processes_are_the_single_render(reference: Any, jobs: int) -> None:
    with LocalExecutor(jobs) as ex:
        got = render_tiles(str(CORNELL), ex, 5, **SMALL_KW)
    assert_same(reference, got)
    s, r = got.summary, reference.summary
    assert (s.spp, s.mean_spp, s.rays, s.nonfinite, s.stopped_by, s.mean) == (r.spp, r.mean_spp, r.rays, r.nonfinite,
                                                                            r.stopped_by, r.mean)
    assert [w.message for w in s.warnings] == [w.message for w in r.warnings]
    assert s.tiles == 5 and s.jobs == jobs and s.executor == ex.describe()


def test_tiles_on_a_dask_cluster_are_the_single_render(reference: Any, dask_cluster: Any) -> None:
    got = render_tiles(str(CORNELL), dask_cluster, 6, **SMALL_KW)
    assert_same(reference, got)
    assert got.summary.rays == reference.summary.rays and "Dask" in got.summary.executor


def test_tiles_with_a_noise_threshold_are_the_single_render(dask_cluster: Any) -> None:
    kw = dict(width=24, height=20, spp=48, noise_threshold=0.08, min_spp=4, seed=2)
    whole = render_file(str(CORNELL), **kw)
    assert whole.spp.min() < whole.spp.max()          # pixels did stop at different counts
    with LocalExecutor(2) as ex:
        assert_same(whole, render_tiles(str(CORNELL), ex, 4, **kw))
    got = render_tiles(str(CORNELL), dask_cluster, 7, **kw)
    assert_same(whole, got)
    assert (got.summary.spp, got.summary.stopped_by, got.summary.mean_spp) == \
        (whole.summary.spp, whole.summary.stopped_by, whole.summary.mean_spp)


def test_tiles_of_a_region_are_the_single_render() -> None:
    kw = dict(SMALL_KW, region=(3, 2, 19, 17))
    whole = render_file(str(CORNELL), **kw)
    with LocalExecutor(1) as ex:
        got = render_tiles(str(CORNELL), ex, 3, **kw)
    assert_same(whole, got)
    assert got.summary.region == whole.summary.region == (3, 2, 19, 17)


def test_a_worker_compiles_the_scene_once(dask_cluster: Any) -> None:
    """Tasks carry (handle, tile); the workers compile the scene once each, however many tiles."""
    tiles = split_tiles((0, 0, 24, 20), 8)
    for ex in (LocalExecutor(2), dask_cluster):
        spec = RenderSpec.make(str(CORNELL), width=24, height=20, spp=1)
        handle = ex.shared(spec)
        results = list(ex.map_tasks(tile_task, [(handle, t) for t in tiles]))
        assert all(r.ok for r in results), [str(r.error) for r in results if not r.ok]
        assert 1 <= sum(r.value.compiled for r in results) <= 2, [r.worker for r in results]
        if isinstance(ex, LocalExecutor):
            ex.close()


def test_cli_tiles_write_the_same_file(tmp_path: Path, dask_cluster: Any) -> None:
    """--tiles through the CLI, on local processes and on the Dask cluster (reached by its address):
    the same EXR as a plain render, pixel for pixel and byte for byte."""
    plain, local, dask = tmp_path / "plain.exr", tmp_path / "local.exr", tmp_path / "dask.exr"
    assert run_vrtool("render", CORNELL, "-o", plain, *SMALL, "-q")[0] == 0
    code, out, err = run_vrtool("render", CORNELL, "-o", local, *SMALL, "--tiles", "4", "-j", "2")
    assert code == 0, err
    assert "4 tiles on 2 local processes" in out
    address = dask_cluster.client.scheduler.address
    code, out, err = run_vrtool("render", CORNELL, "-o", dask, *SMALL, "--tiles", "9", "--scheduler", address, "-q")
    assert code == 0, err
    for got in (local, dask):
        assert np.array_equal(read_exr(plain), read_exr(got))
        assert plain.read_bytes() == got.read_bytes()


def test_cli_tiles_json_summary(tmp_path: Path) -> None:
    import json
    code, out, err = run_vrtool("render", CORNELL, "-o", tmp_path / "t.exr", *SMALL, "--tiles", "3", "-j", "1",
                                "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["tiles"] == 3 and data["executor"] == "in this process" and data["spp"] == 3


def test_a_time_limit_with_tiles_is_refused(tmp_path: Path) -> None:
    with LocalExecutor(1) as ex, pytest.raises(ValueError, match=r"time limit \(--time 5\).*--spp or --noise"):
        render_tiles(str(CORNELL), ex, 4, width=8, height=8, time_limit=5)
    out = tmp_path / "t.exr"
    code, _, err = run_vrtool("render", CORNELL, "-o", out, "--width", "8", "--tiles", "4", "--time", "5")
    assert code == 2 and "--time 5" in err and "--tiles" in err and "Traceback" not in err
    assert not out.exists()


def test_a_failed_tile_fails_the_render(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A tile whose task raises fails the whole render with its error; nothing is written. (In this
    process, one local job, so that the failure can be planted.)"""
    real = D.render_tile

    def failing(cs: Any, tile: Any, *args: Any, **kw: Any) -> Any:
        if tile[0] > 0 and tile[1] > 0:
            raise OSError("disk on fire")
        return real(cs, tile, *args, **kw)

    monkeypatch.setattr(D, "render_tile", failing)
    with LocalExecutor(1) as ex, pytest.raises(TileFailed, match=r"tile 4 of 4 .* OSError: disk on fire") as info:
        render_tiles(str(CORNELL), ex, 4, **SMALL_KW)
    assert info.value.tile == split_tiles((0, 0, 24, 20), 4)[3]
    out = tmp_path / "t.exr"
    code, _, err = run_vrtool("render", CORNELL, "-o", out, *SMALL, "--tiles", "4", "-j", "1")
    assert code == 2 and "tile 4 of 4" in err and "disk on fire" in err and "nothing was written" in err
    assert "Traceback" not in err and not out.exists()


@pytest.mark.parametrize("args, message", [
    (("--tiles", "0"), "'--tiles'"),
    (("--tiles", "many"), "'--tiles'"),
    (("--tiles", "100000"), "at most 480"),
    (("--frames", "5-2"), "last frame 2 is before the first 5"),
    (("--frames", "1-4:0"), "step must be >= 1"),
    (("--frames", "one"), "expected A, A-B or A-B:STEP"),
    (("--frames", "1-2", "--tiles", "2"), "exclude each other"),
    (("--scheduler", "local:2"), "--scheduler applies to --tiles and --frames"),
    (("--tiles", "2", "--scheduler", "nowhere"), "unknown scheduler 'nowhere'"),
])
def test_bad_tiles_and_frames_exit_2(tmp_path: Path, args: tuple[str, ...], message: str) -> None:
    code, _, err = run_vrtool("render", CORNELL, "-o", tmp_path / "x.exr", *SMALL, *args)
    assert code == 2 and message in err and "Traceback" not in err, err
    assert not list(tmp_path.iterdir())


# -------------------------------------------------------------------------------------- animation

def animated(frame: int | None) -> vrtools.Scene:
    """A quad over a floor, lit by a point light. With ``frame`` None its Node transform, mesh
    vertices, material colour and the light's intensity and colour are interpolate() over frames 1
    and 2; with a frame, the same scene with that frame's values written static."""
    def key(a: Any, b: Any) -> Any:
        return Interpolated(((1, a), (2, b))) if frame is None else (a if frame == 1 else b)

    s = base(20, 16, gi=False)
    v, f = plane(4.0)
    s.add("BRDFDiffuse", "floor_brdf", {"color": Color(0.6, 0.6, 0.6)})
    s.add("MtlSingleBRDF", "floor_mtl", {"brdf": PluginRef("floor_brdf")})
    s.add("GeomStaticMesh", "floor_geom", {"vertices": TypedList("ListVector", v), "faces": TypedList("ListInt", f)})
    s.add("Node", "floor", {"geometry": PluginRef("floor_geom"), "material": PluginRef("floor_mtl"),
                            "transform": Transform(np.eye(3), (0, 0, -1))})
    q, qf = plane(0.6)
    s.add("BRDFDiffuse", "quad_brdf", {"color": key(Color(0.9, 0.2, 0.1), Color(0.1, 0.3, 0.9))})
    s.add("MtlSingleBRDF", "quad_mtl", {"brdf": PluginRef("quad_brdf")})
    s.add("GeomStaticMesh", "quad_geom", {"vertices": key(TypedList("ListVector", q), TypedList("ListVector", q * 1.5)),
                                          "faces": TypedList("ListInt", qf)})
    s.add("Node", "quad", {"geometry": PluginRef("quad_geom"), "material": PluginRef("quad_mtl"),
                           "transform": key(Transform(np.eye(3), (-0.8, 0, 0)), Transform(np.eye(3), (0.9, 0.4, 0)))})
    s.add("LightOmni", "L", {"transform": Transform(np.eye(3), (0, 0, 3)), "intensity": key(30.0, 55.0),
                             "color": key(Color(1, 1, 1), Color(1, 0.7, 0.4))})
    return s


def test_an_animated_scene_at_a_frame_is_that_frame_written_static() -> None:
    kw = dict(spp=2, seed=3)
    anim = animated(None)
    at = {t: render_compiled(compile_scene(anim, time=t), **kw) for t in (None, 1.0, 2.0, 2.5)}
    static = {f: render_compiled(compile_scene(animated(f)), **kw) for f in (1, 2)}
    assert not np.array_equal(static[1].image, static[2].image)        # the animation shows
    assert_same(at[2.0], static[2])
    assert_same(at[1.0], static[1])
    assert_same(at[None], static[1])          # no time: the first key of each, as before
    assert_same(at[2.5], static[2])           # between and after keys: the key in force (stepped)
    assert at[2.0].summary.frame == 2.0 and at[None].summary.frame is None


@pytest.fixture(scope="module")
def anim_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("anim") / "anim.vrscene"
    path.write_text(vrtools.dumps(animated(None)), encoding="utf-8")
    return path


def test_tiles_of_an_animated_scene_at_a_frame(anim_file: Path) -> None:
    whole = render_file(str(anim_file), spp=2, seed=1, time=2)
    with LocalExecutor(2) as ex:
        assert_same(whole, render_tiles(str(anim_file), ex, 3, spp=2, seed=1, time=2))


def test_cli_frames_write_every_frame_as_a_single_render_at_its_time(tmp_path: Path, anim_file: Path) -> None:
    import json
    code, out, err = run_vrtool("render", anim_file, "-o", tmp_path / "shot.##.exr", "-o", tmp_path / "shot.png",
                                "--frames", "1-3", "--spp", "2", "-j", "2", "--json")
    assert code == 0, err
    rows = json.loads(out)
    assert [r["frame"] for r in rows] == [1.0, 2.0, 3.0]
    assert rows[0]["outputs"] == [str(tmp_path / "shot.01.exr"), str(tmp_path / "shot.0001.png")]
    for frame in (1, 2, 3):
        ref = tmp_path / f"ref{frame}.exr"
        write_outputs(render_file(str(anim_file), spp=2, time=frame), [str(ref)])
        got = tmp_path / f"shot.{frame:02d}.exr"
        assert np.array_equal(read_exr(ref), read_exr(got))
        assert ref.read_bytes() == got.read_bytes()
        assert (tmp_path / f"shot.{frame:04d}.png").is_file()
    assert not np.array_equal(read_exr(tmp_path / "shot.01.exr"), read_exr(tmp_path / "shot.02.exr"))
    assert not [p for p in os.listdir(tmp_path) if p.startswith(".")]       # no temporary left


def test_a_failed_frame_is_reported_and_the_others_are_written(tmp_path: Path, anim_file: Path,
                                                               dask_cluster: Any) -> None:
    """Frame 2's output path is taken by a folder: that frame fails with the error, 1 and 3 are written."""
    (tmp_path / "f.0002.exr").mkdir()
    code, out, err = run_vrtool("render", anim_file, "-o", tmp_path / "f.exr", "--frames", "1-3", "--spp", "1",
                                "--scheduler", dask_cluster.client.scheduler.address)
    assert code == 2, err
    assert "frame 2 failed" in err and "f.0002.exr" in err and "vrtool: 1 of 3 frames failed" in err
    assert "Traceback" not in err
    assert "frame 1," in out and "frame 3," in out and "frame 2," not in out
    assert (tmp_path / "f.0001.exr").is_file() and (tmp_path / "f.0003.exr").is_file()
    assert (tmp_path / "f.0002.exr").is_dir() and not [p for p in os.listdir(tmp_path) if p.startswith(".")]


def test_render_frames_streams_in_frame_order(tmp_path: Path, anim_file: Path) -> None:
    (tmp_path / "o.0003.exr").mkdir()
    with LocalExecutor(2) as ex:
        got = list(render_frames(str(anim_file), ex, [5, 3, 1], [str(tmp_path / "o.exr")], spp=1))
    assert [r.frame for r in got] == [5, 3, 1] and [r.ok for r in got] == [True, False, True]
    assert got[1].summary is None and "IsADirectoryError" in (got[1].error or "")
    assert got[0].summary is not None and got[0].summary.frame == 5.0
    assert got[0].outputs == got[0].summary.outputs == [str(tmp_path / "o.0005.exr")]


def test_frame_names_and_ranges() -> None:
    assert frame_path("out.####.exr", 1) == "out.0001.exr"
    assert frame_path("out_#.exr", 12) == "out_12.exr"
    assert frame_path("a#/b.##.c.###.exr", 7) == os.path.join("a#", "b.##.c.007.exr")     # the file name's last run
    assert frame_path("out.exr", 3) == "out.0003.exr"
    assert frame_path(os.path.join("d.x", "out"), 12345) == os.path.join("d.x", "out.12345")
    assert parse_frames("7") == [7]
    assert parse_frames("1-4") == [1, 2, 3, 4]
    assert parse_frames(" 0-10:5 ") == [0, 5, 10]
    for bad in ("", "a", "1-", "-1", "1-2-3", "1:2", "1.5", "3-1", "1-5:0"):
        with pytest.raises(ValueError):
            parse_frames(bad)
