"""``vrtool demo``: the whole toolchain on a mesh the demo makes itself, through the same code
paths as the real commands: write an OBJ (UVs, two materials, a concave n-gon), convert it to a
.vrmesh, build a scene around the proxy with the lossless writer, lint it, render a preview."""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

#: The L-shaped plinth's outline (counter-clockwise seen from +Z): a concave hexagon.
OUTLINE = np.array([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]], float) - 1.0


@dataclass
class DemoResult:
    folder: str
    files: dict[str, str] = field(default_factory=dict)
    lint_lines: list[str] = field(default_factory=list)
    lines: list[str] = field(default_factory=list)


def write_plinth_obj(path: Path, height: float = 0.6) -> None:
    """An extruded L: two concave hexagon caps ('gold') and six side quads ('stone'), with UVs."""
    n = len(OUTLINE)
    bottom = np.c_[OUTLINE, np.zeros(n)]
    top = np.c_[OUTLINE, np.full(n, height)]
    v = np.vstack([bottom, top])
    uv_caps = (OUTLINE + 1.0) / 2.0
    lines = ["# vrtool demo plinth: concave hexagon caps, quad sides", "mtllib plinth.mtl"]
    lines += [f"v {x:.6g} {y:.6g} {z:.6g}" for x, y, z in v]
    lines += [f"vt {u:.6g} {w:.6g}" for u, w in uv_caps]                   # 1..6 caps
    perimeter = np.r_[0, np.cumsum(np.linalg.norm(np.diff(np.r_[OUTLINE, OUTLINE[:1]], axis=0), axis=1))]
    for s in perimeter / perimeter[-1]:                                    # 7.. sides, bottom then top
        lines.append(f"vt {s:.6g} 0")
    for s in perimeter / perimeter[-1]:
        lines.append(f"vt {s:.6g} 1")
    lines.append("usemtl gold")
    lines.append("f " + " ".join(f"{n + i + 1}/{i + 1}" for i in range(n)))                 # top, CCW
    lines.append("f " + " ".join(f"{i + 1}/{i + 1}" for i in reversed(range(n))))           # bottom
    lines.append("usemtl stone")
    m = n + 1
    for i in range(n):
        j = (i + 1) % n
        b0, b1, t1, t0 = i + 1, j + 1, n + j + 1, n + i + 1
        u0, u1 = 7 + i, 7 + i + 1
        lines.append(f"f {b0}/{u0} {b1}/{u1} {t1}/{u1 + m} {t0}/{u0 + m}")
    path.write_text("\n".join(lines) + "\n")
    (path.parent / "plinth.mtl").write_text("newmtl gold\nKd 0.8 0.55 0.12\nNs 800\n"
                                            "newmtl stone\nKd 0.45 0.45 0.42\nNs 50\n")


def look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray = np.array([0.0, 0.0, 1.0])):
    """A RenderView transform: the camera looks down its -Z with +Y up, columns are its axes."""
    from .parse import Transform
    f = target - eye
    f /= np.linalg.norm(f)
    right = np.cross(f, up)
    right /= np.linalg.norm(right)
    cam_up = np.cross(right, f)
    return Transform(np.stack([right, cam_up, -f], axis=1), eye)


