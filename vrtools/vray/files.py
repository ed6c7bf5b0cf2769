"""A scene's file references, and where those files are, resolved the way V-Ray resolves them.

The one place that knows which parameters name files (the schema marks them: ``BitmapBuffer.file``,
``GeomMeshFile.file``, ``LightIES.ies_file``, ``VRayScene.filepath``, ...), which of them V-Ray reads
with a plugin's current settings (``BitmapBuffer.load_file``, irradiance map ``mode``, ...), and
how a path is looked for: ``${VAR}`` expanded, relative to the scene's folder and the including
file's folder, ``VRAY_ASSETS_PATH`` searched, tile and frame patterns (``<UDIM>``, ``<UVTILE>``,
``####``, ``%04d``, ``<frameNum>``, ``frame_sequence=1``) globbed.

:func:`file_refs` lists a scene's references as :class:`FileRef` (file parameters and ``#include``
lines, in file order); :func:`locate` says whether one's file is there. ``vrtool assets``, ``vrtool
info`` and the lint rules VR205 missing-file and VR206 windows-path all read them from here.
"""

from __future__ import annotations

import glob
import os
import re
from dataclasses import dataclass, field
from functools import lru_cache

from ..diagnostics import SourceLoc
from ..parse import IncludeInfo, ParamEntry, Plugin, Scene, VrsceneError
from ..parse.values import key_values
from ..parse.syntax import Document
from ..schema import spec as schema_spec
from ..schema import value as schema_value

INCLUDE = "#include"

#: (plugin, file parameter) -> (switch parameter, the values with which V-Ray reads the file).
READ_WHEN: dict[tuple[str, str], tuple[str, frozenset]] = {
    ("SettingsIrradianceMap", "file"): ("mode", frozenset({2})),      # 2=From file
    ("SettingsLightCache", "file"): ("mode", frozenset({2})),         # 2=From File
    ("SettingsCaustics", "file"): ("mode", frozenset({1})),           # 1=From file
    ("CameraPhysical", "lens_file"): ("distortion_type", frozenset({2})),  # 2=Lens file (guide 6.7)
    ("VRayStereoscopicSettings", "shademap_file"): ("sm_mode", frozenset({2})),  # 2=Use shade map
    ("BitmapBuffer", "file"): ("load_file", frozenset({1, True})),
    ("PhxShaderCache", "cache_path"): ("cache_load", frozenset({1, True})),
    ("TexOCIO", "config_file"): ("config_src", frozenset({0, 2})),    # 0=Auto, 2=File
}

WINDOWS_ABSOLUTE = re.compile(r"^(?:[A-Za-z]:[\\/]|\\\\[^\\])")
_TOKENS = re.compile(r"<udim>|<uvtile>|<u>|<v>|<framenum>|\$n?[uv]|#+|%0?\d*d", re.IGNORECASE)
_ENV = re.compile(r"\$\{(\w+)\}")


def on_windows() -> bool:
    return os.name == "nt"


def is_windows_path(path: str) -> bool:
    """``C:\\...``, ``C:/...`` or ``\\\\server\\share``: absolute only on Windows."""
    return bool(WINDOWS_ABSOLUTE.match(path))


# ---- which parameters name files, and which V-Ray reads ----------------------------------------

@lru_cache(maxsize=None)
def file_params(plugin_type: str) -> frozenset[str]:
    """The parameters of a plugin type the schema marks as files (empty for unknown types)."""
    spec = schema_spec(plugin_type)
    return frozenset(n for n, ps in spec.params.items() if ps.is_file) if spec is not None else frozenset()


def is_read(plugin: Plugin, param: str) -> bool:
    """Whether V-Ray reads this file parameter with the plugin's current settings."""
    switch = READ_WHEN.get((plugin.type, param))
    if switch is None:
        return True
    name, values = switch
    value = schema_value(plugin, name)
    if value is None:
        return True
    keys = key_values(value)
    return any(k in values for k in keys)


def is_frame_sequence(plugin: Plugin) -> bool:
    """A ``BitmapBuffer`` with ``frame_sequence=1``: its file name's last number is the frame."""
    return plugin.type == "BitmapBuffer" and bool(schema_value(plugin, "frame_sequence"))


