"""Per-step force kernels and the step loop of the active adhesive sphere model (numba).

One step of the overdamped equation of motion (explicit Euler, dt in τ)

    dr_i/dt = Σ_j F^int_ij + Σ_j F^act_ij,

runs as compiled passes over blocks of cells (contiguous ranges of the engine's
spatially sorted order, split by their share of the work; one block is one parallel
task), two thread-pool launches per step (none when the blocks run on the calling
thread):

1. ``force_pass``, per block: for every half row (i, j > i) of the block, a branch-free
   distance test of its slots that keeps the contacts, then the contact force on i of
   each contact and its exact negative on j (``per_pair``: every slot, with the pair's
   active force and renewal); under ``per_cell`` a cell due to renew picks its partner
   and draws in its row, from the contacts just found; then (``per_cell``) each cell's
   pull (σξ times the unit vector to the ring point) in fixed point, added to the cell
   and its negative to the partner. Each block adds into its own accumulator, which
   covers the cells its pairs and its cells' partners touch.
2. ``gather_pass``: each cell sums its entries of the accumulators (of the blocks whose
   range reaches it), clears them, adds wall forces and moves.

Forces are summed in 64-bit fixed point (resolution 2⁻⁴⁴ ≈ 5.7e-14 K·R): every pair
force is rounded once to an integer, the same integer with opposite signs on its two
cells, and integer sums are exact, so a cell's total force does not depend on the order
of its pairs or on which block summed them. A run is bit-identical whatever the number of
threads or blocks, the cells' order in memory, the neighbour-list layout or when the list
is rebuilt, and the total force on the tissue is exactly zero.

No kernel uses fast-math flags: with floating-point contraction allowed, LLVM decides per
compiled context whether a·b + c becomes one fused multiply-add, and the one-block path
(called directly) and the many-block path (inside the parallel loop) would then round
differently. Without them every pair force is the same IEEE result on every path.

The step's arrays travel as three tuples, built by the engine and unpacked once at the
top of each block (a tuple of arrays costs a numba call nothing over separate arguments):

- ``cells``, per cell in the engine's order: (pos, ref, radii, inv_r, ids, force, disp2,
  status, wall_fz, pull, keys);
- ``nlist``, the half list and its blocks: (offsets, neighbors, t_offsets, t_sources,
  blocks, acc_base, span, cover, acc, bstats);
- ``renewal``, the active forces' state: (pstate, pfstate, cstate, cfstate), per pair
  slot and per cell.

Every pair force is computed in an orientation that depends only on the cells' original
indices (the contact force is exactly antisymmetric in floating point; the ``per_pair``
ring pull is computed from the lower original index), and every random number is keyed on
original indices, so reordering cells in memory changes no bit of the result.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from activetissue.model.neighbors import min_image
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

# Integer parameters (ip)
IP_SEED = 0
IP_WINDOW = 1  # steps per persistence window (deterministic rule)
IP_SCOPE = 2  # 0: no active force, 1: per_pair, 2: per_cell
IP_POISSON = 3
IP_PERIODIC = 4
IP_WALLS = 5
IP_WALL_LAW = 6  # the cell–wall law: a code of walls.LAW_CODES
IP_CONTACT_LAW = 7  # the contact law: a code of CONTACT_LAWS
IP_RING = 8  # ring-point reading: RING_PER_STEP, RING_PERSISTENT or RING_LAB_FRAME
N_IP = 9

# Contact laws (IP_CONTACT_LAW), by name as ModelParameters.contact_law gives them.
LAW_HARMONIC = 0
LAW_HERTZ = 1
CONTACT_LAWS = {"harmonic": LAW_HARMONIC, "hertz": LAW_HERTZ}

# Ring-point readings (IP_RING)
RING_PER_STEP = 0  # a new uniform angle at every step
RING_PERSISTENT = 1  # an isotropic unit vector held for the window, projected each step
RING_LAB_FRAME = 2  # an angle held in a lab-axes frame: biased, kept as a diagnostic
N_DRAW = 4  # floats of a draw: σξ and the ring point's three numbers

# Float parameters (fp); the top wall's height is updated in place.
FP_ADHESION = 0
FP_AMPLITUDE = 1  # σ times the ξ normalisation factor
FP_P_RENEW = 2  # dt / p_t
FP_DT = 3
FP_BOX = 4
FP_MAX_OVERLAP = 5
FP_MAX_DISP = 6
FP_SKIN = 7
FP_WALL_BOTTOM = 8
FP_WALL_TOP = 9
FP_WALL_RADIUS = 10
FP_WALL_SPACING = 11
FP_WALL_STIFFNESS = 12
FP_WALL_TARGET = 13  # the top wall stops here
FP_WALL_SPEED = 14  # R/τ, downwards
N_FP = 15

# Fixed point of the pair-force sums.
FIXED_SCALE = float(2**44)
FIXED_INV = 1.0 / FIXED_SCALE
FIXED_LIMIT = 1.0e4  # |pair force| beyond this (K·R) is a blow-up, far from int64 overflow
# A contact's overlap δ (R) and Γ (K·R) below this keep its force, at most Γ + δ^{3/2},
# below FIXED_LIMIT: the contact rows check these two instead of every force.
CONTACT_LIMIT = 400.0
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

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_NONE = np.uint64(0xFFFFFFFFFFFFFFFF)
_CHOICE = np.uint64((STREAM_CHOICE * 0x9E3779B97F4A7C15) % 2**64)
_STEP = np.uint64(0xD1B54A32D192ED03)  # keeps per-step keys apart from epoch keys


@nb.njit(cache=True, inline="always")
def window_steps(key, step, ip, fp):
    """Length in steps of the persistence window that starts at ``step``.

    Deterministic rule: ``window`` steps, except for draws made at step 0 whose first
    window is shortened by a random phase so contacts present at the start do not all
    renew together. Poisson rule: geometric with success probability dt/p_t.
    """
    if ip[IP_POISSON] == 1:
        return geometric_steps(key, fp[FP_P_RENEW])
    w = ip[IP_WINDOW]
    if step == 0:
        return w - int(uniform(key, STREAM_PHASE) * w)
    return w


@nb.njit(cache=True, inline="always")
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


@nb.njit(cache=True, inline="always")
def ring_unit(nx, ny, nz, mode, f1, f2, f3, step_key):
    """Unit vector e perpendicular to n that points from the ring's centre to the ring point.

    ``mode`` is the ring-point reading: ``RING_PER_STEP`` draws a uniform angle from
    ``step_key`` (a new key every step); ``RING_PERSISTENT`` projects the stored isotropic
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
        c, s = sincos_turn(uniform(step_key, STREAM_ANGLE))
    else:
        c = f1
        s = f2
    e1x, e1y, e1z, e2x, e2y, e2z = lab_frame(nx, ny, nz)
    return c * e1x + s * e2x, c * e1y + s * e2y, c * e1z + s * e2z


