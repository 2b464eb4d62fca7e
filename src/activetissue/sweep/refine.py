"""The numerical core of calibration: χ² of targets, grid optimum, response-surface refinement.

See :mod:`activetissue.sweep.calibrate` for the method. Everything here works on plain
arrays and on rows of a store, so it is tested without running simulations.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import pandas as pd

from activetissue.sweep.phase import Grid

SUMMARY_OBSERVABLES = ("D", "alpha", "t_c", "tau_star", "phi", "max_overlap", "contacts_per_cell")


@dataclass(frozen=True)
class Target:
    """A simulated observable to match: ``value`` ± ``error`` (log10 space if ``log``)."""

    name: str
    value: float
    error: float
    log: bool = False

    @property
    def goal(self) -> float:
        return math.log10(self.value) if self.log else self.value

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def _transform(values: np.ndarray, sems: np.ndarray, log: bool) -> tuple[np.ndarray, np.ndarray]:
    if not log:
        return values, sems
    with np.errstate(invalid="ignore", divide="ignore"):
        ok = values > 0
        return (
            np.where(ok, np.log10(np.where(ok, values, 1.0)), np.nan),
            np.where(ok, sems / (np.where(ok, values, 1.0) * math.log(10)), np.nan),
        )


def chi2(
    preds: dict[str, np.ndarray], sems: dict[str, np.ndarray], targets: Sequence[Target]
) -> np.ndarray:
    """Σ ((O − T)/s)², s² = target error² + seed standard error² (NaN where O is missing)."""
    total = 0.0
    for t in targets:
        v, s = _transform(np.asarray(preds[t.name], float), np.asarray(sems[t.name], float), t.log)
        s = np.where(np.isfinite(s), s, 0.0)
        # A floor keeps an exact target (no error given, no seed scatter) finite.
        floor = (1e-6 * max(abs(t.goal), 1e-12)) ** 2
        total = total + (v - t.goal) ** 2 / np.maximum(t.error**2 + s**2, floor)
    return np.asarray(total, dtype=float)


def feasible(
    preds: dict[str, np.ndarray],
    constraints: dict[str, Any],
    alpha_range: tuple[float, float] | None,
    unstable: np.ndarray | None = None,
) -> np.ndarray:
    """Where D > D_min, the point is stable and α is in range (if asked)."""
    with np.errstate(invalid="ignore"):
        ok = np.asarray(preds["D"] > constraints["D_min"])
        if unstable is not None:
            ok = ok & ~(unstable >= constraints["unstable_fraction"])
        if alpha_range is not None:
            ok = ok & (preds["alpha"] >= alpha_range[0]) & (preds["alpha"] <= alpha_range[1])
    return ok


def _names(targets: Sequence[Target], alpha_range: Any) -> list[str]:
    names = {t.name for t in targets} | {"D"}
    if alpha_range is not None:
        names.add("alpha")
    return sorted(names)


def param_errors(
    jac: np.ndarray, s_exp: np.ndarray, s_sim: np.ndarray, axes: Sequence[str]
) -> dict[str, dict[str, float | None]]:
    """Parameter standard errors from J (targets × params): experimental, seed, combined.

    cov = (Jᵀ S⁻² J)⁻¹; a direction the targets do not constrain (rank-deficient J) gives
    None for the parameters it involves.
    """
    out: dict[str, dict[str, float | None]] = {}
    for label, s in (
        ("experimental", s_exp),
        ("seed_scatter", s_sim),
        ("combined", np.hypot(s_exp, s_sim)),
    ):
        s = np.asarray(s, dtype=float)
        if not np.any(s > 0):  # no error of this kind: the parameters are exact
            out[label] = dict.fromkeys(axes, 0.0)
            continue
        s = np.where(s > 0, s, 1e-9 * s[s > 0].min())
        fisher = jac.T @ (jac / s[:, None] ** 2)
        errs: dict[str, float | None] = {}
        if not np.all(np.isfinite(fisher)):
            out[label] = dict.fromkeys(axes)
            continue
        _, sv, vt = np.linalg.svd(fisher)
        tol = 1e-10 * (sv.max() if sv.size and sv.max() > 0 else 1.0)
        good = sv > tol
        cov = (vt[good].T / sv[good]) @ vt[good]
        null = vt[~good]
        for i, a in enumerate(axes):
            involved = null.size and np.any(np.abs(null[:, i]) > 1e-6)
            errs[a] = None if involved else float(math.sqrt(max(cov[i, i], 0.0)))
        out[label] = errs
    return out


# --------------------------------------------------------------------------- grid stage


def _interpolate(grid: Grid, name: str, pts: np.ndarray, sem: bool = False) -> np.ndarray:
    from scipy.interpolate import RegularGridInterpolator

    values = (grid.sem if sem else grid.mean)[name] if name != "unstable" else grid.unstable
    f = RegularGridInterpolator(grid.values, values, bounds_error=False, fill_value=np.nan)
    return f(pts)


def grid_optimum(
    grid: Grid,
    targets: Sequence[Target],
    constraints: dict[str, Any],
    alpha_range: tuple[float, float] | None = None,
    fine: int | None = None,
) -> dict[str, Any]:
    """Least-χ² feasible point of the linearly interpolated grid (and the best node)."""
    k = len(grid.axes)
    n = fine or {1: 401, 2: 161}.get(k, 41)
    axes_fine = [np.linspace(v[0], v[-1], n) for v in grid.values]
    pts = np.stack([m.ravel() for m in np.meshgrid(*axes_fine, indexing="ij")], axis=1)
    names = _names(targets, alpha_range)
    preds = {nm: _interpolate(grid, nm, pts) for nm in names}
    sems = {nm: _interpolate(grid, nm, pts, sem=True) for nm in names}
    unstable = _interpolate(grid, "unstable", pts)
    c2 = chi2(preds, sems, targets)
    ok = feasible(preds, constraints, alpha_range, unstable) & np.isfinite(c2)
    is_feasible = bool(ok.any())
    pick = np.where(ok, c2, np.inf) if is_feasible else np.where(np.isfinite(c2), c2, np.inf)
    if not np.isfinite(pick).any():
        return {
            "best": {},
            "chi2": None,
            "feasible": False,
            "observables": {},
            "errors": {},
            "node": {},
        }
    i = int(np.argmin(pick))
    best = {a: float(pts[i, j]) for j, a in enumerate(grid.axes)}
    obs = {nm: {"value": float(preds[nm][i]), "error": float(sems[nm][i])} for nm in names}
    # Jacobian of the interpolated targets (central differences of half a fine step).
    steps = np.array([(v[-1] - v[0]) / (n - 1) for v in grid.values])
    jac = np.zeros((len(targets), k))
    for j in range(k):
        hi, lo = pts[i].copy(), pts[i].copy()
        hi[j] = min(hi[j] + steps[j], grid.values[j][-1])
        lo[j] = max(lo[j] - steps[j], grid.values[j][0])
        for t_i, t in enumerate(targets):
            a = _transform(_interpolate(grid, t.name, hi[None]), np.zeros(1), t.log)[0][0]
            b = _transform(_interpolate(grid, t.name, lo[None]), np.zeros(1), t.log)[0][0]
            jac[t_i, j] = (a - b) / (hi[j] - lo[j]) if hi[j] > lo[j] else 0.0
    s_exp = np.array([t.error for t in targets])
    s_sim = np.array(
        [
            _transform(np.array([preds[t.name][i]]), np.array([sems[t.name][i]]), t.log)[1][0]
            for t in targets
        ]
    )
    s_sim = np.where(np.isfinite(s_sim), s_sim, 0.0)
    errors = param_errors(np.nan_to_num(jac), s_exp, s_sim, grid.axes)["combined"]
    mesh = np.meshgrid(*grid.values, indexing="ij")
    node_pts = np.stack([m.ravel() for m in mesh], axis=1)
    node_c2 = chi2(
        {nm: grid.mean[nm].ravel() for nm in names},
        {nm: grid.sem[nm].ravel() for nm in names},
        targets,
    )
    node_ok = feasible(
        {nm: grid.mean[nm].ravel() for nm in names}, constraints, alpha_range, grid.unstable.ravel()
    )
    node_pick = np.where(node_ok & np.isfinite(node_c2), node_c2, np.inf)
    node = {}
    if np.isfinite(node_pick).any():
        j = int(np.argmin(node_pick))
        node = {a: float(node_pts[j, q]) for q, a in enumerate(grid.axes)} | {
            "chi2": float(node_c2[j])
        }
    return {
        "best": best,
        "chi2": float(c2[i]),
        "feasible": is_feasible,
        "observables": obs,
        "errors": errors,
        "node": node,
        "method": "linear interpolation of seed means on a fine grid",
    }


# --------------------------------------------------------------------------- refinement


def design(k: int) -> np.ndarray:
    """Design points in [-1, 1]^k: 3^k factorial (k ≤ 2), face-centred composite (k ≥ 3)."""
    if k <= 2:
        return np.array(list(itertools.product((-1.0, 0.0, 1.0), repeat=k)))
    corners = np.array(list(itertools.product((-1.0, 1.0), repeat=k)))
    axial = np.vstack([np.eye(k), -np.eye(k)])
    return np.vstack([np.zeros((1, k)), axial, corners])


def quadratic_terms(u: np.ndarray) -> np.ndarray:
    """Columns 1, u_i, u_i u_j (i ≤ j) of a full quadratic in u (m, k)."""
    m, k = u.shape
    cols = [np.ones(m)] + [u[:, i] for i in range(k)]
    cols += [u[:, i] * u[:, j] for i in range(k) for j in range(i, k)]
    return np.stack(cols, axis=1)


def fit_quadratic(u: np.ndarray, y: np.ndarray, w: np.ndarray) -> np.ndarray | None:
    """Weighted least-squares coefficients of a quadratic (None if too few points)."""
    ok = np.isfinite(y) & (w > 0)
    x = quadratic_terms(u[ok])
    if ok.sum() < x.shape[1]:
        # Not enough points for curvature: fall back to a linear model (zero curvature).
        xl = x[:, : 1 + u.shape[1]]
        if ok.sum() < xl.shape[1]:
            return None
        sw = np.sqrt(w[ok])
        coef_l = np.linalg.lstsq(xl * sw[:, None], y[ok] * sw, rcond=None)[0]
        return np.concatenate([coef_l, np.zeros(x.shape[1] - xl.shape[1])])
    sw = np.sqrt(w[ok])
    return np.linalg.lstsq(x * sw[:, None], y[ok] * sw, rcond=None)[0]


def quadratic_gradient(coef: np.ndarray, u: np.ndarray) -> np.ndarray:
    """∂/∂u of the quadratic at one point u (k,)."""
    k = len(u)
    g = coef[1 : 1 + k].copy()
    idx = 1 + k
    for i in range(k):
        for j in range(i, k):
            c = coef[idx]
            if i == j:
                g[i] += 2 * c * u[i]
            else:
                g[i] += c * u[j]
                g[j] += c * u[i]
            idx += 1
    return g


def point_means(rows: pd.DataFrame, axes: Sequence[str]) -> pd.DataFrame:
    """Seed means, standard errors, stable counts and unstable fraction per point."""
    cols = [f"model.{a}" for a in axes]
    out = []
    for values, grp in rows.groupby(cols, sort=True):
        values = values if isinstance(values, tuple) else (values,)
        rec: dict[str, Any] = dict(zip(axes, map(float, values), strict=True))
        ok = grp[grp["status"] == "ok"]
        rec["n"] = len(ok)
        rec["unstable"] = float((grp["status"] == "unstable").mean())
        for nm in SUMMARY_OBSERVABLES:
            v = ok[nm].to_numpy(float)
            v = v[np.isfinite(v)]
            rec[nm] = float(v.mean()) if len(v) else math.nan
            rec[f"{nm}_sem"] = float(v.std(ddof=1) / math.sqrt(len(v))) if len(v) > 1 else math.nan
        out.append(rec)
    return pd.DataFrame(out)


def refine(
    grid: Grid,
    start: dict[str, float],
    targets: Sequence[Target],
    constraints: dict[str, Any],
    alpha_range: tuple[float, float] | None,
    evaluate: Callable[[list[dict[str, Any]], str], pd.DataFrame],
    *,
    max_rounds: int = 2,
    dense: int | None = None,
) -> dict[str, Any]:
    """Response-surface refinement around ``start`` (see :mod:`activetissue.sweep.calibrate`)."""
    axes = list(grid.axes)
    k = len(axes)
    vmin = np.array([v[0] for v in grid.values])
    vmax = np.array([v[-1] for v in grid.values])
    center = np.array([start[a] for a in axes], dtype=float)
    spacing = np.array([float(np.min(np.diff(v))) for v in grid.values])
    names = _names(targets, alpha_range)
    rounds = []
    n_dense = dense or {1: 201, 2: 81}.get(k, 25)
    ugrid = np.stack(
        [m.ravel() for m in np.meshgrid(*[np.linspace(-1, 1, n_dense)] * k, indexing="ij")], axis=1
    )
    for r in range(max_rounds):
        lo = np.maximum(center - spacing, vmin)
        hi = np.minimum(center + spacing, vmax)
        mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
        half = np.where(half > 0, half, spacing * 1e-3)
        u_design = design(k)
        points = [
            {a: float(x) for a, x in zip(axes, mid + u * half, strict=True)} for u in u_design
        ]
        rows = evaluate(points, f"refine{r + 1}")
        means = point_means(rows, axes)
        u_obs = (means[axes].to_numpy(float) - mid) / half
        w = means["n"].to_numpy(float)
        coefs, sems = {}, {}
        for nm in names:
            log = nm == "D"
            y, s = _transform(means[nm].to_numpy(float), means[f"{nm}_sem"].to_numpy(float), log)
            coefs[nm] = fit_quadratic(u_obs, y, w)
            sems[nm] = float(np.nanmean(s)) if np.isfinite(s).any() else 0.0
        X = quadratic_terms(ugrid)
        preds = {}
        for nm in names:
            c = coefs[nm]
            p = X @ c if c is not None else np.full(len(ugrid), np.nan)
            preds[nm] = 10**p if nm == "D" else p
        sim_sem = {}
        for nm in names:
            sim_sem[nm] = np.full(len(ugrid), sems[nm])
            if nm == "D":  # fitted in log10; chi2 takes a linear standard error
                sim_sem[nm] = sems[nm] * preds[nm] * math.log(10)
        c2 = chi2(preds, sim_sem, targets)
        # Unstable design points: the part of the box nearest to them is excluded.
        bad = means["unstable"].to_numpy(float) >= constraints["unstable_fraction"]
        unstable = None
        if bad.any():
            d = ((ugrid[:, None, :] - u_obs[None, :, :]) ** 2).sum(axis=2)
            unstable = np.where(bad[np.argmin(d, axis=1)], 1.0, 0.0)
        ok = feasible(preds, constraints, alpha_range, unstable) & np.isfinite(c2)
        pick = np.where(ok, c2, np.inf) if ok.any() else np.where(np.isfinite(c2), c2, np.inf)
        i = int(np.argmin(pick))
        u_best = ugrid[i]
        x_best = mid + u_best * half
        rounds.append(
            {
                "round": r + 1,
                "box": {a: [float(lo[j]), float(hi[j])] for j, a in enumerate(axes)},
                "points": means.to_dict(orient="list"),
                "best": {a: float(x_best[j]) for j, a in enumerate(axes)},
                "chi2": float(c2[i]) if np.isfinite(c2[i]) else None,
                "feasible": bool(ok.any()),
            }
        )
        on_edge = (np.abs(u_best) > 0.95) & ((x_best > vmin + 1e-12) & (x_best < vmax - 1e-12))
        center = x_best
        if not on_edge.any():
            break
    # Errors at the optimum from the fitted surfaces.
    jac = np.zeros((len(targets), k))
    for t_i, t in enumerate(targets):
        c = coefs.get(t.name)
        if c is None:
            continue
        # Per unit of each parameter, in the target's scale (log10 for D, fitted so).
        jac[t_i] = quadratic_gradient(c, u_best) / half
    s_exp = np.array([t.error for t in targets])
    s_sim = np.array([sems[t.name] for t in targets])
    errors = param_errors(jac, s_exp, s_sim, axes)
    obs = {nm: {"value": float(preds[nm][i]), "error": float(sim_sem[nm][i])} for nm in names}
    return {
        "best": {a: float(x_best[j]) for j, a in enumerate(axes)},
        "observables": obs,
        "errors": errors,
        "rounds": rounds,
        "chi2": float(c2[i]) if np.isfinite(c2[i]) else None,
        "feasible": bool(ok.any()),
        "method": "local quadratic response surface (3^k design, ±1 grid spacing, weighted "
        "least squares on seed means; tau_star and phi linear, D in log10)",
    }


# --------------------------------------------------------------------------- reporting


def summarize_rows(rows: pd.DataFrame) -> dict[str, Any]:
    """Mean ± standard error (over stable runs) of each observable of a set of runs."""
    ok = rows[rows["status"] == "ok"]
    out: dict[str, Any] = {"runs": len(rows), "unstable": int((rows["status"] == "unstable").sum())}
    for nm in SUMMARY_OBSERVABLES:
        v = ok[nm].to_numpy(float)
        v = v[np.isfinite(v)]
        out[nm] = {
            "value": float(v.mean()) if len(v) else None,
            "error": float(v.std(ddof=1) / math.sqrt(len(v))) if len(v) > 1 else None,
            "n": len(v),
        }
    return out


def nearest_rows(df: pd.DataFrame, grid: Grid, best: dict[str, float]) -> pd.DataFrame:
    """Rows of the grid node nearest to ``best`` (distance in grid spacings)."""
    scale = np.array([float(np.ptp(v)) or 1.0 for v in grid.values])
    node = [
        float(v[np.argmin(np.abs(v - best[a]) / s)])
        for a, v, s in zip(grid.axes, grid.values, scale, strict=True)
    ]
    sel = df
    for a, v in zip(grid.axes, node, strict=True):
        sel = sel[np.isclose(sel[f"model.{a}"].astype(float), v)]
    for a, v in grid.fixed.items():
        if isinstance(v, float) and math.isfinite(v):
            sel = sel[np.isclose(sel[f"model.{a}"].astype(float), v)]
    return sel


def time_unit(d_sim: float | None, obs: dict[str, Any], targets: dict[str, Any]) -> dict[str, Any]:
    """τ = D_sim R² / D_exp in seconds, with its error (D_exp in µm²/min, R in µm)."""
    if d_sim is None or not math.isfinite(d_sim) or d_sim <= 0:
        return {
            "value": None,
            "error": None,
            "D_sim": d_sim,
            "note": "no positive D at the best fit",
        }
    d = obs.get("D") or {}
    d_err = d.get("error") if isinstance(d, dict) else None
    if d_err is not None and not math.isfinite(d_err):
        d_err = None  # a prediction without an error (one run per point): D's and R's remain
    tau_min = d_sim * targets["radius"] ** 2 / targets["D"]
    rel = math.sqrt(
        (targets["D_error"] / targets["D"]) ** 2
        + (2 * targets["radius_error"] / targets["radius"]) ** 2
        + ((d_err or 0.0) / d_sim) ** 2
    )
    return {
        "value": tau_min * 60.0,
        "error": tau_min * 60.0 * rel,
        "D_sim": d_sim,
        "D_sim_error": d_err,
    }


def mismatches(
    obs: dict[str, Any],
    targets: Sequence[Target],
    constraints: dict[str, Any],
    reading: dict[str, Any],
    known_time_unit: float | None,
) -> list[str]:
    """Plain statements of every target or constraint the best fit misses (empty: none)."""
    out = []
    reading_text = ", ".join(f"{k}={v}" for k, v in reading.items())
    for t in targets:
        o = obs.get(t.name) or {}
        v, e = o.get("value"), o.get("error") or 0.0
        if v is None or not math.isfinite(v):
            out.append(f"{t.name}: not measured at the best fit")
            continue
        vv, ee = _transform(np.array([v]), np.array([e]), t.log)
        if not np.isfinite(vv[0]):
            out.append(f"{t.name} = {v:.3g}: cannot be compared in log scale")
            continue
        if abs(vv[0] - t.goal) > 2 * math.hypot(t.error, float(np.nan_to_num(ee[0]))):
            out.append(
                f"{t.name} = {v:.3g} ± {e:.2g} at the best fit, target {t.value:.3g} "
                f"(±{t.error:.2g}{' in log10' if t.log else ''})"
            )
    d = (obs.get("D") or {}).get("value")
    if d is not None and math.isfinite(d) and d <= constraints["D_min"]:
        out.append(
            f"D = {d:.3g} R^2/tau at the best fit is below {constraints['D_min']:g}: arrested"
        )
    if out:
        out.append(f"model reading used: {reading_text}")
    return out
