"""Helpers for rule tests: lint a snippet with one rule selected, or apply its fixes."""

from __future__ import annotations

from vrtools.diagnostics import Diagnostic
from vrtools.lint import LintConfig, apply_fixes, lint_text
from vrtools.parse.scene import dumps


def lint(text: str, code: str, path: str = "t.vrscene") -> list[Diagnostic]:
    """Diagnostics of rule ``code`` alone on ``text`` (named ``path`` in locations)."""
    return lint_text(text, LintConfig(select=[code]), path).diagnostics


def where(diags: list[Diagnostic]) -> list[tuple[str, int, int]]:
    """(code, line, col) of each diagnostic, for compact assertions."""
    return [(d.code, d.loc.line, d.loc.col) for d in diags if d.loc is not None]


def fixed(text: str, code: str, *, unsafe: bool = False, path: str = "t.vrscene") -> str:
    """The text after applying rule ``code``'s fixes (safe only unless ``unsafe``)."""
    result = lint_text(text, LintConfig(select=[code]), path)
    apply_fixes(result, unsafe=unsafe)
    return dumps(result.scene)


def static_mesh(name: str = "m", **params: str) -> str:
    """A ``GeomStaticMesh`` block with the given parameters written as text (for the VR5xx tests)."""
    return f"GeomStaticMesh {name} {{\n" + "".join(f"  {k}={v};\n" for k, v in params.items()) + "}\n"
