"""Brute-force O(N²) reference of the model's forces, written independently of the kernels.

The active-force draws (amplitude, puller, the ring point's angle or isotropic unit
vector) are taken from the simulation: they are random numbers, not geometry. Everything
else is recomputed here from the definitions in the model statement: the ring point of a
held unit vector u is the ring's centre plus ρ times u's normalised projection onto the
ring's plane; of an angle, the point at that angle in the lab-axes frame below.
"""

from __future__ import annotations

import numpy as np


def frame(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Orthonormal (e1, e2) perpendicular to n (Duff et al. 2017), the model's convention."""
    sgn = 1.0 if n[2] >= 0.0 else -1.0
    a = -1.0 / (sgn + n[2])
    b = n[0] * n[1] * a
    e1 = np.array([1.0 + sgn * n[0] ** 2 * a, sgn * b, -sgn * n[0]])
    e2 = np.array([b, sgn + n[1] ** 2 * a, -n[1]])
    return e1, e2


def ring_point(ri, rj, Ri, Rj, c, s=None, box=None):
    """Point of the contact ring of spheres (ri, Ri), (rj, Rj).

    At angle (c, s) in :func:`frame`, or, with ``s`` None, towards the unit vector ``c``
    (the point nearest to it)."""
    d = rj - ri
    if box is not None:
        d = d - box * np.rint(d / box)
    dist = np.linalg.norm(d)
    n = d / dist
    a = (dist**2 + Ri**2 - Rj**2) / (2 * dist)
    rho = np.sqrt(max(Ri**2 - a**2, 0.0))
    if s is None:
        u = np.asarray(c, dtype=float)
        e = u - np.dot(u, n) * n
        e /= np.linalg.norm(e)
    else:
        e1, e2 = frame(n)
        e = c * e1 + s * e2
    return ri + a * n + rho * e, n, dist


def _ring_draw(draws, k):
    """(c, s) of draw k: the unit vector and None, or the angle's cosine and sine."""
    if "direction" in draws:
        return draws["direction"][k], None
    return draws["cos"][k], draws["sin"][k]


def forces(pos, radii, adhesion, draws=None, box=None, per_cell=None, law="harmonic"):
    """Total force on every cell: contacts, plus active forces from ``draws``.

    draws: dict of the simulation's ``active_draws()`` for per_pair; per_cell: the same
    for the per-cell scope.
    """
    n = len(pos)
    f = np.zeros((n, 3))
    pair_draw = {}
    if draws is not None:
        for k in range(len(draws["i"])):
            pair_draw[(int(draws["i"][k]), int(draws["j"][k]))] = (
                draws["amplitude"][k],
                *_ring_draw(draws, k),
            )
    for i in range(n):
        for j in range(i + 1, n):
            d = pos[j] - pos[i]
            if box is not None:
                d = d - box * np.rint(d / box)
            dist = np.linalg.norm(d)
            delta = radii[i] + radii[j] - dist
            if delta <= 0:
                continue
            nij = d / dist
            rep = delta**1.5 if law == "hertz" else delta
            fc = -(rep - adhesion) * nij  # on i
            f[i] += fc
            f[j] -= fc
            if (i, j) in pair_draw:
                amp, c, s = pair_draw[(i, j)]
                p, _, _ = ring_point(pos[i], pos[i] + d, radii[i], radii[j], c, s)
                if amp > 0:  # i pulls towards the ring point
                    ahat = (p - pos[i]) / np.linalg.norm(p - pos[i])
                    f[i] += amp * ahat
                    f[j] -= amp * ahat
                elif amp < 0:  # j pulls
                    ahat = (p - (pos[i] + d)) / np.linalg.norm(p - (pos[i] + d))
                    f[j] += -amp * ahat
                    f[i] -= -amp * ahat
            if per_cell is not None:
                for puller, other in ((i, j), (j, i)):
                    if per_cell["partner"][puller] != other:
                        continue
                    amp = per_cell["amplitude"][puller]
                    c, s = _ring_draw(per_cell, puller)
                    p, _, _ = ring_point(pos[i], pos[i] + d, radii[i], radii[j], c, s)
                    centre = pos[i] if puller == i else pos[i] + d
                    ahat = (p - centre) / np.linalg.norm(p - centre)
                    f[puller] += amp * ahat
                    f[other] -= amp * ahat
    return f
