"""Preparing a droplet (the paper's "Simulation initialization").

1. N centres uniformly at random in a periodic cube whose volume equals the sum of the
   cell volumes (packing fraction 1).
2. FIRE minimisation of the repulsive energy Σ ½δ² (Γ = 0, no activity).
3. Periodicity removed (centres wrapped into the cube, cross-boundary contacts cut),
   then evolved freely under the reading's rounding parameters (:func:`rounding_parameters`:
   the paper's σ 1, p_t 0.1 under ``per_cell``) until shape and volume are stationary: no
   trend in the hull volume or asphericity over a window of 20 τ.
   ``rounded`` additionally asks that the asphericity has come at least half way from the
   cube's towards that of a ball of the same number of points (:func:`ball_asphericity`),
   so a cube that is stuck is reported as such.
``initial_shape="ball"`` (the default) replaces steps 1–3's cube by a ball: a periodic
packing of about 1.25 × 6/π × N cells is made and minimised as in 1–2, and the N cells
nearest its centre are kept. Such a droplet is round from the start, so the rounding stage
only lets its surface settle, under the default preset unless other parameters are given.
A cube rounded under the paper's rounding parameters keeps a hull asphericity ~1.8× a
ball's, set by the surface roughness the activity makes (a carved ball run at the same
parameters reaches the same), and the tensiometer's relaxation depends on how round its
droplet is, so every assay starts from a ball unless the paper's cube
(``initial_shape="cube"``) is asked for (docs/reproduction.md).
4. The droplet is saved (GSD) with its cells sorted spatially, so that neighbours are
   near in memory; later runs start from it.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial import ConvexHull

from activetissue.analysis.structure import asphericity
from activetissue.assays.droplet_options import INITIAL_SHAPES as INITIAL_SHAPES  # its old home
from activetissue.assays.droplet_options import DropletOptions
from activetissue.model.parameters import ModelParameters, sample_radii
from activetissue.model.state import Tissue
from activetissue.simulation import Every, Progress, Simulation


@dataclass(frozen=True)
class FireResult:
    """Outcome of a FIRE minimisation."""

    energy_initial: float
    energy_final: float
    max_force: float
    iterations: int
    converged: bool


def minimize_fire(
    sim: Simulation,
    force_tolerance: float = 1e-6,
    max_iterations: int = 50_000,
    dt_initial: float = 0.02,
    dt_max: float = 0.2,
) -> FireResult:
    """Minimise the contact energy of ``sim`` with FIRE (Bitzek et al. 2006).

    The simulation must have no active force. Standard FIRE constants (N_min 5,
    f_inc 1.1, f_dec 0.5, α_start 0.1, f_α 0.99), unit masses.

    Parameters
    ----------
    force_tolerance : float
        Stop when the largest force on any cell is below this (K·R).
    """
    if sim.parameters.active_force != 0.0:
        raise ValueError("minimize_fire needs a simulation without active forces")
    e0 = sim.contact_energy()
    v = np.zeros_like(sim.positions)
    dt, alpha, since_negative = dt_initial, 0.1, 0
    f = sim.compute_forces()
    fmax = float(np.sqrt((f * f).sum(axis=1)).max())
    it = 0
    while it < max_iterations and fmax > force_tolerance:
        power = float(np.vdot(f, v))
        if power > 0.0:
            fnorm = np.sqrt(np.vdot(f, f))
            vnorm = np.sqrt(np.vdot(v, v))
            v = (1.0 - alpha) * v + alpha * vnorm * f / max(fnorm, 1e-300)
            since_negative += 1
            if since_negative > 5:
                dt = min(dt * 1.1, dt_max)
                alpha *= 0.99
        else:
            v[:] = 0.0
            dt *= 0.5
            alpha = 0.1
            since_negative = 0
        v += dt * f  # semi-implicit Euler, unit mass
        sim.move(dt * v)
        f = sim.compute_forces()
        fmax = float(np.sqrt((f * f).sum(axis=1)).max())
        it += 1
    return FireResult(e0, sim.contact_energy(), fmax, it, fmax <= force_tolerance)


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


ROUND_FACTOR = 1.5
"""A droplet is round when its hull asphericity is within this factor of a ball's."""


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


