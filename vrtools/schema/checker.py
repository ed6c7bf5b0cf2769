"""``check(scene)``: schema diagnostics for a parsed scene, each at its source position.

Works on the syntax (value kinds, references) and on scalar values only: checking never decodes
a payload. Codes (never reused): VR101 unknown-plugin, VR102 unknown-parameter, VR103 wrong-type,
VR104 bad-enum, VR105 out-of-range, VR106 duplicate-singleton, VR107 legacy-parameter,
VR201 dangling-reference,
VR202 wrong-kind-reference, VR203 unknown-output.
"""

from __future__ import annotations

import difflib
from collections import defaultdict
from dataclasses import dataclass
from typing import Iterator

from ..diagnostics import Diagnostic, Severity, SourceLoc
from ..parse.decode import key_values, value_kind
from ..parse.scene import ParamEntry, Plugin, Scene
from ..parse.syntax import VCall, VNumber, VString, VTextList
from . import overlay, types
from .spec import ParamSpec, PluginSpec, spec, suggest_plugins


@dataclass(frozen=True)
class Code:
    """A diagnostic code with its readable name and default severity."""

    code: str
    name: str
    severity: Severity


UNKNOWN_PLUGIN = Code("VR101", "unknown-plugin", Severity.WARNING)
UNKNOWN_PARAMETER = Code("VR102", "unknown-parameter", Severity.WARNING)
WRONG_TYPE = Code("VR103", "wrong-type", Severity.ERROR)
BAD_ENUM = Code("VR104", "bad-enum", Severity.ERROR)
OUT_OF_RANGE = Code("VR105", "out-of-range", Severity.WARNING)
DUPLICATE_SINGLETON = Code("VR106", "duplicate-singleton", Severity.ERROR)
DANGLING_REFERENCE = Code("VR201", "dangling-reference", Severity.ERROR)
WRONG_KIND_REFERENCE = Code("VR202", "wrong-kind-reference", Severity.ERROR)
LEGACY_PARAMETER = Code("VR107", "legacy-parameter", Severity.INFO)
UNKNOWN_OUTPUT = Code("VR203", "unknown-output", Severity.ERROR)
CODES = [UNKNOWN_PLUGIN, UNKNOWN_PARAMETER, WRONG_TYPE, BAD_ENUM, OUT_OF_RANGE, DUPLICATE_SINGLETON,
         LEGACY_PARAMETER, DANGLING_REFERENCE, WRONG_KIND_REFERENCE, UNKNOWN_OUTPUT]


def pointer(plugin: Plugin, param: str | None = None) -> str:
    """The logical place of a finding: ``Node@box01/geometry``."""
    base = f"{plugin.type}@{plugin.label}"
    return f"{base}/{param}" if param else base


class _LazyLoc:
    """A position computed only if a diagnostic is emitted (line numbers cost a scan of the text)."""

    __slots__ = ("entry", "offset")

    def __init__(self, entry: ParamEntry, offset: int) -> None:
        self.entry, self.offset = entry, offset

    def resolve(self) -> SourceLoc:
        return self.entry.document.loc(self.offset)


class _LazyPointer:
    """A pointer string built only if a diagnostic is emitted."""

    __slots__ = ("plugin", "param")

    def __init__(self, plugin: Plugin, param: str) -> None:
        self.plugin, self.param = plugin, param


def _diag(code: Code, message: str, loc: "SourceLoc | _LazyLoc | None", ptr: "str | _LazyPointer") -> Diagnostic:
    if isinstance(loc, _LazyLoc):
        loc = loc.resolve()
    if isinstance(ptr, _LazyPointer):
        ptr = pointer(ptr.plugin, ptr.param)
    return Diagnostic(code.code, code.name, code.severity, message, loc, ptr)


def _number(entry: ParamEntry, node: VNumber) -> int | float:
    text = entry.document.text[node.start:node.end]
    return float(text) if any(c in text for c in ".eE") else int(text)


def accepts_for(plugin_type: str, param: ParamSpec) -> overlay.Accepts | None:
    """What a reference in this parameter may point at, when vrtools knows."""
    rule = overlay.ACCEPTS.get((plugin_type, param.name))
    if rule is None and overlay.UVWGEN_PARAM_MARK in param.name.lower() and param.type in ("PLUGIN", "UVWGEN"):
        rule = overlay.UVWGEN
    return rule


