"""A whole lint run as one library call: what ``vrtool lint`` does, minus the printing.

:func:`lint_paths` expands files and folders, lints every root file once (a file another linted
file includes is reported as part of that file), plans and applies fixes, writes the changed files
through the scene's edit API (``Scene.changed_documents``, ``Scene.write``) or, for a diff, only
records the changes, lints fixed files again, drops duplicate findings and records what could not
be read. The :class:`LintRun` it returns carries everything a reporter or a caller needs, and its
exit status (0 clean, 1 findings, 2 unreadable input).

Each file is linted with its own configuration when ``config`` is a
:class:`~vrtools.lint.config.ConfigResolver` (the nearest configuration file upward, as ruff
does); folders are expanded without what the configurations' ``exclude`` patterns and the
``.gitignore`` files skip. A file named explicitly is always linted.
"""

from __future__ import annotations

import dataclasses
import difflib
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Mapping, Union

from ..diagnostics import Diagnostic, Severity, SourceLoc
from ..parse.errors import VrsceneError
from ..parse.syntax import Block, Broken, Document, Include, VCall, VTuple
from .config import ConfigResolver, LintConfig, Patterns
from ..parse.scene import load
from .engine import LintResult, lint_file, lint_scene, plan_fixes
from .rule import RULES, Fix, Rule
from ..tasks import TaskRunner, failure_reason

EXIT_OK, EXIT_FINDINGS, EXIT_INPUT = 0, 1, 2
_RANK = {Severity.INFO: 0, Severity.WARNING: 1, Severity.ERROR: 2}

PathArg = Union[str, "os.PathLike[str]"]
Ends = Mapping[str, Mapping[tuple[int, int], SourceLoc]]
"""path -> (line, column) where a finding starts -> where it ends (see :meth:`Findings.end`)."""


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
class Skipped:
    """A ``*.vrscene`` found in a folder and not linted: a symbolic link that leads out of the
    folder being linted (``p/x.vrscene -> /etc/passwd``), unless links are followed."""

    path: str
    target: str

    def __str__(self) -> str:
        return f"{self.path}: skipped, a symbolic link out of the linted folder"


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


class Findings(list):
    """A run's findings (a list of :class:`Diagnostic`) that also know what a reporter needs
    beyond each finding: the inputs that could not be read (:attr:`unreadable`) and where each
    finding ends (:meth:`end`), read from the syntax trees of the run's scenes. So
    ``report.as_json(run.diagnostics)`` gives what ``vrtool lint --output-format json`` prints."""

    def __init__(self, diagnostics: Iterable[Diagnostic] = (), unreadable: Iterable[Unreadable] = (),
                 documents: Iterable[Document] = (), ends: Iterable[Ends] = ()) -> None:
        """``documents``: the syntax trees the ends are read from; ``ends``: ends already read
        (by worker processes, see :class:`FileLint`), each path's first known end kept."""
        super().__init__(diagnostics)
        self.unreadable: list[Unreadable] = list(unreadable)
        self._documents: dict[str, Document] = {}
        for doc in documents:
            if doc.path:
                self._documents.setdefault(doc.path, doc)
        self._known: dict[str, dict[tuple[int, int], SourceLoc]] = {}
        for found in ends:
            for path, spans in found.items():
                mine = self._known.setdefault(path, {})
                for start, end in spans.items():
                    mine.setdefault(start, end)
        self._ends: dict[str, dict[tuple[int, int], SourceLoc]] = {}

    def end(self, d: Diagnostic) -> SourceLoc | None:
        """Where ``d`` ends (exclusive: the column just after its last character) when its place
        starts a token of the syntax tree: a parameter's value (the whole value), a parameter, a
        nested value, a block's ``Type name`` header, an ``#include`` line or its path; None
        when the end is not known (a parse error's position, a comment)."""
        loc = d.loc
        if loc is None or loc.path is None:
            return None
        known = self._known.get(loc.path)
        if known is not None and (loc.line, loc.col) in known:
            return known[(loc.line, loc.col)]
        doc = self._documents.get(loc.path)
        if doc is None:
            return None
        ends = self._ends.get(loc.path)
        if ends is None:
            ends = self._ends[loc.path] = _token_ends(doc)
        return ends.get((loc.line, loc.col))


