"""vrtools.vray.bitmap: which parameter decides a BitmapBuffer's decoding, what each mode does to
float and integer images, and the formulas."""

from __future__ import annotations

import numpy as np
import pytest

import vrtools
from vrtools.vray.bitmap import (AUTO, COLOR_SPACE, GAMMA, LINEAR, SRGB, TRANSFER_FUNCTION, Transfer, decode,
                                 decoding, srgb_to_linear, transfer)


def _buffer(params: str) -> vrtools.Plugin:
    return vrtools.loads(f'BitmapBuffer b {{\n  file="a.png";\n{params}}}\n')["b"]


@pytest.mark.parametrize("params,expected", [
    ("", Transfer(COLOR_SPACE, GAMMA, 1.0)),                                    # both at their defaults
    ("  color_space=2;\n", Transfer(COLOR_SPACE, SRGB, 1.0)),
    ("  transfer_function=0;\n  gamma=0.4545;\n", Transfer(TRANSFER_FUNCTION, LINEAR, 0.4545)),
    ("  color_space=0;\n  transfer_function=2;\n", Transfer(TRANSFER_FUNCTION, SRGB, 1.0)),   # written: it decides
    ("  transfer_function=3;\n  color_space=2;\n", Transfer(TRANSFER_FUNCTION, AUTO, 1.0)),
    ("  color_space=interpolate((0, 2), (5, 0));\n", Transfer(COLOR_SPACE, SRGB, 1.0)),        # the first key
    ("  transfer_function=tex;\n  gamma=tex;\n", Transfer(TRANSFER_FUNCTION, GAMMA, 1.0)),     # textured: default
])
def test_transfer_follows_v_rays_precedence(params: str, expected: Transfer) -> None:
    t = transfer(_buffer(params))
    assert (t.param, t.mode) == (expected.param, expected.mode)
    assert t.gamma == pytest.approx(expected.gamma)


def test_modes_for_float_and_integer_images() -> None:
    assert decoding(TRANSFER_FUNCTION, AUTO, is_float=True) == LINEAR
    assert decoding(TRANSFER_FUNCTION, AUTO, is_float=False) == SRGB
    assert decoding(COLOR_SPACE, AUTO, is_float=False) == LINEAR        # color_space has no auto
    assert decoding(COLOR_SPACE, 7, is_float=False) == LINEAR
    for param in (COLOR_SPACE, TRANSFER_FUNCTION):
        assert [decoding(param, m, is_float=False) for m in (LINEAR, GAMMA, SRGB)] == [LINEAR, GAMMA, SRGB]


def test_decoding_formulas() -> None:
    c = np.array([0.0, 0.04045, 0.5, 1.0])
    np.testing.assert_allclose(srgb_to_linear(c), [0.0, 0.04045 / 12.92, ((0.5 + 0.055) / 1.055) ** 2.4, 1.0])
    np.testing.assert_allclose(decode(c, GAMMA, 0.4545), c ** (1 / 0.4545))
    np.testing.assert_array_equal(decode(c, GAMMA, 1.0), c)
    np.testing.assert_array_equal(decode(c, LINEAR, 0.4545), c)
    assert Transfer(TRANSFER_FUNCTION, AUTO, 2.2).decode(c, is_float=True) is c
    np.testing.assert_allclose(Transfer(TRANSFER_FUNCTION, AUTO, 2.2).decode(c, is_float=False), srgb_to_linear(c))
