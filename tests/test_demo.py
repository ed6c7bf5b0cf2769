"""`vrtool demo`: every step runs, the scene lints clean, the render is a real image."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from click.testing import CliRunner

import vrtools
from vrtools.cli import main
from vrtools.vray.vrmesh import read_vrmesh


def test_demo_end_to_end(tmp_path: Path) -> None:
    out = tmp_path / "demo"
    r = CliRunner().invoke(main, ["demo", str(out), "--spp", "2"])
    assert r.exit_code == 0, r.output
    lines = r.stdout.splitlines()
    assert lines[0].startswith("1. mesh") and any(line.startswith("5. render") for line in lines)
    assert "4. lint      0 finding(s)" in lines
    for name in ("plinth.obj", "plinth.mtl", "plinth.vrmesh", "demo.vrscene", "demo.png", "demo.exr"):
        assert (out / name).is_file(), name
    proxy = read_vrmesh(str(out / "plinth.vrmesh")).mesh()
    assert proxy.triangle_count == 2 * 4 + 6 * 2            # two concave hexagon caps, six quads
    assert sorted(set(proxy.material_ids.tolist())) == [0, 1] and len(proxy.channels) == 1
    scene = vrtools.load(out / "demo.vrscene")
    assert scene["plinth@proxy"]["file"] == "plinth.vrmesh"
    import OpenImageIO as oiio
    img = oiio.ImageBuf(str(out / "demo.exr"))
    pixels = np.asarray(img.get_pixels(oiio.FLOAT))[..., :3]
    assert np.isfinite(pixels).all() and pixels.mean() > 0.05   # lit, not black
    assert "0 NaN/Inf" in r.stdout
