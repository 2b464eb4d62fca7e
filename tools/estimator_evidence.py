"""The two estimators of D on synthetic tracks with a known answer (docs/reproduction.md).

Caged hopping: every cell rattles in a harmonic cage (spread 0.15 R per axis) whose centre
hops by a fixed length at a fixed rate, so the long-time D is exactly rate·jump²/6 — a
caged-then-diffusive process with α₂ peaking at the cage escape. It runs in free space
(centres spread over a ball of radius 200 R, never reached), in a ball of radius 10 R, the
size of a 1,000-cell droplet (a hop that would leave it is refused), and ageing: in free
space, with a hop rate three times its final one at the start that relaxes over 300 frames,
as a droplet prepared at a higher activity slows down after it (D_true is the final rate's).
For each run length, a few independent sets of 300 tracks; D by the diffusive window and by
the paper's 80–90 % window, as a ratio to D_true.

    python tools/estimator_evidence.py --out docs/data/evidence/synthetic.csv
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from activetissue.analysis.dynamics import (
    crossover_time,
    diffusive_estimate,
    gyration_squared,
    paper_estimate,
)
from activetissue.analysis.msd import mean_squared_displacement
from activetissue.io.jsonio import atomic_write

CAGE, STIFFNESS = 0.15, 0.5
AGING_TIME = 300.0
"""Frames over which the ageing case's extra hop rate relaxes."""
CASES = {
    # name: (ball radius in R, final hop rate per frame, hop length in R, initial extra rate)
    "free space": (200.0, 1 / 300, 1.0, 0.0),
    "ball of 10 R": (10.0, 1 / 25, 0.5, 0.0),
    "ageing": (200.0, 1 / 300, 1.0, 2.0),
}


def caged_hopping(
    n: int, t: int, ball: float, rate: float, jump: float, seed: int, extra: float = 0.0
) -> np.ndarray:
    """Positions (n, t, 3) in R of caged hoppers inside a ball (frames of 1 τ); the hop rate
    is rate·(1 + extra·exp(−frame/AGING_TIME))."""
    rng = np.random.default_rng(seed)
    u = rng.normal(size=(n, 3))
    centre = ball * u / np.linalg.norm(u, axis=1, keepdims=True) * rng.random((n, 1)) ** (1 / 3)
    noise = CAGE * np.sqrt(2 * STIFFNESS - STIFFNESS**2)
    x = centre + rng.normal(0.0, CAGE, (n, 3))
    pos = np.empty((n, t, 3))
    for k in range(t):
        hop = np.flatnonzero(rng.random(n) < rate * (1 + extra * np.exp(-k / AGING_TIME)))
        if len(hop):
            v = rng.normal(size=(len(hop), 3))
            new = centre[hop] + jump * v / np.linalg.norm(v, axis=1, keepdims=True)
            inside = np.linalg.norm(new, axis=1) <= ball
            centre[hop[inside]] = new[inside]
        x = x - STIFFNESS * (x - centre) + rng.normal(0.0, noise, (n, 3))
        pos[:, k] = x
    return pos


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--sets", type=int, default=4, help="independent sets per length")
    ap.add_argument("--lengths", type=int, nargs="+", default=[1500, 4500, 9000])
    args = ap.parse_args(argv)
    rows = []
    for case, (ball, rate, jump, extra) in CASES.items():
        d_free = rate * jump**2 / 6
        for t in args.lengths:
            for k in range(args.sets):
                pos = caged_hopping(300, t, ball, rate, jump, seed=1000 * k + t, extra=extra)
                res = mean_squared_displacement(pos, remove_drift=False)
                t_c = crossover_time(res.lag, res.alpha2)
                new = diffusive_estimate(
                    res.lag,
                    res.msd,
                    t_c,
                    3,
                    radius=0.5,
                    gyration2=gyration_squared(pos),
                    alpha2=res.alpha2,
                )
                old = paper_estimate(res.lag, res.msd, t_c, 3)
                rows.append(
                    {
                        "case": case,
                        "length": t,
                        "set": k,
                        "D_true": d_free,
                        "t_c": t_c,
                        "diffusive": new.D / d_free if new.resolved else np.nan,
                        "diffusive_lags": f"{new.lag_min:g}-{new.lag_max:g}",
                        "paper": old.D / d_free,
                        "paper_lags": f"{old.lag_min:g}-{old.lag_max:g}",
                    }
                )
                print(case, t, k, rows[-1]["diffusive"], rows[-1]["paper"], file=sys.stderr)
    text = pd.DataFrame(rows).to_csv(index=False, float_format="%.5g")
    atomic_write(args.out, lambda fh: fh.write(text))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
