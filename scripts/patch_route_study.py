"""One link's stress on the filleted link from the run's own contact points (the patch route).

docs/link-stress.md section 21: its quasi-static and corrected stress on the filleted tet10
link, the basis interpolation against direct FE solves at its largest peaks, the mode count,
submodels at its hottest spots, the named locations beside the paper mesh's.

    python scripts/patch_route_study.py results/paper --link 50 --mesh q2 \\
        --modes 40,80,120 --out benchmarks/patch_route.json
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from trackchain.io.files import json_ready, write_json
from trackchain.io.results import read_results
from trackchain.params import QUADRATIC_MESH_NAMES
from trackchain.postproc.patch_study import COUNTS, N_PEAKS, SUBMODEL_SPOTS, route_study


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path, help="a run folder (its results.h5) or a results.h5")
    ap.add_argument("--link", type=int, default=50)
    ap.add_argument("--mesh", default="q2", choices=QUADRATIC_MESH_NAMES)
    ap.add_argument("--peaks", type=int, default=N_PEAKS, help="instants solved directly")
    ap.add_argument("--modes", default=",".join(map(str, COUNTS)),
                    help="the corrected route's mode counts, the last the reference")
    ap.add_argument("--submodels", type=int, default=SUBMODEL_SPOTS,
                    help="hottest spots checked by submodels (0: none)")
    ap.add_argument("--out", type=Path, default=Path("benchmarks/patch_route.json"))
    a = ap.parse_args(argv)
    if a.peaks < 1:
        ap.error(f"--peaks {a.peaks}: must be at least 1")
    if not 0 <= a.submodels <= 10:
        ap.error(f"--submodels {a.submodels}: must lie in [0, 10]")
    try:
        counts = tuple(sorted(int(x) for x in a.modes.split(",")))
    except ValueError:
        ap.error(f"--modes {a.modes!r}: comma-separated whole numbers")
    if not counts or counts[0] < 1 or counts[-1] > 400:
        ap.error(f"--modes {a.modes!r}: counts must lie in [1, 400]")
    path = a.run / "results.h5" if a.run.is_dir() else a.run
    rec = read_results(path)
    links = [int(k) for k in rec.contact.link_number]
    if a.link not in links:
        ap.error(f"--link {a.link}: not a link of the run ({links[0]} ... {links[-1]})")
    if rec.every_step_patches is None:
        ap.error(f"{path}: no every_step_patches/ (a run of 2026-12-22 or later)")
    out = route_study(rec, a.link, a.mesh, a.peaks, counts, a.submodels)
    write_json(a.out, json_ready(out))
    print(f"wrote {a.out}")
    return out


if __name__ == "__main__":
    main(sys.argv[1:])
