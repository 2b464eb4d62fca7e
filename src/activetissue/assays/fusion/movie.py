"""Fusion of real aggregates: the aspect ratio of the pair in a 2D TIFF movie, and its decay."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from activetissue.analysis.fusion import fusion_verdict
from activetissue.analysis.shape import fit_aspect_ratio, mask_aspect_ratio, segment_aggregate
from activetissue.assays.common import write_csv_atomic
from activetissue.errors import UserError
from activetissue.io.jsonio import write_json
from activetissue.units import quantity_dict, to_unit

MOVIE_COLUMNS = ["frame", "time_min", "aspect_ratio", "major_um", "minor_um", "area_um2"]
"""The columns of a movie's ``aspect_ratio.csv`` (µm, min)."""


def read_movie(path: Path, first_frame: int) -> np.ndarray:
    """The frames of a TIFF stack as (frames, rows, cols), RGB averaged to grey.

    Raises
    ------
    UserError
        No such file, not a readable TIFF, not a stack of 2D frames, or ``first_frame``
        beyond its end.
    """
    import tifffile

    if not path.is_file():
        raise UserError(f"{path}: no such TIFF file")
    try:
        stack = np.asarray(tifffile.imread(path))
    except Exception as exc:  # tifffile raises several types for a bad file
        raise UserError(f"{path}: not a readable TIFF ({exc})") from None
    if stack.ndim == 4 and stack.shape[-1] in (3, 4):
        stack = stack[..., :3].mean(axis=-1)
    if stack.ndim == 2:
        stack = stack[None]
    if stack.ndim != 3:
        raise UserError(f"{path}: expected a stack of 2D frames, got shape {stack.shape}")
    if not 0 <= first_frame < len(stack):
        raise UserError(f"first_frame: {first_frame} out of range (movie has {len(stack)})")
    return stack


def analyze_fusion_movie(
    tif_path: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    *,
    pixel_size: str | float,
    frame_interval: str | float,
    sigma: float = 2.0,
    polarity: str = "auto",
    first_frame: int = 0,
    bootstrap: int = 200,
    seed: int = 0,
) -> dict[str, Any]:
    """Aspect ratio of a fusing aggregate pair in a 2D TIFF movie, and its decay fit.

    Parameters
    ----------
    tif_path : path
        A TIFF stack (frames, rows, cols), grey or RGB (averaged to grey).
    out_dir : path
        Receives summary.json, aspect_ratio.csv, aspect_ratio.png and overlay.png (hull
        on the first and last frames).
    pixel_size : str or float
        Pixel size, e.g. "0.86um" (a bare number is µm).
    frame_interval : str or float
        Time between frames, e.g. "2min" (a bare number is min).
    sigma : float
        Width (pixels) of the Gaussian smoothing before the segmentation
        (:func:`activetissue.analysis.shape.segment_aggregate`).
    polarity : {"auto", "bright", "dark"}
        Whether the aggregate is brighter or darker than the background ("auto": found from
        the image).
    first_frame : int
        Frames before this one are ignored (t = 0 at this frame).
    bootstrap : int
        Block-bootstrap refits of the fit (0: covariance errors only).
    seed : int
        Seed of the bootstrap.

    Returns
    -------
    dict
        The summary written to ``summary.json``; τ_f in min.
    """
    px = to_unit(pixel_size, "um", what="pixel_size")
    dt_min = to_unit(frame_interval, "min", what="frame_interval")
    if not px > 0 or not dt_min > 0:
        raise UserError("pixel_size, frame_interval: must be > 0")
    path = Path(tif_path)
    stack = read_movie(path, first_frame)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows, hulls = [], []
    for k in range(first_frame, len(stack)):
        mask = segment_aggregate(stack[k], sigma=sigma, polarity=polarity)
        if mask.sum() < 3:
            raise UserError(f"{path}: frame {k}: nothing segmented (try polarity or sigma)")
        h = mask_aspect_ratio(mask, px)
        hulls.append(h)
        area = float(mask.sum()) * px**2
        rows.append([k, (k - first_frame) * dt_min, h.aspect_ratio, h.major, h.minor, area])
    table = pd.DataFrame(rows, columns=MOVIE_COLUMNS)
    write_csv_atomic(out / "aspect_ratio.csv", table)
    t, ar = table["time_min"].to_numpy(), table["aspect_ratio"].to_numpy()
    fit = fusion_verdict(fit_aspect_ratio(t, ar, t0=0.0, bootstrap=bootstrap, seed=seed), t, ar)
    from activetissue.plots import save_figure
    from activetissue.plots.assays import plot_aspect_ratio, plot_image_overlay

    fig = plot_aspect_ratio(
        table["time_min"],
        table["aspect_ratio"],
        fit=fit,
        time_unit="min",
        label="2D hull (image)",
        title=path.name,
    )
    save_figure(fig, out / "aspect_ratio.png", dpi=120)
    fig = plot_image_overlay(
        [stack[first_frame], stack[-1]],
        [hulls[0], hulls[-1]],
        pixel_size=px,
        titles=[f"frame {first_frame}", f"frame {len(stack) - 1}"],
    )
    save_figure(fig, out / "overlay.png", dpi=120)
    ok = fit.converged
    summary = {
        "protocol": "fusion_movie",
        "source": str(path),
        "frames": len(rows),
        "options": {
            "pixel_size_um": px,
            "frame_interval_min": dt_min,
            "sigma": sigma,
            "polarity": polarity,
            "first_frame": first_frame,
            "bootstrap": bootstrap,
            "seed": seed,
        },
        "segmentation": "Gaussian smoothing, Otsu threshold, largest component, holes filled",
        "minor_axis": "twice the largest circle about the mask centroid inside the hull",
        "aspect_ratio": {"initial": rows[0][2], "final": rows[-1][2]},
        "fit": fit.to_dict(),
        "decay_time": quantity_dict(
            fit.tau if ok else None,
            fit.tau_error if ok else None,
            "min",
            note="" if ok else fit.message,
        ),
        "AR_inf": quantity_dict(
            fit.plateau if ok else None, fit.plateau_error if ok else None, "1"
        ),
        "files": {
            "aspect_ratio": "aspect_ratio.csv",
            "figure": "aspect_ratio.png",
            "overlay": "overlay.png",
        },
    }
    write_json(out / "summary.json", summary)
    return summary