def rounding_parameters(
    active_scope: str | None = None, ring_point: str | None = None
) -> ModelParameters:
    """Parameters of the rounding stage under a reading (default: the default reading).

    ``per_cell``: the paper's σ = 1, p_t = 0.1, Γ = 0.04, a more fluid tissue than the best
    fit so that the cube rounds quickly (with the ring point carried without lab axes a
    500-cell cube rounds there in ~110 τ to a gyration axis ratio of 1.05–1.07,
    docs/reproduction.md). ``per_pair``: σ = 1 collapses the cube into frozen clumps;
    there σ = 0.12/0.88 ≈ 0.136 (0.12 the largest σ at which that reading stays a tissue)
    and p_t = 0.1. ``ring_point`` is the run's (default: the default reading's).
    """
    from activetissue.paper import paper_values, value

    scope = active_scope or ModelParameters().active_scope
    ring = ring_point or ModelParameters().ring_point
    pv = paper_values()["simulation"]
    fit, rounding = pv["best_fit"]["ectoderm"], pv["setup"]["rounding"]
    if scope == "per_cell":
        sigma = value(rounding["active_force"])
        p_t = value(rounding["persistence_time"])
        adhesion = value(fit["adhesion"])
    else:
        sigma_ratio = value(rounding["active_force"]) / value(fit["active_force"])
        sigma, p_t, adhesion = round(0.12 * sigma_ratio, 3), 0.1, 0.04
    return ModelParameters(
        adhesion=adhesion,
        active_force=sigma,
        persistence_time=p_t,
        active_scope=scope,
        ring_point=ring,
    )


@dataclass
class DropletReport:
    """What happened while preparing a droplet (recorded in the droplet file)."""

    cells: int
    seed: int
    box_length: float
    minimisation: dict = field(default_factory=dict)
    initial_shape: str = "cube"
    rounding_time: float = 0.0
    rounded: bool = False
    stationary: bool = False
    asphericity_initial: float = 0.0
    asphericity_final: float = 0.0
    asphericity_ball: float = 0.0
    rounding: dict = field(default_factory=dict)
    hull_volume_final: float = 0.0
    history: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return asdict(self)


BALL_MARGIN = 1.25
"""A carved ball is cut from a cube of this many times 6/π × N cells (the ball's volume)."""


def random_cube(
    n_cells: int, seed: int, radius_width: float = 0.1, radius_width_reading: str = "full"
) -> tuple[Tissue, float]:
    """N random centres in a cube of volume Σ V_i (packing fraction 1); returns (tissue, L)."""
    rng = np.random.default_rng([seed, 0xD5])
    radii = sample_radii(n_cells, rng, radius_width, radius_width_reading)
    box = float((4.0 / 3.0 * np.pi * np.sum(radii**3)) ** (1.0 / 3.0))
    return Tissue(rng.uniform(0.0, box, size=(n_cells, 3)), radii), box


def spatial_order(positions: np.ndarray, bin_size: float = 2.0) -> np.ndarray:
    """Permutation that sorts cells by the bins of a coarse grid (memory locality)."""
    b = np.floor((positions - positions.min(axis=0)) / bin_size).astype(np.int64)
    return np.lexsort((b[:, 2], b[:, 1], b[:, 0]))


