"""Per-step force kernels and the step loop of the active adhesive sphere model (numba).

One step of the overdamped equation of motion (explicit Euler, dt in τ)

    dr_i/dt = Σ_j F^int_ij + Σ_j F^act_ij,

runs as two compiled passes over blocks of cells (contiguous ranges of the engine's
spatially sorted order, split by their share of the work; one block is one parallel
task), so two thread-pool launches per step (none when the blocks run on the calling
thread):

1. ``force pass``, per block: every cell's row of the **full** neighbour list (every j
   within the list's reach, j > i and j < i alike) summed by the cell itself: the contact
   forces of the row in one branch-free loop that the compiler vectorises (the contact
   test is a 0/1 factor, not a branch), and under ``per_pair`` each contact's active
   force; under ``per_cell`` a cell due to renew picks its partner and draws in its own
   row (:func:`_renew`); then each cell's pull (:func:`cell_pull`), added to the cell and,
   negated, to its partner (a partner in another block receives it through the block's
   outbox).
2. ``move pass``: each cell adds the reactions sent to it by other blocks, the walls'
   forces, and moves; the largest displacement since the list was built is kept per
   block.

Forces are summed in 64-bit fixed point (resolution 2⁻⁴⁴ ≈ 5.7e-14 K·R). A contact force
is rounded to the nearest integer by the row of each of its two cells: the two rows
compute the same force with opposite signs exactly (d_ji = −d_ij in floating point), and
rounding to nearest is odd, so the integers are exact negatives; a pull is rounded once
and added with both signs. Integer sums are exact in any order, so a cell's total force
does not depend on the order of its row, on the list's layout or skin, on the blocks or
threads, or on the cells' order in memory, and the total force on the tissue is exactly
zero. A row is summed by one thread, so no accumulator is shared.

No kernel uses fast-math flags: with floating-point contraction allowed, LLVM decides per
compiled context whether a·b + c becomes one fused multiply-add, and the vectorised and
the scalar parts of a loop would then round differently. Without them every pair force is
the same IEEE result in every lane and on every path. Integer reductions are vectorised
without such flags, which is why the contact sums are integers.

The step's arrays travel as three tuples, built by the engine and unpacked once at the
top of each block (a tuple of arrays costs a numba call nothing over separate arguments):

- ``cells``, per cell in the engine's order: (pos (3, N), ref (3, N), radii, inv_r, ids,
  force (N, 3), disp2, status, wall_fz, pull, keys, facc);
- ``nlist``, the full list and its blocks: (offsets, neighbors, blocks, outbox, outcount,
  bstats);
- ``renewal``, the active forces' state: (pstate, pfstate, cstate, cfstate), per list
  slot and per cell.

The model's parameters travel as one :class:`Params` named tuple (σ is
``params.amplitude``: σ times the ξ normalisation), the walls' heights in a small array
the step updates; the contact law and the ring-point reading also travel as the step's
last two arguments, constants of each compiled copy (:func:`compiled_choices`). Every
pair force is computed in an orientation that depends only on the cells' original
indices, and every random number is keyed on original indices, so reordering cells in
memory changes no bit of the result.

Indices read from the list are unsigned (``uint32`` neighbours, ``uint64`` offsets): numba
adds a test for negative indices to every signed array index, which in a row loop costs
more than the arithmetic and keeps the loop from being vectorised.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, NamedTuple

import numba as nb
import numpy as np
from llvmlite import ir
from numba.core import types
from numba.extending import intrinsic

from activetissue.model.neighbors import trailing_zeros
from activetissue.model.random import (
    STREAM_ANGLE,
    STREAM_AZIMUTH,
    STREAM_CHOICE,
    STREAM_PHASE,
    STREAM_PULLER,
    chi3,
    geometric_steps,
    hash_key,
    mix64,
    sincos_turn,
    uniform,
)
from activetissue.model.walls import wall_force_on_cell

# Active scopes (Params.scope)
SCOPE_PASSIVE = 0  # σ = 0: no active force, no renewal state
SCOPE_PER_PAIR = 1
SCOPE_PER_CELL = 2

# Contact laws (Params.contact_law), by name as ModelParameters.contact_law gives them.
LAW_HARMONIC = 0
LAW_HERTZ = 1
CONTACT_LAWS = {"harmonic": LAW_HARMONIC, "hertz": LAW_HERTZ}
CONTACT_EXPONENTS = {LAW_HARMONIC: 1.0, LAW_HERTZ: 1.5}
"""The power of the overlap in each law's repulsion (for the engine's range check)."""

# Ring-point readings (Params.ring)
RING_PER_STEP = 0  # a new uniform angle at every step
RING_PERSISTENT = 1  # an isotropic unit vector held for the window, projected each step
RING_LAB_FRAME = 2  # an angle held in a lab-axes frame: biased, kept as a diagnostic
N_DRAW = 4  # floats of a draw: σξ and the ring point's three numbers


class Params(NamedTuple):
    """The model's parameters as the kernels read them (one immutable record per call).

    Built by the engine from :class:`~activetissue.model.parameters.ModelParameters`
    (``Engine._kernel_params``); units: lengths R, forces K·R, times τ.
    """

    seed: int
    window: int  # steps per persistence window (deterministic rule), round(p_t/dt)
    scope: int  # SCOPE_PASSIVE, SCOPE_PER_PAIR or SCOPE_PER_CELL
    poisson: int  # 1: renewal with probability dt/p_t per step
    periodic: int  # 1: periodic cube of side box
    walls: int  # 1: tensiometer plates
    wall_law: int  # a code of walls.LAW_CODES
    contact_law: int  # a code of CONTACT_LAWS
    ring: int  # RING_PER_STEP, RING_PERSISTENT or RING_LAB_FRAME
    adhesion: float  # Γ
    amplitude: float  # σ times the ξ normalisation factor: a pull is amplitude·χ₃
    p_renew: float  # dt / p_t
    dt: float
    box: float  # periodic box side (0 when free)
    inv_box: float
    max_overlap: float  # inf when unbounded
    max_disp: float  # largest displacement of a step
    skin: float
    wall_radius: float
    wall_spacing: float
    wall_stiffness: float
    wall_target: float  # the top wall stops here
    wall_speed: float  # R/τ, downwards


# The walls' heights, updated by the step: wall[WALL_BOTTOM], wall[WALL_TOP].
WALL_BOTTOM = 0
WALL_TOP = 1

# Fixed point of the force sums.
FIXED_SCALE = float(2**44)
FIXED_INV = 1.0 / FIXED_SCALE
FIXED_LIMIT = 1.0e4  # |pull| beyond this (K·R) is a blow-up, far from int64 overflow
CONTACT_RANGE = 2.0**51 * FIXED_INV
"""The largest contact force (K·R) the rows round exactly (2⁵¹ units): the engine refuses
parameters and radii that could exceed it (|Γ − δ^p| <= Γ + (R_i + R_j)^p)."""
# Rounding to nearest by adding 1.5·2⁵²: the sum's low bits are the integer (for |x| < 2⁵¹).
_MAGIC = 1.5 * 2.0**52
_MAGIC_BITS = np.int64(0x4338000000000000)
# Fixed point of the wall-force totals (order-independent sums over cells).
WALL_SCALE = float(2**32)
WALL_INV = 1.0 / WALL_SCALE
WALL_LIMIT = 1.0e6

# Status codes
OK = 0
NON_FINITE = 1
DISPLACEMENT = 2
OVERLAP = 3
STATUS_TEXT = {
    NON_FINITE: "non-finite force or position",
    DISPLACEMENT: "a cell moved more than max_step_displacement in one step",
    OVERLAP: "an overlap exceeded max_overlap (centres nearly coincide)",
}

# Per-block figures of a move pass (bstats columns)
B_MAX_DISP2 = 0  # largest squared displacement since the list was built
B_BAD = 1  # first cell with a bad status, or -1
B_WALL_BOTTOM = 2  # Σ z force of the cells on the bottom wall
B_WALL_TOP = 3
N_BSTATS = 4

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_NONE = np.uint64(0xFFFFFFFFFFFFFFFF)
_CHOICE = np.uint64((STREAM_CHOICE * 0x9E3779B97F4A7C15) % 2**64)
_STEP = np.uint64(0xD1B54A32D192ED03)  # keeps per-step keys apart from epoch keys
_TINY = 1e-300  # the squared distance of coincident centres, so that 1/d stays finite


@intrinsic
def _float_bits(typingctx, x):
    """The bits of a float64 as an int64 (a bitcast, vectorised with the loop around it)."""
    sig = types.int64(types.float64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return sig, codegen


@intrinsic
def fma(typingctx, a, b, c):
    """a·b + c rounded once (IEEE fused multiply-add; one instruction where the CPU has it).

    An explicit operation, the same result on every path, unlike a contraction the
    compiler may or may not make."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        d = ir.DoubleType()
        fn = builder.module.declare_intrinsic("llvm.fma", [d], ir.FunctionType(d, [d, d, d]))
        return builder.call(fn, args)

    return sig, codegen


