"""Benchmarks: wall times written to a JSON file (quoted in docs/benchmarks.md), never asserted.

fe_link: per mesh resolution, the wall seconds of meshing, of assembling K and M, and of
the free-free modal analysis for 20 elastic modes (consistent mass).
vehicle: wall seconds per simulated second of the full vehicle, split into Exudyn's solver,
the contact evaluation, the coupling (reading states, setting loads) and the recording, and
a step-halving check of the lagged contact forces (the chassis acceleration, link 50's path
and the median impact peaks at dt and dt/2).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from trackchain.cli import HelpFormatter
from trackchain.fe_link import assembly, hex8, modal
from trackchain.fe_link.link import mass_properties
from trackchain.fe_link.mesh import build_link_mesh
from trackchain.io.files import write_json
from trackchain.params import MESH_NAMES, load_params


def bench_fe_link(mesh_names: Sequence[str], n_modes: int, repeat: int = 1) -> dict:
    """Best-of-``repeat`` wall seconds of meshing, assembly and modes per resolution."""
    link = load_params().link
    out = {}
    for name in mesh_names:
        res = link.mesh.get(name)
        best: dict[str, float] = {}
        for _ in range(repeat):
            t0 = time.perf_counter()
            mesh = build_link_mesh(link.geometry, res)
            t1 = time.perf_counter()
            rho = mass_properties(mesh, link.mass).density
            D = hex8.elasticity_matrix(link.material.youngs_modulus, link.material.poisson_ratio)
            t2 = time.perf_counter()
            K = assembly.stiffness_matrix(mesh.nodes, mesh.hexes, D, link.mesh.formulation)
            M = assembly.mass_matrix(mesh.nodes, mesh.hexes, rho)
            t3 = time.perf_counter()
            modal.free_modes(K, M, n_modes)
            t4 = time.perf_counter()
            for key, dt in (("mesh_s", t1 - t0), ("assembly_s", t3 - t2),
                            (f"modes{n_modes}_s", t4 - t3)):
                best[key] = min(best.get(key, float("inf")), dt)
        out[name] = {"n_nodes": mesh.n_nodes, "n_elements": mesh.n_elements,
                     "n_dof": 3 * mesh.n_nodes, **{k: round(v, 4) for k, v in best.items()}}
    return out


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


def bench_postproc(n_steps: int = 3500, n_links: int = 84, n_modes: int = 10) -> dict:
    """Duhamel: the exact recurrence for all links x modes x steps, and Simpson for one link's
    modes (its O(n^2) cost scaled to all links); element stresses of all links and steps."""
    import numpy as np

    from trackchain.fe_link.link import analyse_link, link_stress_modes
    from trackchain.postproc.modal_response import duhamel_recursive, duhamel_simpson

    rng = np.random.default_rng(0)
    a = analyse_link(load_params().link, "paper", n_modes)
    w, z = a.modes.omega, np.full(n_modes, 0.002)
    dt = 1e-3
    Q = rng.normal(size=(n_steps, n_links, n_modes))
    t0 = time.perf_counter()
    duhamel_recursive(dt, Q, w, z)
    t_fast = time.perf_counter() - t0
    t = np.arange(n_steps) * dt
    t0 = time.perf_counter()
    duhamel_simpson(t, Q[:, 0], w, z)
    t_simpson_one = time.perf_counter() - t0
    sm = link_stress_modes(a.fe, a.modes)
    t0 = time.perf_counter()
    flat = sm.reshape(n_modes, -1)
    for li in range(n_links):
        (Q[:, li] @ flat).reshape(n_steps, -1, 6)
    t_stress = time.perf_counter() - t0
    return {"n_steps": n_steps, "n_links": n_links, "n_modes": n_modes,
            "duhamel_recursive_all_s": round(t_fast, 3),
            "duhamel_simpson_one_link_s": round(t_simpson_one, 3),
            "duhamel_simpson_all_links_estimated_s": round(t_simpson_one * n_links, 1),
            "speed_ratio_recursive_over_simpson": round(t_simpson_one * n_links / t_fast, 1),
            "element_stresses_all_links_s": round(t_stress, 2),
            "n_elements": int(sm.shape[1])}


def _timed_run(params, t_end: float) -> dict:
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


def bench_floor(t_end: float, repeat: int = 2) -> dict:
    """The floor of a step, in wall seconds per simulated second, alternating A/B ``repeat``
    times (best of each): (a) the full vehicle; (b) the same Exudyn system with the contact
    forces frozen at zero (the vehicle falls freely: Exudyn's own cost of the joints and
    bodies, with the drive, the state reading and the recording); (c) the contact evaluation
    alone, on the states (a) evaluated, replayed. No every-step records."""
    from trackchain.model.contact import ContactForces
    from trackchain.model.coupling import Runner, _zero_forces
    from trackchain.model.simulate import run
    from trackchain.params import with_changes

    p = with_changes(load_params(), simulation__record_links="")
    best = {"a": float("inf"), "b": float("inf"), "c": float("inf")}
    split = {}
    for _ in range(repeat):
        r = Runner(p)
        seen: list[tuple] = []
        evaluate = r.contact.evaluate

        def keep(links, wheels, dt=0.0, _eval=evaluate, _seen=seen) -> ContactForces:
            _seen.append((links, wheels, dt))
            return _eval(links, wheels, dt)

        r.contact.evaluate = keep
        res = run(p, t_end=t_end, progress=False, runner=r)
        if res.wall_s < best["a"]:
            best["a"], split = res.wall_s, res.wall_split()
        r0 = Runner(p)
        zero = _zero_forces(len(r0.rows_links), len(r0.rows_wheels))
        r0.contact.evaluate = lambda links, wheels, dt=0.0, _z=zero: _z
        best["b"] = min(best["b"], run(p, t_end=t_end, progress=False, runner=r0).wall_s)
        t0 = time.perf_counter()
        for links, wheels, dt in seen:
            evaluate(links, wheels, dt)
        best["c"] = min(best["c"], time.perf_counter() - t0)
    per = {k: round(v / t_end, 3) for k, v in best.items()}
    return {"t_end": t_end, "repeat": repeat,
            "a_full_wall_s_per_simulated_s": per["a"],
            "b_contact_frozen_wall_s_per_simulated_s": per["b"],
            "c_contact_alone_wall_s_per_simulated_s": per["c"],
            "ratio_a_over_b": round(best["a"] / best["b"], 3),
            "a_split_s": {k: round(v, 3) for k, v in split.items()}}


def bench_contact_backends(t_end: float, repeat: int = 3) -> dict:
    """The contact model's backends, numpy and numba (alternated, best of ``repeat``): wall
    seconds of ``t_end`` s vehicle runs and their split; microseconds per evaluation replaying
    the states a numpy run evaluated (the same list for both); the largest differences of the
    forces (relative to the evaluation's largest) and of the chassis paths; numba's first call
    cold (compiling, an empty cache in a subprocess) and warm (loading its cache)."""
    import subprocess
    import tempfile

    import numpy as np

    from trackchain.model.contact import BACKENDS, ContactModel
    from trackchain.model.coupling import Runner
    from trackchain.model.simulate import run
    from trackchain.params import with_changes
    from trackchain.topology import CHASSIS

    p = with_changes(load_params(), simulation__record_links="")
    probe = ("import time; t0 = time.perf_counter(); "
             "from trackchain.model import contact_kernel; t1 = time.perf_counter(); "
             "from trackchain.model.coupling import Runner; from trackchain.params import "
             "load_params; k = Runner(load_params(), backend='numba').contact.kernel(); "
             "print(t1 - t0, k.load_s)")
    first = {}
    with tempfile.TemporaryDirectory() as cache:
        for name in ("cold", "warm"):  # compiled into the empty cache, then loaded from it
            out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                                 check=True, env={**os.environ, "NUMBA_CACHE_DIR": cache}
                                 ).stdout.split()
            first[name] = {"import_s": round(float(out[0]), 3),
                           "first_call_s": round(float(out[1]), 3)}
    runs: dict[str, dict] = {}
    paths: dict[str, np.ndarray] = {}
    seen: list[tuple] = []
    for rep in range(repeat):
        for b in (BACKENDS if rep % 2 == 0 else BACKENDS[::-1]):
            r = Runner(p, backend=b)
            if b == "numpy" and not seen:  # the states the run evaluates, for the replay
                evaluate = r.contact.evaluate

                def keep(links, wheels, dt=0.0, _eval=evaluate):
                    seen.append((links, wheels, dt))
                    return _eval(links, wheels, dt)

                r.contact.evaluate = keep
            res = run(p, t_end=t_end, progress=False, runner=r)
            w = res.wall_split()
            if b not in runs or w["wall_s"] < runs[b]["wall_s"]:
                runs[b] = {**{k: round(v, 3) for k, v in w.items()}, "steps": res.steps,
                           "completed": res.completed,
                           "contact_ms_per_step": round(1e3 * w["contact_s"] / res.steps, 4),
                           "contact_share": round(w["contact_s"] / w["wall_s"], 3)}
            rec = res.record
            paths[b] = rec.bodies.position[:, rec.body_row(CHASSIS)]
    veh = Runner(p).veh
    models = {b: ContactModel(p, veh.link_props, veh.layout, backend=b) for b in BACKENDS}
    per_call = {b: float("inf") for b in BACKENDS}
    for rep in range(repeat):
        for b in (BACKENDS if rep % 2 == 0 else BACKENDS[::-1]):
            ev = models[b].evaluate
            t0 = time.perf_counter()
            for links, wheels, dt in seen:
                ev(links, wheels, dt)
            per_call[b] = min(per_call[b], (time.perf_counter() - t0) / len(seen))
    rel = 0.0
    for links, wheels, dt in seen[::10]:
        a, c = (models[b].evaluate(links, wheels, dt) for b in BACKENDS)
        for fields in (("per_kind", "link_force", "wheel_force"),
                       ("moments", "link_torque", "wheel_torque")):
            scale = max(np.abs(getattr(a, f)).max() for f in fields)
            err = max(np.abs(getattr(a, f) - getattr(c, f)).max() for f in fields)
            rel = max(rel, err / scale if scale > 0 else err)
    a, c = runs["numpy"], runs["numba"]
    return {"t_end_s": t_end, "repeat": repeat, "evaluations_replayed": len(seen),
            "per_call_us": {b: round(1e6 * v, 2) for b, v in per_call.items()},
            "per_call_speedup": round(per_call["numpy"] / per_call["numba"], 1),
            "runs": runs,
            "contact_s_speedup": round(a["contact_s"] / c["contact_s"], 1),
            "wall_s_ratio_numba_over_numpy": round(c["wall_s"] / a["wall_s"], 3),
            "max_relative_force_difference": rel,
            "chassis_path_max_difference_m": float(np.abs(paths["numpy"]
                                                          - paths["numba"]).max()),
            "chassis_path_bit_identical": bool(np.array_equal(paths["numpy"], paths["numba"])),
            "numba_first_call": first}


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
                     "median_peak_N": _median_peaks(rec)}
    ref = runs[min(runs)]
    out = {"t_end_s": t_end, "reference_tolerance": min(runs), "runs": {}}
    # the round-off floor: the reference tolerance, every body shifted by 1e-9 m (seeds 1, 2)
    from trackchain.model.simulate import Perturbation

    spread = []
    for seed in (1, 2):
        rec = run(with_changes(base, simulation__newton_tolerance=min(runs)), t_end=t_end,
                  progress=False, perturbation=Perturbation(seed, 1e-9)).record
        change = _changes(rec.info.completed,
                          float(rec.bodies.velocity[-1, rec.body_row(2), 0]),
                          rec.bodies.position[:, rec.body_row(50)], _median_peaks(rec),
                          ref["speed"], ref["path"], ref["median_peak_N"])
        del change["within_bounds"]
        spread.append(change)
    out["roundoff_spread"] = spread
    within = []
    for tol, r in runs.items():
        change = _changes(r["completed"], r["speed"], r["path"], r["median_peak_N"],
                          ref["speed"], ref["path"], ref["median_peak_N"])
        if change["within_bounds"]:
            within.append(tol)
        out["runs"][f"{tol:g}"] = {
            "wall_s_per_simulated_s": round(r["wall_s"] / t_end, 3),
            "solver_s_per_simulated_s": round(r["solver_s"] / t_end, 3),
            **change, "joint_residual_m": r["residual_m"]}
    out["loosest_within_bounds"] = max(within) if within else None
    return out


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
           "median_peak_N": _median_peaks(rec),
           "contact_ranking": contact_ranking(rec.contact.force_peak, rec.kinds)}
    return out, rec.bodies.position[:, rec.body_row(params.track.reference_link)]


def _median_peaks(rec) -> dict:
    """Per contact kind met, the median over the links that met it of each link's largest
    force over every step (N): impact peaks converge in distribution, not link by link."""
    import numpy as np

    peaks = rec.contact.force_peak.max(axis=0)
    return {k: float(np.median(peaks[j][peaks[j] > 0])) for j, k in enumerate(rec.kinds)
            if (peaks[j] > 0).any()}


def _changes(completed: bool, speed: float, path, medians: dict, ref_speed: float, ref_path,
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


def _against(run_: dict, path, ref: dict, ref_path) -> dict:
    """``run_``'s :func:`_changes` against ``ref`` (both :func:`_coupling_run`'s)."""
    return _changes(run_["completed"], run_["chassis_speed_mps"], path, run_["median_peak_N"],
                    ref["chassis_speed_mps"], ref_path, ref["median_peak_N"])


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
            runs[key]["against_finest"] = _against(runs[key], paths[key], runs[ref], paths[ref])
    halving = {c: _against(runs[f"{c} 0.0005"], paths[f"{c} 0.0005"], runs[f"{c} 0.00025"],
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
        out["runs"][name] = r = _timed_run(params, t_end)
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


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=HelpFormatter)
    ap.add_argument("--meshes", nargs="*", default=list(MESH_NAMES), choices=MESH_NAMES)
    ap.add_argument("--n", type=int, default=20, help="elastic modes to compute")
    ap.add_argument("--repeat", type=int, default=3, help="best of this many runs")
    ap.add_argument("--out", default="benchmarks/bench.json", help="JSON file (merged)")
    ap.add_argument("--vehicle-t-end", type=float, default=0.0,
                    help="simulated seconds of the vehicle benchmark (0: skip it)")
    ap.add_argument("--halving-t-end", type=float, default=0.5,
                    help="simulated seconds of the step-halving check")
    ap.add_argument("--flexible-t-end", type=float, default=0.0,
                    help="simulated seconds of the rigid / flexible comparison (0: skip it)")
    ap.add_argument("--floor-t-end", type=float, default=0.0,
                    help="simulated seconds of the step's floor: (a) full vehicle, (b) "
                    "contact frozen at zero, (c) contact alone (0: skip it)")
    ap.add_argument("--contact-backends", type=float, default=0.0, metavar="T_END",
                    help="simulated seconds of the contact backends' comparison, numpy and "
                    "numba (0: skip it)")
    ap.add_argument("--tolerance-t-end", type=float, default=0.0,
                    help="simulated seconds of the Newton tolerance study (0: skip it)")
    ap.add_argument("--coupling-t-end", type=float, default=0.0,
                    help="simulated seconds of the lagged / implicit contact coupling study "
                    "(0: skip it)")
    ap.add_argument("--coupling-full-t-end", type=float, default=0.0,
                    help="with --coupling-t-end: also the whole run of this many seconds, "
                    "lagged at 2.5e-4 s against implicit at 5e-4 s (0: skip it)")
    ap.add_argument("--postproc-steps", type=int, default=0,
                    help="output steps of the post-processing benchmark (0: skip; 3500 = the "
                    "paper case)")
    args = ap.parse_args(argv)
    path = Path(args.out)
    data = json.loads(path.read_text()) if path.is_file() else {}
    data["machine"] = {"python": platform.python_version(), "cpu_count": os.cpu_count(),
                       "platform": platform.platform(),
                       "date": time.strftime("%Y-%m-%d")}
    if args.meshes:
        data["fe_link"] = bench_fe_link(args.meshes, args.n, args.repeat)
        print(json.dumps(data["fe_link"], indent=2))
    if args.vehicle_t_end > 0:
        data["vehicle"] = bench_vehicle(args.vehicle_t_end, args.halving_t_end)
        print(json.dumps({k: v for k, v in data["vehicle"].items() if k != "step_halving"},
                         indent=2))
    if args.flexible_t_end > 0:
        data["flexible"] = bench_flexible(args.flexible_t_end)
    if args.floor_t_end > 0:
        data["floor"] = bench_floor(args.floor_t_end)
        print(json.dumps(data["floor"], indent=2))
    if args.contact_backends > 0:
        data["contact_backends"] = bench_contact_backends(args.contact_backends, args.repeat)
        print(json.dumps(data["contact_backends"], indent=2))
    if args.tolerance_t_end > 0:
        data["tolerance"] = bench_tolerance(args.tolerance_t_end)
        print(json.dumps(data["tolerance"], indent=2))
    if args.coupling_t_end > 0:
        data["coupling"] = bench_coupling(args.coupling_t_end, args.coupling_full_t_end)
        print(json.dumps(data["coupling"], indent=2))
    if args.postproc_steps > 0:
        data["postproc"] = bench_postproc(args.postproc_steps)
        print(json.dumps(data["postproc"], indent=2))
    data["final_configuration"] = final_configuration(data)
    write_json(path, data)
    return 0


if __name__ == "__main__":
    sys.exit(main())
