"""Material networks to a flat material table plus per-slot textures.

MtlSingleBRDF/MtlMulti chains resolve to material ids at compile time; Mtl2Sided and BRDFLayered
become *selector* materials resolved per hit (``select``): Mtl2Sided takes ``front`` or ``back``
by the side of the hit (with probability ``translucency`` the other one: a stochastic stand-in
for V-Ray's translucency, warned); BRDFLayered picks layer i with probability
w_i * prod_{j<i}(1 - w_j) (``brdfs[0]`` on top, missing weights = 1, the rest absorbed), which
is the energy-conserving blend evaluated stochastically.

Per material: diffuse/reflect/refract colours, emission, reflection roughness and lobe type
(0 Phong, 1 Blinn, 2 Ward, 4 GGX, as the schema numbers ``brdf_type``), Fresnel and IORs,
opacity, metalness, refraction roughness, fog (Beer's law coefficient per scene unit) and GGX
anisotropy (amount, rotation, object axis: V-Ray's local-axis derivation; other lobes isotropic).
Textured slots (diffuse, reflect, refract, emission, roughness, refract_rough, opacity, metalness)
keep a ``Tex`` tree evaluated per hit by ``lookup``; the constant table holds their means.

Conventions (V-Ray's public GLSL VRayMtl reference shader for the mappings):
roughness = 1 - glossiness (or the glossiness value itself with ``option_use_roughness``);
GGX alpha = roughness^2; Phong/Blinn exponent 1 / roughness^3.5 - 1; Ward alpha = roughness.
Metalness m: reflection = (1 - m) * reflect * F_dielectric + m * F_conductor, the conductor's
n, k from Gulbrandsen's artist-friendly mapping (reflectivity = diffuse, edge tint = reflect);
refraction and diffuse scaled by (1 - m). Fog: transmittance fog_color ^ (fog_mult * d / fog_depth)
over the distance d travelled inside, in scene units (``fog_unit_scale_on`` and ``fog_bias`` are
not rendered: warned).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..parse import OutputRef, PluginRef, Scene
from ..vray.params import GREY, PluginView, referenced
from .codes import APPROXIMATED, BAD_VALUE, UNSUPPORTED_PARAMETER, UNSUPPORTED_PLUGIN, Warnings
from .textures import Const, Hits, Tex, func

LOBES = {0: "Phong", 1: "Blinn", 2: "Ward", 4: "GGX"}
SLOTS = ("diffuse", "reflect", "refract", "emission", "roughness", "refract_rough", "opacity", "metalness",
         "aniso", "aniso_rot")
_FLOAT_SLOTS = {"roughness": (0.0, 1.0), "refract_rough": (0.0, 1.0), "opacity": (0.0, 1.0), "metalness": (0.0, 1.0),
                "aniso": (-0.99, 0.99), "aniso_rot": (-np.inf, np.inf)}
_PER_HIT = ("diffuse", "reflect", "refract", "emission", "roughness", "fresnel", "fresnel_ior", "refract_ior")
# gathered per hit only when some material uses them (untextured, plain scenes skip them)
NO_LAYER = 2.0   # selector cdf padding past a material's last layer (above any u in [0, 1))
_OPTIONAL = {"opacity": 1.0, "metalness": 0.0, "refract_rough": 0.0, "fog": 0.0, "lobe": 4, "aniso": 0.0,
             "aniso_rot": 0.0, "aniso_axis": 2}
MAX_LAYERS = 8


@dataclass
class Materials:
    names: list[str] = field(default_factory=list)
    diffuse: list[np.ndarray] = field(default_factory=list)
    reflect: list[np.ndarray] = field(default_factory=list)
    refract: list[np.ndarray] = field(default_factory=list)
    emission: list[np.ndarray] = field(default_factory=list)
    fog: list[np.ndarray] = field(default_factory=list)
    roughness: list[float] = field(default_factory=list)
    refract_rough: list[float] = field(default_factory=list)
    opacity: list[float] = field(default_factory=list)
    metalness: list[float] = field(default_factory=list)
    aniso: list[float] = field(default_factory=list)
    aniso_rot: list[float] = field(default_factory=list)
    aniso_axis: list[int] = field(default_factory=list)
    lobe: list[int] = field(default_factory=list)
    fresnel: list[bool] = field(default_factory=list)
    fresnel_ior: list[float] = field(default_factory=list)
    refract_ior: list[float] = field(default_factory=list)
    # selectors: kind 0 plain, 1 two-sided, 2 layered; (front ids, back ids, cumulative probabilities)
    kind: list[int] = field(default_factory=list)
    sel: list[tuple[list[int], list[int], list[float]]] = field(default_factory=list)
    sel_fresnel: dict[int, list[tuple[float, float, float, float]]] = field(default_factory=dict)
    textures: dict[str, dict[int, Tex]] = field(default_factory=dict)

    def add(self, name: str, *, diffuse: Any = (0, 0, 0), reflect: Any = (0, 0, 0), refract: Any = (0, 0, 0),
            emission: Any = (0, 0, 0), roughness: float = 0.0, fresnel: bool = False,
            fresnel_ior: float = 1.6, refract_ior: float = 1.6, opacity: float = 1.0, metalness: float = 0.0,
            refract_rough: float = 0.0, fog: Any = (0, 0, 0), lobe: int = 4, aniso: float = 0.0,
            aniso_rot: float = 0.0, aniso_axis: int = 2, textures: dict[str, Tex | None] | None = None) -> int:
        self.names.append(name)
        for lst, v in ((self.diffuse, diffuse), (self.reflect, reflect), (self.refract, refract),
                       (self.emission, emission), (self.fog, fog)):
            lst.append(np.clip(np.asarray(v, dtype=np.float64).reshape(3), 0.0, None))
        self.roughness.append(float(np.clip(roughness, 0.0, 1.0)))
        self.refract_rough.append(float(np.clip(refract_rough, 0.0, 1.0)))
        self.opacity.append(float(np.clip(opacity, 0.0, 1.0)))
        self.metalness.append(float(np.clip(metalness, 0.0, 1.0)))
        self.lobe.append(int(lobe))
        self.aniso.append(float(np.clip(aniso, -0.99, 0.99)))
        self.aniso_rot.append(float(aniso_rot))
        self.aniso_axis.append(int(aniso_axis) if int(aniso_axis) in (0, 1, 2) else 2)
        self.fresnel.append(bool(fresnel))
        self.fresnel_ior.append(max(float(fresnel_ior), 1e-3))
        self.refract_ior.append(max(float(refract_ior), 1e-3))
        self.kind.append(0)
        self.sel.append(([], [], []))
        mid = len(self.names) - 1
        for slot, t in (textures or {}).items():
            if t is not None and not t.const:
                self.textures.setdefault(slot, {})[mid] = t
        return mid

    def add_selector(self, name: str, kind: int, front: list[int], back: list[int], cdf: list[float],
                     fresnel: list[tuple[float, float, float, float]] | None = None) -> int:
        """A selector material. ``fresnel`` (BRDFLayered): per layer (weight, ior, white, black), where
        ior > 0 makes the layer's weight per hit weight * (1 - T) with the transparency T a TexFresnel:
        T = white * (1 - F) + black * F, F the dielectric Fresnel reflectance at the hit."""
        mid = self.add(name)
        self.kind[mid] = kind
        self.sel[mid] = (front, back, cdf)
        if fresnel is not None and any(f[1] > 0 for f in fresnel):
            self.sel_fresnel[mid] = fresnel
        return mid

    def arrays(self) -> dict[str, Any]:
        out: dict[str, Any] = {k: np.array(getattr(self, k), dtype=np.bool_ if k == "fresnel" else np.float64)
                               for k in ("diffuse", "reflect", "refract", "emission", "roughness", "fresnel",
                                         "fresnel_ior", "refract_ior", "opacity", "metalness", "refract_rough",
                                         "fog", "aniso", "aniso_rot")}
        out["lobe"] = np.array(self.lobe, np.int32)
        out["aniso_axis"] = np.array(self.aniso_axis, np.int32)
        out["any_aniso"] = bool((out["aniso"] != 0).any() or "aniso" in self.textures)
        out["hit_keys"] = _PER_HIT + tuple(k for k, d in _OPTIONAL.items()
                                           if k in self.textures or bool((np.asarray(out[k]) != d).any())
                                           or (k in ("aniso_rot", "aniso_axis") and out["any_aniso"]))
        kind = np.array(self.kind, np.int32)
        out["kind"] = kind
        m = len(self.names)
        k = max([len(s[2]) for s in self.sel] + [1])
        front = np.zeros((m, k), np.int32)
        back = np.zeros((m, k), np.int32)
        cdf = np.full((m, k), NO_LAYER)
        for i, (f, b, c) in enumerate(self.sel):
            front[i, :len(f)], back[i, :len(b)], cdf[i, :len(c)] = f, b, c
            if len(c):
                front[i, len(f):], back[i, len(b):] = f[-1], b[-1]
        out["sel_front"], out["sel_back"], out["sel_cdf"] = front, back, cdf
        fres = np.zeros((m, k, 4))               # weight, ior (0: constant), white, black
        fres_on = np.zeros(m, bool)
        for i, layers in self.sel_fresnel.items():
            fres[i, :len(layers)] = layers
            fres_on[i] = True
        out["sel_fresnel"], out["sel_fresnel_on"] = fres, fres_on
        out["textures"] = self.textures
        out["any_opacity"] = bool((out["opacity"] < 1).any() or "opacity" in self.textures)
        out["any_fog"] = bool(out["fog"].max() > 0) if m else False
        return out

    def channels(self) -> set[int]:
        """Map channels that some material's textures read."""
        return set().union(*(t.channels for d in self.textures.values() for t in d.values()))


