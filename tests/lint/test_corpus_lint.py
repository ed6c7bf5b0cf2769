"""Lint every real V-Ray export in ../shared/corpus with every rule: nothing crashes, the per-rule
counts go to the test output, and the findings are the ones checked by hand (see the note per code)."""

from __future__ import annotations

import collections

import pytest

from vrtools.lint import LintConfig, lint_file

from ..conftest import corpus_files, needs_corpus

pytestmark = needs_corpus

#: Codes the hand check accepted on the corpus, with the reason (any other code fails the test).
EXPECTED = {
    "VR101": "non-V-Ray 'Asset' blocks (Blender presets) and third-party camera shaders",
    "VR107": "parameters older V-Ray exporters write and current V-Ray dropped",
    "VR201": "references from preview_nodes.vrscene, a fragment that preview.vrscene includes",
    "VR204": "unused materials in the Blender preview library",
    "VR404": "the Blender preview scene has nodes and settings but no RenderView",
    "VR301": "MtlDiffuse and MtlBump in Blender presets and templates",
    "VR302": "image sampler types 0 and 2 in Blender templates",
    "VR303": "a Blender preview Node using MtlMulti directly",
    "VR304": "gamma 1 / adaptation_only 0 in V-Ray 2-era and Blender scenes; hazelden has no color mapping",
    "VR305": "min_shade_rate unset (V-Ray 2 exports) or 2 (fabric)",
    "VR306": "fabric's dmc_minSubdivs=2",
    "VR307": "DMC samplers leaving use_local_subdivs at its default on, and local subdivs overrides",
    "VR308": "hazelden and vray2_DomemasterStereo render with GI off",
    "VR601": "reflective BRDFVRayMtl with Fresnel off",
    "VR605": "deliberate shadowless fill lights in Blender previews (info)",
}


def test_lint_the_corpus_with_every_rule(capsys: pytest.CaptureFixture[str]) -> None:
    counts: collections.Counter[str] = collections.Counter()
    for path in corpus_files("vrscene", "*.vrscene"):
        result = lint_file(str(path), LintConfig(select=["ALL"]))
        for d in result.diagnostics:
            counts[f"{d.code} {d.name}"] += 1
    with capsys.disabled():
        print("\ncorpus lint findings per rule:", dict(sorted(counts.items())))
    unexpected = {k for k in counts if k.split()[0] not in EXPECTED}
    assert not unexpected, unexpected
    assert sum(counts.values()) > 0
