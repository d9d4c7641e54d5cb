"""Exudyn's solver settings for the vehicle and the message a failed solve leaves.

Environment switches (diagnostics only, never needed): ``TRACKCHAIN_VERBOSE`` = Exudyn's
verbose level, ``TRACKCHAIN_SOLVER_STATS`` = 1 prints Exudyn's solver statistics.
"""

from __future__ import annotations

import math
import os
import signal
from collections.abc import Iterator
from contextlib import contextmanager

from trackchain.params import Simulation

#: the signals that end a run like a failure (records written, ``completed = false``) and the
#: exit codes of ``trackchain simulate`` for them (128 + the signal number)
STOP_SIGNALS = {"SIGINT": 130, "SIGTERM": 143}


class StopRequest:
    """The name of the first stop signal received ("SIGINT", "SIGTERM"), "" before one."""

    def __init__(self) -> None:
        self.name = ""


@contextmanager
def stop_on_signals(stop: StopRequest | None = None) -> Iterator[StopRequest]:
    """While inside, SIGINT (Ctrl-C) and SIGTERM (a scheduler's or a pool's stop) neither
    raise nor kill: they set the yielded :class:`StopRequest`, which the step loop reads at
    its next step and ends the run there, its records kept. The previous handlers come back
    on exit. Outside the main thread (a thread pool's worker) nothing is installed."""
    stop = stop or StopRequest()

    def handler(signum, _frame) -> None:
        stop.name = stop.name or signal.Signals(signum).name

    previous = {}
    try:
        for name in STOP_SIGNALS:
            sig = getattr(signal, name)
            previous[sig] = signal.signal(sig, handler)
    except ValueError:  # not the main thread
        pass
    try:
        yield stop
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


@contextmanager
def quiet_allocation_check() -> Iterator[None]:
    """Exudyn's solver warns of "a large amount of memory allocations ... solver may be
    slow" after every run whose user functions allocate each step (the loads set from Python
    every step do); the check has no switch, only a threshold, which is raised to infinity
    while inside: that one warning is silenced, nothing else."""
    import exudyn.solver as es

    old = es.solverCheckMemoryAllocationsThreshold
    es.solverCheckMemoryAllocationsThreshold = math.inf
    try:
        yield
    finally:
        es.solverCheckMemoryAllocationsThreshold = old


def simulation_settings(sim: Simulation, h: float, steps: int, newton: dict | None = None):
    """Generalized-alpha settings for ``steps`` steps of ``h`` s (Exudyn SimulationSettings).

    ``newton`` overrides ``timeIntegration.newton`` settings (benchmarks)."""
    import exudyn as exu

    ss = exu.SimulationSettings()
    ti = ss.timeIntegration
    ti.numberOfSteps = steps
    ti.endTime = steps * h
    ti.generalizedAlpha.spectralRadius = sim.spectral_radius
    ti.newton.useModifiedNewton = True
    ti.newton.relativeTolerance = sim.newton_tolerance
    for key, value in (newton or {}).items():
        setattr(ti.newton, key, value)
    ti.adaptiveStep = False
    ti.verboseMode = int(os.environ.get("TRACKCHAIN_VERBOSE", 0))
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    ss.solution.file.write = False
    ss.show.computationTime = False
    ss.show.statistics = bool(os.environ.get("TRACKCHAIN_SOLVER_STATS"))
    return ss


def solve(mbs, ss, t_reached) -> tuple[bool, str]:
    """Run Exudyn's generalized-alpha solver; (completed, message). ``t_reached()`` gives the
    time of the last state reached (s), for the message of a failure or an interruption."""
    import exudyn as exu

    try:
        with quiet_allocation_check():
            success = mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    except KeyboardInterrupt:
        return False, f"interrupted by the user (Ctrl-C) at t = {t_reached():.5f} s"
    except Exception as exc:  # Exudyn raises on solver failure
        return False, (f"solver stopped in the step from t = {t_reached():.5f} s ({exc}); "
                       "likely cause: the step is too large for the contact stiffness "
                       "(reduce dt)")
    if success is False:
        return False, (f"Newton iteration failed in the step from t = {t_reached():.5f} s; "
                       "likely cause: a contact impact too stiff for the step (reduce dt)")
    return True, "completed"
