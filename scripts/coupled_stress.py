"""The coupled (ffrf) route's stress against the full-FE reference driven by the same run's
own loads, and what separates them (docs/flexible.md section 16): for flexible link --link of
the ffrf run in RUN (its every-step records), the named elements' peaks by the reference
(400 modes and the static rest), the reference with the pin loads on the joint markers'
interface nodes, the run's own basis integrated exactly, and the coupled run itself.
Writes --out/coupled_stress.json and coupled_stress.png (the histories by route).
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
    ap.add_argument("run", help="ffrf run folder holding results.h5 (the link flexible, "
                    "with every-step records)")
    ap.add_argument("--link", type=int, default=50, help="the flexible link")
    ap.add_argument("--t-end", type=float, default=None, help="compare up to this time, s "
                    "(default the whole run)")
    ap.add_argument("--reference-modes", type=int, default=400, metavar="N",
                    help="the reference's modes (with the static rest)")
    ap.add_argument("--out", default=None, help="output folder (default: RUN)")
    args = ap.parse_args(argv)
    from trackchain.io.results import read_results
    from trackchain.postproc.coupled_stress import coupled_routes
    from trackchain.visuals.stress_routes import draw_stress_routes

    try:
        rec = read_results(Path(args.run) / "results.h5")
        study = coupled_routes(rec, args.link, args.reference_modes, args.t_end,
                               log=lambda m: print(m, file=sys.stderr))
    except (InputError, ValueError) as exc:
        print(f"coupled_stress: bad input: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out or args.run)
    write_json(out / "coupled_stress.json", study.summary)
    draw_stress_routes(study, out / "coupled_stress.png")
    for key in ("coupled_vs_reference_pct", "coupled_vs_basis_exact_pct",
                "basis_exact_vs_reference_interface_pct"):
        print(f"{key}: " + " ".join(f"{v:+.1f}" for v in study.summary[key].values()))
    print(f"written: {out}/coupled_stress.json, coupled_stress.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
