"""Spatial order and full Verlet neighbour lists from a binned cell list (numba).

At every rebuild the cells are put in the order of their bins (a counting sort of the
bins' linear keys, stable, so cells of one bin keep their previous order). The engine
keeps its per-cell arrays in that order, so neighbours are near in memory, and every
cell's row of the list falls out of the 3 × 3 × 3 bins around its own: in key order the
bins of one (x, y) column are contiguous, so a row is nine contiguous runs of the sorted
cells, visited in increasing order, and comes out sorted without a sort.

A list holds, for every cell i, every j ≠ i with |r_i − r_j| < R_i + R_j + skin (a
**full** list: each pair in both its cells' rows, so that each row can be summed by its
own cell), as compressed sparse rows (``offsets`` uint64, ``neighbors`` uint32; unsigned,
so that the kernels' indexing needs no test for negative indices). Periodic boxes wrap
the stencil; there rows are sorted explicitly.

Bins are cubes of side >= cutoff; a grid with more bins than ``8 N + 4096`` (a cell far
away from the rest) is searched by binary search on the sorted keys instead of a dense
table, so a far-flung cell only adds an empty bin. Positions are (3, N) arrays.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from llvmlite import ir
from numba.core import types
from numba.extending import intrinsic

from activetissue.errors import SimulationUnstable

_MAX_BINS_PER_AXIS = 1 << 20
# A bin is a little wider than the cutoff, so that rounding in a bin's coordinate cannot
# put two cells within the cutoff two bins apart.
_WIDTH_MARGIN = 1.0 + 1e-9


@nb.njit(cache=True, error_model="numpy")
def bin_keys(pos, width, periodic, box):
    """Bin coordinates packed into linear keys (x-major, z fastest), and the grid's
    dimensions; ``pos`` is (3, N)."""
    n = pos.shape[1]
    dims = np.empty(3, dtype=np.int64)
    lo = np.zeros(3)
    inv_w = np.empty(3)
    for a in range(3):
        if periodic:
            nb_ = max(1, int(box // width))
            dims[a] = nb_
            inv_w[a] = nb_ / box  # bins of side box / nb_ >= width
        else:
            mn = pos[a, 0]
            mx = pos[a, 0]
            for i in range(n):
                mn = min(mn, pos[a, i])
                mx = max(mx, pos[a, i])
            lo[a] = mn
            inv_w[a] = 1.0 / width
            dims[a] = int((mx - mn) * inv_w[a]) + 1
    keys = np.empty(n, dtype=np.int64)
    for i in range(n):
        k = 0
        for a in range(3):
            if periodic:
                c = int(math.floor(pos[a, i] * inv_w[a])) % dims[a]
            else:
                c = min(int((pos[a, i] - lo[a]) * inv_w[a]), dims[a] - 1)
            k = k * dims[a] + c
        keys[i] = k
    return keys, dims


@nb.njit(cache=True, error_model="numpy")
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
) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Order of the cells by bin, and the grid for :func:`build_full_list`.

    ``pos`` is (3, N). Returns (order, (sorted keys, dims, bin_start)) where ``bin_start``
    is the dense table of bin starts in the sorted order or an empty array (search the
    sorted keys instead).
    """
    keys, dims = bin_keys(pos, cutoff * _WIDTH_MARGIN, periodic, box)
    n_bins = int(dims[0] * dims[1] * dims[2])
    n = pos.shape[1]
    if n_bins <= 8 * n + 4096:
        order, start = counting_order(keys, n_bins)
    else:
        order = np.argsort(keys, kind="stable")
        start = np.zeros(0, dtype=np.int64)
    return order, (keys[order], dims, start)


