"""One typed view of a plugin's parameters for feature code (in the spirit of pbrt-v4's
ParameterDictionary): ``PluginView(plugin).number("intensity", 1.0)``.

A getter reads the value the file writes (``param in plugin`` / ``plugin[param]``), else the
schema's default, asked for explicitly (:func:`vrtools.schema.default_for`), else the caller's
fallback. An animated value is read at the view's ``time`` (:func:`vrtools.parse.values.key_at`;
None: the first key). A value a getter cannot use -- a texture where a constant is needed, the
wrong kind, a non-finite number, an integer out of range -- is replaced by the fallback and, when
the view has a collector, reported to it as a :class:`~vrtools.diagnostics.Diagnostic` at the
parameter's source position, with the caller's code; a getter never raises.

The wording of the reports is the renderer's ("'x' is a texture (Tex1); using 0.5"): the
renderer was this module's first user, and its messages are part of its output.
"""

from __future__ import annotations

import math
from typing import Any, Protocol

import numpy as np

from ..diagnostics import Diagnostic, SourceLoc
from ..parse import AColor, Color, OutputRef, PluginRef, Transform, TypedList, Vector
from ..parse.scene import Plugin
from ..parse.values import key_at
from ..schema import default_for, spec
from ..schema.checker import Code, pointer

GREY = np.array([0.5, 0.5, 0.5])
INT_RANGE = (-(1 << 31), (1 << 32) - 1)   # V-Ray's ints are 32 bits (signed, or unsigned flag masks)

__all__ = ["Collector", "GREY", "INT_RANGE", "PluginView", "referenced", "source_loc"]


class Collector(Protocol):
    """Where a view reports the values it could not use."""

    def report(self, diagnostic: Diagnostic) -> None: ...


def _is_ref(val: Any) -> bool:
    return isinstance(val, (PluginRef, OutputRef))


