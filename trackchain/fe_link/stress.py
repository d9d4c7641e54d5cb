"""Stress modes and stress measures. Voigt order [xx, yy, zz, xy, yz, zx] (Pa)."""

from __future__ import annotations

import numpy as np

from trackchain.fe_link import hex8, tet10
from trackchain.fe_link.assembly import element_dofs


def element_stresses(nodes: np.ndarray, hexes: np.ndarray, D: np.ndarray,
                     u: np.ndarray) -> np.ndarray:
    """Stresses at the element centres (ne, 6), Pa, for displacement fields u (3n,) or (3n, k).

    For u of shape (3n, k) the result is (k, ne, 6).
    """
    B0 = hex8.centroid_B(nodes[hexes])  # (ne, 6, 24)
    dofs = element_dofs(hexes)
    if u.ndim == 1:
        return np.einsum("ij,ejk,ek->ei", D, B0, u[dofs])
    return np.einsum("ij,ejk,ekm->mei", D, B0, u[dofs])


def nodal_stresses(nodes: np.ndarray, tets: np.ndarray, D: np.ndarray,
                   u: np.ndarray, chunk: int = 16) -> np.ndarray:
    """Averaged nodal stresses of a tet10 mesh (n, 6), Pa, or (k, n, 6) for u (3n, k): each
    element's own stress at its ten nodes, averaged over the elements that share the node
    (unweighted, as ANSYS's and Abaqus's averaged nodal output). Surface nodes get the
    average over the elements that touch them; the element field is quadratic-displacement,
    linear-strain, so a node's value is its elements' exact field there, not an extrapolation.
    ``chunk`` columns of u at a time (the element stresses of a chunk: 16 x ne x 60 values).
    """
    dofs = element_dofs(tets)
    DB = np.einsum("ij,eajk->eaik", D, tet10.nodal_B(nodes[tets]))  # (ne, 10, 6, 30)
    single = u.ndim == 1
    u2 = u[:, None] if single else u
    count = np.bincount(tets.ravel(), minlength=len(nodes)).astype(float)
    flat = tets.ravel()
    out = np.zeros((u2.shape[1], len(nodes), 6))
    for m0 in range(0, u2.shape[1], chunk):
        U = u2[:, m0:m0 + chunk][dofs]  # (ne, 30, c)
        s = np.einsum("eaik,ekm->meai", DB, U, optimize=True)  # (c, ne, 10, 6)
        for m in range(s.shape[0]):
            for c in range(6):
                out[m0 + m, :, c] = np.bincount(flat, weights=s[m, :, :, c].ravel(),
                                                minlength=len(nodes))
    out /= np.maximum(count, 1.0)[None, :, None]
    return out[0] if single else out


def stress_modes(nodes: np.ndarray, hexes: np.ndarray, D: np.ndarray,
                 shapes: np.ndarray) -> np.ndarray:
    """sigma_k = D B phi_k of every element per unit modal coordinate (Section 10):
    (n_modes, ne, 6), Pa."""
    return element_stresses(nodes, hexes, D, shapes)


def _tensor(s: np.ndarray) -> np.ndarray:
    """Voigt (..., 6) -> symmetric tensor (..., 3, 3)."""
    T = np.empty(s.shape[:-1] + (3, 3))
    T[..., 0, 0], T[..., 1, 1], T[..., 2, 2] = s[..., 0], s[..., 1], s[..., 2]
    T[..., 0, 1] = T[..., 1, 0] = s[..., 3]
    T[..., 1, 2] = T[..., 2, 1] = s[..., 4]
    T[..., 0, 2] = T[..., 2, 0] = s[..., 5]
    return T


def von_mises(s: np.ndarray) -> np.ndarray:
    """Von Mises stress (...,) of Voigt stresses (..., 6), Pa (docs/link-stress.md section 13)."""
    sx, sy, sz, txy, tyz, tzx = np.moveaxis(s, -1, 0)
    return np.sqrt(0.5 * ((sx - sy) ** 2 + (sy - sz) ** 2 + (sz - sx) ** 2)
                   + 3.0 * (txy ** 2 + tyz ** 2 + tzx ** 2))


def principal_stresses(s: np.ndarray) -> np.ndarray:
    """Principal stresses (..., 3), Pa, sorted sigma1 >= sigma2 >= sigma3. Components below
    1e-30 of the tensor's largest are set to zero first: they move no eigenvalue by more
    than that (Weyl), and LAPACK's symmetric solver returned +-4.011 for a pure shear of 4
    with a 3e-161 component (numpy 2, OpenBLAS; found by tests/fe_link/test_stress.py)."""
    T = _tensor(s)
    big = np.abs(T).max(axis=(-2, -1), keepdims=True)
    T = np.where(np.abs(T) <= 1e-30 * big, 0.0, T)
    return np.linalg.eigvalsh(T)[..., ::-1]


def max_shear(s: np.ndarray) -> np.ndarray:
    """Maximum shear stress (sigma1 - sigma3) / 2 (...,), Pa."""
    p = principal_stresses(s)
    return 0.5 * (p[..., 0] - p[..., 2])


def paper_measure(pick: str):
    """The stress measure the paper plots for a named element (a pick of the mesh): maximum
    shear for the shear pick (its element 1354), von Mises for the others."""
    return max_shear if "shear" in pick else von_mises
