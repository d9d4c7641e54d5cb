"""``trackchain export-vtk DIR``: a ParaView time series of a run (docs/cli.md).

``DIR/vtk/run_<record>.vtu``, one file per exported record, and ``DIR/vtk/run.pvd``, their
collection over time: every link as the FE link mesh placed by its recorded frame, the
wheels as coarse cylinders and the chassis as a box (:func:`body_solids`), the von Mises
stress of the post-processed link (``DIR/postproc.h5``) as a cell field. The files are
written by :mod:`trackchain.io.vtk_series`; no Exudyn is loaded.

``add_export_vtk(sub)`` adds the subcommand to the ``trackchain`` parser's subparsers and
``cmd_export_vtk(args)`` runs it; :func:`export_vtk` is the job itself.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from trackchain.app.args import subparser
from trackchain.errors import FileFormatError, InputError

RESULTS, POSTPROC = "results.h5", "postproc.h5"
VTK_DIR = "vtk"  # DIR/vtk unless --out
NAME = "run"  # run.pvd, run_<record index>.vtu
DEFAULT_INTERVAL_S = 0.01  # --every default: records this far apart (every 10th 1 ms record)
CHASSIS_CLEARANCE = 0.05  # m, between the chassis box and each chain's inner edge
STRESS_CHOICES = ("link", "all")


# --------------------------------------------------------------------------------------------
# the bodies' solids
# --------------------------------------------------------------------------------------------
def sprocket_display_radius(params) -> float:
    """Radius (m) of the sprocket's disc: the circle on which the rails of the wrapped links
    lie at mid-link, sqrt(R^2 - (pitch/2)^2) - rail_top (R the pin pitch radius), as the
    other wheels' radius is their rail-contact radius; the teeth are not drawn."""
    g = params.link.geometry
    r = params.sprocket.pitch_radius(g.pitch)
    return math.sqrt(r * r - (g.pitch / 2) ** 2) - g.rail_top


def chassis_size(params, layout) -> tuple[float, float, float]:
    """Edge lengths (X, Y, Z) m of the chassis box, centred on its centre of mass: the
    wheelbase (sprocket to idler centre at t = 0) long, down to the lower rollers' axle
    height (so twice the centre of mass' height above it) and the gauge less one link width
    and twice ``CHASSIS_CLEARANCE`` wide (it sits between the chains)."""
    length = float(layout.idler[0] - layout.sprocket[0])
    height = 2.0 * float(layout.chassis[1] - layout.rollers[:, 1].mean())
    width = params.track.gauge - params.link.geometry.width - 2 * CHASSIS_CLEARANCE
    return length, height, max(width, 0.1 * params.track.gauge)


def body_solids(params) -> dict:
    """{body number: (kind, Solid)} of the wheels (cylinders about their z axis, of the
    wheel's rail-contact radius and width; the sprocket: :func:`sprocket_display_radius`)
    and the chassis (:func:`chassis_size`), each in its centroidal body frame."""
    from trackchain.io.vtk_series import box, cylinder
    from trackchain.model.layout import build_layout  # pure numpy: no Exudyn
    from trackchain.topology import CHASSIS, SIDES, Topology

    top = Topology.of(params)
    wheel = {"sprocket": ("sprocket", sprocket_display_radius(params), params.sprocket.width),
             "idler": ("idler", params.idler.radius, params.idler.width),
             "rollers": ("roller", params.rollers.radius, params.rollers.width),
             "carrier": ("carrier", params.carrier.radius, params.carrier.width)}
    out = {CHASSIS: ("chassis", box(chassis_size(params, build_layout(params))))}
    for side in SIDES:
        for kind, numbers in top.wheels(side).items():
            name, r, w = wheel[kind]
            for b in numbers:
                out[b] = (name, cylinder(r, w))
    return out


