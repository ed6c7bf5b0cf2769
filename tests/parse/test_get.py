"""``Plugin.get`` is a dict's get: the stored (decoded, merged) value or the caller's default.
Parse knows no schema and nothing installs one into it."""

from __future__ import annotations

import subprocess
import sys

import vrtools
from vrtools.parse import scene as scene_module

TEXT = "RenderView v {\n  fov=0.5;\n}\nRenderView v {\n  orthographic=1;\n}\n"


def test_get_returns_the_stored_value_or_the_default() -> None:
    view = vrtools.loads(TEXT)["v"]
    assert view.get("fov") == 0.5 and view.get("orthographic") == 1     # merged over both blocks
    assert view.get("clipping") is None                                  # unset (the schema has a default)
    assert view.get("clipping", 7) == 7
    marker = object()
    assert view.get("clipping", marker) is marker
    assert view.get("fov", marker) == 0.5


def test_no_default_provider_in_parse() -> None:
    assert not hasattr(scene_module, "set_default_provider")
    assert not hasattr(scene_module, "_default_provider")


def test_reading_a_scene_imports_no_schema() -> None:
    code = ("import sys, vrtools.parse as p\n"
            "v = p.loads('RenderView v {\\n  fov=0.5;\\n}\\n')['v']\n"
            "assert v.get('clipping') is None\n"
            "assert not any(m.startswith('vrtools.schema') for m in sys.modules), sorted(sys.modules)\n")
    subprocess.run([sys.executable, "-c", code], check=True)
