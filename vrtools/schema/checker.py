"""``check(scene)``: schema diagnostics for a parsed scene, each at its source position.

Works on the syntax (value kinds, references) and on scalar values only: checking never decodes
a payload. Codes (never reused): VR101 unknown-plugin, VR102 unknown-parameter, VR103 wrong-type,
VR104 bad-enum, VR105 out-of-range, VR106 duplicate-singleton, VR108 not-in-facts, VR109 integer-boolean,
VR201 dangling-reference, VR202 wrong-kind-reference, VR203 unknown-output. (VR107 legacy-parameter is
retired: no fact says in which V-Ray version a parameter was dropped, and V-Ray 5 still writes the
parameters it named.)

What V-Ray loads and renders is valid by definition, so the type model follows V-Ray's coercions
(``types``) and the facts are treated as lagging V-Ray: a plugin or parameter the facts lack, in a
file a V-Ray exporter wrote (its header names the version), is information (VR108), never a warning.

Speed: :func:`check_pass` reads every parameter once, block by block, and also returns the names
each plugin's parameters refer to (the linter's reference graph), so nothing walks the scene twice.
Valid numbers, strings, leaf constructors and ``interpolate`` of those are settled by
``_plain_and_fine`` without the full checks, which would find nothing in them.
"""

from __future__ import annotations

import difflib
import re
from collections import defaultdict
from dataclasses import dataclass
from functools import lru_cache
from typing import Iterator

from ..diagnostics import Diagnostic, Severity, SourceLoc
from ..parse.decode import HEX_LAYOUT, key_values, references, value_kind
from ..parse.info import header_info
from ..parse.scene import ParamEntry, Plugin, Scene
from ..parse.syntax import Document, VCall, VName, VNode, VNumber, VString, VTextList, VTuple
from . import overlay, types
from .spec import ParamSpec, PluginSpec, plugin_names, spec, suggest_plugins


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
NOT_IN_FACTS = Code("VR108", "not-in-facts", Severity.INFO)
INTEGER_BOOLEAN = Code("VR109", "integer-boolean", Severity.INFO)
UNKNOWN_OUTPUT = Code("VR203", "unknown-output", Severity.ERROR)
CODES = [UNKNOWN_PLUGIN, UNKNOWN_PARAMETER, WRONG_TYPE, BAD_ENUM, OUT_OF_RANGE, DUPLICATE_SINGLETON,
         NOT_IN_FACTS, INTEGER_BOOLEAN, DANGLING_REFERENCE, WRONG_KIND_REFERENCE, UNKNOWN_OUTPUT]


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


def _diag(code: Code, message: str, loc: "SourceLoc | _LazyLoc | None", ptr: "str | _LazyPointer",
          severity: Severity | None = None) -> Diagnostic:
    if isinstance(loc, _LazyLoc):
        loc = loc.resolve()
    if isinstance(ptr, _LazyPointer):
        ptr = pointer(ptr.plugin, ptr.param)
    return Diagnostic(code.code, code.name, severity or code.severity, message, loc, ptr)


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
            yield _diag(WRONG_TYPE, f"parameter '{name}' of '{plugin.type}' takes "
                        f"{types.describe(ps.type)}, found {types.kind_name(kind)}", loc, ptr)
            continue
        if not isinstance(value_node, VNumber):
            continue
        value = _number(entry, value_node)
        if ps.type in ("INT", "ENUM", "BOOL") and isinstance(value, float):
            if not value.is_integer():
                yield _diag(WRONG_TYPE, f"parameter '{name}' of '{plugin.type}' takes "
                            f"{types.type_name(ps.type)}, found {value:g}", loc, ptr)
                continue
            value = int(value)
        if ps.type == "BOOL" and value not in (0, 1):
            yield _diag(INTEGER_BOOLEAN, f"parameter '{name}' of '{plugin.type}' is a boolean in vrtools' "
                        f"facts and is {value} here: V-Ray reads booleans as integers, so this may be a "
                        "mode the facts do not list", loc, ptr)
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
_INTEGRAL = frozenset({"INT", "BOOL", "ENUM", "INT_TEXTURE"})


