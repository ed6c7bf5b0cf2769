"""VR408 camera-placement: the camera sits inside an object or looks away from all of them.

Computes the world-space bounding box of each visible ``Node`` whose ``geometry`` is a
``GeomStaticMesh`` (its ``vertices`` moved by the Node's ``transform``; other geometry types are
skipped) and, for each render ``RenderView``, the camera position and view direction (-Z of its
``transform``, +Y up). Reported: a camera strictly inside a box (objects whose box holds another
object's whole box, such as a room, a car body or a sky dome, are taken as enclosures the camera
is meant to be in, and skipped), and a perspective or orthographic camera for which every box
lies wholly behind the camera plane. Animated transforms are taken at their first key. Reads
the mesh vertices, so it runs only when geometry rules are selected.

Why: The guide (2) places the camera with ``transform`` only ("-Z is the view direction"), with
no look-at target; a wrong matrix or a wrong up-axis (guide 6.6, ``scene_upDir``) easily puts
the camera inside an object, where it sees only back faces, or turns it away from the scene, so
the render is empty.

Example: a ``RenderView`` at the origin with the identity transform (looking down -Z) in a scene
whose objects all lie at z > 0.
Fix: correct the camera ``transform`` (position and orientation) or the scene's up axis.
"""

from __future__ import annotations

from typing import Iterator

import numpy as np

from ...diagnostics import Severity
from ...parse.errors import VrsceneError
from ...parse.values import PluginRef, Transform, first_key
from ...vray.mesh import vectors
from ..context import LintContext
from ..rule import Finding, rule
from ._camera import PERSPECTIVE_TYPES, camera_type, flag, render_views

#: The 8 corners of a box as a selector between its low (0) and high (1) corner per axis.
_CORNERS = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=bool)


def _vec(v: np.ndarray) -> str:
    return "(" + ", ".join(f"{float(c) + 0.0:.4g}" for c in v) + ")"     # + 0.0: no '-0'


def _names(names: list[str], limit: int = 3) -> str:
    quoted = [f"'{n}'" for n in names[:limit]]
    if len(names) > limit:
        return ", ".join(quoted) + f" and {len(names) - limit} more"
    return quoted[0] if len(quoted) == 1 else ", ".join(quoted[:-1]) + " and " + quoted[-1]


def world_box(verts: np.ndarray, matrix: np.ndarray, offset: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The (lo, hi) corners of ``verts @ matrix.T + offset``, float64; None when a point of it is
    not finite. A transform with at most one nonzero per row (no rotation: a translation, scales,
    axis swaps and mirrors, as most exported Nodes have) moves each axis alone, and monotonically,
    so the box comes from the local one without moving every vertex (the same numbers: one
    product and one sum per coordinate, rounded the same way)."""
    m = np.asarray(matrix, dtype=np.float64)
    off = np.asarray(offset, dtype=np.float64)
    if not np.isfinite(verts).all():
        return None
    nonzero = m != 0
    if nonzero.sum(axis=1).max() <= 1 and np.isfinite(m).all() and np.isfinite(off).all():
        v_lo, v_hi = verts.min(axis=0).astype(np.float64), verts.max(axis=0).astype(np.float64)
        axis = nonzero.argmax(axis=1)                    # the local axis each world axis reads
        scale = m[np.arange(3), axis]
        a, b = scale * v_lo[axis] + off, scale * v_hi[axis] + off
        return np.minimum(a, b), np.maximum(a, b)
    with np.errstate(over="ignore", invalid="ignore"):     # a non-finite matrix: no box, no warning
        world = np.asarray(verts, dtype=np.float64) @ m.T + off
    if not np.all(np.isfinite(world)):
        return None
    return world.min(axis=0), world.max(axis=0)


def node_boxes(ctx: LintContext) -> tuple[list[str], np.ndarray, np.ndarray]:
    """Labels and world-space (lo, hi) boxes, shape (N, 3), of the visible mesh Nodes."""
    names: list[str] = []
    lows: list[np.ndarray] = []
    highs: list[np.ndarray] = []
    for node in ctx.plugins("Node"):
        if flag(ctx, node, "visible") == 0:
            continue
        ref = first_key(ctx.stored(node, "geometry"))
        geom = ctx.scene.get(ref.name) if isinstance(ref, PluginRef) else None
        if geom is None or geom.type != "GeomStaticMesh":
            continue
        try:
            verts = vectors(first_key(ctx.stored(geom, "vertices")))
            tr = first_key(ctx.value(node, "transform"))
        except VrsceneError:        # a bad payload is VR003's finding
            continue
        if verts is None or not len(verts):
            continue
        if not isinstance(tr, Transform):      # a wrong type is VR103's finding
            continue
        box = world_box(verts, tr.matrix.array, tr.offset)
        if box is None:
            continue
        names.append(node.label)
        lows.append(box[0])
        highs.append(box[1])
    if not names:
        return names, np.zeros((0, 3)), np.zeros((0, 3))
    return names, np.array(lows), np.array(highs)


@rule("VR408", "camera-placement", Severity.WARNING,
      "the camera is inside an object's bounding box or faces away from all geometry",
      needs_geometry=True)
def check(ctx: LintContext) -> Iterator[Finding]:
    views = render_views(ctx)
    if not views:
        return
    names, lo, hi = node_boxes(ctx)
    if not names:
        return
    # enclosures: boxes that hold another object's whole box
    holds = np.all(lo[:, None, :] <= lo[None, :, :], axis=2) & np.all(hi[None, :, :] <= hi[:, None, :], axis=2)
    np.fill_diagonal(holds, False)
    enclosure = holds.any(axis=1)
    corners = np.where(_CORNERS[None, :, :], hi[:, None, :], lo[:, None, :])      # (N, 8, 3)
    wide = camera_type(ctx) not in PERSPECTIVE_TYPES
    for view in views:
        tr = first_key(ctx.value(view, "transform"))
        if not isinstance(tr, Transform):
            continue
        m = np.asarray(tr.matrix.array, dtype=np.float64)
        pos = np.asarray(tr.offset, dtype=np.float64)
        inside = np.all((lo < pos) & (pos < hi), axis=1) & ~enclosure
        if inside.any():
            hit = [n for n, i in zip(names, inside) if i]
            k = int(np.flatnonzero(inside)[0])
            boxes = "bounding box" if len(hit) == 1 else "bounding boxes"
            yield ctx.finding(f"camera '{view.label}' at {_vec(pos)} is inside the {boxes} of {_names(hit)} "
                              f"({_vec(lo[k])} to {_vec(hi[k])}): it may be inside the object and see only "
                              "its back faces", view, "transform")
        norm = np.linalg.norm(m[:, 2])
        if wide or norm == 0 or not np.isfinite(norm):
            continue
        direction = -m[:, 2] / norm
        depth = (corners - pos) @ direction                                           # (N, 8)
        if np.all(depth <= 0):
            what = ("the bounding box of the only object is" if len(names) == 1
                    else f"the bounding boxes of all {len(names)} objects are")
            yield ctx.finding(f"camera '{view.label}' at {_vec(pos)} looks along {_vec(direction)}, away from "
                              f"all geometry: {what} behind it", view, "transform")
