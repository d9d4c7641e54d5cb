"""The recorder of a run: the state and loads of every record, named as the run record's
datasets (:class:`trackchain.io.schema.RunRecord`), read from the Exudyn system."""

from __future__ import annotations

import math

import numpy as np

from trackchain.io.schema import RunInfo, RunRecord, build, datasets
from trackchain.kinematics import G_bar, rotation_from_ep
from trackchain.model.contact import ContactForces
from trackchain.model.coupling import Runner
from trackchain.topology import CONTACT_KINDS, SIDES


class Recorder:
    """Collects records (one per output step) of a :class:`Runner`'s system."""

    def __init__(self, runner: Runner) -> None:
        self.r = runner
        top = runner.topology
        self.joint_ids = top.joints
        self.joint_objs = [runner.veh.joint_object(j) for j in self.joint_ids]
        self.joint_data = self._joint_data()
        self.t: list[float] = []
        self.rows: list[dict[str, np.ndarray]] = []

    def _joint_data(self) -> dict[str, np.ndarray]:
        """Static description of every revolute joint (order ``topology.joints``): paper
        numbers of its bodies 0 and 1, marker positions u0, u1 (m, body frames, from the CoM)
        and joint frame rotations H0, H1 (body -> joint frame axes, as columns)."""
        mbs = self.r.mbs
        body_of = {int(v): k for k, v in self.r.veh.bodies.items()}
        out = {k: [] for k in ("body0", "body1", "u0", "u1", "H0", "H1")}
        for o in self.joint_objs:
            ob = mbs.GetObject(o)
            for k, (mk, rot) in enumerate(zip(ob["markerNumbers"],
                                              (ob["rotationMarker0"], ob["rotationMarker1"]))):
                m = mbs.GetMarker(mk)
                out[f"body{k}"].append(body_of[int(m["bodyNumber"])])
                out[f"u{k}"].append(np.asarray(m["localPosition"], float))
                out[f"H{k}"].append(np.asarray(m["localHT"])[:3, :3] @ np.asarray(rot))
        return {k: np.array(v) for k, v in out.items()}

    def record(self, t: float, cf: ContactForces, peak: np.ndarray) -> None:
        """Record the current state, labelled ``t`` (the time of that state, s), with the
        contact forces ``cf`` that acted over the step ending at it and the interval's
        peaks ``peak`` (kinds, links) N."""
        import exudyn as exu

        r = self.r
        mbs, sd = r.mbs, r.mbs.systemData
        R, ep, v, ept = r.states()
        qtt = sd.GetODE2Coordinates_tt(exu.ConfigurationType.Current)[r.coord]
        epn = ep / np.linalg.norm(ep, axis=1)[:, None]
        Gb = G_bar(epn)
        A = rotation_from_ep(ep)  # normalises
        lam = sd.GetAECoordinates(exu.ConfigurationType.Current)
        out = exu.OutputVariableType
        angle = []
        for side in SIDES:
            rot = mbs.GetNodeOutput(r.veh.nodes[r.topology.sprocket(side)], out.RotationMatrix)
            angle.append(math.atan2(rot[3], rot[0]))
        self.t.append(t)
        self.rows.append({
            "bodies/position": R, "bodies/euler_parameters": ep.copy(), "bodies/velocity": v,
            "bodies/acceleration": qtt[:, :3],
            "bodies/angular_velocity_body": np.einsum("nij,nj->ni", Gb, ept),
            "bodies/angular_acceleration_body": np.einsum("nij,nj->ni", Gb, qtt[:, 3:]),
            "joints/multipliers": np.array([lam[sd.GetObjectLTGAE(o)] for o in self.joint_objs]),
            "joints/force_local": np.array([mbs.GetObjectOutput(o, out.ForceLocal)
                                            for o in self.joint_objs]),
            "joints/torque_local": np.array([mbs.GetObjectOutput(o, out.TorqueLocal)
                                             for o in self.joint_objs]),
            "cut/force": np.array([[mbs.GetObjectOutput(o, out.Force)
                                    for o in r.veh.cut_joints[s]] for s in SIDES]),
            "contact/force_global": cf.per_kind,
            "contact/force_link": np.einsum("lji,klj->kli", A[r.rows_links], cf.per_kind),
            "contact/moment_global": cf.moments,
            "contact/point_global": cf.points,
            "contact/force_peak": peak.copy(),
            "sprocket/angle": np.array(angle),
        })

    def to_record(self, info: RunInfo) -> RunRecord:
        """The records so far as a :class:`RunRecord` (without records: arrays of length 0)."""
        top = self.r.topology
        sizes = {"B": len(top.moving_bodies), "J": len(self.joint_ids),
                 "K": len(CONTACT_KINDS), "L": len(top.link_bodies)}
        static = {"bodies/number": np.array(top.moving_bodies),
                  "joints/number": np.array(self.joint_ids),
                  **{f"joints/{k}": v for k, v in self.joint_data.items()},
                  "contact/kinds": np.array(CONTACT_KINDS),
                  "contact/link_number": np.array(top.link_bodies)}
        arrays = {"time": np.array(self.t, float)}
        for name, spec in datasets(RunRecord):
            if name in static:
                arrays[name] = static[name]
            elif name != "time":
                arrays[name] = np.stack([row[name] for row in self.rows]) if self.rows else (
                    np.zeros([0] + [sizes.get(d, d) for d in spec.shape[1:]]))
        return build(RunRecord, arrays, info)
