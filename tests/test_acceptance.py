"""Every real scene of ../shared/corpus/vrscene through every command: info, lint (JSON), assets
list and, where the scene has a camera and geometry, a small render. Nothing may crash, no render
may hold NaN, and the renderer's warnings about what it approximates are counted and printed."""

from __future__ import annotations

import collections
import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import vrtools
from vrtools.cli import main

from .conftest import CORPUS, corpus_files, needs_corpus

FILES = corpus_files("vrscene", "*.vrscene")
pytestmark = needs_corpus


def invoke(*args: str):
    return CliRunner().invoke(main, list(args))


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(CORPUS)))
def test_info_lint_assets(path: Path) -> None:
    r = invoke("info", "--json", str(path))
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["plugin_count"] > 0
    r = invoke("lint", "--output-format", "json", str(path))
    assert r.exit_code in (0, 1) and "Traceback" not in r.output
    assert isinstance(json.loads(r.stdout), list)
    r = invoke("assets", "list", "--json", str(path))
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)[0]["scene"] == str(path)


def _renderable(path: Path) -> bool:
    scene = vrtools.load(path, include_root=CORPUS / "vrscene")
    return bool(scene.of_type("RenderView")) and bool(scene.of_type("Node"))


RENDERABLE = [p for p in FILES if _renderable(p)] if FILES else []


def test_render_every_scene_with_a_camera(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from vrtools.render import render_file, write_outputs
    import OpenImageIO as oiio
    assert len(RENDERABLE) >= 4
    counts: collections.Counter[str] = collections.Counter()
    means = {}
    for path in RENDERABLE:
        out = tmp_path / f"{path.stem}.exr"
        result = render_file(str(path), spp=2, width=48, seed=1)
        write_outputs(result, [str(out)])
        summary = result.summary
        pixels = np.asarray(oiio.ImageBuf(str(out)).get_pixels(oiio.FLOAT))[..., :3]
        assert np.isfinite(pixels).all() and summary.nonfinite == 0, path
        means[path.name] = float(pixels.mean())
        for w in summary.warnings:
            assert w.code.startswith("VRR") and w.message, w
            counts[w.message.split(":")[0].split()[0]] += 1
    with capsys.disabled():
        print("\nrender warnings by plugin type:", dict(sorted(counts.items())))
        print("image means:", {k: round(v, 4) for k, v in sorted(means.items())})
    # no real scene may come out black (each was looked at: the Domemaster/LatLong lens shaders, the
    # sun and sky, the glass cups' coloured VolumeFog liquids seen against the background)
    black = {k: v for k, v in means.items() if not v > 0.01}
    assert not black, black
    cups = np.asarray(oiio.ImageBuf(str(tmp_path / "nested_dielectric_glass_cups.exr")).get_pixels(oiio.FLOAT))
    assert np.ptp(cups[..., :3], axis=2).max() > 0.2     # the green/blue/red liquids, not a grey image
