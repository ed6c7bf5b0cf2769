"""Instancer / Instancer2 expansion: exact world triangles and a render with the instances in place."""

from __future__ import annotations

import numpy as np

from vrtools import PluginRef, Transform, TypedList
from vrtools.render import render_scene
from vrtools.render.compile import compile_scene

from .scenes import base, color

TRI = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)
ZERO = Transform(np.zeros((3, 3)), (0, 0, 0))


def _rot_z(deg: float) -> np.ndarray:
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _source(s, name: str, v: np.ndarray, f: np.ndarray, xform: Transform, diffuse: float = 1.0) -> None:
    """An invisible source Node (what instancers reference) with a diffuse material."""
    s.add("BRDFDiffuse", f"{name}_brdf", {"color": color(diffuse)})
    s.add("MtlSingleBRDF", f"{name}_mtl", {"brdf": PluginRef(f"{name}_brdf")})
    s.add("GeomStaticMesh", f"{name}_geom", {"vertices": TypedList("ListVector", np.asarray(v, np.float32)),
                                             "faces": TypedList("ListInt", np.asarray(f, np.int32).reshape(-1))})
    s.add("Node", name, {"geometry": PluginRef(f"{name}_geom"), "material": PluginRef(f"{name}_mtl"),
                         "transform": xform, "visible": 0})


def _world(cs) -> np.ndarray:
    return cs.tri + cs.center


def test_instancer2_three_triangles_exact():
    """Node(owner) -> Instancer2 -> 3 rows of the same source Node: owner x instance x node."""
    s = base(8, 8)
    node_tm = Transform(_rot_z(90), (0, 0, 1))           # source Node: rotate 90 deg, lift by 1
    _source(s, "src", TRI, np.array([0, 1, 2]), node_tm)
    inst = [(np.eye(3) * 2, (10, 0, 0)), (np.eye(3), (0, 5, 0)), (_rot_z(180), (-3, -3, 0))]
    rows = [0.0] + [[i, Transform(m, o), ZERO, PluginRef("src")] for i, (m, o) in enumerate(inst)]
    s.add("Instancer2", "inst", {"instances": rows, "use_time_instancing": 0})
    owner = (np.eye(3), (0, 0, 100))
    s.add("Node", "owner", {"geometry": PluginRef("inst"), "transform": Transform(*owner)})
    cs = compile_scene(s)
    assert cs.tri.shape == (3, 3, 3)
    nt = _rot_z(90) @ TRI.T.astype(np.float64) + np.array([[0], [0], [1.0]])
    for k, (m, o) in enumerate(inst):
        want = (m @ nt + np.array(o)[:, None] + np.array(owner[1])[:, None]).T
        assert np.allclose(_world(cs)[k], want, atol=1e-9), (k, _world(cs)[k], want)
    # the three instances share one decoded mesh (same geometry), one material (the source's)
    assert len(set(cs.tri_mat.tolist())) == 1
    assert not any("instanc" in x.lower() and "not" in x for x in cs.warnings.messages), cs.warnings.messages


def test_time_instancing_additional_params_visibility_and_legacy_instancer():
    """Rows with [has_time, time], [flags, material], [visible]: material override by row, a
    hidden row, and a top-level legacy Instancer (no owner Node) with use_time_instancing 0."""
    s = base(8, 8)
    _source(s, "src", TRI, np.array([0, 1, 2]), Transform(np.eye(3), (0, 0, 0)))
    s.add("BRDFDiffuse", "red_brdf", {"color": color(0.25)})
    s.add("MtlSingleBRDF", "red", {"brdf": PluginRef("red_brdf")})
    rows = [0.0,
            [0, Transform(np.eye(3), (1, 0, 0)), ZERO, 0, 0.0, 1 << 5, PluginRef("red"), 1, PluginRef("src")],
            [1, Transform(np.eye(3), (2, 0, 0)), ZERO, 0, 0.0, 0, 0, PluginRef("src")],          # hidden
            [2, Transform(np.eye(3), (3, 0, 0)), ZERO, 0, 0.0, 0, 1, PluginRef("src")]]
    s.add("Instancer2", "inst", {"instances": rows, "use_additional_params": 1, "use_visibility": 1})
    s.add("Node", "owner", {"geometry": PluginRef("inst")})
    s.add("Instancer", "legacy", {"instances": [0.0, [7, Transform(np.eye(3), (0, 9, 0)), ZERO, PluginRef("src")]]})
    cs = compile_scene(s)
    w = _world(cs)
    assert w.shape == (3, 3, 3)
    assert np.allclose(w[0], TRI + [1, 0, 0]) and np.allclose(w[1], TRI + [3, 0, 0])
    assert np.allclose(w[2], TRI + [0, 9, 0])
    names = [cs.material_names[i] for i in cs.tri_mat]
    assert names[0] != names[1] and names[1] == names[2]
    assert np.allclose(cs.materials["diffuse"][cs.tri_mat[0]], 0.25)
    assert np.allclose(cs.materials["diffuse"][cs.tri_mat[1]], 1.0)