@nb.njit(cache=True, error_model="numpy", inline="always")
def _within(pos, radii, i, j, skin, periodic, box):
    dx = pos[0, j] - pos[0, i]
    dy = pos[1, j] - pos[1, i]
    dz = pos[2, j] - pos[2, i]
    if periodic:
        dx -= box * np.rint(dx / box)
        dy -= box * np.rint(dy / box)
        dz -= box * np.rint(dz / box)
    rc = radii[i] + radii[j] + skin
    return dx * dx + dy * dy + dz * dz < rc * rc


@nb.njit(cache=True, error_model="numpy", inline="always")
def _insertion_sort(a, lo, hi):
    for k in range(lo + 1, hi):
        v = a[k]
        m = k - 1
        while m >= lo and a[m] > v:
            a[m + 1] = a[m]
            m -= 1
        a[m + 1] = v


@nb.njit(cache=True, error_model="numpy", inline="always")
def _bin_range(skeys, start, dense, k_lo, k_hi):
    """Range of sorted cells in bins [k_lo, k_hi)."""
    if dense:
        return start[k_lo], start[k_hi]
    return np.searchsorted(skeys, k_lo), np.searchsorted(skeys, k_hi)


@intrinsic
def trailing_zeros(typingctx, x):
    """The index of the lowest set bit of a non-zero uint64 (one instruction)."""
    sig = types.uint64(types.uint64)

    def codegen(context, builder, signature, args):
        i64 = ir.IntType(64)
        fn = builder.module.declare_intrinsic(
            "llvm.cttz", [i64], ir.FunctionType(i64, [i64, ir.IntType(1)])
        )
        return builder.call(fn, [args[0], ir.Constant(ir.IntType(1), 1)])

    return sig, codegen


@nb.njit(cache=True, error_model="numpy", inline="always")
def _scan_run(pos, radii, xi, yi, zi, ri, buf, i, lo, hi, c):
    """Append to row i of ``buf`` (from its c-th entry) the cells lo .. hi − 1 within reach
    of (xi, yi, zi) (``ri``: its radius plus the skin); returns the new count, which may
    exceed the buffer's width (those entries are not written).

    The distance tests of up to 64 cells go into a bit mask in one loop that the compiler
    vectorises (contiguous cells: no gathers); then only the set bits are written."""
    cap = buf.shape[1]
    start = np.uint64(lo)
    end = np.uint64(hi)
    while start < end:
        stop = min(end, start + np.uint64(64))
        bits = np.uint64(0)
        for j in range(start, stop):
            ex = pos[0, j] - xi
            ey = pos[1, j] - yi
            ez = pos[2, j] - zi
            rc = ri + radii[j]
            bits |= np.uint64(ex * ex + ey * ey + ez * ez < rc * rc) << (j - start)
        while bits:
            if c < cap:
                buf[i, c] = start + trailing_zeros(bits)
            c += 1
            bits &= bits - np.uint64(1)
        start = stop
    return c


@nb.njit(cache=True, error_model="numpy", inline="always")
def _scan_half_rows(pos, radii, skin, skeys, dims, start, dense, buf, counts, i0, i1):
    """Half rows (j > i) of sorted cells i0 <= i < i1 in a free domain, into ``buf``.

    ``skeys``, ``dims``, ``start``, ``dense``: the grid (:func:`_scan_free_rows`); ``pos``
    is in bin order (``skeys`` its keys). In key
    order the bins after a cell's own are, in order: the rest of its z-column run
    (dx = dy = 0), the runs with dx = 0 and dy > 0, and those with dx > 0; each run is a
    contiguous range of cells with larger index, and the runs come in increasing order,
    so rows are sorted. Row i takes ``buf[i, :counts[i]]``; a row longer than the buffer
    is counted in full and written in part (the caller retries with a wider buffer).
    Half rows test each pair once; :func:`_mirror` makes the full list. ``dense`` is a
    constant in each caller's copy.
    """
    nz = dims[2]
    ny = dims[1]
    nx = dims[0]
    plane = nz * ny
    for i in range(i0, i1):
        key = skeys[i]
        cx = key // plane
        rest = key - cx * plane
        cy = rest // nz
        cz = rest - cy * nz
        z_lo = max(cz - 1, 0)
        z_hi = min(cz + 1, nz - 1) + 1
        xi = pos[0, i]
        yi = pos[1, i]
        zi = pos[2, i]
        ri = radii[i] + skin
        c = 0
        for dx in range(0, 2):
            x = cx + dx
            if x >= nx:
                break
            for dy in range(-1 if dx > 0 else 0, 2):
                y = cy + dy
                if y < 0 or y >= ny:
                    continue
                b = (x * ny + y) * nz
                lo, hi = _bin_range(skeys, start, dense, b + z_lo, b + z_hi)
                if dx == 0 and dy == 0:
                    lo = i + 1
                c = _scan_run(pos, radii, xi, yi, zi, ri, buf, i, lo, hi, c)
        counts[i] = c


