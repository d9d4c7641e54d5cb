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

from trackchain.io.schema import EveryStepLoads, FlexibleRecord, RunInfo, RunRecord, build, datasets
from trackchain.kinematics import omega_body, rotation_from_ep
from trackchain.model.contact.states import ContactForces, application_points
from trackchain.model.coupling import Runner
from trackchain.model.flexible import named_stresses
from trackchain.topology import CONTACT_KINDS, SIDES


def sliding_joint_multipliers(lam: np.ndarray, A0: np.ndarray, H0: np.ndarray) -> np.ndarray:
    """A sliding joint's multipliers (an ``ObjectJointGeneric`` with free X translation and
    Z rotation: the tensioner's idler) ``lam`` (..., 5+) in the revolute joints' convention
    (``joints/multipliers``, :mod:`trackchain.postproc.reactions`): [0:3] the force on body 0,
    global, [3:5] those of z0.x1 = 0 and z0.y1 = 0.

    The generic joint's translation constraints are the joint-frame components of the
    marker displacement (its multiplier of the free X axis is zero): their multipliers are
    the force on body 0 in the joint frame J0 = A0 H0 (A0 body 0's rotation, H0 its joint
    frame), acting at body 1's marker (the idler centre); its rotation constraints are those
    of the revolute joint, z0.x1 and z0.y1 (tests/model/test_tensioner.py)."""
    out = np.array(lam[..., :5], float)
    out[..., :3] = np.einsum("...ij,...jk,...k->...i", A0, H0, out[..., :3])
    return out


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
            self.joint_ids = top.recorded_joints(self.links)
        row = {b: i for i, b in enumerate(top.moving_bodies)}
        self.rows = np.array([row[b] for b in self.bodies], int)
        lrow = {b: i for i, b in enumerate(top.link_bodies)}
        self.link_cols = np.array([lrow[b] for b in self.links], int)
        # the recorded links among the recorded bodies, for their frames
        self.link_rows = np.array([self.bodies.index(b) for b in self.links], int)
        self.joint_objs = [runner.veh.joint_object(j) for j in self.joint_ids]
        sd = runner.mbs.systemData  # the joints' multipliers among all algebraic coordinates
        # five a joint: a sliding joint's (the tensioner's idlers, ObjectJointGeneric) first
        # five of its six (the sixth, of the free rotation about Z, is held at zero), turned
        # to the revolute joints' convention at each record (sliding_joint_multipliers)
        self.ae_index = np.array([i for o in self.joint_objs
                                  for i in list(sd.GetObjectLTGAE(o))[:5]], int)
        self.sliding = [(k, self._node_of_body0(o)) for k, o in enumerate(self.joint_objs)
                        if runner.mbs.GetObject(o)["objectType"] == "JointGeneric"]
        self.joint_data = self._joint_data()
        self.t: list[float] = []
        self.records: list[dict[str, np.ndarray]] = []

    def _node_of_body0(self, joint: int) -> int:
        """The node of joint object ``joint``'s body 0."""
        mbs = self.r.mbs
        body = mbs.GetMarker(mbs.GetObject(joint)["markerNumbers"][0])["bodyNumber"]
        return mbs.GetObject(body)["nodeNumber"]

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
                if m["markerType"] == "SuperElementRigid":  # a flexible link's bore
                    flex = self.r.veh.flex
                    nodes = flex.fe.mesh.nodes[np.asarray(m["meshNodeNumbers"], int)]
                    HT = np.asarray(m["localHT"], float)
                    point = np.asarray(m["weightingFactors"]) @ nodes + HT[:3, 3]
                    out[f"u{k}"].append(point - flex.center_of_mass)
                    out[f"H{k}"].append(HT[:3, :3] @ np.asarray(rot, float))
                    continue
                out[f"u{k}"].append(np.asarray(m["localPosition"], float))
                out[f"H{k}"].append(np.asarray(m["localHT"])[:3, :3] @ np.asarray(rot))
        shapes = {"body0": (0,), "body1": (0,), "u0": (0, 3), "u1": (0, 3), "H0": (0, 3, 3),
                  "H1": (0, 3, 3)}
        return {k: np.array(v) if v else np.zeros(shapes[k], int if "body" in k else float)
                for k, v in out.items()}

    def record(self, t: float, coords: tuple, cf: ContactForces,
               peak: np.ndarray | None) -> None:
        """Record the current state, labelled ``t`` (the time of that state, s), of the
        runner's ``current_coordinates()`` ``coords``, with the contact forces ``cf`` that
        acted over the step ending at it and the interval's peaks ``peak`` (kinds, all
        links) N (None: the step's own force magnitudes).

        Only raw arrays are kept here (this runs at every step for the analysed links); the
        derived datasets are computed for all records at once by :meth:`to_record`."""
        import exudyn as exu

        r = self.r
        mbs, out = r.mbs, exu.OutputVariableType
        q, qt, qtt = (a[self.rows] for a in coords)
        angle = []
        for side in SIDES:
            rot = mbs.GetNodeOutput(r.veh.nodes[r.topology.sprocket(side)], out.RotationMatrix)
            angle.append(math.atan2(rot[3], rot[0]))
        cols = self.link_cols
        per_kind = cf.per_kind[:, cols]
        lam = np.asarray(mbs.systemData.GetAECoordinates(exu.ConfigurationType.Current))[
            self.ae_index].reshape(-1, 5)
        for k, node in self.sliding:
            A0 = np.asarray(mbs.GetNodeOutput(node, out.RotationMatrix)).reshape(3, 3)
            lam[k] = sliding_joint_multipliers(lam[k], A0, self.joint_data["H0"][k])
        self.t.append(t)
        self.records.append({
            "q": q, "qt": qt, "qtt": qtt,
            "joints/multipliers": lam,
            "joints/force_local": np.array([mbs.GetObjectOutput(o, out.ForceLocal)
                                            for o in self.joint_objs]).reshape(-1, 3),
            "joints/torque_local": np.array([mbs.GetObjectOutput(o, out.TorqueLocal)
                                             for o in self.joint_objs]).reshape(-1, 3),
            "cut/force": np.array([[mbs.GetObjectOutput(o, out.Force)
                                    for o in r.veh.cut_joints[s]] for s in SIDES]),
            "contact/force_global": per_kind,
            "contact/moment_global": cf.moments[:, cols],
            "link_R": cf.link_R[cols],  # the centres of mass the moments are taken about
            "contact/force_peak": None if peak is None else peak[:, cols],
            "sprocket/angle": np.array(angle),
        })

    def _stacked(self, name: str, shape: tuple) -> np.ndarray:
        """The records' arrays ``name`` stacked (n, ...), or an empty (0, *shape)."""
        if not self.records:
            return np.zeros((0,) + shape)
        return np.stack([row[name] for row in self.records])

    def to_record(self, info: RunInfo) -> RunRecord:
        """The records so far as a :class:`RunRecord` (without records: arrays of length 0)."""
        nb, nj, nl, nk = len(self.bodies), len(self.joint_ids), len(self.links), len(
            CONTACT_KINDS)
        q, qt, qtt = (self._stacked(k, (nb, 7)) for k in ("q", "qt", "qtt"))
        ep = q[..., 3:]
        F = self._stacked("contact/force_global", (nk, nl, 3))
        M = self._stacked("contact/moment_global", (nk, nl, 3))
        link_R = self._stacked("link_R", (nl, 3))
        A = rotation_from_ep(ep[:, self.link_rows])  # (n, nl, 3, 3), normalises
        if self.records and self.records[0]["contact/force_peak"] is not None:
            peak = self._stacked("contact/force_peak", (nk, nl))
        else:  # every step: the step's own magnitudes
            peak = np.linalg.norm(F, axis=-1)
        arrays = {
            "time": np.array(self.t, float),
            "bodies/number": np.array(self.bodies, int),
            "bodies/position": q[..., :3], "bodies/euler_parameters": ep,
            "bodies/velocity": qt[..., :3], "bodies/acceleration": qtt[..., :3],
            "bodies/angular_velocity_body": omega_body(ep, qt[..., 3:]),
            "bodies/angular_acceleration_body": omega_body(ep, qtt[..., 3:]),
            "joints/number": np.array(self.joint_ids, int),
            **{f"joints/{k}": v for k, v in self.joint_data.items()},
            "contact/kinds": np.array(CONTACT_KINDS),
            "contact/link_number": np.array(self.links, int),
            "contact/force_global": F, "contact/moment_global": M,
            "contact/force_link": np.einsum("tlji,tklj->tkli", A, F),
            "contact/point_global": application_points(F, M, link_R[:, None]),
            "contact/force_peak": peak,
        }
        sizes = {"B": nb, "J": nj, "K": nk, "L": nl}
        for name, spec in datasets(RunRecord):
            if name not in arrays:
                arrays[name] = self._stacked(name, tuple(sizes.get(d, d)
                                                         for d in spec.shape[1:]))
        return build(RunRecord, arrays, info)


