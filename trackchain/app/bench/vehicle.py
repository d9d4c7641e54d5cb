"""The vehicle: wall seconds per simulated second, split into Exudyn's solver, the contact, the
coupling and the recording, and the step-halving check (chassis acceleration, link 50's
path, median impact peaks, every link's named-element peaks at dt and dt/2)."""

from __future__ import annotations

from trackchain.params import load_params


def bench_vehicle(t_end: float, halving_t_end: float) -> dict:
    """Wall time of a vehicle run and the step-halving comparison."""
    import numpy as np

    from trackchain.model.simulate import run
    from trackchain.postproc.run_summary import run_summary

    params = load_params()
    res = run(params, t_end=t_end, progress=False)
    s = run_summary(res.record, res.steps, res.wall_split())
    sim_t = max(s["t_end"], 1e-9)
    out = {"t_end_s": s["t_end"], "dt_s": params.simulation.dt, "steps": res.steps,
           "completed": res.completed, "wall_s": round(res.wall_s, 2),
           "contact_s": round(res.contact_s, 2),
           # reading the states from Exudyn and setting the loads
           "coupling_s": round(res.coupling_s, 2),
           "record_s": round(res.timing["record"], 2),
           # the every-step records of simulation.record_links (49-51)
           "record_every_step_s": round(res.timing["every_step"], 3),
           "record_every_step_share": round(res.timing["every_step"] / res.wall_s, 4),
           "solver_s": round(res.solver_s, 2),
           "wall_s_per_simulated_s": round(res.wall_s / sim_t, 2),
           "contact_share": round(res.contact_s / res.wall_s, 3),
           "contact_and_coupling_share": round((res.contact_s + res.coupling_s) / res.wall_s,
                                               3),
           "final_chassis_velocity_mps": s["final_chassis_velocity_mps"]}
    from trackchain.params import with_changes
    from trackchain.postproc.pipeline import every_link_named_peaks

    halving = {}
    every_link = with_changes(params, simulation__record_links="all")
    for dt in (params.simulation.dt, params.simulation.dt / 2):
        rec = run(every_link, t_end=halving_t_end, dt=dt, progress=False).record
        # the named elements' peak stresses of every link, each link's modal equations driven
        # by its every-step loads: link 50's, and the median over the links (the impacts
        # are chaotic: they converge in distribution, not link by link)
        named = every_link_named_peaks(rec.every_step)
        i50 = rec.every_step.link_index(params.track.reference_link)
        ch = rec.body_row(2)
        l50 = rec.body_row(params.track.reference_link)
        t = rec.time
        peaks = rec.contact.force_peak.max(axis=0)  # (kind, link), over every step
        sel = t > params.drive.ramp_time
        halving[f"{dt:g}"] = {
            "completed": rec.info.completed,
            "chassis_acceleration_mps2": float(np.polyfit(
                t[sel], rec.bodies.velocity[sel, ch, 0], 1)[0]),
            "link50_position_m": rec.bodies.position[:, l50].tolist()[::100],
            # impact peaks converge in distribution, not link by link (the impacts are
            # chaotic): the median over the links that met each kind
            "median_link_peak_contact_force_N": {
                k: float(np.median(peaks[j][peaks[j] > 0])) if (peaks[j] > 0).any() else 0.0
                for j, k in enumerate(rec.kinds)},
            "link50_peak_stress_Pa": {name: {k: float(v[i50]) for k, v in e.items()}
                                      for name, e in named.items()},
            "median_link_peak_stress_Pa": {name: {k: float(np.median(v)) for k, v in e.items()}
                                           for name, e in named.items()},
        }
    a, b = list(halving.values())
    diff = np.abs(np.array(a["link50_position_m"]) - np.array(b["link50_position_m"])).max()
    out["step_halving"] = {"t_end_s": halving_t_end, "runs": halving,
                           "link50_max_difference_m": float(diff),
                           "acceleration_difference_mps2": abs(
                               a["chassis_acceleration_mps2"] - b["chassis_acceleration_mps2"]),
                           **{f"{key.replace('_Pa', '')}_change": {
                               name: {kind: b[key][name][kind] / v - 1 for kind, v in e.items()}
                               for name, e in a[key].items()}
                              for key in ("link50_peak_stress_Pa",
                                          "median_link_peak_stress_Pa")}}
    return out
