"""Time integration of the vehicle with lagged (predicted) contact forces, and its recording.

The contact forces of all links and wheels are computed once per step, at the start of the
step, by :class:`trackchain.model.contact.ContactModel` (numpy, all links at once) from the
state predicted to the end of the step (x + h v + h^2 a / 2): this cancels the lag of an
explicit force (MODEL.md, EXUDYN-NOTES: a lagged penalty force acts like a negative damping
K h). Step halving (tests/model/test_simulate.py, scripts/bench.py) shows the convergence.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field

import numpy as np

from trackchain.kinematics import G_bar, omega_global, rotation_from_ep
from trackchain.model.assembly import (
    Vehicle,
    build_vehicle,
    link_numbers,
    set_drive,
    wheel_numbers,
)
from trackchain.model.contact import KINDS, BodyStates, ContactForces, ContactModel
from trackchain.params import Params

__all__ = ["G_bar", "rotation_from_ep", "run", "Runner", "summarise", "joint_residual",
           "predict_positions"]


def predict_positions(q: np.ndarray, q_t: np.ndarray, q_tt: np.ndarray, h: float) -> np.ndarray:
    """Coordinates predicted to the end of a step of h s, q + h q_t + h^2/2 q_tt (any shape).

    The lagged contact forces are evaluated there. Under generalized-alpha (spectral radius
    0.8) a penalty force K x applied this way is dissipative up to omega h = 1.35, like a
    damping ratio of 0.003, 0.015, 0.055, 0.10 at omega h = 0.3, 0.5, 0.8, 1.0; predicted by
    q + h q_t only it gains energy at every step (amplitude +1 % a step at omega h = 0.5,
    +13 % at 1.0), which a stiff contact's damping cannot always remove
    (tests/model/test_simulate.py)."""
    return q + h * q_t + (0.5 * h * h) * q_tt


@dataclass
class Recorder:
    """Output-step records (lists of arrays), turned into the results file."""

    t: list = field(default_factory=list)
    arrays: dict[str, list] = field(default_factory=dict)

    def add(self, t: float, **data: np.ndarray) -> None:
        self.t.append(t)
        for k, v in data.items():
            self.arrays.setdefault(k, []).append(np.asarray(v))

    def stacked(self) -> dict[str, np.ndarray]:
        out = {k: np.stack(v) for k, v in self.arrays.items()}
        out["time"] = np.array(self.t)
        return out


@dataclass
class RunResult:
    vehicle: Vehicle
    data: dict[str, np.ndarray]
    completed: bool
    message: str
    wall_s: float
    timing: dict[str, float]  # wall s in the pre-step work: state, contact, loads, record
    steps: int

    @property
    def contact_s(self) -> float:
        """Wall seconds of the contact evaluation (numpy, all links at once)."""
        return self.timing["contact"]

    @property
    def coupling_s(self) -> float:
        """Wall seconds reading the states from Exudyn and setting the loads."""
        return self.timing["state"] + self.timing["loads"]

    @property
    def solver_s(self) -> float:
        """Wall seconds in Exudyn's solver: the run less the timed pre-step work (it keeps
        the small untimed rest: setting the drive, the finiteness check, the progress bar)."""
        return self.wall_s - sum(self.timing.values())


class Runner:
    """Holds the vehicle, the contact model and the index maps used every step."""

    def __init__(self, params: Params, vehicle: Vehicle | None = None) -> None:
        import exudyn as exu

        self.params = params
        self.veh = vehicle or build_vehicle(params)
        self.mbs = self.veh.mbs
        self.contact = ContactModel(params, self.veh.link_props, self.veh.layout)
        n = params.track.links_per_chain
        self.link_ids = link_numbers("right", n) + link_numbers("left", n)
        self.wheel_ids = [b for s in ("right", "left") for v in wheel_numbers(s).values()
                          for b in v]
        self.body_ids = self.veh.body_numbers()  # 2 ... 106
        idx = np.array([self.mbs.GetNodeODE2Index(self.veh.nodes[b]) for b in self.body_ids])
        self.coord = idx[:, None] + np.arange(7)
        # reference coordinates of every body (constant), added to the current displacements
        self.q_ref = self.mbs.systemData.GetODE2Coordinates(
            exu.ConfigurationType.Reference)[self.coord]
        pos = {b: i for i, b in enumerate(self.body_ids)}
        self.rows_links = np.array([pos[b] for b in self.link_ids])
        self.rows_wheels = np.array([pos[b] for b in self.wheel_ids])
        self.loads = [self.veh.link_loads[b] for b in self.link_ids] + [
            self.veh.wheel_loads[b] for b in self.wheel_ids]
        self.joint_ids = sorted(self.veh.wheel_joints) + sorted(self.veh.link_joints)
        self.joint_objs = [self.veh.wheel_joints.get(j, self.veh.link_joints.get(j))
                           for j in self.joint_ids]
        self.joint_data = self._joint_data()
        self.timing = {"state": 0.0, "contact": 0.0, "loads": 0.0, "record": 0.0}
        self._loaded = np.ones(len(self.loads), bool)  # loads last set to a non-zero value
        n_l, n_w = len(self.link_ids), len(self.wheel_ids)
        # largest |force| (kinds, links) N of every step since the last record
        self.peak = np.zeros((len(KINDS), n_l))
        z = np.zeros
        nk = len(KINDS)
        self.applied = ContactForces(z((nk, n_l, 3)), z((nk, n_l, 3)), z((n_l, 3)),
                                     z((n_l, 3)), z((n_w, 3)), z((n_w, 3)), z((n_l, 3)))

    def _joint_data(self) -> dict[str, np.ndarray]:
        """Static description of every revolute joint (order ``joint_ids``): paper numbers of
        its bodies 0 and 1, marker positions u0, u1 (m, body frames, from the CoM) and joint
        frame rotations H0, H1 (body -> joint frame axes, as columns)."""
        mbs = self.mbs
        body_of = {int(v): k for k, v in self.veh.bodies.items()}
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

    def states(self, predict: float = 0.0) -> tuple[np.ndarray, ...]:
        """Positions (nb, 3), Euler parameters (nb, 4) and their rates of every moving body
        (order ``body_ids``). With ``predict`` = h the positions are predicted to the step's
        end by :func:`predict_positions` (velocities are left at t)."""
        import exudyn as exu

        sd = self.mbs.systemData
        q = sd.GetODE2Coordinates(exu.ConfigurationType.Current)[self.coord] + self.q_ref
        qt = sd.GetODE2Coordinates_t(exu.ConfigurationType.Current)[self.coord]
        if predict:
            qtt = sd.GetODE2Coordinates_tt(exu.ConfigurationType.Current)[self.coord]
            q = predict_positions(q, qt, qtt, predict)
        return q[:, :3], q[:, 3:], qt[:, :3], qt[:, 3:]

    def body_states(self, predict: float = 0.0) -> BodyStates:
        R, ep, v, ept = self.states(predict)
        return BodyStates(R, rotation_from_ep(ep), v, omega_global(ep, ept))

    def apply_contact(self, s: BodyStates, dt: float = 0.0):
        """Evaluate the contact forces for the (predicted) states ``s``, to be held for the
        step ``dt`` s, and set the loads."""
        t0 = time.perf_counter()
        cf = self.contact.evaluate(s.take(self.rows_links), s.take(self.rows_wheels), dt)
        np.maximum(self.peak, np.sqrt(np.sum(cf.per_kind**2, -1)), out=self.peak)
        t1 = time.perf_counter()
        self.timing["contact"] += t1 - t0
        forces = np.concatenate([cf.link_force, cf.wheel_force])
        torques = np.concatenate([cf.link_torque, cf.wheel_torque])
        loaded = np.any(forces != 0, 1) | np.any(torques != 0, 1)
        # a load that was zero and stays zero is not set again
        for i in np.flatnonzero(loaded | self._loaded).tolist():
            fl, tl = self.loads[i]
            self.mbs.SetLoadParameter(fl, "loadVector", forces[i].tolist())
            self.mbs.SetLoadParameter(tl, "loadVector", torques[i].tolist())
        self._loaded = loaded
        self.timing["loads"] += time.perf_counter() - t1
        return cf

    def record(self, rec: Recorder, t: float, cf) -> None:
        import exudyn as exu

        sd = self.mbs.systemData
        R, ep, v, ept = self.states()
        qtt = sd.GetODE2Coordinates_tt(exu.ConfigurationType.Current)[self.coord]
        epn = ep / np.linalg.norm(ep, axis=1)[:, None]
        Gb = G_bar(epn)
        A = rotation_from_ep(epn)
        lam = sd.GetAECoordinates(exu.ConfigurationType.Current)
        mult = np.array([lam[sd.GetObjectLTGAE(o)] for o in self.joint_objs])
        fj = np.array([self.mbs.GetObjectOutput(o, exu.OutputVariableType.ForceLocal)
                       for o in self.joint_objs])
        mj = np.array([self.mbs.GetObjectOutput(o, exu.OutputVariableType.TorqueLocal)
                       for o in self.joint_objs])
        cut = np.array([[self.mbs.GetObjectOutput(o, exu.OutputVariableType.Force)
                         for o in self.veh.cut_joints[s]] for s in ("right", "left")])
        links = self.rows_links
        per_link_frame = np.einsum("lji,klj->kli", A[links], cf.per_kind)
        spr = [self.veh.nodes[wheel_numbers(s)["sprocket"][0]] for s in ("right", "left")]
        angle = []
        for nnum in spr:
            rot = np.asarray(self.mbs.GetNodeOutput(nnum, exu.OutputVariableType.RotationMatrix))
            angle.append(math.atan2(rot[3], rot[0]))
        rec.add(t, position=R, euler_parameters=epn, velocity=v,
                angular_velocity_body=np.einsum("nij,nj->ni", Gb, ept),
                acceleration=qtt[:, :3],
                angular_acceleration_body=np.einsum("nij,nj->ni", Gb, qtt[:, 3:]),
                joint_multipliers=mult, joint_force_local=fj, joint_torque_local=mj,
                cut_force=cut, contact_force_global=cf.per_kind,
                contact_moment_global=cf.moments,
                contact_force_link=per_link_frame, contact_point_global=cf.points,
                contact_force_peak=self.peak.copy(),
                sprocket_angle=np.array(angle))


def run(params: Params, t_end: float | None = None, dt: float | None = None,
        progress: bool = True, runner: Runner | None = None,
        newton: dict | None = None) -> RunResult:
    """Simulate ``params`` (default: its [simulation] t_end and dt) and record every output
    step. Never raises for a failed integration: ``completed`` is False and ``message`` says
    when and why; the data up to that time are returned. ``newton`` overrides Exudyn's
    ``timeIntegration.newton`` settings (benchmarks)."""
    import exudyn as exu

    sim = params.simulation
    t_end = sim.t_end if t_end is None else t_end
    h = sim.dt if dt is None else dt
    r = runner or Runner(params)
    mbs = r.mbs
    steps = int(round(t_end / h))
    out_every = max(1, int(round(sim.output_dt / h)))
    rec = Recorder()
    state = {"step": 0, "fail": ""}
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=steps, unit="step", desc="simulate", mininterval=1.0)

    def pre_step(mbs_, t):
        k = state["step"]
        t0 = time.perf_counter()
        s = r.body_states(h)  # predicted to the step's end; finite iff the state is
        r.timing["state"] += time.perf_counter() - t0
        if not (np.all(np.isfinite(s.R)) and np.all(np.isfinite(s.v))):
            state["fail"] = (f"state not finite at t = {t:.5f} s (step {k}); likely cause: "
                             "contact penetration too deep for the step size (reduce dt)")
            return False
        if k % out_every == 0:
            # the state at t was reached under the loads of the step just ended: record those
            t0 = time.perf_counter()
            r.record(rec, t, r.applied)
            r.peak[:] = 0.0
            r.timing["record"] += time.perf_counter() - t0
        set_drive(r.veh, t + h)  # the constraint holds at the end of the step
        r.applied = r.apply_contact(s, h)
        state["step"] = k + 1
        if bar is not None and k % 200 == 0:
            bar.update(min(200, steps - bar.n))
        return True

    mbs.SetPreStepUserFunction(pre_step)
    ss = exu.SimulationSettings()
    ss.timeIntegration.numberOfSteps = steps
    ss.timeIntegration.endTime = steps * h
    ss.timeIntegration.generalizedAlpha.spectralRadius = sim.spectral_radius
    ss.timeIntegration.newton.useModifiedNewton = True
    ss.timeIntegration.newton.relativeTolerance = sim.newton_tolerance
    for key, value in (newton or {}).items():
        setattr(ss.timeIntegration.newton, key, value)
    ss.timeIntegration.adaptiveStep = False
    ss.timeIntegration.verboseMode = int(os.environ.get("TRACKCHAIN_VERBOSE", 0))
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    ss.solution.file.write = False
    ss.show.computationTime = False
    ss.show.statistics = bool(os.environ.get("TRACKCHAIN_SOLVER_STATS"))
    t0 = time.perf_counter()
    ok, message = True, "completed"
    try:
        success = mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.GeneralizedAlpha)
        if state["fail"]:
            ok, message = False, state["fail"]
        elif success is False:
            ok = False
            message = (f"Newton iteration failed near t = {state['step'] * h:.5f} s; likely "
                       "cause: a contact impact too stiff for the step (reduce dt)")
    except Exception as exc:  # Exudyn raises on solver failure
        ok = False
        message = (f"solver stopped near t = {state['step'] * h:.5f} s ({exc}); likely cause: "
                   "the step is too large for the contact stiffness (reduce dt)")
    wall = time.perf_counter() - t0
    if bar is not None:
        bar.close()
    data = rec.stacked() if rec.t else {}
    return RunResult(r.veh, data, ok, message, wall, dict(r.timing), state["step"])


def joint_residual(runner: Runner, data: dict[str, np.ndarray]) -> np.ndarray:
    """Largest pin-position mismatch of the link joints at each output step (n_out,), m."""
    p = runner.params.link.geometry.pitch
    com = runner.veh.link_props.center_of_mass
    rows = {b: i for i, b in enumerate(runner.body_ids)}
    i = np.array([rows[k] for k in sorted(runner.veh.link_joints)])
    j = i + 1
    A = rotation_from_ep(data["euler_parameters"].reshape(-1, 4)).reshape(
        data["euler_parameters"].shape[:2] + (3, 3))
    R = data["position"]
    front = R[:, i] + A[:, i] @ (np.array([p / 2, 0, 0]) - com)
    rear = R[:, j] + A[:, j] @ (np.array([-p / 2, 0, 0]) - com)
    return np.linalg.norm(front - rear, axis=-1).max(axis=1)


def summarise(runner: Runner, res: RunResult) -> dict:
    """summary.json of a run (INTERFACE.md), with the acceleration phase against mu g."""
    d = res.data
    p = runner.params
    ch = runner.body_ids.index(2)
    t = d.get("time", np.zeros(0))
    vx = d["velocity"][:, ch, 0] if len(t) else np.zeros(0)
    target = p.drive.speed * p.sprocket.pitch_radius(p.link.geometry.pitch)
    reach = np.nonzero(vx >= 0.95 * target)[0]
    t95 = float(t[reach[0]]) if len(reach) else None
    t_start = p.simulation.settle_time
    window = (t > t_start + p.drive.ramp_time) & (vx < 0.8 * target)
    accel = float(np.polyfit(t[window], vx[window], 1)[0]) if window.sum() > 10 else None
    mu_g = p.contact.ground.friction_longitudinal * 9.81
    steps = res.steps
    return {
        "t_end": float(t[-1]) if len(t) else 0.0,
        "steps": steps,
        "dt": (float(t[-1]) / max(steps - 1, 1)) if len(t) else None,
        "wall_s": res.wall_s,
        "contact_s": res.contact_s,
        "coupling_s": res.coupling_s,
        "record_s": res.timing["record"],
        "solver_s": res.solver_s,
        "wall_s_per_simulated_s": res.wall_s / max(float(t[-1]) if len(t) else 1e-9, 1e-9),
        "links": "rigid",
        "completed": res.completed,
        "message": res.message,
        "steady_speed_mps": target,
        "final_chassis_velocity_mps": float(vx[-1]) if len(vx) else None,
        "time_to_95pct_s": t95,
        "acceleration_phase_mps2": accel,
        "slip_limit_mu_g_mps2": mu_g,
        "max_constraint_residual": float(joint_residual(runner, d).max()) if len(t) else None,
        "reference_link": p.track.reference_link,
        "reference_link_peak_contact_force": reference_link_peaks(runner, d),
    }


def reference_link_peaks(runner: Runner, data: dict[str, np.ndarray]) -> dict:
    """Largest contact force of each kind on the reference link (paper: link 50) over every
    recorded step, and the end of the output interval where it occurred:
    {kind: {"force_N": float, "time_s": float or None (never in contact)}} (empty without
    records). The steps after the last record (less than one output interval) are not in it.
    """
    if not len(data.get("time", ())):
        return {}
    lk = runner.link_ids.index(runner.params.track.reference_link)
    peak = data["contact_force_peak"][:, :, lk]  # (n_out, kinds)
    i = np.argmax(peak, axis=0)
    return {k: {"force_N": float(peak[i[j], j]),
                "time_s": float(data["time"][i[j]]) if peak[i[j], j] > 0 else None}
            for j, k in enumerate(KINDS)}
