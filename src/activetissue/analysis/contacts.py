"""Contact network of a tissue: pairs in contact, clusters and cells that leave it.

Two cells touch when their centres are closer than the sum of their radii (the model's
contact rule, δ_ij > 0). These functions work on any centres and radii in one length
unit: a simulated droplet in R, or nuclei positions in µm with an assumed cell radius.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree


def contact_pairs(positions: np.ndarray, radii: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Index arrays (i, j), i < j, of the pairs whose overlap R_i + R_j − |r_i − r_j| > 0."""
    pos = np.asarray(positions, dtype=float)
    rad = np.broadcast_to(np.asarray(radii, dtype=float), (len(pos),))
    if len(pos) < 2:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    pairs = cKDTree(pos).query_pairs(2.0 * float(rad.max()), output_type="ndarray")
    if len(pairs) == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    i, j = pairs[:, 0], pairs[:, 1]
    d2 = ((pos[j] - pos[i]) ** 2).sum(axis=1)
    keep = d2 < (rad[i] + rad[j]) ** 2
    return i[keep].astype(np.int64), j[keep].astype(np.int64)


@dataclass(frozen=True)
class ContactNetwork:
    """Contacts of one configuration.

    Attributes
    ----------
    contacts_per_cell : float
        Mean number of contacts of a cell (2 × pairs / cells).
    mean_overlap : float
        Mean overlap δ of the contacts (length unit of the input).
    clusters : int
        Connected components of the contact network (isolated cells included).
    largest_cluster : int
        Cells in the largest component.
    isolated : int
        Cells with no contact.
    labels : ndarray (N,)
        Component of each cell.
    """

    contacts_per_cell: float
    mean_overlap: float
    clusters: int
    largest_cluster: int
    isolated: int
    labels: np.ndarray

    def to_dict(self) -> dict[str, float | int]:
        return {
            "contacts_per_cell": self.contacts_per_cell,
            "mean_overlap": self.mean_overlap,
            "clusters": self.clusters,
            "largest_cluster": self.largest_cluster,
            "isolated": self.isolated,
        }


def contact_network(positions: np.ndarray, radii: np.ndarray) -> ContactNetwork:
    """Contacts, overlaps and connected clusters of a configuration."""
    pos = np.asarray(positions, dtype=float)
    rad = np.broadcast_to(np.asarray(radii, dtype=float), (len(pos),))
    n = len(pos)
    i, j = contact_pairs(pos, rad)
    graph = coo_matrix((np.ones(len(i)), (i, j)), shape=(n, n))
    n_comp, labels = connected_components(graph, directed=False)
    sizes = np.bincount(labels, minlength=n_comp)
    degree = np.bincount(np.concatenate([i, j]), minlength=n)
    overlap = rad[i] + rad[j] - np.linalg.norm(pos[j] - pos[i], axis=1)
    return ContactNetwork(
        contacts_per_cell=2.0 * len(i) / max(n, 1),
        mean_overlap=float(overlap.mean()) if len(i) else 0.0,
        clusters=int(n_comp),
        largest_cluster=int(sizes.max()) if n else 0,
        isolated=int((degree == 0).sum()),
        labels=labels,
    )


def detached_cells(
    frames: np.ndarray, radii: np.ndarray, interval: float, min_duration: float = 10.0
) -> int:
    """Cells that spend at least ``min_duration`` without any contact (the paper's "vapour").

    Parameters
    ----------
    frames : ndarray (n_frames, N, 3)
        Centres, evenly spaced by ``interval``.
    radii : ndarray (N,)
        Radii, same length unit.
    interval : float
        Time between frames.
    min_duration : float
        Shortest contact-free stretch (same time unit) that counts a cell as having left.

    Returns
    -------
    int
        Number of cells with a contact-free run of at least ``min_duration``.
    """
    frames = np.asarray(frames, dtype=float)
    n_frames, n = frames.shape[:2]
    need = max(1, int(np.ceil(min_duration / interval - 1e-9)) + 1)  # frames spanning it
    run = np.zeros(n, dtype=np.int64)
    longest = np.zeros(n, dtype=np.int64)
    for k in range(n_frames):
        i, j = contact_pairs(frames[k], radii)
        free = np.ones(n, dtype=bool)
        free[i] = False
        free[j] = False
        run = np.where(free, run + 1, 0)
        np.maximum(longest, run, out=longest)
    return int((longest >= need).sum())
