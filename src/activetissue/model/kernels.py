"""Per-step force kernels and the step loop of the active adhesive sphere model (numba).

One step of the overdamped equation of motion (explicit Euler, dt in τ)

    dr_i/dt = Σ_j F^int_ij + Σ_j F^act_ij,

runs as three compiled passes over cells, each cell writing only its own entries:

1. ``cell_pass`` (``per_cell`` scope only): renew each cell's pull and its partner.
2. ``pair_pass``: for every pair slot (i, j > i) of the half neighbour list, the contact
   and active force on i, and the pair's renewal state. The force on j is its exact
   negative, so momentum is conserved exactly.
3. ``gather_pass``: each cell sums the forces of its pairs (its own slots, and minus
   the slots where it is j), adds wall forces and moves.

Pair forces are summed in 64-bit fixed point (resolution 2⁻⁴⁴ ≈ 5.7e-14 K·R): integer
sums are exact, so a cell's total force does not depend on the order of its pairs, and
a run is bit-identical whatever the number of threads, the neighbour-list layout or
when the list is rebuilt; the total force on the tissue is exactly zero.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from activetissue.model.neighbors import min_image
from activetissue.model.random import (
    STREAM_ANGLE,
    STREAM_PHASE,
    STREAM_PULLER,
    chi3,
    geometric_steps,
    hash_key,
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
IP_WALL_LAW = 6
IP_HERTZ = 7  # contact law: 0 harmonic (δ − Γ), 1 Hertz (δ^{3/2} − Γ)
N_IP = 8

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


@nb.njit(cache=True, inline="always", fastmath={"contract", "arcp"})
def ring_direction(nx, ny, nz, d, inv_d, r_lo, r_hi, inv_r_lo, inv_r_hi, c, s, from_lo):
    """Unit vector from a centre to a point of the pair's contact ring.

    The ring centre lies at a = (d² + R_lo² − R_hi²)/(2d) from r_lo along n, its radius is
    ρ = sqrt(R_lo² − a²); the point is at angle (cos, sin) = (c, s) in a frame (e1, e2)
    that follows n (Duff et al. 2017, continuous except where n_z changes sign). From lo
    the vector is (a n + ρ e)/R_lo, from hi ((a − d) n + ρ e)/R_hi.
    """
    a = (d * d + r_lo * r_lo - r_hi * r_hi) * (0.5 * inv_d)
    rho2 = r_lo * r_lo - a * a
    rho = math.sqrt(rho2) if rho2 > 0.0 else 0.0
    sgn = 1.0 if nz >= 0.0 else -1.0
    aa = -1.0 / (sgn + nz)
    bb = nx * ny * aa
    # q = ρ (c e1 + s e2) with e1 = (1 + sgn nx² aa, sgn bb, −sgn nx), e2 = (bb, sgn + ny² aa, −ny)
    rc = rho * c
    rs = rho * s
    qx = rc * (1.0 + sgn * nx * nx * aa) + rs * bb
    qy = rc * (sgn * bb) + rs * (sgn + ny * ny * aa)
    qz = -(rc * sgn * nx + rs * ny)
    if from_lo:
        along = a
        inv_norm = inv_r_lo if rho2 > 0.0 else 1.0 / max(abs(a), 1e-300)
    else:
        along = a - d
        inv_norm = inv_r_hi if rho2 > 0.0 else 1.0 / max(abs(a - d), 1e-300)
    return (along * nx + qx) * inv_norm, (along * ny + qy) * inv_norm, (along * nz + qz) * inv_norm


@nb.njit(cache=True, inline="always", fastmath={"contract", "arcp"})
def _pull(fx, fy, fz, amp, nx, ny, nz, d, inv_d, r_lo, r_hi, inv_r_lo, inv_r_hi, c, s, from_lo):
    """(fx, fy, fz) + amp · (unit vector from lo's or hi's centre to the ring point)."""
    ax, ay, az = ring_direction(nx, ny, nz, d, inv_d, r_lo, r_hi, inv_r_lo, inv_r_hi, c, s, from_lo)
    return fx + amp * ax, fy + amp * ay, fz + amp * az


@nb.njit(cache=True, inline="always")
def _draw(key, amplitude, signed):
    """Amplitude σξ (signed: its sign says which cell of the pair pulls) and ring angle."""
    amp = amplitude * chi3(key)
    if signed and uniform(key, STREAM_PULLER) >= 0.5:
        amp = -amp
    theta = 2.0 * math.pi * uniform(key, STREAM_ANGLE)
    return amp, math.cos(theta), math.sin(theta)


@nb.njit(cache=True, inline="always")
def _in_contact(pos, radii, i, j, periodic, box):
    dx = min_image(pos[j, 0] - pos[i, 0], periodic, box)
    dy = min_image(pos[j, 1] - pos[i, 1], periodic, box)
    dz = min_image(pos[j, 2] - pos[i, 2], periodic, box)
    rs = radii[i] + radii[j]
    return dx * dx + dy * dy + dz * dz < rs * rs


@nb.njit(cache=True, inline="always")
def _choose_partner(pos, radii, i, j, e, seed, periodic, box, best, best_h):
    if _in_contact(pos, radii, i, j, periodic, box):
        h = hash_key(seed, i, j, e, -2)
        if best < 0 or h < best_h:
            return j, h
    return best, best_h


@nb.njit(cache=True, parallel=True)
def cell_pass(
    pos, radii, offsets, neighbors, t_offsets, t_slots, owner, cstate, cfstate, step, ip, fp
):
    """``per_cell`` scope: renew pulls; drop a pull whose contact has broken.

    cstate[i] = (partner or -1, epoch, next renewal step); cfstate[i] = (σξ, cos, sin).
    At a renewal the partner is the current contact j with the smallest hash of
    (seed, i, j, epoch): uniform over contacts and independent of the list's order.
    """
    n = pos.shape[0]
    seed = ip[IP_SEED]
    periodic = ip[IP_PERIODIC] == 1
    box = fp[FP_BOX]
    for i in nb.prange(n):
        if step >= cstate[i, 2]:
            e = cstate[i, 1] + 1
            key = hash_key(seed, i, -1, e, 0)
            cstate[i, 1] = e
            cstate[i, 2] = step + window_steps(key, step, ip, fp)
            best = -1
            best_h = np.uint64(0)
            for k in range(offsets[i], offsets[i + 1]):
                best, best_h = _choose_partner(
                    pos, radii, i, neighbors[k], e, seed, periodic, box, best, best_h
                )
            for t in range(t_offsets[i], t_offsets[i + 1]):
                best, best_h = _choose_partner(
                    pos, radii, i, owner[t_slots[t]], e, seed, periodic, box, best, best_h
                )
            cstate[i, 0] = best
            amp, c, s = _draw(key, fp[FP_AMPLITUDE], False)
            cfstate[i, 0] = amp
            cfstate[i, 1] = c
            cfstate[i, 2] = s
        else:
            j = cstate[i, 0]
            if j >= 0 and not _in_contact(pos, radii, i, j, periodic, box):
                cstate[i, 0] = -1


@nb.njit(cache=True, parallel=True, fastmath={"contract", "arcp"})
def pair_pass(
    pos,
    radii,
    inv_r,
    offsets,
    neighbors,
    pstate,
    pfstate,
    fslot,
    cstate,
    cfstate,
    status,
    step,
    ip,
    fp,
):
    """Force on i from each pair slot (i, j > i), in fixed point; renew the active draw.

    pstate[k] = (birth step or -1, epoch, next renewal step); pfstate[k] = (±σξ, cos, sin).
    """
    n = pos.shape[0]
    seed = ip[IP_SEED]
    scope = ip[IP_SCOPE]
    periodic = ip[IP_PERIODIC] == 1
    box = fp[FP_BOX]
    adhesion = fp[FP_ADHESION]
    amplitude = fp[FP_AMPLITUDE]
    max_overlap = fp[FP_MAX_OVERLAP]
    hertz = ip[IP_HERTZ] == 1
    for i in nb.prange(n):
        for k in range(offsets[i], offsets[i + 1]):
            j = neighbors[k]
            dx = min_image(pos[j, 0] - pos[i, 0], periodic, box)
            dy = min_image(pos[j, 1] - pos[i, 1], periodic, box)
            dz = min_image(pos[j, 2] - pos[i, 2], periodic, box)
            d2 = dx * dx + dy * dy + dz * dz
            ri = radii[i]
            rj = radii[j]
            rs = ri + rj
            if d2 >= rs * rs:
                pstate[k, 0] = -1
                fslot[k, 0] = 0
                fslot[k, 1] = 0
                fslot[k, 2] = 0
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
            # DMT contact: F on i = −(δ − Γ) n (harmonic) or −(δ^{3/2} − Γ) n (Hertz).
            fc = adhesion - (delta * math.sqrt(delta) if hertz else delta)
            fx = fc * nx
            fy = fc * ny
            fz = fc * nz
            if scope == 1:
                if pstate[k, 0] < 0:
                    pstate[k, 0] = step
                    pstate[k, 1] = 0
                    renew = True
                else:
                    renew = step >= pstate[k, 2]
                    if renew:
                        pstate[k, 1] += 1
                if renew:
                    key = hash_key(seed, i, j, pstate[k, 0], pstate[k, 1])
                    pstate[k, 2] = step + window_steps(key, step, ip, fp)
                    amp, c, s = _draw(key, amplitude, True)
                    pfstate[k, 0] = amp
                    pfstate[k, 1] = c
                    pfstate[k, 2] = s
                # amp > 0: i (lo) pulls, +σξ â_i on i; amp < 0: j (hi) pulls, +σξ â_j on j
                # and its negative on i, which is amp·â_j.
                amp = pfstate[k, 0]
                if amp != 0.0:
                    fx, fy, fz = _pull(
                        fx,
                        fy,
                        fz,
                        amp,
                        nx,
                        ny,
                        nz,
                        d,
                        inv_d,
                        ri,
                        rj,
                        inv_r[i],
                        inv_r[j],
                        pfstate[k, 1],
                        pfstate[k, 2],
                        amp > 0.0,
                    )
            elif scope == 2:
                if cstate[i, 0] == j:  # i pulls j
                    fx, fy, fz = _pull(
                        fx,
                        fy,
                        fz,
                        cfstate[i, 0],
                        nx,
                        ny,
                        nz,
                        d,
                        inv_d,
                        ri,
                        rj,
                        inv_r[i],
                        inv_r[j],
                        cfstate[i, 1],
                        cfstate[i, 2],
                        True,
                    )
                if cstate[j, 0] == i:  # j pulls i: the reaction on i is −σξ â_j
                    fx, fy, fz = _pull(
                        fx,
                        fy,
                        fz,
                        -cfstate[j, 0],
                        nx,
                        ny,
                        nz,
                        d,
                        inv_d,
                        ri,
                        rj,
                        inv_r[i],
                        inv_r[j],
                        cfstate[j, 1],
                        cfstate[j, 2],
                        False,
                    )
            if not (abs(fx) < FIXED_LIMIT and abs(fy) < FIXED_LIMIT and abs(fz) < FIXED_LIMIT):
                status[i] = NON_FINITE
                fx = 0.0
                fy = 0.0
                fz = 0.0
            fslot[k, 0] = np.int64(fx * FIXED_SCALE)
            fslot[k, 1] = np.int64(fy * FIXED_SCALE)
            fslot[k, 2] = np.int64(fz * FIXED_SCALE)


@nb.njit(cache=True, parallel=True)
def gather_pass(
    pos,
    ref_pos,
    radii,
    offsets,
    t_offsets,
    t_slots,
    fslot,
    force,
    disp2,
    status,
    wall_fz,
    ip,
    fp,
    dt,
):
    """Sum each cell's pair forces, add walls, and move by dt·F (dt may be 0)."""
    n = pos.shape[0]
    walls = ip[IP_WALLS] == 1
    law = ip[IP_WALL_LAW]
    max_disp2 = fp[FP_MAX_DISP] * fp[FP_MAX_DISP]
    for i in nb.prange(n):
        sx = np.int64(0)
        sy = np.int64(0)
        sz = np.int64(0)
        for k in range(offsets[i], offsets[i + 1]):
            sx += fslot[k, 0]
            sy += fslot[k, 1]
            sz += fslot[k, 2]
        for t in range(t_offsets[i], t_offsets[i + 1]):
            k = t_slots[t]
            sx -= fslot[k, 0]
            sy -= fslot[k, 1]
            sz -= fslot[k, 2]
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
        force[i, 0] = fx
        force[i, 1] = fy
        force[i, 2] = fz
        mx = dt * fx
        my = dt * fy
        mz = dt * fz
        m2 = mx * mx + my * my + mz * mz
        if not math.isfinite(m2):
            status[i] = NON_FINITE
        elif m2 > max_disp2:
            status[i] = DISPLACEMENT
        pos[i, 0] += mx
        pos[i, 1] += my
        pos[i, 2] += mz
        ex = pos[i, 0] - ref_pos[i, 0]
        ey = pos[i, 1] - ref_pos[i, 1]
        ez = pos[i, 2] - ref_pos[i, 2]
        disp2[i] = ex * ex + ey * ey + ez * ez


