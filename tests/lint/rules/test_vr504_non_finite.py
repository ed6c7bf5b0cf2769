"""VR504 non-finite: NaN or infinity in vertices, normals, velocities and map channel UVWs."""

from __future__ import annotations

import numpy as np

from vrtools.diagnostics import Severity
from vrtools.parse import codecs

from ..helpers import lint, where
from ..helpers import static_mesh as mesh

NAN, INF, NEG_INF, ONE, ZERO = "0000C07F", "0000807F", "000080FF", "0000803F", "00000000"


def hex_vectors(*components: str) -> str:
    return f'ListVectorHex("{"".join(components)}")'


def test_reports_count_and_first_index() -> None:
    text = mesh(vertices=hex_vectors(ZERO, ZERO, ZERO, NAN, ONE, ONE, ONE, INF, ONE),
                normals=hex_vectors(ZERO, ZERO, NEG_INF),
                velocities="ListVector(Vector(0,0,0))",
                map_channels=f"List(List(1, ListVector(Vector(0,0,0)), ListInt(0)), "
                             f"List(2, {hex_vectors(ZERO, ZERO, ZERO, ZERO, NAN, ZERO)}, ListInt(1)))")
    d = lint(text, "VR504")
    assert where(d) == [("VR504", 2, 12), ("VR504", 3, 11), ("VR504", 5, 16)]
    assert [x.message for x in d] == [
        "'vertices' has 2 non-finite entries (NaN or infinity), the first at index 1 of 3",
        "'normals' has 1 non-finite entry (NaN or infinity), the first at index 0 of 1",
        "'map_channels' channel 2 has 1 non-finite UVW entry (NaN or infinity), the first at index 1 of 2",
    ]
    assert {x.severity for x in d} == {Severity.ERROR}


def test_finite_values_pass() -> None:
    text = mesh(vertices="ListVector(Vector(3.4e38,-3.4e38,0),Vector(1e-45,0,0))",
                normals=hex_vectors(ONE, ZERO, ZERO), faces="ListInt(0,1,1)")
    assert lint(text, "VR504") == []


def test_zipc_payload_and_animation() -> None:
    arr = np.zeros((70, 3), dtype=np.float32)
    arr[[40, 41, 69], 2] = np.nan
    zipc = f'ListVectorHex("{codecs.encode_zipc(arr.tobytes())}")'
    text = mesh(velocities=f"interpolate((10, ListVector(Vector(0,0,0))), (11, {zipc}))")
    d = lint(text, "VR504")
    assert where(d) == [("VR504", 2, 14)]
    assert d[0].message == ("'velocities' has 3 non-finite entries at frame 11 (NaN or infinity), "
                            "the first at index 40 of 70")
