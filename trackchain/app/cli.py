"""The ``trackchain`` command line (docs/cli.md).

Exit status: 0 success, 2 bad input (one line naming the parameter or file and what is
allowed or wrong), 1 failed computation (the message says when and why).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence

import numpy as np

import trackchain
from trackchain.app.args import (
    add_case_option,
    add_config,
    add_pins_option,
    add_progress,
    add_terrain_option,
    subparser,
)
from trackchain.errors import InputError
from trackchain.params import MESH_NAMES, load_params, to_toml


def _add_params(sub) -> None:
    p = subparser(sub, "params", "print the fully resolved parameter file (TOML)")
    add_config(p)
    p.set_defaults(func=cmd_params)


def cmd_params(args: argparse.Namespace) -> int:
    """``trackchain params``: the packaged paper vehicle overlaid by --config, as TOML."""
    source = args.config or "the packaged paper vehicle"
    header = (f"trackchain {trackchain.__version__} parameters: {source}, fully resolved\n"
              "SI units (m, kg, s, N, Pa); loads back to identical parameters")
    sys.stdout.write(to_toml(load_params(args.config), header))
    return 0


def _add_modes(sub) -> None:
    p = subparser(sub, "modes", "free-free modes of the finite element track link")
    add_config(p)
    p.add_argument("--mesh", default="paper", help=f"mesh resolution: {'|'.join(MESH_NAMES)}")
    p.add_argument("--n", type=int, default=10, help="number of elastic modes (1-100)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--vtu", default=None, metavar="PATH",
                   help="write mesh, node sets and mode shapes as VTU for ParaView")
    p.set_defaults(func=cmd_modes)


def cmd_modes(args: argparse.Namespace) -> int:
    """``trackchain modes``: the link's modal analysis (paper Table I beside ours)."""
    from trackchain.fe_link.link import analyse_link

    params = load_params(args.config)
    params.link.mesh.get(args.mesh)  # refuse an unknown mesh name before any work
    result = analyse_link(params.link, args.mesh, args.n)
    summary = result.summary()
    if args.vtu:
        from trackchain.io.vtu import write_mesh_vtu

        write_mesh_vtu(args.vtu, result.fe.mesh, result.modes.shapes,
                       result.modes.frequencies_hz)
        summary["vtu"] = str(args.vtu)
    if args.json:
        print(json.dumps(summary, indent=2, default=lambda o: np.asarray(o).tolist()))
    else:
        print(format_modes_table(summary))
    return 0


def format_modes_table(s: dict) -> str:
    """A plain-text table of our frequencies beside the paper's Table I."""
    lines = [f"mesh {s['mesh']}: {s['n_elements']} hex8 elements, {s['n_nodes']} nodes, "
             f"mass {s['mass_kg']:.3f} kg, density {s['density_kg_m3']:.0f} kg/m3",
             f"{'mode':>4} {'kind':>10} {'consistent':>11} {'Table I':>9} {'diff':>7} "
             f"{'lumped':>9} {'Table I':>9}"]
    ref_c, ref_l = s["table1_consistent_hz"], s["table1_lumped_hz"]
    for k, (fc, fl, kind) in enumerate(zip(s["consistent_hz"], s["lumped_hz"], s["kinds"])):
        rc = ref_c[k] if k < len(ref_c) else float("nan")
        rl = ref_l[k] if k < len(ref_l) else float("nan")
        lines.append(f"{k + 1:>4} {kind:>10} {fc:>11.1f} {rc:>9.1f} {100 * (fc / rc - 1):>6.1f}% "
                     f"{fl:>9.1f} {rl:>9.1f}")
    return "\n".join(lines)


def _vehiclesubparser(sub, name: str, help_: str):
    """A subcommand with the vehicle's common options (--config, --links, --flexible,
    --pins)."""
    p = subparser(sub, name, help_)
    add_config(p)
    add_pins_option(p)
    links = load_params().links
    p.add_argument("--links", default=None, choices=("rigid", "ffrf"),
                   help=f"link model: rigid bodies, or ffrf floating-frame flexible bodies "
                   f"(default: [links] model, '{links.model}' for the paper vehicle)")
    p.add_argument("--flexible", default=None, metavar="LINKS",
                   help=f"the flexible links of an ffrf vehicle, numbers and ranges "
                   f"('45-55,60') or 'all'; the others stay rigid; implies --links ffrf "
                   f"(default: [links] flexible, '{links.flexible}')")
    return p


def _add_info(sub) -> None:
    p = _vehiclesubparser(sub, "info", "build the vehicle model and print its counts")
    p.add_argument("--json", action="store_true", help="print the counts as JSON")
    p.set_defaults(func=cmd_info)


