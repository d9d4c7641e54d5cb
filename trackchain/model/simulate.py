"""Time integration of the vehicle: the step loop that couples Exudyn's solver, the contact
model (:mod:`trackchain.model.coupling`) and the recorder (:mod:`trackchain.model.recorder`).

Exudyn calls the pre-step function with the END time of the coming step while the state is
still at its start: the step counter, not that time, labels the records, and the sprocket
drive is prescribed for the end of the step it acts in.
"""

from __future__ import annotations

import time
import uuid
from dataclasses import dataclass

import numpy as np

import trackchain
from trackchain.io.schema import RunInfo, RunRecord
from trackchain.model.assembly import exudyn_version, set_drive
from trackchain.model.coupling import Runner
from trackchain.model.recorder import Recorder
from trackchain.model.solver import simulation_settings, solve
from trackchain.params import Params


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


def run(params: Params, t_end: float | None = None, dt: float | None = None,
        progress: bool = True, runner: Runner | None = None,
        newton: dict | None = None) -> RunResult:
    """Simulate ``params`` (default: its [simulation] t_end and dt) and record every output
    step, from t = 0 to t_end. Never raises for a failed or interrupted integration: the
    record's ``completed`` is False, its ``message`` says when and why, and it holds the
    records up to then. ``newton`` overrides Exudyn's Newton settings (benchmarks)."""
    sim = params.simulation
    t_end = sim.t_end if t_end is None else t_end
    h = sim.dt if dt is None else dt
    r = runner or Runner(params)
    rec = Recorder(r)
    steps = int(round(t_end / h))
    out_every = max(1, int(round(sim.output_dt / h)))
    state = {"step": 0, "fail": ""}
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=steps, unit="step", desc="simulate", mininterval=1.0)

    def take_record(k: int) -> None:
        t0 = time.perf_counter()
        rec.record(k * h, r.applied, r.peak)  # the loads of the step that ended at it
        r.peak[:] = 0.0
        r.timing["record"] += time.perf_counter() - t0

    def pre_step(mbs_, t_next: float) -> bool:
        k = state["step"]  # the state is at k h; the step ends at t_next = (k + 1) h
        try:
            t0 = time.perf_counter()
            s = r.body_states(h)  # predicted to the step's end; finite iff the state is
            r.timing["state"] += time.perf_counter() - t0
            if not (np.all(np.isfinite(s.R)) and np.all(np.isfinite(s.v))):
                state["fail"] = (f"state not finite at t = {k * h:.5f} s (step {k}); likely "
                                 "cause: contact penetration too deep for the step size "
                                 "(reduce dt)")
                return False
            if k % out_every == 0:
                take_record(k)
            set_drive(r.veh, t_next)  # the drive constraint holds at the step's end
            r.apply_contact(s, h)
        except KeyboardInterrupt:
            state["fail"] = f"interrupted by the user (Ctrl-C) at t = {k * h:.5f} s"
            return False
        state["step"] = k + 1
        if bar is not None and k % 200 == 0:
            bar.update(min(200, steps - bar.n))
        return True

    r.mbs.SetPreStepUserFunction(pre_step)
    ss = simulation_settings(sim, h, steps, newton)
    t0 = time.perf_counter()
    ok, message = solve(r.mbs, ss, lambda: state["step"] * h)
    if state["fail"]:
        ok, message = False, state["fail"]
    if ok and state["step"] == steps and steps % out_every == 0:
        take_record(steps)  # the final state, t_end
    wall = time.perf_counter() - t0
    if bar is not None:
        bar.close()
    props = r.veh.link_props
    info = RunInfo(run_id=uuid.uuid4().hex, completed=ok, message=message,
                   trackchain_version=trackchain.__version__, exudyn_version=exudyn_version(),
                   links="rigid", dt=h, output_dt=out_every * h, link_mass_kg=props.mass,
                   link_center_of_mass_m=props.center_of_mass, link_inertia_kgm2=props.inertia,
                   params=params)
    return RunResult(rec.to_record(info), state["step"], wall, dict(r.timing))
