"""How many samples a pixel gets, when a render stops, and how samples are filtered: the scene's own
settings (SettingsImageSampler, SettingsDMCSampler, SettingsRTEngine, SettingsOutput's region,
the ``Filter*`` plugins) mapped onto this renderer, and the command line's overrides.

The mapping, its approximations and the reasons are documented in docs/render-sampling.md. In
short: V-Ray's subdivs are squared into samples per pixel (``dmc_maxSubdivs = 4``: 16 samples);
a noise threshold stops sampling a pixel once the standard error of its mean, measured in a
square-root (display-like) space, is below it (:func:`vrtools.render.film.Film.noise`); a render
whose settings never stop (V-Ray's "render until stopped") is refused unless the caller gives a
limit. Filters are applied by filter importance sampling: each sample's position in its pixel is
drawn from the filter kernel (negative lobes as samples of negative weight), which converges to
the image a filter of that kernel reconstructs, without splatting samples into neighbouring pixels
(so every pixel's estimate depends on its own samples only).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Callable

import numpy as np

from .codes import APPROXIMATED, BAD_VALUE, INCOMPLETE_SCENE, UNSUPPORTED_PARAMETER, UNSUPPORTED_PLUGIN, Warnings

DEFAULT_SPP = 64
"""Samples per pixel when neither the caller nor the scene says (no SettingsImageSampler and no
SettingsRTEngine): V-Ray would take its plugin defaults (the fixed sampler at 1 subdivision, 1
sample per pixel), which makes no useful validation image."""

MIN_NOISE_SAMPLES = 16
"""Samples a pixel takes before its noise is first judged, when SettingsDMCSampler does not say
(``adaptive_min_samples``, whose schema default is 16 too)."""

MIN_NOISE_FLOOR = 4
"""Never judge a pixel's noise on fewer samples than this: a variance estimated from 1-3 samples
stops pixels that happen to agree (a 2-sample estimate is 0 one time in ~4 on a 50% pixel)."""

FILTERS = ("FilterBox", "FilterArea", "FilterTriangle", "FilterGaussian", "FilterLanczos", "FilterSinc",
           "FilterCatmullRom", "FilterMitNet", "FilterCookVariable")


class EndlessRender(ValueError):
    """The scene's sampling settings never stop (V-Ray renders until someone stops it) and the
    caller gave no limit."""


@dataclass(frozen=True)
class Sampling:
    """When sampling stops. ``min_spp`` passes over every pixel first; then, with a
    ``noise_threshold``, a pixel whose noise is below it stops (judged first after ``first_check``
    passes); the render stops at ``max_spp`` passes (None: no cap), after ``time_limit`` seconds
    or when no pixel is left. ``sources`` names, for each of ``max_spp``, ``noise_threshold`` and
    ``time_limit``, the setting it came from (the summary says which one stopped the render)."""

    min_spp: int = 1
    max_spp: int | None = DEFAULT_SPP
    noise_threshold: float | None = None
    time_limit: float | None = None
    first_check: int = MIN_NOISE_SAMPLES
    origin: str = "default"          # "command line", "default" or the settings plugin followed
    sources: dict[str, str] = field(default_factory=dict)

    @property
    def endless(self) -> bool:
        return self.max_spp is None and self.noise_threshold is None and self.time_limit is None

    @property
    def adaptive(self) -> bool:
        return self.noise_threshold is not None

    def check_at(self) -> int:
        """The pass count after which noise is first judged (at least min_spp, never past max_spp)."""
        k = max(self.first_check, self.min_spp, MIN_NOISE_FLOOR)
        return k if self.max_spp is None else min(k, self.max_spp)

    def source(self, key: str) -> str:
        """What set ``key`` (``max_spp``, ``noise_threshold``, ``time_limit``), for the summary."""
        return self.sources.get(key, key)

    def describe(self) -> str:
        """One line: the limits and where they come from."""
        parts = [f"min {self.min_spp} spp" if self.min_spp > 1 else ""]
        parts.append(f"max {self.max_spp} spp" if self.max_spp is not None else "no spp cap")
        if self.noise_threshold is not None:
            parts.append(f"noise threshold {self.noise_threshold:g}")
        if self.time_limit is not None:
            parts.append(f"time limit {self.time_limit:g} s")
        return f"{', '.join(p for p in parts if p)} ({self.origin})"


def command_line(spp: int | None = None, time_limit: float | None = None, noise_threshold: float | None = None,
                 min_spp: int | None = None, base: Sampling | None = None) -> Sampling | None:
    """The caller's limits, which replace the scene's stop conditions as a whole (None when the
    caller gives none): ``spp`` caps the samples per pixel (exactly ``spp`` without a threshold),
    ``time_limit`` in seconds, ``noise_threshold`` as the scene's thresholds mean it, ``min_spp``
    before a pixel may stop. With only ``min_spp`` the scene's other settings (``base``) stay."""
    if spp is None and time_limit is None and noise_threshold is None:
        if min_spp is None:
            return None
        b = base or Sampling()
        return replace(b, min_spp=min_spp, sources={**b.sources, "min_spp": f"--min-spp {min_spp}"})
    for name, value in (("spp", spp), ("min_spp", min_spp)):
        if value is not None and value < 1:
            raise ValueError(f"{name} must be >= 1, not {value}")
    if time_limit is not None and not (math.isfinite(time_limit) and time_limit > 0):
        raise ValueError(f"time limit must be a positive number of seconds, not {time_limit}")
    if noise_threshold is not None and not (math.isfinite(noise_threshold) and noise_threshold > 0):
        raise ValueError(f"noise threshold must be a positive number, not {noise_threshold}")
    sources = {}
    if spp is not None:
        sources["max_spp"] = f"--spp {spp}"
    if time_limit is not None:
        sources["time_limit"] = f"--time {time_limit:g}"
    if noise_threshold is not None:
        sources["noise_threshold"] = f"--noise-threshold {noise_threshold:g}"
    first = base.first_check if base is not None else MIN_NOISE_SAMPLES
    lo = min_spp or 1
    if spp is not None:
        lo = min(lo, spp)
    return Sampling(min_spp=lo, max_spp=spp, noise_threshold=noise_threshold, time_limit=time_limit,
                    first_check=first, origin="command line", sources=sources)