# -- the contact law -------------------------------------------------------------------


@nb.njit(cache=True, error_model="numpy", inline="always")
def contact_force(delta, adhesion, law):
    """DMT contact force along n on i (K·R): Γ − δ (harmonic) or Γ − δ^{3/2} (Hertz).

    ``delta`` is the overlap (R), ``adhesion`` Γ (K·R), ``law`` a code of
    :data:`CONTACT_LAWS`. The force on i is this times n_ij: repulsive for δ beyond Γ
    (Γ^{2/3} under Hertz), attractive below. The one law of every kernel that evaluates a
    contact; a new law is a new code here and in :func:`contact_energy_term`.
    """
    if law == LAW_HERTZ:
        dp = max(delta, 0.0)  # d may round to R_i + R_j at the edge of a contact
        return adhesion - dp * math.sqrt(dp)
    return adhesion - delta


@nb.njit(cache=True, error_model="numpy", inline="always")
def contact_energy_term(delta, adhesion, law):
    """Energy of one contact (K·R²), whose derivative in δ is minus :func:`contact_force`:
    ½δ² − Γδ (harmonic) or ⅖δ^{5/2} − Γδ (Hertz)."""
    if law == LAW_HERTZ:
        return 0.4 * delta * delta * math.sqrt(delta) - adhesion * delta
    return 0.5 * delta * delta - adhesion * delta


@nb.njit(cache=True, error_model="numpy", inline="always")
def min_image(d, periodic, box, inv_box):
    """The nearest periodic image of a difference of coordinates (odd in d, exactly)."""
    if periodic:
        return fma(-box, np.rint(d * inv_box), d)
    return d


@nb.njit(cache=True, error_model="numpy", inline="always")
def _contact_row(xi, yi, zi, ri, pos, radii, neighbors, k0, k1, adhesion, max_overlap, law,
                 periodic, box, inv_box):  # fmt: skip
    """The contact forces on cell i of list slots k0 .. k1, summed in fixed point.

    Branch-free, so that it vectorises: a slot out of contact is masked out of the integer
    sums, and the loop pays the square root and the division of every slot, which costs
    less than branching on half of them. ``law`` and ``periodic`` are constants in
    each copy (:func:`_contact_sums`, :func:`compiled_choices`), so each copy is one
    straight loop. Returns the three sums, the number of slots whose overlap exceeds
    ``max_overlap`` or whose centres coincide, and the row's contacts as a bit mask (bit
    k − k0 for slot k; meaningful for rows of at most 64 slots), which a renewal reads
    instead of testing the row again (where nothing reads it, the compiler drops it).
    """
    sx = np.int64(0)
    sy = np.int64(0)
    sz = np.int64(0)
    bad = np.int64(0)
    touching = np.int64(0)
    bits = np.uint64(0)
    for k in range(k0, k1):
        j = neighbors[k]
        dx = min_image(pos[0, j] - xi, periodic, box, inv_box)
        dy = min_image(pos[1, j] - yi, periodic, box, inv_box)
        dz = min_image(pos[2, j] - zi, periodic, box, inv_box)
        rs = ri + radii[j]
        d2 = fma(dz, dz, fma(dy, dy, dx * dx))
        touch = np.int64(d2 < rs * rs)  # 0 or 1 (0 for a NaN position too)
        mask = -touch  # all ones or none
        d = math.sqrt(max(_TINY, d2))  # coincident centres: a zero force, counted as bad
        delta = rs - d
        # |F|/d in fixed point: the force along d = (r_j − r_i) is fcs·d (exactly odd in d)
        fcs = contact_force(delta, adhesion, law) * (FIXED_SCALE / d)
        # rounded to nearest: the low bits of fcs·d + 1.5·2⁵², whose constant part is taken
        # off once per row; the mask keeps a slot out of contact out of the sum
        sx += _float_bits(fma(dx, fcs, _MAGIC)) & mask
        sy += _float_bits(fma(dy, fcs, _MAGIC)) & mask
        sz += _float_bits(fma(dz, fcs, _MAGIC)) & mask
        touching += touch
        bad += (touch & np.int64(delta > max_overlap)) | np.int64(d2 == 0.0)
        bits |= np.uint64(touch) << ((k - k0) & np.uint64(63))
    m = touching * _MAGIC_BITS
    return sx - m, sy - m, sz - m, bad, bits


@nb.njit(cache=True, error_model="numpy", inline="always")
def _contact_sums(i, pos, radii, offsets, neighbors, prm, law):
    """:func:`_contact_row` of cell i's whole row, in its copy for the run's box (``law``
    is the compiled copy's constant, :func:`compiled_choices`)."""
    xi = pos[0, i]
    yi = pos[1, i]
    zi = pos[2, i]
    ri = radii[i]
    k0 = offsets[i]
    k1 = offsets[i + 1]
    g = prm.adhesion
    mo = prm.max_overlap
    if prm.periodic == 1:
        return _contact_row(xi, yi, zi, ri, pos, radii, neighbors, k0, k1, g, mo, law, True,
                            prm.box, prm.inv_box)  # fmt: skip
    return _contact_row(xi, yi, zi, ri, pos, radii, neighbors, k0, k1, g, mo, law, False,
                        prm.box, prm.inv_box)  # fmt: skip


@nb.njit(cache=True, error_model="numpy", inline="always")
def _difference(pos, i, j, prm):
    """r_j − r_i (nearest image) and its squared length, as the rows compute them: every
    kernel that asks whether two cells touch must get the rows' answer."""
    periodic = prm.periodic == 1
    dx = min_image(pos[0, j] - pos[0, i], periodic, prm.box, prm.inv_box)
    dy = min_image(pos[1, j] - pos[1, i], periodic, prm.box, prm.inv_box)
    dz = min_image(pos[2, j] - pos[2, i], periodic, prm.box, prm.inv_box)
    return dx, dy, dz, fma(dz, dz, fma(dy, dy, dx * dx))


# -- the active forces' geometry ---------------------------------------------------------


