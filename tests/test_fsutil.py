"""_fsutil.not_a_regular_file: folders, FIFOs and devices are named before anything reads them."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from vrtools._fsutil import not_a_regular_file


def test_regular_files_and_missing_ones_pass(tmp_path: Path) -> None:
    (tmp_path / "a.obj").write_text("v 0 0 0\n")
    assert not_a_regular_file(tmp_path / "a.obj") is None
    assert not_a_regular_file(tmp_path / "missing.obj") is None


def test_folders_fifos_and_devices_are_named(tmp_path: Path) -> None:
    assert not_a_regular_file(tmp_path) == "is a folder, not a file"
    if hasattr(os, "mkfifo"):
        os.mkfifo(tmp_path / "pipe.obj")
        assert not_a_regular_file(tmp_path / "pipe.obj") == "is a FIFO, not a regular file"
    if os.path.exists("/dev/zero"):
        assert not_a_regular_file("/dev/zero") == "is a device, not a regular file"


@pytest.mark.skipif(not hasattr(os, "symlink"), reason="symlinks")
def test_a_link_is_judged_by_its_target(tmp_path: Path) -> None:
    if os.path.exists("/dev/zero"):
        os.symlink("/dev/zero", tmp_path / "x.vrscene")
        assert not_a_regular_file(tmp_path / "x.vrscene") == "is a device, not a regular file"
