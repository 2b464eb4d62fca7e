"""Structure of a finite aggregate: g(r), outer radius, packing fraction, Voronoi volumes, shape.

Positions are cell centres in a length unit L (R in simulation units); radii in L.

Pair correlation with edge correction
-------------------------------------
A droplet has a surface, so a plain g(r) falls off at large r because a cell near the surface
has no neighbours outside. :func:`pair_correlation` takes as reference cells only those at
least ``r_max`` from the surface (the convex hull of the centres by default), counts their
neighbours among all cells, and normalises by the number density of that interior region
(reference cells / its volume; for the hull, the hull shrunk by ``r_max``, which is the
intersection of its facets' half-spaces moved inwards). Every reference cell's sphere of
radius ``r_max`` then lies inside the aggregate, and g(r) → 1 for an ideal gas at every r.
Pairs are counted with a cell list of cell size r_max, O(N) for a given density and r_max.

Packing fraction
----------------
φ = Σ V_i / V_aggregate with V_i = 4/3 π R_i³ and V_aggregate = 4/3 π R_out³. The default
outer radius (``method="hull"``) is the radius of the sphere with the volume of the convex
hull of the centres, plus the mean cell radius (the hull passes through the centres of the
outermost cells, half a cell inside the surface). The alternative (``method="radial"``) is
sqrt(5/3)·R_g of the centres — the radius of a uniform ball with that radius of gyration —
plus the mean cell radius; it overestimates the volume of an elongated aggregate. The
reported error is the paper's: one cell radius of uncertainty in R_out, δφ = 3 φ R̄ / R_out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np
import pandas as pd
from scipy.spatial import ConvexHull, HalfspaceIntersection, QhullError, Voronoi

from activetissue.errors import UserError

SURFACES = ("hull", "sphere", "none")
OUTER_RADIUS_METHODS = ("hull", "radial")


def _points(points: np.ndarray) -> np.ndarray:
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] not in (2, 3):
        raise UserError(f"points must have shape (N, 2) or (N, 3), got {pts.shape}")
    if not np.isfinite(pts).all():
        raise UserError("points contain NaN or infinite coordinates")
    if len(pts) <= pts.shape[1]:
        raise UserError(f"need more than {pts.shape[1]} points, got {len(pts)}")
    return pts


def _hull(pts: np.ndarray) -> ConvexHull:
    try:
        return ConvexHull(pts)
    except QhullError as exc:
        raise UserError(f"cannot build the convex hull of the points ({exc})") from None


def _ball_volume(radius: float | np.ndarray, dim: int) -> float | np.ndarray:
    return (4.0 / 3.0 * math.pi * radius**3) if dim == 3 else (math.pi * radius**2)


def hull_depth(points: np.ndarray, hull: ConvexHull | None = None) -> np.ndarray:
    """Distance (L) of each point from the surface of the convex hull (≥ 0 inside)."""
    pts = _points(points)
    hull = hull or _hull(pts)
    return _depth(pts, np.ascontiguousarray(hull.equations))


@numba.njit(cache=True)
def _depth(pts, equations):  # pragma: no cover - compiled
    # min over facets of −(n·x + b); a loop, because points × facets does not fit in memory.
    n, d = pts.shape
    out = np.empty(n)
    for i in range(n):
        best = np.inf
        for f in range(equations.shape[0]):
            v = -equations[f, d]
            for a in range(d):
                v -= equations[f, a] * pts[i, a]
            if v < best:
                best = v
        out[i] = best
    return out


@numba.njit(cache=True)
def _deep(pts, equations, centre, margin):  # pragma: no cover - compiled
    """Which points lie at least ``margin`` inside the hull (depth ≥ margin), with pruning.

    A point at distance ρ from the centre c has depth ≥ r_in − ρ (r_in: the depth of c), so
    most interior points need no facet at all; a point near the surface stops at the first
    facet closer than ``margin``. Only points in a thin shell are checked against every facet.
    """
    n, d = pts.shape
    n_f = equations.shape[0]
    r_in = np.inf
    for f in range(n_f):
        v = -equations[f, d]
        for a in range(d):
            v -= equations[f, a] * centre[a]
        r_in = min(r_in, v)
    out = np.empty(n, np.bool_)
    for i in range(n):
        dist2 = 0.0
        for a in range(d):
            dist2 += (pts[i, a] - centre[a]) ** 2
        if r_in - np.sqrt(dist2) >= margin:
            out[i] = True
            continue
        inside = True
        for f in range(n_f):
            v = -equations[f, d]
            for a in range(d):
                v -= equations[f, a] * pts[i, a]
            if v < margin:
                inside = False
                break
        out[i] = inside
    return out


def _interior(pts: np.ndarray, hull: ConvexHull, margin: float) -> tuple[np.ndarray, float]:
    """Mask of points at least ``margin`` inside the hull, and the shrunk hull's volume."""
    eq = np.ascontiguousarray(hull.equations)
    centre = pts.mean(axis=0)
    mask = _deep(pts, eq, centre, float(margin))
    if not mask.any():
        return mask, 0.0
    # An interior point of the shrunk hull: the centre if deep enough, else the deepest cell.
    inside = centre
    if -(eq[:, :-1] @ centre + eq[:, -1]).max() <= margin:
        cand = pts[mask]
        inside = cand[np.argmax(-(cand @ eq[:, :-1].T + eq[:, -1]).max(axis=1))]
    return mask, _inner_hull_volume(hull, margin, inside)


