"""VR401 stereo-order: VRayStereoscopicSettings defined before SettingsCamera or SettingsOutput.

Finds a ``VRayStereoscopicSettings`` plugin that comes, in file order, before the
``SettingsCamera`` or the ``SettingsOutput`` plugin. A plugin defined by several blocks counts at
its first block; across ``#include`` files the order is the order V-Ray reads them in (each
included file where its ``#include`` line stands).

Why: The guide (6.9, stereo rendering) says the plugin "has to be created after
``SettingsCamera`` and ``SettingsOutput`` or it won't work!": the render comes out mono.

Example: ``VRayStereoscopicSettings { eye_distance=6.5; }`` at the top of the file, then
``SettingsCamera { type=9; }`` and ``SettingsOutput { img_width=4096; }``.
Fix: move the ``VRayStereoscopicSettings`` block below both settings blocks (by hand: blocks
cannot be moved by the linter).
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ..context import LintContext
from ..rule import Finding, rule
from ._camera import where


@rule("VR401", "stereo-order", Severity.ERROR,
      "VRayStereoscopicSettings is defined before SettingsCamera or SettingsOutput")
def check(ctx: LintContext) -> Iterator[Finding]:
    order = {id(p): i for i, p in enumerate(ctx.plugins())}
    for stereo in ctx.plugins("VRayStereoscopicSettings"):
        later = []
        for type_name in ("SettingsCamera", "SettingsOutput"):
            after = [p for p in ctx.plugins(type_name) if order[id(p)] > order[id(stereo)]]
            if after:
                later.append(f"'{type_name}' ({where(after[0], stereo)})")
        if later:
            yield ctx.finding(f"'VRayStereoscopicSettings' is defined before {' and '.join(later)}: "
                              "it has to come after 'SettingsCamera' and 'SettingsOutput' or stereo "
                              "rendering will not work", stereo)
