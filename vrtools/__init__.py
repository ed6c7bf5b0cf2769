"""vrtools: a lossless, schema-aware toolchain for Chaos V-Ray .vrscene files."""

from .diagnostics import Diagnostic, Severity, SourceLoc
from .parse import (AColor, Color, Interpolated, Matrix, OutputRef, Plugin, PluginRef, Scene, String,
                    Transform, TypedList, Vector, VrsceneError, dump, dumps, load, loads)

from .version import __version__

__all__ = [
    "AColor", "Color", "Diagnostic", "Interpolated", "Matrix", "OutputRef", "Plugin", "PluginRef",
    "Scene", "Severity", "SourceLoc", "String", "Transform", "TypedList", "Vector", "VrsceneError",
    "__version__", "dump", "dumps", "load", "loads",
]
