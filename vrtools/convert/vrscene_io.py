"""GeomStaticMesh in .vrscene files: read meshes out (what ``ply2vrmesh -vrsceneNodeName`` does) and
write them, with a Node and materials, through vrtools' lossless writer (never string formatting).

The GeomStaticMesh parameters themselves (their layout, edge-visibility packing, map channel
names) are decoded and encoded by :mod:`vrtools.vray.mesh`; this module picks the meshes, turns
them into MeshData (refusing what cannot make a mesh) and builds scenes around written meshes.

Animated meshes (``-vrsceneFrames a-b``): a parameter written as ``interpolate((t, value), ...)``
is read at a time ``t`` as the key in force then (stepped, :meth:`Interpolated.at`), not blended
between keys; the frames are the key times of the chosen meshes' parameters (and of their Nodes'
transforms when those are baked) that fall in ``[a, b]``. Without a time the first key is used.

The whole scene (``-vrsceneWholeScene``) is every visible Node whose geometry is a
GeomStaticMesh, each with its own transform baked (an instanced mesh comes once per Node); a
Node's faces are named after its material plugin (``<material>#<id>`` when the mesh uses several
face_mtlIDs), so merged Nodes keep their materials apart. Other geometry (proxies, instancers,
displaced or smoothed meshes) is skipped with a note.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any, Iterable

import numpy as np

from ..parse import PluginRef, Scene, Transform, TypedList, VrsceneError, dump, load, loads
from ..parse.values import first_key, key_at
from ..parse.values import key_times as animated_key_times
from ..schema import value as schema_value
from ..vray.bitmap import COLOR_SPACE, SRGB
from ..vray.mesh import (MESH_PARAMS, MapChannel, MeshError, TriMesh, mesh_sample, static_mesh_params,
                         unpack_edge_visibility)
from .codes import HIDDEN_SKIPPED, SKIPPED_GEOMETRY, Notes
from .merge import bake_transform
from .mesh import MeshData


def _mesh_from_plugin(scene: Scene, plugin: Any, path: str, time: float | None = None) -> MeshData:
    """A GeomStaticMesh (every parameter read at ``time``, :func:`vrtools.vray.mesh.mesh_sample`)
    as MeshData; anything that cannot make a mesh is a MeshError naming the plugin."""
    where = f"{path}: {plugin.type} '{plugin.label}'"
    try:
        sample = mesh_sample(plugin, time)
        wrong = sample.unreadable()               # never a silent drop of what the file holds
        if wrong:
            raise MeshError(f"'{wrong[0][0]}' is not {wrong[0][1]}", where)
        vertices, faces = sample.vectors("vertices"), sample.ints("faces")
        if vertices is None or faces is None:
            raise MeshError("has no vertices or faces", where)
        faces = np.asarray(faces, dtype=np.int32)
        if faces.size % 3:
            raise MeshError(f"faces holds {faces.size} indices, not a multiple of 3", where)
        tris = faces.size // 3
        mesh = MeshData(np.asarray(vertices, np.float32), np.full(tris, 3, np.int32), faces.copy(),
                        name=plugin.label, source=where)
        normals, face_normals = sample.vectors("normals"), sample.ints("faceNormals")
        if normals is not None and face_normals is not None and len(normals) and len(face_normals):
            mesh.normals = np.asarray(normals, np.float32)
            mesh.normal_corners = np.asarray(face_normals, np.int32)
        for i, channel in enumerate(sample.map_channels()):
            if channel is None:
                raise MeshError(f"map channel {i} is not List(index, vertices, faces)", where)
            mesh.channels.append(MapChannel(channel.name, np.asarray(channel.values, np.float32),
                                            np.asarray(channel.corners, np.int32), channel.kind, channel.index))
        ids = sample.ints("face_mtlIDs")
        if ids is not None and len(ids):
            mesh.material_ids = np.asarray(ids, np.int32)
        vis = sample.ints("edge_visibility")
        if vis is not None and len(vis):
            mesh.edge_visibility = unpack_edge_visibility(vis, tris)
        vel = sample.vectors("velocities")
        if vel is not None and len(vel):
            mesh.velocities = np.asarray(vel, np.float32)
    except VrsceneError as err:
        raise MeshError(err.message, err.path, err.line) from None
    units = scene.of_type("SettingsUnitsInfo")
    if units:
        mesh.meters_per_unit = float(schema_value(units[0], "meters_scale") or 1.0)
        up = units[0].get("scene_upDir")
        if up is not None:
            mesh.up_axis = "Y" if abs(up[1]) > abs(up[2]) else "Z"
    mesh.validate()
    return mesh


def _load(path: str) -> Scene:
    try:
        return load(path)
    except VrsceneError as err:
        raise MeshError(err.message, err.path, err.line) from None


def _geometry_users(scene: Scene) -> dict[str, Any]:
    """Mesh name -> the first Node that uses it."""
    users: dict[str, Any] = {}
    for n in scene.of_type("Node"):
        geom = n.get("geometry")
        if isinstance(geom, PluginRef):
            users.setdefault(geom.name, n)
    return users


def _selected(scene: Scene, path: str, node: str | None) -> list[Any]:
    """The GeomStaticMesh plugins to read: the one behind ``node``, else all of them."""
    if node is not None:
        target = scene.get(node)
        if target is None:
            raise MeshError(f"no plugin named '{node}' (expected a Node or a GeomStaticMesh)", path)
        if target.type == "Node":
            geom = target.get("geometry")
            target = scene.get(geom.name) if isinstance(geom, PluginRef) else None
            if target is None:
                raise MeshError(f"Node '{node}' has no geometry plugin", path)
        if target.type != "GeomStaticMesh":
            raise MeshError(f"'{target.label}' is a {target.type}, not a GeomStaticMesh", path)
        plugins = [target]
    else:
        plugins = scene.of_type("GeomStaticMesh")
    if not plugins:
        raise MeshError("no GeomStaticMesh in the scene", path)
    return plugins


def _scene_nodes(scene: Scene, path: str, notes: Notes | None) -> list[tuple[Any, Any]]:
    """(Node, GeomStaticMesh) for every visible Node with a GeomStaticMesh geometry; the Nodes left
    out are noted at the first one's place."""
    pairs, skipped, hidden = [], [], []
    for n in scene.of_type("Node"):
        geom = n.get("geometry")
        target = scene.get(geom.name) if isinstance(geom, PluginRef) else None
        if target is None or target.type != "GeomStaticMesh":
            skipped.append((n, f"{n.label} ({target.type if target is not None else 'no geometry'})"))
            continue
        if not first_key(n.get("visible", 1)):
            hidden.append((n, n.label))
            continue
        pairs.append((n, target))
    if notes is not None and skipped:
        notes.add(SKIPPED_GEOMETRY, f"whole scene: skipped {len(skipped)} Node(s) without a GeomStaticMesh: "
                  + ", ".join(t for _, t in skipped[:5]) + (" ..." if len(skipped) > 5 else ""), loc=skipped[0][0].loc)
    if notes is not None and hidden:
        notes.add(HIDDEN_SKIPPED, f"whole scene: skipped {len(hidden)} invisible Node(s): "
                  + ", ".join(t for _, t in hidden[:5]) + (" ..." if len(hidden) > 5 else ""), loc=hidden[0][0].loc)
    if not pairs:
        raise MeshError("no Node with a GeomStaticMesh in the scene", path)
    return pairs


