"""vrtools.schema: V-Ray plugin parameter specs as data, the type model, and a checker.

``spec("BRDFVRayMtl")`` gives a :class:`PluginSpec`; ``check(scene)`` gives diagnostics;
``value(plugin, param)`` the stored value, else the schema default.
"""

from .checker import CODES, check
from .spec import ParamSpec, PluginSpec, default_for, plugin_names, search, spec, suggest_plugins, value

__all__ = ["CODES", "ParamSpec", "PluginSpec", "check", "default_for", "plugin_names", "search", "spec",
           "suggest_plugins", "value"]
