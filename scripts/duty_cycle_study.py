"""The duty cycle's measurements (docs/duty-cycle.md), into one JSON file:

- ``restart``: the paper's forward run in one solve, in chunks (the duty cycle's runs) and
  perturbed (the ensemble), side by side: does running in chunks move the results beyond
  the ensemble's spread?
- ``summary RUN_DIR``: a finished ``trackchain duty-cycle`` run's life table, cost and
  segment-length convergence.

``python scripts/duty_cycle_study.py restart`` then
``python scripts/duty_cycle_study.py summary results/mil`` (each merges its key into OUT)."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from trackchain.app.args import HelpFormatter
from trackchain.io.files import write_json


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    ap.add_argument("what", choices=("restart", "summary"))
    ap.add_argument("run_dir", nargs="?", default=None, help="summary: the run folder")
    ap.add_argument("--t-end", type=float, default=3.5, help="restart: simulated time, s")
    ap.add_argument("--chunk", type=float, default=1.0, help="restart: chunk, s")
    ap.add_argument("--seeds", default="1,2,3", help="restart: the perturbed runs' seeds")
    ap.add_argument("--out", default="benchmarks/duty_cycle.json", help="JSON file")
    args = ap.parse_args(argv)
    from trackchain.app.duty import studies
    from trackchain.params import load_params

    if args.what == "summary":
        if args.run_dir is None or not (Path(args.run_dir) / "life.json").is_file():
            print(f"duty_cycle_study: run_dir = {args.run_dir!r}: not a finished duty-cycle "
                  "run (no life.json)", file=sys.stderr)
            return 2
        result = studies.run_summary(Path(args.run_dir))
    else:
        seeds = tuple(int(s) for s in args.seeds.split(",") if s)
        result = studies.restart_study(load_params(), args.chunk, args.t_end, seeds)
    out = Path(args.out)
    data = json.loads(out.read_text()) if out.is_file() else {}
    data[args.what] = result
    write_json(out, data)
    print(f"written: {out} [{args.what}]")
    return 0


if __name__ == "__main__":
    sys.exit(main())
