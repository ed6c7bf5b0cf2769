"""Plugin specs loaded from the generated data file, with the overlay's knowledge attached."""

from __future__ import annotations

import difflib
import json
from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from pathlib import Path
from typing import Any

from ..parse.scene import Plugin
from ..parse.values import AColor, Color, Matrix, Transform, Vector
from . import overlay

DATA = Path(__file__).parent / "data" / "plugins.json"


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: its V-Ray type, default (as a vrtools value), enum values, ranges, unit."""

    plugin: str
    name: str
    type: str
    default: Any
    enum: tuple[tuple[int | str, str], ...] = ()
    min: float | None = None
    max: float | None = None
    soft_min: float | None = None
    soft_max: float | None = None
    count: int | None = None
    unit: str | None = None
    is_file: bool = False
    sentinels: tuple[tuple[float, str], ...] = ()
    exporter_written: bool = False   # not in the facts; V-Ray's own exporters write it (overlay)

    @cached_property
    def enum_values(self) -> frozenset[int | str]:
        return frozenset(v for v, _ in self.enum)

    @property
    def is_flag_enum(self) -> bool:
        """Enum values that are distinct powers of two combine as bit flags (e.g. TexMulti.random_mode)."""
        ints = [v for v, _ in self.enum if isinstance(v, int)]
        return len(ints) > 2 and all(v > 0 and v & (v - 1) == 0 for v in ints)

    def enum_label(self, value: int | str) -> str | None:
        return next((label for v, label in self.enum if v == value), None)


@dataclass(frozen=True)
class PluginSpec:
    """One plugin type: category, whether current V-Ray has it, parameters in order, outputs."""

    name: str
    category: str
    current: bool
    params: dict[str, ParamSpec] = field(repr=False)
    outputs: dict[str, str] = field(repr=False)
    params_known: bool = True      # False for legacy plugins the facts do not describe
    note: str = ""

    def param(self, name: str) -> ParamSpec | None:
        return self.params.get(name)

    def suggest(self, name: str) -> str | None:
        """The closest parameter name, for did-you-mean messages."""
        close = difflib.get_close_matches(name, list(self.params), n=1, cutoff=0.6)
        return close[0] if close else None

    @property
    def deprecation(self) -> overlay.Deprecation | None:
        if self.name in overlay.DEPRECATED_PLUGINS:
            return overlay.DEPRECATED_PLUGINS[self.name]
        if self.name.endswith(overlay.DEPRECATED_SUFFIX):
            return overlay.DEPRECATED_SUFFIX_REASON
        return None

    @property
    def singleton(self) -> bool:
        return self.name in overlay.SINGLETONS


def default_value(ptype: str, raw: Any) -> Any:
    """A facts default as the vrtools value a parsed file would give for the same text."""
    if raw is None:
        return None
    if ptype in ("TEXTURE", "ACOLOR", "COLOR", "TEXTURE_LIST", "COLOR_LIST") and isinstance(raw, list):
        if ptype.endswith("_LIST"):
            return None
        return AColor(*raw) if len(raw) == 4 else Color(*raw)
    if ptype in ("VECTOR", "VECTOR_TEXTURE") and isinstance(raw, list):
        return Vector(*raw)
    if ptype in ("TRANSFORM", "TRANSFORM_TEXTURE", "MATRIX_TEXTURE") and isinstance(raw, list) and len(raw) == 12:
        return Transform(Matrix([Vector(*raw[i:i + 3]) for i in (0, 3, 6)]), raw[9:12])
    if ptype in ("MATRIX", "MATRIX_TEXTURE") and isinstance(raw, list) and len(raw) == 9:
        return Matrix([Vector(*raw[i:i + 3]) for i in (0, 3, 6)])
    if ptype.endswith("_LIST") or ptype in ("LIST", "LIST_LIST"):
        return None  # list defaults in the facts are placeholders (0 or null), not values
    return raw


def _build(name: str, body: dict[str, Any]) -> PluginSpec:
    params = {}
    raw_params = dict(body["params"])
    for (plugin, pname), extra in overlay.EXTRA_PARAMS.items():
        if plugin == name:
            raw_params.setdefault(pname, extra)
    for pname, p in raw_params.items():
        params[pname] = ParamSpec(
            plugin=name, name=pname, type=p["type"], default=default_value(p["type"], p.get("default")),
            enum=tuple((v, label) for v, label in p.get("enum", [])),
            min=p.get("min"), max=p.get("max"), soft_min=p.get("soft_min"), soft_max=p.get("soft_max"),
            count=p.get("count"), unit=overlay.UNITS.get((name, pname)),
            is_file=(name, pname) in overlay.FILE_PARAMS,
            sentinels=tuple(overlay.SENTINELS.get((name, pname), {}).items()))
    for plugin, pname in overlay.EXPORTER_PARAMS:
        if plugin == name and pname not in params:
            params[pname] = ParamSpec(plugin=name, name=pname, type="UNKNOWN", default=None, exporter_written=True)
    return PluginSpec(name, body["category"], body["current"], params, dict(body["outputs"]))


@lru_cache(maxsize=1)
def _raw() -> dict[str, Any]:
    return json.loads(DATA.read_text())["plugins"]


@lru_cache(maxsize=None)
def spec(name: str) -> PluginSpec | None:
    """The spec of a plugin type, or None when vrtools does not know it."""
    body = _raw().get(name)
    if body is not None:
        return _build(name, body)
    if name in overlay.LEGACY_PLUGINS:
        category, note = overlay.LEGACY_PLUGINS[name]
        return PluginSpec(name, category, False, {}, {}, params_known=False, note=note)
    return None


def plugin_names() -> list[str]:
    """Every plugin type vrtools knows: the facts' and the overlay's legacy ones, sorted."""
    return sorted({*_raw(), *overlay.LEGACY_PLUGINS})


def suggest_plugins(name: str, n: int = 3) -> list[str]:
    """Closest known plugin type names (case-insensitive), for unknown-name messages."""
    return list(_suggest_plugins(name, n))


@lru_cache(maxsize=1024)
def _suggest_plugins(name: str, n: int) -> tuple[str, ...]:
    names = plugin_names()
    lower = {k.lower(): k for k in names}
    hits = difflib.get_close_matches(name.lower(), list(lower), n=n, cutoff=0.5)
    return tuple(lower[h] for h in hits)


def search(word: str) -> list[tuple[str, str | None]]:
    """(plugin, parameter or None) pairs whose names contain ``word`` (case-insensitive)."""
    w = word.lower()
    out: list[tuple[str, str | None]] = []
    for name, body in _raw().items():
        if w in name.lower():
            out.append((name, None))
        out.extend((name, p) for p in body["params"] if w in p.lower())
    return out


def default_for(plugin_type: str, param: str) -> Any:
    """The schema default of a parameter, or None when unknown."""
    s = spec(plugin_type)
    if s is None:
        return None
    p = s.params.get(param)
    return None if p is None else p.default


_UNSET = object()


def value(plugin: Plugin, param: str) -> Any:
    """What V-Ray uses for ``param``: the value stored in the file, else the schema default (None
    when neither is known). ``plugin.get(param)`` is the stored value alone."""
    stored = plugin.get(param, _UNSET)
    return default_for(plugin.type, param) if stored is _UNSET else stored
