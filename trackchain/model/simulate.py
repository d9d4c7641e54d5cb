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
from trackchain.model.recorder import FlexibleRecorder, LoadRecorder, Recorder
from trackchain.model.solver import StopRequest, simulation_settings, solve, stop_on_signals
from trackchain.params import Params, with_changes

# Exudyn's modified Newton with bushing pins: a new Jacobian when an iteration contracts the
# residual by less than 5 times (Exudyn's default 2 times). Exudyn otherwise keeps one
# Jacobian for about 60 steps and needs 5.9 iterations a step; so 4.6 iterations and 4.3
# Jacobians a 100 steps, 15-25 % less solver time (docs/benchmarks.md "Compliant pins").
# Each step still converges to simulation.newton_tolerance: the path, not the state, changes.
BUSHING_NEWTON = {"modifiedNewtonContractivity": 0.2}


@dataclass
class RunResult:
    """A run: its record, how it ended, the steps done and the wall time (s) by part."""

    record: RunRecord
    steps: int
    wall_s: float
    timing: dict[str, float]  # wall s in the pre-step work: state, contact, loads, record
    # Exudyn's Newton statistics: iterations and Jacobian computations over the run
    newton_iterations: int = 0
    jacobians: int = 0
    interrupted: str = ""  # the stop signal that ended the run ("SIGINT", "SIGTERM") or ""

    @property
    def completed(self) -> bool:
        return self.record.info.completed

    @property
    def message(self) -> str:
        return self.record.info.message

    @property
    def contact_s(self) -> float:
        """Wall seconds of the contact evaluation (all links at once; with the implicit
        coupling also its Jacobians, linearisation, the links' objects set and the settling
        of the applied forces)."""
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


@dataclass(frozen=True)
class Perturbation:
    """A perturbation of the initial state below the solver's resolution, reproducible from
    ``seed``: every moving body's initial position shifted by one and the same vector of norm
    ``size`` m, its direction drawn from ``numpy.random.default_rng(seed)``.

    The same shift for every body keeps every constraint exactly satisfied (the joints
    connect bodies that all move by it; the drives act on velocities) and changes no wheel
    or side-stop contact; only the grousers' ground penetration changes, by the shift's
    vertical part. The default 1e-9 m is below what the integration resolves: Newton stops
    at a relative residual of ``simulation.newton_tolerance`` (1e-7), which leaves the link
    pins mismatched by about 3e-9 m at every step. ``seed`` 0 or ``size`` 0 is no
    perturbation: :func:`run` is then the unperturbed run, bit for bit."""

    seed: int
    size: float = 1e-9

    @property
    def null(self) -> bool:
        return self.seed == 0 or self.size == 0

    def vector(self) -> np.ndarray:
        """The shift (3,) m, global frame (zero for the null perturbation)."""
        if self.null:
            return np.zeros(3)
        d = np.random.default_rng(self.seed).standard_normal(3)
        return self.size * d / np.linalg.norm(d)


def perturb_initial_state(r: Runner, perturbation: Perturbation) -> np.ndarray:
    """Shift the initial positions of every moving body of ``r`` (not yet simulated) by
    ``perturbation.vector()`` in Exudyn's initial configuration; returns the shift (3,) m.
    The null perturbation leaves the system untouched."""
    shift = perturbation.vector()
    if not perturbation.null:
        import exudyn as exu

        sd, initial = r.mbs.systemData, exu.ConfigurationType.Initial
        q0 = sd.GetODE2Coordinates(initial)
        q0[r.coord[:, :3]] += shift  # the positions (displacements from the reference)
        sd.SetODE2Coordinates(q0, initial)
    return shift


def begin_step(r: Runner, k: int, h: float, t_next: float, take_record) -> str:
    """The pre-step work of the step from k h to ``t_next`` s (Exudyn's pre-step function,
    the state still at k h): the state read once, the record of it taken
    (``take_record(k, coords)``), the drive set for the step's end and the contact forces
    set for the step. Returns "" or, for a state that is not finite, the failure's message."""
    t0 = time.perf_counter()
    coords = r.current_coordinates()  # read once a step, for the contact and records
    s = r.body_states(h, coords)  # predicted to the step's end; finite iff the state is
    r.timing["state"] += time.perf_counter() - t0
    if not (np.all(np.isfinite(s.R)) and np.all(np.isfinite(s.v))):
        return (f"state not finite at t = {k * h:.5f} s (step {k}); likely cause: contact "
                "penetration too deep for the step size (reduce dt)")
    r.settle_applied(coords)  # implicit coupling: the forces that acted at k h
    take_record(k, coords)
    set_drive(r.veh, t_next)  # the drive constraint holds at the step's end
    r.apply_contact(s, h, coords)
    return ""


