"""Compile a parsed scene into flat arrays: world triangles, a material table, lights, a camera.

Only what the camera can need is compiled: visible Nodes (with their geometry and material chains),
lights, and the few settings plugins. Payloads of other plugins are never decoded.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..parse import AColor, Color, Interpolated, OutputRef, PluginRef, Scene, Transform, TypedList
from .camera import Camera, camera_axes

GREY = np.array([0.5, 0.5, 0.5])


class Warnings:
    """Ordered, de-duplicated warnings naming the plugin and what the renderer does instead."""

    def __init__(self) -> None:
        self.items: list[str] = []

    def add(self, msg: str) -> None:
        if msg not in self.items:
            self.items.append(msg)


@dataclass
class Materials:
    names: list[str] = field(default_factory=list)
    diffuse: list[np.ndarray] = field(default_factory=list)
    reflect: list[np.ndarray] = field(default_factory=list)
    refract: list[np.ndarray] = field(default_factory=list)
    emission: list[np.ndarray] = field(default_factory=list)
    roughness: list[float] = field(default_factory=list)
    fresnel: list[bool] = field(default_factory=list)
    fresnel_ior: list[float] = field(default_factory=list)
    refract_ior: list[float] = field(default_factory=list)

    def add(self, name: str, *, diffuse: Any = (0, 0, 0), reflect: Any = (0, 0, 0), refract: Any = (0, 0, 0),
            emission: Any = (0, 0, 0), roughness: float = 0.0, fresnel: bool = False,
            fresnel_ior: float = 1.6, refract_ior: float = 1.6) -> int:
        self.names.append(name)
        for lst, v in ((self.diffuse, diffuse), (self.reflect, reflect), (self.refract, refract),
                       (self.emission, emission)):
            lst.append(np.clip(np.asarray(v, dtype=np.float64).reshape(3), 0.0, None))
        self.roughness.append(float(np.clip(roughness, 0.0, 1.0)))
        self.fresnel.append(bool(fresnel))
        self.fresnel_ior.append(max(float(fresnel_ior), 1e-3))
        self.refract_ior.append(max(float(refract_ior), 1e-3))
        return len(self.names) - 1

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.array(getattr(self, k), dtype=np.bool_ if k == "fresnel" else np.float64)
                for k in ("diffuse", "reflect", "refract", "emission", "roughness", "fresnel",
                          "fresnel_ior", "refract_ior")}


@dataclass
class LightDesc:
    kind: str                 # omni, spot, direct, rect, sphere, dome
    name: str
    radiance: np.ndarray      # (3,) intensity*color: I for omni/spot, E for direct, L for area/dome
    position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    axes: np.ndarray = field(default_factory=lambda: np.eye(3))  # columns: u (half), v (half), emission dir
    radius: float = 0.0
    decay: float = 2.0
    double_sided: bool = False
    invisible: bool = False
    disc: bool = False
    spherical: bool = False
    cone: tuple[float, float, int] = (np.pi, 0.0, 0)  # half cone angle, penumbra, falloff type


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
    background: np.ndarray     # SettingsEnvironment bg_color, seen by camera rays that miss
    color_mapping: dict[str, float]
    warnings: Warnings
    width: int
    height: int


def _v(plugin: Any, name: str) -> Any:
    val = plugin.get(name)
    if isinstance(val, Interpolated):
        val = val.first()
    if isinstance(val, TypedList):  # scenes built in memory keep the writer's wrapper
        val = val.items
    return val


def _float(plugin: Any, name: str, w: Warnings, fallback: float) -> float:
    val = _v(plugin, name)
    if isinstance(val, (PluginRef, OutputRef)):
        w.add(f"{plugin.type} {plugin.name}: '{name}' is a texture ({val}); using {fallback}")
        return fallback
    if val is None:
        return fallback
    try:
        return float(val)
    except (TypeError, ValueError):
        w.add(f"{plugin.type} {plugin.name}: '{name}' = {val!r} is not a number; using {fallback}")
        return fallback


def _color(plugin: Any, name: str, w: Warnings, fallback: Any = GREY) -> np.ndarray:
    val = _v(plugin, name)
    if isinstance(val, (Color, AColor)):
        return np.asarray(val.array, dtype=np.float64)[:3]
    if isinstance(val, (int, float)):
        return np.full(3, float(val))
    fb = np.asarray(fallback, dtype=np.float64)
    if isinstance(val, (PluginRef, OutputRef)):
        w.add(f"{plugin.type} {plugin.name}: '{name}' is a texture ({val}); textures are not rendered, "
              f"using the constant {tuple(round(float(x), 3) for x in fb)}")
    elif val is not None:
        w.add(f"{plugin.type} {plugin.name}: '{name}' = {val!r} not understood; using {tuple(fb)}")
    return fb


def _xform(plugin: Any, name: str = "transform") -> np.ndarray:
    t = _v(plugin, name)
    if isinstance(t, Transform):
        return t.to_4x4()
    return np.eye(4)


class _MaterialCompiler:
    def __init__(self, scene: Scene, w: Warnings, base_dir: str = ".") -> None:
        from .textures import TextureEvaluator
        self.scene, self.w, self.m = scene, w, Materials()
        self.tex = TextureEvaluator(scene, w.add, base_dir)
        self.cache: dict[str, Any] = {}
        self.default_id: int | None = None

    def _color(self, p: Any, name: str, w: Warnings, fallback: Any = GREY) -> np.ndarray:
        """A colour parameter; a texture reference is evaluated to a constant where possible."""
        val = _v(p, name)
        if isinstance(val, (PluginRef, OutputRef)):
            c = self.tex.color(val)
            if c is not None:
                return c
        return _color(p, name, w, fallback)

    def default(self) -> int:
        if self.default_id is None:
            self.default_id = self.m.add("<default grey>", diffuse=GREY)
        return self.default_id

    def grey(self, plugin: Any, why: str) -> int:
        self.w.add(f"{plugin.type} {plugin.name}: {why}; rendered as grey diffuse (0.5)")
        return self.m.add(plugin.name, diffuse=GREY)

    def resolve(self, ref: Any, depth: int = 0) -> Any:
        """A material id, or ('multi', ids_list, [material ids]) for MtlMulti."""
        if isinstance(ref, OutputRef):
            ref = PluginRef(ref.plugin)
        if not isinstance(ref, PluginRef) or ref.name not in self.scene or depth > 16:
            return self.default()
        if ref.name in self.cache:
            return self.cache[ref.name]
        p = self.scene[ref.name]
        out = self._compile(p, depth)
        self.cache[ref.name] = out
        return out

    def _compile(self, p: Any, depth: int) -> Any:
        t, w = p.type, self.w
        if t == "MtlSingleBRDF":
            return self.resolve(_v(p, "brdf"), depth + 1)
        if t == "Mtl2Sided":
            w.add(f"Mtl2Sided {p.name}: the back material is ignored; both sides use 'front'")
            return self.resolve(_v(p, "front"), depth + 1)
        if t in ("MtlRenderStats", "MtlWrapper", "MtlRoundEdges", "BRDFBump", "MtlOverride"):
            w.add(f"{t} {p.name}: its effect is ignored; rendering its base material")
            return self.resolve(_v(p, "base_mtl") or _v(p, "base_brdf"), depth + 1)
        if t == "MtlMulti":
            mtls = _v(p, "mtls_list") or []
            ids = _v(p, "ids_list")
            ids = list(range(len(mtls))) if ids is None else [int(i) for i in np.asarray(ids).reshape(-1)]
            sub = []
            for m in mtls:
                r = self.resolve(m, depth + 1)
                sub.append(r if isinstance(r, int) else self.default())
            if not sub:
                return self.grey(p, "empty mtls_list")
            return ("multi", ids, sub)
        if t == "BRDFLayered":
            brdfs = _v(p, "brdfs") or []
            w.add(f"BRDFLayered {p.name}: layer blending is not supported; rendering only its first BRDF")
            return self.resolve(brdfs[0], depth + 1) if brdfs else self.default()
        if t == "BRDFDiffuse":
            tr = self._color(p, "transparency", w, (0, 0, 0))
            if tr.max() > 0:
                w.add(f"BRDFDiffuse {p.name}: transparency is ignored (rendered opaque)")
            if p.get("color_tex", None) is not None:   # Maya exports put the colour here
                diffuse = self._color(p, "color_tex", w) * _float(p, "color_tex_mult", w, 1.0)
            else:
                diffuse = self._color(p, "color", w)
            return self.m.add(p.name, diffuse=diffuse)
        if t == "BRDFMirror":
            return self.m.add(p.name, reflect=self._color(p, "color", w, (1, 1, 1)))
        if t == "BRDFGlass":
            return self.m.add(p.name, reflect=(1, 1, 1), fresnel=True, refract=self._color(p, "color", w, (1, 1, 1)),
                              fresnel_ior=_float(p, "ior", w, 1.55), refract_ior=_float(p, "ior", w, 1.55))
        if t == "BRDFLight":
            c = self._color(p, "color", w, (0, 0, 0)) * _float(p, "colorMultiplier", w, 1.0)
            w.add(f"BRDFLight {p.name}: emission is found only by camera/BSDF rays (not light-sampled)")
            return self.m.add(p.name, emission=c)
        if t == "BRDFVRayMtl":
            return self._vraymtl(p)
        return self.grey(p, f"material type {t} is not supported")

    def _vraymtl(self, p: Any) -> int:
        w = self.w
        diffuse = self._color(p, "diffuse", w)
        reflect = self._color(p, "reflect", w, (0, 0, 0))
        refract = self._color(p, "refract", w, (0, 0, 0))
        gloss = _float(p, "reflect_glossiness", w, 1.0)
        rough = gloss if int(_float(p, "option_use_roughness", w, 0)) else 1.0 - gloss
        ior = _float(p, "refract_ior", w, 1.6)
        f_ior = ior if int(_float(p, "fresnel_ior_lock", w, 1)) else _float(p, "fresnel_ior", w, 1.6)
        fresnel = bool(int(_float(p, "fresnel", w, 0)))
        if reflect.max() > 0 and rough > 1e-3:
            bt = int(_float(p, "brdf_type", w, 4))
            if bt != 4:
                w.add(f"BRDFVRayMtl {p.name}: brdf_type {bt} rendered as GGX (type 4)")
        if refract.max() > 0 and _float(p, "refract_glossiness", w, 1.0) < 1.0:
            w.add(f"BRDFVRayMtl {p.name}: glossy refraction rendered as sharp refraction")
        if refract.max() > 0 and not np.allclose(self._color(p, "fog_color", w, (1, 1, 1)), 1.0):
            w.add(f"BRDFVRayMtl {p.name}: fog_color absorption is ignored")
        if _float(p, "opacity", w, 1.0) < 1.0:
            w.add(f"BRDFVRayMtl {p.name}: opacity < 1 is ignored (rendered opaque)")
        if _float(p, "metalness", w, 0.0) > 0.0:
            w.add(f"BRDFVRayMtl {p.name}: metalness is ignored (dielectric Fresnel)")
        if _float(p, "anisotropy", w, 0.0) != 0.0:
            w.add(f"BRDFVRayMtl {p.name}: anisotropy is ignored")
        return self.m.add(p.name, diffuse=diffuse, reflect=reflect, refract=refract, roughness=rough,
                          fresnel=fresnel, fresnel_ior=f_ior, refract_ior=ior)


def _mesh_of(scene: Scene, geom: Any, w: Warnings, base_dir: str, depth: int = 0) -> tuple | None:
    """(vertices (n,3), faces (T,3), normals, normal_faces, face_mtlIDs) in object space, or None."""
    t = geom.type
    if t == "GeomStaticMesh":
        v = _v(geom, "vertices")
        f = _v(geom, "faces")
        if v is None or f is None:
            return None
        v = np.asarray(v, dtype=np.float64).reshape(-1, 3)
        f = np.asarray(f, dtype=np.int64).reshape(-1, 3)
        n, nf = _v(geom, "normals"), _v(geom, "faceNormals")
        if n is not None and nf is not None:
            n = np.asarray(n, dtype=np.float64).reshape(-1, 3)
            nf = np.asarray(nf, dtype=np.int64).reshape(-1, 3)
            if nf.shape != f.shape or (nf.size and (nf.max() >= len(n) or nf.min() < 0)):
                w.add(f"GeomStaticMesh {geom.name}: faceNormals do not match faces; using flat normals")
                n = nf = None
        else:
            n = nf = None
        ids = _v(geom, "face_mtlIDs")
        ids = None if ids is None else np.asarray(ids, dtype=np.int64).reshape(-1)
        if f.size and (f.max() >= len(v) or f.min() < 0):
            w.add(f"GeomStaticMesh {geom.name}: face indices out of range; the mesh is skipped")
            return None
        return v, f, n, nf, ids
    if t == "GeomMeshFile":
        from ..convert.vrmesh import read_vrmesh
        path = str(_v(geom, "file") or "")
        full = path if os.path.isabs(path) else os.path.join(base_dir, path)
        if not path.lower().endswith(".vrmesh"):
            w.add(f"GeomMeshFile {geom.name}: only .vrmesh files are read ({path!r} skipped)")
            return None
        try:
            m = read_vrmesh(full).mesh()
        except Exception as exc:  # noqa: BLE001 - reported, the object is skipped
            w.add(f"GeomMeshFile {geom.name}: cannot read {path!r} ({exc}); the object is skipped")
            return None
        return (np.asarray(m.positions, np.float64), np.asarray(m.faces, np.int64).reshape(-1, 3),
                None if m.normals is None else np.asarray(m.normals, np.float64),
                None if m.normal_faces is None else np.asarray(m.normal_faces, np.int64).reshape(-1, 3),
                None if m.material_ids is None else np.asarray(m.material_ids, np.int64))
    if t in ("GeomStaticSmoothedMesh", "GeomDisplacedMesh") and depth < 8:
        base = _v(geom, "mesh")
        w.add(f"{t} {geom.name}: rendered as its base mesh (no subdivision/displacement)")
        if isinstance(base, PluginRef) and base.name in scene:
            return _mesh_of(scene, scene[base.name], w, base_dir, depth + 1)
        return None
    w.add(f"{t} {geom.name}: geometry type not supported; the object is skipped")
    return None


def _lights(scene: Scene, w: Warnings, up: np.ndarray) -> list[LightDesc]:
    out: list[LightDesc] = []
    kinds = {"LightOmni": "omni", "LightOmniMax": "omni", "LightSpot": "spot", "LightSpotMax": "spot",
             "LightDirect": "direct", "LightDirectMax": "direct", "LightRectangle": "rect",
             "LightSphere": "sphere", "LightDome": "dome", "SunLight": "direct"}
    unsupported = ("LightAmbient", "LightIES", "LightMesh", "LightAmbientMax", "LightIESMax")
    for p in scene.of_type(*unsupported):
        w.add(f"{p.type} {p.name}: light type not supported; it does not light the scene")
    for p in scene.of_type(*kinds):
        kind = kinds[p.type]
        if not int(_float(p, "enabled", w, 1)):
            continue
        if int(_float(p, "units", w, 0)) != 0:
            w.add(f"{p.type} {p.name}: units {int(_float(p, 'units', w, 0))} treated as 0 (image units)")
        for tex in ("use_rect_tex", "use_dome_tex", "use_tex"):
            if p.get(tex, None) is not None and int(_float(p, tex, w, 0)):
                w.add(f"{p.type} {p.name}: {tex} is not rendered; using the flat colour")
        if not int(_float(p, "shadows", w, 1)):
            w.add(f"{p.type} {p.name}: shadows=0 is ignored (shadows are cast)")
        m = _xform(p)
        if p.type == "SunLight":
            col = _color(p, "filter_color", w, (1, 1, 1)) * _float(p, "intensity_multiplier", w, 1.0)
            w.add(f"SunLight {p.name}: approximated as a directional light of filter_color x "
                  "intensity_multiplier (no sun-disk, sky or atmosphere model)")
        else:
            col = _color(p, "color", w, (1, 1, 1)) * _float(p, "intensity", w, 1.0)
        d = LightDesc(kind, p.name, col, position=m[:3, 3].copy())
        if kind in ("omni", "spot"):
            d.decay = _float(p, "decay", w, 2.0)
            if _float(p, "shadowRadius", w, 0.0) > 0:
                w.add(f"{p.type} {p.name}: shadowRadius rendered as a point light (hard shadows)")
            ax = m[:3, 2]
            d.axes = np.stack([m[:3, 0], m[:3, 1], -ax / max(np.linalg.norm(ax), 1e-300)], axis=1)
            if kind == "spot":
                d.cone = (0.5 * _float(p, "coneAngle", w, 1.0), _float(p, "penumbraAngle", w, 0.0),
                          int(_float(p, "falloffType", w, 0)))
                if _float(p, "dropOff", w, 0.0) != 0.0:
                    w.add(f"{p.type} {p.name}: dropOff is ignored")
        elif kind == "direct":
            z = m[:3, 2]
            d.axes = np.eye(3)
            d.axes[:, 2] = -z / max(np.linalg.norm(z), 1e-300)   # direction of travel: local -Z
        elif kind == "rect":
            u = m[:3, 0] * _float(p, "u_size", w, 1.0)
            v = m[:3, 1] * _float(p, "v_size", w, 1.0)
            n = -np.cross(m[:3, 0], m[:3, 1])
            n /= max(np.linalg.norm(n), 1e-300)
            if np.dot(n, m[:3, 2]) > 0:  # emit along local -Z even for mirrored matrices
                n = -n
            d.axes = np.stack([u, v, n], axis=1)
            d.double_sided = bool(int(_float(p, "doubleSided", w, 0)))
            d.invisible = bool(int(_float(p, "invisible", w, 0)))
            d.disc = bool(int(_float(p, "is_disc", w, 0)))
            if int(_float(p, "noDecay", w, 0)):
                w.add(f"LightRectangle {p.name}: noDecay is ignored (physical falloff)")
            if _float(p, "directional", w, 0.0) > 0:
                w.add(f"LightRectangle {p.name}: directional is ignored (Lambertian emitter)")
        elif kind == "sphere":
            scale = float(np.cbrt(abs(np.linalg.det(m[:3, :3]))))
            d.radius = _float(p, "radius", w, 1.0) * scale
            d.invisible = bool(int(_float(p, "invisible", w, 0)))
            if int(_float(p, "noDecay", w, 0)):
                w.add(f"LightSphere {p.name}: noDecay is ignored (physical falloff)")
        elif kind == "dome":
            d.spherical = bool(int(_float(p, "dome_spherical", w, 0)))
            d.invisible = bool(int(_float(p, "invisible", w, 0)))
            d.axes = np.eye(3)
            d.axes[:, 2] = up
        if np.max(d.radiance) <= 0:
            continue
        out.append(d)
    domes = [d for d in out if d.kind == "dome"]
    if len(domes) > 1:
        w.add(f"LightDome: {len(domes)} dome lights; only {domes[0].name} is used")
        out = [d for d in out if d.kind != "dome" or d is domes[0]]
    return out


def _pick_camera(scene: Scene, name: str | None, w: Warnings) -> Any:
    views = scene.of_type("RenderView")
    if name is not None:
        if name not in scene or scene[name].type not in ("RenderView", "CameraPhysical"):
            raise ValueError(f"no RenderView named {name!r} (have: {', '.join(v.name for v in views) or 'none'})")
        return scene[name]
    if not views:
        w.add("RenderView: the scene has none; using the default camera at the origin looking down -Z")
        return None
    if len(views) > 1:
        w.add(f"RenderView: {len(views)} cameras; using the first, {views[0].name} (choose with --camera)")
    return views[0]


def compile_scene(scene: Scene, *, camera: str | None = None, width: int | None = None,
                  height: int | None = None, base_dir: str = ".") -> CompiledScene:
    w = Warnings()
    from ..schema import spec as _spec
    for p in scene.live_plugins():
        if _spec(p.type) is None:
            w.add(f"{p.type} {p.label}: not a plugin vrtools knows (a lens shader or third-party "
                  "plugin?); it is ignored")
    units = scene.of_type("SettingsUnitsInfo")
    up = np.array([0.0, 0.0, 1.0])
    if units:
        u = _v(units[0], "scene_upDir")
        if u is not None:
            up = np.asarray(u.array, dtype=np.float64)
            up = up / max(np.linalg.norm(up), 1e-300)
    # camera
    rv = _pick_camera(scene, camera, w)
    cm = _xform(rv) if rv is not None else np.eye(4)
    fov = _float(rv, "fov", w, 0.7853982) if rv is not None else 0.7853982
    ortho = bool(int(_float(rv, "orthographic", w, 0))) if rv is not None else False
    ow = _float(rv, "orthographicWidth", w, 1.0) if rv is not None else 1.0
    sc = scene.of_type("SettingsCamera")
    if sc and int(_float(sc[0], "type", w, 0)) not in (0,):
        w.add(f"SettingsCamera {sc[0].name}: type {int(_float(sc[0], 'type', w, 0))} rendered as a pinhole camera")
    for p in scene.of_type("CameraPhysical", "SettingsCameraDof"):
        w.add(f"{p.type} {p.name}: depth of field / exposure are not rendered (pinhole camera)")
    so = scene.of_type("SettingsOutput")
    iw = int(width or (_float(so[0], "img_width", w, 640) if so else 640))
    ih = int(height or (_float(so[0], "img_height", w, 480) if so else 480))
    if width and not height and so:
        ih = max(1, round(width * _float(so[0], "img_height", w, 480) / _float(so[0], "img_width", w, 640)))
    if iw <= 0 or ih <= 0:
        raise ValueError(f"bad image size {iw}x{ih}")
    # geometry
    mc = _MaterialCompiler(scene, w, base_dir)
    tris, mats, nss = [], [], []
    mesh_cache: dict[str, Any] = {}
    for node in scene.of_type("Node"):
        if not int(_float(node, "visible", w, 1)):
            continue
        g = _v(node, "geometry")
        if isinstance(g, OutputRef):
            g = PluginRef(g.plugin)
        if not isinstance(g, PluginRef) or g.name not in scene:
            w.add(f"Node {node.name}: no geometry; skipped")
            continue
        if g.name not in mesh_cache:
            gp = scene[g.name]
            if gp.type in ("Instancer", "Instancer2", "GeomParticleSystem"):
                w.add(f"{gp.type} {gp.name}: instancing is not supported; its instances are not rendered")
                mesh_cache[g.name] = None
            else:
                mesh_cache[g.name] = _mesh_of(scene, gp, w, base_dir)
        mesh = mesh_cache[g.name]
        if mesh is None:
            continue
        v, f, n, nf, ids = mesh
        m = _xform(node)
        vw = v @ m[:3, :3].T + m[:3, 3]
        tri = vw[f]
        tris.append(tri)
        mref = _v(node, "material")
        if mref is None:
            w.add(f"Node {node.name}: no material; rendered as grey diffuse (0.5)")
        mid = mc.resolve(mref) if mref is not None else mc.default()
        if isinstance(mid, tuple):
            _, id_list, sub = mid
            if ids is None:
                w.add(f"Node {node.name}: MtlMulti without face_mtlIDs; using its first material")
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
    lights = _lights(scene, w, up)
    if not lights:
        w.add("scene: no supported, enabled light; the image shows only emission and background")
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
    cam = Camera(cm[:3, 3] - center, camera_axes(cm[:3, :3]), fov, ortho, ow, iw, ih)
    # settings
    gi = scene.of_type("SettingsGI")
    gi_on = bool(int(_float(gi[0], "on", w, 0))) if gi else False
    env = scene.of_type("SettingsEnvironment")
    bg = _color(env[0], "bg_color", w, (0, 0, 0)) if env else np.zeros(3)
    if env:
        gic = _color(env[0], "gi_color", w, (0, 0, 0))
        if gic.max() > 0:
            w.add(f"SettingsEnvironment {env[0].name}: gi_color is not rendered (use a LightDome)")
    cmap = {"type": 0.0, "gamma": 1.0, "adaptation_only": 0.0, "dark_mult": 1.0, "bright_mult": 1.0}
    cms = scene.of_type("SettingsColorMapping")
    if cms:
        for k in cmap:
            cmap[k] = _float(cms[0], k, w, cmap[k])
        if int(cmap["type"]) not in (0, 6):
            w.add(f"SettingsColorMapping {cms[0].name}: type {int(cmap['type'])} rendered as linear (0)")
            cmap["type"] = 0.0
    mats_arr = mc.m.arrays() if mc.m.names else Materials().arrays()
    if not mc.m.names:
        mats_arr = Materials()
        mats_arr.add("<none>", diffuse=GREY)
        names = mats_arr.names
        mats_arr = mats_arr.arrays()
    else:
        names = mc.m.names
    return CompiledScene(tri=tri, tri_mat=tri_mat.astype(np.int32), ng=ng, ns=ns, tri_mag=tri_mag,
                         materials=mats_arr, material_names=names, lights=lights, camera=cam,
                         center=center, extent=extent, bbox=(lo - center, hi - center), gi=gi_on, up=up,
                         background=bg, color_mapping=cmap, warnings=w, width=iw, height=ih)
