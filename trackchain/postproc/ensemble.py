"""Chaotic numbers as distributions (docs/link-stress.md section 19): one run's values over
its 84 links, and an ensemble of runs that differ by a perturbation of the initial state
below the solver's resolution (:class:`trackchain.model.simulate.Perturbation`). Free of
Exudyn.

A run's member values (:func:`member_values`): for every link the named elements' peak
stresses, dynamic (corrected route) and static (sigma_qs), from every-step loads, and their
fatigue damage; the contact ranking; the chassis speed. :func:`ensemble_summary` pools the
completed runs: per quantity the per-run values, their median and range over the runs, and
the pooled distribution over runs and links; a failed run is listed and left out.
"""

from __future__ import annotations

import numpy as np

from trackchain.fe_link.stress import paper_measure
from trackchain.io.schema import RunRecord
from trackchain.postproc import link_stress as ls
from trackchain.postproc.every_link import expand, named_histories, spread
from trackchain.postproc.kernels import element_peaks_and_damage
from trackchain.topology import CHASSIS


def named_results(model: ls.LinkStressModel, c: np.ndarray, dt: float, load: str,
                  picks: dict[str, int], sn=None) -> dict:
    """The named elements' peaks of the paper's measure (P,) Pa, dynamic (corrected) and
    static (sigma_qs), and with an S-N curve their Miner damage (P,), from the load
    components c (n_t, 39) (:func:`every_link.named_histories`, as
    :func:`every_link.link_results`)."""
    _, dyn, sta = named_histories(model, c, dt, load, picks)
    out = {"dynamic": np.array([paper_measure(k)(dyn[:, j]).max() for j, k in
                                enumerate(picks)]),
           "static": np.array([paper_measure(k)(sta[:, j]).max() for j, k in
                               enumerate(picks)])}
    if sn is not None:
        for kind, s in (("damage_dynamic", dyn), ("damage_static", sta)):
            rows = np.ascontiguousarray(s.reshape(len(s), -1).T)
            out[kind] = element_peaks_and_damage(rows, sn)[1][:, 0]
    return out


def member_values(rec: RunRecord, model: ls.LinkStressModel, picks: dict[str, int],
                  fatigue: bool = True) -> dict:
    """A run's values for the ensemble (JSON-ready): per named element and every link
    (``links`` order) the dynamic and static peaks (Pa), their ratio and, with
    ``fatigue``, the damage; the contact ranking; the final chassis speed."""
    from trackchain.postproc.ranking import contact_ranking

    loads = rec.every_step_loads
    dt = float(loads.time[1] - loads.time[0])
    per = [named_results(model, expand(loads.components[li].T), dt, "held", picks,
                         rec.params.fatigue if fatigue else None)
           for li in range(len(loads.link_number))]
    named = {}
    for j, name in enumerate(picks):
        d = np.array([p["dynamic"][j] for p in per])
        s = np.array([p["static"][j] for p in per])
        named[name] = {"dynamic_Pa": d.tolist(), "static_Pa": s.tolist(),
                       "ratio": (d / s).tolist()}
        if fatigue:
            named[name]["damage_dynamic"] = [float(p["damage_dynamic"][j]) for p in per]
            named[name]["damage_static"] = [float(p["damage_static"][j]) for p in per]
    chassis = rec.body_row(CHASSIS)
    return {"links": [int(k) for k in loads.link_number], "named": named,
            "ranking": contact_ranking(rec.contact.force_peak, rec.kinds,
                                       link_numbers=rec.contact.link_number,
                                       reference_link=rec.params.track.reference_link),
            "chassis_speed_mps": float(rec.bodies.velocity[-1, chassis, 0]),
            "duration_s": float(loads.time[-1] - loads.time[0])}


QUANTITIES = ("dynamic_Pa", "static_Pa", "ratio", "damage_dynamic")


