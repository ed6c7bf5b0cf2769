"""Shared by the geometry-data rules (VR501-VR505): the arrays of a ``GeomStaticMesh`` (guide A.1
GeomStaticMesh), one sample per distinct keyframe.

Only rules registered with ``needs_geometry=True`` may call these (they decode payloads). A value
that does not decode is VR003's business: the mesh is skipped. A value of the wrong kind (a string
where a list belongs, a ``ListFloat`` for ``faces``) is VR103's: it reads as absent here.

Animated meshes (``interpolate((t, ListVector(...)), ...)``, one key per frame in V-Ray for Maya
and Blender exports) are checked at every key: a sample is taken at each key time of any of the
parameters a rule needs, each parameter holding the key in force at that time, and samples whose
values are all the same objects as an earlier sample's are skipped.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Iterator

import numpy as np

from ...parse.errors import VrsceneError
from ...parse.scene import Plugin
from ...parse.values import Interpolated
from ..context import LintContext

#: Plugin types whose mesh data these rules read.
MESH_TYPES = ("GeomStaticMesh",)


@dataclass(frozen=True)
class MapChannel:
    """One ``map_channels`` entry: ``List(index, ListVector(uvw...), ListInt(face indices...))``."""

    index: Any              # the channel index as written (usually an int from 0 or 1)
    uvw: np.ndarray         # (m, 3) float32
    faces: np.ndarray       # int32, one index into ``uvw`` per index in ``faces``

    @property
    def label(self) -> str:
        return f"'map_channels' channel {self.index}"


@dataclass
class MeshSample:
    """A mesh's arrays at one key time (``time`` is None when none of them is animated)."""

    plugin: Plugin
    time: float | None
    values: dict[str, Any] = field(default_factory=dict)

    def vectors(self, name: str) -> np.ndarray | None:
        """An (n, 3) float array, or None when unset or not a vector list."""
        return as_vectors(self.values.get(name))

    def ints(self, name: str) -> np.ndarray | None:
        """A flat int array, or None when unset or not an int list."""
        return as_ints(self.values.get(name))

    def channels(self) -> list[MapChannel]:
        """The well-formed ``map_channels`` entries (malformed ones are VR103's business)."""
        return as_channels(self.values.get("map_channels"))

    @property
    def at(self) -> str:
        """`` at frame N`` for animated samples, else empty: append to messages."""
        if self.time is None:
            return ""
        t = int(self.time) if float(self.time).is_integer() else self.time
        return f" at frame {t}"


def as_vectors(value: Any) -> np.ndarray | None:
    if value is None:
        return None
    if isinstance(value, np.ndarray):
        arr = value
    elif isinstance(value, list) and not value:
        return np.zeros((0, 3), dtype=np.float32)  # an empty generic List()
    else:
        return None
    if arr.dtype.kind != "f":
        return None
    if arr.ndim == 2 and arr.shape[1] == 3:
        return arr
    if arr.ndim == 1 and arr.size % 3 == 0:
        return arr.reshape(-1, 3)
    return None


def as_ints(value: Any) -> np.ndarray | None:
    if value is None:
        return None
    if isinstance(value, np.ndarray):
        return value.reshape(-1) if value.dtype.kind in "iu" else None
    if isinstance(value, list) and not value:
        return np.zeros(0, dtype=np.int32)
    return None


def as_channels(value: Any) -> list[MapChannel]:
    if not isinstance(value, list):
        return []
    out = []
    for item in value:
        if not isinstance(item, (list, tuple)) or len(item) < 3:
            continue
        uvw, faces = as_vectors(item[1]), as_ints(item[2])
        if uvw is not None and faces is not None:
            out.append(MapChannel(item[0], uvw, faces))
    return out


def meshes(ctx: LintContext) -> list[Plugin]:
    return ctx.plugins(*MESH_TYPES)


def samples(plugin: Plugin, params: tuple[str, ...]) -> Iterator[MeshSample]:
    """The mesh's ``params`` at every distinct key time (once if nothing is animated).

    Yields nothing when one of them does not decode (VR003 reports that)."""
    raw: dict[str, Any] = {}
    for name in params:
        try:
            raw[name] = plugin.get(name, None)
        except VrsceneError:
            return
    times = sorted({t for v in raw.values() if isinstance(v, Interpolated) for t in v.times})
    if not times:
        yield MeshSample(plugin, None, raw)
        return
    seen: set[tuple[int, ...]] = set()
    for t in times:
        values = {k: (v.at(t) if isinstance(v, Interpolated) else v) for k, v in raw.items()}
        key = tuple(id(v) for v in values.values())
        if key in seen:
            continue
        seen.add(key)
        yield MeshSample(plugin, t, values)


def plural(n: int, one: str, many: str | None = None) -> str:
    """``1 index`` / ``3 indices``."""
    return f"{n} {one if n == 1 else (many or one + 's')}"


def valid_range(n: int) -> str:
    if n == 1:
        return "only 0 is valid"
    return f"valid 0 to {n - 1}" if n > 0 else "so no index is valid"