def _label(p: Any) -> str:
    """``Type name``, or ``Type`` alone for an unnamed settings block (``SettingsOutput { ... }``)."""
    return f"{p.type} {p.name}" if p.name is not None else p.type


def _first(scene: Any, kind: str, w: Warnings) -> Any:
    found = scene.of_type(kind)
    if len(found) > 1:
        w.add(INCOMPLETE_SCENE, found[0], f"{kind}: {len(found)} of them; using the first, {found[0].label}")
    return found[0] if found else None


def scene_sampling(scene: Any, w: Warnings, *, rt_engine: bool = False) -> Sampling:
    """The scene's own stop conditions: SettingsImageSampler (V-Ray's production samplers, what V-Ray
    Standalone renders with by default), or SettingsRTEngine's with ``rt_engine`` (V-Ray's
    ``-rtEngine``) or when the scene has no SettingsImageSampler; the default (DEFAULT_SPP) when it
    has neither. SettingsDMCSampler's ``adaptive_min_samples`` sets when noise is first judged."""
    dmc = _first(scene, "SettingsDMCSampler", w)
    first = MIN_NOISE_SAMPLES
    if dmc is not None:
        dv = w.view(dmc)
        first = max(dv.integer("adaptive_min_samples", MIN_NOISE_SAMPLES), 1)
        mult = dv.number("subdivs_mult", 1.0)
        if abs(mult - 1.0) > 1e-9:
            w.add(UNSUPPORTED_PARAMETER, dmc, f"{_label(dmc)}: subdivs_mult={mult:g} is not applied "
                  "(it scales lights' and materials' local subdivs, which a path tracer taking one path per pixel "
                  "sample does not have; V-Ray does not apply it to the image sampler's subdivs)", "subdivs_mult")
    ims = _first(scene, "SettingsImageSampler", w)
    rt = _first(scene, "SettingsRTEngine", w)
    if rt_engine and rt is None:
        w.add(INCOMPLETE_SCENE, None, "scene: no SettingsRTEngine to follow (RT engine asked for); following "
              + ("SettingsImageSampler" if ims is not None else f"the default {DEFAULT_SPP} spp"))
    if ims is not None and not (rt_engine and rt is not None):
        return _image_sampler(ims, w, first)
    if rt is not None:
        return _rt_engine(rt, w, first)
    return Sampling(max_spp=DEFAULT_SPP, first_check=first, origin="default: the scene has no SettingsImageSampler",
                    sources={"max_spp": f"the default {DEFAULT_SPP} spp (the scene has no SettingsImageSampler)"})


