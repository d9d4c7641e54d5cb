"""Time integration of the vehicle: the step loop that couples Exudyn's solver, the contact
model (:mod:`trackchain.model.coupling`) and the recorder (:mod:`trackchain.model.recorder`).

Exudyn calls the pre-step function with the END time of the coming step while the state is
still at its start: the step counter, not that time, labels the records, and the sprocket
drive is prescribed for the end of the step it acts in.
"""

from __future__ import annotations

import dataclasses
import time
import uuid
from dataclasses import dataclass

import numpy as np

import trackchain
from trackchain.io.schema import RunInfo, RunRecord
from trackchain.model.assembly import exudyn_version, set_drive
from trackchain.model.coupling import Runner
from trackchain.model.recorder import FlexibleRecorder, Recorder
from trackchain.model.solver import simulation_settings, solve
from trackchain.params import Params, with_changes


@dataclass
class RunResult:
    """A run: its record, how it ended, the steps done and the wall time (s) by part."""

    record: RunRecord
    steps: int
    wall_s: float
    timing: dict[str, float]  # wall s in the pre-step work: state, contact, loads, record

    @property
    def completed(self) -> bool:
        return self.record.info.completed

    @property
    def message(self) -> str:
        return self.record.info.message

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

    def wall_split(self) -> dict[str, float]:
        """The wall seconds and their parts, as summary.json reports them."""
        return {"wall_s": self.wall_s, "solver_s": self.solver_s, "contact_s": self.contact_s,
                "coupling_s": self.coupling_s, "record_s": self.timing["record"],
                "record_every_step_s": self.timing["every_step"]}


def run(params: Params, t_end: float | None = None, dt: float | None = None,
        progress: bool = True, runner: Runner | None = None,
        newton: dict | None = None) -> RunResult:
    """Simulate ``params`` (``t_end``, ``dt`` override its [simulation] values, validated the
    same way) and record every ``simulation.output_dt``, from t = 0 to t_end. Never raises for
    a failed or interrupted integration: the record's ``completed`` is False, its ``message``
    says when and why, and it holds the records up to then. ``newton`` overrides Exudyn's
    Newton settings (benchmarks)."""
    changes = {k: v for k, v in (("simulation__t_end", t_end), ("simulation__dt", dt))
               if v is not None}
    params = with_changes(params, **changes) if changes else params
    sim = params.simulation
    h = sim.dt
    steps = round(sim.t_end / h)
    out_every = round(sim.output_dt / h)  # whole multiples (Simulation validates them)
    r = runner or Runner(params)
    rec = Recorder(r)
    chosen = r.topology.parse_links(sim.record_links, "simulation.record_links")
    every = Recorder(r, chosen) if chosen else None  # the analysed links, every step
    flex = FlexibleRecorder(r) if r.flex_links else None  # modal coordinates, every step
    state = {"done": 0, "fail": ""}  # steps completed; the state is at done * h
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=steps, unit="step", desc="simulate", mininterval=1.0)

    def take_record(k: int, coords: tuple) -> None:
        t0 = time.perf_counter()
        if k % out_every == 0:  # the loads of the step that ended at it
            rec.record(k * h, coords, r.applied, r.peak)
            r.peak[:] = 0.0
        t1 = time.perf_counter()
        if every is not None:
            every.record(k * h, coords, r.applied, None)
        if flex is not None:
            flex.record(k * h)
        r.timing["record"] += t1 - t0
        r.timing["every_step"] += time.perf_counter() - t1

    def pre_step(mbs_, t_next: float) -> bool:
        k = state["done"]  # the state is at k h; the step ends at t_next = (k + 1) h
        try:
            t0 = time.perf_counter()
            coords = r.current_coordinates()  # read once a step, for the contact and records
            s = r.body_states(h, coords)  # predicted to the step's end; finite iff the state is
            r.timing["state"] += time.perf_counter() - t0
            if not (np.all(np.isfinite(s.R)) and np.all(np.isfinite(s.v))):
                state["fail"] = (f"state not finite at t = {k * h:.5f} s (step {k}); likely "
                                 "cause: contact penetration too deep for the step size "
                                 "(reduce dt)")
                return False
            take_record(k, coords)
            set_drive(r.veh, t_next)  # the drive constraint holds at the step's end
            r.apply_contact(s, h)
        except KeyboardInterrupt:
            state["fail"] = f"interrupted by the user (Ctrl-C) at t = {k * h:.5f} s"
            return False
        return True

    def post_step(mbs_, t: float) -> bool:
        state["done"] = round(t / h)  # Exudyn also calls it once before the first step
        if bar is not None and state["done"] % 200 == 0:
            bar.update(state["done"] - bar.n)
        return True

    r.mbs.SetPreStepUserFunction(pre_step)
    r.mbs.SetPostStepUserFunction(post_step)
    if params.flexible_links():  # flexible links: their own numerical damping
        sim = with_changes(sim, spectral_radius=params.links.spectral_radius)
    ss = simulation_settings(sim, h, steps, newton)
    t0 = time.perf_counter()
    ok, message = solve(r.mbs, ss, lambda: state["done"] * h)
    if state["fail"]:
        ok, message = False, state["fail"]
    ok = ok and state["done"] == steps
    if ok:
        take_record(steps, r.current_coordinates())  # the final state, at t_end
    if bar is not None:
        bar.update(state["done"] - bar.n)
        bar.close()
    props = r.veh.link_props
    info = RunInfo(run_id=uuid.uuid4().hex, completed=ok, message=message,
                   trackchain_version=trackchain.__version__, exudyn_version=exudyn_version(),
                   links=r.veh.links_model, dt=h, output_dt=sim.output_dt, link_mass_kg=props.mass,
                   link_center_of_mass_m=props.center_of_mass, link_inertia_kgm2=props.inertia,
                   params=params)
    t1 = time.perf_counter()  # the records' derived datasets count as recording time
    record = rec.to_record(info)
    t2 = time.perf_counter()
    if every is not None:
        record = dataclasses.replace(record, every_step=every.to_record(info))
    if flex is not None:
        record = dataclasses.replace(record, flexible=flex.to_record())
    t3 = time.perf_counter()
    r.timing["record"] += t2 - t1
    r.timing["every_step"] += t3 - t2
    return RunResult(record, state["done"], t3 - t0, dict(r.timing))