def build_scene(proxy: str, *, width: int, height: int):
    """Camera, rectangle light, dome, BRDFVRayMtl materials and the proxy, through scene.add."""
    from .parse import AColor, Color, String, Transform, TypedList, Vector, loads
    s = loads("// vrtool demo scene: written by vrtools' own writer\n")
    s.add("SettingsOutput", "output", {"img_width": width, "img_height": height, "img_file": String("demo.png")})
    s.add("SettingsUnitsInfo", "units", {"meters_scale": 1.0, "scene_upDir": Vector(0, 0, 1)})
    s.add("SettingsColorMapping", "colorMapping", {"type": 6, "gamma": 2.2, "adaptation_only": 2,
                                                   "linearWorkflow": 0, "dark_mult": 1, "bright_mult": 1,
                                                   "subpixel_mapping": 0, "clamp_output": 0, "clamp_level": 1})
    s.add("SettingsImageSampler", "imageSampler", {"type": 3, "min_shade_rate": 6, "dmc_minSubdivs": 1,
                                                   "progressive_minSubdivs": 1, "progressive_maxSubdivs": 64,
                                                   "progressive_threshold": 0.005})
    s.add("SettingsDMCSampler", "dmcSampler", {"use_local_subdivs": 0})
    s.add("SettingsGI", "gi", {"on": 1, "primary_engine": 2, "secondary_engine": 3})
    s.add("SettingsRaycaster", "raycaster", {"embreeUse": 1})
    s.add("RenderView", "camera", {"transform": look_at(np.array([4.2, -5.5, 3.4]), np.array([0.0, 0.0, 0.3])),
                                   "fov": 0.62})
    s.add("LightRectangle", "key@light", {
        "transform": look_at(np.array([2.5, -2.0, 4.0]), np.array([0.0, 0.0, 0.0])),
        "u_size": 1.0, "v_size": 0.7, "intensity": 6.0, "color": Color(1, 0.95, 0.9), "invisible": 1})
    s.add("LightDome", "sky@light", {"color": Color(0.35, 0.42, 0.55), "intensity": 1.0, "dome_spherical": 1})
    mats = []
    for name, rgb, gloss in (("gold", (0.8, 0.55, 0.12), 0.8), ("stone", (0.45, 0.45, 0.42), 0.4)):
        brdf = s.add("BRDFVRayMtl", f"{name}@brdf", {"diffuse": AColor(*rgb, 1.0), "reflect": Color(0.25, 0.25, 0.25),
                                                      "reflect_glossiness": gloss, "fresnel": 1, "fresnel_ior": 1.5})
        mats.append(s.add("MtlSingleBRDF", f"{name}@mtl", {"brdf": brdf}))
    multi = s.add("MtlMulti", "plinth@multi", {"mtls_list": mats, "ids_list": TypedList("ListInt", np.array([0, 1]))})
    plinth_mtl = s.add("MtlSingleBRDF", "plinth@mtl", {"brdf": multi})
    geom = s.add("GeomMeshFile", "plinth@proxy", {"file": proxy})
    s.add("Node", "plinth@node", {"geometry": geom, "material": plinth_mtl, "transform": Transform()})
    ground = s.add("GeomStaticMesh", "ground@mesh", {
        "vertices": TypedList("ListVector", np.array([[-6, -6, 0], [6, -6, 0], [6, 6, 0], [-6, 6, 0]], np.float32)),
        "faces": TypedList("ListInt", np.array([0, 1, 2, 0, 2, 3])),
        "normals": TypedList("ListVector", np.array([[0, 0, 1]], np.float32)),
        "faceNormals": TypedList("ListInt", np.zeros(6, np.int32))})
    ground_brdf = s.add("BRDFVRayMtl", "ground@brdf", {"diffuse": AColor(0.6, 0.6, 0.62, 1), "fresnel": 1})
    ground_mtl = s.add("MtlSingleBRDF", "ground@mtl", {"brdf": ground_brdf})
    s.add("Node", "ground@node", {"geometry": ground, "material": ground_mtl,
                                  "transform": Transform(offset=(0.0, 0.0, -0.001))})
    return s


def run_demo(folder: str | None = None, *, spp: int = 16, width: int = 320, height: int = 240,
             echo: Callable[[str], None] = print, jobs: int | None = None) -> DemoResult:
    """Every step, printing as it goes; returns what was written where. The render uses ``jobs``
    processes (default: one per core; the image is the same for any number)."""
    from .convert.pipeline import convert
    from .lint import LintConfig, lint_file
    from .lint.report import text as lint_text
    from .parse import dump
    from .render import default_jobs, render_file, write_outputs
    out = Path(folder or "vrtool_demo").resolve()
    out.mkdir(parents=True, exist_ok=True)
    result = DemoResult(str(out))
    t0 = time.perf_counter()
    obj = out / "plinth.obj"
    write_plinth_obj(obj)
    result.files["mesh"] = str(obj)
    echo(f"1. mesh      {obj}  (concave hexagon caps, quad sides, UVs, materials 'gold' and 'stone')")
    proxy = out / "plinth.vrmesh"
    conv = convert([str(obj)], str(proxy))
    result.files["proxy"] = str(proxy)
    echo(f"2. convert   {conv.summary()}")
    scene_path = out / "demo.vrscene"
    dump(build_scene(os.path.relpath(proxy, out), width=width, height=height), scene_path)
    result.files["scene"] = str(scene_path)
    echo(f"3. scene     {scene_path}  (camera, rectangle light, dome, BRDFVRayMtl, GeomMeshFile proxy)")
    lint = lint_file(str(scene_path), LintConfig())
    result.lint_lines = lint_text(lint.diagnostics).splitlines()
    echo(f"4. lint      {len(lint.diagnostics)} finding(s)")
    for line in result.lint_lines:
        echo(f"             {line}")
    png, exr = out / "demo.png", out / "demo.exr"
    render = render_file(str(scene_path), spp=spp, seed=1, jobs=jobs if jobs is not None else default_jobs())
    write_outputs(render, [str(png), str(exr)])
    result.files["png"], result.files["exr"] = str(png), str(exr)
    echo(f"5. render    {render.summary.line()}")
    echo(f"done in {time.perf_counter() - t0:.1f} s; files in {out}")
    return result
