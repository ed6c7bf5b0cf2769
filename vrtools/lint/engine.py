"""Run the selected rules over a scene: findings -> diagnostics, suppressions, fixes."""

from __future__ import annotations

from dataclasses import dataclass, field

from ..collector import collector_paused
from ..diagnostics import Diagnostic
from ..parse.scene import Scene, load
from . import rules as _rules  # noqa: F401  (registers every rule)
from .config import LintConfig
from .context import LintContext
from .rule import RULES, Fix
from .suppress import Suppression, apply_suppressions, parse_suppressions

UNUSED_SUPPRESSION = "VR901"


@dataclass
class LintResult:
    """One linted file: its scene (for fixes), the diagnostics kept, and the suppressions seen.
    ``scene`` is None when the file was linted in a worker process (the scene stayed there; see
    :func:`vrtools.lint.run.lint_paths`)."""

    path: str
    scene: Scene | None
    diagnostics: list[Diagnostic]
    suppressions: dict[str, list[Suppression]] = field(default_factory=dict)


def sort_key(d: Diagnostic) -> tuple:
    loc = d.loc
    return (loc.path or "", loc.line, loc.col, d.code, d.message) if loc else ("", 0, 0, d.code, d.message)


def lint_scene(scene: Scene, config: LintConfig | None = None, path: str | None = None) -> LintResult:
    """Lint a loaded scene. Geometry rules run only when selected; the others decode no payload."""
    config = config or LintConfig()
    path = path or scene.root.path or "<string>"
    rules = config.rules_for(path)
    ctx = LintContext(scene, standalone=config.standalone)
    diags: list[Diagnostic] = []
    with collector_paused():   # the rules read (and keep) a few objects per plugin: nothing to collect
        for r in rules:
            if r.code == UNUSED_SUPPRESSION:
                continue
            ctx.options = config.options_of(r)
            for f in r.check(ctx):
                diags.append(Diagnostic(r.code, r.name, config.severity_of(r, f.severity), f.message, f.loc,
                                        f.pointer, f.fix))
    suppressions = {doc.path or "": parse_suppressions(doc) for doc in scene.documents}
    kept = apply_suppressions(diags, suppressions)
    unused = RULES.get(UNUSED_SUPPRESSION)
    if unused is not None and any(r is unused for r in rules):  # identity: no field-by-field compare
        for sups in suppressions.values():
            for s in sups:
                if s.codes:
                    missing = [c for c in s.codes if not any(u.startswith(c) for u in s.used)]
                else:
                    missing = [] if s.used else ["every rule"]
                if missing:
                    what = ", ".join(missing)
                    kept.append(Diagnostic(unused.code, unused.name, config.severity_of(unused),
                                           f"unused suppression '{s.kind}' for {what}: no finding here",
                                           s.loc, None, None))
    return LintResult(path, scene, sorted(kept, key=sort_key), suppressions)


def lint_file(path: str, config: LintConfig | None = None) -> LintResult:
    """Read ``path`` with the recovering reader (every error becomes a finding) and lint it."""
    scene = load(path, recover=True)
    return lint_scene(scene, config, path)


def lint_text(text: str, config: LintConfig | None = None, path: str = "<string>") -> LintResult:
    from ..parse.scene import loads
    scene = loads(text, path=path if path != "<string>" else None, recover=True,
                  follow_includes=path != "<string>")
    return lint_scene(scene, config, path)


@dataclass
class FixPlan:
    """The fixes of one lint result, planned as a whole before any is applied: ``apply`` in order;
    ``dropped`` edit a plugin another fix deletes; ``conflicts`` are fixes that set one value to
    different things (none of them is applied: the user decides)."""

    apply: list[Fix] = field(default_factory=list)
    dropped: list[Fix] = field(default_factory=list)
    conflicts: list[tuple[Fix, Fix]] = field(default_factory=list)


def plan_fixes(result: LintResult, *, unsafe: bool = False) -> FixPlan:
    """Choose the fixes to apply (safe ones, and unsafe ones when asked), each once."""
    chosen: list[Fix] = []
    seen: set[int] = set()
    for d in result.diagnostics:
        fix = d.fix
        if isinstance(fix, Fix) and id(fix) not in seen and (fix.safe or unsafe):
            seen.add(id(fix))
            chosen.append(fix)
    plan = FixPlan()
    deleted = {id(f.plugin) for f in chosen if f.deletes_plugin and f.plugin is not None}
    by_value: dict[tuple[int, str], Fix] = {}
    conflicting: set[int] = set()
    for fix in chosen:
        if fix.plugin is not None and not fix.deletes_plugin and id(fix.plugin) in deleted:
            plan.dropped.append(fix)
            continue
        if fix.plugin is not None and fix.param is not None:
            key = (id(fix.plugin), fix.param)
            other = by_value.get(key)
            if other is not None:
                if other.value != fix.value:
                    plan.conflicts.append((other, fix))
                    conflicting.update((id(other), id(fix)))
                continue            # the same edit twice: once is enough
            by_value[key] = fix
        plan.apply.append(fix)
    plan.apply = [f for f in plan.apply if id(f) not in conflicting]
    return plan


def apply_fixes(result: LintResult, *, unsafe: bool = False) -> list[Fix]:
    """Apply the planned fixes (:func:`plan_fixes`); returns those applied."""
    plan = plan_fixes(result, unsafe=unsafe)
    for fix in plan.apply:
        fix.apply()
    return plan.apply

