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
STREAM_XI4 = 10

# sin and cos on |x| <= π/4: the minimax polynomials of fdlibm's __kernel_sin and
# __kernel_cos (error below one ulp there).
_S1 = -1.66666666666666324348e-01
_S2 = 8.33333333332248946124e-03
_S3 = -1.98412698298579493134e-04
_S4 = 2.75573137070700676789e-06
_S5 = -2.50507602534068634195e-08
_S6 = 1.58969099521155010221e-10
_C1 = 4.16666666666666019037e-02
_C2 = -1.38888888888741095749e-03
_C3 = 2.48015872894767294178e-05
_C4 = -2.75573143513906633035e-07
_C5 = 2.08757232129817482790e-09
_C6 = -1.13596475577881948265e-11
_TWO_PI = 2.0 * math.pi


@nb.njit(cache=True, error_model="numpy", inline="always")
def mix64(z: np.uint64) -> np.uint64:
    """SplitMix64 finaliser: a bijective avalanche mix of a 64-bit word."""
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


@nb.njit(cache=True, error_model="numpy", inline="always")
def hash_key(seed: int, a: int, b: int, c: int, d: int) -> np.uint64:
    """Hash of a key of four signed 64-bit words under a seed."""
    h = mix64(np.uint64(seed) + _GOLDEN)
    h = mix64(h ^ (np.uint64(a) + _GOLDEN))
    h = mix64(h ^ (np.uint64(b) + _GOLDEN))
    h = mix64(h ^ (np.uint64(c) + _GOLDEN))
    h = mix64(h ^ (np.uint64(d) + _GOLDEN))
    return h


@nb.njit(cache=True, error_model="numpy", inline="always")
def uniform(key: np.uint64, stream: int) -> float:
    """A uniform draw in the open interval (0, 1) from stream ``stream`` of ``key``."""
    z = mix64(key ^ (np.uint64(stream) * _GOLDEN))
    return (float(z >> _S11) + 0.5) * _INV53


@nb.njit(cache=True, error_model="numpy", inline="always")
def sincos_turn(u: float) -> tuple[float, float]:
    """(cos 2πu, sin 2πu) for u in [0, 1], within two ulps of the libm values.

    The angle is reduced exactly to the nearest quarter turn (u − q/4 is exact), and
    the polynomials of fdlibm's kernels evaluate the rest (|x| <= π/4): one reduction
    and two short polynomials side by side, about half the cost of ``math.cos`` plus
    ``math.sin``. Branch-free, and the same IEEE result in every compiled context.
    """
    q = np.floor(4.0 * u + 0.5)  # a float: no conversion to an integer and back
    x = (u - 0.25 * q) * _TWO_PI
    z = x * x
    r = _S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))
    s = x + z * x * (_S1 + z * r)
    hz = 0.5 * z
    w = 1.0 - hz
    c = w + (
        ((1.0 - w) - hz) + z * z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6)))))
    )
    k = q - 4.0 * np.floor(0.25 * q)  # the quarter turn, 0 to 3, as a float
    cos_t = c if k == 0.0 else (-s if k == 1.0 else (-c if k == 2.0 else s))
    sin_t = s if k == 0.0 else (c if k == 1.0 else (-s if k == 2.0 else -c))
    return cos_t, sin_t


@nb.njit(cache=True, error_model="numpy", inline="always")
def chi3(key: np.uint64) -> float:
    """A χ₃ draw (norm of three unit normals) from four uniforms, one log and one cosine.

    χ₃²/2 is Gamma(3/2), the product of a Gamma(2), −ln(u₁u₂), and an independent
    Beta(3/2, 1/2), u₃ + (1 − u₃) cos²(2πu₄) (the squared norm of three coordinates of
    a point uniform on the 3-sphere). Exact in distribution; one logarithm fewer than
    Box–Muller's χ₂² + χ₁².
    """
    u1 = uniform(key, STREAM_XI1)
    u2 = uniform(key, STREAM_XI2)
    u3 = uniform(key, STREAM_XI3)
    c, _ = sincos_turn(uniform(key, STREAM_XI4))
    beta = u3 + (1.0 - u3) * (c * c)
    return math.sqrt(-2.0 * math.log(u1 * u2) * beta)


@nb.njit(cache=True, error_model="numpy", inline="always")
def geometric_steps(key: np.uint64, p: float) -> int:
    """Window length in steps for renewal with probability ``p`` per step (>= 1)."""
    if p >= 1.0:
        return 1
    u = uniform(key, STREAM_WINDOW)
    k = math.ceil(math.log(u) / math.log1p(-p))
    return max(1, int(k))


@nb.njit(cache=True, error_model="numpy")
def draw_uniforms(seed: int, a: np.ndarray, b: np.ndarray, c: int, d: int, stream: int):
    """Vectorised uniforms for keys (seed, a[k], b[k], c, d); used by tests."""
    out = np.empty(a.shape[0])
    for k in range(a.shape[0]):
        out[k] = uniform(hash_key(seed, a[k], b[k], c, d), stream)
    return out


@nb.njit(cache=True, error_model="numpy")
def draw_chi3(seed: int, a: np.ndarray, c: int, d: int):
    """Vectorised χ₃ draws for keys (seed, a[k], 0, c, d); used by tests."""
    out = np.empty(a.shape[0])
    for k in range(a.shape[0]):
        out[k] = chi3(hash_key(seed, a[k], 0, c, d))
    return out
