"""Wavefront path tracer: every path in flight advances one bounce per step, in NumPy arrays; new
camera paths fill the slots of finished ones (path regeneration), so the arrays stay wide.

Next-event estimation with multiple importance sampling (power heuristic) against BSDF sampling,
Russian roulette after 3 bounces, offsets scaled to the hit's magnitude, non-finite values guarded.

Shading per hit: selector materials resolved (Mtl2Sided by side, BRDFLayered by weight), per-hit
material values with textures evaluated over the hits' UVW (materials.lookup), then:
opacity < 1 continues the path unshaded with probability 1 - opacity (camera, BSDF and shadow
rays alike: shadow rays pass such surfaces stochastically); refraction is sharp or GGX
transmission (not light-sampled, so light hits after it take MIS weight 1); a path refracted
into a front face carries that material's fog coefficient and is attenuated by Beer's law up to
its next surface until it refracts out through a back face (one medium at a time: nested
dielectrics take the innermost entered; a light hit inside the medium is attenuated over the
distance to the next surface, not to the light). The AOVs record the first hit that is not
passed through; depth is measured from the camera.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import Any

import numpy as np

from .accel import SPLIT, Accel
from .bsdf import (DELTA_ROUGHNESS, INV_PI, aniso_tangent, cosine_sample_world, dot, finite3, ggx_transmit_sample,
                   glossy_eval, glossy_sample, layer_weights, max3, mean3, normalize, reflect, refract, rows)
from .compile import CompiledScene
from .film import pixel_slice
from .lights import LightSet
from .materials import lookup, select
from .sequence import (BSDF, LIGHT, MAX_BOUNCES, OPACITY, ROULETTE, SELECT, SHADOW, SHADOW_LAYERS,
                       GeneratorSampler)
from .textures import Hits

EPS_REL = 1e-5


@dataclass
class PassStats:
    nonfinite: int = 0
    paths: int = 0


class Tracer:
    def __init__(self, cs: CompiledScene, *, max_depth: int = 64, rr_depth: int = 3, threaded: bool = False) -> None:
        """``threaded``: ``trace`` is called from several threads at once, so embree queries are not
        split over threads again (measured: splitting them then costs ~30%)."""
        self.cs = cs
        self.accel = Accel(cs.tri, split=None if threaded else SPLIT)
        # triangle corners as contiguous (T, 3) columns: gathering them is cheaper than strided (T, 3, 3) rows
        self.v0, self.v1, self.v2 = (np.ascontiguousarray(cs.tri[:, i]) for i in range(3))
        self.lights = LightSet(cs.lights)
        if threaded and self.lights.mesh_accel is not None:
            self.lights.mesh_accel.split = None
        self.max_depth = max_depth
        self.rr_depth = rr_depth
        lo, hi = cs.bbox
        pts = [lo, hi]
        for L in cs.lights:
            if L.kind in ("rect", "sphere", "mesh"):   # mesh: radius bounds its triangles
                r = L.radius + np.abs(L.axes[:, 0]).sum() + np.abs(L.axes[:, 1]).sum() if L.kind == "rect" else L.radius
                pts += [L.position - r, L.position + r]
        self.lo = np.min(pts, axis=0)
        self.hi = np.max(pts, axis=0)
        self.margin = 1e-3 * max(float(np.linalg.norm(self.hi - self.lo)), 1e-300)
        self.dome_visible = self.lights.dome is not None and not self.lights.dome.invisible
        # camera rays that escape to a visible dome with affect_alpha on are opaque in the alpha
        self.dome_alpha = self.dome_visible and bool(self.lights.dome.affect_alpha)
        if cs.tri_fog is not None:   # per-triangle VolumeFog rows as ids into their few distinct rows
            tab, fid = np.unique(cs.tri_fog, axis=0, return_inverse=True)
            self.fog_id, self.fog_tab, self.fog_on = fid.reshape(-1).astype(np.int32), tab, max3(tab) > 0

    def warm(self) -> None:
        """Build every BVH now (embree builds one on its first query), e.g. before worker processes
        are forked, so that they share it instead of each building its own."""
        for accel in (self.accel, self.lights.mesh_accel):
            if accel is not None:
                accel.build()

    def _advance(self, o: np.ndarray, d: np.ndarray) -> np.ndarray:
        """Move far camera origins up to the scene's bounds (in float64) before the float32 trace."""
        tn = tf = None
        with np.errstate(divide="ignore", invalid="ignore"):
            for i in range(3):   # slab test per axis on columns; fmax/fmin skip NaN like nanmax/nanmin
                inv = 1.0 / d[:, i]
                t1 = (self.lo[i] - o[:, i]) * inv
                t2 = (self.hi[i] - o[:, i]) * inv
                near, far = np.minimum(t1, t2), np.maximum(t1, t2)
                tn = near if tn is None else np.fmax(tn, near)
                tf = far if tf is None else np.fmin(tf, far)
        t0 = np.maximum(np.where((tn > 0) & (tn <= tf), tn - self.margin, 0.0), 0.0)
        if not t0.any():     # the camera is inside the bounds
            return o
        return o + t0[:, None] * d

    def _visible(self, org: np.ndarray, wi: np.ndarray, tmax: np.ndarray, sampler: Any, keys: np.ndarray,
                 depth: np.ndarray) -> np.ndarray:
        """Shadow-ray visibility (N,) 0 or 1 over [0, tmax). Surfaces of opacity < 1 let the ray
        through with probability 1 - opacity (stochastic transmittance, up to 32 such layers); the
        random numbers of layer i are the ``SHADOW + 2 i`` dimensions of the paths ``keys`` at
        bounce ``depth``."""
        blocked = self.accel.occluded(org, wi, tmax)
        vis = (~blocked).astype(np.float64)
        mat = self.cs.materials
        if not mat["any_opacity"] or not blocked.any():
            return vis
        act = np.nonzero(blocked)[0]
        o, dd, tm = org[act], wi[act], tmax[act]
        for layer in range(SHADOW_LAYERS):
            prim, bu, bv, t = self.accel.intersect(o, dd)
            hit = (prim >= 0) & (t < tm)
            vis[act[~hit]] = 1.0
            h = np.nonzero(hit)[0]
            if not h.size:
                break
            act, o, dd, tm = act[h], o[h], dd[h], tm[h]
            prim, bu, bv, t = prim[h], bu[h], bv[h], t[h]
            front = dot(self.cs.ng[prim], -dd) > 0
            u = sampler.uniform(keys[act], depth[act], SHADOW + 2 * layer, 2)
            mid, absorbed = select(mat, self.cs.tri_mat[prim], front, u[:, 0], np.abs(dot(self.cs.ng[prim], dd)))
            sh = lookup(mat, mid, Hits(prim, bu, bv, self.cs.uvw) if mat["textures"] else None)
            go = ~absorbed & (u[:, 1] >= sh["opacity"])
            if not go.any():
                break
            act, o, dd, tm, t, prim = act[go], o[go], dd[go], tm[go], t[go], prim[go]
            p = o + t[:, None] * dd
            eps = EPS_REL * np.maximum(max3(np.abs(p)), self.cs.tri_mag[prim]) + 1e-300
            o = p + dd * eps[:, None]
            tm = tm - t - eps
        return vis

    def _hit_lights(self, o: np.ndarray, d: np.ndarray, t: np.ndarray, cam: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``LightSet.hit`` over a wave that may mix camera rays (which skip invisible lights)
        with bounce rays: one call when the distinction does not matter, else one per group."""
        ls = self.lights
        parts = _by_camera(np.arange(len(o)), cam)
        if len(parts) < 2 or not ls.camera_hides:
            return ls.hit(o, d, t, bool(parts) and parts[0][1])
        tl, le, lp = np.empty(len(o)), np.empty((len(o), 3)), np.empty(len(o))
        for sub, camera in parts:
            tl[sub], le[sub], lp[sub] = ls.hit(rows(o, sub), rows(d, sub), t[sub], camera)
        return tl, le, lp

    def trace(self, px: np.ndarray, py: np.ndarray, sampler: Any, stats: PassStats,
              aov: dict[str, np.ndarray] | None = None, camera_u: np.ndarray | None = None,
              wave: int | None = None) -> np.ndarray:
        """Radiance of one path per pixel; with ``aov`` also the first hit's albedo (diffuse colour),
        shading normal (facing the camera), distance along the camera ray, alpha, hit flag and
        transparent-background radiance, written per ray (see parallel.AOV_CHANNELS; nothing where
        the camera ray escapes). ``sampler`` gives each path's random numbers by its index in the
        batch and its bounce (sequence.Sampler: the same numbers whatever else is in the batch; a
        NumPy Generator is accepted too). ``wave``: at most this many paths in flight; new
        camera paths start whenever half the slots are free (path regeneration), so the arrays
        stay wide (and cache-sized) while a call traces many more samples, and the few-path tail
        of the last bounces is paid once per call instead of once per wave. ``camera_u`` (n, 2) pixel
        positions in [0, 1)^2, or (n, 4) with the lens positions (depth of field) after them."""
        cs, ls, mat = self.cs, self.lights, self.cs.materials
        if isinstance(sampler, np.random.Generator):
            sampler = GeneratorSampler(sampler)
        n = len(px)
        stats.paths += n
        u_cam = sampler.uniform(np.arange(n), MAX_BOUNCES - 1, 0, 4) if camera_u is None else camera_u
        width = n if wave is None else max(1, min(n, wave))
        out = np.zeros((n, 3))
        sel_on = bool(mat["kind"].any())
        tex_on = bool(mat["textures"])
        opacity_on = bool(mat["any_opacity"])
        fog_on = bool(mat["any_fog"]) or cs.tri_fog is not None
        aniso_on = bool(mat["any_aniso"]) and cs.obj_axes is not None
        # paths in flight: sample index, ray, throughput, specular flag and pdf of the last bounce,
        # medium absorption, AOV state (first opaque hit still ahead, camera distance), bounce count
        idx = np.zeros(0, np.int64)
        o = d = beta = np.zeros((0, 3))
        spec = np.zeros(0, bool)
        pdf_prev = np.zeros(0)
        sigma = np.zeros((0, 3)) if fog_on else None
        aov_wait = np.zeros(0, bool)
        aov_t = np.zeros(0)
        depth = np.zeros(0, np.int64)
        started = 0
        clip_on = cs.camera.clip is not None
        dome_mask = cs.camera.projection == "domemaster"
        far_left = np.zeros(0)          # camera paths: distance left to the far clipping plane
        while True:
            if started < n and 2 * idx.size <= width:   # start camera paths in the free slots
                new = np.arange(started, min(n, started + width - idx.size))
                started += new.size
                lens_u = u_cam[new, 2:4] if u_cam.shape[1] >= 4 else sampler.uniform(new, MAX_BOUNCES - 1, 2, 2)
                o_c, d_c = cs.camera.generate(px[new].astype(np.float64), py[new].astype(np.float64),
                                              u_cam[new, :2], lens_u)
                if dome_mask:   # outside the Domemaster circle: no ray, nothing in any layer
                    inside = cs.camera.inside(px[new] + u_cam[new, 0], py[new] + u_cam[new, 1])
                    if not inside.all():
                        new, o_c, d_c = new[inside], o_c[inside], d_c[inside]
                b = new.size
                if clip_on:   # RenderView clipping: start at the near plane, stop at the far one
                    t_near, t_far = cs.camera.clip_distances(d_c)
                    o_n = o_c + t_near[:, None] * d_c
                    o_a = self._advance(o_n, d_c)
                    far_left = np.concatenate([far_left, t_far - t_near - np.sqrt(dot(o_a - o_n, o_a - o_n))])
                else:
                    o_a = self._advance(o_c, d_c)
                idx, o, d = np.concatenate([idx, new]), np.concatenate([o, o_a]), np.concatenate([d, d_c])
                beta = np.concatenate([beta, np.ones((b, 3))])
                spec, pdf_prev = np.concatenate([spec, np.ones(b, bool)]), np.concatenate([pdf_prev, np.zeros(b)])
                if fog_on:
                    sigma = np.concatenate([sigma, np.zeros((b, 3))])
                aov_wait = np.concatenate([aov_wait, np.full(b, aov is not None)])
                aov_t = np.concatenate([aov_t, np.sqrt(dot(o_a - o_c, o_a - o_c)) if aov is not None else np.zeros(b)])
                depth = np.concatenate([depth, np.zeros(b, np.int64)])
            if not idx.size:
                break
            cam = depth == 0
            prim, bu, bv, t = self.accel.intersect(o, d)
            if clip_on:   # camera rays see nothing beyond the far plane
                beyond = cam & (t > far_left)
                prim = np.where(beyond, -1, prim)
                t = np.where(beyond, np.inf, t)
            if fog_on:   # Beer's law up to the next surface
                beta = beta * np.exp(-sigma * np.where(prim >= 0, t, 0.0)[:, None])
            # area lights in front of the surface
            tl, le, lpdf = self._hit_lights(o, d, t, cam)
            hl = np.isfinite(tl)
            hli = np.flatnonzero(hl)
            if hli.size:
                w = _mis(spec[hli], pdf_prev[hli], lpdf[hli])
                out[idx[hli]] += rows(beta, hli) * rows(le, hli) * w[:, None]
                if aov is not None:     # a visible light seen first: opaque, at its distance
                    lw = hli[aov_wait[hli]]
                    if lw.size:
                        aov["alpha"][idx[lw], 0] = 1.0
                        aov["hit"][idx[lw], 0] = 1.0
                        aov["depth"][idx[lw], 0] = aov_t[lw] + tl[lw]
            escaped = np.flatnonzero((prim < 0) & ~hl)
            bg_rows = bg_before = None
            if aov is not None and escaped.size:   # the first hit is the background
                bg_rows = idx[escaped[aov_wait[escaped]]]
                if self.dome_alpha:
                    aov["alpha"][bg_rows, 0] = 1.0
                    bg_rows = None
                elif bg_rows.size:
                    bg_before = out[bg_rows]
            for miss, camera in _by_camera(escaped, cam[escaped]):
                # dome / SettingsEnvironment / sun disks; camera rays see the background
                d_m, beta_m = rows(d, miss), rows(beta, miss)
                le_e, epdf = ls.env(d_m, camera, None if camera else spec[miss])
                if le_e.any():   # nothing to add from a black environment
                    w = _mis(spec[miss], pdf_prev[miss], epdf)
                    out[idx[miss]] += beta_m * le_e * w[:, None]
                spec_env = getattr(cs.environment, "reflect", None)
                if ls.dome is None and spec_env is not None and not camera:
                    # no dome (GI off): reflection/refraction rays still see the environment; it is
                    # not light-sampled, so the BSDF sample takes it all
                    out[idx[miss]] += beta_m * spec_env.radiance(d_m)
                bg_env = getattr(cs.environment, "bg", None)
                if camera and not self.dome_visible and bg_env is not None:
                    out[idx[miss]] += bg_env.radiance(d_m)
                elif camera and not self.dome_visible and cs.background.max() > 0:
                    out[idx[miss]] += cs.background
            if bg_rows is not None and bg_rows.size:   # what the transparent background added
                aov["background"][bg_rows] += out[bg_rows] - bg_before
            keep = np.nonzero((prim >= 0) & ~hl)[0]
            idx, prim, bu, bv, d, beta = idx[keep], prim[keep], bu[keep], bv[keep], rows(d, keep), rows(beta, keep)
            spec, pdf_prev = spec[keep], pdf_prev[keep]
            aov_wait, aov_t = aov_wait[keep], aov_t[keep] + t[keep]
            depth = depth[keep]
            if clip_on:
                far_left = far_left[keep] - t[keep]
            if fog_on:
                sigma = sigma[keep]
            if not keep.size:
                o = np.zeros((0, 3))
                continue
            m = len(idx)
            b0 = 1.0 - bu - bv
            p = (b0[:, None] * rows(self.v0, prim) + bu[:, None] * rows(self.v1, prim)
                 + bv[:, None] * rows(self.v2, prim))
            eps = EPS_REL * np.maximum(max3(np.abs(p)), cs.tri_mag[prim]) + 1e-300
            wo = -d
            ng = rows(cs.ng, prim)
            cg = dot(ng, wo)
            front = cg > 0
            sgn = 2.0 * front - 1.0          # +-1 (arithmetic: np.where mispredicts on mixed masks)
            ngf = ng * sgn[:, None]
            if cs.ns is not None:
                sn = np.take(cs.ns, prim, axis=0)   # take: faster than fancy indexing of (T, 3, 3)
                ns = normalize(b0[:, None] * sn[:, 0] + bu[:, None] * sn[:, 1] + bv[:, None] * sn[:, 2])
                nsf = ns * sgn[:, None]
                bad = dot(nsf, wo) <= 1e-6
                nsf[bad] = ngf[bad]
            else:
                nsf = ngf
            live = (cg != 0) & finite3(p)
            mid = cs.tri_mat[prim]
            if sel_on:      # Mtl2Sided by side, BRDFLayered by weight
                mid, absorbed = select(mat, mid, front, sampler.uniform(idx, depth, SELECT)[:, 0], np.abs(cg))
                live &= ~absorbed
            sh = lookup(mat, mid, Hits(prim, bu, bv, cs.uvw) if tex_on else None)
            if cs.tri_fog is not None:   # a Node's volume (VolumeFog) replaces its material's fog
                fid = self.fog_id[prim]     # a gather from a small table, not from (T, 3) rows
                sh["fog"] = np.where(self.fog_on[fid][:, None], rows(self.fog_tab, fid),
                                     sh.get("fog", np.zeros((m, 3))))
            through = np.zeros(m, bool)
            if opacity_on:  # stochastic opacity: continue unshaded with probability 1 - opacity
                through = live & (sampler.uniform(idx, depth, OPACITY)[:, 0] >= sh["opacity"])
            shade = live & ~through
            if aov is not None and aov_wait.any():   # the first hit that is not passed through
                wa = np.nonzero(aov_wait & ~through)[0]
                at = pixel_slice(idx[wa])          # a slice when these are consecutive paths
                aov["albedo"][at] = rows(sh["diffuse"], wa)
                aov["normal"][at] = rows(nsf, wa)
                aov["depth"][at, 0] = aov_t[wa]
                aov["alpha"][at, 0] = 1.0
                aov["hit"][at, 0] = 1.0
                aov_wait = aov_wait & through
            emis = sh["emission"]
            if emis.max() > 0:
                out[idx] += beta * emis * shade[:, None]
            cos_o = np.clip(dot(nsf, wo), 0.0, 1.0)
            wr, wt, wd = layer_weights(sh, cos_o, front)
            rough = sh["roughness"]
            lobes = sh.get("lobe")           # None: every glossy lobe is GGX
            glossy = rough > DELTA_ROUGHNESS
            an = tan = None
            if aniso_on:    # anisotropic GGX about n x (object axis), turned by anisotropy_rotation
                ggx = (sh["lobe"] == 4) if "lobe" in sh else np.ones(m, bool)
                act = np.nonzero(glossy & ggx & (sh["aniso"] != 0))[0]
                if act.size:
                    axes, place = cs.obj_axes
                    an = np.zeros(m)
                    an[act] = sh["aniso"][act]
                    tan = np.zeros((m, 3))
                    tan[act] = aniso_tangent(nsf[act], axes[place[prim[act]], :, sh["aniso_axis"][act]],
                                             sh["aniso_rot"][act])
            pr, pt, pd = mean3(wr), mean3(wt), mean3(wd)
            pd_s = pd if cs.gi else np.zeros(m)
            tot = pr + pt + pd_s
            inv_tot = np.where(tot > 0, 1.0 / np.where(tot > 0, tot, 1.0), 0.0)
            qr, qt, qd = pr * inv_tot, pt * inv_tot, pd_s * inv_tot

            def bsdf(sel: np.ndarray | slice, wi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
                """BSDF x cosine and the sampling pdf of directions wi at the hits ``sel``
                (0 below the geometric or the shading surface)."""
                ns_s = rows(nsf, sel)
                ci = dot(ns_s, wi)
                ok = (dot(rows(ngf, sel), wi) > 0) & (ci > 0)
                cw = ci * ok                     # the cosine where wi is valid, else 0 (ci is finite)
                f = rows(wd, sel) * INV_PI
                pdf = qd[sel] * cw * INV_PI
                g = glossy[sel]
                gi = np.flatnonzero(g)
                if gi.size > 0.75 * g.size:     # (nearly) all glossy: evaluate every row
                    fg, pg = glossy_eval(None if lobes is None else lobes[sel], rows(wo, sel), wi, ns_s, rough[sel],
                                         None if an is None else an[sel], None if tan is None else rows(tan, sel))
                elif gi.size:                   # only the glossy rows (the rest are masked out below)
                    sg = gi if isinstance(sel, slice) else sel[gi]
                    fg, pg = np.zeros(g.size), np.zeros(g.size)
                    fg[gi], pg[gi] = glossy_eval(None if lobes is None else lobes[sg], rows(wo, sg), rows(wi, gi),
                                                 rows(ns_s, gi), rough[sg], None if an is None else an[sg],
                                                 None if tan is None else rows(tan, sg))
                if gi.size:
                    f = np.where(ok[:, None], f + np.where(g, fg, 0.0)[:, None] * rows(wr, sel), 0.0)
                    pdf = pdf + np.where(g & ok, qr[sel] * pg, 0.0)
                return f * cw[:, None], pdf

            # next-event estimation
            smooth = shade & ((pd > 0) | (glossy & (pr > 0)))
            sel = np.nonzero(smooth)[0]
            if sel.size and ls.n:
                wi, dist, li, lp, ldelta = ls.sample(rows(p, sel), sampler.uniform(idx[sel], depth[sel], LIGHT, 3))
                fc, bp = bsdf(sel, wi)
                lp = np.where(np.isfinite(lp), lp, 0.0)
                w = np.where(ldelta, 1.0, lp * lp / np.maximum(lp * lp + bp * bp, 1e-300))
                contrib = rows(beta, sel) * fc * li * (w / np.where(lp > 0, lp, np.inf))[:, None]
                ok = np.flatnonzero(max3(contrib) > 0)
                if ok.size:
                    s2 = sel[ok]
                    org = rows(p, s2) + rows(ngf, s2) * eps[s2, None]
                    tmax = np.where(np.isfinite(dist[ok]), dist[ok] * (1.0 - 1e-6) - eps[s2], 1e30)
                    vis = self._visible(org, rows(wi, ok), np.maximum(tmax, 0.0), sampler, idx[s2], depth[s2])
                    seen = np.flatnonzero(vis > 0)       # vis is 0 or 1
                    out[idx[s2[seen]]] += rows(contrib, ok[seen])
            # BSDF sampling
            u = sampler.uniform(idx, depth, BSDF, 3)
            pick = (u[:, 0] >= qr).astype(np.int8) + (u[:, 0] >= qr + qt)   # 0 reflect, 1 refract, 2 diffuse
            alive = shade & (tot > 0)
            new_d = np.zeros((m, 3))
            new_spec = np.zeros(m, bool)
            new_pdf = np.zeros(m)
            new_sigma = sigma.copy() if fog_on else None
            # diffuse and glossy reflection: continuous lobes, combined pdf
            cont = alive & ((pick == 2) | ((pick == 0) & glossy))
            c: np.ndarray | slice = np.nonzero(cont)[0]
            if c.size:
                if c.size == m:      # every hit (common): views instead of gathers and scatters
                    c = slice(None)
                wi = cosine_sample_world(u[c, 1], u[c, 2], rows(nsf, c))
                gl = (pick[c] == 0)
                if gl.any():
                    cg_ = np.flatnonzero(gl) if isinstance(c, slice) else c[gl]
                    wi[gl] = glossy_sample(None if lobes is None else lobes[cg_], u[cg_, 1], u[cg_, 2], wo[cg_], nsf[cg_], rough[cg_],
                                           None if an is None else an[cg_], None if tan is None else tan[cg_])
                fc, bp = bsdf(c, wi)
                good = bp > 0
                beta[c] = rows(beta, c) * (fc * np.where(good, 1.0 / np.where(good, bp, 1.0), 0.0)[:, None])
                new_d[c], new_pdf[c] = wi, bp
            # mirror reflection
            mr = np.nonzero(alive & (pick == 0) & ~glossy)[0]
            if mr.size:
                wi = reflect(wo[mr], nsf[mr])
                ok = dot(ngf[mr], wi) > 0
                beta[mr] = np.where(ok[:, None], beta[mr] * wr[mr] / qr[mr, None], 0.0)
                new_d[mr], new_spec[mr] = wi, True
            # refraction: sharp, or GGX transmission for refract_glossiness < 1 (total internal
            # reflection turns it into a reflection); light hits after it take MIS weight 1
            rf = np.nonzero(alive & (pick == 1))[0]
            if rf.size:
                ior = sh["refract_ior"][rf]
                eta = np.where(front[rf], ior, 1.0 / ior)
                rr = sh["refract_rough"][rf] if "refract_rough" in sh else np.zeros(rf.size)
                wi, tir = refract(wo[rf], nsf[rf], eta)
                wi = np.where(tir[:, None], reflect(wo[rf], nsf[rf]), wi)
                weight = np.ones(rf.size)
                gr = rr > DELTA_ROUGHNESS
                if gr.any():
                    g_wi, g_w, g_tir = ggx_transmit_sample(u[rf[gr], 1], u[rf[gr], 2], wo[rf[gr]], nsf[rf[gr]],
                                                           np.maximum(rr[gr] ** 2, 1e-4), eta[gr])
                    wi[gr], weight[gr], tir[gr] = g_wi, g_w, g_tir
                side = dot(ngf[rf], wi)
                ok = np.where(tir, side > 0, side < 0) & (weight > 0)
                beta[rf] = np.where(ok[:, None], beta[rf] * (wt[rf] / qt[rf, None]) * weight[:, None], 0.0)
                new_d[rf], new_spec[rf] = wi, True
                if fog_on:   # Beer's law medium: entered through a front face, left through a back face
                    crossed = ok & ~tir
                    new_sigma[rf[crossed & front[rf]]] = sh["fog"][rf[crossed & front[rf]]]
                    new_sigma[rf[crossed & ~front[rf]]] = 0.0
            if through.any():
                new_d[through], new_spec[through], new_pdf[through] = d[through], spec[through], pdf_prev[through]
                alive |= through
            alive &= max3(beta) > 0
            finite = finite3(beta)
            stats.nonfinite += int((alive & ~finite).sum())
            alive &= finite
            rr = depth + 1 >= self.rr_depth    # Russian roulette from the rr_depth-th bounce on
            if rr.any():
                q = np.minimum(max3(beta), 0.95)
                alive &= (sampler.uniform(idx, depth, ROULETTE)[:, 0] < q) | ~rr
                beta = beta / np.where(alive & rr, q, 1.0)[:, None]
            alive &= depth < self.max_depth
            k = np.nonzero(alive)[0]
            idx, beta, d = idx[k], rows(beta, k), rows(new_d, k)
            depth = depth[k] + 1
            if clip_on:
                far_left = far_left[k]
            spec, pdf_prev = new_spec[k], new_pdf[k]
            aov_wait, aov_t = aov_wait[k], aov_t[k]
            if fog_on:
                sigma = new_sigma[k]
            ngk = rows(ngf, k)
            side = 2.0 * (dot(ngk, d) >= 0) - 1.0
            o = rows(p, k) + ngk * (eps[k] * side)[:, None]
        bad = ~finite3(out)
        if bad.any():
            stats.nonfinite += int(bad.sum())
            out[bad] = 0.0
        return out


_TRACERS_LOCK = threading.Lock()


def shared_tracer(cs: CompiledScene, max_depth: int = 64) -> Tracer:
    """The tracer of ``cs`` at ``max_depth``, built (BVHs included) the first time and kept with the
    compiled scene: every render of it in this process -- each tile a worker renders, each render of
    a benchmark -- shares one instead of building its own (a million triangles take about 1.3 s to
    build). It is ``threaded`` (embree queries not split again), safe to trace from several threads
    at once, each counting its own rays."""
    with _TRACERS_LOCK:
        tracer = cs.tracers.get(max_depth)
        if tracer is None:
            tracer = Tracer(cs, max_depth=max_depth, threaded=True)
            tracer.warm()
            cs.tracers[max_depth] = tracer
        return tracer


def _by_camera(sub: np.ndarray, cam: np.ndarray) -> list[tuple[np.ndarray, bool]]:
    """``sub`` split into its camera rays and the others, each with its flag (empty parts left out)."""
    if not sub.size:
        return []
    if cam.all():
        return [(sub, True)]
    if not cam.any():
        return [(sub, False)]
    return [(sub[cam], True), (sub[~cam], False)]


def _mis(spec: np.ndarray, pdf_bsdf: np.ndarray, pdf_light: np.ndarray) -> np.ndarray:
    """Power-heuristic weight of a BSDF-sampled hit on an emitter (1 after specular bounces)."""
    a = pdf_bsdf * pdf_bsdf
    b = pdf_light * pdf_light
    return np.where(spec, 1.0, a / np.maximum(a + b, 1e-300))
