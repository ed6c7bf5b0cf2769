"""One decode budget per load: zip bombs are refused before inflating, with the payload's position,
whatever their number; ordinary scenes stay far inside the default."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

import vrtools
from vrtools.cli import main
from vrtools.parse import codecs, decode

from ..conftest import VALID


def bomb(raw_bytes: int) -> str:
    """A ZIPC ListIntHex payload of ``raw_bytes`` zero bytes (about 1000:1)."""
    return codecs.encode_zipc(bytes(raw_bytes), level=9)


def scene_with(payloads: list[str]) -> str:
    return "".join(f'GeomStaticMesh m{i} {{\n  faces=ListIntHex("{p}");\n}}\n' for i, p in enumerate(payloads))


def test_the_budget_is_shared_by_every_payload_of_a_load() -> None:
    text = scene_with([bomb(4 << 20)] * 3)                     # 12 MiB in all, from a few KB of text
    scene = vrtools.loads(text, max_decoded_bytes=10 << 20)
    scene["m0"]["faces"], scene["m1"]["faces"]                 # 8 MiB: within the budget
    with pytest.raises(vrtools.VrsceneError) as err:
        scene["m2"]["faces"]
    assert (err.value.line, err.value.col) == (8, 9) and "decode budget" in err.value.message
    assert scene.decode_budget.spent == 8 << 20                # the third was refused before inflating


def test_the_default_budget_follows_the_file_size_and_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(decode.BUDGET_ENV, raising=False)
    assert decode.default_budget(10) == decode.MIN_BUDGET
    assert decode.default_budget(100 << 20) == min(6400 << 20, decode.physical_memory() // 2)
    monkeypatch.setenv(decode.BUDGET_ENV, "1000")
    assert decode.default_budget(100 << 20) == 1000
    monkeypatch.setenv(decode.BUDGET_ENV, "lots")
    with pytest.raises(ValueError, match="VRTOOL_MAX_DECODED_BYTES"):
        decode.default_budget(1)


def test_a_bomb_is_exit_2_with_its_position(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(decode.BUDGET_ENV, str(1 << 20))
    path = tmp_path / "bomb.vrscene"
    path.write_text(scene_with([bomb(2 << 20)]))
    r = CliRunner().invoke(main, ["verify", str(path)])
    assert r.exit_code == 2 and f"{path}:2:9:" in r.output and "decode budget" in r.output


def test_ordinary_scenes_decode_within_the_default() -> None:
    scene = vrtools.load(VALID / "payloads.vrscene")
    assert scene.decode_all() > 0 and scene.decode_budget.spent <= scene.decode_budget.limit


# ---- decode_each: many values at once, payloads inflating on several threads ----------------

UNIT = 1 << 18


def _mixed_scene() -> str:
    import numpy as np    # random bytes: payloads whose text is long enough to inflate on threads
    good = [codecs.encode_zipc(np.random.default_rng(i).bytes(UNIT * (i + 1))) for i in range(6)]
    bad = good[2][:-8]                                          # a truncated stream
    return scene_with(good[:3] + [bad] + good[3:]) + "BRDFDiffuse b {\n  color=Color(0.5, 0.5, 0.5);\n}\n"


def _outcome(threads: int, budget: int | None = None) -> tuple[list, list, int]:
    scene = vrtools.loads(_mixed_scene(), max_decoded_bytes=budget)
    entries = [e for p in scene.plugins for e in p.entries()]
    errors = scene.decode_each(entries, threads=threads)
    values = [e.param.decoded.tolist() if e.param.is_decoded and hasattr(e.param.decoded, "tolist")
              else e.param.is_decoded for e in entries]
    return [(err.line, err.col, err.message) if err else None for err in errors], values, scene.decode_budget.spent


@pytest.mark.parametrize("threads", [2, 4])
def test_decoding_on_threads_gives_the_values_errors_and_budget_of_one_by_one(threads: int) -> None:
    serial = _outcome(1)
    assert _outcome(threads) == serial
    errors, values, spent = serial
    assert [e is not None for e in errors] == [False, False, False, True, False, False, False, False]
    assert "payload" in errors[3][2] and spent == sum(UNIT * (i + 1) for i in range(6))


def test_a_budget_that_runs_out_part_way_decodes_in_order() -> None:
    """Which payload is refused does not depend on which thread got there first."""
    limit = UNIT * 6                                            # the first three fit, the fifth does not
    serial = _outcome(1, limit)
    assert _outcome(4, limit) == serial
    errors = serial[0]
    assert errors[4] is not None and "decode budget" in errors[4][2] and errors[:3] == [None, None, None]


def test_decode_all_raises_the_first_error_in_file_order() -> None:
    scene = vrtools.loads(_mixed_scene())
    with pytest.raises(vrtools.VrsceneError) as err:
        scene.decode_all()
    assert err.value.line == 11         # m3's faces


def test_threads_are_used_only_when_every_payload_fits(monkeypatch: pytest.MonkeyPatch) -> None:
    import concurrent.futures
    import vrtools.parse.scene as scene_module
    pools: list[int] = []

    class Recorded(concurrent.futures.ThreadPoolExecutor):
        def __init__(self, max_workers: int) -> None:
            pools.append(max_workers)
            super().__init__(max_workers=max_workers)

    monkeypatch.setattr(scene_module, "ThreadPoolExecutor", Recorded)
    _outcome(4)
    _outcome(4, UNIT * 6)
    _outcome(1)
    assert pools == [4]
