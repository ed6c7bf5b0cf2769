"""A whole lint run as one library call: what ``vrtool lint`` does, minus the printing.

:func:`lint_paths` expands files and folders, lints every root file once (a file another linted
file includes is reported as part of that file), plans and applies fixes, writes the changed files
through the scene's edit API (``Scene.changed_documents``, ``Scene.write``) or, for a diff, only
records the changes, lints fixed files again, drops duplicate findings and records what could not
be read. The :class:`LintRun` it returns carries everything a reporter or a caller needs, and its
exit status (0 clean, 1 findings, 2 unreadable input).
"""

from __future__ import annotations

import difflib
import os
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Iterable, Union

from ..diagnostics import Diagnostic, Severity
from ..parse.errors import VrsceneError
from .config import LintConfig
from .engine import LintResult, lint_file, plan_fixes
from .rule import Fix

EXIT_OK, EXIT_FINDINGS, EXIT_INPUT = 0, 1, 2
_RANK = {Severity.INFO: 0, Severity.WARNING: 1, Severity.ERROR: 2}

PathArg = Union[str, "os.PathLike[str]"]


@dataclass(frozen=True)
class Unreadable:
    """An input that could not be read (missing, a folder, not UTF-8, ...): never dropped silently."""

    path: str
    error: VrsceneError

    @property
    def message(self) -> str:
        """What went wrong, without the path (``file does not exist``)."""
        return self.error.message

    def __str__(self) -> str:
        return str(self.error)   # ``path: message`` or ``path:line:col: message``


@dataclass(frozen=True)
class FixConflict:
    """Two fixes that set one value to different things: neither is applied, the user decides."""

    path: str
    first: Fix
    second: Fix

    def __str__(self) -> str:
        return (f"{self.path}: fixes conflict, neither applied: '{self.first.description}' and "
                f"'{self.second.description}'")


@dataclass(frozen=True)
class FileDiff:
    """What the fixes change in one file (root or included): its text before and after."""

    path: str
    old: str
    new: str

    def unified(self) -> str:
        """A unified diff with ``a/PATH`` and ``b/PATH`` headers (empty when nothing changes)."""
        return "".join(difflib.unified_diff(self.old.splitlines(True), self.new.splitlines(True),
                                            f"a/{self.path}", f"b/{self.path}"))


@dataclass
class FileRun:
    """One root file of a run: its final lint result (after fixing and linting again) and what
    fixing did: the fixes applied (with ``diff``: the ones that would be), the conflicts, the
    changes (``diffs``, with ``diff``) and the files written (with ``fix``)."""

    path: str
    result: LintResult
    fixes: list[Fix] = field(default_factory=list)
    conflicts: list[FixConflict] = field(default_factory=list)
    diffs: list[FileDiff] = field(default_factory=list)
    written: list[str] = field(default_factory=list)


@dataclass
class LintRun:
    """The outcome of :func:`lint_paths`: findings (de-duplicated, per file in input order), the
    per-file results, unreadable inputs, fix conflicts, the number of fixes and the diffs."""

    inputs: list[str]                  # the .vrscene files the paths expanded to
    files: list[FileRun]               # root files (included ones are part of their root)
    diagnostics: list[Diagnostic]
    unreadable: list[Unreadable]
    config: LintConfig
    diff: bool = False                 # a --diff run: nothing was written

    @property
    def results(self) -> list[LintResult]:
        return [f.result for f in self.files]

    @property
    def conflicts(self) -> list[FixConflict]:
        return [c for f in self.files for c in f.conflicts]

    @property
    def diffs(self) -> list[FileDiff]:
        return [d for f in self.files for d in f.diffs]

    @property
    def fixed(self) -> int:
        """How many fixes were applied (in a diff run: would be)."""
        return sum(len(f.fixes) for f in self.files)

    @property
    def written(self) -> list[str]:
        return [w for f in self.files for w in f.written]

    def failing(self, fail_on: Severity | str = "error") -> list[Diagnostic]:
        """The findings at or above ``fail_on``."""
        least = _RANK[Severity(fail_on)]
        return [d for d in self.diagnostics if _RANK[d.severity] >= least]

    def exit_code(self, fail_on: Severity | str = "error", exit_zero: bool = False) -> int:
        """2 when an input could not be read (whatever ``exit_zero`` says); else, in a diff run, 1
        when a fix would change something; else 1 when a finding is at least ``fail_on``; else 0.
        ``exit_zero`` turns the 1s into 0."""
        if self.unreadable:
            return EXIT_INPUT
        if exit_zero:
            return EXIT_OK
        if self.diff:
            return EXIT_FINDINGS if self.fixed else EXIT_OK
        return EXIT_FINDINGS if self.failing(fail_on) else EXIT_OK


