"""The rule modules; importing this package registers every rule (one module per rule)."""

from __future__ import annotations

import importlib
import pkgutil

for _info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
    if _info.name.startswith("vr"):
        importlib.import_module(f"{__name__}.{_info.name}")
