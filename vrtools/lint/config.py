"""Lint configuration: ``[tool.vrtool.lint]`` in pyproject.toml or ``[lint]`` in vrtool.toml.

Keys (unknown keys are errors): ``select``, ``ignore``, ``extend-select``, ``per-file-ignores``
(glob -> codes), ``severity`` (code -> error|warning|info), ``options`` (code -> {option: value}).
Selectors are codes (``VR301``), prefixes (``VR3``), rule names (``fresnel-off``) or ``ALL``.
"""

from __future__ import annotations

import fnmatch
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..diagnostics import Severity
from .rule import RULES, Rule

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

KEYS = {"select", "ignore", "extend-select", "per-file-ignores", "severity", "options"}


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
    root: str = "."          # per-file-ignores globs are relative to this folder
    source: str | None = None
    standalone: bool = False  # check every file as a whole scene (no fragment leniency); not a file key
    _cache_key: tuple = field(default=(), repr=False, compare=False)
    _selected: list[Rule] = field(default_factory=list, repr=False, compare=False)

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


def _list(value: Any, key: str, where: str) -> list[str]:
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise ConfigError(f"{where}: '{key}' must be a list of strings")
    return value


def from_table(table: dict[str, Any], where: str, root: str) -> LintConfig:
    """Build a config from a TOML table, refusing unknown keys, selectors, severities and options."""
    unknown = sorted(set(table) - KEYS)
    if unknown:
        raise ConfigError(f"{where}: unknown key '{unknown[0]}': expected one of {', '.join(sorted(KEYS))}")
    cfg = LintConfig(root=root, source=where)
    if "select" in table:
        cfg.select = _list(table["select"], "select", where)
    cfg.ignore = _list(table.get("ignore", []), "ignore", where)
    cfg.extend_select = _list(table.get("extend-select", []), "extend-select", where)
    pfi = table.get("per-file-ignores", {})
    if not isinstance(pfi, dict):
        raise ConfigError(f"{where}: 'per-file-ignores' must map globs to lists of codes")
    cfg.per_file_ignores = {k: _list(v, f"per-file-ignores.{k}", where) for k, v in pfi.items()}
    for sels in [cfg.select or [], cfg.ignore, cfg.extend_select, *cfg.per_file_ignores.values()]:
        check_selectors(sels, where)
    sev = table.get("severity", {})
    if not isinstance(sev, dict):
        raise ConfigError(f"{where}: 'severity' must map rule codes to error, warning or info")
    for k, v in sev.items():
        check_selectors([k], where)
        try:
            cfg.severity[k] = Severity(v)
        except ValueError:
            raise ConfigError(f"{where}: severity of '{k}' is '{v}': expected error, warning or info") from None
    opts = table.get("options", {})
    if not isinstance(opts, dict):
        raise ConfigError(f"{where}: 'options' must map rule codes to tables")
    for k, v in opts.items():
        rules = [r for r in RULES.values() if r.code == k or r.name == k]
        if not rules:
            raise ConfigError(f"{where}: options for unknown rule '{k}'")
        if not isinstance(v, dict):
            raise ConfigError(f"{where}: options.{k} must be a table")
        bad = sorted(set(v) - set(rules[0].options))
        if bad:
            known = ", ".join(sorted(rules[0].options)) or "none"
            raise ConfigError(f"{where}: rule {rules[0].code} has no option '{bad[0]}' (its options: {known})")
        cfg.options[k] = dict(v)
    return cfg


def discover(start: str) -> LintConfig:
    """The nearest vrtool.toml or pyproject.toml with a [tool.vrtool.lint] table, from ``start`` up."""
    here = Path(start).resolve()
    if here.is_file():
        here = here.parent
    for folder in [here, *here.parents]:
        vt = folder / "vrtool.toml"
        if vt.is_file():
            return load_file(vt)
        pp = folder / "pyproject.toml"
        if pp.is_file():
            data = _read(pp)
            table = data.get("tool", {}).get("vrtool", {}).get("lint")
            if table is not None:
                return from_table(table, f"{pp} [tool.vrtool.lint]", str(folder))
    return LintConfig(root=str(here))


def _read(path: Path) -> dict[str, Any]:
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from None


def load_file(path: Path) -> LintConfig:
    """A vrtool.toml (table ``[lint]``) or a pyproject.toml (table ``[tool.vrtool.lint]``)."""
    data = _read(path)
    if path.name == "pyproject.toml":
        return from_table(data.get("tool", {}).get("vrtool", {}).get("lint", {}),
                          f"{path} [tool.vrtool.lint]", str(path.parent))
    unknown = sorted(set(data) - {"lint"})
    if unknown:
        raise ConfigError(f"{path}: unknown table '{unknown[0]}': expected [lint]")
    return from_table(data.get("lint", {}), f"{path} [lint]", str(path.parent))
