"""Suppression comments inside scenes: ``// vrtool: noqa VR301`` on a line, and
``// vrtool: disable VR301`` ... ``// vrtool: enable VR301`` around a region (codes optional:
without codes, every rule). Prefixes such as ``VR3`` work as in ``--select``."""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from ..diagnostics import Diagnostic, SourceLoc
from ..parse.syntax import Document

_DIRECTIVE = re.compile(r"//[ \t]*vrtool:[ \t]*(noqa|disable|enable)\b([^\n]*)")
_CODE = re.compile(r"VR\d{1,3}")


@dataclass
class Suppression:
    kind: str                    # "noqa" or "disable"
    codes: tuple[str, ...]       # empty: all codes
    loc: SourceLoc
    first_line: int
    last_line: int               # inclusive; a region left open runs to the end of the file
    used: set[str] = field(default_factory=set)

    def covers(self, code: str) -> bool:
        return not self.codes or any(code.startswith(c) for c in self.codes)


def parse_suppressions(doc: Document) -> list[Suppression]:
    """Every noqa line and disable/enable region of one document."""
    found: list[Suppression] = []
    if not doc.has_directives:  # the parser saw no comment holding "vrtool:"
        return found
    open_regions: list[Suppression] = []
    last_line = doc.text.count("\n") + 1
    for m in _DIRECTIVE.finditer(doc.text):
        loc = doc.loc(m.start())
        codes = tuple(_CODE.findall(m.group(2)))
        kind = m.group(1)
        if kind == "noqa":
            found.append(Suppression("noqa", codes, loc, loc.line, loc.line))
        elif kind == "disable":
            region = Suppression("disable", codes, loc, loc.line, last_line)
            open_regions.append(region)
            found.append(region)
        else:
            for region in reversed(open_regions):
                if not codes or set(codes) & set(region.codes) or not region.codes:
                    region.last_line = loc.line
                    open_regions.remove(region)
                    break
    return found


def apply_suppressions(diags: list[Diagnostic], suppressions: dict[str, list[Suppression]]) -> list[Diagnostic]:
    """Drop suppressed diagnostics, marking the suppressions that were used."""
    kept = []
    for d in diags:
        hit = None
        if d.loc is not None:
            for s in suppressions.get(d.loc.path or "", []):
                if s.first_line <= d.loc.line <= s.last_line and s.covers(d.code):
                    hit = s
                    break
        if hit is None:
            kept.append(d)
        else:
            hit.used.add(d.code)
    return kept