@nb.njit(cache=True)
def compute_forces(
    pos,
    ref_pos,
    radii,
    inv_r,
    nlist,
    pstate,
    pfstate,
    fslot,
    cstate,
    cfstate,
    force,
    disp2,
    status,
    wall_fz,
    step,
    ip,
    fp,
    dt,
):
    """One step's passes: forces into ``force``; positions advanced by dt·F.

    ``nlist`` is the half list (offsets, neighbors, t_offsets, t_slots, owner).
    """
    offsets, neighbors, t_offsets, t_slots, owner = nlist
    if ip[IP_SCOPE] == 2:
        cell_pass(
            pos, radii, offsets, neighbors, t_offsets, t_slots, owner, cstate, cfstate, step, ip, fp
        )
    pair_pass(
        pos,
        radii,
        inv_r,
        offsets,
        neighbors,
        pstate,
        pfstate,
        fslot,
        cstate,
        cfstate,
        status,
        step,
        ip,
        fp,
    )
    gather_pass(
        pos,
        ref_pos,
        radii,
        offsets,
        t_offsets,
        t_slots,
        fslot,
        force,
        disp2,
        status,
        wall_fz,
        ip,
        fp,
        dt,
    )


@nb.njit(cache=True)
def run_steps(
    pos,
    ref_pos,
    radii,
    inv_r,
    nlist,
    pstate,
    pfstate,
    fslot,
    cstate,
    cfstate,
    force,
    disp2,
    status,
    wall_fz,
    step0,
    nsteps,
    ip,
    fp,
    wall_log,
):
    """Advance up to ``nsteps`` steps; stop early when the neighbour list must be rebuilt.

    Returns (steps done, status code, index of the offending cell or -1). With walls,
    ``wall_log[t]`` gets (top-wall height, force of the cells on the top wall, on the
    bottom wall), z components, for each step t done (forces at the step's positions).
    """
    n = pos.shape[0]
    dt = fp[FP_DT]
    skin = fp[FP_SKIN]
    walls = ip[IP_WALLS] == 1
    for t in range(nsteps):
        compute_forces(
            pos,
            ref_pos,
            radii,
            inv_r,
            nlist,
            pstate,
            pfstate,
            fslot,
            cstate,
            cfstate,
            force,
            disp2,
            status,
            wall_fz,
            step0 + t,
            ip,
            fp,
            dt,
        )
        # The list stays valid while no pair can have closed by more than the skin:
        # |Δr_i − Δr_j| <= (largest + second largest displacement since the build).
        first = 0.0
        second = 0.0
        for i in range(n):
            if status[i] != OK:
                return t, status[i], i
            if disp2[i] > second:
                if disp2[i] > first:
                    second = first
                    first = disp2[i]
                else:
                    second = disp2[i]
        if walls:
            f_bottom = 0.0
            f_top = 0.0
            for i in range(n):
                f_bottom -= wall_fz[i, 0]
                f_top -= wall_fz[i, 1]
            wall_log[t, 0] = fp[FP_WALL_TOP]
            wall_log[t, 1] = f_top
            wall_log[t, 2] = f_bottom
            z_new = fp[FP_WALL_TOP] - fp[FP_WALL_SPEED] * dt
            fp[FP_WALL_TOP] = max(z_new, fp[FP_WALL_TARGET])
        if math.sqrt(first) + math.sqrt(second) > skin:
            return t + 1, OK, -1
    return nsteps, OK, -1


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
