"""What compliant pins change: ensembles of RUNS perturbed runs (seed 0 the unperturbed one)
of the paper's forward case and the turning case, with revolute and with bushing pins, and
one run of the forward case per bushing tilt stiffness of the sweep, on a Dask cluster
(:func:`trackchain.app.pins_study.pins_study`). Writes ``OUT`` (JSON): every run's values
(mode 1's share of link 50's modal forces and response, the pins' out-of-plane moments and
forces, link 50's named-element peaks, the chassis speed) and their distributions, and
its figure (:func:`trackchain.visuals.pins.draw_pins_study`)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from trackchain.app.args import HelpFormatter
from trackchain.errors import InputError
from trackchain.io.files import write_json


def main(argv: Sequence[str] | None = None) -> int:
    from trackchain.app.pins_study import TILTS, pins_study

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    ap.add_argument("--runs", type=int, default=4, help="runs in each ensemble")
    ap.add_argument("--tilts", default=",".join(f"{k:g}" for k in TILTS),
                    help="tilt stiffnesses of the sweep, N m/rad ('' for none)")
    ap.add_argument("--workers", type=int, default=2, help="local Dask workers")
    ap.add_argument("--scheduler", default=None, help="a Dask scheduler's address instead")
    ap.add_argument("--t-end", type=float, default=None, help="simulated time, s (default: "
                    "3.5 s)")
    ap.add_argument("--only", default=None, metavar="NAMES", help="only these configurations "
                    "(comma-separated, e.g. 'tilt 5.04e+09,stiff bushing'), merged into an "
                    "existing OUT (its other configurations kept)")
    ap.add_argument("--out", default="benchmarks/pins_study.json", help="JSON file")
    ap.add_argument("--figure", default=None, metavar="PNG", help="the study's figure "
                    "(default: beside the JSON file, pins_study.png)")
    args = ap.parse_args(argv)
    try:
        if args.runs < 1:
            raise InputError(f"runs = {args.runs}: must be >= 1")
        tilts = [float(x) for x in args.tilts.split(",") if x.strip()]
        only = None if args.only is None else [x.strip() for x in args.only.split(",")]
        data = pins_study(args.runs, tilts, args.workers, args.scheduler, args.t_end, only)
        if only is not None and Path(args.out).is_file():
            import json

            old = json.loads(Path(args.out).read_text())
            data["configurations"] = {**old["configurations"], **data["configurations"]}
            data["wall_s"] = old.get("wall_s", 0.0) + data["wall_s"]
    except (InputError, ValueError) as exc:
        print(f"pins_study: bad input: {exc}", file=sys.stderr)
        return 2
    write_json(Path(args.out), data)
    from trackchain.visuals.pins import draw_pins_study

    draw_pins_study(data, args.figure or Path(args.out).with_suffix(".png"))
    failed = [(n, m["seed"], m["message"]) for n, c in data["configurations"].items()
              for m in c["members"] if not m["completed"] and (only is None or n in only)]
    print(f"written: {args.out} ({len(failed)} failed runs{': ' if failed else ''}"
          f"{failed if failed else ''})")
    return 0 if not failed else 1


if __name__ == "__main__":
    sys.exit(main())