def _inner_hull_volume(hull: ConvexHull, margin: float, inside: np.ndarray) -> float:
    """Volume of the hull shrunk by ``margin`` (intersection of the inward-shifted facets)."""
    eq = hull.equations.copy()
    eq[:, -1] += margin
    try:
        hs = HalfspaceIntersection(eq, inside)
        return float(ConvexHull(hs.intersections).volume)
    except QhullError:
        return 0.0


def _pair_histogram(pts: np.ndarray, ref: np.ndarray, r_max: float, n_bins: int) -> np.ndarray:
    """Histogram of distances < r_max from the points ``ref`` to all others (cell list).

    Cells have side r_max / 2 (5³ neighbour cells: less volume searched than 3³ cells of side
    r_max), or larger for a tiny r_max, so the cell count stays bounded; points are copied in
    cell order so each run of cells is read contiguously.
    """
    lo = pts.min(axis=0)
    extent = float(np.max(pts.max(axis=0) - lo))
    side = max(0.5 * r_max, extent / 128.0)
    ci = ((pts - lo) / side).astype(np.int64)
    n_cell = ci.max(axis=0) + 1
    cell = (ci[:, 0] * n_cell[1] + ci[:, 1]) * n_cell[2] + ci[:, 2]
    order = np.argsort(cell, kind="stable")
    rank = np.empty(len(pts), np.int64)
    rank[order] = np.arange(len(pts))
    start = np.searchsorted(cell[order], np.arange(int(np.prod(n_cell)) + 1))
    reach = int(np.ceil(r_max / side))
    return _count_pairs(
        np.ascontiguousarray(pts[order]), ci, rank, start, n_cell, ref, reach, r_max, n_bins
    )


@numba.njit(cache=True)
def _count_pairs(
    sorted_pts, ci, rank, start, n_cell, ref, reach, r_max, n_bins
):  # pragma: no cover
    counts = np.zeros(n_bins, np.int64)
    r2max = r_max * r_max
    scale = n_bins / r_max
    for k in range(len(ref)):
        i = ref[k]
        me = rank[i]
        px, py, pz = sorted_pts[me, 0], sorted_pts[me, 1], sorted_pts[me, 2]
        z0 = max(ci[i, 2] - reach, 0)
        z1 = min(ci[i, 2] + reach + 1, n_cell[2])
        for x in range(max(ci[i, 0] - reach, 0), min(ci[i, 0] + reach + 1, n_cell[0])):
            for y in range(max(ci[i, 1] - reach, 0), min(ci[i, 1] + reach + 1, n_cell[1])):
                c0 = (x * n_cell[1] + y) * n_cell[2]
                # cells (x, y, z0 … z1 − 1) are consecutive: one contiguous run of points
                for m in range(start[c0 + z0], start[c0 + z1]):
                    if m == me:
                        continue
                    d0 = sorted_pts[m, 0] - px
                    d1 = sorted_pts[m, 1] - py
                    d2 = sorted_pts[m, 2] - pz
                    r2 = d0 * d0 + d1 * d1 + d2 * d2
                    if r2 < r2max:
                        b = int(np.sqrt(r2) * scale)
                        if b < n_bins:
                            counts[b] += 1
    return counts


