"""Run ``vrtool`` in-process, as every CLI test does: (exit code, stdout, stderr)."""

from __future__ import annotations

import os
from pathlib import Path

from click.testing import CliRunner

from vrtools.cli import main


def run_vrtool(*args: object, cwd: Path | str | None = None) -> tuple[int, str, str]:
    """``vrtool ARGS...`` (each argument as text), from ``cwd`` when given."""
    old = os.getcwd()
    if cwd is not None:
        os.chdir(cwd)
    try:
        r = CliRunner().invoke(main, [str(a) for a in args])
    finally:
        os.chdir(old)
    return r.exit_code, r.stdout, r.stderr