def test_nested_instancer2():
    """Instancer2 -> Node -> Instancer2 -> Node: transforms compose through both levels."""
    s = base(8, 8)
    _source(s, "src", TRI, np.array([0, 1, 2]), Transform(np.eye(3), (0, 0, 0)))
    s.add("Instancer2", "inner", {"instances": [0.0, [0, Transform(np.eye(3), (1, 0, 0)), ZERO, PluginRef("src")],
                                                [1, Transform(np.eye(3), (2, 0, 0)), ZERO, PluginRef("src")]],
                                  "use_time_instancing": 0})
    s.add("Node", "mid", {"geometry": PluginRef("inner"), "transform": Transform(np.eye(3) * 3, (0, 0, 0)),
                          "visible": 0})
    s.add("Instancer2", "outer", {"instances": [0.0, [0, Transform(np.eye(3), (0, 0, 10)), ZERO, PluginRef("mid")],
                                                [1, Transform(np.eye(3), (0, 0, 20)), ZERO, PluginRef("mid")]],
                                  "use_time_instancing": 0})
    s.add("Node", "top", {"geometry": PluginRef("outer")})
    w = _world(compile_scene(s))
    want = [3 * (TRI + [dx, 0, 0]) + [0, 0, dz] for dz in (10, 20) for dx in (1, 2)]
    assert w.shape == (4, 3, 3)
    assert np.allclose(w, np.array(want))


def test_render_three_instances_in_place():
    """Three instanced unit squares (albedo 1) under a directional light of irradiance 2, seen by
    an orthographic camera from above: each square's pixels are 2/pi, the gaps stay black."""
    n, width = 24, 6.0
    s = base(n, n, gi=False, cam=Transform(np.eye(3), (0, 0, 5)), ortho_width=width)
    sq = np.array([[-0.5, -0.5, 0], [0.5, -0.5, 0], [0.5, 0.5, 0], [-0.5, 0.5, 0]], np.float32)
    _source(s, "src", sq, np.array([0, 1, 2, 0, 2, 3]), Transform(np.eye(3), (0, 0, 0)))
    centers = [(-2.0, 0.0), (0.0, 0.0), (2.0, 1.5)]
    rows = [0.0] + [[i, Transform(np.eye(3), (x, y, 0)), ZERO, PluginRef("src")] for i, (x, y) in enumerate(centers)]
    s.add("Instancer2", "inst", {"instances": rows, "use_time_instancing": 0})
    s.add("Node", "owner", {"geometry": PluginRef("inst")})
    s.add("LightDirect", "sun", {"intensity": 2.0})
    res = render_scene(s, spp=4, seed=0)
    img = res.image.mean(axis=2)
    px = width / n
    xs = (np.arange(n) + 0.5) * px - width / 2           # pixel centres (y runs down the image)
    X, Y = np.meshgrid(xs, -xs)
    inside = np.zeros((n, n), bool)
    outside = np.ones((n, n), bool)
    for cx, cy in centers:
        inside |= (np.abs(X - cx) < 0.5 - px) & (np.abs(Y - cy) < 0.5 - px)     # whole pixel inside
        outside &= (np.abs(X - cx) > 0.5 + px) | (np.abs(Y - cy) > 0.5 + px)    # whole pixel outside
    assert inside.sum() >= 3 * 4
    assert np.allclose(img[inside], 2.0 / np.pi, rtol=1e-6)
    assert np.all(img[outside] == 0.0)
