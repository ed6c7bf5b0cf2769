"""The semantic layer: a :class:`Scene` of :class:`Plugin` objects over one or more documents.

Repeated ``Type name`` blocks (per-frame animation) stay separate in the syntax tree and are merged
per parameter here: keyframes of ``interpolate`` values accumulate, a later plain value overrides.
Values are decoded on first access and cached; edits go to the syntax tree so that writing
re-emits only what changed.

The edit API is the only way to change a scene's text: ``plugin[param] = value`` (a Python value,
or a :class:`ParamEntry` whose text is copied as is), :meth:`Plugin.set_entry`, ``del
plugin[param]``, :meth:`Scene.add`, :meth:`Scene.remove` and :meth:`IncludeInfo.set_path`.
:meth:`Scene.changed_documents` says which files that changed, and :meth:`Scene.write` writes them
as one transaction.
"""

from __future__ import annotations

import os
import stat
from collections.abc import Iterator, Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from ..collector import collector_paused
from .._fsutil import WriteError, not_a_regular_file, write_files
from ..diagnostics import SourceLoc
from ..tasks import available_cores
from . import codecs
from .decode import DecodeBudget, Decoder, declared_bytes, default_budget, element_count, may_hold_payloads, references
from .errors import VrsceneError
from .names import PluginBase, check_include_path, check_reference_name, check_type_name
from .parser import parse_document
from .syntax import Block, Document, Include, Param, VCall, VName, VNode, VNumber, VString
from .values import Interpolated
from .writer import emit_document, format_param, param_text, source_include_path

_MISSING = object()
#: calls that decode to a small colour or vector, whose constructor checks its own float32 overflow
_SMALL_TUPLES = frozenset(("Color", "AColor", "Vector"))


@dataclass(slots=True)
class ParamEntry:
    """One occurrence of a parameter: the document and block it sits in."""

    document: Document
    block: Block
    param: Param

    @property
    def loc(self) -> SourceLoc | None:
        return None if self.param.is_new else self.document.loc(self.param.start)

    @property
    def value_loc(self) -> SourceLoc | None:
        node = self.param.value
        return None if node is None or self.param.new_text is not None else self.document.loc(node.start)

    @property
    def raw(self) -> str:
        """The value's exact source text (or the text an edit will write)."""
        if self.param.new_text is not None:
            return self.param.new_text[len(self.param.name) + 1:-1]
        node = self.param.value
        return self.document.text[node.start:node.end]  # type: ignore[union-attr]

    @property
    def name(self) -> str:
        return self.param.name

    @property
    def edited(self) -> bool:
        """Set or added through the edit API since the document was read."""
        return self.param.new_text is not None

    @property
    def value_offset(self) -> int | None:
        """Offset of the value in ``document.text``; None once edited (the text is the edit's)."""
        node = self.param.value
        return None if node is None or self.param.new_text is not None else node.start


@dataclass(frozen=True, slots=True)
class _Copied:
    """The value of a parameter set from another one's text: decoded from there when read."""

    document: Document
    node: VNode


