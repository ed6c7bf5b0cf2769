"""VR504 non-finite: NaN or infinity in mesh vertices, normals, UVWs or velocities.

Finds ``GeomStaticMesh`` ``vertices``, ``normals``, ``velocities`` and ``map_channels`` UVW lists
holding a NaN or infinite component (at any key of an animated mesh), with how many entries are
affected and the first one.

Why: the text format cannot even write them (real V-Ray exports hold none), so they come from a
binary payload written by a broken exporter or simulation. One NaN vertex poisons the mesh's
bounding box and the static intersection tree it is built into (guide A.1 GeomStaticMesh
``dynamic_geometry``): V-Ray renders the object wrongly or not at all, or fails; NaN normals,
UVWs or velocities give black pixels and fireflies.

Example: ``vertices=ListVectorHex("0000C07F0000000000000000");`` (x is NaN).
Fix: re-export the mesh after cleaning the data in the host application.
"""

from __future__ import annotations

from typing import Iterator

import numpy as np

from ...diagnostics import Severity
from ..context import LintContext
from ..rule import Finding, rule
from ._geometry import at_frame, channel_label, meshes, plural, samples

PARAMS = ("vertices", "normals", "velocities", "map_channels")


def _non_finite(arr: np.ndarray) -> tuple[int, int] | None:
    """(count, first index) of the rows holding a NaN or infinity, or None."""
    bad = ~np.isfinite(arr).all(axis=1)
    if not bad.any():
        return None
    return int(np.count_nonzero(bad)), int(np.argmax(bad))


@rule("VR504", "non-finite", Severity.ERROR, "NaN or infinity in mesh vertices, normals, UVWs or velocities",
      needs_geometry=True)
def check(ctx: LintContext) -> Iterator[Finding]:
    for plugin in meshes(ctx):
        reported: set[str] = set()
        for m in samples(plugin, PARAMS):
            lists = [(f"'{name}'", name, m.vectors(name), "entry", "entries")
                     for name in ("vertices", "normals", "velocities")]
            lists += [(channel_label(ch), "map_channels", ch.values, "UVW entry", "UVW entries") for ch in m.channels()]
            for what, param, arr, one, many in lists:
                if arr is None or what in reported:
                    continue
                hit = _non_finite(arr)
                if hit:
                    reported.add(what)
                    count, first = hit
                    yield ctx.finding(f"{what} has {plural(count, 'non-finite ' + one, 'non-finite ' + many)}"
                                      f"{at_frame(m)} (NaN or infinity), the first at index {first} of {len(arr)}",
                                      plugin, param)
