"""Plain values for the farm-gate rules: a number or string as written, the first key of an
animated value (settings are rarely animated; a rule about them reads the value in force at the
start), None for references and for what the rule cannot read as that kind."""

from __future__ import annotations

from typing import Any

from ...parse.values import first_key


def number(value: Any) -> float | None:
    """A plain number (bools count as 0/1), else None."""
    v = first_key(value)
    if isinstance(v, bool):
        return float(v)
    return float(v) if isinstance(v, (int, float)) else None


def text(value: Any) -> str | None:
    """A plain string, else None."""
    v = first_key(value)
    return str(v) if isinstance(v, str) else None
