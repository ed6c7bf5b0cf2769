"""Shared by the geometry-data rules (VR501-VR505): a ``GeomStaticMesh``'s arrays (guide A.1
GeomStaticMesh), one sample per distinct keyframe, as :mod:`vrtools.vray.mesh` decodes them.

Only rules registered with ``needs_geometry=True`` may call these (they decode payloads). A value
that does not decode is VR003's business: the mesh is skipped. A value of the wrong kind (a string
where a list belongs, a ``ListFloat`` for ``faces``) is VR103's: it reads as absent here.

Animated meshes (``interpolate((t, ListVector(...)), ...)``, one key per frame in V-Ray for Maya
and Blender exports) are checked at every key: a sample is taken at each key time of any of the
parameters a rule needs, each parameter holding the key in force at that time, and samples whose
values are all the same objects as an earlier sample's are skipped.
"""

from __future__ import annotations

from ...parse.errors import VrsceneError
from ...parse.scene import Plugin
from ...vray.mesh import MapChannel, MeshSample, mesh_samples
from ..context import LintContext

#: Plugin types whose mesh data these rules read.
MESH_TYPES = ("GeomStaticMesh",)


def meshes(ctx: LintContext) -> list[Plugin]:
    return ctx.plugins(*MESH_TYPES)


def samples(plugin: Plugin, params: tuple[str, ...]) -> list[MeshSample]:
    """The mesh's ``params`` at every distinct key time (once if nothing is animated); nothing when
    one of them does not decode (VR003 reports that)."""
    try:
        return mesh_samples(plugin, params)
    except VrsceneError:
        return []


def at_frame(sample: MeshSample) -> str:
    """`` at frame N`` for an animated sample, else empty: append to messages."""
    if sample.time is None:
        return ""
    t = int(sample.time) if float(sample.time).is_integer() else sample.time
    return f" at frame {t}"


def channel_label(channel: MapChannel) -> str:
    """How messages name a ``map_channels`` entry: ``'map_channels' channel 1``."""
    return f"'map_channels' channel {channel.index}"


def plural(n: int, one: str, many: str | None = None) -> str:
    """``1 index`` / ``3 indices``."""
    return f"{n} {one if n == 1 else (many or one + 's')}"


def valid_range(n: int) -> str:
    if n == 1:
        return "only 0 is valid"
    return f"valid 0 to {n - 1}" if n > 0 else "so no index is valid"
