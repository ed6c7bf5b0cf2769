"""What a rule sees: the scene, its options, positions and pointers, and shared cached lookups."""

from __future__ import annotations

import os
from functools import cached_property
from typing import Any

from ..diagnostics import Diagnostic, Severity, SourceLoc
from ..parse.scene import Plugin, Scene
from ..schema import spec as schema_spec
from ..schema import value as schema_value
from ..schema.checker import SchemaPass, check_pass
from ..schema.spec import PluginSpec
from .rule import Finding, Fix


class LintContext:
    """One scene being linted. Rules read through it; nothing here decodes a payload by itself."""

    def __init__(self, scene: Scene, options: dict[str, Any] | None = None, *, standalone: bool = False) -> None:
        self.scene = scene
        self.options: dict[str, Any] = options or {}
        self.standalone = standalone   # schema checks treat the scene as whole, never as a fragment

    # -- scene lookups ----------------------------------------------------------------------------
    @property
    def path(self) -> str | None:
        """The root file's path."""
        return self.scene.root.path

    @property
    def scene_dir(self) -> str:
        """The folder relative file paths resolve from (the root file's folder)."""
        return os.path.dirname(os.path.abspath(self.path)) if self.path else os.getcwd()

    @cached_property
    def _by_type(self) -> dict[str, list[Plugin]]:
        """Live plugins by type, in file order: built once per lint pass (rules do not edit the
        scene; fixes are applied after every rule has run)."""
        index: dict[str, list[Plugin]] = {}
        for p in self.scene.live_plugins():
            index.setdefault(p.type, []).append(p)
        return index

    def plugins(self, *types: str) -> list[Plugin]:
        """Live plugins, optionally of the given types, in file order."""
        if not types:
            return self.scene.live_plugins()
        if len(types) == 1:
            return list(self._by_type.get(types[0], ()))
        present = [t for t in dict.fromkeys(types) if t in self._by_type]
        if len(present) <= 1:
            return list(self._by_type[present[0]]) if present else []
        return [p for p in self.scene.live_plugins() if p.type in present]

    def first(self, type_name: str) -> Plugin | None:
        found = self._by_type.get(type_name)
        return found[0] if found else None

    def spec(self, plugin: Plugin | str) -> PluginSpec | None:
        return schema_spec(plugin if isinstance(plugin, str) else plugin.type)

    def value(self, plugin: Plugin, param: str) -> Any:
        """The value in the file, else the schema default (None when neither is known)."""
        return schema_value(plugin, param)

    def stored(self, plugin: Plugin, param: str, default: Any = None) -> Any:
        """The value written in the file, or ``default`` when the file leaves it out."""
        return plugin.get(param, default)

    def is_set(self, plugin: Plugin, param: str) -> bool:
        return param in plugin

    @cached_property
    def _schema_pass(self) -> SchemaPass:
        """One walk over every parameter: the schema findings and the reference graph. A scene that
        looks like a fragment gets its dangling references as information unless ``standalone``."""
        return check_pass(self.scene, self.standalone)

    @property
    def schema_diagnostics(self) -> list[Diagnostic]:
        """The schema checker's findings, computed once for all the VR1xx/VR20x rules."""
        return self._schema_pass.diagnostics

    @property
    def _outgoing(self) -> dict[int, set[str]]:
        return self._schema_pass.outgoing

    def outgoing(self, plugin: Plugin) -> set[str]:
        """Names the plugin's parameters refer to (from the syntax; nothing decoded; cached)."""
        return self._outgoing.get(id(plugin), set())

    @cached_property
    def referenced_names(self) -> set[str]:
        """Names of every plugin some parameter refers to (from the syntax; nothing decoded)."""
        return set().union(*self._outgoing.values()) if self._outgoing else set()

    # -- building findings -------------------------------------------------------------------------
    def loc(self, plugin: Plugin, param: str | None = None) -> SourceLoc:
        """Where to report: the parameter's value (last occurrence) if set, else the block header."""
        if param is not None:
            entries = plugin.entries(param)
            if entries:
                loc = entries[-1].value_loc or entries[-1].loc
                if loc is not None:
                    return loc
        return plugin.loc

    @staticmethod
    def pointer(plugin: Plugin, param: str | None = None) -> str:
        base = f"{plugin.type}@{plugin.label}"
        return f"{base}/{param}" if param else base

    def finding(self, message: str, plugin: Plugin | None = None, param: str | None = None, *,
                loc: SourceLoc | None = None, pointer: str | None = None, fix: Fix | None = None,
                severity: Severity | None = None) -> Finding:
        """A finding at ``plugin``/``param`` (or at an explicit ``loc``)."""
        if loc is None and plugin is not None:
            loc = self.loc(plugin, param)
        if pointer is None and plugin is not None:
            pointer = self.pointer(plugin, param)
        return Finding(message, loc, pointer, fix, severity)

    @staticmethod
    def set_fix(plugin: Plugin, param: str, value: Any, *, safe: bool, description: str | None = None) -> Fix:
        """A fix that sets one parameter through the lossless writer."""
        def apply() -> None:
            plugin[param] = value
        from ..parse.writer import format_value
        text = description or f"set {plugin.label}.{param}={format_value(value)}"
        return Fix(text, apply, safe, plugin=plugin, param=param, value=format_value(value))

    @staticmethod
    def delete_fix(plugin: Plugin, param: str, *, safe: bool, description: str | None = None) -> Fix:
        def apply() -> None:
            if param in plugin:
                del plugin[param]
        return Fix(description or f"remove {plugin.label}.{param}", apply, safe, plugin=plugin, param=param,
                   value="<deleted>")
