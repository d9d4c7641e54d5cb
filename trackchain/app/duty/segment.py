"""One segment's run (one ensemble member): the vehicle simulated in chunks
(:class:`trackchain.model.chunked.ChunkedRun`), every chunk's every-link loads streamed into
the stress and rainflow counts (:class:`trackchain.postproc.streaming.VehicleStream`) and
dropped, a checkpoint written after each chunk, the result written when the run ends.

The segment's folder (``segments/<name>-m<member>/``):
- ``checkpoint.pkl``: the run's and the counts' state after the last whole chunk (atomic;
  removed when the segment is done). ``--resume`` goes on from it: the interrupted chunk is
  simulated again from its start, so the result is that of an uninterrupted run, bit for bit.
- ``result.npz``: every link's counts (written atomically, then ``segment.json``: a
  segment is done when its ``segment.json`` says ``completed``).
- ``segment.json``: what was run, how it ended, its wall time, its distance and speed, the
  convergence snapshots (the damage per km after each chunk).
"""

from __future__ import annotations

import functools
import os
import pickle
import resource
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from trackchain.app.ensemble import link_stress_setup
from trackchain.io.files import atomic_path, write_json
from trackchain.params import Params

CHECKPOINT, RESULT, SEGMENT_JSON = "checkpoint.pkl", "result.npz", "segment.json"
MIN_DISTANCE_M = 1e-3  # m a segment's counted window must drive (a damage per km needs it)


@dataclass(frozen=True)
class Job:
    """A segment's run: the segment's name, the ensemble member (0 unperturbed), its
    perturbation seed, its parameters, the transient (s), the links counted, the steps of a
    chunk, its folder, and the mission's digest and the code version that mark it."""

    segment: str
    member: int
    seed: int
    params: Params
    transient: float
    links: tuple[int, ...]
    chunk_steps: int
    folder: Path
    digest: str
    version: str
    threads: int = 0  # numba's threads for the counts (0: numba's default)


# the stress model of a link, built once a process for all its segments' runs
stress_setup = functools.lru_cache(maxsize=2)(link_stress_setup)


def _distance(chassis: np.ndarray, t0: float) -> tuple[float, float]:
    """The chassis centre's path length (m, horizontal) from t0 on, and its mean speed."""
    c = chassis[chassis[:, 0] >= t0 - 1e-12]
    if len(c) < 2:
        return 0.0, 0.0
    d = float(np.sum(np.hypot(np.diff(c[:, 1]), np.diff(c[:, 3]))))
    return d, d / float(c[-1, 0] - c[0, 0])


def forward_speed(chassis: np.ndarray) -> np.ndarray:
    """The chassis' speed along its own x axis (m/s) at each of its records (m, 14)
    (``trackchain.model.chunked.CHASSIS_COLUMNS``: velocity, then the x axis)."""
    return np.sum(chassis[:, 4:7] * chassis[:, 7:10], 1)


def closed_damage(full: np.ndarray, residue: np.ndarray, residue_n: np.ndarray, sn
                  ) -> np.ndarray:
    """A segment's counts (..., 4) per repeat of its history: its full cycles and the
    cycles its residue closes with itself when the history repeats (the residue joined to
    itself, :func:`trackchain.postproc.kernels.join_residues`, the standard repeat rule);
    full (L, E, 4), residue (L, E, m) with lengths (L, E)."""
    from trackchain.postproc.kernels import join_residues

    out = full.copy()
    for li in range(len(full)):
        v, n = residue[li].astype(float), residue_n[li].astype(np.int64)
        closed, _, _ = join_residues([(v, n), (v, n)], sn, end=False)
        out[li, :, [0, 1, 3]] += closed[:, [0, 1, 3]].T
        out[li, :, 2] = np.maximum(out[li, :, 2], closed[:, 2])
    return out


def snapshot(res, distance_m: float, sn) -> dict:
    """The convergence numbers of a count so far: per link the largest damage per km over
    its elements (dynamic, static; the residue closed by the repeat rule, and counted as
    half cycles), the named elements' (L, P) damage per km."""
    km = max(distance_m, 1e-9) / 1e3
    closed = closed_damage(res.full_dynamic, res.residue_dynamic, res.residue_dynamic_n, sn)
    closed_s = closed_damage(res.full_static, res.residue_static, res.residue_static_n, sn)
    return {"counted_s": res.counted_s, "distance_m": distance_m, "rss_MB": _rss_mb(),
            "link_damage_per_km": (closed[..., 0].max(1) / km).tolist(),
            "link_damage_per_km_half_residue": (res.fatigue_dynamic[..., 0].max(1) / km
                                                ).tolist(),
            "link_damage_per_km_static": (closed_s[..., 0].max(1) / km).tolist(),
            "named_damage_per_km": (closed[:, res.elements, 0] / km).tolist()}


