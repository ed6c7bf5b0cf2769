"""Progress of one big conversion: the overall fraction (bytes read, triangulation, voxels written,
preview) rises and ends at exactly one 1.0; the terminal bar draws it; the CLI shows it only on
a terminal, for big inputs, and never with --quiet."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from vrtools import cli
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


def test_bar_draws_on_one_line_and_ends_it() -> None:
    stream = Tty()
    bar = P.ProgressBar("m.obj", stream, width=10, interval=0.0)
    bar("read", 0.25)
    bar("voxels", 0.5)
    bar("done", 1.0)
    text = stream.getvalue()
    assert text.count("\r") == 3 and text.endswith("] 100%\n") and text.count("\n") == 1
    assert "m.obj  read        [##........]  25%" in text and "[#####.....]  50%" in text


def test_an_unfinished_bar_is_ended_by_close() -> None:
    stream = Tty()
    bar = P.ProgressBar("m", stream, interval=0.0)
    bar.close()
    assert stream.getvalue() == ""                  # nothing drawn: nothing to end
    bar("read", 0.3)
    bar.close()
    bar.close()
    assert stream.getvalue().endswith("30%\n") and stream.getvalue().count("\n") == 1


def test_bar_redraws_at_most_every_interval_but_always_the_end() -> None:
    stream = Tty()
    bar = P.ProgressBar("m", stream, interval=3600.0)
    for k in range(100):
        bar("read", k / 100)
    bar("done", 1.0)
    assert stream.getvalue().count("\r") == 2        # the first drawing and the final one


def test_bar_draws_at_once_on_a_freshly_booted_machine(monkeypatch: pytest.MonkeyPatch) -> None:
    """The monotonic clock starts near 0 at boot: the first call draws, whatever the clock says."""
    monkeypatch.setattr(P.time, "monotonic", lambda: 0.01)
    stream = Tty()
    bar = P.ProgressBar("m", stream, interval=0.1)
    bar("read", 0.2)
    assert stream.getvalue().count("\r") == 1 and "20%" in stream.getvalue()
    bar("read", 0.3)                                  # same instant: inside the interval, not redrawn
    assert stream.getvalue().count("\r") == 1


def test_cli_reporters(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    src = grid_obj(tmp_path / "g.obj", 5)
    assert cli._convert_reporters([str(src)], quiet=False, stream=io.StringIO()) == (None, None)  # not a tty
    assert cli._convert_reporters([str(src)], quiet=True, stream=Tty()) == (None, None)
    tell, bar = cli._convert_reporters([str(src)], quiet=False, stream=Tty())
    assert callable(tell) and bar is None                  # small input: stage lines
    monkeypatch.setattr(cli, "BIG_INPUT_BYTES", 1)
    tell, bar = cli._convert_reporters([str(src)], quiet=False, stream=Tty())
    assert tell is None and isinstance(bar, P.ProgressBar)


def test_cli_without_a_terminal_prints_no_bar(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    src = grid_obj(tmp_path / "g.obj", 5)
    monkeypatch.setattr(cli, "BIG_INPUT_BYTES", 1)
    r = CliRunner().invoke(cli.main, ["convert", str(src), str(tmp_path / "g.vrmesh")])
    assert r.exit_code == 0 and "%" not in r.stderr and "\r" not in r.stderr
    r = CliRunner().invoke(cli.main, ["convert", "-q", str(src), str(tmp_path / "h.vrmesh")])
    assert r.exit_code == 0 and r.stdout == "" and r.stderr == ""
