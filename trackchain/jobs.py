"""Whole jobs shared by the command line and the scripts: simulate to a directory, figures."""

from __future__ import annotations

import time
from pathlib import Path

from trackchain.io.files import write_json
from trackchain.params import ParameterError, Params, with_changes


def default_out(command: str) -> Path:
    """``./results/<command>-<timestamp>`` (INTERFACE.md)."""
    return Path("results") / f"{command}-{time.strftime('%Y%m%d-%H%M%S')}"


def checked_params(params: Params, t_end: float | None, dt: float | None,
                   links: str = "rigid") -> Params:
    """Apply command-line overrides, validated before anything is built."""
    if links != "rigid":
        raise ParameterError(f"links = {links!r}: must be 'rigid' (the FFRF link model is "
                             "not implemented yet)")
    changes = {}
    if t_end is not None:
        changes["simulation__t_end"] = t_end
    if dt is not None:
        changes["simulation__dt"] = dt
    if changes:
        sim = params.simulation
        out_dt = max(sim.output_dt, dt or sim.dt)
        changes["simulation__output_dt"] = min(out_dt, t_end or sim.t_end)
        params = with_changes(params, **changes)
    return params


def simulate_job(params: Params, out_dir: str | Path, progress: bool = True) -> dict:
    """Run the vehicle, write ``results.h5`` and ``summary.json`` (also after a failure)."""
    from trackchain.io.results import write_results
    from trackchain.model.contact import KINDS
    from trackchain.model.layout import build_layout
    from trackchain.model.simulate import Runner, run, summarise

    build_layout(params)  # refuse a chain that cannot wrap before building anything
    out = Path(out_dir)
    runner = Runner(params)
    res = run(params, progress=progress, runner=runner)
    summary = summarise(runner, res)
    write_results(out / "results.h5", res.data, params=params, body_numbers=runner.body_ids,
                  joint_numbers=runner.joint_ids, link_numbers=runner.link_ids, kinds=KINDS,
                  joint_data=runner.joint_data,
                  attrs={"completed": res.completed, "message": res.message, "links": "rigid",
                         "link_center_of_mass_m": runner.veh.link_props.center_of_mass,
                         "link_inertia_kgm2": runner.veh.link_props.inertia,
                         "link_mass_kg": runner.veh.link_props.mass})
    write_json(out / "summary.json", summary)
    return summary


def _read_run(run_dir: Path, link: int) -> dict:
    """The results of a run directory; a bad link number or an unreadable file is bad input."""
    from trackchain.io.results import read_results

    if not (23 <= link <= 106):
        raise ParameterError(f"link = {link}: must be a link number in [23, 106]")
    try:
        return read_results(run_dir / "results.h5")
    except (FileNotFoundError, ValueError) as exc:
        raise ParameterError(str(exc)) from exc


def figures_job(run_dir: str | Path, link: int = 50) -> list[Path]:
    """The paper's vehicle figures from ``run_dir/results.h5`` into ``run_dir/figures``."""
    from trackchain.visuals.vehicle import vehicle_figures

    run_dir = Path(run_dir)
    res = _read_run(run_dir, link)
    paths = vehicle_figures(res, run_dir / "figures", link)
    pp_file = run_dir / "postproc.h5"
    if pp_file.is_file():
        from trackchain.fe_link.link import build_link
        from trackchain.io.results import read_postproc
        from trackchain.postproc.pipeline import load_params_from
        from trackchain.visuals.postproc import postproc_figures

        pp = read_postproc(pp_file)
        mesh = build_link(load_params_from(res).link, "paper").mesh
        paths += postproc_figures(pp, run_dir / "figures", mesh.centroids())
        paths += _snapshot_figures(run_dir, mesh, pp)
    return paths


def _snapshot_figures(run_dir: Path, mesh, pp: dict) -> list[Path]:
    """Fig. 21 and 22 from the static snapshot VTU files."""
    import json

    from trackchain.io.vtu import read_cell_field
    from trackchain.visuals.link import draw_element_field

    snaps = json.loads(pp["attrs"]["summary_json"]).get("static_snapshots", {})
    paths = []
    for fig, kind in (("fig21", "sprocket"), ("fig22", "idler")):
        if kind not in snaps:
            continue
        vm = read_cell_field(run_dir / snaps[kind]["vtu"], "von_mises")
        title = (f"{fig.replace('fig', 'Fig. ')}: static von Mises, pin ends clamped, largest "
                 f"{kind} force ({snaps[kind]['force_N'] / 1e3:.1f} kN, "
                 f"t = {snaps[kind]['time_s']:.3f} s)")
        paths.append(draw_element_field(
            mesh, vm, run_dir / "figures" / f"{fig}_static_{kind}.png", title))
    return paths
    return paths


def postprocess_job(run_dir: str | Path, link: int = 50, n_modes: int = 10,
                    force: bool = False) -> dict:
    """``postproc.h5`` and ``postproc_summary.json`` in ``run_dir`` from its results.h5."""
    from trackchain.io.results import write_postproc
    from trackchain.postproc.pipeline import postprocess_link, summary

    run_dir = Path(run_dir)
    targets = [run_dir / "postproc.h5", run_dir / "postproc_summary.json"]
    if not force and any(p.exists() for p in targets):
        raise ParameterError(f"{targets[0].parent}: postproc files exist; pass --force to "
                             "overwrite them")
    res = _read_run(run_dir, link)
    missing = [k for k in ("joints/multipliers", "joints/body0", "contact/moment_global",
                           "bodies/angular_acceleration_body") if k not in res]
    if missing:
        raise ParameterError(f"{run_dir / 'results.h5'}: missing dataset {missing[0]} "
                             "(written by an older trackchain? run simulate again)")
    post = postprocess_link(res, link, n_modes, all_links=True)
    s = summary(post)
    s["static_snapshots"] = static_snapshots(res, link, run_dir)
    write_postproc(targets[0], post, s)
    write_json(targets[1], s)
    return s


def static_snapshots(res: dict, link: int, run_dir: Path) -> dict:
    """Clamped FE snapshots at the instants of the largest sprocket and idler contact force on
    ``link`` (the paper's t = 1.2 s and 2.4 s): VTU files and their peak von Mises."""
    import numpy as np

    from trackchain.fe_link.link import build_link
    from trackchain.io.vtu import write_mesh_vtu
    from trackchain.kinematics import rotation_from_ep
    from trackchain.postproc.modal_forces import KIND_SETS
    from trackchain.postproc.pipeline import load_params_from
    from trackchain.postproc.static_fe import clamped_static_von_mises

    fe = build_link(load_params_from(res).link, "paper")
    kinds = [k.decode() for k in res["contact/kinds"]]
    li = list(res["contact/link_number"]).index(link)
    row = list(res["bodies/number"]).index(link)
    out = {}
    for kind in ("sprocket", "idler"):
        k = kinds.index(kind)
        F = res["contact/force_global"][:, k, li]
        i = int(np.argmax(np.linalg.norm(F, axis=1)))
        A = rotation_from_ep(res["bodies/euler_parameters"][i, row])
        Fb, Mb = A.T @ F[i], A.T @ res["contact/moment_global"][i, k, li]
        vm = clamped_static_von_mises(fe, KIND_SETS[kind], Fb, Mb)
        write_mesh_vtu(run_dir / f"static_{kind}.vtu", fe.mesh, cell_fields={"von_mises": vm})
        out[kind] = {"time_s": float(res["time"][i]), "force_N": float(np.linalg.norm(F[i])),
                     "peak_von_mises_Pa": float(vm.max()), "vtu": f"static_{kind}.vtu"}
    return out
