"""FE static snapshots of the link (the paper's Fig. 21 and 22): pin ends clamped, the contact
force of an instant applied on its node set, von Mises of every element."""

from __future__ import annotations

import numpy as np
import scipy.sparse.linalg as spla

from trackchain.fe_link.link import LinkFE
from trackchain.fe_link.stress import element_stresses, von_mises
from trackchain.postproc.modal_forces import distribute_wrench


def clamped_static_von_mises(fe: LinkFE, set_name: str, force_body: np.ndarray,
                             moment_body: np.ndarray | None = None) -> np.ndarray:
    """Von Mises (ne,) Pa of the link with both pin bores clamped under a force (3,) N (and a
    moment about the centre of mass, N m) in the body frame spread on node set ``set_name``."""
    mesh = fe.mesh
    nodes = mesh.nodes - fe.props.center_of_mass
    idx = np.asarray(mesh.node_sets[set_name])
    c = nodes[idx].mean(0)
    M = np.zeros(3) if moment_body is None else np.asarray(moment_body)
    f = np.zeros((len(nodes), 3))
    f[idx] = distribute_wrench(nodes[idx], np.asarray(force_body), M - np.cross(c, force_body))
    clamped = np.zeros(len(nodes), bool)
    clamped[mesh.node_sets["rear_bore"]] = True
    clamped[mesh.node_sets["front_bore"]] = True
    free = ~np.repeat(clamped, 3)
    K = fe.K.tocsr()
    u = np.zeros(3 * len(nodes))
    u[free] = spla.spsolve(K[free][:, free].tocsc(), f.ravel()[free])
    return von_mises(element_stresses(mesh.nodes, mesh.hexes, fe.D, u))
