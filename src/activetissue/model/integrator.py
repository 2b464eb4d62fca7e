"""The integrator: explicit Euler for the overdamped active adhesive sphere model.

:class:`Engine` owns a tissue's state, the neighbour list and the per-contact
renewal state, and advances them with the compiled kernels of
:mod:`activetissue.model.kernels`. The per-step hot path runs entirely in numba; Python
is entered only to rebuild the neighbour list (every few tens of steps) and between
output frames. The run loop, with its actions and writers, is
:class:`activetissue.simulation.Simulation`, a subclass; the engine only steps.

Reproducibility: every random number is a function of (seed, original cell indices,
birth step, epoch), forces are summed in fixed point (exact, order-free integer sums),
and each thread writes only its own block's accumulator, so a run is bit-identical for
the same seed on any number of threads, in any memory order of the cells, and a run
resumed from :meth:`Engine.get_state` continues bit-identically.

Memory order: the engine keeps its per-cell arrays sorted by the bins of its cell list
(re-sorted at every list rebuild), so that neighbours are near in memory. The public
arrays ``positions``, ``radii`` and ``force`` stay in the original order: they are read
into the engine's order when a call starts and written back when it returns, so a caller
may read or modify ``positions`` between calls as before.

Threads: with several numba threads (``numba.set_num_threads``) and at least
``SERIAL_BELOW`` cells, a step's passes are split into blocks, and :class:`ThreadChoice`
runs them on the threads or one after the other on the calling thread, whichever has
been faster (the trajectory is the same either way). numba's default OpenMP layer
busy-waits between parallel regions, which on a loaded machine makes two threads several
times slower than one; :func:`quiet_threads` selects a layer that sleeps instead. It must
be called before the first kernel runs; nothing is changed at import.

Compiling: numba compiles the kernels on the first run after an install or upgrade and
caches them; :func:`cold_start_message` says so, and the engine logs it (INFO, logger
``activetissue.model.integrator``) the first time a process needs the compilation.
"""

from __future__ import annotations

import logging
import os
import time
from typing import Any

import numba
import numpy as np

from activetissue.errors import SimulationUnstable, UserError
from activetissue.model import kernels as K
from activetissue.model.neighbors import (
    build_full_list,
    check_extent,
    full_list_any_order,
    spatial_order,
)
from activetissue.model.parameters import ModelParameters, xi_scale
from activetissue.model.state import Tissue
from activetissue.model.walls import Walls

RING_CODES = {
    "per_step": K.RING_PER_STEP,
    "persistent": K.RING_PERSISTENT,
    "lab_frame": K.RING_LAB_FRAME,
}

BLOCKS_PER_THREAD = 1
"""Parallel tasks per thread in each pass (blocks of cells); results do not depend on it."""
SERIAL_BELOW = 4096
"""Below this many cells the passes run on the calling thread, whatever numba's thread
count: a step is then shorter than waking the other threads is worth."""


logger = logging.getLogger(__name__)

COMPILE_SECONDS = {False: 20, True: 30}
"""Seconds of one core the engine's kernels take to compile, for one block and for several
(both ways of running them), on the reference machine (``python -m bench.profile --cold``)."""
_announced: set[tuple[bool, bool, tuple[int, int]]] = set()


def kernels_cached(
    per_pair: bool = False,
    threaded: bool = False,
    choices: tuple[int, int] | None = None,
) -> bool:
    """Whether the step kernels a run needs are compiled in this process or in numba's cache.

    Parameters
    ----------
    per_pair : bool
        The run's active scope is ``per_pair`` (its kernels are compiled apart).
    threaded : bool
        The run has several blocks: it needs both ways of running them
        (:class:`ThreadChoice`).
    choices : tuple of int, optional
        The run's :func:`kernels.compiled_choices` (each is a compiled copy of its own);
        None: any copy.

    Returns
    -------
    bool
        True also when it cannot be told (numba's caching internals changed, or caching
        is off).
    """
    return all(_cached(K.STEPPERS[per_pair, way][0], choices) for way in {False, threaded})


def _cached(dispatcher: Any, choices: tuple[int, int] | None) -> bool:
    literal = tuple(numba.types.literal(c) for c in choices or ())

    def fits(sig: tuple) -> bool:  # a signature's last arguments are the choices
        return not literal or tuple(sig[-len(literal) :]) == literal

    if any(fits(sig) for sig in dispatcher.signatures):
        return True
    try:
        cache = dispatcher._cache
        want = cache._index_key(None, dispatcher.targetctx.codegen())[1:]
        return any(fits(key[0]) and key[1:] == want for key in cache._cache_file._load_index())
    except Exception:  # private numba API: not knowing is no reason to speak
        return True


