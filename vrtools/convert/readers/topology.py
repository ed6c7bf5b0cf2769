"""Per-corner resolution of scoped attributes, shared by the readers whose attributes carry a scope
(USD primvar interpolation, Alembic geometry scope): face-varying corners index themselves, vertex
and varying corners their point, uniform corners their face, constant ones value 0; an indexed
attribute goes through its own indices."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...vray.mesh import MeshError


def check_range(idx: np.ndarray, count: int, who: str, what: str, where: str) -> None:
    """``MeshError`` naming the first entry of ``idx`` outside [0, count)."""
    if idx.size and (int(idx.min()) < 0 or int(idx.max()) >= count):
        bad = int(np.argmax((idx < 0) | (idx >= count)))
        raise MeshError(f"{who}: entry {bad} is {int(idx[bad])}, but there are {count} {what}", where)


@dataclass
class CornerTopology:
    """What scoped attributes are resolved against."""

    corners: np.ndarray          # point index per corner
    face_of: np.ndarray          # face index per corner
    n_points: int
    n_faces: int

    def corner_map(self, scope: str, n_values: int, indices: np.ndarray | None, who: str, where: str, *,
                   label: str | None = None, noun: str = "attribute", index_name: str = "indices",
                   unknown: str = "unknown scope") -> np.ndarray:
        """One index into an attribute's ``n_values`` values per corner. ``scope`` is one of
        facevarying, vertex, varying, uniform, constant (lower case); messages name it as
        ``label`` (the file's own spelling), the attribute as ``noun`` and its index array as
        ``index_name``; ``unknown`` is the message for any other scope."""
        n = self.corners.shape[0]
        label = scope if label is None else label
        if scope == "facevarying":
            base, expected, what = np.arange(n, dtype=np.int64), n, "face-vertices"
        elif scope in ("vertex", "varying"):
            base, expected, what = self.corners, self.n_points, "points"
        elif scope == "uniform":
            base, expected, what = self.face_of, self.n_faces, "faces"
        elif scope == "constant":
            base, expected, what = np.zeros(n, dtype=np.int64), 1, "constant value"
        else:
            raise MeshError(f"{who}: {unknown}", where)
        if indices is not None:
            if indices.shape[0] < expected:
                raise MeshError(f"{who}: {label} {noun} has {indices.shape[0]} indices for "
                                f"{expected} {what}", where)
            check_range(indices, n_values, f"{who}: {index_name}", "values", where)
            return indices[base].astype(np.int32)
        if n_values < expected:
            raise MeshError(f"{who}: {label} {noun} has {n_values} values for {expected} {what}", where)
        return base.astype(np.int32)