@nb.njit(cache=True, error_model="numpy", inline="always")
def window_steps(key, step, prm):
    """Length in steps of the persistence window that starts at ``step``.

    Deterministic rule: ``window`` steps, except for draws made at step 0 whose first
    window is shortened by a random phase so contacts present at the start do not all
    renew together. Poisson rule: geometric with success probability dt/p_t.
    """
    if prm.poisson == 1:
        return geometric_steps(key, prm.p_renew)
    w = prm.window
    if step == 0:
        return w - int(uniform(key, STREAM_PHASE) * w)
    return w


@nb.njit(cache=True, error_model="numpy", inline="always")
def lab_frame(nx, ny, nz):
    """Orthonormal (e1, e2) perpendicular to n built from the lab axes (Duff et al. 2017).

    Continuous except where n_z changes sign. Used only where the angle in it is uniform
    and drawn anew (``per_step``), so that the frame cannot bias the tissue, and by the
    diagnostic ``lab_frame`` reading, which holds an angle in it and is biased.
    """
    sgn = 1.0 if nz >= 0.0 else -1.0
    aa = -1.0 / (sgn + nz)
    bb = nx * ny * aa
    return (
        1.0 + sgn * nx * nx * aa,
        sgn * bb,
        -sgn * nx,
        bb,
        sgn + ny * ny * aa,
        -ny,
    )


@nb.njit(cache=True, error_model="numpy", inline="always")
def ring_unit(nx, ny, nz, mode, f1, f2, f3, u):
    """Unit vector e perpendicular to n that points from the ring's centre to the ring point.

    ``mode`` is the ring-point reading: ``RING_PER_STEP`` takes the angle 2πu, u the
    step's uniform draw (:func:`step_key_of`); ``RING_PERSISTENT`` projects the stored isotropic
    unit vector (f1, f2, f3) onto the ring's plane (no lab axes enter); ``RING_LAB_FRAME``
    holds the stored angle (cos, sin) = (f1, f2) in :func:`lab_frame`.
    """
    if mode == RING_PERSISTENT:
        un = f1 * nx + f2 * ny + f3 * nz
        ex = f1 - un * nx
        ey = f2 - un * ny
        ez = f3 - un * nz
        e2 = ex * ex + ey * ey + ez * ez
        if e2 > 1e-24:
            inv = 1.0 / math.sqrt(e2)
            return ex * inv, ey * inv, ez * inv
        # u parallel to n (probability zero): any direction of the plane will do
        c = 1.0
        s = 0.0
    elif mode == RING_PER_STEP:
        c, s = sincos_turn(u)
    else:
        c = f1
        s = f2
    e1x, e1y, e1z, e2x, e2y, e2z = lab_frame(nx, ny, nz)
    return c * e1x + s * e2x, c * e1y + s * e2y, c * e1z + s * e2z


@nb.njit(cache=True, error_model="numpy", inline="always")
def ring_direction(nx, ny, nz, d, inv_d, r_lo, r_hi, inv_r_lo, inv_r_hi, ex, ey, ez, from_lo):
    """Unit vector from a centre to a point of the pair's contact ring.

    The ring centre lies at a = (d² + R_lo² − R_hi²)/(2d) from r_lo along n (lo to hi), its
    radius is ρ = sqrt(R_lo² − a²); the point is the ring's centre plus ρ e, with e a unit
    vector perpendicular to n (:func:`ring_unit`). From lo the vector is
    (a n + ρ e)/R_lo, from hi ((a − d) n + ρ e)/R_hi.
    """
    a = (d * d + r_lo * r_lo - r_hi * r_hi) * (0.5 * inv_d)
    rho2 = r_lo * r_lo - a * a
    rho = math.sqrt(max(rho2, 0.0))
    qx = rho * ex
    qy = rho * ey
    qz = rho * ez
    if from_lo:
        along = a
        inv_norm = inv_r_lo if rho2 > 0.0 else 1.0 / max(abs(a), 1e-300)
    else:
        along = a - d
        inv_norm = inv_r_hi if rho2 > 0.0 else 1.0 / max(abs(a - d), 1e-300)
    return (along * nx + qx) * inv_norm, (along * ny + qy) * inv_norm, (along * nz + qz) * inv_norm


@nb.njit(cache=True, error_model="numpy", inline="always")
def step_key_of(seed_h, lo_id, hi_id, step):
    """Key of the ``per_step`` ring angle of a pull at one step: a hash of (seed, puller's
    contact, step). ``lo_id``/``hi_id`` are original indices (a cell and -1 under
    ``per_cell``, the pair under ``per_pair``)."""
    h = mix64(seed_h ^ (np.uint64(lo_id) + _GOLDEN))
    h = mix64(h ^ (np.uint64(hi_id) + _GOLDEN))
    return mix64(h ^ (np.uint64(step) + _STEP))


@nb.njit(cache=True, error_model="numpy")
def per_step_angles(seed, lo_ids, hi_ids, step):
    """(cos, sin) of the ``per_step`` ring angles at ``step`` of the pulls keyed on
    (lo_ids[k], hi_ids[k]) (for inspection and tests; the kernels draw them inline)."""
    seed_h = mix64(np.uint64(seed) + _GOLDEN)
    n = lo_ids.shape[0]
    c = np.empty(n)
    s = np.empty(n)
    for k in range(n):
        sk = step_key_of(seed_h, lo_ids[k], hi_ids[k], step)
        c[k], s[k] = sincos_turn(uniform(sk, STREAM_ANGLE))
    return c, s


@nb.njit(cache=True, error_model="numpy", inline="always")
def _draw(key, amplitude, signed, mode):
    """Amplitude σξ (signed: its sign says which cell of the pair pulls) and the ring
    point's draw: an isotropic unit vector (``persistent``), an angle's (cos, sin, 0)
    (``lab_frame``) or nothing (``per_step``, drawn at every step)."""
    amp = amplitude * chi3(key)
    if signed and uniform(key, STREAM_PULLER) >= 0.5:
        amp = -amp
    if mode == RING_PERSISTENT:
        # uniform on the sphere: z uniform in (−1, 1), azimuth uniform
        z = 2.0 * uniform(key, STREAM_ANGLE) - 1.0
        c, s = sincos_turn(uniform(key, STREAM_AZIMUTH))
        r = math.sqrt(max(0.0, 1.0 - z * z))
        return amp, r * c, r * s, z
    if mode == RING_LAB_FRAME:
        c, s = sincos_turn(uniform(key, STREAM_ANGLE))
        return amp, c, s, 0.0
    return amp, 0.0, 0.0, 0.0


@nb.njit(cache=True, error_model="numpy", inline="always")
def pair_pull(nx, ny, nz, d, inv_d, ri, rj, inv_ri, inv_rj, i_lo, lo_id, hi_id, amp, f1, f2, f3,
              ring, seed_h, step):  # fmt: skip
    """``per_pair`` active force on the lower original index of a pair, n from i to j.

    amp > 0: lo pulls, +σξ â_lo on lo; amp < 0: hi pulls, −σξ â_hi on hi, so amp·â_hi on
    lo. The ring's frame follows n from lo to hi whichever of i, j is lo, so both cells'
    rows compute the same force. Used by the step and by :func:`pair_virial`.
    """
    sg = 1.0 if i_lo else -1.0
    mx = sg * nx
    my = sg * ny
    mz = sg * nz
    u = (
        uniform(step_key_of(seed_h, lo_id, hi_id, step), STREAM_ANGLE)
        if ring == RING_PER_STEP
        else 0.0
    )
    ex, ey, ez = ring_unit(mx, my, mz, ring, f1, f2, f3, u)
    ax, ay, az = ring_direction(
        mx,
        my,
        mz,
        d,
        inv_d,
        ri if i_lo else rj,
        rj if i_lo else ri,
        inv_ri if i_lo else inv_rj,
        inv_rj if i_lo else inv_ri,
        ex,
        ey,
        ez,
        amp > 0.0,
    )
    return amp * ax, amp * ay, amp * az


