"""Reactions on each link and its Newton-Euler balance, from a saved results file (no Exudyn).

For link k (paper numbers 23-106) the rear joint is k-1 (the link is its body 1) and the front
joint is k (its body 0); the chains' first and last links take the cut joints' spring forces
instead. Everything global unless a name says ``_body``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trackchain.kinematics import rotation_from_ep
from trackchain.postproc.reactions import joint_loads


@dataclass(frozen=True)
class LinkReactions:
    """Joint reactions on the links, (n_t, n_links, 3): force and moment (about the pin) at the
    rear pin and at the front pin; ``links`` (n_links,) paper numbers."""

    links: np.ndarray
    rear_force: np.ndarray
    rear_moment: np.ndarray
    front_force: np.ndarray
    front_moment: np.ndarray


def link_reactions(res: dict) -> LinkReactions:
    """Reactions on every link from ``read_results`` output."""
    bodies = list(res["bodies/number"])
    joints = list(res["joints/number"])
    links = np.asarray(res["contact/link_number"])
    A = rotation_from_ep(res["bodies/euler_parameters"])  # (n_t, nb, 3, 3)
    lam = res["joints/multipliers"]
    row = {b: i for i, b in enumerate(bodies)}
    b0, b1 = res["joints/body0"], res["joints/body1"]
    A0 = A[:, [row[b] for b in b0]]
    A1 = A[:, [row[b] for b in b1]]
    F0, M0 = joint_loads(lam, A0, A1, res["joints/H0"][None], res["joints/H1"][None])
    n_t, n = len(res["time"]), len(links)
    out = {k: np.zeros((n_t, n, 3)) for k in ("rf", "rm", "ff", "fm")}
    n_chain = n // 2
    cut = res["cut/force"]  # (n_t, side, pin end, 3): force on the marker-0 link (the last)
    u_end = _cut_arms(res)
    for li, k in enumerate(links):
        side, pos = divmod(li, n_chain)
        if pos > 0:
            j = joints.index(k - 1)
            out["rf"][:, li], out["rm"][:, li] = -F0[:, j], -M0[:, j]
        else:  # first link: the cut element pulls its rear pin
            f = -cut[:, side]
            out["rf"][:, li] = f.sum(1)
            out["rm"][:, li] = np.cross(np.einsum("tij,ej->tei", A[:, row[k]], u_end), f).sum(1)
        if pos < n_chain - 1:
            j = joints.index(k)
            out["ff"][:, li], out["fm"][:, li] = F0[:, j], M0[:, j]
        else:  # last link: the cut element acts on its front pin
            f = cut[:, side]
            out["ff"][:, li] = f.sum(1)
            out["fm"][:, li] = np.cross(np.einsum("tij,ej->tei", A[:, row[k]], u_end), f).sum(1)
    return LinkReactions(links, out["rf"], out["rm"], out["ff"], out["fm"])


def _cut_arms(res: dict) -> np.ndarray:
    """Offsets (2, 3) of the two cut spring-dampers from the pin centre, body frame."""
    import json

    params = json.loads(res["attrs"]["params_json"])
    s = params["cut_joint"]["pin_end_spacing"]
    return np.array([[0.0, 0.0, -s / 2], [0.0, 0.0, s / 2]])


def newton_euler_residual(res: dict, rx: LinkReactions | None = None
                          ) -> tuple[np.ndarray, np.ndarray]:
    """Residuals of m a = F and I alpha + w x I w = M (body frame) of every link:
    (n_t, n_links, 3) N and N m, with contact loads, gravity and the joint reactions."""
    import json

    rx = rx or link_reactions(res)
    params = json.loads(res["attrs"]["params_json"])
    m = params["link"]["mass"]
    pitch = params["link"]["geometry"]["pitch"]
    com = np.asarray(res["attrs"]["link_center_of_mass_m"])
    inertia = np.asarray(res["attrs"]["link_inertia_kgm2"])
    rows = [list(res["bodies/number"]).index(k) for k in rx.links]
    A = rotation_from_ep(res["bodies/euler_parameters"][:, rows])
    F = res["contact/force_global"].sum(1) + rx.rear_force + rx.front_force
    F[..., 1] -= m * 9.81
    arm_rear = np.einsum("tlij,j->tli", A, np.array([-pitch / 2, 0, 0]) - com)
    arm_front = np.einsum("tlij,j->tli", A, np.array([pitch / 2, 0, 0]) - com)
    M = (res["contact/moment_global"].sum(1) + rx.rear_moment + rx.front_moment
         + np.cross(arm_rear, rx.rear_force) + np.cross(arm_front, rx.front_force))
    a = res["bodies/acceleration"][:, rows]
    w = res["bodies/angular_velocity_body"][:, rows]
    al = res["bodies/angular_acceleration_body"][:, rows]
    r_force = m * a - F
    r_moment = al @ inertia.T + np.cross(w, w @ inertia.T) - np.einsum("tlji,tlj->tli", A, M)
    return r_force, r_moment