@nb.njit(cache=True, inline="always")
def ring_direction(nx, ny, nz, d, inv_d, r_lo, r_hi, inv_r_lo, inv_r_hi, ex, ey, ez, from_lo):
    """Unit vector from a centre to a point of the pair's contact ring.

    The ring centre lies at a = (d² + R_lo² − R_hi²)/(2d) from r_lo along n (lo to hi), its
    radius is ρ = sqrt(R_lo² − a²); the point is the ring's centre plus ρ e, with e a unit
    vector perpendicular to n (:func:`ring_unit`). From lo the vector is
    (a n + ρ e)/R_lo, from hi ((a − d) n + ρ e)/R_hi.
    """
    a = (d * d + r_lo * r_lo - r_hi * r_hi) * (0.5 * inv_d)
    rho2 = r_lo * r_lo - a * a
    rho = math.sqrt(rho2) if rho2 > 0.0 else 0.0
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


@nb.njit(cache=True, inline="always")
def step_key_of(seed_h, lo_id, hi_id, step):
    """Key of the ``per_step`` ring angle of a pull at one step: a hash of (seed, puller's
    contact, step). ``lo_id``/``hi_id`` are original indices (a cell and -1 under
    ``per_cell``, the pair under ``per_pair``)."""
    h = mix64(seed_h ^ (np.uint64(lo_id) + _GOLDEN))
    h = mix64(h ^ (np.uint64(hi_id) + _GOLDEN))
    return mix64(h ^ (np.uint64(step) + _STEP))


@nb.njit(cache=True)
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


@nb.njit(cache=True, inline="always")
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


@nb.njit(cache=True, inline="always")
def pair_pull(nx, ny, nz, d, inv_d, ri, rj, inv_ri, inv_rj, i_lo, lo_id, hi_id, amp, f1, f2, f3,
              ring, seed_h, step):  # fmt: skip
    """``per_pair`` active force on the lower original index of a pair, n from i to j.

    amp > 0: lo pulls, +σξ â_lo on lo; amp < 0: hi pulls, −σξ â_hi on hi, so amp·â_hi on
    lo. The ring's frame follows n from lo to hi whichever of i, j is lo. Used by the step
    and by :func:`pair_virial`.
    """
    sg = 1.0 if i_lo else -1.0
    mx = sg * nx
    my = sg * ny
    mz = sg * nz
    sk = step_key_of(seed_h, lo_id, hi_id, step) if ring == RING_PER_STEP else _NONE
    ex, ey, ez = ring_unit(mx, my, mz, ring, f1, f2, f3, sk)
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


@nb.njit(cache=True, inline="always")
def _fixed(x):
    return np.int64(x * FIXED_SCALE)


@nb.njit(cache=True, inline="always")
def contact_force(delta, adhesion, law):
    """DMT contact force along n on i (K·R): Γ − δ (harmonic) or Γ − δ^{3/2} (Hertz).

    ``delta`` is the overlap (R), ``adhesion`` Γ (K·R), ``law`` a code of
    :data:`CONTACT_LAWS`. The force on i is this times n_ij: repulsive for δ beyond Γ
    (Γ^{2/3} under Hertz), attractive below; the one law of every pair kernel.
    """
    if law == LAW_HERTZ:
        dp = max(delta, 0.0)  # d may round to R_i + R_j at the edge of a contact
        return adhesion - dp * math.sqrt(dp)
    return adhesion - delta


@nb.njit(cache=True, inline="always")
def _in_contact(pos, radii, i, j, periodic, box):
    dx = min_image(pos[j, 0] - pos[i, 0], periodic, box)
    dy = min_image(pos[j, 1] - pos[i, 1], periodic, box)
    dz = min_image(pos[j, 2] - pos[i, 2], periodic, box)
    rs = radii[i] + radii[j]
    return dx * dx + dy * dy + dz * dz < rs * rs


@nb.njit(cache=True, inline="always")
def cell_key(seed_h, cell, epoch):
    """Key of a cell's draws in one renewal epoch: a hash of (seed, cell, epoch).

    ``seed_h`` is the mixed seed, mix64(seed + golden), computed once per pass.
    """
    h = mix64(seed_h ^ (np.uint64(cell) + _GOLDEN))
    return mix64(h ^ (np.uint64(epoch) + _GOLDEN))


@nb.njit(cache=True)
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


@nb.njit(cache=True, inline="always")
def _choice_hash(base, j_id):
    """Hash of a candidate partner under a cell's renewal (min over contacts wins).

    63 bits, so that 2**64 − 1 can mark a non-contact in a branch-free scan."""
    return mix64(base ^ (np.uint64(j_id) * _GOLDEN)) >> np.uint64(1)


