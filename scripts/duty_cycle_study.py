"""The duty cycle's measurements (docs/duty-cycle.md), into one JSON file:

- ``restart``: the paper's forward run in one solve, in chunks (the duty cycle's runs) and
  perturbed (the ensemble), side by side: does running in chunks move the results beyond
  the ensemble's spread?
- ``summary RUN_DIR``: a finished ``trackchain duty-cycle`` run's life table, cost and
  segment-length convergence.
- ``length RUN_DIR``: the segment-length study of a one-segment run whose members drive
  their own road realisations (``benchmarks/duty_gravel_length.toml``, ``--ensemble 2``):
  the members pooled at each counted length, L against 2 L, the blocks' spread.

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
    ap.add_argument("what", choices=("restart", "summary", "length"))
    ap.add_argument("run_dir", nargs="?", default=None, help="summary, length: the run folder")
    ap.add_argument("--t-end", type=float, default=3.5, help="restart: simulated time, s")
    ap.add_argument("--chunk", type=float, default=1.0, help="restart: chunk, s")
    ap.add_argument("--seeds", default="1,2,3", help="restart: the perturbed runs' seeds")
    ap.add_argument("--block", type=float, default=10.0,
                    help="length: the blocks of counted driving, s")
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
    elif args.what == "length":
        if args.run_dir is None or not (Path(args.run_dir) / "segments").is_dir():
            print(f"duty_cycle_study: run_dir = {args.run_dir!r}: not a duty-cycle run "
                  "folder (no segments/)", file=sys.stderr)
            return 2
        if not 0 < args.block <= 600:
            print(f"duty_cycle_study: --block {args.block:g}: must lie in (0, 600] s",
                  file=sys.stderr)
            return 2
        try:
            result = studies.length_study(Path(args.run_dir), args.block)
        except ValueError as exc:
            print(f"duty_cycle_study: {exc}", file=sys.stderr)
            return 2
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