def run(params: Params, t_end: float | None = None, dt: float | None = None,
        progress: bool = True, runner: Runner | None = None,
        newton: dict | None = None, perturbation: Perturbation | None = None) -> RunResult:
    """Simulate ``params`` (``t_end``, ``dt`` override its [simulation] values, validated the
    same way) and record every ``simulation.output_dt``, from t = 0 to t_end. Never raises for
    a failed or interrupted integration: the record's ``completed`` is False, its ``message``
    says when and why, and it holds the records up to then. ``newton`` overrides Exudyn's
    Newton settings (benchmarks); ``perturbation`` shifts the initial state below the
    solver's resolution (:class:`Perturbation`; ensembles of chaotic runs)."""
    changes = {k: v for k, v in (("simulation__t_end", t_end), ("simulation__dt", dt))
               if v is not None}
    params = with_changes(params, **changes) if changes else params
    sim = params.simulation
    h = sim.dt
    steps = round(sim.t_end / h)
    out_every = round(sim.output_dt / h)  # whole multiples (Simulation validates them)
    r = runner or Runner(params)
    if perturbation is not None:
        perturb_initial_state(r, perturbation)
    rec = Recorder(r)
    props = r.veh.link_props
    info = RunInfo(run_id=uuid.uuid4().hex, completed=False, message="",
                   trackchain_version=trackchain.__version__, exudyn_version=exudyn_version(),
                   links=r.veh.links_model, dt=h, output_dt=sim.output_dt, link_mass_kg=props.mass,
                   link_center_of_mass_m=props.center_of_mass, link_inertia_kgm2=props.inertia,
                   params=params)
    loads = LoadRecorder(r, info, steps)  # every link's load components, every step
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
        loads.record(k * h, coords, r.applied)
        if flex is not None:
            flex.record(k * h)
        r.timing["record"] += t1 - t0
        r.timing["every_step"] += time.perf_counter() - t1

    stop = StopRequest()  # set by SIGINT / SIGTERM while the solver runs

    def pre_step(mbs_, t_next: float) -> bool:
        k = state["done"]  # the state is at k h; the step ends at t_next = (k + 1) h
        if stop.name:  # a stop signal: end here, like a failure
            state["fail"] = f"interrupted ({stop.name}) at t = {k * h:.5f} s"
            return False
        try:
            state["fail"] = begin_step(r, k, h, t_next, take_record)
            if state["fail"]:
                return False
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
    if newton is None and params.pins.bushing:
        newton = BUSHING_NEWTON
    ss = simulation_settings(sim, h, steps, newton)
    t0 = time.perf_counter()
    with stop_on_signals(stop):
        ok, message = solve(r.mbs, ss, lambda: state["done"] * h)
    if state["fail"]:
        ok, message = False, state["fail"]
    ok = ok and state["done"] == steps
    if ok:
        coords = r.current_coordinates()
        r.settle_applied(coords)
        take_record(steps, coords)  # the final state, at t_end
    if bar is not None:
        bar.update(state["done"] - bar.n)
        bar.close()
    info = dataclasses.replace(info, completed=ok, message=message)
    t1 = time.perf_counter()  # the records' derived datasets count as recording time
    record = rec.to_record(info)
    t2 = time.perf_counter()
    if every is not None:
        record = dataclasses.replace(record, every_step=every.to_record(info))
    if flex is not None:
        record = dataclasses.replace(record, flexible=flex.to_record())
    record = dataclasses.replace(record, every_step_loads=loads.to_record(),
                                 every_step_patches=loads.patch_record())
    t3 = time.perf_counter()
    r.timing["record"] += t2 - t1
    r.timing["every_step"] += t3 - t2
    solver = r.mbs.sys.get("dynamicSolver")  # Exudyn keeps the solver it ran
    it = getattr(solver, "it", None)
    return RunResult(record, state["done"], t3 - t0, dict(r.timing),
                     int(getattr(it, "newtonStepsCount", 0)),
                     int(getattr(it, "newtonJacobiCount", 0)), stop.name)
