"""Verlet half neighbour lists built from a binned cell list (numba).

A list holds, for every cell i, every j > i with |r_i - r_j| < R_i + R_j + skin, the
row sorted by j (compressed sparse rows ``offsets``, ``neighbors``), so each pair has one
slot that carries its state across rebuilds (by a merge of sorted rows). The transpose
(``t_offsets``, ``t_slots``: for every j the slots (i, j) with i < j) lets every cell
gather the forces of its pairs without write conflicts.

Cells are binned into cubes of side >= the largest cutoff and the bins are found by
sorting their linear keys, so a free droplet needs no box and a cell that wanders far
away only adds an empty bin, never a huge grid.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from activetissue.errors import SimulationUnstable

_MAX_BINS_PER_AXIS = 1 << 20


@nb.njit(cache=True, inline="always")
def min_image(d: float, periodic: bool, box: float) -> float:
    if periodic:
        return d - box * np.rint(d / box)
    return d


@nb.njit(cache=True)
def _bin_keys(pos, cutoff, periodic, box):
    """Integer bin coordinates (bins >= ``cutoff`` wide), grid dimensions, linear keys."""
    n = pos.shape[0]
    dims = np.empty(3, dtype=np.int64)
    coords = np.empty((n, 3), dtype=np.int64)
    for a in range(3):
        if periodic:
            nb_ = max(1, int(box // cutoff))
            dims[a] = nb_
            width = box / nb_  # >= cutoff
            for i in range(n):
                c = int(math.floor(pos[i, a] / width)) % nb_
                coords[i, a] = c
        else:
            lo = pos[0, a]
            hi = pos[0, a]
            for i in range(n):
                lo = min(lo, pos[i, a])
                hi = max(hi, pos[i, a])
            nb_ = int((hi - lo) // cutoff) + 1
            dims[a] = nb_
            for i in range(n):
                coords[i, a] = int((pos[i, a] - lo) // cutoff)
    keys = np.empty(n, dtype=np.int64)
    for i in range(n):
        keys[i] = (coords[i, 0] * dims[1] + coords[i, 1]) * dims[2] + coords[i, 2]
    return coords, dims, keys


@nb.njit(cache=True, inline="always")
def _within(pos, radii, i, j, skin, periodic, box):
    dx = min_image(pos[j, 0] - pos[i, 0], periodic, box)
    dy = min_image(pos[j, 1] - pos[i, 1], periodic, box)
    dz = min_image(pos[j, 2] - pos[i, 2], periodic, box)
    rc = radii[i] + radii[j] + skin
    return dx * dx + dy * dy + dz * dz < rc * rc


@nb.njit(cache=True, inline="always")
def _insertion_sort(a, lo, hi):
    """Sort a[lo:hi] in place (half rows are short and nearly sorted)."""
    for k in range(lo + 1, hi):
        v = a[k]
        m = k - 1
        while m >= lo and a[m] > v:
            a[m + 1] = a[m]
            m -= 1
        a[m + 1] = v


@nb.njit(cache=True, parallel=True)
def _scan_bins(
    pos, radii, skin, periodic, box, coords, dims, skeys, order, bin_start, dense, reach, buf
):
    """Neighbours of every cell from the bins within ``reach`` bins of its own.

    Bins are at least cutoff / reach wide. Row i is written, sorted, into ``buf[i]`` up to
    its capacity; the full count is returned either way so an overflow can be retried.
    Bins adjacent along z have consecutive keys, so without periodic wrapping in z one
    look-up covers a whole z-column of the stencil.
    """
    n = pos.shape[0]
    cap = buf.shape[1]
    counts = np.zeros(n, dtype=np.int64)
    span = 2 * reach + 1
    for i in nb.prange(n):
        c = 0
        for dx in range(-reach, reach + 1):
            cx = coords[i, 0] + dx
            if periodic:
                cx %= dims[0]
            elif cx < 0 or cx >= dims[0]:
                continue
            for dy in range(-reach, reach + 1):
                cy = coords[i, 1] + dy
                if periodic:
                    cy %= dims[1]
                elif cy < 0 or cy >= dims[1]:
                    continue
                row = (cx * dims[1] + cy) * dims[2]
                for part in range(span if periodic else 1):
                    if periodic:
                        k_lo = row + (coords[i, 2] + part - reach) % dims[2]
                        k_hi = k_lo + 1
                    else:
                        k_lo = row + max(coords[i, 2] - reach, 0)
                        k_hi = row + min(coords[i, 2] + reach, dims[2] - 1) + 1
                    if dense:
                        lo = bin_start[k_lo]
                        hi = bin_start[k_hi]
                    else:
                        lo = np.searchsorted(skeys, k_lo)
                        hi = np.searchsorted(skeys, k_hi)
                    for s in range(lo, hi):
                        j = order[s]
                        if j > i and _within(pos, radii, i, j, skin, periodic, box):
                            if c < cap:
                                buf[i, c] = j
                            c += 1
        counts[i] = c
        if c <= cap:
            _insertion_sort(buf[i], 0, c)
    return counts


@nb.njit(cache=True, parallel=True)
def _scan_all(pos, radii, skin, periodic, box, buf):
    """All-pairs search, for periodic boxes too small for the bin stencil."""
    n = pos.shape[0]
    cap = buf.shape[1]
    counts = np.zeros(n, dtype=np.int64)
    for i in nb.prange(n):
        c = 0
        for j in range(i + 1, n):
            if _within(pos, radii, i, j, skin, periodic, box):
                if c < cap:
                    buf[i, c] = j
                c += 1
        counts[i] = c
    return counts


@nb.njit(cache=True, parallel=True)
def _compact(buf, counts, offsets):
    neighbors = np.empty(offsets[-1], dtype=np.int64)
    for i in nb.prange(counts.shape[0]):
        base = offsets[i]
        for c in range(counts[i]):
            neighbors[base + c] = buf[i, c]
    return neighbors


@nb.njit(cache=True)
def _transpose(offsets, neighbors, n):
    """For every cell j, the slots k = (i, j) of the half list (counting sort, O(P))."""
    t_offsets = np.zeros(n + 1, dtype=np.int64)
    for k in range(neighbors.shape[0]):
        t_offsets[neighbors[k] + 1] += 1
    for j in range(n):
        t_offsets[j + 1] += t_offsets[j]
    fill = t_offsets[:-1].copy()
    t_slots = np.empty(neighbors.shape[0], dtype=np.int64)
    owner = np.empty(neighbors.shape[0], dtype=np.int64)
    for i in range(n):
        for k in range(offsets[i], offsets[i + 1]):
            owner[k] = i
            j = neighbors[k]
            t_slots[fill[j]] = k
            fill[j] += 1
    return t_offsets, t_slots, owner


BIN_REACH = 2  # bins of width cutoff/2, searched ±2: 42 % fewer candidates than ±1


def build_neighbor_list(
    pos: np.ndarray,
    radii: np.ndarray,
    skin: float,
    periodic: bool = False,
    box: float = 0.0,
    capacity: int = 64,
) -> tuple[np.ndarray, ...]:
    """Half neighbour list of all pairs closer than R_i + R_j + skin.

    Parameters
    ----------
    capacity : int
        First guess of the longest row (grown and retried when exceeded).

    Returns
    -------
    offsets : int64 (N + 1,), neighbors : int64 (P,)
        Row i is ``neighbors[offsets[i]:offsets[i+1]]``: the j > i, sorted.
    t_offsets : int64 (N + 1,), t_slots : int64 (P,)
        Row j of the transpose: the slots k whose neighbour is j.
    owner : int64 (P,)
        The cell i of every slot.
    """
    n = pos.shape[0]
    cutoff = 2.0 * float(radii.max()) + skin
    if periodic and box > 0.0 and 2.0 * cutoff > box:
        raise ValueError(f"periodic box {box} too small for cutoff {cutoff}")
    if not periodic:
        extent = pos.max(axis=0) - pos.min(axis=0)
        if not np.all(np.isfinite(extent)):
            raise SimulationUnstable(-1, "non-finite cell position")
        if np.any(extent / cutoff > _MAX_BINS_PER_AXIS):
            raise SimulationUnstable(-1, f"cells spread over {extent.max():.3g} R")
    reach = BIN_REACH
    width = cutoff / reach
    use_bins = not periodic or int(box // width) >= 2 * reach + 1
    if use_bins:
        coords, dims, keys = _bin_keys(pos, width, periodic, box)
        order = np.argsort(keys, kind="mergesort")
        skeys = keys[order]
        n_bins = int(dims[0] * dims[1] * dims[2])
        dense = n_bins <= 8 * n + 4096
        # start of every bin in the sorted order (dense grids); else binary searches
        bin_start = np.searchsorted(skeys, np.arange(n_bins + 1)) if dense else skeys[:0]
    cap = max(int(capacity), 8)
    while True:
        buf = np.empty((n, cap), dtype=np.int64)
        if use_bins:
            counts = _scan_bins(
                pos,
                radii,
                skin,
                periodic,
                box,
                coords,
                dims,
                skeys,
                order,
                bin_start,
                dense,
                reach,
                buf,
            )
        else:
            counts = _scan_all(pos, radii, skin, periodic, box, buf)
        longest = int(counts.max()) if n else 0
        if longest <= cap:
            break
        cap = longest + 8
    offsets = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    neighbors = _compact(buf, counts, offsets)
    t_offsets, t_slots, owner = _transpose(offsets, neighbors, n)
    return offsets, neighbors, t_offsets, t_slots, owner


@nb.njit(cache=True, parallel=True)
def carry_pair_state(old_offsets, old_neighbors, old_state, old_fstate, offsets, neighbors):
    """Copy the state of pair slots (i, j) from an old half list into a new one.

    ``old_state`` (P_old, 3) int64 holds (birth step, epoch, next renewal step) and
    ``old_fstate`` (P_old, 3) float64 the cached draw (amplitude, cos, sin). Slots new to
    the list start with birth -1 (not in contact).
    """
    n = offsets.shape[0] - 1
    state = np.empty((neighbors.shape[0], 3), dtype=np.int64)
    fstate = np.zeros((neighbors.shape[0], 3))
    for i in nb.prange(n):
        a = old_offsets[i]
        a_end = old_offsets[i + 1]
        for k in range(offsets[i], offsets[i + 1]):
            j = neighbors[k]
            state[k, 0] = -1
            state[k, 1] = 0
            state[k, 2] = 0
            while a < a_end and old_neighbors[a] < j:
                a += 1
            if a < a_end and old_neighbors[a] == j:
                for c in range(3):
                    state[k, c] = old_state[a, c]
                    fstate[k, c] = old_fstate[a, c]
    return state, fstate
