"""An ensemble of perturbed runs of one case, on a Dask cluster (``reproduce --ensemble N``,
scripts/ensemble.py): run k has the initial state shifted by ``Perturbation(seed k, size)``
(seed 0: the unperturbed run), keeps only its member values
(:func:`trackchain.postproc.ensemble.member_values`), not its records; a run that fails or
raises is returned as failed with its message, and the others are used."""

from __future__ import annotations

import time
from collections.abc import Sequence

from trackchain.params import ParameterError, Params

DEFAULT_RUNS = 4  # reproduce --ensemble: the README states why (docs/link-stress.md section 19)
PERTURBATION_M = 1e-9  # the initial shift's norm, below the solver's resolution
MAX_RUNS = 64


def check_runs(runs: int) -> int:
    """``runs`` (the ensemble size) checked: an integer in [1, MAX_RUNS]."""
    if not (isinstance(runs, int) and not isinstance(runs, bool) and 1 <= runs <= MAX_RUNS):
        raise ParameterError(f"ensemble = {runs!r}: must be an integer in [1, {MAX_RUNS}] "
                             "(1: the single unperturbed run)")
    return runs


def link_stress_setup(link):
    """The reported route's stress model of the paper mesh of ``link`` ([link] parameters)
    and its named elements."""
    from trackchain.fe_link.link import build_link
    from trackchain.postproc import link_stress as ls
    from trackchain.postproc.pipeline import element_picks

    fe = build_link(link, "paper")
    return ls.stress_model(fe, ls.STRESS_MODES["corrected"]), element_picks(fe)


def stress_setup(params: Params):
    """:func:`link_stress_setup` of ``params``' link."""
    return link_stress_setup(params.link)


def values_of_record(rec, params: Params) -> dict:
    """The member values of a run record (the main run's, read back from its results)."""
    from trackchain.postproc.ensemble import member_values

    model, picks = stress_setup(params)
    return member_values(rec, model, picks)


def member_job(params: Params, seed: int, size: float = PERTURBATION_M) -> dict:
    """One perturbed run and its member values (records dropped); never raises: an
    exception is a failed member with its message."""
    t0 = time.perf_counter()
    try:
        from trackchain.model.simulate import Perturbation, run

        res = run(params, progress=False, perturbation=Perturbation(seed, size))
        values = values_of_record(res.record, params) if res.completed else None
        return {"seed": seed, "completed": res.completed, "message": res.message,
                "steps": res.steps, "wall_s": time.perf_counter() - t0, "values": values}
    except Exception as exc:  # noqa: BLE001 - reported, the ensemble goes on
        return {"seed": seed, "completed": False, "message": f"{type(exc).__name__}: {exc}",
                "steps": 0, "wall_s": time.perf_counter() - t0, "values": None}


class Members:
    """Perturbed runs submitted to a Dask cluster (a local one of ``workers`` processes, or
    ``scheduler``'s); :meth:`gather` waits for them, in seed order."""

    def __init__(self, params: Params, seeds: Sequence[int], workers: int = 1,
                 scheduler: str | None = None, size: float = PERTURBATION_M) -> None:
        self.seeds = list(seeds)
        self.client = self.cluster = None
        self.futures = []
        if self.seeds:
            from trackchain.app.cluster import client

            self.client, self.cluster = client(scheduler, workers)
            self.futures = [self.client.submit(member_job, params, s, size, pure=False)
                            for s in self.seeds]

    def gather(self) -> list[dict]:
        out = []
        for seed, fut in zip(self.seeds, self.futures):
            try:
                out.append(fut.result())
            except Exception as exc:  # noqa: BLE001 - a lost worker: reported as failed
                out.append({"seed": seed, "completed": False, "steps": 0, "wall_s": 0.0,
                            "message": f"{type(exc).__name__}: {exc}", "values": None})
        self.close()
        return out

    def close(self) -> None:
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()
        self.client = self.cluster = None


def stress_ensemble(params: Params, runs: int, workers: int = 2, scheduler: str | None = None,
                    size: float = PERTURBATION_M, sizes: Sequence[int] = (4, 8, 16)) -> dict:
    """``runs`` perturbed runs (seeds 0 ... runs - 1) of ``params`` on a Dask cluster, their
    member values, the ensemble's statistics
    (:func:`trackchain.postproc.ensemble.ensemble_summary`), the convergence of its medians
    with the ensemble size (:func:`~trackchain.postproc.ensemble.median_convergence` over
    the first ``sizes`` runs) and the cost per run (wall s in a worker)."""
    from trackchain.postproc.ensemble import ensemble_summary, median_convergence

    check_runs(runs)
    t0 = time.perf_counter()
    members = Members(params, range(runs), workers, scheduler, size).gather()
    wall = [m["wall_s"] for m in members if m["completed"]]
    out = ensemble_summary(members, params.track.reference_link)
    out["convergence"] = {q: median_convergence(members, sizes, q,
                                                params.track.reference_link)
                          for q in ("ratio", "dynamic_Pa")}
    out["cost_per_run_s"] = {"median": float(sorted(wall)[len(wall) // 2]) if wall else None,
                             "workers": workers, "wall_s": time.perf_counter() - t0}
    out["members"] = members
    return out
