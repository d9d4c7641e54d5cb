"""Vectorised assembly of hex8 meshes into scipy sparse matrices (dofs interleaved x, y, z)."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from trackchain.fe_link import hex8


def element_dofs(hexes: np.ndarray) -> np.ndarray:
    """Global dof indices (ne, 24) of each element, node-major: 3*node + (0, 1, 2)."""
    return (3 * hexes[:, :, None] + np.arange(3)).reshape(len(hexes), 24)


def _assemble(blocks: np.ndarray, dofs: np.ndarray, n_dof: int) -> sp.csr_matrix:
    rows = np.broadcast_to(dofs[:, :, None], blocks.shape).ravel()
    cols = np.broadcast_to(dofs[:, None, :], blocks.shape).ravel()
    A = sp.coo_matrix((blocks.ravel(), (rows, cols)), shape=(n_dof, n_dof)).tocsr()
    A.sum_duplicates()
    return A


def stiffness_matrix(nodes: np.ndarray, hexes: np.ndarray, D: np.ndarray,
                     formulation: str = "incompatible") -> sp.csr_matrix:
    """Global stiffness K (3n, 3n), N/m, from nodes (n, 3) m and hexes (ne, 8) indices
    (``formulation``: see :func:`trackchain.fe_link.hex8.stiffness`)."""
    Ke = hex8.stiffness(nodes[hexes], D, formulation)
    return _assemble(Ke, element_dofs(hexes), 3 * len(nodes))


def mass_matrix(nodes: np.ndarray, hexes: np.ndarray, density: float) -> sp.csr_matrix:
    """Consistent mass M (3n, 3n), kg."""
    me = hex8.scalar_mass(nodes[hexes], density)
    Me = np.einsum("eab,ij->eaibj", me, np.eye(3)).reshape(len(hexes), 24, 24)
    return _assemble(Me, element_dofs(hexes), 3 * len(nodes))


def lumped_mass_matrix(consistent: sp.csr_matrix) -> sp.dia_matrix:
    """Row-sum lumped (diagonal) mass; keeps the total mass and the centre of mass."""
    return sp.diags(np.asarray(consistent.sum(axis=1)).ravel()).tocsr()


def rigid_body_modes(nodes: np.ndarray, center: np.ndarray | None = None) -> np.ndarray:
    """The six rigid-body displacement fields (3n, 6): translations x, y, z, rotations x, y, z."""
    c = np.zeros(3) if center is None else np.asarray(center)
    r = nodes - c
    R = np.zeros((len(nodes), 3, 6))
    R[:, [0, 1, 2], [0, 1, 2]] = 1.0
    for k in range(3):  # rotation about axis k: e_k x r
        e = np.zeros(3)
        e[k] = 1.0
        R[:, :, 3 + k] = np.cross(e, r)
    return R.reshape(-1, 6)