@dataclass(frozen=True)
class PairCorrelation:
    """g(r) of a droplet's interior.

    Attributes
    ----------
    r : ndarray
        Bin centres (L).
    g : ndarray
        Pair correlation (dimensionless).
    edges : ndarray
        Bin edges (L).
    counts : ndarray, int64
        Neighbours counted in each bin [e_k, e_k+1), summed over reference cells.
    n_reference : int
        Cells used as centres (at least r_max from the surface).
    density : float
        Number density of the interior (1/L^dim).
    """

    r: np.ndarray
    g: np.ndarray
    edges: np.ndarray
    counts: np.ndarray
    n_reference: int
    density: float

    def to_frame(self) -> pd.DataFrame:
        return pd.DataFrame({"r": self.r, "g": self.g, "counts": self.counts})


def pair_correlation(
    points: np.ndarray,
    r_max: float,
    *,
    dr: float | None = None,
    surface: str = "hull",
    sphere_radius: float | None = None,
) -> PairCorrelation:
    """Pair correlation g(r) of the centres of a finite aggregate, edge-corrected.

    Parameters
    ----------
    points : ndarray (N, 3) or (N, 2)
        Cell centres (L).
    r_max : float
        Largest distance (L); reference cells lie at least this far inside the surface.
    dr : float, optional
        Bin width (L); default r_max / 100.
    surface : {"hull", "sphere", "none"}
        Surface for the edge correction: the convex hull of the centres (default); a sphere
        about the centroid of radius ``sphere_radius`` (default sqrt(5/3)·R_g of the
        centres); or none (every cell a reference, density N / hull volume: no correction,
        g(r) falls off at large r).

    Returns
    -------
    PairCorrelation
    """
    pts = _points(points)
    dim = pts.shape[1]
    if surface not in SURFACES:
        raise UserError(f"surface={surface!r}: expected one of {SURFACES}")
    if not r_max > 0:
        raise UserError(f"r_max={r_max}: must be positive")
    dr = r_max / 100.0 if dr is None else float(dr)
    if not dr > 0:
        raise UserError(f"dr={dr}: must be positive")
    hull = _hull(pts)
    if surface == "hull":
        interior, volume = _interior(pts, hull, r_max)
    elif surface == "sphere":
        centre = pts.mean(axis=0)
        dist = np.linalg.norm(pts - centre, axis=1)
        radius = (
            math.sqrt((dim + 2) / dim * np.mean(dist**2))
            if sphere_radius is None
            else float(sphere_radius)
        )
        interior = dist <= radius - r_max
        volume = float(_ball_volume(max(radius - r_max, 0.0), dim))
    else:
        interior = np.ones(len(pts), dtype=bool)
        volume = float(hull.volume)
    n_ref = int(interior.sum())
    if n_ref == 0 or volume <= 0:
        raise UserError(
            f"no cell lies {r_max:g} inside the aggregate's surface; lower r_max "
            f"(the aggregate is about {2 * hull_depth(pts, hull).max():g} across its core)"
        )
    density = n_ref / volume
    n_bins = max(int(round(r_max / dr)), 1)
    edges = np.arange(n_bins + 1) * (r_max / n_bins)
    pts3 = pts if dim == 3 else np.column_stack([pts, np.zeros(len(pts))])
    counts = _pair_histogram(pts3, np.flatnonzero(interior), float(r_max), n_bins)
    shell = np.diff(_ball_volume(edges, dim))
    g = counts / (n_ref * density * shell)
    return PairCorrelation(
        r=0.5 * (edges[1:] + edges[:-1]),
        g=g,
        edges=edges,
        counts=counts,
        n_reference=n_ref,
        density=float(density),
    )


