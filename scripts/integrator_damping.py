"""What the coupled route's integrator does to a link's modes: the first ten free-free modes'
equations of link --link under the loads of the run in RUN (its every-step records),
integrated by Exudyn's generalized-alpha at the run's step divided by --substeps and at
each --rho, against their exact response (docs/flexible.md section 16). Writes --out
(JSON: the named elements' and each mode's peak error, omega h, the algorithmic damping and
period ratio per case). About a minute for the paper run.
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
    ap.add_argument("run", help="run folder holding results.h5 (every-step records of the "
                    "link)")
    ap.add_argument("--link", type=int, default=50, help="the link")
    ap.add_argument("--substeps", default="1,2,5,10,20,40", help="the run's step divided by")
    ap.add_argument("--rho", default="0.6,0.9,1.0", help="spectral radii")
    ap.add_argument("--out", default=None, help="JSON file (default RUN/"
                    "integrator_damping.json)")
    args = ap.parse_args(argv)
    from trackchain.io.results import read_results
    from trackchain.model.integrator import integrator_study

    try:
        subs = tuple(int(x) for x in args.substeps.split(","))
        rhos = tuple(float(x) for x in args.rho.split(","))
        rec = read_results(Path(args.run) / "results.h5")
        study = integrator_study(rec, args.link, subs, rhos,
                                 log=lambda m: print(m, file=sys.stderr))
    except (InputError, ValueError) as exc:
        print(f"integrator_damping: bad input: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out or Path(args.run) / "integrator_damping.json")
    write_json(out, study)
    for case in study["cases"]:
        print(f"rho {case['spectral_radius']:.2f}  step / {case['substeps']:>2}: named peaks "
              + " ".join(f"{v:+.1f} %" for v in case["named_peak_error_pct"].values()))
    print(f"written: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
