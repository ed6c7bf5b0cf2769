"""Per-pixel sample sequences: the random numbers of every path are a function of (seed, pixel,
pass, dimension) only -- never of how the image is cut into chunks, tiles, threads or processes --
so a render is the same bit for bit for any split.

Dimension ``d`` of the ``j``-th sample of pixel ``p`` is

    u = frac(shift(seed, p, d) + (j + 1) * alpha[d])

a Kronecker (Richtmyer) sequence over the passes with a per-(pixel, dimension) Cranley-Patterson
rotation: ``shift`` is a 64-bit hash (splitmix64) of the seed, pixel and dimension, uniform in
[0, 1); ``alpha[d]`` is the fractional part of the square root of a prime, distinct per
dimension. Every single sample is exactly uniform and independent across dimensions (the shifts are
independent), so estimates stay unbiased; over a pixel's passes each dimension -- and each pair --
is equidistributed with low discrepancy, in every bounce, not only the pixel and lens dimensions.
The pairs that are sampled together (a light sample's position, a BSDF sample's direction) take
generator pairs far from any small integer relation (:func:`pair_quality`), whose points spread
evenly in 2-D.
``Sampler(..., low_discrepancy=False)`` gives plain hashed random numbers (the same keys, no
sequence) for comparisons.

Dimensions per bounce (``SLOTS``): 0 material selection, 1 opacity, 2-4 the light sample, 5-7 the
BSDF sample, 8 Russian roulette, 9.. shadow-ray opacity layers (two per layer).
"""

from __future__ import annotations

import numpy as np

SELECT, OPACITY, LIGHT, BSDF, ROULETTE, SHADOW = 0, 1, 2, 5, 8, 9
SHADOW_LAYERS = 32
SLOTS = SHADOW + 2 * SHADOW_LAYERS          # dimensions per bounce
PAIRS = (LIGHT + 1, BSDF + 1)   # the 2-D pairs: a light sample's position, a BSDF sample's direction
                                # (the first number of each picks the light or the lobe)
MAX_BOUNCES = 130
NDIM = SLOTS * MAX_BOUNCES

_M64 = np.uint64(0xFFFFFFFFFFFFFFFF)
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_C1 = np.uint64(0xBF58476D1CE4E5B9)
_C2 = np.uint64(0x94D049BB133111EB)
_S30, _S27, _S31, _S11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)
_INV53 = 1.0 / 9007199254740992.0          # 2^-53


def splitmix64(x: np.ndarray) -> np.ndarray:
    """The splitmix64 finaliser of uint64 ``x`` (wrapping arithmetic), elementwise."""
    z = x + _GOLDEN
    z = (z ^ (z >> _S30)) * _C1
    z = (z ^ (z >> _S27)) * _C2
    return z ^ (z >> _S31)


def to_unit(h: np.ndarray) -> np.ndarray:
    """uint64 hashes to floats uniform in [0, 1) (53 bits)."""
    return (h >> _S11).astype(np.float64) * _INV53


def _primes(n: int) -> np.ndarray:
    sieve = np.ones(n, bool)
    sieve[:2] = False
    for i in range(2, int(n ** 0.5) + 1):
        if sieve[i]:
            sieve[i * i::i] = False
    return np.flatnonzero(sieve)


_K = 16
_PQ = [(pp, qq) for qq in range(_K + 1) for pp in range(-_K, _K + 1) if qq > 0 or pp > 0]
_P = np.array([pq[0] for pq in _PQ], np.float64)
_Q = np.array([pq[1] for pq in _PQ], np.float64)
_W = np.maximum(np.abs(_P), np.abs(_Q)) ** 2


def pair_quality(a: np.ndarray, b: np.ndarray, k: int = _K) -> np.ndarray:
    """How far the Kronecker pairs (a, b) are from a small integer relation p a + q b = r, the
    cause of points lined up in stripes: min over 0 < max(|p|, |q|) <= k of ||p a + q b|| max(|p|,
    |q|)^2 (larger is better; R2 scores 0.185; half of random pairs score below 0.027)."""
    sel = (np.abs(_P) <= k) & (_Q <= k)
    x = np.asarray(a)[..., None] * _P[sel] + np.asarray(b)[..., None] * _Q[sel]
    x -= np.round(x)
    return (np.abs(x) * _W[sel]).min(axis=-1)


PAIR_QUALITY = 0.11
"""The quality a pair sampled together needs (1 in 50 random pairs has it; with it, 256 passes put
2 to 7 points in every cell of an 8 x 8 grid for 98% of the shifts)."""


