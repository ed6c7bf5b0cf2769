"""Material features: glossy lobes (Phong, Blinn, Ward, GGX), GGX transmission, metalness,
opacity, fog, Mtl2Sided, BRDFLayered. Sampling routines against their pdfs (chi-square), white
furnaces (never above the dome; lossless lobes return it), and renders with known answers."""

from __future__ import annotations

import numpy as np
import pytest

import vrtools
from vrtools import Color, PluginRef, Transform, TypedList
from vrtools.render import render_scene
from vrtools.render.bsdf import (conductor_fresnel, ggx_transmit_pdf, ggx_transmit_sample, glossy_eval,
                                 glossy_sample, layer_weights)

from .scenes import add_mesh, add_quad, base, color, furnace
from .stats import Z, chi2_pvalue, mean_se


# -- chi-square of sampling routines ---------------------------------------------------------------

def _chi2(dirs: np.ndarray, valid: np.ndarray, pdf, nz: int = 24, nphi: int = 48, sub: int = 12) -> float:
    """p-value of sampled unit directions against ``pdf(dirs) -> density`` over equal-area
    (z, phi) bins of the sphere; bins with expected count < 5 are pooled. Invalid samples
    (weight 0) count as the pdf's missing mass."""
    n = len(dirs)
    z = np.clip(dirs[valid, 2], -1, 1)
    phi = np.mod(np.arctan2(dirs[valid, 1], dirs[valid, 0]), 2 * np.pi)
    iz = np.minimum(((z + 1) / 2 * nz).astype(int), nz - 1)
    ip = np.minimum((phi / (2 * np.pi) * nphi).astype(int), nphi - 1)
    obs = np.bincount(iz * nphi + ip, minlength=nz * nphi).astype(float)
    # expected: midpoint rule on sub x sub points per bin (each bin has area 4 pi / (nz nphi))
    k = (np.arange(sub) + 0.5) / sub
    zz = -1 + 2 * (np.arange(nz)[:, None] + k[None, :]) / nz
    pp = 2 * np.pi * (np.arange(nphi)[:, None] + k[None, :]) / nphi
    Zg, Pg = np.meshgrid(zz.reshape(-1), pp.reshape(-1), indexing="ij")
    r = np.sqrt(np.maximum(0, 1 - Zg ** 2))
    d = np.stack([r * np.cos(Pg), r * np.sin(Pg), Zg], -1).reshape(-1, 3)
    dens = pdf(d).reshape(nz, sub, nphi, sub).mean(axis=(1, 3))
    exp = dens * (4 * np.pi / (nz * nphi)) * n
    exp, obs = exp.reshape(-1), obs
    order = np.argsort(exp)
    exp, obs = exp[order], obs[order]
    small = exp < 5
    e = np.append(exp[~small], exp[small].sum())
    o = np.append(obs[~small], obs[small].sum())
    keep = e > 0
    x2 = float(((o[keep] - e[keep]) ** 2 / e[keep]).sum())
    return chi2_pvalue(x2, int(keep.sum()) - 1)


