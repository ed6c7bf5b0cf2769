"""The files a scene references, and rewriting their path prefixes (``vrtool assets``).

:func:`list_assets` lists every file a scene names: the parameters the schema marks as files
(``BitmapBuffer.file``, ``GeomMeshFile.file``, ``LightIES.ies_file``, ``VRayScene.filepath``, ...)
that V-Ray reads with the plugin's current settings, and every ``#include`` line. Paths resolve as
the linter's VR205 missing-file rule resolves them (its helpers are reused, not copied): relative to
the scene's folder and the including file's folder, ``${VAR}`` expanded, ``VRAY_ASSETS_PATH``
searched, tile and frame patterns (``<UDIM>``, ``<UVTILE>``, ``####``, ``%04d``, ``<frameNum>``,
``frame_sequence=1``) globbed. ``#include`` lines are taken as the loader resolved them (relative
to the including file).

:func:`remap` rewrites path prefixes (``Z:\\proj`` -> ``/mnt/proj`` and back) in every file
parameter through the lossless writer: only the edited parameters are re-emitted, each string keeps
its quote style. ``#include`` paths cannot be edited through the plugin API: their new paths are
returned as :class:`Change` objects and spliced into the document text by
:func:`remapped_documents` / :func:`write_remapped` (see there).
"""

from __future__ import annotations

import glob
import os
import re
from dataclasses import asdict, dataclass, field
from typing import Any, Iterable, Sequence

from ._fsutil import atomic_write_text
from .parse import VrsceneError, load
from .parse.decode import Decoder
from .parse.scene import IncludeInfo, ParamEntry, Plugin, Scene
from .parse.syntax import Block, Document
from .parse.values import Interpolated, String
from .parse.writer import emit_block, emit_document, format_param
from .schema import spec as schema_spec

# V-Ray-like resolution lives in one place, vrtools.lint.files, shared with VR205 and VR206.
from .lint import files as _files
from .lint.context import LintContext

INCLUDE = "#include"
_DRIVE_ONLY = re.compile(r"^[A-Za-z]:$")


# ---- listing ------------------------------------------------------------------------------------

@dataclass
class AssetRef:
    """One file reference: what names it, where, and whether the file is there."""

    plugin: str               #: plugin name, or "#include"
    param: str | None         #: the file parameter (None for an #include)
    path: str                 #: the path as written
    resolved: str | None      #: the place found (a glob for a pattern); None when missing or found
                              #: only through VRAY_ASSETS_PATH (the resolver does not say where)
    exists: bool              #: the file (for a pattern: at least one file) is there
    kind: str                 #: "BitmapBuffer.file", ..., or "#include"
    location: str             #: "file:line:col" of the string
    pattern: bool = False     #: a tile/frame pattern (or a frame_sequence bitmap)
    windows_path: bool = False  #: a Windows absolute path (drive letter or UNC share)
    reason: str = ""          #: why it does not exist: "missing", "unset variable", "no scene folder",
                              #: or the loader's reason for an #include ("unreadable", ...)
    looked: list[str] = field(default_factory=list)   #: the places looked at
    matches: list[str] = field(default_factory=list)  #: the files a pattern matched, sorted

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def __str__(self) -> str:
        what = f"{self.kind} '{self.path}'"
        if self.exists:
            where = self.resolved or "found in VRAY_ASSETS_PATH"
            extra = f" ({len(self.matches)} files)" if self.pattern and self.matches else ""
            return f"{self.location}: {what} -> {where}{extra}"
        why = self.reason or "missing"
        if self.windows_path and why == "missing":
            why = "missing (a Windows path)"
        if self.looked:
            why += ": looked for " + ", ".join(f"'{p}'" for p in self.looked)
        return f"{self.location}: {what}: {why}"


def load_scene(path: str | os.PathLike[str]) -> Scene:
    """Read a scene for asset work: syntax errors raise, missing or unreadable includes do not.

    Includes are followed wherever they point (V-Ray has no allowed root), so the assets of
    ``#include "/mnt/lib/lights.vrscene"`` are listed too.
    """
    scene = load(path, recover=True, include_root=os.path.abspath(os.sep))
    for err in scene.errors:
        if err.kind != "include":
            raise err
    return scene


