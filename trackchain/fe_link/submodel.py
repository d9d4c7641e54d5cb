"""Submodels of the filleted link at its hot spots (docs/link-stress.md section 20): a box
of the CAD solid about a spot, meshed finely on its fillets, driven on its cut faces by the
global solution's displacements and loaded by the same rigid-body inertia, so that a fillet
gets the elements a global mesh cannot afford. Free of Exudyn.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse.linalg as spla

from trackchain.fe_link import assembly, cad, tet10
from trackchain.fe_link.quadratic_link import QuadraticLinkFE, locate
from trackchain.fe_link.reduced import rigid_modes
from trackchain.fe_link.stress import nodal_stresses, von_mises


@dataclass(frozen=True)
class Submodel:
    """A submodel's mesh, the nodes on its cut faces and its centre and half size, m."""

    mesh: cad.TetMesh
    cut: np.ndarray
    centre: np.ndarray
    half_size: float


def build_submodel(g, fillet_radius: float, centre, half_size: float, surface_size: float,
                   far_size: float) -> Submodel:
    """Mesh the link's solid (its pin included) inside the cube of ``half_size`` about
    ``centre`` (3,) m: ``surface_size`` on its curved faces, ``far_size`` elsewhere."""
    centre = np.asarray(centre, float)
    z_out = g.rail_center_z + g.rail_offset + g.rail_width / 2
    with cad._gmsh("submodel") as gmsh:
        occ = gmsh.model.occ
        body, _ = cad._link_body(gmsh, g, fillet_radius)
        pin = occ.addCylinder(-g.pitch / 2, 0, -z_out, 0, 0, 2 * z_out, g.rear_bore_radius)
        parts, _ = occ.fragment([(3, body)], [(3, pin)])
        box = occ.addBox(*(centre - half_size), *(3 * [2 * half_size]))
        occ.intersect(parts, [(3, box)])
        occ.synchronize()
        curved = [t for _, t in gmsh.model.getEntities(2) if gmsh.model.getType(2, t) != "Plane"]
        cad._refine_near(gmsh, curved, surface_size, far_size, 3 * surface_size)
        nodes, tets, region = cad._mesh_tet10(gmsh, far_size)
    faces, _ = tet10.boundary_faces(nodes, tets)
    on_cut = np.any(np.abs(np.abs(nodes - centre) - half_size) < 1e-7, axis=1)
    mesh = cad.TetMesh(nodes, tets, region, ("solid",), faces)
    return Submodel(mesh, np.nonzero(on_cut)[0], centre, half_size)


def global_displacements(fe: QuadraticLinkFE, u: np.ndarray, points: np.ndarray) -> np.ndarray:
    """The global solution's displacements (m, 3) at points (m, 3) m: each point located in
    its tet on the curved map (:func:`quadratic_link.locate`) and the element's quadratic
    field evaluated there (a linear field is reproduced exactly)."""
    e, xi = locate(fe, points)
    N, _ = tet10.shape_functions(xi)
    return np.einsum("ma,mai->mi", N, u.reshape(-1, 3)[fe.mesh.tets[e]])


def solve_submodel(sub: Submodel, fe: QuadraticLinkFE, u: np.ndarray, f: np.ndarray
                   ) -> np.ndarray:
    """The submodel's displacements (3n_sub,) m: the global field u (3n,) on the cut faces,
    the global load f's rigid-body inertia (the d'Alembert field that balances f on the
    whole link) as body load; no contact patch may lie inside the box."""
    m = sub.mesh
    K = assembly.stiffness_matrix(m.nodes, m.tets, fe.D)
    M = assembly.mass_matrix(m.nodes, m.tets, fe.props.density)
    R = rigid_modes(fe.mesh.nodes - fe.props.center_of_mass)
    MR = fe.M @ R
    a = np.linalg.solve(R.T @ MR, R.T @ f)  # the rigid-body acceleration of the whole link
    inertia = -(M @ (rigid_modes(m.nodes - fe.props.center_of_mass) @ a))
    fixed = (3 * sub.cut[:, None] + np.arange(3)).ravel()
    us = np.zeros(3 * m.n_nodes)
    us[fixed] = global_displacements(fe, u, m.nodes[sub.cut]).ravel()
    free = np.setdiff1d(np.arange(3 * m.n_nodes), fixed)
    rhs = inertia[free] - K[free][:, fixed] @ us[fixed]
    us[free] = spla.spsolve(K[free][:, free].tocsc(), rhs)
    return us


def spot_peak(sub: Submodel, D: np.ndarray, us: np.ndarray, spot, radius: float) -> float:
    """The largest von Mises (Pa) at the submodel's surface nodes within ``radius`` (m) of
    ``spot`` (3,), off the cut faces."""
    s = nodal_stresses(sub.mesh.nodes, sub.mesh.tets, D, us)
    surf = np.setdiff1d(sub.mesh.surface_nodes(), sub.cut)
    d = np.linalg.norm(sub.mesh.nodes[surf] - np.asarray(spot), axis=1)
    near = surf[d <= radius]
    if len(near) == 0:
        near = surf[[np.argmin(d)]]
    return float(von_mises(s[near]).max())
