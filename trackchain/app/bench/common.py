"""What the studies share: a timed vehicle run, the median per-link peaks, the changes of a run
against a reference, the final configuration every quoted figure used."""

from __future__ import annotations

from trackchain.params import load_params


def timed_run(params, t_end: float) -> dict:
    """One vehicle run of ``t_end`` s: wall seconds and their parts."""
    from trackchain.model.simulate import run

    res = run(params, t_end=t_end, progress=False)
    w = res.wall_split()
    out = {"completed": res.completed, "steps": res.steps,
           **{k: round(v, 3) for k, v in w.items()},
           "wall_s_per_simulated_s": round(w["wall_s"] / t_end, 2)}
    fx = res.record.flexible
    link = params.track.reference_link
    if fx is not None and link in fx.link_number.tolist():
        from trackchain.fe_link.stress import paper_measure

        s = fx.stress_named[:, fx.link_number.tolist().index(link)].astype(float)
        # the setting's effect on the results: link 50's peak named-element stresses
        out["link50_peak_stress_Pa"] = {str(n): float(paper_measure(str(n))(s[:, j]).max())
                                        for j, n in enumerate(fx.pick_names)}
    return out


def median_peaks(rec) -> dict:
    """Per contact kind met, the median over the links that met it of each link's largest
    force over every step (N): impact peaks converge in distribution, not link by link."""
    import numpy as np

    peaks = rec.contact.force_peak.max(axis=0)
    return {k: float(np.median(peaks[j][peaks[j] > 0])) for j, k in enumerate(rec.kinds)
            if (peaks[j] > 0).any()}


def changes(completed: bool, speed: float, path, medians: dict, ref_speed: float, ref_path,
             ref_medians: dict) -> dict:
    """A run's changes against a reference run by the speed issue's bounds (chassis speed
    within 0.5 %, link 50's path within 1 mm, median per-link peaks per kind within 5 %)."""
    import numpy as np

    dv = abs(speed / ref_speed - 1)
    dp = float(np.abs(path - ref_path).max()) if len(path) == len(ref_path) else float("nan")
    dk = {k: medians.get(k, 0.0) / v - 1 for k, v in ref_medians.items()}
    return {"chassis_speed_change": dv, "link50_path_max_difference_m": dp,
            "median_peak_change": dk,
            "within_bounds": bool(completed and dv <= 0.005 and dp <= 1e-3
                                  and max(map(abs, dk.values())) <= 0.05)}


def against(run_: dict, path, ref: dict, ref_path) -> dict:
    """``run_``'s :func:`changes` against ``ref`` (both :func:`_coupling_run`'s)."""
    return changes(run_["completed"], run_["chassis_speed_mps"], path, run_["median_peak_N"],
                    ref["chassis_speed_mps"], ref_path, ref["median_peak_N"])


def final_configuration(data: dict) -> dict:
    """The settings of the packaged parameter set that every quoted vehicle figure used,
    with the whole forward run's figure measured under them (from ``data``'s coupling
    study, when present)."""
    sim = load_params().simulation
    out = {"contact_backend": sim.contact_backend, "contact_coupling": sim.contact_coupling,
           "newton_tolerance": sim.newton_tolerance, "dt_s": sim.dt,
           "spectral_radius": sim.spectral_radius}
    full = data.get("coupling", {}).get("full_run", {})
    run_ = full.get("runs", {}).get(f"{sim.contact_coupling} {sim.dt:g}")
    if run_ is not None:
        out["whole_run"] = {"t_end_s": full["t_end_s"],
                            **{k: v for k, v in run_.items() if "per_simulated" in k
                               or k.startswith(("newton", "jacobians", "chassis"))}}
    return out
