"""A scene's summary for ``vrtool info``: what is in it, computed without decoding any payload."""

from __future__ import annotations

import re
from collections import Counter
from dataclasses import asdict, dataclass, field
from typing import Any, Collection

from .decode import key_times
from .scene import Scene
from .values import String

_HEADER_PATTERNS = [
    ("vray_version", re.compile(r"V-Ray core version is\s+([\d.]+)")),
    ("host", re.compile(r"Exported by (V-Ray \S+ for .+?)\s*$")),
    ("exporter", re.compile(r"Exported by (V-Ray Plugins Exporter)")),
    ("exported_at", re.compile(r"Exported at (.+?)\s*$")),
    ("host", re.compile(r"(V-Ray/Blender [\d.]+)")),
]
_FRAME_COMMENT = re.compile(r"//\s*Frame at time\s+(-?[\d.]+)")
@dataclass
class AssetRef:
    plugin: str
    param: str
    path: str
    loc: str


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
    assets: list[AssetRef] = field(default_factory=list)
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


def scene_info(scene: Scene, file_params: Collection[tuple[str, str]] = ()) -> SceneInfo:
    """Counts, header, includes, geometry totals (from payload headers), assets and frame range.

    ``file_params`` names the (plugin type, parameter) pairs that hold input files; the schema
    knows them (``vrtools.schema.overlay.FILE_PARAMS``), parse does not.
    """
    plugins = scene.live_plugins()
    by_type = Counter(p.type for p in plugins)
    vertices = triangles = meshes = 0
    times: list[float] = []
    assets: list[AssetRef] = []
    for p in plugins:
        if p.type in ("GeomStaticMesh", "GeomStaticSmoothedMesh") and "vertices" in p:
            meshes += 1
            vertices += p.count("vertices") or 0
            triangles += (p.count("faces") or 0) // 3
        for e in p.entries():
            times.extend(key_times(e.document, e.param.value))
            if (p.type, e.param.name) in file_params:
                value = p.get(e.param.name)
                if isinstance(value, String) and value:
                    assets.append(AssetRef(p.label, e.param.name, str(value), str(e.loc)))
    for doc in scene.documents:
        times.extend(float(m.group(1)) for m in _FRAME_COMMENT.finditer(doc.text))
    includes = [{"path": i.node.path, "resolved": i.resolved, "loaded": i.loaded, "reason": i.reason,
                 "at": str(i.loc)} for i in scene.includes]
    return SceneInfo(
        path=scene.root.path, files=[d.path or "<string>" for d in scene.documents],
        plugin_count=len(plugins), block_count=sum(len(p.blocks) for p in plugins),
        plugins_by_type=dict(sorted(by_type.items())), header=header_info(scene.root.text),
        includes=includes, meshes=meshes, vertices=vertices, triangles=triangles, assets=assets,
        frame_range=(min(times), max(times)) if times else None)