def _plain_and_fine(ps: ParamSpec, text: str, node: object) -> bool:
    """The common case decided without building anything: a number or string that is valid for
    its parameter (no reference inside, so nothing else to check). False means: check fully."""
    t = type(node)
    if t is VNumber:
        ptype = ps.type
        if ptype not in _NUMERIC:
            return False
        if ptype == "TEXTURE":
            return True  # a texture slot takes any number
        lit = text[node.start:node.end]  # type: ignore[attr-defined]
        v: int | float
        if "." in lit or "e" in lit or "E" in lit:
            if ptype in _INTEGRAL:
                return False  # an integral float is tolerated, but the full check says so
            v = float(lit)
        else:
            v = int(lit)
            if ptype == "BOOL":
                return v == 0 or v == 1
            if ptype == "ENUM":
                return v in ps.enum_values or v == ps.default
        low, high = ps.min, ps.max
        return (low is None or v >= low) and (high is None or v <= high)
    if t is VString:
        return ps.type == "STRING"
    if t is VTextList or (t is VCall and node.name in _LEAF_CALLS):  # type: ignore[attr-defined]
        return types.accepts(ps.type, node.name)  # type: ignore[attr-defined]
    return False


def _keys_fine(ps: ParamSpec, text: str, node: VCall) -> bool:
    """Every key value of an ``interpolate`` is plain and fine (keys that are not ``(time, value)``
    pairs are skipped, as the full check skips them)."""
    for key in node.args:
        if type(key) is VTuple and len(key.items) == 2 \
                and not _plain_and_fine(ps, text, key.items[1]):  # type: ignore[attr-defined]
            return False
    return True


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
                refs: list[tuple[str, str | None, int]], names: "_Names",
                fragment: bool = False) -> Iterator[Diagnostic]:
    """Dangling, wrong-kind and unknown-output references among ``refs`` (the parameter's). In a
    fragment (a file meant to be included), a dangling reference is information."""
    ptr = _LazyPointer(plugin, entry.param.name)
    rule = accepts_for(plugin.type, ps) if ps is not None else None
    for target_name, output, offset in refs:
        loc = _LazyLoc(entry, offset)
        target = scene.get(target_name)
        if target is None:
            close = difflib.get_close_matches(target_name, names.get(), n=1, cutoff=0.75)
            hint = f"; did you mean '{close[0]}'" if close else ""
            if fragment:
                yield _diag(DANGLING_REFERENCE, f"parameter '{entry.param.name}' of '{plugin.label}' refers to "
                            f"'{target_name}', which is not defined here: resolved by the including scene "
                            f"(this file has no settings or RenderView, so it is linted as a fragment; "
                            f"--standalone checks it as a whole scene){hint}", loc, ptr, Severity.INFO)
            else:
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


class _Names:
    """Names of the live plugins, listed only when a dangling reference wants a did-you-mean."""

    __slots__ = ("scene", "_names")

    def __init__(self, scene: Scene) -> None:
        self.scene, self._names = scene, None

    def get(self) -> list[str]:
        if self._names is None:
            self._names = [p.name for p in self.scene.live_plugins() if p.name is not None]
        return self._names


#: Constructors the parser accepts only with numbers, Vector(...)/Matrix(...) arguments or a hex
#: string (``parser.check_call``): no reference can be inside them.
_REF_FREE_CALLS = frozenset({"Color", "AColor", "Vector", "Matrix", "Transform", "TransformHex", *HEX_LAYOUT})

Refs = list[tuple[str, str | None, int]]


def _ref_free(node: object) -> bool:
    """A value node that holds no reference, decided from its type and constructor name."""
    t = type(node)
    if t is VCall:
        return node.name in _REF_FREE_CALLS  # type: ignore[attr-defined]
    return t is VNumber or t is VString or t is VTextList


def _references(doc: Document, node: VNode) -> Refs:
    """``decode.references`` (same list, same order) with the common cases answered directly: a
    bare name, a constructor that cannot hold one, an ``interpolate`` whose keys are such values."""
    t = type(node)
    if t is VName:
        target, sep, output = doc.text[node.start:node.end].partition("::")
        return [(target, output if sep else None, node.start)]
    if t is VCall:
        name = node.name  # type: ignore[union-attr]
        if name in _REF_FREE_CALLS:
            return []
        if name == "interpolate":
            for key in node.args:  # type: ignore[union-attr]
                if type(key) is not VTuple or len(key.items) != 2 or not _ref_free(key.items[1]):
                    break
            else:
                return []
    elif _ref_free(node):
        return []
    return references(doc, node)