# ---- the references -----------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class FileRef:
    """One file a scene names: one path of a file parameter (an animated value gives one per
    distinct path) or an ``#include`` line; where it is written, and in which document."""

    path: str                       #: the path as written (as edited, once edited)
    document: Document              #: the file that holds it
    offset: int                     #: where it is written in ``document.text`` (for ordering)
    loc: SourceLoc                  #: where it is written (the string; an edited value's name)
    plugin: Plugin | None = None    #: the plugin naming it; None for an ``#include``
    param: str | None = None        #: the file parameter; None for an ``#include``
    entry: ParamEntry | None = None  #: the occurrence of the parameter holding it
    include: IncludeInfo | None = None  #: the ``#include`` line
    read: bool = True               #: V-Ray reads it with the plugin's current settings

    @property
    def kind(self) -> str:
        """``"BitmapBuffer.file"``, ... or ``"#include"``."""
        return INCLUDE if self.plugin is None else f"{self.plugin.type}.{self.param}"

    @property
    def label(self) -> str:
        """The plugin's name, or ``"#include"``."""
        return INCLUDE if self.plugin is None else self.plugin.label

    @property
    def sequence(self) -> bool:
        """A ``BitmapBuffer`` with ``frame_sequence=1`` (asked when needed: it decodes a value)."""
        return self.plugin is not None and is_frame_sequence(self.plugin)

    @property
    def pattern(self) -> bool:
        """A tile or frame pattern (or a frame-sequence bitmap): it names several files."""
        return self.plugin is not None and (pattern_of(self.path) is not None or self.sequence)

    @property
    def windows_path(self) -> bool:
        return is_windows_path(self.path)


def _find(e: ParamEntry, path: str) -> int | None:
    """Offset of the quoted string ``path`` in the entry's source text (None once edited)."""
    start = e.value_offset
    if start is None:
        return None
    raw = e.raw
    hits = [i for i in (raw.find(f'"{path}"'), raw.find(f"'{path}'")) if i >= 0]
    return start + min(hits) if hits else None


def string_position(entry: ParamEntry, path: str) -> tuple[int, SourceLoc]:
    """(offset, where) of the quoted string ``path`` in the entry's value as read; else (an edited
    value, or a path not written as such) of the value, else of the parameter's name."""
    at = _find(entry, path)
    if at is not None:
        return at, entry.document.loc(at)
    start = entry.param.start if entry.param.start >= 0 else 1 << 62
    return start, entry.value_loc or entry.loc or entry.document.loc(0)


def _position(plugin: Plugin, param: str, path: str) -> tuple[ParamEntry | None, Document, int, SourceLoc]:
    """Where ``path`` is written: the last occurrence of the parameter holding it as read, else
    the last occurrence (its value, else its name), else the plugin."""
    entries = plugin.entries(param)
    for e in reversed(entries):
        if _find(e, path) is not None:
            return (e, e.document, *string_position(e, path))
    if entries:
        return (entries[-1], entries[-1].document, *string_position(entries[-1], path))
    doc, block = plugin.blocks[0]
    return None, doc, max(block.start, 0), plugin.loc


def param_refs(scene: Scene, *, unread: bool = False) -> list[FileRef]:
    """Every distinct non-empty path of every file parameter, by plugin in file order (each
    plugin's parameters in order of appearance). Parameters V-Ray does not read with the current
    settings are left out unless ``unread``; a value that does not decode is skipped (lint's VR003
    reports it)."""
    out: list[FileRef] = []
    for plugin in scene.live_plugins():
        wanted = file_params(plugin.type)
        if not wanted:
            continue  # most plugin types have no file parameter: their parameters are not listed
        for param in plugin.names():
            if param not in wanted:
                continue
            read = is_read(plugin, param)
            if not read and not unread:
                continue
            try:
                value = plugin.get(param)
            except VrsceneError:
                continue
            keys = key_values(value)
            for path in dict.fromkeys(str(k) for k in keys if isinstance(k, str) and k.strip()):
                entry, doc, offset, loc = _position(plugin, param, path)
                out.append(FileRef(path, doc, offset, loc, plugin, param, entry, None, read))
    return out


def include_refs(scene: Scene) -> list[FileRef]:
    """Every ``#include`` line of the scene's documents, in the order the loader met them."""
    return [FileRef(inc.path, inc.document, inc.node.path_start, inc.path_loc, include=inc)
            for inc in scene.includes]


def file_refs(scene: Scene, *, includes: bool = True, unread: bool = False) -> list[FileRef]:
    """Every file the scene references in file order (document, then position): the file
    parameters' paths (:func:`param_refs`) and, with ``includes``, the ``#include`` lines."""
    order = {id(doc): i for i, doc in enumerate(scene.documents)}
    refs = param_refs(scene, unread=unread) + (include_refs(scene) if includes else [])
    return sorted(refs, key=lambda r: (order.get(id(r.document), 0), r.offset))


# ---- where the files are ------------------------------------------------------------------------

def pattern_of(path: str) -> str | None:
    """A glob for a path with tile or frame tokens, else None."""
    if not _TOKENS.search(path):
        return None
    return _TOKENS.sub("*", glob.escape(path))


def _frame_pattern(path: str) -> str:
    """A glob where the last number of the file name (else the end of its stem) is any frame."""
    head, name = os.path.split(path)
    stem, ext = os.path.splitext(name)
    digits = list(re.finditer(r"\d+", stem))
    if digits:
        d = digits[-1]
        stem = glob.escape(stem[:d.start()]) + "*" + glob.escape(stem[d.end():])
    else:
        stem = glob.escape(stem) + "*"
    return os.path.join(glob.escape(head), stem + glob.escape(ext))