def outer_radius(
    points: np.ndarray, radii: np.ndarray | float | None = None, method: str = "hull"
) -> float:
    """Outer radius of the aggregate (L): see the module notes for the two estimators.

    Parameters
    ----------
    points : ndarray (N, 3)
        Cell centres (L).
    radii : ndarray (N,) or float, optional
        Cell radii (L); their mean is added (0 if not given).
    method : {"hull", "radial"}
        Equivalent-sphere radius of the convex hull of the centres (default), or
        sqrt(5/3)·R_g of the centres.
    """
    pts = _points(points)
    dim = pts.shape[1]
    mean_radius = 0.0 if radii is None else float(np.mean(radii))
    if method == "hull":
        v = _hull(pts).volume
        core = (3.0 * v / (4.0 * math.pi)) ** (1 / 3) if dim == 3 else math.sqrt(v / math.pi)
    elif method == "radial":
        centred = pts - pts.mean(axis=0)
        core = math.sqrt((dim + 2) / dim * np.mean(np.sum(centred**2, axis=1)))
    else:
        raise UserError(f"method={method!r}: expected one of {OUTER_RADIUS_METHODS}")
    return core + mean_radius


@dataclass(frozen=True)
class PackingFraction:
    """φ = Σ V_i / V_aggregate and how it was obtained.

    Attributes
    ----------
    phi : float
        Packing fraction (dimensionless).
    error : float
        From one mean cell radius of uncertainty in the outer radius: 3 φ R̄ / R_out.
    outer_radius : float
        R_out (L).
    cell_volume : float
        Σ 4/3 π R_i³ (L³).
    aggregate_volume : float
        4/3 π R_out³ (L³).
    method : str
        Outer-radius estimator.
    """

    phi: float
    error: float
    outer_radius: float
    cell_volume: float
    aggregate_volume: float
    method: str


def packing_fraction(
    points: np.ndarray, radii: np.ndarray | float, method: str = "hull"
) -> PackingFraction:
    """Packing fraction of a 3D aggregate of spheres (see the module notes for the estimator).

    Parameters
    ----------
    points : ndarray (N, 3)
        Cell centres (L).
    radii : ndarray (N,) or float
        Cell radii (L).
    method : {"hull", "radial"}
        Outer-radius estimator (:func:`outer_radius`).
    """
    pts = _points(points)
    if pts.shape[1] != 3:
        raise UserError("the packing fraction needs 3D positions")
    r = np.broadcast_to(np.asarray(radii, dtype=np.float64), (len(pts),))
    r_out = outer_radius(pts, r, method)
    cells = float(np.sum(4.0 / 3.0 * math.pi * r**3))
    aggregate = 4.0 / 3.0 * math.pi * r_out**3
    phi = cells / aggregate
    return PackingFraction(
        phi, 3.0 * phi * float(r.mean()) / r_out, r_out, cells, aggregate, method
    )


