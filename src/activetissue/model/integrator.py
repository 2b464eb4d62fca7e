"""The integrator: explicit Euler for the overdamped active adhesive sphere model.

:class:`Simulation` owns a tissue's state, the neighbour list and the per-contact
renewal state, and advances them with the compiled kernels of
:mod:`activetissue.model.kernels`. The per-step hot path runs entirely in numba; Python
is entered only to rebuild the neighbour list (every few tens of steps) and between
output frames.

Reproducibility: every random number is a function of (seed, contact, birth step,
epoch), the force sum order is canonical, and each thread writes only its own cells,
so a run is bit-identical for the same seed on any number of threads, and a run resumed
from :meth:`Simulation.get_state` continues bit-identically.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from activetissue.errors import SimulationUnstable, UserError
from activetissue.model import kernels as K
from activetissue.model.neighbors import build_neighbor_list, carry_pair_state
from activetissue.model.parameters import ModelParameters, xi_scale
from activetissue.model.state import Tissue
from activetissue.model.walls import Walls


class Simulation:
    """Overdamped dynamics of a tissue under the model.

    Parameters
    ----------
    tissue : Tissue
        Initial cell centres and radii (copied).
    parameters : ModelParameters
        Model parameters (validated here).
    dt : float
        Time step in τ (default 0.01, the paper's).
    seed : int
        Seed of the counter-based random numbers (0 <= seed < 2**63).
    walls : Walls or None
        Optional tensiometer plates.

    Attributes
    ----------
    step : int
        Steps done since the start of the run (continues across a resume).
    time : float
        step · dt, in τ.
    """

    def __init__(
        self,
        tissue: Tissue,
        parameters: ModelParameters,
        dt: float = 0.01,
        seed: int = 0,
        walls: Walls | None = None,
        wall_speed: float = 0.0,
        wall_target: float | None = None,
    ) -> None:
        parameters.validate(dt)
        if (
            isinstance(seed, bool)
            or not isinstance(seed, int | np.integer)
            or not (0 <= seed < 2**63)
        ):
            raise UserError(f"seed: expected an integer in [0, 2**63), got {seed!r}")
        self.parameters = parameters
        self.dt = float(dt)
        self.seed = int(seed)
        self.radii = tissue.radii.copy()
        self.positions = tissue.positions.copy()
        self.step = 0
        self.walls = walls
        n = tissue.n_cells
        if parameters.boundary == "periodic":
            box = float(parameters.box_length)  # type: ignore[arg-type]
            if 2.0 * (2.0 * self.radii.max() + parameters.skin) > box:
                raise UserError(f"model.box_length: {box} too small for the cells' size")
        self._ip = np.zeros(K.N_IP, dtype=np.int64)
        self._fp = np.zeros(K.N_FP, dtype=np.float64)
        self._set_parameters(parameters)
        if walls is not None:
            self._ip[K.IP_WALLS] = 1
            self._ip[K.IP_WALL_LAW] = walls.law_code
            self._fp[K.FP_WALL_BOTTOM] = walls.z_bottom
            self._fp[K.FP_WALL_TOP] = walls.z_top
            self._fp[K.FP_WALL_RADIUS] = walls.radius
            self._fp[K.FP_WALL_SPACING] = walls.lattice_spacing
            self._fp[K.FP_WALL_STIFFNESS] = walls.stiffness
            self._fp[K.FP_WALL_SPEED] = wall_speed
            self._fp[K.FP_WALL_TARGET] = walls.z_top if wall_target is None else wall_target
        self.force = np.zeros((n, 3))
        self._disp2 = np.zeros(n)
        self._status = np.zeros(n, dtype=np.int8)
        self._wall_fz = np.zeros((n, 2))
        self._cstate = np.zeros((n, 3), dtype=np.int64)
        self._cstate[:, 0] = -1
        self._cstate[:, 1] = -1
        self._cfstate = np.zeros((n, 3))
        self._offsets = np.zeros(n + 1, dtype=np.int64)
        self._neighbors = np.zeros(0, dtype=np.int64)
        self._pstate = np.zeros((0, 3), dtype=np.int64)
        self._pfstate = np.zeros((0, 3))
        self._rebuild()

    # -- parameters -------------------------------------------------------------------
    def _set_parameters(self, p: ModelParameters) -> None:
        ip, fp = self._ip, self._fp
        ip[K.IP_SEED] = self.seed
        ip[K.IP_WINDOW] = p.renewal_steps(self.dt)
        if p.active_force == 0.0:
            ip[K.IP_SCOPE] = 0
        else:
            ip[K.IP_SCOPE] = 1 if p.active_scope == "per_pair" else 2
        ip[K.IP_POISSON] = 1 if p.renewal == "poisson" else 0
        ip[K.IP_PERIODIC] = 1 if p.boundary == "periodic" else 0
        ip[K.IP_HERTZ] = 1 if p.contact_law == "hertz" else 0
        fp[K.FP_ADHESION] = p.adhesion
        fp[K.FP_AMPLITUDE] = p.active_force * xi_scale(p.xi_normalization)
        fp[K.FP_P_RENEW] = self.dt / p.persistence_time
        fp[K.FP_DT] = self.dt
        fp[K.FP_BOX] = p.box_length if p.boundary == "periodic" else 0.0
        fp[K.FP_MAX_OVERLAP] = np.inf if p.max_overlap is None else p.max_overlap
        fp[K.FP_MAX_DISP] = p.max_step_displacement
        fp[K.FP_SKIN] = p.skin

    @property
    def time(self) -> float:
        return self.step * self.dt

    @property
    def n_cells(self) -> int:
        return int(self.positions.shape[0])

    @property
    def tissue(self) -> Tissue:
        return Tissue(self.positions.copy(), self.radii.copy())

    @property
    def top_wall(self) -> float:
        """Current height of the top wall (R)."""
        return float(self._fp[K.FP_WALL_TOP])

    def set_wall_motion(self, speed: float, target: float) -> None:
        """Move the top wall down at ``speed`` (R/τ) until it reaches ``target``."""
        self._fp[K.FP_WALL_SPEED] = speed
        self._fp[K.FP_WALL_TARGET] = target

    # -- neighbour list ---------------------------------------------------------------
    def _rebuild(self) -> None:
        p = self.parameters
        self._inv_r = 1.0 / self.radii
        longest = int(np.diff(self._offsets).max()) if self._neighbors.size else 32
        nlist = build_neighbor_list(
            self.positions,
            self.radii,
            p.skin,
            p.boundary == "periodic",
            self._fp[K.FP_BOX],
            capacity=longest + 16,
        )
        offsets, neighbors = nlist[0], nlist[1]
        self._pstate, self._pfstate = carry_pair_state(
            self._offsets, self._neighbors, self._pstate, self._pfstate, offsets, neighbors
        )
        self._nlist = nlist
        self._offsets, self._neighbors = offsets, neighbors
        self._fslot = np.zeros((neighbors.shape[0], 3), dtype=np.int64)
        self._ref = self.positions.copy()
        self._disp2 = np.zeros(self.n_cells)

    def _list_expired(self) -> bool:
        """True once two cells may have closed in by more than the skin since the build."""
        if self._disp2.size < 2:
            return bool(self._disp2.size and np.sqrt(self._disp2.max()) > self.parameters.skin)
        top2 = np.partition(self._disp2, -2)[-2:]
        return bool(np.sqrt(top2).sum() > self.parameters.skin)

    # -- stepping ---------------------------------------------------------------------
    def advance(self, nsteps: int) -> np.ndarray | None:
        """Advance ``nsteps`` steps of dt.

        Returns
        -------
        ndarray (nsteps, 3) or None
            With walls: per step, the top wall's height and the z forces of the cells on
            the top and bottom walls (force K·R) at that step's positions.

        Raises
        ------
        SimulationUnstable
            On a non-finite force, an overlap beyond ``max_overlap`` or a displacement
            beyond ``max_step_displacement``; the state is left at the failing step.
        """
        log = np.zeros((max(nsteps, 0), 3)) if self.walls is not None else np.zeros((1, 3))
        done = 0
        while done < nsteps:
            if self._list_expired():
                self._rebuild()
            view = log[done:] if self.walls is not None else log
            k, code, cell = K.run_steps(
                *self._kernel_arrays(),
                self.step,
                nsteps - done,
                self._ip,
                self._fp,
                view,
            )
            self.step += int(k)
            done += int(k)
            if code != K.OK:
                self._status[:] = 0
                raise SimulationUnstable(self.step, f"{K.STATUS_TEXT[int(code)]} (cell {cell})")
        return log if self.walls is not None else None

    def _kernel_arrays(self) -> tuple:
        """The state arrays the kernels take, in their order."""
        return (
            self.positions,
            self._ref,
            self.radii,
            self._inv_r,
            self._nlist,
            self._pstate,
            self._pfstate,
            self._fslot,
            self._cstate,
            self._cfstate,
            self.force,
            self._disp2,
            self._status,
            self._wall_fz,
        )

    def move(self, delta: np.ndarray) -> None:
        """Displace cells by ``delta`` (N, 3) outside the dynamics (used by minimisers)."""
        self.positions += delta
        d2 = np.einsum("ij,ij->i", self.positions - self._ref, self.positions - self._ref)
        if not np.all(np.isfinite(d2)):
            raise SimulationUnstable(self.step, "non-finite cell position")
        self._disp2 = d2
        if self._list_expired():
            self._rebuild()

    def compute_forces(self) -> np.ndarray:
        """Total force on every cell at the current positions, without moving them.

        The renewal state is updated as by a step (a draw made now is the draw the next
        step would make), so calling this does not change the trajectory.
        """
        K.compute_forces(
            *self._kernel_arrays(),
            self.step,
            self._ip,
            self._fp,
            0.0,
        )
        self._status[:] = 0
        return self.force.copy()

    def contact_energy(self) -> float:
        """Σ over contacts of ½δ² − Γδ (Hertz: ⅖δ^{5/2} − Γδ), energy K·R²."""
        p = self.parameters
        return float(
            K.contact_energy(
                self.positions,
                self.radii,
                self._offsets,
                self._neighbors,
                p.adhesion,
                p.boundary == "periodic",
                self._fp[K.FP_BOX],
                p.contact_law == "hertz",
            )
        )

    def contacts(self) -> tuple[np.ndarray, np.ndarray]:
        """Index pairs (i < j) of overlapping cells at the current positions."""
        i = np.repeat(np.arange(self.n_cells), np.diff(self._offsets))
        j = self._neighbors
        d = self.positions[j] - self.positions[i]
        if self.parameters.boundary == "periodic":
            box = self._fp[K.FP_BOX]
            d -= box * np.rint(d / box)
        inside = np.einsum("ij,ij->i", d, d) < (self.radii[i] + self.radii[j]) ** 2
        return i[inside], j[inside]

    def active_draws(self) -> dict[str, np.ndarray]:
        """The current active-force draws, for inspection and tests.

        ``per_pair``: arrays ``i``, ``j`` (i < j, pairs in contact), ``amplitude`` (σξ,
        positive when i pulls, negative when j pulls), ``cos``, ``sin`` (ring angle),
        ``birth``, ``epoch``, ``next_renewal``. ``per_cell``: ``partner`` (-1 for none),
        ``amplitude``, ``cos``, ``sin``, ``epoch``, ``next_renewal`` per cell.
        """
        if self.parameters.active_scope == "per_cell":
            return {
                "partner": self._cstate[:, 0].copy(),
                "epoch": self._cstate[:, 1].copy(),
                "next_renewal": self._cstate[:, 2].copy(),
                "amplitude": self._cfstate[:, 0].copy(),
                "cos": self._cfstate[:, 1].copy(),
                "sin": self._cfstate[:, 2].copy(),
            }
        i = np.repeat(np.arange(self.n_cells), np.diff(self._offsets))
        j = self._neighbors
        live = self._pstate[:, 0] >= 0
        return {
            "i": i[live],
            "j": j[live],
            "birth": self._pstate[live, 0].copy(),
            "epoch": self._pstate[live, 1].copy(),
            "next_renewal": self._pstate[live, 2].copy(),
            "amplitude": self._pfstate[live, 0].copy(),
            "cos": self._pfstate[live, 1].copy(),
            "sin": self._pfstate[live, 2].copy(),
        }

    # -- checkpoint state -------------------------------------------------------------
    def get_state(self) -> dict[str, Any]:
        """Everything needed to continue bit-identically (arrays and scalars, no pickle).

        Only contacts carry renewal state; the cached draws are recomputed on restore.
        """
        i = np.repeat(np.arange(self.n_cells), np.diff(self._offsets))
        j = self._neighbors
        live = self._pstate[:, 0] >= 0
        return {
            "step": np.int64(self.step),
            "positions": self.positions.copy(),
            "radii": self.radii.copy(),
            "pair_i": i[live],
            "pair_j": j[live],
            "pair_state": self._pstate[live].copy(),
            "pair_draw": self._pfstate[live].copy(),
            "cell_state": self._cstate.copy(),
            "cell_draw": self._cfstate.copy(),
            "wall_top": np.float64(self._fp[K.FP_WALL_TOP]),
        }

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a state saved by :meth:`get_state` (same parameters and seed)."""
        positions = np.asarray(state["positions"], dtype=np.float64)
        if positions.shape != self.positions.shape:
            raise UserError(f"checkpoint: {positions.shape[0]} cells, simulation {self.n_cells}")
        self.positions = positions.copy()
        self.radii = np.asarray(state["radii"], dtype=np.float64).copy()
        self.step = int(state["step"])
        self._cstate = np.asarray(state["cell_state"], dtype=np.int64).copy()
        self._cfstate = np.asarray(state["cell_draw"], dtype=np.float64).copy()
        self._fp[K.FP_WALL_TOP] = float(state["wall_top"])
        # Build the list, then put the saved contact state into its slots.
        self._offsets = np.zeros(self.n_cells + 1, dtype=np.int64)
        self._neighbors = np.zeros(0, dtype=np.int64)
        self._pstate = np.zeros((0, 3), dtype=np.int64)
        self._pfstate = np.zeros((0, 3))
        self._rebuild()
        pi = np.asarray(state["pair_i"], dtype=np.int64)
        pj = np.asarray(state["pair_j"], dtype=np.int64)
        saved_offsets = np.searchsorted(pi, np.arange(self.n_cells + 1))
        self._pstate, self._pfstate = carry_pair_state(
            saved_offsets,
            pj,
            np.asarray(state["pair_state"], dtype=np.int64),
            np.asarray(state["pair_draw"], dtype=np.float64),
            self._offsets,
            self._neighbors,
        )