@dataclass
class SchemaPass:
    """What one walk over every parameter of a scene finds: the schema diagnostics (sorted) and,
    per live plugin (``id(plugin)``), the names its parameters refer to (from the syntax)."""

    diagnostics: list[Diagnostic]
    outgoing: dict[int, set[str]]


def check(scene: Scene, standalone: bool = False) -> list[Diagnostic]:
    """All schema findings of a scene, sorted by position (see :func:`check_pass`)."""
    return check_pass(scene, standalone).diagnostics


def is_fragment(scene: Scene) -> bool:
    """A scene that is clearly meant to be included: no Settings* plugin and no RenderView, only
    geometry, materials, nodes and the like (V-Ray exporters write such files per plugin kind)."""
    return not any(p.type == "RenderView" or p.type.startswith("Settings") for p in scene.live_plugins())


def written_by(doc: Document) -> str | None:
    """The V-Ray version a V-Ray exporter wrote in ``doc``'s header, or None (hand-written or
    generated by another tool)."""
    cached = _WRITTEN_BY.get(id(doc))
    if cached is None or cached[0] is not doc:
        cached = (doc, header_info(doc.text).get("vray_version"))
        _WRITTEN_BY[id(doc)] = cached
    return cached[1]


_WRITTEN_BY: dict[int, tuple[Document, str | None]] = {}


def _family(name: str) -> str:
    """The first word of a CamelCase plugin type: 'Settings' of SettingsOutput, 'BRDF' of BRDFDiffuse."""
    m = _FIRST_WORD.match(name)
    return m.group(0) if m else name


_FIRST_WORD = re.compile(r"[A-Z]+(?=[A-Z][a-z])|[A-Z]?[a-z0-9]+|[A-Z]+")


@lru_cache(maxsize=1)
def _vray_families() -> frozenset[str]:
    """The first words of every plugin type in the facts: V-Ray's own naming families."""
    return frozenset(_family(n) for n in plugin_names())


def _unknown_plugin(plugin: Plugin, version: str | None) -> Diagnostic:
    """An unknown plugin type, told apart as a likely typo, a plugin of a V-Ray newer than the
    facts, or a third-party plugin the render nodes must have installed."""
    close = [c for c in suggest_plugins(plugin.type, 1)
             if difflib.SequenceMatcher(None, c.lower(), plugin.type.lower()).ratio() >= 0.8]
    if _family(plugin.type) in _vray_families():
        if version is not None and not close:
            return _diag(NOT_IN_FACTS, f"plugin type '{plugin.type}' is not in vrtools' facts (V-Ray {version} "
                         "wrote it); its parameters are not checked", plugin.loc, pointer(plugin))
        hint = f"; did you mean '{close[0]}'" if close else ""
        return _diag(UNKNOWN_PLUGIN, f"unknown plugin type '{plugin.type}'{hint}", plugin.loc, pointer(plugin))
    if close:
        return _diag(UNKNOWN_PLUGIN, f"unknown plugin type '{plugin.type}'; did you mean '{close[0]}'",
                     plugin.loc, pointer(plugin))
    return _diag(UNKNOWN_PLUGIN, f"plugin type '{plugin.type}' is not part of V-Ray (a third-party plugin?): "
                 "the render nodes must have it installed, or V-Ray skips it", plugin.loc, pointer(plugin))


