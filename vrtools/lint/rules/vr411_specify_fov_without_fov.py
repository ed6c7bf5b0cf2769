"""VR411 specify-fov-without-fov: CameraPhysical.specify_fov=1 with no fov in the file.

Finds a ``CameraPhysical`` with ``specify_fov`` 1 whose ``fov`` is not written in the file.

Why: The guide (6.7) says "To use the value set here, also set ``specify_fov=1``": with
``specify_fov`` on and no ``fov``, V-Ray renders with the plugin default of 1.5708 (90 degrees)
instead of the field of view of ``RenderView`` and ``SettingsCamera``.

Example: ``CameraPhysical { specify_fov=1; focal_length=40; }``.
Fix: write the intended ``fov`` (radians), or set ``specify_fov=0`` to use RenderView's.
"""

from __future__ import annotations

import math
from typing import Iterator

from ...diagnostics import Severity
from ...parse.values import first_key
from ..context import LintContext
from ..rule import Finding, rule
from ._camera import flag, fmt, main_view, number


@rule("VR411", "specify-fov-without-fov", Severity.WARNING,
      "CameraPhysical.specify_fov=1 without a fov in the file")
def check(ctx: LintContext) -> Iterator[Finding]:
    for cam in ctx.plugins("CameraPhysical"):
        if flag(ctx, cam, "specify_fov") == 0 or ctx.is_set(cam, "fov"):
            continue
        default = number(first_key(ctx.value(cam, "fov")))
        used = f" ({fmt(default)}, {fmt(math.degrees(default))} degrees)" if default is not None else ""
        view = main_view(ctx)
        theirs = ""
        if view is not None:
            fov = number(first_key(ctx.value(view, "fov")))
            if fov is not None:
                theirs = f" instead of the 'RenderView' fov {fmt(fov)}"
        yield ctx.finding(f"'CameraPhysical.specify_fov' is 1 but 'fov' is not set: V-Ray uses the default "
                          f"fov{used}{theirs}; set 'fov' or 'specify_fov=0'", cam, "specify_fov")
