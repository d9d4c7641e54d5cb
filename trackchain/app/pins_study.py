"""What compliant pins change (``scripts/pins_study.py``, docs/findings.md "Compliant pins"):
ensembles of perturbed runs of the paper case and the turning case with revolute and with
bushing pins, and a sweep of the bushings' tilt stiffness, on a Dask cluster; each run keeps
:func:`trackchain.postproc.pins.pin_study_values` of its reference link."""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from trackchain.app.ensemble import PERTURBATION_M
from trackchain.params import Params, load_params, with_changes

# N m/rad: Chrono M113's 300 (soft rubber), two decades apart, the packaged 5.04e5 (the
# radial stiffness at the pin ends), towards the rigid limit
TILTS = (300.0, 5.04e3, 5.04e5, 5.04e7, 5.04e9)
# towards the rigid limit of every component: "stiff", radial and axial twice the paper's
# cut joint (1.3e8 N/m), tilt 1e3 times the packaged value; "rigid", the chain as stretchy
# as the revolute one (whose only compliance is the cut, 1.3e8 N/m: 42 bushings in series
# need 42 x 1.3e8 = 5.5e9 N/m each), tilt 1e4 times
STIFF = {"stiff bushing": {"radial_stiffness": 2.6e8, "axial_stiffness": 2.6e8,
                           "tilt_stiffness": 5.04e8},
         "rigid bushing": {"radial_stiffness": 5.5e9, "axial_stiffness": 5.5e9,
                           "tilt_stiffness": 5.04e9}}


def configurations(runs: int, tilts: Sequence[float] = TILTS, t_end: float | None = None
                   ) -> dict[str, tuple[Params, list[int]]]:
    """Name -> (parameters, seeds): ``runs`` seeds of forward and turning with revolute and
    bushing pins, one seed (0) of forward with bushings of each tilt in ``tilts`` and, with
    a sweep, one of forward with each of the ``STIFF`` bushings."""
    base = load_params()
    if t_end is not None:
        base = with_changes(base, simulation__t_end=t_end)
    seeds = list(range(runs))
    out = {}
    for case in ("forward", "turning"):
        for pins in ("revolute", "bushing"):
            out[f"{case} {pins}"] = (with_changes(base, case__name=case, pins__model=pins),
                                     seeds)
    for k in tilts:
        out[f"tilt {k:g}"] = (with_changes(base, pins__model="bushing",
                                           pins__tilt_stiffness=float(k)), [0])
    for name, values in STIFF.items() if tilts else ():  # the sweep's rigid end
        out[name] = (with_changes(base, pins__model="bushing",
                                  **{f"pins__{k}": v for k, v in values.items()}), [0])
    return out


def study_member(params: Params, seed: int, size: float = PERTURBATION_M) -> dict:
    """One perturbed run, its reference link post-processed (10 modes, the corrected
    stress) and its :func:`pin_study_values`; never raises (a failure is reported)."""
    t0 = time.perf_counter()
    try:
        from trackchain.model.simulate import Perturbation, run
        from trackchain.postproc.pins import pin_study_values
        from trackchain.postproc.pipeline import postprocess_link

        res = run(params, progress=False, perturbation=Perturbation(seed, size))
        values = None
        if res.completed:
            post = postprocess_link(res.record, params.track.reference_link, 10)
            values = pin_study_values(res.record, post)
        return {"seed": seed, "completed": res.completed, "message": res.message,
                "wall_s": time.perf_counter() - t0,
                "sim_wall_s_per_simulated_s": res.wall_split()["wall_s"] / params.simulation.t_end,
                "values": values}
    except Exception as exc:  # noqa: BLE001 - reported, the study goes on
        return {"seed": seed, "completed": False, "message": f"{type(exc).__name__}: {exc}",
                "wall_s": time.perf_counter() - t0, "values": None}


def distribution(members: list[dict]) -> dict:
    """Median, min and max over the completed members of every scalar value."""
    from trackchain.app.sweep import _leaves

    rows = [{k: float(v) for k, v in _leaves(m["values"]).items()
             if isinstance(v, (int, float))} for m in members if m["values"] is not None]
    if not rows:
        return {}
    return {k: {"median": float(np.median([r[k] for r in rows])),
                "min": float(min(r[k] for r in rows)), "max": float(max(r[k] for r in rows))}
            for k in rows[0]}


def pins_study(runs: int = 4, tilts: Sequence[float] = TILTS, workers: int = 2,
               scheduler: str | None = None, t_end: float | None = None,
               only: Sequence[str] | None = None) -> dict:
    """Every configuration's members (``only``: those named) on a Dask cluster and their
    distributions."""
    from trackchain.app.cluster import client
    from trackchain.errors import InputError

    configs = configurations(runs, tilts, t_end)
    if only is not None:
        unknown = sorted(set(only) - set(configs))
        if unknown:
            raise InputError(f"only = {unknown[0]!r}: no such configuration (known: "
                             f"{', '.join(configs)})")
        configs = {k: v for k, v in configs.items() if k in only}
    cl, cluster = client(scheduler, workers)
    t0 = time.perf_counter()
    try:
        futures = {name: [cl.submit(study_member, p, s, pure=False) for s in seeds]
                   for name, (p, seeds) in configs.items()}
        members = {name: [f.result() for f in fs] for name, fs in futures.items()}
    finally:
        cl.close()
        if cluster is not None:
            cluster.close()
    return {"runs": runs, "tilts_Nm_per_rad": list(tilts), "workers": workers,
            "wall_s": time.perf_counter() - t0,
            "configurations": {name: {"members": m, "distribution": distribution(m)}
                               for name, m in members.items()}}
