"""Figure of a slab's surface tension: density and P_N − P_T across the slab, γ(t).

Drawn into ``ax`` when given, else on a new :class:`matplotlib.figure.Figure`; the figure is
returned and nothing is written (the assay writes it with
:func:`activetissue.plots.save_figure` at ``dpi=120``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from matplotlib.figure import Figure

from activetissue.analysis.tension import SlabTension
from activetissue.plots.figures import supplied_axes


def plot_tension(
    result: SlabTension,
    *,
    gamma: dict[str, Any] | None = None,
    times: Sequence[float] | None = None,
    ax: Any = None,
) -> Figure:
    """Two panels: the profiles across the slab (z in R from its middle) and γ(t).

    ``gamma`` is the summary's ``surface_tension`` entry, for the title; ``times`` the
    samples' times (τ; default their index). ``ax``: the two Axes (profiles, γ(t)); default
    a new figure with the two side by side.
    """
    if ax is None:
        fig = Figure(figsize=(9.0, 3.6), layout="constrained")
        ax, bx = fig.subplots(1, 2)
    else:
        fig, (ax, bx) = supplied_axes(ax, 2, "plot_tension")
    ax.plot(result.z, result.density, color="0.3", label="density (cells/R³)")
    ax.set_xlabel("z from the slab's middle (R)")
    ax.set_ylabel("cells per R³")
    ax2 = ax.twinx()
    ax2.plot(result.z, result.stress_difference, color="C3", label="$P_N - P_T$")
    ax2.axhline(0.0, color="C3", lw=0.5, ls=":")
    ax2.set_ylabel("$P_N - P_T$ (K/R)", color="C3")
    ax.set_title("profiles across the slab")
    t = list(range(len(result.samples))) if times is None else times
    bx.plot(t, result.samples, lw=0.6, color="C0")
    bx.axhline(result.value, color="k", lw=1.0)
    bx.set_xlabel("sample" if times is None else "time (τ)")
    bx.set_ylabel("γ (K)")
    title = f"γ = {result.value:.3g} ± {result.error:.2g} K"
    if gamma and gamma.get("physical", {}).get("value") is not None:
        phys = gamma["physical"]
        title += f"\n= {phys['value']:.3g} ± {phys['error']:.2g} dyn/cm"
    bx.set_title(title)
    return fig