def _name_materials(mesh: MeshData, node: Any) -> None:
    """Name a Node's faces after its material plugin, so merging Nodes keeps materials apart."""
    mtl = node.get("material")
    label = mtl.name if isinstance(mtl, PluginRef) else "default"
    ids = mesh.material_ids
    distinct = np.unique(ids) if ids is not None and ids.size else np.zeros(1, np.int64)
    if ids is not None and ids.size and int(ids.min()) < 0:
        raise MeshError(f"Node '{node.label}': negative face_mtlIDs", mesh.source)
    top = int(distinct.max())
    mesh.material_names = ([label] * (top + 1) if len(distinct) == 1
                           else [f"{label}#{i}" for i in range(top + 1)])


def _meshes_at(scene: Scene, path: str, time: float | None, *, node: str | None, apply_transform: bool,
               whole_scene: bool, notes: Notes | None) -> list[MeshData]:
    """The meshes :func:`read_vrscene` returns, every parameter read at ``time``."""
    meshes = []
    if whole_scene:
        if node is not None:
            raise MeshError("choose either a --node or the whole scene", path)
        for n, plugin in _scene_nodes(scene, path, notes):
            mesh = _mesh_from_plugin(scene, plugin, path, time)
            t = key_at(schema_value(n, "transform"), time)
            if isinstance(t, Transform):
                mesh.transform = t.to_4x4()
            _name_materials(mesh, n)
            mesh.name = n.label
            meshes.append(bake_transform(mesh))
        return meshes
    users = _geometry_users(scene)
    for p in _selected(scene, path, node):
        mesh = _mesh_from_plugin(scene, p, path, time)
        user = users.get(p.label)
        if user is not None:
            t = key_at(schema_value(user, "transform"), time)
            if isinstance(t, Transform):
                mesh.transform = t.to_4x4()
            if apply_transform:
                mesh = bake_transform(mesh)
        meshes.append(mesh)
    return meshes