# --------------------------------------------------------------------------------------------
# the post-processed link's stresses
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class LinkStress:
    """Von Mises stress of every element of the links at a record, from modal coordinates
    and the link's element-centre stress modes: sigma = sum_k P_k sigma_k.

    The post-processed link ``link`` from its own dynamic modal coordinates (``time`` (s,),
    ``P`` (s, M), sampled at the record's time, linearly between samples); with ``every``
    the other links too, from postproc.h5's ``all_links/P_dynamic`` (n, L, M) at the
    record (driven by the output-step records). ``links`` (L,) is the scene's link order."""

    link: int
    forcing: str
    links: np.ndarray
    flat_modes: np.ndarray  # (M, E * 6) Pa per unit coordinate
    time: np.ndarray
    P: np.ndarray
    every: np.ndarray | None = None  # (n, L, M) in ``links`` order
    every_modes: np.ndarray | None = None  # (M, E * 6) of ``every`` (default flat_modes)

    @property
    def n_elements(self) -> int:
        return self.flat_modes.shape[1] // 6

    def modal_at(self, t: float) -> np.ndarray | None:
        """The link's modal coordinates (M,) at time t (None outside its samples)."""
        ts = self.time
        span = 1e-9 * max(float(ts[-1] - ts[0]), 1.0)
        if t < ts[0] - span or t > ts[-1] + span:
            return None
        j = int(np.clip(np.searchsorted(ts, t, side="right") - 1, 0, len(ts) - 2))
        for k in (j, j + 1):  # a sample at the record's time: taken as it is
            if abs(ts[k] - t) <= span:
                return self.P[k]
        w = (t - ts[j]) / (ts[j + 1] - ts[j])
        return (1 - w) * self.P[j] + w * self.P[j + 1]

    def von_mises(self, P: np.ndarray, flat: np.ndarray | None = None) -> np.ndarray:
        """Von Mises stress (..., E) Pa for coefficients P (..., M) of the shapes ``flat``
        (default ``flat_modes``)."""
        from trackchain.fe_link.stress import von_mises

        flat = self.flat_modes if flat is None else flat
        s = (P @ flat).reshape(P.shape[:-1] + (self.n_elements, 6))
        return von_mises(s)

    def at(self, i: int, t: float) -> np.ndarray:
        """(L, E) Pa at record i (time t): NaN for the links without stress."""
        L, E = len(self.links), self.n_elements
        every_modes = self.flat_modes if self.every_modes is None else self.every_modes
        out = (self.von_mises(self.every[i], every_modes) if self.every is not None
               else np.full((L, E), np.nan))
        li = int(np.flatnonzero(self.links == self.link)[0])
        P = self.modal_at(t)
        out[li] = np.nan if P is None else self.von_mises(P)
        return out


def link_stress(rec, pp, stress: str = "link", where: str | Path = POSTPROC) -> LinkStress:
    """The stresses of postproc.h5 (``pp``) for the run ``rec``: the link's, and with
    ``stress = 'all'`` every link's. FileFormatError naming ``where`` (the file of ``pp``)
    if ``pp`` is not of this run, or its modes or mesh are not those of the run's link."""
    from trackchain.fe_link.link import build_link, link_modes, link_stress_modes

    if pp.info.run_id != rec.info.run_id:
        raise FileFormatError(f"{where}: computed from run {pp.info.run_id}, but {RESULTS} "
                              f"holds run {rec.info.run_id}; run postprocess --force")
    fe = build_link(rec.params.link, "paper")
    n_modes = len(pp.frequencies_hz)
    if fe.mesh.n_elements != len(pp.elements.peak_von_mises_dynamic):
        raise FileFormatError(f"{where}: {len(pp.elements.peak_von_mises_dynamic)} elements, "
                              f"the run's paper mesh of the link has {fe.mesh.n_elements}")
    modes = link_modes(fe, n_modes)
    if not np.allclose(modes.frequencies_hz, pp.frequencies_hz, rtol=1e-6, atol=0):
        raise FileFormatError(f"{where}: its modes ({pp.frequencies_hz[0]:.1f} Hz ...) are "
                              "not those of the run's link "
                              f"({modes.frequencies_hz[0]:.1f} Hz ...)")
    sm = link_stress_modes(fe, modes)  # (M, E, 6)
    links = np.asarray(rec.contact.link_number)
    every = None
    if stress == "all":
        a = pp.all_links
        if len(a.time) != len(rec.time) or np.abs(a.time - rec.time).max() > 1e-9:
            raise FileFormatError(f"{where}: all_links/time is not the records' time of "
                                  f"{RESULTS}")
        order = [int(np.flatnonzero(a.links == b)[0]) for b in links]
        every = a.P_dynamic[:, order]
    flat, P = sm.reshape(n_modes, -1), np.asarray(pp.modal_coordinates.dynamic)
    if pp.corrected is not None:  # the reported stress: the corrected route's coefficients
        flat, P = _corrected(fe, pp, where)
    return LinkStress(int(pp.info.link), pp.info.forcing, links, flat, np.asarray(pp.time),
                      P, every, sm.reshape(n_modes, -1))


