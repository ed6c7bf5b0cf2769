"""The renderer's warning codes, defined once, and the collector that turns its warnings into
:class:`~vrtools.diagnostics.Diagnostic` s.

Every warning names the plugin and says what the renderer does instead; its code says which kind
of departure from V-Ray it is. Codes are never reused (a retired one stays retired):

- ``VRR01 approximated``: rendered, but approximately or by an assumption (the message says how).
- ``VRR02 unsupported-plugin``: a plugin type the renderer does not render; it is skipped or
  replaced (the message says by what).
- ``VRR03 unsupported-parameter``: a parameter, mode or option the renderer does not apply; it is
  ignored or fixed (the message says at what).
- ``VRR04 bad-value``: a value the renderer cannot use (a texture where a constant is needed, the
  wrong kind, not finite, out of range); the fallback named in the message is used.
- ``VRR05 unreadable-input``: a file or data the scene refers to is missing or cannot be read (an
  image, an IES profile, a .vrmesh, mesh arrays that do not fit); the object or texture is left out.
- ``VRR06 incomplete-scene``: the scene lacks or repeats something a render needs (a camera, a
  light, a material, one of several domes or cameras); the message names the renderer's choice.
- ``VRR07 clamped``: values of the render that do not fit (beyond the output file's number range,
  or not finite) were clamped or zeroed; the message says how many, in which layers.
"""

from __future__ import annotations

from typing import Any

from ..diagnostics import Diagnostic, Severity
from ..schema.checker import Code, pointer
from ..vray.params import PluginView, source_loc

APPROXIMATED = Code("VRR01", "approximated", Severity.WARNING)
UNSUPPORTED_PLUGIN = Code("VRR02", "unsupported-plugin", Severity.WARNING)
UNSUPPORTED_PARAMETER = Code("VRR03", "unsupported-parameter", Severity.WARNING)
BAD_VALUE = Code("VRR04", "bad-value", Severity.WARNING)
UNREADABLE_INPUT = Code("VRR05", "unreadable-input", Severity.WARNING)
INCOMPLETE_SCENE = Code("VRR06", "incomplete-scene", Severity.WARNING)
CLAMPED = Code("VRR07", "clamped", Severity.WARNING)
CODES = [APPROXIMATED, UNSUPPORTED_PLUGIN, UNSUPPORTED_PARAMETER, BAD_VALUE, UNREADABLE_INPUT, INCOMPLETE_SCENE,
         CLAMPED]

__all__ = ["APPROXIMATED", "BAD_VALUE", "CLAMPED", "CODES", "INCOMPLETE_SCENE", "UNREADABLE_INPUT", "UNSUPPORTED_PARAMETER",
           "UNSUPPORTED_PLUGIN", "Warnings"]


class Warnings:
    """The render's warnings, in order and de-duplicated by message, as Diagnostics pointing at the
    plugin they name (``Type@name``, or ``Type@name/param``) and its place in the file where known.
    It is also the :class:`~vrtools.vray.params.Collector` of the plugin views it hands out
    (:meth:`view`), which report bad values as ``VRR04``, and it carries the scene time the render
    reads animated values at (``time``, a frame number: V-Ray's ``interpolate`` times are frames;
    None: the first key of each), so that every view it hands out reads the same instant."""

    def __init__(self, time: float | None = None) -> None:
        self.diagnostics: list[Diagnostic] = []
        self._seen: set[str] = set()
        self.time = time

    def add(self, code: Code, plugin: Any, message: str, param: str | None = None) -> None:
        """Warn ``message`` (which names the plugin) about ``plugin`` (None: the scene as a whole)."""
        if message in self._seen:
            return
        self._seen.add(message)
        loc = ptr = None
        if plugin is not None:
            loc, ptr = source_loc(plugin, param), pointer(plugin, param)
        self.diagnostics.append(Diagnostic(code.code, code.name, code.severity, message, loc, ptr))

    def report(self, diagnostic: Diagnostic) -> None:
        """A Diagnostic made elsewhere (a plugin view's), de-duplicated by its message."""
        if diagnostic.message not in self._seen:
            self._seen.add(diagnostic.message)
            self.diagnostics.append(diagnostic)

    def view(self, plugin: Any, time: float | None = None) -> PluginView:
        """A typed view of ``plugin`` whose bad values are reported here (``VRR04``), reading animated
        values at ``time`` (default: the render's :attr:`time`)."""
        return PluginView(plugin, self.time if time is None else time, self, BAD_VALUE)

    @property
    def messages(self) -> list[str]:
        """The messages, in order: the text ``vrtool render`` prints after ``warning:``."""
        return [d.message for d in self.diagnostics]


    def __len__(self) -> int:
        return len(self.diagnostics)