def read_vrscene(path: str, *, node: str | None = None, apply_transform: bool = False,
                 whole_scene: bool = False, notes: Notes | None = None) -> list[MeshData]:
    """Every GeomStaticMesh of a scene, or the one behind ``node`` (a Node or mesh name).

    With ``apply_transform`` each mesh used by a Node is baked into world space with that Node's
    transform (first key when animated). With ``whole_scene`` the meshes are those of every
    visible Node, each baked with its own transform (see the module docstring); what is skipped
    goes to ``notes``.
    """
    return _meshes_at(_load(path), path, None, node=node, apply_transform=apply_transform,
                      whole_scene=whole_scene, notes=notes)


def key_times(scene: Scene, path: str, *, node: str | None = None, apply_transform: bool = False,
              whole_scene: bool = False) -> list[float]:
    """Sorted key times of every ``interpolate`` parameter of the meshes that would be read (and of
    their Nodes' transforms when baked); empty for a static selection."""
    if whole_scene:
        pairs = _scene_nodes(scene, path, None)
        plugins, nodes = [p for _, p in pairs], [n for n, _ in pairs]
    else:
        plugins = _selected(scene, path, node)
        users = _geometry_users(scene)
        nodes = [users[p.label] for p in plugins if p.label in users] if apply_transform else []
    return animated_key_times([p.get(param) for p in plugins for param in MESH_PARAMS]
                              + [n.get("transform") for n in nodes])


def read_vrscene_frames(path: str, frames: tuple[float, float], *, node: str | None = None,
                        apply_transform: bool = False, whole_scene: bool = False,
                        notes: Notes | None = None) -> list[tuple[float, list[MeshData]]]:
    """``-vrsceneFrames a-b``: ``[(time, meshes), ...]``, one entry per key time in ``[a, b]``
    (both ends included) of the selected meshes' animated parameters (module docstring). A
    selection with no key in the range is an error that lists the key times it has."""
    start, end = frames
    if end < start:
        raise MeshError(f"frame range {start:g}-{end:g}: the end is before the start", path)
    scene = _load(path)
    every = key_times(scene, path, node=node, apply_transform=apply_transform, whole_scene=whole_scene)
    chosen = [t for t in every if start <= t <= end]
    if not chosen:
        have = ", ".join(f"{t:g}" for t in every[:10]) + (" ..." if len(every) > 10 else "")
        raise MeshError(f"no key time in {start:g}-{end:g}: the meshes are "
                        + (f"animated at {have}" if every else "not animated (no interpolate values)"), path)
    out = []
    for i, t in enumerate(chosen):
        out.append((t, _meshes_at(scene, path, t, node=node, apply_transform=apply_transform,
                                  whole_scene=whole_scene, notes=notes if i == 0 else None)))
    return out


@dataclass
class MaterialInfo:
    """What a source format says about a material, mapped as well as it maps to BRDFVRayMtl."""

    name: str
    base_color: tuple[float, float, float] = (0.5, 0.5, 0.5)
    roughness: float | None = None
    metalness: float | None = None
    texture: str | None = None