def _exists(candidate: str, pattern: bool) -> bool:
    return bool(glob.glob(candidate)) if pattern else os.path.exists(candidate)


def resolve(path: str, bases: list[str], frame_sequence: bool = False, *,
            windows: bool | None = None) -> tuple[bool, list[str]] | None:
    """(found, the places looked at) for ``path``; None when it cannot be judged (an unset
    variable, or a relative path with no folder to resolve against). ``windows`` says whether the
    worker is a Windows machine (default: this one)."""
    windows = on_windows() if windows is None else windows
    missing_var = False

    def expand(m: re.Match[str]) -> str:
        nonlocal missing_var
        value = os.environ.get(m.group(1))
        if value is None:
            missing_var = True
            return m.group(0)
        return value

    path = _ENV.sub(expand, path)
    if missing_var:
        return None
    variants = [path]
    if "\\" in path and not windows:
        variants.append(path.replace("\\", "/"))
    if not bases and not os.path.isabs(path):
        return None  # text without a file: relative paths have nothing to resolve against
    looked: list[str] = []
    for variant in variants:
        pattern = pattern_of(variant)
        spelled = pattern is not None
        if pattern is None and frame_sequence:
            pattern, spelled = _frame_pattern(variant), True
        target = pattern if pattern is not None else variant
        places = [target] if os.path.isabs(variant) else [os.path.join(glob.escape(b) if spelled else b, target)
                                                           for b in bases]
        for place in dict.fromkeys(os.path.normpath(p) for p in places):
            if place not in looked:
                looked.append(place)
            if _exists(place, spelled):
                return True, looked
    assets = os.environ.get("VRAY_ASSETS_PATH", "")
    folders = [f for f in re.split(r";" if windows else r"[;:]", assets) if f]
    for folder in folders:
        for variant in variants:
            name = os.path.basename(variant)
            pattern = pattern_of(name) or (_frame_pattern(name) if frame_sequence else None)
            place = os.path.join(glob.escape(folder) if pattern else folder, pattern or name)
            if _exists(place, pattern is not None):
                return True, looked
    return False, looked


def looked_text(places: list[str]) -> str:
    text = " and ".join(f"'{p}'" for p in places)
    if os.environ.get("VRAY_ASSETS_PATH"):
        text += " and in VRAY_ASSETS_PATH"
    return text


def search_bases(scene_path: str | None, path: str | None) -> list[str]:
    """The scene's folder and the folder of the file holding the reference (none for a scene
    read from text)."""
    if scene_path is None:
        return []
    bases = [os.path.dirname(os.path.abspath(scene_path))]
    if path is not None:
        bases.append(os.path.dirname(os.path.abspath(path)))
    return list(dict.fromkeys(bases))


@dataclass
class Location:
    """Whether a reference's file is there, and where it was looked for."""

    exists: bool
    resolved: str | None = None    #: the place found (a glob for a pattern); None when missing, or
                                   #: found only through VRAY_ASSETS_PATH (which does not say where)
    reason: str = ""               #: why it does not exist: "missing", "unset variable", "no scene
                                   #: folder", or the loader's reason for an #include
    looked: list[str] = field(default_factory=list)   #: the places looked at (when missing)
    matches: list[str] = field(default_factory=list)  #: the files a pattern matched, sorted


def locate_path(path: str, bases: list[str], sequence: bool = False, *, windows: bool | None = None) -> Location:
    """Where ``path`` is, looked for in ``bases`` (see :func:`resolve`)."""
    pattern = pattern_of(path) is not None or sequence
    result = resolve(path, bases, sequence, windows=windows)
    if result is None:
        return Location(False, reason="unset variable" if "${" in path else "no scene folder")
    found, looked = result
    if not found:
        return Location(False, reason="missing", looked=list(looked))
    loc = Location(True)
    last = looked[-1] if looked else None
    if last is not None and pattern:
        loc.matches = sorted(glob.glob(last))
        loc.resolved = last if loc.matches else None
    elif last is not None and os.path.exists(last):
        loc.resolved = last
    return loc


def locate(ref: FileRef, scene: Scene, *, windows: bool | None = None) -> Location:
    """Whether the referenced file is there. A file parameter's path resolves against the scene's
    folder and the folder of the file holding it; an ``#include`` is taken as the loader resolved
    it (relative to the including file), or, once its path was edited, resolved like a file
    parameter against the including file's folder."""
    inc = ref.include
    if inc is None:
        bases = search_bases(scene.root.path, ref.document.path)
        return locate_path(ref.path, bases, ref.sequence, windows=windows)
    if inc.edited or inc.resolved is None:   # not loaded as written: resolve like a file parameter
        doc_path = inc.document.path
        base = os.path.dirname(os.path.abspath(doc_path)) if doc_path else None
        return locate_path(ref.path, [base] if base else [], False, windows=windows)
    target = os.path.abspath(inc.resolved)
    if os.path.isfile(target):
        return Location(True, resolved=target)
    return Location(False, reason=inc.reason or "missing", looked=[target])