class Plugin(PluginBase):
    """One plugin instance: its type, name and the blocks that define it, in file order.

    Kept small (a scene may hold millions): one block is held as is, several as a list, and the
    value cache is made at the first read."""

    __slots__ = ("type", "name", "scene", "_blocks", "_cache", "_index")

    def __init__(self, scene: "Scene", type_name: str, name: str | None, block: Block | None = None) -> None:
        self.type = type_name
        self.name = name
        self.scene = scene
        self._blocks: Block | list[Block] | None = block
        self._cache: dict[str, Any] | None = None
        self._index: tuple[list[ParamEntry], dict[str, list[ParamEntry]]] | None = None

    @property
    def blocks(self) -> list[tuple[Document, Block]]:
        """The (document, block) pairs that define the plugin, in file order (a new list)."""
        got = self._blocks
        if got is None:
            return []
        if type(got) is Block:
            return [(got.doc, got)]  # type: ignore[list-item]
        return [(b.doc, b) for b in got]  # type: ignore[union-attr, misc]

    @property
    def plain(self) -> bool:
        """Every live block of the plugin is :attr:`~vrtools.parse.syntax.Block.plain`: none of
        its values can fail to decode (no payload, no list), and none was edited."""
        got = self._blocks
        if type(got) is Block:
            return got.plain or got.deleted  # type: ignore[union-attr]
        return all(b.plain or b.deleted for b in got or ())  # type: ignore[union-attr]

    def _block_list(self) -> list[Block]:
        got = self._blocks
        return [] if got is None else [got] if type(got) is Block else got  # type: ignore[list-item, return-value]

    def _add_block(self, block: Block) -> None:
        got = self._blocks
        if got is None:
            self._blocks = block
        elif type(got) is Block:
            self._blocks = [got, block]  # type: ignore[list-item]
        else:
            got.append(block)  # type: ignore[union-attr]
        self._index = None

    def _all_deleted(self) -> bool:
        got = self._blocks
        if type(got) is Block:
            return got.deleted  # type: ignore[union-attr]
        return all(b.deleted for b in got or ())  # type: ignore[union-attr]

    # -- reading ------------------------------------------------------------------------------
    def _entries_index(self) -> tuple[list[ParamEntry], dict[str, list[ParamEntry]]]:
        """All live occurrences in file order and by name; built once, dropped on any edit."""
        if self._index is None:
            every = [ParamEntry(block.doc, block, p) for block in self._block_list()  # type: ignore[arg-type]
                     if not block.deleted for p in block.params if not p.deleted]
            by_name: dict[str, list[ParamEntry]] = {}
            for e in every:
                by_name.setdefault(e.param.name, []).append(e)
            self._index = (every, by_name)
        return self._index

    def _changed(self) -> None:
        self._index = None

    def entries(self, param: str | None = None) -> list[ParamEntry]:
        """Every live occurrence of ``param`` (or of all parameters), in file order."""
        every, by_name = self._entries_index()
        return list(every) if param is None else list(by_name.get(param, ()))

    @property
    def params(self) -> "ParamsView":
        """Mapping of parameter name to decoded (merged) value; decodes only what is read."""
        return ParamsView(self)

    def names(self) -> list[str]:
        """Parameter names in order of first appearance."""
        return list(dict.fromkeys(e.param.name for e in self.entries()))

    def __contains__(self, param: object) -> bool:
        return isinstance(param, str) and bool(self.entries(param))

    def __getitem__(self, param: str) -> Any:
        """The value stored in the file (decoded, merged over repeated blocks); KeyError if unset."""
        value = self._stored(param)
        if value is _MISSING:
            raise KeyError(f"plugin '{self.label}' has no parameter '{param}'")
        return value

    def get(self, param: str, default: Any = None) -> Any:
        """The stored value, or ``default`` when the file leaves the parameter out (like a dict).

        Parse knows no schema: V-Ray's default of an unset parameter is
        ``vrtools.schema.value(plugin, param)``."""
        value = self._stored(param)
        return default if value is _MISSING else value

    def _stored(self, param: str) -> Any:
        cache = self._cache
        if cache is None:
            cache = self._cache = {}
        elif param in cache:
            return cache[param]
        entries = self.entries(param)
        if not entries:
            return _MISSING
        value = _merge([self.scene.decode(e) for e in entries])
        cache[param] = value
        return value

    def _uncache(self, param: str) -> None:
        if self._cache is not None:
            self._cache.pop(param, None)

    def count(self, param: str) -> int | None:
        """Element count of a list parameter without decoding its payload (last occurrence)."""
        entries = self.entries(param)
        if not entries:
            return None
        e = entries[-1]
        copied = e.param.decoded if not e.param.is_decoded else None
        if isinstance(copied, _Copied):
            return element_count(copied.document, copied.node)
        if e.param.value is None or e.param.new_text is not None:
            value = self.get(param)
            return len(value) if hasattr(value, "__len__") else None
        return element_count(e.document, e.param.value)

    def raw(self, param: str) -> str:
        """Exact source text of the value (last occurrence)."""
        entries = self.entries(param)
        if not entries:
            raise KeyError(f"plugin '{self.label}' has no parameter '{param}'")
        return entries[-1].raw

    @property
    def label(self) -> str:
        return self.name if self.name is not None else self.type

    @property
    def document(self) -> Document:
        return self._block_list()[0].doc  # type: ignore[return-value]

    @property
    def path(self) -> str | None:
        """The file the plugin's first block came from."""
        return self.document.path

    @property
    def loc(self) -> SourceLoc:
        block = self._block_list()[0]
        doc = block.doc
        assert doc is not None
        return doc.loc(block.start) if block.start >= 0 else SourceLoc(doc.path, 0, 0)

    def param_loc(self, param: str) -> SourceLoc | None:
        entries = self.entries(param)
        return entries[-1].loc if entries else None

    # -- editing ------------------------------------------------------------------------------
    def __setitem__(self, param: str, value: Any) -> None:
        """Set a parameter: the first occurrence is rewritten, later ones removed.

        ``value`` is a Python value (written by :func:`~vrtools.parse.writer.format_value`), or a
        :class:`ParamEntry` of any plugin, whose value text is copied as is (a payload stays the
        same bytes and is not decoded to be copied)."""
        text, set_value = _edit(param, value)
        entries = self.entries(param)
        if entries:
            first, rest = entries[0], entries[1:]
            first.param.new_text = text
            first.block.dirty = True
            set_value(first.param)
            for e in rest:
                e.param.deleted = True
                e.block.dirty = True
        else:
            block = next(b for b in self._block_list() if not b.deleted)
            p = Param(-1, -1, param, None, -1, new_text=text)
            set_value(p)
            block.params.append(p)
            block.dirty = True
        self._uncache(param)
        self._changed()

    def set_entry(self, entry: ParamEntry, value: Any) -> None:
        """Rewrite one occurrence of a parameter where it is, leaving its other occurrences (the
        same parameter in repeated blocks) as they are; ``plugin[param] = value`` would fold them
        into the first. ``value`` as for ``plugin[param] = value``."""
        live = (not entry.param.deleted and any(b is entry.block and not b.deleted for b in self._block_list())
                and any(p is entry.param for p in entry.block.params))
        if not live:
            raise ValueError(f"parameter '{entry.param.name}' at {entry.loc} is not a live parameter "
                             f"of plugin '{self.label}'")
        text, set_value = _edit(entry.param.name, value)
        entry.param.new_text = text
        entry.block.dirty = True
        set_value(entry.param)
        self._uncache(entry.param.name)   # the same occurrences: the index still holds

    def __delitem__(self, param: str) -> None:
        entries = self.entries(param)
        if not entries:
            raise KeyError(f"plugin '{self.label}' has no parameter '{param}'")
        for e in entries:
            e.param.deleted = True
            e.block.dirty = True
        self._uncache(param)
        self._changed()

    def __repr__(self) -> str:
        return f"<Plugin {self.type} {self.name!r}>"


