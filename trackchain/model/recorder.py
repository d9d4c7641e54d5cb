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

from trackchain.io.schema import (
    EveryStepLoads,
    EveryStepPatches,
    FlexibleRecord,
    RunInfo,
    RunRecord,
    build,
    datasets,
)
from trackchain.kinematics import omega_body, rotation_from_ep
from trackchain.model.contact.states import ContactForces, application_points
from trackchain.model.coupling import Runner
from trackchain.model.flexible import named_stresses
from trackchain.postproc.kernels import patch_step
from trackchain.postproc.patch_loads import PATCH_DTYPE, PATCH_NAMES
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


BUSHING_TYPE = "ConnectorRigidBodySpringDamper"  # Exudyn's type of a bushing pin


def cut_forces(runner: Runner) -> np.ndarray:
    """The cut joints' spring-damper forces (2, 2, 3) N, global, on each side's last link
    (zero with bushing pins, whose cut is a bushing)."""
    import exudyn as exu

    veh = runner.veh
    if not veh.cut_joints:
        return np.zeros((2, 2, 3))
    return np.array([[runner.mbs.GetObjectOutput(o, exu.OutputVariableType.Force)
                      for o in veh.cut_joints[s]] for s in SIDES])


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
        # bushings (pins.model = "bushing") have none: their loads are their law's
        types = [runner.mbs.GetObject(o)["objectType"] for o in self.joint_objs]
        self.bushing = np.array([t == BUSHING_TYPE for t in types], bool)
        self.revolute_rows = np.flatnonzero(~self.bushing)
        self.ae_index = np.array([i for o, b in zip(self.joint_objs, self.bushing) if not b
                                  for i in list(sd.GetObjectLTGAE(o))[:5]], int)
        self.joint_data = self._joint_data()
        # rigid links' bushings: their law from the state (kernels.bushing_loads_of_state,
        # equal to Exudyn's applied loads, tests/model/test_bushing.py); on a flexible
        # link's bore from Exudyn's outputs with marker 0's frame
        jd, flex = self.joint_data, set(runner.veh.flexible)
        on_flex = np.array([int(a) in flex or int(b) in flex
                            for a, b in zip(jd["body0"], jd["body1"])], bool)
        self.law_rows = np.flatnonzero(self.bushing & ~on_flex)
        self.bushing_markers = [(k, runner.mbs.GetObject(self.joint_objs[k])[
            "markerNumbers"][0]) for k in np.flatnonzero(self.bushing & on_flex)]
        # each bushing's slot among the bushings (the records' "bushing_loads" rows)
        slot = {int(k): i for i, k in enumerate(np.flatnonzero(self.bushing))}
        self.law_slots = [slot[int(k)] for k in self.law_rows]
        self.marker_slots = [slot[int(k)] for k, _ in self.bushing_markers]
        brow = {b: i for i, b in enumerate(top.moving_bodies)}
        self.law = None
        if len(self.law_rows):
            lr = self.law_rows
            p = runner.veh.params.pins
            self.law = (np.arange(len(lr)),
                        np.array([[brow[int(jd["body0"][k])], brow[int(jd["body1"][k])]]
                                  for k in lr], np.int64),
                        np.ascontiguousarray(jd["u0"][lr]), np.ascontiguousarray(jd["u1"][lr]),
                        np.ascontiguousarray(jd["H0"][lr]), np.ascontiguousarray(jd["H1"][lr]),
                        np.array(p.stiffness_diagonal()), np.array(p.damping_diagonal()))
        self.sliding = [(int(np.searchsorted(self.revolute_rows, k)), self._node_of_body0(o))
                        for k, o in enumerate(self.joint_objs) if types[k] == "JointGeneric"]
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
        rlam = np.asarray(mbs.systemData.GetAECoordinates(exu.ConfigurationType.Current))[
            self.ae_index].reshape(-1, 5)
        for k, node in self.sliding:
            A0 = np.asarray(mbs.GetNodeOutput(node, out.RotationMatrix)).reshape(3, 3)
            rlam[k] = sliding_joint_multipliers(rlam[k], A0,
                                                self.joint_data["H0"][self.revolute_rows[k]])
        lam = np.full((len(self.joint_objs), 5), np.nan)
        lam[self.revolute_rows] = rlam
        f_local, m_local = np.zeros((len(self.joint_objs), 3)), np.zeros((len(self.joint_objs), 3))
        for k in self.revolute_rows:
            o = self.joint_objs[k]
            f_local[k] = mbs.GetObjectOutput(o, out.ForceLocal)
            m_local[k] = mbs.GetObjectOutput(o, out.TorqueLocal)
        bushing = np.zeros((int(self.bushing.sum()), 2, 3))
        if self.law is not None:
            from trackchain.postproc.kernels import bushing_loads_of_state

            n = len(self.law_rows)
            F0, M0, FL, ML = (np.zeros((n, 3)) for _ in range(4))
            qa, qta = coords[0], coords[1]
            bushing_loads_of_state(qa, qta, *self.law, F0, M0, FL, ML)
            bushing[self.law_slots, 0], bushing[self.law_slots, 1] = F0, M0
            f_local[self.law_rows], m_local[self.law_rows] = FL, ML
        rows, fl, ml, F0, M0 = self.exudyn_bushing_loads()
        f_local[rows], m_local[rows] = fl, ml
        bushing[self.marker_slots, 0], bushing[self.marker_slots, 1] = F0, M0
        self.t.append(t)
        self.records.append({
            "q": q, "qt": qt, "qtt": qtt,
            "joints/multipliers": lam,
            "joints/force_local": f_local,
            "joints/torque_local": m_local,
            "bushing_loads": bushing,
            "cut/force": cut_forces(r),
            "contact/force_global": per_kind,
            "contact/moment_global": cf.moments[:, cols],
            "link_R": cf.link_R[cols],  # the centres of mass the moments are taken about
            "contact/force_peak": None if peak is None else peak[:, cols],
            "sprocket/angle": np.array(angle),
        })

    def exudyn_bushing_loads(self) -> tuple[np.ndarray, ...]:
        """The bushings on a flexible link's bore as Exudyn reports them now: their rows
        among the joints (G,), ForceLocal and TorqueLocal (G, 3) and, through marker 0's
        frame, the loads on body 0, global (G, 3)."""
        import exudyn as exu

        mbs, out = self.r.mbs, exu.OutputVariableType
        rows = np.array([k for k, _ in self.bushing_markers], np.int64)
        fl, ml, F0, M0 = (np.zeros((len(rows), 3)) for _ in range(4))
        for i, (k, m0) in enumerate(self.bushing_markers):
            o = self.joint_objs[k]
            fl[i] = mbs.GetObjectOutput(o, out.ForceLocal)
            ml[i] = mbs.GetObjectOutput(o, out.TorqueLocal)
            J0 = np.asarray(mbs.GetMarkerOutput(m0, out.RotationMatrix)).reshape(3, 3)
            F0[i], M0[i] = J0 @ fl[i], J0 @ ml[i]
        return rows, fl, ml, F0, M0

    def _stacked(self, name: str, shape: tuple) -> np.ndarray:
        """The records' arrays ``name`` stacked (n, ...), or an empty (0, *shape)."""
        if not self.records:
            return np.zeros((0,) + shape)
        return np.stack([row[name] for row in self.records])

    def _joint_loads(self, ep: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Every record's joint loads on body 0 (n, J, 3), global (``joints/force``,
        ``joints/moment``): the revolute joints' from their multipliers
        (:func:`trackchain.postproc.reactions.joint_loads`), the bushings' as recorded."""
        from trackchain.postproc.reactions import joint_loads

        n, nj = len(self.records), len(self.joint_ids)
        force, moment = np.zeros((n, nj, 3)), np.zeros((n, nj, 3))
        if not n:
            return force, moment
        row = {b: i for i, b in enumerate(self.bodies)}
        jd, rr = self.joint_data, self.revolute_rows
        A = rotation_from_ep(ep)
        A0 = A[:, [row[b] for b in jd["body0"][rr]]]
        A1 = A[:, [row[b] for b in jd["body1"][rr]]]
        lam = self._stacked("joints/multipliers", (nj, 5))[:, rr]
        force[:, rr], moment[:, rr] = joint_loads(lam, A0, A1, jd["H0"][rr][None],
                                                  jd["H1"][rr][None])
        if self.bushing.any():
            b = self._stacked("bushing_loads", (int(self.bushing.sum()), 2, 3))
            force[:, self.bushing], moment[:, self.bushing] = b[:, :, 0], b[:, :, 1]
        return force, moment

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
        force, moment = self._joint_loads(ep)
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
            "joints/force": force, "joints/moment": moment,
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
                                     jd["u0"], jd["u1"], jd["H0"], jd["H1"], CONTACT_KINDS)
        if list(rec.link_cols) != list(range(len(rec.links))):
            raise AssertionError("LoadRecorder: the contact arrays' links out of order")
        self.names = COMPACT_NAMES
        self.brows, self.ae_index = rec.rows.astype(np.int64), rec.ae_index.astype(np.int64)
        # the bushings between rigid links by the kernel's law, those on a flexible link's
        # bore read from Exudyn (as the recorder's)
        self.bus = rec.law_rows.astype(np.int64)
        self.out = np.zeros((len(rec.links), len(COMPACT_NAMES), steps + 1))
        # where the contact loads act (postproc.patch_loads), single precision
        self.patches = np.zeros((len(rec.links), len(PATCH_NAMES), steps + 1), PATCH_DTYPE)
        self._patch_step = np.zeros((len(rec.links), len(PATCH_NAMES)))
        self.link_brows = np.ascontiguousarray(self.brows[rec.link_rows])
        self.t: list[float] = []

    def record(self, t: float, coords: tuple, cf: ContactForces) -> None:
        """Record the state labelled ``t`` s with the contact forces ``cf`` of the step
        that ended at it (as :meth:`Recorder.record`)."""
        import exudyn as exu

        r = self.rec.r
        ae = np.asarray(r.mbs.systemData.GetAECoordinates(exu.ConfigurationType.Current))
        given, _, _, Fg, Mg = self.rec.exudyn_bushing_loads()
        self.setup.step(coords[0], coords[1], self.brows, ae, self.ae_index, cut_forces(r),
                        cf.per_kind, cf.moments, self.out[:, :, len(self.t)], self.bus,
                        given, Fg, Mg)
        if cf.ground_points is not None:  # (None: the zero forces before the first step)
            patch_step(coords[0], self.link_brows, cf.ground_points, cf.rail_contacts,
                       self._patch_step)
            self.patches[:, :, len(self.t)] = self._patch_step
        self.t.append(t)

    def to_record(self) -> EveryStepLoads:
        n = len(self.t)
        return EveryStepLoads(time=np.array(self.t, float),
                              link_number=np.array(self.rec.links, int),
                              names=np.array(self.names), components=self.out[..., :n])

    def patch_record(self) -> EveryStepPatches:
        """Where the contact loads acted on every link at every step so far."""
        n = len(self.t)
        return EveryStepPatches(time=np.array(self.t, float),
                                link_number=np.array(self.rec.links, int),
                                names=np.array(PATCH_NAMES), values=self.patches[..., :n])
