"""Names in .vrscene text: the shapes the reader accepts, and the checks the writer and the scene
apply before they write one (a plugin type, a plugin name a reference can name, an include path).

The reader, the writer and the scene model all need these; keeping them here, below all three,
means none of them imports another for a pattern.
"""

from __future__ import annotations

import re

#: A plugin type or parameter name.
IDENT_PATTERN = r"[A-Za-z_][A-Za-z0-9_]*"
IDENT = re.compile(IDENT_PATTERN)
#: The characters of a plugin name (V-Ray exporters write ``@``, ``|``, ``:`` and more).
NAME_CHARS = r"A-Za-z0-9_@|:.\-$#\[\]<>!?&%~^+"
#: A plugin name or a bare reference.
NAME_PATTERN = r"[A-Za-z0-9_@|:.\-$#\[\]<>!?&%~^+]+"
NAME = re.compile(NAME_PATTERN)
#: A number literal (one way to match: no backtracking blow-up).
NUMBER_PATTERN = r"[-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?"
#: A whole number literal: not followed by a name character (``1abc`` is a name, not a number).
NUMBER = re.compile(NUMBER_PATTERN + r"(?![" + NAME_CHARS + r"])", re.ASCII)


def check_type_name(type_name: str) -> str:
    """A plugin type the reader reads back: an identifier. ValueError otherwise."""
    if not isinstance(type_name, str) or not IDENT.fullmatch(type_name):
        raise ValueError(f"invalid plugin type {type_name!r}")
    return type_name


def check_reference_name(name: str) -> str:
    """A plugin name that reads back as a reference: name characters only, not a number."""
    if not NAME.fullmatch(name) or "::" in name or NUMBER.fullmatch(name):
        raise ValueError(f"invalid plugin name {name!r}: use letters, digits and _@|:.- and not a bare number")
    return name


def check_include_path(path: str) -> str:
    """A path an ``#include "..."`` line can hold: no double quote, no line break (the format has
    no escapes). ValueError otherwise."""
    if not isinstance(path, str):
        raise TypeError(f"an #include path is a string, not {type(path).__name__}")
    if '"' in path or "\n" in path or "\r" in path:
        raise ValueError(f"invalid #include path {path!r}: it cannot hold '\"' or a line break")
    return path


class PluginBase:
    """What a value can reference by name: the scene's ``Plugin`` derives from it, so the writer
    can write a plugin as a reference without importing the scene model."""

    __slots__ = ()
    type: str
    name: str | None
