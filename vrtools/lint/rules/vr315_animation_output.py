"""VR315 animation-output: an animation range that renders nothing, or frames that overwrite each other.

Checks ``SettingsOutput``: ``anim_start`` after ``anim_end`` (an empty range); and an animation
(``anim_end`` after ``anim_start``) saved to an ``img_file`` without a frame number: no ``#`` in the
name and ``img_file_needFrameNumber=0``, so every frame is written to the same file and only the
last one survives. (A ``frames`` list is not read: it may be a payload, and this rule decodes none.)

Why: Farm practice: a sequence must produce one file per frame. V-Ray adds the frame number to
the name when ``img_file_needFrameNumber`` is 1; with 0 it writes the name as given.

Example: ``SettingsOutput { anim_start=1; anim_end=100; img_file="shot.exr"; img_file_needFrameNumber=0; }``.
Fix: set ``img_file_needFrameNumber=1`` (unsafe fix: file names change) or put ``#`` frame digits in
the name.
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ..context import LintContext
from ..rule import Finding, rule
from ._plain import number, text


@rule("VR315", "animation-output", Severity.WARNING, "an empty animation range, or frames overwriting one file",
      fix="unsafe")
def check(ctx: LintContext) -> Iterator[Finding]:
    for p in ctx.plugins("SettingsOutput"):
        start, end = number(ctx.stored(p, "anim_start")), number(ctx.stored(p, "anim_end"))
        if start is not None and end is not None and start > end:
            yield ctx.finding(f"'SettingsOutput.anim_start' ({start:g}) is after 'anim_end' ({end:g}): the "
                              "animation range is empty; expected start <= end", p, "anim_start")
            continue
        animated = start is not None and end is not None and end > start
        name = text(ctx.stored(p, "img_file")) or ""
        if animated and name.strip() and "#" not in name and number(ctx.value(p, "img_file_needFrameNumber")) == 0:
            yield ctx.finding(f"the animation is saved to '{name}' without a frame number "
                              "('img_file_needFrameNumber' is 0, no '#' in the name): every frame overwrites the "
                              "last; expected img_file_needFrameNumber=1", p, "img_file",
                              fix=ctx.set_fix(p, "img_file_needFrameNumber", 1, safe=False))