def _minutes(v: Any, name: str) -> float | None:
    t = v.number(name, 0.0)
    return t * 60.0 if t > 0 else None


def _image_sampler(p: Any, w: Warnings, first: int) -> Sampling:
    v = w.view(p)
    kind = v.integer("type", 0)
    label = _label(p)
    if kind not in (0, 1, 2, 3):
        w.add(BAD_VALUE, p, f"{label}: type {kind} is not a V-Ray image sampler (0-3); using 1 (adaptive)", "type")
        kind = 1

    def sub(name: str, fallback: int, lo: int) -> int:
        n = v.integer(name, fallback)
        if n < lo:
            w.add(BAD_VALUE, p, f"{label}: '{name}' = {n} is below {lo}; using {lo}", name)
            return lo
        return n

    def thresh(name: str, fallback: float) -> float | None:
        t = v.number(name, fallback)
        if t < 0:
            w.add(BAD_VALUE, p, f"{label}: '{name}' = {t:g} is negative; using 0 (no threshold)", name)
        return t if t > 0 else None

    if kind == 0:
        n = sub("fixed_subdivs", 1, 1)
        return Sampling(min_spp=n * n, max_spp=n * n, first_check=first, origin=f"{label} (fixed)",
                        sources={"max_spp": f"{label}.fixed_subdivs={n} ({n * n} spp)"})
    if kind == 2:
        lo, hi = v.integer("subdivision_minRate", -1), v.integer("subdivision_maxRate", 2)
        t = thresh("subdivision_threshold", 0.15)
        spp_lo, spp_hi = 4 ** max(lo, 0), 4 ** max(hi, 0, lo)
        w.add(APPROXIMATED, p, f"{label}: the deprecated adaptive subdivision sampler (type 2) is rendered as the "
              f"adaptive sampler with {spp_lo}-{spp_hi} spp (4^rate) and subdivision_threshold as its noise threshold",
              "type")
        return Sampling(min_spp=spp_lo, max_spp=spp_hi, noise_threshold=t, first_check=first,
                        origin=f"{label} (adaptive subdivision)",
                        sources={"max_spp": f"{label}.subdivision_maxRate={hi} ({spp_hi} spp)",
                                 "noise_threshold": f"{label}.subdivision_threshold={t or 0:g}"})
    if kind == 1:
        lo, hi = sub("dmc_minSubdivs", 1, 1), sub("dmc_maxSubdivs", 4, 1)
        if hi < lo:
            w.add(BAD_VALUE, p, f"{label}: dmc_maxSubdivs {hi} is below dmc_minSubdivs {lo}; using {lo}",
                  "dmc_maxSubdivs")
            hi = lo
        t = thresh("dmc_threshold", 0.01)
        return Sampling(min_spp=lo * lo, max_spp=hi * hi, noise_threshold=t, first_check=first,
                        origin=f"{label} (adaptive)",
                        sources={"max_spp": f"{label}.dmc_maxSubdivs={hi} ({hi * hi} spp)",
                                 "noise_threshold": f"{label}.dmc_threshold={t or 0:g}"})
    # progressive: max subdivs 0, threshold 0 and time 0 each mean "no limit"
    lo, hi = sub("progressive_minSubdivs", 1, 0), sub("progressive_maxSubdivs", 4, 0)
    lo = max(lo, 1)
    if hi and hi < lo:
        w.add(BAD_VALUE, p, f"{label}: progressive_maxSubdivs {hi} is below progressive_minSubdivs {lo}; using {lo}",
              "progressive_maxSubdivs")
        hi = lo
    t = thresh("progressive_threshold", 0.01)
    tl = _minutes(v, "progressive_maxTime")
    srcs = {"max_spp": f"{label}.progressive_maxSubdivs={hi} ({hi * hi} spp)",
            "noise_threshold": f"{label}.progressive_threshold={t or 0:g}",
            "time_limit": f"{label}.progressive_maxTime={(tl or 0) / 60:g} min"}
    s = Sampling(min_spp=lo * lo, max_spp=hi * hi if hi else None, noise_threshold=t, time_limit=tl,
                 first_check=first, origin=f"{label} (progressive)", sources=srcs)
    if s.endless:
        s = replace(s, origin=f"{label} (progressive): progressive_maxSubdivs=0, progressive_threshold=0 and "
                    "progressive_maxTime=0")
    return s


