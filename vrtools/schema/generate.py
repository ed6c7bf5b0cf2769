"""Build vrtools' own plugin spec file from the V-Ray plugin facts.

    python -m vrtools.schema.generate ../shared/reference/vray-plugins.json

writes ``vrtools/schema/data/plugins.json`` (committed; installing vrtools never needs the facts).
The output is deterministic: same input, same bytes. Normalisations, each tested:

* float defaults and ranges: the shortest decimal that reads back to the same float32 (the facts
  sometimes carry float32 values widened to double, e.g. 0.15000000596046448 for 0.15);
* ENUM defaults and values given as strings become ints (string-valued enums stay strings);
* BOOL defaults become 0/1, as .vrscene files write them;
* a TEXTURE default with three components is a plain Color (V-Ray writes those slots as Color);
* empty-string PLUGIN defaults mean "no plugin" and become null.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

FORMAT = 1
OUTPUT = Path(__file__).parent / "data" / "plugins.json"
_FLOAT_KEYS = ("min", "max", "soft_min", "soft_max")


def float32_shortest(x: float) -> float:
    """The shortest decimal that reads back to the same float32 as ``x``."""
    f = np.float32(x)
    if not np.isfinite(f):
        return float(x)
    return float(np.format_float_positional(f, unique=True, trim="0")) if abs(f) < 1e16 and (f == 0 or abs(f) >= 1e-5) \
        else float(np.format_float_scientific(f, unique=True, trim="0"))


def _floats(value: Any) -> Any:
    if isinstance(value, bool):
        return value
    if isinstance(value, float):
        return float32_shortest(value)
    if isinstance(value, list):
        return [_floats(v) for v in value]
    return value


def _enum_value(v: str) -> int | str:
    try:
        return int(v)
    except ValueError:
        return v


def normalise_param(raw: dict[str, Any]) -> dict[str, Any]:
    """One parameter of the facts file in vrtools' own shape."""
    ptype = raw["type"]
    default = raw.get("default")
    out: dict[str, Any] = {"type": ptype}
    if ptype == "ENUM":
        values = [[_enum_value(v), label] for v, label in raw.get("enum", [])]
        out["enum"] = values
        default = _enum_value(default) if isinstance(default, str) else default
    elif ptype in ("BOOL", "BOOL_LIST") and isinstance(default, bool):
        default = int(default)
    elif ptype in ("PLUGIN", "MATERIAL", "UVWGEN") and default == "":
        default = None
    default = _floats(default)
    if ptype in ("FLOAT", "FLOAT_TEXTURE") and isinstance(default, int) and not isinstance(default, bool):
        default = float(default)
    out["default"] = default
    for key in _FLOAT_KEYS:
        if key in raw:
            v = raw[key]
            out[key] = float32_shortest(v) if isinstance(v, float) and ptype not in ("INT", "INT_TEXTURE") else v
    if "count" in raw:
        out["count"] = raw["count"]
    return out


def generate(facts: dict[str, Any]) -> dict[str, Any]:
    plugins: dict[str, Any] = {}
    for raw in sorted(facts["plugins"], key=lambda p: p["id"]):
        plugins[raw["id"]] = {
            "category": raw["category"],
            "current": bool(raw["current"]),
            "params": {p["name"]: normalise_param(p) for p in raw["params"]},
            "outputs": {o["name"]: o["type"] for o in raw.get("outputs", [])},
        }
    return {"format": FORMAT, "generated_by": "vrtools/schema/generate.py from the V-Ray plugin facts",
            "plugins": plugins}


def dumps(spec: dict[str, Any]) -> str:
    """JSON with one plugin per line, so a regenerated file diffs plugin by plugin."""
    lines = ["{", f'"format": {spec["format"]},', f'"generated_by": {json.dumps(spec["generated_by"])},',
             '"plugins": {']
    items = list(spec["plugins"].items())
    for i, (name, body) in enumerate(items):
        comma = "," if i < len(items) - 1 else ""
        lines.append(f"{json.dumps(name)}: {json.dumps(body, separators=(',', ':'))}{comma}")
    lines += ["}", "}", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("facts", type=Path, help="vray-plugins.json")
    ap.add_argument("-o", "--output", type=Path, default=OUTPUT)
    args = ap.parse_args(argv)
    text = dumps(generate(json.loads(args.facts.read_text())))
    args.output.write_text(text)
    print(f"wrote {args.output} ({len(text)} bytes)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