@nb.njit(cache=True, error_model="numpy", inline="always")
def cell_pull(dx, dy, dz, d2, r_i, r_p, inv_r_i, inv_r_p, i_lo, amp, f1, f2, f3, u, ring):
    """The pull of a cell i on its partner p (``per_cell``), force on i (K·R).

    i pulls itself towards a point of the pair's contact ring with the force σξ â_i (â_i
    the unit vector from i's centre to the ring point), and p feels the reaction.
    (dx, dy, dz) = r_p − r_i (nearest image), d2 its squared length (> 0); ``amp`` = σξ and
    (f1, f2, f3) the ring point's draw held since i's renewal, ``u`` the step's uniform
    (``per_step``); ``i_lo``: i has the lower original index. The ring's frame follows n
    from the lower to the higher original index, whichever cell pulls. Branch-free.
    """
    d = math.sqrt(max(d2, _TINY))
    inv_d = 1.0 / d
    sg = 1.0 if i_lo else -1.0
    nx = sg * (dx * inv_d)
    ny = sg * (dy * inv_d)
    nz = sg * (dz * inv_d)
    ex, ey, ez = ring_unit(nx, ny, nz, ring, f1, f2, f3, u)
    ax, ay, az = ring_direction(
        nx,
        ny,
        nz,
        d,
        inv_d,
        r_i if i_lo else r_p,
        r_p if i_lo else r_i,
        inv_r_i if i_lo else inv_r_p,
        inv_r_p if i_lo else inv_r_i,
        ex,
        ey,
        ez,
        i_lo,
    )
    return amp * ax, amp * ay, amp * az


@nb.njit(cache=True, error_model="numpy", inline="always")
def _fixed(x):
    """A pull in fixed point (truncated; a pull is rounded once, so either rounding is odd)."""
    return np.int64(x * FIXED_SCALE)


@nb.njit(cache=True, error_model="numpy", inline="always")
def cell_key(seed_h, cell, epoch):
    """Key of a cell's draws in one renewal epoch: a hash of (seed, cell, epoch).

    ``seed_h`` is the mixed seed, mix64(seed + golden), computed once per pass.
    """
    h = mix64(seed_h ^ (np.uint64(cell) + _GOLDEN))
    return mix64(h ^ (np.uint64(epoch) + _GOLDEN))


@nb.njit(cache=True, error_model="numpy")
def cell_keys(seed, ids):
    """The key words of every cell that do not change during a run (uint64, (N, 2)).

    keys[k] = (mix64(seed_h ^ (id + golden)), the first two words of the ``per_step``
    key of the cell's pull): :func:`cell_key` and :func:`step_key_of` continue from them,
    so a renewal saves one mix and a ``per_step`` angle two, with the same keys.
    """
    seed_h = mix64(np.uint64(seed) + _GOLDEN)
    n = ids.shape[0]
    keys = np.empty((n, 2), dtype=np.uint64)
    for k in range(n):
        h = mix64(seed_h ^ (np.uint64(ids[k]) + _GOLDEN))
        keys[k, 0] = h
        keys[k, 1] = mix64(h ^ (np.uint64(np.int64(-1)) + _GOLDEN))
    return keys


@nb.njit(cache=True, error_model="numpy", inline="always")
def _choice_hash(base, j_id):
    """Hash of a candidate partner under a cell's renewal (min over contacts wins).

    63 bits, so that 2**64 − 1 can mark a non-contact in a branch-free scan."""
    return mix64(base ^ (np.uint64(j_id) * _GOLDEN)) >> np.uint64(1)


# -- the force pass ------------------------------------------------------------------------


@nb.njit(cache=True, error_model="numpy", inline="always")
def _renew(i, cells, nlist, renewal, near, contacts, step, prm, ring):
    """Renew cell i's pull (``per_cell``): the next epoch's key, window, partner and draw.

    The partner is the contact j of i's row with the smallest hash of (seed, i, epoch, j),
    original indices: the choice depends on the set of contacts, not on the row's order.
    Only the contacts are hashed, collected into ``near``: from ``contacts``, the contact
    row's bit mask, in a row of at most 64 slots; in a longer one, by testing the row
    again (branch-free).
    """
    pos, radii, ids, keys = cells[0], cells[2], cells[4], cells[10]
    offsets, neighbors = nlist[0], nlist[1]
    cstate, cfstate = renewal[2], renewal[3]
    e = cstate[i, 1] + 1
    key = mix64(keys[i, 0] ^ (np.uint64(e) + _GOLDEN))  # cell_key(seed_h, ids[i], e)
    cstate[i, 1] = e
    cstate[i, 2] = step + window_steps(key, step, prm)
    base = mix64(key ^ _CHOICE)
    p = np.int64(-1)
    best_h = _NONE
    k0 = offsets[i]
    k1 = offsets[i + 1]
    c = 0
    if k1 - k0 <= np.uint64(64):
        while contacts:
            near[c] = np.int64(neighbors[k0 + trailing_zeros(contacts)])
            c += 1
            contacts &= contacts - np.uint64(1)
    else:
        for k in range(k0, k1):
            j = np.int64(neighbors[k])
            _dx, _dy, _dz, d2 = _difference(pos, i, j, prm)
            rs = radii[i] + radii[j]
            near[c] = j
            c += np.int64(d2 < rs * rs)
    for m in range(c):
        j = near[m]
        h = _choice_hash(base, ids[j])
        better = h < best_h
        p = j if better else p
        best_h = h if better else best_h
    amp, f1, f2, f3 = _draw(key, prm.amplitude, False, ring)
    cfstate[i, 0] = amp
    cfstate[i, 1] = f1
    cfstate[i, 2] = f2
    cfstate[i, 3] = f3
    cstate[i, 0] = p


@nb.njit(cache=True, error_model="numpy")
def _rows_block(b, cells, nlist, renewal, step, prm, law, ring):
    """The rows of block b (passive and ``per_cell``): each cell's contact forces into
    ``facc[i]`` (fixed point), its instability flag, and its renewal when due."""
    nb.literally(law)
    nb.literally(ring)
    pos, radii, status, facc = cells[0], cells[2], cells[7], cells[11]
    offsets, neighbors, blocks = nlist[0], nlist[1], nlist[2]
    cstate = renewal[2]
    renews = prm.scope == SCOPE_PER_CELL
    first = blocks[b]
    last = blocks[b + 1]
    longest = 0
    for i in range(first, last):
        longest = max(longest, np.int64(offsets[i + 1] - offsets[i]))
    near = np.empty(longest + 1, dtype=np.int64)
    for i in range(first, last):
        sx, sy, sz, bad, contacts = _contact_sums(i, pos, radii, offsets, neighbors, prm, law)
        facc[i, 0] = sx
        facc[i, 1] = sy
        facc[i, 2] = sz
        if bad > 0:
            status[i] = OVERLAP
        if renews and step >= cstate[i, 2]:
            _renew(i, cells, nlist, renewal, near, contacts, step, prm, ring)


