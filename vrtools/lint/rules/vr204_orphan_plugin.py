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

from typing import Iterator

from ...diagnostics import Severity
from ...parse.scene import Plugin
from ..context import LintContext
from ..rule import Finding, Fix, rule
from ._usage import kind_of_type, unused_plugins


def kind(ctx: LintContext, plugin: Plugin) -> str | None:
    """What an input-only plugin is ("texture", "geometry source", ...), or None for top-level ones."""
    return kind_of_type(plugin.type)


def _remove(ctx: LintContext, plugin: Plugin) -> Fix:
    return Fix(f"remove {plugin.type} {plugin.label}", lambda: ctx.scene.remove(plugin), safe=False,
               plugin=plugin, deletes_plugin=True)


@rule("VR204", "orphan-plugin", Severity.INFO,
      "a texture, BRDF, material, UVW generator or geometry source nothing uses", fix="unsafe")
def check(ctx: LintContext) -> Iterator[Finding]:
    orphans = unused_plugins(ctx)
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
        yield ctx.finding(f"{kind_of_type(p.type)} '{p.label}' ({p.type}) is not used: {why}", p, fix=_remove(ctx, p))
