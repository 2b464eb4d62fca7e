"""Counter-based random numbers for the active forces (numba).

Every random number of a run is a pure function of (seed, key...): a pair's draw is
keyed on (seed, min(i, j), max(i, j), birth step, renewal epoch) and a cell's on
(seed, i, epoch). No generator state is carried, so results do not depend on the
order of the neighbour list or the number of threads, and a checkpoint needs no RNG
state. The mixer is SplitMix64's finaliser (Steele, Lea & Flood 2014), applied as a
chain over the key words; the draws are tested for their moments and independence.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_INV53 = 1.0 / 9007199254740992.0  # 2**-53

# Streams: independent draws from one key.
STREAM_XI1 = 1
STREAM_XI2 = 2
STREAM_XI3 = 3
STREAM_ANGLE = 4
STREAM_PULLER = 5
STREAM_WINDOW = 6
STREAM_PHASE = 7
STREAM_CHOICE = 8
STREAM_AZIMUTH = 9


@nb.njit(cache=True, inline="always")
def mix64(z: np.uint64) -> np.uint64:
    """SplitMix64 finaliser: a bijective avalanche mix of a 64-bit word."""
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


@nb.njit(cache=True, inline="always")
def hash_key(seed: int, a: int, b: int, c: int, d: int) -> np.uint64:
    """Hash of a key of four signed 64-bit words under a seed."""
    h = mix64(np.uint64(seed) + _GOLDEN)
    h = mix64(h ^ (np.uint64(a) + _GOLDEN))
    h = mix64(h ^ (np.uint64(b) + _GOLDEN))
    h = mix64(h ^ (np.uint64(c) + _GOLDEN))
    h = mix64(h ^ (np.uint64(d) + _GOLDEN))
    return h


@nb.njit(cache=True, inline="always")
def uniform(key: np.uint64, stream: int) -> float:
    """A uniform draw in the open interval (0, 1) from stream ``stream`` of ``key``."""
    z = mix64(key ^ (np.uint64(stream) * _GOLDEN))
    return (float(z >> _S11) + 0.5) * _INV53


@nb.njit(cache=True, inline="always")
def chi3(key: np.uint64) -> float:
    """A χ₃ draw (norm of three unit normals) from three uniforms.

    χ₃² = χ₂² + χ₁², with χ₂² = -2 ln u₁ (exponential of mean 2) and χ₁ a Box–Muller
    normal: three uniforms, one log pair and one cosine instead of three normals.
    """
    u1 = uniform(key, STREAM_XI1)
    u2 = uniform(key, STREAM_XI2)
    u3 = uniform(key, STREAM_XI3)
    g = math.sqrt(-2.0 * math.log(u2)) * math.cos(2.0 * math.pi * u3)
    return math.sqrt(-2.0 * math.log(u1) + g * g)


@nb.njit(cache=True, inline="always")
def geometric_steps(key: np.uint64, p: float) -> int:
    """Window length in steps for renewal with probability ``p`` per step (>= 1)."""
    if p >= 1.0:
        return 1
    u = uniform(key, STREAM_WINDOW)
    k = math.ceil(math.log(u) / math.log1p(-p))
    return max(1, int(k))


@nb.njit(cache=True)
def draw_uniforms(seed: int, a: np.ndarray, b: np.ndarray, c: int, d: int, stream: int):
    """Vectorised uniforms for keys (seed, a[k], b[k], c, d); used by tests."""
    out = np.empty(a.shape[0])
    for k in range(a.shape[0]):
        out[k] = uniform(hash_key(seed, a[k], b[k], c, d), stream)
    return out


@nb.njit(cache=True)
def draw_chi3(seed: int, a: np.ndarray, c: int, d: int):
    """Vectorised χ₃ draws for keys (seed, a[k], 0, c, d); used by tests."""
    out = np.empty(a.shape[0])
    for k in range(a.shape[0]):
        out[k] = chi3(hash_key(seed, a[k], 0, c, d))
    return out
