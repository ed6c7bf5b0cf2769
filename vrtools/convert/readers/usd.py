"""USD reader (.usd, .usda, .usdc, .usdz through usd-core's Usd.Stage.Open): every visible,
active UsdGeom.Mesh of the stage as MeshData in world space, one per prim, at one time or at
every authored time sample (for multi-frame .vrmesh).

What is read and how:

- topology: faceVertexCounts/Indices; holeIndices become ``face_hidden``; faces with fewer than 3
  corners are dropped with a note;
- texture coordinates: ``primvars:st`` and every other texCoord2f/texCoord3f primvar (channels
  named after the primvar, "st" first), any interpolation (faceVarying, vertex/varying, uniform,
  constant), indexed or not. USD's st origin is the image's bottom-left, as in V-Ray: no V flip;
- normals: ``primvars:normals`` if authored, else the ``normals`` attribute, with their
  interpolation; ``primvars:displayColor`` becomes a "displayColor" channel of kind "color";
- materials: the mesh's bound material (full purpose first) and the GeomSubsets of family
  materialBind; material names are the material prims' names (made unique across the stage);
- orientation="leftHanded" reverses each polygon (and every per-corner array with it) so the
  result is right-handed; the world transform is baked into points, normals and velocities
  (a mirroring transform reverses the winding too);
- velocities are converted from units per second to units per frame (timeCodesPerSecond);
- meters_per_unit and up_axis come from the stage (USD's fallbacks, 0.01 and Y, when unauthored).

Meshes under a PointInstancer (prototypes) and meshes whose purpose is not rendered (guide, proxy)
are skipped with a note.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from ...vray.mesh import MapChannel, MeshError
from ..codes import HIDDEN_SKIPPED, SKIPPED_DATA, SKIPPED_GEOMETRY, Notes
from ..mesh import MeshData
from ..merge import bake_transform, reverse_winding
from ..repair import repair_mesh
from .topology import CornerTopology, check_range

log = logging.getLogger(__name__)

RENDER_PURPOSES = ("default", "render")


def read_usd(path: str | Path, *, time: float | None = None, notes: Notes | None = None,
             purposes: Iterable[str] = RENDER_PURPOSES) -> list[MeshData]:
    """The stage's meshes at ``time`` (a time code; None = each attribute's earliest sample, or its
    default value when it has none), world transforms baked in."""
    pxr = _import_pxr(path)
    stage = _open(pxr, path)
    tc = pxr.Usd.TimeCode.EarliestTime() if time is None else pxr.Usd.TimeCode(float(time))
    ctx = _Context(pxr, stage, str(path), Notes(notes, path=str(path), log=log, once=True), tuple(purposes))
    meshes = ctx.read(tc)
    if not meshes:
        raise MeshError("the stage has no visible meshes", str(path))
    return meshes


def read_usd_frames(path: str | Path, *, notes: Notes | None = None,
                    purposes: Iterable[str] = RENDER_PURPOSES) -> list[tuple[float, list[MeshData]]]:
    """(time code, meshes) for every authored time sample of the meshes' points (and of the
    transforms above them), in time order; one entry at the stage's start time when nothing is
    animated. Each frame is read on its own, so topology may change between frames."""
    pxr = _import_pxr(path)
    stage = _open(pxr, path)
    ctx = _Context(pxr, stage, str(path), Notes(notes, path=str(path), log=log, once=True), tuple(purposes))
    times: set[float] = set()
    for prim in ctx.mesh_prims():
        times.update(pxr.UsdGeom.Mesh(prim).GetPointsAttr().GetTimeSamples())
        p = prim
        while p and not p.IsPseudoRoot():
            if p.IsA(pxr.UsdGeom.Xformable):
                times.update(pxr.UsdGeom.Xformable(p).GetTimeSamples())
            p = p.GetParent()
    if not times:
        meshes = ctx.read(pxr.Usd.TimeCode.EarliestTime())
        if not meshes:
            raise MeshError("the stage has no visible meshes", str(path))
        return [(float(stage.GetStartTimeCode()), meshes)]
    frames = [(t, ctx.read(pxr.Usd.TimeCode(t))) for t in sorted(times)]
    if not any(m for _, m in frames):
        raise MeshError("the stage has no visible meshes", str(path))
    return frames


@dataclass
class _Pxr:
    Usd: Any
    UsdGeom: Any
    UsdShade: Any


def _import_pxr(path: str | Path) -> _Pxr:
    try:
        from pxr import Usd, UsdGeom, UsdShade
    except ImportError:
        raise MeshError("reading USD needs usd-core (the pxr module): "
                        "pip install 'vrtools[convert]'", str(path)) from None
    return _Pxr(Usd, UsdGeom, UsdShade)


def _open(pxr: _Pxr, path: str | Path) -> Any:
    if not Path(path).is_file():
        raise MeshError("no such file", str(path))
    try:
        stage = pxr.Usd.Stage.Open(str(path))
    except Exception as exc:  # pxr raises Tf.ErrorException with the parser's message
        first = str(exc).strip().splitlines()
        raise MeshError(f"USD cannot open the file: {first[-1] if first else type(exc).__name__}",
                        str(path)) from None
    if stage is None:
        raise MeshError("USD cannot open the file", str(path))
    return stage


@dataclass
class _Context:
    """One opened stage: unit settings, its notes (each once per stage, not once per frame) and a
    stage-wide material naming table."""

    pxr: _Pxr
    stage: Any
    where: str
    notes: Notes
    purposes: tuple[str, ...]
    material_names: dict[str, str] = field(default_factory=dict)   # material prim path -> name
    _taken: set[str] = field(default_factory=set)

    def mesh_prims(self) -> list[Any]:
        """Active, defined, non-abstract Mesh prims (instance proxies included), minus point
        instancer prototypes."""
        Usd, UsdGeom = self.pxr.Usd, self.pxr.UsdGeom
        out = []
        it = iter(Usd.PrimRange.Stage(self.stage, Usd.TraverseInstanceProxies(Usd.PrimDefaultPredicate)))
        for prim in it:
            if prim.IsA(UsdGeom.PointInstancer):
                self.notes.add(SKIPPED_GEOMETRY,
                               f"{prim.GetPath()}: point instancer not expanded; its prototypes are skipped")
                it.PruneChildren()
                continue
            if prim.IsA(UsdGeom.Mesh):
                out.append(prim)
        return out

    def material_name(self, material: Any) -> str:
        path = str(material.GetPath())
        name = self.material_names.get(path)
        if name is None:
            name = material.GetPrim().GetName()
            if name in self._taken:
                name = path.strip("/").replace("/", "_")
            while name in self._taken:
                name += "_"
            self._taken.add(name)
            self.material_names[path] = name
        return name

    def read(self, tc: Any) -> list[MeshData]:
        UsdGeom = self.pxr.UsdGeom
        mpu = float(UsdGeom.GetStageMetersPerUnit(self.stage))
        up = str(UsdGeom.GetStageUpAxis(self.stage))
        fps = float(self.stage.GetTimeCodesPerSecond() or 24.0)
        xforms = UsdGeom.XformCache(tc)
        out = []
        for prim in self.mesh_prims():
            img = UsdGeom.Imageable(prim)
            if img.ComputeVisibility(tc) == UsdGeom.Tokens.invisible:
                continue
            purpose = str(img.ComputePurpose())
            if purpose not in self.purposes:
                self.notes.add(HIDDEN_SKIPPED, f"{prim.GetPath()}: purpose '{purpose}' skipped")
                continue
            md = self.mesh(prim, tc, fps)
            if md is None:
                continue
            md.transform = np.array(xforms.GetLocalToWorldTransform(prim), dtype=np.float64).T
            with np.errstate(invalid="ignore", over="ignore"):
                md = bake_transform(md)
            md.meters_per_unit, md.up_axis = mpu, up
            repair_mesh(md, self.notes, f"{prim.GetPath()}: ")
            md.validate()
            out.append(md)
        return out

    def mesh(self, prim: Any, tc: Any, fps: float) -> MeshData | None:
        """One Mesh prim in its local space (transform not applied yet), right-handed."""
        UsdGeom = self.pxr.UsdGeom
        mesh = UsdGeom.Mesh(prim)
        path = str(prim.GetPath())
        points = _array(mesh.GetPointsAttr().Get(tc), np.float32)
        counts = _array(mesh.GetFaceVertexCountsAttr().Get(tc), np.int64)
        indices = _array(mesh.GetFaceVertexIndicesAttr().Get(tc), np.int64)
        if points is None or points.size == 0 or counts is None or counts.size == 0:
            self.notes.add(SKIPPED_GEOMETRY, f"{path}: no points or no faces, skipped")
            return None
        points = points.reshape(-1, 3)
        if indices is None:
            indices = np.zeros(0, np.int64)
        n_points, n_faces, n_corners = points.shape[0], counts.shape[0], indices.shape[0]
        if int(counts.min()) < 0 or int(counts.sum()) != n_corners:
            raise MeshError(f"{path}: faceVertexCounts add up to {int(counts.sum())} corners, but "
                            f"faceVertexIndices has {n_corners}", self.where)
        check_range(indices, n_points, f"{path}: faceVertexIndices", "points", self.where)
        face_of = np.repeat(np.arange(n_faces, dtype=np.int64), counts)
        topo = CornerTopology(indices, face_of, n_points, n_faces)

        # Texture coordinates: st first, then the other texCoord primvars by name.
        channels = []
        pv_api = UsdGeom.PrimvarsAPI(prim)
        uv_primvars = []
        for pv in pv_api.GetPrimvarsWithValues():
            name = str(pv.GetPrimvarName())
            if name in ("normals", "displayColor", "displayOpacity"):
                continue
            if pv.GetTypeName().role == "TextureCoordinate" or name == "st":
                uv_primvars.append((name != "st", name, pv))
        for _, name, pv in sorted(uv_primvars, key=lambda item: item[:2]):
            got = self.primvar(pv, tc, topo, f"{path}: primvar {name}")
            if got is None:
                continue
            values, corner_idx = got
            if values.ndim != 2 or values.shape[1] not in (2, 3):
                self.notes.add(SKIPPED_DATA,
                               f"{path}: primvar {name} has {values.shape[1:]} components per value, skipped")
                continue
            uvw = np.zeros((values.shape[0], 3), dtype=np.float32)
            uvw[:, :values.shape[1]] = values
            channels.append(MapChannel(name, uvw, corner_idx, "uv"))

        normals = normal_corners = None
        npv = pv_api.GetPrimvar("normals")
        if npv and npv.HasValue():
            got = self.primvar(npv, tc, topo, f"{path}: primvars:normals")
        elif mesh.GetNormalsAttr().HasValue():
            vals = _array(mesh.GetNormalsAttr().Get(tc), np.float32)
            nc = None if vals is None else self.fitted(
                lambda: _primvar_corners(topo, vals.reshape(-1, 3).shape[0], str(mesh.GetNormalsInterpolation()),
                                         None, f"{path}: normals", self.where))
            got = None if vals is None or nc is None else (vals.reshape(-1, 3), nc)
        else:
            got = None
        if got is not None:
            normals, normal_corners = got[0].reshape(-1, 3), got[1]

        cpv = mesh.GetDisplayColorPrimvar()
        if cpv and cpv.HasValue():
            got = self.primvar(cpv, tc, topo, f"{path}: primvars:displayColor")
            if got is not None:
                channels.append(MapChannel("displayColor", got[0].reshape(-1, 3), got[1], "color"))

        velocities = None
        vattr = mesh.GetVelocitiesAttr()
        if vattr.HasValue():
            vel = _array(vattr.Get(tc), np.float32)
            if vel is not None and vel.size:
                vel = vel.reshape(-1, 3)
                if vel.shape[0] != n_points:
                    self.notes.add(SKIPPED_DATA,
                                   f"{path}: {vel.shape[0]} velocities for {n_points} points, ignored")
                else:
                    velocities = (vel / np.float32(fps)).astype(np.float32)

        material_ids, material_names = self.materials(prim, tc, n_faces, path)

        face_hidden = None
        holes = _array(mesh.GetHoleIndicesAttr().Get(tc), np.int64)
        if holes is not None and holes.size:
            check_range(holes, n_faces, f"{path}: holeIndices", "faces", self.where)
            face_hidden = np.zeros(n_faces, dtype=bool)
            face_hidden[holes] = True

        # Drop faces USD renders as nothing (fewer than 3 corners).
        keep_face = counts >= 3
        if not keep_face.all():
            self.notes.repair(f"{path}: {int((~keep_face).sum())} face(s) with fewer than 3 corners", "dropped")
            if not keep_face.any():
                return None
            keep = keep_face[face_of]
            indices = indices[keep]
            counts = counts[keep_face]
            if normal_corners is not None:
                normal_corners = normal_corners[keep]
            channels = [MapChannel(c.name, c.values, c.corners[keep], c.kind) for c in channels]
            material_ids = None if material_ids is None else material_ids[keep_face]
            face_hidden = None if face_hidden is None else face_hidden[keep_face]

        md = MeshData(
            positions=points, face_sizes=counts.astype(np.int32), corners=indices.astype(np.int32),
            normals=normals, normal_corners=None if normal_corners is None else normal_corners.astype(np.int32),
            channels=channels, material_ids=material_ids, material_names=material_names,
            velocities=velocities, face_hidden=face_hidden, name=path, source=self.where,
        )
        if md.face_count and str(mesh.GetOrientationAttr().Get(tc)) == "leftHanded":
            md = reverse_winding(md)
        return md

    def primvar(self, pv: Any, tc: Any, topo: CornerTopology, who: str) -> tuple[np.ndarray, np.ndarray] | None:
        """A primvar's values (float32) and one index into them per corner."""
        raw = pv.Get(tc)
        if raw is None:
            return None
        values = _array(raw, np.float32)
        if values is None or values.size == 0:
            return None
        if values.ndim == 1:
            values = values[:, None]
        if pv.GetElementSize() != 1:
            self.notes.add(SKIPPED_DATA,
                           f"{who}: elementSize {pv.GetElementSize()} not supported, skipped")
            return None
        idx = _array(pv.GetIndices(tc), np.int64) if pv.IsIndexed() else None
        corners = self.fitted(lambda: _primvar_corners(topo, values.shape[0], str(pv.GetInterpolation()), idx, who,
                                                       self.where))
        return None if corners is None else (values, corners)

    def fitted(self, corners: Any) -> np.ndarray | None:
        """``corners()``, or None with a repair note when the primvar's values or indices do not
        fit the topology (the primvar is dropped)."""
        try:
            return corners()
        except MeshError as err:
            if "unknown interpolation" in err.message:
                raise
            self.notes.repair(err.message, "the primvar is dropped")
            return None

    def materials(self, prim: Any, tc: Any, n_faces: int, path: str) -> tuple[np.ndarray | None, list[str]]:
        """Per-face material ids from the mesh binding and its materialBind GeomSubsets."""
        UsdGeom, UsdShade = self.pxr.UsdGeom, self.pxr.UsdShade
        names: list[str] = []
        lookup: dict[str, int] = {}

        def mid(name: str) -> int:
            if name not in lookup:
                lookup[name] = len(names)
                names.append(name)
            return lookup[name]

        ids = np.full(n_faces, -1, dtype=np.int32)
        mat = UsdShade.MaterialBindingAPI(prim).ComputeBoundMaterial(UsdShade.Tokens.full)[0]
        if mat:
            ids[:] = mid(self.material_name(mat))
        subsets = UsdGeom.Subset.GetGeomSubsets(UsdGeom.Imageable(prim), UsdGeom.Tokens.face,
                                                UsdShade.Tokens.materialBind)
        for sub in subsets:
            smat = UsdShade.MaterialBindingAPI(sub.GetPrim()).ComputeBoundMaterial(UsdShade.Tokens.full)[0]
            if not smat:
                continue
            faces = _array(sub.GetIndicesAttr().Get(tc), np.int64)
            if faces is None or faces.size == 0:
                continue
            check_range(faces, n_faces, f"{sub.GetPath()}: indices", "faces", self.where)
            ids[faces] = mid(self.material_name(smat))
        if not names:
            return None, []
        if (ids < 0).any():
            ids[ids < 0] = mid("default")
        return ids, names


def _array(value: Any, dtype: Any) -> np.ndarray | None:
    if value is None:
        return None
    return np.asarray(value, dtype=dtype)


def _primvar_corners(topo: CornerTopology, n_values: int, interpolation: str, indices: np.ndarray | None,
                     who: str, where: str) -> np.ndarray:
    """Per-corner index into a primvar's values for its USD interpolation (faceVarying, vertex,
    varying, uniform, constant), through its own indices when it is indexed."""
    scope = "facevarying" if interpolation == "faceVarying" else interpolation   # USD tokens are case-sensitive
    return topo.corner_map(scope, n_values, indices, who, where, label=interpolation,
                           noun="primvar", unknown=f"unknown interpolation '{interpolation}'")
