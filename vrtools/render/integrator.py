"""Wavefront path tracer: every path of a pass advances one bounce per step, in NumPy arrays.

Next-event estimation with multiple importance sampling (power heuristic) against BSDF sampling,
Russian roulette after 3 bounces, offsets scaled to the hit's magnitude, non-finite values guarded.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .accel import Accel
from .bsdf import (DELTA_ROUGHNESS, INV_PI, cosine_sample, dot, ggx_eval, ggx_sample_h, layer_weights,
                   normalize, reflect, refract, to_world)
from .compile import CompiledScene
from .lights import LightSet

EPS_REL = 1e-5


@dataclass
class PassStats:
    nonfinite: int = 0
    paths: int = 0


class Tracer:
    def __init__(self, cs: CompiledScene, *, max_depth: int = 64, rr_depth: int = 3) -> None:
        self.cs = cs
        self.accel = Accel(cs.tri)
        self.lights = LightSet(cs.lights)
        self.max_depth = max_depth
        self.rr_depth = rr_depth
        lo, hi = cs.bbox
        pts = [lo, hi]
        for L in cs.lights:
            if L.kind in ("rect", "sphere"):
                r = L.radius + np.abs(L.axes[:, 0]).sum() + np.abs(L.axes[:, 1]).sum() if L.kind == "rect" else L.radius
                pts += [L.position - r, L.position + r]
        self.lo = np.min(pts, axis=0)
        self.hi = np.max(pts, axis=0)
        self.margin = 1e-3 * max(float(np.linalg.norm(self.hi - self.lo)), 1e-300)
        self.dome_visible = self.lights.dome is not None and not self.lights.dome.invisible

    def _advance(self, o: np.ndarray, d: np.ndarray) -> np.ndarray:
        """Move far camera origins up to the scene's bounds (in float64) before the float32 trace."""
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / d
            t1 = (self.lo - o) * inv
            t2 = (self.hi - o) * inv
        tn = np.nanmax(np.minimum(t1, t2), axis=1)
        tf = np.nanmin(np.maximum(t1, t2), axis=1)
        t0 = np.where((tn > 0) & (tn <= tf), tn - self.margin, 0.0)
        return o + np.maximum(t0, 0.0)[:, None] * d

    def trace(self, px: np.ndarray, py: np.ndarray, rng: np.random.Generator, stats: PassStats,
              aov: dict[str, np.ndarray] | None = None, camera_u: np.ndarray | None = None) -> np.ndarray:
        """Radiance of one path per pixel; with ``aov`` also the first hit's albedo (diffuse colour),
        shading normal (facing the camera) and distance along the camera ray, written per ray
        (zero where the camera ray escapes)."""
        cs, ls, mat = self.cs, self.lights, self.cs.materials
        n = len(px)
        stats.paths += n
        u = rng.random((n, 2)) if camera_u is None else camera_u
        o, d = cs.camera.generate(px.astype(np.float64), py.astype(np.float64), u)
        o = self._advance(o, d)
        out = np.zeros((n, 3))
        idx = np.arange(n)
        beta = np.ones((n, 3))
        spec = np.ones(n, bool)
        pdf_prev = np.zeros(n)
        for depth in range(self.max_depth + 1):
            if not idx.size:
                break
            camera = depth == 0
            prim, bu, bv, t = self.accel.intersect(o, d)
            # area lights in front of the surface
            tl, le, lpdf = ls.hit(o, d, t, camera)
            hl = np.isfinite(tl)
            if hl.any():
                w = _mis(spec[hl], pdf_prev[hl], lpdf[hl])
                out[idx[hl]] += beta[hl] * le[hl] * w[:, None]
            miss = (prim < 0) & ~hl
            if miss.any():
                le_e, epdf = ls.env(d[miss], camera)
                w = _mis(spec[miss], pdf_prev[miss], epdf)
                out[idx[miss]] += beta[miss] * le_e * w[:, None]
                if camera and not self.dome_visible and cs.background.max() > 0:
                    out[idx[miss]] += cs.background
            keep = np.nonzero((prim >= 0) & ~hl)[0]
            if not keep.size:
                break
            idx, prim, bu, bv, d, beta = idx[keep], prim[keep], bu[keep], bv[keep], d[keep], beta[keep]
            m = len(idx)
            b0 = 1.0 - bu - bv
            tri = cs.tri[prim]
            p = b0[:, None] * tri[:, 0] + bu[:, None] * tri[:, 1] + bv[:, None] * tri[:, 2]
            eps = EPS_REL * np.maximum(np.abs(p).max(axis=1), cs.tri_mag[prim]) + 1e-300
            wo = -d
            ng = cs.ng[prim]
            cg = dot(ng, wo)
            front = cg > 0
            sgn = np.where(front, 1.0, -1.0)
            ngf = ng * sgn[:, None]
            if cs.ns is not None:
                sn = cs.ns[prim]
                ns = normalize(b0[:, None] * sn[:, 0] + bu[:, None] * sn[:, 1] + bv[:, None] * sn[:, 2])
                nsf = ns * sgn[:, None]
                bad = dot(nsf, wo) <= 1e-6
                nsf[bad] = ngf[bad]
            else:
                nsf = ngf
            live = (cg != 0) & np.isfinite(p).all(axis=1)
            mid = cs.tri_mat[prim]
            if camera and aov is not None:
                aov["albedo"][idx] = mat["diffuse"][mid]
                aov["normal"][idx] = nsf
                aov["depth"][idx, 0] = t[keep]
            emis = mat["emission"][mid]
            if emis.max() > 0:
                out[idx] += beta * emis
            cos_o = np.clip(dot(nsf, wo), 0.0, 1.0)
            wr, wt, wd = layer_weights(mat, mid, cos_o, front)
            rough = mat["roughness"][mid]
            glossy = rough > DELTA_ROUGHNESS
            alpha = np.maximum(rough * rough, 1e-4)
            pr, pt, pd = wr.mean(1), wt.mean(1), wd.mean(1)
            pd_s = pd if cs.gi else np.zeros(m)
            tot = pr + pt + pd_s
            inv_tot = np.where(tot > 0, 1.0 / np.where(tot > 0, tot, 1.0), 0.0)
            qr, qt, qd = pr * inv_tot, pt * inv_tot, pd_s * inv_tot

            def bsdf(sel: np.ndarray, wi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
                ci = dot(nsf[sel], wi)
                ok = (dot(ngf[sel], wi) > 0) & (ci > 0)
                f = wd[sel] * INV_PI
                pdf = qd[sel] * np.maximum(ci, 0.0) * INV_PI
                g = glossy[sel]
                if g.any():
                    fg, pg = ggx_eval(wo[sel], wi, nsf[sel], alpha[sel])
                    f = f + np.where(g, fg, 0.0)[:, None] * wr[sel]
                    pdf = pdf + np.where(g, qr[sel] * pg, 0.0)
                return np.where(ok[:, None], f * ci[:, None], 0.0), np.where(ok, pdf, 0.0)

            # next-event estimation
            smooth = live & ((pd > 0) | (glossy & (pr > 0)))
            sel = np.nonzero(smooth)[0]
            if sel.size and ls.n:
                wi, dist, li, lp, ldelta = ls.sample(p[sel], rng.random((sel.size, 3)))
                fc, bp = bsdf(sel, wi)
                lp = np.where(np.isfinite(lp), lp, 0.0)
                w = np.where(ldelta, 1.0, lp * lp / np.maximum(lp * lp + bp * bp, 1e-300))
                contrib = beta[sel] * fc * li * (w / np.where(lp > 0, lp, np.inf))[:, None]
                ok = contrib.max(axis=1) > 0
                if ok.any():
                    s2 = sel[ok]
                    org = p[s2] + ngf[s2] * eps[s2, None]
                    tmax = np.where(np.isfinite(dist[ok]), dist[ok] * (1.0 - 1e-6) - eps[s2], 1e30)
                    blocked = self.accel.occluded(org, wi[ok], np.maximum(tmax, 0.0))
                    vis = ~blocked
                    out[idx[s2[vis]]] += contrib[ok][vis]
            # BSDF sampling
            u = rng.random((m, 3))
            lobe = np.where(u[:, 0] < qr, 0, np.where(u[:, 0] < qr + qt, 1, 2))
            alive = live & (tot > 0)
            new_d = np.zeros((m, 3))
            new_spec = np.zeros(m, bool)
            new_pdf = np.zeros(m)
            # diffuse and glossy reflection: continuous lobes, combined pdf
            cont = alive & ((lobe == 2) | ((lobe == 0) & glossy))
            c = np.nonzero(cont)[0]
            if c.size:
                wi = to_world(cosine_sample(u[c, 1], u[c, 2]), nsf[c])
                gl = (lobe[c] == 0)
                if gl.any():
                    cg_ = c[gl]
                    h = to_world(ggx_sample_h(u[cg_, 1], u[cg_, 2], alpha[cg_]), nsf[cg_])
                    wi[gl] = reflect(wo[cg_], h)
                fc, bp = bsdf(c, wi)
                good = bp > 0
                beta[c] = np.where(good[:, None], beta[c] * fc / np.where(good, bp, 1.0)[:, None], 0.0)
                new_d[c], new_pdf[c] = wi, bp
            # mirror reflection
            mr = np.nonzero(alive & (lobe == 0) & ~glossy)[0]
            if mr.size:
                wi = reflect(wo[mr], nsf[mr])
                ok = dot(ngf[mr], wi) > 0
                beta[mr] = np.where(ok[:, None], beta[mr] * wr[mr] / qr[mr, None], 0.0)
                new_d[mr], new_spec[mr] = wi, True
            # sharp refraction (total internal reflection turns it into a mirror bounce)
            rf = np.nonzero(alive & (lobe == 1))[0]
            if rf.size:
                ior = mat["refract_ior"][mid[rf]]
                eta = np.where(front[rf], ior, 1.0 / ior)
                wi, tir = refract(wo[rf], nsf[rf], eta)
                wi = np.where(tir[:, None], reflect(wo[rf], nsf[rf]), wi)
                side = dot(ngf[rf], wi)
                ok = np.where(tir, side > 0, side < 0)
                beta[rf] = np.where(ok[:, None], beta[rf] * wt[rf] / qt[rf, None], 0.0)
                new_d[rf], new_spec[rf] = wi, True
            alive &= beta.max(axis=1) > 0
            finite = np.isfinite(beta).all(axis=1)
            stats.nonfinite += int((alive & ~finite).sum())
            alive &= finite
            if depth + 1 >= self.rr_depth:
                q = np.minimum(beta.max(axis=1), 0.95)
                alive &= rng.random(m) < q
                beta = beta / np.where(alive, q, 1.0)[:, None]
            k = np.nonzero(alive)[0]
            idx, beta, d = idx[k], beta[k], new_d[k]
            spec, pdf_prev = new_spec[k], new_pdf[k]
            side = np.where(dot(ngf[k], d) >= 0, 1.0, -1.0)
            o = p[k] + ngf[k] * (eps[k] * side)[:, None]
        bad = ~np.isfinite(out).all(axis=1)
        if bad.any():
            stats.nonfinite += int(bad.sum())
            out[bad] = 0.0
        return out


def _mis(spec: np.ndarray, pdf_bsdf: np.ndarray, pdf_light: np.ndarray) -> np.ndarray:
    """Power-heuristic weight of a BSDF-sampled hit on an emitter (1 after specular bounces)."""
    a = pdf_bsdf * pdf_bsdf
    b = pdf_light * pdf_light
    return np.where(spec, 1.0, a / np.maximum(a + b, 1e-300))
