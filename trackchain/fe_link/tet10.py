"""Quadratic 10-node tetrahedron (30 nodal coordinates) and its 6-node faces, vectorised.

Node order is gmsh's (element type 11): the vertices 0-3 at natural points (0,0,0), (1,0,0),
(0,1,0), (0,0,1), then the edge nodes of 0-1, 1-2, 0-2, 0-3, 2-3, 1-3 (VTK_QUADRATIC_TETRA has
the last two swapped: :data:`TO_VTK`). Faces are 6-node triangles in gmsh's order (type 9):
the three vertices, then the edge nodes of 0-1, 1-2, 2-0. Shape functions in volume
coordinates L = (1 - xi - eta - zeta, xi, eta, zeta): L_i (2 L_i - 1) at a vertex, 4 L_i L_j on
an edge. Voigt order and dof interleaving as :mod:`trackchain.fe_link.hex8`; the same
Jacobian (isoparametric, so a curved edge of a fillet is followed to second order).
"""

from __future__ import annotations

import numpy as np

from trackchain.fe_link.hex8 import jacobian, strain_displacement_n

EDGES = ((0, 1), (1, 2), (0, 2), (0, 3), (2, 3), (1, 3))
_VERTS = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
NODES_XI = np.vstack([_VERTS, [(_VERTS[i] + _VERTS[j]) / 2 for i, j in EDGES]])
TO_VTK = np.array([0, 1, 2, 3, 4, 5, 6, 7, 9, 8])  # gmsh -> VTK_QUADRATIC_TETRA node order
FACES = np.array([[0, 1, 2, 4, 5, 6], [0, 1, 3, 4, 9, 7],  # tri6 faces, outward normal
                  [0, 2, 3, 6, 8, 7], [1, 2, 3, 5, 8, 9]])  # not guaranteed: see faces()
_TRI_EDGES = ((0, 1), (1, 2), (2, 0))


