"""The rule API: one module per rule under ``vrtools/lint/rules/``, registered with :func:`rule`.

A rule module's docstring is its user documentation (what it finds, why it matters, an example
and the fix). Its check function takes a :class:`~vrtools.lint.context.LintContext` and yields
:class:`Finding` objects; the engine adds the code, name and (configured) severity.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Iterable

from ..diagnostics import Severity, SourceLoc

if TYPE_CHECKING:  # pragma: no cover
    from .context import LintContext


@dataclass(frozen=True)
class Fix:
    """An edit made through the lossless scene API (so only the touched parameters change).

    ``safe`` fixes keep the rendered image (remove a parameter V-Ray ignores, turn on Embree);
    unsafe ones change the image or make the render costlier, and run only with ``--unsafe-fixes``.
    """

    description: str
    apply: Callable[[], None] = field(compare=False)
    safe: bool = True
    plugin: Any = field(default=None, compare=False)   # the Plugin the fix edits (for planning)
    param: str | None = None        # the parameter it sets or deletes; None: the whole plugin
    deletes_plugin: bool = False    # it removes ``plugin``
    value: Any = field(default=None, compare=False)    # the value it sets (two equal sets agree)


@dataclass(frozen=True)
class Finding:
    """What a rule reports: a message (sentence case, no final period), where, and maybe a fix."""

    message: str
    loc: SourceLoc | None
    pointer: str | None = None
    fix: Fix | None = None
    severity: Severity | None = None   # overrides the rule's default for this finding


CheckFn = Callable[["LintContext"], Iterable[Finding]]


@dataclass(frozen=True)
class Rule:
    code: str
    name: str
    severity: Severity
    summary: str
    check: CheckFn = field(compare=False, repr=False)
    doc: str = field(default="", repr=False)
    needs_geometry: bool = False
    fix: str | None = None                      # "safe", "unsafe" or None
    options: dict[str, Any] = field(default_factory=dict)

    @property
    def family(self) -> str:
        return self.code[:3]


#: Every registered rule by code, filled when :mod:`vrtools.lint.rules` is imported.
RULES: dict[str, Rule] = {}


def rule(code: str, name: str, severity: Severity | str, summary: str, *, needs_geometry: bool = False,
         fix: str | None = None, options: dict[str, Any] | None = None) -> Callable[[CheckFn], CheckFn]:
    """Register a check function as a rule. ``needs_geometry`` rules may decode payloads; no other
    rule may (the engine skips them when only non-geometry rules are selected)."""
    if fix not in (None, "safe", "unsafe"):
        raise ValueError(f"fix must be 'safe', 'unsafe' or None, not {fix!r}")

    def register(fn: CheckFn) -> CheckFn:
        if code in RULES:
            raise ValueError(f"rule code {code} is registered twice ({RULES[code].name} and {name})")
        if any(r.name == name for r in RULES.values()):
            raise ValueError(f"rule name {name} is registered twice")
        doc = (sys.modules[fn.__module__].__doc__ or fn.__doc__ or "").strip()
        RULES[code] = Rule(code, name, Severity(severity), summary, fn, doc, needs_geometry, fix,
                           dict(options or {}))
        return fn
    return register
