"""How round a droplet is: the hull of its centres (:func:`hull_shape`), that of as many
points in a ball (:func:`ball_asphericity`), whether its shape has stopped changing
(:func:`stationary`), and the verdict on a finished rounding stage (:func:`measure_droplet`)."""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.spatial import ConvexHull

from activetissue.analysis.structure import asphericity
from activetissue.assays.droplet.record import DropletReport

ROUND_FACTOR = 1.5
"""A droplet is round when its hull asphericity is within this factor of a ball's."""


def hull_shape(positions: np.ndarray) -> tuple[float, float]:
    """Volume (R³) and sphericity of the convex hull of the centres.

    Sphericity π^(1/3) (6V)^(2/3) / A is 1 for a sphere and 0.806 for a cube; the
    protocol reports 1 − sphericity as its asphericity.
    """
    hull = ConvexHull(positions)
    return float(hull.volume), float(np.pi ** (1 / 3) * (6 * hull.volume) ** (2 / 3) / hull.area)


def ball_asphericity(n_points: int, samples: int = 8, seed: int = 0) -> float:
    """Hull asphericity of ``n_points`` uniform points in a ball (the mean of ``samples``).

    The reference value of a round droplet of as many cells: a finite set of points has
    a faceted hull, so even a perfectly round droplet does not reach 0.
    """
    rng = np.random.default_rng([seed, n_points])
    values = []
    for _ in range(samples):
        pts = rng.normal(size=(n_points, 3))
        pts *= (rng.uniform(size=n_points) ** (1 / 3) / np.linalg.norm(pts, axis=1))[:, None]
        values.append(1.0 - hull_shape(pts)[1])
    return float(np.mean(values))


def roundness(positions: np.ndarray) -> dict:
    """How round a droplet is: hull asphericity beside that of as many points in a ball.

    Returns ``asphericity`` (1 − sphericity of the centres' hull), ``ball`` (the same for
    uniform points in a ball, :func:`ball_asphericity`), their ``ratio``, ``round``
    (ratio <= :data:`ROUND_FACTOR`) and ``gyration_ratio`` (√(λ_max/λ_min) of the
    gyration tensor, 1 for a ball, which surface roughness does not raise).
    """
    pos = np.asarray(positions, dtype=float)
    a = 1.0 - hull_shape(pos)[1]
    ball = ball_asphericity(len(pos))
    lam = asphericity(pos).eigenvalues  # decreasing
    return {
        "asphericity": a,
        "ball": ball,
        "ratio": a / ball,
        "round": bool(a <= ROUND_FACTOR * ball),
        "gyration_ratio": float(np.sqrt(lam[0] / lam[-1])),
        "criterion": f"hull asphericity <= {ROUND_FACTOR} x a ball's",
    }


def stationary(recent: np.ndarray, tolerance: float) -> bool:
    """No trend in hull volume (relative) or asphericity over the rows (t, V, a)."""
    t = recent[:, 0]
    span = t[-1] - t[0]
    dv = np.polyfit(t, recent[:, 1], 1)[0] * span
    da = np.polyfit(t, recent[:, 2], 1)[0] * span
    return abs(dv) <= tolerance * recent[:, 1].mean() and abs(da) <= tolerance


def measure_droplet(report: DropletReport) -> DropletReport:
    """The report of a finished rounding stage with its verdict: the asphericity of a ball of
    as many points, and ``rounded``.

    A cube is rounded when it is stationary and its asphericity has come at least half way
    from its start towards the ball's; a carved ball starts round, so it is rounded when
    stationary and within the roundness criterion (:data:`ROUND_FACTOR` × the ball's).
    """
    ball = ball_asphericity(report.cells)
    if report.initial_shape == "ball":
        limit = ROUND_FACTOR * ball
    else:
        limit = 0.5 * (report.asphericity_initial + ball)
    rounded = report.stationary and report.asphericity_final <= limit
    return dataclasses.replace(report, asphericity_ball=ball, rounded=rounded)
