"""The one mesh structure every reader returns and every writer takes: plain NumPy arrays.

``MeshData`` keeps polygons before triangulation (face sizes + corner indices), per-corner
topologies for normals and for each map channel (as .vrmesh and OBJ do: nothing is welded at
seams), material ids with their names, smoothing groups, velocities, the object's transform,
units and up axis. The same after triangulation is :class:`vrtools.vray.mesh.TriMesh`, which is
what .vrmesh and GeomStaticMesh store (with ``MapChannel`` and ``MeshError``, it lives in the
semantics layer, which render shares). A ``MeshAsset`` is the frames of one object (one frame
unless animated).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Any, Callable, TypeVar

import numpy as np

from ..vray.mesh import MapChannel, MeshError, TriMesh


_F = TypeVar("_F", bound=Callable[..., Any])


def malformed_as_mesh_error(what: str, exceptions: tuple[type[Exception], ...]) -> Callable[[_F], _F]:
    """Decorator for a reader entry point ``fn(path, ...)``: any of ``exceptions`` escaping from it
    (a malformed file that slipped past the explicit checks) becomes ``MeshError(f"{what} (Type:
    message)", path)``, so that a traceback never reaches the user."""
    def decorate(fn: _F) -> _F:
        @functools.wraps(fn)
        def wrapper(path: Any, *args: Any, **kwargs: Any) -> Any:
            try:
                return fn(path, *args, **kwargs)
            except MeshError:
                raise
            except exceptions as exc:
                raise MeshError(f"{what} ({type(exc).__name__}: {exc})", str(path)) from None
        return wrapper  # type: ignore[return-value]
    return decorate


@dataclass
class MeshData:
    """A polygon mesh. Every per-corner array is parallel to ``corners``; per-face arrays to
    ``face_sizes``."""

    positions: np.ndarray                      # (n, 3) float32
    face_sizes: np.ndarray                     # (F,) int32, 3 or more
    corners: np.ndarray                        # (sum(face_sizes),) int32 into positions
    normals: np.ndarray | None = None          # (k, 3) float32
    normal_corners: np.ndarray | None = None   # per-corner int32 into normals
    channels: list[MapChannel] = field(default_factory=list)
    material_ids: np.ndarray | None = None     # (F,) int32
    material_names: list[str] = field(default_factory=list)   # material id -> name
    smoothing_groups: np.ndarray | None = None # (F,) int32, 0 = off
    velocities: np.ndarray | None = None       # (n, 3) float32, scene units per frame
    face_hidden: np.ndarray | None = None      # (F,) bool: USD holes, dropped at triangulation
    edge_visibility: np.ndarray | None = None  # (F,) int32 edge bits of triangle faces (from .vrscene/.vrmesh)
    transform: np.ndarray = field(default_factory=lambda: np.eye(4))   # object to world, float64
    meters_per_unit: float | None = None
    up_axis: str | None = None                 # "Y" or "Z" when the source says
    name: str = "mesh"
    source: str | None = None                  # file path, for messages

    @property
    def face_count(self) -> int:
        return int(self.face_sizes.shape[0])

    @property
    def face_starts(self) -> np.ndarray:
        """Offset of each face's first corner in ``corners``."""
        starts = np.zeros(self.face_count, dtype=np.int64)
        np.cumsum(self.face_sizes[:-1], out=starts[1:])
        return starts

    def validate(self) -> None:
        """Refuse inconsistent or unusable data with a clear message (never a silent truncation)."""
        where = self.source
        if self.positions.ndim != 2 or self.positions.shape[1] != 3:
            raise MeshError(f"positions must be (n, 3), got {self.positions.shape}", where)
        if self.face_count == 0:
            raise MeshError("the mesh has no faces", where)
        if int(self.face_sizes.sum()) != self.corners.shape[0]:
            raise MeshError(f"face sizes add up to {int(self.face_sizes.sum())} corners, "
                            f"but {self.corners.shape[0]} corner indices are given", where)
        if self.face_sizes.min() < 3:
            bad = int(np.argmax(self.face_sizes < 3))
            raise MeshError(f"face {bad} has {int(self.face_sizes[bad])} corners: expected at least 3", where)
        _check_index(self.corners, len(self.positions), "vertex", where)
        if not np.isfinite(self.positions).all():
            bad = int(np.argwhere(~np.isfinite(self.positions))[0][0])
            raise MeshError(f"vertex {bad} has a NaN or infinite coordinate", where)
        if (self.normals is None) != (self.normal_corners is None):
            raise MeshError("normals and their per-corner indices go together", where)
        if self.normal_corners is not None:
            _check_parallel(self.normal_corners, self.corners, "normal indices", where)
            _check_index(self.normal_corners, len(self.normals), "normal", where)  # type: ignore[arg-type]
        for ch in self.channels:
            _check_parallel(ch.corners, self.corners, f"map channel '{ch.name}' indices", where)
            _check_index(ch.corners, len(ch.values), f"'{ch.name}' coordinate", where)
        for arr, what in ((self.material_ids, "material ids"), (self.smoothing_groups, "smoothing groups"),
                          (self.face_hidden, "hidden flags")):
            if arr is not None and arr.shape[0] != self.face_count:
                raise MeshError(f"{what}: {arr.shape[0]} values for {self.face_count} faces", where)
        if self.velocities is not None and self.velocities.shape != self.positions.shape:
            raise MeshError(f"velocities: shape {self.velocities.shape} for {self.positions.shape} positions", where)


def _check_parallel(arr: np.ndarray, corners: np.ndarray, what: str, where: str | None) -> None:
    if arr.shape[0] != corners.shape[0]:
        raise MeshError(f"{what}: {arr.shape[0]} values for {corners.shape[0]} corners", where)


def _check_index(idx: np.ndarray, count: int, what: str, where: str | None) -> None:
    if idx.size and (int(idx.min()) < 0 or int(idx.max()) >= count):
        bad = int(np.argmax((idx < 0) | (idx >= count)))
        raise MeshError(f"corner {bad} refers to {what} {int(idx[bad])}, but there are {count}", where)


@dataclass
class MeshAsset:
    """The frames of one object (several for animated USD points or multi-input .vrmesh)."""

    frames: list[TriMesh]
    times: list[float] = field(default_factory=list)