def _token_ends(doc: Document) -> dict[tuple[int, int], SourceLoc]:
    """(line, column) of every token start that a finding can point at -> where the token ends."""
    spans: list[tuple[int, int]] = []
    for item in doc.items:
        if isinstance(item, Block):
            if item.start < 0:
                continue
            head_end = item.name_start + len(item.name) if item.name else item.start + len(item.type)
            spans.append((item.start, head_end))
            for p in item.params:
                if p.is_new:
                    continue
                spans.append((p.start, p.end))
                stack = [p.value] if p.value is not None else []
                while stack:           # nested values, without recursion (a List can nest deeply)
                    node = stack.pop()
                    spans.append((node.start, node.end))
                    if isinstance(node, VCall):
                        stack.extend(node.args)
                    elif isinstance(node, VTuple):
                        stack.extend(node.items)
            for b in item.broken:
                spans.append((b.start, b.end))
        elif isinstance(item, Include):
            spans.append((item.start, item.end))
            spans.append((item.path_start, item.end - 1))
        elif isinstance(item, Broken):
            spans.append((item.start, item.end))
    out: dict[tuple[int, int], SourceLoc] = {}
    for start, end in spans:
        if end > start:
            loc = doc.loc(start)
            out.setdefault((loc.line, loc.col), doc.loc(end))
    return out


@dataclass
class LintRun:
    """The outcome of :func:`lint_paths`: findings (de-duplicated, per file in input order), the
    per-file results, unreadable inputs, fix conflicts, the number of fixes and the diffs."""

    inputs: list[str]                  # the .vrscene files the paths expanded to
    files: list[FileRun]               # root files (included ones are part of their root)
    diagnostics: list[Diagnostic]      # a Findings list: it knows the unreadable inputs and the ends
    unreadable: list[Unreadable]
    config: LintConfig                 # the explicit configuration, else the first one used
    diff: bool = False                 # a --diff run: nothing was written
    configs: list[LintConfig] = field(default_factory=list)   # every configuration used, each once
    skipped: list[Skipped] = field(default_factory=list)      # symbolic links out of a linted folder

    @property
    def rules(self) -> list[Rule]:
        """The rules that ran with any configuration of the run (by code), for a report's catalogue."""
        codes = {r.code for cfg in (self.configs or [self.config]) for r in cfg.rules_for()}
        return [RULES[c] for c in sorted(codes) if c in RULES]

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


def scene_files(paths: Iterable[PathArg], configs: ConfigResolver | LintConfig | None = None, *,
                follow_symlinks: bool = False, skipped: list[Skipped] | None = None) -> list[str]:
    """Files as given, folders as every ``*.vrscene`` below them (sorted) that no configuration's
    ``exclude`` patterns and no ``.gitignore`` file skip; each file once.

    A file named explicitly is always kept, and a folder named explicitly is expanded even if a
    pattern excludes it (its other patterns still hold inside it). The configuration of each
    folder is the one ``configs`` gives for it (by default :class:`LintConfig`'s: the usual
    version-control and virtual-environment folders). ``.gitignore`` files count from the
    repository root (the folder holding ``.git``; with its ``.git/info/exclude``) down, or from
    the expanded folder down outside a repository; a deeper one decides first, as in git.

    In a folder, a file that is a symbolic link to something outside that folder is left out
    unless ``follow_symlinks`` (a linted tree should not make the linter read, and its report
    quote, whatever a link points at); each one left out is appended to ``skipped``. Links to
    folders are never entered; links that stay inside the folder are kept (once: by real path)."""
    resolver = configs if isinstance(configs, ConfigResolver) else ConfigResolver(configs or LintConfig())
    files: list[str] = []
    seen: set[str] = set()
    for p in paths:
        path = Path(p)
        found = _walk(path, resolver, follow_symlinks, skipped) if path.is_dir() else [os.fspath(p)]
        for f in found:
            real = os.path.realpath(f)
            if real not in seen:
                seen.add(real)
                files.append(f)
    return files


def _gitignores_above(top: Path) -> list[Patterns]:
    """The ignore files that apply to ``top`` from above: from the repository root (if ``top`` is
    in one) down to ``top``'s parent, the root's ``.git/info/exclude`` first."""
    here = Path(os.path.abspath(top))
    chain = [here, *here.parents]
    repo = next((f for f in chain if (f / ".git").exists()), None)
    if repo is None:
        return []
    found: list[Patterns | None] = []
    exclude = repo / ".git" / "info" / "exclude"
    if exclude.is_file():
        found.append(_ignore_file(exclude, repo))
    for folder in reversed(chain[1:chain.index(repo) + 1]):
        found.append(_ignore_file(folder / ".gitignore", folder))
    return [p for p in found if p is not None]