PULL_CHUNK = 256  # cells whose pulls are computed together (their buffers stay in L1)
# The pull pass's buffers (rows of a (N_GATHER, PULL_CHUNK) array)
_G_DX, _G_DY, _G_DZ, _G_D2, _G_RI, _G_RP, _G_IRI, _G_IRP = 0, 1, 2, 3, 4, 5, 6, 7
_G_LO, _G_AMP, _G_F1, _G_F2, _G_F3, _G_U, _G_FX, _G_FY, _G_FZ = 8, 9, 10, 11, 12, 13, 14, 15, 16
N_GATHER = 17


@nb.njit(cache=True, error_model="numpy")
def _cell_block(b, cells, nlist, renewal, step, prm, ring):
    """The ``per_cell`` pulls of block b's cells: who pulls on whom.

    Every cell i with a partner p pulls itself towards their contact ring
    (:func:`cell_pull`); the pull is added to i and its negative to p, so the pair's
    total is zero. A broken contact ends the pull until i's next renewal. A partner in
    another block gets the reaction through this block's outbox, which its own block
    reads in the move pass. cstate[i] = (partner or -1, epoch, next renewal step);
    pull[i] = the pull of i in fixed point (0 without a partner).

    The cells go in chunks, each in three loops, so that the pull's arithmetic runs as
    one branch-free loop over contiguous buffers (which the compiler vectorises): the
    partners' data are gathered, the pulls computed, and the pulls and reactions added.
    ``ring`` (the ring-point reading) is the compiled copy's constant.
    """
    nb.literally(ring)
    pos, radii, inv_r, ids, status, pull, keys, facc = (
        cells[0],
        cells[2],
        cells[3],
        cells[4],
        cells[7],
        cells[9],
        cells[10],
        cells[11],
    )
    blocks, outbox, outcount = nlist[2], nlist[3], nlist[4]
    cstate, cfstate = renewal[2], renewal[3]
    step_word = np.uint64(step) + _STEP
    first = blocks[b]
    last = blocks[b + 1]
    g = np.empty((N_GATHER, PULL_CHUNK))
    sent = 0
    for c0 in range(first, last, PULL_CHUNK):
        m = min(PULL_CHUNK, last - c0)
        # who pulls on whom: i on its partner p (a cell without one on itself, for nothing)
        for q in range(m):
            i = c0 + q
            p = cstate[i, 0]
            p = p if p >= 0 else i
            dx, dy, dz, d2 = _difference(pos, i, p, prm)
            g[_G_DX, q] = dx
            g[_G_DY, q] = dy
            g[_G_DZ, q] = dz
            g[_G_D2, q] = d2
            g[_G_RI, q] = radii[i]
            g[_G_RP, q] = radii[p]
            g[_G_IRI, q] = inv_r[i]
            g[_G_IRP, q] = inv_r[p]
            g[_G_LO, q] = 1.0 if ids[i] < ids[p] else 0.0
            g[_G_AMP, q] = cfstate[i, 0]
            g[_G_F1, q] = cfstate[i, 1]
            g[_G_F2, q] = cfstate[i, 2]
            g[_G_F3, q] = cfstate[i, 3]
            if ring == RING_PER_STEP:
                # uniform(step_key_of(seed_h, ids[i], -1, step)), from the cell's fixed words
                g[_G_U, q] = uniform(mix64(keys[i, 1] ^ step_word), STREAM_ANGLE)
        # the pulls
        _pulls(g, m, ring)
        # the pull on i and its reaction on p; a contact that has broken ends the pull
        for q in range(m):
            i = c0 + q
            p = np.int64(cstate[i, 0])
            qx = np.int64(0)
            qy = np.int64(0)
            qz = np.int64(0)
            if p >= 0:
                fx = g[_G_FX, q]
                fy = g[_G_FY, q]
                fz = g[_G_FZ, q]
                rs = g[_G_RI, q] + g[_G_RP, q]
                if not g[_G_D2, q] < rs * rs:
                    p = -1
                    cstate[i, 0] = -1
                elif abs(fx) < FIXED_LIMIT and abs(fy) < FIXED_LIMIT and abs(fz) < FIXED_LIMIT:
                    qx = _fixed(fx)
                    qy = _fixed(fy)
                    qz = _fixed(fz)
                elif status[i] == OK:  # an overlap found by the rows is named first
                    status[i] = NON_FINITE
            pull[i, 0] = qx
            pull[i, 1] = qy
            pull[i, 2] = qz
            if p < 0:
                continue
            facc[i, 0] += qx
            facc[i, 1] += qy
            facc[i, 2] += qz
            if first <= p < last:
                facc[p, 0] -= qx
                facc[p, 1] -= qy
                facc[p, 2] -= qz
            else:
                outbox[b, sent, 0] = p
                outbox[b, sent, 1] = qx
                outbox[b, sent, 2] = qy
                outbox[b, sent, 3] = qz
                sent += 1
    outcount[b] = sent


@nb.njit(cache=True, error_model="numpy", inline="always")
def _pulls(g, m, ring):
    """:func:`cell_pull` of the m gathered cells of ``g`` into its force rows; ``ring`` is a
    constant in each copy. Coincident centres pull with zero force (the rows flag them)."""
    for q in range(m):
        fx, fy, fz = cell_pull(
            g[_G_DX, q], g[_G_DY, q], g[_G_DZ, q], g[_G_D2, q], g[_G_RI, q], g[_G_RP, q],
            g[_G_IRI, q], g[_G_IRP, q], g[_G_LO, q] > 0.0, g[_G_AMP, q], g[_G_F1, q],
            g[_G_F2, q], g[_G_F3, q], g[_G_U, q], ring,
        )  # fmt: skip
        live = g[_G_D2, q] > 0.0
        g[_G_FX, q] = fx if live else 0.0
        g[_G_FY, q] = fy if live else 0.0
        g[_G_FZ, q] = fz if live else 0.0


@nb.njit(cache=True, error_model="numpy")
def _pair_block(b, cells, nlist, renewal, step, prm, law, ring):
    """The rows of block b under ``per_pair``: contact forces and every contact's pull.

    Each pair's state is kept in both its cells' rows, and both rows renew it the same
    way at the same step (its draws are keyed on the pair's original indices, birth and
    epoch), so each row computes the pair's pull by itself: the two rows add it with
    opposite signs. pstate[k] = (birth step or -1, epoch, next renewal step),
    pfstate[k] = (±σξ, ring-point draw ×3), the sign saying whether the lower or the
    higher original index pulls.
    """
    nb.literally(law)
    nb.literally(ring)
    pos, radii, inv_r, ids, status, facc = (
        cells[0],
        cells[2],
        cells[3],
        cells[4],
        cells[7],
        cells[11],
    )
    offsets, neighbors, blocks = nlist[0], nlist[1], nlist[2]
    pstate, pfstate = renewal[0], renewal[1]
    seed = prm.seed
    seed_h = mix64(np.uint64(seed) + _GOLDEN)
    for i in range(blocks[b], blocks[b + 1]):
        sx, sy, sz, bad, _ = _contact_sums(i, pos, radii, offsets, neighbors, prm, law)
        if bad > 0:
            status[i] = OVERLAP
        ri = radii[i]
        for k in range(offsets[i], offsets[i + 1]):
            j = np.int64(neighbors[k])
            dx, dy, dz, d2 = _difference(pos, i, j, prm)
            rj = radii[j]
            rs = ri + rj
            if d2 >= rs * rs:
                pstate[k, 0] = -1
                continue
            d = math.sqrt(max(d2, _TINY))
            inv_d = 1.0 / d
            i_lo = ids[i] < ids[j]
            lo_id = ids[i] if i_lo else ids[j]
            hi_id = ids[j] if i_lo else ids[i]
            if pstate[k, 0] < 0:
                pstate[k, 0] = step
                pstate[k, 1] = 0
                renew = True
            else:
                renew = step >= pstate[k, 2]
                if renew:
                    pstate[k, 1] += 1
            if renew:
                key = hash_key(seed, lo_id, hi_id, pstate[k, 0], pstate[k, 1])
                pstate[k, 2] = step + window_steps(key, step, prm)
                amp, f1, f2, f3 = _draw(key, prm.amplitude, True, ring)
                pfstate[k, 0] = amp
                pfstate[k, 1] = f1
                pfstate[k, 2] = f2
                pfstate[k, 3] = f3
            amp = pfstate[k, 0]
            if amp == 0.0 or d2 == 0.0:
                continue
            qx, qy, qz = pair_pull(
                dx * inv_d, dy * inv_d, dz * inv_d, d, inv_d, ri, rj, inv_r[i], inv_r[j],
                i_lo, lo_id, hi_id, amp, pfstate[k, 1], pfstate[k, 2], pfstate[k, 3],
                ring, seed_h, step,
            )  # fmt: skip
            if abs(qx) < FIXED_LIMIT and abs(qy) < FIXED_LIMIT and abs(qz) < FIXED_LIMIT:
                # the pull on lo; the same integer, negated, in the other cell's row
                if i_lo:
                    sx += _fixed(qx)
                    sy += _fixed(qy)
                    sz += _fixed(qz)
                else:
                    sx -= _fixed(qx)
                    sy -= _fixed(qy)
                    sz -= _fixed(qz)
            elif status[i] == OK:
                status[i] = NON_FINITE
        facc[i, 0] = sx
        facc[i, 1] = sy
        facc[i, 2] = sz


