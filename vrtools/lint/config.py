"""Lint configuration: ``[tool.vrtool.lint]`` in pyproject.toml or ``[lint]`` in vrtool.toml.

Keys (unknown keys are errors): ``select``, ``ignore``, ``extend-select``, ``per-file-ignores``
(glob -> codes), ``severity`` (code -> error|warning|info), ``options`` (code -> {option: value}),
``exclude`` (gitignore-style patterns, relative to the configuration file's folder, of what a
folder's expansion skips; default :data:`DEFAULT_EXCLUDE`), ``extend-exclude`` (more of them) and
``respect-gitignore`` (default true: skip what ``.gitignore`` files ignore).
Selectors are codes (``VR301``), prefixes (``VR3``), rule names (``fresnel-off``) or ``ALL``.

As in ruff, each file is linted with the configuration nearest to it: the first ``vrtool.toml``,
or ``pyproject.toml`` with a ``[tool.vrtool.lint]`` table, from its folder upward
(:class:`ConfigResolver`); an explicit configuration wins for every file.
"""

from __future__ import annotations

import fnmatch
import math
import os
import sys
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Iterable

import pathspec

from .._fsutil import not_a_regular_file
from ..diagnostics import Severity
from .rule import RULES, Rule

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

KEYS = {"select", "ignore", "extend-select", "per-file-ignores", "severity", "options", "exclude",
        "extend-exclude", "respect-gitignore"}

#: What a folder's expansion skips unless ``exclude`` says otherwise: version-control and
#: virtual-environment folders (ruff's list, less what cannot hold scenes).
DEFAULT_EXCLUDE = (".bzr", ".git", ".hg", ".jj", ".svn", ".venv", "__pypackages__", "node_modules",
                   "site-packages", "venv")


class ConfigError(ValueError):
    """A bad configuration file or option: what, where, what was expected."""


def matches(selector: str, r: Rule) -> bool:
    s = selector.strip()
    return s == "ALL" or r.code.startswith(s.upper()) or s == r.name


#: Codes that once were rules, with why they went. Selecting one is not an error (a config written for
#: an older vrtools keeps working); it selects nothing. Codes are never reused.
RETIRED = {
    "VR107": "legacy-parameter: no fact says when V-Ray dropped a parameter, and V-Ray 5 still writes the "
             "ones it named; those are VR108 not-in-facts now",
}


def check_selectors(selectors: list[str], where: str) -> None:
    for s in selectors:
        if s.strip().upper() in RETIRED or s.strip() == "legacy-parameter":
            continue
        if not any(matches(s, r) for r in RULES.values()):
            raise ConfigError(f"{where}: unknown rule selector '{s}': expected a code like VR301, a prefix "
                              "like VR3, a rule name or ALL (see vrtool lint --list-rules)")