def list_assets(scene: Scene, changes: Sequence["Change"] = ()) -> list[AssetRef]:
    """Every file the scene references, in file order.

    File parameters V-Ray does not read with the current settings (VR205's list: ``load_file=0``,
    irradiance map ``file`` unless ``mode`` is "From file", ...) and empty strings are left out.
    ``changes`` from :func:`remap` are taken into account for ``#include`` lines (parameter edits
    are in the scene already); the files such a remapped include names are not read.
    """
    ctx = LintContext(scene)
    order = {id(doc): i for i, doc in enumerate(scene.documents)}
    rows: list[tuple[int, int, AssetRef]] = []
    for fv in _files.file_values(ctx):
        sequence = fv.plugin.type == "BitmapBuffer" and bool(fv.plugin.get("frame_sequence"))
        doc, offset, loc = _string_position(fv.plugin, fv.param, fv.path)
        ref = _resolve(fv.path, _files.search_bases(ctx, doc.path), sequence)
        ref.plugin, ref.param, ref.kind, ref.location = fv.plugin.label, fv.param, f"{fv.plugin.type}.{fv.param}", loc
        rows.append((order.get(id(doc), 0), offset, ref))
    pending = {id(c.include): c.new for c in changes if c.include is not None}
    for inc in scene.includes:
        path = pending.get(id(inc), inc.node.path)
        ref = _include_ref(inc, path, id(inc) in pending)
        rows.append((order.get(id(inc.document), 0), inc.node.path_start, ref))
    rows.sort(key=lambda r: (r[0], r[1]))
    return [r for _, _, r in rows]


def missing(refs: Iterable[AssetRef]) -> list[AssetRef]:
    return [r for r in refs if not r.exists]


def _resolve(path: str, bases: list[str], sequence: bool) -> AssetRef:
    pattern = _files.pattern_of(path) is not None or sequence
    ref = AssetRef("", None, path, None, False, "", "", pattern, _files.is_windows_path(path))
    result = _files.resolve(path, bases, sequence)
    if result is None:
        ref.reason = "unset variable" if "${" in path else "no scene folder"
        return ref
    found, looked = result
    ref.exists, ref.looked = found, list(looked)
    if not found:
        ref.reason = "missing"
        return ref
    last = looked[-1] if looked else None
    if last is not None and pattern:
        ref.matches = sorted(glob.glob(last))
        ref.resolved = last if ref.matches else None
    elif last is not None and os.path.exists(last):
        ref.resolved = last
    ref.looked = []
    return ref


def _include_ref(inc: IncludeInfo, path: str, remapped: bool) -> AssetRef:
    loc = str(inc.document.loc(inc.node.path_start))
    if remapped or inc.resolved is None:  # not loaded as written: resolve like a file parameter
        base = os.path.dirname(os.path.abspath(inc.document.path)) if inc.document.path else None
        ref = _resolve(path, [base] if base else [], False)
        ref.pattern = False
    else:
        target = os.path.abspath(inc.resolved)
        exists = os.path.isfile(target)
        ref = AssetRef("", None, path, target if exists else None, exists, "", "",
                       windows_path=_files.is_windows_path(path),
                       reason="" if exists else (inc.reason or "missing"),
                       looked=[] if exists else [target])
    ref.plugin, ref.param, ref.kind, ref.location = INCLUDE, None, INCLUDE, loc
    return ref


def _find(e: ParamEntry, path: str) -> int | None:
    """Offset of the quoted string ``path`` in the entry's source text (None once edited)."""
    node = e.param.value
    if node is None or e.param.new_text is not None:
        return None
    raw = e.document.text[node.start:node.end]
    hits = [i for i in (raw.find(f'"{path}"'), raw.find(f"'{path}'")) if i >= 0]
    return node.start + min(hits) if hits else None