def _wo(theta: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    wo = np.tile([np.sin(theta), 0.0, np.cos(theta)], (n, 1))
    return wo, np.tile([0.0, 0.0, 1.0], (n, 1))


@pytest.mark.parametrize("lobe,rough,theta", [(0, 0.4, 0.5), (1, 0.4, 0.9), (2, 0.3, 0.6), (4, 0.5, 0.7),
                                              (0, 0.8, 0.2), (2, 0.6, 1.1)])
def test_glossy_sampling_matches_pdf(lobe, rough, theta):
    n = 200_000
    rng = np.random.default_rng(lobe * 10 + int(rough * 10))
    wo, nrm = _wo(theta, n)
    codes = np.full(n, lobe)
    r = np.full(n, rough)
    wi = glossy_sample(codes, rng.random(n), rng.random(n), wo, nrm, r)
    valid = wi[:, 2] > 0            # below-horizon samples carry no pdf (the BRDF is zero there)

    def pdf(d):
        m = len(d)
        return glossy_eval(np.full(m, lobe), np.tile(wo[0], (m, 1)), d, np.tile(nrm[0], (m, 1)), np.full(m, rough))[1]
    assert _chi2(wi, valid, pdf) > 1e-3


@pytest.mark.parametrize("alpha,eta,theta", [(0.3, 1.5, 0.4), (0.5, 1 / 1.4, 0.3), (0.15, 1.33, 1.0)])
def test_ggx_transmission_sampling_matches_pdf(alpha, eta, theta):
    n = 200_000
    rng = np.random.default_rng(7)
    wo, nrm = _wo(theta, n)
    wi, weight, tir = ggx_transmit_sample(rng.random(n), rng.random(n), wo, nrm, np.full(n, alpha), np.full(n, eta))
    valid = (weight > 0) & ~tir

    def pdf(d):
        m = len(d)
        return ggx_transmit_pdf(np.tile(wo[0], (m, 1)), d, np.tile(nrm[0], (m, 1)), np.full(m, alpha), np.full(m, eta))
    assert _chi2(wi, valid, pdf) > 1e-3
    assert weight.max() <= 1.0 + 1e-9 or np.mean(weight) <= 1.0   # no energy gain on average


def test_glossy_energy_bounded_per_direction():
    """f cos / pdf <= 1 for every sampled direction of the Phong, Blinn and Ward lobes (their
    normalisations bound it; GGX's Smith term does not, its furnace test covers it)."""
    n = 100_000
    rng = np.random.default_rng(2)
    for lobe in (0, 1, 2):
        for rough in (0.1, 0.5, 0.9):
            wo, nrm = _wo(0.8, n)
            wi = glossy_sample(np.full(n, lobe), rng.random(n), rng.random(n), wo, nrm, np.full(n, rough))
            f, pdf = glossy_eval(np.full(n, lobe), wo, wi, nrm, np.full(n, rough))
            w = np.where(pdf > 0, f * np.maximum(wi[:, 2], 0) / np.where(pdf > 0, pdf, 1), 0)
            assert w.max() <= 1.0 + 1e-6, (lobe, rough, w.max())


# -- layer weights and metalness -------------------------------------------------------------------

def _sh(n=1, **kw):
    base_ = {"diffuse": np.zeros((n, 3)), "reflect": np.zeros((n, 3)), "refract": np.zeros((n, 3)),
             "fresnel": np.zeros(n, bool), "fresnel_ior": np.full(n, 1.6), "metalness": np.zeros(n)}
    base_.update({k: np.asarray(v, float).reshape(n, -1).squeeze(-1) if np.ndim(v) == 1 and k in (
        "fresnel_ior", "metalness") else np.asarray(v).reshape(base_[k].shape) for k, v in kw.items()})
    return base_


def test_metalness_tints_reflection_and_drops_diffuse():
    d = np.array([[0.9, 0.6, 0.3]])
    sh = _sh(diffuse=d, reflect=[[1.0, 1.0, 1.0]], metalness=[1.0], fresnel=[True])
    wr, wt, wd = layer_weights(sh, np.array([1.0]), np.array([True]))
    np.testing.assert_allclose(wr, d, atol=1e-6)        # Gulbrandsen: F(normal incidence) = reflectivity
    np.testing.assert_allclose(wd, 0.0)
    np.testing.assert_allclose(wt, 0.0)
    # grazing: the conductor goes to white
    assert np.all(conductor_fresnel(np.array([1e-4]), d, np.ones((1, 3))) > 0.99)
    half = _sh(diffuse=d, reflect=[[1.0, 1.0, 1.0]], metalness=[0.5], fresnel=[True])
    wr2, _, wd2 = layer_weights(half, np.array([1.0]), np.array([True]))
    f0 = ((1.6 - 1) / (1.6 + 1)) ** 2
    np.testing.assert_allclose(wr2, 0.5 * f0 + 0.5 * d, atol=1e-6)
    np.testing.assert_allclose(wd2, 0.5 * (1 - f0) * d, atol=1e-6)


# -- furnaces ------------------------------------------------------------------------------------

@pytest.mark.parametrize("brdf", [
    {"diffuse": color(0.0), "reflect": color(1.0), "reflect_glossiness": 0.6, "brdf_type": 0},
    {"diffuse": color(0.0), "reflect": color(1.0), "reflect_glossiness": 0.6, "brdf_type": 1},
    {"diffuse": color(0.0), "reflect": color(1.0), "reflect_glossiness": 0.6, "brdf_type": 2},
    {"diffuse": color(1.0), "reflect": color(1.0), "reflect_glossiness": 0.7, "brdf_type": 0, "fresnel": 1},
    {"diffuse": color(0.0), "reflect": color(1.0), "refract": color(1.0), "fresnel": 1, "refract_ior": 1.5,
     "refract_glossiness": 0.7},
    {"diffuse": color(1.0), "reflect": color(1.0), "metalness": 1.0, "reflect_glossiness": 0.7, "fresnel": 1},
])
def test_white_furnace_never_exceeds_dome(brdf):
    res = render_scene(furnace("BRDFVRayMtl", brdf, size=16), spp=24, seed=11)
    mean, se = mean_se(res)
    assert res.summary.nonfinite == 0
    assert mean <= 0.5 + Z * se, (mean, se)
    assert mean >= 0.5 * 0.6      # and it is not black


@pytest.mark.parametrize("brdf", [
    {"diffuse": color(1.0), "reflect": color(1.0), "metalness": 1.0, "fresnel": 1},     # sharp white metal
    {"diffuse": color(1.0), "opacity": 0.4},                                           # white + pass-through
    {"diffuse": color(0.0), "refract": color(1.0), "refract_ior": 1.0, "fog_color": color(1.0)},
])
def test_white_furnace_lossless(brdf):
    res = render_scene(furnace("BRDFVRayMtl", brdf, size=16), spp=24, seed=12)
    mean, se = mean_se(res)
    assert abs(mean - 0.5) <= Z * se + 2e-3, (mean, se)


# -- opacity, fog, Mtl2Sided, BRDFLayered: renders with known answers --------------------------------

def _square(s, name, brdf_type, brdf, z=0.0, half=1.0):
    v = np.array([[-half, -half, z], [half, -half, z], [half, half, z], [-half, half, z]], np.float32)
    add_mesh(s, name, v, np.array([0, 1, 2, 0, 2, 3], np.int32), brdf_type, brdf)


def test_opacity_passes_camera_and_shadow_rays():
    """A black opacity-0.25 square in a dome of 1 shows 0.75; BRDFDiffuse transparency 0.75 is
    the same; as a shadow caster over a white floor under a directional light it passes 75 %."""
    for bt, prm in (("BRDFVRayMtl", {"diffuse": color(0.0), "opacity": 0.25}),
                    ("BRDFDiffuse", {"color": color(0.0), "transparency": color(0.75)})):
        s = base(8, 8, ortho_width=1.0)
        _square(s, "sq", bt, prm)
        s.add("LightDome", "dome", {"color": color(1.0), "dome_spherical": 1})
        res = render_scene(s, spp=64, seed=3)
        mean, se = mean_se(res)
        assert abs(mean - 0.75) <= Z * se + 1e-3, (bt, mean, se)
    s = base(8, 8, ortho_width=1.0)
    _square(s, "floor", "BRDFDiffuse", {"color": color(1.0)}, z=0.0, half=5.0)
    _square(s, "veil", "BRDFVRayMtl", {"diffuse": color(0.0), "opacity": 0.25}, z=0.5, half=5.0)
    s.add("LightDirect", "sun", {"transform": Transform(np.eye(3), (0, 0, 1)), "intensity": 2.0})
    res = render_scene(s, spp=64, seed=4)
    mean, se = mean_se(res)
    # camera ray: through the veil with 0.75, floor radiance 2/pi * 0.75 (shadow ray through the veil)
    expected = 0.75 * 0.75 * 2.0 / np.pi
    assert abs(mean - expected) <= Z * se + 1e-3, (mean, expected, se)


def test_fog_beer_law_through_a_slab():
    """An index-matched refractive box 2 units thick with fog_color c (fog_mult 1, depth 1):
    the dome seen through it is c^2."""
    import trimesh
    s = base(8, 8, ortho_width=1.0)
    box = trimesh.creation.box(extents=(4.0, 4.0, 2.0))
    add_mesh(s, "slab", np.asarray(box.vertices, np.float32), np.asarray(box.faces, np.int32).reshape(-1),
             "BRDFVRayMtl", {"diffuse": color(0.0), "refract": color(1.0), "refract_ior": 1.0,
                             "fog_color": Color(0.5, 0.8, 0.9), "fog_mult": 1.0})
    s.add("LightDome", "dome", {"color": color(1.0), "dome_spherical": 1})
    res = render_scene(s, spp=4, seed=5)
    np.testing.assert_allclose(res.image.mean(axis=(0, 1)), np.array([0.5, 0.8, 0.9]) ** 2, rtol=1e-4)
    assert any("fog distances are in scene units" in m for m in res.compiled.warnings.messages)


def _emitter(s, name, c):
    s.add("BRDFLight", name, {"color": Color(*c)})


def test_mtl2sided_front_and_back():
    for cam_z, flip, expect in ((5.0, False, (1.0, 0.0, 0.0)), (-5.0, True, (0.0, 0.0, 1.0))):
        s = base(4, 4, ortho_width=1.0, cam=Transform(np.diag([1.0, -1.0, -1.0]) if flip else np.eye(3), (0, 0, cam_z)))
        _emitter(s, "red", (1, 0, 0))
        _emitter(s, "blue", (0, 0, 1))
        s.add("Mtl2Sided", "two", {"front": PluginRef("red"), "back": PluginRef("blue")})
        add_quad(s, "two")
        res = render_scene(s, spp=2, seed=0)
        np.testing.assert_allclose(res.image, np.broadcast_to(expect, res.image.shape), atol=1e-9)


def test_brdflayered_weights():
    """weights (0.25, -): 25 % of hits take the top layer, 75 % the base."""
    s = base(8, 8, ortho_width=1.0)
    _emitter(s, "top", (4, 0, 0))
    _emitter(s, "bottom", (0, 4, 0))
    s.add("BRDFLayered", "lay", {"brdfs": [PluginRef("top"), PluginRef("bottom")],
                                 "weights": [Color(0.25, 0.25, 0.25)]})
    s.add("MtlSingleBRDF", "m", {"brdf": PluginRef("lay")})
    add_quad(s, "m")
    res = render_scene(s, spp=64, seed=1)
    mean = res.image.mean(axis=(0, 1))
    se = np.sqrt(res.variance.sum(axis=(0, 1))) / (8 * 8)
    assert np.all(np.abs(mean - [1.0, 3.0, 0.0]) <= Z * se + 1e-9), (mean, se)


def test_brdf_type_warnings():
    from vrtools.render.compile import compile_scene
    for bt, warned in ((0, False), (1, False), (2, True), (4, False), (3, True)):
        cs = compile_scene(furnace("BRDFVRayMtl", {"reflect": color(1.0), "reflect_glossiness": 0.5, "brdf_type": bt}))
        joined = "\n".join(cs.warnings.messages)
        assert ("brdf_type" in joined or "Ward" in joined) == warned, (bt, joined)
        assert cs.materials["lobe"][0] == (4 if bt == 3 else bt)


def test_textured_opacity_cutout_and_albedo_behind():
    """opacity = TexChecker::out_alpha (white alpha 1, black alpha 0): black cut-out cells in
    front of a dome of 1; the camera sees 0 where opaque and 1 where cut out, and the albedo AOV
    shows the surface behind (a grey floor) through the holes."""
    s = base(8, 8, ortho_width=2.0)
    s.add("UVWGenChannel", "uvw", {"uvw_channel": 1})
    s.add("TexChecker", "chk", {"uvwgen": PluginRef("uvw"), "white_color": vrtools.AColor(1, 1, 1, 1),
                                "black_color": vrtools.AColor(0, 0, 0, 0)})
    s.add("BRDFVRayMtl", "cut_brdf", {"diffuse": color(0.0), "opacity": vrtools.OutputRef("chk", "out_alpha")})
    s.add("MtlSingleBRDF", "cut_mtl", {"brdf": PluginRef("cut_brdf")})
    v = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    f = np.array([0, 1, 2, 0, 2, 3], np.int32)
    uvw = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float32)
    s.add("GeomStaticMesh", "g", {"vertices": TypedList("ListVector", v), "faces": TypedList("ListInt", f),
                                  "map_channels": [[1, TypedList("ListVector", uvw), TypedList("ListInt", f)]]})
    s.add("Node", "cut", {"geometry": PluginRef("g"), "material": PluginRef("cut_mtl"),
                          "transform": Transform(np.eye(3), (0, 0, 0))})
    s.add("LightDome", "dome", {"color": color(1.0), "dome_spherical": 1})
    res = render_scene(s, spp=4, seed=0)
    k = (np.arange(8) + 0.5) / 8
    u, vv = np.meshgrid(k, 1 - k)
    opaque = (np.floor(2 * u) + np.floor(2 * vv)) % 2 == 0
    np.testing.assert_allclose(res.image[..., 0], np.where(opaque, 0.0, 1.0), atol=1e-9)
    add_mesh(s, "floor", np.array([[-5, -5, -1], [5, -5, -1], [5, 5, -1], [-5, 5, -1]], np.float32),
             np.array([0, 1, 2, 0, 2, 3], np.int32), "BRDFDiffuse", {"color": color(0.3)})
    res = render_scene(s, spp=4, seed=0)
    np.testing.assert_allclose(res.aovs["albedo"][..., 0], np.where(opaque, 0.0, 0.3), atol=1e-9)
    np.testing.assert_allclose(res.aovs["depth"][..., 0], np.where(opaque, 5.0, 6.0), rtol=1e-4)