def _edit(param: str, value: Any) -> tuple[str, Callable[[Param], None]]:
    """The new ``param=...;`` text for a value or a copied entry, and how its value is read."""
    if isinstance(value, ParamEntry):
        src = value.param
        text = param_text(param, value.raw)
        if src.is_decoded:
            decoded = src.decoded
            return text, lambda p: _set_decoded(p, decoded)
        if isinstance(src.decoded, _Copied):
            lazy = src.decoded
        elif src.value is not None:
            lazy = _Copied(value.document, src.value)
        else:
            raise ValueError(f"parameter '{src.name}' at {value.loc} has no value to copy")
        return text, lambda p: _set_lazy(p, lazy)
    text = format_param(param, value)
    return text, lambda p: _set_decoded(p, value)


def _set_decoded(p: Param, value: Any) -> None:
    p.decoded = value
    p.is_decoded = True


def _set_lazy(p: Param, source: _Copied) -> None:
    p.decoded = source
    p.is_decoded = False


def _merge(values: list[Any]) -> Any:
    """Merge the values of repeated blocks: keyframes accumulate, a plain value overrides."""
    if len(values) == 1:
        return values[0]
    result: Any = None
    keys: dict[float, Any] = {}
    for v in values:
        if isinstance(v, Interpolated):
            if not isinstance(result, Interpolated):
                keys = {}
            keys.update(v.keys)
            result = Interpolated(tuple(sorted(keys.items(), key=lambda kv: kv[0])))
        else:
            result, keys = v, {}
    return result


class ParamsView(Mapping[str, Any]):
    """Read-only mapping over a plugin's parameters; values decode when read."""

    def __init__(self, plugin: Plugin) -> None:
        self._plugin = plugin

    def __getitem__(self, key: str) -> Any:
        return self._plugin[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._plugin.names())

    def __len__(self) -> int:
        return len(self._plugin.names())


