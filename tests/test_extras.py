"""A missing optional extra is a clear message naming it, for every command that needs one."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from vrtools.cli import main

from .conftest import REPO


def test_render_without_embreex_names_the_render_extra(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "embreex", None)          # import embreex -> ModuleNotFoundError
    for name in [m for m in sys.modules if m.startswith("embreex.")]:
        monkeypatch.setitem(sys.modules, name, None)
    r = CliRunner().invoke(main, ["render", str(REPO / "fixtures/render/cornell.vrscene"), "-o",
                                  str(tmp_path / "x.exr"), "--spp", "1", "--width", "8"])
    assert r.exit_code == 2, r.output
    assert "pip install 'vrtools[render]'" in r.output and "internal error" not in r.output


def test_convert_without_trimesh_names_the_convert_extra(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from vrtools.cli import missing_extra_message
    err = ModuleNotFoundError("No module named 'trimesh'", name="trimesh")
    assert missing_extra_message(err) == ("vrtool: this needs the optional 'convert' dependencies (module 'trimesh' "
                                          "is not installed): pip install 'vrtools[convert]'")
    assert missing_extra_message(ModuleNotFoundError("x", name="nonsense")) is None
