"""Small test scenes built with the library (vrtools.loads("") + scene.add)."""

from __future__ import annotations

from typing import Any

import numpy as np

import vrtools
from vrtools import Color, PluginRef, Transform, TypedList


def icosphere(subdiv: int = 3) -> tuple[np.ndarray, np.ndarray]:
    import trimesh
    m = trimesh.creation.icosphere(subdivisions=subdiv, radius=1.0)
    return np.asarray(m.vertices, np.float32), np.asarray(m.faces, np.int32).reshape(-1)


def base(width: int, height: int, *, gi: bool = True, cam: Transform | None = None, fov: float | None = None,
         ortho_width: float | None = None) -> vrtools.Scene:
    s = vrtools.loads("")
    s.add("SettingsOutput", "out", {"img_width": width, "img_height": height})
    s.add("SettingsGI", "gi", {"on": int(gi)})
    rv: dict[str, Any] = {"transform": cam or Transform(np.eye(3), (0, 0, 5))}
    if fov is not None:
        rv["fov"] = fov
    if ortho_width is not None:
        rv["orthographic"] = 1
        rv["orthographicWidth"] = ortho_width
    s.add("RenderView", "cam", rv)
    return s


def add_mesh(s: vrtools.Scene, name: str, v: np.ndarray, f: np.ndarray, brdf_type: str, brdf: dict[str, Any],
             xform: Transform | None = None) -> None:
    s.add(brdf_type, f"{name}_brdf", brdf)
    s.add("MtlSingleBRDF", f"{name}_mtl", {"brdf": PluginRef(f"{name}_brdf")})
    s.add("GeomStaticMesh", f"{name}_geom", {"vertices": TypedList("ListVector", np.asarray(v, np.float32)),
                                             "faces": TypedList("ListInt", np.asarray(f, np.int32).reshape(-1))})
    s.add("Node", name, {"geometry": PluginRef(f"{name}_geom"), "material": PluginRef(f"{name}_mtl"),
                         "transform": xform or Transform(np.eye(3), (0, 0, 0))})


def plane(half: float = 50.0) -> tuple[np.ndarray, np.ndarray]:
    v = np.array([[-half, -half, 0], [half, -half, 0], [half, half, 0], [-half, half, 0]], np.float32)
    return v, np.array([0, 1, 2, 0, 2, 3], np.int32)


def floor(n: int, w: float, cam_z: float, gi: bool = True) -> vrtools.Scene:
    """An n x n orthographic view, ``w`` wide, from height ``cam_z`` down onto a white diffuse floor
    (z = 0): the scene of the analytic irradiance tests (see ``stats.pixel_grid``)."""
    s = base(n, n, gi=gi, cam=Transform(np.eye(3), (0, 0, cam_z)), ortho_width=w)
    v, f = plane()
    add_mesh(s, "floor", v, f, "BRDFDiffuse", {"color": color(1.0)})
    return s


def lit_floor(light_type: str, params: dict[str, Any], h: float, n: int = 32, w: float = 4.0) -> vrtools.Scene:
    """:func:`floor` seen from 3 ``h`` with one light ``L`` of ``light_type``."""
    s = floor(n, w, 3 * h)
    s.add(light_type, "L", params)
    return s


def add_quad(s: vrtools.Scene, material: str, *, name: str = "n", geom: str = "g") -> None:
    """A 2 x 2 square in the z=0 plane (``plane(1.0)``) as GeomStaticMesh ``geom`` under Node
    ``name`` with the material plugin ``material``."""
    v, f = plane(1.0)
    s.add("GeomStaticMesh", geom, {"vertices": TypedList("ListVector", v), "faces": TypedList("ListInt", f)})
    s.add("Node", name, {"geometry": PluginRef(geom), "material": PluginRef(material),
                         "transform": Transform(np.eye(3), (0, 0, 0))})


def furnace(brdf_type: str, brdf: dict[str, Any], *, dome: float = 0.5, size: int = 24) -> vrtools.Scene:
    """A unit sphere filling most of the view inside a uniform spherical dome."""
    s = base(size, size, fov=2 * np.arctan(1.1 / 5.0))
    v, f = icosphere(3)
    add_mesh(s, "ball", v, f, brdf_type, brdf)
    s.add("LightDome", "dome", {"color": Color(dome, dome, dome), "dome_spherical": 1})
    return s


def color(c: float) -> Color:
    return Color(c, c, c)
