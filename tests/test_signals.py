"""SIGTERM/SIGHUP unwind like Ctrl-C: an atomic write in progress leaves no temporary file and no
output, and vrtool exits 128 + the signal number with a message."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from vrtools._fsutil import atomic_file
from vrtools.signals import Terminated, raise_on_termination

pytestmark = pytest.mark.skipif(not hasattr(signal, "SIGTERM") or os.name != "posix", reason="POSIX signals")


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP])
def test_a_signal_during_an_atomic_write_leaves_nothing_behind(tmp_path: Path, signum: int) -> None:
    old = {s: signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGHUP)}
    try:
        raise_on_termination()
        target = tmp_path / "out.vrmesh"
        with pytest.raises(Terminated) as stop:
            with atomic_file(target) as fh:
                fh.write(b"x" * 1000)
                os.kill(os.getpid(), signum)       # delivered here, in the middle of the write
        assert stop.value.exit_code == 128 + signum
        assert list(tmp_path.iterdir()) == []
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)


def test_the_program_exits_with_the_signal_convention(tmp_path: Path) -> None:
    # a child that installs vrtool's handlers, then is terminated while a command runs
    code = ("import os, signal, sys\n"
            "from vrtools import cli\n"
            "cli.raise_on_termination()\n"
            "@cli.main.command('wait')\n"
            "@cli.handle_errors\n"
            "def wait():\n"
            "    os.kill(os.getpid(), signal.SIGTERM)\n"
            "sys.argv = ['vrtool', 'wait']\n"
            "cli.main()\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 128 + signal.SIGTERM and "stopped by SIGTERM" in r.stderr