def _rt_engine(p: Any, w: Warnings, first: int) -> Sampling:
    v = w.view(p)
    label = _label(p)
    n = v.integer("max_sample_level", 10000)
    t = v.number("noise_threshold", 0.001)
    tl = _minutes(v, "max_render_time")
    srcs = {"max_spp": f"{label}.max_sample_level={n}", "noise_threshold": f"{label}.noise_threshold={t:g}",
            "time_limit": f"{label}.max_render_time={(tl or 0) / 60:g} min"}
    s = Sampling(min_spp=1, max_spp=n if n > 0 else None, noise_threshold=t if t > 0 else None, time_limit=tl,
                 first_check=first, origin=f"{label} (RT engine)", sources=srcs)
    if s.endless:
        s = replace(s, origin=f"{label} (RT engine): max_sample_level=0, noise_threshold=0 and max_render_time=0")
    return s


def refuse_endless(s: Sampling) -> None:
    """Raise :class:`EndlessRender` when ``s`` never stops."""
    if s.endless:
        raise EndlessRender(f"the scene's sampling never stops ({s.origin}: V-Ray renders until it is stopped); "
                            "give a limit with --spp or --time")


# ------------------------------------------------------------------------------------------ region

def output_region(scene: Any, w: Warnings, width: int, height: int) -> tuple[int, int, int, int] | None:
    """SettingsOutput's render region (``rgn_left/top/width/height``, else ``r_*``) as pixel bounds
    (x0, y0, x1, y1) of a ``width`` x ``height`` image, scaled when the image size was overridden;
    None when it covers the whole image or is not written."""
    outs = scene.of_type("SettingsOutput")
    if not outs:
        return None
    p = outs[0]
    v = w.view(p)
    names = None
    for keys in (("rgn_left", "rgn_top", "rgn_width", "rgn_height"), ("r_left", "r_top", "r_width", "r_height")):
        if all(k in v for k in keys):
            names = keys
            break
    if names is None:
        return None
    sw, sh = v.integer("img_width", 640), v.integer("img_height", 480)
    if sw <= 0 or sh <= 0:
        return None
    left, top, rw, rh = (min(max(v.number(k, 0.0), -1e9), 1e9) for k in names)   # no overflow below
    sx, sy = width / sw, height / sh
    x0, y0 = int(math.floor(left * sx + 1e-9)), int(math.floor(top * sy + 1e-9))
    x1, y1 = int(math.ceil((left + rw) * sx - 1e-9)), int(math.ceil((top + rh) * sy - 1e-9))
    x0, y0, x1, y1 = max(0, x0), max(0, y0), min(width, x1), min(height, y1)
    if x1 <= x0 or y1 <= y0:
        w.add(BAD_VALUE, p, f"{_label(p)}: the region {names[0]}={left:g}, {names[1]}={top:g}, "
              f"{names[2]}={rw:g}, {names[3]}={rh:g} is empty inside the {sw}x{sh} image; rendering the whole image",
              names[0])
        return None
    if (x0, y0, x1, y1) == (0, 0, width, height):
        return None
    return x0, y0, x1, y1


