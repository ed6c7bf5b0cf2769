"""VR204 orphan-plugin: a texture, BRDF, material, UVW generator or geometry source nothing uses.

Finds plugins that only matter as the input of another plugin (category TEXTURE, BRDF, MATERIAL
or UVWGEN, BitmapBuffer included, and the geometry sources: GeomStaticMesh, GeomMeshFile, ...) that
no top-level plugin reaches through its parameters. Top-level plugins are everything else:
settings, RenderView and cameras, lights, ``Node``, render channels, filters, effects,
volumetrics, ``Instancer``/``Instancer2``, ``VRayScene``, ``VRayDecal`` and ``VRayClipper`` (which
carry their own transform and act on the scene by themselves), and blocks of unknown type. A
plugin referred to only by other orphans (a ``BitmapBuffer`` whose ``TexBitmap`` nothing uses) is
reported too. References are read from the syntax (``name``, ``name::output``, inside ``List``
and ``interpolate``); a plugin's reference to itself does not count.

Parts of a scene are left alone: a file without any top-level plugin (a material or geometry
library meant to be ``#include``-d, such as the Blender exporter's ``preview_materials.vrscene``)
is not checked at all, and a file without a ``Node`` (lights, settings and materials, such as its
``templates/preview.vrscene``) is not checked for unused materials, BRDFs and geometry, which
only a ``Node`` would use. Lint the file that includes them.

Why: guide 1.2: non-top-level plugins "serve as input for parameter slots which require a plugin
of certain type"; one that feeds no slot does nothing for the image but is still parsed and
loaded (a mesh's arrays, a bitmap). It is usually a leftover of an edit, or the half of a
connection that was lost (compare VR201 dangling-reference).

Example: ``TexChecker checker1 { }`` that no material, light or setting refers to.
Fix: delete the block (unsafe fix: a file that includes this one, or a tool that looks the plugin
up by name, may still use it).
"""

from __future__ import annotations

from functools import lru_cache
from typing import Iterator

from ...diagnostics import Severity
from ...parse.scene import Plugin
from ...schema import spec as schema_spec
from ...schema.overlay import GEOMETRY_SOURCES
from ..context import LintContext
from ..rule import Finding, Fix, rule

#: Categories whose plugins exist only as inputs of others, and how messages name them.
INPUT_CATEGORIES = {"TEXTURE": "texture", "BRDF": "BRDF", "MATERIAL": "material", "UVWGEN": "UVW generator"}
#: Geometry sources that are top-level nevertheless (guide 4.3 for the instancers; our reading of
#: the decal and clipper plugins, which have their own transform and no Node slot takes them).
TOP_LEVEL_GEOMETRY = frozenset({"Instancer", "Instancer2", "VRayDecal", "VRayClipper"})
#: Kinds only a Node uses (directly or through other inputs): not checked in a file without Nodes.
OBJECT_KINDS = frozenset({"material", "BRDF", "geometry source"})


def kind(ctx: LintContext, plugin: Plugin) -> str | None:
    """What an input-only plugin is ("texture", "geometry source", ...), or None for top-level ones."""
    return kind_of_type(plugin.type)


@lru_cache(maxsize=None)
def kind_of_type(type_name: str) -> str | None:
    """:func:`kind` for a plugin type (it depends on nothing else)."""
    if type_name in GEOMETRY_SOURCES and type_name not in TOP_LEVEL_GEOMETRY:
        return "geometry source"
    spec = schema_spec(type_name)
    return INPUT_CATEGORIES.get(spec.category) if spec is not None else None


def _remove(ctx: LintContext, plugin: Plugin) -> Fix:
    return Fix(f"remove {plugin.type} {plugin.label}", lambda: ctx.scene.remove(plugin), safe=False,
               plugin=plugin, deletes_plugin=True)


@rule("VR204", "orphan-plugin", Severity.INFO,
      "a texture, BRDF, material, UVW generator or geometry source nothing uses", fix="unsafe")
def check(ctx: LintContext) -> Iterator[Finding]:
    plugins = ctx.plugins()
    kinds = {id(p): kind(ctx, p) for p in plugins}
    roots = [p for p in plugins if kinds[id(p)] is None]
    if not roots:
        return  # a library fragment: its plugins are used by the file that includes it
    has_nodes = any(p.type == "Node" for p in roots)
    # reachability from the top-level plugins
    refs: dict[int, set[str]] = {}
    reached: set[int] = set()
    stack = list(roots)
    while stack:
        p = stack.pop()
        if id(p) in reached:
            continue
        reached.add(id(p))
        refs[id(p)] = ctx.outgoing(p) - {p.label}
        for name in refs[id(p)]:
            target = ctx.scene.get(name)
            if target is not None and id(target) not in reached:
                stack.append(target)
    orphans = [p for p in plugins if id(p) not in reached
               and (has_nodes or kinds[id(p)] not in OBJECT_KINDS)]
    if not orphans:
        return
    users: dict[str, list[str]] = {}
    for p in orphans:
        for name in ctx.outgoing(p) - {p.label}:
            users.setdefault(name, []).append(p.label)
    for p in orphans:
        who = users.get(p.label, [])
        if who:
            listed = ", ".join(f"'{n}'" for n in who[:3]) + (f" and {len(who) - 3} more" if len(who) > 3 else "")
            why = f"only the unused {listed} {'refers' if len(who) == 1 else 'refer'} to it"
        else:
            why = "no plugin refers to it"
        yield ctx.finding(f"{kinds[id(p)]} '{p.label}' ({p.type}) is not used: {why}", p, fix=_remove(ctx, p))
