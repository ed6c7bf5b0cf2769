"""VR402 stereo-resolution: a stereo panorama without the doubled image size.

Finds stereo renders (a ``VRayStereoscopicSettings`` plugin, or a render ``RenderView`` with
``stereo_on`` 1 or 2) of both eyes whose ``SettingsOutput`` ``img_width`` x ``img_height`` is not
the doubled size. It only decides where the camera type fixes the mono aspect: a spherical
panorama of the whole sphere (``SettingsCamera`` type 9 with fov 2*pi and height 180: 2:1 mono,
4:1 side-by-side) and a cubic panorama (type 10: 6:1 mono, 12:1 side-by-side). Top-bottom
layouts double the height instead (1:1 and 3:1). Not reported when
``VRayStereoscopicSettings.adjust_resolution`` is 1 (V-Ray then sizes the image itself), when
only one eye is rendered, with non-square pixels, or when the camera overrides the resolution.

Why: The guide (6.9) says "remember to set a double horizontal resolution for stereo": the left
half of the image is the left eye and the right half the right eye, so at the mono size each eye
gets half the pixels and the panorama comes out squeezed.

Example: ``SettingsCamera { type=9; fov=6.283185; height=180; }``,
``VRayStereoscopicSettings {}`` and ``SettingsOutput { img_width=2048; img_height=1024; }``.
Fix: render at 4096x1024 (set the resolution where the scene is made: the guide (6.1) advises
against editing ``SettingsOutput`` directly, so there is no automatic fix).
"""

from __future__ import annotations

from fractions import Fraction
from typing import Iterator

from ...diagnostics import Severity
from ..context import LintContext
from ..rule import Finding, rule
from ._camera import flag, image_size, mono_aspect, ratio_text, same_ratio, stereo


@rule("VR402", "stereo-resolution", Severity.ERROR,
      "a stereo panorama is not rendered at double the mono resolution")
def check(ctx: LintContext) -> Iterator[Finding]:
    st = stereo(ctx)
    if st is None or not st.both_views or st.adjusts_resolution:
        return
    mono = mono_aspect(ctx)
    size = image_size(ctx)
    if mono is None or size is None:
        return
    ratio, what = mono
    out, w, h = size
    want = Fraction(ratio, 2) if st.top_bottom else Fraction(ratio * 2)
    if same_ratio(w, h, want.numerator, want.denominator):
        return
    layout = "top-bottom" if st.top_bottom else "side-by-side"
    if st.top_bottom:
        target = f"{w}x{round(w * want.denominator / want.numerator)}"
    else:
        target = f"{round(h * want)}x{h}"
    on = f"'{st.plugin.type}.{st.param}'={flag(ctx, st.plugin, st.param)}" if st.param else f"'{st.plugin.type}'"
    yield ctx.finding(f"stereo {what} ({on}) renders at {w}x{h} ({ratio_text(w, h)}): {layout} stereo "
                      f"needs {want.numerator}:{want.denominator}, e.g. {target} ({ratio}:1 for each eye)",
                      out, "img_width")
