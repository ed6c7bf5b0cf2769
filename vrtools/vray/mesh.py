"""GeomStaticMesh (and the .vrmesh a GeomMeshFile loads) <-> mesh data, decoded in one place.

A GeomStaticMesh stores triangles (guide A.1 GeomStaticMesh): ``vertices``, ``faces`` (three
indices into ``vertices`` per triangle), ``normals`` with ``faceNormals`` (one normal index per
face index), ``map_channels`` = ``List(List(index, ListVector uvw, ListInt faces), ...)`` named in
order by ``map_channels_names``, ``face_mtlIDs`` (one per triangle), ``edge_visibility`` (3 bits
per triangle, 10 triangles per int) and ``velocities`` (one per vertex). A .vrmesh holds the same
data; :mod:`vrtools.vray.vrmesh` reads it into a :class:`TriMesh`.

:class:`MeshSample` is those parameters at one time of a (possibly animated) mesh, each read by its
kind as V-Ray's coercions allow (a typed list, a generic ``List(...)`` of the element type, the
writer's ``TypedList``): a value of another kind reads as absent (the schema check reports it).
What a feature then does with inconsistent arrays (refuse, warn and skip, report) is its own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from ..parse.scene import Plugin
from ..parse.values import TypedList, Vector, key_at, key_times

#: The GeomStaticMesh parameters that hold mesh data (an animated mesh has keys in these).
MESH_PARAMS = ("vertices", "faces", "normals", "faceNormals", "map_channels", "face_mtlIDs",
               "edge_visibility", "velocities")
#: The names of the ``map_channels`` entries, in the same order.
NAMES_PARAM = "map_channels_names"


class MeshError(ValueError):
    """Bad mesh input: ``path:line: message`` when a line is known, else ``path: message``."""

    def __init__(self, message: str, path: str | None = None, line: int | None = None) -> None:
        super().__init__(message)
        self.message, self.path, self.line = message, path, line

    def __reduce__(self) -> tuple[Any, tuple[str, str | None, int | None]]:
        # pickled whole (a batch worker's error names the file, not "<mesh>")
        return (type(self), (self.message, self.path, self.line))

    def __str__(self) -> str:
        where = self.path or "<mesh>"
        if self.line is not None:
            where += f":{self.line}"
        return f"{where}: {self.message}"


def check_input(path: Any) -> None:
    """``MeshError`` naming ``path`` when it is a folder, a FIFO, a device or a socket: refused
    before it is opened (``/dev/zero`` would fill memory, a FIFO would block forever)."""
    from .._fsutil import not_a_regular_file
    why = not_a_regular_file(path)
    if why is not None:
        raise MeshError(f"cannot read the file: it {why}", str(path))


def read_input(path: Any) -> bytes:
    """The whole input file, or ``MeshError`` "cannot read the file: <reason>" naming it (a
    folder, FIFO or device is refused before it is opened)."""
    check_input(path)
    try:
        with open(path, "rb") as fh:
            return fh.read()
    except OSError as exc:
        raise MeshError(f"cannot read the file: {exc.strerror or exc}", str(path)) from None


@dataclass
class MapChannel:
    """A UV set or a vertex-colour set: its own values and an index into them per corner of the
    owning mesh. ``index`` is the channel number the GeomStaticMesh or .vrmesh gives it (None for a
    channel from another format: writers number channels themselves)."""

    name: str
    values: np.ndarray            # (m, 3) float32: u, v, w (w = 0 for UVs) or r, g, b
    corners: np.ndarray           # int32, one per corner: flat as GeomStaticMesh stores them, (T, 3) in a TriMesh
    kind: str = "uv"              # "uv" or "color"
    index: int | None = None


@dataclass
class TriMesh:
    """A triangulated mesh as .vrmesh and GeomStaticMesh store it. Per-triangle-corner arrays are
    (T, 3); per-triangle arrays are (T,)."""

    positions: np.ndarray                      # (n, 3) float32
    faces: np.ndarray                          # (T, 3) int32, counter-clockwise seen from the front
    normals: np.ndarray | None = None          # (k, 3) float32
    normal_faces: np.ndarray | None = None     # (T, 3) int32
    channels: list[MapChannel] = field(default_factory=list)   # corners as (T, 3) int32
    material_ids: np.ndarray | None = None     # (T,) int32
    material_names: list[str] = field(default_factory=list)
    smoothing_groups: np.ndarray | None = None # (T,) int32
    edge_visibility: np.ndarray | None = None  # (T,) int32: bit 0 edge v0-v1, bit 1 v1-v2, bit 2 v2-v0
    velocities: np.ndarray | None = None       # (n, 3) float32
    source_faces: np.ndarray | None = None     # (T,) int32: polygon each triangle came from
    name: str = "mesh"

    @property
    def triangle_count(self) -> int:
        return int(self.faces.shape[0])

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.positions.min(axis=0), self.positions.max(axis=0)


# -- values by kind -----------------------------------------------------------------------------

_FLOAT_LISTS = ("ListVector", "ListColor", "ListFloat")


def _items(value: Any) -> Any:
    """The writer's ``TypedList`` (scenes built in memory) as the decoder would give it back."""
    if not isinstance(value, TypedList):
        return value
    if value.kind == "ListString":
        return list(value.items)
    arr = np.asarray(value.items)
    if value.kind in _FLOAT_LISTS and arr.dtype.kind != "f":
        arr = arr.astype(np.float32)
    elif value.kind == "ListInt" and arr.dtype.kind not in "iu":
        arr = arr.astype(np.int32)
    return arr


