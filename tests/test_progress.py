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
