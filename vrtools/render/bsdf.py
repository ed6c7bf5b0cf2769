"""Vectorised BSDF pieces: frames, Fresnel, Lambert, GGX, and BRDFVRayMtl's layer weights.

BRDFVRayMtl layering (the guide's order): reflection weight wr = reflect * F(cos_o) (F = 1 when
fresnel is off), refraction wt = (1 - wr) * refract, diffuse wd = (1 - wr) * (1 - refract) * diffuse.
Glossy reflection is GGX with alpha = roughness^2, roughness = 1 - reflect_glossiness.
"""

from __future__ import annotations

import numpy as np

INV_PI = 1.0 / np.pi
DELTA_ROUGHNESS = 1e-3


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("ij,ij->i", a, b)


def normalize(a: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(a, axis=1, keepdims=True)
    return a / np.where(n > 0, n, 1.0)


def frame(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tangent s, bitangent t with (s, t, n) orthonormal (Duff et al. 2017, branchless)."""
    sign = np.where(n[:, 2] >= 0, 1.0, -1.0)
    a = -1.0 / (sign + n[:, 2])
    b = n[:, 0] * n[:, 1] * a
    s = np.stack([1.0 + sign * n[:, 0] ** 2 * a, sign * b, -sign * n[:, 0]], axis=1)
    t = np.stack([b, sign + n[:, 1] ** 2 * a, -n[:, 1]], axis=1)
    return s, t


def to_world(local: np.ndarray, n: np.ndarray) -> np.ndarray:
    s, t = frame(n)
    return local[:, :1] * s + local[:, 1:2] * t + local[:, 2:3] * n


def cosine_sample(u1: np.ndarray, u2: np.ndarray) -> np.ndarray:
    r = np.sqrt(u1)
    phi = 2.0 * np.pi * u2
    return np.stack([r * np.cos(phi), r * np.sin(phi), np.sqrt(np.maximum(0.0, 1.0 - u1))], axis=1)


def fresnel_dielectric(cos_i: np.ndarray, eta: np.ndarray) -> np.ndarray:
    """Unpolarised Fresnel reflectance; eta = n_transmitted / n_incident; 1 under total reflection."""
    cos_i = np.clip(cos_i, 0.0, 1.0)
    sin2_t = (1.0 - cos_i ** 2) / (eta ** 2)
    tir = sin2_t >= 1.0
    cos_t = np.sqrt(np.maximum(0.0, 1.0 - sin2_t))
    rs = (cos_i - eta * cos_t) / np.maximum(cos_i + eta * cos_t, 1e-300)
    rp = (eta * cos_i - cos_t) / np.maximum(eta * cos_i + cos_t, 1e-300)
    return np.where(tir, 1.0, 0.5 * (rs ** 2 + rp ** 2))


def reflect(wo: np.ndarray, n: np.ndarray) -> np.ndarray:
    return 2.0 * dot(wo, n)[:, None] * n - wo


def refract(wo: np.ndarray, n: np.ndarray, eta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Refracted direction of wo (pointing away, n on its side) and a total-internal-reflection mask."""
    cos_i = dot(wo, n)
    sin2_t = (1.0 - cos_i ** 2) / eta ** 2
    tir = sin2_t >= 1.0
    cos_t = np.sqrt(np.maximum(0.0, 1.0 - sin2_t))
    wt = -wo / eta[:, None] + (cos_i / eta - cos_t)[:, None] * n
    return normalize(wt), tir


def ggx_d(cos_h: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    a2 = alpha ** 2
    c2 = cos_h ** 2
    den = c2 * (a2 - 1.0) + 1.0
    return np.where(cos_h > 0, a2 / (np.pi * den ** 2), 0.0)


def ggx_g1(cos: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    c = np.clip(cos, 1e-12, 1.0)
    a2 = alpha ** 2
    return 2.0 * c / (c + np.sqrt(a2 + (1.0 - a2) * c * c))


def ggx_sample_h(u1: np.ndarray, u2: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    """Half vector (local, z up) with pdf D(h) cos(theta_h)."""
    a2 = alpha ** 2
    cos2 = (1.0 - u1) / np.maximum(1.0 + (a2 - 1.0) * u1, 1e-300)
    cos_t = np.sqrt(np.clip(cos2, 0.0, 1.0))
    sin_t = np.sqrt(np.clip(1.0 - cos2, 0.0, 1.0))
    phi = 2.0 * np.pi * u2
    return np.stack([sin_t * np.cos(phi), sin_t * np.sin(phi), cos_t], axis=1)


def ggx_eval(wo: np.ndarray, wi: np.ndarray, n: np.ndarray, alpha: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """GGX reflection without the Fresnel/colour factor: (D G / (4 cos_o cos_i), pdf of wi)."""
    cos_o = dot(wo, n)
    cos_i = dot(wi, n)
    h = normalize(wo + wi)
    cos_h = dot(h, n)
    d = ggx_d(cos_h, alpha)
    ok = (cos_o > 0) & (cos_i > 0)
    g = ggx_g1(cos_o, alpha) * ggx_g1(cos_i, alpha)
    f = np.where(ok, d * g / np.maximum(4.0 * cos_o * cos_i, 1e-300), 0.0)
    pdf = np.where(ok, d * np.abs(cos_h) / np.maximum(4.0 * np.abs(dot(wo, h)), 1e-300), 0.0)
    return f, pdf


def layer_weights(mat: dict[str, np.ndarray], mid: np.ndarray, cos_o: np.ndarray, front: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(wr, wt, wd) (N, 3) energy of the reflection, refraction and diffuse layers."""
    ior = mat["fresnel_ior"][mid]
    eta = np.where(front, ior, 1.0 / ior)
    f = np.where(mat["fresnel"][mid], fresnel_dielectric(cos_o, eta), 1.0)
    wr = np.minimum(mat["reflect"][mid] * f[:, None], 1.0)
    rest = 1.0 - wr
    refr = np.minimum(mat["refract"][mid], 1.0)
    wt = rest * refr
    wd = rest * (1.0 - refr) * mat["diffuse"][mid]
    return wr, wt, wd
