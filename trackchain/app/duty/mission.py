"""A duty cycle's run and its life in km (docs/duty-cycle.md).

:func:`run_mission` runs every segment's ensemble members (on a Dask cluster, or one after
the other in this process with ``workers = 1``), each in its own folder
(:mod:`trackchain.app.duty.segment`), then :func:`mission_life` combines them:

- a segment's damage per km: the counts of its counted window per repeat (its full cycles
  and the cycles its residue closes with itself when it repeats) over the distance the
  chassis drove in that window;
- the mission's damage per km: the share-weighted sum over the segments (shares of distance;
  time shares become distance shares with each segment's measured speed), plus the cycles
  that close across the segments' boundaries (their residues joined in the mission's order,
  the mission repeated: the cycles closed in the second pass) once per mission block of
  ``block_km``;
- life in km = 1 / that, per link and element; a link's life is its weakest element's.

Each ensemble member (an unperturbed run and perturbed ones, as the stress ensemble's) gives
its own lives; the spread over them is the life's uncertainty from the run's chaos.
"""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import time
from pathlib import Path

import numpy as np

import trackchain
from trackchain.app.duty.segment import (
    RESULT,
    Job,
    closed_damage,
    finite_json,
    read_status,
    run_segment,
)
from trackchain.app.duty.spec import Mission, mission_from_dict, read_mission
from trackchain.errors import InputError
from trackchain.io.files import atomic_path, write_json
from trackchain.params import read_toml

MANIFEST, LIFE_JSON, LIFE_NPZ, SPEC_COPY = ("manifest.json", "life.json", "life.npz",
                                            "duty_cycle.toml")
MAX_ENSEMBLE = 16


def check_ensemble(n: int) -> int:
    if not isinstance(n, int) or not 1 <= n <= MAX_ENSEMBLE:
        raise InputError(f"ensemble = {n!r}: must be a whole number in [1, {MAX_ENSEMBLE}] "
                         "(1: the unperturbed run only)")
    return n


def jobs_of(mission: Mission, out: Path, ensemble: int) -> list[Job]:
    """Every segment's members, in the mission's order (member 0 the unperturbed run)."""
    from trackchain.topology import Topology

    links = tuple(Topology.of(mission.params).parse_links(mission.links, "[mission] links"))
    out_jobs = []
    for seg in mission.segments:
        for m in range(ensemble):
            p = mission.segment_params(seg, m)
            chunk_steps = max(1, round(mission.chunk / p.simulation.dt))
            out_jobs.append(Job(seg.name, m, m, p, seg.transient, links, chunk_steps,
                                out / "segments" / f"{seg.name}-m{m}", mission.digest,
                                trackchain.__version__))
    return out_jobs


def _manifest(mission: Mission, ensemble: int, base_dir: Path, status: str) -> dict:
    return {"mission": mission.name, "digest": mission.digest,
            "trackchain_version": trackchain.__version__, "ensemble": ensemble,
            "base_dir": str(base_dir.resolve()), "status": status,
            "segments": [s.name for s in mission.segments]}