def _fresnel_cdf(layers: np.ndarray, cos_o: np.ndarray) -> np.ndarray:
    """Per-hit layer cdf of BRDFLayered stacks whose layers' transparency is a TexFresnel
    (``layers`` (N, K, 4): weight, ior, white, black; ``cos_o`` (N,) at the hit). Computed layer
    by layer on columns (K is small): the running product and sum in the order of cumprod/cumsum."""
    from .bsdf import fresnel_dielectric
    c = np.clip(cos_o, 0.0, 1.0)
    cdf = np.empty(layers.shape[:2])
    left = total = None
    for j in range(layers.shape[1]):
        wt, ior, white, black = (layers[:, j, i] for i in range(4))
        f = fresnel_dielectric(c, np.where(ior > 0, ior, 1.0))
        trans = np.where(ior > 0, white * (1.0 - f) + black * f, 0.0)
        w = np.clip(wt * (1.0 - trans), 0.0, 1.0)
        total = w if total is None else total + w * left
        cdf[:, j] = total
        left = 1.0 - w if left is None else left * (1.0 - w)
    return cdf


def select(mat: dict[str, Any], mid: np.ndarray, front: np.ndarray, u: np.ndarray,
           cos_o: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Resolve selector materials (Mtl2Sided, BRDFLayered) per hit: (material ids, absorbed mask).
    ``u`` (N,) uniform numbers; nested selectors reuse it rescaled. ``cos_o`` (N,), the cosine
    between the outgoing direction and the normal, is needed by Fresnel-weighted layers.
    Only the hits on selectors are gathered, once; each level then works on those still on one."""
    kind = mat["kind"]
    absorbed = np.zeros(len(mid), bool)
    if not kind.any():
        return mid, absorbed
    s = np.flatnonzero(kind[mid])
    if not s.size:
        return mid, absorbed
    mid = mid.copy()
    ms, us, fs = mid[s], u[s], front[s]
    cs = np.ones(s.size) if cos_o is None else cos_o[s]
    ab = np.zeros(s.size, bool)
    cdf_all, fres_on = mat["sel_cdf"], mat["sel_fresnel_on"]
    kk = cdf_all.shape[1]
    live = np.arange(s.size)          # positions in s whose material is still a selector
    for _ in range(MAX_LAYERS):
        m = ms[live]
        cdf = np.take(cdf_all, m, axis=0)
        fr = np.flatnonzero(fres_on[m])
        if fr.size == live.size:      # every one a Fresnel-layered stack (common): no gathers by fr
            cdf = np.where(cdf == NO_LAYER, cdf, _fresnel_cdf(np.take(mat["sel_fresnel"], m, axis=0), cs[live]))
        elif fr.size:
            cf = cdf[fr]
            cdf[fr] = np.where(cf == NO_LAYER, cf, _fresnel_cdf(np.take(mat["sel_fresnel"], m[fr], axis=0), cs[live[fr]]))
        ul = us[live]
        k = np.zeros(live.size, np.int64)
        for j in range(kk):           # the layer: how many cdf entries u passes
            k += ul >= cdf[:, j]
        k = np.minimum(k, kk - 1)
        flat = cdf.reshape(-1)
        base = np.arange(live.size) * kk
        hi = flat[base + k]
        lo = np.where(k > 0, flat[base + np.maximum(k - 1, 0)], 0.0)
        ab[live] |= (ul >= hi) & (kind[m] == 2)
        width = np.where(hi - lo > 0, hi - lo, 1.0)
        us[live] = np.clip((ul - lo) / width, 0.0, 1.0 - 1e-12)
        nxt = np.where(fs[live], mat["sel_front"][m, k], mat["sel_back"][m, k])
        ms[live] = nxt
        live = live[kind[nxt] != 0]
        if not live.size:
            break
    mid[s] = ms
    absorbed[s] = ab
    return mid, absorbed


def lookup(mat: dict[str, Any], mid: np.ndarray, hits: Hits | None) -> dict[str, np.ndarray]:
    """Per-hit material values: the constant table indexed by ``mid``, overwritten by the
    textured slots of the materials that have them. Optional keys (opacity, metalness,
    refract_rough, fog, lobe, anisotropy) are present only when some material sets them."""
    out = {k: np.take(mat[k], mid, axis=0) for k in mat["hit_keys"]}   # take: faster than mat[k][mid]
    tex = mat["textures"]
    if not tex or hits is None:
        return out
    ids = np.array(sorted(set().union(*(per.keys() for per in tex.values()))), np.int64)
    cand = np.nonzero(np.isin(mid, ids))[0]
    if not cand.size:
        return out
    order = cand[np.argsort(mid[cand], kind="stable")]
    ms, starts = np.unique(mid[order], return_index=True)
    ends = np.append(starts[1:], len(order))
    for m, a, b in zip(ms.tolist(), starts, ends):
        sel = order[a:b]
        sub = hits.subset(sel)            # one UVW interpolation per material, shared by its slots
        for slot, per in tex.items():
            t = per.get(m)
            if t is None:
                continue
            v = np.asarray(t.eval(sub))[:, :3]
            if slot in _FLOAT_SLOTS:
                out[slot][sel] = np.clip(v.mean(axis=1), *_FLOAT_SLOTS[slot])
            else:
                out[slot][sel] = np.maximum(v, 0.0)
    return out


class MaterialCompiler:
    def __init__(self, scene: Scene, w: Warnings, base_dir: str = ".") -> None:
        from .textures import TextureEvaluator
        self.scene, self.w, self.m = scene, w, Materials()
        self.tex = TextureEvaluator(scene, w, base_dir)
        self.cache: dict[str, Any] = {}
        self.default_id: int | None = None
        self.in_layer = False   # compiling a BRDFLayered layer

    def _color(self, v: PluginView, name: str, fallback: Any = GREY) -> np.ndarray:
        """A colour parameter as a constant; a texture reference is evaluated to its mean."""
        ref = v.texture(name)
        if ref is not None:
            c = self.tex.color(ref)
            if c is not None:
                return c
        return v.color(name, fallback)

    def _slot(self, v: PluginView, name: str, fallback: Any, *, scalar: bool = False) -> Tex:
        """A texturable parameter as a ``Tex`` (constant when it is a plain value; the fallback,
        with the parameter reader's warning, when it cannot be evaluated)."""
        ref = v.texture(name)
        if ref is not None:
            t = self.tex.node(ref)
            if t is not None:
                return t
        if scalar:
            return Const(np.full(3, v.number(name, float(fallback))))
        return Const(v.color(name, fallback))

    def default(self) -> int:
        if self.default_id is None:
            self.default_id = self.m.add("<default grey>", diffuse=GREY)
        return self.default_id

    def grey(self, plugin: Any, why: str) -> int:
        self.w.add(UNSUPPORTED_PLUGIN, plugin, f"{plugin.type} {plugin.name}: {why}; rendered as grey diffuse (0.5)")
        return self.m.add(plugin.name, diffuse=GREY)

    def resolve(self, ref: Any, depth: int = 0) -> Any:
        """A material id, or ('multi', ids_list, [material ids]) for MtlMulti."""
        if isinstance(ref, OutputRef):
            ref = PluginRef(ref.plugin)
        if not isinstance(ref, PluginRef) or ref.name not in self.scene or depth > 16:
            return self.default()
        if ref.name in self.cache:
            return self.cache[ref.name]
        p = self.scene[ref.name]
        out = self._compile(p, depth)
        self.cache[ref.name] = out
        return out

    def _single(self, ref: Any, depth: int) -> int:
        r = self.resolve(ref, depth + 1) if ref is not None else self.default()
        return r if isinstance(r, int) else r[2][0]

    def _compile(self, p: Any, depth: int) -> Any:
        t, w, v = p.type, self.w, self.w.view(p)
        if t == "MtlSingleBRDF":
            return self.resolve(v.value("brdf"), depth + 1)
        if t == "Mtl2Sided":
            front = self._single(v.value("front"), depth)
            back_ref = v.value("back")
            back = self._single(back_ref, depth) if back_ref is not None else front
            tr = float(np.clip(self._color(v, "translucency_tex", (0, 0, 0)).mean()
                               * v.number("translucency_tex_mult", 1.0)
                               if "translucency_tex" in p
                               else self._color(v, "translucency", (0, 0, 0)).mean(), 0.0, 1.0))
            if tr > 0:
                w.add(APPROXIMATED, p, f"Mtl2Sided {p.name}: translucency {tr:.3g} rendered as a stochastic swap of "
                      "the front and back materials (no light transport through the surface)")
            if back == front and tr == 0:
                return front
            if tr > 0:
                return self.m.add_selector(p.name, 1, [front, back], [back, front], [1.0 - tr, 1.0])
            return self.m.add_selector(p.name, 1, [front], [back], [1.0])
        if t in ("MtlRenderStats", "MtlWrapper", "MtlRoundEdges", "BRDFBump", "MtlOverride"):
            w.add(APPROXIMATED, p, f"{t} {p.name}: its effect is ignored; rendering its base material")
            return self.resolve(v.value("base_mtl") or v.value("base_brdf"), depth + 1)
        if t == "MtlMulti":
            mtls = v.elements("mtls_list")
            ids = v.value("ids_list")
            ids = list(range(len(mtls))) if ids is None else [int(i) for i in np.asarray(ids).reshape(-1)]
            sub = []
            for m in mtls:
                r = self.resolve(m, depth + 1)
                sub.append(r if isinstance(r, int) else self.default())
            if not sub:
                return self.grey(p, "empty mtls_list")
            return ("multi", ids, sub)
        if t == "BRDFLayered":
            return self._layered(v, depth)
        if t == "BRDFDiffuse":
            if p.get("color_tex") is not None:   # Maya exports put the colour here
                k = v.number("color_tex_mult", 1.0)
                diffuse = func(lambda x: x * k, self._slot(v, "color_tex", GREY))
            else:
                diffuse = self._slot(v, "color", GREY)
            tr = self._slot(v, "transparency", (0, 0, 0))
            opacity = func(lambda x: 1.0 - x, tr)
            return self.m.add(p.name, diffuse=diffuse.mean[:3], opacity=float(opacity.mean[:3].mean()),
                              textures={"diffuse": diffuse, "opacity": opacity})
        if t in ("BRDFMirror", "BRDFGlass") and not self.in_layer and ("transparency_tex" in p or self._const_transparency(PluginRef(p.name)) > 0):
            w.add(APPROXIMATED, p, f"{t} {p.name}: transparency is rendered only as a BRDFLayered layer's "
                  "transparency")
        if t == "BRDFMirror":
            refl = self._slot(v, "color", (1, 1, 1))
            return self.m.add(p.name, reflect=refl.mean[:3], textures={"reflect": refl})
        if t == "BRDFGlass":
            refr = self._slot(v, "color", (1, 1, 1))
            return self.m.add(p.name, reflect=(1, 1, 1), fresnel=True, refract=refr.mean[:3],
                              fresnel_ior=v.number("ior", 1.55), refract_ior=v.number("ior", 1.55),
                              textures={"refract": refr})
        if t == "BRDFGlassGlossy":    # glass with GGX reflection and refraction of roughness 1 - glossiness
            refr = self._slot(v, "color", (1, 1, 1))
            ior = v.number("ior", 1.55)
            rough = 1.0 - float(np.clip(v.number("glossiness", 0.8), 0.0, 1.0))
            if "glossiness_tex" in p or "ior_tex" in p:
                w.add(UNSUPPORTED_PARAMETER, p, f"BRDFGlassGlossy {p.name}: glossiness_tex / ior_tex are not "
                      "rendered; using the plain values")
            return self.m.add(p.name, reflect=(1, 1, 1), fresnel=True, refract=refr.mean[:3], fresnel_ior=ior,
                              refract_ior=ior, roughness=rough, refract_rough=rough, textures={"refract": refr})
        if t == "BRDFLight":
            k = v.number("colorMultiplier", 1.0)
            emis = func(lambda x: x * k, self._slot(v, "color", (0, 0, 0)))
            w.add(APPROXIMATED, p, f"BRDFLight {p.name}: emission is found only by camera/BSDF rays (not "
                  "light-sampled)")
            return self.m.add(p.name, emission=emis.mean[:3], textures={"emission": emis})
        if t == "BRDFVRayMtl":
            return self._vraymtl(v)
        return self.grey(p, f"material type {t} is not supported")

    def _layered(self, v: PluginView, depth: int) -> int:
        w, p = self.w, v.plugin
        brdfs = v.elements("brdfs")
        if not brdfs:
            return self.default()
        weights = v.elements("weights")
        ids, probs, left = [], [], 1.0
        fres: list[tuple[float, float, float, float]] = []
        for i, b in enumerate(brdfs[:MAX_LAYERS]):
            wt = 1.0
            if i < len(weights):
                node = self.tex.node(weights[i])
                if node is None:
                    w.add(BAD_VALUE, p, f"BRDFLayered {p.name}: weight {i} cannot be evaluated; using 1", "weights")
                else:
                    if not node.const:
                        w.add(APPROXIMATED, p, f"BRDFLayered {p.name}: textured weight {i} rendered as its mean",
                              "weights")
                    wt = float(np.clip(node.mean[:3].mean(), 0.0, 1.0))
            self.in_layer = True          # its transparency is the layer's (no standalone warning)
            try:
                ids.append(self._single(b, depth))
            finally:
                self.in_layer = False
            layer = self._layer_transparency(b)
            if layer is None:               # constant (or no) transparency: folded into the weight
                fres.append((wt, 0.0, 0.0, 0.0))
            else:
                fres.append((wt, *layer))
                wt *= 1.0 - (layer[1] + layer[2]) / 2   # the cdf's constant stand-in (mean of the blend)
            probs.append(wt * left)
            left *= 1.0 - wt
        if len(brdfs) > MAX_LAYERS:
            w.add(UNSUPPORTED_PARAMETER, p, f"BRDFLayered {p.name}: only the first {MAX_LAYERS} layers are rendered",
                  "brdfs")
        w.add(APPROXIMATED, p, f"BRDFLayered {p.name}: layers chosen stochastically per hit with probability "
              "w_i * (1 - transparency_i) * prod_{j<i}(1 - ...) (first listed on top, missing weights 1; "
              "a TexFresnel transparency evaluated per hit)")
        if v.flag("additive_mode", 0):
            w.add(APPROXIMATED, p, f"BRDFLayered {p.name}: additive_mode rendered as energy conserving",
                  "additive_mode")
        if probs[0] >= 1.0 and fres[0][1] == 0:
            return ids[0]
        if any(f[1] > 0 for f in fres):
            fres = [(f[0] * (1.0 - self._const_transparency(b)), *f[1:]) if f[1] == 0 else f
                    for f, b in zip(fres, brdfs)]
        return self.m.add_selector(p.name, 2, ids, ids, list(np.cumsum(probs)), fres)

    def _const_transparency(self, ref: Any) -> float:
        """Mean constant transparency of a layer BRDF (0 when it has none or it is textured)."""
        p = referenced(self.scene, ref)
        if p is None or p.type == "BRDFVRayMtl" or "transparency" not in p or "transparency_tex" in p:
            return 0.0
        t = self.tex.color(self.w.view(p).value("transparency"))
        return float(np.clip(t.mean(), 0.0, 1.0)) if t is not None else 0.0

    def _layer_transparency(self, ref: Any) -> tuple[float, float, float] | None:
        """(ior, white, black) when a layer BRDF's transparency is a TexFresnel (view-dependent,
        evaluated per hit), else None (a constant transparency is folded into the weight by
        _const_transparency)."""
        p = referenced(self.scene, ref)
        if p is None or "transparency_tex" not in p:
            return None
        v = self.w.view(p)
        tp = v.follow("transparency_tex") if v.texture("transparency_tex") is not None else None
        if tp is None or tp.type != "TexFresnel":
            return None
        k = v.number("transparency_tex_mult", 1.0)
        tv = self.w.view(tp)
        white = self.tex.color(tv.value("white_color"))
        black = self.tex.color(tv.value("black_color"))
        white = 1.0 if white is None else float(white.mean())
        black = 0.0 if black is None else float(black.mean())
        return (max(tv.number("fresnel_ior", 1.55), 1e-3), float(np.clip(white * k, 0, 1)),
                float(np.clip(black * k, 0, 1)))

    def _vraymtl(self, v: PluginView) -> int:
        w, p = self.w, v.plugin
        diffuse = self._slot(v, "diffuse", GREY)
        reflect = self._slot(v, "reflect", (0, 0, 0))
        refract = self._slot(v, "refract", (0, 0, 0))
        use_rough = v.flag("option_use_roughness", 0)
        gloss = self._slot(v, "reflect_glossiness", 1.0, scalar=True)
        rgloss = self._slot(v, "refract_glossiness", 1.0, scalar=True)
        rough = gloss if use_rough else func(lambda x: 1.0 - x, gloss)
        rrough = rgloss if use_rough else func(lambda x: 1.0 - x, rgloss)
        opacity = self._slot(v, "opacity", 1.0, scalar=True)
        metal = self._slot(v, "metalness", 0.0, scalar=True)
        ior = v.number("refract_ior", 1.6)
        f_ior = ior if v.flag("fresnel_ior_lock", 1) else v.number("fresnel_ior", 1.6)
        fresnel = v.flag("fresnel", 0)
        has_refl = reflect.mean[:3].max() > 0 or not reflect.const
        has_refr = refract.mean[:3].max() > 0 or not refract.const
        bt = v.integer("brdf_type", 4)
        if bt not in LOBES:
            if has_refl:
                w.add(APPROXIMATED, p, f"BRDFVRayMtl {p.name}: brdf_type {bt} rendered as GGX (type 4)", "brdf_type")
            bt = 4
        if has_refl and bt == 2:
            w.add(APPROXIMATED, p, f"BRDFVRayMtl {p.name}: Ward (brdf_type 2) uses V-Ray's distribution and glossiness "
                  "mapping with vrtools' energy-bounded normalisation (V-Ray's exact normalisation differs)",
                  "brdf_type")
        if has_refl and bt == 4 and abs(v.number("gtr_gamma", 2.0) - 2.0) > 1e-3:
            w.add(APPROXIMATED, p, f"BRDFVRayMtl {p.name}: gtr_gamma {v.number('gtr_gamma', 2.0):g} rendered as 2 "
                  "(GGX)", "gtr_gamma")
        if has_refr and rrough.mean[0] > 1e-3 and bt != 4:
            w.add(APPROXIMATED, p, f"BRDFVRayMtl {p.name}: glossy refraction uses GGX whatever brdf_type", "brdf_type")
        fog = np.zeros(3)
        if has_refr:
            fc = self._color(v, "fog_color", (1, 1, 1))
            if "fog_color_tex" in p:
                w.add(UNSUPPORTED_PARAMETER, p, f"BRDFVRayMtl {p.name}: fog_color_tex is not rendered; using "
                      "fog_color", "fog_color_tex")
            if not np.allclose(fc, 1.0):
                depth = max(v.number("fog_depth", 1.0), 1e-12)
                fog = -np.log(np.clip(fc, 1e-6, 1.0)) * max(v.number("fog_mult", 1.0), 0.0) / depth
                if v.number("fog_bias", 0.0) != 0.0:
                    w.add(UNSUPPORTED_PARAMETER, p, f"BRDFVRayMtl {p.name}: fog_bias is not rendered", "fog_bias")
                if v.flag("fog_unit_scale_on", 1):
                    w.add(UNSUPPORTED_PARAMETER, p, f"BRDFVRayMtl {p.name}: fog distances are in scene units "
                          "(fog_unit_scale_on not applied)", "fog_unit_scale_on")
        aniso = self._slot(v, "anisotropy", 0.0, scalar=True)
        aniso_rot = self._slot(v, "anisotropy_rotation", 0.0, scalar=True)
        if has_refl and (aniso.mean[0] != 0.0 or not aniso.const):
            if bt != 4:
                w.add(APPROXIMATED, p, f"BRDFVRayMtl {p.name}: anisotropy is rendered for GGX only (brdf_type {bt} is "
                      "isotropic)", "anisotropy")
            if v.integer("anisotropy_derivation", 0) != 0:
                w.add(APPROXIMATED, p, f"BRDFVRayMtl {p.name}: anisotropy_derivation 1 (uvw generator) rendered with "
                      "the local object axis", "anisotropy_derivation")
        if v.integer("opacity_mode", 0) == 1:
            w.add(APPROXIMATED, p, f"BRDFVRayMtl {p.name}: opacity_mode clip rendered as stochastic", "opacity_mode")
        if v.integer("opacity_source", 0) == 1:
            w.add(APPROXIMATED, p, f"BRDFVRayMtl {p.name}: coloured opacity (opacity_source 1) rendered with the grey "
                  "'opacity'", "opacity_source")
        if v.flag("translucency", 0):
            w.add(UNSUPPORTED_PARAMETER, p, f"BRDFVRayMtl {p.name}: translucency is not rendered", "translucency")
        return self.m.add(p.name, diffuse=diffuse.mean[:3], reflect=reflect.mean[:3], refract=refract.mean[:3],
                          roughness=float(rough.mean[:3].mean()), fresnel=fresnel, fresnel_ior=f_ior,
                          refract_ior=ior, opacity=float(opacity.mean[:3].mean()),
                          metalness=float(metal.mean[:3].mean()), refract_rough=float(rrough.mean[:3].mean()),
                          fog=fog, lobe=bt, aniso=float(aniso.mean[0]) if bt == 4 else 0.0,
                          aniso_rot=float(aniso_rot.mean[0]), aniso_axis=v.integer("anisotropy_axis", 2),
                          textures={"diffuse": diffuse, "reflect": reflect, "refract": refract, "roughness": rough,
                                    "refract_rough": rrough, "opacity": opacity, "metalness": metal,
                                    "aniso": aniso if bt == 4 else None, "aniso_rot": aniso_rot})