def _rss_mb() -> float | None:
    """This process's resident memory now (MB; Linux), None where it cannot be read."""
    try:
        pages = int(Path("/proc/self/statm").read_text().split()[1])
    except (OSError, ValueError, IndexError):
        return None
    return pages * os.sysconf("SC_PAGE_SIZE") / 1e6


def read_status(folder: Path) -> dict | None:
    """The segment's segment.json, or None."""
    import json

    p = folder / SEGMENT_JSON
    return json.loads(p.read_text()) if p.is_file() else None


def _write_pickle(path: Path, data) -> None:
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        pickle.dump(data, f, protocol=5)


def _folder_bytes(folder: Path) -> int:
    """The folder's files but the checkpoint (the state of an unfinished run)."""
    return sum(p.stat().st_size for p in folder.rglob("*") if p.is_file()
               and p.name != CHECKPOINT and not p.name.startswith("."))


def run_segment(job: Job, progress: bool = False) -> dict:
    """Run (or go on with) one segment's member; returns its segment.json. Never raises for
    a failed or interrupted run: segment.json says when and why (``completed`` false), the
    checkpoint of the last whole chunk kept for ``--resume``."""
    from trackchain.model.chunked import ChunkedRun
    from trackchain.model.simulate import Perturbation
    from trackchain.model.solver import stop_on_signals
    from trackchain.postproc.streaming import VehicleStream

    folder = job.folder
    folder.mkdir(parents=True, exist_ok=True)
    status = read_status(folder)
    if status is not None and status.get("completed"):
        return status
    t_start = time.perf_counter()
    if job.threads:
        import numba

        numba.set_num_threads(min(job.threads, numba.config.NUMBA_NUM_THREADS))
    perturbation = Perturbation(job.seed) if job.seed else None
    run = ChunkedRun(job.params, job.chunk_steps, perturbation)
    model, picks = stress_setup(job.params.link)
    rows = [run.loads.rec.links.index(k) for k in job.links]
    sn = job.params.fatigue
    stream = VehicleStream(model, picks, job.links, sn, run.h, job.transient,
                           job.chunk_steps + 1)
    chassis, snaps, wall_before, chunks = [], [], 0.0, 0
    parts = {"simulate_s": 0.0, "count_s": 0.0, "checkpoint_s": 0.0}
    cp_path = folder / CHECKPOINT
    resumed_from = None
    if cp_path.is_file():
        with open(cp_path, "rb") as f:
            cp = pickle.load(f)
        if cp["digest"] != job.digest or cp["version"] != job.version:
            raise RuntimeError(f"{cp_path}: a checkpoint of another mission or version")
        run.restore(cp["run"])
        stream.counts, stream.samples, stream.counted = cp["counts"], cp["samples"], cp[
            "counted"]
        chassis, snaps, wall_before, chunks = (cp["chassis"], cp["snapshots"], cp["wall_s"],
                                               cp["chunks"])
        parts = cp["parts"]
        resumed_from = run.done * run.h
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=run.steps, initial=run.done, unit="step", mininterval=2.0,
                   desc=f"{job.segment} m{job.member}")
    write_json(folder / SEGMENT_JSON, _status(job, run, False, "running", chassis, snaps,
                                              wall_before, chunks, resumed_from, None, parts))
    t_run = time.perf_counter()
    with stop_on_signals(run.stop):
        while not run.finished:
            chunk = run.next_chunk()
            if not chunk.ok:  # failed or stopped: the partial chunk is not counted
                break
            t_post = time.perf_counter()
            stream.feed(chunk.compact[rows], chunk.time)
            chassis.append(chunk.chassis)
            chunks += 1
            all_ch = np.concatenate(chassis)
            if stream.counted:
                snaps.append(snapshot(stream.result(), _distance(all_ch, job.transient)[0],
                                      sn))
            parts["simulate_s"] += chunk.wall_s
            parts["count_s"] += time.perf_counter() - t_post
            wall = wall_before + time.perf_counter() - t_run
            if not run.finished:
                t_cp = time.perf_counter()
                _write_pickle(cp_path, {
                    "digest": job.digest, "version": job.version, "run": run.checkpoint(),
                    "counts": stream.counts, "samples": stream.samples,
                    "counted": stream.counted, "chassis": chassis, "snapshots": snaps,
                    "wall_s": wall, "chunks": chunks, "parts": parts})
                parts["checkpoint_s"] += time.perf_counter() - t_cp
                write_json(folder / SEGMENT_JSON, _status(
                    job, run, False, "running", chassis, snaps, wall, chunks, resumed_from,
                    None, parts))
            if bar is not None:
                bar.update(run.done - bar.n)
    if bar is not None:
        bar.close()
    wall = wall_before + time.perf_counter() - t_run
    ok = run.ok and run.done >= run.steps
    moved = _distance(np.concatenate(chassis), job.transient)[0] if chassis else 0.0
    if ok and moved < MIN_DISTANCE_M:
        ok = False  # no damage per km of a vehicle that did not move
        run.message = (f"the chassis drove {moved:.3g} m in the counted window (less than "
                       f"{MIN_DISTANCE_M:g} m): no damage per km; stuck, or a speed too low")
    if ok:
        res = stream.result()
        with atomic_path(folder / RESULT) as tmp, open(tmp, "wb") as f:
            np.savez(f, **{k: getattr(res, k) for k in (
                "links", "elements", "named_dynamic", "named_static", "peak_dynamic",
                "peak_static", "fatigue_dynamic", "fatigue_static", "full_dynamic",
                "full_static", "residue_dynamic", "residue_dynamic_n", "residue_static",
                "residue_static_n")}, names=np.array(res.names),
                     chassis=np.concatenate(chassis))
    status = _status(job, run, ok, "completed" if ok else run.message, chassis, snaps, wall,
                     chunks, resumed_from, time.perf_counter() - t_start, parts)
    write_json(folder / SEGMENT_JSON, status)  # done: then its checkpoint can go
    if ok:
        cp_path.unlink(missing_ok=True)
    return status


