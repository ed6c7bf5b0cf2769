"""Geometry plugins to object-space triangle meshes (GeomStaticMesh, GeomMeshFile, base meshes), and
the expansion of Nodes and instancers (Instancer, Instancer2, nested) into world placements.

The mesh data itself is decoded by the semantics layer (``vrtools.vray.mesh`` for GeomStaticMesh,
``vrtools.vray.vrmesh`` for the .vrmesh a GeomMeshFile loads); here it becomes float64 arrays, and
what does not fit is warned about and left out.

Approximated: instances are placed at the instancer's time (velocity transforms, i.e. motion blur,
are ignored), per-instance object IDs, user attributes and map-channel overrides are not used, and
instances with primary visibility off are rendered visible (warned). GeomParticleSystem is not
rendered (warned). Instances of one geometry share its decoded arrays; the world triangles are
still concatenated per instance (a validation renderer, not a production one).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._fsutil import not_a_regular_file
from ..parse import PluginRef, Scene, Transform
from ..vray.mesh import MapChannel, mesh_sample
from ..vray.vrmesh import read_vrmesh
from ..vray.params import referenced
from .codes import (APPROXIMATED, BAD_VALUE, INCOMPLETE_SCENE, UNREADABLE_INPUT, UNSUPPORTED_PARAMETER,
                    UNSUPPORTED_PLUGIN, Warnings)
from .safety import written_transform_is_finite


class MeshArrays(tuple):
    """``(vertices, faces, normals, normal_faces, face_mtlIDs)`` plus ``channels``: map channel
    index -> (uvw values (m, 3) float32, per-triangle corner indices (T, 3)), in the mesh's order."""

    channels: dict[int, tuple[np.ndarray, np.ndarray]]

    def __new__(cls, items: tuple, channels: dict[int, tuple[np.ndarray, np.ndarray]] | None = None) -> "MeshArrays":
        obj = super().__new__(cls, items)
        obj.channels = channels or {}
        return obj


#: The GeomStaticMesh parameters the renderer uses (velocities and edge visibility are not decoded).
_RENDERED = ("vertices", "faces", "normals", "faceNormals", "face_mtlIDs", "map_channels")

Entry = tuple[Any, MapChannel | None] | None
"""One ``map_channels`` entry: None when it is not a list of three, else (its index as written, the
channel decoded, or None when its items are not a number, a vector list and an int list)."""


def _channel_table(entries: list[Entry], tris: int, geom: Any, w: Warnings) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """Map channel index -> (uvw (m, 3) float32, per-triangle corners (T, 3)) of the channels that fit
    the mesh (the first of a repeated index); each one that does not is warned about and ignored."""
    out: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    who = f"{geom.type} {geom.name}"
    for entry in entries:
        if entry is None:
            w.add(UNREADABLE_INPUT, geom, f"{who}: a map channel is not List(index, uvw, faces); it is ignored",
                  "map_channels")
            continue
        index, ch = entry
        if ch is None or ch.index is None or ch.corners.size % 3:
            w.add(UNREADABLE_INPUT, geom, f"{who}: map channel {index} cannot be read; it is ignored", "map_channels")
            continue
        uvw = np.asarray(ch.values, np.float32).reshape(-1, 3)
        fc = np.asarray(ch.corners, np.int64).reshape(-1, 3)
        if len(fc) != tris or (fc.size and (fc.min() < 0 or fc.max() >= len(uvw))):
            w.add(UNREADABLE_INPUT, geom, f"{who}: map channel {index} faces do not match the mesh; it is ignored",
                  "map_channels")
            continue
        out.setdefault(ch.index, (uvw, fc))
    return out


