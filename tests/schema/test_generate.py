"""The spec generator: deterministic, faithful to the facts, and each quirk normalised."""

from __future__ import annotations

import json

import numpy as np
import pytest

from vrtools.parse.decode import value_kind
from vrtools.parse.parser import parse_value_text
from vrtools.parse.writer import format_value
from vrtools.schema import generate, spec, types
from vrtools.schema.spec import DATA, plugin_names

from ..conftest import REPO

FACTS = REPO.parent / "shared" / "reference" / "vray-plugins.json"
needs_facts = pytest.mark.skipif(not FACTS.is_file(), reason="../shared/reference is absent")


@needs_facts
def test_committed_spec_is_the_generators_output_and_deterministic() -> None:
    facts = json.loads(FACTS.read_text())
    once = generate.dumps(generate.generate(facts))
    assert once == generate.dumps(generate.generate(json.loads(FACTS.read_text())))
    assert DATA.read_text() == once


@needs_facts
def test_every_fact_plugin_and_parameter_is_kept() -> None:
    facts = json.loads(FACTS.read_text())["plugins"]
    assert len(facts) == 488
    for raw in facts:
        s = spec(raw["id"])
        assert s is not None and s.category == raw["category"] and s.current == raw["current"]
        assert [p["name"] for p in raw["params"]] == [n for n in s.params if not s.params[n].exporter_written][:len(raw["params"])]
        assert list(s.outputs) == [o["name"] for o in raw["outputs"]]


def test_quirk_float32_widened_to_double_is_printed_as_float32() -> None:
    out = generate.normalise_param({"name": "x", "type": "FLOAT", "default": 0.15000000596046448,
                                    "min": 0.30000001192092896})
    assert out["default"] == 0.15 and out["min"] == 0.3
    assert np.float32(out["default"]) == np.float32(0.15000000596046448)


def test_quirk_enum_defaults_given_as_strings_become_ints() -> None:
    out = generate.normalise_param({"name": "t", "type": "ENUM", "default": "4",
                                    "enum": [["0", "Phong"], ["4", "GGX"]]})
    assert out["default"] == 4 and out["enum"] == [[0, "Phong"], [4, "GGX"]]
    assert spec("BRDFVRayMtl").params["brdf_type"].default == 4
    # a string-valued enum stays strings
    mapping = spec("UVWGenEnvironment").params["mapping_type"]
    assert all(isinstance(v, str) for v in mapping.enum_values)


def test_quirk_texture_slot_with_three_components_is_a_plain_color() -> None:
    from vrtools import AColor, Color
    out = generate.normalise_param({"name": "c", "type": "TEXTURE", "default": [0.5, 0.5, 0.5]})
    assert out["default"] == [0.5, 0.5, 0.5]
    three = [p for n in plugin_names() if (s := spec(n)) for p in s.params.values()
             if p.type == "TEXTURE" and isinstance(p.default, Color)]
    assert len(three) >= 60
    assert isinstance(spec("BRDFVRayMtl").params["diffuse"].default, AColor)


def test_quirk_bool_and_empty_plugin_defaults() -> None:
    assert generate.normalise_param({"name": "b", "type": "BOOL", "default": True})["default"] == 1
    assert generate.normalise_param({"name": "p", "type": "PLUGIN", "default": ""})["default"] is None
    assert spec("BRDFGlass").params["volume"].default is None


def test_every_default_parses_as_its_own_type() -> None:
    checked = 0
    for name in plugin_names():
        s = spec(name)
        for p in s.params.values():
            if p.default is None or p.exporter_written:
                continue
            text = format_value(p.default)
            doc, node = parse_value_text(text)
            kind = value_kind(doc, node)
            assert types.accepts(p.type, kind), f"{name}.{p.name}: {p.type} default {text} is {kind}"
            if p.type == "ENUM" and not isinstance(p.default, str):
                assert isinstance(p.default, int)
            checked += 1
    assert checked > 7000