def vectors(value: Any) -> np.ndarray | None:
    """An (n, 3) float array of a vector list (``ListVector``, a ``List`` of Vectors, an empty
    ``List()``), None when unset or of another kind."""
    value = _items(value)
    if isinstance(value, list):
        if not value:
            return np.zeros((0, 3), dtype=np.float32)
        if not all(isinstance(v, Vector) for v in value):
            return None
        return np.stack([v.array for v in value])
    if not isinstance(value, np.ndarray) or value.dtype.kind != "f":
        return None
    if value.ndim == 2 and value.shape[1] == 3:
        return value
    if value.ndim == 1 and value.size % 3 == 0:
        return value.reshape(-1, 3)
    return None


def indices(value: Any) -> np.ndarray | None:
    """A flat int array of an int list (``ListInt``, a ``List`` of ints, an empty ``List()``), None
    when unset or of another kind."""
    value = _items(value)
    if isinstance(value, list):
        if not all(isinstance(v, (int, np.integer)) for v in value):
            return None
        return np.array(value, dtype=np.int32).reshape(-1)
    if isinstance(value, np.ndarray) and value.dtype.kind in "iu":
        return value.reshape(-1)
    return None


def strings(value: Any) -> list[str] | None:
    """A string list (a single string reads as a list of one, as V-Ray reads it), None when unset
    or of another kind."""
    value = _items(value)
    if isinstance(value, str):
        return [str(value)]
    if isinstance(value, (list, tuple)) and all(isinstance(v, str) for v in value):
        return [str(v) for v in value]
    return None


def _channel_index(value: Any) -> int | None:
    if isinstance(value, (int, float, np.integer, np.floating)) and math.isfinite(float(value)):
        return int(value)
    return None


def map_channel_items(value: Any) -> list[tuple[Any, Any, Any] | None]:
    """Each ``map_channels`` entry as its three items ``(index, uvw, faces)``, None where the entry
    is not a list of three; empty when ``map_channels`` is not a list."""
    if not isinstance(value, list):
        return []
    out: list[tuple[Any, Any, Any] | None] = []
    for item in value:
        item = getattr(item, "items", item)            # a TypedList-wrapped entry (scenes built in memory)
        three = isinstance(item, (list, tuple)) and len(item) == 3
        out.append((item[0], item[1], item[2]) if three else None)
    return out


def _channel_list(value: Any) -> list | None:
    return value if isinstance(value, list) else None


#: parameter -> (its reader, what it holds as messages say)
_KINDS: dict[str, tuple[Callable[[Any], Any], str]] = {
    "vertices": (vectors, "a vector list"), "faces": (indices, "an int list"), "normals": (vectors, "a vector list"),
    "faceNormals": (indices, "an int list"), "map_channels": (_channel_list, "a list of channels"),
    "face_mtlIDs": (indices, "an int list"), "edge_visibility": (indices, "an int list"),
    "velocities": (vectors, "a vector list"), NAMES_PARAM: (strings, "a string list")}


# -- edge visibility ------------------------------------------------------------------------------

