"""Verlet neighbour lists built from a sorted cell list (numba, O(N log N) per build).

A list holds, for every cell i, every j with |r_i - r_j| < R_i + R_j + skin, the row
sorted by j (compressed sparse rows: ``offsets``, ``neighbors``). Sorted rows make the
force sum order canonical (independent of when the list was built), let the pair state
be carried across rebuilds by a merge, and give each slot (i, j) its mirror (j, i).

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
    n = pos.shape[0]
    dims = np.empty(3, dtype=np.int64)
    coords = np.empty((n, 3), dtype=np.int64)
    for a in range(3):
        if periodic:
            nb_ = max(1, int(box // cutoff))
            dims[a] = nb_
            width = box / nb_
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
    """Sort a[lo:hi] in place (rows are short and nearly sorted by bin)."""
    for k in range(lo + 1, hi):
        v = a[k]
        m = k - 1
        while m >= lo and a[m] > v:
            a[m + 1] = a[m]
            m -= 1
        a[m + 1] = v


@nb.njit(cache=True, inline="always")
def _find(a, lo, hi, v):
    """Index of v in the sorted a[lo:hi] (binary search; v must be present)."""
    while lo < hi:
        mid = (lo + hi) >> 1
        if a[mid] < v:
            lo = mid + 1
        else:
            hi = mid
    return lo


@nb.njit(cache=True, inline="always")
def _bin_range(key, dense, bin_start, skeys):
    """Slots [lo, hi) of the sorted cells whose bin keys lie in [key, key + span)."""
    if dense:
        return bin_start[key]
    return np.searchsorted(skeys, key, side="left")


@nb.njit(cache=True, parallel=True)
def _scan_bins(
    pos, radii, skin, periodic, box, coords, dims, skeys, order, bin_start, dense, offsets, out
):
    """Count (``out`` empty) or fill the neighbours of every cell from its 27 bins.

    Bins adjacent along z have consecutive keys, so without periodic wrapping in z the
    three of them are one contiguous range of the sorted cells (9 look-ups, not 27).
    """
    n = pos.shape[0]
    fill = out.shape[0] > 0
    counts = np.zeros(n, dtype=np.int64)
    wrap_z = periodic
    for i in nb.prange(n):
        c = 0
        base = offsets[i] if fill else 0
        for dx in range(-1, 2):
            cx = coords[i, 0] + dx
            if periodic:
                cx %= dims[0]
            elif cx < 0 or cx >= dims[0]:
                continue
            for dy in range(-1, 2):
                cy = coords[i, 1] + dy
                if periodic:
                    cy %= dims[1]
                elif cy < 0 or cy >= dims[1]:
                    continue
                row = (cx * dims[1] + cy) * dims[2]
                for part in range(3 if wrap_z else 1):
                    if wrap_z:
                        cz = (coords[i, 2] + part - 1) % dims[2]
                        k_lo = row + cz
                        k_hi = k_lo + 1
                    else:
                        k_lo = row + max(coords[i, 2] - 1, 0)
                        k_hi = row + min(coords[i, 2] + 1, dims[2] - 1) + 1
                    lo = _bin_range(k_lo, dense, bin_start, skeys)
                    hi = _bin_range(k_hi, dense, bin_start, skeys)
                    for s in range(lo, hi):
                        j = order[s]
                        if j != i and _within(pos, radii, i, j, skin, periodic, box):
                            if fill:
                                out[base + c] = j
                            c += 1
        counts[i] = c
        if fill:
            _insertion_sort(out, base, base + c)
    return counts


@nb.njit(cache=True, parallel=True)
def _scan_all(pos, radii, skin, periodic, box, offsets, out):
    """All-pairs search, for periodic boxes too small for three bins per axis."""
    n = pos.shape[0]
    fill = out.shape[0] > 0
    counts = np.zeros(n, dtype=np.int64)
    for i in nb.prange(n):
        c = 0
        for j in range(n):
            if j != i and _within(pos, radii, i, j, skin, periodic, box):
                if fill:
                    out[offsets[i] + c] = j
                c += 1
        counts[i] = c
    return counts


@nb.njit(cache=True, parallel=True)
def _mirrors(offsets, neighbors):
    mirror = np.full(neighbors.shape[0], -1, dtype=np.int64)
    n = offsets.shape[0] - 1
    for i in nb.prange(n):
        for k in range(offsets[i], offsets[i + 1]):
            j = neighbors[k]
            if j < i:
                mirror[k] = _find(neighbors, offsets[j], offsets[j + 1], i)
    return mirror


def build_neighbor_list(
    pos: np.ndarray, radii: np.ndarray, skin: float, periodic: bool = False, box: float = 0.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Neighbour list of all pairs closer than R_i + R_j + skin.

    Returns
    -------
    offsets : int64 (N + 1,), neighbors : int64 (P,), mirror : int64 (P,)
        Row i is ``neighbors[offsets[i]:offsets[i+1]]``, sorted. ``mirror[k]`` is the slot
        of (j, i) for a slot k = (i, j) with j < i, else -1.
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
    offsets = np.zeros(n + 1, dtype=np.int64)
    empty = np.empty(0, dtype=np.int64)
    use_bins = not periodic or int(box // cutoff) >= 3
    if use_bins:
        coords, dims, keys = _bin_keys(pos, cutoff, periodic, box)
        order = np.argsort(keys, kind="mergesort")
        skeys = keys[order]
        n_bins = int(dims[0] * dims[1] * dims[2])
        dense = n_bins <= 8 * n + 4096
        if dense:  # start of every bin in the sorted order; else binary searches
            bin_start = np.searchsorted(skeys, np.arange(n_bins + 1))
        else:
            bin_start = empty
        args = (pos, radii, skin, periodic, box, coords, dims, skeys, order, bin_start, dense)
        counts = _scan_bins(*args, offsets, empty)
        np.cumsum(counts, out=offsets[1:])
        neighbors = np.empty(offsets[-1], dtype=np.int64)
        _scan_bins(*args, offsets, neighbors)
    else:
        counts = _scan_all(pos, radii, skin, periodic, box, offsets, empty)
        np.cumsum(counts, out=offsets[1:])
        neighbors = np.empty(offsets[-1], dtype=np.int64)
        _scan_all(pos, radii, skin, periodic, box, offsets, neighbors)
    return offsets, neighbors, _mirrors(offsets, neighbors)


@nb.njit(cache=True, parallel=True)
def carry_pair_state(old_offsets, old_neighbors, old_state, old_fstate, offsets, neighbors):
    """Copy the state of slots (i, j), j > i, from an old list into a new one.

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
            if j < i:
                continue
            while a < a_end and old_neighbors[a] < j:
                a += 1
            if a < a_end and old_neighbors[a] == j:
                for c in range(3):
                    state[k, c] = old_state[a, c]
                    fstate[k, c] = old_fstate[a, c]
    return state, fstate