@nb.njit(cache=True, inline="always")
def _renew(i, near, c, cells, nlist, renewal, step, ip, fp):
    """Renew cell i's pull (``per_cell``): the next epoch's key, window, partner and draw.

    ``near[:c]`` are the contacts of i's own half row, found by the pair pass; the earlier
    cells of the transposed row are tested here (branch-free: a non-contact gets a hash
    above every contact's). The partner is the contact j with the smallest hash of
    (seed, i, epoch, j), original indices, scanned in ascending order of j.
    """
    pos, radii, ids, keys = cells[0], cells[2], cells[4], cells[10]
    t_offsets, t_sources = nlist[2], nlist[3]
    cstate, cfstate = renewal[2], renewal[3]
    periodic = ip[IP_PERIODIC] == 1
    box = fp[FP_BOX]
    e = cstate[i, 1] + 1
    key = mix64(keys[i, 0] ^ (np.uint64(e) + _GOLDEN))  # cell_key(seed_h, ids[i], e)
    cstate[i, 1] = e
    cstate[i, 2] = step + window_steps(key, step, ip, fp)
    base = mix64(key ^ _CHOICE)
    p = np.int64(-1)
    best_h = _NONE
    for t in range(t_offsets[i], t_offsets[i + 1]):
        j = np.int64(t_sources[t])
        h = _choice_hash(base, ids[j])
        h = h if _in_contact(pos, radii, i, j, periodic, box) else _NONE
        better = h < best_h
        p = j if better else p
        best_h = h if better else best_h
    for m in range(c):
        j = near[m]
        h = _choice_hash(base, ids[j])
        better = h < best_h
        p = j if better else p
        best_h = h if better else best_h
    amp, f1, f2, f3 = _draw(key, fp[FP_AMPLITUDE], False, ip[IP_RING])
    cfstate[i, 0] = amp
    cfstate[i, 1] = f1
    cfstate[i, 2] = f2
    cfstate[i, 3] = f3
    cstate[i, 0] = p


@nb.njit(cache=True)
def _cell_block(b, cells, nlist, renewal, step, ip, fp):
    """One block (a contiguous range of cells) of the ``per_cell`` pulls.

    Drops a pull whose contact has broken, computes the pulls and adds each to its cell
    and its negative to the partner in the block's accumulator; the pair pass, before it,
    has made this step's renewals (:func:`_renew`).
    cstate[i] = (partner or -1, epoch, next renewal step); cfstate[i] = (σξ, ring-point draw ×3);
    pull[i] = the pull of i on its partner in fixed point (0 without a partner).
    """
    pos, _ref, radii, inv_r, ids, _force, _disp2, status, _wall_fz, pull, keys = cells
    blocks, acc_base, acc = nlist[4], nlist[5], nlist[8]
    _pstate, _pfstate, cstate, cfstate = renewal
    periodic = ip[IP_PERIODIC] == 1
    box = fp[FP_BOX]
    ring = ip[IP_RING]
    a0 = acc_base[b]
    step_word = np.uint64(step) + _STEP
    for i in range(blocks[b], blocks[b + 1]):
        p = np.int64(cstate[i, 0])
        px = np.int64(0)
        py = np.int64(0)
        pz = np.int64(0)
        if p >= 0:
            dx = min_image(pos[p, 0] - pos[i, 0], periodic, box)
            dy = min_image(pos[p, 1] - pos[i, 1], periodic, box)
            dz = min_image(pos[p, 2] - pos[i, 2], periodic, box)
            d2 = dx * dx + dy * dy + dz * dz
            rs = radii[i] + radii[p]
            if d2 >= rs * rs:
                p = -1
            elif d2 > 0.0:  # coincident centres are flagged by the pair pass
                # The ring's frame follows n from the lower to the higher original
                # index, whichever cell pulls.
                d = math.sqrt(d2)
                inv_d = 1.0 / d
                amp = cfstate[i, 0]
                i_lo = ids[i] < ids[p]
                sg = 1.0 if i_lo else -1.0
                nx = sg * (dx * inv_d)
                ny = sg * (dy * inv_d)
                nz = sg * (dz * inv_d)
                # step_key_of(seed_h, ids[i], -1, step), from the cell's fixed words
                sk = mix64(keys[i, 1] ^ step_word) if ring == RING_PER_STEP else _NONE
                ex, ey, ez = ring_unit(
                    nx, ny, nz, ring, cfstate[i, 1], cfstate[i, 2], cfstate[i, 3], sk
                )
                ax, ay, az = ring_direction(
                    nx,
                    ny,
                    nz,
                    d,
                    inv_d,
                    radii[i] if i_lo else radii[p],
                    radii[p] if i_lo else radii[i],
                    inv_r[i] if i_lo else inv_r[p],
                    inv_r[p] if i_lo else inv_r[i],
                    ex,
                    ey,
                    ez,
                    i_lo,
                )
                fx = amp * ax
                fy = amp * ay
                fz = amp * az
                if abs(fx) < FIXED_LIMIT and abs(fy) < FIXED_LIMIT and abs(fz) < FIXED_LIMIT:
                    px = _fixed(fx)
                    py = _fixed(fy)
                    pz = _fixed(fz)
                elif status[i] == OK:  # an overlap found by the pair pass is named first
                    status[i] = NON_FINITE
        cstate[i, 0] = p
        pull[i, 0] = px
        pull[i, 1] = py
        pull[i, 2] = pz
        # The pull and its reaction go straight into the block's accumulator, which
        # reaches every contact of its cells (a zero pull without a partner).
        q = p if p >= 0 else i
        acc[a0 + i, 0] += px
        acc[a0 + i, 1] += py
        acc[a0 + i, 2] += pz
        acc[a0 + q, 0] -= px
        acc[a0 + q, 1] -= py
        acc[a0 + q, 2] -= pz