def gauss_points(degree: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Points (ng, 3) and weights (ng,) on the unit tetrahedron (volume 1/6), exact for
    polynomials of ``degree``: the symmetric 4-point rule for degree <= 2, else the collapsed
    (Stroud conical) product of Gauss-Legendre rules."""
    if degree <= 2:
        a, b = 0.5854101966249685, 0.1381966011250105
        pts = np.full((4, 3), b)
        pts[[1, 2, 3], [0, 1, 2]] = a
        pts[0] = b
        return pts, np.full(4, 1.0 / 24.0)
    n = (degree + 2) // 2 + 1  # the collapse's weight (1-u)^2 (1-v) adds two degrees
    x, w = np.polynomial.legendre.leggauss(n)
    x, w = (x + 1) / 2, w / 2
    u, v, t = (a.ravel() for a in np.meshgrid(x, x, x, indexing="ij"))
    wu, wv, wt = (a.ravel() for a in np.meshgrid(w, w, w, indexing="ij"))
    pts = np.stack([u, v * (1 - u), t * (1 - u) * (1 - v)], 1)
    return pts, wu * wv * wt * (1 - u) ** 2 * (1 - v)


def _quadratic_simplex(s: np.ndarray, edges) -> tuple[np.ndarray, np.ndarray]:
    """N (n, d+1+len(edges)) and dN/ds (n, ., d) of the quadratic simplex of dimension d at
    natural points s (n, d): L_i (2 L_i - 1) at a vertex, 4 L_i L_j on edge (i, j), in volume
    coordinates L = (1 - sum s, s)."""
    s = np.atleast_2d(s)
    d = s.shape[1]
    L = np.column_stack([1.0 - s.sum(1), s])  # (n, d+1)
    dL = np.vstack([-np.ones(d), np.eye(d)])  # (d+1, d): dL_i / ds
    n_nodes = d + 1 + len(edges)
    N = np.empty((len(s), n_nodes))
    dN = np.empty((len(s), n_nodes, d))
    N[:, :d + 1] = L * (2 * L - 1)
    dN[:, :d + 1] = (4 * L - 1)[:, :, None] * dL[None]
    for k, (i, j) in enumerate(edges):
        N[:, d + 1 + k] = 4 * L[:, i] * L[:, j]
        dN[:, d + 1 + k] = 4 * (L[:, i, None] * dL[j] + L[:, j, None] * dL[i])
    return N, dN


def shape_functions(xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """N (n, 10) and dN/dxi (n, 10, 3) at natural points xi (n, 3)."""
    return _quadratic_simplex(xi, EDGES)


def stiffness(X: np.ndarray, D: np.ndarray) -> np.ndarray:
    """Element stiffness matrices (ne, 30, 30), N/m, from nodes X (ne, 10, 3) m (4 points:
    exact for straight edges)."""
    pts, wts = gauss_points(2)
    det, dNdx = jacobian(X, shape_functions(pts)[1])
    B = strain_displacement_n(dNdx)  # (ne, ng, 6, 30)
    return np.einsum("egki,kl,eglj,eg->eij", B, D, B, det * wts, optimize=True)


def scalar_mass(X: np.ndarray, density: float) -> np.ndarray:
    """Consistent scalar mass matrices (ne, 10, 10), kg: rho * int N_a N_b dV (degree 5)."""
    pts, wts = gauss_points(5)
    N, dN = shape_functions(pts)
    det, _ = jacobian(X, dN)
    return density * np.einsum("ga,gb,eg->eab", N, N, det * wts)


def volumes(X: np.ndarray) -> np.ndarray:
    """Element volumes (ne,), m^3 (degree 5: exact for an isoparametric quadratic map's
    det J of degree 3 and its products)."""
    pts, wts = gauss_points(5)
    det, _ = jacobian(X, shape_functions(pts)[1])
    return det @ wts


def quadrature(X: np.ndarray, degree: int = 5) -> tuple[np.ndarray, np.ndarray]:
    """Physical points (ne, ng, 3), m, and weights det J * w (ne, ng), m^3, of each element."""
    pts, wts = gauss_points(degree)
    N, dN = shape_functions(pts)
    det, _ = jacobian(X, dN)
    return np.einsum("ga,eai->egi", N, X), det * wts


def nodal_B(X: np.ndarray) -> np.ndarray:
    """Strain-displacement matrices at each element's ten nodes (ne, 10, 6, 30): the strain
    field evaluated at the nodes (no extrapolation is needed: it is the element's own field)."""
    _, dNdx = jacobian(X, shape_functions(NODES_XI)[1])
    return strain_displacement_n(dNdx)


# --------------------------------------------------------------------------------------------
# faces (6-node triangles)
# --------------------------------------------------------------------------------------------
def tri6_shape_functions(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """N (n, 6) and dN/ds (n, 6, 2) of the 6-node triangle at natural points s (n, 2)."""
    return _quadratic_simplex(s, _TRI_EDGES)


def triangle_points(degree: int = 6) -> tuple[np.ndarray, np.ndarray]:
    """Points (ng, 2) and weights (ng,) on the unit triangle (area 1/2), exact to ``degree``
    (collapsed Gauss-Legendre product)."""
    n = (degree + 1) // 2 + 1  # the collapse's weight (1-u) adds one degree
    x, w = np.polynomial.legendre.leggauss(n)
    x, w = (x + 1) / 2, w / 2
    u, v = (a.ravel() for a in np.meshgrid(x, x, indexing="ij"))
    wu, wv = (a.ravel() for a in np.meshgrid(w, w, indexing="ij"))
    return np.stack([u, v * (1 - u)], 1), wu * wv * (1 - u)


def face_quadrature(Xf: np.ndarray, degree: int = 6):
    """Quadrature on 6-node faces Xf (nf, 6, 3), m: points (nf, ng, 3) m, area-weighted
    normals n dA (nf, ng, 3) m^2 (orientation of the node order), shape values N (ng, 6)."""
    s, w = triangle_points(degree)
    N, dN = tri6_shape_functions(s)
    x = np.einsum("ga,fai->fgi", N, Xf)
    t = np.einsum("gak,fai->fgki", dN, Xf)  # (nf, ng, 2, 3): dx/ds_k
    return x, np.cross(t[:, :, 0], t[:, :, 1]) * w[None, :, None], N


def boundary_faces(nodes: np.ndarray, tets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The mesh's boundary faces (nf, 6) node indices, ordered so that their normals point
    out of the solid, and the tet each belongs to (nf,)."""
    local = tets[:, FACES]  # (ne, 4, 6)
    keys = np.sort(local[:, :, :3], axis=2).reshape(-1, 3)
    _, inv, count = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    once = count[inv.ravel()] == 1
    faces = local.reshape(-1, 6)[once]
    owner = np.repeat(np.arange(len(tets)), 4)[once]
    opposite = tets[owner][np.arange(len(owner)), (3 - np.arange(4 * len(tets)) % 4)[once]]
    # outward: the normal at the face centre points away from the tet's opposite vertex
    c = nodes[faces[:, :3]].mean(1)
    n = np.cross(nodes[faces[:, 1]] - nodes[faces[:, 0]], nodes[faces[:, 2]] - nodes[faces[:, 0]])
    flip = np.einsum("fi,fi->f", n, c - nodes[opposite]) < 0
    faces[flip] = faces[flip][:, [0, 2, 1, 5, 4, 3]]
    return faces, owner
