"""The manoeuvres' own numbers (paper Section 5): the chassis' heading, yaw rate, pitch and
path, and the summary of each case (pure numpy, no Exudyn; from a saved run record).

Angles follow the right-handed global frame (X forward, Y up, Z to the driver's right):
yaw is the rotation about +Y (positive: the nose turns from +X towards -Z, a left turn);
pitch the rotation about the chassis' lateral axis (positive: nose up).
"""

from __future__ import annotations

import numpy as np

from trackchain.io.schema import RunRecord
from trackchain.kinematics import rotation_from_ep
from trackchain.road import bump_profile
from trackchain.topology import CHASSIS, CONTACT_KINDS, WHEEL_KINDS

WHEEL_CONTACTS = ("sprocket", "rollers", "carrier", "idler")


def chassis_motion(rec: RunRecord) -> dict[str, np.ndarray]:
    """The chassis per record (n,): ``x``, ``z`` m (centre of mass, global), ``yaw`` rad
    (unwrapped), ``yaw_rate`` rad/s (about global +Y), ``pitch`` rad, ``vertical_accel`` m/s^2
    (global Y), ``forward_speed`` m/s (along the chassis x axis)."""
    ch = rec.body_row(CHASSIS)
    A = rotation_from_ep(rec.bodies.euler_parameters[:, ch])  # (n, 3, 3)
    ex = A[:, :, 0]
    w_global = np.einsum("nij,nj->ni", A, rec.bodies.angular_velocity_body[:, ch])
    return {
        "x": rec.bodies.position[:, ch, 0],
        "z": rec.bodies.position[:, ch, 2],
        "yaw": np.unwrap(np.arctan2(-ex[:, 2], ex[:, 0])),
        "yaw_rate": w_global[:, 1],
        "pitch": np.arctan2(ex[:, 1], np.hypot(ex[:, 0], ex[:, 2])),
        "vertical_accel": rec.bodies.acceleration[:, ch, 1],
        "forward_speed": np.sum(rec.bodies.velocity[:, ch] * ex, -1),
    }


def kinematic_yaw_rate(rec: RunRecord) -> float:
    """Skid steer without slip: (w_R - w_L) r / B, rad/s (r the sprocket's pitch radius, B the
    gauge); positive (a left turn) with the right sprocket faster."""
    p = rec.params
    w = p.sprocket_speeds()
    r = p.sprocket.pitch_radius(p.link.geometry.pitch)
    return (w["right"] - w["left"]) * r / p.track.gauge


def contact_onsets(rec: RunRecord, link: int, gap: float = 0.05) -> dict[str, list[float]]:
    """The records (s) at which each wheel kind starts touching ``link``: the first record of
    each contact episode, episodes separated by at least ``gap`` s without contact."""
    lk = rec.link_index(link)
    t = rec.time
    out = {}
    for kind in WHEEL_CONTACTS:
        on = t[rec.contact.force_peak[:, CONTACT_KINDS.index(kind), lk] > 0]
        starts = on[np.concatenate([[True], np.diff(on) > gap])] if len(on) else on
        out[kind] = [float(x) for x in starts]
    return out


def nearest_wheel_kind(rec: RunRecord, link_rows: np.ndarray, records: np.ndarray
                       ) -> list[str]:
    """The kind of the wheel of its own side nearest (side view, X-Y) to link ``link_rows``
    (indices into the link arrays) at record ``records`` (same length)."""
    top = rec.topology
    links = np.asarray(top.link_bodies)[link_rows]
    out = []
    for b, n in zip(links.tolist(), np.asarray(records).tolist()):
        wheels = top.side_wheels(top.side_of_link(b))
        R = rec.bodies.position[n, [rec.body_row(w) for w in wheels], :2]
        d = np.linalg.norm(R - rec.bodies.position[n, rec.body_row(b), :2], axis=-1)
        out.append(top.wheel_kind(wheels[int(np.argmin(d))]))
    return out


def side_stop_activity(rec: RunRecord) -> dict:
    """Where and how hard the side stops acted: the largest side-stop force (N), the links
    that felt one, and the records x links with a side-stop force by nearest wheel kind."""
    k = CONTACT_KINDS.index("side_stop")
    peak = rec.contact.force_peak[:, k]  # (n, L)
    n, li = np.nonzero(peak > 0)
    kinds = nearest_wheel_kind(rec, li, n) if len(n) else []
    return {"max_force_N": float(peak.max(initial=0.0)),
            "links_touched": int(len(np.unique(li))),
            "by_wheel_kind": {w: kinds.count(w) for w in WHEEL_KINDS},
            "first_time_s": float(rec.time[n.min()]) if len(n) else None}