def _corrected(fe, pp, where) -> tuple[np.ndarray, np.ndarray]:
    """Shapes (m, E * 6) and coefficients (n, m) of the corrected stress of postproc.h5's
    ``corrected/`` (static stresses of the load components, then the stress modes), checked
    against its named elements' stresses."""
    from trackchain.postproc.link_stress import stress_model

    c = np.hstack([pp.corrected.load_components, pp.corrected.dynamic_part])
    model = stress_model(fe, pp.corrected.dynamic_part.shape[1])
    shapes = np.concatenate([model.basis.stresses, model.stress_modes])
    if shapes.shape[0] != c.shape[1]:
        raise FileFormatError(f"{where}: corrected/ holds {c.shape[1]} coefficients, the "
                              f"run's link model {shapes.shape[0]}")
    named = np.einsum("tm,mpi->tpi", c, shapes[:, list(pp.picks.elements)])
    scale = max(float(np.abs(pp.picks.stress_dynamic).max(initial=0.0)), 1.0)
    if not np.allclose(named, pp.picks.stress_dynamic, rtol=0, atol=1e-6 * scale):
        raise FileFormatError(f"{where}: corrected/ does not give its picks' stresses with "
                              "the run's link model (another mesh or parameters)")
    return shapes.reshape(len(shapes), -1), c


# --------------------------------------------------------------------------------------------
# the job
# --------------------------------------------------------------------------------------------
def select_records(times: np.ndarray, every: int, t_start: float | None = None,
                   t_end: float | None = None) -> np.ndarray:
    """Indices of the records to export: every ``every``-th (index a multiple of it, so
    that exports of different windows share their frames) with t_start <= t <= t_end."""
    times = np.asarray(times)
    tol = 1e-9 * max(float(times[-1]) if len(times) else 1.0, 1.0)
    keep = np.arange(len(times)) % every == 0
    if t_start is not None:
        keep &= times >= t_start - tol
    if t_end is not None:
        keep &= times <= t_end + tol
    return np.flatnonzero(keep)


def _check_options(every: int | None, t_start: float | None, t_end: float | None,
                   stress: str) -> None:
    if every is not None and (isinstance(every, bool) or not isinstance(every, (int,
                                                                                 np.integer))
                              or every < 1):
        raise InputError(f"every = {every!r}: must be a whole number >= 1 (records)")
    for name, v in (("t-start", t_start), ("t-end", t_end)):
        if v is not None and not (math.isfinite(v) and v >= 0):
            raise InputError(f"{name} = {v!r}: must be a time >= 0, s")
    if t_start is not None and t_end is not None and t_start > t_end:
        raise InputError(f"t-start = {t_start!r}: must not be after t-end = {t_end!r}")
    if stress not in STRESS_CHOICES:
        raise InputError(f"stress = {stress!r}: must be one of {', '.join(STRESS_CHOICES)}")