def _entry_position(e: ParamEntry, path: str) -> tuple[int, str]:
    """(offset, "file:line:col") of ``path`` in the entry, else of its value or name."""
    at = _find(e, path)
    if at is not None:
        return at, str(e.document.loc(at))
    return (e.param.start if e.param.start >= 0 else 1 << 62), str(e.value_loc or e.loc or e.document.loc(0))


def _string_position(plugin: Plugin, param: str, path: str) -> tuple[Document, int, str]:
    """Where ``path`` is written: the last occurrence of the parameter holding it, else the last
    occurrence, else the plugin."""
    entries = plugin.entries(param)
    for e in reversed(entries):
        if _find(e, path) is not None:
            return (e.document, *_entry_position(e, path))
    if entries:
        return (entries[-1].document, *_entry_position(entries[-1], path))
    doc, block = plugin.blocks[0]
    return doc, max(block.start, 0), str(plugin.loc)


# ---- mappings -----------------------------------------------------------------------------------

def parse_mapping(spec: str) -> tuple[str, str]:
    """``"FROM=TO"`` -> ``(FROM, TO)``, split at the first ``=``; ValueError when malformed."""
    example = "e.g. --map 'Z:\\proj=/mnt/proj'"
    if "=" not in spec:
        raise ValueError(f"--map '{spec}': expected FROM=TO ({example})")
    frm, to = spec.split("=", 1)
    if not frm.strip():
        raise ValueError(f"--map '{spec}': FROM is empty ({example})")
    if not to.strip():
        raise ValueError(f"--map '{spec}': TO is empty ({example})")
    for part in (frm, to):
        if '"' in part or "\n" in part:
            raise ValueError(f"--map '{spec}': a path cannot hold '\"' or a newline")
    return frm, to


def _windows_absolute(p: str) -> bool:
    return _files.is_windows_path(p) or bool(_DRIVE_ONLY.match(p))


def _windows_style(p: str) -> bool:
    """A Windows target: drive letter, UNC share, or backslashes and no forward slash."""
    return _windows_absolute(p) or ("\\" in p and "/" not in p)


def _key(p: str, fold: bool) -> str:
    k = p.replace("\\", "/")
    return k.lower() if fold else k


@dataclass(frozen=True)
class _Mapping:
    frm: str
    to: str
    key: str      # FROM with '/' separators, no trailing separator (case-folded for Windows)
    fold: bool    # case-insensitive (a Windows drive or UNC prefix)


def _prepare(mappings: Sequence[tuple[str, str]]) -> list[_Mapping]:
    out: list[_Mapping] = []
    seen: dict[str, str] = {}
    for frm, to in mappings:
        if not frm or not to:
            raise ValueError(f"mapping '{frm}={to}': FROM and TO must not be empty")
        fold = _windows_absolute(frm)
        key = _key(frm, fold)
        stripped = key.rstrip("/")
        key = stripped if stripped else key  # FROM "/" keeps its slash
        if key in seen and seen[key] != to:
            raise ValueError(f"mappings '{seen[key]}' and '{to}' both rewrite '{frm}'")
        seen[key] = to
        out.append(_Mapping(frm, to, key, fold))
    return sorted(out, key=lambda m: len(m.key), reverse=True)   # longest prefix first (stable)


def _apply(path: str, prepared: list[_Mapping]) -> str | None:
    """The remapped path, or None when no mapping matches."""
    for m in prepared:
        k = _key(path, m.fold)
        if not k.startswith(m.key):
            continue
        n = len(m.key)
        if not (n == len(k) or m.key.endswith("/") or k[n] == "/"):
            continue   # 'Z:\proj' does not match 'Z:\project\a.png'
        rest = path[n:]
        if not rest:
            return m.to
        sep = "\\" if _windows_style(m.to) else "/"
        rest = rest.replace("/" if sep == "\\" else "\\", sep)
        to = m.to.rstrip("/\\")
        if not rest.startswith(sep):
            rest = sep + rest
        return to + rest
    return None


