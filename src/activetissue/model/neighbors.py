"""Spatial order and Verlet half neighbour lists from a binned cell list (numba).

At every rebuild the cells are put in the order of their bins (a counting sort of the
bins' linear keys, stable, so cells of one bin keep their previous order). The engine
keeps its per-cell arrays in that order, so neighbours are near in memory, and the
half list of pairs (i, j > i) falls out of a half stencil: for a free droplet, every
bin after one's own in key order holds only cells after it, so each row is a few
contiguous runs of the sorted cells and comes out sorted without a sort.

A list holds, for every cell i, every j > i with |r_i − r_j| < R_i + R_j + skin, as
compressed sparse rows (``offsets`` int64, ``neighbors`` int32). Periodic boxes wrap
the stencil; there rows are sorted explicitly.

Bins are cubes of side >= cutoff / ``BIN_REACH``; a grid with more bins than
``8 N + 4096`` (a cell far away from the rest) is searched by binary search on the
sorted keys instead of a dense table, so a far-flung cell only adds an empty bin.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from activetissue.errors import SimulationUnstable

_MAX_BINS_PER_AXIS = 1 << 20
# Bins of width cutoff, searched ±1: 1.7× the candidates of ±2 bins of half the width, but
# in 5 runs per cell instead of 13, which costs less (a rebuild 3.5 → 3.0 ms at 8,000 cells).
BIN_REACH = 1


@nb.njit(cache=True, inline="always")
def min_image(d: float, periodic: bool, box: float) -> float:
    if periodic:
        return d - box * np.rint(d / box)
    return d


@nb.njit(cache=True)
def bin_keys(pos, width, periodic, box):
    """Bin coordinates packed into linear keys, and the grid's dimensions."""
    n = pos.shape[0]
    dims = np.empty(3, dtype=np.int64)
    lo = np.zeros(3)
    w = np.empty(3)
    for a in range(3):
        if periodic:
            nb_ = max(1, int(box // width))
            dims[a] = nb_
            w[a] = box / nb_  # >= width
        else:
            mn = pos[0, a]
            mx = pos[0, a]
            for i in range(n):
                mn = min(mn, pos[i, a])
                mx = max(mx, pos[i, a])
            lo[a] = mn
            dims[a] = int((mx - mn) // width) + 1
            w[a] = width
    keys = np.empty(n, dtype=np.int64)
    for i in range(n):
        k = 0
        for a in range(3):
            if periodic:
                c = int(math.floor(pos[i, a] / w[a])) % dims[a]
            else:
                c = int((pos[i, a] - lo[a]) // w[a])
                c = min(c, dims[a] - 1)
            k = k * dims[a] + c
        keys[i] = k
    return keys, dims


@nb.njit(cache=True)
def counting_order(keys, n_bins):
    """Stable counting sort of ``keys`` (all < n_bins): the order and every bin's start."""
    n = keys.shape[0]
    start = np.zeros(n_bins + 1, dtype=np.int64)
    for i in range(n):
        start[keys[i] + 1] += 1
    for b in range(n_bins):
        start[b + 1] += start[b]
    fill = start[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    for i in range(n):
        k = keys[i]
        order[fill[k]] = i
        fill[k] += 1
    return order, start


def spatial_order(
    pos: np.ndarray, cutoff: float, periodic: bool, box: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """Order of the cells by bin, their sorted keys, the grid and whether it is dense.

    Returns (order, sorted keys, dims, bin_start) where ``bin_start`` is the dense table
    of bin starts in the sorted order or an empty array (search ``skeys`` instead).
    """
    keys, dims = bin_keys(pos, cutoff / BIN_REACH, periodic, box)
    n_bins = int(dims[0] * dims[1] * dims[2])
    n = pos.shape[0]
    if n_bins <= 8 * n + 4096:
        order, start = counting_order(keys, n_bins)
    else:
        order = np.argsort(keys, kind="stable")
        start = np.zeros(0, dtype=np.int64)
    return order, keys[order], dims, start


@nb.njit(cache=True, inline="always")
def _within(pos, radii, i, j, skin, periodic, box):
    dx = min_image(pos[j, 0] - pos[i, 0], periodic, box)
    dy = min_image(pos[j, 1] - pos[i, 1], periodic, box)
    dz = min_image(pos[j, 2] - pos[i, 2], periodic, box)
    rc = radii[i] + radii[j] + skin
    return dx * dx + dy * dy + dz * dz < rc * rc


@nb.njit(cache=True, inline="always")
def _insertion_sort(a, lo, hi):
    for k in range(lo + 1, hi):
        v = a[k]
        m = k - 1
        while m >= lo and a[m] > v:
            a[m + 1] = a[m]
            m -= 1
        a[m + 1] = v


@nb.njit(cache=True, inline="always")
def _bin_range(skeys, start, dense, k_lo, k_hi):
    """Range of sorted cells in bins [k_lo, k_hi)."""
    if dense:
        return start[k_lo], start[k_hi]
    return np.searchsorted(skeys, k_lo), np.searchsorted(skeys, k_hi)


@nb.njit(cache=True)
def _scan_free_rows(pos, radii, skin, grid, buf, counts, i0, i1):
    """Half rows of sorted cells i0 <= i < i1 in a free domain, from the half stencil.

    ``grid`` is (skeys, dims, start, dense, reach): the sorted keys, the grid, the dense
    table of bin starts (if ``dense``) and the stencil's reach in bins. ``pos`` is in bin
    order (``skeys`` its keys). The bins after a cell's own in key
    order are, in order: the rest of its z-column run (dx = dy = 0), the runs with
    dx = 0 and dy > 0, and those with dx > 0; each run is a contiguous range of cells
    with larger index, and the runs come in increasing order, so rows are sorted.
    """
    skeys, dims, start, dense, reach = grid
    cap = buf.shape[1] - 1  # the last column takes the writes past the capacity
    nz = dims[2]
    ny = dims[1]
    nx = dims[0]
    for i in range(i0, i1):
        key = skeys[i]
        cz = key % nz
        cy = (key // nz) % ny
        cx = key // (nz * ny)
        z_lo = max(cz - reach, 0)
        z_hi = min(cz + reach, nz - 1) + 1
        xi = pos[i, 0]
        yi = pos[i, 1]
        zi = pos[i, 2]
        ri = radii[i] + skin
        c = 0
        for dx in range(0, reach + 1):
            x = cx + dx
            if x >= nx:
                break
            for dy in range(-reach if dx > 0 else 0, reach + 1):
                y = cy + dy
                if y < 0 or y >= ny:
                    continue
                row = (x * ny + y) * nz
                lo, hi = _bin_range(skeys, start, dense, row + z_lo, row + z_hi)
                if dx == 0 and dy == 0:
                    lo = i + 1
                for j in range(lo, hi):  # branch-free: half the candidates are out
                    ex = pos[j, 0] - xi
                    ey = pos[j, 1] - yi
                    ez = pos[j, 2] - zi
                    rc = ri + radii[j]
                    buf[i, min(c, cap)] = j
                    c += np.int64(ex * ex + ey * ey + ez * ez < rc * rc)
        counts[i] = c


@nb.njit(cache=True, parallel=True)
def _scan_free(pos, radii, skin, grid, buf, counts, nblocks):
    """:func:`_scan_free_rows` over ``nblocks`` blocks of cells in parallel."""
    n = pos.shape[0]
    per = (n + nblocks - 1) // nblocks
    for b in nb.prange(nblocks):
        i0 = min(n, b * per)
        i1 = min(n, (b + 1) * per)
        _scan_free_rows(pos, radii, skin, grid, buf, counts, i0, i1)


@nb.njit(cache=True, parallel=True)
def _scan_periodic(pos, radii, skin, box, grid, buf):
    """Half rows in a periodic box (full stencil, wrapped; j > i kept, rows sorted);
    ``grid`` as for :func:`_scan_free_rows`."""
    skeys, dims, start, dense, reach = grid
    n = pos.shape[0]
    cap = buf.shape[1] - 1
    counts = np.zeros(n, dtype=np.int64)
    nz = dims[2]
    ny = dims[1]
    nx = dims[0]
    for i in nb.prange(n):
        key = skeys[i]
        cz = key % nz
        cy = (key // nz) % ny
        cx = key // (nz * ny)
        c = 0
        for dx in range(-reach, reach + 1):
            x = (cx + dx) % nx
            for dy in range(-reach, reach + 1):
                y = (cy + dy) % ny
                row = (x * ny + y) * nz
                for dz in range(-reach, reach + 1):
                    k = row + (cz + dz) % nz
                    lo, hi = _bin_range(skeys, start, dense, k, k + 1)
                    for j in range(max(lo, i + 1), hi):
                        if _within(pos, radii, i, j, skin, True, box):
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
    cap = buf.shape[1] - 1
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


@nb.njit(cache=True)
def _compact(buf, counts, offsets):
    neighbors = np.empty(offsets[-1], dtype=np.int32)
    for i in range(counts.shape[0]):
        base = offsets[i]
        for c in range(counts[i]):
            neighbors[base + c] = buf[i, c]
    return neighbors


def build_half_list(
    pos: np.ndarray,
    radii: np.ndarray,
    skin: float,
    periodic: bool,
    box: float,
    sorted_bins: tuple | None,
    capacity: int = 32,
    nblocks: int = 1,
) -> tuple[np.ndarray, np.ndarray]:
    """Half list (offsets int64, neighbors int32) of cells already in bin order.

    ``sorted_bins`` is (sorted keys, dims, bin_start) from :func:`spatial_order` for the
    same positions, or None for the all-pairs search (periodic boxes too small for bins).
    """
    n = pos.shape[0]
    cap = max(int(capacity), 8)
    while True:
        buf = np.empty((n, cap + 1), dtype=np.int32)
        if sorted_bins is None:
            counts = _scan_all(pos, radii, skin, periodic, box, buf)
        else:
            skeys, dims, start = sorted_bins
            grid = (skeys, dims, start, start.shape[0] > 0, BIN_REACH)
            if periodic:
                counts = _scan_periodic(pos, radii, skin, box, grid, buf)
            else:
                counts = np.empty(n, dtype=np.int64)
                if nblocks == 1:  # no thread-pool launch (and a tighter loop than prange's)
                    _scan_free_rows(pos, radii, skin, grid, buf, counts, 0, n)
                else:
                    _scan_free(pos, radii, skin, grid, buf, counts, nblocks)
        longest = int(counts.max()) if n else 0
        if longest <= cap:
            break
        cap = longest + 8
    offsets = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    return offsets, _compact(buf, counts, offsets)


@nb.njit(cache=True)
def _extent(pos):
    """Largest minus smallest coordinate along each axis (non-finite if any is)."""
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    bad = False
    for i in range(pos.shape[0]):
        for a in range(3):
            v = pos[i, a]
            bad |= not math.isfinite(v)
            lo[a] = min(lo[a], v)
            hi[a] = max(hi[a], v)
    if bad:
        hi[:] = np.nan
    return hi - lo


def check_extent(pos: np.ndarray, cutoff: float, periodic: bool, box: float) -> bool:
    """Validate the domain; True when the bin stencil can be used."""
    if periodic and box > 0.0 and 2.0 * cutoff > box:
        raise ValueError(f"periodic box {box} too small for cutoff {cutoff}")
    if not periodic:
        extent = _extent(pos)
        if not np.all(np.isfinite(extent)):
            raise SimulationUnstable(-1, "non-finite cell position")
        if np.any(extent / cutoff > _MAX_BINS_PER_AXIS):
            raise SimulationUnstable(-1, f"cells spread over {extent.max():.3g} R")
        return True
    return int(box // (cutoff / BIN_REACH)) >= 2 * BIN_REACH + 1


def build_neighbor_list(
    pos: np.ndarray,
    radii: np.ndarray,
    skin: float,
    periodic: bool = False,
    box: float = 0.0,
    capacity: int = 32,
) -> tuple[np.ndarray, np.ndarray]:
    """Half list of all pairs closer than R_i + R_j + skin, for cells in any order.

    Returns (offsets int64 (N + 1,), neighbors int64 (P,)): row i is
    ``neighbors[offsets[i]:offsets[i + 1]]``, the j > i, sorted. (The engine builds its
    lists on cells it has sorted itself; this is the same search for a caller's order.)
    """
    n = pos.shape[0]
    cutoff = 2.0 * float(radii.max()) + skin
    use_bins = check_extent(pos, cutoff, periodic, box)
    if use_bins:
        order, skeys, dims, start = spatial_order(pos, cutoff, periodic, box)
        off_s, nb_s = build_half_list(
            pos[order], radii[order], skin, periodic, box, (skeys, dims, start), capacity
        )
    else:
        order = np.arange(n)
        off_s, nb_s = build_half_list(pos, radii, skin, periodic, box, None, capacity)
    # back to the caller's order: every pair (min, max) of original indices
    i_s = np.repeat(np.arange(n), np.diff(off_s))
    a = order[i_s]
    b = order[nb_s.astype(np.int64)]
    lo = np.minimum(a, b)
    hi = np.maximum(a, b)
    idx = np.lexsort((hi, lo))
    offsets = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(lo, minlength=n), out=offsets[1:])
    return offsets, hi[idx]
