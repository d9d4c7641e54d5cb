"""The filleted tet10 link on fixed patch loads: convergence over its three meshes.

Meshes q1-q3 of [link.quadratic] (surface element size on the fillets, bores and bushing
halving over the three; the bulk size held) are built with gmsh, loaded by the four patch
load cases of trackchain.fe_link.quadratic_convergence (ground patches, roller strips, pin
tension, sprocket tooth; each balanced by the link's inertia), and the paper's named
locations and the link's ten hottest surface spots (outside the patches' exclusion zones)
are read on every mesh and fitted by Richardson (f_h = f_inf + C h^p). Also Table I's
frequencies per mesh, the patch sizes halved and doubled, and the patch bases' interpolation
against direct solves. Writes --out (JSON) and prints a summary. With --submodels: each
case's three hottest spots of the finest mesh resolved by submodels (a box of the solid about
the spot, driven by the global field on its cut faces) at 1.4, 1 and 0.7 mm.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence

from trackchain.app.args import HelpFormatter
from trackchain.errors import InputError
from trackchain.fe_link.quadratic_convergence import run_study, submodel_study, with_fillet
from trackchain.io.files import json_ready, write_json
from trackchain.params import QUADRATIC_MESH_NAMES, ParameterError, load_params


def summary(res: dict) -> str:
    """A few lines: meshes, the named values' and hot spots' change between the two finest."""
    lines = []
    for m in res["meshes"]:
        lines.append(f"{m['name']}: {m['n_dofs']} dofs, f1..f3 "
                     + ", ".join(f"{f:.0f}" for f in m["frequencies_hz"][:3]) + " Hz")
    for case, c in res["cases"].items():
        worst = max(abs(s["change_fine_percent"]) for s in c["hot_spots"])
        named = ", ".join(f"{k.split('_')[1]} {v['MPa'][-1]:.1f} MPa "
                          f"({v['change_fine_percent']:+.1f} %)" for k, v in c["named"].items())
        top = c["hot_spots"][0]
        lines.append(f"{case}: named {named}; hot spots largest change {worst:.1f} %; "
                     f"hottest {top['where']} {top['MPa'][-1]:.0f} MPa")
    return "\n".join(lines)


def _figure(link, args) -> int:
    import json
    from pathlib import Path

    from trackchain.fe_link.link import link_mesh
    from trackchain.fe_link.quadratic_convergence import figure_spots
    from trackchain.visuals.quadratic_link import hot_spots_figure
    study = json.loads(Path(args.study).read_text())
    sub = Path(args.submodels_json)
    spots = figure_spots(study, json.loads(sub.read_text()) if sub.exists() else None)
    path = hot_spots_figure(link_mesh(link, "paper").nodes, spots, Path(args.figure))
    print(f"written: {path}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    ap.add_argument("--config", default=None, help="parameter file (default: paper vehicle)")
    ap.add_argument("--meshes", default=",".join(QUADRATIC_MESH_NAMES),
                    help="three meshes, coarse to fine")
    ap.add_argument("--fillet", type=float, default=None, help="fillet radius, m "
                    "(default: link.quadratic.fillet_radius)")
    ap.add_argument("--submodels", action="store_true", help="instead: resolve each case's "
                    "three hottest spots of q3 by submodels (1.4, 1, 0.7 mm)")
    ap.add_argument("--figure", default=None, metavar="PNG", help="instead: draw the hot "
                    "spots of --study (and --submodels-json) on the link to PNG")
    ap.add_argument("--study", default="benchmarks/link_quadratic.json", help="with --figure")
    ap.add_argument("--submodels-json", default="benchmarks/link_submodels.json",
                    help="with --figure (skipped when absent)")
    ap.add_argument("--out", default=None, help="JSON output (default: benchmarks/"
                    "link_quadratic.json, with --submodels benchmarks/link_submodels.json)")
    args = ap.parse_args(argv)
    try:
        link = load_params(args.config).link
        if args.fillet is not None:
            link = with_fillet(link, args.fillet)
        names = args.meshes.split(",")
        if len(names) != 3 or any(n not in QUADRATIC_MESH_NAMES for n in names):
            raise InputError(f"meshes = {args.meshes!r}: must be three of "
                             f"{', '.join(QUADRATIC_MESH_NAMES)}, coarse to fine")
    except (InputError, ParameterError) as exc:
        print(f"link_quadratic_study: bad input: {exc}", file=sys.stderr)
        return 2
    if args.figure:
        return _figure(link, args)
    t0 = time.perf_counter()
    log = lambda s: print(s, flush=True)  # noqa: E731
    if args.submodels:
        res = submodel_study(link, names[-1], log=log)
        write_json(args.out or "benchmarks/link_submodels.json", json_ready(res))
        print(f"written: {args.out or 'benchmarks/link_submodels.json'} ({res['wall_s']:.0f} s)")
        return 0
    args.out = args.out or "benchmarks/link_quadratic.json"
    res = run_study(link, names, log=log)
    res["fillet_radius_m"] = link.quadratic.fillet_radius
    res["wall_s"] = time.perf_counter() - t0
    write_json(args.out, json_ready(res))
    print(summary(res))
    print(f"written: {args.out} ({res['wall_s']:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
