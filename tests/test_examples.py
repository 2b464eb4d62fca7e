"""The examples work: every sweep file of examples/ loads, every script there runs at a small
size, and so do the scripts that used to live there and now are tools.

examples/ holds the sweep files that ``activetissue sweep`` takes (examples/sweeps/). A script
that writes a docs page or the evidence a page is generated from is a tool (tools/): the four
scripts that were in examples/ are, and they are run here at small sizes (in tmp_path), since
nothing else runs them.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from activetissue.sweep.spec import load_spec
from activetissue.sweep.store import empty_row, rows_dir, write_row

REPO = Path(__file__).resolve().parents[1]
EXAMPLES = REPO / "examples"
TOOLS = REPO / "tools"
SWEEPS = sorted((EXAMPLES / "sweeps").rglob("*.toml"))
ROUNDS = {
    # p_t 0.056 τ in its grid, at dt = 0.01 τ: deterministic renewal runs 6 steps (0.06 τ)
    "sweeps/ring_point/per_cell_per_step.toml",
    "sweeps/ring_point/per_cell_persistent.toml",
    # its one point, p_t 0.056 τ, is 7 steps of dt = 0.008 τ; the loader also checks the base
    # [model] (the preset's p_t 0.06 τ, which no point runs) at that dt
    "sweeps/readings/paper_point_pt.toml",
}

# Each script of examples/ and its arguments for a small run in CI, with what it must leave
# in its folder (a test below fails for a script that is not listed here).
SCRIPT_RUNS: dict[str, tuple[list[str], list[str]]] = {}


def run_script(script: Path, args: list[str], cwd: Path, **env: str) -> subprocess.CompletedProcess:
    result = subprocess.run(
        [sys.executable, str(script), *args],
        cwd=cwd,
        env={**os.environ, "MPLBACKEND": "Agg", **env},
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, f"{script.name} {' '.join(args)}:\n{result.stderr[-3000:]}"
    return result


def _sweep_param(path: Path):
    name = path.relative_to(EXAMPLES).as_posix()
    marks = [pytest.mark.rounds_persistence] if name in ROUNDS else []
    return pytest.param(path, id=name, marks=marks)


@pytest.mark.parametrize("path", [_sweep_param(p) for p in SWEEPS])
def test_sweep_file_loads(path: Path) -> None:
    """Each sweep file loads at both resolutions (every point's parameters validated)."""
    for resolution in (None, "full"):
        spec = load_spec(path, resolution=resolution)
        tasks = spec.tasks()
        assert tasks and spec.run.steps > 0
        assert len({t.key for t in tasks}) == len(tasks)


def test_sweep_files_are_found() -> None:
    assert len(SWEEPS) >= 10 and (EXAMPLES / "sweeps" / "fig3b.toml") in SWEEPS
    assert ROUNDS <= {p.relative_to(EXAMPLES).as_posix() for p in SWEEPS}


def test_every_example_script_has_a_small_run() -> None:
    scripts = sorted(p.name for p in EXAMPLES.rglob("*.py"))
    assert scripts == sorted(SCRIPT_RUNS), (
        "each script of examples/ needs a small-size run in SCRIPT_RUNS (tests/test_examples.py);"
        " a script that writes a docs page or evidence belongs in tools/"
    )


@pytest.mark.parametrize("name", sorted(SCRIPT_RUNS))
def test_example_script_runs(name: str, tmp_path: Path) -> None:
    args, outputs = SCRIPT_RUNS[name]
    run_script(EXAMPLES / name, args, tmp_path)
    for output in outputs:
        assert (tmp_path / output).exists(), output


# The tools that were examples.


def test_scorecard_runs_small(tmp_path: Path) -> None:
    """tools/scorecard.py, every default stage, on 500 cells (g(r) needs its core) for a few τ."""
    args = ["--reading", "per_cell", "--sigma", "0.92", "--pt", "0.06", "--cells", "500"]
    args += ["--equilibrate", "2", "--hold", "10", "--fusion-time", "20", "--release-time", "20"]
    run_script(TOOLS / "scorecard.py", [*args, "--out", "score"], tmp_path)
    card = json.loads((tmp_path / "score" / "scorecard.json").read_text(encoding="utf-8"))
    assert set(card["wall_time_s"]) == {"droplet", "gofr", "compression", "release", "fusion"}
    assert card["cells"] == 500 and card["reading"].startswith("per_cell, per_step")
    assert len(card["fusion"]["rows"]) == 2 and len(card["release"]["rows"]) == 2
    assert (tmp_path / "score" / "compression" / "force.csv").is_file()


def test_evidence_tables_tabulates_a_store(tmp_path: Path) -> None:
    """tools/evidence_tables.py: one row per point, the seed means, the unresolved marked."""
    store = tmp_path / "sweep"
    for k, (sigma, seed, D) in enumerate([(0.6, 1, 1e-4), (0.6, 2, 3e-4), (0.8, 1, math.nan)]):
        row = empty_row()
        row.update(key=f"k{k}", point=int(sigma == 0.8), replicate=seed - 1, seed=seed)
        row.update({"status": "ok", "model.active_force": sigma, "D": D, "alpha": 1.0})
        row.update(D_resolved=D == D, t_c_resolved=True, t_c=50.0, wall_time=60.0)
        write_row(rows_dir(store), row)
    out = run_script(TOOLS / "evidence_tables.py", [str(store)], tmp_path).stdout
    lines = out.splitlines()
    assert lines[0] == "### sweep" and lines[2].startswith("| active_force | D | α | t_c |")
    assert lines[4].startswith("| 0.6 | 0.0002 | 1.00 | 50 |") and lines[4].endswith("| 2 |")
    assert lines[5].startswith("| 0.8 | —† | 1.00 | 50 |")
    assert "3 runs, 3 CPU-minutes in all." in out


def test_ring_point_report_reads_an_empty_folder(tmp_path: Path) -> None:
    """tools/ring_point_report.py: every part missing reads "not run"."""
    out = run_script(TOOLS / "ring_point_report.py", [str(tmp_path)], tmp_path).stdout
    assert "isotropy: not run" in out and "## scorecard" in out


def test_isotropy_evidence_imports_its_helpers(tmp_path: Path) -> None:
    """tools/isotropy_evidence.py runs the isotropy tests' statistics (tests/model/ runs them
    at the same sizes): here only that it starts, its helpers found from the repository."""
    out = run_script(TOOLS / "isotropy_evidence.py", ["--help"], tmp_path, PYTHONPATH=str(REPO))
    assert "--out" in out.stdout
