"""A run in chunks that can stop and go on (the duty cycle's long segments): the vehicle
simulated a chunk of steps at a time, each chunk one solve of Exudyn started from the state
the chunk before ended in; each chunk hands every link's every-step load components and the
chassis' motion to its caller and keeps nothing, so that a run's memory does not grow with
its length; between chunks the whole state of the run can be taken (:meth:`checkpoint`) and
put into a new run of the same parameters (:meth:`restore`), which then goes on exactly as
the first would have.

What a chunk boundary changes: Exudyn starts each solve with the accelerations of the
equations of motion at its start state (generalized-alpha's algorithmic accelerations
restart from them), so a run in chunks is not bit-identical to one solve over the same time;
its chunks are, however it was interrupted and resumed. docs/duty-cycle.md states the size
of that difference (within the perturbation ensemble's spread).

Rigid links with the lagged contact coupling only (the duty cycle's model): flexible links
and the implicit coupling keep state in Exudyn's objects that :meth:`checkpoint` does not
take, and are refused.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from trackchain.model.assembly import exudyn_version
from trackchain.model.coupling import Runner
from trackchain.model.simulate import (
    BUSHING_NEWTON,
    Perturbation,
    begin_step,
    perturb_initial_state,
)
from trackchain.model.solver import StopRequest, simulation_settings, solve
from trackchain.params import ParameterError, Params

#: the checkpoint's layout; a checkpoint of another one is refused
CHECKPOINT_VERSION = 1
# the chassis columns of a chunk's records
CHASSIS_COLUMNS = ("t", "x", "y", "z", "vx", "vy", "vz", "ex_x", "ex_y", "ex_z", "wx", "wy",
                   "wz", "ay")
#: the runner's attributes that carry from one step to the next (the lagged coupling)
RUNNER_STATE = ("applied", "peak", "_loaded", "stop_force", "_chassis_loaded", "deferred")
GROUND_MEMORY = ("z_max", "shear", "pending_shear", "pending_cell", "pending_sinkage")


def check_chunkable(params: Params) -> None:
    """Refuse, before anything is built, what a chunked run cannot checkpoint."""
    if params.flexible_links():
        raise ParameterError("links.model = 'ffrf': a run in chunks (the duty cycle) takes "
                             "rigid links; the stress comes from the decoupled post-processor")
    if params.simulation.contact_coupling != "lagged":
        raise ParameterError(f"simulation.contact_coupling = "
                             f"{params.simulation.contact_coupling!r}: a run in chunks takes "
                             "the lagged coupling")


@dataclass(frozen=True)
class Chunk:
    """A chunk's output: the times (n,) s of its every-step samples, every link's compact
    load components (L, 33, n) (:class:`trackchain.model.recorder.LoadRecorder`'s), the
    chassis' records every output step (m, 14) (``CHASSIS_COLUMNS``: time s, centre of
    mass m, its velocity m/s, the chassis x axis, angular velocity rad/s, vertical
    acceleration m/s^2, global frame), whether the run is still sound, the message of a
    failure or stop, and its wall seconds."""

    time: np.ndarray
    compact: np.ndarray
    chassis: np.ndarray
    ok: bool
    message: str
    wall_s: float


class ChunkedRun:
    """``params`` (its [simulation] t_end, dt, output_dt) run ``chunk_steps`` steps at a
    time by :meth:`next_chunk`; ``perturbation`` as :func:`trackchain.model.simulate.run`'s."""

    def __init__(self, params: Params, chunk_steps: int,
                 perturbation: Perturbation | None = None) -> None:
        check_chunkable(params)
        if chunk_steps < 1:
            raise ParameterError(f"chunk_steps = {chunk_steps!r}: must be at least 1")
        from trackchain.io.schema import RunInfo
        from trackchain.model.recorder import LoadRecorder

        self.params = params
        sim = params.simulation
        self.h = sim.dt
        self.steps = round(sim.t_end / self.h)
        self.out_every = round(sim.output_dt / self.h)
        self.chunk_steps = int(chunk_steps)
        self.r = Runner(params)
        if perturbation is not None:
            perturb_initial_state(self.r, perturbation)
        props = self.r.veh.link_props
        info = RunInfo(run_id="", completed=False, message="", trackchain_version="",
                       exudyn_version=exudyn_version(), links=self.r.veh.links_model,
                       dt=self.h, output_dt=sim.output_dt, link_mass_kg=props.mass,
                       link_center_of_mass_m=props.center_of_mass, link_inertia_kgm2=props.inertia,
                       params=params)
        self.loads = LoadRecorder(self.r, info, self.chunk_steps)
        self.newton = BUSHING_NEWTON if params.pins.bushing else None
        self.done = 0  # steps done: the state is at done * h
        self.ok, self.message = True, ""
        self.stop = StopRequest()

    @property
    def finished(self) -> bool:
        return self.done >= self.steps or not self.ok

    def _chassis_row(self, k: int, coords: tuple) -> list[float]:
        s = self.r.body_states(0.0, coords)
        c = self.r.row_chassis
        return [k * self.h, *s.R[c], *s.v[c], *s.A[c][:, 0], *s.w[c], float(coords[2][c, 1])]

    def next_chunk(self) -> Chunk:
        """Simulate the next chunk (at most ``chunk_steps`` steps; the last sample of the
        run, at t_end, comes with the last chunk). A failure or a stop signal (``stop``)
        ends the run: the chunk holds the samples up to then, ``ok`` False."""
        import exudyn as exu

        if self.finished:
            raise RuntimeError("ChunkedRun: the run is finished")
        r, h = self.r, self.h
        k0 = self.done
        k1 = min(k0 + self.chunk_steps, self.steps)
        sd = r.mbs.systemData
        if k0 > 0:  # go on from the state the last chunk ended in
            cur, ini = exu.ConfigurationType.Current, exu.ConfigurationType.Initial
            sd.SetSystemState(sd.GetSystemState(cur), ini)
            sd.SetODE2Coordinates_tt(sd.GetODE2Coordinates_tt(cur), ini)
        self.loads.t = []
        self.loads.out[:] = 0.0  # the kernel adds into it
        chassis: list[list[float]] = []
        state = {"done": k0, "fail": ""}

        def take_record(k: int, coords: tuple) -> None:
            self.loads.record(k * h, coords, r.applied)
            if k % self.out_every == 0:
                chassis.append(self._chassis_row(k, coords))

        def pre_step(mbs_, t_next: float) -> bool:
            k = state["done"]
            if self.stop.name:
                state["fail"] = f"interrupted ({self.stop.name}) at t = {k * h:.5f} s"
                return False
            state["fail"] = begin_step(r, k, h, t_next, take_record)
            return not state["fail"]

        def post_step(mbs_, t: float) -> bool:
            state["done"] = round(t / h)
            return True

        r.mbs.SetPreStepUserFunction(pre_step)
        r.mbs.SetPostStepUserFunction(post_step)
        ss = simulation_settings(self.params.simulation, h, k1 - k0, self.newton)
        ss.timeIntegration.startTime = k0 * h
        ss.timeIntegration.endTime = k1 * h
        t0 = time.perf_counter()
        ok, message = solve(r.mbs, ss, lambda: state["done"] * h)
        if state["fail"]:
            ok, message = False, state["fail"]
        ok = ok and state["done"] == k1
        self.done = state["done"]
        if ok and k1 == self.steps:  # the run's last sample, at t_end
            coords = r.current_coordinates()
            r.settle_applied(coords)
            take_record(k1, coords)
        self.ok, self.message = ok, (message if not ok else "")
        n = len(self.loads.t)
        return Chunk(np.array(self.loads.t, float), self.loads.out[..., :n].copy(),
                     np.array(chassis, float).reshape(-1, len(CHASSIS_COLUMNS)), ok,
                     self.message, time.perf_counter() - t0)

    # ------------------------------------------------------------------ checkpoints
    def checkpoint(self) -> dict:
        """Everything the run goes on from, between chunks (picklable): Exudyn's state, the
        loads and drives set, the runner's carried forces and flags, the soil's memory."""
        import exudyn as exu

        r = self.r
        mbs = r.mbs
        ground = r.contact.ground
        return {
            "version": CHECKPOINT_VERSION, "done": self.done, "steps": self.steps,
            "system": [np.array(a) for a in
                       mbs.systemData.GetSystemState(exu.ConfigurationType.Current)],
            "accelerations": np.array(mbs.systemData.GetODE2Coordinates_tt(
                exu.ConfigurationType.Current)),
            "loads": [[np.array(mbs.GetLoadParameter(ld, "loadVector")) for ld in pair]
                      for pair in self._load_pairs()],
            "drives": {side: float(mbs.GetObjectParameter(obj, "offset"))
                       for side, obj in r.veh.drives.items()},
            "runner": {k: getattr(r, k) for k in RUNNER_STATE},
            "ground": {k: np.array(getattr(ground, k)) for k in GROUND_MEMORY
                       if hasattr(ground, k)},
        }

    def _load_pairs(self) -> list[tuple[int, int]]:
        pairs = list(self.r.loads)
        if self.r.veh.chassis_loads is not None:
            pairs.append(self.r.veh.chassis_loads)
        return pairs

    def restore(self, cp: dict) -> None:
        """Put a :meth:`checkpoint` of a run of the same parameters into this one (not yet
        run): it then goes on as that run did."""
        import exudyn as exu

        if cp.get("version") != CHECKPOINT_VERSION or cp.get("steps") != self.steps:
            raise ParameterError("checkpoint: of another layout or run length (version "
                                 f"{cp.get('version')!r}, steps {cp.get('steps')!r}; this "
                                 f"run: version {CHECKPOINT_VERSION}, steps {self.steps})")
        r = self.r
        mbs = r.mbs
        mbs.systemData.SetSystemState(cp["system"], exu.ConfigurationType.Current)
        mbs.systemData.SetODE2Coordinates_tt(cp["accelerations"], exu.ConfigurationType.Current)
        for pair, values in zip(self._load_pairs(), cp["loads"], strict=True):
            for ld, v in zip(pair, values):
                mbs.SetLoadParameter(ld, "loadVector", v.tolist())
        for side, value in cp["drives"].items():
            mbs.SetObjectParameter(r.veh.drives[side], "offset", value)
        for k, v in cp["runner"].items():
            setattr(r, k, v)
        ground = r.contact.ground
        for k, v in cp["ground"].items():
            np.copyto(getattr(ground, k), v)  # in place: the compiled contact holds them
        self.done = int(cp["done"])