def mesh_of(scene: Scene, geom: Any, w: Warnings, base_dir: str, depth: int = 0) -> tuple | None:
    """(vertices (n,3), faces (T,3), normals, normal_faces, face_mtlIDs) in object space, or None."""
    t = geom.type
    if t == "GeomStaticMesh":
        m = mesh_sample(geom, w.time, params=_RENDERED)     # an animated mesh at the render's time
        for name, kind in m.unreadable():
            w.add(UNREADABLE_INPUT, geom, f"GeomStaticMesh {geom.name}: '{name}' is not {kind}; it is ignored", name)
        v, f = m.vectors("vertices"), m.ints("faces")
        if v is None or f is None:
            return None
        v = np.asarray(v, dtype=np.float64).reshape(-1, 3)
        f = np.asarray(f, dtype=np.int64).reshape(-1, 3)
        n, nf = m.vectors("normals"), m.ints("faceNormals")
        if n is not None and nf is not None:
            n = np.asarray(n, dtype=np.float64).reshape(-1, 3)
            nf = np.asarray(nf, dtype=np.int64).reshape(-1, 3)
            if nf.shape != f.shape or (nf.size and (nf.max() >= len(n) or nf.min() < 0)):
                w.add(UNREADABLE_INPUT, geom, f"GeomStaticMesh {geom.name}: faceNormals do not match faces; using flat "
                      "normals", "faceNormals")
                n = nf = None
        else:
            n = nf = None
        ids = m.ints("face_mtlIDs")
        ids = None if ids is None else np.asarray(ids, dtype=np.int64).reshape(-1)
        if f.size and (f.max() >= len(v) or f.min() < 0):
            w.add(UNREADABLE_INPUT, geom, f"GeomStaticMesh {geom.name}: face indices out of range; the mesh is skipped",
                  "faces")
            return None
        entries: list[Entry] = [None if item is None else (item[0], ch)
                                for item, ch in zip(m.channel_items(), m.map_channels())]
        return MeshArrays((v, f, n, nf, ids), _channel_table(entries, len(f), geom, w))
    if t == "GeomMeshFile":
        path = str(w.view(geom).value("file") or "")
        full = path if os.path.isabs(path) else os.path.join(base_dir, path)
        if not path.lower().endswith(".vrmesh"):
            w.add(UNSUPPORTED_PARAMETER, geom, f"GeomMeshFile {geom.name}: only .vrmesh files are read ({path!r} "
                  "skipped)", "file")
            return None
        why = not_a_regular_file(full)
        if why:
            w.add(UNREADABLE_INPUT, geom, f"GeomMeshFile {geom.name}: {path!r} {why}; the object is skipped", "file")
            return None
        try:
            vrmesh = read_vrmesh(full)
            tri = vrmesh.mesh()
        except Exception as exc:  # noqa: BLE001 - reported, the object is skipped
            w.add(UNREADABLE_INPUT, geom, f"GeomMeshFile {geom.name}: cannot read {path!r} ({exc}); the object is "
                  "skipped", "file")
            return None
        if w.time is not None and vrmesh.frame_count > 1:
            w.add(APPROXIMATED, geom, f"GeomMeshFile {geom.name}: {path!r} has {vrmesh.frame_count} frames; its "
                  f"first is rendered at every time (animated proxies are not followed)", "file")
        faces = np.asarray(tri.faces, np.int64).reshape(-1, 3)
        return MeshArrays((np.asarray(tri.positions, np.float64), faces,
                           None if tri.normals is None else np.asarray(tri.normals, np.float64),
                           None if tri.normal_faces is None else np.asarray(tri.normal_faces, np.int64).reshape(-1, 3),
                           None if tri.material_ids is None else np.asarray(tri.material_ids, np.int64)),
                          _channel_table([(c.index, c) for c in tri.channels], len(faces), geom, w))
    if t in ("GeomStaticSmoothedMesh", "GeomDisplacedMesh") and depth < 8:
        base = w.view(geom).value("mesh")
        w.add(APPROXIMATED, geom, f"{t} {geom.name}: rendered as its base mesh (no subdivision/displacement)")
        if isinstance(base, PluginRef) and base.name in scene:
            return mesh_of(scene, scene[base.name], w, base_dir, depth + 1)
        return None
    w.add(UNSUPPORTED_PLUGIN, geom, f"{t} {geom.name}: geometry type not supported; the object is skipped")
    return None


# -- instancing --------------------------------------------------------------------------------
#
# Layout of ``instances`` (Instancer and Instancer2 share it; the legacy Instancer defaults
# use_time_instancing to 0, Instancer2 to 1), as written by Chaos' exporters and read by their
# scene importer: ``List(time, row, row, ...)`` where each row is
#     id, transform, velocity transform,
#     [has_instance_time, instance_time]          if use_time_instancing
#     [flags, one value per set bit of flags]     if use_additional_params
#     [visible]                                   if use_visibility
#     node, node, ...                             the instanced Node plugin(s)
# The additional values follow the bit order of ``flags``: bit 1 object ID, bit 2 primary
# visibility, bit 3 user attributes, bit 5 material, bit 6 geometry, bit 7 map channels (bits 0
# and 4 are time flags that still take a slot). A row places each of its Nodes' geometry at
# ``row transform x node transform``; a Node whose geometry is an Instancer2 adds its own
# transform on the left (owner x instance x source node, as V-Ray's own importer composes it),
# and Instancer2 can nest. The velocity transform (motion blur) is not used: the instances are
# placed at the list's time.

FLAG_MATERIAL = 1 << 5
FLAG_GEOMETRY = 1 << 6
FLAG_PRIMARY_VISIBILITY = 1 << 2
INSTANCERS = ("Instancer", "Instancer2")
MAX_INSTANCE_DEPTH = 8


@dataclass
class Placement:
    """One mesh source placed in the world: the Node it comes from (named in warnings), its
    geometry plugin, the 4x4 world transform and the material reference to shade it with."""

    node: Any
    geom: Any
    xform: np.ndarray
    material: Any


