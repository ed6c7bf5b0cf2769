"""Lint reporters: text (``path:line:col: CODE message``), JSON (docs/json-output.md), SARIF 2.1.0
and GitHub annotations.

The JSON and SARIF reports carry what a CI system needs beyond each finding: where it ends, its
rule's documentation and the inputs that could not be read. A run's findings
(:class:`~vrtools.lint.run.Findings`, ``LintRun.diagnostics``) know both; a plain list of
diagnostics gives no end positions, and the unreadable inputs then come as an argument.
"""

from __future__ import annotations

import json
import os
from collections import Counter
from pathlib import Path
from typing import Iterable, Sequence
from urllib.parse import quote_from_bytes

from ..version import __version__
from ..diagnostics import Diagnostic, Severity, SourceLoc
from .rule import RULES, Fix
from .run import Findings, Unreadable

FORMATS = ("text", "json", "sarif", "github")

#: Where the rule catalogue lives in the repository; each rule has the anchor ``#vr301``.
RULES_DOC = "docs/rules.md"
#: The address the repository's files are published under (ending in '/'), when there is one:
#: rule URLs are then absolute (and SARIF rules get a ``helpUri``); None keeps them relative to
#: the repository root (``docs/rules.md#vr301``).
DOCS_BASE_URL: str | None = None
#: The name SARIF results use for the folder relative paths start from (the current folder).
SRCROOT = "%SRCROOT%"
#: The ``name`` of an unreadable input's entry in the JSON report (it has no rule code).
UNREADABLE = "unreadable-input"


def rule_url(code: str) -> str:
    """The documentation of rule ``code``: ``docs/rules.md#vr301`` (absolute with :data:`DOCS_BASE_URL`)."""
    return f"{DOCS_BASE_URL or ''}{RULES_DOC}#{code.lower()}"


def _ends(diags: Sequence[Diagnostic]) -> "Findings | None":
    return diags if isinstance(diags, Findings) else None


def _unreadable(diags: Sequence[Diagnostic], unreadable: Iterable[Unreadable] | None) -> list[Unreadable]:
    if unreadable is not None:
        return list(unreadable)
    return list(diags.unreadable) if isinstance(diags, Findings) else []


def _where(d: Diagnostic) -> str:
    return str(d.loc) if d.loc is not None else "<scene>"


def _fixable(d: Diagnostic) -> str:
    if not isinstance(d.fix, Fix):
        return ""
    return " [*]" if d.fix.safe else " [unsafe fix]"


def text(diags: list[Diagnostic]) -> str:
    lines = [f"{_where(d)}: {d.code} {d.message}{_fixable(d)}" for d in diags]
    return "\n".join(lines) + ("\n" if lines else "")


def _diag_dict(d: Diagnostic, end: SourceLoc | None = None) -> dict:
    out = {"kind": "finding", "code": d.code, "name": d.name, "severity": d.severity.value, "message": d.message,
           "path": d.loc.path if d.loc else None, "line": d.loc.line if d.loc else None,
           "column": d.loc.col if d.loc else None, "end_line": end.line if end else None,
           "end_column": end.col if end else None, "pointer": d.pointer, "fix": None, "url": rule_url(d.code)}
    if isinstance(d.fix, Fix):
        out["fix"] = {"description": d.fix.description, "safe": d.fix.safe}
    return out


def _unreadable_dict(u: Unreadable) -> dict:
    err = u.error
    line, col = (err.line, err.col) if err.line > 0 else (None, None)
    return {"kind": "unreadable", "code": None, "name": UNREADABLE, "severity": Severity.ERROR.value,
            "message": u.message, "path": u.path, "line": line, "column": col if col and col > 0 else None,
            "end_line": None, "end_column": None, "pointer": None, "fix": None, "url": None}


