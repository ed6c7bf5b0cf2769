"""VR304 color-mapping-not-linear: SettingsColorMapping is not set up for linear workflow.

Finds each ``SettingsColorMapping`` whose ``type``, ``dark_mult``, ``bright_mult``, ``gamma``,
``adaptation_only`` or ``linearWorkflow`` differ from the guide's values for new scenes (type 6,
multipliers 1, gamma 2.2, adaptation_only 2, linearWorkflow 0; left-out parameters count with
their plugin defaults: type 0, gamma 1, adaptation_only 0): one finding per plugin, listing every
difference. Silent when the output is provably linear (type 0 with both multipliers 1, gamma 1 or
``adaptation_only=2``, ``linearWorkflow`` 0: nothing is mapped, the image is the linear render).
The recommended values come from the schema overlay (``RECOMMENDED``). A scene without any
``SettingsColorMapping`` renders with the plugin defaults, which map nothing: not reported.

Why: "In order for V-Ray to perform mathematically correct calculations, input and output color
data should be linear", converted for display only (guide 6.8.1), with the values of guide 6.8:
``adaptation_only=2`` applies the color mapping without baking the gamma into the image, and
``linearWorkflow`` exists only for old scenes "and should not be set to 1, despite its
misleading name". A dark/bright multiplier other than 1 rescales the image.

Example: ``SettingsColorMapping { gamma=1.8; adaptation_only=0; }``.
Fix: set every listed parameter to the guide's value (one unsafe fix: the image looks different).
"""

from __future__ import annotations

from typing import Iterator

from ...diagnostics import Severity
from ..context import LintContext
from ...parse.scene import Plugin
from ..rule import Finding, Fix, rule
from ._settings import is_ref, numbers, recommendation, shown

PLUGIN = "SettingsColorMapping"
#: The parameters compared with the guide, in the order messages list them.
PARAMS = ("type", "dark_mult", "bright_mult", "gamma", "adaptation_only", "linearWorkflow")
LINEAR_TYPE = 0


def _single(ctx: LintContext, p: Plugin, param: str) -> float | None:
    """The parameter's value when it is one plain number (the schema default when left out);
    None when animated differently over time or textured."""
    value = ctx.value(p, param)
    if is_ref(value):
        return None
    values = set(numbers(value))
    return values.pop() if len(values) == 1 else None


def provably_linear(v: dict[str, float | None]) -> bool:
    """Nothing is mapped: a linear type, unit multipliers, no gamma baked in, no legacy workflow."""
    return (v["type"] == LINEAR_TYPE and v["dark_mult"] == 1 and v["bright_mult"] == 1
            and (v["gamma"] == 1 or v["adaptation_only"] == 2) and v["linearWorkflow"] == 0)


def _target(param: str) -> float | int:
    r = recommendation(PLUGIN, param)
    return r.value if param in ("gamma", "dark_mult", "bright_mult") else int(r.value)  # type: ignore[arg-type]


@rule("VR304", "color-mapping-not-linear", Severity.WARNING,
      "SettingsColorMapping is not set up for linear workflow", fix="unsafe")
def check(ctx: LintContext) -> Iterator[Finding]:
    for p in ctx.plugins(PLUGIN):
        values = {param: _single(ctx, p, param) for param in PARAMS}
        if all(v is not None for v in values.values()) and provably_linear(values):
            continue
        bad = [param for param in PARAMS if values[param] is not None
               and not recommendation(PLUGIN, param).accepts(values[param])]
        if not bad:
            continue
        listed = ", ".join(f"'{param}' {shown(p, param)[3:]} (guide: {recommendation(PLUGIN, param).describe()})"
                           for param in bad)
        where = next((param for param in bad if param in p), None)
        yield ctx.finding(f"'{PLUGIN}' differs from the guide's linear-workflow values: {listed}", p, where,
                          fix=_set_fix(p, bad))


def _set_fix(p: Plugin, params: list[str]) -> Fix:
    targets = {param: _target(param) for param in params}

    def apply() -> None:
        for param, value in targets.items():
            p[param] = value
    text = ", ".join(f"{param}={value:g}" for param, value in targets.items())
    return Fix(f"set {p.label} {text}", apply, safe=False, plugin=p, value=text)

