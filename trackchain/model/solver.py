"""Exudyn's solver settings for the vehicle and the message a failed solve leaves.

Environment switches (diagnostics only, never needed): ``TRACKCHAIN_VERBOSE`` = Exudyn's
verbose level, ``TRACKCHAIN_SOLVER_STATS`` = 1 prints Exudyn's solver statistics.
"""

from __future__ import annotations

import os

from trackchain.params import Simulation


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