def as_json(diags: Sequence[Diagnostic], unreadable: Iterable[Unreadable] | None = None) -> str:
    """The JSON report (docs/json-output.md): one object per finding, then one per unreadable input."""
    ends = _ends(diags)
    entries = [_diag_dict(d, ends.end(d) if ends is not None else None) for d in diags]
    entries += [_unreadable_dict(u) for u in _unreadable(diags, unreadable)]
    return json.dumps(entries, indent=2) + "\n"


_SARIF_LEVEL = {Severity.ERROR: "error", Severity.WARNING: "warning", Severity.INFO: "note"}


def artifact_location(path: str | os.PathLike[str], root: str | os.PathLike[str] | None = None) -> dict:
    """A SARIF ``artifactLocation`` for ``path``: an absolute path as a ``file://`` URI, a
    relative one as a percent-encoded relative reference from ``%SRCROOT%`` (``root``, by default
    the current folder), or as a ``file://`` URI when it climbs out of it (``../x.vrscene``)."""
    p = os.fspath(path)
    if os.path.isabs(p):
        return {"uri": Path(p).as_uri()}
    norm = os.path.normpath(p)
    if norm == os.pardir or norm.startswith(os.pardir + os.sep):
        return {"uri": Path(os.path.abspath(os.path.join(root or os.getcwd(), p))).as_uri()}
    return {"uri": quote_from_bytes(os.fsencode(norm.replace(os.sep, "/")), safe="/"), "uriBaseId": SRCROOT}


def _folder_uri(folder: str | os.PathLike[str]) -> str:
    uri = Path(os.path.abspath(folder)).as_uri()
    return uri if uri.endswith("/") else uri + "/"


def _region(line: int, col: int, end: SourceLoc | None = None) -> dict:
    region = {"startLine": max(line, 1), "startColumn": max(col, 1)}
    if end is not None:
        region.update(endLine=end.line, endColumn=end.col)
    return region


def sarif(diags: Sequence[Diagnostic], rules: Iterable[str] | None = None,
          unreadable: Iterable[Unreadable] | None = None, *, root: str | os.PathLike[str] | None = None) -> str:
    """SARIF 2.1.0 with every rule's documentation, for code-scanning UIs. Relative paths are
    relative to ``%SRCROOT%`` (``root``, by default the current folder, in ``originalUriBaseIds``);
    the inputs that could not be read are error notifications of the invocation, which then
    did not execute successfully. Columns count Unicode code points."""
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
            **({"helpUri": rule_url(r.code)} if DOCS_BASE_URL else {}),
            "properties": {"fix": r.fix or "none", "needsGeometry": r.needs_geometry, "docs": rule_url(r.code)},
        })
    ends = _ends(diags)
    relative = False

    def where(path: str) -> dict:
        nonlocal relative
        loc = artifact_location(path, root)
        relative = relative or "uriBaseId" in loc
        return loc

    results = []
    for d in diags:
        res = {"ruleId": d.code, "level": _SARIF_LEVEL[d.severity], "message": {"text": d.message}}
        if d.code in index:
            res["ruleIndex"] = index[d.code]
        if d.loc is not None:
            location: dict = {}
            if d.loc.path:
                end = ends.end(d) if ends is not None else None
                location["physicalLocation"] = {"artifactLocation": where(d.loc.path),
                                                "region": _region(d.loc.line, d.loc.col, end)}
            if d.pointer:
                location["logicalLocations"] = [{"fullyQualifiedName": d.pointer}]
            if location:
                res["locations"] = [location]
        results.append(res)
    notifications = []
    for u in _unreadable(diags, unreadable):
        physical: dict = {"artifactLocation": where(u.path)}
        if u.error.line > 0:
            physical["region"] = _region(u.error.line, u.error.col)
        notifications.append({"level": "error", "message": {"text": str(u)},
                              "locations": [{"physicalLocation": physical}]})
    invocation: dict = {"executionSuccessful": not notifications}
    if notifications:
        invocation["toolExecutionNotifications"] = notifications
    run: dict = {
        "tool": {"driver": {"name": "vrtool", "version": __version__,
                            "informationUri": "https://pypi.org/project/vrtools/", "rules": driver_rules}},
        "invocations": [invocation],
    }
    if relative:
        run["originalUriBaseIds"] = {SRCROOT: {"uri": _folder_uri(root or os.getcwd())}}
    run["columnKind"] = "unicodeCodePoints"
    run["results"] = results
    doc = {"$schema": "https://json.schemastore.org/sarif-2.1.0.json", "version": "2.1.0", "runs": [run]}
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