@dataclass
class LintConfig:
    select: list[str] | None = None
    ignore: list[str] = field(default_factory=list)
    extend_select: list[str] = field(default_factory=list)
    per_file_ignores: dict[str, list[str]] = field(default_factory=dict)
    severity: dict[str, Severity] = field(default_factory=dict)
    options: dict[str, dict[str, Any]] = field(default_factory=dict)
    exclude: list[str] | None = None       # None: DEFAULT_EXCLUDE
    extend_exclude: list[str] = field(default_factory=list)
    respect_gitignore: bool = True
    root: str = "."          # per-file-ignores globs and exclude patterns are relative to this folder
    source: str | None = None
    standalone: bool = False  # check every file as a whole scene (no fragment leniency); not a file key
    _cache_key: tuple = field(default=(), repr=False, compare=False)
    _selected: list[Rule] = field(default_factory=list, repr=False, compare=False)
    _excludes: "Patterns | None" = field(default=None, repr=False, compare=False)

    def __getstate__(self) -> dict[str, Any]:
        """Pickled (sent to a worker process) without its caches: the engine tells rules apart by
        identity, so the copy selects the registry's own rule objects again where it is used."""
        state = dict(self.__dict__)
        state.update(_cache_key=(), _selected=[], _excludes=None)
        return state

    def excludes(self) -> "Patterns":
        """The ``exclude`` and ``extend-exclude`` patterns, relative to :attr:`root`."""
        lines = [*(DEFAULT_EXCLUDE if self.exclude is None else self.exclude), *self.extend_exclude]
        if self._excludes is None or self._excludes.lines != lines or self._excludes.base != _absolute(self.root):
            self._excludes = Patterns(self.root, lines, f"{self.source or 'configuration'}: exclude")
        return self._excludes

    def excluded(self, path: str | os.PathLike[str], is_dir: bool = False) -> bool:
        """Whether a folder's expansion skips ``path`` by this configuration's exclude patterns
        (``.gitignore`` files are the walker's business, see :func:`vrtools.lint.run.scene_files`)."""
        return bool(self.excludes().match(path, is_dir))

    def rules_for(self, path: str | None = None) -> list[Rule]:
        """The rules that run on ``path``: selection, then ignores and per-file ignores."""
        select = self.select if self.select is not None else ["ALL"]
        key = (tuple(select), tuple(self.extend_select), tuple(self.ignore), len(RULES))
        if self._cache_key != key:  # the selection is the same for every file: compute it once
            self._cache_key = key
            self._selected = [r for r in RULES.values()
                              if any(matches(s, r) for s in [*select, *self.extend_select])
                              and not any(matches(s, r) for s in self.ignore)]
        chosen = list(self._selected)
        if path is not None and self.per_file_ignores:
            rel = os.path.relpath(os.path.abspath(path), os.path.abspath(self.root)).replace(os.sep, "/")
            for pattern, codes in self.per_file_ignores.items():
                if fnmatch.fnmatch(rel, pattern) or fnmatch.fnmatch(os.path.basename(path), pattern):
                    chosen = [r for r in chosen if not any(matches(c, r) for c in codes)]
        return sorted(chosen, key=lambda r: r.code)

    def severity_of(self, r: Rule, finding_severity: Severity | None = None) -> Severity:
        """The configured severity of a rule, else the finding's own, else the rule's default."""
        for key in (r.code, r.name):
            if key in self.severity:
                return self.severity[key]
        return finding_severity or r.severity

    def options_of(self, r: Rule) -> dict[str, Any]:
        """The rule's options: its defaults, overridden by the configured ones (a fresh dict)."""
        merged = dict(r.options)
        if self.options:
            for key in (r.code, r.name):
                merged.update(self.options.get(key, {}))
        return merged


def _absolute(path: str | os.PathLike[str]) -> str:
    return os.path.abspath(os.fspath(path))


class Patterns:
    """Gitignore-style patterns relative to a base folder (a configuration's ``exclude`` list or
    one ``.gitignore`` file), matched with :mod:`pathspec` as git does: the last pattern that
    matches decides, ``!`` re-includes, a trailing ``/`` matches folders only.

    :meth:`match` is None when no pattern matches at all, so that a deeper ``.gitignore`` decides
    before a higher one only where it has something to say."""

    def __init__(self, base: str | os.PathLike[str], lines: Iterable[str], where: str = "patterns",
                 *, strict: bool = True) -> None:
        self.base = _absolute(base)
        self.lines = [ln for ln in lines]
        kept = []
        for ln in self.lines:   # a .gitignore line git cannot read is skipped, as git does; config ones are errors
            try:
                pathspec.GitIgnoreSpec.from_lines([ln])
            except ValueError as err:
                if strict:
                    raise ConfigError(f"{where}: pattern '{ln}' is not a valid gitignore pattern ({err})") from None
                continue
            kept.append(ln)
        self.spec = pathspec.GitIgnoreSpec.from_lines(kept)
        # the same patterns with '!' taken off: does any pattern, excluding or re-including, match?
        self.touch = pathspec.GitIgnoreSpec.from_lines([ln[1:] if ln.startswith("!") else ln for ln in kept])
        self._kept = kept

    def relative(self, path: str | os.PathLike[str], is_dir: bool = False) -> str | None:
        """``path`` relative to the base, '/'-separated (a folder with a trailing '/'); a path outside
        the base is given from the file-system root, so that only patterns without a '/' (a
        name anywhere) can match it. None for the base itself."""
        full = _absolute(path)
        try:
            rel = os.path.relpath(full, self.base)
        except ValueError:     # another drive (Windows)
            rel = os.pardir
        if rel == os.curdir:
            return None
        if rel == os.pardir or rel.startswith(os.pardir + os.sep):
            rel = os.path.relpath(full, Path(full).anchor)
        rel = rel.replace(os.sep, "/")
        return rel + "/" if is_dir else rel

    def match(self, path: str | os.PathLike[str], is_dir: bool = False) -> bool | None:
        """True: excluded; False: a ``!`` pattern re-includes it; None: no pattern matches."""
        rel = self.relative(path, is_dir)
        if rel is None or not self.touch.match_file(rel):
            return None
        return bool(self.spec.match_file(rel))

    def without_matches_of(self, folder: str | os.PathLike[str]) -> "Patterns":
        """These patterns less the ones that exclude ``folder`` itself: a folder named on the
        command line is expanded even if excluded, and what its other patterns say still holds."""
        rel = self.relative(folder, True)
        if rel is None:
            return self
        kept = [ln for ln in self._kept
                if ln.startswith("!") or not pathspec.GitIgnoreSpec.from_lines([ln]).match_file(rel)]
        return Patterns(self.base, kept, strict=False)