def test_mtl2sided_translucency_mixes_sides():
    s = base(8, 8, ortho_width=1.0)
    _emitter(s, "red", (1, 0, 0))
    _emitter(s, "blue", (0, 0, 1))
    s.add("Mtl2Sided", "two", {"front": PluginRef("red"), "back": PluginRef("blue"), "translucency": color(0.25)})
    add_quad(s, "two")
    res = render_scene(s, spp=64, seed=2)
    mean = res.image.mean(axis=(0, 1))
    se = np.sqrt(res.variance.sum(axis=(0, 1))) / 64
    assert np.all(np.abs(mean - [0.75, 0.0, 0.25]) <= Z * se + 1e-9), (mean, se)
    assert any("Mtl2Sided two: translucency" in m for m in res.compiled.warnings.messages)


def test_textured_glossiness_reaches_the_hits():
    """reflect_glossiness from a checker: per-hit roughness is 1 - glossiness cell by cell."""
    from vrtools.render.compile import compile_scene
    from vrtools.render.materials import lookup
    from vrtools.render.textures import Hits
    s = base(4, 4, ortho_width=2.0)
    s.add("TexChecker", "chk", {"white_color": color(0.9), "black_color": color(0.3)})
    v = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    f = np.array([0, 1, 2, 0, 2, 3], np.int32)
    uvw = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float32)
    s.add("GeomStaticMesh", "g", {"vertices": TypedList("ListVector", v), "faces": TypedList("ListInt", f),
                                  "map_channels": [[0, TypedList("ListVector", uvw), TypedList("ListInt", f)]]})
    s.add("BRDFVRayMtl", "b", {"reflect": color(1.0), "reflect_glossiness": PluginRef("chk")})
    s.add("MtlSingleBRDF", "m", {"brdf": PluginRef("b")})
    s.add("Node", "n", {"geometry": PluginRef("g"), "material": PluginRef("m"),
                        "transform": Transform(np.eye(3), (0, 0, 0))})
    cs = compile_scene(s)
    prim = np.array([0, 0])
    b1, b2 = np.array([0.1, 0.6]), np.array([0.05, 0.3])      # triangle 0 corners: UV (0,0), (1,0), (1,1)
    sh = lookup(cs.materials, cs.tri_mat[prim], Hits(prim, b1, b2, cs.uvw))
    uu, vv = b1 + b2, b2
    even = (np.floor(2 * uu) + np.floor(2 * vv)) % 2 == 0
    np.testing.assert_allclose(sh["roughness"], np.where(even, 0.1, 0.7), atol=1e-6)


