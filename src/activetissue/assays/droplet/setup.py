"""What a droplet's rounding stage starts from: N random centres in a periodic cube at
packing fraction 1 (:func:`random_cube`), minimised by FIRE (:func:`minimize_fire`), freed
of the box and, for a ball, carved from its middle (:func:`place_cells`); and the parameters
a cube is rounded under (:func:`rounding_parameters`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from activetissue.assays.droplet.options import DropletOptions
from activetissue.model.parameters import ModelParameters, sample_radii
from activetissue.model.state import Tissue
from activetissue.simulation import Simulation

BALL_MARGIN = 1.25
"""A carved ball is cut from a cube of this many times 6/π × N cells (the ball's volume)."""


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


@dataclass(frozen=True)
class DropletStart:
    """The cells the rounding stage starts from, and how they were packed.

    Attributes
    ----------
    tissue : Tissue
        The minimised cells wrapped into the cube (one piece, free of the box); for a ball,
        the ``n_cells`` nearest its middle.
    box_length : float
        Side of the periodic cube they were minimised in (R).
    minimisation : FireResult
        The FIRE minimisation.
    """

    tissue: Tissue
    box_length: float
    minimisation: FireResult


def place_cells(n_cells: int, seed: int, options: DropletOptions) -> DropletStart:
    """Steps 1–3 of the preparation (:mod:`activetissue.assays.droplet`): a random cube at
    packing fraction 1 (for a ball, of :data:`BALL_MARGIN` × 6/π × ``n_cells`` cells),
    minimised by FIRE at Γ = 0 without activity in its periodic box, then wrapped into the
    cube; a ball keeps the ``n_cells`` nearest the cube's middle, away from the wrapped faces.
    """
    ball = options.initial_shape == "ball"
    n_packed = math.ceil(BALL_MARGIN * 6.0 / math.pi * n_cells) if ball else n_cells
    cube, box = random_cube(n_packed, seed, options.radius_width, options.radius_width_reading)
    passive = ModelParameters(
        adhesion=0.0, active_force=0.0, persistence_time=1.0, boundary="periodic", box_length=box
    )
    sim = Simulation(cube, passive, dt=options.dt, seed=seed)
    fire = minimize_fire(sim)
    # Remove periodicity: wrap into the cube so it is one piece, then free boundaries.
    wrapped = np.mod(sim.positions, box)
    radii = cube.radii
    if ball:
        # The ball is cut from the middle of the cube, away from the wrapped faces.
        dist = np.linalg.norm(wrapped - 0.5 * box, axis=1)
        keep = np.sort(np.argsort(dist, kind="stable")[:n_cells])
        wrapped, radii = wrapped[keep], radii[keep]
    return DropletStart(Tissue(wrapped, radii), box, fire)