@nb.njit(cache=True, error_model="numpy")
def _scan_free_rows(pos, radii, skin, grid, buf, counts, i0, i1):
    """:func:`_scan_half_rows` of cells i0 <= i < i1. ``grid`` is (skeys, dims, start,
    dense): the sorted keys, the grid and the dense table of bin starts (if ``dense``;
    else the sorted keys are searched)."""
    skeys, dims, start, dense = grid
    if dense:
        _scan_half_rows(pos, radii, skin, skeys, dims, start, True, buf, counts, i0, i1)
    else:
        _scan_half_rows(pos, radii, skin, skeys, dims, start, False, buf, counts, i0, i1)


@nb.njit(cache=True, error_model="numpy", parallel=True)
def _scan_free(pos, radii, skin, grid, buf, counts, nblocks):
    """:func:`_scan_free_rows` over ``nblocks`` blocks of cells in parallel."""
    n = pos.shape[1]
    per = (n + nblocks - 1) // nblocks
    for b in nb.prange(nblocks):
        i0 = min(n, b * per)
        i1 = min(n, (b + 1) * per)
        _scan_free_rows(pos, radii, skin, grid, buf, counts, i0, i1)


@nb.njit(cache=True, error_model="numpy")
def _mirror(buf, counts):
    """The full list of the half rows ``buf[i, :counts[i]]`` (j > i): row j is the i < j
    whose half row holds j, ascending, then its own half row, so rows stay sorted."""
    n = counts.shape[0]
    incoming = np.zeros(n, dtype=np.int64)
    for i in range(n):
        for q in range(counts[i]):
            incoming[buf[i, q]] += 1
    offsets = np.empty(n + 1, dtype=np.uint64)
    offsets[0] = 0
    fill = np.empty(n, dtype=np.int64)
    total = 0
    for i in range(n):
        fill[i] = total
        total += incoming[i] + counts[i]
        offsets[i + 1] = total
    neighbors = np.empty(total, dtype=np.uint32)
    for i in range(n):
        own = fill[i]  # the rows before i's have filled its first part, in ascending order
        for q in range(counts[i]):
            j = buf[i, q]
            neighbors[own + q] = j
            neighbors[fill[j]] = i
            fill[j] += 1
    return offsets, neighbors