def open_run(file: str | Path | None, out: str | Path, ensemble: int | None, resume: bool,
             force: bool = False) -> tuple[Mission, Path, int]:
    """The mission and its folder, checked before any work: a new folder for ``file``, or
    with ``resume`` the folder's own copy of its file, refused if the parameters or the code
    version it was run with changed (or if ``file`` is not the one it ran)."""
    out = Path(out)
    if not resume:
        if file is None:
            raise InputError("duty-cycle: give the duty-cycle FILE (or --resume DIR)")
        mission = read_mission(file)
        n = check_ensemble(1 if ensemble is None else ensemble)
        if out.exists() and not out.is_dir():
            raise InputError(f"out = {str(out)!r}: exists and is not a folder")
        if out.exists() and any(out.iterdir()):
            if not force:
                raise InputError(f"out = {str(out)!r}: the folder exists; --resume {out} goes "
                                 "on with its run, --force replaces it")
            if not (out / MANIFEST).is_file():  # --force replaces a duty-cycle run only
                raise InputError(f"out = {str(out)!r}: not a duty-cycle run folder (no "
                                 f"{MANIFEST}); --force replaces only those: give a new or "
                                 "empty folder")
            shutil.rmtree(out)
        out.mkdir(parents=True, exist_ok=True)
        with atomic_path(out / SPEC_COPY) as tmp:
            tmp.write_text(mission.text)
        write_json(out / MANIFEST, _manifest(mission, n, Path(file).parent, "running"))
        return mission, out, n
    man_path = out / MANIFEST
    if not man_path.is_file():
        raise InputError(f"resume = {str(out)!r}: no duty-cycle run there (no {MANIFEST})")
    man = json.loads(man_path.read_text())
    if man["trackchain_version"] != trackchain.__version__:
        raise InputError(f"resume = {str(out)!r}: trackchain_version = "
                         f"{man['trackchain_version']!r}: the run was made by another code "
                         f"version (this one is {trackchain.__version__!r}); start it again")
    text = (out / SPEC_COPY).read_text()
    base = Path(man["base_dir"])
    mission = mission_from_dict(read_toml(out / SPEC_COPY, "duty cycle"), base, text,
                                where=f"duty cycle {out / SPEC_COPY}")
    if mission.digest != man["digest"]:
        raise InputError(f"resume = {str(out)!r}: digest = {man['digest']!r}: its parameters "
                         f"changed since it ran (now {mission.digest!r}: the parameter file "
                         f"{mission.params_file or 'packaged'} or a profile differs); start "
                         "it again")
    if file is not None and read_mission(file).digest != man["digest"]:
        raise InputError(f"duty cycle = {str(file)!r}: not the file the run in {out} ran "
                         "(another parameter set); resume without it or start again")
    if ensemble is not None and ensemble != man["ensemble"]:
        raise InputError(f"ensemble = {ensemble!r}: the run in {out} has ensemble = "
                         f"{man['ensemble']}")
    return mission, out, int(man["ensemble"])