# ------------------------------------------------------------------------------------------ filters

Kernel = Callable[[np.ndarray], np.ndarray]


def _mitchell(b: float, c: float) -> Kernel:
    def k(x: np.ndarray) -> np.ndarray:
        x = np.abs(x)
        x2, x3 = x * x, x * x * x
        near = (12 - 9 * b - 6 * c) * x3 + (-18 + 12 * b + 6 * c) * x2 + (6 - 2 * b)
        far = (-b - 6 * c) * x3 + (6 * b + 30 * c) * x2 + (-12 * b - 48 * c) * x + (8 * b + 24 * c)
        return np.where(x < 1, near, np.where(x < 2, far, 0.0)) / 6.0
    return k


@dataclass
class PixelFilter:
    """A pixel filter applied by importance sampling: :meth:`sample` maps [0, 1)^2 to a position in
    the pixel (0.5, 0.5 is its centre; the support may reach into the neighbours) and the sample's
    weight (None: every weight is 1, the kernel is non-negative). The weights' expectation is 1,
    so a pixel's mean of weighted samples converges to the normalised filter's value there."""

    name: str
    radius: float
    shape: str                      # "box", "disk" or "separable"
    kernel: Kernel | None = None    # 1-D kernel of a separable filter
    _table: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
    _scale: float = 1.0             # (integral |k| / integral k) ^ 2: the magnitude of a weight
    negative: bool = False
    integral: float = 1.0           # integral of the 1-D kernel (a separable filter's)

    def __post_init__(self) -> None:
        if self.shape == "separable":
            assert self.kernel is not None
            x = np.linspace(-self.radius, self.radius, 4097)
            k = self.kernel(x)
            a = np.abs(k)
            cdf = np.concatenate([[0.0], np.cumsum(0.5 * (a[1:] + a[:-1]) * np.diff(x))])
            signed = float(np.sum(0.5 * (k[1:] + k[:-1]) * np.diff(x)))
            total = float(cdf[-1])
            self.negative = bool((k < -1e-12).any())
            self.integral = signed
            self._scale = (total / signed) ** 2 if self.negative and signed > 0 else 1.0
            self._table = (x, cdf / max(total, 1e-300), k)

    def _axis(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        assert self._table is not None
        x, cdf, k = self._table
        off = np.interp(u, cdf, x)
        return off, np.sign(np.interp(off, x, k))

    def sample(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """(positions (n, 2) in pixel units around 0.5, weights (n,) or None) for u (n, 2) in [0, 1)^2."""
        if self.shape == "box":
            return 0.5 + (2.0 * u - 1.0) * self.radius, None
        if self.shape == "disk":
            from .camera import concentric_disk
            return 0.5 + concentric_disk(u) * self.radius, None
        ox, sx = self._axis(u[:, 0])
        oy, sy = self._axis(u[:, 1])
        pos = np.stack([0.5 + ox, 0.5 + oy], axis=1)
        return pos, (sx * sy * self._scale if self.negative else None)


def scene_filter(scene: Any, w: Warnings) -> PixelFilter | None:
    """The scene's image filter plugin (the first ``Filter*``; V-Ray uses one), or None: V-Ray's
    built-in 1-pixel box (samples uniform over their pixel), which is also what a scene without a
    filter plugin renders with. Box and Area are exactly the guide's definitions; the other
    kernels are the standard ones (warned: V-Ray does not publish its own)."""
    found = [p for p in scene.of_type(*FILTERS)]
    for p in scene.of_type("SettingsImageFilter"):
        if w.view(p).flag("on", 0):
            w.add(UNSUPPORTED_PLUGIN, p, f"{_label(p)}: deprecated (the guide says to use a Filter* "
                  "plugin instead); it is ignored" + (f" in favour of {found[0].type} {found[0].name}" if found else
                                                      "; samples are box-filtered over their pixel"))
    if not found:
        return None
    p = found[0]
    if len(found) > 1:
        w.add(INCOMPLETE_SCENE, p, f"{_label(p)}: {len(found)} image filter plugins (V-Ray uses one); using "
              "the first")
    v = w.view(p)
    defaults = {"FilterBox": 1.5, "FilterArea": 1.5, "FilterTriangle": 1.5, "FilterGaussian": 3.0,
                "FilterLanczos": 1.5, "FilterSinc": 4.0, "FilterCatmullRom": 2.0, "FilterMitNet": 4.0,
                "FilterCookVariable": 3.0}
    fallback = defaults[p.type]
    r = fallback if p.type == "FilterCatmullRom" else v.number("size", fallback)
    if not r > 0:
        w.add(BAD_VALUE, p, f"{_label(p)}: 'size' = {r:g} is not positive; using {fallback:g}", "size")
        r = fallback
    if r > 16:
        w.add(BAD_VALUE, p, f"{_label(p)}: 'size' = {r:g} pixels is implausibly large; using 16", "size")
        r = 16.0
    label = _label(p)
    if p.type == "FilterBox":
        return PixelFilter(label, r, "box")
    if p.type == "FilterArea":
        return PixelFilter(label, r, "disk")
    note = ""
    if p.type == "FilterTriangle":
        kern: Kernel = lambda x: np.maximum(0.0, 1.0 - np.abs(x) / r)   # noqa: E731
        note = f"a separable tent of radius {r:g} px"
    elif p.type in ("FilterGaussian", "FilterCookVariable"):
        sigma = r / 3.0
        edge = math.exp(-0.5 * (r / sigma) ** 2)
        kern = lambda x: np.maximum(np.exp(-0.5 * (x / sigma) ** 2) - edge, 0.0)   # noqa: E731
        note = f"a separable Gaussian of radius {r:g} px (sigma = size / 3, less its value at the edge)"
        if p.type == "FilterCookVariable":
            note = "Cook's variable filter as " + note
    elif p.type == "FilterLanczos":
        kern = lambda x: np.where(np.abs(x) < r, np.sinc(x) * np.sinc(x / r), 0.0)   # noqa: E731
        note = f"a separable Lanczos sinc(x) sinc(x / a), a = size = {r:g} px"
    elif p.type == "FilterSinc":
        kern = lambda x: np.where(np.abs(x) < r, np.sinc(x), 0.0)   # noqa: E731
        note = f"a separable sinc truncated at size = {r:g} px"
    elif p.type == "FilterCatmullRom":
        mk = _mitchell(0.0, 0.5)
        kern = mk
        note = "the separable Catmull-Rom cubic (Mitchell-Netravali B = 0, C = 0.5) of radius 2 px"
    else:   # FilterMitNet
        b, c = v.number("blur", 1.0 / 3.0), v.number("ringing", 1.0 / 3.0)
        mk = _mitchell(b, c)
        kern = lambda x: mk(x * (2.0 / r))   # noqa: E731
        note = f"the separable Mitchell-Netravali cubic B = blur = {b:g}, C = ringing = {c:g}, radius size = {r:g} px"
    f = PixelFilter(label, r, "separable", kern)
    if not f.integral > 0:
        w.add(BAD_VALUE, p, f"{label}: the kernel integrates to zero or less; samples are box-filtered over their "
              "pixel")
        return None
    w.add(APPROXIMATED, p, f"{label}: applied as {note} by filter importance sampling (V-Ray does not publish its "
          "kernel)" + ("; negative lobes as negative-weight samples" if f.negative else ""))
    return f


__all__ = ["DEFAULT_SPP", "EndlessRender", "FILTERS", "MIN_NOISE_SAMPLES", "PixelFilter", "Sampling", "command_line",
           "output_region", "refuse_endless", "scene_filter", "scene_sampling"]
