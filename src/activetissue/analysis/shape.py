"""Aggregate shape: convex-hull aspect ratio (3D and 2D), compression profiles, images.

Aspect ratio (the paper's SI, "Aggregate fusion assay")
-------------------------------------------------------
Of the convex hull of a point set (cell centres in 3D, or the pixels of a segmented
aggregate in 2D):

- major axis: the largest distance between two hull points (the maximum Feret diameter);
- minor axis: twice the radius of the largest sphere (circle in 2D) centred at the centre
  of mass that stays inside the hull, i.e. twice the smallest distance from the centre of
  mass to the planes (lines) of the hull's facets (edges);
- aspect ratio AR = major / minor.

For a ball AR → 1 (from above: the minor axis is the inscribed radius of the polyhedral
hull); for an ellipsoid with semi-axes a >= b >= c it is a/c; for two touching equal balls
it is 2. The 3D AR of a rounded droplet of cell centres stays slightly above 1 (the paper
notes this). The 2D projected version is what an experimenter measures from images.

Compression profile
-------------------
The azimuthally averaged profile r(z) of a compressed aggregate: around the vertical axis
through the centre of mass, the cells are split into ``sectors`` azimuthal sectors and
z bins; r(z) is the mean over sectors of the largest cylindrical radius in each bin. With
``mode="centres"`` (default; the paper fits "the isotropically averaged centers of mass of
cells") the radius of each cell centre is used; with ``mode="envelope"`` the outer surface
of the cell spheres, r_i + √(R_i² − (z − z_i)²). Circles are fitted to (z, r(z)).

Fusion: union or inter-diffusion (:func:`fusion_geometry`, :func:`classify_fusion`)
-----------------------------------------------------------------------------------
Of two droplets A and B (labels 0 and 1) at one time: the distance between their centres
of mass; the neck radius, the radius of the union's cross-section at the mid-plane
between the centres (cells within 1 R of the plane, 90th percentile of their distance from
the line of centres, plus one cell radius); the fraction of cells on the other droplet's
side of that plane; and the gyration aspect ratio √(λ_max/λ_min) of the union. Over a run,
*fusion* is the union rounding up — the hull aspect ratio falls and the centres approach —
while *inter-diffusion* is cells wandering across the contact plane without the union's
shape changing: the crossed fraction grows but the aspect ratio does not fall. The
classification compares the means of the first and last tenth of the series.

Image segmentation (fusion movies)
----------------------------------
Each frame is smoothed with a Gaussian (``sigma`` pixels), thresholded with Otsu's method,
the aggregate taken as the foreground (``polarity``: "bright" object on a dark background,
"dark" object on a bright background, or "auto": the border of the frame is taken as
background), reduced to its largest connected component and its holes filled. The hull is
that of the mask's sub-pixel outline (its 0.5 level); the centre of mass is the centroid of
the mask. In 2D the minor axis is twice the radius of the largest circle centred at the
centroid inside the hull, mirroring the 3D definition.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import ndimage
from scipy.optimize import least_squares
from scipy.spatial import ConvexHull, QhullError
from scipy.spatial.distance import pdist, squareform

from activetissue.analysis.relaxation import RelaxationFit, fit_relaxation
from activetissue.errors import UserError

POLARITIES = ("auto", "bright", "dark")
PROFILE_MODES = ("centres", "envelope")


def _nanmean(a: np.ndarray, axis: int) -> np.ndarray:
    """Mean ignoring NaN; NaN (without a warning) where a slice has no finite value."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.nanmean(a, axis=axis)


# -- hull aspect ratio ------------------------------------------------------------------
@dataclass(frozen=True)
class HullAspectRatio:
    """Aspect ratio of a convex hull (lengths in the units of the points).

    Attributes
    ----------
    aspect_ratio : float
        major / minor (dimensionless).
    major : float
        Major axis: the largest distance between two hull points.
    minor : float
        Minor axis: twice the distance from ``centre`` to the nearest facet.
    centre : ndarray (d,)
        Centre of mass used for the minor axis.
    major_ends : ndarray (2, d)
        The two hull points farthest apart.
    minor_foot : ndarray (d,)
        Foot of the perpendicular from the centre to the nearest facet.
    vertices : ndarray (k, d)
        Hull vertices.
    simplices : ndarray (m, d)
        Facets as indices into ``vertices``.
    """

    aspect_ratio: float
    major: float
    minor: float
    centre: np.ndarray
    major_ends: np.ndarray
    minor_foot: np.ndarray
    vertices: np.ndarray
    simplices: np.ndarray