def check_pass(scene: Scene, standalone: bool = False) -> SchemaPass:
    """The schema findings and the reference names of every plugin, in one walk over the syntax.

    Parameters are read block by block (no per-parameter index is built); the common valid values
    (numbers, strings, leaf constructors, ``interpolate`` of those) are settled without building
    anything, and only the others get the full value and reference checks. Unless ``standalone``,
    a scene that :func:`is_fragment` gets its dangling references as information."""
    fragment = not standalone and is_fragment(scene)
    out: list[Diagnostic] = []
    outgoing: dict[int, set[str]] = {}
    names = _Names(scene)
    singletons: dict[str, list[Plugin]] = defaultdict(list)
    for plugin in scene.live_plugins():
        pspec = spec(plugin.type)
        params: dict[str, ParamSpec] | None = None
        report_unknown = False
        if pspec is None:
            out.append(_unknown_plugin(plugin, written_by(plugin.blocks[0][0])))
        else:
            if pspec.singleton:
                singletons[plugin.type].append(plugin)
            params = pspec.params
            report_unknown = pspec.params_known
        referred: set[str] = set()
        outgoing[id(plugin)] = referred
        for doc, block in plugin.blocks:
            if block.deleted:
                continue
            text = doc.text
            for param in block.params:
                if param.deleted:
                    continue
                ps = params.get(param.name) if params is not None else None
                if ps is not None and ps.exporter_written:
                    out.append(_diag(NOT_IN_FACTS, f"parameter '{param.name}' of '{plugin.type}' is not in "
                                     "vrtools' facts (V-Ray's own exporters write it)",
                                     ParamEntry(doc, block, param).loc, pointer(plugin, param.name)))
                    ps = None
                elif ps is None and report_unknown:
                    out.append(_unknown_parameter(plugin, pspec, ParamEntry(doc, block, param)))  # type: ignore[arg-type]
                node = param.value
                if node is None:
                    continue  # nothing written to check (an added parameter)
                t = type(node)
                if t is VNumber or t is VString or t is VTextList:  # the common leaves: no reference
                    if ps is not None and not _plain_and_fine(ps, text, node):
                        out.extend(_check_value(plugin, ParamEntry(doc, block, param), ps))
                    continue
                if param.new_text is not None or (t is VCall and node.name in _REF_FREE_CALLS):
                    refs: Refs = []
                else:
                    refs = _references(doc, node)
                    for target, _, _ in refs:
                        referred.add(target)
                if ps is not None:
                    if t is VName:
                        if not types.accepts(ps.type, "outref" if "::" in text[node.start:node.end] else "ref"):
                            out.extend(_check_value(plugin, ParamEntry(doc, block, param), ps))
                    elif t is VCall and node.name == "interpolate":
                        if refs or not _keys_fine(ps, text, node):
                            out.extend(_check_value(plugin, ParamEntry(doc, block, param), ps))
                    elif _plain_and_fine(ps, text, node):
                        continue  # a valid leaf constructor (Color, Transform, ...): nothing else to check
                    else:
                        out.extend(_check_value(plugin, ParamEntry(doc, block, param), ps))
                if refs:
                    out.extend(_check_refs(scene, plugin, ParamEntry(doc, block, param), ps, refs, names,
                                           fragment))
    for type_name, plugins in singletons.items():
        first = plugins[0]
        for extra in plugins[1:]:
            out.append(_diag(DUPLICATE_SINGLETON, f"'{type_name}' is a singleton settings plugin but is "
                             f"defined again as '{extra.label}' (first as '{first.label}' at {first.loc})",
                             extra.loc, pointer(extra)))
    return SchemaPass(sorted(out, key=_sort_key), outgoing)


def _unknown_parameter(plugin: Plugin, pspec: PluginSpec, entry: ParamEntry) -> Diagnostic:
    """A parameter the facts do not list: information when a V-Ray exporter wrote the file (the
    facts lag V-Ray), else a warning with the closest known name (a typo is likely)."""
    name = entry.param.name
    version = written_by(entry.document)
    if version is not None:
        return _diag(NOT_IN_FACTS, f"parameter '{name}' of '{plugin.type}' is not in vrtools' facts "
                     f"(V-Ray {version} wrote it)", entry.loc, pointer(plugin, name))
    close = pspec.suggest(name)
    hint = f"; did you mean '{close}'" if close else ""
    return _diag(UNKNOWN_PARAMETER, f"unknown parameter '{name}' for plugin '{plugin.type}'{hint}", entry.loc,
                 pointer(plugin, name))


def _sort_key(d: Diagnostic) -> tuple:
    loc = d.loc
    return (loc.path or "", loc.line, loc.col, d.code, d.message) if loc else ("", 0, 0, d.code, d.message)
