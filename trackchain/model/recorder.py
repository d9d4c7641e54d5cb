"""The recorder of a run: the state and loads of every record, named as the run record's
datasets (:class:`trackchain.io.schema.RunRecord`), read from the Exudyn system.

A recorder holds the whole vehicle (the output-step records) or a subset of links (the
every-step records of the links the post-processor analyses): then its bodies are those
links and their chain neighbours, its joints the joints at their pins, so that their joint
reactions and Newton-Euler balance can be computed from it alone.
"""

from __future__ import annotations

import math

import numpy as np

from trackchain.io.schema import RunInfo, RunRecord, build, datasets
from trackchain.kinematics import G_bar, rotation_from_ep
from trackchain.model.contact import ContactForces
from trackchain.model.coupling import Runner
from trackchain.topology import CONTACT_KINDS, SIDES


class Recorder:
    """Collects records of a :class:`Runner`'s system: every body, joint and link, or with
    ``links`` (paper numbers) those links, their chain neighbours and their pins' joints."""

    def __init__(self, runner: Runner, links: list[int] | None = None) -> None:
        self.r = runner
        top = runner.topology
        if links is None:
            self.links, self.bodies, self.joint_ids = (top.link_bodies, top.moving_bodies,
                                                       top.joints)
        else:
            self.links = sorted(links)
            self.bodies = top.chain_neighbours(self.links)
            self.joint_ids = [j for j in top.joints if j in top.link_bodies and (
                j in self.links or j + 1 in self.links)]
        row = {b: i for i, b in enumerate(top.moving_bodies)}
        self.rows = np.array([row[b] for b in self.bodies], int)
        lrow = {b: i for i, b in enumerate(top.link_bodies)}
        self.link_cols = np.array([lrow[b] for b in self.links], int)
        # the recorded links among the recorded bodies, for their frames
        self.link_rows = np.array([self.bodies.index(b) for b in self.links], int)
        self.joint_objs = [runner.veh.joint_object(j) for j in self.joint_ids]
        self.joint_data = self._joint_data()
        self.t: list[float] = []
        self.records: list[dict[str, np.ndarray]] = []

    def _joint_data(self) -> dict[str, np.ndarray]:
        """Static description of the recorded joints: paper numbers of its bodies 0 and 1,
        marker positions u0, u1 (m, body frames, from the CoM) and joint frame rotations
        H0, H1 (body -> joint frame axes, as columns)."""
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
        shapes = {"body0": (0,), "body1": (0,), "u0": (0, 3), "u1": (0, 3), "H0": (0, 3, 3),
                  "H1": (0, 3, 3)}
        return {k: np.array(v) if v else np.zeros(shapes[k], int if "body" in k else float)
                for k, v in out.items()}

    def record(self, t: float, cf: ContactForces, peak: np.ndarray) -> None:
        """Record the current state, labelled ``t`` (the time of that state, s), with the
        contact forces ``cf`` that acted over the step ending at it and the interval's
        peaks ``peak`` (kinds, all links) N."""
        import exudyn as exu

        r = self.r
        mbs, sd = r.mbs, r.mbs.systemData
        q, qt, qtt = (a[self.rows] for a in r.current_coordinates())
        ep, ept = q[:, 3:], qt[:, 3:]
        Gb = G_bar(ep / np.linalg.norm(ep, axis=1)[:, None])
        A = rotation_from_ep(ep[self.link_rows])  # normalises
        lam = sd.GetAECoordinates(exu.ConfigurationType.Current)
        out = exu.OutputVariableType
        angle = []
        for side in SIDES:
            rot = mbs.GetNodeOutput(r.veh.nodes[r.topology.sprocket(side)], out.RotationMatrix)
            angle.append(math.atan2(rot[3], rot[0]))
        cols = self.link_cols
        per_kind = cf.per_kind[:, cols]
        self.t.append(t)
        self.records.append({
            "bodies/position": q[:, :3], "bodies/euler_parameters": ep,
            "bodies/velocity": qt[:, :3], "bodies/acceleration": qtt[:, :3],
            "bodies/angular_velocity_body": np.einsum("nij,nj->ni", Gb, ept),
            "bodies/angular_acceleration_body": np.einsum("nij,nj->ni", Gb, qtt[:, 3:]),
            "joints/multipliers": np.array([lam[sd.GetObjectLTGAE(o)]
                                            for o in self.joint_objs]).reshape(-1, 5),
            "joints/force_local": np.array([mbs.GetObjectOutput(o, out.ForceLocal)
                                            for o in self.joint_objs]).reshape(-1, 3),
            "joints/torque_local": np.array([mbs.GetObjectOutput(o, out.TorqueLocal)
                                             for o in self.joint_objs]).reshape(-1, 3),
            "cut/force": np.array([[mbs.GetObjectOutput(o, out.Force)
                                    for o in r.veh.cut_joints[s]] for s in SIDES]),
            "contact/force_global": per_kind,
            "contact/force_link": np.einsum("lji,klj->kli", A, per_kind),
            "contact/moment_global": cf.moments[:, cols],
            "contact/point_global": cf.points[:, cols],
            "contact/force_peak": peak[:, cols],
            "sprocket/angle": np.array(angle),
        })

    def to_record(self, info: RunInfo) -> RunRecord:
        """The records so far as a :class:`RunRecord` (without records: arrays of length 0)."""
        sizes = {"B": len(self.bodies), "J": len(self.joint_ids), "K": len(CONTACT_KINDS),
                 "L": len(self.links)}
        static = {"bodies/number": np.array(self.bodies, int),
                  "joints/number": np.array(self.joint_ids, int),
                  **{f"joints/{k}": v for k, v in self.joint_data.items()},
                  "contact/kinds": np.array(CONTACT_KINDS),
                  "contact/link_number": np.array(self.links, int)}
        arrays = {"time": np.array(self.t, float)}
        for name, spec in datasets(RunRecord):
            if name in static:
                arrays[name] = static[name]
            elif name != "time":
                arrays[name] = (np.stack([row[name] for row in self.records]) if self.records
                                else np.zeros([0] + [sizes.get(d, d) for d in spec.shape[1:]]))
        return build(RunRecord, arrays, info)