def _alphas() -> np.ndarray:
    """One generator per dimension: sqrt of primes taken in a scrambled order (so neighbouring
    dimensions never get neighbouring primes, whose roots are nearly equal); the 2-D pairs
    (PAIRS: a light sample's position, a BSDF sample's direction) take pairs of PAIR_QUALITY."""
    primes = _primes(400_000)[100:]
    order = np.random.default_rng(20261218).permutation(len(primes))
    cand = np.sqrt(primes[order].astype(np.float64)) % 1.0
    half = len(cand) // 2
    a, b = cand[0:2 * half:2], cand[1:2 * half:2]
    coarse = np.flatnonzero(pair_quality(a, b, 6) > PAIR_QUALITY)     # cheap first, then the full test
    good = iter(coarse[pair_quality(a[coarse], b[coarse]) > PAIR_QUALITY])
    used = np.zeros(len(cand), bool)
    out = np.empty(NDIM)
    for bounce in range(MAX_BOUNCES):
        for slot in PAIRS:
            i = next(good)
            out[bounce * SLOTS + slot], out[bounce * SLOTS + slot + 1] = cand[2 * i], cand[2 * i + 1]
            used[2 * i:2 * i + 2] = True
    rest = iter(np.flatnonzero(~used))
    paired = {s for p in PAIRS for s in (p, p + 1)}
    for d in range(NDIM):
        if d % SLOTS not in paired:
            out[d] = cand[next(rest)]
    return out


ALPHA = _alphas()


_A64 = np.round(np.ldexp(ALPHA, 64) % 2.0 ** 64).astype(np.float64)
ALPHA64 = np.array([int(x) % (1 << 64) for x in _A64], dtype=np.uint64)   # alpha * 2^64: frac in fixed point
DIMHASH = splitmix64(np.arange(NDIM, dtype=np.uint64) + np.uint64(0x243F6A8885A308D3))
_M1 = np.uint64(0xD6E8FEB86659FD93)
_M2 = np.uint64(0xCF1BBCDCB7A56463)
_S32, _S29 = np.uint64(32), np.uint64(29)


class Sampler:
    """The uniform numbers of a batch of samples: sample ``i`` is pass ``passes[i]`` of pixel
    ``pixels[i]``. :meth:`uniform` gives, for the paths listed by ``idx`` (indices into the batch)
    at bounce ``depth`` (per path), ``count`` numbers from slot ``slot`` on (see the module
    docstring). The arithmetic is in 64-bit fixed point: shift + (pass + 1) * alpha wraps modulo
    2^64 exactly as frac() does."""

    def __init__(self, seed: int, pixels: np.ndarray, passes: np.ndarray, low_discrepancy: bool = True) -> None:
        self.ld = low_discrepancy
        pixels = np.asarray(pixels, np.uint64)
        passes = np.asarray(passes, np.uint64)
        seed_h = splitmix64(np.array([seed & 0xFFFFFFFFFFFFFFFF], np.uint64))[0]
        # per sample: a hash of (seed, pixel) for the shifts; plain random numbers also hash the pass
        self.key = splitmix64(pixels ^ seed_h)
        if not self.ld:
            self.key = splitmix64(self.key ^ (passes * _C2))
        self.step = passes + np.uint64(1)

    def uniform(self, idx: np.ndarray, depth: np.ndarray | int, slot: int, count: int = 1) -> np.ndarray:
        """(len(idx), count) numbers in [0, 1)."""
        idx = np.asarray(idx)
        d0 = np.minimum(np.asarray(depth, np.int64), MAX_BOUNCES - 1) * SLOTS + slot
        key = self.key[idx]
        step = self.step[idx] if self.ld else None
        out = np.empty((idx.size, count))
        for c in range(count):
            dim = d0 + c
            z = key ^ DIMHASH[dim]
            z *= _M1
            z ^= z >> _S32
            z *= _M2
            z ^= z >> _S29
            if step is not None:
                z += step * ALPHA64[dim]
            out[:, c] = (z >> _S11).astype(np.float64) * _INV53
        return out


class GeneratorSampler:
    """A NumPy Generator behind the Sampler interface (numbers independent of the keys): for code
    that draws its own random numbers (tests of the tracer alone)."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def uniform(self, idx: np.ndarray, depth: np.ndarray | int, slot: int, count: int = 1) -> np.ndarray:
        return self.rng.random((np.size(idx), count))


__all__ = ["ALPHA", "BSDF", "GeneratorSampler", "LIGHT", "OPACITY", "ROULETTE", "SELECT", "SHADOW", "SLOTS",
           "Sampler", "splitmix64", "to_unit"]
