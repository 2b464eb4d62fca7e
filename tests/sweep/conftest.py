"""Fixtures of the sweep tests: a tiny droplet file and tiny sweep files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from activetissue.assays.droplet.record import DropletReport
from activetissue.assays.droplet.write import save_droplet
from activetissue.model.state import Tissue


def lattice_cluster(seed: int = 0) -> Tissue:
    """48 cells on a jittered cubic lattice (spacing 1.8 R): cheap to run, no preparation."""
    g = np.arange(4) * 1.8
    pos = np.stack(np.meshgrid(g, g, g[:3], indexing="ij"), -1).reshape(-1, 3)
    rng = np.random.default_rng(seed)
    pos = pos + rng.normal(0.0, 0.05, pos.shape)
    return Tissue(pos - pos.mean(axis=0), rng.triangular(0.95, 1.0, 1.05, len(pos)))


@pytest.fixture(scope="session")
def droplet_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("sweep-droplet") / "lattice.gsd"
    save_droplet(path, lattice_cluster(), DropletReport(cells=48, seed=0, box_length=0.0))
    return path


def sweep_text(
    droplet: Path | None,
    *,
    axes: str = "model.active_force = [0.2, 0.4]\nmodel.adhesion = [0.0, 0.08]",
    seeds: int = 2,
    duration: float = 3.0,
    extra: str = "",
    model: str = 'persistence_time = 0.1\nxi_normalization = "unit_variance"',
    cells: int | None = None,
    estimator: str = "paper",
) -> str:
    """A tiny sweep: 48-cell cluster, 1 τ transient, frames every 0.1 τ.

    Runs of a few τ have no diffusive window (D "not resolved"), so the plumbing is tested
    with the paper's window unless ``estimator`` says otherwise; the forces are those of
    unit-variance ξ, whose σ 0.2–0.4 move a 48-cell cluster within a few τ.
    """
    run_cells = f"cells = {cells}\n" if cells else ""
    drop = f'path = "{droplet}"' if droplet is not None else "seed = 0"
    return (
        f'name = "tiny"\nseed = 7\nseeds = {seeds}\n{extra}\n'
        f"[run]\ndt = 0.01\nduration = {duration}\ntransient = 1.0\noutput_interval = 0.1\n"
        f"{run_cells}\n[model]\n{model}\n\n[axes]\n{axes}\n\n[droplet]\n{drop}\n"
        f'\n[observables]\nestimator = "{estimator}"\n'
    )


def write_sweep(directory: Path, droplet: Path | None, name: str = "tiny.toml", **kw) -> Path:
    path = Path(directory) / name
    path.write_text(sweep_text(droplet, **kw))
    return path


def stores_equal(a, b, ignore=("wall_time",)) -> list[str]:
    """Columns where two stores differ (empty: identical), comparing NaN as equal."""
    diffs = []
    if len(a) != len(b):
        return ["<length>"]
    a = a.sort_values("key").reset_index(drop=True)
    b = b.sort_values("key").reset_index(drop=True)
    for c in a.columns:
        if c in ignore:
            continue
        for u, v in zip(a[c], b[c], strict=True):
            if isinstance(u, list | np.ndarray):
                same = np.array_equal(np.asarray(u, float), np.asarray(v, float), equal_nan=True)
            elif isinstance(u, float):
                same = (np.isnan(u) and np.isnan(v)) or u == v
            else:
                same = u == v
            if not same:
                diffs.append(c)
                break
    return diffs


@pytest.fixture(scope="session")
def tiny_store(tmp_path_factory, droplet_file) -> Path:
    """A real 2 × 2 sweep (σ × Γ), 2 seeds, run in this process (a few seconds)."""
    from activetissue.sweep.execute import run_sweep

    d = tmp_path_factory.mktemp("tiny-store")
    toml = write_sweep(d, droplet_file)
    return run_sweep(toml, d / "out", scheduler="serial", progress=False)


def synthetic_rows(points, observe, seeds: int = 2, base=None) -> list[dict]:
    """Rows of a fake store: ``observe(params, replicate)`` gives a row's observables.

    ``points`` is a list of dicts of model values; ``observe`` may return ``None`` for an
    unstable run.
    """
    import json

    from activetissue.model.parameters import ModelParameters

    rows = []
    for i, values in enumerate(points):
        model = ModelParameters(**{**(base or {}), **values}).to_dict()
        for k in range(seeds):
            obs = observe(model, k)
            row = {
                "key": f"p{i:04d}r{k}",
                "point": i,
                "replicate": k,
                "seed": 100 * i + k,
                "parameters": json.dumps({"model": model, "seed": 100 * i + k}),
                **{f"model.{n}": v for n, v in model.items()},
            }
            if obs is None:
                row.update(status="unstable", unstable_step=10, reason="synthetic")
            else:
                row.update(status="ok", stable=True, **obs)
            rows.append(row)
    return rows


def write_synthetic_store(out: Path, rows) -> Path:
    from activetissue.io.jsonio import write_json
    from activetissue.sweep.store import rows_dir, write_row

    for r in rows:
        write_row(rows_dir(out), r)
    write_json(Path(out) / "sweep.json", {"name": "synthetic"})
    return Path(out)