def _list(value: Any, key: str, where: str) -> list[str]:
    if not isinstance(value, list):
        raise ConfigError(f"{where}: '{key}' must be a list of strings, found {_kind(value)}")
    bad = next((v for v in value if not isinstance(v, str)), None)
    if bad is not None:
        raise ConfigError(f"{where}: '{key}' must be a list of strings, found {_kind(bad)} in it")
    return value


def _kind(value: Any) -> str:
    """The TOML name of a value's type, for messages: 'a string', 'an integer', 'a table', ..."""
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int):
        return "an integer"
    if isinstance(value, float):
        return "a float"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return "an array"
    return f"a {type(value).__name__}"     # dates and times


def _table(value: Any, key: str, where: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise ConfigError(f"{where}: '{key}' must be a table, found {_kind(value)}")
    return value


def from_table(table: dict[str, Any], where: str, root: str) -> LintConfig:
    """Build a config from a TOML table, refusing unknown keys, selectors, severities and options."""
    table = _table(table, "lint", where)
    unknown = sorted(set(table) - KEYS)
    if unknown:
        raise ConfigError(f"{where}: unknown key '{unknown[0]}': expected one of {', '.join(sorted(KEYS))}")
    cfg = LintConfig(root=root, source=where)
    if "select" in table:
        cfg.select = _list(table["select"], "select", where)
    cfg.ignore = _list(table.get("ignore", []), "ignore", where)
    cfg.extend_select = _list(table.get("extend-select", []), "extend-select", where)
    if "exclude" in table:
        cfg.exclude = _list(table["exclude"], "exclude", where)
    cfg.extend_exclude = _list(table.get("extend-exclude", []), "extend-exclude", where)
    gitignore = table.get("respect-gitignore", True)
    if not isinstance(gitignore, bool):
        raise ConfigError(f"{where}: 'respect-gitignore' must be true or false, found {_kind(gitignore)}")
    cfg.respect_gitignore = gitignore
    cfg.excludes()   # a pattern pathspec cannot read is an error now, not when a folder is expanded
    pfi = table.get("per-file-ignores", {})
    if not isinstance(pfi, dict):
        raise ConfigError(f"{where}: 'per-file-ignores' must map globs to lists of codes, found {_kind(pfi)}")
    cfg.per_file_ignores = {k: _list(v, f"per-file-ignores.{k}", where) for k, v in pfi.items()}
    for sels in [cfg.select or [], cfg.ignore, cfg.extend_select, *cfg.per_file_ignores.values()]:
        check_selectors(sels, where)
    sev = table.get("severity", {})
    if not isinstance(sev, dict):
        raise ConfigError(f"{where}: 'severity' must map rule codes to error, warning or info, found {_kind(sev)}")
    for k, v in sev.items():
        check_selectors([k], where)
        try:
            cfg.severity[k] = Severity(v)
        except ValueError:
            raise ConfigError(f"{where}: severity of '{k}' is '{v}': expected error, warning or info") from None
    opts = table.get("options", {})
    if not isinstance(opts, dict):
        raise ConfigError(f"{where}: 'options' must map rule codes to tables, found {_kind(opts)}")
    for k, v in opts.items():
        rules = [r for r in RULES.values() if r.code == k or r.name == k]
        if not rules:
            raise ConfigError(f"{where}: options for unknown rule '{k}'")
        if not isinstance(v, dict):
            raise ConfigError(f"{where}: 'options.{k}' must be a table, found {_kind(v)}")
        bad = sorted(set(v) - set(rules[0].options))
        if bad:
            known = ", ".join(sorted(rules[0].options)) or "none"
            raise ConfigError(f"{where}: rule {rules[0].code} has no option '{bad[0]}' (its options: {known})")
        for name, given in v.items():
            _check_option(given, rules[0].options[name], f"options.{k}.{name}", where)
        cfg.options[k] = dict(v)
    return cfg


def _check_option(value: Any, default: Any, key: str, where: str) -> None:
    """An option's value has its default's type: a number (finite) for a number, and so on."""
    if isinstance(default, bool) or isinstance(default, str):
        want = bool if isinstance(default, bool) else str
        if not isinstance(value, want):
            raise ConfigError(f"{where}: '{key}' must be {_kind(default)}, found {_kind(value)}")
        return
    if isinstance(default, (int, float)):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where}: '{key}' must be a number, found {_kind(value)}")
        if isinstance(value, float) and not math.isfinite(value):
            raise ConfigError(f"{where}: '{key}' must be a finite number, found {value}")
        if isinstance(default, int) and isinstance(value, float) and not value.is_integer():
            raise ConfigError(f"{where}: '{key}' must be a whole number, found {value}")