def voronoi_volumes(points: np.ndarray, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """Voronoi cell volumes (L³) of the cells at least ``margin`` inside the convex hull.

    Cells near the surface have unbounded or surface-distorted Voronoi cells and are left
    out; cells whose region is still unbounded are left out too.

    Returns
    -------
    indices : ndarray, int
        Which points.
    volumes : ndarray
        Their Voronoi volumes (L³; areas in 2D).
    """
    pts = _points(points)
    inner = np.flatnonzero(_interior(pts, _hull(pts), margin)[0])
    if len(inner) == 0:
        return inner, np.empty(0)
    vor = Voronoi(pts)
    keep, vols = [], []
    for i in inner:
        region = vor.regions[vor.point_region[i]]
        if not region or -1 in region:
            continue
        try:
            vols.append(ConvexHull(vor.vertices[region]).volume)
        except QhullError:
            continue
        keep.append(i)
    return np.asarray(keep, dtype=np.int64), np.asarray(vols, dtype=np.float64)


@dataclass(frozen=True)
class Gyration:
    """Shape of a cloud of points from its gyration tensor S = ⟨(r − r̄)(r − r̄)ᵀ⟩.

    Attributes
    ----------
    eigenvalues : ndarray
        Of S, in decreasing order (L²).
    radius_of_gyration : float
        sqrt(tr S) (L).
    asphericity : float
        λ₁ − (λ₂ + λ₃)/2 in 3D, λ₁ − λ₂ in 2D (L²; 0 for a sphere).
    relative_anisotropy : float
        κ² = d/(d−1) · tr(Ŝ²)/tr(S)² with Ŝ the traceless part of S: 0 for a sphere,
        1 for points on a line (dimensionless).
    """

    eigenvalues: np.ndarray
    radius_of_gyration: float
    asphericity: float
    relative_anisotropy: float


def asphericity(points: np.ndarray) -> Gyration:
    """Gyration tensor, radius of gyration and asphericity of the points (see :class:`Gyration`)."""
    pts = _points(points)
    dim = pts.shape[1]
    centred = pts - pts.mean(axis=0)
    s = centred.T @ centred / len(pts)
    lam = np.sort(np.linalg.eigvalsh(s))[::-1]
    trace = float(lam.sum())
    b = float(lam[0] - 0.5 * (lam[1] + lam[2])) if dim == 3 else float(lam[0] - lam[1])
    traceless = lam - trace / dim
    kappa = dim / (dim - 1) * float(np.sum(traceless**2)) / trace**2
    return Gyration(lam, math.sqrt(trace), b, kappa)


def droplet_gofr(frames: np.ndarray) -> dict[str, Any]:
    """g(r) of a droplet's interior averaged over about 10 of ``frames`` (T, N, 3), R = 1.

    ``r_max`` is 0.45 × the hull radius of the last frame, within [1.5, 4.6]; a frame with no
    cell that deep inside is skipped. Returns ``r``, ``g`` (lists), ``r_max`` and the peaks of
    :func:`gofr_peaks` (only ``r``, ``g`` empty and ``r_max`` when no frame gave a g(r)).
    """
    radius = outer_radius(frames[-1], np.ones(frames.shape[1]), method="hull")
    r_max = float(min(4.6, max(1.5, 0.45 * radius)))
    gs, r = [], None
    for pos in frames[:: max(1, len(frames) // 10)]:
        try:
            g = pair_correlation(pos, r_max, dr=0.05)
        except UserError:
            continue
        gs.append(g.g)
        r = g.r
    if r is None:
        return {"r": [], "g": [], "r_max": r_max}
    mean = np.nanmean(np.array(gs), axis=0)
    return {"r": r.tolist(), "g": mean.tolist(), "r_max": r_max, **gofr_peaks(r, mean)}


def gofr_peaks(r: np.ndarray, g: np.ndarray) -> dict[str, Any]:
    """First peak of g(r), and the maxima of its second shell ([1.55, 2.2] × the first's r).

    g is smoothed over 5 bins; a split second peak is two maxima above 1 at least 0.15 × the
    first peak's r apart (a jammed packing's √3·d and 2·d are 0.27·d apart).
    """
    r, g = np.asarray(r, float), np.nan_to_num(np.asarray(g, float))
    if len(r) == 0:
        return {"first_peak": None, "second_shell_maxima": [], "split_second_peak": False}
    first = int(np.argmax(np.where(r < 2.6, g, -np.inf)))
    d1 = float(r[first])
    smooth = np.convolve(g, np.ones(5) / 5, mode="same")
    idx = np.flatnonzero((r > 1.55 * d1) & (r < 2.2 * d1))
    maxima = [
        float(r[k])
        for k in idx[1:-1]
        if smooth[k] > smooth[k - 1] and smooth[k] >= smooth[k + 1] and smooth[k] > 1.0
    ]
    split = len(maxima) >= 2 and (max(maxima) - min(maxima)) >= 0.15 * d1
    return {
        "first_peak": {"r": d1, "g": float(g[first])},
        "second_shell_maxima": maxima,
        "split_second_peak": bool(split),
    }
