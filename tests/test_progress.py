"""vrtools.progress: drawn only on a terminal; redraw throttled; the end always drawn."""

from __future__ import annotations

import io

import pytest

from vrtools import progress as P


class Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_no_bar_off_a_terminal_or_when_quiet() -> None:
    assert P.terminal_bar("x", io.StringIO()) is None
    assert P.terminal_bar("x", Tty(), quiet=True) is None
    assert isinstance(P.terminal_bar("x", Tty()), P.ProgressBar)


def test_bar_draws_fraction_and_detail_and_ends_the_line(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(P.time, "monotonic", lambda: 0.01)   # a freshly booted machine
    stream = Tty()
    bar = P.terminal_bar("render", stream)
    assert bar is not None
    bar("sampling", 0.25, "4 spp")
    assert stream.getvalue() == "\rrender  sampling    [########......................]  25%  4 spp"
    bar("sampling", 0.5)                                        # inside the interval: not redrawn
    bar("done", 1.0)
    assert stream.getvalue().count("\r") == 2 and stream.getvalue().endswith("100%\n")


def test_clear_wipes_the_line_and_the_next_report_draws_it_again(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(P.time, "monotonic", lambda: 5.0)      # no time passes: only clear() allows a redraw
    stream = Tty()
    bar = P.ProgressBar("convert 3 files", stream)
    bar.clear()                                                 # nothing drawn yet: nothing to wipe
    assert stream.getvalue() == ""
    bar("1/3", 1 / 3)
    bar.clear()
    assert stream.getvalue().endswith("\r\x1b[K")
    stream.write("mesh0.vrmesh: 20 triangles\n")               # what the batch prints in its place
    bar("1/3", 1 / 3)                                           # drawn again at once, below the line
    assert stream.getvalue().endswith("[##########....................]  33%")
    bar.close()
    assert stream.getvalue().endswith("33%\n")