def config_file(folder: Path) -> tuple[Path, dict[str, Any]] | None:
    """The configuration file of ``folder`` itself and its parsed TOML: ``vrtool.toml``, else a
    ``pyproject.toml`` with a ``[tool.vrtool.lint]`` table; None when it has neither."""
    vt = folder / "vrtool.toml"
    if vt.is_file():
        return vt, _read(vt)
    pp = folder / "pyproject.toml"
    if pp.is_file():
        data = _read(pp)
        if _pyproject_table(data, pp) is not None:
            return pp, data
    return None


def discover(start: str | os.PathLike[str]) -> LintConfig:
    """The nearest vrtool.toml or pyproject.toml with a [tool.vrtool.lint] table, from ``start`` up."""
    here = Path(start).resolve()
    if here.is_file():
        here = here.parent
    for folder in [here, *here.parents]:
        found = config_file(folder)
        if found is not None:
            return _from_data(*found)
    return LintConfig(root=str(here))


def _pyproject_table(data: dict[str, Any], path: Path) -> dict[str, Any] | None:
    """``[tool.vrtool.lint]`` of a parsed pyproject.toml (None when absent), each level a table."""
    tool = data.get("tool")
    if tool is None:
        return None
    _table(tool, "tool", str(path))
    vrtool = tool.get("vrtool")
    if vrtool is None:
        return None
    _table(vrtool, "tool.vrtool", str(path))
    lint = vrtool.get("lint")
    return None if lint is None else _table(lint, "tool.vrtool.lint", str(path))


def _read(path: Path) -> dict[str, Any]:
    special = not_a_regular_file(path)   # a FIFO would block the run forever, a device fill memory
    if special is not None:
        raise ConfigError(f"{path}: {special}")
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from None
    except RecursionError:
        raise ConfigError(f"{path}: not read: its values are nested too deeply") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except OSError as exc:
        raise ConfigError(f"{path}: cannot be read: {exc.strerror or exc}") from None


