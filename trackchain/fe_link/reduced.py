"""The reduced basis of a flexible (floating frame of reference) link, free of Exudyn.

The basis is a Rayleigh-Ritz basis of the link's FE model (docs/model.md, "Flexible links"):

- ``free-free``: the first n free-free elastic modes (mass-normalised), the basis the
  decoupled post-processor uses;
- ``free-free+attachment`` (default): the same modes plus the inertia-relief attachment
  modes of the two pin bores (the static deformation under each of the six unit wrenches a
  bore's joint marker can pass, spread on the marker's own interface nodes the way the
  marker spreads them; each load balanced by the rigid-body inertia it causes; a revolute
  pin passes no moment about its axis, a clamp or a pin-end force element does), so that the
  local
  deformation under the joint loads, which free-free modes need hundreds of modes to
  represent, is in the basis.

Both are orthogonalised by the reduced eigenproblem (Rayleigh-Ritz), so the basis is
M-orthonormal and K-diagonal and, because the free-free modes are in its span, its first n
frequencies are the FE model's free-free frequencies (Ritz values are upper bounds, reached
for vectors in the span). Every vector is M-orthogonal to the rigid-body motions, so the
floating frame is the link's (linearised) mean-axis frame: its origin does not move relative
to the centre of mass.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from trackchain.errors import ParameterError
from trackchain.fe_link.link import LinkFE, extended_damping_ratios, link_modes
from trackchain.fe_link.loads import set_wrench_loads
from trackchain.fe_link.stress import stress_modes
from trackchain.params import BASES

BORES = ("rear_bore", "front_bore")


@dataclass(frozen=True)
class ReducedBasis:
    """A link's reduced basis.

    kind: one of ``BASES``; Phi (3n, m) M-orthonormal vectors (x, y, z per node, link
    frame); omega (m,) rad/s their circular frequencies (Phi^T K Phi = diag(omega^2));
    n_free: the first n_free are the free-free modes (Table II damping); zeta (m,) modal
    damping ratios; interface: bore name -> the node indices (subset of the bore's node set)
    its joint marker averages over; free_shapes (3n, n_free) the free-free modes themselves
    (the decoupled route's basis, for projecting the coupled deformation)."""

    kind: str
    Phi: np.ndarray
    omega: np.ndarray
    n_free: int
    zeta: np.ndarray
    interface: dict[str, np.ndarray]
    free_shapes: np.ndarray

    @property
    def n_modes(self) -> int:
        return self.Phi.shape[1]

    @property
    def frequencies_hz(self) -> np.ndarray:
        return self.omega / (2 * np.pi)


def rigid_modes(nodes: np.ndarray) -> np.ndarray:
    """The six rigid-body motions (3n, 6) of ``nodes`` (n, 3) m: translations x, y, z, then
    rotations about x, y, z through the origin."""
    n = len(nodes)
    R = np.zeros((3 * n, 6))
    for i in range(3):
        R[i::3, i] = 1.0
        R[:, 3 + i] = np.cross(np.eye(3)[i], nodes).ravel()
    return R


def wrench_loads(nodes: np.ndarray, idx: np.ndarray, n_wrenches: int = 5) -> np.ndarray:
    """Nodal forces (3n, n_wrenches) of the unit wrenches (forces x, y, z of 1 N, then
    moments about x, y (and z with 6) of 1 N m about the set's centroid) spread on node set
    ``idx`` as the least-squares rigid (RBE3-like) distribution of the post-processor
    (``distribute_wrench``)."""
    return set_wrench_loads(nodes, idx)[:, :n_wrenches]


def attachment_modes(K: sp.spmatrix, M: sp.spmatrix, nodes: np.ndarray, loads: np.ndarray
                     ) -> np.ndarray:
    """Inertia-relief attachment modes (3n, k): the deformations u under the loads (3n, k)
    with the rigid-body inertia that balances them, M-orthogonal to the rigid-body motions:
    [[K, M R], [R^T M, 0]] [u; mu] = [f; 0] (the multipliers mu are that inertia)."""
    R = rigid_modes(nodes)
    MR = sp.csr_matrix(M @ R)
    A = sp.bmat([[K, MR], [MR.T, None]], format="csc")
    rhs = np.vstack([loads, np.zeros((6, loads.shape[1]))])
    return spla.splu(A).solve(rhs)[: K.shape[0]]


def symmetric_subset(points: np.ndarray, centre: np.ndarray, n: int) -> np.ndarray:
    """Indices of about ``n`` of ``points`` (N, 3), spread over them and closed under the
    mirrors y -> -y and z -> -z through ``centre`` (3,) where the points have mirror images
    (the link's bores do): seeds by farthest-point sampling in the quadrant y, z >= 0, with
    their images. A subset symmetric like this has its mean on the bore's axis in y and z,
    so a marker on it needs almost no offset. All points if n >= N."""
    N = len(points)
    if n >= N:
        return np.arange(N)
    from scipy.spatial import cKDTree

    rel = points - centre
    tree = cKDTree(rel)
    quadrant = np.flatnonzero((rel[:, 1] >= -1e-9) & (rel[:, 2] >= -1e-9))
    chosen: set[int] = set()
    k = max(1, -(-n // 4))
    while len(chosen) < min(n, N):
        seeds = quadrant[spread_subset(rel[quadrant], k)]
        chosen = set()
        for i in seeds:
            for sy in (1, -1):
                for sz in (1, -1):
                    d, j = tree.query(rel[i] * np.array([1.0, sy, sz]))
                    chosen.add(int(j) if d < 1e-9 else int(i))
        if k >= len(quadrant):
            break
        k += 1
    return np.array(sorted(chosen))


def spread_subset(points: np.ndarray, n: int) -> np.ndarray:
    """Indices of ``n`` of ``points`` (N, 3) spread over them (farthest-point sampling from
    the point farthest from the centroid; deterministic); all if n >= N."""
    N = len(points)
    if n >= N:
        return np.arange(N)
    chosen = [int(np.argmax(np.linalg.norm(points - points.mean(0), axis=1)))]
    d = np.linalg.norm(points - points[chosen[0]], axis=1)
    for _ in range(n - 1):
        k = int(np.argmax(d))
        chosen.append(k)
        d = np.minimum(d, np.linalg.norm(points - points[k], axis=1))
    return np.sort(np.array(chosen))


def reduced_basis(fe: LinkFE, kind: str, n_free: int, interface_nodes: int) -> ReducedBasis:
    """The reduced basis ``kind`` (``BASES``) of link ``fe`` with its first ``n_free``
    free-free modes (Table II's damping ratios for modes 1-10, their mean beyond:
    ``extended_damping_ratios``) and joint markers averaging over ``interface_nodes`` nodes
    of each bore (>= 3). Attachment vectors take the largest of the free-free modes' ratios
    (they lie far above the modes Table II measured)."""
    if kind not in BASES:
        raise ParameterError(f"links.basis = {kind!r}: must be one of {', '.join(BASES)}")
    zeta_free = extended_damping_ratios(n_free)  # validates n_free
    if not (isinstance(interface_nodes, int) and interface_nodes >= 3):
        raise ParameterError(f"links.interface_nodes = {interface_nodes!r}: must be an "
                             "integer >= 3 (a rigid marker needs three nodes)")
    nodes = fe.mesh.nodes
    n_basis = n_free + (6 * len(BORES) if kind == "free-free+attachment" else 0)
    if n_basis > 3 * len(nodes) - 6:
        raise ParameterError(f"links.free_modes = {n_free}: the basis would have {n_basis} "
                             f"vectors, more than the mesh's {3 * len(nodes) - 6} elastic "
                             "degrees of freedom")
    interface = {}
    for b in BORES:
        idx = np.asarray(fe.mesh.node_sets[b])
        interface[b] = idx[symmetric_subset(nodes[idx], bore_centre(fe, b), interface_nodes)]
    free = link_modes(fe, n_free)
    V = free.shapes
    if kind == "free-free+attachment":
        loads = np.hstack([wrench_loads(nodes, interface[b], 6) for b in BORES])
        att = attachment_modes(fe.K, fe.M, nodes, loads)
        # scale to unit mass norm before Ritz, for conditioning
        att /= np.sqrt(np.einsum("ij,ij->j", att, fe.M @ att))
        V = np.hstack([V, att])
    Kr, Mr = V.T @ (fe.K @ V), V.T @ (fe.M @ V)
    Kr, Mr = 0.5 * (Kr + Kr.T), 0.5 * (Mr + Mr.T)
    lam, X = la.eigh(Kr, Mr)
    Phi = V @ X
    # the first n_free keep the sign of the free-free modes they reproduce
    s = np.sign(np.einsum("ij,ij->j", Phi[:, :n_free], fe.M @ free.shapes))
    Phi[:, :n_free] *= np.where(s == 0, 1.0, s)
    Phi = np.ascontiguousarray(Phi)
    zeta = np.full(Phi.shape[1], zeta_free.max())
    zeta[:n_free] = zeta_free
    return ReducedBasis(kind, Phi, np.sqrt(np.maximum(lam, 0.0)), n_free, zeta, interface,
                        free.shapes)


def bore_centre(fe: LinkFE, bore: str) -> np.ndarray:
    """The centre (3,) m of pin bore ``bore`` (rear_bore/front_bore) in the link frame: on
    its axis (y = 0) at the middle of its x extent, at z = 0."""
    p = fe.mesh.nodes[fe.mesh.node_sets[bore]]
    return np.array([0.5 * (p[:, 0].min() + p[:, 0].max()), 0.0, 0.0])


def basis_stress_modes(fe: LinkFE, basis: ReducedBasis, elements: np.ndarray | None = None
                       ) -> np.ndarray:
    """Element-centre stress per unit reduced coordinate (m, ne, 6) Pa (xx, yy, zz, xy, yz,
    zx as fe_link's stress modes), of all elements or of ``elements``."""
    hexes = fe.mesh.hexes if elements is None else fe.mesh.hexes[np.asarray(elements)]
    return stress_modes(fe.mesh.nodes, hexes, fe.D, basis.Phi)


def check_rigid_orthogonal(fe: LinkFE, basis: ReducedBasis) -> float:
    """Largest |R^T M Phi| (kg m) of the basis against the rigid-body motions (should be
    round-off: the floating frame is the mean-axis frame)."""
    R = rigid_modes(fe.mesh.nodes)
    return float(np.abs(R.T @ (fe.M @ basis.Phi)).max())


__all__ = ["BASES", "BORES", "ReducedBasis", "reduced_basis", "attachment_modes",
           "rigid_modes", "wrench_loads", "spread_subset", "symmetric_subset", "bore_centre",
           "basis_stress_modes", "check_rigid_orthogonal"]