def _status(job: Job, run, completed: bool, message: str, chassis: list, snaps: list,
            wall: float, chunks: int, resumed_from, process_s, parts: dict) -> dict:
    ch = np.concatenate(chassis) if chassis else np.zeros((0, 14))
    dist, speed = _distance(ch, job.transient)
    sim_s = run.done * run.h
    return {
        "segment": job.segment, "member": job.member, "seed": job.seed,
        "completed": completed, "message": message, "digest": job.digest,
        "trackchain_version": job.version, "simulated_s": sim_s,
        "t_end_s": run.steps * run.h, "transient_s": job.transient,
        "counted_s": max(0.0, sim_s - job.transient), "distance_m": dist,
        "mean_speed_mps": speed, "chunks": chunks, "chunk_steps": job.chunk_steps,
        "wall_s": wall, "wall_s_per_simulated_s": wall / sim_s if sim_s else None,
        "process_wall_s": process_s, "resumed_from_s": resumed_from,
        "wall_parts_s": dict(parts),
        "peak_memory_MB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "folder_MB": _folder_bytes(job.folder) / 1e6, "pid": os.getpid(),
        "checkpoint_MB": ((job.folder / CHECKPOINT).stat().st_size / 1e6
                          if (job.folder / CHECKPOINT).is_file() else None),
        "speed_check": speed_check(ch, job.transient),
        "snapshots": finite_json(snaps),
    }


def finite_json(x):
    """``x`` with every infinite or NaN float as None, for JSON that other tools read: a
    life of None is infinite (no damage counted), a damage of None infinite (a cycle's mean
    at or above R_m under Goodman: the life there is 0)."""
    if isinstance(x, dict):
        return {k: finite_json(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [finite_json(v) for v in x]
    if isinstance(x, float) and not np.isfinite(x):
        return None
    return x


def json_damage(v) -> np.ndarray:
    """Damages as :func:`finite_json` wrote them (None: infinite) back as floats."""
    return np.nan_to_num(np.array(v, dtype=object).astype(float), nan=np.inf)


def speed_check(chassis: np.ndarray, transient: float) -> dict | None:
    """The start-up rule's check: the chassis' mean forward speed (m/s, along its x axis)
    over the first and the second half of the counted window and their relative
    difference (a transient not yet over shows as a rising first half)."""
    c = chassis[chassis[:, 0] >= transient - 1e-12]
    if len(c) < 4:
        return None
    v = np.abs(forward_speed(c))
    half = len(v) // 2
    a, b = float(v[:half].mean()), float(v[half:].mean())
    return {"first_half_mps": a, "second_half_mps": b,
            "relative_difference": (b - a) / max(b, 1e-12)}