def _kind_matches(rule: overlay.Accepts, target: PluginSpec | None, target_type: str) -> bool:
    if target_type in rule.types:
        return True
    return target is not None and target.category in rule.categories


def _check_value(plugin: Plugin, entry: ParamEntry, ps: ParamSpec) -> Iterator[Diagnostic]:
    node = entry.param.value
    if node is None:
        return
    name, ptr = ps.name, _LazyPointer(plugin, ps.name)
    for value_node in key_values(node):
        kind = value_kind(entry.document, value_node)
        loc = _LazyLoc(entry, value_node.start)
        if not types.accepts(ps.type, kind):
            yield _diag(WRONG_TYPE, f"parameter '{name}' of '{plugin.type}' is {ps.type}: expected "
                        f"{types.describe(ps.type)}, found {types.kind_name(kind)}", loc, ptr)
            continue
        if not isinstance(value_node, VNumber):
            continue
        value = _number(entry, value_node)
        if ps.type in ("INT", "ENUM", "BOOL") and isinstance(value, float):
            if not value.is_integer():
                yield _diag(WRONG_TYPE, f"parameter '{name}' of '{plugin.type}' is {ps.type}: expected "
                            f"an integer, found {value:g}", loc, ptr)
                continue
            value = int(value)
        if ps.type == "BOOL" and value not in (0, 1):
            yield _diag(WRONG_TYPE, f"parameter '{name}' of '{plugin.type}' is BOOL: expected 0 or 1, "
                        f"found {value}", loc, ptr)
        elif ps.type == "ENUM" and ps.enum and not _enum_ok(ps, value):
            allowed = ", ".join(f"{v} ({label})" for v, label in ps.enum)
            yield _diag(BAD_ENUM, f"parameter '{name}' of '{plugin.type}' has no value {value}: "
                        f"expected one of {allowed}", loc, ptr)
        elif ps.type in ("INT", "FLOAT", "INT_TEXTURE", "FLOAT_TEXTURE") and value != ps.default \
                and value not in dict(ps.sentinels):
            low, high = ps.min, ps.max
            if (low is not None and value < low) or (high is not None and value > high):
                bounds = f"{low:g} to {high:g}" if low is not None and high is not None else \
                    (f"at least {low:g}" if low is not None else f"at most {high:g}")
                yield _diag(OUT_OF_RANGE, f"parameter '{name}' of '{plugin.type}' is {value:g}: "
                            f"expected {bounds}", loc, ptr)


#: Value constructors that cannot hold a reference.
_LEAF_CALLS = frozenset({"Color", "AColor", "Vector", "Matrix", "Transform", "TransformHex", "ListInt",
                         "ListFloat", "ListVector", "ListColor", "ListString", "ListIntHex", "ListFloatHex",
                         "ListVectorHex", "ListColorHex"})
_NUMERIC = frozenset({"INT", "BOOL", "FLOAT", "ENUM", "TEXTURE", "FLOAT_TEXTURE", "INT_TEXTURE"})


def _plain_and_fine(ps: ParamSpec, text: str, node: object) -> bool:
    """The common case decided without building anything: a number or string that is valid for
    its parameter (no reference inside, so nothing else to check). False means: check fully."""
    t = type(node)
    if t is VString:
        return ps.type == "STRING"
    if t is VTextList or (t is VCall and node.name in _LEAF_CALLS):  # type: ignore[attr-defined]
        return types.accepts(ps.type, node.name)  # type: ignore[attr-defined]
    if t is not VNumber or ps.type not in _NUMERIC:
        return False
    lit = text[node.start:node.end]  # type: ignore[attr-defined]
    is_float = "." in lit or "e" in lit or "E" in lit
    v: int | float = float(lit) if is_float else int(lit)
    ptype = ps.type
    if ptype == "BOOL":
        return not is_float and v in (0, 1)
    if ptype == "ENUM":
        return not is_float and (v in ps.enum_values or v == ps.default)
    if ptype == "TEXTURE":
        return True
    if is_float and ptype in ("INT", "INT_TEXTURE"):
        return False
    return (ps.min is None or v >= ps.min) and (ps.max is None or v <= ps.max)


