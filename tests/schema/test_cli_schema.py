"""`vrtool schema`: plgparams-like listing, --list, --search, --json, unknown names."""

from __future__ import annotations

import json


from ..runner import run_vrtool


def run(*args: str) -> tuple[int, str, str]:
    return run_vrtool("schema", *args)


def test_plugin_listing_shows_types_defaults_enums_ranges_units() -> None:
    code, out, _ = run("SettingsCamera")
    assert code == 0
    assert out.splitlines()[0] == "SettingsCamera (SETTINGS, current)"
    fov = next(line for line in out.splitlines() if line.split()[:1] == ["fov"])
    assert fov.split()[1:3] == ["FLOAT", "0.7853982"] and "[0, 6.28319]" in fov and "radians" in fov
    code, out, _ = run("BRDFVRayMtl")
    brdf = next(line for line in out.splitlines() if line.split()[:1] == ["brdf_type"])
    assert "0=Phong, 1=Blinn, 2=Ward, 4=GGX" in brdf and brdf.split()[2] == "4"
    code, out, _ = run("TexChecker")
    assert "outputs: color (TEXTURE), out_transparency (TEXTURE), out_alpha (FLOAT_TEXTURE)" in out


def test_deprecated_plugin_says_what_to_use() -> None:
    code, out, _ = run("MtlDiffuse")
    assert code == 0 and "deprecated:" in out and "BRDFDiffuse -> MtlSingleBRDF" in out


def test_json_output() -> None:
    code, out, _ = run("RenderView", "--json")
    data = json.loads(out)
    assert data["name"] == "RenderView" and data["category"] == "SETTINGS"
    fov = next(p for p in data["params"] if p["name"] == "fov")
    assert fov == {"name": "fov", "type": "FLOAT", "default": "0.7853982", "unit": "radians"}


def test_list_and_category() -> None:
    code, out, _ = run("--list")
    assert code == 0 and len(out.splitlines()) == 489  # 488 facts + SettingsPhotonMap (legacy)
    code, out, _ = run("--list", "--category", "light", "--json")
    names = [p["name"] for p in json.loads(out)]
    assert "LightRectangle" in names and "SunLight" in names and "BRDFDiffuse" not in names
    assert len(names) == 19
    code, _, err = run("--list", "--category", "nope")
    assert code == 2 and "categories: brdf" in err


def test_search() -> None:
    code, out, _ = run("--search", "embree")
    assert code == 0 and "SettingsRaycaster.embreeUse" in out.splitlines()
    code, out, _ = run("--search", "zzzz-no-such")
    assert code == 1 and out == ""


def test_unknown_plugin_gets_closest_matches() -> None:
    code, _, err = run("BRDFVrayMtl")
    assert code == 2 and err.strip() == "vrtool: unknown plugin 'BRDFVrayMtl'; closest: BRDFVRayMtl, BRDFToonMtl, BRDFSampled"


def test_usage_errors() -> None:
    assert run()[0] == 2
    assert run("Node", "--list")[0] == 2