def scene_files(paths: Iterable[PathArg]) -> list[str]:
    """Files as given, folders as every ``*.vrscene`` below them (sorted); each file once."""
    files: list[str] = []
    seen: set[str] = set()
    for p in paths:
        path = Path(p)
        found = [str(f) for f in sorted(path.rglob("*.vrscene")) if f.is_file()] if path.is_dir() else [os.fspath(p)]
        for f in found:
            real = os.path.realpath(f)
            if real not in seen:
                seen.add(real)
                files.append(f)
    return files


def lint_paths(paths: PathArg | Iterable[PathArg], config: LintConfig | None = None, *, fix: bool = False,
               unsafe_fixes: bool = False, diff: bool = False, standalone: bool = False) -> LintRun:
    """Lint files and folders as ``vrtool lint`` does; see the module docstring.

    ``config`` defaults to ``LintConfig()`` (every rule; no configuration file is looked for, as in
    :func:`~vrtools.lint.engine.lint_file`). ``fix`` applies the safe fixes (and the unsafe ones
    with ``unsafe_fixes``) and writes the changed files with ``Scene.write`` (atomically, one
    transaction per root file); ``diff`` applies them in memory only and records the changes in
    :attr:`LintRun.diffs` (it wins over ``fix``: nothing is written). ``standalone`` checks every
    file as a whole scene, so a fragment's dangling references are errors.

    Raises ``ValueError`` for ``unsafe_fixes`` without ``fix`` or ``diff``, and
    :class:`~vrtools.parse.errors.VrsceneError` when fixed files cannot be written. An input that
    cannot be read does not raise: it is in :attr:`LintRun.unreadable`.
    """
    if unsafe_fixes and not (fix or diff):
        raise ValueError("unsafe_fixes goes with fix or diff")
    cfg = config if config is not None else LintConfig()
    if standalone and not cfg.standalone:
        cfg = replace(cfg, standalone=True)
    inputs = scene_files([paths] if isinstance(paths, (str, os.PathLike)) else paths)
    results: list[LintResult] = []
    unreadable: list[Unreadable] = []
    for f in inputs:
        try:
            results.append(lint_file(f, cfg))
        except VrsceneError as err:
            unreadable.append(Unreadable(f, err))
    # a file included by another linted file is reported as part of that file
    included = {os.path.realpath(d.path) for r in results for d in r.scene.documents[1:] if d.path}
    if len(results) > 1:
        results = [r for r in results if os.path.realpath(r.path) not in included]
    files = [FileRun(r.path, r) for r in results]
    if fix or diff:
        seen: dict[str, str] = {}   # real path -> its new text, of the files fixed (or diffed) so far
        for file_run in files:
            _fix(file_run, cfg, unsafe_fixes, diff, seen)
    return LintRun(inputs, files, _unique(f.result for f in files), unreadable, cfg, diff)


def _fix(run: FileRun, cfg: LintConfig, unsafe: bool, diff: bool, seen: dict[str, str]) -> None:
    """Plan and apply the fixes of one root file; write (or, for a diff, record) the changes.

    A file two roots include is fixed once: a root sharing a file this run already rewrote is
    linted again from the disk first; in a diff, a change already shown for a file is not shown
    again."""
    result = run.result
    if not diff and any(d.path and os.path.realpath(d.path) in seen for d in result.scene.documents):
        result = lint_file(run.path, cfg)
    plan = plan_fixes(result, unsafe=unsafe)
    run.conflicts = [FixConflict(run.path, a, b) for a, b in plan.conflicts]
    for f in plan.apply:
        f.apply()
    run.fixes = list(plan.apply)
    changes = result.scene.changed_documents()
    if diff:
        for c in changes:
            real = os.path.realpath(c.path) if c.path else ""
            if seen.get(real) != c.new:
                run.diffs.append(FileDiff(c.path or "<string>", c.old, c.new))
                seen[real] = c.new
        run.result = result
        return
    if changes:
        run.written = result.scene.write()   # every changed file, as one transaction
        seen.update((os.path.realpath(c.path), c.new) for c in changes if c.path)
    run.result = lint_file(run.path, cfg) if changes else result


def _unique(results: Iterable[LintResult]) -> list[Diagnostic]:
    """The findings of every result in order, each (place, code, message) once: a file two roots
    include is reported once."""
    seen: set[tuple[str, str, str]] = set()
    out: list[Diagnostic] = []
    for r in results:
        for d in r.diagnostics:
            key = (str(d.loc), d.code, d.message)
            if key not in seen:
                seen.add(key)
                out.append(d)
    return out