@dataclass
class IncludeInfo:
    """An ``#include`` line, where it resolved, and whether its file was read.

    ``resolved``, ``loaded`` and ``reason`` say what the loader did with the path as it was read;
    :meth:`set_path` changes the line's path (written by :meth:`Scene.write`), not what was read.
    """

    document: Document
    node: Include
    resolved: str | None
    loaded: bool
    reason: str = ""

    @property
    def loc(self) -> SourceLoc:
        return self.document.loc(self.node.start)

    @property
    def path_loc(self) -> SourceLoc:
        """Where the path starts (just after the opening quote)."""
        return self.document.loc(self.node.path_start)

    @property
    def path(self) -> str:
        """The path the line holds: as read, or as :meth:`set_path` changed it."""
        return self.node.path

    @property
    def original_path(self) -> str:
        """The path as read from the file."""
        return source_include_path(self.document, self.node)

    @property
    def edited(self) -> bool:
        """Whether :meth:`set_path` changed the path (to something else than was read)."""
        return self.node.path != self.original_path

    def set_path(self, path: str) -> None:
        """Change the line's path; writing re-emits only the text between its quotes. ValueError
        for a path the line cannot hold (a double quote or a line break)."""
        self.node.path = check_include_path(path)


@dataclass(frozen=True)
class DocumentChange:
    """A document whose text the edits change: ``old`` as read, ``new`` as it would be written."""

    document: Document
    old: str
    new: str

    @property
    def path(self) -> str | None:
        """The file it was read from (None for text parsed without one)."""
        return self.document.path



#: Values whose compressed (ZIPB/ZIPC) payloads declare at least this many bytes inflate on
#: threads in :meth:`Scene.decode_each`; smaller ones, and plain hex (read under the GIL), are
#: mostly Python work that threads would only take turns at (on the corpus, every value on
#: threads made decoding 2-3x slower).
THREADED_PAYLOAD_BYTES = 1 << 18
THREADED_PAYLOAD_TEXT = 1 << 14      # the shortest text worth reading the header of


def _text_span(node: VNode | None) -> int:
    """How much text a value that may hold payloads spans (0 for any other value)."""
    return node.end - node.start if node is not None and may_hold_payloads(node) else 0


def _decode_threads() -> int:
    """Threads :meth:`Scene.decode_each` inflates on: the cores this process may use, at most 4."""
    return min(4, available_cores())