@nb.njit(cache=True, error_model="numpy")
def _force_block(b, cells, nlist, renewal, step, prm, law, ring):
    """All forces on block b's cells but the reactions other blocks send: the rows, and
    (``per_cell``) the pulls. A block reads positions and its own cells' state, and
    writes only its own cells and its outbox. ``b`` is an int64 in every caller, so that
    numba compiles each block kernel once. ``per_pair`` runs take :func:`_pair_block`
    instead (their own entry points): a call to it here would compile the ``per_pair``
    rows into every ``per_cell`` run."""
    nb.literally(law)
    nb.literally(ring)
    _rows_block(b, cells, nlist, renewal, step, prm, law, ring)
    if prm.scope == SCOPE_PER_CELL:
        _cell_block(b, cells, nlist, renewal, step, prm, ring)
    else:
        nlist[4][b] = 0


# -- the move pass ---------------------------------------------------------------------------


@nb.njit(cache=True, error_model="numpy")
def _move_block(b, cells, nlist, prm, wall, dt):
    """Block b's cells: the reactions other blocks sent them, walls, and the Euler move.

    bstats[b] = (largest squared displacement since the build, first cell with a bad
    status or -1, Σ bottom-wall z force, Σ top-wall z force), the wall sums in fixed
    point (order-independent).
    """
    pos, ref_pos, radii, force, disp2, status, wall_fz, facc = (
        cells[0],
        cells[1],
        cells[2],
        cells[5],
        cells[6],
        cells[7],
        cells[8],
        cells[11],
    )
    blocks, outbox, outcount, bstats = nlist[2], nlist[3], nlist[4], nlist[5]
    first = blocks[b]
    last = blocks[b + 1]
    for a in range(blocks.shape[0] - 1):
        if a == b:
            continue
        for e in range(outcount[a]):
            t = outbox[a, e, 0]
            if first <= t < last:
                facc[t, 0] -= outbox[a, e, 1]
                facc[t, 1] -= outbox[a, e, 2]
                facc[t, 2] -= outbox[a, e, 3]
    walls = prm.walls == 1
    law = prm.wall_law
    max_disp2 = prm.max_disp * prm.max_disp
    largest = 0.0
    bad = -1
    w_bot = np.int64(0)
    w_top = np.int64(0)
    for i in range(first, last):
        fx = facc[i, 0] * FIXED_INV
        fy = facc[i, 1] * FIXED_INV
        fz = facc[i, 2] * FIXED_INV
        x = pos[0, i]
        y = pos[1, i]
        z = pos[2, i]
        if walls:
            bx, by, bz = wall_force_on_cell(
                x,
                y,
                z,
                radii[i],
                wall[WALL_BOTTOM],
                prm.wall_radius,
                prm.wall_spacing,
                prm.wall_stiffness,
                law,
            )
            tx, ty, tz = wall_force_on_cell(
                x,
                y,
                z,
                radii[i],
                wall[WALL_TOP],
                prm.wall_radius,
                prm.wall_spacing,
                prm.wall_stiffness,
                law,
            )
            fx += bx + tx
            fy += by + ty
            fz += bz + tz
            wall_fz[i, 0] = bz
            wall_fz[i, 1] = tz
            if abs(bz) < WALL_LIMIT and abs(tz) < WALL_LIMIT:
                w_bot += np.int64(bz * WALL_SCALE)
                w_top += np.int64(tz * WALL_SCALE)
        force[i, 0] = fx
        force[i, 1] = fy
        force[i, 2] = fz
        mx = dt * fx
        my = dt * fy
        mz = dt * fz
        m2 = mx * mx + my * my + mz * mz
        x += mx
        y += my
        z += mz
        pos[0, i] = x
        pos[1, i] = y
        pos[2, i] = z
        # A non-finite position (set from outside) is in contact with nothing, so no force
        # shows it: the move does (inf − inf and NaN are not finite).
        if not math.isfinite(m2 + x + y + z):
            status[i] = NON_FINITE
        elif m2 > max_disp2:
            status[i] = DISPLACEMENT
        if status[i] != OK and bad < 0:
            bad = i
        ex = x - ref_pos[0, i]
        ey = y - ref_pos[1, i]
        ez = z - ref_pos[2, i]
        e2 = ex * ex + ey * ey + ez * ez
        disp2[i] = e2
        largest = max(largest, e2)
    bstats[b, B_MAX_DISP2] = largest
    bstats[b, B_BAD] = bad
    bstats[b, B_WALL_BOTTOM] = w_bot * WALL_INV
    bstats[b, B_WALL_TOP] = w_top * WALL_INV


# -- steps -----------------------------------------------------------------------------------


@nb.njit(cache=True, error_model="numpy")
def _two_largest(disp2):
    """The largest and second largest of ``disp2``."""
    first = 0.0
    second = 0.0
    for i in range(disp2.shape[0]):
        v = disp2[i]
        if v > second:
            if v > first:
                second = first
                first = v
            else:
                second = v
    return first, second


@nb.njit(cache=True, error_model="numpy", inline="always")
def _after_step(t, cells, nlist, prm, wall, wall_log):
    """The checks after step t: (code, cell) of an unstable cell, or (-1, -1) when the
    step is fine and the list holds, or (OK, -1) when the list must be rebuilt. With walls,
    logs the step and moves the top wall."""
    status, disp2 = cells[7], cells[6]
    bstats = nlist[5]
    largest = 0.0
    f_bottom = 0.0
    f_top = 0.0
    for b in range(bstats.shape[0]):
        if bstats[b, B_BAD] >= 0:
            i = int(bstats[b, B_BAD])
            return np.int64(status[i]), np.int64(i)
        largest = max(largest, bstats[b, B_MAX_DISP2])
        f_bottom -= bstats[b, B_WALL_BOTTOM]
        f_top -= bstats[b, B_WALL_TOP]
    if prm.walls == 1:
        wall_log[t, 0] = wall[WALL_TOP]
        wall_log[t, 1] = f_top
        wall_log[t, 2] = f_bottom
        z_new = wall[WALL_TOP] - prm.wall_speed * prm.dt
        wall[WALL_TOP] = max(z_new, prm.wall_target)
    # The list stays valid while no pair can have closed by more than the skin:
    # |Δr_i − Δr_j| <= (largest + second largest displacement since the build). The
    # second largest is looked for only when twice the largest exceeds the skin.
    if 2.0 * math.sqrt(largest) > prm.skin:
        first, second = _two_largest(disp2)
        if math.sqrt(first) + math.sqrt(second) > prm.skin:
            return np.int64(OK), np.int64(-1)
    return np.int64(-1), np.int64(-1)


