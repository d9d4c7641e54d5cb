"""An ensemble of the paper run's stresses: RUNS runs that differ by a shift of the initial
state below the solver's resolution (seed 0 the unperturbed run), on a Dask cluster, each
reduced to every link's named-element stresses from its every-step loads
(:func:`trackchain.app.ensemble.stress_ensemble`). Writes ``OUT/ensemble_stress.json``
(the statistics, how the medians move from 4 to 8 to 16 runs, the cost per run, every run's
values) and ``OUT/ensemble_ratios.png``."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from trackchain.app.args import HelpFormatter
from trackchain.app.jobs import checked_params
from trackchain.errors import InputError
from trackchain.io.files import write_json
from trackchain.params import load_params


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    ap.add_argument("--runs", type=int, default=16, help="runs in the ensemble")
    ap.add_argument("--sizes", default="4,8,16", help="ensemble sizes whose medians are "
                    "compared (the first runs)")
    ap.add_argument("--workers", type=int, default=2, help="local Dask workers")
    ap.add_argument("--scheduler", default=None, help="a Dask scheduler's address instead")
    ap.add_argument("--t-end", type=float, default=None, help="simulated time, s (default: "
                    "3.5 s)")
    ap.add_argument("--out", default="results/ensemble_stress", help="output folder")
    args = ap.parse_args(argv)
    from trackchain.app.ensemble import stress_ensemble
    from trackchain.visuals.ensemble import draw_distributions

    try:
        sizes = [int(x) for x in args.sizes.split(",")]
        params = checked_params(load_params(), args.t_end, None, None, "")
        data = stress_ensemble(params, args.runs, args.workers, args.scheduler, sizes=sizes)
    except (InputError, ValueError) as exc:
        print(f"ensemble_stress: bad input: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out)
    write_json(out / "ensemble_stress.json", data)
    used = [m for m in data["members"] if m.get("values")]
    if used:
        draw_distributions(used, out / "ensemble_ratios.png",
                           f"Dynamic/static ratio of every link, {len(used)} runs")
    print(f"written: {out}/ensemble_stress.json ({data['used']} of {data['runs']} runs used)")
    return 0 if not data["failed"] else 1


if __name__ == "__main__":
    sys.exit(main())
