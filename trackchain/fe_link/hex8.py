"""Trilinear 8-node hexahedron (24 nodal coordinates), vectorised over elements.

Natural node order (as VTK_HEXAHEDRON): the bottom face (zeta = -1) counter-clockwise seen from
+zeta, then the top face. Voigt order of stresses and strains, used everywhere in trackchain:
``[xx, yy, zz, xy, yz, zx]`` with engineering shear strains. Degrees of freedom are interleaved
per node (x, y, z), as Exudyn's FEMinterface expects.
"""

from __future__ import annotations

import numpy as np

NODES_XI = np.array([[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1],
                     [-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1]], dtype=float)


def gauss_points(order: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Tensor Gauss-Legendre rule on [-1, 1]^3: points (n^3, 3) and weights (n^3,)."""
    x, w = np.polynomial.legendre.leggauss(order)
    pts = np.array(np.meshgrid(x, x, x, indexing="ij")).reshape(3, -1).T
    wts = np.prod(np.array(np.meshgrid(w, w, w, indexing="ij")).reshape(3, -1), axis=0)
    return pts, wts


def shape_functions(xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """N (n, 8) and dN/dxi (n, 8, 3) at natural points xi (n, 3)."""
    xi = np.atleast_2d(xi)
    f = 1.0 + xi[:, None, :] * NODES_XI[None, :, :]  # (n, 8, 3): 1 + xi_i * s_ai
    N = np.prod(f, axis=2) / 8.0
    dN = np.empty(f.shape)
    for i in range(3):
        others = [j for j in range(3) if j != i]
        dN[:, :, i] = NODES_XI[None, :, i] * f[:, :, others[0]] * f[:, :, others[1]] / 8.0
    return N, dN


def elasticity_matrix(youngs_modulus: float, poisson_ratio: float) -> np.ndarray:
    """Isotropic 6x6 constitutive matrix D (Pa), Voigt order [xx, yy, zz, xy, yz, zx]."""
    E, nu = youngs_modulus, poisson_ratio
    lam = E * nu / ((1 + nu) * (1 - 2 * nu))
    mu = E / (2 * (1 + nu))
    D = np.zeros((6, 6))
    D[:3, :3] = lam
    D[np.arange(3), np.arange(3)] += 2 * mu
    D[np.arange(3, 6), np.arange(3, 6)] = mu
    return D


def jacobian(X: np.ndarray, dN: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """det J (ne, ng) and physical gradients dN/dx (ne, ng, nn, 3).

    X: element nodal coordinates (ne, nn, 3), m; dN: dN/dxi at ng points (ng, nn, 3); any
    element with nn nodes (the hex8 here, the tet10 of :mod:`trackchain.fe_link.tet10`).
    """
    J = np.einsum("gai,eaj->egij", dN, X)  # J_ij = d x_j / d xi_i
    det = np.linalg.det(J)
    if np.any(det <= 0):
        bad = np.unique(np.nonzero(det <= 0)[0])
        raise ValueError(f"{bad.size} {X.shape[1]}-node element(s) with non-positive Jacobian, "
                         f"first {bad[0]}")
    dNdx = np.einsum("egij,gaj->egai", np.linalg.inv(J), dN)
    return det, dNdx


def strain_displacement(dNdx: np.ndarray) -> np.ndarray:
    """B (..., 6, 24) from dN/dx (..., 8, 3); strain = B u_e, Voigt [xx, yy, zz, xy, yz, zx]."""
    return strain_displacement_n(dNdx)


def strain_displacement_n(dNdx: np.ndarray) -> np.ndarray:
    """B (..., 6, 3n) from gradients (..., n, 3) of n shape functions, dofs node-major."""
    shape, n = dNdx.shape[:-2], dNdx.shape[-2]
    B = np.zeros(shape + (6, n, 3))
    dx, dy, dz = dNdx[..., 0], dNdx[..., 1], dNdx[..., 2]
    B[..., 0, :, 0] = dx
    B[..., 1, :, 1] = dy
    B[..., 2, :, 2] = dz
    B[..., 3, :, 0], B[..., 3, :, 1] = dy, dx
    B[..., 4, :, 1], B[..., 4, :, 2] = dz, dy
    B[..., 5, :, 0], B[..., 5, :, 2] = dz, dx
    return B.reshape(shape + (6, 3 * n))


FORMULATIONS = ("standard", "incompatible")


def stiffness(X: np.ndarray, D: np.ndarray, formulation: str = "incompatible") -> np.ndarray:
    """Element stiffness matrices (ne, 24, 24), N/m, by 2x2x2 Gauss points.

    ``standard``: the compatible trilinear element (locks in bending when elements are thin).
    ``incompatible``: with the three extra displacement shapes 1 - xi_i^2 per component
    (Wilson; Taylor's correction, so that the patch test holds on distorted elements),
    condensed out at element level: the 24-coordinate brick of ANSYS SOLID45 with its default
    extra shapes, as the paper used. Mass and centre stresses are those of the trilinear field.
    """
    if formulation not in FORMULATIONS:
        raise ValueError(f"formulation = {formulation!r}: must be one of {FORMULATIONS}")
    pts, wts = gauss_points(2)
    det, dNdx = jacobian(X, shape_functions(pts)[1])
    B = strain_displacement(dNdx)
    dV = det * wts
    Kuu = np.einsum("egki,kl,eglj,eg->eij", B, D, B, dV, optimize=True)
    if formulation == "standard":
        return Kuu
    Gt = incompatible_G(X, pts, det)
    Kua = np.einsum("egki,kl,eglj,eg->eij", B, D, Gt, dV, optimize=True)
    Kaa = np.einsum("egki,kl,eglj,eg->eij", Gt, D, Gt, dV, optimize=True)
    return Kuu - Kua @ np.linalg.solve(Kaa, np.swapaxes(Kua, 1, 2))


def incompatible_G(X: np.ndarray, pts: np.ndarray, det: np.ndarray) -> np.ndarray:
    """Strain matrices (ne, ng, 6, 9) of the incompatible modes 1 - xi_i^2 at points pts
    (ng, 3), with Taylor's correction: gradients through the centre Jacobian J0, scaled by
    det J0 / det J, so that their strain integrates to zero over any element."""
    J0 = np.einsum("ai,eaj->eij", shape_functions(np.zeros((1, 3)))[1][0], X)
    dP = np.zeros((len(pts), 3, 3))  # (ng, mode, d/dxi)
    dP[:, [0, 1, 2], [0, 1, 2]] = -2.0 * pts
    dPdx = np.einsum("eij,gaj->egai", np.linalg.inv(J0), dP)
    scale = np.linalg.det(J0)[:, None] / det
    return scale[:, :, None, None] * strain_displacement_n(dPdx)


def scalar_mass(X: np.ndarray, density: float, order: int = 2) -> np.ndarray:
    """Consistent scalar mass matrices (ne, 8, 8), kg: rho * int N_a N_b dV."""
    pts, wts = gauss_points(order)
    N, dN = shape_functions(pts)
    det, _ = jacobian(X, dN)
    return density * np.einsum("ga,gb,eg->eab", N, N, det * wts)


def volumes(X: np.ndarray) -> np.ndarray:
    """Element volumes (ne,), m^3 (2x2x2 Gauss integrates det J of a trilinear map exactly)."""
    pts, wts = gauss_points(2)
    det, _ = jacobian(X, shape_functions(pts)[1])
    return det @ wts


def centroid_B(X: np.ndarray) -> np.ndarray:
    """Strain-displacement matrices at the element centres (ne, 6, 24)."""
    _, dNdx = jacobian(X, shape_functions(np.zeros((1, 3)))[1])
    return strain_displacement(dNdx[:, 0])
