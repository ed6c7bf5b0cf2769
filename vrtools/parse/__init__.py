"""vrtools.parse: the lossless .vrscene reader and writer.

``load``/``loads`` give a :class:`Scene`; ``dump``/``dumps`` write it back, byte for byte where
nothing was edited. Edits go through the scene (``plugin[param] = value``, ``Plugin.set_entry``,
``IncludeInfo.set_path``, ``Scene.add``/``remove``); ``Scene.changed_documents()`` lists the files
they change and ``Scene.write()`` writes them as one transaction. Values are decoded on first
access (see :mod:`vrtools.parse.values`).
"""

from .codecs import CodecError, DEFAULT_MAX_PAYLOAD_BYTES
from .errors import VrsceneError
from .scene import DocumentChange, IncludeInfo, ParamEntry, Plugin, Scene, dump, dumps, load, loads
from .values import (AColor, Color, Interpolated, Matrix, OutputRef, PluginRef, String, Transform,
                     TypedList, Vector)
from .writer import format_value

__all__ = [
    "AColor", "CodecError", "Color", "DEFAULT_MAX_PAYLOAD_BYTES", "DocumentChange", "IncludeInfo",
    "Interpolated", "Matrix", "OutputRef", "ParamEntry", "Plugin", "PluginRef", "Scene", "String", "Transform",
    "TypedList", "Vector", "VrsceneError", "dump", "dumps", "format_value", "load", "loads",
]