class Scene:
    """Plugins of a file and everything it includes, in file order."""

    def __init__(self, max_payload_bytes: int = codecs.DEFAULT_MAX_PAYLOAD_BYTES,
                 max_decoded_bytes: int | None = None) -> None:
        self.documents: list[Document] = []
        self.plugins: list[Plugin] = []
        self.includes: list[IncludeInfo] = []
        self.errors: list[VrsceneError] = []
        self.max_payload_bytes = max_payload_bytes
        self.max_decoded_bytes = max_decoded_bytes    # None: decode.default_budget of the files' size
        self._budget: DecodeBudget | None = None
        self._by_name: dict[str, Plugin] = {}
        self._unnamed: dict[str, Plugin] = {}
        self._decoders: dict[int, Decoder] = {}
        self._refs: dict[tuple[int, str | None], list[tuple[str, str | None, int]]] = {}
        self._live: list[Plugin] | None = None

    @property
    def root(self) -> Document:
        return self.documents[0]

    # -- lookup -------------------------------------------------------------------------------
    def __getitem__(self, name: str) -> Plugin:
        plugin = self.get(name)
        if plugin is None:
            raise KeyError(f"no plugin named '{name}'")
        return plugin

    def get(self, name: str, default: Plugin | None = None) -> Plugin | None:
        """The plugin called ``name``; a name-less settings block is found by its type."""
        p = self._by_name.get(name)
        if p is None:
            p = self._unnamed.get(name)
        return p if p is not None and p._blocks is not None and not p._all_deleted() else default

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and self.get(name) is not None

    def __iter__(self) -> Iterator[Plugin]:
        return iter(self.live_plugins())

    def __len__(self) -> int:
        return len(self.live_plugins())

    def live_plugins(self) -> list[Plugin]:
        """Plugins not removed, in file order (cached until a plugin is added or removed)."""
        if self._live is None:
            self._live = [p for p in self.plugins if not p._all_deleted()]
        return list(self._live)

    def of_type(self, *types: str) -> list[Plugin]:
        """Plugins of the given type(s), in file order."""
        return [p for p in self.live_plugins() if p.type in types]

    # -- building (used by the loader and the API) --------------------------------------------
    def _register(self, doc: Document, block: Block, strict: bool) -> None:
        self._live = None
        table = self._by_name if block.name is not None else self._unnamed
        key = block.name if block.name is not None else block.type
        plugin = table.get(key)
        if plugin is not None and plugin.type != block.type:
            err = doc.error(f"plugin '{key}' is already defined as '{plugin.type}' at {plugin.loc}; "
                            f"found a '{block.type}' block of the same name", block.start)
            if strict:
                raise err
            self.errors.append(err)
            orphan = Plugin(self, block.type, block.name)
            orphan._add_block(block)
            self.plugins.append(orphan)
            return
        if plugin is None:
            plugin = Plugin(self, block.type, block.name)
            table[key] = plugin
            self.plugins.append(plugin)
        plugin._add_block(block)

    def _register_all(self, doc: Document, blocks: list[Block], strict: bool) -> None:
        """Register a document's blocks in order: the loader's loop (one plugin per new name)."""
        self._live = None
        by_name, append = self._by_name, self.plugins.append
        for block in blocks:
            name = block.name
            if name is None or name in by_name:
                self._register(doc, block, strict)
                continue
            plugin = by_name[name] = Plugin(self, block.type, name, block)
            append(plugin)

    def add(self, type_name: str, name: str | None, params: Mapping[str, Any] | None = None,
            *, document: Document | None = None) -> Plugin:
        """Create a plugin, written at the end of ``document`` (the root file by default)."""
        check_type_name(type_name)
        if name is not None:
            check_reference_name(name)
        if name is not None and name in self:
            raise ValueError(f"a plugin named '{name}' already exists")
        doc = document or self.root
        block = Block(-1, -1, type_name, name, doc, [], new_text="", dirty=True, closed=False)
        doc.appended.append(block)
        self._register(doc, block, strict=True)
        plugin = self.get(name if name is not None else type_name)
        assert plugin is not None
        for key, value in (params or {}).items():
            plugin[key] = value
        return plugin

    def remove(self, plugin: Plugin | str) -> None:
        """Delete a plugin and all its blocks."""
        p = self[plugin] if isinstance(plugin, str) else plugin
        for block in p._block_list():
            block.deleted = True
        p._changed()
        self._live = None

    # -- decoding -----------------------------------------------------------------------------
    def _source(self, entry: ParamEntry) -> tuple[Document, VNode]:
        """The document and node an undecoded occurrence decodes from (a copied value's own)."""
        source = entry.param.decoded
        return (source.document, source.node) if isinstance(source, _Copied) else (entry.document, entry.param.value)

    def _decoder(self, doc: Document) -> Decoder:
        dec = self._decoders.get(id(doc))
        if dec is None:
            dec = self._decoders[id(doc)] = Decoder(doc, self.max_payload_bytes, self.decode_budget)
        return dec

    def decode(self, entry: ParamEntry) -> Any:
        """The decoded value of one occurrence of a parameter (cached on it); VrsceneError for a
        payload that does not decode."""
        p = entry.param
        if not p.is_decoded:
            doc, node = self._source(entry)
            dec = self._decoder(doc)
            kind = type(node)
            if kind is VNumber or kind is VString or kind is VName or kind is VCall and node.name in _SMALL_TUPLES:
                p.decoded = dec.value(node)   # plain values, or a colour/vector that checks its own overflow
            else:
                with np.errstate(over="ignore"):  # 1e999 reads as inf, as in V-Ray; lint reports it
                    p.decoded = dec.value(node)  # type: ignore[arg-type]
            p.is_decoded = True
        return p.decoded

    def decode_each(self, entries: list[ParamEntry], *, threads: int | None = None) -> list[VrsceneError | None]:
        """Decode every occurrence as :meth:`decode` does; the error of each (None: it decoded),
        in order. When the payloads among them fit in what is left of the decode budget, the
        values whose compressed payloads declare :data:`THREADED_PAYLOAD_BYTES` or more inflate on
        ``threads`` threads (default: this process's cores, at most 4; zlib inflates without the
        GIL): the values, errors and budget are those of decoding them one by one. Otherwise (a
        budget that would run out part-way) they decode one by one, in order, so that which
        payload exceeds it never depends on timing."""
        def one(entry: ParamEntry) -> VrsceneError | None:
            try:
                self.decode(entry)
            except VrsceneError as err:
                return err
            return None

        count = threads if threads is not None else _decode_threads()
        pending = list({id(e.param): e for e in entries if not e.param.is_decoded}.values())
        done: dict[int, VrsceneError | None] = {}
        sources = [self._source(e) for e in pending] if count > 1 else []
        big = [e for e, (doc, node) in zip(pending, sources)
               if _text_span(node) >= THREADED_PAYLOAD_TEXT
               and declared_bytes(doc, node, compressed_only=True) >= THREADED_PAYLOAD_BYTES]
        if len(big) > 1:
            if sum(declared_bytes(doc, node) for doc, node in sources if may_hold_payloads(node)) \
                    <= self.decode_budget.remaining:
                for doc, _ in sources:
                    self._decoder(doc)          # made here: the threads only read the table
                with ThreadPoolExecutor(max_workers=min(count, len(big))) as pool:
                    done = {id(e.param): err for e, err in zip(big, pool.map(one, big))}
        return [done[id(e.param)] if id(e.param) in done else one(e) for e in entries]

    @property
    def decode_budget(self) -> DecodeBudget:
        """The total bytes this scene's payloads may inflate to, shared by all its files (set at the
        first decode: ``max_decoded_bytes``, else a default relative to the files' size)."""
        if self._budget is None:
            limit = self.max_decoded_bytes
            if limit is None:
                limit = default_budget(sum(len(d.text) for d in self.documents))
            self._budget = DecodeBudget(limit)
        return self._budget

    def references(self, entry: ParamEntry) -> list[tuple[str, str | None, int]]:
        """(plugin, output or None, offset) of every reference in a parameter's value, from the
        syntax alone; cached, since the schema check and several lint rules all ask."""
        key = (id(entry.param), entry.param.new_text)   # an edit gives a new key, never a stale answer
        cached = self._refs.get(key)
        if cached is None:
            node = entry.param.value
            cached = [] if node is None or entry.param.new_text is not None else references(entry.document, node)
            self._refs[key] = cached
        return cached

    def reuse_decoded(self, old: "Scene") -> int:
        """Take over the decoded values of ``old`` (an earlier load of the same files) for every
        block whose text is the same here, so that reading a file again after an edit (lint
        re-checks what it fixed) inflates only what changed. Decoded values are immutable, so
        both scenes may hold them. Returns how many values were taken over."""
        taken = 0
        old_docs = {d.path: d for d in old.documents if d.path is not None}
        for doc in self.documents:
            src = old_docs.get(doc.path)
            if src is None:
                continue
            candidates: dict[tuple[str, str | None, int], list[Block]] = {}
            for b in src.nodes:
                if type(b) is Block and b.parsed and not b.deleted and any(  # type: ignore[union-attr]
                        p.is_decoded and p.new_text is None for p in b.params):  # type: ignore[union-attr]
                    candidates.setdefault((b.type, b.name, b.end - b.start), []).append(b)  # type: ignore[union-attr]
            if not candidates:
                continue
            for b in doc.nodes:
                if type(b) is not Block:
                    continue
                found = candidates.get((b.type, b.name, b.end - b.start))  # type: ignore[union-attr]
                if not found:
                    continue
                text = doc.text[b.start:b.end]
                for i, ob in enumerate(found):
                    if src.text[ob.start:ob.end] != text:
                        continue
                    del found[i]
                    for p, op in zip(b.params, ob.params):  # type: ignore[union-attr]
                        if op.is_decoded and op.new_text is None and not op.deleted:
                            p.decoded, p.is_decoded = op.decoded, True
                            taken += 1
                    break
        return taken

    def decode_all(self) -> int:
        """Decode every value of every plugin (validates all payloads; :meth:`decode_each`);
        returns how many. Raises the first error in file order."""
        entries = [e for plugin in self.live_plugins() for e in plugin.entries()]
        for err in self.decode_each(entries):
            if err is not None:
                raise err
        return len(entries)

    # -- writing ------------------------------------------------------------------------------
    def changed_documents(self) -> list[DocumentChange]:
        """The documents whose text the edits change (emitted text differs from what was read),
        in document order (the root first)."""
        out = []
        for doc in self.documents:
            new = emit_document(doc)
            if new is not doc.text and new != doc.text:
                out.append(DocumentChange(doc, doc.text, new))
        return out

    def write(self, targets: Mapping[Document, str | os.PathLike[str]] | None = None, *,
              in_place: bool = True, changes: list[DocumentChange] | None = None) -> list[str]:
        """Write every changed document as one transaction; returns the files written, in
        document order.

        A changed document goes back to the file it was read from (``in_place``; with
        ``in_place=False`` one not in ``targets`` is a ValueError and nothing is written). A
        document in ``targets`` goes to the path given there, changed or not. Every temporary
        file is written (beside its target) before the first rename; if any step fails the
        temporaries are removed, every original stays byte-identical and :class:`VrsceneError`
        names the file. A file keeps its permission bits; a symbolic link is written through
        (to its target); the text is written exactly (byte order mark and line endings kept).

        ``changes``: what :meth:`changed_documents` returned, for a caller that has just asked
        (it emits every document: on a 200 MB scene about a second) and made no edit since.
        """
        targets = dict(targets or {})
        known = {id(d) for d in self.documents}
        for doc in targets:
            if id(doc) not in known:
                raise ValueError(f"document '{doc.path or '<string>'}' is not part of this scene")
        changed = {id(c.document): c for c in (self.changed_documents() if changes is None else changes)}
        plan: list[tuple[str, str]] = []
        for doc in self.documents:
            change = changed.get(id(doc))
            if doc in targets:
                dest = os.fspath(targets[doc])
            elif change is None:
                continue
            elif not in_place:
                raise ValueError(f"'{doc.path or '<string>'}' has edits and would be rewritten in place "
                                 f"(pass in_place=True, or give it a target path)")
            elif doc.path is None:
                raise ValueError("the scene was read from text: give its document a target path")
            else:
                dest = doc.path
            plan.append((dest, change.new if change is not None else doc.text))
        try:
            write_files([(dest, text.encode("utf-8")) for dest, text in plan])
        except WriteError as err:
            raise VrsceneError(f"cannot write: {err.reason}" + "".join(
                f"; could not put back '{p}' (its original bytes are in '{k}')" for p, k in err.not_restored),
                err.path, 0, 0, kind="write") from err
        return [dest for dest, _ in plan]