def remap_path(path: str, mappings: Sequence[tuple[str, str]]) -> str | None:
    """Rewrite one path with ``(FROM, TO)`` prefix mappings; None when none applies.

    The longest FROM wins; Windows drive and UNC prefixes match case-insensitively; ``\\`` and
    ``/`` match each other; the separators after the prefix take TO's style (backslashes for a
    Windows TO, slashes otherwise). A prefix matches whole path components only.
    """
    return _apply(path, _prepare(mappings))


# ---- remapping ----------------------------------------------------------------------------------

@dataclass
class Change:
    """One rewritten path."""

    plugin: str                  #: plugin name, or "#include"
    param: str | None
    old: str
    new: str
    kind: str                    #: "BitmapBuffer.file", ..., or "#include"
    location: str                #: "file:line:col" of the old string
    file: str | None             #: the document holding it
    include: IncludeInfo | None = field(default=None, repr=False, compare=False)

    def to_dict(self) -> dict[str, Any]:
        return {"plugin": self.plugin, "param": self.param, "old": self.old, "new": self.new,
                "kind": self.kind, "location": self.location, "file": self.file}

    def __str__(self) -> str:
        return f"{self.location}: {self.kind}: '{self.old}' -> '{self.new}'"


def _entry_value(scene: Scene, e: ParamEntry) -> Any:
    if e.param.is_decoded:
        return e.param.decoded
    assert e.param.value is not None
    return Decoder(e.document, scene.max_payload_bytes).value(e.param.value)


def _remap_value(value: Any, prepared: list[_Mapping]) -> tuple[Any, list[tuple[str, str]]]:
    """(new value or None, [(old, new)]) for a string or an interpolated string value."""
    if isinstance(value, str):
        new = _apply(str(value), prepared)
        if new is None or new == value:
            return None, []
        return String(new, getattr(value, "quote", '"')), [(str(value), new)]
    if isinstance(value, Interpolated):
        keys, pairs = [], []
        for t, v in value.keys:
            nv, p = _remap_value(v, prepared)
            keys.append((t, v if nv is None else nv))
            pairs.extend(p)
        return (Interpolated(tuple(keys)) if pairs else None), pairs
    return None, []


def _set_entry(plugin: Plugin, e: ParamEntry, value: Any) -> None:
    """Rewrite one occurrence of a parameter repeated over several blocks (``plugin[p] = v``
    would fold them into the first and delete the others). Mirrors ``Plugin.__setitem__``."""
    e.param.new_text = format_param(e.param.name, value)
    e.param.decoded, e.param.is_decoded = value, True
    e.block.dirty = True
    plugin._cache.pop(e.param.name, None)


def remap(scene: Scene, mappings: Sequence[tuple[str, str]]) -> list[Change]:
    """Rewrite path prefixes in every file parameter and ``#include`` line; returns the changes.

    Parameter edits go into the scene through the lossless writer (``vrtools.dump`` writes them).
    ``#include`` changes are only returned: write with :func:`write_remapped` (or take the texts
    from :func:`remapped_documents`), which splices them into the document text. Every file
    parameter the schema knows is remapped, also those V-Ray does not read in the current settings.
    ValueError for empty or contradictory mappings.
    """
    prepared = _prepare(mappings)
    order = {id(doc): i for i, doc in enumerate(scene.documents)}
    found: list[tuple[int, int, Change]] = []
    for plugin in scene.live_plugins():
        ps = schema_spec(plugin.type)
        if ps is None:
            continue
        for name in plugin.names():
            pspec = ps.params.get(name)
            if pspec is None or not pspec.is_file:
                continue
            entries = plugin.entries(name)
            edits = []
            for e in entries:
                if e.param.value is None and e.param.new_text is None:
                    continue
                try:
                    value = _entry_value(scene, e)
                except VrsceneError:
                    continue  # an undecodable value: the linter's business
                new, pairs = _remap_value(value, prepared)
                if new is None:
                    continue
                for old, newp in pairs:
                    offset, where = _entry_position(e, old)
                    found.append((order.get(id(e.document), 0), offset,
                                  Change(plugin.label, name, old, newp, f"{plugin.type}.{name}", where,
                                         e.document.path)))
                edits.append((e, new))
            if len(entries) == 1 and edits:
                plugin[name] = edits[0][1]
            else:
                for e, new in edits:
                    _set_entry(plugin, e, new)
    for inc in scene.includes:
        new = _apply(inc.node.path, prepared)
        if new is None or new == inc.node.path:
            continue
        found.append((order.get(id(inc.document), 0), inc.node.path_start,
                      Change(INCLUDE, None, inc.node.path, new, INCLUDE,
                             str(inc.document.loc(inc.node.path_start)), inc.document.path, inc)))
    found.sort(key=lambda f: (f[0], f[1]))
    return [c for _, _, c in found]