def prepare_droplet(
    n_cells: int = 1000,
    seed: int = 0,
    options: DropletOptions | None = None,
    *,
    rounding: ModelParameters | None = None,
    progress: Progress | None = None,
    **fields: Any,
) -> tuple[Tissue, DropletReport]:
    """Prepare a rounded droplet of ``n_cells`` cells.

    ``prepare_droplet(300, 1, initial_shape="cube", max_rounding_time=20.0)`` and
    ``prepare_droplet(300, 1, DropletOptions(initial_shape="cube", max_rounding_time=20.0))``
    are the same preparation.

    Parameters
    ----------
    n_cells : int
        Number of cells.
    seed : int
        Seed of the random cube and of the rounding run.
    options : DropletOptions, optional
        How the droplet is prepared (default: the defaults of every field): the radii
        (``radius_width`` in R, ``radius_width_reading``), the ``initial_shape``
        (``"ball"`` or ``"cube"``), the rounding stage's time step ``dt`` and its length
        (``min_rounding_time``, ``max_rounding_time``, τ) and the stationarity test
        (``check_every`` and ``window`` in τ, ``tolerance``).
    rounding : ModelParameters or None
        Parameters of the rounding stage; default: for a ball the default preset (its
        surface settles at the parameters it will run at), for a cube
        :func:`rounding_parameters` of the default reading (the paper's σ 1, p_t 0.1).
    progress : callable(t, total, status) or None
        Called with the time rounded so far and the longest rounding time (τ).
    **fields
        Fields of :class:`~activetissue.assays.droplet_options.DropletOptions`
        (``initial_shape="cube"``, ``max_rounding_time=20.0``), applied on ``options``.

    Returns
    -------
    (Tissue, DropletReport)
        Centres recentred on the centre of mass and sorted spatially.

    Raises
    ------
    TypeError
        A keyword that is no option (as Python reports an unknown keyword argument).
    UserError
        A value out of range, naming it (a :class:`ValueError`).
    """
    # Checked before the minimisation, which takes seconds for large droplets.
    o = DropletOptions.from_keywords(fields, options, caller="prepare_droplet")
    dt = o.dt
    ball = o.initial_shape == "ball"
    n_packed = math.ceil(BALL_MARGIN * 6.0 / math.pi * n_cells) if ball else n_cells
    cube, box = random_cube(n_packed, seed, o.radius_width, o.radius_width_reading)
    passive = ModelParameters(
        adhesion=0.0, active_force=0.0, persistence_time=1.0, boundary="periodic", box_length=box
    )
    sim = Simulation(cube, passive, dt=dt, seed=seed)
    fire = minimize_fire(sim)
    report = DropletReport(n_cells, seed, box, asdict(fire), o.initial_shape)
    # Remove periodicity: wrap into the cube so it is one piece, then free boundaries.
    wrapped = np.mod(sim.positions, box)
    radii = cube.radii
    if ball:
        # The ball is cut from the middle of the cube, away from the wrapped faces.
        dist = np.linalg.norm(wrapped - 0.5 * box, axis=1)
        keep = np.sort(np.argsort(dist, kind="stable")[:n_cells])
        wrapped, radii = wrapped[keep], radii[keep]
    params = rounding or (ModelParameters() if ball else rounding_parameters())
    report.rounding = params.to_dict()
    free = Simulation(Tissue(wrapped, radii), params, dt=dt, seed=seed)
    vol0, sph0 = hull_shape(free.positions)
    report.asphericity_initial = 1.0 - sph0
    history = [(0.0, vol0, 1.0 - sph0)]
    chunk = max(1, round(o.check_every / dt))
    n_window = max(2, round(o.window / o.check_every))
    min_time = min(o.min_rounding_time, o.max_rounding_time)

    def check_shape(sim: Simulation) -> bool:
        vol, sph = hull_shape(sim.positions)
        history.append((sim.time, vol, 1.0 - sph))
        if sim.time >= min_time - 1e-9 and len(history) > n_window:
            report.stationary = bool(_stationary(np.array(history[-n_window:]), o.tolerance))
        return report.stationary

    n_checks = math.ceil(o.max_rounding_time / dt / chunk - 1e-9)
    free.run(
        n_checks * chunk,
        [Every(chunk, check_shape)],
        progress=progress,
        status=lambda: f"asphericity {history[-1][2]:.3f}",
    )
    report.rounding_time = free.time
    report.asphericity_final = history[-1][2]
    report.asphericity_ball = ball_asphericity(n_cells)
    halfway = 0.5 * (report.asphericity_initial + report.asphericity_ball)
    # A carved ball starts round: "rounded" then asks only that it stays within the
    # roundness criterion.
    limit = ROUND_FACTOR * report.asphericity_ball if ball else halfway
    report.rounded = report.stationary and report.asphericity_final <= limit
    report.hull_volume_final = history[-1][1]
    report.history = [list(h) for h in history]
    pos = free.positions - free.positions.mean(axis=0)
    order = spatial_order(pos)
    return Tissue(pos[order], free.radii[order]), report


def _stationary(recent: np.ndarray, tolerance: float) -> bool:
    """No trend in hull volume (relative) or asphericity over the rows (t, V, a)."""
    t = recent[:, 0]
    span = t[-1] - t[0]
    dv = np.polyfit(t, recent[:, 1], 1)[0] * span
    da = np.polyfit(t, recent[:, 2], 1)[0] * span
    return abs(dv) <= tolerance * recent[:, 1].mean() and abs(da) <= tolerance


def save_droplet(path: str | Path, tissue: Tissue, report: DropletReport) -> None:
    """Write a droplet as a one-frame GSD file (atomic), its preparation in the log."""
    from activetissue.io.jsonio import atomic_path
    from activetissue.io.trajectory import TrajectoryWriter, make_frame

    info = {"protocol": "droplet", **{k: v for k, v in report.to_dict().items() if k != "history"}}
    with atomic_path(path) as tmp, TrajectoryWriter(tmp) as writer:
        writer.append(make_frame(tissue.positions, tissue.radii, step=0, time=0.0, parameters=info))
