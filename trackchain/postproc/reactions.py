"""Joint reactions from the Lagrange multipliers (Eq. 42-54), free of Exudyn.

Exudyn's revolute joint (``ObjectJointRevoluteZ``) has five multipliers per joint: three for
the position constraint and two for the orientation constraints z0 . x1 = 0 and
z0 . y1 = 0 (z0 the pin axis of the joint frame on body 0, x1, y1 the other two axes of the
joint frame on body 1; the paper's Eq. 37 names the bodies the other way round). Checked against
Exudyn's own C_q^T lambda to 1e-11 (tests/postproc/test_reactions.py), the convention is:

- the generalized constraint force on a body is Q_c = -C_q^T lambda (docs/model.md section 9);
- the position multipliers are the force on body 0, global: F_0 = lambda[0:3], F_1 = -F_0;
- the orientation multipliers give the moment on body 0 (global, about the joint point)
  M_0 = lambda[3] x1 x z0 + lambda[4] y1 x z0, M_1 = -M_0.

Arrays: time first; joints in the order of ``joints/number``.
"""

from __future__ import annotations

import numpy as np

from trackchain.kinematics import G_bar, rotation_from_ep, skew


def joint_loads(lam: np.ndarray, A0: np.ndarray, A1: np.ndarray, H0: np.ndarray,
                H1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Force and moment on body 0 of each joint (global), N and N m.

    lam (..., 5) multipliers; A0, A1 (..., 3, 3) body rotations; H0, H1 (..., 3, 3) joint
    frame axes in the body frames. The moment is about the joint point.
    """
    z0 = np.einsum("...ij,...j->...i", A0, H0[..., :, 2])
    x1 = np.einsum("...ij,...j->...i", A1, H1[..., :, 0])
    y1 = np.einsum("...ij,...j->...i", A1, H1[..., :, 1])
    M0 = lam[..., 3:4] * np.cross(x1, z0) + lam[..., 4:5] * np.cross(y1, z0)
    return lam[..., :3].copy(), M0


def generalized_constraint_forces(F: np.ndarray, M: np.ndarray, ep: np.ndarray,
                                  u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(Q_c)_R (..., 3) and (Q_c)_theta (..., 4) of a force F and moment M (global) acting at
    the body point u (body frame, from the CoM) of a body with Euler parameters ep (Eq. 49)."""
    A = rotation_from_ep(ep)
    At = np.swapaxes(A, -1, -2)
    inner = np.einsum("...ij,...j->...i", skew(u) @ At, F) + np.einsum("...ij,...j->...i", At, M)
    Q_theta = np.einsum("...ji,...j->...i", G_bar(ep), inner)  # Eq. 49b: G-bar^T (...)
    return F.copy(), Q_theta


def reaction_from_generalized(Q_R: np.ndarray, Q_theta: np.ndarray, ep: np.ndarray,
                              u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Actual reaction force F_c = (Q_c)_R (Eq. 49a/50) and moment
    M_c = A (B_G (Q_c)_theta - u~ A^T (Q_c)_R) with B_G = G-bar / 4 (Eq. 54), global."""
    A = rotation_from_ep(ep)
    At = np.swapaxes(A, -1, -2)
    BG = G_bar(ep) / 4.0
    body = np.einsum("...ij,...j->...i", BG, Q_theta) - np.einsum(
        "...ij,...j->...i", skew(u) @ At, Q_R)
    return Q_R.copy(), np.einsum("...ij,...j->...i", A, body)


def revolute_jacobian(ep_i: np.ndarray, ep_j: np.ndarray, u_i: np.ndarray, u_j: np.ndarray,
                      v_j: np.ndarray, v1_i: np.ndarray, v2_i: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Rigid revolute-joint Jacobian (Eq. 42, docs/model.md section 8): C_q^i, C_q^j (5, 7) for
    C = [r_P^i - r_P^j; v1^i . v^j; v2^i . v^j], coordinates [R, theta] of each body.

    u_i, u_j: joint point in each body frame; v_j: pin axis on body j; v1_i, v2_i: two axes
    on body i normal to it (all body-frame vectors). Exudyn's RevoluteZ is this constraint
    with i = its body 1 and j = its body 0, so its multipliers are lambda of Eq. 37 as they
    are; Q_c = -C_q^T lambda.
    """
    Ai, Aj = rotation_from_ep(ep_i), rotation_from_ep(ep_j)
    Gi, Gj = G_bar(ep_i), G_bar(ep_j)
    vj = Aj @ v_j
    v1, v2 = Ai @ v1_i, Ai @ v2_i
    Ci = np.zeros((5, 7))
    Cj = np.zeros((5, 7))
    Ci[:3, :3] = np.eye(3)
    Ci[:3, 3:] = -Ai @ skew(u_i) @ Gi
    Ci[3, 3:] = -vj @ Ai @ skew(v1_i) @ Gi
    Ci[4, 3:] = -vj @ Ai @ skew(v2_i) @ Gi
    Cj[:3, :3] = -np.eye(3)
    Cj[:3, 3:] = Aj @ skew(u_j) @ Gj
    Cj[3, 3:] = -v1 @ Aj @ skew(v_j) @ Gj
    Cj[4, 3:] = -v2 @ Aj @ skew(v_j) @ Gj
    return Ci, Cj