def safe_name(name: str) -> str:
    """``name`` as a vrscene plugin name (and file-name stem): characters outside
    ``A-Za-z0-9_@|:.-`` become ``_``; a leading digit, sign or dot gets a ``_`` in front."""
    import re
    clean = re.sub(r"[^A-Za-z0-9_@|:.\-]", "_", name) or "mesh"
    return f"_{clean}" if clean[0].isdigit() or clean[0] in "-+." else clean


def build_scene(meshes: Iterable[TriMesh], *, nodes: bool = True, materials: list[MaterialInfo] | None = None,
                proxy_file: str | None = None, first_map_channel: int = 1) -> Scene:
    """A scene holding each mesh as a GeomStaticMesh (or one GeomMeshFile for ``proxy_file``), and
    with ``nodes`` a Node per mesh with MtlSingleBRDF/BRDFVRayMtl materials (MtlMulti for several).
    Map channels are numbered from ``first_map_channel``; textures read the first one."""
    scene = loads("// Written by vrtools convert\n")
    used: set[str] = set()
    mats = materials or []

    def unique(base: str) -> str:
        name, i = base, 1
        while name in used:
            i += 1
            name = f"{base}_{i}"
        used.add(name)
        return name

    def material_for(tri: TriMesh, base: str) -> Any:
        names = tri.material_names or ["default"]
        ids = sorted(set(tri.material_ids.tolist())) if tri.material_ids is not None else [0]
        singles = []
        for i in ids:
            label = names[i] if 0 <= i < len(names) else f"Shader {i}"
            info = next((m for m in mats if m.name == label), MaterialInfo(label))
            brdf_params: dict[str, Any] = {"diffuse": _color(info.base_color), "fresnel": 1}
            if info.texture:
                bitmap = scene.add("BitmapBuffer", unique(f"{safe_name(label)}@bitmap"),
                                   {"file": info.texture.replace(os.sep, "/"), COLOR_SPACE: SRGB})
                uvw = scene.add("UVWGenChannel", unique(f"{safe_name(label)}@uvw"), {"uvw_channel": first_map_channel})
                brdf_params["diffuse"] = scene.add("TexBitmap", unique(f"{safe_name(label)}@tex"),
                                                   {"bitmap": bitmap, "uvwgen": uvw})
            if info.roughness is not None:
                brdf_params["reflect_glossiness"] = float(max(0.0, min(1.0, 1.0 - info.roughness)))
                brdf_params["reflect"] = _color((1.0, 1.0, 1.0))
            if info.metalness is not None:
                brdf_params["metalness"] = float(info.metalness)
            brdf = scene.add("BRDFVRayMtl", unique(f"{safe_name(label)}@brdf"), brdf_params)
            singles.append((i, scene.add("MtlSingleBRDF", unique(f"{safe_name(label)}@mtl"), {"brdf": brdf})))
        if len(singles) == 1:
            return singles[0][1]
        multi = scene.add("MtlMulti", unique(f"{base}@multi"), {
            "mtls_list": [m for _, m in singles], "ids_list": TypedList("ListInt", np.array([i for i, _ in singles]))})
        return scene.add("MtlSingleBRDF", unique(f"{base}@mtl"), {"brdf": multi})

    for tri in meshes:
        base = safe_name(tri.name)
        if proxy_file is not None:
            geom = scene.add("GeomMeshFile", unique(f"{base}@proxy"), {"file": proxy_file})
        else:
            geom = scene.add("GeomStaticMesh", unique(f"{base}@mesh"), static_mesh_params(tri, first_map_channel))
        if nodes:
            scene.add("Node", unique(f"{base}@node"), {
                "geometry": geom, "material": material_for(tri, base), "transform": Transform()})
    return scene


def _color(rgb: tuple[float, float, float]) -> Any:
    from ..parse import Color
    return Color(*[float(c) for c in rgb[:3]])


def write_vrscene(path: str | os.PathLike[str], meshes: Iterable[TriMesh], **options: Any) -> Scene:
    """Write :func:`build_scene`'s scene atomically; returns it."""
    scene = build_scene(meshes, **options)
    dump(scene, path)
    return scene