def _row_values(row: list, use_time: bool, use_add: bool, use_vis: bool, w: Warnings, inst: Any
                ) -> tuple[np.ndarray, list[Any], Any, Any, bool] | None:
    """(transform, node entries, material override, geometry override, visible) of one row."""
    label = f"{inst.type} {inst.name}"
    if len(row) < 4 or not isinstance(row[1], Transform):
        w.add(UNREADABLE_INPUT, inst, f"{label}: an instance row is not [id, transform, velocity, ..., node]; it is "
              "skipped", "instances")
        return None
    if not np.isfinite(row[1].to_4x4()).all():
        w.add(BAD_VALUE, inst, f"{label}: an instance transform is not finite; that instance is skipped", "instances")
        return None
    k = 3
    if use_time:
        if len(row) > k + 1 and isinstance(row[k], (int, float)) and isinstance(row[k + 1], (int, float)):
            k += 2
        else:
            w.add(UNREADABLE_INPUT, inst, f"{label}: use_time_instancing is on but rows carry no instance time; read "
                  "without it", "instances")
    mtl = geo = None
    visible = True
    if use_add and k < len(row) and isinstance(row[k], (int, float)) and 0 <= row[k] < 2 ** 32:
        flags = int(row[k])
        k += 1
        for bit in range(32):
            if not flags >> bit & 1:
                continue
            val = row[k] if k < len(row) else None
            if bit == 5:
                mtl = val
            elif bit == 6:
                geo = val
            elif bit == 2 and isinstance(val, (int, float)) and not val:
                w.add(UNSUPPORTED_PARAMETER, inst, f"{label}: instances with primary visibility off are rendered "
                      "visible", "instances")
            k += 1
    if use_vis and k < len(row):
        visible = not (isinstance(row[k], (int, float)) and not row[k])
        k += 1
    return row[1].to_4x4(), list(row[k:]), mtl, geo, visible


def expand_instancer(scene: Scene, inst: Any, owner: np.ndarray, w: Warnings, out: list[Placement],
                     depth: int = 0) -> None:
    """Append the placements of an Instancer/Instancer2 plugin under the ``owner`` transform."""
    label = f"{inst.type} {inst.name}"
    if depth > MAX_INSTANCE_DEPTH:
        w.add(UNSUPPORTED_PARAMETER, inst, f"{label}: instancers nested deeper than {MAX_INSTANCE_DEPTH}; the rest is "
              "skipped")
        return
    v = w.view(inst)
    if not v.flag("visible", 1):
        return
    rows = v.value("instances")
    if not isinstance(rows, list) or len(rows) < 2:
        return
    if isinstance(rows[0], list):
        w.add(UNREADABLE_INPUT, inst, f"{label}: 'instances' does not start with a time; its first row is read as one",
              "instances")
    default_time = 1 if inst.type == "Instancer2" else 0
    use_time = v.flag("use_time_instancing", default_time)
    use_add = v.flag("use_additional_params", 0)
    use_vis = v.flag("use_visibility", 0)
    override = v.value("instances_material_override")
    for row in rows[1:]:
        if not isinstance(row, list):
            continue
        got = _row_values(row, use_time, use_add, use_vis, w, inst)
        if got is None or not got[4]:
            continue
        tm, entries, mtl, geo, _ = got
        for e in entries:
            node = referenced(scene, e)
            if node is None:
                break                      # V-Ray stops at the first empty reference
            if node.type != "Node":
                w.add(UNSUPPORTED_PLUGIN, inst, f"{label}: instances {node.type} {node.name} directly (a Node is "
                      "expected); skipped", "instances")
                continue
            place_node(scene, node, owner @ tm, w, out, depth + 1, geo_override=referenced(scene, geo),
                       mtl_override=mtl if mtl is not None else override)


def place_node(scene: Scene, node: Any, owner: np.ndarray, w: Warnings, out: list[Placement], depth: int = 0,
               geo_override: Any = None, mtl_override: Any = None) -> None:
    """Append the placements of one Node under ``owner`` (instancers in its geometry expand)."""
    v = w.view(node)
    g = geo_override if geo_override is not None else v.follow("geometry")
    if g is None:
        w.add(INCOMPLETE_SCENE, node, f"Node {node.name}: no geometry; skipped", "geometry")
        return
    if not written_transform_is_finite(v):
        w.add(BAD_VALUE, node, f"Node {node.name}: 'transform' is not finite; the object is skipped", "transform")
        return
    m = owner @ v.transform()
    if g.type in INSTANCERS:
        expand_instancer(scene, g, m, w, out, depth)
        return
    if g.type == "GeomParticleSystem":
        w.add(UNSUPPORTED_PLUGIN, g, f"GeomParticleSystem {g.name}: particles are not rendered")
        return
    mtl = mtl_override if mtl_override is not None else v.value("material")
    out.append(Placement(node, g, m, mtl))


def scene_placements(scene: Scene, w: Warnings) -> list[Placement]:
    """Every mesh source the camera can see: visible Nodes (instancers in their geometry
    expanded) and top-level legacy Instancer plugins that no Node references. Instances of
    one geometry share its decoded arrays downstream (mesh_of is cached by geometry name);
    only the world-space triangles are concatenated per instance."""
    out: list[Placement] = []
    eye = np.eye(4)
    used: set[str] = set()
    for node in scene.of_type("Node"):
        v = w.view(node)
        g = v.follow("geometry")
        if g is not None:
            used.add(g.name)
        if not v.flag("visible", 1):
            continue
        place_node(scene, node, eye, w, out)
    for inst in scene.of_type("Instancer"):
        if inst.name not in used:
            expand_instancer(scene, inst, eye, w, out)
    return out
