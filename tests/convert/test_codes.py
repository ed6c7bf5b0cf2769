"""Convert's notes are Diagnostics: codes defined once (vrtools.convert.codes), one collector passed
down, each note at its input file (and line where known); the CLI prints their messages as before."""

from __future__ import annotations

import logging
import re
from pathlib import Path

import pytest
from click.testing import CliRunner

from vrtools.cli import main
from vrtools.convert import codes as C
from vrtools.convert.codes import Notes, file_loc
from vrtools.convert.pipeline import ConvertOptions, convert
from vrtools.convert.vrscene_io import read_vrscene
from vrtools.diagnostics import Diagnostic, Severity, SourceLoc

from .test_convert_options import whole_scene


def test_the_catalogue() -> None:
    codes = [c.code for c in C.CODES]
    assert len(set(codes)) == len(codes) and all(re.fullmatch(r"VRC\d\d", c) for c in codes)
    assert codes == sorted(codes)
    names = [c.name for c in C.CODES]
    assert len(set(names)) == len(names) and all(re.fullmatch(r"[a-z]+(-[a-z]+)*", n) for n in names)
    documented = re.findall(r"``(VRC\d\d) ([a-z-]+)``", C.__doc__ or "")
    assert documented == [(c.code, c.name) for c in C.CODES]        # the module docstring lists them all
    assert all(isinstance(c.severity, Severity) for c in C.CODES)


def test_notes_go_into_the_callers_collector_with_their_file_and_line(caplog: pytest.LogCaptureFixture) -> None:
    run = Notes()
    log = logging.getLogger("vrtools.test")
    reader = Notes(run, path="in.obj", log=log)
    with caplog.at_level(logging.INFO, logger="vrtools.test"):
        reader.add(C.SKIPPED_DATA, "skipped unknown statements x (first on line 9)", 9)
        reader.add(C.FILLED_IN, "3 of 4 vertices have no colour: given white")
    run.add(C.PROCESSED, "weld: merged 2 vertices")
    assert reader.diagnostics == [
        Diagnostic("VRC02", "skipped-data", Severity.WARNING, "skipped unknown statements x (first on line 9)",
                   SourceLoc("in.obj", 9, 1)),
        Diagnostic("VRC04", "filled-in", Severity.WARNING, "3 of 4 vertices have no colour: given white",
                   SourceLoc("in.obj", 0, 0))]                                   # the file as a whole
    assert run.diagnostics == reader.diagnostics + [
        Diagnostic("VRC10", "processed", Severity.INFO, "weld: merged 2 vertices")]  # processing: no loc
    assert run.messages[-1] == "weld: merged 2 vertices" and len(run) == 3 and list(run) == run.diagnostics
    assert [r.getMessage() for r in caplog.records] == [
        "in.obj: skipped unknown statements x (first on line 9)", "in.obj: 3 of 4 vertices have no colour: given white"]


def test_once_notes_a_message_once_and_an_explicit_loc_wins() -> None:
    run = Notes()
    reader = Notes(run, path="a.abc", once=True)
    for _ in range(3):                                  # every frame says it again
        reader.add(C.ASSUMED, "/m: no frame rate in the file for .velocities: 24 fps assumed (set --fps)")
    reader.add(C.MATERIAL_LIBRARY, "material library ignored: x", loc=SourceLoc("x.mtl", 2, 1))
    assert run.messages == ["/m: no frame rate in the file for .velocities: 24 fps assumed (set --fps)",
                            "material library ignored: x"]
    assert run.diagnostics[1].loc == SourceLoc("x.mtl", 2, 1)
    assert file_loc(None) is None and file_loc("f", 3) == SourceLoc("f", 3, 1)


def test_vrscene_notes_point_at_the_nodes_they_name(tmp_path: Path) -> None:
    src = whole_scene(tmp_path / "s.vrscene")
    notes = Notes()
    read_vrscene(str(src), whole_scene=True, notes=notes)
    lines = src.read_text().split("\n")
    got = [(d.code, d.name, lines[d.loc.line - 1]) for d in notes]
    assert got == [("VRC01", "skipped-geometry", "Node p {"), ("VRC08", "hidden-skipped", "Node hidden {")]
    assert all(d.loc.path == str(src) for d in notes)


def test_the_result_holds_the_notes_and_the_cli_prints_their_messages(tmp_path: Path) -> None:
    src = tmp_path / "q.obj"
    src.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n")
    result = convert([str(src)], str(tmp_path / "q.vrmesh"), ConvertOptions(up="z", source_up="y"))
    no_uvs = "the mesh has no UVs: add --unwrap for a map channel made by xatlas"
    assert [(d.code, d.message) for d in result.notes] == [("VRC10", "up axis: rotated to +Z"), ("VRC12", no_uvs)]
    r = CliRunner().invoke(main, ["convert", "--source-up", "y", "--up", "z", str(src), str(tmp_path / "r.vrmesh")])
    assert r.exit_code == 0, r.output
    assert r.stdout.splitlines()[1:] == ["  note: up axis: rotated to +Z", f"  note: {no_uvs}"]
