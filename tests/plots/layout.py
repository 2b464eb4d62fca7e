"""What a reader of a figure sees: nothing outside the canvas, no tick labels run together.

:func:`layout_problems` draws a figure (Agg, at its own dpi) and lists, one line each,

* the parts of its tight bounding box (every visible artist: labels, titles, legends) that
  lie outside the canvas, i.e. what a saved PNG cuts off;
* pairs of neighbouring tick labels of one axis whose boxes overlap (``2×10⁰3×10⁰``).

It is used on every figure of :mod:`activetissue.plots` (``tests/plots/test_layout.py``) and
on the figures the tutorials draw (``tests/docs/test_tutorials.py``).
"""

from __future__ import annotations

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

TOLERANCE_PX = 1.0


def _tick_labels(axis, renderer):
    ax = axis.axes
    lo, hi = sorted(axis.get_view_interval())
    boxes = []
    for tick in axis.get_major_ticks() + axis.get_minor_ticks():
        loc = tick.get_loc()
        if loc is None or not (lo - 1e-12 * abs(lo) <= loc <= hi + 1e-12 * abs(hi)):
            continue
        for label in (tick.label1, tick.label2):
            if label.get_visible() and label.get_text().strip() and ax.get_visible():
                boxes.append((label.get_text(), label.get_window_extent(renderer)))
    return boxes


def layout_problems(fig: Figure, name: str = "figure") -> list[str]:
    """Clipped parts and overlapping tick labels of ``fig`` (empty when it reads well)."""
    if fig.canvas is None or not isinstance(fig.canvas, FigureCanvasAgg):
        FigureCanvasAgg(fig)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    out = []
    tight = fig.get_tightbbox(renderer)  # inches
    width, height = fig.get_size_inches()
    tol = TOLERANCE_PX / fig.dpi
    for side, beyond in (
        ("left", -tight.x0),
        ("bottom", -tight.y0),
        ("right", tight.x1 - width),
        ("top", tight.y1 - height),
    ):
        if beyond > tol:
            out.append(f"{name}: {beyond * fig.dpi:.0f} px cut off at the {side}")
    for k, ax in enumerate(fig.axes):
        if not ax.get_visible() or ax.name == "3d":
            continue
        for axis_name, axis in (("x", ax.xaxis), ("y", ax.yaxis)):
            boxes = _tick_labels(axis, renderer)
            for i in range(len(boxes)):
                for j in range(i + 1, len(boxes)):
                    (ta, a), (tb, b) = boxes[i], boxes[j]
                    if a.overlaps(b) and (
                        min(a.x1, b.x1) - max(a.x0, b.x0) > 0.5
                        and min(a.y1, b.y1) - max(a.y0, b.y0) > 0.5
                    ):
                        out.append(
                            f"{name}: axes {k} {axis_name} tick labels {ta!r} and {tb!r} overlap"
                        )
    return out