@nb.njit(cache=True)
def _pair_rows_per_pair(b, cells, nlist, renewal, step, ip, fp):
    """:func:`_pair_block` under ``per_pair``: every slot's contact and active force.

    pstate[k] = (birth step or -1, epoch, next renewal step),
    pfstate[k] = (±σξ, ring-point draw ×3), the sign saying whether the lower or the higher
    original index pulls.
    """
    pos, _ref, radii, inv_r, ids, _force, _disp2, status, _wall_fz, _pull, _keys = cells
    offsets, neighbors, _t_off, _t_src, blocks, acc_base, _span, _cover, acc = nlist[:9]
    pstate, pfstate, _cstate, _cfstate = renewal
    seed = ip[IP_SEED]
    seed_h = mix64(np.uint64(seed) + _GOLDEN)
    ring = ip[IP_RING]
    periodic = ip[IP_PERIODIC] == 1
    box = fp[FP_BOX]
    adhesion = fp[FP_ADHESION]
    amplitude = fp[FP_AMPLITUDE]
    max_overlap = fp[FP_MAX_OVERLAP]
    law = ip[IP_CONTACT_LAW]
    base = acc_base[b]
    for i in range(blocks[b], blocks[b + 1]):
        xi = pos[i, 0]
        yi = pos[i, 1]
        zi = pos[i, 2]
        ri = radii[i]
        si_x = np.int64(0)
        si_y = np.int64(0)
        si_z = np.int64(0)
        for k in range(offsets[i], offsets[i + 1]):
            j = np.int64(neighbors[k])
            dx = min_image(pos[j, 0] - xi, periodic, box)
            dy = min_image(pos[j, 1] - yi, periodic, box)
            dz = min_image(pos[j, 2] - zi, periodic, box)
            d2 = dx * dx + dy * dy + dz * dz
            rj = radii[j]
            rs = ri + rj
            touch = d2 < rs * rs
            if not touch:
                pstate[k, 0] = -1
                continue
            if d2 == 0.0:
                status[i] = OVERLAP
                d2 = 1e-300
                dx = 1e-150
            d = math.sqrt(d2)
            inv_d = 1.0 / d
            delta = rs - d
            if delta > max_overlap:
                status[i] = OVERLAP
            nx = dx * inv_d
            ny = dy * inv_d
            nz = dz * inv_d
            fc = contact_force(delta, adhesion, law)
            fx = fc * nx
            fy = fc * ny
            fz = fc * nz
            if not (abs(fx) < FIXED_LIMIT and abs(fy) < FIXED_LIMIT and abs(fz) < FIXED_LIMIT):
                status[i] = NON_FINITE
                fx = 0.0
                fy = 0.0
                fz = 0.0
            gx = _fixed(fx)
            gy = _fixed(fy)
            gz = _fixed(fz)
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
                pstate[k, 2] = step + window_steps(key, step, ip, fp)
                amp, f1, f2, f3 = _draw(key, amplitude, True, ring)
                pfstate[k, 0] = amp
                pfstate[k, 1] = f1
                pfstate[k, 2] = f2
                pfstate[k, 3] = f3
            amp = pfstate[k, 0]
            if amp != 0.0:
                qx, qy, qz = pair_pull(
                    nx, ny, nz, d, inv_d, ri, rj, inv_r[i], inv_r[j], i_lo, lo_id, hi_id,
                    pfstate[k, 0], pfstate[k, 1], pfstate[k, 2], pfstate[k, 3],
                    ring, seed_h, step,
                )  # fmt: skip
                if abs(qx) < FIXED_LIMIT and abs(qy) < FIXED_LIMIT and abs(qz) < FIXED_LIMIT:
                    # the same integer, negated, whichever cell is lo: int64(−x) = −int64(x)
                    if i_lo:
                        gx += _fixed(qx)
                        gy += _fixed(qy)
                        gz += _fixed(qz)
                    else:
                        gx -= _fixed(qx)
                        gy -= _fixed(qy)
                        gz -= _fixed(qz)
                else:
                    status[i] = NON_FINITE
            si_x += gx
            si_y += gy
            si_z += gz
            acc[base + j, 0] -= gx
            acc[base + j, 1] -= gy
            acc[base + j, 2] -= gz
        acc[base + i, 0] += si_x
        acc[base + i, 1] += si_y
        acc[base + i, 2] += si_z