def pack_edge_visibility(bits: np.ndarray) -> np.ndarray:
    """Per-triangle 3-bit edge flags -> V-Ray's packed ints (10 triangles per int)."""
    bits = np.asarray(bits, dtype=np.int64) & 7
    n = bits.shape[0]
    padded = np.zeros(((n + 9) // 10) * 10, dtype=np.int64)
    padded[:n] = bits
    shifts = (np.arange(10, dtype=np.int64) * 3)[None, :]
    return (padded.reshape(-1, 10) << shifts).sum(axis=1).astype(np.int32)


def unpack_edge_visibility(packed: np.ndarray, triangles: int) -> np.ndarray:
    """The inverse of :func:`pack_edge_visibility`; missing ints count as all edges visible
    (V-Ray's Maya exporter rounds the int count up, the Blender one down)."""
    packed = np.asarray(packed, dtype=np.int64)
    full = np.full(((triangles + 9) // 10), 0x3FFFFFFF, dtype=np.int64)
    full[:min(len(packed), len(full))] = packed[:len(full)]
    shifts = (np.arange(10, dtype=np.int64) * 3)[None, :]
    return ((full[:, None] >> shifts) & 7).reshape(-1)[:triangles].astype(np.int32)


# -- GeomStaticMesh -> mesh data ------------------------------------------------------------------

@dataclass
class MeshSample:
    """A GeomStaticMesh's parameters at one time (``time`` None: the first key of each, or the
    mesh is not animated); ``values`` holds each parameter's key at that time as stored."""

    plugin: Plugin
    time: float | None
    values: dict[str, Any] = field(default_factory=dict)

    def vectors(self, name: str) -> np.ndarray | None:
        """An (n, 3) float array, or None when unset or not a vector list."""
        return vectors(self.values.get(name))

    def ints(self, name: str) -> np.ndarray | None:
        """A flat int array, or None when unset or not an int list."""
        return indices(self.values.get(name))

    def channel_names(self) -> list[str]:
        """``map_channels_names`` (empty when unset or not a string list)."""
        return strings(self.values.get(NAMES_PARAM)) or []

    def unreadable(self) -> list[tuple[str, str]]:
        """``(parameter, what it should be)`` of each parameter that is set but not of its kind
        (``faces=ListFloat(...)``), so reads as absent."""
        return [(name, _KINDS[name][1]) for name, v in self.values.items()
                if v is not None and name in _KINDS and _KINDS[name][0](v) is None]

    def channel_items(self) -> list[tuple[Any, Any, Any] | None]:
        """:func:`map_channel_items` of ``map_channels``."""
        return map_channel_items(self.values.get("map_channels"))

    def map_channels(self) -> list[MapChannel | None]:
        """Each ``map_channels`` entry decoded, in order, None where it is not ``List(number index,
        vector list, int list)``. A channel is named by ``map_channels_names`` at its position,
        else ``map<index>``; its corners stay flat (one per index of ``faces``)."""
        names = self.channel_names()
        out: list[MapChannel | None] = []
        for i, item in enumerate(self.channel_items()):
            if item is None:
                out.append(None)
                continue
            index = _channel_index(item[0])
            uvw, faces = vectors(key_at(item[1], self.time)), indices(key_at(item[2], self.time))
            if index is None or uvw is None or faces is None:
                out.append(None)
                continue
            out.append(MapChannel(names[i] if i < len(names) else f"map{index}", uvw, faces, "uv", index))
        return out

    def channels(self) -> list[MapChannel]:
        """The well-formed ``map_channels`` entries (see :meth:`map_channels`)."""
        return [c for c in self.map_channels() if c is not None]


def mesh_sample(plugin: Plugin, time: float | None = None,
                params: tuple[str, ...] = MESH_PARAMS + (NAMES_PARAM,)) -> MeshSample:
    """The mesh's ``params`` at ``time`` (each the key in force then; the first key without a time).

    Raises the parser's ``VrsceneError`` when a payload does not decode."""
    return MeshSample(plugin, time, {name: key_at(plugin.get(name), time) for name in params})


def mesh_samples(plugin: Plugin, params: tuple[str, ...]) -> list[MeshSample]:
    """The mesh's ``params`` at every distinct key time of any of them (once, with time None, if none
    is animated); a sample whose values are all the same objects as an earlier one's is left out.

    Raises the parser's ``VrsceneError`` when a payload does not decode."""
    raw = {name: plugin.get(name) for name in params}
    times = key_times(raw.values())
    if not times:
        return [MeshSample(plugin, None, raw)]
    out, seen = [], set()
    for t in times:
        values = {k: key_at(v, t) for k, v in raw.items()}
        key = tuple(id(v) for v in values.values())
        if key not in seen:
            seen.add(key)
            out.append(MeshSample(plugin, t, values))
    return out


# -- mesh data -> GeomStaticMesh ------------------------------------------------------------------

def static_mesh_params(tri: TriMesh, first_map_channel: int = 1) -> dict[str, Any]:
    """GeomStaticMesh parameters for a triangle mesh (big lists become ZIPC through the writer);
    map channels are numbered from ``first_map_channel`` in order (``-mapChannel``)."""
    params: dict[str, Any] = {
        "vertices": TypedList("ListVector", tri.positions.astype(np.float32)),
        "faces": TypedList("ListInt", tri.faces.reshape(-1).astype(np.int32)),
    }
    if tri.normals is not None and tri.normal_faces is not None:
        params["normals"] = TypedList("ListVector", tri.normals.astype(np.float32))
        params["faceNormals"] = TypedList("ListInt", tri.normal_faces.reshape(-1).astype(np.int32))
    if tri.channels:
        params["map_channels"] = [[first_map_channel + i, TypedList("ListVector", c.values.astype(np.float32)),
                                   TypedList("ListInt", c.corners.reshape(-1).astype(np.int32))]
                                  for i, c in enumerate(tri.channels)]
        params[NAMES_PARAM] = TypedList("ListString", [c.name for c in tri.channels])
    if tri.material_ids is not None:
        params["face_mtlIDs"] = TypedList("ListInt", tri.material_ids.astype(np.int32))
    if tri.edge_visibility is not None:
        params["edge_visibility"] = TypedList("ListInt", pack_edge_visibility(tri.edge_visibility))
    if tri.velocities is not None:
        params["velocities"] = TypedList("ListVector", tri.velocities.astype(np.float32))
    return params