def compiled_choices(prm: Params) -> tuple[int, int]:
    """The parameters each compiled copy of the step fixes: (contact law, ring point).

    The step's entry points take them as their last two arguments and compile one copy
    per value (``numba.literally``), the law and the ring-point reading constants in it:
    a run compiles only the contact rows and the pulls it runs. The box stays a run-time
    choice between two copies of the rows, so that a droplet and its periodic packing
    share one compiled step.
    """
    return prm.contact_law, prm.ring


def compiled_copy(kernel: Any, args: tuple, choices: tuple[int, ...]) -> Callable:
    """The compiled copy of ``kernel`` (an entry point of the step, or a block kernel) for
    ``args`` and ``choices`` (:func:`compiled_choices`, or those of them a block kernel
    takes), compiled or loaded from numba's cache on first use; call it with
    ``(*args, *choices)``.

    The copy is called directly: a call through the dispatcher types the literal arguments
    again, a few milliseconds a call."""
    return kernel.compile(signature(kernel, args, choices))


def signature(kernel: Any, args: tuple, choices: tuple[int, ...]) -> tuple:
    """The numba signature :func:`compiled_copy` compiles (for the cache check)."""
    return tuple(kernel.typeof_pyval(a) for a in args) + tuple(types.literal(c) for c in choices)


# The step's entry points, one per (scope family, threads): each compiles only what it
# runs, so that a run on one block never compiles the parallel passes and a ``per_cell``
# run never compiles the ``per_pair`` rows; and one copy per :func:`compiled_choices`.
# ``compute_forces*``: one step's passes, forces into ``force`` and positions advanced by
# dt·F; ``run_steps*``: up to ``nsteps`` steps, stopping early when the list must be
# rebuilt (returns (steps done, status code, index of the offending cell or -1); with
# walls, ``wall_log[t]`` gets (top-wall height, force of the cells on the top wall, on the
# bottom wall), z components, for each step t done). The blocks of the one-thread versions
# run one after the other: the result does not depend on how many there are, nor on the
# version.


@nb.njit(cache=True, error_model="numpy")
def compute_forces(cells, nlist, renewal, step, prm, wall, dt, law, ring):
    """One step on the calling thread, passive and ``per_cell`` scopes."""
    nb.literally(law)
    nb.literally(ring)
    nblocks = nlist[2].shape[0] - 1
    for b in range(nblocks):
        _force_block(np.int64(b), cells, nlist, renewal, step, prm, law, ring)
    for b in range(nblocks):
        _move_block(np.int64(b), cells, nlist, prm, wall, dt)


@nb.njit(cache=True, error_model="numpy")
def compute_forces_pairs(cells, nlist, renewal, step, prm, wall, dt, law, ring):
    """One step on the calling thread, ``per_pair``."""
    nb.literally(law)
    nb.literally(ring)
    nblocks = nlist[2].shape[0] - 1
    for b in range(nblocks):
        _pair_block(np.int64(b), cells, nlist, renewal, step, prm, law, ring)
    for b in range(nblocks):
        _move_block(np.int64(b), cells, nlist, prm, wall, dt)


@nb.njit(cache=True, error_model="numpy", parallel=True)
def compute_forces_threaded(cells, nlist, renewal, step, prm, wall, dt, law, ring):
    """One step with the blocks on numba's threads (two launches), passive and ``per_cell``."""
    nb.literally(law)
    nb.literally(ring)
    nblocks = nlist[2].shape[0] - 1
    for b in nb.prange(nblocks):
        _force_block(np.int64(b), cells, nlist, renewal, step, prm, law, ring)
    for b in nb.prange(nblocks):
        _move_block(np.int64(b), cells, nlist, prm, wall, dt)


@nb.njit(cache=True, error_model="numpy", parallel=True)
def compute_forces_pairs_threaded(cells, nlist, renewal, step, prm, wall, dt, law, ring):
    """One step with the blocks on numba's threads (two launches), ``per_pair``."""
    nb.literally(law)
    nb.literally(ring)
    nblocks = nlist[2].shape[0] - 1
    for b in nb.prange(nblocks):
        _pair_block(np.int64(b), cells, nlist, renewal, step, prm, law, ring)
    for b in nb.prange(nblocks):
        _move_block(np.int64(b), cells, nlist, prm, wall, dt)


@nb.njit(cache=True, error_model="numpy")
def run_steps(cells, nlist, renewal, step0, nsteps, prm, wall, wall_log, law, ring):
    """Advance up to ``nsteps`` steps on the calling thread (passive and ``per_cell``)."""
    nb.literally(law)
    nb.literally(ring)
    for t in range(nsteps):
        compute_forces(cells, nlist, renewal, step0 + t, prm, wall, prm.dt, law, ring)
        code, cell = _after_step(t, cells, nlist, prm, wall, wall_log)
        if code >= OK:
            return t + (code == OK), code, cell
    return nsteps, OK, -1


@nb.njit(cache=True, error_model="numpy")
def run_steps_pairs(cells, nlist, renewal, step0, nsteps, prm, wall, wall_log, law, ring):
    """:func:`run_steps` under ``per_pair``."""
    nb.literally(law)
    nb.literally(ring)
    for t in range(nsteps):
        compute_forces_pairs(cells, nlist, renewal, step0 + t, prm, wall, prm.dt, law, ring)
        code, cell = _after_step(t, cells, nlist, prm, wall, wall_log)
        if code >= OK:
            return t + (code == OK), code, cell
    return nsteps, OK, -1


@nb.njit(cache=True, error_model="numpy", parallel=True)
def run_steps_threaded(cells, nlist, renewal, step0, nsteps, prm, wall, wall_log, law, ring):
    """:func:`run_steps` with each step's blocks on numba's threads (two launches a step)."""
    nb.literally(law)
    nb.literally(ring)
    nblocks = nlist[2].shape[0] - 1
    for t in range(nsteps):
        for b in nb.prange(nblocks):
            _force_block(np.int64(b), cells, nlist, renewal, step0 + t, prm, law, ring)
        for b in nb.prange(nblocks):
            _move_block(np.int64(b), cells, nlist, prm, wall, prm.dt)
        code, cell = _after_step(t, cells, nlist, prm, wall, wall_log)
        if code >= OK:
            return t + (code == OK), code, cell
    return nsteps, OK, -1


@nb.njit(cache=True, error_model="numpy", parallel=True)
def run_steps_pairs_threaded(cells, nlist, renewal, step0, nsteps, prm, wall, wall_log, law,
                             ring):  # fmt: skip
    """:func:`run_steps_pairs` with each step's blocks on numba's threads."""
    nb.literally(law)
    nb.literally(ring)
    nblocks = nlist[2].shape[0] - 1
    for t in range(nsteps):
        for b in nb.prange(nblocks):
            _pair_block(np.int64(b), cells, nlist, renewal, step0 + t, prm, law, ring)
        for b in nb.prange(nblocks):
            _move_block(np.int64(b), cells, nlist, prm, wall, prm.dt)
        code, cell = _after_step(t, cells, nlist, prm, wall, wall_log)
        if code >= OK:
            return t + (code == OK), code, cell
    return nsteps, OK, -1


