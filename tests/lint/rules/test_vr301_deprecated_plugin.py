"""VR301 deprecated-plugin."""

from __future__ import annotations

from ..helpers import fixed, lint, where

TEXT = ("MtlDiffuse m {\n  diffuse=Color(0.5, 0.5, 0.5);\n}\n"
        "SettingsImageFilter {\n}\n"
        "TexNoiseASGVIS n {\n}\n"
        "MyThingASGVIS x {\n}\n"
        "BRDFDiffuse ok {\n}\n"
        "MtlSingleBRDF ok_mtl {\n  brdf=ok;\n}\n")


def test_reports_overlay_plugins_and_asgvis_suffix_with_the_replacement() -> None:
    d = lint(TEXT, "VR301")
    assert where(d) == [("VR301", 1, 1), ("VR301", 4, 1), ("VR301", 6, 1), ("VR301", 8, 1)]
    assert [x.message for x in d] == [
        "'MtlDiffuse' plugin 'm' should not be used: kept only for compatibility (guide 5.); "
        "use BRDFDiffuse -> MtlSingleBRDF instead",
        "'SettingsImageFilter' plugin should not be used: deprecated (guide 6.2); "
        "use one image filter plugin such as FilterLanczos or FilterArea instead",
        "'TexNoiseASGVIS' plugin 'n' should not be used: plugins ending in ASGVIS are legacy and can be "
        "ignored (guide 5.); use the plugin of the same role without the suffix instead",
        "'MyThingASGVIS' plugin 'x' should not be used: plugins ending in ASGVIS are legacy and can be "
        "ignored (guide 5.); use the plugin of the same role without the suffix instead",
    ]
    assert all(x.fix is None for x in d) and d[0].severity.value == "warning"


def test_current_plugins_are_not_reported_and_there_is_no_fix() -> None:
    clean = "BRDFDiffuse b {\n}\nMtlSingleBRDF m {\n  brdf=b;\n}\nLightOmni l {\n}\nFilterLanczos f {\n}\n"
    assert lint(clean, "VR301") == []
    assert fixed(TEXT, "VR301", unsafe=True) == TEXT
