"""VR303 node-material-not-single-brdf."""

from __future__ import annotations

from ..helpers import fixed, lint, where

TEXT = ("BRDFDiffuse b {\n}\n"
        "MtlSingleBRDF single {\n  brdf=b;\n}\n"
        "MtlMulti multi {\n  mtls_list=List(single);\n}\n"
        "Mtl2Sided two {\n  front=single;\n}\n"
        "Node good {\n  material=single;\n}\n"
        "Node bad {\n  material=multi;\n}\n"
        "Node bad2 {\n  material=two;\n}\n")


def test_reports_nodes_whose_material_is_another_mtl() -> None:
    d = lint(TEXT, "VR303")
    assert where(d) == [("VR303", 16, 12), ("VR303", 19, 12)]
    assert [x.message for x in d] == [
        "'bad.material' is 'multi', a 'MtlMulti': the guide says a Node's material should always be a "
        "'MtlSingleBRDF' (wrap it in 'MtlSingleBRDF.brdf')",
        "'bad2.material' is 'two', a 'Mtl2Sided': the guide says a Node's material should always be a "
        "'MtlSingleBRDF' (wrap it in 'MtlSingleBRDF.brdf')",
    ]
    assert fixed(TEXT, "VR303", unsafe=True) == TEXT


def test_single_brdf_missing_and_non_material_targets_are_left_to_other_rules() -> None:
    text = ("BRDFDiffuse b {\n}\nMtlSingleBRDF single {\n  brdf=b;\n}\n"
            "Node a {\n  material=single;\n}\n"
            "Node missing {\n  material=nowhere;\n}\n"   # VR201
            "Node brdf {\n  material=b;\n}\n"            # VR202
            "Node none {\n}\n")
    assert lint(text, "VR303") == []
