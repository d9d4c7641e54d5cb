"""The duty cycle's own measurements (scripts/duty_cycle_study.py): what running in chunks
changes against one solve (set beside the perturbation ensemble's spread), and a finished
run's summary (the segment-length convergence, the cost, the life table) for
benchmarks/duty_cycle.json and docs/findings.md."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from trackchain.app.duty.segment import json_damage
from trackchain.params import Params, with_changes

LINK = 50  # the paper's reference link


def _values(compact: np.ndarray, t: np.ndarray, chassis: np.ndarray, params: Params) -> dict:
    """Link 50's named dynamic peaks and largest element peak (the corrected route, from
    t = 0) and the chassis's forward speed over the last 0.5 s, of its compact loads
    (1, 33, n) and chassis records (m, 14)."""
    from trackchain.app.duty.segment import forward_speed, stress_setup
    from trackchain.postproc.streaming import VehicleStream

    model, picks = stress_setup(params.link)
    s = VehicleStream(model, picks, [LINK], params.fatigue, float(t[1] - t[0]), 0.0,
                      compact.shape[2])
    s.feed(compact, t)
    r = s.result()
    last = chassis[chassis[:, 0] >= chassis[-1, 0] - 0.5]
    speed = float(np.mean(forward_speed(last)))
    out = {"chassis_speed_last_0.5s_mps": speed,
           "link50_largest_element_peak_Pa": float(r.peak_dynamic[0].max())}
    for j, name in enumerate(r.names):
        out[f"link50_{name}_peak_Pa"] = float(r.named_dynamic[0, j])
    return out


def _one_solve(params: Params, seed: int) -> dict:
    from trackchain.model.chunked import ChunkedRun
    from trackchain.model.simulate import Perturbation

    steps = round(params.simulation.t_end / params.simulation.dt)
    run = ChunkedRun(params, steps, Perturbation(seed) if seed else None)  # one chunk
    return _chunked(run, params)


def _chunked(run, params: Params) -> dict:
    t0 = time.perf_counter()
    row = run.loads.rec.links.index(LINK)
    parts, times, chassis = [], [], []
    while not run.finished:
        c = run.next_chunk()
        if not c.ok:
            raise RuntimeError(c.message)
        parts.append(c.compact[[row]])
        times.append(c.time)
        chassis.append(c.chassis)
    vals = _values(np.concatenate(parts, -1), np.concatenate(times), np.concatenate(chassis),
                   params)
    vals["wall_s"] = time.perf_counter() - t0
    return vals


def restart_study(params: Params, chunk_s: float = 1.0, t_end: float = 3.5,
                  seeds: tuple[int, ...] = (1, 2, 3)) -> dict:
    """The paper's forward run (``t_end`` s) in one solve, in chunks of ``chunk_s`` s, and
    perturbed in one solve (``seeds``: the ensemble's 1e-9 m shifts): each value's change by
    the chunks against the ensemble's range about the unperturbed run."""
    from trackchain.model.chunked import ChunkedRun

    p = with_changes(params, simulation__t_end=t_end, simulation__record_links="")
    base = _one_solve(p, 0)
    chunked = _chunked(ChunkedRun(p, max(1, round(chunk_s / p.simulation.dt))), p)
    members = [_one_solve(p, s) for s in seeds]
    rows = {}
    for k in base:
        if k == "wall_s":
            continue
        dev = [m[k] - base[k] for m in members]
        rows[k] = {"one_solve": base[k], "chunked": chunked[k],
                   "chunked_minus_one_solve": chunked[k] - base[k],
                   "ensemble_minus_one_solve": dev,
                   "within_ensemble_spread": bool(min(0.0, *dev) <= chunked[k] - base[k]
                                                  <= max(0.0, *dev))}
    return {"t_end_s": t_end, "chunk_s": chunk_s, "seeds": list(seeds), "values": rows,
            "wall_s": {"one_solve": base["wall_s"], "chunked": chunked["wall_s"]}}


def _within(s: np.ndarray, d: np.ndarray, tol: float = 0.10) -> float | None:
    """The first counted length from which every later value lies within ``tol`` of the
    last one (None if the last is not finite or none does)."""
    if not np.isfinite(d[-1]) or d[-1] <= 0:
        return None
    ok = np.isfinite(d) & (np.abs(d / d[-1] - 1) <= tol)
    return next((float(s[i]) for i in range(len(s)) if ok[i:].all()), None)


def convergence(snaps: list[dict]) -> dict:
    """The segment-length convergence of a run's snapshots (after each chunk): against the
    counted length, the median over the links of each link's largest damage per km (the
    primary measure), the weakest link's, the named elements' largest over the links, the
    links with an infinite damage (a cycle whose mean reaches R_m under Goodman), and for
    each measure the length from which it stays within 10 % of its last value."""
    s = np.array([x["counted_s"] for x in snaps])
    links = np.stack([json_damage(x["link_damage_per_km"]) for x in snaps])  # (K, L)
    named = np.stack([json_damage(x["named_damage_per_km"]) for x in snaps])  # (K, L, P)
    med = np.median(links, 1)
    out = {"counted_s": s.tolist(), "median_link_damage_per_km": med.tolist(),
           "weakest_link_damage_per_km": links.max(1).tolist(),
           "links_with_infinite_damage": np.isinf(links).sum(1).tolist(),
           "named_largest_damage_per_km": named.max(1).tolist(),
           "rss_MB": [x.get("rss_MB") for x in snaps],
           "within_10pct_from_counted_s": {
               "median_link": _within(s, med), "weakest_link": _within(s, links.max(1))}}
    for j in range(named.shape[2]):
        out["within_10pct_from_counted_s"][f"named_{j}"] = _within(s, named[:, :, j].max(1))
    return out


def run_summary(out: Path) -> dict:
    """A finished duty-cycle run's summary: the life (life.json's headline), each segment
    member's cost (wall s per simulated s, its parts, peak memory, folder size) and the
    segment-length convergence of the weakest link's damage per km (each snapshot's value
    against the final one; the first counted length within 10 % of it from there on)."""
    from trackchain.app.duty.segment import read_status

    life = json.loads((out / "life.json").read_text())
    segs = {}
    for folder in sorted((out / "segments").iterdir()):
        st = read_status(folder)
        snaps = st["snapshots"]
        conv = convergence(snaps) if snaps else None
        segs[folder.name] = {k: st[k] for k in (
            "segment", "member", "completed", "simulated_s", "counted_s", "transient_s",
            "distance_m", "mean_speed_mps", "wall_s", "wall_s_per_simulated_s",
            "wall_parts_s", "peak_memory_MB", "folder_MB", "chunks", "speed_check")}
        segs[folder.name]["convergence"] = conv
    size = sum(p.stat().st_size for p in out.rglob("*") if p.is_file())
    return {"mission": life["mission"], "ensemble": life["ensemble"],
            "weakest": life["weakest"], "vehicle_life_km": life["vehicle_life_km"],
            "link_life_km_median_over_links": life["link_life_km_median_over_links"],
            "by_segment": life["by_segment"], "named": life["named"],
            "segments": segs, "run_folder_MB": size / 1e6}


LENGTH_PAIRS = ((5, 10), (10, 20), (15, 30), (20, 40), (30, 60))  # counted s: L against 2 L


def length_study(out: Path, block_s: float = 10.0) -> dict:
    """The segment-length study of a one-segment duty-cycle run with members on their own
    road realisations (benchmarks/duty_gravel_length.toml): per member the convergence of
    :func:`convergence`; the members pooled (their damage summed over their kilometres: the
    mission's estimate from all of them) at each counted length, and each measure at L
    against 2 L; and the named elements' damage in consecutive blocks of ``block_s`` s of
    counted driving (its increase over the block, per km), whose spread over the blocks
    gives the standard error of a segment of length L as CV / sqrt(L / block_s) for
    independent blocks, and the length for a 10 % standard error: per link (the median
    CV over the links) and for the mean over the links (the chain's: every link drives the
    same loop, so their mean is one estimate from 84 times the history)."""
    from trackchain.app.duty.segment import read_status

    members = []
    for folder in sorted((out / "segments").iterdir()):
        st = read_status(folder)
        if st and st.get("snapshots"):
            members.append(st)
    if not members:
        raise ValueError(f"{out}: no segment with snapshots")
    names = sorted({m["segment"] for m in members})
    if len(names) > 1:
        raise ValueError(f"{out}: segments {', '.join(names)}: the length study reads a run "
                         "of one segment (its members on their own roads)")
    n = min(len(m["snapshots"]) for m in members)
    s = np.array([x["counted_s"] for x in members[0]["snapshots"][:n]])
    km = np.array([[x["distance_m"] / 1e3 for x in m["snapshots"][:n]] for m in members])
    links = np.stack([[json_damage(x["link_damage_per_km"]) for x in m["snapshots"][:n]]
                      for m in members])  # (M, K, L) per km
    named = np.stack([[json_damage(x["named_damage_per_km"]) for x in m["snapshots"][:n]]
                      for m in members])  # (M, K, L, P)
    pooled_links = (links * km[:, :, None]).sum(0) / km.sum(0)[:, None]  # (K, L)
    pooled_named = (named * km[:, :, None, None]).sum(0) / km.sum(0)[:, None, None]
    series = {"median_link": np.median(pooled_links, 1), "weakest_link": pooled_links.max(1)}
    for j in range(named.shape[3]):
        series[f"named_{j}_largest"] = pooled_named[:, :, j].max(1)
        series[f"named_{j}_median"] = np.median(pooled_named[:, :, j], 1)
        # the links are alike (each drives the whole loop): their mean is the chain's
        series[f"named_{j}_mean_over_links"] = pooled_named[:, :, j].mean(1)
    pairs = {}
    for a, b in LENGTH_PAIRS:
        ia, ib = int(np.argmin(np.abs(s - a))), int(np.argmin(np.abs(s - b)))
        if abs(s[ia] - a) <= 0.6 and abs(s[ib] - b) <= 0.6:
            pairs[f"{a}_{b}"] = {k: (float(v[ib] / v[ia] - 1) if np.isfinite(v[ia])
                                     and np.isfinite(v[ib]) and v[ia] > 0 else None)
                                 for k, v in series.items()}
    # blocks: the named elements' damage (per km x km: additive but for the residue)
    blocks = {}
    edges = np.arange(block_s, s[-1] + 1e-9, block_s)
    idx = [int(np.argmin(np.abs(s - e))) for e in edges]
    for j in range(named.shape[3]):
        D = named[..., j] * km[:, :, None]  # (M, K, L) the damage so far
        per = []
        for m in range(len(members)):
            prev_d, prev_km = np.zeros(D.shape[2]), 0.0
            for i in idx:
                per.append((D[m, i] - prev_d) / (km[m, i] - prev_km))
                prev_d, prev_km = D[m, i], km[m, i]
        B = np.array(per)  # (blocks, L): each block's damage per km, every link
        finite = np.isfinite(B).all(0) & (B.mean(0) > 0)
        cv = B[:, finite].std(0, ddof=1) / B[:, finite].mean(0) if len(B) > 1 else None
        med = float(np.median(cv)) if cv is not None and len(cv) else None
        total = B[:, finite].sum(1)
        cv_total = float(total.std(ddof=1) / total.mean()) if med else None
        blocks[f"named_{j}"] = {
            "blocks": len(B), "links": int(finite.sum()), "cv_median_over_links": med,
            "length_for_10pct_s": float(block_s * (med / 0.1) ** 2) if med else None,
            "mean_over_links_cv": cv_total,
            "mean_over_links_length_for_10pct_s": float(block_s * (cv_total / 0.1) ** 2)
            if cv_total else None,
            "mean_over_links_per_block": (total / B.shape[1]).tolist()}
    return {"members": len(members), "counted_s": s.tolist(),
            "pooled": {k: v.tolist() for k, v in series.items()},
            "links_with_infinite_damage": np.isinf(links).sum(2).tolist(),
            "L_against_2L": pairs, "blocks": blocks, "block_s": block_s,
            "within_10pct_from_counted_s": {k: _within(s, v) for k, v in series.items()},
            "per_member": [convergence(m["snapshots"]) for m in members],
            "wall_s": [m.get("wall_s") for m in members],
            "simulated_s": [m.get("simulated_s") for m in members]}
