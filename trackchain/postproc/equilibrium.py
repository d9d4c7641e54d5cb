"""Reactions on each link and its Newton-Euler balance, from a saved results file (no Exudyn).

For link k the rear joint is k-1 (the link is its body 1) and the front
joint is k (its body 0); with revolute pins each chain's first and last links take the cut
joints' spring forces instead, with bushing pins the cut is joint ``last`` like the others.
The joints' loads are read from ``joints/force`` and ``joints/moment`` (the multipliers'
reactions of the revolute joints, the bushings' law). Everything global unless a name says
``_body``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trackchain.io.schema import RunRecord
from trackchain.kinematics import G, rotation_from_ep
from trackchain.topology import SIDES


@dataclass(frozen=True)
class LinkReactions:
    """Joint reactions on the links, (n_t, n_links, 3): force and moment (about the pin) at the
    rear pin and at the front pin; ``links`` (n_links,) paper numbers."""

    links: np.ndarray
    rear_force: np.ndarray
    rear_moment: np.ndarray
    front_force: np.ndarray
    front_moment: np.ndarray


def link_reactions(rec: RunRecord) -> LinkReactions:
    """Reactions on every link of a run record (the whole vehicle's records, or the
    every-step records of some links, which hold the joints at their pins)."""
    top = rec.topology
    links = np.asarray(rec.contact.link_number)
    A = rotation_from_ep(rec.bodies.euler_parameters)  # (n_t, nb, 3, 3)
    F0, M0 = rec.joints.force, rec.joints.moment  # on each joint's body 0, global
    n_t, n = len(rec.time), len(links)
    out = {k: np.zeros((n_t, n, 3)) for k in ("rf", "rm", "ff", "fm")}
    cut = rec.cut.force  # (n_t, side, pin end, 3): force on the marker-0 link (the last)
    s = rec.params.cut_joint.pin_end_spacing
    u_end = np.array([[0.0, 0.0, -s / 2], [0.0, 0.0, s / 2]])  # cut elements from the pin
    for li, k in enumerate(int(k) for k in links):
        side_i = SIDES.index(top.side_of_link(k))
        row = rec.body_row(k)
        rear, front = top.rear_joint(k), top.front_joint(k)
        if rear is not None:  # the link is the joint's body 1
            ji = rec.joint_index(rear)
            out["rf"][:, li], out["rm"][:, li] = -F0[:, ji], -M0[:, ji]
        else:  # first link: the cut element pulls its rear pin
            f = -cut[:, side_i]
            out["rf"][:, li] = f.sum(1)
            out["rm"][:, li] = np.cross(np.einsum("tij,ej->tei", A[:, row], u_end), f).sum(1)
        if front is not None:
            ji = rec.joint_index(front)
            out["ff"][:, li], out["fm"][:, li] = F0[:, ji], M0[:, ji]
        else:  # last link: the cut element acts on its front pin
            f = cut[:, side_i]
            out["ff"][:, li] = f.sum(1)
            out["fm"][:, li] = np.cross(np.einsum("tij,ej->tei", A[:, row], u_end), f).sum(1)
    return LinkReactions(links, out["rf"], out["rm"], out["ff"], out["fm"])


def newton_euler_residual(rec: RunRecord, rx: LinkReactions | None = None
                          ) -> tuple[np.ndarray, np.ndarray]:
    """Residuals of m a = F and I alpha + w x I w = M (body frame) of every link:
    (n_t, n_links, 3) N and N m, with contact loads, gravity and the joint reactions."""
    rx = rx or link_reactions(rec)
    m = rec.info.link_mass_kg
    pitch = rec.params.link.geometry.pitch
    com = np.asarray(rec.info.link_center_of_mass_m)
    inertia = np.asarray(rec.info.link_inertia_kgm2)
    rows = [rec.body_row(k) for k in rx.links]
    A = rotation_from_ep(rec.bodies.euler_parameters[:, rows])
    F = rec.contact.force_global.sum(1) + rx.rear_force + rx.front_force
    F[..., 1] -= m * G
    arm_rear = np.einsum("tlij,j->tli", A, np.array([-pitch / 2, 0, 0]) - com)
    arm_front = np.einsum("tlij,j->tli", A, np.array([pitch / 2, 0, 0]) - com)
    M = (rec.contact.moment_global.sum(1) + rx.rear_moment + rx.front_moment
         + np.cross(arm_rear, rx.rear_force) + np.cross(arm_front, rx.front_force))
    a = rec.bodies.acceleration[:, rows]
    w = rec.bodies.angular_velocity_body[:, rows]
    al = rec.bodies.angular_acceleration_body[:, rows]
    r_force = m * a - F
    r_moment = al @ inertia.T + np.cross(w, w @ inertia.T) - np.einsum("tlji,tlj->tli", A, M)
    return r_force, r_moment