def ensemble_summary(members: list[dict], reference_link: int = 50) -> dict:
    """The ensemble's statistics from its members ({"seed", "completed", "message",
    "wall_s", "values": :func:`member_values` or None}): the runs used and failed; per named
    element and quantity the per-run median over the links and the reference link's value,
    their spread over the runs, and the pooled spread over runs and links; the verdict
    counts (static below dynamic: in how many runs at the reference link and in what share
    of all links); the ranking's largest wheel kind per run."""
    used = [m for m in members if m.get("completed") and m.get("values")]
    failed = [{"seed": m["seed"], "message": m.get("message", "")} for m in members
              if m not in used]
    out = {"runs": len(members), "used": len(used), "seeds": [m["seed"] for m in used],
           "failed": failed, "wall_s": [round(float(m.get("wall_s", 0.0)), 1)
                                        for m in members], "named": {}}
    if not used:
        return out
    links = used[0]["values"]["links"]
    ref = links.index(reference_link) if reference_link in links else None
    out["reference_link"] = reference_link if ref is not None else None
    for name in used[0]["values"]["named"]:
        q = {}
        for quantity in QUANTITIES:
            if quantity not in used[0]["values"]["named"][name]:
                continue
            arr = np.array([m["values"]["named"][name][quantity] for m in used])  # (R, L)
            q[quantity] = {"per_run_median_over_links": np.median(arr, 1).tolist(),
                           "median_over_links": spread(np.median(arr, 1)),
                           "pooled": spread(arr.ravel())}
            if ref is not None:
                q[quantity]["per_run_reference_link"] = arr[:, ref].tolist()
                q[quantity]["reference_link"] = spread(arr[:, ref])
        ratio = np.array([m["values"]["named"][name]["ratio"] for m in used])
        q["static_not_conservative"] = {
            "runs_at_reference_link": int(np.sum(ratio[:, ref] > 1)) if ref is not None
            else None, "of_runs": len(used),
            "share_of_links_pooled": float(np.mean(ratio > 1)),
            "share_of_links_per_run": np.mean(ratio > 1, 1).tolist()}
        out["named"][name] = q
    out["largest_wheel_kind_per_run"] = [
        max(m["values"]["ranking"]["largest_wheel_kind"].items(), key=lambda kv: kv[1])[0]
        for m in used]
    forces = {}
    for kind in (k for k in ("sprocket", "idler", "rollers", "ground")
                 if all(k in m["values"]["ranking"].get("per_kind", {}) for m in used)):
        per_run = [m["values"]["ranking"]["per_kind"][kind]["median_N"] for m in used]
        own = [m["values"]["ranking"].get("reference_link", {}).get("peak_N", {}).get(kind)
               for m in used]
        forces[kind] = {"per_run_median_over_links_N": per_run,
                        "median_over_links_N": spread(per_run)}
        if all(x is not None for x in own):
            forces[kind]["per_run_reference_link_N"] = own
            forces[kind]["reference_link_N"] = spread(own)
    out["contact_peak_force"] = forces
    speed = [m["values"]["chassis_speed_mps"] for m in used]
    out["chassis_speed_mps"] = {"per_run": speed, **spread(speed)}
    return out


def median_convergence(members: list[dict], sizes=(4, 8, 16), quantity: str = "ratio",
                       reference_link: int = 50) -> dict:
    """How the ensemble's medians move with its size: for each size n (of the completed
    runs, in seed order) the median over the first n runs of the per-run median over the
    links and of the reference link's value, per named element, and the largest relative
    change against the largest ensemble."""
    used = [m for m in members if m.get("completed") and m.get("values")]
    out = {"sizes": [n for n in sizes if n <= len(used)], "named": {}}
    links = used[0]["values"]["links"] if used else []
    ref = links.index(reference_link) if reference_link in links else None
    for name in (used[0]["values"]["named"] if used else {}):
        arr = np.array([m["values"]["named"][name][quantity] for m in used])
        rows = {}
        for n in out["sizes"]:
            rows[n] = {"median_of_link_medians": float(np.median(np.median(arr[:n], 1))),
                       "pooled_median": float(np.median(arr[:n])),
                       "reference_link_median": float(np.median(arr[:n, ref]))
                       if ref is not None else None}
        last = rows[out["sizes"][-1]] if out["sizes"] else None
        for r in rows.values():
            r["change_vs_largest"] = {k: (v / last[k] - 1) if v is not None else None
                                      for k, v in r.items() if k != "change_vs_largest"}
        out["named"][name] = rows
    return out
