"""Alembic reader (.abc, Ogawa container only), in NumPy, written from the public layout of the
Ogawa container and of Alembic's AbcCoreOgawa and AbcGeom layers (no Alembic library needed).

The Ogawa container and Alembic's archive layer (objects, properties, samples, time samplings)
are read by :mod:`.abc_archive`; this module reads the geometry schemas on top:
- AbcGeom: PolyMesh and SubD objects (".geom": P, .faceIndices, .faceCounts, uv, N, .velocities,
  .arbGeomParams), Xform objects (".xform": .ops, .vals, .inherits) and FaceSet children of
  meshes (".faceset/.faces").

What is read and how (and what is approximated):

- every PolyMesh, and every SubD as its control cage (no subdivision; creases and corners
  are ignored, with a note; its .holes faces are hidden). Faces with fewer than 3 corners are
  dropped with a note;
- winding: Alembic polygons are clockwise seen from their front (left-handed: OpenUSD's usdAbc
  plugin says "Alembic is always left-handed" and reverses right-handed USD meshes on export,
  as Maya's AbcExport reverses Maya's counter-clockwise faces). Every polygon is reversed here,
  with its per-corner UVs and normals, so fronts follow V-Ray's counter-clockwise rule;
- "uv" and "N" with their scope (facevarying, vertex/varying, uniform, constant), indexed
  (".vals" + ".indices") or not; further UV sets from .arbGeomParams (2-component float
  parameters not marked notUV with a varying/vertex/facevarying scope: Alembic's own isUV
  rule); other arbitrary parameters are ignored with a note. UVs are not flipped (Alembic's
  origin is the bottom-left, as V-Ray's);
- .velocities are units per second in Alembic; they become units per frame with the frame time
  of P's uniform or cyclic time sampling (24 fps assumed, with a note, when it has none);
- transforms: each Xform's ops (scale, translate, axis-angle rotate, rotateX/Y/Z, 4x4 matrix)
  compose as Alembic's XformSample::getMatrix does (the first op is the outermost);
  .inherits = false restarts from the identity. World transforms are baked into the points
  (normals, velocities; mirroring reverses the winding) unless ``per_object`` asks for local
  points with the world matrix in ``MeshData.transform``;
- face sets become material ids named after the face-set objects; faces in no set get
  "default"; a face in several sets keeps the last one (with a note);
- time: a property is read at its latest sample at or before the time asked (Alembic's floor
  index); :func:`read_abc_frames` makes one frame per distinct sample time of the meshes'
  points, topology and face sets and of their ancestors' transforms;
- objects whose "visible" property is 0 (hidden) are skipped. Curves, points, NURBS, cameras,
  lights, materials and instances are not read (noted). HDF5-based Alembic is refused.

Bad input (truncated file, wrong magic, offsets or indices out of range, inconsistent sizes)
raises :class:`MeshError` ``path: message``; nothing is returned half-read.
"""

from __future__ import annotations

import logging
import struct
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ...vray.mesh import MapChannel, MeshError
from ..codes import ASSUMED, HIDDEN_SKIPPED, SIMPLIFIED, SKIPPED_DATA, SKIPPED_GEOMETRY, Notes
from ..merge import bake_transform, corner_faces, reverse_winding
from ..mesh import MeshData, malformed_as_mesh_error
from ..repair import repair_mesh
from .abc_archive import FLOAT_PODS, INT_PODS, AbcObject, Archive, PropertyHeader
from .topology import CornerTopology, check_range

log = logging.getLogger(__name__)

DEFAULT_FPS = 24.0
MAX_DEPTH = 512                      # object nesting limit
MAX_OBJECTS = 1_000_000              # objects visited, against groups shared in loops
# xform op type (high nibble of the op byte) -> number of channels
_OP_CHANNELS = {0: 3, 1: 3, 2: 4, 3: 16, 4: 1, 5: 1, 6: 1}
_SCOPES = {"": "constant", "con": "constant", "uni": "uniform", "var": "varying",
           "vtx": "vertex", "fvr": "facevarying"}