@nb.njit(cache=True, error_model="numpy")
def _scan_periodic_rows(pos, radii, skin, box, grid, buf, counts, i0, i1):
    """Full rows of cells i0 <= i < i1 in a periodic box (the 27 bins around a cell,
    wrapped; rows sorted); ``grid`` as for :func:`_scan_free_rows`. The box holds at
    least three bins a side (:func:`check_extent`), so no bin is visited twice."""
    skeys, dims, start, dense = grid
    cap = buf.shape[1] - 1
    nz = dims[2]
    ny = dims[1]
    nx = dims[0]
    for i in range(i0, i1):
        key = skeys[i]
        cz = key % nz
        cy = (key // nz) % ny
        cx = key // (nz * ny)
        c = 0
        for dx in range(-1, 2):
            x = (cx + dx) % nx
            for dy in range(-1, 2):
                y = (cy + dy) % ny
                row = (x * ny + y) * nz
                for dz in range(-1, 2):
                    k = row + (cz + dz) % nz
                    lo, hi = _bin_range(skeys, start, dense, k, k + 1)
                    for j in range(lo, hi):
                        if j != i and _within(pos, radii, i, j, skin, True, box):
                            if c < cap:
                                buf[i, c] = j
                            c += 1
        counts[i] = c
        if c <= cap:
            _insertion_sort(buf[i], 0, c)


@nb.njit(cache=True, error_model="numpy", parallel=True)
def _scan_periodic(pos, radii, skin, box, grid, buf, counts, nblocks):
    """:func:`_scan_periodic_rows` over ``nblocks`` blocks of cells in parallel."""
    n = pos.shape[1]
    per = (n + nblocks - 1) // nblocks
    for b in nb.prange(nblocks):
        i0 = min(n, b * per)
        i1 = min(n, (b + 1) * per)
        _scan_periodic_rows(pos, radii, skin, box, grid, buf, counts, i0, i1)


@nb.njit(cache=True, error_model="numpy", parallel=True)
def _scan_all(pos, radii, skin, periodic, box, buf):
    """All-pairs search, for periodic boxes too small for the bin stencil."""
    n = pos.shape[1]
    cap = buf.shape[1] - 1
    counts = np.zeros(n, dtype=np.int64)
    for i in nb.prange(n):
        c = 0
        for j in range(n):
            if j != i and _within(pos, radii, i, j, skin, periodic, box):
                if c < cap:
                    buf[i, c] = j
                c += 1
        counts[i] = c
    return counts


@nb.njit(cache=True, error_model="numpy")
def _compact(buf, counts, offsets):
    neighbors = np.empty(offsets[-1], dtype=np.uint32)
    for i in range(counts.shape[0]):
        base = offsets[i]
        for c in range(counts[i]):
            neighbors[base + c] = buf[i, c]
    return neighbors


def build_full_list(
    pos: np.ndarray,
    radii: np.ndarray,
    skin: float,
    periodic: bool,
    box: float,
    grid: tuple | None,
    capacity: int = 48,
    nblocks: int = 1,
) -> tuple[np.ndarray, np.ndarray]:
    """Full list (offsets uint64, neighbors uint32, rows sorted) of cells in bin order.

    ``pos`` is (3, N). ``grid`` is the second item of :func:`spatial_order` for the same
    positions, or None for the all-pairs search (periodic boxes too small for bins).
    In a free domain each pair is tested once, in the half stencil, and the half rows are
    mirrored into full ones; in a periodic box each row is searched whole. ``nblocks`` > 1:
    on numba's threads.
    """
    n = pos.shape[1]
    cap = max(int(capacity), 8)
    while True:
        if grid is not None and not periodic:
            buf = np.empty((n, cap), dtype=np.uint32)
            skeys, dims, start = grid
            g = (skeys, dims, start, start.shape[0] > 0)
            counts = np.empty(n, dtype=np.int64)
            if nblocks == 1:  # no thread-pool launch
                _scan_free_rows(pos, radii, skin, g, buf, counts, 0, n)
            else:
                _scan_free(pos, radii, skin, g, buf, counts, nblocks)
            if n == 0 or int(counts.max()) <= cap:
                return _mirror(buf, counts)
            cap = int(counts.max()) + 8
            continue
        buf = np.empty((n, cap + 1), dtype=np.int32)
        if grid is None:
            counts = _scan_all(pos, radii, skin, periodic, box, buf)
        else:
            skeys, dims, start = grid
            g = (skeys, dims, start, start.shape[0] > 0)
            counts = np.zeros(n, dtype=np.int64)
            if nblocks == 1:  # no thread-pool launch
                _scan_periodic_rows(pos, radii, skin, box, g, buf, counts, 0, n)
            else:
                _scan_periodic(pos, radii, skin, box, g, buf, counts, nblocks)
        longest = int(counts.max()) if n else 0
        if longest <= cap:
            break
        cap = longest + 8
    offsets = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    return offsets.astype(np.uint64), _compact(buf, counts, offsets)


@nb.njit(cache=True, error_model="numpy")
def _extent(pos):
    """Largest minus smallest coordinate along each axis (non-finite if any is)."""
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    bad = False
    for a in range(3):
        for i in range(pos.shape[1]):
            v = pos[a, i]
            bad |= not math.isfinite(v)
            lo[a] = min(lo[a], v)
            hi[a] = max(hi[a], v)
    if bad:
        hi[:] = np.nan
    return hi - lo


def check_extent(pos: np.ndarray, cutoff: float, periodic: bool, box: float) -> bool:
    """Validate the domain of (3, N) positions; True when the bin stencil can be used."""
    if periodic and box > 0.0 and 2.0 * cutoff > box:
        raise ValueError(f"periodic box {box} too small for cutoff {cutoff}")
    if not periodic:
        extent = _extent(pos)
        if not np.all(np.isfinite(extent)):
            raise SimulationUnstable(-1, "non-finite cell position")
        if np.any(extent / cutoff > _MAX_BINS_PER_AXIS):
            raise SimulationUnstable(-1, f"cells spread over {extent.max():.3g} R")
        return True
    return int(box // (cutoff * _WIDTH_MARGIN)) >= 3


def full_list_any_order(
    pos: np.ndarray, radii: np.ndarray, skin: float, periodic: bool = False, box: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """Full list (offsets uint64, neighbors uint32, rows sorted) of (3, N) cells in any order.

    The same search as :func:`build_full_list`, run on a sorted copy and mapped back.
    """
    n = pos.shape[1]
    cutoff = 2.0 * float(radii.max()) + skin
    if check_extent(pos, cutoff, periodic, box):
        order, grid = spatial_order(pos, cutoff, periodic, box)
        off_s, nb_s = build_full_list(
            np.ascontiguousarray(pos[:, order]), radii[order], skin, periodic, box, grid
        )
    else:
        order = np.arange(n)
        off_s, nb_s = build_full_list(pos, radii, skin, periodic, box, None)
    a = order[np.repeat(np.arange(n), np.diff(off_s.astype(np.int64)))]
    b = order[nb_s.astype(np.int64)]
    idx = np.lexsort((b, a))
    offsets = np.zeros(n + 1, dtype=np.uint64)
    np.cumsum(np.bincount(a, minlength=n), out=offsets[1:])
    return offsets, b[idx].astype(np.uint32)


def build_neighbor_list(
    pos: np.ndarray,
    radii: np.ndarray,
    skin: float,
    periodic: bool = False,
    box: float = 0.0,
    capacity: int = 32,
) -> tuple[np.ndarray, np.ndarray]:
    """Half list of all pairs closer than R_i + R_j + skin, for (N, 3) cells in any order.

    Returns (offsets int64 (N + 1,), neighbors int64 (P,)): row i is
    ``neighbors[offsets[i]:offsets[i + 1]]``, the j > i, sorted. (The engine keeps full
    lists of cells it has sorted itself; this is the same search for a caller.)
    """
    del capacity  # rows grow as needed
    n = pos.shape[0]
    offsets, neighbors = full_list_any_order(
        np.ascontiguousarray(np.asarray(pos, dtype=np.float64).T), radii, skin, periodic, box
    )
    i = np.repeat(np.arange(n), np.diff(offsets.astype(np.int64)))
    j = neighbors.astype(np.int64)
    keep = j > i
    half = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(i[keep], minlength=n), out=half[1:])
    return half, j[keep]