@nb.njit(cache=True)
def _pair_block(b, cells, nlist, renewal, step, ip, fp):
    """Forces of block b's pair slots (i, j > i), in fixed point, into its accumulator.

    Block b adds the force on cell x into ``acc[acc_base[b] + x]``. Without per-pair
    state (passive and ``per_cell``) a row runs in two stages: a branch-free distance
    test over its slots that keeps the contacts (about half the slots) in a short buffer,
    then the contact forces of those alone, so that the square root and the division are
    paid per contact, not per slot (an unpredictable branch per slot costs more than
    both). The instability checks are folded into the row: the largest overlap and the
    smallest distance of its contacts. Under ``per_cell`` the row's cell renews here when
    due (:func:`_renew`), from the contacts just found. ``per_pair``:
    :func:`_pair_rows_per_pair`.
    """
    pos, _ref, radii, _inv_r, _ids, _force, _disp2, status, _wall_fz, _pull, _keys = cells
    offsets, neighbors, _t_off, _t_src, blocks, acc_base, _span, _cover, acc = nlist[:9]
    periodic = ip[IP_PERIODIC] == 1
    box = fp[FP_BOX]
    adhesion = fp[FP_ADHESION]
    max_overlap = fp[FP_MAX_OVERLAP]
    law = ip[IP_CONTACT_LAW]
    renews = ip[IP_SCOPE] == 2
    cstate = renewal[2]
    base = acc_base[b]
    first = blocks[b]
    last = blocks[b + 1]
    longest = 0
    for i in range(first, last):
        longest = max(longest, offsets[i + 1] - offsets[i])
    near = np.empty(longest + 1, dtype=np.int64)
    for i in range(first, last):
        xi = pos[i, 0]
        yi = pos[i, 1]
        zi = pos[i, 2]
        ri = radii[i]
        c = 0
        for k in range(offsets[i], offsets[i + 1]):
            j = np.int64(neighbors[k])
            dx = min_image(pos[j, 0] - xi, periodic, box)
            dy = min_image(pos[j, 1] - yi, periodic, box)
            dz = min_image(pos[j, 2] - zi, periodic, box)
            rs = ri + radii[j]
            near[c] = j
            c += np.int64(dx * dx + dy * dy + dz * dz < rs * rs)
        if renews and step >= cstate[i, 2]:
            _renew(i, near, c, cells, nlist, renewal, step, ip, fp)
        si_x = np.int64(0)
        si_y = np.int64(0)
        si_z = np.int64(0)
        worst = 0.0  # largest overlap of the row
        closest = np.inf  # smallest squared distance of the row
        for m in range(c):
            j = near[m]
            dx = min_image(pos[j, 0] - xi, periodic, box)
            dy = min_image(pos[j, 1] - yi, periodic, box)
            dz = min_image(pos[j, 2] - zi, periodic, box)
            d2 = dx * dx + dy * dy + dz * dz
            closest = min(closest, d2)
            d2 = max(d2, 1e-300)  # coincident centres: a zero force, flagged below
            rs = ri + radii[j]
            d = math.sqrt(d2)
            inv_d = 1.0 / d
            delta = rs - d
            worst = max(worst, delta)
            nx = dx * inv_d
            ny = dy * inv_d
            nz = dz * inv_d
            fc = contact_force(delta, adhesion, law)
            gx = _fixed(fc * nx)
            gy = _fixed(fc * ny)
            gz = _fixed(fc * nz)
            si_x += gx
            si_y += gy
            si_z += gz
            acc[base + j, 0] -= gx
            acc[base + j, 1] -= gy
            acc[base + j, 2] -= gz
        acc[base + i, 0] += si_x
        acc[base + i, 1] += si_y
        acc[base + i, 2] += si_z
        if worst > max_overlap or closest == 0.0:
            status[i] = OVERLAP
        elif worst >= CONTACT_LIMIT:  # the engine refuses Γ >= CONTACT_LIMIT
            status[i] = NON_FINITE


@nb.njit(cache=True)
def _block_forces(b, cells, nlist, renewal, step, ip, fp):
    """All forces of block b into its accumulator, passive and ``per_cell`` scopes: its
    pair slots (and this step's renewals), then the pulls of its cells. A block reads
    only positions and its own cells' state, and writes only its own accumulator and
    cells, so blocks need no barrier between the two. ``b`` is an int64 in every caller,
    so that numba compiles each block kernel once."""
    _pair_block(b, cells, nlist, renewal, step, ip, fp)
    if ip[IP_SCOPE] == 2:
        _cell_block(b, cells, nlist, renewal, step, ip, fp)


@nb.njit(cache=True, parallel=True)
def force_pass(cells, nlist, renewal, step, ip, fp):
    """:func:`_block_forces` of every block, in parallel (one thread-pool launch)."""
    blocks = nlist[4]
    for b in nb.prange(blocks.shape[0] - 1):
        _block_forces(np.int64(b), cells, nlist, renewal, step, ip, fp)


@nb.njit(cache=True, parallel=True)
def force_pass_pairs(cells, nlist, renewal, step, ip, fp):
    """:func:`_pair_rows_per_pair` of every block, in parallel (``per_pair``)."""
    blocks = nlist[4]
    for b in nb.prange(blocks.shape[0] - 1):
        _pair_rows_per_pair(np.int64(b), cells, nlist, renewal, step, ip, fp)