# -- anisotropy --------------------------------------------------------------------------------

@pytest.mark.parametrize("aniso,rot,theta", [(0.5, 0.1, 0.6), (-0.6, 0.0, 0.3)])
def test_anisotropic_ggx_sampling_matches_pdf(aniso, rot, theta):
    from vrtools.render.bsdf import aniso_tangent
    n = 200_000
    rng = np.random.default_rng(5)
    wo, nrm = _wo(theta, n)
    tan = aniso_tangent(nrm, np.tile([1.0, 0.0, 0.0], (n, 1)), np.full(n, rot))
    codes, r, an = np.full(n, 4), np.full(n, 0.5), np.full(n, aniso)
    wi = glossy_sample(codes, rng.random(n), rng.random(n), wo, nrm, r, an, tan)

    def pdf(d):
        m = len(d)
        return glossy_eval(np.full(m, 4), np.tile(wo[0], (m, 1)), d, np.tile(nrm[0], (m, 1)), np.full(m, 0.5),
                           np.full(m, aniso), np.tile(tan[0], (m, 1)))[1]
    assert _chi2(wi, wi[:, 2] > 0, pdf) > 1e-3
    # the highlight is stretched: along the tangent for anisotropy > 0
    spread_t = np.abs(wi @ tan[0])[wi[:, 2] > 0].std()
    spread_b = np.abs(wi @ np.cross(nrm[0], tan[0]))[wi[:, 2] > 0].std()
    assert (spread_t > spread_b) == (aniso > 0)


