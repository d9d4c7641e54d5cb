"""One link's stress on the filleted link from the run's own contact points (the patch route).

docs/link-stress.md section 21: its quasi-static and corrected stress on the filleted tet10
link, the basis interpolation against direct FE solves at its largest peaks, the mode count,
submodels at its hottest spots, the named locations beside the paper mesh's.

    python scripts/patch_route_study.py results/paper --link 50 --mesh q2 \\
        --modes 40,80,120 --out benchmarks/patch_route.json

With --every-link: every link of the run on the patch route, screened by the bound
(section 22; --modes' last count), link --link also at every surface node (the check):

    python scripts/patch_route_study.py results/paper --every-link \\
        --out benchmarks/patch_every_link.json
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from trackchain.io.files import json_ready, write_json
from trackchain.io.results import read_results
from trackchain.params import QUADRATIC_MESH_NAMES
from trackchain.postproc.patch_study import (
    COUNTS,
    FATIGUE_SHARE,
    N_PEAKS,
    REPORTED_MODES,
    SUBMODEL_SPOTS,
    every_link_study,
    route_study,
)


def perturbed(rec, seeds):
    """(seed, run record) of each perturbed run of ``rec``'s parameters, simulated one at a
    time (the ensemble's members, 1e-9 m shifts); a failed run is left out, said."""
    from trackchain.model.simulate import Perturbation, run

    for seed in seeds:
        t0 = time.perf_counter()
        res = run(rec.params, progress=False, perturbation=Perturbation(seed))
        if not res.completed:
            print(f"seed {seed}: the run failed ({res.message}); left out", flush=True)
            continue
        print(f"seed {seed}: simulated in {time.perf_counter() - t0:.0f} s", flush=True)
        yield seed, res.record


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
    ap.add_argument("--every-link", action="store_true",
                    help="every link, screened (the --modes' last count; default "
                    f"{REPORTED_MODES})")
    ap.add_argument("--links", help="with --every-link: first,last (default all)")
    ap.add_argument("--seeds", default="",
                    help="with --every-link: the perturbed runs (simulated here), e.g. 1,2,3")
    ap.add_argument("--check", default="50",
                    help="with --every-link: links also counted at every node (e.g. 50,85)")
    ap.add_argument("--fatigue-share", type=float, default=FATIGUE_SHARE,
                    help="with --every-link: count the damage where the bound reaches this "
                    "share of the place's peak (0: every node that can reach the cut-off)")
    ap.add_argument("--cache", type=Path, default=None,
                    help="with --every-link: keep the basis in this file (read if there)")
    ap.add_argument("--out", type=Path, default=None,
                    help="default benchmarks/patch_route.json (patch_every_link.json)")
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
    try:
        seeds = tuple(int(x) for x in a.seeds.split(",") if x)
    except ValueError:
        seeds = (-1,)
    if any(k < 1 for k in seeds):
        ap.error(f"--seeds {a.seeds!r}: whole numbers from 1 (0 is the run itself)")
    if not 0 <= a.fatigue_share < 1:
        ap.error(f"--fatigue-share {a.fatigue_share:g}: must lie in [0, 1)")
    try:
        check = tuple(int(x) for x in a.check.split(",") if x)
    except ValueError:
        ap.error(f"--check {a.check!r}: comma-separated link numbers")
    span = None
    if a.links:
        try:
            span = tuple(int(x) for x in a.links.split(","))
        except ValueError:
            span = ()
        if len(span) != 2 or span[0] > span[1]:
            ap.error(f"--links {a.links!r}: first,last (whole numbers, first <= last)")
    path = a.run / "results.h5" if a.run.is_dir() else a.run
    rec = read_results(path)
    links = [int(k) for k in rec.contact.link_number]
    if a.link not in links:
        ap.error(f"--link {a.link}: not a link of the run ({links[0]} ... {links[-1]})")
    if rec.every_step_patches is None:
        ap.error(f"{path}: no every_step_patches/ (a run of 2026-12-22 or later)")
    if a.every_link:
        chosen = None
        if span:
            chosen = [k for k in links if span[0] <= k <= span[1]]
            if not chosen:
                ap.error(f"--links {a.links!r}: no link of the run ({links[0]} ... "
                         f"{links[-1]})")
        modes = counts[-1] if a.modes != ",".join(map(str, COUNTS)) else REPORTED_MODES
        out = every_link_study(rec, a.mesh, modes, chosen, check, perturbed(rec, seeds),
                               log=lambda m: print(m, flush=True),
                               fatigue_share=a.fatigue_share, cache=a.cache)
        target = a.out or Path("benchmarks/patch_every_link.json")
    else:
        out = route_study(rec, a.link, a.mesh, a.peaks, counts, a.submodels)
        target = a.out or Path("benchmarks/patch_route.json")
    write_json(target, json_ready(out))
    print(f"wrote {target}")
    return out


if __name__ == "__main__":
    main(sys.argv[1:])
