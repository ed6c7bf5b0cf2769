"""The hand-written overlay names only plugins and parameters that exist, and its corrections hold."""

from __future__ import annotations

from vrtools.schema import overlay, spec


def _exists(plugin: str, param: str | None = None) -> bool:
    s = spec(plugin)
    return s is not None and (param is None or param in s.params)


def test_overlay_names_only_existing_plugins_and_parameters() -> None:
    for name in overlay.DEPRECATED_PLUGINS:
        assert _exists(name), name
    for v in overlay.DEPRECATED_VALUES:
        assert _exists(v.plugin, v.param) and v.value in spec(v.plugin).params[v.param].enum_values
    for r in overlay.RECOMMENDED:
        assert _exists(r.plugin, r.param), (r.plugin, r.param)
    for key in [*overlay.UNITS, *overlay.ACCEPTS, *overlay.FILE_PARAMS, *overlay.SENTINELS]:
        assert _exists(*key), key
    for name in overlay.SINGLETONS | overlay.GEOMETRY_SOURCES:
        assert _exists(name), name
    for rule in overlay.ACCEPTS.values():
        assert all(_exists(t) for t in rule.types)


def test_asgvis_plugins_are_deprecated_by_suffix() -> None:
    assert spec("BRDFDiffuseASGVIS").deprecation is overlay.DEPRECATED_SUFFIX_REASON
    assert spec("MtlDiffuse").deprecation.instead.startswith("BRDFDiffuse")
    assert spec("BRDFDiffuse").deprecation is None


def test_fix_bitmapbuffer_color_space_missing_from_the_facts() -> None:
    # the guide (6.8.2) documents BitmapBuffer.color_space; the facts lack it; V-Ray exports write it
    p = spec("BitmapBuffer").params["color_space"]
    assert p.type == "ENUM" and p.enum_values == {0, 1, 2}


def test_fix_settings_camera_fov_minus_one_is_a_sentinel() -> None:
    # V-Ray for Maya and V-Ray 3.25 write SettingsCamera fov=-1 ("use RenderView's fov"), outside [0, 2pi]
    p = spec("SettingsCamera").params["fov"]
    assert p.min == 0 and dict(p.sentinels) == {-1: "take the field of view from RenderView"}


def test_fix_legacy_plugins_and_parameters_from_real_exports() -> None:
    s = spec("SettingsPhotonMap")
    assert s is not None and not s.params_known and s.category == "SETTINGS"
    assert spec("SettingsImageSampler").params["dmc_show_samples"].exporter_written
    assert not spec("SettingsImageSampler").params["dmc_minSubdivs"].exporter_written


def test_units_and_singletons() -> None:
    assert spec("RenderView").params["fov"].unit == "radians"
    assert spec("SettingsCamera").params["height"].unit == "degrees"
    assert spec("SettingsGI").singleton and not spec("RenderView").singleton


def test_recommendation_matching() -> None:
    gamma = next(r for r in overlay.RECOMMENDED if r.param == "gamma")
    assert gamma.accepts(2.2) and not gamma.accepts(1.0)
    shade = next(r for r in overlay.RECOMMENDED if r.param == "min_shade_rate")
    assert shade.accepts(6) and shade.accepts(8) and not shade.accepts(5) and shade.describe() == "6 to 8"
