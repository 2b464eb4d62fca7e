"""The package keeps the names the module had, and importing it stays cheap."""

from __future__ import annotations

import subprocess
import sys

import activetissue.reproduce as rep

NAMES = (
    "DEFAULT_STAGES",
    "DT",
    "FIGURE_CAPTIONS",
    "MODES",
    "SENSITIVITY_PARAMETERS",
    "SIZES",
    "STAGES",
    "TENSION_MIN_CELLS",
    "Progress",
    "agreement",
    "fmt",
    "gofr_peaks",
    "make_figures",
    "measure_frames",
    "render_html",
    "render_markdown",
    "report_rows",
    "reproduce",
    "stage_sizes",
    "table_lines",
)


def test_old_names_are_importable():
    for name in NAMES:
        assert getattr(rep, name) is not None, name
    assert set(NAMES) <= set(rep.__all__)


def test_import_does_not_load_the_plots_or_the_analysis():
    code = (
        "import sys, activetissue.reproduce; "
        "print(sorted(m for m in ('matplotlib', 'activetissue.analysis', 'activetissue.plots') "
        "if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
