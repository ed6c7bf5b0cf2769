"""Lint reporters: text (``path:line:col: CODE message``), JSON, SARIF 2.1.0 and GitHub annotations."""

from __future__ import annotations

import json
from collections import Counter
from typing import Iterable

from ..version import __version__
from ..diagnostics import Diagnostic, Severity
from .rule import RULES, Fix

FORMATS = ("text", "json", "sarif", "github")


def _where(d: Diagnostic) -> str:
    return str(d.loc) if d.loc is not None else "<scene>"


def _fixable(d: Diagnostic) -> str:
    if not isinstance(d.fix, Fix):
        return ""
    return " [*]" if d.fix.safe else " [unsafe fix]"


def text(diags: list[Diagnostic]) -> str:
    lines = [f"{_where(d)}: {d.code} {d.message}{_fixable(d)}" for d in diags]
    return "\n".join(lines) + ("\n" if lines else "")


def _diag_dict(d: Diagnostic) -> dict:
    out = {"code": d.code, "name": d.name, "severity": d.severity.value, "message": d.message,
           "path": d.loc.path if d.loc else None, "line": d.loc.line if d.loc else None,
           "column": d.loc.col if d.loc else None, "pointer": d.pointer, "fix": None}
    if isinstance(d.fix, Fix):
        out["fix"] = {"description": d.fix.description, "safe": d.fix.safe}
    return out


def as_json(diags: list[Diagnostic]) -> str:
    return json.dumps([_diag_dict(d) for d in diags], indent=2) + "\n"


_SARIF_LEVEL = {Severity.ERROR: "error", Severity.WARNING: "warning", Severity.INFO: "note"}


def sarif(diags: list[Diagnostic], rules: Iterable[str] | None = None) -> str:
    """SARIF 2.1.0 with every rule's documentation, for code-scanning UIs."""
    codes = sorted(set(rules) if rules is not None else set(RULES))
    index = {c: i for i, c in enumerate(codes)}
    driver_rules = []
    for c in codes:
        r = RULES[c]
        driver_rules.append({
            "id": r.code, "name": r.name,
            "shortDescription": {"text": r.summary},
            "fullDescription": {"text": r.doc.split("\n\n", 1)[-1] if r.doc else r.summary},
            "help": {"text": r.doc, "markdown": r.doc},
            "defaultConfiguration": {"level": _SARIF_LEVEL[r.severity]},
            "properties": {"fix": r.fix or "none", "needsGeometry": r.needs_geometry},
        })
    results = []
    for d in diags:
        res = {"ruleId": d.code, "level": _SARIF_LEVEL[d.severity], "message": {"text": d.message}}
        if d.code in index:
            res["ruleIndex"] = index[d.code]
        if d.loc is not None:
            res["locations"] = [{
                "physicalLocation": {
                    "artifactLocation": {"uri": (d.loc.path or "").replace("\\", "/")},
                    "region": {"startLine": max(d.loc.line, 1), "startColumn": max(d.loc.col, 1)}},
                **({"logicalLocations": [{"fullyQualifiedName": d.pointer}]} if d.pointer else {}),
            }]
        results.append(res)
    doc = {
        "$schema": "https://json.schemastore.org/sarif-2.1.0.json",
        "version": "2.1.0",
        "runs": [{
            "tool": {"driver": {"name": "vrtool", "version": __version__,
                                "informationUri": "https://pypi.org/project/vrtools/", "rules": driver_rules}},
            "results": results,
        }],
    }
    return json.dumps(doc, indent=2) + "\n"


_GH_LEVEL = {Severity.ERROR: "error", Severity.WARNING: "warning", Severity.INFO: "notice"}


def _gh_escape(s: str, prop: bool = False) -> str:
    s = s.replace("%", "%25").replace("\r", "%0D").replace("\n", "%0A")
    return s.replace(":", "%3A").replace(",", "%2C") if prop else s


def github(diags: list[Diagnostic]) -> str:
    """GitHub Actions workflow commands: ``::error file=...,line=...,col=...,title=...::message``."""
    lines = []
    for d in diags:
        props = [f"title={_gh_escape(f'{d.code} {d.name}', True)}"]
        if d.loc is not None:
            props = [f"file={_gh_escape(d.loc.path or '', True)}", f"line={d.loc.line}", f"col={d.loc.col}", *props]
        lines.append(f"::{_GH_LEVEL[d.severity]} {','.join(props)}::{_gh_escape(d.message)}")
    return "\n".join(lines) + ("\n" if lines else "")


def statistics(diags: list[Diagnostic]) -> str:
    counts = Counter((d.code, d.name) for d in diags)
    fixable = Counter(d.code for d in diags if isinstance(d.fix, Fix) and d.fix.safe)
    lines = [f"{n:>6}  {code}  {name}{'  [*] ' + str(fixable[code]) + ' fixable' if fixable[code] else ''}"
             for (code, name), n in sorted(counts.items(), key=lambda kv: (-kv[1], kv[0]))]
    return "\n".join(lines) + ("\n" if lines else "")


def summary(diags: list[Diagnostic], fixed: int = 0, unreadable: int = 0) -> str:
    """The text format's last line: ``Found 3 findings (1 fixed); 2 fixable with --fix.``, or
    ``All checks passed.`` when there is nothing at all (never when an input could not be read)."""
    if not diags and not fixed and not unreadable:
        return "All checks passed."
    safe = sum(1 for d in diags if d.fix is not None and getattr(d.fix, "safe", False))
    msg = f"Found {len(diags)} finding{'s' if len(diags) != 1 else ''}"
    if fixed:
        msg += f" ({fixed} fixed)"
    if safe:
        msg += f"; {safe} fixable with --fix"
    if unreadable:
        msg += f"; {unreadable} file{'s' if unreadable != 1 else ''} could not be read"
    return msg + "."


def render(fmt: str, diags: list[Diagnostic], rules: Iterable[str] | None = None) -> str:
    if fmt == "text":
        return text(diags)
    if fmt == "json":
        return as_json(diags)
    if fmt == "sarif":
        return sarif(diags, rules)
    if fmt == "github":
        return github(diags)
    raise ValueError(f"unknown output format '{fmt}': expected one of {', '.join(FORMATS)}")


def rules_markdown() -> str:
    """docs/rules.md: the catalogue generated from the registry (a test keeps it current)."""
    out = ["# vrtool lint rules", "",
           "Generated from the rule registry by `vrtool lint --list-rules --markdown`; do not edit by hand.",
           "", "| code | name | severity | fix | summary |", "|---|---|---|---|---|"]
    for code in sorted(RULES):
        r = RULES[code]
        geo = " (decodes geometry)" if r.needs_geometry else ""
        out.append(f"| {r.code} | {r.name} | {r.severity.value} | {r.fix or '-'} | {r.summary}{geo} |")
    for code in sorted(RULES):
        r = RULES[code]
        out += ["", f"## {r.code} {r.name}", ""]
        body = r.doc.split("\n", 1)[1].strip() if "\n" in r.doc else r.doc
        out.append(body)
        meta = [f"Default severity: {r.severity.value}.", f"Fix: {r.fix or 'none'}."]
        if r.options:
            meta.append("Options: " + ", ".join(f"`{k}` (default `{v!r}`)" for k, v in r.options.items()) + ".")
        out += ["", " ".join(meta)]
    return "\n".join(out) + "\n"
