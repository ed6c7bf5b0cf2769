"""Careless and hostile input to the renderer (issue 13): memory checked before allocating,
integers of 1e999 everywhere, unreadable textures, IES files and proxies (empty, corrupt, a FIFO, a
device, a folder), non-finite geometry and transforms, overflowing lights, impossible fields of
view -- each a warning and a fallback (or exit 2), never a traceback, a hang, a silent black image
or a NumPy RuntimeWarning on stderr."""

from __future__ import annotations

import os
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

import vrtools
from vrtools import Color, PluginRef, Transform
from vrtools.render import RenderTooLarge, compile_scene, render_compiled, render_scene, write_outputs
from vrtools.render.safety import check_render_memory, render_bytes
from vrtools.schema import spec

from ..conftest import FIXTURES
from ..runner import run_vrtool
from .scenes import add_mesh, base, color, plane

CORNELL = FIXTURES / "render" / "cornell.vrscene"


def _cornell() -> vrtools.Scene:
    return vrtools.load(str(CORNELL))


def _stderr_is_only_warnings(err: str) -> None:
    for line in err.splitlines():
        assert line.startswith("warning: "), f"unexpected stderr line: {line!r}"


# -- memory ------------------------------------------------------------------------------------------

def test_output_size_is_checked_before_allocating(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    with pytest.raises(RenderTooLarge, match=r"20000x20000 render needs about 26\d\.\d GiB"):
        check_render_memory(20000, 20000, available=24 << 30)
    check_render_memory(640, 480, available=24 << 30)
    monkeypatch.setenv("VRTOOL_MAX_RENDER_BYTES", str(64 << 20))
    code, out, err = run_vrtool("render", CORNELL, "-o", tmp_path / "big.exr", "--width", "20000", "--height",
                                "20000", "--spp", "1")
    assert code == 2 and "needs about" in err and "GiB" in err and out == ""
    assert not list(tmp_path.iterdir())                                   # nothing written


def test_the_memory_estimate_covers_the_measured_peak(tmp_path: Path) -> None:
    cs = compile_scene(_cornell(), width=384, height=384)
    tracemalloc.start()
    try:
        res = render_compiled(cs, spp=1)
        write_outputs(res, [str(tmp_path / "m.exr"), str(tmp_path / "m.png")])
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < render_bytes(384, 384), (peak, render_bytes(384, 384))


# -- integers given as 1e999 -------------------------------------------------------------------------

def _every_kind() -> vrtools.Scene:
    """A scene with the settings, camera, light, material, texture and geometry plugins the
    renderer reads."""
    s = _cornell()
    s.add("SettingsImageSampler", "ims", {"type": 1})
    s.add("SettingsDMCSampler", "dmc", {})
    s.add("SettingsRTEngine", "rt", {})
    s.add("SettingsCamera", "sc", {"type": 0})
    s.add("SettingsCameraDof", "dof", {"on": 0})
    s.add("SettingsUnitsInfo", "units", {})
    s.add("FilterLanczos", "aa", {})
    s.add("LightOmni", "omni", {"transform": Transform(np.eye(3), (0, 0.5, 0))})
    s.add("LightSpot", "spot", {"transform": Transform(np.eye(3), (0, 0.5, 0))})
    s.add("LightSphere", "sphere", {"transform": Transform(np.eye(3), (0, 0.5, 0)), "radius": 0.05})
    s.add("LightDome", "dome", {"color": color(0.1)})
    s.add("TexChecker", "checker", {})
    s.add("BRDFVRayMtl", "vmtl", {"diffuse": PluginRef("checker"), "reflect": color(0.3)})
    s["mtl_white"]["brdf"] = PluginRef("vmtl")
    return s


INT_TYPES = ("INT", "BOOL", "ENUM")


def test_integers_of_1e999_are_warned_never_an_overflow() -> None:
    """Every integer, boolean and enum parameter the schema lists, of every plugin of a scene with
    the plugin kinds the renderer reads, set to 1e999 (infinite after parsing, as the parser reads
    it): compiling and rendering warns and falls back; nothing raises."""
    names = []
    for p in list(_every_kind().live_plugins()):
        ps = spec(p.type)
        if ps is None:
            continue
        params = [n for n, q in ps.params.items() if q.type in INT_TYPES]
        if not params:
            continue
        names.append((p.name, params))
    assert len(names) > 15 and sum(len(ps) for _, ps in names) > 100
    base_text = vrtools.dumps(_every_kind())
    for name, params in names:
        kind = _every_kind()[name].type
        head = f"{kind} {name} {{\n"
        assert head in base_text, head
        body = "".join(f"  {param}=1e999;\n" for param in params)
        text = base_text.replace(head, head + body, 1)
        s = vrtools.loads(_drop_repeats(text, head, params))
        cs = compile_scene(s, width=8, height=8)
        res = render_compiled(cs, spp=1)
        assert np.isfinite(res.image).all(), name
        assert any("inf" in m and name in m for m in cs.warnings.messages) or not _read_by_renderer(kind), \
            (name, cs.warnings.messages[:5])


def _read_by_renderer(kind: str) -> bool:
    """Plugin kinds whose integer parameters the renderer reads (and so reports when unusable)."""
    return kind in ("SettingsImageSampler", "SettingsOutput", "SettingsCamera", "SettingsGI", "LightOmni",
                    "LightSpot", "LightRectangle", "LightSphere", "LightDome", "SettingsColorMapping", "Node")


def _drop_repeats(text: str, head: str, params: list[str]) -> str:
    """The block after ``head`` with the parameters it wrote itself removed (the 1e999 ones stay)."""
    start = text.index(head) + len(head)
    end = text.index("}\n", start)
    lines = text[start:end].splitlines(keepends=True)
    seen: set[str] = set()
    keep = []
    for line in lines:
        key = line.strip().split("=", 1)[0]
        if key in params and key in seen:
            continue
        seen.add(key)
        keep.append(line)
    return text[:start] + "".join(keep) + text[end:]


def test_1e999_in_the_file_renders_with_a_warning(tmp_path: Path) -> None:
    text = CORNELL.read_text().replace("img_width=256;", "img_width=1e999;")
    path = tmp_path / "w.vrscene"
    path.write_text(text + "\nSettingsCamera sc {\n  type=1e999;\n}\n")
    code, out, err = run_vrtool("render", path, "-o", tmp_path / "w.exr", "--spp", "1")
    assert code == 0, err
    assert "'img_width' = inf is not finite" in err and "'type' = inf is not finite" in err
    _stderr_is_only_warnings(err)


# -- unreadable files ----------------------------------------------------------------------------------

def _textured(tex_path: str) -> vrtools.Scene:
    s = base(8, 8, cam=Transform(np.eye(3), (0, 0, 3)), ortho_width=2.0)
    s.add("BitmapBuffer", "buf", {"file": tex_path})
    s.add("TexBitmap", "tex", {"bitmap": PluginRef("buf"), "default_color": Color(0.2, 0.4, 0.6)})
    add_mesh(s, "floor", *plane(), "BRDFDiffuse", {"color": PluginRef("tex")})
    s.add("LightDome", "dome", {"color": color(1.0)})
    return s


def _specials(tmp_path: Path) -> dict[str, str]:
    empty = tmp_path / "empty.png"
    empty.write_bytes(b"")
    corrupt = tmp_path / "corrupt.png"
    corrupt.write_bytes(b"\x89PNG\r\n\x1a\n" + os.urandom(64))
    text = tmp_path / "text.exr"
    text.write_text("not an image")
    fifo = tmp_path / "fifo.png"
    os.mkfifo(fifo)
    folder = tmp_path / "folder.png"
    folder.mkdir()
    return {"empty": str(empty), "corrupt": str(corrupt), "text": str(text), "fifo": str(fifo),
            "folder": str(folder), "device": "/dev/zero"}


def test_unreadable_textures_are_a_warning_and_the_fallback(tmp_path: Path) -> None:
    for kind, path in _specials(tmp_path).items():
        res = render_scene(_textured(path), spp=1, seed=0)
        msgs = [d for d in res.warnings if d.code == "VRR05" and "BitmapBuffer buf" in d.message]
        assert msgs, (kind, res.compiled.warnings.messages)
        if kind in ("fifo", "folder", "device"):
            assert ("FIFO" in msgs[0].message or "folder" in msgs[0].message or "device" in msgs[0].message), kind
        assert np.isfinite(res.image).all() and res.image.mean() > 0, kind


def test_unreadable_ies_files_and_proxies(tmp_path: Path) -> None:
    for kind, path in _specials(tmp_path).items():
        s = _cornell()
        s.add("LightIES", "ies", {"ies_file": path, "transform": Transform(np.eye(3), (0, 0.5, 0))})
        s.add("GeomMeshFile", "proxy", {"file": path.replace(".png", ".vrmesh") if kind != "device" else path})
        s.add("Node", "proxy_node", {"geometry": PluginRef("proxy"), "material": PluginRef("mtl_white"),
                                     "transform": Transform(np.eye(3), (0, 0, 0))})
        res = render_scene(s, spp=1, seed=0)     # a FIFO would block here, /dev/zero fill the memory
        joined = "\n".join(res.compiled.warnings.messages)
        assert "LightIES ies: cannot read IES file" in joined, (kind, joined)
        assert res.image.mean() > 0


# -- non-finite geometry and transforms ----------------------------------------------------------------

def test_non_finite_geometry_skips_that_object_and_renders_the_rest() -> None:
    ref = render_scene(_cornell(), spp=4, width=32, seed=1)
    text = CORNELL.read_text()
    eye = "Matrix(Vector(1, 0, 0), Vector(0, 1, 0), Vector(0, 0, 1))"
    cases = {
        "vertex": text.replace("Node small_box {\n  geometry=cube;", "Node small_box {\n  geometry=bad_geom;")
        + "\nGeomStaticMesh bad_geom {\n  vertices=ListVector(Vector(1e999, 0, 0), Vector(1, 0, 0), "
          "Vector(0, 1, 0));\n  faces=ListInt(0, 1, 2);\n}\n",
        "node": text.replace("Vector(0.335, -0.7, 0.38)", "Vector(1e999, -0.7, 0.38)"),
        "instance": text + f"\nInstancer inst {{\n  instances=List(0, List(0, Transform({eye}, Vector(1e999, 0, 0)), "
                           f"Transform({eye}, Vector(0, 0, 0)), small_box));\n}}\n",
    }
    assert "geometry=bad_geom" in cases["vertex"] and "1e999, -0.7" in cases["node"]
    for how, scene_text in cases.items():
        res = render_scene(vrtools.loads(scene_text), spp=4, width=32, seed=1)
        joined = "\n".join(res.compiled.warnings.messages)
        assert ("Node small_box" in joined or "Instancer inst" in joined) and "not finite" in joined, (how, joined)
        assert "skipped" in joined, (how, joined)
        assert res.summary.nonfinite == 0 and np.isfinite(res.image).all()
        assert res.image.mean() > 0.5 * ref.image.mean(), how                 # the rest is rendered


def test_a_light_of_1e30_and_beyond_is_honest_in_every_layer(tmp_path: Path) -> None:
    for intensity, overflow in (("1e30", False), ("1e200", True)):
        s = vrtools.loads(CORNELL.read_text().replace("intensity=1;", f"intensity={intensity};"))
        res = render_scene(s, spp=2, width=16, seed=0)
        for name, layer in (("image", res.image), ("variance", res.variance), *res.aovs.items()):
            if name != "depth":
                assert np.isfinite(layer).all(), (intensity, name)
        if overflow:      # 1e200 squared is inf in the variance: counted and warned, not hidden
            assert res.summary.nonfinite > 0
            assert any(d.code == "VRR07" and "variance" in d.message for d in res.warnings)
        write_outputs(res, [str(tmp_path / "l.exr")])
        assert any(d.code == "VRR07" and "float32 range clamped" in d.message for d in res.warnings)
    code, out, err = run_vrtool("render", _write(tmp_path, "bright", CORNELL.read_text().replace(
        "intensity=1;", "intensity=1e30;")), "-o", tmp_path / "b.exr", "--spp", "2", "--width", "16")
    assert code == 0 and "beyond the float32 range clamped" in err
    _stderr_is_only_warnings(err)


def _write(folder: Path, name: str, text: str) -> Path:
    path = folder / f"{name}.vrscene"
    path.write_text(text)
    return path


@pytest.mark.parametrize("fov, message", [("3.14159265358979", "not in (0, pi)"), ("1e999", "not finite"),
                                          ("0", "not in (0, pi)"), ("-1", "not in (0, pi)")])
def test_impossible_fields_of_view_warn_and_render(tmp_path: Path, fov: str, message: str) -> None:
    path = _write(tmp_path, "fov", CORNELL.read_text().replace("fov=0.6860488;", f"fov={fov};"))
    code, out, err = run_vrtool("render", path, "-o", tmp_path / "f.exr", "--spp", "2", "--width", "16")
    assert code == 0 and message in err and "RenderView camera" in err, err
    _stderr_is_only_warnings(err)
    res = vrtools.render.render_file(str(path), spp=2, width=16)
    assert res.image.mean() > 0.01                                          # never a silent black image


@pytest.mark.parametrize("where", ["Vector(0, 0, 1e999)", "Vector(1e999, 0, 0), Vector(0, 1, 0)"])
def test_a_non_finite_camera_transform_warns(tmp_path: Path, where: str) -> None:
    text = CORNELL.read_text()
    if where.startswith("Vector(0, 0"):
        text = text.replace("Vector(0, 0, 3.9))", f"{where})")
    else:
        text = text.replace("Matrix(Vector(1, 0, 0), Vector(0, 1, 0)", f"Matrix({where}", 1)
    path = _write(tmp_path, "cam", text)
    code, out, err = run_vrtool("render", path, "-o", tmp_path / "c.exr", "--spp", "1", "--width", "16")
    assert code == 0 and "RenderView camera: 'transform' is not finite" in err, err
    _stderr_is_only_warnings(err)


def test_numpy_warnings_never_reach_stderr(tmp_path: Path, capfd: pytest.CaptureFixture[str]) -> None:
    """A scene full of numerical trouble (a degenerate camera basis, huge and tiny lights, sliver
    triangles): only the renderer's own warnings reach stderr."""
    s = base(8, 8, cam=Transform(np.zeros((3, 3)), (0, 0, 3)))
    v = np.array([[0, 0, 0], [1e-30, 0, 0], [2e-30, 1e-38, 0], [-1, -1, -1], [1, -1, -1], [0, 1e19, -1]], np.float32)
    add_mesh(s, "junk", v, np.arange(6), "BRDFVRayMtl", {"reflect": color(1.0), "reflect_glossiness": 1e-30})
    s.add("LightRectangle", "R", {"transform": Transform(np.eye(3) * 1e-30, (0, 0, 1)), "intensity": 1e30})
    path = tmp_path / "junk.vrscene"
    vrtools.dump(s, str(path))
    with open(path, "a") as fh:        # beyond float32: only text can say it
        fh.write("\nLightOmni L {\n  transform=Transform(Matrix(Vector(1, 0, 0), Vector(0, 1, 0), Vector(0, 0, 1)), "
                 "Vector(0, 0, 1));\n  intensity=1e300;\n}\n")
    capfd.readouterr()
    code, out, err = run_vrtool("render", path, "-o", tmp_path / "j.exr", "-o", tmp_path / "j.png", "--spp", "2")
    assert code == 0, err
    _stderr_is_only_warnings(err)
    assert "degenerate" in err
    sys_err = capfd.readouterr().err
    assert "RuntimeWarning" not in sys_err and "RuntimeWarning" not in err
