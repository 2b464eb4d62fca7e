"""Statistics of rotational symmetry for the isotropy tests, written apart from the engine.

Each test runs one starting configuration under several rotations (a random rotation of a
droplet; a random symmetry of the cube for a periodic box), each with its own seed, and
asks whether a tensor measured in the lab frame has a part that all the runs share. For a
rotation-covariant model the run-averaged tensor is isotropic: a rotation drawn uniformly
averages any tensor's traceless part to zero (a symmetry of the cube drawn uniformly does
too, since no traceless symmetric tensor is invariant under the cube's rotations). A model
that knows the lab axes leaves a common traceless part, and the t statistic of its
components over the runs grows as the square root of the number of runs.
"""

from __future__ import annotations

import itertools

import numpy as np

from activetissue.model.integrator import Engine
from activetissue.model.state import Tissue
from tests.model.reference import frame

T_LIMIT = 6.0
"""|t| above which a component counts as a shared anisotropy. With 8 runs (7 degrees of
freedom) an isotropic model exceeds it with probability ~6e-4 per component."""

LONG_AXIS_LIMIT = 0.75
"""Mean of (long axis · lab axis)² over the runs above which the long axes keep to that lab
axis: 1/3 for isotropic axes, with a standard error of 0.105 over 8 runs (so 0.75 is
4 standard errors), 1 for a droplet that always stretches along one axis."""


def traceless_components(tensors: np.ndarray) -> dict[str, np.ndarray]:
    """Per run: the diagonal's deviations from a third of the trace, and the off-diagonal
    entries, each divided by the trace (dimensionless; 0 for an isotropic tensor)."""
    tr = np.trace(tensors, axis1=1, axis2=2)
    out = {}
    for a, name in enumerate("xyz"):
        out[name + name] = (tensors[:, a, a] - tr / 3.0) / tr
    for a, b in ((0, 1), (0, 2), (1, 2)):
        out["xyz"[a] + "xyz"[b]] = tensors[:, a, b] / tr
    return out


def shared_anisotropy(tensors: np.ndarray, limit: float = T_LIMIT) -> dict[str, float]:
    """Components whose mean over the runs differs from 0 by more than ``limit`` standard
    errors, with their t statistic (empty for an isotropic sample)."""
    n = tensors.shape[0]
    found = {}
    for name, values in traceless_components(tensors).items():
        se = values.std(ddof=1) / np.sqrt(n)
        t = values.mean() / se if se > 0 else (np.inf if values.mean() != 0 else 0.0)
        if abs(t) > limit:
            found[name] = float(t)
    return found


def gyration_tensor(positions: np.ndarray) -> np.ndarray:
    q = positions - positions.mean(axis=0)
    return q.T @ q / len(q)


def droplet_runs(droplet: Tissue, params, runs: int, steps: int) -> dict[str, np.ndarray]:
    """Run random rotations of ``droplet``, seed k for rotation k.

    Returns per run the final gyration tensor, the squared components of its long axis
    on the lab axes, and the per-axis mean squared displacement tensor Σ Δr ⊗ Δr / N
    (the centre of mass's drift removed).
    """
    from scipy.spatial.transform import Rotation

    gyr, axes, msd = [], [], []
    for k in range(runs):
        rot = Rotation.random(random_state=1000 + k).as_matrix()
        start = droplet.positions @ rot.T
        sim = Engine(Tissue(start, droplet.radii), params, seed=k + 1)
        sim.advance(steps)
        g = gyration_tensor(sim.positions)
        gyr.append(g)
        axes.append(np.linalg.eigh(g)[1][:, -1] ** 2)
        disp = sim.positions - start
        disp -= disp.mean(axis=0)
        msd.append(disp.T @ disp / len(disp))
    return {"gyration": np.array(gyr), "long_axis": np.array(axes), "msd": np.array(msd)}


def cube_rotations() -> list[np.ndarray]:
    """The 24 proper rotations of the cube: signed permutation matrices of determinant 1."""
    out = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1.0, -1.0), repeat=3):
            m = np.zeros((3, 3))
            m[range(3), perm] = signs
            if np.linalg.det(m) > 0:
                out.append(m)
    return out


def active_virial(sim: Engine, box: float | None) -> np.ndarray:
    """Σ over active pulls of (r_i − r_j) ⊗ f_i / V (the pulls' virial stress, force on i).

    ``box`` None: free boundaries, and V = 1 (the virial itself).

    Recomputed from the engine's draws (partner, σξ, ring point) and the geometry, as
    the next step applies them; independent of the kernels.
    """
    dr = sim.active_draws()
    pos, radii = sim.positions, sim.radii
    if sim.parameters.active_scope == "per_cell":
        i = np.nonzero(dr["partner"] >= 0)[0]
        j = dr["partner"][i]
        amp = dr["amplitude"][i]
        rows = i
    else:
        i, j, amp = dr["i"], dr["j"], dr["amplitude"]
        rows = np.arange(len(i))
    d = pos[j] - pos[i]
    if box is not None:
        d -= box * np.rint(d / box)
    dist = np.linalg.norm(d, axis=1)
    n = d / dist[:, None]
    if "direction" in dr:
        u = dr["direction"][rows]
        e = u - np.einsum("ka,ka->k", u, n)[:, None] * n
        e /= np.linalg.norm(e, axis=1)[:, None]
    else:
        # the angle lives in the frame of n from the lower to the higher index
        lo_to_hi = np.where((i < j)[:, None], n, -n)
        e1, e2 = np.transpose([frame(v) for v in lo_to_hi], (1, 0, 2))
        e = dr["cos"][rows][:, None] * e1 + dr["sin"][rows][:, None] * e2
    a = (dist**2 + radii[i] ** 2 - radii[j] ** 2) / (2 * dist)
    rho = np.sqrt(np.maximum(radii[i] ** 2 - a**2, 0.0))
    point = a[:, None] * n + rho[:, None] * e  # the ring point, relative to r_i
    pulls_i = amp > 0  # per_cell amplitudes are positive: i pulls
    centre = np.where(pulls_i[:, None], 0.0, d)
    ahat = point - centre
    ahat /= np.linalg.norm(ahat, axis=1)[:, None]
    f_i = np.where(pulls_i[:, None], 1.0, -1.0) * np.abs(amp)[:, None] * ahat
    return np.einsum("ka,kb->ab", -d, f_i) / (1.0 if box is None else box**3)
