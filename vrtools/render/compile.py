"""Compile a parsed scene into flat arrays: world triangles, a material table, lights, a camera.

Only what the camera can need is compiled: visible Nodes (with their geometry and material chains),
lights, and the few settings plugins. Payloads of other plugins are never decoded.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..parse import Scene
from .camera import LENS_SHADERS, Camera, camera_from_scene
from .emitters import LightDesc, scene_lights
from .geometry import mesh_of, scene_placements
from .materials import MaterialCompiler, Materials
from ..vray.params import GREY
from .codes import APPROXIMATED, BAD_VALUE, INCOMPLETE_SCENE, UNSUPPORTED_PARAMETER, UNSUPPORTED_PLUGIN, Warnings
from .safety import check_render_memory, quiet_numpy
from .sampling import PixelFilter, Sampling, output_region, scene_filter, scene_sampling

__all__ = ["CompiledScene", "LightDesc", "Warnings", "compile_scene"]


@dataclass
class CompiledScene:
    tri: np.ndarray            # (T, 3, 3) float64 world vertices (rebased)
    tri_mat: np.ndarray        # (T,) int32
    ng: np.ndarray             # (T, 3) unit geometric normals (zero for degenerate triangles)
    ns: np.ndarray | None      # (T, 3, 3) per-corner shading normals or None
    tri_mag: np.ndarray        # (T,) max |coordinate| of the triangle
    materials: dict[str, np.ndarray]
    material_names: list[str]
    lights: list[LightDesc]
    camera: Camera
    center: np.ndarray         # world offset subtracted from everything
    extent: float              # scene bounding-box diagonal
    bbox: tuple[np.ndarray, np.ndarray]
    gi: bool
    up: np.ndarray
    background: np.ndarray     # constant SettingsEnvironment background (zeros when textured: see environment)
    color_mapping: dict[str, float]
    warnings: Warnings
    width: int
    height: int
    exposure: np.ndarray = field(default_factory=lambda: np.ones(3))  # physical camera film multiplier
    uvw: dict[int, np.ndarray] = field(default_factory=dict)  # map channel -> (T, 3, 3) corner UVW (NaN: none)
    obj_axes: tuple[np.ndarray, np.ndarray] | None = None     # anisotropy: per-mesh axes, per-triangle mesh
    environment: Any = None    # environment.EnvironmentSettings: bg / gi / reflect / refract slots
    tri_fog: np.ndarray | None = None   # (T, 3) absorption per unit length of a Node's volume (VolumeFog)
    sampling: Sampling = field(default_factory=Sampling)   # the scene's stop conditions (sampling.py)
    pixel_filter: PixelFilter | None = None   # the scene's Filter* plugin; None: the 1-pixel box
    region: tuple[int, int, int, int] | None = None   # SettingsOutput's render region (x0, y0, x1, y1)
    save_alpha: bool = True    # SettingsOutput img_noAlpha off: the outputs carry alpha
    time: float | None = None  # the frame animated values were read at (None: their first keys)
    tracers: dict[int, Any] = field(default_factory=dict, init=False, repr=False, compare=False)
    """The ray tracers built for this scene, by path depth (integrator.shared_tracer: one BVH for
    every render and tile of it in a process)."""


def _pick_camera(scene: Scene, name: str | None, w: Warnings) -> Any:
    views = scene.of_type("RenderView")
    if name is not None:
        if name not in scene or scene[name].type not in ("RenderView", "CameraPhysical"):
            raise ValueError(f"no RenderView named {name!r} (have: {', '.join(v.name for v in views) or 'none'})")
        return scene[name]
    if not views:
        w.add(INCOMPLETE_SCENE, None, "RenderView: the scene has none; using the default camera at the origin "
              "looking down -Z")
        return None
    if len(views) > 1:
        w.add(INCOMPLETE_SCENE, views[0],
              f"RenderView: {len(views)} cameras; using the first, {views[0].name} (choose with --camera)")
    return views[0]


def compile_scene(scene: Scene, *, camera: str | None = None, width: int | None = None,
                  height: int | None = None, base_dir: str = ".", rt_engine: bool = False,
                  time: float | None = None) -> CompiledScene:
    """The scene as arrays the tracer reads, with its sampling settings (SettingsImageSampler, or
    SettingsRTEngine's with ``rt_engine``), filter and region; ``width``/``height`` override
    SettingsOutput's image size. Every animated (``interpolate``) value is read at ``time``, a
    frame number as V-Ray's key times are (the key in force then; None: the first key of each).
    Raises RenderTooLarge (a ValueError) before reading any geometry when the image would not fit
    in memory."""
    if time is not None and not math.isfinite(time):
        raise ValueError(f"the scene time must be a finite frame number: got {time!r}")
    with quiet_numpy():
        return _compile(scene, camera, width, height, base_dir, rt_engine, time)


def _compile(scene: Scene, camera: str | None, width: int | None, height: int | None, base_dir: str,
             rt_engine: bool, time: float | None) -> CompiledScene:
    w = Warnings(time)
    from ..schema import spec as _spec
    for p in scene.live_plugins():
        if _spec(p.type) is None and p.type not in LENS_SHADERS:
            w.add(UNSUPPORTED_PLUGIN, p, f"{p.type} {p.label}: not a plugin vrtools knows (a lens shader or "
                  "third-party plugin?); it is ignored")
    units = scene.of_type("SettingsUnitsInfo")
    up = np.array([0.0, 0.0, 1.0])
    if units:
        up = w.view(units[0]).vector("scene_upDir", up)
        up = up / max(np.linalg.norm(up), 1e-300)
    # camera
    rv = _pick_camera(scene, camera, w)
    view = camera_from_scene(scene, rv, w, width=width, height=height)
    cm, iw, ih = view.matrix, view.camera.width, view.camera.height
    check_render_memory(iw, ih)
    # geometry
    mc = MaterialCompiler(scene, w, base_dir)
    tris, mats, nss = [], [], []
    fogs: list[tuple[np.ndarray | None, int]] = []   # per placed mesh: its Node's volume absorption
    chans: list[tuple] = []                  # per placed mesh: its map channels (textures.py reads them)
    mesh_cache: dict[str, Any] = {}
    for pl in scene_placements(scene, w):   # visible Nodes, instancers expanded (geometry.py)
        node = pl.node
        if pl.geom.name not in mesh_cache:  # instances share one decoded mesh per geometry
            mesh_cache[pl.geom.name] = mesh_of(scene, pl.geom, w, base_dir)
        mesh = mesh_cache[pl.geom.name]
        if mesh is None:
            continue
        v, f, n, nf, ids = mesh
        m = pl.xform
        vw = v @ m[:3, :3].T + m[:3, 3]
        if not _placeable(vw, node, pl.geom, w):
            continue
        tri = vw[f]
        tris.append(tri)
        chans.append((node, getattr(mesh, "channels", {}), m[:3, :3]))
        fogs.append((node_volume(scene, node, w), len(f)))
        mref = pl.material
        if mref is None:
            w.add(INCOMPLETE_SCENE, node, f"Node {node.name}: no material; rendered as grey diffuse (0.5)")
        mid = mc.resolve(mref) if mref is not None else mc.default()
        if isinstance(mid, tuple):
            _, id_list, sub = mid
            if ids is None:
                w.add(INCOMPLETE_SCENE, node, f"Node {node.name}: MtlMulti without face_mtlIDs; using its first "
                      "material")
                mats.append(np.full(len(f), sub[0], np.int32))
            else:
                lut = dict(zip(id_list, sub))
                fid = np.resize(ids, len(f)) if len(ids) else np.zeros(len(f), np.int64)
                uniq, inv = np.unique(fid, return_inverse=True)
                vals = np.array([lut.get(int(i), sub[int(i) % len(sub)]) for i in uniq], np.int32)
                mats.append(vals[inv.reshape(-1)])
        else:
            mats.append(np.full(len(f), mid, np.int32))
        if n is not None:
            nm = np.linalg.inv(m[:3, :3]).T
            nw = n @ nm.T
            nw /= np.maximum(np.linalg.norm(nw, axis=1, keepdims=True), 1e-300)
            nss.append(nw[nf])
        else:
            nss.append(None)
    lights = scene_lights(scene, w, up, base_dir)
    if tris:
        tri = np.concatenate(tris).astype(np.float64)
        lo, hi = tri.reshape(-1, 3).min(0), tri.reshape(-1, 3).max(0)
    else:
        tri = np.zeros((0, 3, 3))
        lo = hi = cm[:3, 3].copy()
    center = 0.5 * (lo + hi)
    extent = float(np.linalg.norm(hi - lo)) or 1.0
    tri = tri - center
    tri_mat = np.concatenate(mats) if mats else np.zeros(0, np.int32)
    ns = None
    if any(x is not None for x in nss):
        parts = []
        for t_, n_ in zip(tris, nss):
            if n_ is None:
                e = np.cross(t_[:, 1] - t_[:, 0], t_[:, 2] - t_[:, 0])
                e /= np.maximum(np.linalg.norm(e, axis=1, keepdims=True), 1e-300)
                n_ = np.repeat(e[:, None, :], 3, axis=1)
            parts.append(n_)
        ns = np.concatenate(parts)
    e = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    ln = np.linalg.norm(e, axis=1, keepdims=True)
    ng = np.where(ln > 0, e / np.where(ln > 0, ln, 1.0), 0.0)
    tri_mag = np.abs(tri).reshape(len(tri), -1).max(axis=1) if len(tri) else np.zeros(0)
    for L in lights:
        L.position = L.position - center
    cam: Camera = view.camera.moved(-center)
    # settings
    gi = scene.of_type("SettingsGI")
    gi_on = w.view(gi[0]).flag("on", 0) if gi else False
    from .environment import attach_environments, settings_environment
    envs = settings_environment(scene, w, base_dir)          # bg/gi/reflect/refract slots
    attach_environments(scene, lights, envs, w, base_dir, up, gi_on)   # dome maps, gi as a dome
    if not lights:
        w.add(INCOMPLETE_SCENE, None, "scene: no supported, enabled light; the image shows only emission and "
              "background")
    bg = envs.bg.const if envs.bg is not None and envs.bg.is_constant else np.zeros(3)
    cmap = {"type": 0.0, "gamma": 1.0, "adaptation_only": 0.0, "dark_mult": 1.0, "bright_mult": 1.0}
    cms = scene.of_type("SettingsColorMapping")
    if cms:
        c, cv = cms[0], w.view(cms[0])
        for k in cmap:
            cmap[k] = cv.number(k, cmap[k])
        if int(cmap["type"]) not in (0, 6):
            w.add(APPROXIMATED, c, f"SettingsColorMapping {c.name}: type {int(cmap['type'])} rendered as linear (0)",
                  "type")
            cmap["type"] = 0.0
        if cv.flag("clamp_output", 0):
            cmap["clamp_level"] = cv.number("clamp_level", 1.0)   # the display image is clamped there
        if cv.flag("linearWorkflow", 0):
            w.add(UNSUPPORTED_PARAMETER, c, f"SettingsColorMapping {c.name}: linearWorkflow=1 (legacy) is ignored: "
                  "input colours are not inverse-gamma corrected", "linearWorkflow")
        if not cv.flag("affect_background", 1):
            w.add(UNSUPPORTED_PARAMETER, c, f"SettingsColorMapping {c.name}: affect_background=0 is ignored (the "
                  "background is mapped too)", "affect_background")
    mats_arr = mc.m.arrays() if mc.m.names else Materials().arrays()
    if not mc.m.names:
        mats_arr = Materials()
        mats_arr.add("<none>", diffuse=GREY)
        names = mats_arr.names
        mats_arr = mats_arr.arrays()
    else:
        names = mc.m.names
    sampling = scene_sampling(scene, w, rt_engine=rt_engine)
    pixel_filter = scene_filter(scene, w)
    region = output_region(scene, w, iw, ih)
    outs = scene.of_type("SettingsOutput")
    save_alpha = not (outs and w.view(outs[0]).flag("img_noAlpha", 0))
    return CompiledScene(tri=tri, tri_mat=tri_mat.astype(np.int32), ng=ng, ns=ns, tri_mag=tri_mag,
                         materials=mats_arr, material_names=names, lights=lights, camera=cam,
                         center=center, extent=extent, bbox=(lo - center, hi - center), gi=gi_on, up=up,
                         background=bg, environment=envs, color_mapping=cmap, warnings=w, width=iw, height=ih,
                         exposure=view.exposure, uvw=uvw_tables(chans, mats, mc.m, w),
                         obj_axes=object_axes(chans, mats, mc.m), tri_fog=_fog_table(fogs), sampling=sampling,
                         pixel_filter=pixel_filter, region=region, save_alpha=save_alpha, time=time)


MAX_COORDINATE = 1e30
"""World coordinates beyond this do not survive the single-precision ray tracer (embree works in
float32, whose products of such values overflow): an object reaching past it is skipped."""


def _placeable(vw: np.ndarray, node: Any, geom: Any, w: Warnings) -> bool:
    """Whether a placed mesh's world vertices can be rendered; warns, naming the Node, when not."""
    finite = np.isfinite(vw).all(axis=1)
    if not finite.all():
        w.add(BAD_VALUE, node, f"Node {node.name}: {int((~finite).sum())} of the {len(vw)} vertices of {geom.type} "
              f"{geom.name} are not finite in world space; the object is skipped")
        return False
    if vw.size and np.abs(vw).max() > MAX_COORDINATE:
        w.add(BAD_VALUE, node, f"Node {node.name}: {geom.type} {geom.name} reaches {np.abs(vw).max():.3g} in world "
              f"space, beyond what single-precision ray tracing handles ({MAX_COORDINATE:g}); the object is skipped")
        return False
    return True


def uvw_tables(chans: list[tuple], mats: list[np.ndarray], m: Materials, w: Warnings) -> dict[int, np.ndarray]:
    """Per-triangle corner UVW (T, 3, 3) float32 of the map channels the materials' textures read
    (none at all for untextured scenes), NaN on meshes without the channel (textures show their
    ``nouvw_color`` there, with a warning). Channel -1 is each mesh's first channel."""
    need: dict[int, set[int]] = {}
    for per in m.textures.values():
        for mid, t in per.items():
            need.setdefault(mid, set()).update(t.channels)
    if not need:
        return {}

    def expand(mid: int, depth: int = 0) -> set[int]:
        got = set(need.get(mid, ()))
        if depth < 8 and m.kind[mid]:
            for sub in set(m.sel[mid][0]) | set(m.sel[mid][1]):
                got |= expand(sub, depth + 1)
        return got

    out: dict[int, np.ndarray] = {}
    for c in sorted(set().union(*need.values())):
        parts = []
        for (node, ch, _), mid in zip(chans, mats):
            key = next(iter(ch), None) if c == -1 else c
            if key in ch:
                uvw, fc = ch[key]
                parts.append(uvw[fc])
                continue
            parts.append(np.full((len(mid), 3, 3), np.nan, np.float32))
            used = set().union(*(expand(int(i)) for i in np.unique(mid))) if len(mid) else set()
            if c in used:
                w.add(INCOMPLETE_SCENE, node, f"Node {node.name}: its mesh has "
                      f"{'no map channel' if c == -1 else f'no map channel {c}'} for its textured material; the "
                      "texture shows its nouvw_color there")
        out[c] = np.concatenate(parts).astype(np.float32) if parts else np.zeros((0, 3, 3), np.float32)
    return out


def object_axes(chans: list[tuple], mats: list[np.ndarray], m: Materials) -> tuple[np.ndarray, np.ndarray] | None:
    """For anisotropic materials only: the world directions of each placed mesh's object axes
    (P, 3, 3), columns X, Y, Z (unit), and the mesh index of every triangle (T,)."""
    if not any(a != 0 for a in m.aniso) and "aniso" not in m.textures:
        return None
    axes = np.array([c[2] for c in chans], np.float64).reshape(-1, 3, 3)
    axes = axes / np.maximum(np.linalg.norm(axes, axis=1, keepdims=True), 1e-300)
    place = np.repeat(np.arange(len(mats), dtype=np.int32), [len(x) for x in mats])
    return axes, place


def node_volume(scene: Scene, node: Any, w: Warnings) -> np.ndarray | None:
    """Absorption per scene unit of a Node's ``volume``: VolumeFog as Beer's law with transmittance
    color ^ (color_mult * distance) inside the object (the convention BRDFVRayMtl's fog uses; an
    assumption for VolumeFog, warned); other volume plugins are not rendered (warned)."""
    vol = w.view(node).follow("volume") if "volume" in node else None
    if vol is None:
        return None
    if vol.type != "VolumeFog":
        w.add(UNSUPPORTED_PLUGIN, vol, f"{vol.type} {vol.name}: volumes other than VolumeFog are not rendered")
        return None
    vv = w.view(vol)
    col = vv.color("color", (1, 1, 1))
    mult = max(vv.number("color_mult", 1.0), 0.0)
    w.add(APPROXIMATED, vol, f"VolumeFog {vol.name}: rendered as absorption only, transmittance color ^ (color_mult "
          "x distance in scene units) (an assumption; no scattering or emission)")
    return -np.log(np.clip(col, 1e-6, 1.0)) * mult


def _fog_table(fogs: list[tuple[np.ndarray | None, int]]) -> np.ndarray | None:
    if not any(f is not None for f, _ in fogs):
        return None
    return np.concatenate([np.broadcast_to(np.zeros(3) if f is None else f, (n, 3)) for f, n in fogs])
