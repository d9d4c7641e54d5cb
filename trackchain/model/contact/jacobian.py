"""The contact forces' derivatives with respect to each link's own state, and the linearised
contact of the implicit coupling (``simulation.contact_coupling = "implicit"``), in numpy
(the reference; :mod:`trackchain.model.contact.linear_kernel` compiles the per-step arithmetic).

The lagged coupling holds the contact forces of the predicted end-of-step state over the
step. The implicit coupling adds their first-order change with the link's end-of-step state,

    f(q, q_t) = f(q*, q_t*) - K (q - q*) - D (q_t - q_t*)

with the link's stiffness K = -df/dq and damping D = -df/dq_t (q = position and Euler
parameters, 7 per link) as the constant matrices of an Exudyn ``ObjectGenericODE2`` on each
link's node, reset every step: Exudyn's Newton iteration then carries the contact stiffness in
its residual and Jacobian, as for any spring, and the step is no longer bounded by the
stability of a lagged stiff force. (Measured: as accurate at twice the step, not faster; see
docs/model.md section 6.)
The wheels' side stays lagged (they ride with the chassis, whose contact frequencies are
low): the reactions to the links' correction, with its moment about each wheel's centre, act
on the wheels over the next step (:func:`wheel_reactions`), so that momentum is conserved.

Derivatives come from forward differences of the contact evaluation (compiled: 0.25 ms for
all 12) with every link perturbed at once in each of 12 directions: a link's contact forces
depend on its own state and the wheels', never on another link's
(tests/model/contact/test_jacobian.py checks the blocks against single links' differences).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from trackchain.kinematics import G_global
from trackchain.model.contact.states import BodyStates, ContactForces

# forward-difference steps: position m, rotation rad, velocity m/s, angular velocity rad/s
# (contact laws change over 1e-4 m penetrations and 1e-2 m/s friction regularisation speeds)
EPS = (1e-8, 1e-7, 1e-6, 1e-5)


def small_rotation(axis: int, angle: float) -> np.ndarray:
    """The rotation matrix (3, 3) of ``angle`` rad about global axis ``axis`` (0, 1, 2)."""
    c, s = np.cos(angle), np.sin(angle)
    i, j = (axis + 1) % 3, (axis + 2) % 3
    rot = np.eye(3)
    rot[i, i], rot[i, j], rot[j, i], rot[j, j] = c, -s, s, c
    return rot


def perturbed(links: BodyStates, direction: int, eps: float) -> BodyStates:
    """Every link's state moved by ``eps`` in ``direction`` (0-11): position x, y, z (m),
    rotation about global x, y, z (rad, A -> Rot A), velocity, angular velocity."""
    kind, axis = divmod(direction, 3)
    R, A, v, w = links.R, links.A, links.v, links.w
    if kind == 0:
        R = R.copy()
        R[:, axis] += eps
    elif kind == 1:
        A = np.einsum("ij,njk->nik", small_rotation(axis, eps), A)
    elif kind == 2:
        v = v.copy()
        v[:, axis] += eps
    else:
        w = w.copy()
        w[:, axis] += eps
    return BodyStates(R, A, v, w)


@dataclass(frozen=True)
class LinkJacobians:
    """Derivatives of each link's contact forces with respect to its own state.

    ``per_kind`` (kinds, n, 6, 12): rows [force (3) N, moment about the link's centre of mass
    (3) N m] of each contact kind, columns [position (3) m, rotation (3) rad about global axes,
    velocity (3) m/s, angular velocity (3) rad/s], global components. ``total`` (n, 6, 12) is
    their sum over the kinds."""

    per_kind: np.ndarray

    @property
    def total(self) -> np.ndarray:
        return self.per_kind.sum(0)


def link_jacobians(evaluate: Callable[[BodyStates], ContactForces], links: BodyStates,
                   base: ContactForces, eps: tuple[float, float, float, float] = EPS
                   ) -> LinkJacobians:
    """Forward differences of ``evaluate`` (link states -> ContactForces, the wheels held)
    about ``links`` whose forces are ``base``: 12 evaluations, every link perturbed at once
    (the reference; :meth:`ContactModel.jacobians` compiles it for the numba backend)."""
    nk, n = base.per_kind.shape[:2]
    J = np.empty((nk, n, 6, 12))
    for d in range(12):
        e = eps[d // 3]
        cf = evaluate(perturbed(links, d, e))
        J[:, :, :3, d] = (cf.per_kind - base.per_kind) / e
        J[:, :, 3:, d] = (cf.moments - base.moments) / e
    return LinkJacobians(J)


def generalized_blocks(J: np.ndarray, ep: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each link's contact stiffness and damping (n, 7, 7) in its Exudyn coordinates
    (position, Euler parameters), K = -dQ/dq, D = -dQ/dq_t, from ``J`` (n, 6, 12) and the
    Euler parameters (n, 4) of the linearisation point. Q = [f, G^T tau] (the generalized
    force of a global force and torque), delta rotation = G delta theta, delta omega =
    G delta theta_t; the terms of G's own change (tau dG^T/dtheta, omega's dG/dtheta theta_t)
    are left out: they are of the order of the torque, not of the contact stiffness."""
    G = G_global(ep)
    Gt = np.swapaxes(G, 1, 2)

    def block(Jc: np.ndarray) -> np.ndarray:  # -T Jc S, T = diag(I, G^T), S = diag(I, G)
        out = np.empty((len(Jc), 7, 7))
        out[:, :3, :3] = Jc[:, :3, :3]
        out[:, :3, 3:] = Jc[:, :3, 3:] @ G
        out[:, 3:, :3] = Gt @ Jc[:, 3:, :3]
        out[:, 3:, 3:] = Gt @ Jc[:, 3:, 3:] @ G
        return -out

    return block(J[:, :, :6]), block(J[:, :, 6:])