def _ignore_file(path: Path, base: Path) -> Patterns | None:
    try:
        text = path.read_text(encoding="utf-8", errors="surrogateescape")
    except OSError:
        return None
    return Patterns(base, text.splitlines(), str(path), strict=False)


def _ignored(path: str, is_dir: bool, ignores: list[Patterns]) -> bool:
    for ig in reversed(ignores):        # the deepest file with an opinion decides
        verdict = ig.match(path, is_dir)
        if verdict is not None:
            return verdict
    return False


def _walk(top: Path, resolver: ConfigResolver, follow_symlinks: bool = False,
          skipped: list[Skipped] | None = None) -> list[str]:
    """The ``*.vrscene`` files below ``top`` that are neither excluded nor git-ignored, sorted as
    paths; excluded and ignored folders are not entered; symbolic links to folders neither, and
    (unless ``follow_symlinks``) symbolic links to files outside ``top`` are left out."""
    real_top = os.path.realpath(top)
    out_of_tree: list[Skipped] = []

    def leaves_tree(full: str) -> bool:
        if follow_symlinks or not os.path.islink(full):
            return False     # os.walk does not enter linked folders: a plain file here is in the tree
        target = os.path.realpath(full)
        if os.path.commonpath([real_top, target]) == real_top:
            return False
        out_of_tree.append(Skipped(full, target))
        return True

    # patterns that exclude the named folder itself do not apply inside it; by id, with the
    # patterns themselves kept alive so that no id is reused during the walk
    relaxed: dict[int, tuple[Patterns, Patterns]] = {}

    def inside(pats: Patterns) -> Patterns:
        got = relaxed.get(id(pats))
        if got is None:
            got = relaxed[id(pats)] = (pats, pats.without_matches_of(top) if pats.match(top, True) else pats)
        return got[1]

    def skip(path: str, is_dir: bool, excludes: Patterns, ignores: list[Patterns] | None) -> bool:
        return bool(excludes.match(path, is_dir)) or (ignores is not None and _ignored(path, is_dir, ignores))

    chains: dict[str, list[Patterns]] = {os.fspath(top): [inside(p) for p in _gitignores_above(top)]}
    found: list[Path] = []
    for folder, dirs, names in os.walk(top):
        cfg = resolver.for_folder(folder)
        excludes = inside(cfg.excludes())
        chain = chains.pop(folder, [])
        if cfg.respect_gitignore:
            own = _ignore_file(Path(folder) / ".gitignore", Path(folder))
            if own is not None:
                chain = [*chain, own]
        ignores = chain if cfg.respect_gitignore else None
        dirs[:] = [d for d in dirs if not skip(os.path.join(folder, d), True, excludes, ignores)]
        for d in dirs:
            chains[os.path.join(folder, d)] = chain
        for name in names:
            if name.endswith(".vrscene"):
                full = os.path.join(folder, name)
                if os.path.isfile(full) and not skip(full, False, excludes, ignores) and not leaves_tree(full):
                    found.append(Path(full))
    if skipped is not None:
        skipped.extend(sorted(out_of_tree, key=lambda s: Path(s.path)))
    return [str(f) for f in sorted(found)]


#: Below this many bytes of input in all, ``vrtool lint`` lints in its own process by default:
#: starting worker processes (and importing the linter in each) costs more than they save.
#: Measured on 2 cores: linting costs about 0.1 s of CPU per MB of scene text (the corpus, 6 MB in
#: 28 files, lints in ~0.5 s), a pool takes ~1 s to return its first result, so two workers break
#: even at ~20 MB, four at ~13 MB, eight at ~11 MB.
POOL_MIN_BYTES = 16 << 20


def worth_a_pool(files: Iterable[PathArg], min_bytes: int = POOL_MIN_BYTES) -> bool:
    """Whether linting ``files`` on worker processes is likely faster than in this process: more
    than one file, together at least ``min_bytes`` (linting costs about in proportion to the text
    read; a pool costs a fixed fraction of a second to start)."""
    total, count = 0, 0
    for f in files:
        count += 1
        try:
            total += os.path.getsize(f)
        except OSError:
            pass
    return count > 1 and total >= min_bytes


@dataclass(frozen=True)
class LintJob:
    """One file to lint in a worker process, with its configuration."""

    path: str
    config: LintConfig


