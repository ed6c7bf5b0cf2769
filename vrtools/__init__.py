"""vrtools: a lossless, schema-aware toolchain for Chaos V-Ray .vrscene files."""

from .diagnostics import Diagnostic, Severity, SourceLoc
from .parse import (AColor, Color, Interpolated, Matrix, OutputRef, Plugin, PluginRef, Scene, String,
                    Transform, TypedList, Vector, VrsceneError, dump, dumps, load, loads)

from .parse.scene import set_default_provider as _set_default_provider
from .schema.spec import default_for as _schema_default

_set_default_provider(_schema_default)  # plugin.get("fov") falls back to the schema default

from .version import __version__

__all__ = [
    "AColor", "Color", "Diagnostic", "Interpolated", "Matrix", "OutputRef", "Plugin", "PluginRef",
    "Scene", "Severity", "SourceLoc", "String", "Transform", "TypedList", "Vector", "VrsceneError",
    "__version__", "dump", "dumps", "load", "loads",
]