def _counts(diags: Sequence[Diagnostic]) -> list[tuple[str, str, int, int]]:
    """(code, name, findings, safely fixable ones) per rule, most findings first."""
    counts = Counter((d.code, d.name) for d in diags)
    fixable = Counter(d.code for d in diags if isinstance(d.fix, Fix) and d.fix.safe)
    return [(code, name, n, fixable[code])
            for (code, name), n in sorted(counts.items(), key=lambda kv: (-kv[1], kv[0]))]


def statistics(diags: Sequence[Diagnostic]) -> str:
    lines = [f"{n:>6}  {code}  {name}{'  [*] ' + str(fix) + ' fixable' if fix else ''}"
             for code, name, n, fix in _counts(diags)]
    return "\n".join(lines) + ("\n" if lines else "")


def statistics_json(diags: Sequence[Diagnostic], unreadable: Iterable[Unreadable] | None = None) -> str:
    """``--statistics --output-format json``: one object per rule (``code``, ``name``, ``count``,
    ``fixable``: how many of them ``--fix`` fixes), then one for the unreadable inputs, if any."""
    rows: list[dict] = [{"code": code, "name": name, "count": n, "fixable": fix} for code, name, n, fix in _counts(diags)]
    bad = _unreadable(diags, unreadable)
    if bad:
        rows.append({"code": None, "name": UNREADABLE, "count": len(bad), "fixable": 0})
    return json.dumps(rows, indent=2) + "\n"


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


def render(fmt: str, diags: Sequence[Diagnostic], rules: Iterable[str] | None = None,
           unreadable: Iterable[Unreadable] | None = None) -> str:
    """The report in format ``fmt``; the unreadable inputs are part of the JSON and SARIF ones
    (text and GitHub leave them to standard error)."""
    if fmt == "text":
        return text(diags)
    if fmt == "json":
        return as_json(diags, unreadable)
    if fmt == "sarif":
        return sarif(diags, rules, unreadable)
    if fmt == "github":
        return github(diags)
    raise ValueError(f"unknown output format '{fmt}': expected one of {', '.join(FORMATS)}")


def rules_markdown() -> str:
    """docs/rules.md: the catalogue generated from the registry (a test keeps it current)."""
    out = ["# vrtool lint rules", "",
           "Generated from the rule registry by `vrtool lint --list-rules --markdown`; do not edit by hand.",
           "Each rule has an anchor of its lower-case code (`docs/rules.md#vr301`): the `url` of a "
           "finding in the JSON report.",
           "", "| code | name | severity | fix | summary |", "|---|---|---|---|---|"]
    for code in sorted(RULES):
        r = RULES[code]
        geo = " (decodes geometry)" if r.needs_geometry else ""
        out.append(f"| [{r.code}](#{r.code.lower()}) | {r.name} | {r.severity.value} | {r.fix or '-'} | "
                   f"{r.summary}{geo} |")
    for code in sorted(RULES):
        r = RULES[code]
        out += ["", f'<a id="{r.code.lower()}"></a>', "", f"## {r.code} {r.name}", ""]
        body = r.doc.split("\n", 1)[1].strip() if "\n" in r.doc else r.doc
        out.append(body)
        meta = [f"Default severity: {r.severity.value}.", f"Fix: {r.fix or 'none'}."]
        if r.options:
            meta.append("Options: " + ", ".join(f"`{k}` (default `{v!r}`)" for k, v in r.options.items()) + ".")
        out += ["", " ".join(meta)]
    return "\n".join(out) + "\n"