def state_change(G: np.ndarray, dq: np.ndarray, dq_t: np.ndarray) -> np.ndarray:
    """The change (n, 12) of [position, rotation, velocity, angular velocity] for coordinate
    changes dq, dq_t (n, 7) from the linearisation point, with its G (n, 3, 4), to first order
    (the same map as :func:`generalized_blocks`)."""
    return np.concatenate([dq[:, :3], (G @ dq[:, 3:, None])[..., 0], dq_t[:, :3],
                           (G @ dq_t[:, 3:, None])[..., 0]], axis=1)


def corrected_forces(base: ContactForces, jac: LinkJacobians, change: np.ndarray
                     ) -> ContactForces:
    """The linearised contact forces acting at the step's end: ``base`` (the forces at the
    linearisation point) plus ``jac`` times the links' state ``change`` (n, 12) from it; the
    wheels' forces are the base's (their side is lagged)."""
    d = (jac.per_kind @ change[:, :, None])[..., 0]
    per_kind = base.per_kind + d[:, :, :3]
    moments = base.moments + d[:, :, 3:]
    return ContactForces(per_kind, moments, per_kind.sum(0), moments.sum(0), base.wheel_force,
                         base.wheel_torque, base.link_R, base.ground_points,
                         base.rail_contacts)


def wheel_of_contact(cf: ContactForces, wheels_R: np.ndarray, wheel_kind: np.ndarray,
                     n: int) -> np.ndarray:
    """The wheel (index into the 2 ns wheels, right side then left) each link's contact of
    each kind acts with, (kinds, 2n) int, -1 where there is none (no force, or the ground):
    the wheel of that kind on the link's side nearest to the force's point of application
    (any wheel for the side stops, whose flanges every wheel has). ``wheel_kind`` (ns,) the
    CONTACT_KINDS index of each side's wheels, ``n`` links a side."""
    from trackchain.model.contact.states import application_points
    from trackchain.topology import CONTACT_KINDS

    nk, nl = cf.per_kind.shape[:2]
    ns = len(wheel_kind)
    P = application_points(cf.per_kind, cf.moments, cf.link_R).reshape(nk, 2, n, 1, 3)
    dist = np.linalg.norm(P - wheels_R.reshape(1, 2, 1, ns, 3), axis=-1)  # (nk, 2, n, ns)
    ss = CONTACT_KINDS.index("side_stop")
    allowed = (wheel_kind[None, :] == np.arange(nk)[:, None]) | (np.arange(nk) == ss)[:, None]
    dist = np.where(allowed[:, None, None, :], dist, np.inf)
    best = np.argmin(dist, axis=-1) + ns * np.arange(2)[None, :, None]  # (nk, 2, n)
    best = best.reshape(nk, nl)
    acting = np.any(cf.per_kind != 0, axis=-1) & allowed.any(1)[:, None]
    acting[CONTACT_KINDS.index("ground")] = False
    return np.where(acting, best, -1)