def run_jobs(jobs: list[Job], workers: int, scheduler: str | None, progress: bool,
             stop) -> list[dict]:
    """Run the jobs not done yet; the statuses in the jobs' order. ``stop`` (a StopRequest
    set by SIGINT/SIGTERM) ends the waiting: the unfinished jobs keep their checkpoints."""
    todo = [j for j in jobs if not (read_status(j.folder) or {}).get("completed")]
    if workers <= 1 and scheduler is None:
        for j in todo:
            if stop.name:
                break
            st = run_segment(j, progress)
            if not st["completed"] and "interrupted" in st["message"]:
                stop.name = stop.name or st["message"].split("(")[1].split(")")[0]
                break
        return [read_status(j.folder) for j in jobs]
    from dask.distributed import wait

    from trackchain.app.cluster import client as make_client

    cl, cluster = make_client(scheduler, workers)
    try:
        threads = max(1, (os.cpu_count() or 1) // max(workers, 1))
        futures = [cl.submit(run_segment, dataclasses.replace(j, threads=threads), False,
                             pure=False) for j in todo]
        pending = set(futures)
        while pending and not stop.name:
            try:
                done, pending = wait(list(pending), timeout=1.0,
                                     return_when="FIRST_COMPLETED")
            except TimeoutError:  # none finished within the second: look at stop again
                continue
            for f in done:
                f.result()  # a worker's exception is raised here
        if stop.name:
            cl.cancel(list(pending))
    finally:
        cl.close()
        if cluster is not None:
            cluster.close()
    return [read_status(j.folder) for j in jobs]


def run_mission(file, out, ensemble: int | None = None, workers: int = 2,
                scheduler: str | None = None, resume: bool = False, force: bool = False,
                progress: bool = True) -> dict:
    """Run a duty cycle into ``out`` (or go on with the run there) and write its life
    (life.json, life.npz) and report; returns life.json's contents (``completed`` false
    and no life if a segment failed or a stop signal ended the run)."""
    from trackchain.model.solver import StopRequest, stop_on_signals

    mission, out, n = open_run(file, out, ensemble, resume, force)
    jobs = jobs_of(mission, out, n)
    t0 = time.perf_counter()
    stop = StopRequest()
    with stop_on_signals(stop):
        statuses = run_jobs(jobs, workers, scheduler, progress, stop)
    done = all(s is not None and s["completed"] for s in statuses)
    man = json.loads((out / MANIFEST).read_text())
    if not done:
        failed = [s for s in statuses if s is not None and not s["completed"]]
        man["status"] = "interrupted" if stop.name else "failed"
        write_json(out / MANIFEST, man)
        return {"completed": False, "interrupted": stop.name or None,
                "message": "; ".join(f"{s['segment']} m{s['member']}: {s['message']}"
                                     for s in failed) or "not run",
                "wall_s": time.perf_counter() - t0}
    life = finite_json(mission_life(mission, out, n))
    life["wall_s_this_call"] = time.perf_counter() - t0
    write_json(out / LIFE_JSON, life)
    from trackchain.app.duty.report import write_life_report

    write_life_report(mission, out, life, out / LIFE_NPZ, [j for j in jobs if j.member == 0])
    man["status"] = "completed"
    write_json(out / MANIFEST, man)
    return life


# ------------------------------------------------------------------------------ the life
def _load(job: Job) -> dict:
    with np.load(job.folder / RESULT) as z:
        return {k: z[k] for k in z.files}


def boundary_damage(residues: list[tuple[np.ndarray, np.ndarray]], sn) -> np.ndarray:
    """The counts (E, 4) of the cycles that close across the segments' boundaries once per
    mission block: the segments' residues (values (E, m), lengths (E,)) joined in order,
    twice (the mission repeated), the cycles the second pass closes."""
    from trackchain.postproc.kernels import join_residues

    second, _, _ = join_residues(residues + residues, sn, end=False,
                                 from_part=len(residues))
    return second


def member_life(mission: Mission, members: list[dict], statuses: list[dict],
                shares: np.ndarray) -> dict:
    """One member's damage per km (L, E) by segment and for the mission, dynamic and
    static, with and without the cut-off; ``members`` the segments' results in order."""
    sn = mission.params.fatigue
    out = {}
    for kind in ("dynamic", "static"):
        per_seg = []
        for res, st in zip(members, statuses):
            km = st["distance_m"] / 1e3
            c = closed_damage(res[f"full_{kind}"], res[f"residue_{kind}"],
                              res[f"residue_{kind}_n"], sn)
            per_seg.append(c[..., [0, 1]] / km)  # (L, E, 2): with, without the cut-off
        per_seg = np.stack(per_seg)  # (S, L, E, 2)
        L = per_seg.shape[1]
        bnd = np.zeros(per_seg.shape[1:])
        if len(members) > 1:
            for li in range(L):
                parts = [(r[f"residue_{kind}"][li].astype(float),
                          r[f"residue_{kind}_n"][li].astype(np.int64)) for r in members]
                bnd[li] = boundary_damage(parts, sn)[:, [0, 1]] / mission.block_km
        total = np.tensordot(shares, per_seg, 1) + bnd
        out[kind] = {"per_segment": per_seg, "boundary": bnd, "total": total}
    return out


def distance_shares(mission: Mission, speeds: list[float]) -> np.ndarray:
    """The segments' shares of the distance driven (time shares weighted by speed)."""
    s = np.array([seg.share for seg in mission.segments])
    if mission.share == "time":
        s = s * np.asarray(speeds)
    return s / s.sum()


def weakest(life: np.ndarray, life_no_cutoff: np.ndarray) -> tuple[int, ...]:
    """The index of the shortest life of ``life`` (any shape), ties (among them the
    infinite lives of no damage above the cut-off) broken by the life without the cut-off."""
    flat = np.lexsort((life_no_cutoff.ravel(), life.ravel()))[0]
    return tuple(int(i) for i in np.unravel_index(flat, life.shape))


def _spread(x) -> dict:
    x = np.asarray(x, float)
    return {"median": float(np.median(x)), "min": float(x.min()), "max": float(x.max()),
            "n": int(x.size)}


def mission_life(mission: Mission, out: Path, ensemble: int) -> dict:
    """life.json (and life.npz: every link's and element's life per member): the lives in
    km per link, the weakest link and location, the damage per km by segment, the
    ensemble's spread, the segments' speeds, wall times and folder sizes."""
    from trackchain.app.duty.segment import stress_setup
    from trackchain.fe_link.mesh import REGIONS

    jobs = jobs_of(mission, out, ensemble)
    by = {(j.segment, j.member): j for j in jobs}
    names = [s.name for s in mission.segments]
    statuses = {(j.segment, j.member): read_status(j.folder) for j in jobs}
    speeds = [float(np.mean([statuses[(n, m)]["mean_speed_mps"] for m in range(ensemble)]))
              for n in names]
    shares = distance_shares(mission, speeds)
    lives, seg_damage, bnd_share = [], [], []
    life_static, life_nocut, totals = [], [], []
    links = elements = picks = None
    peak0 = None  # member 0's largest dynamic von Mises over the segments (L, E), Pa
    for m in range(ensemble):
        res = [_load(by[(n, m)]) for n in names]
        if m == 0:
            peak0 = np.max([r["peak_dynamic"] for r in res], axis=0)
        links, elements = res[0]["links"], res[0]["elements"]
        picks = [str(x) for x in res[0]["names"]]
        ml = member_life(mission, res, [statuses[(n, m)] for n in names], shares)
        d = ml["dynamic"]["total"]
        totals.append(d[..., 0])
        with np.errstate(divide="ignore"):
            lives.append(1.0 / d[..., 0])
            life_nocut.append(1.0 / d[..., 1])
            life_static.append(1.0 / ml["static"]["total"][..., 0])
        seg_damage.append(ml["dynamic"]["per_segment"][..., 0])  # (S, L, E) per km
        bnd_share.append(ml["dynamic"]["boundary"][..., 0])
    lives, life_static, life_nocut = map(np.stack, (lives, life_static, life_nocut))
    totals = np.stack(totals)  # (M, L, E) damage per km
    model, pick_idx = stress_setup(mission.params.link)
    mesh = model.fe.mesh
    cent = mesh.centroids()

    def location(e: int) -> str:
        x, y, z = 1e3 * cent[e]
        return f"{REGIONS[mesh.region[e]]}, element {e} at ({x:.0f}, {y:.0f}, {z:.0f}) mm"

    link_life = lives.min(2)  # (M, L)
    weakest_per_member = []
    for m in range(ensemble):
        li, e = weakest(lives[m], life_nocut[m])
        weakest_per_member.append({"member": m, "link": int(links[li]), "element": int(e),
                                   "location": location(int(e)),
                                   "life_km": float(lives[m, li, e])})
    m0 = weakest_per_member[0]
    li0, e0 = list(links).index(m0["link"]), m0["element"]
    d0 = totals[0, li0, e0]
    by_segment = []
    for i, seg in enumerate(mission.segments):
        part = shares[i] * seg_damage[0][i, li0, e0]
        vehicle_max = float(np.max(np.stack(seg_damage)[:, i], axis=(1, 2)).mean())
        by_segment.append({
            "segment": seg.name, "terrain": seg.terrain, "manoeuvre": seg.manoeuvre,
            "speed_kmh": seg.speed, "share": seg.share, "distance_share": float(shares[i]),
            "damage_per_km_at_weakest": float(seg_damage[0][i, li0, e0]),
            "share_of_mission_damage_at_weakest": (float(part / d0)
                                                   if 0 < d0 < np.inf else None),
            "largest_damage_per_km_any_link": vehicle_max,
            "mean_speed_mps": [statuses[(seg.name, m)]["mean_speed_mps"]
                               for m in range(ensemble)],
            "wall_s": [statuses[(seg.name, m)]["wall_s"] for m in range(ensemble)],
            "simulated_s": statuses[(seg.name, 0)]["simulated_s"],
            "transient_s": seg.transient,
            "counted_s": statuses[(seg.name, 0)]["counted_s"],
            "distance_m": [statuses[(seg.name, m)]["distance_m"] for m in range(ensemble)],
            "folder_MB": [statuses[(seg.name, m)]["folder_MB"] for m in range(ensemble)],
            "speed_check": statuses[(seg.name, 0)]["speed_check"]})
    per_link = []
    for li, k in enumerate(links):
        e = weakest(lives[0, li], life_nocut[0, li])[0]
        per_link.append({"link": int(k), "life_km": _spread(link_life[:, li]),
                         "location_member0": location(e),
                         "life_km_static_member0": float(life_static[0, li].min()),
                         "life_km_no_cutoff_member0": float(life_nocut[0, li].min())})
    order = np.lexsort((life_nocut[0].min(1), link_life[0]))[:10]
    named = {}
    for j, name in enumerate(picks):
        e = int(elements[j])
        with np.errstate(divide="ignore"):  # the typical link: the links are alike
            chain = 1.0 / totals[:, :, e].mean(1)
        named[name] = {"location": location(e),
                       "life_km_weakest_link": _spread(lives[:, :, e].min(1)),
                       "life_km_static_weakest_link": _spread(life_static[:, :, e].min(1)),
                       "life_km_median_over_links_member0": float(np.median(lives[0, :, e])),
                       "life_km_chain_mean": _spread(chain)}
    by_region = {}
    for r, region in enumerate(REGIONS):  # the weakest place of each part of the link
        sel = np.flatnonzero(mesh.region == r)
        if not len(sel):
            continue
        sub = lives[:, :, sel]  # (M, L, n)
        li, k = weakest(sub[0], life_nocut[0][:, sel])
        by_region[region] = {
            "link_member0": int(links[li]), "location_member0": location(int(sel[k])),
            "life_km": _spread(sub.min(axis=(1, 2))),
            "life_km_static_member0": float(life_static[0][:, sel].min()),
            "life_km_no_cutoff_member0": float(life_nocut[0][:, sel].min()),
            "largest_peak_MPa_member0": float(peak0[:, sel].max() / 1e6),
            "links_with_a_peak_above_ultimate_member0": int(np.sum(
                peak0[:, sel].max(1) >= mission.params.fatigue.ultimate_strength))}
    boundary = float(bnd_share[0][li0, e0] / d0) if 0 < d0 < np.inf else None
    sn = mission.params.fatigue
    with atomic_path(out / LIFE_NPZ) as tmp, open(tmp, "wb") as f:
        np.savez_compressed(f, links=links, life_km=lives.astype(np.float32),
                            life_km_static=life_static.astype(np.float32),
                            life_km_no_cutoff=life_nocut.astype(np.float32),
                            segment_damage_per_km=np.stack(seg_damage).astype(np.float32),
                            distance_shares=shares)
    return {
        "completed": True, "mission": mission.name, "digest": mission.digest,
        "ensemble": ensemble, "links": len(links), "elements": int(lives.shape[2]),
        "block_km": mission.block_km, "share": mission.share,
        "transient": mission.transient,
        "stress": "the corrected route on the paper mesh (every element; the load "
                  "introduction of today's model: docs/link-stress.md)",
        "sn_curve": {"reference_amplitude_Pa": sn.reference_amplitude,
                     "reference_cycles": sn.reference_cycles, "slope": sn.slope,
                     "cutoff_amplitude_Pa": sn.cutoff_amplitude,
                     "mean_stress_correction": sn.mean_stress_correction,
                     "ultimate_strength_Pa": sn.ultimate_strength, "measure": sn.measure},
        "weakest": {"member0": m0, "life_km": _spread([w["life_km"] for w in
                                                        weakest_per_member]),
                    "per_member": weakest_per_member,
                    "life_km_static_same_location": float(life_static[0, li0, e0]),
                    "life_km_no_cutoff_same_location": float(life_nocut[0, li0, e0]),
                    "boundary_share_of_damage": boundary},
        "vehicle_life_km": _spread(link_life.min(1)),
        "link_life_km_median_over_links": _spread(np.median(link_life, 1)),
        "shortest_lived_links_member0": [int(links[i]) for i in order],
        "by_segment": by_segment, "per_link": per_link, "named": named,
        "by_region": by_region,
    }
