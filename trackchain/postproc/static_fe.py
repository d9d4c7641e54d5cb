"""FE static snapshots of the link (the paper's Fig. 21 and 22): pin ends clamped, the contact
force of an instant applied on its node set, von Mises of every element.

Layers: :func:`solve_clamped` solves K u = f with the dofs of some nodes held at zero and
returns the reactions; :func:`clamped_static` loads a link model on a node set and clamps its
pin bores; :func:`clamped_static_von_mises` keeps only the element von Mises stress.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from trackchain.fe_link.link import LinkFE
from trackchain.fe_link.loads import distribute_wrench
from trackchain.fe_link.stress import element_stresses, von_mises

CLAMPED_SETS = ("rear_bore", "front_bore")


@dataclass(frozen=True)
class StaticSolution:
    """A clamped static solution: displacements u (n_nodes, 3) m, reactions (n_nodes, 3) N
    (the supports' forces on the body, K u - f; zero except on the clamped nodes) and the von
    Mises stress (ne,) Pa at the element centres."""

    u: np.ndarray
    reactions: np.ndarray
    von_mises: np.ndarray


def solve_clamped(K: sp.spmatrix | np.ndarray, n_nodes: int, clamped_nodes: np.ndarray,
                  f_nodal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Solve K u = f with every dof of ``clamped_nodes`` held at zero.

    K (3n, 3n) N/m, dofs interleaved x, y, z per node; clamped_nodes: node indices (any
    order, repeats allowed, at least one); f_nodal (n, 3) N. Returns u (n, 3) m and the
    reactions (n, 3) N = K u - f on the clamped nodes (exactly zero elsewhere), so that
    f + reactions is self-equilibrated.
    """
    f = np.asarray(f_nodal, float)
    if f.shape != (n_nodes, 3):
        raise ValueError(f"f_nodal has shape {f.shape}, expected ({n_nodes}, 3)")
    clamped = np.zeros(n_nodes, bool)
    clamped[np.asarray(clamped_nodes, int)] = True
    if not clamped.any():
        raise ValueError("no clamped node: the stiffness of a free body is singular")
    free = ~np.repeat(clamped, 3)
    K = sp.csr_matrix(K)
    u = np.zeros(3 * n_nodes)
    if free.any():
        u[free] = spla.spsolve(K[free][:, free].tocsc(), f.ravel()[free])
    reactions = (K @ u - f.ravel()).reshape(n_nodes, 3)
    reactions[~clamped] = 0.0
    return u.reshape(n_nodes, 3), reactions


def set_load(fe: LinkFE, set_name: str, force_body: np.ndarray,
             moment_body: np.ndarray | None = None) -> np.ndarray:
    """Nodal forces (n_nodes, 3) N: a force (3,) N and a moment (3,) N m about the centre of
    mass, body frame, spread on node set ``set_name`` (see
    :func:`trackchain.fe_link.loads.distribute_wrench`)."""
    nodes = fe.mesh.nodes - fe.props.center_of_mass
    idx = np.asarray(fe.mesh.node_sets[set_name])
    F = np.asarray(force_body, float)
    M = np.zeros(3) if moment_body is None else np.asarray(moment_body, float)
    c = nodes[idx].mean(0)
    f = np.zeros((len(nodes), 3))
    f[idx] = distribute_wrench(nodes[idx], F, M - np.cross(c, F))
    return f


def clamped_static(fe: LinkFE, set_name: str, force_body: np.ndarray,
                   moment_body: np.ndarray | None = None,
                   clamped_sets: Sequence[str] = CLAMPED_SETS) -> StaticSolution:
    """Static solution of the link with the node sets ``clamped_sets`` (default both pin
    bores) clamped, under a force (3,) N and a moment (3,) N m about the centre of mass, body
    frame, spread on node set ``set_name``."""
    mesh = fe.mesh
    f = set_load(fe, set_name, force_body, moment_body)
    clamped = np.concatenate([np.asarray(mesh.node_sets[s], int) for s in clamped_sets])
    u, reactions = solve_clamped(fe.K, mesh.n_nodes, clamped, f)
    vm = von_mises(element_stresses(mesh.nodes, mesh.hexes, fe.D, u.ravel()))
    return StaticSolution(u, reactions, vm)


def clamped_static_von_mises(fe: LinkFE, set_name: str, force_body: np.ndarray,
                             moment_body: np.ndarray | None = None) -> np.ndarray:
    """Von Mises (ne,) Pa of the link with both pin bores clamped under a force (3,) N (and a
    moment about the centre of mass, N m) in the body frame spread on node set ``set_name``."""
    return clamped_static(fe, set_name, force_body, moment_body).von_mises