def hull_aspect_ratio(points: np.ndarray, centre: np.ndarray | None = None) -> HullAspectRatio:
    """Convex-hull aspect ratio of points in 2D or 3D (definitions in the module notes).

    Parameters
    ----------
    points : ndarray (n, d), d = 2 or 3
        Points (any length unit).
    centre : ndarray (d,), optional
        Centre of mass; default the mean of ``points``. Must lie inside the hull.

    Raises
    ------
    UserError
        Too few or degenerate (coplanar/collinear) points, or a centre outside the hull.
    """
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] not in (2, 3):
        raise UserError(f"points: expected shape (n, 2) or (n, 3), got {pts.shape}")
    if len(pts) < pts.shape[1] + 1:
        raise UserError(f"points: need at least {pts.shape[1] + 1} points for a hull")
    try:
        hull = ConvexHull(pts)
    except QhullError:
        raise UserError("points: degenerate set (all in a plane or on a line)") from None
    c = pts.mean(axis=0) if centre is None else np.asarray(centre, float)
    verts = pts[hull.vertices]
    # Largest distance between hull points is attained at two vertices.
    dist = squareform(pdist(verts))
    i, j = np.unravel_index(int(np.argmax(dist)), dist.shape)
    major = float(dist[i, j])
    normals, offsets = hull.equations[:, :-1], hull.equations[:, -1]
    depth = -(normals @ c + offsets)  # distance from c to each facet plane, >= 0 inside
    k = int(np.argmin(depth))
    if depth[k] <= 0:
        raise UserError("centre: the centre of mass is not inside the hull")
    minor = 2.0 * float(depth[k])
    remap = np.full(len(pts), -1, dtype=np.int64)
    remap[hull.vertices] = np.arange(len(hull.vertices))
    simplices = remap[hull.simplices]
    return HullAspectRatio(
        major / minor,
        major,
        minor,
        c,
        verts[[i, j]],
        c + depth[k] * normals[k],
        verts,
        simplices,
    )


def projected_aspect_ratio(positions: np.ndarray, view_axis: int = 2) -> HullAspectRatio:
    """2D hull aspect ratio of 3D points projected along ``view_axis`` (0 x, 1 y, 2 z).

    The fusion axis is x, so the default view along z (from above, as a microscope looks
    at aggregates lying on a dish) keeps the fusion axis in the image plane.
    """
    if view_axis not in (0, 1, 2):
        raise UserError(f"view_axis: {view_axis!r} must be 0, 1 or 2")
    keep = [a for a in range(3) if a != view_axis]
    return hull_aspect_ratio(np.asarray(positions, float)[:, keep])


# -- fits ---------------------------------------------------------------------------------
def fit_aspect_ratio(
    t: np.ndarray, aspect_ratio: np.ndarray, *, t0: float | None = None, **kwargs
) -> RelaxationFit:
    """Fit AR(t) = AR_∞ + A exp(−(t − t0)/τ_f) (see :func:`fit_relaxation` for errors).

    ``plateau`` is AR_∞ and ``tau`` is τ_f, in the units of ``t``.
    """
    return fit_relaxation(t, aspect_ratio, t0=t0, **kwargs)


def fit_circle(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float, float]:
    """Least-squares circle through points: returns (x_c, y_c, radius, rms residual).

    Algebraic (Kåsa) fit, refined by minimising the geometric distances.
    """
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if len(x) < 3:
        raise UserError(f"circle fit: need at least 3 points, got {len(x)}")
    a = np.column_stack([x, y, np.ones_like(x)])
    b = x**2 + y**2
    sol, *_ = np.linalg.lstsq(a, b, rcond=None)
    xc, yc = sol[0] / 2, sol[1] / 2
    r0 = math.sqrt(max(sol[2] + xc**2 + yc**2, 1e-12))

    def resid(p):
        return np.hypot(x - p[0], y - p[1]) - p[2]

    res = least_squares(resid, [xc, yc, r0])
    xc, yc, r = (float(v) for v in res.x)
    return xc, yc, abs(r), float(np.sqrt(np.mean(res.fun**2)))


