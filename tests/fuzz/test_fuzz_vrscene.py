"""Fuzz the .vrscene reader through every command that reads a scene (info, verify, lint, fmt),
seeded with the shipped fixtures: each run ends in a result or exit 2, never an internal error."""

from __future__ import annotations

import tempfile
from pathlib import Path

from hypothesis import given

from ..conftest import INVALID, VALID
from .harness import FUZZ, assert_clean_exit, mutated, run_cli, write

SEEDS = [p.read_bytes() for p in sorted(VALID.glob("*.vrscene")) + sorted(INVALID.glob("*.vrscene"))]


@FUZZ
@given(mutated(SEEDS))
def test_scene_commands_never_fail_internally(data: bytes) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = str(write(Path(tmp), "s.vrscene", data))
        for args in (["info", "--json", path], ["verify", path], ["fmt", path],
                     ["lint", "--select", "ALL", "--exit-zero", "--output-format", "json", path],
                     ["lint", "--select", "ALL", "--fix", "--unsafe-fixes", "--exit-zero", "-q", path]):
            assert_clean_exit(run_cli(*args), " ".join(args[:2]))