def cmd_info(args: argparse.Namespace) -> int:
    """``trackchain info``: counts read from the built Exudyn system."""
    from trackchain.app.jobs import checked_params
    from trackchain.model.assembly import build_vehicle, system_counts

    params = checked_params(load_params(args.config), None, None, args.links,
                            flexible=args.flexible, pins=args.pins)
    counts = system_counts(build_vehicle(params))
    if args.json:
        print(json.dumps(counts, indent=2))
    else:
        print("\n".join(f"{k:>28}: {v}" for k, v in counts.items()))
    return 0


def _add_simulate(sub) -> None:
    sim = load_params().simulation
    p = _vehiclesubparser(sub, "simulate", "run the vehicle (default: the paper's forward motion)")
    add_case_option(p)
    add_terrain_option(p)
    p.add_argument("--t-end", type=float, default=None, metavar="T",
                   help=f"simulated time, s (default: [simulation] t_end of the parameter "
                   f"file, {sim.t_end:g} s for the paper vehicle)")
    p.add_argument("--dt", type=float, default=None, metavar="H",
                   help=f"time step, s (default: [simulation] dt of the parameter file, "
                   f"{sim.dt:g} s for the paper vehicle)")
    p.add_argument("--record-links", default=None, metavar="LINKS",
                   help=f"links recorded at every step for the post-processor: numbers and "
                   f"ranges ('45-55,60'), 'all' or '' (default: [simulation] record_links, "
                   f"'{sim.record_links}' for the paper vehicle)")
    p.add_argument("--out", default=None, metavar="DIR", help="run folder "
                   "(default: ./results/simulate-<timestamp>)")
    p.add_argument("--force", action="store_true", help="replace the run in an existing run "
                   "folder (its post-processing and figures are removed)")
    add_progress(p)
    p.set_defaults(func=cmd_simulate)


def cmd_simulate(args: argparse.Namespace) -> int:
    """``trackchain simulate``: results.h5 and summary.json; exit 1 if the run failed, 130
    or 143 if SIGINT or SIGTERM ended it (the records up to then written)."""
    from trackchain.app.jobs import checked_params, default_out, simulate_job
    from trackchain.model.solver import STOP_SIGNALS

    params = checked_params(load_params(args.config), args.t_end, args.dt, args.links,
                            args.record_links, args.flexible, args.case, args.pins,
                            args.terrain)
    out = args.out or default_out("simulate")
    summary = simulate_job(params, out, progress=not args.no_progress, force=args.force)
    print(json.dumps({k: summary[k] for k in ("run_id", "completed", "message", "t_end",
                                              "wall_s", "final_chassis_velocity_mps")},
                     indent=2))
    if not summary["completed"]:
        print(f"trackchain simulate: {summary['message']} (results up to then in {out})",
              file=sys.stderr)
        return STOP_SIGNALS.get(summary.get("interrupted"), 1)
    return 0


def _add_postprocess(sub) -> None:
    p = subparser(sub, "postprocess", "reactions, modal forces, modal response and stresses "
                "from DIR/results.h5")
    p.add_argument("dir", help="run folder holding results.h5")
    p.add_argument("--link", type=int, default=50, help="link number (a right- or left-chain "
                   "link, 23-106 for the paper vehicle)")
    p.add_argument("--modes", type=int, default=10, help="elastic modes of the paper's "
                   "route (1-10, Table II)")
    p.add_argument("--stress", choices=("corrected", "modal"), default="corrected",
                   help="the reported stress: corrected (default: the inertia-relief static "
                   "FE response at each instant plus the dynamic part of --stress-modes "
                   "modes; its static stress is that static response) or modal (the paper's "
                   "route on the free-free modes; static P = Q / omega^2); the paper's "
                   "route is reported beside the corrected one")
    p.add_argument("--stress-modes", type=int, default=None, metavar="N",
                   help="dynamic modes of the corrected stress (1-1000, default 80)")
    p.add_argument("--reference", action="store_true", help="also the full-FE reference "
                   "stress (the whole FE model under the same loads, every mode: about "
                   "2 min for the paper mesh) and each route's error against it")
    p.add_argument("--force", action="store_true", help="overwrite existing postproc files")
    p.add_argument("--fatigue", action="store_true", help="also the fatigue damage of every "
                   "element of the link: rainflow counting and Miner's sum with the run's "
                   "[fatigue] S-N curve, dynamic against static (about 20 s for the paper "
                   "run)")
    add_progress(p)
    p.set_defaults(func=cmd_postprocess)


