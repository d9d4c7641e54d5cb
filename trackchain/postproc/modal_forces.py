"""Modal forces of the flexible link by origin (docs/link-stress.md section 11), free of Exudyn.

Q_k = phi_k^T f with mass-normalised free-free modes phi_k of the FE link and nodal forces f
in the body frame (origin at the centre of mass):

- contact and joint loads: each resultant (force F, moment M about the node set's centroid)
  is spread over its node set as f_n = F / N + (J^-1 M') x r_n (the least-squares rigid
  distribution, RBE3-like; J = sum |r_n|^2 I - r_n r_n^T), which keeps F and M exactly. For
  the joints this is Eq. 55-57: (Q_c)_f = S_c^T F + S_rc^T M with S_c, S_rc the least-squares
  rigid motion (translation, rotation) of the pin-bore node set, whose transpose is exactly
  this distribution;
- gravity m_n A^T g, rigid-body inertia -m_n (A^T R'' + alpha x u_n) (Eq. 28) and
  centrifugal -m_n w x (w x u_n) (Eq. 35) with the consistent mass matrix: the first two are
  rigid-body fields, M-orthogonal to free-free elastic modes, so they vanish to round-off;
  the centrifugal field does not.

Node sets: ground -> ``ground_points``; rollers, carrier, idler, side stops -> ``rail_tops``;
sprocket -> ``bushing_surface``; rear joint -> ``rear_bore``; front joint -> ``front_bore``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trackchain.fe_link.link import LinkFE
from trackchain.kinematics import GRAVITY

KIND_SETS = {"sprocket": "bushing_surface", "rollers": "rail_tops", "carrier": "rail_tops",
             "idler": "rail_tops", "ground": "ground_points", "side_stop": "rail_tops"}


@dataclass(frozen=True)
class ModalLink:
    """What the modal forces need of the FE link: nodes (n, 3) m in the body frame, modes
    Phi (3n, K), circular frequencies omega (K,) rad/s, node sets, and W = Phi^T M (K, 3n)."""

    nodes: np.ndarray
    Phi: np.ndarray
    omega: np.ndarray
    node_sets: dict
    W: np.ndarray

    @classmethod
    def from_fe(cls, fe: LinkFE, modes) -> ModalLink:
        nodes = fe.mesh.nodes - fe.props.center_of_mass
        Phi = modes.shapes
        return cls(nodes, Phi, modes.omega, fe.mesh.node_sets, (fe.M @ Phi).T)

    def set_projector(self, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(T_F, T_M, centroid): Q = T_F F + T_M M for a wrench (F, M about the centroid)
        spread on node set ``name``; T_F, T_M (K, 3). Cached per set."""
        cache = self.__dict__.setdefault("_projectors", {})
        if name not in cache:
            cache[name] = self._set_projector(name)
        return cache[name]

    def _set_projector(self, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        idx = np.asarray(self.node_sets[name])
        pts = self.nodes[idx]
        c = pts.mean(0)
        r = pts - c
        J = np.einsum("ni,ni->", r, r) * np.eye(3) - r.T @ r
        Jinv = np.linalg.pinv(J)
        phi = self.Phi.reshape(len(self.nodes), 3, -1)[idx]  # (N, 3, K)
        T_F = phi.sum(0).T / len(idx)
        # Q_k = sum_n phi_kn . (a x r_n) = a . sum_n (r_n x phi_kn), a = J^-1 M
        rxphi = np.cross(r[:, :, None], phi, axis=1).sum(0)  # (3, K)
        T_M = rxphi.T @ Jinv
        return T_F, T_M, c

    def field_projection(self, field: np.ndarray) -> np.ndarray:
        """Phi^T M times a displacement-like field (3n,) or (3n, m): (K,) or (K, m)."""
        return self.W @ field

    def rigid_projections(self) -> tuple[np.ndarray, ...]:
        """(P_T, P_R, Pu, Pab), cached: Phi^T M of the uniform translations (K, 3), of the
        rotation fields e_i x u (K, 3), of u (K,) and of the fields u_a e_b (K, 3, 3)."""
        cache = self.__dict__.setdefault("_projectors", {})
        if "_rigid" not in cache:
            u = self.nodes
            n = len(u)
            ones = np.zeros((3 * n, 3))
            for i in range(3):
                ones[i::3, i] = 1.0
            rot = np.stack([np.cross(np.eye(3)[i], u).ravel() for i in range(3)], 1)
            Pab = np.stack([self.field_projection((u[:, a:a + 1] * np.eye(3)[b]).ravel())
                            for a in range(3) for b in range(3)], 1).reshape(-1, 3, 3)
            cache["_rigid"] = (self.field_projection(ones), self.field_projection(rot),
                               self.field_projection(u.ravel()), Pab)
        return cache["_rigid"]


def modal_forces(link: ModalLink, A: np.ndarray, acc: np.ndarray, w_body: np.ndarray,
                 alpha_body: np.ndarray, wrenches: dict[str, tuple[str, np.ndarray, np.ndarray]]
                 ) -> dict[str, np.ndarray]:
    """Modal forces (n_t, K) of one link by origin.

    A (n_t, 3, 3) rotation; acc (n_t, 3) CoM acceleration (global); w_body, alpha_body
    (n_t, 3); wrenches: origin -> (set name, F (n_t, 3), M (n_t, 3) about the CoM, global),
    given as {origin: (set, F, M)}. Gravity is ``trackchain.kinematics.GRAVITY``.
    """
    At = np.swapaxes(A, -1, -2)
    # centrifugal: -w x (w x u) = -(w.u) w + |w|^2 u, from the bilinear pieces Pab and Pu
    P_T, P_R, Pu, Pab = link.rigid_projections()
    out = {}
    b = np.einsum("tji,tj->ti", A, acc)  # A^T R''
    out["inertia"] = -(b @ P_T.T + alpha_body @ P_R.T)
    out["gravity"] = np.einsum("tji,j->ti", A, GRAVITY) @ P_T.T
    out["centrifugal"] = -(np.einsum("ta,kab,tb->tk", w_body, Pab, w_body)
                           - np.sum(w_body**2, -1)[:, None] * Pu[None])
    for origin, (set_name, F, M) in wrenches.items():
        T_F, T_M, c = link.set_projector(set_name)
        Fb = np.einsum("tij,tj->ti", At, F)  # body frame
        Mb = np.einsum("tij,tj->ti", At, M) - np.cross(c, Fb)  # moment about the centroid
        out[origin] = Fb @ T_F.T + Mb @ T_M.T
    return out
