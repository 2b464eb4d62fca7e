"""Contact network: pairs against a brute-force search, clusters, cells that leave."""

import numpy as np

from activetissue.analysis.contacts import contact_network, contact_pairs, detached_cells


def test_contact_pairs_match_brute_force():
    rng = np.random.default_rng(3)
    pos = rng.uniform(0, 8, size=(120, 3))
    radii = rng.triangular(0.95, 1.0, 1.05, size=120)
    i, j = contact_pairs(pos, radii)
    d = np.linalg.norm(pos[:, None] - pos[None], axis=2)
    touch = (d < radii[:, None] + radii[None]) & np.triu(np.ones((120, 120), bool), 1)
    assert set(zip(i.tolist(), j.tolist(), strict=True)) == set(
        zip(*np.nonzero(touch), strict=True)
    )


def test_network_of_two_clumps_and_a_loner():
    pos = np.array([[0, 0, 0], [1.9, 0, 0], [3.8, 0, 0], [20, 0, 0], [21.5, 0, 0], [50, 0, 0.0]])
    net = contact_network(pos, np.ones(6))
    assert (net.clusters, net.largest_cluster, net.isolated) == (3, 3, 1)
    assert net.contacts_per_cell == 2 * 3 / 6
    assert np.isclose(net.mean_overlap, (0.1 + 0.1 + 0.5) / 3)
    assert net.labels[0] == net.labels[2] != net.labels[3]


def test_detached_cells_need_the_whole_duration_without_contact():
    pair = np.array([[0, 0, 0], [1.5, 0, 0.0]])
    frames = np.stack([pair] * 15)
    frames[3:9, 1, 0] = 5.0  # cell 1 away for 6 frames (5 τ at 1 τ per frame)
    assert detached_cells(frames, np.ones(2), interval=1.0, min_duration=10.0) == 0
    frames[3:14, 1, 0] = 5.0  # away for 11 frames: 10 τ without contact, both cells
    assert detached_cells(frames, np.ones(2), interval=1.0, min_duration=10.0) == 2