def cold_start_message(
    per_pair: bool = False,
    threaded: bool = False,
    choices: tuple[int, int] | None = None,
) -> str | None:
    """What to tell the user before a run whose kernels must first be compiled, or None.

    numba compiles the engine on its first run after an install or an upgrade and keeps
    the result in its cache (``__pycache__`` beside the package, or ``NUMBA_CACHE_DIR``).
    :class:`Engine` logs the message itself (INFO) the first time a process needs it.

    Parameters
    ----------
    per_pair : bool
        The run's active scope is ``per_pair``.
    threaded : bool
        The run has several blocks (several numba threads, at least ``SERIAL_BELOW`` cells).
    choices : tuple of int, optional
        The run's :func:`kernels.compiled_choices`; None: any.

    Returns
    -------
    str or None
        One line naming what is compiled and about how long it takes (seconds of one core
        on the reference machine), or None when the kernels are compiled or cached.
    """
    if kernels_cached(per_pair, threaded, choices):
        return None
    what = "the per_pair engine" if per_pair else "the engine"
    where = " for several threads" if threaded else ""
    return (
        f"compiling {what}{where} (numba): about {COMPILE_SECONDS[threaded]} s of one core, "
        "once after an install or upgrade; later runs load it from numba's cache"
    )


ADAPTIVE_THREADS = True
"""With several blocks, time the two ways of running them (on numba's threads, or one after
the other on the calling thread) and run the faster (:class:`ThreadChoice`); False always
runs them on the threads. The trajectory is the same either way."""


class ThreadChoice:
    """Chooses, list lifetime by list lifetime, whether a run's blocks go to numba's threads.

    A way's cost is its time per particle-step over a list lifetime (rebuild and steps; the
    first lifetime of each way, which may compile, is not counted). Both ways are timed
    ``SAMPLES`` times; then the one with the lower median runs, and the other is tried
    once after ``TRY_FIRST`` lifetimes, then after twice as many each time it loses (up to
    ``TRY_MOST``). A try that beats the median of the way running takes over. So a change
    in the machine's load is found, and a steady one costs little. Why: on a machine
    whose other cores are busy, two threads can run a step several times slower than one
    (each launch and barrier waits for a descheduled thread); the trajectory does not
    depend on the way.
    """

    SAMPLES = 5
    TRY_FIRST = 16
    TRY_MOST = 512
    MIN_WORK = 20_000  # particle-steps: shorter calls are not timed

    def __init__(self) -> None:
        self.costs: dict[bool, list[float]] = {True: [], False: []}
        self.seen = {True: 0, False: 0}
        self.ready = False
        self.best = True
        self.wait = 0
        self.interval = self.TRY_FIRST

    def pick(self) -> bool:
        """True to run the next list lifetime on the threads."""
        if not self.ready:
            return len(self.costs[True]) <= len(self.costs[False])
        self.wait += 1
        if self.wait >= self.interval:
            self.wait = 0
            return not self.best
        return self.best

    def record(self, threaded: bool, seconds: float, work: int) -> None:
        """Count a timed list lifetime.

        Parameters
        ----------
        threaded : bool
            It ran on numba's threads.
        seconds : float
            Its wall-clock time (s), rebuild included.
        work : int
            Its particle-steps (steps times cells).
        """
        if work < self.MIN_WORK:
            return
        self.seen[threaded] += 1
        if self.seen[threaded] == 1:
            return  # may include compiling
        cost = seconds / work
        if self.ready and threaded != self.best:  # a try of the other way
            if cost < float(np.median(self.costs[self.best])):
                self.best = threaded
                self.costs[threaded] = [cost]
                self.interval = self.TRY_FIRST
            else:
                self.interval = min(2 * self.interval, self.TRY_MOST)
            return
        costs = self.costs[threaded]
        costs.append(cost)
        del costs[: -self.SAMPLES]
        if not self.ready and min(len(c) for c in self.costs.values()) >= self.SAMPLES:
            self.ready = True
            self.best = float(np.median(self.costs[True])) <= float(np.median(self.costs[False]))


CELL_WEIGHT = 4
"""A cell's own work in a step (its pull, its gather and move) in units of one pair slot's,
as measured on the default workload; blocks are split by slots plus this per cell."""


