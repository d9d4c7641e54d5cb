"""The paper's straight forward motion: simulate, post-process link 50, draw the figures
(Fig. 6-10, 15-17 of the run; Fig. 20-29 and the dynamic/static ratio map of link 50).
``--case backward|turning|bump`` runs the paper's other manoeuvres the same way (with the
chassis path and yaw rate for turning, its pitch and vertical acceleration for the bump).

Same library calls as `trackchain simulate`, `trackchain postprocess` and
`trackchain figures`; the options mirror `trackchain simulate`.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

from trackchain.app.args import HelpFormatter, add_case_option
from trackchain.app.jobs import (
    checked_params,
    default_out,
    figures_job,
    postprocess_job,
    simulate_job,
)
from trackchain.errors import InputError
from trackchain.params import load_params
from trackchain.topology import Topology


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=HelpFormatter)
    ap.add_argument("--config", default=None, help="parameter file (default: paper vehicle)")
    ap.add_argument("--links", default=None, choices=("rigid", "ffrf"),
                    help="link model (default: [links] model, rigid)")
    ap.add_argument("--flexible", default=None, help="flexible links of an ffrf vehicle "
                    "('45-55' or 'all'; implies --links ffrf)")
    add_case_option(ap)
    ap.add_argument("--t-end", type=float, default=None, help="simulated time, s")
    ap.add_argument("--dt", type=float, default=None, help="time step, s")
    ap.add_argument("--record-links", default=None, help="links recorded at every step "
                    "(default: [simulation] record_links, 49-51)")
    ap.add_argument("--out", default=None, help="run folder (default: "
                    "./results/forward_motion-<timestamp>)")
    ap.add_argument("--force", action="store_true", help="replace the run in an existing "
                    "run folder")
    ap.add_argument("--link", type=int, default=50, help="link for the figures")
    ap.add_argument("--no-progress", action="store_true")
    ap.add_argument("--no-postprocess", action="store_true", help="skip the post-processing")
    args = ap.parse_args(argv)
    out = args.out or default_out("forward_motion" if args.case in (None, "forward")
                                  else args.case)
    progress = not args.no_progress
    try:  # every input (parameters, link, run folder) is checked before the run
        params = checked_params(load_params(args.config), args.t_end, args.dt, args.links,
                                args.record_links, args.flexible, args.case)
        Topology.of(params).check_link(args.link)
        summary = simulate_job(params, out, progress=progress, force=args.force)
    except InputError as exc:
        print(f"forward_motion: bad input: {exc}", file=sys.stderr)
        return 2
    if summary["completed"] and not args.no_postprocess:
        post = postprocess_job(out, args.link, force=True, progress=progress)
        summary["postprocess"] = post["elements"]
    paths = figures_job(out, args.link, progress=progress)
    print(json.dumps(summary, indent=2))
    print(f"written: {out}/results.h5, summary.json, postproc files and {len(paths)} figures")
    return 0 if summary["completed"] else 1


if __name__ == "__main__":
    sys.exit(main())