def _from_data(path: Path, data: dict[str, Any]) -> LintConfig:
    if path.name == "pyproject.toml":
        return from_table(_pyproject_table(data, path) or {}, f"{path} [tool.vrtool.lint]", str(path.parent))
    unknown = sorted(set(data) - {"lint"})
    if unknown:
        raise ConfigError(f"{path}: unknown table '{unknown[0]}': expected [lint]")
    return from_table(data.get("lint", {}), f"{path} [lint]", str(path.parent))


def load_file(path: Path | str) -> LintConfig:
    """A vrtool.toml (table ``[lint]``) or a pyproject.toml (table ``[tool.vrtool.lint]``)."""
    path = Path(path)
    return _from_data(path, _read(path))


class ConfigResolver:
    """The configuration of each linted file, as ruff finds it: ``explicit`` for every file when
    given (``--config``), else the nearest configuration file from the file's folder upward, and
    the default configuration where there is none. Command-line ``select``, ``ignore`` and
    ``extend_select`` apply on top of each; ``standalone`` sets :attr:`LintConfig.standalone`.
    Every folder is looked up and every file read once per resolver."""

    def __init__(self, explicit: LintConfig | None = None, *, select: list[str] | None = None,
                 ignore: Iterable[str] = (), extend_select: Iterable[str] = (), standalone: bool = False) -> None:
        self.explicit = explicit
        self.select = list(select) if select else None
        self.ignore = list(ignore)
        self.extend_select = list(extend_select)
        self.standalone = standalone
        check_selectors([*(self.select or []), *self.ignore, *self.extend_select], "command line")
        self._by_folder: dict[Path, LintConfig] = {}
        self._by_file: dict[Path, LintConfig] = {}
        self._default: LintConfig | None = None
        self._explicit: LintConfig | None = None

    def copy(self, *, standalone: bool) -> "ConfigResolver":
        """A fresh resolver with the same explicit configuration and overrides."""
        return ConfigResolver(self.explicit, select=self.select, ignore=self.ignore,
                              extend_select=self.extend_select, standalone=standalone)

    def _finish(self, cfg: LintConfig) -> LintConfig:
        if not (self.select or self.ignore or self.extend_select or (self.standalone and not cfg.standalone)):
            return cfg
        return replace(cfg, select=self.select if self.select else cfg.select,
                       ignore=[*cfg.ignore, *self.ignore], extend_select=[*cfg.extend_select, *self.extend_select],
                       standalone=cfg.standalone or self.standalone, _cache_key=(), _selected=[], _excludes=None)

    @property
    def configs(self) -> list[LintConfig]:
        """Every configuration handed out so far, each once (the explicit or default one first)."""
        seen: dict[int, LintConfig] = {}
        for cfg in [self._explicit, self._default, *self._by_file.values()]:
            if cfg is not None:
                seen.setdefault(id(cfg), cfg)
        return list(seen.values())

    def default(self) -> LintConfig:
        """The configuration of files no configuration file governs (or the explicit one)."""
        if self.explicit is not None:
            if self._explicit is None:
                self._explicit = self._finish(self.explicit)
            return self._explicit
        if self._default is None:
            self._default = self._finish(LintConfig(root=os.getcwd()))
        return self._default

    def for_folder(self, folder: str | os.PathLike[str]) -> LintConfig:
        """The configuration of the files directly in ``folder``."""
        if self.explicit is not None:
            return self.default()
        start = Path(os.path.abspath(folder))
        climbed: list[Path] = []
        cfg: LintConfig | None = None
        for f in [start, *start.parents]:
            if f in self._by_folder:
                cfg = self._by_folder[f]
                break
            climbed.append(f)
            found = config_file(f)
            if found is not None:
                if found[0] not in self._by_file:
                    self._by_file[found[0]] = self._finish(_from_data(*found))
                cfg = self._by_file[found[0]]
                break
        if cfg is None:
            cfg = self.default()
        for f in climbed:
            self._by_folder[f] = cfg
        return cfg

    def for_file(self, path: str | os.PathLike[str]) -> LintConfig:
        """The configuration that lints ``path``."""
        return self.for_folder(os.path.dirname(os.path.abspath(path)))
