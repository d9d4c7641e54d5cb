"""h-convergence of the link's free-free frequencies on the mesh's own geometry.

The link mesh (--mesh, default paper) is refined 0..--levels times by splitting every hex8
into eight on its own trilinear map (trackchain.fe_link.refine.subdivide: same solid, same
density), the first --modes consistent-mass elastic modes are computed on every level and
followed by mode shape (MAC on the original nodes), and f_h = f_inf + C h^p is fitted per mode
through the last three levels. Runs the link's formulation (incompatible) and, for comparison,
the standard trilinear brick (--standard-levels). Writes --out (JSON) and prints a table.
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from collections.abc import Sequence

import numpy as np
import scipy

from trackchain.app.args import HelpFormatter
from trackchain.errors import InputError
from trackchain.fe_link.convergence import convergence_study
from trackchain.io.files import json_ready, write_json
from trackchain.params import MESH_NAMES, load_params

SOLVER = ("levels with at most --direct-max-dofs dofs: shift-invert Lanczos (scipy eigsh) "
          "with K - sigma M factored by SuperLU, minimum degree ordering on A + A^T and no "
          "pivoting (SPD); larger levels: LOBPCG (scipy) with the six rigid-body modes as "
          "constraints, started from the level below's modes interpolated onto the refined "
          "mesh, preconditioned by a symmetric two-grid V-cycle (Chebyshev / 3x3 nodal block "
          "Jacobi smoothing, Galerkin coarse matrix P^T A P factored by SuperLU); converged "
          "to relative residual 1e-7. Only numpy and scipy.")


def _table(study: dict) -> str:
    F = study["frequencies_hz"]
    fit = study.get("fit")
    head = "mode  kind        " + "".join(f"  L{lv['level']} Hz  " for lv in study["levels"])
    if fit:
        head += "  order p   limit Hz   L0 error %"
    lines = [f"{study['formulation']} ({study['mesh']} mesh)", head]
    for j in range(F.shape[1]):
        row = f"{j + 1:4d}  {study['kinds'][j]:<10s}" + "".join(f"{f:9.1f}  " for f in F[:, j])
        if fit:
            row += (f"  {fit['order'][j]:7.3f}  {fit['limit_hz'][j]:9.1f}  "
                    f"{100 * fit['base_error'][j]:9.2f}")
        lines.append(row)
    for lv in study["levels"]:
        lines.append(f"  L{lv['level']}: {lv['n_elements']} elements, {lv['n_dofs']} dofs, "
                     f"{lv['method']}, assembly {lv['assemble_s']:.1f} s, solve "
                     f"{lv['solve_s']:.1f} s, peak RSS {lv['peak_rss_gb']:.2f} GB, min MAC "
                     f"{np.min(lv['mac_to_previous_level']):.4f}")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    ap.add_argument("--config", default=None, help="parameter file (default: paper vehicle)")
    ap.add_argument("--mesh", default="paper", help=f"{'|'.join(MESH_NAMES)}")
    ap.add_argument("--levels", type=int, default=2, help="refinement levels (0..levels)")
    ap.add_argument("--modes", type=int, default=10, help="number of elastic modes")
    ap.add_argument("--standard-levels", type=int, default=2,
                    help="levels for the standard formulation (-1: skip it)")
    ap.add_argument("--direct-max-dofs", type=int, default=60000,
                    help="largest level solved by shift-invert; above: LOBPCG")
    ap.add_argument("--out", default="benchmarks/link_convergence.json", help="JSON output")
    args = ap.parse_args(argv)
    try:
        params = load_params(args.config)
        params.link.mesh.get(args.mesh)
        if not 0 <= args.levels <= 3:
            raise InputError(f"levels = {args.levels}: must lie in [0, 3]")
        if not 1 <= args.modes <= 30:
            raise InputError(f"modes = {args.modes}: must lie in [1, 30]")
        if not -1 <= args.standard_levels <= 3:
            raise InputError(f"standard-levels = {args.standard_levels}: must lie in [-1, 3]")
    except InputError as exc:
        print(f"link_convergence: bad input: {exc}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    out = {"mesh": args.mesh, "levels": args.levels, "n_modes": args.modes, "solver": SOLVER,
           "h_ratio": [0.5 ** k for k in range(args.levels + 1)],
           "versions": {"python": platform.python_version(), "numpy": np.__version__,
                        "scipy": scipy.__version__}}
    runs = [(params.link.mesh.formulation, args.levels)]
    if args.standard_levels >= 0 and params.link.mesh.formulation != "standard":
        runs.append(("standard", args.standard_levels))
    for formulation, levels in runs:
        study = convergence_study(params.link, args.mesh, levels, args.modes, formulation,
                                  direct_max_dofs=args.direct_max_dofs,
                                  log=lambda s: print(s, flush=True))
        out[formulation] = study
        print(_table(study), flush=True)
    out["wall_s"] = time.perf_counter() - t0
    write_json(args.out, json_ready(out))
    print(f"written: {args.out} ({out['wall_s']:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
