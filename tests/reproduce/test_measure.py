"""The droplet measurements the stages use: g(r) and its peaks."""

from __future__ import annotations

import numpy as np

from activetissue.analysis.structure import droplet_gofr, gofr_peaks


def _fcc_ball(n_side: int = 8, d: float = 2.0) -> np.ndarray:
    base = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    cells = np.array([[i, j, k] for i in range(n_side) for j in range(n_side)
                      for k in range(n_side)])  # fmt: skip
    pts = (cells[:, None, :] + base[None]).reshape(-1, 3) * d * np.sqrt(2)
    pts -= pts.mean(axis=0)
    return pts[np.linalg.norm(pts, axis=1) < 0.5 * n_side * d * np.sqrt(2)]


def test_gofr_peaks_of_a_crystal_split_the_second_shell():
    pts = _fcc_ball()
    g = droplet_gofr(np.repeat(pts[None], 3, axis=0))
    assert abs(g["first_peak"]["r"] - 2.0) < 0.1  # the contact distance
    assert g["split_second_peak"]  # √3·d and 2·d
    assert g["r_max"] <= 4.6 and len(g["r"]) == len(g["g"])


def test_gofr_peaks_of_nothing():
    assert gofr_peaks([], []) == {
        "first_peak": None,
        "second_shell_maxima": [],
        "split_second_peak": False,
    }
