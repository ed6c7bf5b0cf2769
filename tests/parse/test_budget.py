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