# ---- writing ------------------------------------------------------------------------------------

def _splice_includes(doc: Document, incs: list[Change]) -> str:
    """``emit_document(doc)`` with the paths of the given ``#include`` lines replaced.

    An include line is emitted verbatim, so its offset in the output is its offset in the source
    shifted by what the edited blocks before it grew or shrank (``emit_block``). A deleted block
    before it (which also eats a newline) is refused rather than guessed at.
    """
    text = emit_document(doc)
    blocks = [item for item in doc.items if isinstance(item, Block)]
    pieces: list[str] = []
    pos = 0
    for c in sorted(incs, key=lambda c: c.include.node.path_start):  # type: ignore[union-attr]
        node = c.include.node  # type: ignore[union-attr]
        delta = 0
        for b in blocks:
            if b.start >= node.start:
                break
            if b.deleted:
                raise ValueError(f"{c.location}: cannot remap this #include: a plugin before it was "
                                 f"deleted in the same file")
            if b.dirty:
                delta += len(emit_block(doc, b)) - (b.end - b.start)
        at = node.path_start + delta
        if text[at - 1:at] != '"' or text[at:at + len(c.old) + 1] != c.old + '"':
            raise ValueError(f"{c.location}: cannot locate this #include in the edited text")
        pieces.append(text[pos:at])
        pieces.append(c.new)
        pos = at + len(c.old)
    pieces.append(text[pos:])
    return "".join(pieces)


def remapped_documents(scene: Scene, changes: Sequence[Change]) -> dict[str, tuple[str, str]]:
    """file -> (old text, new text) for every document whose text changes: parameter edits from
    the scene, ``#include`` changes spliced in."""
    by_doc: dict[int, list[Change]] = {}
    for c in changes:
        if c.include is not None:
            by_doc.setdefault(id(c.include.document), []).append(c)
    out: dict[str, tuple[str, str]] = {}
    for doc in scene.documents:
        incs = by_doc.get(id(doc))
        if not incs and not doc.modified:
            continue
        new = _splice_includes(doc, incs) if incs else emit_document(doc)
        if new != doc.text:
            out[doc.path if doc.path is not None else "<string>"] = (doc.text, new)
    return out


def write_remapped(scene: Scene, changes: Sequence[Change], output: str | os.PathLike[str] | None = None,
                   *, in_place: bool = False) -> list[str]:
    """Write the remapped scene; returns the files written (the root's first when written).

    ``in_place``: every changed document is rewritten at its own path (each atomically: a temporary
    file beside it, then a rename; all texts are computed before the first write).
    ``output``: the root document goes to ``output`` (always written); ValueError when an
    included file would change too, since writing it would edit the source scene's files.
    """
    if (output is None) == (not in_place):
        raise ValueError("give either an output path or in_place=True")
    texts = remapped_documents(scene, changes)
    root = scene.root.path if scene.root.path is not None else "<string>"
    if in_place:
        if "<string>" in texts:
            raise ValueError("the scene was read from text: give an output path")
        order = sorted(texts, key=lambda p: p != root)
        for path in order:
            atomic_write_text(path, texts[path][1])
        return order
    assert output is not None
    others = [p for p in texts if p != root]
    if others:
        raise ValueError("paths in included files would change too (" + ", ".join(others)
                         + "): remap in place, or remap those files on their own")
    atomic_write_text(output, texts[root][1] if root in texts else emit_document(scene.root))
    return [os.fspath(output)]