def cmd_postprocess(args: argparse.Namespace) -> int:
    from trackchain.app.jobs import postprocess_job

    s = postprocess_job(args.dir, args.link, args.modes, args.force,
                        progress=not args.no_progress, fatigue=args.fatigue,
                        stress=args.stress, stress_modes=args.stress_modes,
                        reference=args.reference)
    if args.fatigue:
        f = s["fatigue"]
        print(json.dumps({"elements": s["elements"], "fatigue": {
            k: f[k] for k in ("duration_s", "elements", "max_dynamic", "elements_damaged")}},
            indent=2))
    else:
        print(json.dumps(s["elements"], indent=2))
    return 0


def _add_figures(sub) -> None:
    p = subparser(sub, "figures", "the paper's figures from the files in DIR")
    p.add_argument("dir", help="run folder holding results.h5 (and postproc.h5)")
    p.add_argument("--link", type=int, default=50, help="link number (23-106 for the paper "
                   "vehicle)")
    add_progress(p)
    p.set_defaults(func=cmd_figures)


def cmd_figures(args: argparse.Namespace) -> int:
    from trackchain.app.jobs import figures_job

    paths = figures_job(args.dir, args.link, progress=not args.no_progress)
    print("\n".join(str(p) for p in paths))
    return 0


def _add_reproduce(sub) -> None:
    p = subparser(sub, "reproduce", "the paper's case in one go: simulate, post-process, "
                "figures, link modes and a report comparing each paper number with ours")
    p.add_argument("--out", default=None, metavar="DIR", help="output folder (default: "
                   "./results/reproduce-<timestamp>)")
    p.add_argument("--quick", action="store_true", help="a 0.05 s run: a test of the "
                   "pipeline, not the paper case")
    p.add_argument("--force", action="store_true", help="replace the files of an existing "
                   "output folder")
    from trackchain.app.ensemble import DEFAULT_RUNS

    p.add_argument("--ensemble", type=int, default=DEFAULT_RUNS, metavar="N", help="runs "
                   "of the ensemble: the unperturbed run and N - 1 runs with the initial "
                   "state shifted by 1e-9 m, whose chaotic numbers the report gives as "
                   "distributions (1: the single run)")
    p.add_argument("--workers", type=int, default=1, help="local Dask worker processes for "
                   "the perturbed runs (beside the main run's own process)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help="a running Dask "
                   "scheduler for the perturbed runs instead of a local cluster")
    p.add_argument("--reference", action="store_true", help="also link 50's full-FE "
                   "reference stress (every mode of the paper mesh; 2-3 min more on 2 cores)")
    add_pins_option(p)
    add_terrain_option(p)
    add_progress(p)
    p.set_defaults(func=cmd_reproduce)


def cmd_reproduce(args: argparse.Namespace) -> int:
    """``trackchain reproduce``: report.md and report.html beside every run file."""
    from trackchain.app.jobs import default_out, reproduce_job

    out = args.out or default_out("reproduce")
    r = reproduce_job(out, quick=args.quick, progress=not args.no_progress, force=args.force,
                      ensemble=args.ensemble, workers=args.workers, scheduler=args.scheduler,
                      reference=args.reference, pins=args.pins, terrain=args.terrain)
    c = r["counts"]
    ens = r["ensemble"]
    runs = "" if ens is None else f"; ensemble: {ens['used']} runs used" + (
        f", {len(ens['failed'])} failed (seeds "
        f"{', '.join(str(f['seed']) for f in ens['failed'])})" if ens["failed"] else "")
    print(f"written: {r['report_md']}, {r['report_html']} ({c['agrees']} agree, "
          f"{c['differs']} differ, {c['reported']} reported{runs}; {r['wall_s']:.0f} s)")
    return 0 if r["completed"] else 1


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="trackchain", description="Vibration and dynamic stress of track chains.")
    parser.add_argument("--version", action="version",
                        version=f"trackchain {trackchain.__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    _add_params(sub)
    _add_modes(sub)
    _add_info(sub)
    _add_simulate(sub)
    _add_postprocess(sub)
    _add_figures(sub)
    _add_reproduce(sub)
    from trackchain.app.duty.cli import add_duty_cycle
    from trackchain.app.export_vtk import add_export_vtk
    from trackchain.app.sweep import add_sweep

    add_export_vtk(sub)
    add_sweep(sub)
    add_duty_cycle(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except InputError as exc:
        print(f"trackchain {args.command}: bad input: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader of stdout went away (e.g. `| head`): not an error
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
