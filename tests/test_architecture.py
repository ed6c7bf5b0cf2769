"""The house plan (../shared/DESIGN.md) as a test: imports point one way,
``cli -> {convert, lint, render, assets} -> vray -> schema -> parse -> diagnostics``; no feature
package imports another; no module imports another module's private (underscore) names."""

from __future__ import annotations

import ast
from pathlib import Path

from .conftest import REPO

PACKAGE = REPO / "vrtools"

#: layer -> the layers it may import (itself included). Modules not named here are shared leaves
#: (version, progress, signals, _fsutil, malloc, tasks, collector) that import nothing of vrtools but each other.
ALLOWED: dict[str, set[str]] = {
    "diagnostics": {"diagnostics"},
    "parse": {"parse", "diagnostics", "leaf"},
    "schema": {"schema", "parse", "diagnostics", "leaf"},
    "vray": {"vray", "schema", "parse", "diagnostics", "leaf"},
    "convert": {"convert", "vray", "schema", "parse", "diagnostics", "leaf"},
    "lint": {"lint", "vray", "schema", "parse", "diagnostics", "leaf"},
    "render": {"render", "vray", "schema", "parse", "diagnostics", "leaf"},
    "assets": {"assets", "vray", "schema", "parse", "diagnostics", "leaf"},
    "executor": {"executor", "diagnostics", "leaf"},
    "demo": {"demo", "convert", "lint", "render", "vray", "schema", "parse", "diagnostics", "leaf"},
    "cli": {"cli", "convert", "lint", "render", "assets", "demo", "executor", "vray", "schema", "parse",
            "diagnostics", "leaf"},
    "package": {"parse", "diagnostics", "schema", "leaf"},     # vrtools/__init__.py: the public face
    "leaf": {"leaf"},
}
LEAVES = {"version", "progress", "signals", "_fsutil", "malloc", "tasks", "collector"}


def layer(module: str) -> str:
    """The layer of a dotted module name inside vrtools ('vrtools.lint.rules.vr301' -> 'lint')."""
    parts = module.split(".")
    if parts == ["vrtools"]:
        return "package"
    head = parts[1]
    return "leaf" if head in LEAVES else head


def modules() -> list[tuple[str, Path]]:
    out = []
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(REPO).with_suffix("")
        name = ".".join(rel.parts)
        out.append((name[:-len(".__init__")] if name.endswith(".__init__") else name, path))
    return out


def imports(name: str, path: Path) -> list[tuple[str, list[str], int]]:
    """(imported module, imported names, line) of every vrtools import in a module."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] == "vrtools":
                found.append((target, [a.name for a in node.names], node.lineno))
        elif isinstance(node, ast.Import):
            found += [(a.name, [], node.lineno) for a in node.names if a.name.split(".")[0] == "vrtools"]
    return found


def test_imports_point_one_way() -> None:
    bad = []
    for name, path in modules():
        mine = layer(name)
        for target, names, line in imports(name, path):
            targets = [target] + [f"{target}.{n}" for n in names] if target in ("vrtools",) else [target]
            for t in targets:
                theirs = layer(t) if t != "vrtools" else "package"
                if theirs not in ALLOWED[mine]:
                    bad.append(f"{path.relative_to(REPO)}:{line}: {mine} imports {t} ({theirs})")
    assert bad == []


def test_no_module_imports_a_private_name_of_another() -> None:
    bad = []
    for name, path in modules():
        for target, names, line in imports(name, path):
            if target == name:
                continue
            private = [n for n in names if n.startswith("_") and not n.startswith("__")]
            if private:
                bad.append(f"{path.relative_to(REPO)}:{line}: from {target} import {', '.join(private)}")
    assert bad == []