def test_anisotropic_furnace_and_axis():
    """Anisotropic white GGX never exceeds the dome; anisotropy_axis X on a sphere makes the
    tangent frame vary (the anisotropic path runs: no warning, finite)."""
    brdf = {"diffuse": color(0.0), "reflect": color(1.0), "reflect_glossiness": 0.6, "anisotropy": 0.6,
            "anisotropy_axis": 0}
    res = render_scene(furnace("BRDFVRayMtl", brdf, size=16), spp=24, seed=13)
    mean, se = mean_se(res)
    assert res.summary.nonfinite == 0
    assert 0.5 * 0.8 <= mean <= 0.5 + Z * se, (mean, se)
    assert res.compiled.obj_axes is not None
    assert not any("anisotropy" in m for m in res.compiled.warnings.messages)


def test_node_volumefog_absorbs_through_an_index_matched_slab():
    """Node.volume = VolumeFog(color c, color_mult 0.5) on a 2-unit slab: transmittance
    c^(0.5 * 2) = c, and the VolumeFog approximation is warned."""
    import trimesh
    s = base(8, 8, ortho_width=1.0)
    box = trimesh.creation.box(extents=(4.0, 4.0, 2.0))
    add_mesh(s, "slab", np.asarray(box.vertices, np.float32), np.asarray(box.faces, np.int32).reshape(-1),
             "BRDFVRayMtl", {"diffuse": color(0.0), "refract": color(1.0), "refract_ior": 1.0})
    s.add("VolumeFog", "fog", {"color": Color(0.5, 0.8, 0.9), "color_mult": 0.5})
    s["slab"]["volume"] = PluginRef("fog")
    s.add("LightDome", "dome", {"color": color(1.0), "dome_spherical": 1})
    res = render_scene(s, spp=4, seed=5)
    np.testing.assert_allclose(res.image.mean(axis=(0, 1)), [0.5, 0.8, 0.9], rtol=1e-4)
    assert any("VolumeFog fog" in m for m in res.compiled.warnings.messages)


