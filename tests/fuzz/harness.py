"""The fuzzing harness: mutate seed files and check that every run of a command ends in a result or
in vrtools' own error (exit 2 with a message), never an internal error or a traceback.

The suite runs a short, derandomized pass of each fuzzer; ``make fuzz`` runs the long one
(``VRTOOL_FUZZ_EXAMPLES``, under a 4 GB address-space cap). A crash the long run finds becomes a
seed or a regression test here.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Sequence

from click.testing import CliRunner, Result
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

from vrtools.cli import main

#: Examples per fuzzer: small in the suite, large under ``make fuzz``.
EXAMPLES = int(os.environ.get("VRTOOL_FUZZ_EXAMPLES", "25"))
LONG = EXAMPLES > 200

FUZZ = settings(max_examples=EXAMPLES, derandomize=not LONG, database=None, deadline=None, print_blob=LONG,
                suppress_health_check=list(HealthCheck))


@st.composite
def mutated(draw: st.DrawFn, seeds: Sequence[bytes]) -> bytes:
    """A seed with a few byte-level mutations: flips, deletions, insertions, duplicated or
    truncated spans, and splices of another seed."""
    data = bytearray(draw(st.sampled_from(list(seeds))))
    for _ in range(draw(st.integers(1, 4))):
        if not data:
            data += draw(st.binary(min_size=1, max_size=8))
            continue
        at = draw(st.integers(0, len(data) - 1))
        kind = draw(st.sampled_from(["flip", "delete", "insert", "repeat", "truncate", "splice", "digit"]))
        if kind == "flip":
            data[at] ^= 1 << draw(st.integers(0, 7))
        elif kind == "delete":
            del data[at:at + draw(st.integers(1, 16))]
        elif kind == "insert":
            data[at:at] = draw(st.sampled_from([b"(", b")", b";", b"{", b"}", b"\"", b"-", b"e999", b"nan",
                                                b"1e308", b"\x00", b"\xff", b"99999999999", b","]))
        elif kind == "repeat":
            n = draw(st.integers(1, 64))
            data[at:at] = bytes(data[at:at + n]) * draw(st.integers(1, 8))
        elif kind == "truncate":
            del data[at:]
        elif kind == "splice":
            other = draw(st.sampled_from(list(seeds)))
            cut = draw(st.integers(0, len(other)))
            data[at:] = other[cut:]
        else:
            digit = draw(st.sampled_from([b"0", b"9", b"-1", b"4294967295", b"2147483648"]))
            data[at:at + 1] = digit
    return bytes(data)


def run_cli(*args: str) -> Result:
    return CliRunner().invoke(main, list(args), catch_exceptions=True)


def assert_clean_exit(result: Result, what: str, allowed: frozenset[int] = frozenset({0, 1, 2})) -> None:
    """The command finished with one of vrtool's exit codes, said nothing of an internal error,
    and raised nothing (CliRunner catches what escapes)."""
    text = result.output
    assert result.exception is None or isinstance(result.exception, SystemExit), (what, repr(result.exception))
    assert result.exit_code in allowed, (what, result.exit_code, text[-2000:])
    assert "internal error" not in text and "Traceback" not in text, (what, text[-2000:])


def write(tmp: Path, name: str, data: bytes) -> Path:
    path = tmp / name
    path.write_bytes(data)
    return path
