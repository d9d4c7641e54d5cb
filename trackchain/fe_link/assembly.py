"""Vectorised assembly of hex8 meshes into scipy sparse matrices (dofs interleaved x, y, z)."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from trackchain.fe_link import hex8, tet10


def element_dofs(cells: np.ndarray) -> np.ndarray:
    """Global dof indices (ne, 3 nn) of each element of nn nodes, node-major: 3*node + (0, 1, 2)."""
    return (3 * cells[:, :, None] + np.arange(3)).reshape(len(cells), -1)


def _assemble(blocks: np.ndarray, dofs: np.ndarray, n_dof: int) -> sp.csr_matrix:
    rows = np.broadcast_to(dofs[:, :, None], blocks.shape).ravel()
    cols = np.broadcast_to(dofs[:, None, :], blocks.shape).ravel()
    A = sp.coo_matrix((blocks.ravel(), (rows, cols)), shape=(n_dof, n_dof)).tocsr()
    A.sum_duplicates()
    return A


CHUNK = 20000  # elements per assembled block (bounds the memory of the element matrices)


def _chunked(cells: np.ndarray, n_dof: int, blocks_of) -> sp.csr_matrix:
    """Sum of the assembled element blocks ``blocks_of(cells[i:j])``, CHUNK elements at a time."""
    A = sp.csr_matrix((n_dof, n_dof))
    for i in range(0, len(cells), CHUNK):
        c = cells[i:i + CHUNK]
        A = A + _assemble(blocks_of(c), element_dofs(c), n_dof)
    return A


def stiffness_matrix(nodes: np.ndarray, hexes: np.ndarray, D: np.ndarray,
                     formulation: str = "incompatible") -> sp.csr_matrix:
    """Global stiffness K (3n, 3n), N/m, from nodes (n, 3) m and cells (ne, 8) hex8 or
    (ne, 10) tet10 indices (``formulation``, hex8 only: see :func:`hex8.stiffness`)."""
    if hexes.shape[1] == 10:
        return _chunked(hexes, 3 * len(nodes), lambda c: tet10.stiffness(nodes[c], D))
    Ke = hex8.stiffness(nodes[hexes], D, formulation)
    return _assemble(Ke, element_dofs(hexes), 3 * len(nodes))


def mass_matrix(nodes: np.ndarray, hexes: np.ndarray, density: float) -> sp.csr_matrix:
    """Consistent mass M (3n, 3n), kg, of hex8 (ne, 8) or tet10 (ne, 10) cells."""
    nn = hexes.shape[1]
    scalar = tet10.scalar_mass if nn == 10 else hex8.scalar_mass

    def blocks(c):
        me = scalar(nodes[c], density)
        return np.einsum("eab,ij->eaibj", me, np.eye(3)).reshape(len(c), 3 * nn, 3 * nn)
    return _chunked(hexes, 3 * len(nodes), blocks)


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
