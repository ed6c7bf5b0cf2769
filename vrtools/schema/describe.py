"""Plain-data views of specs for ``vrtool schema`` (text like plgparams, and JSON)."""

from __future__ import annotations

from typing import Any

from ..parse.writer import format_float32, format_value
from .spec import ParamSpec, PluginSpec


def default_text(p: ParamSpec) -> str:
    if p.default is None:
        return "-"
    if isinstance(p.default, float):
        return format_float32(p.default)
    try:
        return format_value(p.default)
    except (TypeError, ValueError):
        return repr(p.default)


def range_text(p: ParamSpec) -> str:
    parts = []
    if p.min is not None or p.max is not None:
        lo = "" if p.min is None else f"{p.min:g}"
        hi = "" if p.max is None else f"{p.max:g}"
        parts.append(f"[{lo}, {hi}]")
    if p.soft_min is not None or p.soft_max is not None:
        lo = "" if p.soft_min is None else f"{p.soft_min:g}"
        hi = "" if p.soft_max is None else f"{p.soft_max:g}"
        parts.append(f"soft [{lo}, {hi}]")
    return " ".join(parts)


def param_dict(p: ParamSpec) -> dict[str, Any]:
    d: dict[str, Any] = {"name": p.name, "type": p.type, "default": default_text(p)}
    if p.enum:
        d["enum"] = [{"value": v, "label": label} for v, label in p.enum]
    for key in ("min", "max", "soft_min", "soft_max", "unit"):
        if getattr(p, key) is not None:
            d[key] = getattr(p, key)
    if p.is_file:
        d["file"] = True
    if p.sentinels:
        d["special_values"] = {str(v): meaning for v, meaning in p.sentinels}
    if p.exporter_written:
        d["not_in_facts"] = True
    return d


def plugin_dict(s: PluginSpec) -> dict[str, Any]:
    d: dict[str, Any] = {"name": s.name, "category": s.category, "current": s.current,
                         "singleton": s.singleton, "params": [param_dict(p) for p in s.params.values()],
                         "outputs": [{"name": k, "type": v} for k, v in s.outputs.items()]}
    dep = s.deprecation
    if dep is not None:
        d["deprecated"] = {"reason": dep.reason, "instead": dep.instead}
    if not s.params_known:
        d["params_known"] = False
        d["note"] = s.note
    return d


def plugin_text(s: PluginSpec) -> list[str]:
    flags = [s.category, "current" if s.current else "legacy"]
    if s.singleton:
        flags.append("singleton")
    lines = [f"{s.name} ({', '.join(flags)})"]
    dep = s.deprecation
    if dep is not None:
        lines.append(f"  deprecated: {dep.reason}; use {dep.instead}")
    if not s.params_known:
        lines.append(f"  parameters not known: {s.note}")
    if s.outputs:
        lines.append("  outputs: " + ", ".join(f"{k} ({v.removeprefix('OUTPUT_')})" for k, v in s.outputs.items()))
    rows = []
    for p in s.params.values():
        extra = []
        if p.enum:
            extra.append(", ".join(f"{v}={label}" for v, label in p.enum))
        if range_text(p):
            extra.append(range_text(p))
        if p.unit:
            extra.append(p.unit)
        if p.sentinels:
            extra.append("; ".join(f"{v:g} = {m}" for v, m in p.sentinels))
        if p.is_file:
            extra.append("file")
        if p.exporter_written:
            extra.append("not in the facts (V-Ray's exporters write it)")
        rows.append((p.name, p.type, default_text(p), "  ".join(extra)))
    if rows:
        w0 = max(len(r[0]) for r in rows)
        w1 = max(len(r[1]) for r in rows)
        w2 = min(max(len(r[2]) for r in rows), 40)
        for name, ptype, default, extra in rows:
            lines.append(f"  {name:<{w0}}  {ptype:<{w1}}  {default:<{w2}}  {extra}".rstrip())
    return lines
