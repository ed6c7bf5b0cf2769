"""Progress of one big conversion: the overall fraction (bytes read, triangulation, voxels written,
preview) rises and ends at exactly one 1.0; the CLI shows it with vrtools.progress's bar only on
a terminal, for big inputs, and never with --quiet (the bar itself: tests/test_progress.py)."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from vrtools import cli
from vrtools import progress as bars
from vrtools.convert import progress as P
from vrtools.convert.pipeline import ConvertOptions, convert
from vrtools.convert.readers import obj
from vrtools.vray.vrmesh import read_vrmesh


def grid_obj(path: Path, side: int = 30) -> Path:
    """A (side x side) vertex grid of quads with UVs: 2 (side - 1)^2 triangles."""
    rows = [f"v {x} {y} 0\nvt {x / side} {y / side}" for y in range(side) for x in range(side)]
    for y in range(side - 1):
        for x in range(side - 1):
            a = y * side + x + 1
            rows.append(f"f {a}/{a} {a + 1}/{a + 1} {a + side + 1}/{a + side + 1} {a + side}/{a + side}")
    path.write_text("\n".join(rows) + "\n")
    return path


def test_fractions_rise_through_every_stage_and_end_at_one(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    src = grid_obj(tmp_path / "grid.obj")
    monkeypatch.setattr(obj, "CHUNK_BYTES", 2000)           # the read in ~15 pieces
    seen: list[tuple[str, float]] = []
    out = tmp_path / "grid.vrmesh"
    result = convert([str(src)], str(out), ConvertOptions(faces_per_voxel=100),
                     on_progress=lambda stage, f: seen.append((stage, f)))
    fractions = [f for _, f in seen]
    assert all(b >= a for a, b in zip(fractions, fractions[1:])), fractions
    assert fractions[-1] == 1.0 and fractions.count(1.0) == 1 and seen[-1][0] == "done"
    stages = [s for s, _ in seen]
    # each stage once, in this order
    assert [s for i, s in enumerate(stages) if i == 0 or s != stages[i - 1]] == [
        "read", "triangulate", "voxels", "preview", "done"]
    reads = [f for s, f in seen if s == "read"]
    assert len(reads) >= 10 and reads[-1] == pytest.approx(P.READ_SHARE)   # one per piece, by bytes
    voxels = [f for s, f in seen if s == "voxels"]
    assert result.voxels is not None and len(voxels) == result.voxels == len(read_vrmesh(str(out)).frames[0]
                                                                             .geometry_voxels)
    start = P.READ_SHARE + P.TRIANGULATE_SHARE
    assert voxels[-1] == pytest.approx(start + P.VOXEL_SHARE)
    # n of N voxels: evenly spaced steps
    assert np.allclose(np.diff(voxels), P.VOXEL_SHARE / len(voxels))


def test_two_inputs_share_the_reading_part(tmp_path: Path) -> None:
    a, b = grid_obj(tmp_path / "a.obj", 6), grid_obj(tmp_path / "b.obj", 6)
    seen: list[tuple[str, float]] = []
    convert([str(a), str(b)], str(tmp_path / "ab.vrmesh"), on_progress=lambda s, f: seen.append((s, f)))
    tri = [f for s, f in seen if s == "triangulate"]
    per = P.READ_SHARE + P.TRIANGULATE_SHARE
    assert tri == pytest.approx([per / 2, per])
    fractions = [f for _, f in seen]
    assert fractions == sorted(fractions) and fractions[-1] == 1.0


def test_stage_progress_never_goes_back_and_stops_after_finish() -> None:
    seen: list[float] = []
    sp = P.StageProgress(lambda s, f: seen.append(f))
    sp.read(0, 50, 100)
    sp.read(0, 10, 100)                 # a smaller report does not move the bar back (nor is passed on)
    sp.write("voxels", 3, 3)
    sp.write("voxels", 3, 3)            # the same fraction again in the same stage: not repeated
    sp.finish()
    sp.write("preview", 1, 1)           # after the end: nothing
    assert seen == [pytest.approx(P.READ_SHARE / 2),
                    pytest.approx(P.READ_SHARE + P.TRIANGULATE_SHARE + P.VOXEL_SHARE), 1.0]


class Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_cli_reporters(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    src = grid_obj(tmp_path / "g.obj", 5)
    assert cli._convert_reporters([str(src)], quiet=False, stream=io.StringIO()) == (None, None)  # not a tty
    assert cli._convert_reporters([str(src)], quiet=True, stream=Tty()) == (None, None)
    tell, bar = cli._convert_reporters([str(src)], quiet=False, stream=Tty())
    assert callable(tell) and bar is None                  # small input: stage lines
    monkeypatch.setattr(cli, "BIG_INPUT_BYTES", 1)
    tell, bar = cli._convert_reporters([str(src)], quiet=False, stream=Tty())
    assert tell is None and isinstance(bar, bars.ProgressBar)
    assert not hasattr(P, "ProgressBar")                    # one progress bar in vrtools: vrtools.progress


def test_cli_bar_draws_the_conversion_and_ends_its_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    src = grid_obj(tmp_path / "g.obj", 5)
    monkeypatch.setattr(cli, "BIG_INPUT_BYTES", 1)
    monkeypatch.setattr(bars.time, "monotonic", lambda: 0.01)   # one instant: only the first and last drawn
    stream = Tty()
    monkeypatch.setattr(cli.sys, "stderr", stream)
    [result] = cli._convert_one(([str(src)], str(tmp_path / "g.vrmesh"), ConvertOptions(), False))
    text = stream.getvalue()
    assert text.startswith("\rg.obj  read        [") and text.endswith("] 100%\n") and text.count("\n") == 1
    assert result.triangles == 32


def test_cli_bar_line_is_ended_when_the_conversion_fails(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    src = tmp_path / "bad.obj"
    src.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")             # vertex 9 does not exist
    monkeypatch.setattr(cli, "BIG_INPUT_BYTES", 1)
    stream = Tty()
    monkeypatch.setattr(cli.sys, "stderr", stream)
    with pytest.raises(Exception, match="vertex 9"):
        cli._convert_one(([str(src)], str(tmp_path / "bad.vrmesh"), ConvertOptions(), False))
    text = stream.getvalue()
    assert "%" in text and text.endswith("\n") and not (tmp_path / "bad.vrmesh").exists()


def test_cli_without_a_terminal_prints_no_bar(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    src = grid_obj(tmp_path / "g.obj", 5)
    monkeypatch.setattr(cli, "BIG_INPUT_BYTES", 1)
    r = CliRunner().invoke(cli.main, ["convert", str(src), str(tmp_path / "g.vrmesh")])
    assert r.exit_code == 0 and "%" not in r.stderr and "\r" not in r.stderr
    r = CliRunner().invoke(cli.main, ["convert", "-q", str(src), str(tmp_path / "h.vrmesh")])
    assert r.exit_code == 0 and r.stdout == "" and r.stderr == ""