def export_vtk(run_dir: str | Path, out: str | Path | None = None, every: int | None = None,
               t_start: float | None = None, t_end: float | None = None,
               link: int | None = None, stress: str = "link", force: bool = False,
               float32: bool = False, progress: bool = False) -> dict:
    """Write the ParaView time series of the run in ``run_dir`` into ``out`` (default
    ``run_dir/vtk``): ``run.pvd`` and one ``run_<record index>.vtu`` per exported record
    (:func:`select_records`; ``every`` default: the records ``DEFAULT_INTERVAL_S`` apart).
    The von Mises field holds the post-processed link's stress when ``run_dir/postproc.h5``
    exists (``link``, if given, must be its link), with ``stress = 'all'`` every link's.
    Points in float64 (float32 with ``float32``: half the size, positions rounded to about
    2e-7 m). An existing export in ``out`` is refused unless ``force``. Returns the summary printed
    by the command."""
    from tqdm import tqdm

    from trackchain.fe_link.link import link_mesh
    from trackchain.io.results import read_postproc, read_results
    from trackchain.io.vtk_series import existing_frames, vehicle_scene, write_series

    wall = time.perf_counter()
    _check_options(every, t_start, t_end, stress)
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise InputError(f"dir = {str(run_dir)!r}: no such run folder")
    out = Path(out) if out is not None else run_dir / VTK_DIR
    if out.exists() and not out.is_dir():
        raise InputError(f"out = {str(out)!r}: exists and is not a folder")
    if not force and ((out / f"{NAME}.pvd").exists() or existing_frames(out, NAME)):
        raise InputError(f"out = {str(out)!r}: holds an export ({NAME}.pvd, {NAME}_*.vtu); "
                         "pass --force to replace it")
    rec = read_results(run_dir / RESULTS)
    if link is not None:
        rec.topology.check_link(link)
    if every is None:
        every = max(1, round(DEFAULT_INTERVAL_S / rec.info.output_dt))
    indices = select_records(rec.time, every, t_start, t_end)
    if len(indices) == 0:
        raise InputError(f"t-start = {t_start!r}, t-end = {t_end!r}, every = {every}: no "
                         f"record to export (the run's records span {rec.time[0]:g} ... "
                         f"{rec.time[-1]:g} s)")
    pp_path = run_dir / POSTPROC
    pp = read_postproc(pp_path) if pp_path.is_file() else None
    if pp is None and (link is not None or stress == "all"):
        what = f"link = {link}" if link is not None else "stress = 'all'"
        raise InputError(f"{what}: needs {pp_path} (run trackchain postprocess "
                         f"{run_dir}{'' if link is None else f' --link {link}'})")
    if pp is not None and link is not None and int(pp.info.link) != link:
        raise InputError(f"link = {link}: {pp_path} holds link {int(pp.info.link)}; run "
                         f"trackchain postprocess {run_dir} --link {link} --force")
    src = link_stress(rec, pp, stress, pp_path) if pp is not None else None
    params = rec.params
    mesh = link_mesh(params.link, "paper")
    scene = vehicle_scene(rec.bodies.number, rec.contact.link_number, mesh.nodes, mesh.hexes,
                          rec.info.link_center_of_mass_m, body_solids(params))
    bar = tqdm(total=len(indices), desc="export-vtk", disable=not progress, mininterval=0.5)
    pvd = write_series(out, scene, rec.time, rec.bodies.position, rec.bodies.euler_parameters,
                       indices, (lambda i: src.at(i, float(rec.time[i]))) if src else None,
                       NAME, done=lambda i: bar.update(1), float32=float32)
    bar.close()
    files = existing_frames(out, NAME)
    size = sum(p.stat().st_size for p in files) + pvd.stat().st_size
    return {"out": str(out), "pvd": str(pvd), "frames": int(len(indices)), "every": int(every),
            "interval_s": float(every * rec.info.output_dt),
            "t_first_s": float(rec.time[indices[0]]), "t_last_s": float(rec.time[indices[-1]]),
            "points_per_frame": scene.n_points, "cells_per_frame": scene.n_cells,
            "float32": bool(float32),
            "bytes": int(size), "wall_s": round(time.perf_counter() - wall, 2),
            "von_mises": None if src is None else {
                "link": src.link, "forcing": src.forcing,
                "links": "all" if stress == "all" else "link"}}


# --------------------------------------------------------------------------------------------
# the command
# --------------------------------------------------------------------------------------------
def add_export_vtk(sub) -> argparse.ArgumentParser:
    """Add ``export-vtk`` to the subparsers ``sub`` of the trackchain command."""
    p = subparser(sub, "export-vtk", "ParaView time series of the run in DIR: "
                   "DIR/vtk/run.pvd and one .vtu per exported record")
    p.add_argument("dir", help="run folder holding results.h5 (and postproc.h5)")
    p.add_argument("--every", type=int, default=None, metavar="N",
                   help=f"export every N-th record (default: the records "
                   f"{DEFAULT_INTERVAL_S * 1e3:g} ms apart, every 10th of the paper run's "
                   "1 ms records)")
    p.add_argument("--t-start", type=float, default=None, metavar="T",
                   help="first time exported, s (default: the first record)")
    p.add_argument("--t-end", type=float, default=None, metavar="T",
                   help="last time exported, s (default: the last record)")
    p.add_argument("--link", type=int, default=None, metavar="N",
                   help="the link whose stress is shown: read from DIR/postproc.h5; if "
                   "given, it must be the link postproc.h5 holds (default: that link)")
    p.add_argument("--stress", default="link", choices=STRESS_CHOICES,
                   help="von_mises of the post-processed link only (from its own modal "
                   "coordinates), or also of every other link (all: from postproc.h5's "
                   "all_links, driven by the output-step records)")
    p.add_argument("--out", default=None, metavar="OUT",
                   help="folder of the files (default: DIR/vtk)")
    p.add_argument("--float32", action="store_true",
                   help="points in single precision: about half the size (positions "
                   "rounded to about 2e-7 m)")
    p.add_argument("--force", action="store_true",
                   help="replace an existing export in the folder")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_export_vtk)
    return p


def cmd_export_vtk(args: argparse.Namespace) -> int:
    """``trackchain export-vtk``: prints a JSON summary (files, frames, size, wall time)."""
    s = export_vtk(args.dir, args.out, args.every, args.t_start, args.t_end, args.link,
                   args.stress, args.force, args.float32, progress=not args.no_progress)
    print(json.dumps(s, indent=2))
    return 0
