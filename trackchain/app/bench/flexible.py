"""Flexible links: rigid against links 45-55 and all 84 flexible, the interface nodes, the
basis, the half step."""

from __future__ import annotations

import json

from trackchain.app.bench.common import timed_run
from trackchain.params import load_params


def bench_flexible(t_end: float) -> dict:
    """Rigid, links 45-55 flexible and all 84 flexible, measured in one process over the
    same ``t_end`` s from rest, and where the flexible links' time goes: interface nodes per
    bore marker (8, 16, 32) and modes per link (basis free-free: 10, with attachment modes:
    22) for links 45-55."""
    from trackchain.params import with_changes

    p = load_params()
    ffrf = {"links__model": "ffrf"}
    cases = {"rigid": p,
             "flexible_45_55": with_changes(p, **ffrf, links__flexible="45-55"),
             "flexible_all": with_changes(p, **ffrf, links__flexible="all")}
    for n in (8, 32):
        cases[f"flexible_45_55_interface_{n}"] = with_changes(
            p, **ffrf, links__flexible="45-55", links__interface_nodes=n)
    cases["flexible_45_55_free_free_basis"] = with_changes(
        p, **ffrf, links__flexible="45-55", links__basis="free-free")
    # the coupled modal response is integrated by generalized-alpha (omega h = 0.9 for mode
    # 1 at 2.5e-4 s): the half step shows what the step does to the coupled stresses
    h = p.simulation.dt / 2
    cases["flexible_45_55_half_step"] = with_changes(
        p, **ffrf, links__flexible="45-55", simulation__dt=h,
        simulation__output_dt=p.simulation.output_dt)
    out = {"t_end_s": t_end, "dt_s": p.simulation.dt,
           "default_basis": p.links.basis, "default_interface_nodes": p.links.interface_nodes,
           "runs": {}}
    for name, params in cases.items():
        out["runs"][name] = r = timed_run(params, t_end)
        n_flex = len(params.flexible_links())
        if n_flex:
            rigid = out["runs"]["rigid"]
            r["wall_ratio_to_rigid"] = round(r["wall_s"] / rigid["wall_s"], 2)
            r["flexible_links"] = n_flex
            r["modes_per_link"] = 10 + (12 if params.links.basis != "free-free" else 0)
            r["interface_nodes"] = params.links.interface_nodes
            # extra wall time per flexible link and step, ms
            r["extra_ms_per_link_step"] = round(
                1e3 * (r["wall_s"] - rigid["wall_s"]) / (n_flex * max(r["steps"], 1)), 4)
        print(name, json.dumps(r), flush=True)
    a, b = (out["runs"][k].get("link50_peak_stress_Pa", {}) for k in (
        "flexible_45_55", "flexible_45_55_half_step"))
    out["half_step_change_of_link50_peak_stress"] = {k: round(b[k] / v - 1, 4)
                                                     for k, v in a.items() if v > 0}
    full = out["runs"]["flexible_all"]
    out["all_flexible_3_5s_estimate_min"] = round(full["wall_s_per_simulated_s"] * 3.5 / 60, 1)
    return out