class PluginView:
    """Typed, defaulted, time-resolved reads of one plugin's parameters; see the module docstring.

    ``collector`` receives a Diagnostic with ``code`` (a :class:`vrtools.schema.checker.Code`: the
    feature's own) for every value replaced by a fallback; without a collector nothing is reported.
    """

    __slots__ = ("plugin", "time", "collector", "code")

    def __init__(self, plugin: Plugin, time: float | None = None, collector: Collector | None = None,
                 code: Code | None = None) -> None:
        if collector is not None and code is None:
            raise TypeError("a PluginView that reports needs the code to report with")
        self.plugin, self.time, self.collector, self.code = plugin, time, collector, code

    def at(self, time: float | None) -> "PluginView":
        """The same view at another time."""
        return PluginView(self.plugin, time, self.collector, self.code)

    # -- raw values ---------------------------------------------------------------------------
    def __contains__(self, name: object) -> bool:
        """Whether the file writes ``name`` (a schema default does not count)."""
        return name in self.plugin

    def param_type(self, name: str) -> str | None:
        """The schema's V-Ray type of ``name`` (``FLOAT``, ``TEXTURE``, ...), None when unknown."""
        s = spec(self.plugin.type)
        p = s.param(name) if s is not None else None
        return None if p is None else p.type

    def default(self, name: str) -> Any:
        """The schema's default of ``name`` (None when the schema has none)."""
        return default_for(self.plugin.type, name)

    def stored(self, name: str) -> Any:
        """The value the file writes, at the view's time (a ``TypedList`` as its items); None when
        the file does not write it."""
        if name not in self.plugin:
            return None
        return _unwrap(key_at(self.plugin[name], self.time))

    def value(self, name: str) -> Any:
        """The value the file writes at the view's time, else the schema default (None if neither)."""
        if name in self.plugin:
            return _unwrap(key_at(self.plugin[name], self.time))
        return self.default(name)

    # -- typed getters ------------------------------------------------------------------------
    def number(self, name: str, fallback: float) -> float:
        """A finite float; ``fallback`` when absent, a texture, not a number or not finite."""
        val = self.value(name)
        x = self._number(name, val, fallback)
        return float(fallback) if x is None else x

    def integer(self, name: str, fallback: int | float) -> int:
        """An int (a float is truncated, as V-Ray reads it); ``fallback`` when absent, a texture,
        not a number, not finite or outside 32 bits."""
        val = self.value(name)
        x = self._number(name, val, fallback)
        if x is None:
            return int(fallback)
        if not INT_RANGE[0] <= x <= INT_RANGE[1]:
            self._bad(name, f"'{name}' = {val!r} is out of range for an integer; using {fallback}")
            return int(fallback)
        return int(x)

    def flag(self, name: str, fallback: bool | int) -> bool:
        """A boolean: an integer that is not 0 (0.5 reads as 0, like V-Ray's int parameters)."""
        return bool(self.integer(name, int(fallback) if isinstance(fallback, bool) else fallback))

    def color(self, name: str, fallback: Any = GREY) -> np.ndarray:
        """RGB (3,) float64 of a Color/AColor or a number (grey); ``fallback`` when absent, a texture
        (textures are the caller's business: see :meth:`texture`) or not understood."""
        val = self.value(name)
        if isinstance(val, (Color, AColor)):
            rgb = np.asarray(val.array, dtype=np.float64)[:3]
            if np.isfinite(rgb).all():
                return rgb
        elif isinstance(val, (int, float)):
            if math.isfinite(val):
                return np.full(3, float(val))
        fb = np.asarray(fallback, dtype=np.float64)
        if _is_ref(val):
            self._bad(name, f"'{name}' is a texture ({val}); textures are not rendered, "
                            f"using the constant {tuple(round(float(x), 3) for x in fb)}")
        elif isinstance(val, (Color, AColor, int, float)):
            self._bad(name, f"'{name}' = {val!r} is not finite; using {tuple(fb)}")
        elif val is not None:
            self._bad(name, f"'{name}' = {val!r} not understood; using {tuple(fb)}")
        return fb

    def vector(self, name: str, fallback: Any) -> np.ndarray:
        """(3,) float64 of a Vector; ``fallback`` when absent, another kind or not finite."""
        val = self.value(name)
        fb = np.asarray(fallback, dtype=np.float64)
        if isinstance(val, Vector):
            v = np.asarray(val.array, dtype=np.float64)
            if np.isfinite(v).all():
                return v
            self._bad(name, f"'{name}' = {val!r} is not finite; using {tuple(fb)}")
        elif val is not None:
            self._bad(name, f"'{name}' = {val!r} is not a vector; using {tuple(fb)}")
        return fb

    def transform(self, name: str = "transform") -> np.ndarray:
        """The (4, 4) float64 matrix of a Transform; the identity when absent, another kind or not finite."""
        val = self.value(name)
        if isinstance(val, Transform):
            m = val.to_4x4()
            if np.isfinite(m).all():
                return m
            self._bad(name, f"'{name}' is not finite; using the identity")
        elif val is not None:
            self._bad(name, f"'{name}' = {val!r} is not a transform; using the identity")
        return np.eye(4)

    def string(self, name: str, fallback: str = "") -> str:
        """A string; ``fallback`` when absent or another kind."""
        val = self.value(name)
        if isinstance(val, str):
            return str(val)
        if val is not None:
            self._bad(name, f"'{name}' = {val!r} is not a string; using {fallback!r}")
        return fallback

    def ref(self, name: str) -> PluginRef | OutputRef | None:
        """The reference ``name`` holds (a plugin or one of its outputs); None for anything else."""
        val = self.value(name)
        return val if _is_ref(val) else None

    texture = ref
    """A texture slot's reference (None when it holds a constant: read that with :meth:`color`
    or :meth:`number`)."""

    def follow(self, name: str) -> Plugin | None:
        """The plugin ``name`` refers to (a reference, an output reference or a plain name), when it
        is in the scene; None otherwise."""
        return referenced(self.plugin.scene, self.value(name))

    def elements(self, name: str) -> list[Any]:
        """The elements of a list value (``List(...)``, a typed list); [] when absent or not a list."""
        val = self.value(name)
        if isinstance(val, (list, tuple, np.ndarray)):
            return list(val)
        return []

    def typed(self, name: str, fallback: Any = None) -> Any:
        """The value read by the getter its schema type calls for (FLOAT: :meth:`number`, INT/BOOL/
        ENUM: :meth:`integer`, COLOR/ACOLOR: :meth:`color`, VECTOR, TRANSFORM, STRING, PLUGIN:
        :meth:`follow`); any other type, or one the schema does not know, as :meth:`value`."""
        t = self.param_type(name)
        if t == "FLOAT":
            return self.number(name, 0.0 if fallback is None else fallback)
        if t in ("INT", "BOOL") or (t == "ENUM" and not isinstance(self.value(name), str)):
            return self.integer(name, 0 if fallback is None else fallback)
        if t in ("COLOR", "ACOLOR"):
            return self.color(name, GREY if fallback is None else fallback)
        if t == "VECTOR":
            return self.vector(name, (0.0, 0.0, 0.0) if fallback is None else fallback)
        if t == "TRANSFORM":
            return self.transform(name)
        if t == "STRING":
            return self.string(name, "" if fallback is None else fallback)
        if t == "PLUGIN":
            return self.follow(name)
        val = self.value(name)
        return fallback if val is None else val

    # -- reporting ----------------------------------------------------------------------------
    def pointer(self, name: str | None = None) -> str:
        """``Type@name`` or ``Type@name/param``: the logical place of a finding."""
        return pointer(self.plugin, name)

    def loc(self, name: str | None = None) -> SourceLoc | None:
        """Where the file writes ``name`` (else the plugin's block); None for a plugin made in memory."""
        return source_loc(self.plugin, name)

    def _number(self, name: str, val: Any, fallback: Any) -> float | None:
        """``val`` as a finite float, or None (reported unless absent) when it is not one."""
        if _is_ref(val):
            self._bad(name, f"'{name}' is a texture ({val}); using {fallback}")
            return None
        if val is None:
            return None
        try:
            x = float(val)
        except (TypeError, ValueError):
            self._bad(name, f"'{name}' = {val!r} is not a number; using {fallback}")
            return None
        if not math.isfinite(x):
            self._bad(name, f"'{name}' = {val!r} is not finite; using {fallback}")
            return None
        return x

    def _bad(self, name: str, detail: str) -> None:
        if self.collector is None or self.code is None:
            return
        p = self.plugin
        self.collector.report(Diagnostic(self.code.code, self.code.name, self.code.severity,
                                         f"{p.type} {p.name}: {detail}", source_loc(p, name), pointer(p, name)))


def _unwrap(val: Any) -> Any:
    return val.items if isinstance(val, TypedList) else val   # scenes built in memory keep the wrapper


def source_loc(plugin: Any, name: str | None = None) -> SourceLoc | None:
    """Where ``plugin`` writes ``name`` (else where its block starts); None when neither is in a
    file (a plugin or parameter added in memory)."""
    loc = plugin.param_loc(name) if name is not None and name in plugin else None
    if loc is None:
        loc = plugin.loc
    return loc if loc is not None and loc.line > 0 else None


def referenced(scene: Any, v: Any) -> Plugin | None:
    """The plugin a value refers to (PluginRef, OutputRef or a plain name), or None."""
    if isinstance(v, OutputRef):
        v = v.plugin
    elif isinstance(v, PluginRef):
        v = v.name
    if isinstance(v, str) and v and v in scene:
        return scene[v]
    return None