@dataclass(frozen=True)
class FileLint:
    """One linted file as :func:`lint_paths` assembles a run from it: its result, the real paths
    of the files it includes (they are reported as part of it) and where its findings end. Made
    in a worker process (:func:`lint_task`) it is small and picklable: the result has no scene
    (``scene`` None) and each fix is only described (applying it raises); made here it keeps its
    scene and reads the ends from it when a report asks. ``error``: the file could not be read."""

    path: str
    result: LintResult | None
    included: frozenset[str] = frozenset()
    ends: Ends = field(default_factory=dict)
    error: VrsceneError | None = None


def lint_task(job: LintJob) -> FileLint:
    """The task of a parallel lint run (module level: workers import it by name): lint one file
    and return what the run needs of it, without its scene."""
    try:
        result = lint_file(job.path, job.config)
    except VrsceneError as err:
        return FileLint(job.path, None, error=err)
    scene = result.scene
    assert scene is not None
    starts: dict[str, set[tuple[int, int]]] = {}
    for d in result.diagnostics:
        if d.loc is not None and d.loc.path is not None:
            starts.setdefault(d.loc.path, set()).add((d.loc.line, d.loc.col))
    ends: dict[str, dict[tuple[int, int], SourceLoc]] = {}
    for doc in scene.documents:
        if doc.path in starts and doc.path not in ends:
            spans = _token_ends(doc)
            ends[doc.path] = {k: spans[k] for k in starts[doc.path] if k in spans}
    light = LintResult(result.path, None, [_described(d) for d in result.diagnostics], result.suppressions)
    return FileLint(result.path, light, _included(result), ends)


def _fix_elsewhere() -> None:
    raise RuntimeError("this fix was found in a worker process, where its scene stayed: lint without an executor "
                       "to apply fixes")


def _described(d: Diagnostic) -> Diagnostic:
    """``d`` with its fix reduced to what reports need (description, safety, parameter), so that
    it pickles without the scene the fix would edit."""
    fix = d.fix
    if fix is None:
        return d
    small = dataclasses.replace(fix, apply=_fix_elsewhere, plugin=None, value=None) if isinstance(fix, Fix) else None
    return dataclasses.replace(d, fix=small)


def _included(result: LintResult) -> frozenset[str]:
    """The real paths of the files ``result``'s root file includes."""
    docs = result.scene.documents[1:] if result.scene is not None else []
    return frozenset(os.path.realpath(d.path) for d in docs if d.path)


def _lint_here(inputs: list[str], configs: dict[str, LintConfig],
               on_progress: Callable[[int, int], None] | None) -> list[FileLint]:
    """Every input linted in this process, one after the other."""
    out: list[FileLint] = []
    for n, f in enumerate(inputs, 1):
        try:
            result = lint_file(f, configs[f])
            out.append(FileLint(f, result, _included(result)))
        except VrsceneError as err:
            out.append(FileLint(f, None, error=err))
        if on_progress is not None:
            on_progress(n, len(inputs))
    return out


def _lint_on(executor: TaskRunner, inputs: list[str], configs: dict[str, LintConfig],
             on_progress: Callable[[int, int], None] | None) -> list[FileLint]:
    """Every input a task on ``executor``, in input order; a task that failed (its worker
    process died on every attempt, or a bug) makes its file a failure, as an unreadable one."""
    out: list[FileLint] = []
    # a remote cluster's workers have their own working folder: they get absolute paths
    here = getattr(executor, "shares_folder", True)
    jobs = [LintJob(f if here else os.path.abspath(f), configs[f]) for f in inputs]
    for r in executor.map_tasks(lint_task, jobs, on_progress=on_progress):
        if r.error is None:
            out.append(r.value)
            continue
        path = r.item.path
        out.append(FileLint(path, None, error=VrsceneError(failure_reason(r.error, "linted", "linting"), path)))
    return out


