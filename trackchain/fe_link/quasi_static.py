"""The link's quasi-static stress: the inertia-relief static FE response to its loads'
generalized components (docs/link-stress.md section 13), free of Exudyn.

Every load the post-processor puts on a link is a combination of a few fixed nodal patterns:
a wrench (force and moment about the link's centre of mass, body frame) on each loaded node
set, spread by :func:`trackchain.fe_link.loads.distribute_wrench`, and the centrifugal field
-M w x (w x u) = sum_ab (delta_ab |w|^2 - w_a w_b) M (u_a e_b), bilinear in the body angular
velocity w. Gravity and the rigid-body inertia -M (A^T R'' + alpha x u) are rigid-body fields:
the inertia relief balances them and they carry no stress. With the inertia-relief static
response u_j of each pattern (the link free, its rigid-body d'Alembert loads balancing the
pattern: [[K, M R], [R^T M, 0]] [u; mu] = [f; 0]) the full static response at any instant is
sigma_qs(t) = sum_j c_j(t) sigma_j: no FE solve per step.

Arrays: nodal patterns and displacements (3n, J), dofs interleaved x, y, z per node; stresses
(J, ne, 6) Pa per unit component (N, N m or rad^2/s^2), Voigt order of ``stress``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from trackchain.fe_link.link import LinkFE
from trackchain.fe_link.loads import set_wrench_loads
from trackchain.fe_link.reduced import attachment_modes
from trackchain.fe_link.stress import element_stresses

# The loaded node sets by the label the load components use (docs/link-stress.md section 11):
# ground contact, the rails' contacts (rollers, carrier, idler, side stops), the sprocket's
# bushing, the two pin bores.
LOAD_SETS = {"ground": "ground_points", "rails": "rail_tops", "sprocket": "bushing_surface",
             "rear": "rear_bore", "front": "front_bore"}
AXES = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
XYZ = "xyz"
CENTRIFUGAL = tuple(f"centrifugal.{XYZ[a]}{XYZ[b]}" for a in range(3) for b in range(3))


def component_names(labels=tuple(LOAD_SETS)) -> tuple[str, ...]:
    """Names of the generalized load components: '<label>.<Fx..Mz>' per loaded set, then the
    nine centrifugal components 'centrifugal.<ab>' (coefficient of M u_a e_b)."""
    return tuple(f"{lab}.{ax}" for lab in labels for ax in AXES) + CENTRIFUGAL


def compact_component_names() -> tuple[str, ...]:
    """The compact load components a run keeps for every link at every step: the loaded
    sets' wrench components of :func:`component_names`, then the body angular velocity
    'omega.x/y/z' (the nine centrifugal components follow from it)."""
    return component_names()[:6 * len(LOAD_SETS)] + ("omega.x", "omega.y", "omega.z")


def component_loads(nodes: np.ndarray, node_sets: dict, M, sets: dict = LOAD_SETS
                    ) -> np.ndarray:
    """Nodal force patterns (3n, J) of the components of :func:`component_names` (``sets``:
    label -> node set name): unit wrenches about the body origin (the centre of mass) on each
    set, then the centrifugal fields M (u_a e_b); ``nodes`` (n, 3) m in the body frame."""
    cols = [set_wrench_loads(nodes, np.asarray(node_sets[name]), about=np.zeros(3))
            for name in sets.values()]
    fields = np.zeros((nodes.size, 9))
    for a in range(3):
        for b in range(3):
            fields[b::3, 3 * a + b] = nodes[:, a]
    return np.hstack(cols + [M @ fields])


@dataclass(frozen=True)
class StaticBasis:
    """The inertia-relief static responses of the load components ``names`` (J,): nodal
    patterns ``loads`` (3n, J), displacements (3n, J) m per unit component (M-orthogonal to
    the rigid-body motions) and element-centre stresses (J, ne, 6) Pa per unit component."""

    names: tuple[str, ...]
    sets: dict
    loads: np.ndarray
    displacements: np.ndarray
    stresses: np.ndarray


def static_basis(fe: LinkFE, sets: dict = LOAD_SETS) -> StaticBasis:
    """:class:`StaticBasis` of link model ``fe`` (one sparse factorisation, J solves)."""
    nodes = fe.mesh.nodes - fe.props.center_of_mass
    loads = component_loads(nodes, fe.mesh.node_sets, fe.M, sets)
    return static_responses(fe, loads, component_names(tuple(sets)), sets)


def static_responses(fe: LinkFE, loads: np.ndarray, names: tuple[str, ...],
                     sets: dict | None = None) -> StaticBasis:
    """:class:`StaticBasis` of any nodal load patterns ``loads`` (3n, J) named ``names``."""
    nodes = fe.mesh.nodes - fe.props.center_of_mass
    u = attachment_modes(fe.K, fe.M, nodes, loads)
    stresses = element_stresses(fe.mesh.nodes, fe.mesh.hexes, fe.D, u)
    return StaticBasis(tuple(names), dict(sets or {}), loads, u, stresses)


def memory_estimate_bytes(n_dofs: int, nnz: int, n_modes: int, n_components: int,
                          n_elements: int) -> int:
    """A bound on the memory the stress model of a mesh needs, bytes: the sparse LU of the
    shift-inverted and of the bordered stiffness (fill taken as 40 times nnz(K), 16 bytes a
    stored value with its index; a 3D hex mesh's nested-dissection fill at the link's sizes
    is 10-30 times), the Lanczos basis (2 n_modes + 30 vectors), the modes and the
    static patterns and responses, and their element stresses."""
    lu = 2 * 40 * nnz * 16
    vectors = 8 * n_dofs * (2 * n_modes + 30 + n_modes + 2 * n_components)
    stresses = 8 * (n_modes + n_components) * n_elements * 6
    return int(lu + vectors + stresses)


def available_memory_bytes() -> int:
    """Physical memory now available on this machine, bytes (MemAvailable, else total)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