# -- compression profile ----------------------------------------------------------------
def azimuthal_profile(
    positions: np.ndarray,
    z_edges: np.ndarray,
    *,
    radii: np.ndarray | None = None,
    axis_xy: tuple[float, float] | None = None,
    sectors: int = 8,
    mode: str = "centres",
) -> np.ndarray:
    """Azimuthally averaged outer radius r(z) in each z bin (NaN where undetermined).

    Parameters
    ----------
    positions : ndarray (N, 3)
        Cell centres (R).
    z_edges : ndarray (m + 1,)
        Bin edges in z (R).
    radii : ndarray (N,), optional
        Cell radii (R); required for ``mode="envelope"``.
    axis_xy : (float, float), optional
        The vertical axis; default the centre of mass in x, y.
    sectors : int
        Number of azimuthal sectors; a bin's value needs at least half of them occupied.
    mode : {"centres", "envelope"}

    Returns
    -------
    ndarray (m,)
        r(z) in R at the bin centres.
    """
    if mode not in PROFILE_MODES:
        raise UserError(f"profile_mode: {mode!r} is not one of {', '.join(PROFILE_MODES)}")
    pos = np.asarray(positions, float)
    cx, cy = pos[:, :2].mean(axis=0) if axis_xy is None else axis_xy
    dx, dy = pos[:, 0] - cx, pos[:, 1] - cy
    rho = np.hypot(dx, dy)
    sector = np.minimum(
        ((np.arctan2(dy, dx) + np.pi) / (2 * np.pi) * sectors).astype(int), sectors - 1
    )
    edges = np.asarray(z_edges, float)
    m = len(edges) - 1
    best = np.full((m, sectors), np.nan)
    if mode == "centres":
        b = np.searchsorted(edges, pos[:, 2], side="right") - 1
        inside = (b >= 0) & (b < m)
        for bi, si, r in zip(b[inside], sector[inside], rho[inside], strict=True):
            if not r <= best[bi, si]:  # NaN-aware max
                best[bi, si] = r
    else:
        if radii is None:
            raise UserError("radii: required for the envelope profile")
        rad = np.asarray(radii, float)
        zc = 0.5 * (edges[1:] + edges[:-1])
        h = zc[:, None] - pos[None, :, 2]
        reach = np.where(
            np.abs(h) < rad[None, :],
            rho[None, :] + np.sqrt(np.clip(rad[None, :] ** 2 - h**2, 0, None)),
            np.nan,
        )
        for s in range(sectors):
            sel = reach[:, sector == s]
            if sel.shape[1]:
                with np.errstate(all="ignore"):
                    best[:, s] = np.where(
                        np.isfinite(sel).any(axis=1),
                        np.nanmax(np.where(np.isfinite(sel), sel, -np.inf), axis=1),
                        np.nan,
                    )
    filled = np.isfinite(best).sum(axis=1)
    prof = _nanmean(best, axis=1)
    prof[filled < max(1, sectors // 2)] = np.nan
    return prof


@dataclass(frozen=True)
class ProfileCircle:
    """Circle fitted to a compression profile in the (r, z) half-plane (lengths in R).

    R1 = r_c + R2 is the equatorial radius (the circle's largest r), R2 the radius of
    curvature of the profile at the equator, z_equator = z_c; ``radius_at(z)`` the circle's
    r at height z.
    """

    R1: float
    R2: float
    r_centre: float
    z_equator: float
    rms: float
    n_points: int

    def radius_at(self, z: float) -> float:
        h = z - self.z_equator
        return float(self.r_centre + math.sqrt(max(self.R2**2 - h**2, 0.0)))


def fit_profile_circle(z: np.ndarray, r: np.ndarray) -> ProfileCircle:
    """Fit a circle to the profile points (r(z), z); see :class:`ProfileCircle`."""
    z = np.asarray(z, float)
    r = np.asarray(r, float)
    ok = np.isfinite(z) & np.isfinite(r)
    rc, zc, radius, rms = fit_circle(r[ok], z[ok])
    return ProfileCircle(rc + radius, radius, rc, zc, rms, int(ok.sum()))


def contact_radius(xy: np.ndarray, axis_xy: tuple[float, float]) -> float:
    """Radius of the contact disc of cells at a plate: √(2 ⟨ρ²⟩) of their centres.

    For points spread uniformly over a disc of radius R3, ⟨ρ²⟩ = R3²/2; this uses every
    contact cell rather than the few outermost ones, so it is robust for small aggregates.
    """
    xy = np.asarray(xy, float)
    if len(xy) == 0:
        return math.nan
    d2 = (xy[:, 0] - axis_xy[0]) ** 2 + (xy[:, 1] - axis_xy[1]) ** 2
    return float(math.sqrt(2.0 * d2.mean()))


def cap_heights(
    positions: np.ndarray, radii: np.ndarray, *, sectors: int = 8, cap_fraction: float = 0.5
) -> tuple[float, float]:
    """Heights (R) of the top and bottom of a droplet's surface, robust to single cells.

    Within the central column ρ < ``cap_fraction`` × max ρ (ρ the distance from the vertical
    axis through the centre of mass), the highest z_i + R_i (lowest z_i − R_i) in each of
    ``sectors`` azimuthal sectors, averaged over the sectors: one protruding cell moves the
    result by 1/sectors of its protrusion instead of all of it.
    """
    pos = np.asarray(positions, float)
    rad = np.asarray(radii, float)
    dx, dy = (pos[:, :2] - pos[:, :2].mean(axis=0)).T
    rho = np.hypot(dx, dy)
    central = rho <= cap_fraction * rho.max()
    sector = np.minimum(
        ((np.arctan2(dy, dx) + np.pi) / (2 * np.pi) * sectors).astype(int), sectors - 1
    )
    tops, bottoms = [], []
    for s in range(sectors):
        sel = central & (sector == s)
        if sel.any():
            tops.append(float((pos[sel, 2] + rad[sel]).max()))
            bottoms.append(float((pos[sel, 2] - rad[sel]).min()))
    return float(np.mean(tops)), float(np.mean(bottoms))


def rest_orientation(
    positions: np.ndarray, radii: np.ndarray, n_directions: int = 200
) -> np.ndarray:
    """Rotation matrix that turns the droplet onto its flattest bottom.

    Apply as ``positions @ rotation.T``. Of ``n_directions`` directions (a Fibonacci
    sphere), the one turned to point down is that for which the lowest cell pokes out least
    below the droplet's bottom surface (:func:`cap_heights`). The model is isotropic, so
    turning the droplet changes nothing but where it rests: the bottom wall can then start
    just clear of every cell and still meet the droplet's bulk.
    """
    pos = np.asarray(positions, float) - np.asarray(positions, float).mean(axis=0)
    rad = np.asarray(radii, float)
    k = np.arange(n_directions) + 0.5
    polar = np.arccos(1 - 2 * k / n_directions)
    azim = np.pi * (1 + 5**0.5) * k
    best, best_rot = np.inf, np.eye(3)
    for th, ph in zip(polar, azim, strict=True):
        down = np.array([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)])
        e1 = np.cross(down, [1.0, 0, 0] if abs(down[0]) < 0.9 else [0, 1.0, 0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(-down, e1)
        rot = np.array([e1, e2, -down])  # rows: new x, y, z; proper (det +1)
        p = pos @ rot.T
        _, bottom = cap_heights(p, rad)
        poke = bottom - float((p[:, 2] - rad).min())
        if poke < best:
            best, best_rot = poke, rot
    return best_rot


class CompressionGeometry:
    """R1, R2, R3 of a compressed aggregate from frames accumulated over a plateau.

    Each :meth:`sample` adds a frame's azimuthally averaged profile (fixed ``z_edges``),
    the radius of its contact disc with the upper plate (:func:`contact_radius`) and the
    mean heights of the cells touching each plate. :meth:`result` fits a circle to the
    time-averaged profile between the contact layers (less ``margin``): R2 its radius,
    R1 = r_c + R2; R3 the mean contact radius; ``R3_circle`` the circle at the upper
    contact layer. Errors: standard errors over ``blocks`` blocks of consecutive frames.
    """

    def __init__(self, z_edges: np.ndarray, *, mode: str = "centres", sectors: int = 8) -> None:
        self.z_edges, self.mode, self.sectors = z_edges, mode, sectors
        self.profiles: list[np.ndarray] = []
        self.R3: list[float] = []
        self.z_contact_top: list[float] = []
        self.z_contact_bottom: list[float] = []
        self.n_contacts: list[int] = []
        self.n_contacts_bottom: list[int] = []
        self.R3_bottom: list[float] = []

    def sample(
        self, positions: np.ndarray, radii: np.ndarray, top: np.ndarray, bottom: np.ndarray
    ) -> None:
        """Add one frame: centres, radii (R) and masks of the cells touching each plate."""
        pos, rad = np.asarray(positions, float), np.asarray(radii, float)
        axis = tuple(pos[:, :2].mean(axis=0))
        self.profiles.append(
            azimuthal_profile(
                pos, self.z_edges, radii=rad, axis_xy=axis, sectors=self.sectors, mode=self.mode
            )
        )
        self.n_contacts.append(int(top.sum()))
        self.n_contacts_bottom.append(int(bottom.sum()))
        self.R3.append(contact_radius(pos[top, :2], axis) if top.any() else math.nan)
        self.R3_bottom.append(contact_radius(pos[bottom, :2], axis) if bottom.any() else math.nan)
        self.z_contact_top.append(float(pos[top, 2].mean()) if top.any() else math.nan)
        self.z_contact_bottom.append(float(pos[bottom, 2].mean()) if bottom.any() else math.nan)

    def _fit(self, profiles: list[np.ndarray], z_lo: float, z_hi: float):
        zc = 0.5 * (self.z_edges[1:] + self.z_edges[:-1])
        prof = _nanmean(np.array(profiles), axis=0)
        use = (zc >= z_lo) & (zc <= z_hi) & np.isfinite(prof)
        if use.sum() < 3:
            return None
        return fit_profile_circle(zc[use], prof[use])

    def result(self, margin: float = 0.5, blocks: int = 5) -> dict[str, Any]:
        """R1, R2, R3 (R), their ``errors``, and the fit's details."""
        if not self.profiles:
            raise UserError("geometry_window: no frames in the plateau window (lower output_every)")
        z_top = float(_nanmean(np.array(self.z_contact_top), axis=0))
        z_bot = float(_nanmean(np.array(self.z_contact_bottom), axis=0))
        # A plate that no cell touches: the profile is bounded by the cell centres a cell
        # radius inside the outermost occupied bin instead (``contact_layer_fallback``).
        fallback = []
        occupied = np.isfinite(_nanmean(np.array(self.profiles), axis=0))
        zc_all = 0.5 * (self.z_edges[1:] + self.z_edges[:-1])
        if not math.isfinite(z_bot) and occupied.any():
            z_bot = float(zc_all[occupied][0])
            fallback.append("bottom")
        if not math.isfinite(z_top) and occupied.any():
            z_top = float(zc_all[occupied][-1])
            fallback.append("top")
        lo, hi = z_bot + margin, z_top - margin
        circle = self._fit(self.profiles, lo, hi)
        r3 = float(_nanmean(np.array(self.R3), axis=0))
        out: dict[str, Any] = {
            "frames": len(self.profiles),
            "z_contact_top": z_top,
            "z_contact_bottom": z_bot,
            "R3": r3,
            "contacts_top_mean": float(np.mean(self.n_contacts)),
            "contacts_bottom_mean": float(np.mean(self.n_contacts_bottom)),
            "R3_bottom": float(_nanmean(np.array(self.R3_bottom), axis=0)),
            "contact_layer_fallback": fallback,
        }
        zc = 0.5 * (self.z_edges[1:] + self.z_edges[:-1])
        mean_prof = _nanmean(np.array(self.profiles), axis=0)
        inner = (zc >= lo) & (zc <= hi) & np.isfinite(mean_prof)
        out["profile_z"] = zc[np.isfinite(mean_prof)].tolist()
        out["profile_r"] = mean_prof[np.isfinite(mean_prof)].tolist()
        out["profile_max"] = float(mean_prof[inner].max()) if inner.any() else math.nan
        if circle is not None:
            out.update(
                R1=circle.R1,
                R2=circle.R2,
                R3_circle=circle.radius_at(z_top),
                z_equator=circle.z_equator,
                circle_rms=circle.rms,
                circle_points=circle.n_points,
            )
        else:
            out.update(R1=math.nan, R2=math.nan, R3_circle=math.nan)
        # Standard errors over blocks of consecutive frames.
        n = len(self.profiles)
        k = min(blocks, n)
        errs: dict[str, float | None] = {"R1": None, "R2": None, "R3": None}
        if k >= 2:
            parts = np.array_split(np.arange(n), k)
            fits = [self._fit([self.profiles[i] for i in p], lo, hi) for p in parts]
            for key in ("R1", "R2"):
                vals = [getattr(f, key) for f in fits if f is not None]
                if len(vals) >= 2:
                    errs[key] = float(np.std(vals, ddof=1) / math.sqrt(len(vals)))
            r3b = [float(_nanmean(np.array([self.R3[i] for i in p]), axis=0)) for p in parts]
            r3b = [v for v in r3b if math.isfinite(v)]
            if len(r3b) >= 2:
                errs["R3"] = float(np.std(r3b, ddof=1) / math.sqrt(len(r3b)))
        out["errors"] = errs
        return out


# -- fusion geometry ---------------------------------------------------------------------
@dataclass(frozen=True)
class FusionGeometry:
    """Geometry of two droplets at one time (lengths in the units of the positions)."""

    centre_distance: float
    neck_radius: float
    crossed_fraction: float
    gyration_aspect_ratio: float

    def to_dict(self) -> dict[str, float]:
        return dict(self.__dict__)


def neck_radius(positions: np.ndarray, centre_a: np.ndarray, centre_b: np.ndarray) -> float:
    """Radius of the union's cross-section at the mid-plane between two centres (R).

    Cells within 1 R of the plane; the 90th percentile of their distance from the line of
    centres, plus one cell radius (the surface lies a radius beyond the outermost centres).
    0 when fewer than 3 cells are near the plane.
    """
    pos = np.asarray(positions, float)
    axis = np.asarray(centre_b, float) - np.asarray(centre_a, float)
    u = axis / np.linalg.norm(axis)
    mid = 0.5 * (np.asarray(centre_a, float) + np.asarray(centre_b, float))
    along = (pos - mid) @ u
    near = np.abs(along) < 1.0
    if near.sum() < 3:
        return 0.0
    radial = np.linalg.norm((pos[near] - mid) - np.outer(along[near], u), axis=1)
    return float(np.percentile(radial, 90) + 1.0)


def fusion_geometry(positions: np.ndarray, labels: np.ndarray) -> FusionGeometry:
    """Centre distance, neck radius, crossed fraction and gyration AR (module notes)."""
    pos = np.asarray(positions, float)
    lab = np.asarray(labels)
    if pos.ndim != 2 or pos.shape[1] != 3 or len(lab) != len(pos):
        raise UserError("positions, labels: expected (N, 3) positions and N labels")
    if not (lab == 0).any() or not (lab == 1).any():
        raise UserError("labels: both droplets (0 and 1) need cells")
    ca, cb = pos[lab == 0].mean(axis=0), pos[lab == 1].mean(axis=0)
    dist = float(np.linalg.norm(cb - ca))
    u = (cb - ca) / dist
    side = (pos - 0.5 * (ca + cb)) @ u
    crossed = float(((side > 0) & (lab == 0)).sum() + ((side < 0) & (lab == 1)).sum())
    ev = np.linalg.eigvalsh(np.cov((pos - pos.mean(axis=0)).T))
    return FusionGeometry(
        dist, neck_radius(pos, ca, cb), crossed / len(pos), float(np.sqrt(ev[-1] / ev[0]))
    )


@dataclass(frozen=True)
class FusionClassification:
    """Fusion, inter-diffusion or neither, from series of a run (module notes)."""

    verdict: str
    aspect_ratio_change: float
    centre_distance_change: float
    neck_radius_change: float
    crossed_fraction_change: float
    reason: str

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def classify_fusion(
    aspect_ratio: np.ndarray,
    centre_distance: np.ndarray,
    neck: np.ndarray,
    crossed_fraction: np.ndarray,
    *,
    ar_drop: float = 0.05,
) -> FusionClassification:
    """Tell fusion from inter-diffusion (first against last tenth of each series).

    ``fusion`` when the hull aspect ratio falls by more than ``ar_drop`` (relative) and the
    centres approach; ``inter-diffusion`` when the aspect ratio does not fall that much but
    the crossed fraction grows by more than 0.02; else ``neither``.
    """

    def change(x: np.ndarray) -> tuple[float, float, float]:
        x = np.asarray(x, float)
        k = max(1, len(x) // 10)
        a, b = float(np.nanmean(x[:k])), float(np.nanmean(x[-k:]))
        return a, b, b - a

    ar0, ar1, dar = change(aspect_ratio)
    d0, d1, dd = change(centre_distance)
    _, _, dn = change(neck)
    c0, c1, dc = change(crossed_fraction)
    text = (
        f"hull AR {ar0:.3g} -> {ar1:.3g}, centres {d0:.3g} -> {d1:.3g} R, "
        f"crossed fraction {c0:.2f} -> {c1:.2f}"
    )
    if dar < -ar_drop * ar0 and dd < 0:
        verdict = "fusion"
    elif dc > 0.02:
        verdict = "inter-diffusion"
    else:
        verdict = "neither"
    return FusionClassification(verdict, dar, dd, dn, dc, text)


# -- images ---------------------------------------------------------------------------
def segment_aggregate(
    image: np.ndarray, *, sigma: float = 2.0, polarity: str = "auto"
) -> np.ndarray:
    """Boolean mask of the aggregate in a 2D image (method in the module notes).

    Parameters
    ----------
    image : ndarray (rows, cols)
        Grey-level image.
    sigma : float
        Gaussian smoothing width (pixels); 0 for none.
    polarity : {"auto", "bright", "dark"}
        Whether the aggregate is brighter or darker than the background.

    Returns
    -------
    ndarray (rows, cols) of bool
        Empty if nothing is segmented.
    """
    from skimage.filters import threshold_otsu

    if polarity not in POLARITIES:
        raise UserError(f"polarity: {polarity!r} is not one of {', '.join(POLARITIES)}")
    img = np.asarray(image, dtype=float)
    if img.ndim != 2:
        raise UserError(f"image: expected a 2D frame, got shape {img.shape}")
    smooth = ndimage.gaussian_filter(img, sigma) if sigma > 0 else img
    if np.ptp(smooth) == 0:
        return np.zeros(img.shape, dtype=bool)
    thr = threshold_otsu(smooth)
    bright = smooth > thr
    if polarity == "auto":
        border = np.concatenate([bright[0], bright[-1], bright[:, 0], bright[:, -1]])
        polarity = "dark" if border.mean() > 0.5 else "bright"
    fg = bright if polarity == "bright" else ~bright
    labels, n = ndimage.label(fg)
    if n == 0:
        return np.zeros(img.shape, dtype=bool)
    sizes = np.bincount(labels.ravel())[1:]
    mask = labels == (int(np.argmax(sizes)) + 1)
    return ndimage.binary_fill_holes(mask)


def mask_aspect_ratio(mask: np.ndarray, pixel_size: float = 1.0) -> HullAspectRatio:
    """Hull aspect ratio of a 2D mask; coordinates (x = column, y = row) × ``pixel_size``.

    The hull is that of the mask's outline at sub-pixel resolution (the 0.5 level of the
    mask); the centre is the centroid of the mask's pixel centres. Pixelisation biases the
    major axis up and the minor axis down by up to about one pixel.
    """
    from skimage.measure import find_contours  # heavy import, only when images are used

    m = np.asarray(mask, dtype=bool)
    if m.sum() < 3:
        raise UserError("mask: fewer than 3 foreground pixels (nothing segmented)")
    # Sub-pixel outline: the 0.5 level of the mask, midway between inside and outside
    # pixel centres (marching squares), so a disc of radius r has a hull of radius ≈ r.
    contours = find_contours(np.pad(m.astype(float), 1), 0.5)
    pts = np.concatenate(contours)[:, ::-1] - 1.0  # (row, col) → (x, y), undo the pad
    rr, cc = np.nonzero(m)
    centre = np.array([cc.mean(), rr.mean()])
    res = hull_aspect_ratio(pts, centre=centre)
    s = float(pixel_size)
    return HullAspectRatio(
        res.aspect_ratio,
        res.major * s,
        res.minor * s,
        res.centre * s,
        res.major_ends * s,
        res.minor_foot * s,
        res.vertices * s,
        res.simplices,
    )
