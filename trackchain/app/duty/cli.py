"""``trackchain duty-cycle``: a duty cycle's life in km (docs/duty-cycle.md)."""

from __future__ import annotations

import argparse
import json
import sys

from trackchain.app.args import add_progress, subparser
from trackchain.errors import InputError

DEFAULT_WORKERS = 2


def add_duty_cycle(sub) -> None:
    """Register ``trackchain duty-cycle`` on the sub-parsers ``sub``."""
    p = subparser(sub, "duty-cycle", "a link's life in km over a duty cycle of terrains and "
                  "manoeuvres: every segment run, every link counted, the life report")
    p.add_argument("file", nargs="?", default=None, metavar="FILE",
                   help="the duty-cycle file (TOML, docs/duty-cycle.md); optional with "
                   "--resume (the run's own copy is used)")
    p.add_argument("--out", default=None, metavar="DIR", help="the run folder (default: "
                   "./results/duty-cycle-<timestamp>)")
    p.add_argument("--resume", default=None, metavar="DIR", help="go on with the run in DIR "
                   "from its segments' last checkpoints (refused if its parameters or the "
                   "code version changed)")
    p.add_argument("--ensemble", type=int, default=None, metavar="N", help="runs per "
                   "segment: the unperturbed one and N - 1 with the initial state shifted by "
                   "1e-9 m (the life's spread) (default: 1)")
    p.add_argument("--workers", type=int, default=DEFAULT_WORKERS, metavar="N",
                   help="local Dask worker processes, one segment run each at a time (1: "
                   "the runs one after the other in this process)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help="a running Dask "
                   "scheduler instead of a local cluster")
    p.add_argument("--force", action="store_true", help="replace an existing run folder")
    add_progress(p)
    p.set_defaults(func=cmd_duty_cycle)


def cmd_duty_cycle(args: argparse.Namespace) -> int:
    """Exit 0 with the life written, 1 if a segment failed, 130/143 after SIGINT/SIGTERM
    (every whole chunk kept: ``--resume DIR`` goes on), 2 on bad input before any run."""
    from trackchain.app.duty.mission import run_mission
    from trackchain.app.jobs import default_out
    from trackchain.model.solver import STOP_SIGNALS

    if args.resume is not None and args.out is not None and args.out != args.resume:
        raise InputError(f"out = {args.out!r}: with --resume the run folder is {args.resume!r}")
    if args.workers < 1:
        raise InputError(f"workers = {args.workers!r}: must be at least 1")
    out = args.resume or args.out or default_out("duty-cycle")
    life = run_mission(args.file, out, args.ensemble, args.workers, args.scheduler,
                       resume=args.resume is not None, force=args.force,
                       progress=not args.no_progress)
    if not life["completed"]:
        print(f"trackchain duty-cycle: {life['message']} (go on with --resume {out})",
              file=sys.stderr)
        return STOP_SIGNALS.get(life.get("interrupted") or "", 1)
    w = life["weakest"]
    print(json.dumps({"out": str(out), "weakest_link": w["member0"]["link"],
                      "location": w["member0"]["location"],
                      "life_km": w["life_km"], "report": f"{out}/report.html"}, indent=2))
    return 0