def split_blocks(offsets: np.ndarray, nblocks: int) -> np.ndarray:
    """Block bounds over the cells that balance the work: list slots plus ``CELL_WEIGHT``
    per cell (results do not depend on the split)."""
    n = offsets.shape[0] - 1
    if nblocks == 1:
        return np.array([0, n], dtype=np.int64)
    work = offsets.astype(np.int64) + CELL_WEIGHT * np.arange(n + 1)
    targets = work[-1] * np.arange(1, nblocks) / nblocks
    inner = np.searchsorted(work, targets)
    return np.concatenate(([0], inner, [n])).astype(np.int64)


def quiet_threads(layer: str = "omp") -> str:
    """Make numba's worker threads sleep, not spin, while they wait. Call before any kernel.

    ``layer="omp"`` (default) keeps numba's OpenMP layer with ``OMP_WAIT_POLICY=passive``
    (and ``KMP_BLOCKTIME=0`` for Intel's runtime), and falls back to ``"workqueue"`` where
    numba has no OpenMP; ``"workqueue"`` selects numba's own pool, whose workers wait on a
    condition variable; ``"tbb"`` needs the ``tbb`` package. Passive OpenMP launches a
    parallel region 5–15 times faster than ``workqueue`` on the reference machine (16–20
    against 95–244 µs, ``python -m bench.threads --launch``), and the engine launches two
    per step. The same can be had without code, before
    Python starts: ``OMP_WAIT_POLICY=passive``, or ``NUMBA_THREADING_LAYER=workqueue``.
    Returns the layer that will run (numba's choice is fixed at the first parallel call,
    so calling this later changes nothing and says which layer is already running).
    """
    from numba.np.ufunc import parallel

    if parallel._is_initialized:
        return numba.threading_layer()
    if layer not in ("omp", "workqueue", "tbb"):
        raise UserError(f"threading layer: {layer!r} is not one of omp, workqueue, tbb")
    if layer == "omp":
        # Before OpenMP's runtime is loaded: it reads its settings once, when it loads.
        os.environ.setdefault("OMP_WAIT_POLICY", "passive")
        os.environ.setdefault("KMP_BLOCKTIME", "0")
        try:
            from numba.np.ufunc import omppool  # noqa: F401
        except ImportError:
            layer = "workqueue"
    numba.config.THREADING_LAYER = layer
    return layer