# ---- loading ------------------------------------------------------------------------------------

def read_text(path: str) -> str:
    """A file's text, exactly (no newline translation); a clear error for non-UTF-8 bytes.

    Only a regular file is read: a folder, a FIFO, a device or a socket is refused before any
    byte is read (``/dev/zero`` would fill memory, a FIFO would block forever). The file is
    opened without blocking and checked again on the open descriptor, so nothing swapped in
    between the two checks is read either."""
    special = not_a_regular_file(path)
    if special is not None:
        raise VrsceneError(special.replace("not a file", "expected a .vrscene file"), path, 0, 0)
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0)
                     | getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_BINARY", 0))
    except FileNotFoundError:
        raise VrsceneError("file does not exist", path, 0, 0) from None
    except IsADirectoryError:
        raise VrsceneError("is a folder, expected a .vrscene file", path, 0, 0) from None
    except OSError as exc:
        raise VrsceneError(f"cannot read: {exc.strerror}", path, 0, 0) from None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise VrsceneError("is not a regular file, expected a .vrscene file", path, 0, 0)
        with open(fd, "rb", closefd=False) as fh:
            data = fh.read()
    except OSError as exc:
        raise VrsceneError(f"cannot read: {exc.strerror}", path, 0, 0) from None
    finally:
        os.close(fd)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        col = exc.start - (data.rfind(b"\n", 0, exc.start) + 1) + 1
        raise VrsceneError(f"byte 0x{data[exc.start]:02X} is not valid UTF-8: expected a UTF-8 text file",
                           path, line, col) from None