def _axis_angle(axis: np.ndarray, degrees: float) -> np.ndarray:
    """Right-handed rotation about ``axis`` (column-vector 3x3)."""
    length = float(np.linalg.norm(axis))
    if length == 0.0:
        return np.eye(3)
    x, y, z = axis / length
    a = np.radians(degrees)
    c, s, t = np.cos(a), np.sin(a), 1.0 - np.cos(a)
    return np.array([[t * x * x + c, t * x * y - s * z, t * x * z + s * y],
                     [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
                     [t * x * z - s * y, t * y * z + s * x, t * z * z + c]])


def ops_matrix(ops: np.ndarray, vals: np.ndarray, who: str = "xform", where: str | None = None) -> np.ndarray:
    """The 4x4 column-vector matrix of an Alembic op stack: M = M_0 @ M_1 @ ... (op 0 outermost,
    as XformSample::getMatrix's ``ret = m * ret`` in Imath's row-vector convention)."""
    total = np.eye(4)
    pos = 0
    for code in ops.astype(np.int64).tolist():
        kind = code >> 4
        n = _OP_CHANNELS.get(kind)
        if n is None:
            raise MeshError(f"{who}: unknown xform op type {kind}", where)
        if pos + n > vals.shape[0]:
            raise MeshError(f"{who}: the ops need more than the {vals.shape[0]} channel values stored", where)
        v = vals[pos:pos + n].astype(np.float64)
        pos += n
        m = np.eye(4)
        if kind == 0:
            m[0, 0], m[1, 1], m[2, 2] = v
        elif kind == 1:
            m[:3, 3] = v
        elif kind == 2:
            m[:3, :3] = _axis_angle(v[:3], v[3])
        elif kind == 3:
            m = v.reshape(4, 4).T           # Imath row-major, row vectors -> column vectors
        else:
            m[:3, :3] = _axis_angle(np.eye(3)[kind - 4], v[0])
        with np.errstate(over="ignore", invalid="ignore"):     # non-finite results refused below
            total = total @ m
    if pos != vals.shape[0]:
        raise MeshError(f"{who}: {vals.shape[0]} channel values for ops that use {pos}", where)
    if not np.isfinite(total).all():
        raise MeshError(f"{who}: the transform has a NaN or infinite entry", where)
    return total


@dataclass
class _Xform:
    obj: AbcObject
    ops: np.ndarray
    vals: PropertyHeader | None
    inherits: PropertyHeader | None


# ---------------------------------------------------------------------------------------------
# Meshes
# ---------------------------------------------------------------------------------------------

@dataclass
class _MeshNode:
    obj: AbcObject
    kind: str                                   # "polymesh" or "subd"
    geom: dict[str, PropertyHeader]
    xforms: list[_Xform]                        # root to leaf
    face_sets: list[tuple[AbcObject, PropertyHeader]] = field(default_factory=list)


class _Scene:
    """The archive's meshes with their transforms and face sets, read at any time."""

    def __init__(self, path: str | Path, notes: Notes | None, fps: float | None = None) -> None:
        self.archive = Archive(path)
        self.where = self.archive.where
        self.notes = Notes(notes, path=self.where, log=log, once=True)   # once per archive, not per frame
        self.fps = fps              # frame rate for velocities when the file has none
        self.meshes: list[_MeshNode] = []
        self._visited = 0
        self._walk(self.archive.top, [], frozenset())

    # hierarchy -------------------------------------------------------------------------------

    def _walk(self, obj: AbcObject, xforms: list[_Xform], ancestors: frozenset[int]) -> None:
        ancestors = ancestors | {obj.offset}
        if len(ancestors) > MAX_DEPTH:
            raise MeshError(f"object {obj.path}: hierarchy deeper than {MAX_DEPTH} levels", self.where)
        for child in self.archive.children(obj):
            if child.offset in ancestors:
                raise MeshError(f"object {child.path}: its group is one of its ancestors' (a loop)", self.where)
            self._visited += 1
            if self._visited > MAX_OBJECTS:
                raise MeshError(f"more than {MAX_OBJECTS} objects (shared groups in a loop?)", self.where)
            props = self.archive.properties(child)
            if ".instanceSource" in props:
                self.notes.add(SKIPPED_GEOMETRY, f"{child.path}: instance not expanded, skipped")
                continue
            if self._hidden(child, props):
                self.notes.add(HIDDEN_SKIPPED, f"{child.path}: hidden (visible = 0), skipped")
                continue
            schema = child.schema
            below = xforms
            if schema.startswith("AbcGeom_Xform"):
                below = xforms + [self._xform(child, props)]
            elif schema.startswith("AbcGeom_PolyMesh") or schema.startswith("AbcGeom_SubD"):
                self._add_mesh(child, props, xforms, "subd" if "SubD" in schema else "polymesh")
            elif schema.startswith("AbcGeom_FaceSet"):
                pass                                      # read with its mesh
            elif schema:
                kind = schema.replace("AbcGeom_", "").rsplit("_v", 1)[0]
                self.notes.add(SKIPPED_GEOMETRY, f"{child.path}: {kind} objects are not read")
            self._walk(child, below, ancestors)

    def _hidden(self, obj: AbcObject, props: dict[str, PropertyHeader]) -> bool:
        vis = props.get("visible")
        if vis is None or vis.kind != "scalar" or vis.pod not in INT_PODS + (0,) or vis.num_samples == 0:
            return False
        value = self.archive.read(vis, 0, f"{obj.path}: visible")
        return value.size > 0 and int(value.astype(np.int64)[0]) == 0

    def _xform(self, obj: AbcObject, props: dict[str, PropertyHeader]) -> _Xform:
        who = f"{obj.path}: .xform"
        xf = props.get(".xform")
        if xf is None or xf.kind != "compound":
            raise MeshError(f"{who}: the Xform has no .xform compound", self.where)
        c = self.archive.compound(xf, obj.path)
        ops = np.zeros(0, dtype=np.uint8)
        oh = c.get(".ops")
        if oh is not None and oh.num_samples and oh.extent:
            ops = self.archive.read(oh, 0, f"{who}/.ops").reshape(-1).astype(np.uint8)
        vals = c.get(".vals")
        if vals is not None and (vals.kind == "compound" or vals.pod not in FLOAT_PODS):
            raise MeshError(f"{who}/.vals: expected float channel values", self.where)
        inherits = c.get(".inherits")
        if inherits is not None and (inherits.kind != "scalar" or inherits.num_samples == 0):
            inherits = None
        if ops.size and (vals is None or vals.num_samples == 0):
            raise MeshError(f"{who}: {ops.size} ops but no .vals samples", self.where)
        return _Xform(obj, ops, vals, inherits)

    def _add_mesh(self, obj: AbcObject, props: dict[str, PropertyHeader], xforms: list[_Xform], kind: str) -> None:
        gh = props.get(".geom")
        if gh is None or gh.kind != "compound":
            raise MeshError(f"{obj.path}: the mesh has no .geom compound", self.where)
        geom = self.archive.compound(gh, obj.path)
        for name in ("P", ".faceIndices", ".faceCounts"):
            h = geom.get(name)
            if h is None or h.kind != "array":
                raise MeshError(f"{obj.path}: the mesh has no {name} array", self.where)
        node = _MeshNode(obj, kind, geom, list(xforms))
        for child in self.archive.children(obj):
            if not child.schema.startswith("AbcGeom_FaceSet"):
                continue
            fs = self.archive.properties(child).get(".faceset")
            faces = None if fs is None or fs.kind != "compound" else self.archive.compound(fs, child.path).get(".faces")
            if faces is None or faces.kind != "array" or faces.pod not in INT_PODS:
                raise MeshError(f"{child.path}: the face set has no .faces integer array", self.where)
            node.face_sets.append((child, faces))
        if kind == "subd":
            self.notes.add(SIMPLIFIED, f"{obj.path}: subdivision surface read as its control cage (not "
                           f"subdivided; creases and corners ignored, holes hidden)")
        self.meshes.append(node)

    # time ------------------------------------------------------------------------------------

    def animated_times(self) -> list[float]:
        """Every distinct sample time of the meshes' points, topology and face sets and of their
        ancestors' transform values (properties with more than one sample)."""
        times: list[np.ndarray] = []
        seen: set[int] = set()

        def add(h: PropertyHeader | None, who: str) -> None:
            if h is not None and h.num_samples > 1 and h.offset not in seen:
                seen.add(h.offset)
                times.append(self.archive.sample_times(h, who))

        for m in self.meshes:
            for name in ("P", ".faceIndices", ".faceCounts"):
                add(m.geom.get(name), f"{m.obj.path}: {name}")
            for fs, faces in m.face_sets:
                add(faces, f"{fs.path}: .faces")
            for x in m.xforms:
                add(x.vals, f"{x.obj.path}: .vals")
                add(x.inherits, f"{x.obj.path}: .inherits")
        if not times:
            return []
        all_times = np.unique(np.concatenate(times))
        # merge times closer than a microsecond (float noise between samplings)
        keep = np.ones(all_times.shape[0], dtype=bool)
        keep[1:] = np.diff(all_times) > 1e-6
        return [float(t) for t in all_times[keep]]

    def start_time(self) -> float:
        """The time of the first mesh's first point sample."""
        if not self.meshes:
            return 0.0
        p = self.meshes[0].geom["P"]
        return float(self.archive.sample_times(p, f"{self.meshes[0].obj.path}: P")[0]) if p.num_samples else 0.0

    def world(self, xforms: list[_Xform], time: float | None) -> np.ndarray:
        m = np.eye(4)
        for x in xforms:
            who = f"{x.obj.path}: .xform"
            local = np.eye(4)
            if x.ops.size:
                assert x.vals is not None
                vals = self.archive.read(x.vals, self.archive.index_at(x.vals, time, who), f"{who}/.vals").reshape(-1)
                local = ops_matrix(x.ops, vals, who, self.where)
            inherits = True
            if x.inherits is not None:
                v = self.archive.read(x.inherits, self.archive.index_at(x.inherits, time, who), f"{who}/.inherits")
                inherits = bool(v.size == 0 or v[0])
            with np.errstate(over="ignore", invalid="ignore"):
                m = m @ local if inherits else local
        if not np.isfinite(m).all():
            raise MeshError(f"{xforms[-1].obj.path}: the transform has a NaN or infinite entry", self.where)
        return m

    # one mesh at one time --------------------------------------------------------------------

    def _array(self, h: PropertyHeader, time: float | None, who: str) -> np.ndarray:
        return self.archive.read(h, self.archive.index_at(h, time, who), who)

    def mesh(self, node: _MeshNode, time: float | None) -> MeshData | None:
        """The mesh at ``time`` in its local space, counter-clockwise (transform not baked)."""
        path, geom, where = node.obj.path, node.geom, self.where
        pts = self._array(geom["P"], time, f"{path}: P")
        if pts.shape[1] != 3 or pts.dtype.kind != "f":
            raise MeshError(f"{path}: P must be float triples, got {pts.dtype}[{pts.shape[1]}]", where)
        counts = self._array(geom[".faceCounts"], time, f"{path}: .faceCounts").reshape(-1).astype(np.int64)
        corners = self._array(geom[".faceIndices"], time, f"{path}: .faceIndices").reshape(-1).astype(np.int64)
        if pts.shape[0] == 0 or counts.shape[0] == 0:
            self.notes.add(SKIPPED_GEOMETRY, f"{path}: no points or no faces at this time, skipped")
            return None
        if int(counts.min()) < 0 or int(counts.sum()) != corners.shape[0]:
            raise MeshError(f"{path}: .faceCounts add up to {int(counts.sum())} corners, but .faceIndices "
                            f"has {corners.shape[0]}", where)
        check_range(corners, pts.shape[0], f"{path}: .faceIndices", "points", where)
        n_faces = counts.shape[0]
        face_of = corner_faces(counts)
        topo = CornerTopology(corners, face_of, pts.shape[0], n_faces)

        channels: list[MapChannel] = []
        uv = geom.get("uv")
        if uv is not None:
            got = self._param(uv, time, topo, f"{path}: uv")
            if got is not None:
                channels.append(_uv_channel("uv", *got, f"{path}: uv", where))
        arb = geom.get(".arbGeomParams")
        if arb is not None and arb.kind == "compound":
            for name, h in self.archive.compound(arb, path).items():
                who = f"{path}: .arbGeomParams/{name}"
                if _is_uv(self.archive, h, path):
                    got = self._param(h, time, topo, who)
                    if got is not None:
                        channels.append(_uv_channel(name, *got, who, where))
                else:
                    self.notes.add(SKIPPED_DATA, f"{who}: arbitrary geometry parameter ignored")

        normals = normal_corners = None
        nh = geom.get("N")
        if nh is not None:
            got = self._param(nh, time, topo, f"{path}: N")
            if got is not None:
                values, normal_corners = got
                if values.shape[1] != 3:
                    raise MeshError(f"{path}: N must have 3 components, got {values.shape[1]}", where)
                normals = values.astype(np.float32)

        velocities = None
        vh = geom.get(".velocities")
        if vh is not None and vh.kind == "array" and vh.num_samples:
            vel = self._array(vh, time, f"{path}: .velocities")
            if vel.shape[0] != pts.shape[0] or vel.shape[1] != 3:
                self.notes.add(SKIPPED_DATA,
                               f"{path}: {vel.shape[0]} velocities for {pts.shape[0]} points, ignored")
            else:
                frame = self.archive.sampling(geom["P"], f"{path}: P").frame_time() \
                    if geom["P"].time_sampling != 0 else None
                if frame is None and self.fps:
                    frame = 1.0 / self.fps
                elif frame is None:
                    frame = 1.0 / DEFAULT_FPS
                    self.notes.add(ASSUMED, f"{path}: no frame rate in the file for .velocities: "
                                   f"{DEFAULT_FPS:g} fps assumed (set --fps)")
                velocities = (vel.astype(np.float64) * frame).astype(np.float32)

        material_ids, material_names = self._face_sets(node, time, n_faces)

        face_hidden = None
        hh = geom.get(".holes") if node.kind == "subd" else None
        if hh is not None and hh.kind == "array" and hh.pod in INT_PODS and hh.num_samples:
            holes = self._array(hh, time, f"{path}: .holes").reshape(-1).astype(np.int64)
            if holes.size:
                check_range(holes, n_faces, f"{path}: .holes", "faces", where)
                face_hidden = np.zeros(n_faces, dtype=bool)
                face_hidden[holes] = True

        keep_face = counts >= 3
        if not keep_face.all():
            self.notes.repair(f"{path}: {int((~keep_face).sum())} face(s) with fewer than 3 corners", "dropped")
            if not keep_face.any():
                return None
            keep = keep_face[face_of]
            corners, counts = corners[keep], counts[keep_face]
            normal_corners = None if normal_corners is None else normal_corners[keep]
            channels = [replace(c, corners=c.corners[keep]) for c in channels]
            material_ids = None if material_ids is None else material_ids[keep_face]
            face_hidden = None if face_hidden is None else face_hidden[keep_face]

        md = MeshData(positions=pts.astype(np.float32), face_sizes=counts.astype(np.int32),
                      corners=corners.astype(np.int32), normals=normals, normal_corners=normal_corners,
                      channels=channels, material_ids=material_ids, material_names=material_names,
                      velocities=velocities, face_hidden=face_hidden, name=path, source=where)
        return reverse_winding(md)           # Alembic is clockwise; V-Ray counter-clockwise

    def _param(self, h: PropertyHeader, time: float | None, topo: CornerTopology,
               who: str) -> tuple[np.ndarray, np.ndarray] | None:
        """A geometry parameter's float values and one index into them per corner; one whose
        indices or value count do not fit the topology is dropped (a repair note)."""
        try:
            return self._param_checked(h, time, topo, who)
        except MeshError as err:
            if not any(w in err.message for w in (" indices for ", " values for ", "but there are")):
                raise
            self.notes.repair(err.message, "the parameter is dropped")
            return None

    def _param_checked(self, h: PropertyHeader, time: float | None, topo: CornerTopology,
                       who: str) -> tuple[np.ndarray, np.ndarray] | None:
        if h.kind == "compound":                      # indexed: .vals + .indices
            c = self.archive.compound(h, who)
            vh, ih = c.get(".vals"), c.get(".indices")
            if vh is None or vh.kind != "array":
                raise MeshError(f"{who}: indexed parameter without .vals", self.where)
            values = self._array(vh, time, f"{who}/.vals")
            indices = None
            if ih is not None:
                if ih.kind != "array" or ih.pod not in INT_PODS:
                    raise MeshError(f"{who}/.indices: expected integer indices", self.where)
                indices = self._array(ih, time, f"{who}/.indices").reshape(-1).astype(np.int64)
        else:
            values = self._array(h, time, who)
            indices = None
        if values.dtype.kind != "f":
            raise MeshError(f"{who}: expected float values, got {values.dtype}", self.where)
        if values.shape[0] == 0:
            self.notes.add(SKIPPED_DATA, f"{who}: no values, ignored")
            return None
        raw_scope = h.meta.get("geoScope", "")           # on the array, or on the indexed compound
        scope = _SCOPES.get(raw_scope)
        if scope is None:
            raise MeshError(f"{who}: unknown geoScope '{raw_scope}'", self.where)
        corners = topo.corner_map(scope, values.shape[0], indices, who, self.where, noun="parameter",
                                  index_name=".indices", unknown="unknown geometry scope")
        return values.astype(np.float32), corners

    def _face_sets(self, node: _MeshNode, time: float | None, n_faces: int) -> tuple[np.ndarray | None, list[str]]:
        if not node.face_sets:
            return None, []
        ids = np.full(n_faces, -1, dtype=np.int32)
        names: list[str] = []
        claimed = np.zeros(n_faces, dtype=bool)
        overlap = False
        for fs, faces_h in node.face_sets:
            faces = self._array(faces_h, time, f"{fs.path}: .faces").reshape(-1).astype(np.int64)
            check_range(faces, n_faces, f"{fs.path}: .faces", "faces", self.where)
            overlap |= bool(claimed[faces].any())
            claimed[faces] = True
            ids[faces] = len(names)
            names.append(fs.name)
        if overlap:
            self.notes.add(SIMPLIFIED,
                           f"{node.obj.path}: face sets overlap; a face keeps the last set it is in")
        if (ids < 0).any():
            ids[ids < 0] = len(names)
            names.append("default")
        return ids, names


def _is_uv(archive: Archive, h: PropertyHeader, who: str) -> bool:
    """Alembic's isUV: a 2-component float parameter, not marked notUV, varying/vertex/facevarying."""
    if h.meta.get("notUV") == "1":
        return False
    if _SCOPES.get(h.meta.get("geoScope", "")) not in ("varying", "vertex", "facevarying"):
        return False
    vals = h
    if h.kind == "compound":
        vals = archive.compound(h, who).get(".vals")   # type: ignore[assignment]
        if vals is None:
            return False
    return vals.kind == "array" and vals.pod in FLOAT_PODS and vals.extent == 2


def _uv_channel(name: str, values: np.ndarray, corners: np.ndarray, who: str, where: str) -> MapChannel:
    if values.shape[1] not in (2, 3):
        raise MeshError(f"{who}: UVs must have 2 or 3 components, got {values.shape[1]}", where)
    uvw = np.zeros((values.shape[0], 3), dtype=np.float32)
    uvw[:, :values.shape[1]] = values
    return MapChannel(name, uvw, corners.astype(np.int32), "uv")


# ---------------------------------------------------------------------------------------------
# Public API
# ---------------------------------------------------------------------------------------------

# anything malformed that slipped past the explicit checks becomes a MeshError (a fuzzing run of
# 8000 corrupted archives met none, but a traceback must never reach the user)
_guard = malformed_as_mesh_error("malformed Alembic file", (struct.error, ValueError, IndexError, KeyError,
                                                            OverflowError, TypeError, BufferError))


def _meshes_at(scene: _Scene, time: float | None, per_object: bool) -> list[MeshData]:
    out: list[MeshData] = []
    for node in scene.meshes:
        md = scene.mesh(node, time)
        if md is None:
            continue
        md.transform = scene.world(node.xforms, time)
        if not per_object:
            with np.errstate(over="ignore", invalid="ignore"):
                md = bake_transform(md)
        repair_mesh(md, scene.notes)
        md.validate()
        out.append(md)
    return out


@_guard
def read_abc(path: str | Path, *, time: float | None = None, per_object: bool = False,
             notes: Notes | None = None) -> list[MeshData]:
    """The archive's meshes at ``time`` (seconds; None = every property's first sample), one
    MeshData per PolyMesh/SubD object named by its full path. World transforms are baked in,
    or kept in ``transform`` with local points when ``per_object``."""
    scene = _Scene(path, notes)
    meshes = _meshes_at(scene, time, per_object)
    if not meshes:
        raise MeshError("the archive has no polygon meshes", scene.where)
    return meshes


@_guard
def read_abc_frames(path: str | Path, *, per_object: bool = False, notes: Notes | None = None,
                    fps: float | None = None) -> list[tuple[float, list[MeshData]]]:
    """(time in seconds, meshes) for every distinct sample time of the animated points,
    topology, face sets and ancestor transforms, in time order; one entry (the first sample)
    when nothing is animated. Each frame is read on its own, so topology may change. ``fps``
    converts velocities (units per second) to units per frame when the file gives no frame time."""
    scene = _Scene(path, notes, fps)
    if not scene.meshes:
        raise MeshError("the archive has no polygon meshes", scene.where)
    times = scene.animated_times()
    if not times:
        return [(scene.start_time(), _meshes_at(scene, None, per_object))]
    frames = [(t, _meshes_at(scene, t, per_object)) for t in times]
    empty = [t for t, m in frames if not m]
    if empty:
        raise MeshError(f"no polygon mesh has faces at time {empty[0]:g} s", scene.where)
    return frames
