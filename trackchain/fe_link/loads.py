"""Loads on the FE link's node sets, free of Exudyn (docs/link-stress.md sections 11 and 13).

A wrench (force F, moment M about the node set's centroid) is spread over the set's nodes as
the least-squares rigid (RBE3-like) distribution f_n = F / N + (J^-1 M) x r_n,
J = sum_n (|r_n|^2 I - r_n r_n^T), which keeps F and M exactly (Eq. 55-57's S_c^T F + S_rc^T M
for the pin bores). The modal forces, the clamped snapshots, the flexible links' attachment
modes and the quasi-static stress all load the link this one way.
"""

from __future__ import annotations

import numpy as np


def distribute_wrench(points: np.ndarray, F: np.ndarray, M: np.ndarray) -> np.ndarray:
    """Nodal forces (..., N, 3) on ``points`` (N, 3) with resultant F (..., 3) and moment M
    (..., 3) about the points' centroid."""
    r = points - points.mean(0)
    J = np.einsum("ni,ni->", r, r) * np.eye(3) - r.T @ r
    a = np.einsum("ij,...j->...i", np.linalg.pinv(J), M)  # pinv: collinear sets carry no M_axial
    return F[..., None, :] / len(points) + np.cross(a[..., None, :], r)


def set_wrench_loads(nodes: np.ndarray, idx: np.ndarray, about: np.ndarray | None = None
                     ) -> np.ndarray:
    """Nodal forces (3n, 6) of the six unit wrenches on node set ``idx`` of ``nodes`` (n, 3):
    forces x, y, z of 1 N, then moments about x, y, z of 1 N m, the moments taken about the
    point ``about`` (3,) (default: the set's centroid). A force of 1 N about a point other
    than the centroid carries the moment (about - centroid) x F about the centroid."""
    pts = nodes[idx]
    c = pts.mean(0)
    o = c if about is None else np.asarray(about, float)
    E = np.eye(3)
    f = np.zeros((3 * len(nodes), 6))
    for j in range(6):
        F, M = (E[j], np.cross(o - c, E[j])) if j < 3 else (np.zeros(3), E[j - 3])
        nodal = distribute_wrench(pts, F, M)
        for a in range(3):
            f[3 * idx + a, j] = nodal[:, a]
    return f