class _Loader:
    def __init__(self, scene: Scene, root: str, follow: bool, recover: bool) -> None:
        self.scene = scene
        self.root = os.path.realpath(root)
        self.follow = follow
        self.recover = recover
        self.loaded: set[str] = set()

    def fail(self, err: VrsceneError) -> None:
        err.kind = "include"
        if not self.recover:
            raise err
        self.scene.errors.append(err)

    def add_text(self, text: str, display: str | None, real: str | None, stack: tuple[str, ...]) -> None:
        try:
            doc = parse_document(text, display, recover=self.recover)
        except VrsceneError:
            raise
        self.scene.documents.append(doc)
        self.scene.errors.extend(doc.errors)
        if real:
            self.loaded.add(real)
        strict = not self.recover
        blocks: list[Block] = []
        with collector_paused():   # as in the reader: a plugin per block, no garbage cycles made
            for item in doc.nodes:
                kind = type(item)
                if kind is Block:
                    blocks.append(item)  # type: ignore[arg-type]
                elif kind is Include:
                    self.scene._register_all(doc, blocks, strict)
                    blocks = []
                    self.include(doc, item, display, stack + ((real,) if real else ()))  # type: ignore[arg-type]
            self.scene._register_all(doc, blocks, strict)

    def include(self, doc: Document, node: Include, display: str | None, stack: tuple[str, ...]) -> None:
        info = IncludeInfo(doc, node, None, False)
        self.scene.includes.append(info)
        if not self.follow:
            info.reason = "includes not followed"
            return
        base = os.path.dirname(display) if display else os.getcwd()
        target = os.path.normpath(os.path.join(base, node.path))
        if not os.path.exists(target) and "\\" in node.path:
            alt = os.path.normpath(os.path.join(base, node.path.replace("\\", "/")))
            if os.path.exists(alt):
                target = alt
        info.resolved = target
        real = os.path.realpath(target)
        if os.path.commonpath([self.root, real]) != self.root:
            info.reason = "outside the allowed root"
            self.fail(doc.error(f"include '{node.path}' resolves to '{real}', outside the allowed root "
                                f"'{self.root}'", node.path_start))
            return
        if real in stack:
            chain = " -> ".join(os.path.basename(s) for s in (*stack, real))
            info.reason = "include cycle"
            self.fail(doc.error(f"include cycle: {chain}", node.path_start))
            return
        special = not_a_regular_file(real)
        if special is not None:   # a folder, FIFO or device: refused before opening
            info.reason = "not a regular file"
            self.fail(doc.error(f"included file '{node.path}' {special} (looked for '{target}')",
                                node.path_start))
            return
        if not os.path.isfile(real):
            info.reason = "missing"
            self.fail(doc.error(f"included file '{node.path}' does not exist (looked for '{target}')",
                                node.path_start))
            return
        if real in self.loaded:
            info.reason = "already included"
            return
        try:
            text = read_text(target)
        except VrsceneError as err:
            info.reason = "unreadable"
            self.fail(doc.error(f"included file '{node.path}': {err.message}", node.path_start))
            return
        info.loaded = True
        self.add_text(text, target, real, stack)


