"""An ensemble of vehicle runs that differ by a perturbation below the solver's resolution:
how much the contact ranking moves when nothing but round-off changes.

Run k (0 ... RUNS-1) starts with every moving body shifted by one and the same seeded random
vector of norm SIZE m (``trackchain.model.simulate.Perturbation``, seed SEED + k; seed 0
is the unperturbed run): the joints stay exactly closed and the shift is below the link pins'
mismatch that Newton's tolerance leaves at every step (~3e-9 m). Each run's contact ranking
(``trackchain.postproc.ranking.contact_ranking``: per kind the median and 90th percentile of
the per-link peaks over the links, and how many links each wheel kind loads hardest) is
kept, the run's records are not. Writes ``OUT/ensemble.json`` (the settings, each run's
ranking, per-link peaks and wall time, and the spread over the runs), rewritten after every
run, and ``OUT/ensemble.png``.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from trackchain.app.args import HelpFormatter
from trackchain.app.jobs import checked_params
from trackchain.errors import InputError
from trackchain.io.files import write_json
from trackchain.params import load_params


def run_member(params, seed: int, size: float, progress: bool) -> dict:
    """One perturbed run: its perturbation, ranking, per-link peaks and wall time (the
    records are dropped)."""
    from trackchain.model.simulate import Perturbation, run
    from trackchain.postproc.ranking import contact_ranking, per_link_peaks

    pert = Perturbation(seed, size)
    res = run(params, progress=progress, perturbation=pert)
    rec = res.record
    peaks = per_link_peaks(rec.contact.force_peak)
    return {"seed": seed, "size_m": size, "shift_m": pert.vector().tolist(),
            "completed": res.completed, "message": res.message, "steps": res.steps,
            "wall_s": res.wall_s,
            "ranking": contact_ranking(rec.contact.force_peak, rec.kinds,
                                       link_numbers=rec.contact.link_number,
                                       reference_link=params.track.reference_link),
            "per_link_peak_N": {k: peaks[i].tolist() for i, k in enumerate(rec.kinds)},
            "link_number": rec.contact.link_number.tolist()}


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    ap.add_argument("--runs", type=int, default=5, help="runs in the ensemble")
    ap.add_argument("--seed", type=int, default=0, help="seed of the first run (0: the "
                    "unperturbed run); run k uses SEED + k")
    ap.add_argument("--size", type=float, default=1e-9, help="norm of the initial shift, m")
    ap.add_argument("--t-end", type=float, default=None, help="simulated time, s (default: "
                    "[simulation] t_end, 3.5 s)")
    ap.add_argument("--config", default=None, help="parameter file (default: paper vehicle)")
    ap.add_argument("--out", default="results/ensemble", help="output folder")
    ap.add_argument("--no-progress", action="store_true")
    args = ap.parse_args(argv)
    out = Path(args.out)
    try:
        if args.runs < 1:
            raise InputError(f"runs = {args.runs}: must be at least 1")
        if args.seed < 0:
            raise InputError(f"seed = {args.seed}: must be 0 or more")
        if not (math.isfinite(args.size) and args.size >= 0):
            raise InputError(f"size = {args.size}: must be a finite length >= 0 m")
        # no every-step records: nothing here reads them (recording never changes a run)
        params = checked_params(load_params(args.config), args.t_end, None, None, "")
    except InputError as exc:
        print(f"ensemble: bad input: {exc}", file=sys.stderr)
        return 2
    import trackchain
    from trackchain.model.assembly import exudyn_version
    from trackchain.postproc.ranking import ensemble_spread
    from trackchain.visuals.ensemble import draw_ensemble

    sim = params.simulation
    settings = {"runs": args.runs, "seed": args.seed, "size_m": args.size,
                "seeds": [args.seed + k for k in range(args.runs)],
                "perturbation": "every moving body's initial position shifted by the same "
                                "seeded random vector of norm size_m (seed 0: none)",
                "t_end": sim.t_end, "dt": sim.dt, "output_dt": sim.output_dt,
                "newton_tolerance": sim.newton_tolerance, "config": args.config,
                "links": params.links.model, "trackchain_version": trackchain.__version__,
                "exudyn_version": exudyn_version()}
    members: list[dict] = []
    t0 = time.perf_counter()
    for seed in settings["seeds"]:
        m = run_member(params, seed, args.size, not args.no_progress)
        members.append(m)
        r = m["ranking"]
        print(f"seed {seed}: {'completed' if m['completed'] else m['message']}, "
              f"{m['wall_s']:.0f} s; largest wheel force: "
              + ", ".join(f"{k} {v}" for k, v in r["largest_wheel_kind"].items())
              + "; median peak: " + ", ".join(f"{k} {v['median_N'] / 1e3:.1f}"
                                             for k, v in r["per_kind"].items()) + " kN",
              flush=True)
        data = {"settings": settings, "complete": len(members) == args.runs,
                "wall_s": time.perf_counter() - t0, "runs": members,
                "spread": ensemble_spread([x["ranking"] for x in members])}
        write_json(out / "ensemble.json", data)
    draw_ensemble([m["ranking"] for m in members], out / "ensemble.png",
                  f"Contact ranking over {args.runs} runs perturbed by {args.size:g} m "
                  f"(t_end {sim.t_end:g} s)", [f"seed {m['seed']}" for m in members])
    print(f"written: {out}/ensemble.json, ensemble.png")
    failed = [m["seed"] for m in members if not m["completed"]]
    if failed:
        print(f"ensemble: runs with seeds {failed} did not complete", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
