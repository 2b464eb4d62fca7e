"""Setting up a fusion: the two droplets, read or prepared, placed so their outer radii overlap."""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from activetissue.assays.common import load_droplet
from activetissue.assays.fusion.options import FusionOptions
from activetissue.errors import UserError
from activetissue.model.parameters import ModelParameters
from activetissue.model.state import Tissue

logger = logging.getLogger("activetissue.assays.fusion")

Droplet = str | os.PathLike[str] | Tissue | None
"""A droplet of the pair: a GSD file (its last frame), a tissue, or None (prepared)."""


@dataclass(frozen=True)
class FusionSetup:
    """The pair at the start of a fusion.

    Attributes
    ----------
    tissue : Tissue
        Both droplets, A's cells first (centres in R).
    labels : (N,) int array
        0 for a cell of A, 1 for one of B.
    info : dict
        The summary's ``setup``: outer radii and separation (R), where each droplet came
        from, the cell counts and how round both droplets are.
    """

    tissue: Tissue
    labels: np.ndarray
    info: dict[str, Any]


def check_droplet_files(droplet_a: Droplet, droplet_b: Droplet) -> None:
    """A droplet given as a path must be a file (checked before the run's folder is made).

    Raises
    ------
    UserError
        Naming the missing file.
    """
    for droplet in (droplet_a, droplet_b):
        if isinstance(droplet, str | os.PathLike) and not Path(droplet).is_file():
            raise UserError(f"{droplet}: no such GSD file")


def place_droplets(
    a: Tissue, b: Tissue, overlap: float = 0.5
) -> tuple[Tissue, np.ndarray, dict[str, float]]:
    """Put droplets A (at −x) and B (at +x) so their outer radii overlap by ``overlap`` (R).

    Returns the combined tissue (A's cells first), labels (0 for A, 1 for B) and the
    placement (outer radii and centre separation, R).
    """
    from activetissue.analysis.structure import outer_radius

    ra = outer_radius(a.positions, a.radii, method="hull")
    rb = outer_radius(b.positions, b.radii, method="hull")
    sep = ra + rb - overlap
    if sep <= 0:
        raise UserError(f"overlap: {overlap} is larger than the droplets' radii ({ra + rb:.3g})")
    pa = a.positions - a.positions.mean(axis=0) + [-0.5 * sep, 0.0, 0.0]
    pb = b.positions - b.positions.mean(axis=0) + [0.5 * sep, 0.0, 0.0]
    tissue = Tissue(np.concatenate([pa, pb]), np.concatenate([a.radii, b.radii]))
    labels = np.repeat([0, 1], [a.n_cells, b.n_cells])
    return tissue, labels, {"outer_radius_a": ra, "outer_radius_b": rb, "separation": sep}


def droplet_of(
    source: Droplet, cells: int, seed: int, shape: str, parameters: ModelParameters
) -> tuple[Tissue, str]:
    """One droplet of the pair and where it came from (for the summary).

    None prepares one of ``cells`` cells with ``seed``: a carved ball settles under the
    fusion's own ``parameters``; a cube is rounded under the paper's rounding parameters
    of the reading (:func:`activetissue.assays.droplet.setup.rounding_parameters`).
    """
    if source is None:
        from activetissue.assays.droplet.run import prepare_droplet
        from activetissue.assays.droplet.setup import rounding_parameters

        rounding = (
            parameters
            if shape == "ball"
            else rounding_parameters(parameters.active_scope, parameters.ring_point)
        )
        tissue, _ = prepare_droplet(cells, seed, initial_shape=shape, rounding=rounding)
        return tissue, f"prepared (cells={cells}, seed={seed}, initial_shape={shape})"
    return load_droplet(source)


def set_up_fusion(
    droplet_a: Droplet,
    droplet_b: Droplet,
    options: FusionOptions,
    parameters: ModelParameters,
    *,
    quiet: bool = False,
) -> FusionSetup:
    """The two droplets read or prepared (``options.cells``, ``droplet_seeds``,
    ``droplet_shape``) and placed ``options.overlap`` (R) into each other.

    Logs a warning (unless ``quiet``) when either droplet is not round.
    """
    from activetissue.assays.droplet.measure import roundness

    seed_a, seed_b = options.droplet_seeds
    shape = options.droplet_shape
    a, src_a = droplet_of(droplet_a, options.cells, seed_a, shape, parameters)
    b, src_b = droplet_of(droplet_b, options.cells, seed_b, shape, parameters)
    tissue, labels, placement = place_droplets(a, b, options.overlap)
    shapes = {"a": roundness(a.positions), "b": roundness(b.positions)}
    info = {
        **placement,
        "droplet_a": src_a,
        "droplet_b": src_b,
        "cells_a": a.n_cells,
        "cells_b": b.n_cells,
        "roundness": shapes,
        "droplets_round": all(v["round"] for v in shapes.values()),
    }
    if not info["droplets_round"] and not quiet:
        logger.warning(
            "fusion: the droplets are not round (hull asphericity %.3g and %.3g, %.2g and "
            "%.2g x a ball's; gyration axis ratios %.3g and %.3g)",
            shapes["a"]["asphericity"],
            shapes["b"]["asphericity"],
            shapes["a"]["ratio"],
            shapes["b"]["ratio"],
            shapes["a"]["gyration_ratio"],
            shapes["b"]["gyration_ratio"],
        )
    return FusionSetup(tissue, labels, info)