def load(path: str | os.PathLike[str], *, follow_includes: bool = True, include_root: str | None = None,
         recover: bool = False, max_payload_bytes: int = codecs.DEFAULT_MAX_PAYLOAD_BYTES,
         max_decoded_bytes: int | None = None) -> Scene:
    """Read a .vrscene file and, by default, the files it includes.

    Includes resolve relative to the including file and must stay below ``include_root`` (the root
    file's folder by default). Payloads are not decoded until read. With ``recover`` every error is
    collected in ``Scene.errors`` and every readable block is kept; otherwise the first error raises
    :class:`VrsceneError`. ``max_decoded_bytes`` bounds what all payloads together may inflate to
    (default: ``decode.default_budget``, 64 times the files' size within [1 GiB, half the memory]).
    """
    display = os.fspath(path)
    scene = Scene(max_payload_bytes, max_decoded_bytes)
    root = include_root if include_root is not None else (os.path.dirname(os.path.abspath(display)))
    loader = _Loader(scene, root, follow_includes, recover)
    text = read_text(display)
    loader.add_text(text, display, os.path.realpath(display), ())
    return scene


def loads(text: str, *, path: str | None = None, follow_includes: bool = False,
          include_root: str | None = None, recover: bool = False,
          max_payload_bytes: int = codecs.DEFAULT_MAX_PAYLOAD_BYTES, max_decoded_bytes: int | None = None) -> Scene:
    """Parse .vrscene text. ``path`` names it in errors and is where includes resolve from."""
    scene = Scene(max_payload_bytes, max_decoded_bytes)
    base = os.path.dirname(os.path.abspath(path)) if path else os.getcwd()
    loader = _Loader(scene, include_root or base, follow_includes, recover)
    loader.add_text(text, path, os.path.realpath(path) if path else None, ())
    return scene


def dumps(scene: Scene) -> str:
    """The root file's text with every edit applied; byte-identical when nothing was edited."""
    return emit_document(scene.root)


def dump(scene: Scene, path: str | os.PathLike[str], *, write_includes: bool = False) -> None:
    """Write the root file to ``path``, atomically. Edited included files are written back to their
    own paths (in the same transaction, :meth:`Scene.write`) only with ``write_includes``;
    otherwise their unsaved edits are an error."""
    changes = scene.changed_documents()
    pending = [c.document for c in changes if c.document is not scene.root]
    if pending and not write_includes:
        raise ValueError("included files have unsaved edits: " + ", ".join(str(d.path) for d in pending)
                         + " (pass write_includes=True)")
    scene.write({scene.root: path}, in_place=write_includes, changes=changes)