@nb.njit(cache=True)
def _gather_block(b, cells, nlist, ip, fp, dt):
    """One block (a contiguous range of cells) of :func:`gather_pass`."""
    pos, ref_pos, radii, _inv_r, _ids, force, disp2, status, wall_fz, _pull, _keys = cells
    _offsets, _neighbors, _t_off, _t_src, blocks, acc_base, span, cover, acc, bstats = nlist[:10]
    walls = ip[IP_WALLS] == 1
    law = ip[IP_WALL_LAW]
    max_disp2 = fp[FP_MAX_DISP] * fp[FP_MAX_DISP]
    first = 0.0
    second = 0.0
    bad = -1
    w_bot = np.int64(0)
    w_top = np.int64(0)
    for i in range(blocks[b], blocks[b + 1]):
        sx = np.int64(0)
        sy = np.int64(0)
        sz = np.int64(0)
        for c in range(cover[b, 0], cover[b, 1] + 1):
            if span[c, 0] <= i < span[c, 1]:
                m = acc_base[c] + i
                sx += acc[m, 0]
                sy += acc[m, 1]
                sz += acc[m, 2]
                acc[m, 0] = 0
                acc[m, 1] = 0
                acc[m, 2] = 0
        fx = sx * FIXED_INV
        fy = sy * FIXED_INV
        fz = sz * FIXED_INV
        if walls:
            x = pos[i, 0]
            y = pos[i, 1]
            z = pos[i, 2]
            bx, by, bz = wall_force_on_cell(
                x,
                y,
                z,
                radii[i],
                fp[FP_WALL_BOTTOM],
                fp[FP_WALL_RADIUS],
                fp[FP_WALL_SPACING],
                fp[FP_WALL_STIFFNESS],
                law,
            )
            tx, ty, tz = wall_force_on_cell(
                x,
                y,
                z,
                radii[i],
                fp[FP_WALL_TOP],
                fp[FP_WALL_RADIUS],
                fp[FP_WALL_SPACING],
                fp[FP_WALL_STIFFNESS],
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
        pos[i, 0] += mx
        pos[i, 1] += my
        pos[i, 2] += mz
        # A non-finite position (set from outside) is in contact with nothing, so no force
        # shows it: the move does (inf − inf and NaN are not finite).
        if not math.isfinite(m2 + pos[i, 0] + pos[i, 1] + pos[i, 2]):
            status[i] = NON_FINITE
        elif m2 > max_disp2:
            status[i] = DISPLACEMENT
        if status[i] != OK and bad < 0:
            bad = i
        ex = pos[i, 0] - ref_pos[i, 0]
        ey = pos[i, 1] - ref_pos[i, 1]
        ez = pos[i, 2] - ref_pos[i, 2]
        e2 = ex * ex + ey * ey + ez * ez
        disp2[i] = e2
        if e2 > second:
            if e2 > first:
                second = first
                first = e2
            else:
                second = e2
    bstats[b, 0] = first
    bstats[b, 1] = second
    bstats[b, 2] = bad
    bstats[b, 3] = w_bot * WALL_INV
    bstats[b, 4] = w_top * WALL_INV


@nb.njit(cache=True, parallel=True)
def gather_pass(cells, nlist, ip, fp, dt):
    """Sum each cell's accumulator entries (and clear them), add walls, move by dt·F.

    Per block b: bstats[b] = (largest, second largest squared displacement since the
    build, first cell with a bad status or -1, Σ bottom-wall z force, Σ top-wall z force),
    the wall sums in fixed point (order-independent).
    """
    blocks = nlist[4]
    for b in nb.prange(blocks.shape[0] - 1):
        _gather_block(np.int64(b), cells, nlist, ip, fp, dt)


# The step's entry points, one per (scope family, threads): each compiles only what it
# runs, so that a run on one block never compiles the parallel passes and a ``per_cell``
# run never compiles the ``per_pair`` rows (together most of the engine's compile time).
# ``compute_forces*``: one step's passes, forces into ``force`` and positions advanced by
# dt·F; ``run_steps*``: up to ``nsteps`` steps (see :func:`run_steps`). The blocks of
# the one-thread versions run one after the other: the result does not depend on how
# many there are, nor on the version.


@nb.njit(cache=True)
def compute_forces(cells, nlist, renewal, step, ip, fp, dt):
    """One step on the calling thread, passive and ``per_cell`` scopes."""
    nblocks = nlist[4].shape[0] - 1
    for b in range(nblocks):
        _block_forces(np.int64(b), cells, nlist, renewal, step, ip, fp)
    for b in range(nblocks):
        _gather_block(np.int64(b), cells, nlist, ip, fp, dt)


@nb.njit(cache=True)
def compute_forces_pairs(cells, nlist, renewal, step, ip, fp, dt):
    """One step on the calling thread, ``per_pair``."""
    nblocks = nlist[4].shape[0] - 1
    for b in range(nblocks):
        _pair_rows_per_pair(np.int64(b), cells, nlist, renewal, step, ip, fp)
    for b in range(nblocks):
        _gather_block(np.int64(b), cells, nlist, ip, fp, dt)


@nb.njit(cache=True)
def compute_forces_threaded(cells, nlist, renewal, step, ip, fp, dt):
    """One step with the blocks on numba's threads (two launches), passive and ``per_cell``."""
    force_pass(cells, nlist, renewal, step, ip, fp)
    gather_pass(cells, nlist, ip, fp, dt)


@nb.njit(cache=True)
def compute_forces_pairs_threaded(cells, nlist, renewal, step, ip, fp, dt):
    """One step with the blocks on numba's threads (two launches), ``per_pair``."""
    force_pass_pairs(cells, nlist, renewal, step, ip, fp)
    gather_pass(cells, nlist, ip, fp, dt)


@nb.njit(cache=True, inline="always")
def _after_step(t, cells, nlist, ip, fp, wall_log):
    """The checks after step t: (code, cell) of an unstable cell, or (-1, -1) when the
    step is fine and the list holds, or (OK, -1) when the list must be rebuilt. With walls,
    logs the step and moves the top wall."""
    status = cells[7]
    bstats = nlist[9]
    first = 0.0
    second = 0.0
    f_bottom = 0.0
    f_top = 0.0
    for b in range(bstats.shape[0]):
        if bstats[b, 2] >= 0:
            i = int(bstats[b, 2])
            return np.int64(status[i]), np.int64(i)
        for v in (bstats[b, 0], bstats[b, 1]):
            if v > second:
                if v > first:
                    second = first
                    first = v
                else:
                    second = v
        f_bottom -= bstats[b, 3]
        f_top -= bstats[b, 4]
    if ip[IP_WALLS] == 1:
        wall_log[t, 0] = fp[FP_WALL_TOP]
        wall_log[t, 1] = f_top
        wall_log[t, 2] = f_bottom
        z_new = fp[FP_WALL_TOP] - fp[FP_WALL_SPEED] * fp[FP_DT]
        fp[FP_WALL_TOP] = max(z_new, fp[FP_WALL_TARGET])
    # The list stays valid while no pair can have closed by more than the skin:
    # |Δr_i − Δr_j| <= (largest + second largest displacement since the build).
    if math.sqrt(first) + math.sqrt(second) > fp[FP_SKIN]:
        return np.int64(OK), np.int64(-1)
    return np.int64(-1), np.int64(-1)


@nb.njit(cache=True)
def run_steps(cells, nlist, renewal, step0, nsteps, ip, fp, wall_log):
    """Advance up to ``nsteps`` steps on the calling thread (passive and ``per_cell``);
    stop early when the neighbour list must be rebuilt.

    Returns (steps done, status code, index of the offending cell or -1). With walls,
    ``wall_log[t]`` gets (top-wall height, force of the cells on the top wall, on the
    bottom wall), z components, for each step t done (forces at the step's positions).
    """
    for t in range(nsteps):
        compute_forces(cells, nlist, renewal, step0 + t, ip, fp, fp[FP_DT])
        code, cell = _after_step(t, cells, nlist, ip, fp, wall_log)
        if code >= OK:
            return t + (code == OK), code, cell
    return nsteps, OK, -1


@nb.njit(cache=True)
def run_steps_pairs(cells, nlist, renewal, step0, nsteps, ip, fp, wall_log):
    """:func:`run_steps` under ``per_pair``."""
    for t in range(nsteps):
        compute_forces_pairs(cells, nlist, renewal, step0 + t, ip, fp, fp[FP_DT])
        code, cell = _after_step(t, cells, nlist, ip, fp, wall_log)
        if code >= OK:
            return t + (code == OK), code, cell
    return nsteps, OK, -1


@nb.njit(cache=True)
def run_steps_threaded(cells, nlist, renewal, step0, nsteps, ip, fp, wall_log):
    """:func:`run_steps` with each step's blocks on numba's threads."""
    for t in range(nsteps):
        compute_forces_threaded(cells, nlist, renewal, step0 + t, ip, fp, fp[FP_DT])
        code, cell = _after_step(t, cells, nlist, ip, fp, wall_log)
        if code >= OK:
            return t + (code == OK), code, cell
    return nsteps, OK, -1


@nb.njit(cache=True)
def run_steps_pairs_threaded(cells, nlist, renewal, step0, nsteps, ip, fp, wall_log):
    """:func:`run_steps_pairs` with each step's blocks on numba's threads."""
    for t in range(nsteps):
        compute_forces_pairs_threaded(cells, nlist, renewal, step0 + t, ip, fp, fp[FP_DT])
        code, cell = _after_step(t, cells, nlist, ip, fp, wall_log)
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


@nb.njit(cache=True, inline="always")
def _add_virial(w, kind, bin_i, bin_j, r, f):
    """Add r ⊗ f, half to each cell's bin."""
    for a in range(3):
        for b in range(3):
            h = 0.5 * r[a] * f[b]
            w[kind, bin_i, a, b] += h
            w[kind, bin_j, a, b] += h


@nb.njit(cache=True)
def pair_virial(cells, nlist, renewal, zbin, nbins, step, ip, fp):
    """Σ over pair forces of (r_i − r_j) ⊗ f_i (f_i the force on i; K·R²), by z bin.

    Returns W (2, nbins, 3, 3): [0] contact forces, [1] active pulls. Each pair's term is
    split equally between the bins ``zbin`` of its two cells. The draws must be those of
    ``step`` (call after a force evaluation at the current positions, as the step would
    make it); ``per_cell`` pulls are read from ``pull`` as the last evaluation left them.
    """
    pos, _ref, radii, inv_r, ids, _force, _disp2, _status, _wall_fz, pull, _keys = cells
    offsets, neighbors = nlist[0], nlist[1]
    _pstate, pfstate, cstate, _cfstate = renewal
    w = np.zeros((2, nbins, 3, 3))
    seed_h = mix64(np.uint64(ip[IP_SEED]) + _GOLDEN)
    ring = ip[IP_RING]
    scope = ip[IP_SCOPE]
    periodic = ip[IP_PERIODIC] == 1
    box = fp[FP_BOX]
    adhesion = fp[FP_ADHESION]
    law = ip[IP_CONTACT_LAW]
    n = pos.shape[0]
    for i in range(n):
        for k in range(offsets[i], offsets[i + 1]):
            j = np.int64(neighbors[k])
            dx = min_image(pos[j, 0] - pos[i, 0], periodic, box)
            dy = min_image(pos[j, 1] - pos[i, 1], periodic, box)
            dz = min_image(pos[j, 2] - pos[i, 2], periodic, box)
            d2 = dx * dx + dy * dy + dz * dz
            rs = radii[i] + radii[j]
            if d2 >= rs * rs or d2 == 0.0:
                continue
            d = math.sqrt(d2)
            inv_d = 1.0 / d
            nx = dx * inv_d
            ny = dy * inv_d
            nz = dz * inv_d
            delta = rs - d
            fc = contact_force(delta, adhesion, law)
            r = (-dx, -dy, -dz)  # r_i − r_j
            _add_virial(w, 0, zbin[i], zbin[j], r, (fc * nx, fc * ny, fc * nz))
            if scope == 1 and pfstate[k, 0] != 0.0:
                i_lo = ids[i] < ids[j]
                qx, qy, qz = pair_pull(
                    nx, ny, nz, d, inv_d, radii[i], radii[j], inv_r[i], inv_r[j], i_lo,
                    ids[i] if i_lo else ids[j], ids[j] if i_lo else ids[i],
                    pfstate[k, 0], pfstate[k, 1], pfstate[k, 2], pfstate[k, 3],
                    ring, seed_h, step,
                )  # fmt: skip
                sg = 1.0 if i_lo else -1.0
                _add_virial(w, 1, zbin[i], zbin[j], r, (sg * qx, sg * qy, sg * qz))
    if scope == 2:
        for i in range(n):
            p = cstate[i, 0]
            if p < 0:
                continue
            r = (
                -min_image(pos[p, 0] - pos[i, 0], periodic, box),
                -min_image(pos[p, 1] - pos[i, 1], periodic, box),
                -min_image(pos[p, 2] - pos[i, 2], periodic, box),
            )
            q = (pull[i, 0] * FIXED_INV, pull[i, 1] * FIXED_INV, pull[i, 2] * FIXED_INV)
            _add_virial(w, 1, zbin[i], zbin[p], r, q)
    return w


@nb.njit(cache=True)
def contact_energy(pos, radii, offsets, neighbors, adhesion, periodic, box, hertz=False):
    """Σ over contacts of ½δ² − Γδ (Hertz: ⅖δ^{5/2} − Γδ), whose gradient is the contact force."""
    e = 0.0
    n = pos.shape[0]
    for i in range(n):
        for k in range(offsets[i], offsets[i + 1]):
            j = neighbors[k]
            dx = min_image(pos[j, 0] - pos[i, 0], periodic, box)
            dy = min_image(pos[j, 1] - pos[i, 1], periodic, box)
            dz = min_image(pos[j, 2] - pos[i, 2], periodic, box)
            d = math.sqrt(dx * dx + dy * dy + dz * dz)
            delta = radii[i] + radii[j] - d
            if delta > 0.0:
                if hertz:
                    e += 0.4 * delta * delta * math.sqrt(delta) - adhesion * delta
                else:
                    e += 0.5 * delta * delta - adhesion * delta
    return e


@nb.njit(cache=True)
def transpose(offsets, neighbors, n):
    """For every cell j, the cells i < j whose half row holds j, ascending (counting sort)."""
    t_offsets = np.zeros(n + 1, dtype=np.int64)
    for k in range(neighbors.shape[0]):
        t_offsets[neighbors[k] + 1] += 1
    for j in range(n):
        t_offsets[j + 1] += t_offsets[j]
    fill = t_offsets[:-1].copy()
    sources = np.empty(neighbors.shape[0], dtype=np.int32)
    for i in range(n):
        for k in range(offsets[i], offsets[i + 1]):
            j = neighbors[k]
            sources[fill[j]] = i
            fill[j] += 1
    return t_offsets, sources


@nb.njit(cache=True)
def block_layout(offsets, neighbors, t_offsets, t_sources, blocks):
    """Accumulator layout of the blocks: block b covers cells [span[b, 0], span[b, 1]).

    A block's range reaches every cell its pairs touch: the later cells of its half rows
    and, through the transposed list (``per_cell``: a cell's pull acts on any contact),
    the earlier ones. Returns (acc_base, span, cover, size): block b's entry of cell x is
    ``acc_base[b] + x``; the blocks whose range reaches a cell of block b are
    cover[b, 0] .. cover[b, 1].
    """
    nb_ = blocks.shape[0] - 1
    span = np.empty((nb_, 2), dtype=np.int64)
    acc_base = np.empty(nb_, dtype=np.int64)
    cover = np.empty((nb_, 2), dtype=np.int64)
    size = 0
    transposed = t_sources.shape[0] > 0
    for b in range(nb_):
        lo = blocks[b]
        top = blocks[b + 1]
        for k in range(offsets[blocks[b]], offsets[blocks[b + 1]]):
            top = max(top, np.int64(neighbors[k]) + 1)
        if transposed:
            for i in range(blocks[b], blocks[b + 1]):
                if t_offsets[i + 1] > t_offsets[i]:  # sources ascending: the first is least
                    lo = min(lo, np.int64(t_sources[t_offsets[i]]))
        span[b, 0] = lo
        span[b, 1] = top
        acc_base[b] = size - lo
        size += top - lo
    for b in range(nb_):
        first = b
        last = b
        for a in range(nb_):
            if span[a, 0] < blocks[b + 1] and span[a, 1] > blocks[b]:
                first = min(first, a)
                last = max(last, a)
        cover[b, 0] = first
        cover[b, 1] = last
    return acc_base, span, cover, size


@nb.njit(cache=True)
def permute_cells(perm, inv, pos, radii, ids, cstate, cfstate, force):
    """Put the per-cell arrays in the new order ``perm`` (new k holds old perm[k]).

    Serial: a copy of ~10 ns per cell, less than one thread-pool launch (~50 µs) below
    several thousand cells."""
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
            pos2[k, c] = pos[o, c]
            cstate2[k, c] = cstate[o, c]
            force2[k, c] = force[o, c]
        for c in range(cfstate.shape[1]):
            cfstate2[k, c] = cfstate[o, c]
        radii2[k] = radii[o]
        ids2[k] = ids[o]
        p = cstate[o, 0]
        cstate2[k, 0] = inv[p] if p >= 0 else -1
    return pos2, radii2, ids2, cstate2, cfstate2, force2


@nb.njit(cache=True, parallel=True)
def carry_pair_state(old_offsets, old_neighbors, old_state, old_fstate, where, offsets, neighbors):
    """Copy the state of pair slots from an old half list into a new one.

    ``where[x]`` is the index in the old list's numbering of the new list's cell x (or -1
    when it had none). Old rows must be sorted. ``old_state`` (P_old, 3) int64 holds
    (birth step, epoch, next renewal step) and ``old_fstate`` (P_old, 3) float64 the
    cached draw (amplitude, cos, sin). Slots new to the list start with birth -1.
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
            s = lo_ = old_offsets[lo]
            e = old_offsets[lo + 1]
            while s < e:  # binary search of hi in the sorted old row lo
                m = (s + e) // 2
                if old_neighbors[m] < hi:
                    s = m + 1
                else:
                    e = m
            if s < old_offsets[lo + 1] and old_neighbors[s] == hi and s >= lo_:
                for c in range(3):
                    state[k, c] = old_state[s, c]
                for c in range(old_fstate.shape[1]):
                    fstate[k, c] = old_fstate[s, c]
    return state, fstate
