"""The lagged and the implicit contact coupling at several steps, against the lagged run at
half the step; optionally the whole run."""

from __future__ import annotations

from trackchain.app.bench.common import against, median_peaks
from trackchain.params import load_params


def _coupling_run(params, t_end: float, dt: float) -> dict:
    """One forward run of ``t_end`` s at step ``dt``: wall time by part per simulated second,
    Newton's work, and the quantities the accuracy bounds compare."""
    import numpy as np

    from trackchain.model.simulate import run
    from trackchain.postproc.ranking import contact_ranking

    res = run(params, t_end=t_end, dt=dt, progress=False)
    rec, w = res.record, res.wall_split()
    t = rec.time
    sel = t > params.simulation.settle_time + params.drive.ramp_time
    ch = rec.body_row(2)
    out = {"completed": res.completed, "message": res.message,
           **{f"{k[:-2]}_s_per_simulated_s": round(v / t_end, 3)
              for k, v in w.items() if k.endswith("_s")},
           "newton_iterations_per_step": round(res.newton_iterations / max(res.steps, 1), 2),
           "jacobians_per_100_steps": round(100 * res.jacobians / max(res.steps, 1), 1),
           "chassis_speed_mps": float(rec.bodies.velocity[-1, ch, 0]),
           "chassis_acceleration_mps2": float(np.polyfit(t[sel], rec.bodies.velocity[sel, ch, 0],
                                                         1)[0]) if sel.sum() > 2 else 0.0,
           "median_peak_N": median_peaks(rec),
           "contact_ranking": contact_ranking(rec.contact.force_peak, rec.kinds)}
    return out, rec.bodies.position[:, rec.body_row(params.track.reference_link)]


def bench_coupling(t_end: float, full_t_end: float = 0.0) -> dict:
    """The contact coupling, lagged against implicit (``simulation.contact_coupling``), over
    the step-halving window ``t_end``: lagged at h = 2.5e-4 s (the default) and 5e-4 s,
    implicit at 5e-4 s, 2.5e-4 s and 1e-3 s, each run's wall time, Newton's work and its
    changes against the lagged run at 1.25e-4 s (the finest; both schemes converge to it),
    and each scheme's own step halving. ``full_t_end`` > 0: also the whole run, lagged at
    2.5e-4 s against implicit at 5e-4 s (speed, ranking, wall time)."""
    from trackchain.params import with_changes

    base = with_changes(load_params(), simulation__record_links="")
    cases = [("lagged", 1.25e-4), ("lagged", 2.5e-4), ("implicit", 5e-4), ("lagged", 5e-4),
             ("implicit", 2.5e-4), ("implicit", 1e-3)]
    runs, paths = {}, {}
    for coupling, dt in cases:
        p = with_changes(base, simulation__contact_coupling=coupling)
        key = f"{coupling} {dt:g}"
        runs[key], paths[key] = _coupling_run(p, t_end, dt)
        print(key, {k: v for k, v in runs[key].items() if "per_simulated" in k
                    or k.startswith("newton")}, flush=True)
    ref = "lagged 0.000125"
    for key in runs:
        if key != ref:
            runs[key]["against_finest"] = against(runs[key], paths[key], runs[ref], paths[ref])
    halving = {c: against(runs[f"{c} 0.0005"], paths[f"{c} 0.0005"], runs[f"{c} 0.00025"],
                           paths[f"{c} 0.00025"]) for c in ("lagged", "implicit")}
    out = {"t_end_s": t_end, "reference": ref, "runs": runs,
           "step_halving_5e-4_against_2.5e-4": halving}
    if full_t_end > 0:
        full = {}
        for coupling, dt in (("lagged", 2.5e-4), ("implicit", 5e-4)):
            p = with_changes(base, simulation__contact_coupling=coupling)
            full[f"{coupling} {dt:g}"], _ = _coupling_run(p, full_t_end, dt)
        out["full_run"] = {"t_end_s": full_t_end, "runs": full}
    return out