# (run_steps, compute_forces) by (per_pair, threaded).
STEPPERS = {
    (False, False): (run_steps, compute_forces),
    (True, False): (run_steps_pairs, compute_forces_pairs),
    (False, True): (run_steps_threaded, compute_forces_threaded),
    (True, True): (run_steps_pairs_threaded, compute_forces_pairs_threaded),
}


# -- outside the step -------------------------------------------------------------------------


@nb.njit(cache=True, error_model="numpy", inline="always")
def _add_virial(w, kind, bin_i, bin_j, r, f):
    """Add r ⊗ f, half to each cell's bin."""
    for a in range(3):
        for b in range(3):
            h = 0.5 * r[a] * f[b]
            w[kind, bin_i, a, b] += h
            w[kind, bin_j, a, b] += h


@nb.njit(cache=True, error_model="numpy")
def pair_virial(cells, nlist, renewal, zbin, nbins, step, prm):
    """Σ over pair forces of (r_i − r_j) ⊗ f_i (f_i the force on i; K·R²), by z bin.

    Returns W (2, nbins, 3, 3): [0] contact forces, [1] active pulls. Each pair's term is
    split equally between the bins ``zbin`` of its two cells. The draws must be those of
    ``step`` (call after a force evaluation at the current positions, as the step would
    make it); ``per_cell`` pulls are read from ``pull`` as the last evaluation left them.
    """
    pos, radii, inv_r, ids, pull = cells[0], cells[2], cells[3], cells[4], cells[9]
    offsets, neighbors = nlist[0], nlist[1]
    pfstate, cstate = renewal[1], renewal[2]
    w = np.zeros((2, nbins, 3, 3))
    seed_h = mix64(np.uint64(prm.seed) + _GOLDEN)
    ring = prm.ring
    n = radii.shape[0]
    for i in range(n):
        for k in range(offsets[i], offsets[i + 1]):
            j = np.int64(neighbors[k])
            if j < i:  # each pair once
                continue
            dx, dy, dz, d2 = _difference(pos, i, j, prm)
            rs = radii[i] + radii[j]
            if d2 >= rs * rs or d2 == 0.0:
                continue
            d = math.sqrt(d2)
            inv_d = 1.0 / d
            nx = dx * inv_d
            ny = dy * inv_d
            nz = dz * inv_d
            fc = contact_force(rs - d, prm.adhesion, prm.contact_law)
            r = (-dx, -dy, -dz)  # r_i − r_j
            _add_virial(w, 0, zbin[i], zbin[j], r, (fc * nx, fc * ny, fc * nz))
            if prm.scope == SCOPE_PER_PAIR and pfstate[k, 0] != 0.0:
                i_lo = ids[i] < ids[j]
                qx, qy, qz = pair_pull(
                    nx, ny, nz, d, inv_d, radii[i], radii[j], inv_r[i], inv_r[j], i_lo,
                    ids[i] if i_lo else ids[j], ids[j] if i_lo else ids[i],
                    pfstate[k, 0], pfstate[k, 1], pfstate[k, 2], pfstate[k, 3],
                    ring, seed_h, step,
                )  # fmt: skip
                sg = 1.0 if i_lo else -1.0
                _add_virial(w, 1, zbin[i], zbin[j], r, (sg * qx, sg * qy, sg * qz))
    if prm.scope == SCOPE_PER_CELL:
        for i in range(n):
            p = cstate[i, 0]
            if p < 0:
                continue
            dx, dy, dz, _d2 = _difference(pos, i, p, prm)
            q = (pull[i, 0] * FIXED_INV, pull[i, 1] * FIXED_INV, pull[i, 2] * FIXED_INV)
            _add_virial(w, 1, zbin[i], zbin[p], (-dx, -dy, -dz), q)
    return w


@nb.njit(cache=True, error_model="numpy")
def contact_energy(pos, radii, offsets, neighbors, prm):
    """Σ over contacts of :func:`contact_energy_term` (K·R²), each pair once."""
    e = 0.0
    n = radii.shape[0]
    for i in range(n):
        for k in range(offsets[i], offsets[i + 1]):
            j = np.int64(neighbors[k])
            if j < i:
                continue
            _dx, _dy, _dz, d2 = _difference(pos, i, j, prm)
            delta = radii[i] + radii[j] - math.sqrt(d2)
            if delta > 0.0:
                e += contact_energy_term(delta, prm.adhesion, prm.contact_law)
    return e


@nb.njit(cache=True, error_model="numpy")
def permute_cells(perm, inv, pos, radii, ids, cstate, cfstate, force):
    """Put the per-cell arrays in the new order ``perm`` (new k holds old perm[k]).

    ``pos`` is (3, N); the partner in ``cstate[:, 0]`` is renumbered. Serial: a copy of
    ~10 ns per cell, shorter than waking the other threads below several thousand cells."""
    n = perm.shape[0]
    pos2 = np.empty_like(pos)
    radii2 = np.empty_like(radii)
    ids2 = np.empty_like(ids)
    cstate2 = np.empty_like(cstate)
    cfstate2 = np.empty_like(cfstate)
    force2 = np.empty_like(force)
    for k in range(n):
        o = perm[k]
        for c in range(3):
            pos2[c, k] = pos[c, o]
            cstate2[k, c] = cstate[o, c]
            force2[k, c] = force[o, c]
        for c in range(cfstate.shape[1]):
            cfstate2[k, c] = cfstate[o, c]
        radii2[k] = radii[o]
        ids2[k] = ids[o]
        p = cstate[o, 0]
        cstate2[k, 0] = inv[p] if p >= 0 else -1
    return pos2, radii2, ids2, cstate2, cfstate2, force2


@nb.njit(cache=True, error_model="numpy", parallel=True)
def carry_pair_state(old_offsets, old_neighbors, old_state, old_fstate, where, offsets, neighbors):
    """Copy the state of pair slots from an old list into a new one.

    ``where[x]`` is the index in the old list's numbering of the new list's cell x (or -1
    when it had none). The old list may be full or half (lower index first); its rows
    must be sorted. ``old_state`` (P_old, 3) int64 holds (birth step, epoch, next renewal
    step) and ``old_fstate`` (P_old, N_DRAW) the cached draw. Slots new to the list start
    with birth -1.
    """
    n = offsets.shape[0] - 1
    state = np.empty((neighbors.shape[0], 3), dtype=np.int64)
    fstate = np.zeros((neighbors.shape[0], old_fstate.shape[1]))
    for i in nb.prange(n):
        a = where[i]
        for k in range(offsets[i], offsets[i + 1]):
            state[k, 0] = -1
            state[k, 1] = 0
            state[k, 2] = 0
            b = where[np.int64(neighbors[k])]
            if a < 0 or b < 0:
                continue
            lo = min(a, b)
            hi = max(a, b)
            s = np.int64(old_offsets[lo])
            e = np.int64(old_offsets[lo + 1])
            while s < e:  # binary search of hi in the sorted old row lo
                m = (s + e) // 2
                if old_neighbors[m] < hi:
                    s = m + 1
                else:
                    e = m
            if s < np.int64(old_offsets[lo + 1]) and old_neighbors[s] == hi:
                for c in range(3):
                    state[k, c] = old_state[s, c]
                for c in range(old_fstate.shape[1]):
                    fstate[k, c] = old_fstate[s, c]
    return state, fstate
