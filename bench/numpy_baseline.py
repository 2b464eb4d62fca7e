"""The model in plain numpy + scipy cKDTree: the baseline the compiled engine is timed against.

Same workload as the engine at the default model (``ModelParameters()``: harmonic DMT
contacts with adhesion; ``per_cell``: every cell pulls on one of its contacts, chosen at
random at each renewal, with a χ₃ magnitude renewed every round(p_t/dt) steps; the
``per_step`` ring point, a new uniform angle on the contact ring at every step; explicit
Euler), written the way a user would write it in a script: a k-d tree rebuilt every step,
vectorised pair arithmetic, counter-based draws recomputed for every cell at every step,
forces accumulated with ``np.bincount``. ``step(..., scope="per_pair")`` is the former
default (one pull per contact, its angle held for the window).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from activetissue.model.parameters import ModelParameters

_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_G = np.uint64(0x9E3779B97F4A7C15)
_STEP = np.uint64(0xD1B54A32D192ED03)
_DEFAULT = ModelParameters()
SD_CHI3 = np.sqrt(3.0 - 8.0 / np.pi)


def _mix(z: np.ndarray) -> np.ndarray:
    with np.errstate(over="ignore"):  # wrap-around multiplication is the point
        z = (z ^ (z >> np.uint64(30))) * _M1
        z = (z ^ (z >> np.uint64(27))) * _M2
    return z ^ (z >> np.uint64(31))


def _uniform(key: np.ndarray, stream: int) -> np.ndarray:
    with np.errstate(over="ignore"):
        z = _mix(key ^ (np.uint64(stream) * _G))
    return ((z >> np.uint64(11)).astype(np.float64) + 0.5) / 2.0**53


def _ring_vector(nrm, dist, r_from, r_to, theta, from_lo):
    """Unit vector from the lo (or hi) centre to the ring point at angle theta."""
    a = (dist**2 + r_from**2 - r_to**2) / (2 * dist)
    rho = np.sqrt(np.clip(r_from**2 - a**2, 0, None))
    helper = np.where(np.abs(nrm[:, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]])
    e1 = np.cross(nrm, helper)
    e1 /= np.linalg.norm(e1, axis=1)[:, None]
    e2 = np.cross(nrm, e1)
    q = rho[:, None] * (np.cos(theta)[:, None] * e1 + np.sin(theta)[:, None] * e2)
    vec = np.where(from_lo[:, None], a[:, None] * nrm + q, (a - dist)[:, None] * nrm + q)
    return vec / np.linalg.norm(vec, axis=1)[:, None]


def step(
    pos,
    radii,
    step_index,
    seed=1,
    adhesion=_DEFAULT.adhesion,
    sigma=_DEFAULT.active_force,
    p_t=_DEFAULT.persistence_time,
    dt=0.01,
    scope="per_cell",
):
    """Advance ``pos`` (N, 3) by one Euler step in place (the default model's values)."""
    n = len(pos)
    pairs = cKDTree(pos).query_pairs(2.0 * radii.max(), output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    d = pos[j] - pos[i]
    dist = np.sqrt(np.einsum("ij,ij->i", d, d))
    delta = radii[i] + radii[j] - dist
    keep = delta > 0
    i, j, d, dist, delta = i[keep], j[keep], d[keep], dist[keep], delta[keep]
    nrm = d / dist[:, None]
    f = (adhesion - delta)[:, None] * nrm  # on i
    window = max(1, round(p_t / dt))
    total = np.zeros((n, 3))
    if scope == "per_pair":
        base = _mix(_mix(np.uint64(seed) + _G) ^ (i.astype(np.uint64) + _G))
        base = _mix(base ^ (j.astype(np.uint64) + _G))
        phase = (_uniform(base, 7) * window).astype(np.int64)
        key = _mix(base ^ (((step_index + phase) // window).astype(np.uint64) + _G))
        u1, u2, u3, u4, u5 = (_uniform(key, s) for s in (1, 2, 3, 4, 5))
        g = np.sqrt(-2 * np.log(u2)) * np.cos(2 * np.pi * u3)
        amp = sigma / SD_CHI3 * np.sqrt(-2 * np.log(u1) + g * g)
        lo_pulls = u5 < 0.5
        vec = _ring_vector(nrm, dist, radii[i], radii[j], 2 * np.pi * u4, lo_pulls)
        f += np.where(lo_pulls, amp, -amp)[:, None] * vec
    else:
        # per cell: epoch from a per-cell phase, the partner is the contact with the
        # smallest hash of (cell key, other cell) over both directions of every contact
        cells = np.arange(n, dtype=np.uint64)
        base = _mix(_mix(np.uint64(seed) + _G) ^ (cells + _G))
        phase = (_uniform(base, 7) * window).astype(np.int64)
        key = _mix(base ^ (((step_index + phase) // window).astype(np.uint64) + _G))
        puller = np.concatenate([i, j])
        other = np.concatenate([j, i])
        h = _mix(key[puller] ^ (other.astype(np.uint64) * _G))
        order = np.lexsort((h, puller))
        puller, other = puller[order], other[order]
        first = np.ones(len(puller), dtype=bool)
        first[1:] = puller[1:] != puller[:-1]
        p, q = puller[first], other[first]
        k = key[p]
        u1, u2, u3 = (_uniform(k, s) for s in (1, 2, 3))
        g = np.sqrt(-2 * np.log(u2)) * np.cos(2 * np.pi * u3)
        # per_step: the ring angle of a pull is drawn anew at every step
        with np.errstate(over="ignore"):
            sk = _mix(_mix(np.uint64(seed) + _G) ^ (p.astype(np.uint64) + _G))
            sk = _mix(sk ^ (np.uint64(2**64 - 1) + _G))
            sk = _mix(sk ^ (np.uint64(step_index) + _STEP))
        u4 = _uniform(sk, 4)
        amp = sigma / SD_CHI3 * np.sqrt(-2 * np.log(u1) + g * g)
        lo = np.minimum(p, q)
        hi = np.maximum(p, q)
        dv = pos[hi] - pos[lo]
        dd = np.sqrt(np.einsum("ij,ij->i", dv, dv))
        from_lo = p == lo
        vec = _ring_vector(dv / dd[:, None], dd, radii[lo], radii[hi], 2 * np.pi * u4, from_lo)
        pull = amp[:, None] * vec
        for c in range(3):
            total[:, c] += np.bincount(p, pull[:, c], n) - np.bincount(q, pull[:, c], n)
    for c in range(3):
        total[:, c] += np.bincount(i, f[:, c], n) - np.bincount(j, f[:, c], n)
    pos += dt * total
    return pos