class Engine:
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
    wall_speed : float
        Speed (R/τ) at which the top wall moves down, until ``wall_target``.
    wall_target : float or None
        Height (R) at which the top wall stops; None: where it starts.
    reorder : bool
        Keep the cells in spatial (bin) order in memory, re-sorted at every list rebuild
        (default). The public arrays (``positions``, ``force``, ``radii``, every output)
        stay in the original cell order, and the trajectory is bit-identical either way;
        False only costs speed (it exists to test that).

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
        *,
        reorder: bool = True,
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
        self._check_contact_range(self.radii)
        self._wall = np.zeros(2)
        self._wall_motion = (0.0, 0.0)
        if walls is not None:
            self._wall[K.WALL_BOTTOM] = walls.z_bottom
            self._wall[K.WALL_TOP] = walls.z_top
            self._wall_motion = (
                float(wall_speed),
                float(walls.z_top if wall_target is None else wall_target),
            )
        self._prm = self._kernel_params()
        self._steppers: dict[tuple, Any] = {}  # compiled copies of the step, by kind
        self.force = np.zeros((n, 3))
        self._reorder = bool(reorder)
        # Internal state, in the engine's memory order: internal cell k is cell ids[k].
        self._ids = np.arange(n, dtype=np.int64)
        self._pos = np.ascontiguousarray(self.positions.T)  # (3, N)
        self._rad = self.radii.copy()
        self._force = np.zeros((n, 3))
        self._facc = np.zeros((n, 3), dtype=np.int64)
        self._disp2 = np.zeros(n)
        self._status = np.zeros(n, dtype=np.int8)
        self._wall_fz = np.zeros((n, 2))
        self._pull = np.zeros((n, 3), dtype=np.int64)
        self._keys = K.cell_keys(self.seed, self._ids)
        self._cstate = np.zeros((n, 3), dtype=np.int64)
        self._cstate[:, 0] = -1
        self._cstate[:, 1] = -1
        self._cfstate = np.zeros((n, K.N_DRAW))
        self._offsets = np.zeros(n + 1, dtype=np.uint64)
        self._neighbors = np.zeros(0, dtype=np.uint32)
        self._pstate = np.zeros((0, 3), dtype=np.int64)
        self._pfstate = np.zeros((0, K.N_DRAW))
        self._threads = ThreadChoice()
        self._rebuilds = 0
        self._announce_compile()
        self._rebuild()

    @property
    def kernel_parameters(self) -> K.Params:
        """The parameters as the compiled kernels read them (:class:`kernels.Params`): σ as
        ``amplitude`` (σ times the ξ normalisation's scale), p_t as ``window`` and
        ``p_renew``, the readings as integer codes."""
        return self._prm

    @property
    def rebuilds(self) -> int:
        """Neighbour-list rebuilds (spatial re-sorts) since the engine was made."""
        return self._rebuilds

    @property
    def blocks(self) -> int:
        """Blocks of cells the step's passes are split into (one per thread and more)."""
        return int(self._nblocks)

    @property
    def threaded(self) -> bool:
        """Whether the blocks run on numba's threads now (the engine keeps them on the
        calling thread where that has been faster, :data:`ADAPTIVE_THREADS`)."""
        return bool(self._nblocks > 1 and (not ADAPTIVE_THREADS or self._threads.best))

    def _announce_compile(self) -> None:
        """Log, once per process and kind of run, that the kernels are being compiled."""
        kind = (
            self._prm.scope == K.SCOPE_PER_PAIR,
            self._block_count() > 1,
            K.compiled_choices(self._prm),
        )
        if kind in _announced:
            return
        _announced.add(kind)
        message = cold_start_message(*kind)
        if message:
            logger.info(message)

    def _block_count(self) -> int:
        """Blocks of the passes: one on the calling thread, one per thread on numba's."""
        n = self.n_cells
        threads = numba.get_num_threads()
        if threads == 1 or n < SERIAL_BELOW:
            return 1
        return min(threads * BLOCKS_PER_THREAD, max(1, n // 16))

    # -- parameters -------------------------------------------------------------------
    def _kernel_params(self) -> K.Params:
        """The kernels' record of the parameters (:class:`activetissue.model.kernels.Params`)."""
        p = self.parameters
        walls = self.walls
        if p.active_force == 0.0:
            scope = K.SCOPE_PASSIVE
        elif p.active_scope == "per_pair":
            scope = K.SCOPE_PER_PAIR
        else:
            scope = K.SCOPE_PER_CELL
        box = float(p.box_length) if p.boundary == "periodic" else 0.0  # type: ignore[arg-type]
        speed, target = self._wall_motion
        return K.Params(
            seed=self.seed,
            window=int(p.renewal_steps(self.dt)),
            scope=scope,
            poisson=int(p.renewal == "poisson"),
            periodic=int(p.boundary == "periodic"),
            walls=int(walls is not None),
            wall_law=walls.law_code if walls is not None else 0,
            contact_law=K.CONTACT_LAWS[p.contact_law],
            ring=RING_CODES[p.ring_point],
            adhesion=float(p.adhesion),
            amplitude=float(p.active_force * xi_scale(p.xi_normalization)),
            p_renew=float(self.dt / p.persistence_time),
            dt=self.dt,
            box=box,
            inv_box=1.0 / box if box > 0.0 else 0.0,
            max_overlap=np.inf if p.max_overlap is None else float(p.max_overlap),
            max_disp=float(p.max_step_displacement),
            skin=float(p.skin),
            wall_radius=float(walls.radius) if walls is not None else 0.0,
            wall_spacing=float(walls.lattice_spacing) if walls is not None else 0.0,
            wall_stiffness=float(walls.stiffness) if walls is not None else 0.0,
            wall_target=target,
            wall_speed=speed,
        )

    def _check_contact_range(self, radii: np.ndarray) -> None:
        """Refuse Γ and radii whose contact forces could exceed the rows' fixed-point range."""
        p = self.parameters
        power = K.CONTACT_EXPONENTS[K.CONTACT_LAWS[p.contact_law]]
        bound = p.adhesion + (2.0 * float(radii.max())) ** power
        if not bound < K.CONTACT_RANGE:
            raise UserError(
                f"model.adhesion: Γ = {p.adhesion:g} with cells of radius up to "
                f"{float(radii.max()):g} R could give contact forces beyond the engine's "
                f"range ({K.CONTACT_RANGE:g} K·R)"
            )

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
        return float(self._wall[K.WALL_TOP])

    @property
    def bottom_wall(self) -> float:
        """Current height of the bottom wall (R)."""
        return float(self._wall[K.WALL_BOTTOM])

    def set_bottom_wall(self, z: float) -> None:
        """Put the bottom wall at height ``z`` (R); the engine itself never moves it."""
        if self.walls is None:
            raise ValueError("set_bottom_wall: this simulation has no walls")
        self._wall[K.WALL_BOTTOM] = z

    def set_wall_motion(self, speed: float, target: float) -> None:
        """Move the top wall down at ``speed`` (R/τ) until it reaches ``target``."""
        self._wall_motion = (float(speed), float(target))
        self._prm = self._kernel_params()

    # -- memory order -----------------------------------------------------------------
    def _pull_public(self) -> None:
        """Read the public positions into the engine's order; refresh the displacements."""
        self._pos[...] = self.positions[self._ids].T
        e = self._pos - self._ref
        self._disp2 = np.einsum("ij,ij->j", e, e)

    def _push_public(self) -> None:
        """Write the engine's positions and forces back in the original order."""
        self.positions[self._ids] = self._pos.T
        self.force[self._ids] = self._force

    def _renewal_arrays(self) -> tuple:
        """The kernels' ``renewal`` tuple: pair and cell state and draws."""
        return (self._pstate, self._pfstate, self._cstate, self._cfstate)

    def _cell_order_arrays(self) -> tuple:
        """The kernels' ``cells`` tuple, in the engine's memory order."""
        return (
            self._pos,
            self._ref,
            self._rad,
            self._inv_r,
            self._ids,
            self._force,
            self._disp2,
            self._status,
            self._wall_fz,
            self._pull,
            self._keys,
            self._facc,
        )

    # -- neighbour list ---------------------------------------------------------------
    def _rebuild(self, threaded: bool = True) -> None:
        """Re-sort the cells spatially, build the full list, carry the pair state over.

        ``threaded``: the list scan may run on numba's threads (when there are blocks)."""
        self._rebuilds += 1
        p = self.parameters
        n = self.n_cells
        periodic = p.boundary == "periodic"
        box = self._prm.box
        cutoff = 2.0 * float(self._rad.max()) + p.skin
        use_bins = check_extent(self._pos, cutoff, periodic, box)
        nblocks = self._block_count()
        longest = int(np.diff(self._offsets.astype(np.int64)).max()) if self._neighbors.size else 40
        old = (self._offsets, self._neighbors, self._pstate, self._pfstate)
        if use_bins and self._reorder:
            perm, grid = spatial_order(self._pos, cutoff, periodic, box)
            inv = np.empty(n, dtype=np.int64)
            inv[perm] = np.arange(n)
            (
                self._pos,
                self._rad,
                self._ids,
                self._cstate,
                self._cfstate,
                self._force,
            ) = K.permute_cells(
                perm, inv, self._pos, self._rad, self._ids, self._cstate, self._cfstate, self._force
            )
            offsets, neighbors = build_full_list(
                self._pos,
                self._rad,
                p.skin,
                periodic,
                box,
                grid,
                capacity=longest + 8,
                nblocks=nblocks if threaded else 1,
            )
            where = perm
            self._keys = K.cell_keys(self.seed, self._ids)
        else:
            if use_bins:
                offsets, neighbors = full_list_any_order(
                    self._pos, self._rad, p.skin, periodic, box
                )
            else:
                offsets, neighbors = build_full_list(
                    self._pos, self._rad, p.skin, periodic, box, None, capacity=longest + 8
                )
            where = np.arange(n, dtype=np.int64)
        if self._prm.scope == K.SCOPE_PER_PAIR:
            self._pstate, self._pfstate = K.carry_pair_state(*old, where, offsets, neighbors)
        else:
            self._pstate = np.zeros((0, 3), dtype=np.int64)
            self._pfstate = np.zeros((0, K.N_DRAW))
        blocks = split_blocks(offsets, nblocks)
        widest = int(np.diff(blocks).max()) if nblocks > 1 else 0
        outbox = np.zeros((nblocks, widest, 4), dtype=np.int64)
        outcount = np.zeros(nblocks, dtype=np.int64)
        bstats = np.zeros((nblocks, K.N_BSTATS))
        self._nblocks = nblocks
        self._offsets, self._neighbors = offsets, neighbors
        self._nlist = (offsets, neighbors, blocks, outbox, outcount, bstats)
        self._inv_r = 1.0 / self._rad
        self._ref = self._pos.copy()
        self._disp2 = np.zeros(n)
        self._status = np.zeros(n, dtype=np.int8)
        self._facc = np.zeros((n, 3), dtype=np.int64)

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
        self._pull_public()
        expired = self._list_expired()  # the caller may have moved cells since the last call
        per_pair = self._prm.scope == K.SCOPE_PER_PAIR
        try:
            while done < nsteps:
                threaded = self._nblocks > 1 and (not ADAPTIVE_THREADS or self._threads.pick())
                start = time.perf_counter()
                if expired:
                    self._rebuild(threaded)
                    threaded = threaded and self._nblocks > 1
                # The steps stop short of nsteps only when the list must be rebuilt.
                expired = True
                view = log[done:] if self.walls is not None else log
                args = (
                    self._cell_order_arrays(),
                    self._nlist,
                    self._renewal_arrays(),
                    self.step,
                    nsteps - done,
                    self._prm,
                    self._wall,
                    view,
                )
                k, code, cell = self._call_step(0, per_pair, threaded, args)
                if self._nblocks > 1 and ADAPTIVE_THREADS:
                    self._threads.record(
                        threaded, time.perf_counter() - start, int(k) * self.n_cells
                    )
                self.step += int(k)
                done += int(k)
                if code != K.OK:
                    self._status[:] = 0
                    cell = int(self._ids[cell]) if cell >= 0 else cell
                    raise SimulationUnstable(self.step, f"{K.STATUS_TEXT[int(code)]} (cell {cell})")
        finally:
            self._push_public()
        return log if self.walls is not None else None

    def _call_step(self, which: int, per_pair: bool, threaded: bool, args: tuple) -> Any:
        """Call ``STEPPERS[per_pair, threaded][which]`` on ``args``, in its compiled copy for
        this run's :func:`kernels.compiled_choices`, looked up once: the engine's arrays
        keep their types for its life, so the copy fits every later call."""
        choices = K.compiled_choices(self._prm)
        key = (which, per_pair, threaded, choices)
        found = self._steppers.get(key)
        if found is None:
            found = K.compiled_copy(K.STEPPERS[per_pair, threaded][which], args, choices)
            self._steppers[key] = found
        return found(*args, *choices)

    def move(self, delta: np.ndarray) -> None:
        """Displace cells by ``delta`` (N, 3) outside the dynamics (used by minimisers)."""
        self.positions += delta
        self._pull_public()
        if not np.all(np.isfinite(self._disp2)):
            raise SimulationUnstable(self.step, "non-finite cell position")
        if self._list_expired():
            self._rebuild()

    def compute_forces(self) -> np.ndarray:
        """Total force on every cell at the current positions, without moving them.

        The renewal state is updated as by a step (a draw made now is the draw the next
        step would make), so calling this does not change the trajectory.
        """
        self._pull_public()
        if self._list_expired():  # the last step may have left the list stale
            self._rebuild()
        threaded = self.threaded
        args = (
            self._cell_order_arrays(),
            self._nlist,
            self._renewal_arrays(),
            self.step,
            self._prm,
            self._wall,
            0.0,
        )
        per_pair = self._prm.scope == K.SCOPE_PER_PAIR
        self._call_step(1, per_pair, threaded, args)
        self._status[:] = 0
        self._push_public()
        return self.force.copy()

    def virial(self, cell_bins: np.ndarray | None = None, n_bins: int = 1) -> dict[str, np.ndarray]:
        """The pair forces' virial Σ (r_i − r_j) ⊗ f_i at the current positions (K·R²).

        f_i is the force of the pair on i; every pair force is equal and opposite, active
        pulls included, so −virial/V is the tissue's mechanical stress (no kinetic term in
        overdamped dynamics). The draws are those the next step uses (the renewal state is
        updated as by :meth:`compute_forces`, which this calls, so the trajectory does not
        change).

        Parameters
        ----------
        cell_bins : ndarray of int or None
            A bin in [0, n_bins) for every cell (original order), e.g. its slab of z: each
            pair's term is split equally between its two cells' bins.
        n_bins : int
            Number of bins.

        Returns
        -------
        dict
            ``contact`` and ``active``: (3, 3) totals, and with ``cell_bins`` also
            ``contact_profile`` and ``active_profile``, (n_bins, 3, 3).
        """
        self.compute_forces()
        if cell_bins is None:
            zbin = np.zeros(self.n_cells, dtype=np.int64)
            n_bins = 1
        else:
            bins = np.asarray(cell_bins, dtype=np.int64)
            if bins.shape != (self.n_cells,) or bins.min() < 0 or bins.max() >= n_bins:
                raise UserError(f"cell_bins: need one bin in [0, {n_bins}) per cell")
            zbin = bins[self._ids]
        w = K.pair_virial(
            self._cell_order_arrays(),
            self._nlist,
            self._renewal_arrays(),
            zbin,
            n_bins,
            self.step,
            self._prm,
        )
        out = {"contact": w[0].sum(axis=0), "active": w[1].sum(axis=0)}
        if cell_bins is not None:
            out["contact_profile"] = w[0]
            out["active_profile"] = w[1]
        return out

    def contact_energy(self) -> float:
        """Σ over contacts of ½δ² − Γδ (Hertz: ⅖δ^{5/2} − Γδ), energy K·R²."""
        self._pull_public()
        return float(
            K.contact_energy(self._pos, self._rad, self._offsets, self._neighbors, self._prm)
        )

    def _slots(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The slots of the full list that hold each pair once (the lower original index's
        row), as (slot, lower, higher original index), and the order that sorts them by
        (lower, higher)."""
        i = np.repeat(np.arange(self.n_cells), np.diff(self._offsets.astype(np.int64)))
        a = self._ids[i]
        b = self._ids[self._neighbors.astype(np.int64)]
        slot = np.nonzero(a < b)[0]
        lo, hi = a[slot], b[slot]
        return slot, lo, hi, np.lexsort((hi, lo))

    def contacts(self) -> tuple[np.ndarray, np.ndarray]:
        """Index pairs (i < j) of overlapping cells at the current positions, sorted."""
        _slot, lo, hi, order = self._slots()
        lo, hi = lo[order], hi[order]
        d = self.positions[hi] - self.positions[lo]
        if self.parameters.boundary == "periodic":
            box = self._prm.box
            d -= box * np.rint(d / box)
        inside = np.einsum("ij,ij->i", d, d) < (self.radii[lo] + self.radii[hi]) ** 2
        return lo[inside], hi[inside]

    def _cell_arrays_public(self) -> tuple[np.ndarray, np.ndarray]:
        """cell state (partner as an original index) and cell draws, in the original order."""
        cstate = np.empty_like(self._cstate)
        cfstate = np.empty_like(self._cfstate)
        cs = self._cstate.copy()
        live = cs[:, 0] >= 0
        cs[live, 0] = self._ids[cs[live, 0]]
        cstate[self._ids] = cs
        cfstate[self._ids] = self._cfstate
        return cstate, cfstate

    def _live_pairs(self) -> dict[str, np.ndarray]:
        slot, lo, hi, order = self._slots()
        if self._pstate.shape[0] != self._neighbors.shape[0]:  # no pair state outside per_pair
            empty = np.zeros(0, dtype=np.int64)
            return {
                "i": empty,
                "j": empty,
                "state": np.zeros((0, 3), dtype=np.int64),
                "draw": np.zeros((0, K.N_DRAW)),
            }
        order = order[self._pstate[slot[order], 0] >= 0]
        return {
            "i": lo[order],
            "j": hi[order],
            "state": self._pstate[slot[order]].copy(),
            "draw": self._pfstate[slot[order]].copy(),
        }

    def active_draws(self) -> dict[str, np.ndarray]:
        """The current active-force draws, for inspection and tests.

        ``per_pair``: arrays ``i``, ``j`` (i < j, pairs in contact), ``amplitude`` (σξ,
        positive when i pulls, negative when j pulls), ``birth``, ``epoch``,
        ``next_renewal``. ``per_cell``: ``partner`` (-1 for none), ``amplitude``,
        ``epoch``, ``next_renewal`` per cell. The ring point, by ``ring_point``:
        ``direction`` (N, 3), the isotropic unit vector projected onto the ring's plane
        (``persistent``); ``cos``, ``sin``, the angle in the lab-axes frame (held under
        ``lab_frame``; under ``per_step`` the one the next step, :attr:`step`, draws).
        """
        ring = self.parameters.ring_point
        if self.parameters.active_scope == "per_cell":
            cstate, cfstate = self._cell_arrays_public()
            out = {
                "partner": cstate[:, 0].copy(),
                "epoch": cstate[:, 1].copy(),
                "next_renewal": cstate[:, 2].copy(),
                "amplitude": cfstate[:, 0].copy(),
            }
            draw = cfstate
            lo = np.arange(self.n_cells, dtype=np.int64)
            hi = np.full(self.n_cells, -1, dtype=np.int64)
        else:
            live = self._live_pairs()
            out = {
                "i": live["i"],
                "j": live["j"],
                "birth": live["state"][:, 0].copy(),
                "epoch": live["state"][:, 1].copy(),
                "next_renewal": live["state"][:, 2].copy(),
                "amplitude": live["draw"][:, 0].copy(),
            }
            draw = live["draw"]
            lo, hi = live["i"], live["j"]
        if ring == "persistent":
            out["direction"] = draw[:, 1:4].copy()
        elif ring == "lab_frame":
            out["cos"] = draw[:, 1].copy()
            out["sin"] = draw[:, 2].copy()
        else:
            out["cos"], out["sin"] = K.per_step_angles(self.seed, lo, hi, self.step)
        return out

    # -- checkpoint state -------------------------------------------------------------
    def get_state(self) -> dict[str, Any]:
        """Everything needed to continue bit-identically (arrays and scalars, no pickle).

        Only contacts carry renewal state (pairs by original index, sorted); cells are in
        the original order, a partner is an original index.
        """
        live = self._live_pairs()
        cstate, cfstate = self._cell_arrays_public()
        return {
            "step": np.int64(self.step),
            "positions": self.positions.copy(),
            "radii": self.radii.copy(),
            "pair_i": live["i"],
            "pair_j": live["j"],
            "pair_state": live["state"],
            "pair_draw": live["draw"],
            "cell_state": cstate,
            "cell_draw": cfstate,
            "wall_top": np.float64(self._wall[K.WALL_TOP]),
            "wall_bottom": np.float64(self._wall[K.WALL_BOTTOM]),
        }

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a state saved by :meth:`get_state` (same parameters and seed)."""
        positions = np.asarray(state["positions"], dtype=np.float64)
        if positions.shape != self.positions.shape:
            raise UserError(f"checkpoint: {positions.shape[0]} cells, simulation {self.n_cells}")
        n = self.n_cells
        radii = np.asarray(state["radii"], dtype=np.float64).copy()
        self._check_contact_range(radii)
        self.positions = positions.copy()
        self.radii = radii
        self.step = int(state["step"])
        self._wall[K.WALL_TOP] = float(state["wall_top"])
        if "wall_bottom" in state:  # older checkpoints: the bottom wall never moved
            self._wall[K.WALL_BOTTOM] = float(state["wall_bottom"])
        # Start from the original order, then let the rebuild sort the cells.
        self._ids = np.arange(n, dtype=np.int64)
        self._keys = K.cell_keys(self.seed, self._ids)
        self._pos = np.ascontiguousarray(self.positions.T)
        self._rad = self.radii.copy()
        self._force = np.zeros((n, 3))
        self._cstate = np.asarray(state["cell_state"], dtype=np.int64).copy()
        self._cfstate = _draws(state["cell_draw"], "cell_draw")
        self._offsets = np.zeros(n + 1, dtype=np.uint64)
        self._neighbors = np.zeros(0, dtype=np.uint32)
        self._pstate = np.zeros((0, 3), dtype=np.int64)
        self._pfstate = np.zeros((0, K.N_DRAW))
        self._rebuild()
        if self._prm.scope == K.SCOPE_PER_PAIR:
            pi = np.asarray(state["pair_i"], dtype=np.int64)
            pj = np.asarray(state["pair_j"], dtype=np.int64)
            order = np.lexsort((pj, pi))
            saved_offsets = np.searchsorted(pi[order], np.arange(n + 1)).astype(np.uint64)
            self._pstate, self._pfstate = K.carry_pair_state(
                saved_offsets,
                pj[order].astype(np.uint32),
                np.asarray(state["pair_state"], dtype=np.int64)[order],
                _draws(state["pair_draw"], "pair_draw")[order],
                self._ids,
                self._offsets,
                self._neighbors,
            )


def _draws(value: Any, name: str) -> np.ndarray:
    """A saved draw array, refused when it was written by an engine with another layout."""
    draws = np.asarray(value, dtype=np.float64)
    if draws.ndim != 2 or draws.shape[1] != K.N_DRAW:
        raise UserError(
            f"checkpoint: {name} has {draws.shape[-1]} columns, this engine writes "
            f"{K.N_DRAW} (a checkpoint from activetissue before the ring-point readings "
            "cannot be resumed; start the run again)"
        )
    return draws.copy()


def __getattr__(name: str) -> Any:
    # The engine was called Simulation before the run loop took that name.
    if name == "Simulation":
        import warnings

        warnings.warn(
            "activetissue.model.integrator.Simulation is now Engine; the run loop is "
            "activetissue.simulation.Simulation",
            DeprecationWarning,
            stacklevel=2,
        )
        return Engine
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