def _bump_times(rec: RunRecord, x0: float, x1: float) -> dict[str, float | None]:
    """First times (s) the right side's idler, front and rear lower rollers and sprocket reach
    the bump's start x0 and leave its end x1 (centre X, global)."""
    w = rec.topology.wheels("right")
    out = {}
    for name, b in (("idler", w["idler"][0]), ("front_roller", w["rollers"][-1]),
                    ("rear_roller", w["rollers"][0]), ("sprocket", w["sprocket"][0])):
        x = rec.bodies.position[:, rec.body_row(b), 0]
        for edge, xe in (("reaches", x0), ("leaves", x1)):
            hit = np.flatnonzero(x >= xe)
            out[f"{name}_{edge}_s"] = float(rec.time[hit[0]]) if len(hit) else None
    return out


def bump_summary(rec: RunRecord) -> dict:
    """Chassis pitch and vertical acceleration as the wheels cross the bump, and the ground
    force on the links crossing it against the flat-road peak before it."""
    p = rec.params
    b = p.case.bump
    idler = rec.topology.wheels("right")["idler"][0]
    x0 = float(rec.bodies.position[0, rec.body_row(idler), 0]) + b.start
    x1 = x0 + b.length
    m = chassis_motion(rec)
    times = _bump_times(rec, x0, x1)
    t = rec.time
    k = CONTACT_KINDS.index("ground")
    peak = rec.contact.force_peak[:, k]  # (n, L)
    xl = rec.bodies.position[:, [rec.body_row(link) for link in rec.topology.link_bodies], 0]
    over = (xl > x0 - p.link.geometry.pitch) & (xl < x1 + p.link.geometry.pitch)
    h_under = bump_profile(xl, b.height, b.length, x0)[0]
    t_in = times["idler_reaches_s"]
    flat = (t > p.simulation.settle_time + p.drive.ramp_time) & (
        t < (t_in if t_in is not None else np.inf) - 0.1)
    iu, idn = int(np.argmax(m["pitch"])), int(np.argmin(m["pitch"]))
    return {
        "bump_start_x_m": x0, "bump_end_x_m": x1, **times,
        "pitch_max_deg": float(np.degrees(m["pitch"][iu])), "pitch_max_time_s": float(t[iu]),
        "pitch_min_deg": float(np.degrees(m["pitch"][idn])), "pitch_min_time_s": float(t[idn]),
        "vertical_accel_peak_mps2": float(np.abs(m["vertical_accel"]).max(initial=0.0)),
        "ground_peak_on_bump_N": float(np.where(over, peak, 0.0).max(initial=0.0)),
        "ground_peak_flat_N": float(peak[flat].max(initial=0.0)),
        "largest_height_under_a_link_m": float(h_under.max(initial=0.0)),
    }


def turning_summary(rec: RunRecord, window: float = 1.0) -> dict:
    """Yaw rate over the last ``window`` s against the kinematic skid-steer value, the path,
    and the side stops' activity."""
    m = chassis_motion(rec)
    t = rec.time
    late = t >= t[-1] - window
    yaw_rate = float(m["yaw_rate"][late].mean())
    kin = kinematic_yaw_rate(rec)
    speed = float(m["forward_speed"][late].mean())
    return {
        "yaw_rate_mean_last_s_radps": yaw_rate, "window_s": window,
        "kinematic_yaw_rate_radps": kin, "yaw_rate_ratio": yaw_rate / kin if kin else None,
        "forward_speed_mean_last_s_mps": speed,
        "turn_radius_m": speed / yaw_rate if yaw_rate else None,
        "final_heading_deg": float(np.degrees(m["yaw"][-1])),
        "final_lateral_z_m": float(m["z"][-1] - m["z"][0]),
        "side_stops": side_stop_activity(rec),
    }


def case_summary(rec: RunRecord) -> dict:
    """The case's numbers for summary.json: its name, when the reference link starts touching
    each wheel kind, the side stops, and per case the turning or bump numbers."""
    if not len(rec.time):
        return {"name": rec.params.case.name}
    out = {"name": rec.params.case.name, "sprocket_speeds_radps": rec.params.sprocket_speeds(),
           "reference_link_contact_onsets_s": contact_onsets(
               rec, rec.params.track.reference_link)}
    if out["name"] == "turning":
        out["turning"] = turning_summary(rec)
    else:
        out["side_stops"] = side_stop_activity(rec)
    if out["name"] == "bump":
        out["bump"] = bump_summary(rec)
    return out