def test_brdflayered_texfresnel_transparency_is_fresnel_per_hit():
    """A mirror layer whose transparency is TexFresnel (black 0, white 1) over an emitter: the mirror
    takes F(cos) of the hits and the emitter below 1 - F. Seen head-on (ortho camera), F = ((n-1)/(n+1))^2;
    the mirror reflects a black environment, so the image is the emitter's 4 x (1 - F)."""
    ior = 1.5
    s = base(8, 8, ortho_width=1.0)
    s.add("TexFresnel", "fr", {"fresnel_ior": ior, "black_color": vrtools.AColor(0, 0, 0, 1)})
    s.add("BRDFMirror", "mirror", {"transparency_tex": PluginRef("fr")})
    _emitter(s, "below", (4, 4, 4))
    s.add("BRDFLayered", "lay", {"brdfs": [PluginRef("mirror"), PluginRef("below")]})
    s.add("MtlSingleBRDF", "m", {"brdf": PluginRef("lay")})
    add_quad(s, "m")
    res = render_scene(s, spp=256, seed=3)
    f0 = ((ior - 1) / (ior + 1)) ** 2
    mean = res.image.mean(axis=(0, 1))
    se = np.sqrt(res.variance.sum(axis=(0, 1))) / (8 * 8)
    assert np.all(np.abs(mean - 4 * (1 - f0)) <= Z * se + 1e-9), (mean, 4 * (1 - f0), se)
    assert not any("BRDFMirror mirror: transparency" in m for m in res.compiled.warnings.messages)