def lint_paths(paths: PathArg | Iterable[PathArg], config: LintConfig | ConfigResolver | None = None, *,
               fix: bool = False, unsafe_fixes: bool = False, diff: bool = False, standalone: bool = False,
               follow_symlinks: bool = False,
               executor: TaskRunner | Callable[[list[str]], TaskRunner | None] | None = None,
               on_progress: Callable[[int, int], None] | None = None) -> LintRun:
    """Lint files and folders as ``vrtool lint`` does; see the module docstring.

    ``config`` defaults to ``LintConfig()`` (every rule; no configuration file is looked for, as in
    :func:`~vrtools.lint.engine.lint_file`); a :class:`LintConfig` lints every file; a
    :class:`~vrtools.lint.config.ConfigResolver` gives each file its own (``ConfigResolver()``:
    the nearest configuration file upward, as ``vrtool lint`` does). Every configuration is read
    before any file is linted, so a bad one (:class:`~vrtools.lint.config.ConfigError`) stops the
    run before anything is written. ``fix`` applies the safe fixes (and the unsafe ones
    with ``unsafe_fixes``) and writes the changed files with ``Scene.write`` (atomically, one
    transaction per root file); ``diff`` applies them in memory only and records the changes in
    :attr:`LintRun.diffs` (it wins over ``fix``: nothing is written). ``standalone`` checks every
    file as a whole scene, so a fragment's dangling references are errors. In folders, symbolic
    links to files outside the folder are not linted unless ``follow_symlinks``
    (:attr:`LintRun.skipped` lists them; see :func:`scene_files`).

    ``executor`` (a :mod:`vrtools.executor` executor, or a function choosing one from the files
    the paths expanded to, None for this process; see :func:`worth_a_pool`) lints each file as a
    task of its own there, when checking only. The run is the same as in this process (findings,
    their order and ends, unreadable inputs), except that its results have no scene
    (``LintResult.scene`` is None) and their fixes cannot be applied; a file whose worker
    process died on every attempt is in :attr:`LintRun.unreadable`.
    With ``fix`` or ``diff`` the files are linted here, whatever ``executor`` says: fixes of files
    that share includes are one transaction. ``on_progress(done, total)`` follows the files.

    Raises ``ValueError`` for ``unsafe_fixes`` without ``fix`` or ``diff``, and
    :class:`~vrtools.parse.errors.VrsceneError` when fixed files cannot be written. An input that
    cannot be read does not raise: it is in :attr:`LintRun.unreadable`.
    """
    if unsafe_fixes and not (fix or diff):
        raise ValueError("unsafe_fixes goes with fix or diff")
    if isinstance(config, ConfigResolver):
        resolver = config if not standalone or config.standalone else config.copy(standalone=True)
    else:
        resolver = ConfigResolver(config if config is not None else LintConfig(), standalone=standalone)
    skipped: list[Skipped] = []
    inputs = scene_files([paths] if isinstance(paths, (str, os.PathLike)) else paths, resolver,
                         follow_symlinks=follow_symlinks, skipped=skipped)
    configs = {f: resolver.for_file(f) for f in inputs}     # every configuration read before any lint
    chosen = None
    if executor is not None and not (fix or diff) and inputs:
        chosen = executor if hasattr(executor, "map_tasks") else executor(inputs)    # type: ignore[operator]
    if chosen is not None:
        linted = _lint_on(chosen, inputs, configs, on_progress)
    else:
        linted = _lint_here(inputs, configs, on_progress)
    unreadable = [Unreadable(f.path, f.error) for f in linted if f.error is not None]
    read = [f for f in linted if f.result is not None]
    # a file included by another linted file is reported as part of that file
    included = {p for f in read for p in f.included}
    if len(read) > 1:
        read = [f for f in read if os.path.realpath(f.path) not in included]
    files = [FileRun(f.path, f.result) for f in read if f.result is not None]
    if fix or diff:
        seen: dict[str, str] = {}   # real path -> its new text, of the files fixed (or diffed) so far
        for file_run in files:
            _fix(file_run, configs[file_run.path], unsafe_fixes, diff, seen)
    used = list({id(c): c for c in configs.values()}.values())
    main = resolver.default() if resolver.explicit is not None or not used else used[0]
    findings = Findings(_unique(f.result for f in files), unreadable,
                        (d for f in files if f.result.scene is not None for d in f.result.scene.documents),
                        (f.ends for f in read))
    return LintRun(inputs, files, findings, unreadable, main, diff, used or [main], skipped)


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
        run.written = result.scene.write(changes=changes)   # every changed file, as one transaction
        seen.update((os.path.realpath(c.path), c.new) for c in changes if c.path)
        run.result = _lint_again(run.path, cfg, result)
    else:
        run.result = result


def _lint_again(path: str, cfg: LintConfig, before: LintResult) -> LintResult:
    """Lint a file again after its fixes were written: read from the disk (the positions are the
    written text's), with the decoded values of the blocks the fixes left as they were taken
    over from the scene before (so a fixed file's geometry is not inflated twice)."""
    scene = load(path, recover=True)
    scene.reuse_decoded(before.scene)
    del before
    return lint_scene(scene, cfg, path)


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
