"""Coupled (ffrf) against decoupled (rigid run + post-processing) on the same case: the test
of the paper's assumption that the links' deformation does not change the vehicle's motion.

Runs into OUT: ``rigid/`` (the decoupled route, integrated with the coupled run's spectral
radius ``[links] spectral_radius``, so that only the links differ), ``ffrf/`` (the links
``--flexible`` floating-frame flexible, the rest rigid) and ``baseline/`` (that rigid run
with a ten times tighter Newton tolerance: the spread chaotic impacts cause without any
change of the model), post-processes link ``--link`` in each, and writes ``compare.json``
(differences in percent: chassis velocity, the link's trajectory, its joints' reactions, its
first three modal coordinates, the named elements' stresses and dynamic/static ratios) and
``compare.png``.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from trackchain.app.args import HelpFormatter
from trackchain.app.jobs import RESULTS, checked_params, postprocess_job, simulate_job
from trackchain.errors import InputError
from trackchain.io.files import write_json
from trackchain.params import load_params, with_changes
from trackchain.topology import Topology


def _run(params, out: Path, link: int, reuse: bool, progress: bool):
    """Simulate and post-process into ``out`` (or reuse a complete folder); the records."""
    from trackchain.io.results import read_postproc, read_results

    if not (reuse and (out / RESULTS).is_file() and (out / "postproc.h5").is_file()):
        s = simulate_job(params, out, progress=progress, force=True)
        if not s["completed"]:
            raise RuntimeError(f"{out}: {s['message']}")
        postprocess_job(out, link, force=True, progress=progress)
    return read_results(out / RESULTS), read_postproc(out / "postproc.h5")


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=HelpFormatter)
    ap.add_argument("--config", default=None, help="parameter file (default: paper vehicle)")
    ap.add_argument("--flexible", default="45-55", help="the flexible links of the ffrf run")
    ap.add_argument("--link", type=int, default=50, help="the link compared (flexible)")
    ap.add_argument("--t-end", type=float, default=None, help="simulated time, s (default: "
                    "[simulation] t_end, 3.5 s)")
    ap.add_argument("--out", default="results/compare_coupled", help="output folder")
    ap.add_argument("--reuse", action="store_true", help="reuse the runs already in OUT")
    ap.add_argument("--no-baseline", action="store_true", help="skip the baseline run")
    ap.add_argument("--no-progress", action="store_true")
    args = ap.parse_args(argv)
    out = Path(args.out)
    progress = not args.no_progress
    try:
        base = load_params(args.config)
        top = Topology.of(base)
        top.check_link(args.link)
        record = ",".join(str(k) for k in top.chain_neighbours([args.link]))
        ffrf = checked_params(base, args.t_end, None, "ffrf", record, args.flexible)
        # the decoupled route with the coupled run's numerics: only the links differ
        rigid = with_changes(checked_params(base, args.t_end, None, "rigid", record),
                             simulation__spectral_radius=ffrf.links.spectral_radius)
        if args.link not in ffrf.flexible_links():
            raise InputError(f"link = {args.link}: not among the flexible links "
                             f"{args.flexible!r}")
        tol = rigid.simulation.newton_tolerance
        baseline = with_changes(rigid, simulation__newton_tolerance=tol / 10)
    except InputError as exc:
        print(f"compare_coupled: bad input: {exc}", file=sys.stderr)
        return 2
    from trackchain.postproc.compare import compare_runs, series_for_figure
    from trackchain.visuals.compare import draw_comparison

    ref, ref_post = _run(rigid, out / "rigid", args.link, args.reuse, progress)
    cpl, cpl_post = _run(ffrf, out / "ffrf", args.link, args.reuse, progress)
    result = {"flexible": args.flexible, "t_end": float(ref.time[-1]),
              "coupled_vs_decoupled": compare_runs(ref, ref_post, cpl, cpl_post, args.link)}
    if not args.no_baseline:
        bas, bas_post = _run(baseline, out / "baseline", args.link, args.reuse, progress)
        result["baseline_vs_decoupled"] = compare_runs(ref, ref_post, bas, bas_post, args.link)
        result["baseline"] = f"rigid, simulation.newton_tolerance = {tol / 10:g}"
    write_json(out / "compare.json", result)
    draw_comparison(series_for_figure(ref, ref_post, cpl, cpl_post, args.link),
                    out / "compare.png", f"Coupled (links {args.flexible} flexible) against "
                    f"decoupled, link {args.link}")
    c = result["coupled_vs_decoupled"]
    print(f"chassis velocity: max diff {c['chassis_velocity_x']['max_diff_pct']:.2f} %; "
          + "; ".join(f"{k}: peak {v['stress']['peak_diff_pct']:+.1f} %"
                      for k, v in c["elements"].items()))
    print(f"written: {out}/compare.json, compare.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
