"""A scene's summary for ``vrtool info``: what is in it, computed without decoding any payload.

Which parameters name files is V-Ray knowledge parse does not have: the caller lists the scene's
file references (``vrtools.vray.files``) and passes them in as rows.
"""

from __future__ import annotations

import re
from collections import Counter
from dataclasses import asdict, dataclass, field
from typing import Any, Iterable, Mapping

from .decode import key_times
from .scene import Scene

_HEADER_PATTERNS = [
    ("vray_version", re.compile(r"V-Ray core version is\s+([\d.]+)")),
    ("host", re.compile(r"Exported by (V-Ray \S+ for .+?)\s*$")),
    ("exporter", re.compile(r"Exported by (V-Ray Plugins Exporter)")),
    ("exported_at", re.compile(r"Exported at (.+?)\s*$")),
    ("host", re.compile(r"(V-Ray/Blender [\d.]+)")),
]
#: ``// Frame at time N`` comments (a number: ``1.2.3`` or ``.`` is not one, and is skipped)
_FRAME_COMMENT = re.compile(r"//\s*Frame at time\s+(-?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?)(?![\w.])")


@dataclass
class SceneInfo:
    path: str | None
    files: list[str]
    plugin_count: int
    block_count: int
    plugins_by_type: dict[str, int]
    header: dict[str, str]
    includes: list[dict[str, Any]]
    meshes: int
    vertices: int
    triangles: int
    assets: list[dict[str, Any]] = field(default_factory=list)   #: rows the caller passed in
    frame_range: tuple[float, float] | None = None

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["frame_range"] = list(self.frame_range) if self.frame_range else None
        return d


def header_info(text: str) -> dict[str, str]:
    """V-Ray version, host and export date from the leading comment lines a V-Ray exporter writes."""
    found: dict[str, str] = {}
    for line in text[:4096].splitlines():
        s = line.strip()
        if s and not s.startswith("//"):
            break
        for key, pattern in _HEADER_PATTERNS:
            m = pattern.search(s)
            if m and key not in found:
                found[key] = m.group(1)
    return found


def scene_info(scene: Scene, *, assets: Iterable[Mapping[str, Any]] = ()) -> SceneInfo:
    """Counts, header, includes, geometry totals (from payload headers) and frame range.

    ``assets`` are the scene's file references as rows (``{"plugin", "param", "path", "loc"}``),
    listed by the caller: which parameters hold files is the schema's knowledge, not parse's.
    """
    plugins = scene.live_plugins()
    by_type = Counter(p.type for p in plugins)
    vertices = triangles = meshes = 0
    times: list[float] = []
    for p in plugins:
        if p.type in ("GeomStaticMesh", "GeomStaticSmoothedMesh") and "vertices" in p:
            meshes += 1
            vertices += p.count("vertices") or 0
            triangles += (p.count("faces") or 0) // 3
        for e in p.entries():
            times.extend(key_times(e.document, e.param.value))
    for doc in scene.documents:
        times.extend(float(m.group(1)) for m in _FRAME_COMMENT.finditer(doc.text))
    includes = [{"path": i.node.path, "resolved": i.resolved, "loaded": i.loaded, "reason": i.reason,
                 "at": str(i.loc)} for i in scene.includes]
    return SceneInfo(
        path=scene.root.path, files=[d.path or "<string>" for d in scene.documents],
        plugin_count=len(plugins), block_count=sum(len(p.blocks) for p in plugins),
        plugins_by_type=dict(sorted(by_type.items())), header=header_info(scene.root.text),
        includes=includes, meshes=meshes, vertices=vertices, triangles=triangles,
        assets=[dict(a) for a in assets],
        frame_range=(min(times), max(times)) if times else None)