class FlexibleRecorder:
    """The flexible links' reduced coordinates and contact modal forces at every step of a
    :class:`Runner` with flexible links; their named elements' stresses are computed from
    them for all steps at once (:meth:`to_record`)."""

    def __init__(self, runner: Runner) -> None:
        self.r = runner
        self.t: list[float] = []
        self.q: list[np.ndarray] = []
        self.Q: list[np.ndarray] = []

    def record(self, t: float) -> None:
        """Record the coordinates the runner read last (the state labelled ``t`` s) and the
        contact modal forces of the step that ended at it."""
        self.t.append(t)
        self.q.append(self.r.modal.copy())
        self.Q.append(self.r.modal_force.copy())

    def to_record(self) -> FlexibleRecord:
        flex = self.r.veh.flex
        shape = (len(self.r.flex_links), flex.n_modes)
        q = np.stack(self.q) if self.q else np.zeros((0,) + shape)
        Q = np.stack(self.Q) if self.Q else np.zeros((0,) + shape)
        P = flex.free_projection()
        return FlexibleRecord(
            time=np.array(self.t, float), link_number=np.array(self.r.flex_links, int),
            frequencies_hz=flex.basis.frequencies_hz, damping_ratio=flex.basis.zeta,
            modal_coordinates=q, free_projection=P,
            free_modal_coordinates=np.einsum("fm,tlm->tlf", P, q),
            contact_modal_force=Q, bore_displacement_modes=flex.bore_displacement_modes(),
            pick_names=np.array(flex.picks),
            pick_elements=flex.pick_elements, stress_modes_named=flex.stress_named,
            stress_named=named_stresses(flex, q).astype(np.float32))


