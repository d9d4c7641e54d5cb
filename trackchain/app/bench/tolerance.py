"""Newton's relative tolerance: wall time and the changes of speed, path and median peaks
against the tightest, beside the round-off floor of perturbed runs."""

from __future__ import annotations

from collections.abc import Sequence

from trackchain.app.bench.common import changes, median_peaks
from trackchain.params import load_params


def bench_tolerance(t_end: float, tolerances: Sequence[float] = (1e-7, 1e-6, 1e-5, 1e-4)
                    ) -> dict:
    """Newton's relative tolerance against the accuracy bounds (the speed issue: chassis speed
    within 0.5 %, link 50's path within 1 mm, median impact peaks per kind within 5 %), each
    against the run at the tightest tolerance, and the wall time of each; over ``t_end`` s,
    short enough that round-off has not yet grown into a different chaotic realisation (the
    step-halving window). The loosest tolerance within every bound is reported."""

    from trackchain.model.simulate import run
    from trackchain.params import with_changes
    from trackchain.postproc.run_summary import joint_residual

    base = with_changes(load_params(), simulation__record_links="")
    runs = {}
    for tol in sorted(tolerances):
        res = run(with_changes(base, simulation__newton_tolerance=tol), t_end=t_end,
                  progress=False)
        rec = res.record
        runs[tol] = {"wall_s": res.wall_s, "solver_s": res.solver_s,
                     "completed": res.completed,
                     "speed": float(rec.bodies.velocity[-1, rec.body_row(2), 0]),
                     "path": rec.bodies.position[:, rec.body_row(50)],
                     "residual_m": float(joint_residual(rec).max()),
                     "median_peak_N": median_peaks(rec)}
    ref = runs[min(runs)]
    out = {"t_end_s": t_end, "reference_tolerance": min(runs), "runs": {}}
    # the round-off floor: the reference tolerance, every body shifted by 1e-9 m (seeds 1, 2)
    from trackchain.model.simulate import Perturbation

    spread = []
    for seed in (1, 2):
        rec = run(with_changes(base, simulation__newton_tolerance=min(runs)), t_end=t_end,
                  progress=False, perturbation=Perturbation(seed, 1e-9)).record
        change = changes(rec.info.completed,
                          float(rec.bodies.velocity[-1, rec.body_row(2), 0]),
                          rec.bodies.position[:, rec.body_row(50)], median_peaks(rec),
                          ref["speed"], ref["path"], ref["median_peak_N"])
        del change["within_bounds"]
        spread.append(change)
    out["roundoff_spread"] = spread
    within = []
    for tol, r in runs.items():
        change = changes(r["completed"], r["speed"], r["path"], r["median_peak_N"],
                          ref["speed"], ref["path"], ref["median_peak_N"])
        if change["within_bounds"]:
            within.append(tol)
        out["runs"][f"{tol:g}"] = {
            "wall_s_per_simulated_s": round(r["wall_s"] / t_end, 3),
            "solver_s_per_simulated_s": round(r["solver_s"] / t_end, 3),
            **change, "joint_residual_m": r["residual_m"]}
    out["loosest_within_bounds"] = max(within) if within else None
    return out
