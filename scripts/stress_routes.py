"""The link's stress by every route on the same loads, against the full-FE reference
(docs/link-stress.md section 13).

For link --link of the run in RUN (its every-step records): the full-FE reference (every
mode of the paper mesh) and its convergence (fewer modes and the static rest against every
mode, the load linear instead of held between steps, with --refined the mesh subdivided
once), the paper's ten-mode route and the corrected route for 10, 20, 40 and 80 modes,
the dynamic/static ratios with the full static stress, the ground loads spread on the
grouser tips, and in an ffrf run the coupled stresses (against the reference driven by that
run's own loads). Writes --out/stress_routes.json and stress_routes.png (the three named
elements' histories by every route). About 5 minutes for the paper run (7 with --refined);
the paper run's are benchmarks/stress_routes.json and docs/figures/stress_routes.png.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from trackchain.app.args import HelpFormatter
from trackchain.errors import InputError
from trackchain.io.files import write_json


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    ap.add_argument("run", help="run folder holding results.h5 (with every-step records "
                    "of the link)")
    ap.add_argument("--link", type=int, default=50, help="the link")
    ap.add_argument("--counts", default="10,20,40,80", help="mode counts of the study")
    ap.add_argument("--convergence", default="200,400,800", help="mode counts (with the "
                    "static rest) compared with every mode")
    ap.add_argument("--refined", action="store_true", help="also the reference on the "
                    "paper mesh subdivided once (95k dofs, 400 modes)")
    ap.add_argument("--reference-modes", type=int, default=None, metavar="N",
                    help="the reference from N modes and the static rest instead of every "
                    "mode (a quick look)")
    ap.add_argument("--mesh", default="paper", help="the link's mesh (coarse|paper|fine)")
    ap.add_argument("--out", default=None, help="output folder (default: RUN)")
    args = ap.parse_args(argv)
    from trackchain.io.results import read_results
    from trackchain.postproc.stress_routes import stress_routes
    from trackchain.visuals.stress_routes import draw_stress_routes

    try:
        counts = tuple(int(x) for x in args.counts.split(","))
        conv = tuple(int(x) for x in args.convergence.split(",") if x)
        rec = read_results(Path(args.run) / "results.h5")
        study = stress_routes(rec, args.link, counts, conv, args.refined,
                              args.reference_modes, args.mesh,
                              log=lambda m: print(m, file=sys.stderr))
    except (InputError, ValueError) as exc:
        print(f"stress_routes: bad input: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out or args.run)
    write_json(out / "stress_routes.json", study.summary)
    draw_stress_routes(study, out / "stress_routes.png")
    print(f"written: {out}/stress_routes.json, stress_routes.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