def wheel_reactions(base: ContactForces, corrected: ContactForces, wheel_of: np.ndarray,
                    dR: np.ndarray, wheels_R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The change (2 ns, 3) of the wheels' reaction force (N) and moment about their centres
    (N m) that goes with the links' change from ``base`` to ``corrected`` (the links moved by
    ``dR`` (2n, 3) m): minus the sum, over the links acting with each wheel (``wheel_of``),
    of the force change and of the change of its moment about the wheel's centre,
    (R_i - R_w) x df + dm + dR_i x f."""
    df = corrected.per_kind - base.per_kind
    dm = corrected.moments - base.moments
    k, i = np.nonzero(wheel_of >= 0)
    w = wheel_of[k, i]
    arm = base.link_R[i] - wheels_R[w]
    f_w = np.zeros_like(wheels_R)
    m_w = np.zeros_like(wheels_R)
    np.add.at(f_w, w, -df[k, i])
    np.add.at(m_w, w, -(np.cross(arm, df[k, i]) + dm[k, i]
                        + np.cross(dR[i], base.per_kind[k, i])))
    return f_w, m_w


@dataclass(frozen=True)
class Linearisation:
    """One step's linearised contact of the links: the forces ``base`` at the linearisation
    point (q_lin, qt_lin) (n, 7), their Jacobians ``jac``, G (n, 3, 4) there, and the wheel
    each link's contact of each kind acts with (``wheel_of``, (kinds, n)) at the wheels'
    centres ``wheels_R`` (2 ns, 3)."""

    base: ContactForces
    jac: LinkJacobians
    G: np.ndarray
    q_lin: np.ndarray
    qt_lin: np.ndarray
    wheel_of: np.ndarray
    wheels_R: np.ndarray


def linearise(base: ContactForces, jac: LinkJacobians, q_lin: np.ndarray,
              qt_lin: np.ndarray, q_ref: np.ndarray, wheels_R: np.ndarray,
              wheel_kind: np.ndarray, n: int, compiled: bool = True
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, Linearisation]:
    """K, D (n, 7, 7), the force vector K (q_lin - q_ref) + D qt_lin (n, 7) of each link's
    ObjectGenericODE2 and the step's :class:`Linearisation`; ``compiled``: the numba
    arithmetic of :mod:`trackchain.model.contact.linear_kernel` (equal to round-off)."""
    if compiled:
        from trackchain.model.contact import linear_kernel as lk
        from trackchain.topology import CONTACT_KINDS

        nl = len(q_lin)
        K, D, force, G = (np.empty((nl, 7, 7)), np.empty((nl, 7, 7)), np.empty((nl, 7)),
                          np.empty((nl, 3, 4)))
        lk.linearise(np.ascontiguousarray(jac.total), np.ascontiguousarray(q_lin),
                     np.ascontiguousarray(q_ref), np.ascontiguousarray(qt_lin), K, D, force, G)
        wheel_of = np.empty(base.per_kind.shape[:2], np.int64)
        lk.wheel_of_contact(base.per_kind, base.moments, np.ascontiguousarray(base.link_R),
                            np.ascontiguousarray(wheels_R), wheel_kind.astype(np.int64), n,
                            CONTACT_KINDS.index("ground"), CONTACT_KINDS.index("side_stop"),
                            wheel_of)
    else:
        K, D = generalized_blocks(jac.total, q_lin[:, 3:])
        force = (K @ (q_lin - q_ref)[:, :, None] + D @ qt_lin[:, :, None])[..., 0]
        G = G_global(q_lin[:, 3:])
        wheel_of = wheel_of_contact(base, wheels_R, wheel_kind, n)
    return K, D, force, Linearisation(base, jac, G, q_lin, qt_lin, wheel_of, wheels_R)


def settle(lin: Linearisation, q: np.ndarray, qt: np.ndarray, compiled: bool = True
           ) -> tuple[ContactForces, np.ndarray, np.ndarray]:
    """The links' linearised contact forces at the links' coordinates q, qt (n, 7) (the
    step's end) and the wheels' reaction changes (2 ns, 3) force N and moment N m that go
    with them (:func:`corrected_forces`, :func:`wheel_reactions`); the returned forces'
    wheel entries are the base's."""
    dq, dqt = q - lin.q_lin, qt - lin.qt_lin
    b = lin.base
    if compiled:
        from trackchain.model.contact import linear_kernel as lk

        per_kind, moments = np.empty_like(b.per_kind), np.empty_like(b.moments)
        f_w, m_w = np.empty_like(lin.wheels_R), np.empty_like(lin.wheels_R)
        lk.settle(b.per_kind, b.moments, np.ascontiguousarray(b.link_R), lin.jac.per_kind,
                  lin.G, np.ascontiguousarray(dq), np.ascontiguousarray(dqt), lin.wheel_of,
                  np.ascontiguousarray(lin.wheels_R), per_kind, moments, f_w, m_w)
        links = ContactForces(per_kind, moments, per_kind.sum(0), moments.sum(0),
                              b.wheel_force, b.wheel_torque, b.link_R, b.ground_points,
                              b.rail_contacts)
        return links, f_w, m_w
    links = corrected_forces(b, lin.jac, state_change(lin.G, dq, dqt))
    f_w, m_w = wheel_reactions(b, links, lin.wheel_of, dq[:, :3], lin.wheels_R)
    return links, f_w, m_w
