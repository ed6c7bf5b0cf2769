"""Real files written by V-Ray's exporters (../shared/corpus): round trip, decode, spot values."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import vrtools
from vrtools.parse.writer import emit_document, format_document
from vrtools.parse.parser import parse_document

from ..conftest import CORPUS, corpus_files, needs_corpus

FILES = corpus_files("vrscene", "*.vrscene")
pytestmark = needs_corpus


def _load(path: Path) -> vrtools.Scene:
    return vrtools.load(path, include_root=CORPUS / "vrscene")


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(CORPUS)))
def test_corpus_file_round_trips_and_decodes(path: Path) -> None:
    scene = _load(path)
    assert len(scene) > 0
    assert vrtools.dumps(scene).encode() == path.read_bytes()
    for doc in scene.documents:
        assert emit_document(doc).encode() == Path(doc.path).read_bytes()
    assert scene.decode_all() > 0


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(CORPUS)))
def test_corpus_file_formats_idempotently(path: Path) -> None:
    text = path.read_text()
    once = format_document(parse_document(text))
    assert format_document(parse_document(once)) == once
    before, after = vrtools.loads(text), vrtools.loads(once)
    assert [(p.type, p.name, p.names()) for p in before.plugins] == [(p.type, p.name, p.names()) for p in after.plugins]


def test_domemaster_ground_plane_transform() -> None:
    scene = _load(CORPUS / "vrscene/domemaster/DomemasterStereo_Boxworld_center.vrscene")
    t = scene["largeGroundPlaneShape@node"]["transform"]
    np.testing.assert_array_equal(t.matrix.array, np.diag([20000, 1, 20000]).astype(np.float32))
    np.testing.assert_allclose(t.offset, [0, -260.5543, 0], atol=1e-4)


def test_domemaster_zipb_geometry() -> None:
    scene = _load(CORPUS / "vrscene/domemaster/LatLongStereo_Boxworld_right.vrscene")
    meshes = scene.of_type("GeomStaticMesh")
    assert len(meshes) > 20
    for mesh in meshes:
        v, f = mesh["vertices"], mesh["faces"]
        assert v.dtype == np.float32 and v.ndim == 2 and v.shape[1] == 3
        assert f.size % 3 == 0 and 0 <= f.min() and f.max() < len(v)
        assert np.isfinite(v).all()
        assert mesh.count("vertices") == len(v)


def test_fabric_zipc_mesh_and_transform() -> None:
    scene = _load(CORPUS / "vrscene/fabric/test.vrscene")
    mesh = scene.of_type("GeomStaticMesh")[0]
    assert mesh["vertices"].shape == (382, 3)
    assert mesh["faces"].size == 760 * 3
    assert mesh["first_poly_vertices"].size == 0
    channel = mesh["map_channels"][0]
    assert channel[1].shape[1] == 3 and channel[2].size == mesh["faces"].size


def test_hazelden_multiline_plain_hex() -> None:
    scene = _load(CORPUS / "vrscene/hazelden/nested_dielectric_glass_cups.vrscene")
    mesh = scene["mesh0"]
    assert mesh["vertices"].shape[0] == mesh.count("vertices") > 100
    assert mesh["face_mtlIDs"].size * 3 == mesh["faces"].size


def test_blender_preview_includes_and_animation() -> None:
    scene = _load(CORPUS / "vrscene/blender_exporter/preview_scene/preview.vrscene")
    assert len(scene.documents) == 5
    assert scene["SettingsColorMapping"]["gamma"] == pytest.approx(0.8)
    lights = scene.of_type("LightOmni")
    assert lights and isinstance(lights[0]["intensity"], vrtools.Interpolated)
    materials = scene.of_type("BRDFVRayMtl")
    assert materials and all(len(m.blocks) >= 1 for m in materials)


def test_blender_preset_asset_blocks_are_kept() -> None:
    scene = _load(CORPUS / "vrscene/blender_exporter/presets_material_classic_textured.vrscene")
    assets = scene.of_type("Asset")
    assert assets and all(isinstance(a.get("material"), vrtools.PluginRef) for a in assets if "material" in a)