class LoadRecorder:
    """Every link's compact load components at every step
    (:func:`trackchain.postproc.every_link.compact_components`: the five loaded sets'
    body-frame wrenches and the angular velocity, (L, 33, n_steps + 1)), computed at each
    step from the state, the multipliers of the link joints, the cut forces and the contact
    forces (compiled, :class:`trackchain.postproc.every_link.CompactSetup`)."""

    def __init__(self, runner: Runner, info: RunInfo, steps: int) -> None:
        from trackchain.postproc.every_link import COMPACT_NAMES, CompactSetup

        self.rec = Recorder(runner, list(runner.topology.link_bodies))  # its numbering only
        rec, jd = self.rec, self.rec.joint_data
        self.setup = CompactSetup.of(info.params, info.link_center_of_mass_m, rec.links,
                                     rec.bodies, rec.joint_ids, jd["body0"], jd["body1"],
                                     jd["H0"], jd["H1"], CONTACT_KINDS)
        if list(rec.link_cols) != list(range(len(rec.links))):
            raise AssertionError("LoadRecorder: the contact arrays' links out of order")
        self.names = COMPACT_NAMES
        self.brows, self.ae_index = rec.rows.astype(np.int64), rec.ae_index.astype(np.int64)
        self.out = np.zeros((len(rec.links), len(COMPACT_NAMES), steps + 1))
        self.t: list[float] = []

    def record(self, t: float, coords: tuple, cf: ContactForces) -> None:
        """Record the state labelled ``t`` s with the contact forces ``cf`` of the step
        that ended at it (as :meth:`Recorder.record`)."""
        import exudyn as exu

        r = self.rec.r
        mbs, out = r.mbs, exu.OutputVariableType
        ae = np.asarray(mbs.systemData.GetAECoordinates(exu.ConfigurationType.Current))
        cut = np.array([[mbs.GetObjectOutput(o, out.Force) for o in r.veh.cut_joints[s]]
                        for s in SIDES])
        self.setup.step(coords[0], coords[1], self.brows, ae, self.ae_index, cut,
                        cf.per_kind, cf.moments, self.out[:, :, len(self.t)])
        self.t.append(t)

    def to_record(self) -> EveryStepLoads:
        n = len(self.t)
        return EveryStepLoads(time=np.array(self.t, float),
                              link_number=np.array(self.rec.links, int),
                              names=np.array(self.names), components=self.out[..., :n])