def test_gi_off_reflections_see_the_background_when_no_reflect_slot_is_written():
    """GI off, no lights, SettingsEnvironment with only bg_color: a white mirror facing the camera
    shows the background (V-Ray's hosts with the reflection override off), with a warning."""
    s = base(4, 4, gi=False, ortho_width=1.0)
    s.add("SettingsEnvironment", "env", {"bg_color": Color(0.25, 0.5, 0.75)})
    v = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    add_mesh(s, "mirror", v, np.array([0, 1, 2, 0, 2, 3], np.int32), "BRDFMirror", {"color": color(1.0)})
    res = render_scene(s, spp=2, seed=0)
    np.testing.assert_allclose(res.image, np.broadcast_to([0.25, 0.5, 0.75], res.image.shape), atol=1e-9)
    assert any("reflect slot not set" in m for m in res.compiled.warnings.messages)
    s["env"]["reflect_color"] = Color(0.0, 0.0, 0.0)     # written explicitly: black reflections
    res = render_scene(s, spp=2, seed=0)
    np.testing.assert_allclose(res.image, 0.0, atol=1e-12)


def test_brdfglassglossy_is_a_rough_lossless_dielectric():
    """BRDFGlassGlossy (white, ior 1.5, glossiness 0.7) in a furnace: GGX reflection + transmission
    never creates energy, loses little (the single-scattering GGX loss), is rough (no warning that it
    is unsupported) and not rendered as grey diffuse."""
    from vrtools.render.compile import compile_scene
    s = furnace("BRDFGlassGlossy", {"ior": 1.5, "glossiness": 0.7}, size=16)
    cs = compile_scene(s)
    assert not any("not supported" in m for m in cs.warnings.messages), cs.warnings.messages
    i = cs.material_names.index("ball_brdf")
    assert cs.materials["refract_rough"][i] == pytest.approx(0.3) and cs.materials["roughness"][i] == pytest.approx(0.3)
    assert cs.materials["diffuse"][i].max() == 0.0 and cs.materials["refract"][i].min() == 1.0
    res = render_scene(s, spp=24, seed=14)
    mean, se = mean_se(res)
    assert res.summary.nonfinite == 0
    assert 0.5 * 0.85 <= mean <= 0.5 + Z * se, (mean, se)
