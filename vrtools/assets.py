"""The files a scene references, and rewriting their path prefixes (``vrtool assets``).

:func:`list_assets` lists every file a scene names: the parameters the schema marks as files
(``BitmapBuffer.file``, ``GeomMeshFile.file``, ``LightIES.ies_file``, ``VRayScene.filepath``, ...)
that V-Ray reads with the plugin's current settings, and every ``#include`` line. The references
and where their files are come from :mod:`vrtools.vray.files` (shared with the linter's VR205
missing-file and VR206 windows-path rules): relative to the scene's folder and the including
file's folder, ``${VAR}`` expanded, ``VRAY_ASSETS_PATH`` searched, tile and frame patterns
(``<UDIM>``, ``<UVTILE>``, ``####``, ``%04d``, ``<frameNum>``, ``frame_sequence=1``) globbed.
``#include`` lines are taken as the loader resolved them (relative to the including file).

:func:`remap` rewrites path prefixes (``Z:\\proj`` -> ``/mnt/proj`` and back) in every file
parameter and ``#include`` line through parse's edit API: only the edited parameters and include
lines are re-emitted, each string keeps its quote style. :func:`write_remapped` writes the changed
files as one transaction (``Scene.write``).
"""

from __future__ import annotations

import os
import re
from dataclasses import asdict, dataclass, field
from typing import Any, Iterable, Sequence

from .parse import IncludeInfo, Interpolated, Scene, String, VrsceneError, load
from .vray import files as vray_files
from .vray.files import INCLUDE, FileRef, Location

_DRIVE_ONLY = re.compile(r"^[A-Za-z]:$")


# ---- listing ------------------------------------------------------------------------------------

@dataclass
class AssetRef:
    """One line of the asset report: a file reference, where it is, and whether the file is there."""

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

    @classmethod
    def of(cls, ref: FileRef, where: Location) -> "AssetRef":
        return cls(ref.label, ref.param, ref.path, where.resolved, where.exists, ref.kind, str(ref.loc),
                   ref.pattern, ref.windows_path, where.reason, list(where.looked), list(where.matches))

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

    File parameters V-Ray does not read with the current settings (``load_file=0``, irradiance
    map ``file`` unless ``mode`` is "From file", ...) and empty strings are left out. Edits (those
    of :func:`remap` among them) are in the scene: an ``#include`` whose path was changed is
    resolved as written now (the file it names is not read). ``changes`` is accepted for
    compatibility and not needed.
    """
    return [AssetRef.of(ref, vray_files.locate(ref, scene)) for ref in vray_files.file_refs(scene)]


def missing(refs: Iterable[AssetRef]) -> list[AssetRef]:
    return [r for r in refs if not r.exists]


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
    return vray_files.is_windows_path(p) or bool(_DRIVE_ONLY.match(p))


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


def remap(scene: Scene, mappings: Sequence[tuple[str, str]]) -> list[Change]:
    """Rewrite path prefixes in every file parameter and ``#include`` line; returns the changes.

    Every edit goes into the scene through parse's edit API: a parameter is rewritten where it is
    (each occurrence of one repeated over several blocks in its own block), an ``#include`` line
    gets its new path; write them with :func:`write_remapped` (or ``Scene.write``). Every file
    parameter the schema knows is remapped, also those V-Ray does not read in the current
    settings. ValueError for empty or contradictory mappings.
    """
    prepared = _prepare(mappings)
    order = {id(doc): i for i, doc in enumerate(scene.documents)}
    found: list[tuple[int, int, Change]] = []
    for plugin in scene.live_plugins():
        wanted = vray_files.file_params(plugin.type)
        if not wanted:
            continue
        for name in plugin.names():
            if name not in wanted:
                continue
            entries = plugin.entries(name)
            edits = []
            for e in entries:
                if e.value_offset is None and not e.edited:
                    continue   # no value to read (the recovering reader kept a broken one)
                try:
                    value = scene.decode(e)
                except VrsceneError:
                    continue  # an undecodable value: the linter's business
                new, pairs = _remap_value(value, prepared)
                if new is None:
                    continue
                for old, newp in pairs:
                    offset, where = vray_files.string_position(e, old)
                    found.append((order.get(id(e.document), 0), offset,
                                  Change(plugin.label, name, old, newp, f"{plugin.type}.{name}", str(where),
                                         e.document.path)))
                edits.append((e, new))
            if len(entries) == 1 and edits:
                plugin[name] = edits[0][1]
            else:
                for e, new in edits:
                    plugin.set_entry(e, new)
    for inc in scene.includes:
        old_path = inc.path
        new = _apply(old_path, prepared)
        if new is None or new == old_path:
            continue
        where = inc.path_loc
        inc.set_path(new)
        found.append((order.get(id(inc.document), 0), inc.node.path_start,
                      Change(INCLUDE, None, old_path, new, INCLUDE, str(where), inc.document.path, inc)))
    found.sort(key=lambda f: (f[0], f[1]))
    return [c for _, _, c in found]


# ---- writing ------------------------------------------------------------------------------------

def remapped_documents(scene: Scene, changes: Sequence[Change] = ()) -> dict[str, tuple[str, str]]:
    """file -> (old text, new text) for every document whose text the scene's edits change
    (``Scene.changed_documents``); ``changes`` is accepted for compatibility and not needed."""
    return {c.path if c.path is not None else "<string>": (c.old, c.new) for c in scene.changed_documents()}


def write_remapped(scene: Scene, changes: Sequence[Change] = (), output: str | os.PathLike[str] | None = None,
                   *, in_place: bool = False) -> list[str]:
    """Write the remapped scene as one transaction (``Scene.write``); returns the files written
    (the root's first when written).

    ``in_place``: every changed document is rewritten at its own path (all temporaries are written
    beside their targets before the first rename; a failure leaves every file as it was).
    ``output``: the root document goes to ``output`` (always written); ValueError when an
    included file would change too, since writing it would edit the source scene's files.
    VrsceneError, naming the file, when a write fails.
    """
    if (output is None) == (not in_place):
        raise ValueError("give either an output path or in_place=True")
    changed = scene.changed_documents()
    if in_place:
        if any(c.path is None for c in changed):
            raise ValueError("the scene was read from text: give an output path")
        return scene.write(changes=changed)
    assert output is not None
    others = [c.path or "<string>" for c in changed if c.document is not scene.root]
    if others:
        raise ValueError("paths in included files would change too (" + ", ".join(others)
                         + "): remap in place, or remap those files on their own")
    scene.write({scene.root: output}, in_place=False, changes=changed)
    return [os.fspath(output)]
