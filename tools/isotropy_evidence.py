"""Evidence that every ring-point reading but ``lab_frame`` is rotation-covariant.

    PYTHONPATH=. python tools/isotropy_evidence.py --out out/ring/isotropy.json

(from the repository's root: it uses the tests' helpers)

The statistics of the test suite (``tests/model/test_isotropy.py``, helpers in
``tests/model/isotropy.py``) at the same sizes, written out for docs/reproduction.md: per
reading, 8 random rotations of one 300-cell droplet at a fluid point (per_cell σ 1, p_t 0.1
for 50 τ; per_pair σ 0.15, p_t 0.5 for 100 τ); the mean gyration axis ratio, the t
statistics of the shared lab-frame part of the shape (xx, zz) and of the per-axis MSD, and
the mean squared alignment of the long axes with x (1/3 when isotropic).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from tests.model.isotropy import droplet_runs, traceless_components
from tests.model.test_isotropy import DROPLET_STEPS, RUNS, params

from activetissue.assays.droplet.run import prepare_droplet
from activetissue.io.jsonio import json_clean, write_json


def t_stats(tensors: np.ndarray) -> dict[str, float]:
    return {
        k: float(v.mean() / (v.std(ddof=1) / np.sqrt(len(v))))
        for k, v in traceless_components(tensors).items()
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    droplet, _ = prepare_droplet(
        300, seed=1, initial_shape="cube", min_rounding_time=50.0, max_rounding_time=100.0
    )
    rows = []
    for scope in ("per_cell", "per_pair"):
        for ring in ("lab_frame", "persistent", "per_step"):
            t0 = time.perf_counter()
            r = droplet_runs(droplet, params(scope, ring), RUNS, DROPLET_STEPS[scope])
            lam = np.linalg.eigvalsh(r["gyration"])
            rows.append(
                {
                    "active_scope": scope,
                    "ring_point": ring,
                    "time": DROPLET_STEPS[scope] * 0.01,
                    "runs": RUNS,
                    "axis_ratio": float(np.sqrt(lam[:, -1] / lam[:, 0]).mean()),
                    "shape_t": t_stats(r["gyration"]),
                    "msd_t": t_stats(r["msd"]),
                    "long_axis_x2": float(r["long_axis"][:, 0].mean()),
                    "wall_time_s": time.perf_counter() - t0,
                }
            )
            print(rows[-1]["active_scope"], ring, round(rows[-1]["axis_ratio"], 3), flush=True)
    write_json(Path(args.out), json_clean({"rows": rows}))


if __name__ == "__main__":
    main()
