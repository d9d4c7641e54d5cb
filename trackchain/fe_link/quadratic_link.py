"""The filleted link in 10-node tetrahedra: sets, named locations, matrices, modes, the
inertia-relief static response and the stress at surface nodes (docs/link-stress.md
section 20). The paper mesh (:mod:`trackchain.fe_link.link`) stays the paper's own model.

Arrays: nodes (n, 3) m in the link frame; dofs interleaved x, y, z; nodal stresses (k, n, 6)
Pa, Voigt order of :mod:`trackchain.fe_link.stress`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from trackchain.fe_link import assembly, cad, hex8, tet10
from trackchain.fe_link.convergence import _factor, direct_modes
from trackchain.fe_link.link import MassProperties, quadrature_mass_properties
from trackchain.fe_link.mesh import ground_point_targets, pick_targets
from trackchain.fe_link.reduced import rigid_modes
from trackchain.fe_link.stress import nodal_stresses
from trackchain.params import Link


@dataclass(frozen=True)
class QuadraticLinkFE:
    """An assembled filleted link: its mesh (:class:`cad.TetMesh`), D (6, 6) Pa, K and the
    consistent M (3n, 3n), mass properties, and points along its sharp edges (list of
    (9, 3) arrays, m)."""

    name: str
    mesh: cad.TetMesh
    D: np.ndarray
    K: sp.csr_matrix
    M: sp.csr_matrix
    props: MassProperties
    sharp: tuple

    @property
    def n_dofs(self) -> int:
        return 3 * self.mesh.n_nodes


def tet_mass_properties(nodes: np.ndarray, tets: np.ndarray, mass: float) -> MassProperties:
    """Mass, centre of mass and inertia of the tet10 solid with the density that makes it
    weigh ``mass`` kg (degree-5 quadrature)."""
    return quadrature_mass_properties(*tet10.quadrature(nodes[tets]), mass)


def build_quadratic_link(link: Link, name: str = "q3") -> QuadraticLinkFE:
    """Mesh the filleted link of ``link`` at ``name`` (q1|q2|q3; another is refused by
    ``surface_size`` before meshing) and assemble it."""
    g, q = link.geometry, link.quadratic
    nodes, tets, region, sharp = cad.link_tet_mesh(
        g, q.fillet_radius, q.element_size, q.surface_size(name),
        np.array(list(named_points(link).values())))
    faces, _ = tet10.boundary_faces(nodes, tets)
    mesh = cad.TetMesh(nodes, tets, region, cad.QUADRATIC_REGIONS, faces)
    mesh.node_sets.update(_node_sets(g, mesh))
    mesh.face_sets.update(_face_sets(g, mesh))
    props = tet_mass_properties(nodes, tets, link.mass)
    D = hex8.elasticity_matrix(link.material.youngs_modulus, link.material.poisson_ratio)
    K = assembly.stiffness_matrix(nodes, tets, D)
    M = assembly.mass_matrix(nodes, tets, props.density)
    return QuadraticLinkFE(name, mesh, D, K, M, props, tuple(sharp))


# --------------------------------------------------------------------------------------------
# sets
# --------------------------------------------------------------------------------------------
def _node_sets(g, mesh: cad.TetMesh) -> dict[str, np.ndarray]:
    """The rear bore (the pin's interface with the rear bosses), the front bores, the
    bushing's surface, the rail tops, the grouser tips: node indices, sorted."""
    tol = 1e-6
    x, y, z = mesh.nodes.T
    z_in = g.rail_center_z + g.rail_offset - g.rail_width / 2
    on = {
        "rear_bore": (np.abs(np.hypot(x + g.pitch / 2, y) - g.rear_bore_radius) < tol)
        & (np.abs(z) > z_in - tol),
        "front_bore": np.abs(np.hypot(x - g.pitch / 2, y) - g.front_bore_radius) < tol,
        "bushing_surface": (np.abs(np.hypot(x + g.pitch / 2, y) - g.bushing_radius) < tol)
        & (np.abs(z) < z_in + tol),
        "rail_tops": np.abs(y - g.rail_top) < tol,
        "grouser_tips": np.abs(y - g.grouser_tip) < tol,
    }
    return {k: np.nonzero(v)[0] for k, v in on.items()}


def _face_sets(g, mesh: cad.TetMesh) -> dict[str, np.ndarray]:
    """Boundary faces whose six nodes all lie in a node set, per set (the rear bore is
    internal: its faces are the pin's, from the pin's own boundary)."""
    out = {}
    for name in ("front_bore", "bushing_surface", "rail_tops", "grouser_tips"):
        inset = np.zeros(mesh.n_nodes, bool)
        inset[mesh.node_sets[name]] = True
        out[name] = np.nonzero(inset[mesh.faces].all(1))[0]
    return out


def rear_bore_faces(mesh: cad.TetMesh) -> np.ndarray:
    """The pin's faces on its interface with the rear bosses (nf, 6), normals out of the
    pin (into the bosses)."""
    pin = mesh.tets[mesh.region == mesh.regions.index("pin")]
    faces, _ = tet10.boundary_faces(mesh.nodes, pin)
    inset = np.zeros(mesh.n_nodes, bool)
    inset[mesh.node_sets["rear_bore"]] = True
    return faces[inset[faces].all(1)]


def named_points(link: Link) -> dict[str, np.ndarray]:
    """The paper's named locations as points of the link frame (m): the targets of the
    paper mesh's picks (:func:`trackchain.fe_link.mesh.pick_targets`), so that the same point
    is read on every mesh."""
    return {k: np.asarray(t, float) for k, (_, t) in pick_targets(link.geometry).items()
            if k.startswith("element_")}


def ground_points(link: Link) -> np.ndarray:
    """The nine ground points (9, 3), m (as the contact model's)."""
    return ground_point_targets(link.geometry)


# --------------------------------------------------------------------------------------------
# solves
# --------------------------------------------------------------------------------------------
class InertiaRelief:
    """Static responses of the free link to loads balanced by its rigid-body inertia:
    u = P K_s^-1 P^T f with P^T = I - M R (R^T M R)^-1 R^T the d'Alembert balance and the
    result made M-orthogonal to the rigid motions (the bordered system of
    :func:`trackchain.fe_link.reduced.attachment_modes`, solved through a 3-2-1 support so
    that one symmetric minimum-degree factorisation serves)."""

    def __init__(self, fe: QuadraticLinkFE):
        self.fe = fe
        nodes = fe.mesh.nodes - fe.props.center_of_mass
        self.R = rigid_modes(nodes)
        self.MR = fe.M @ self.R
        self.G = np.linalg.inv(self.R.T @ self.MR)
        self.fixed = _support_dofs(nodes)
        free = np.ones(fe.n_dofs, bool)
        free[self.fixed] = False
        self.free = np.nonzero(free)[0]
        self.lu = _factor(fe.K[self.free][:, self.free].tocsc())

    def solve(self, f: np.ndarray) -> np.ndarray:
        """Displacements (3n, k) m of nodal loads f (3n, k) N."""
        f = np.atleast_2d(f.T).T
        balanced = f - self.MR @ (self.G @ (self.R.T @ f))
        u = np.zeros_like(balanced)
        u[self.free] = self.lu.solve(balanced[self.free])
        return u - self.R @ (self.G @ (self.MR.T @ u))


def _support_dofs(nodes: np.ndarray) -> np.ndarray:
    """A 3-2-1 support (six dofs) on three far-apart nodes: it removes the rigid motions and
    nothing else."""
    a = int(np.argmin(nodes[:, 0]))
    b = int(np.argmax(nodes[:, 0]))
    c = int(np.argmax(np.abs(nodes[:, 2] - nodes[a, 2]) + np.abs(nodes[:, 2] - nodes[b, 2])))
    return np.array([3 * a, 3 * a + 1, 3 * a + 2, 3 * b + 1, 3 * b + 2, 3 * c + 1])


def modes(fe: QuadraticLinkFE, n_modes: int = 10):
    """The first ``n_modes`` free-free elastic modes (consistent mass)."""
    return direct_modes(fe.K, fe.M, n_modes)


def surface_stresses(fe: QuadraticLinkFE, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The surface nodes (ns,) and their averaged nodal stresses (k, ns, 6), Pa."""
    s = nodal_stresses(fe.mesh.nodes, fe.mesh.tets, fe.D, u)
    surf = fe.mesh.surface_nodes()
    return surf, s[:, surf]


def locate(fe: QuadraticLinkFE, points: np.ndarray, candidates: int = 40
           ) -> tuple[np.ndarray, np.ndarray]:
    """The tet (m,) holding each point (m, 3) m and the point's natural coordinates (m, 3)
    in it: among the ``candidates`` tets nearest by centre, the one whose vertices'
    barycentric coordinates hold the point best, then Newton on the element's quadratic
    (curved) map x(xi) = p. A point just outside the mesh (a curved face's chord) gets the
    nearest tet's extrapolated coordinates."""
    from scipy.spatial import cKDTree
    X = fe.mesh.nodes[fe.mesh.tets]
    V = X[:, :4]
    tree = cKDTree(V.mean(1))
    T = np.stack([V[:, 1] - V[:, 0], V[:, 2] - V[:, 0], V[:, 3] - V[:, 0]], 2)
    pts = np.atleast_2d(points)
    cand = np.atleast_2d(tree.query(pts, k=min(candidates, len(V)))[1])  # (m, c)
    xi = np.linalg.solve(T[cand], (pts[:, None] - V[cand, 0])[..., None])[..., 0]
    L = np.concatenate([1 - xi.sum(-1, keepdims=True), xi], -1).min(-1)  # (m, c)
    best = np.argmax(L, axis=1)
    e = cand[np.arange(len(pts)), best]
    xi = xi[np.arange(len(pts)), best]
    for _ in range(8):
        N, dN = tet10.shape_functions(xi)  # (m, 10), (m, 10, 3)
        x = np.einsum("ma,mai->mi", N, X[e])
        J = np.einsum("mak,mai->mik", dN, X[e])  # dx_i / dxi_k
        xi = xi + np.linalg.solve(J, (pts - x)[..., None])[..., 0]
    return e, xi


def sharp_zone(fe: QuadraticLinkFE, link: Link, points: np.ndarray) -> np.ndarray:
    """True for the points (m, 3) within three fillet radii (at least 5 mm) of an edge the
    solid leaves sharp (``fe.sharp``; singular: their stress grows without bound with
    refinement, so they are no result)."""
    from scipy.spatial import cKDTree

    if not fe.sharp:
        return np.zeros(len(points), bool)
    r = max(3 * link.quadratic.fillet_radius, 0.005)
    return cKDTree(np.concatenate(fe.sharp)).query(points)[0] < r


def point_stresses(fe: QuadraticLinkFE, points: np.ndarray, u: np.ndarray) -> np.ndarray:
    """The stress field at points (m, 3) inside the link (k, m, 6), Pa, for displacements u
    (3n, k): each point located in its tet (:func:`locate`) and the element's own field
    evaluated there."""
    e, xi = locate(fe, points)
    X = fe.mesh.nodes[fe.mesh.tets[e]]  # (m, 10, 3)
    _, dN = tet10.shape_functions(xi)  # (m, 10, 3)
    J = np.einsum("mai,maj->mij", dN, X)  # J_ij = d x_j / d xi_i, as hex8.jacobian
    dNdx = np.einsum("mij,maj->mai", np.linalg.inv(J), dN)
    B = hex8.strain_displacement_n(dNdx)  # (m, 6, 30)
    U = np.atleast_2d(u.T).T[assembly.element_dofs(fe.mesh.tets[e])]  # (m, 30, k)
    return np.einsum("ij,mjl,mlk->kmi", fe.D, B, U)
