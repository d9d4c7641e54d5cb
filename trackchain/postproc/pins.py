"""What the pin model changes (docs/findings.md "Compliant pins"), from a run record and its
reference link's post-processing: pure numpy, no Exudyn.

The quantities the paper's "mode 1 hardly excited" and the compliant pins are about: mode 1's
share of the link's modal forces and response, the pins' out-of-plane moments, the pins'
and the link's peak forces and stresses, the chassis speed.
"""

from __future__ import annotations

import numpy as np

from trackchain.io.schema import RunRecord
from trackchain.kinematics import rotation_from_ep
from trackchain.topology import CHASSIS, SIDES

MODAL_ORIGINS = ("contact", "joints", "gravity", "inertia", "centrifugal")


def pin_loads_joint_frame(rec: RunRecord) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The link joints' numbers (J,) and their loads on body 0 in joint frame 0 (Z the pin
    axis): force and moment (n, J, 3) N and N m, at every record (both pin models)."""
    top = rec.topology
    numbers = [k for s in SIDES for k in top.link_joints(s)]
    idx = [rec.joint_index(k) for k in numbers]
    j = rec.joints
    rows = [rec.body_row(int(b)) for b in j.body0[idx]]
    A0 = rotation_from_ep(rec.bodies.euler_parameters[:, rows])  # (n, J, 3, 3)
    J0 = A0 @ j.H0[idx][None]
    f = np.einsum("tjik,tji->tjk", J0, j.force[:, idx])
    m = np.einsum("tjik,tji->tjk", J0, j.moment[:, idx])
    return np.array(numbers), f, m


def mode_shares(q: np.ndarray) -> dict:
    """Mode 1's part of modal histories q (n, M): its rms over mode 2's, and over the root
    sum of squares of all M modes' rms."""
    rms = np.sqrt(np.mean(q**2, axis=0))
    return {"over_mode_2": float(rms[0] / max(rms[1], 1e-300)),
            "of_all": float(rms[0] / max(np.sqrt(np.sum(rms**2)), 1e-300))}


def pin_study_values(rec: RunRecord, post, after: float | None = None) -> dict:
    """One run's values (``after`` s on, default from the end of the ramp; a shorter run
    all of it): mode 1's shares
    of the reference link's total modal force and dynamic modal response (``post``, a
    :class:`trackchain.postproc.pipeline.LinkPost`), the link joints' peak out-of-plane
    (tilt) moment and pin force (median and largest over the pins, and at the reference
    link's two pins), the reference link's named-element peaks (dynamic and static, MPa) and
    the chassis speed (mean over the last 0.5 s, m/s)."""
    p = rec.params
    t0 = p.simulation.settle_time + p.drive.ramp_time if after is None else after
    if rec.time[-1] <= t0:  # a run shorter than that (tests): all of it
        t0 = rec.time[0]
    sel = rec.time >= t0
    numbers, f, m = pin_loads_joint_frame(rec)
    tilt = np.hypot(m[sel, :, 0], m[sel, :, 1]).max(0)  # (J,)
    force = np.linalg.norm(f[sel], axis=-1).max(0)
    torsion = np.abs(m[sel, :, 2]).max(0)
    link = post.link
    top = rec.topology
    own = [int(np.flatnonzero(numbers == j)[0]) for j in (top.rear_joint(link),
                                                          top.front_joint(link))
           if j is not None]
    ts = post.time >= t0
    Q = sum(post.modal_forces[g] for g in MODAL_ORIGINS)[ts]
    ch = rec.body_row(CHASSIS)
    last = rec.time >= rec.time[-1] - 0.5
    elements = {}
    for j, name in enumerate(post.picks):
        from trackchain.fe_link.stress import paper_measure

        measure = paper_measure(name)
        dyn = float(measure(post.stress_dynamic[:, j]).max()) / 1e6
        sta = float(measure(post.stress_static[:, j]).max()) / 1e6
        elements[name] = {"dynamic_MPa": dyn, "static_MPa": sta,
                          "ratio": dyn / sta if sta > 0 else float("nan")}
    return {
        "mode1_modal_force": mode_shares(Q),
        "mode1_response": mode_shares(post.P_dynamic[ts]),
        "pin_tilt_moment_Nm": {"median": float(np.median(tilt)), "max": float(tilt.max()),
                               "reference_link_pins": tilt[own].tolist()},
        "pin_torsion_moment_Nm": {"median": float(np.median(torsion)),
                                  "max": float(torsion.max())},
        "pin_force_N": {"median": float(np.median(force)), "max": float(force.max()),
                        "reference_link_pins": force[own].tolist()},
        "reference_link_elements": elements,
        "chassis_speed_mps": float(np.linalg.norm(rec.bodies.velocity[last, ch][:, [0, 2]],
                                                  axis=-1).mean()),
    }