def _enum_ok(ps: ParamSpec, value: int | float | str) -> bool:
    if value in ps.enum_values or value == ps.default:
        return True
    if ps.is_flag_enum and isinstance(value, int) and value >= 0:
        mask = 0
        for v in ps.enum_values:
            mask |= int(v)
        return value & ~mask == 0
    return False


def _check_refs(scene: Scene, plugin: Plugin, entry: ParamEntry, ps: ParamSpec | None,
                names: list[str]) -> Iterator[Diagnostic]:
    node = entry.param.value
    if node is None:
        return
    ptr = _LazyPointer(plugin, entry.param.name)
    rule = accepts_for(plugin.type, ps) if ps is not None else None
    for target_name, output, offset in scene.references(entry):
        loc = _LazyLoc(entry, offset)
        target = scene.get(target_name)
        if target is None:
            close = difflib.get_close_matches(target_name, names, n=1, cutoff=0.75)
            hint = f"; did you mean '{close[0]}'" if close else ""
            yield _diag(DANGLING_REFERENCE, f"parameter '{entry.param.name}' of '{plugin.label}' refers to "
                        f"'{target_name}', which is not defined{hint}", loc, ptr)
            continue
        tspec = spec(target.type)
        if output is not None and tspec is not None and output not in tspec.outputs \
                and output not in tspec.params:
            known = ", ".join(sorted(tspec.outputs)) or "none"
            yield _diag(UNKNOWN_OUTPUT, f"'{target.type}' has no output '{output}' (referenced by "
                        f"'{plugin.label}.{entry.param.name}'); its outputs: {known}", loc, ptr)
        if rule is not None and tspec is not None and not _kind_matches(rule, tspec, target.type):
            yield _diag(WRONG_KIND_REFERENCE, f"parameter '{entry.param.name}' of '{plugin.type}' takes "
                        f"{rule.what}, found '{target_name}' of type '{target.type}'", loc, ptr)


def check(scene: Scene) -> list[Diagnostic]:
    """All schema findings of a scene, sorted by position."""
    out: list[Diagnostic] = []
    names = [p.name for p in scene.live_plugins() if p.name is not None]
    singletons: dict[str, list[Plugin]] = defaultdict(list)
    for plugin in scene.live_plugins():
        pspec = spec(plugin.type)
        if pspec is None:
            close = [c for c in suggest_plugins(plugin.type, 1)
                     if difflib.SequenceMatcher(None, c.lower(), plugin.type.lower()).ratio() >= 0.8]
            hint = f"; did you mean '{close[0]}'" if close else ""
            out.append(_diag(UNKNOWN_PLUGIN, f"unknown plugin type '{plugin.type}'{hint}", plugin.loc,
                             pointer(plugin)))
        elif pspec.singleton:
            singletons[plugin.type].append(plugin)
        for entry in plugin.entries():
            ps = pspec.param(entry.param.name) if pspec is not None else None
            if ps is not None and ps.legacy:
                out.append(_diag(LEGACY_PARAMETER, f"parameter '{entry.param.name}' of '{plugin.type}' is "
                                 "written by older V-Ray exporters and ignored by current V-Ray",
                                 entry.loc, pointer(plugin, entry.param.name)))
                ps = None
            elif pspec is not None and ps is None and pspec.params_known:
                close = pspec.suggest(entry.param.name)
                hint = f"; did you mean '{close}'" if close else ""
                out.append(_diag(UNKNOWN_PARAMETER, f"unknown parameter '{entry.param.name}' for plugin "
                                 f"'{plugin.type}'{hint}", entry.loc, pointer(plugin, entry.param.name)))
            if ps is not None:
                if _plain_and_fine(ps, entry.document.text, entry.param.value):
                    continue
                out.extend(_check_value(plugin, entry, ps))
            out.extend(_check_refs(scene, plugin, entry, ps, names))
    for type_name, plugins in singletons.items():
        first = plugins[0]
        for extra in plugins[1:]:
            out.append(_diag(DUPLICATE_SINGLETON, f"'{type_name}' is a singleton settings plugin but is "
                             f"defined again as '{extra.label}' (first as '{first.label}' at {first.loc})",
                             extra.loc, pointer(extra)))
    return sorted(out, key=_sort_key)


def _sort_key(d: Diagnostic) -> tuple:
    loc = d.loc
    return (loc.path or "", loc.line, loc.col, d.code, d.message) if loc else ("", 0, 0, d.code, d.message)
