"""Which plugins the scene uses: the input-only plugins (textures, BRDFs, materials, UVW generators,
geometry sources) that no top-level plugin reaches are unused. VR204 reports them once; the
material, texture and subdivs rules skip them (one cause, one finding)."""

from __future__ import annotations

import weakref
from functools import lru_cache

from ...parse.scene import Plugin
from ...schema import spec as schema_spec
from ...schema.overlay import GEOMETRY_SOURCES
from ..context import LintContext

#: Categories whose plugins exist only as inputs of others, and how messages name them.
INPUT_CATEGORIES = {"TEXTURE": "texture", "BRDF": "BRDF", "MATERIAL": "material", "UVWGEN": "UVW generator"}
#: Geometry sources that are top-level nevertheless (guide 4.3 for the instancers; our reading of
#: the decal and clipper plugins, which have their own transform and no Node slot takes them).
TOP_LEVEL_GEOMETRY = frozenset({"Instancer", "Instancer2", "VRayDecal", "VRayClipper"})
#: Kinds only a Node uses (directly or through other inputs): not checked in a file without Nodes.
OBJECT_KINDS = frozenset({"material", "BRDF", "geometry source"})


@lru_cache(maxsize=None)
def kind_of_type(type_name: str) -> str | None:
    """What an input-only plugin type is ("texture", "geometry source", ...), None for top-level ones."""
    if type_name in GEOMETRY_SOURCES and type_name not in TOP_LEVEL_GEOMETRY:
        return "geometry source"
    spec = schema_spec(type_name)
    return INPUT_CATEGORIES.get(spec.category) if spec is not None else None


_UNUSED: "weakref.WeakKeyDictionary[LintContext, list[Plugin]]" = weakref.WeakKeyDictionary()
_UNUSED_IDS: "weakref.WeakKeyDictionary[LintContext, frozenset[int]]" = weakref.WeakKeyDictionary()


def unused_plugins(ctx: LintContext) -> list[Plugin]:
    """The input-only plugins no top-level plugin reaches, in file order (computed once per lint).
    A file with no top-level plugin is a library fragment: nothing in it counts as unused; in a
    file without Nodes, materials, BRDFs and geometry do not either (the including scene has them)."""
    cached = _UNUSED.get(ctx)
    if cached is not None:
        return cached
    plugins = ctx.plugins()
    roots = [p for p in plugins if kind_of_type(p.type) is None]
    out: list[Plugin] = []
    if roots:
        has_nodes = any(p.type == "Node" for p in roots)
        reached: set[int] = set()
        stack = list(roots)
        while stack:
            p = stack.pop()
            if id(p) in reached:
                continue
            reached.add(id(p))
            for name in ctx.outgoing(p) - {p.label}:
                target = ctx.scene.get(name)
                if target is not None and id(target) not in reached:
                    stack.append(target)
        out = [p for p in plugins if id(p) not in reached
               and (has_nodes or kind_of_type(p.type) not in OBJECT_KINDS)]
    _UNUSED[ctx] = out
    return out


def is_unused(ctx: LintContext, plugin: Plugin) -> bool:
    """Whether ``plugin`` is one of :func:`unused_plugins` (a set lookup: the rules ask for every
    plugin they check, and a scene may hold thousands of unused ones)."""
    ids = _UNUSED_IDS.get(ctx)
    if ids is None:
        ids = _UNUSED_IDS[ctx] = frozenset(id(p) for p in unused_plugins(ctx))
    return id(plugin) in ids
