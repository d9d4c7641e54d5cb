"""The patch route on a run, measured (scripts/patch_route_study.py; docs/link-stress.md
section 21), free of Exudyn: one link's stress history on the filleted tet10 link from the
run's own contact points, quasi-static and corrected (mode acceleration), with

- the basis interpolation against direct static FE solves of the distributed loads at the
  link's largest peaks (the strip at its own station, the bearings at their own angles);
- the corrected route's mode-count convergence at the named locations and the hot spots;
- the named locations and the dynamic/static ratios beside the paper mesh's on the same
  loads (where the load is introduced as node-set wrenches, section 13).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from trackchain.fe_link.convergence import _peak_rss_gb
from trackchain.fe_link.link import build_link
from trackchain.fe_link.patch_basis import (
    PatchBasis,
    build_patch_basis,
    centrifugal_fields,
    patch_zone,
)
from trackchain.fe_link.quadratic_convergence import hot_spots, location_name
from trackchain.fe_link.quadratic_link import (
    InertiaRelief,
    QuadraticLinkFE,
    build_quadratic_link,
    named_points,
    point_stresses,
    sharp_zone,
    surface_stresses,
)
from trackchain.fe_link.stress import von_mises
from trackchain.postproc import link_stress as ls
from trackchain.postproc import patch_stress as ps
from trackchain.postproc.every_link import centrifugal_coefficients, expand
from trackchain.postproc.pipeline import element_picks
from trackchain.postproc.stress_routes import named_measures

N_PEAKS = 20  # the sampled instants: the history's largest peaks
PEAK_SEPARATION = 0.005  # s between two sampled peaks (distinct events)
COUNTS = (40, 80, 120)  # the corrected route's mode counts (the last the study's reference)
REPORTED_MODES = ls.STRESS_MODES["corrected"]  # 80, as the paper mesh's reported route
LOAD = "held"  # every step's load acted unchanged over it (the every-step records)


def largest_peaks(step_max: np.ndarray, dt: float, n: int = N_PEAKS,
                  separation: float = PEAK_SEPARATION) -> np.ndarray:
    """The steps (n,) of the ``n`` largest values of step_max (n_t,), each at least
    ``separation`` s from the ones before (greedy, largest first)."""
    gap = max(1, round(separation / dt))
    chosen: list[int] = []
    for k in np.argsort(-step_max):
        if all(abs(int(k) - j) >= gap for j in chosen):
            chosen.append(int(k))
            if len(chosen) == n:
                break
    return np.array(sorted(chosen), int)


@dataclass
class Prepared:
    """A link's run loads on a filleted mesh with its patch basis: the FE link, its
    inertia-relief solver, the basis (with modes), the every-step time (n_t,) s, compact
    components (n_t, 33), contact values (n_t, 37) and coefficients (n_t, J), the named
    points, the surface points (ns, 3) and the singular (sharp) and patch zones (ns,)."""

    link_params: object
    com: np.ndarray
    fe: QuadraticLinkFE
    solver: InertiaRelief
    basis: PatchBasis
    t: np.ndarray
    compact: np.ndarray
    values: np.ndarray
    c: np.ndarray
    picks: dict
    points: np.ndarray
    sharp: np.ndarray
    patch: np.ndarray
    wall_s: dict
    static_peak_step: np.ndarray | None = None  # each surface node's quasi-static peak step

    @property
    def dt(self) -> float:
        return float(self.t[1] - self.t[0])


def prepare(rec, link: int, mesh: str, n_modes: int, log=print) -> Prepared:
    """Mesh ``mesh``, factorise, build the patch basis with ``n_modes`` modes and the
    coefficients of link ``link``'s every-step loads in run record ``rec``."""
    p = rec.params.link
    com = np.asarray(rec.info.link_center_of_mass_m, float)
    t, compact, values = ps.link_series(rec, link)
    wall = {}
    t0 = time.perf_counter()
    fe = build_quadratic_link(p, mesh)
    solver = InertiaRelief(fe)
    wall["build_and_factorise"] = time.perf_counter() - t0
    log(f"{mesh}: {fe.n_dofs} dofs, built and factorised in {wall['build_and_factorise']:.0f} s")
    t0 = time.perf_counter()
    picks = named_points(p)
    basis = build_patch_basis(fe, p, com, solver, points=np.array(list(picks.values())),
                              n_modes=n_modes)
    wall["basis_and_modes"] = time.perf_counter() - t0
    log(f"basis: {basis.n_columns} columns and {n_modes} modes in "
        f"{wall['basis_and_modes']:.0f} s")
    c = ps.coefficients(basis, compact, values)
    pts = fe.mesh.nodes[basis.surface]
    return Prepared(p, com, fe, solver, basis, t, compact, values, c, picks, pts,
                    sharp_zone(fe, p, pts), patch_zone(fe, p, pts), wall)


def interpolation(prep: Prepared, n_peaks: int = N_PEAKS, log=print) -> dict:
    """The quasi-static history over every step and the ``n_peaks`` largest peaks outside
    the sharp corners' and the patches' zones (the hot spots' places) solved directly against
    the interpolated: the peak's error, the largest error over the surface outside the zones
    and inside the patch zones (both of the instant's peak) and at the named points (of
    their history's peak)."""
    p, b, c = prep.link_params, prep.basis, prep.c
    clear = ~(prep.sharp | prep.patch)
    t0 = time.perf_counter()
    peak, at, step_max = ps.surface_von_mises(b, c, mask=clear)
    prep.static_peak_step = at
    prep.wall_s["quasi_static_history"] = time.perf_counter() - t0
    log(f"quasi-static history: {len(c)} steps over {len(b.surface)} surface nodes in "
        f"{prep.wall_s['quasi_static_history']:.0f} s")
    steps = largest_peaks(step_max, prep.dt, n_peaks)
    t0 = time.perf_counter()
    direct = np.column_stack([ps.direct_loads(prep.fe, p, prep.com, prep.compact[k],
                                              prep.values[k]) for k in steps])
    Ud = prep.solver.solve(direct)
    _, Sd = surface_stresses(prep.fe, Ud)
    named_direct = named_measures(point_stresses(prep.fe, b.points, Ud), prep.picks)  # (n, P)
    prep.wall_s["direct_solves"] = time.perf_counter() - t0
    vm_d = von_mises(Sd)  # (n, ns)
    vm_i = von_mises(np.einsum("kj,jsi->ksi", c[steps], b.stresses))
    zone = prep.patch & ~prep.sharp
    err_zone = np.abs(vm_i[:, zone] - vm_d[:, zone]).max(1) if zone.any() else np.zeros(
        len(steps))
    vm_d, vm_i = vm_d[:, clear], vm_i[:, clear]  # the results' places
    clear_pts = prep.points[clear]
    x, _, F = ps.rail_contacts(prep.values)
    named_t = named_measures(np.einsum("tj,jpi->tpi", c, b.point_stresses), prep.picks)  # (n_t, P)
    named_err = (named_t[steps] - named_direct) / named_t.max(0)
    instants = []
    for i, k in enumerate(steps):
        top = int(np.argmax(vm_d[i]))
        instants.append({
            "time_s": float(prep.t[k]), "peak_direct_Pa": float(vm_d[i].max()),
            "peak_interpolated_Pa": float(vm_i[i].max()),
            "peak_error": float(vm_i[i].max() / vm_d[i].max() - 1),
            "largest_error_over_surface": float(np.abs(vm_i[i] - vm_d[i]).max()
                                                / vm_d[i].max()),
            "largest_error_in_patch_zones": float(err_zone[i] / vm_d[i].max()),
            "where": location_name(p, clear_pts[top]), "point_m": clear_pts[top].tolist(),
            "rail_stations_m": [float(v) if np.any(F[k, r]) else None
                                for r, v in enumerate(x[k])],
            "bearing_angles_deg": {lab: float(np.degrees(np.arctan2(
                ps._set(prep.compact[k], lab)[1], ps._set(prep.compact[k], lab)[0])))
                for lab in ps.BEARINGS}})
    err = np.abs([d["peak_error"] for d in instants])
    over = np.array([d["largest_error_over_surface"] for d in instants])
    inzone = np.array([d["largest_error_in_patch_zones"] for d in instants])
    return {"peaks": instants,
            "peak_error": {"max_abs": float(err.max()), "median_abs": float(np.median(err))},
            "largest_error_over_surface": {"max": float(over.max()),
                                           "median": float(np.median(over))},
            "largest_error_in_patch_zones": {"max": float(inzone.max()),
                                             "median": float(np.median(inzone))},
            "named_error_of_peak_max_abs": {k: float(np.abs(named_err[:, j]).max())
                                            for j, k in enumerate(prep.picks)},
            "quasi_static_surface_peak": _spot(p, prep.points, peak, at, prep.t, clear),
            "patch_zone_peak": _spot(p, prep.points, peak, at, prep.t,
                                     prep.patch & ~prep.sharp),
            "sharp_corner_peak": _spot(p, prep.points, peak, at, prep.t, prep.sharp)}


def _spot(link, pts, peak, at, t, mask) -> dict:
    """The largest peak among the surface nodes ``mask``: value, place, name, time."""
    i = np.flatnonzero(mask)[int(np.argmax(peak[mask]))]
    return {"max_Pa": float(peak[i]), "where": location_name(link, pts[i]),
            "point_m": pts[i].tolist(), "time_s": float(t[at[i]])}


def dynamic(prep: Prepared, counts=COUNTS, log=print) -> dict:
    """The corrected route with each mode count: the named locations' peaks (dynamic and
    quasi-static, their ratio) and, at the reported count, the ten hottest surface spots
    outside the sharp and patch zones with their ratios; every count's change against the
    largest at the named locations and at those spots."""
    p, b, c, dt = prep.link_params, prep.basis, prep.c, prep.dt
    named_model = ps.stress_model(b, at_points=True)
    surface_model = ps.stress_model(b)
    static_named = named_measures(ls.route_stress(named_model, "quasi_static", c, dt).at(
        range(len(prep.picks))), prep.picks).max(0)
    t0 = time.perf_counter()
    static_peak = ls.route_stress(surface_model, "quasi_static", c, dt).peaks()
    P, _ = ls.modal_response(surface_model, c, dt, LOAD)
    named, peaks = {}, {}
    for n in counts:
        h = ls.route_stress(named_model, "corrected", c, dt, LOAD, n, P[:, :n])
        named[n] = named_measures(h.at(range(len(prep.picks))), prep.picks).max(0)
        peaks[n] = ls.route_stress(surface_model, "corrected", c, dt, LOAD, n,
                                   P[:, :n]).peaks()
        log(f"corrected route, {n} modes: {time.perf_counter() - t0:.0f} s")
    prep.wall_s["corrected_histories"] = time.perf_counter() - t0
    ref = max(counts)
    rep = REPORTED_MODES if REPORTED_MODES in counts else ref
    clear = ~(prep.sharp | prep.patch)
    spots = hot_spots(prep.points, peaks[rep], ~clear)
    return {
        "counts": list(counts), "reported_modes": rep,
        "frequencies_hz": (b.omega / (2 * np.pi)).tolist(),
        "named": {k: {"peak_dynamic_Pa": float(named[rep][j]),
                      "peak_static_Pa": float(static_named[j]),
                      "ratio_dynamic_static": float(named[rep][j] / static_named[j]),
                      "change_with_modes": {str(n): float(named[n][j] / named[ref][j] - 1)
                                            for n in counts}}
                  for j, k in enumerate(prep.picks)},
        "hot_spots": [{"where": location_name(p, prep.points[i]),
                       "point_m": prep.points[i].tolist(),
                       "peak_dynamic_Pa": float(peaks[rep][i]),
                       "peak_static_Pa": float(static_peak[i]),
                       "ratio_dynamic_static": float(peaks[rep][i] / static_peak[i]),
                       "change_with_modes": {str(n): float(peaks[n][i] / peaks[ref][i] - 1)
                                             for n in counts}} for i in spots],
        "by_place": by_place(p, prep.points, peaks[rep], static_peak, prep.sharp, prep.patch),
        "zones": {"sharp_nodes": int(prep.sharp.sum()), "patch_nodes": int(prep.patch.sum()),
                  "surface_nodes": len(prep.points)},
    }


def by_place(link, points: np.ndarray, dynamic: np.ndarray, static: np.ndarray,
             sharp: np.ndarray, patch: np.ndarray) -> dict:
    """The largest dynamic peak (with the static peak there and the ratio) at each named
    place of the link (:func:`location_name`) over the surface nodes off the sharp corners,
    and whether it lies in a patch zone: the places the hot spots' rule leaves out (the
    grouser-to-plate fillets lie within one patch width of the grouser tips) are read here."""
    names = np.array([location_name(link, x) for x in points])
    out = {}
    for place in sorted(set(names)):
        sel = np.flatnonzero((names == place) & ~sharp)
        if not len(sel):
            continue
        i = sel[int(np.argmax(dynamic[sel]))]
        out[place] = {"peak_dynamic_Pa": float(dynamic[i]), "peak_static_Pa": float(static[i]),
                      "ratio_dynamic_static": float(dynamic[i] / static[i]),
                      "point_m": points[i].tolist(), "in_patch_zone": bool(patch[i])}
    return out


SUBMODEL_SPOTS = 3  # the hottest spots checked by submodels
SUBMODEL_SIZES = (0.001, 0.0007)  # m, the submodels' surface sizes (section 20's two finest)


def submodel_check(prep: Prepared, spots: list[dict], n: int = SUBMODEL_SPOTS,
                   sizes=SUBMODEL_SIZES, log=print) -> list[dict]:
    """The ``n`` hottest spots of :func:`dynamic` resolved by submodels (section 20: an 8 mm
    box of the CAD solid about the spot, its fillets at ``sizes``, driven by the global
    field) at the instant of each spot's quasi-static peak (the direct solve of that step's
    loads): the global mesh's value, the submodels', their last change and the factor
    submodel / global that the spot's q2 values take. A spot with a surface-loaded node (a
    patch or a wrench column's set) within the doubled box is skipped; the centrifugal body
    load inside the box is left out (the rigid-body inertia of the whole load is in)."""
    from trackchain.fe_link import submodel as sm
    from trackchain.fe_link.quadratic_convergence import SPOT_RADIUS, SUBMODEL_HALF, spot_values

    p = prep.link_params
    at = prep.static_peak_step
    if at is None:  # (interpolation() keeps it; the mask does not change the peaks' steps)
        at = ps.surface_von_mises(prep.basis, prep.c)[1]
    out = []
    for spot in spots[:n]:
        x = np.asarray(spot["point_m"])
        i = int(np.argmin(np.linalg.norm(prep.points - x, axis=1)))
        k = int(at[i])
        f = ps.direct_loads(prep.fe, p, prep.com, prep.compact[k], prep.values[k])
        body = centrifugal_fields(prep.fe, prep.com) @ centrifugal_coefficients(
            prep.compact[k, -3:])  # left out: at most 4 g, about 1 N in the box
        loaded = np.nonzero(np.abs((f - body).reshape(-1, 3)).max(1) > 0)[0]
        near = np.all(np.abs(prep.fe.mesh.nodes[loaded] - x) <= 2 * SUBMODEL_HALF, axis=1)
        row = {"where": spot["where"], "point_m": spot["point_m"], "time_s": float(prep.t[k])}
        U = prep.solver.solve(f)  # (3n, 1)
        _, S = surface_stresses(prep.fe, U)
        row["global_MPa"] = float(spot_values(prep.points, von_mises(S[0]), x[None])[0] / 1e6)
        u = U[:, 0]
        if near.any():
            row["skipped"] = "a loaded node lies within the doubled box"
            out.append(row)
            continue
        vals = []
        for size in sizes:
            sub = sm.build_submodel(p.geometry, p.quadratic.fillet_radius, x, SUBMODEL_HALF,
                                    size, min(4 * size, p.quadratic.q3))
            us = sm.solve_submodel(sub, prep.fe, u, f)
            vals.append(sm.spot_peak(sub, prep.fe.D, us, x, SPOT_RADIUS) / 1e6)
        row.update({"sizes_m": list(sizes), "MPa": vals,
                    "last_change": float(vals[-1] / vals[-2] - 1),
                    "factor_on_global": float(vals[-1] / row["global_MPa"])})
        log(f"submodel {row['where']} at t = {row['time_s']:.4f} s: global "
            f"{row['global_MPa']:.0f}, submodels " + " / ".join(f"{v:.0f}" for v in vals)
            + " MPa")
        out.append(row)
    return out


def paper_mesh(rec, compact: np.ndarray, dt: float, n_modes: int = REPORTED_MODES) -> dict:
    """The paper mesh's corrected and quasi-static peaks at its named elements on the same
    loads (the sets' wrenches spread over its node sets, section 13)."""
    fe = build_link(rec.params.link, "paper")
    model = ls.stress_model(fe, n_modes)
    picks = element_picks(fe)
    c = expand(compact)
    out = {}
    for route in ("corrected", "quasi_static"):
        s = ls.route_stress(model, route, c, dt, LOAD).at(list(picks.values()))
        out[route] = named_measures(s, picks).max(0)
    return {k: {"peak_dynamic_Pa": float(out["corrected"][j]),
                "peak_static_Pa": float(out["quasi_static"][j]),
                "ratio_dynamic_static": float(out["corrected"][j] / out["quasi_static"][j])}
            for j, k in enumerate(picks)}


def route_study(rec, link: int = 50, mesh: str = "q2", n_peaks: int = N_PEAKS,
                counts=COUNTS, n_submodels: int = SUBMODEL_SPOTS, log=print) -> dict:
    """The whole study of link ``link`` of ``rec`` on filleted mesh ``mesh`` (JSON-ready),
    with ``n_submodels`` of the hottest spots checked by submodels (0: none)."""
    prep = prepare(rec, link, mesh, max(counts), log)
    b = prep.basis
    out = {"link": link, "mesh": mesh, "n_dofs": prep.fe.n_dofs,
           "n_surface_nodes": len(b.surface), "n_columns": b.n_columns,
           "n_stations": len(b.stations),
           "station_spacing_m": {"min": float(np.diff(b.stations).min()),
                                 "max": float(np.diff(b.stations).max())},
           "angle_step_deg": float(np.degrees(b.angles[1] - b.angles[0])),
           "n_steps": len(prep.c), "dt_s": prep.dt,
           "rail_spread_max_m": float(ps.rail_contacts(prep.values)[1].max())}
    out["interpolation"] = interpolation(prep, n_peaks, log)
    out["dynamic"] = dynamic(prep, counts, log)
    if n_submodels:
        t0 = time.perf_counter()
        out["submodels"] = submodel_check(prep, out["dynamic"]["hot_spots"], n_submodels,
                                          log=log)
        prep.wall_s["submodels"] = time.perf_counter() - t0
    out["paper_mesh"] = paper_mesh(rec, prep.compact, prep.dt)
    out["wall_s"] = prep.wall_s
    out["peak_rss_gb"] = _peak_rss_gb()
    return out


FATIGUE_SHARE = 0.7  # the every-link study's fatigue screen (patch_every_link.screen_link)


def every_link_study(rec, mesh: str = "q2", n_modes: int = REPORTED_MODES,
                     links=None, check_links=(50,), members=(), log=print,
                     fatigue_share: float = FATIGUE_SHARE, cache=None) -> dict:
    """Every link of ``rec`` (or ``links``) on the patch route, screened by the bound
    (:mod:`trackchain.postproc.patch_every_link`), with the run's S-N curve; the links
    ``check_links`` also counted at every surface node off the sharp corners (the screen's
    check: its places, hot spots and damage against the every-node count, and its cost);
    with ``members`` ((seed, run record) pairs, or an iterator of them: the ensemble's
    perturbed runs of the same parameters, simulated by the caller) also those, on the
    same basis;
    ``cache`` a file (pickle) that keeps the basis, the surface points and zones between
    studies of the same link, mesh and mode count (read if there, else written)."""
    import pickle
    from pathlib import Path

    from trackchain.postproc import patch_every_link as pe

    all_links = [int(k) for k in rec.every_step_loads.link_number]
    links = all_links if links is None else [int(k) for k in links]
    key = (repr(rec.params.link), mesh, n_modes)
    kept = None
    if cache is not None and Path(cache).is_file():
        with open(cache, "rb") as f:
            kept = pickle.load(f)
        if kept.get("key") != key:
            log(f"{cache}: a basis of another link, mesh or mode count: built again")
            kept = None
    if kept is None:
        prep = prepare(rec, links[0], mesh, n_modes, log)
        kept = {"key": key, "basis": prep.basis, "points": prep.points, "sharp": prep.sharp,
                "patch": prep.patch, "picks": prep.picks, "wall_s": prep.wall_s}
        if cache is not None:
            from trackchain.io.files import atomic_path

            with atomic_path(Path(cache)) as tmp, open(tmp, "wb") as f:
                pickle.dump(kept, f, protocol=pickle.HIGHEST_PROTOCOL)
    t = ps.link_series(rec, links[0])[0]
    prep = _Kept(kept["basis"], rec.params.link, kept["picks"], kept["points"],
                 kept["sharp"], kept["patch"], float(t[1] - t[0]), dict(kept["wall_s"]))
    b, p = prep.basis, prep.link_params
    model, points_model = ps.stress_model(b), ps.stress_model(b, at_points=True)
    picks = {k: j for j, k in enumerate(prep.picks)}
    places = pe.Places.of(p, prep.points, prep.sharp, prep.patch)
    setup = (prep, model, points_model, picks, places, pe.column_norms(model), fatigue_share)
    t_all = time.perf_counter()
    tables, named, checks = _screen_run(rec, links, check_links, setup, log)
    out = {"mesh": mesh, "n_modes": n_modes, "n_columns": b.n_columns,
           "window_steps": pe.WINDOW, "fatigue_share": fatigue_share,
           "summary": pe.summary(tables, named, tuple(picks), places),
           "links": {str(k): _link_row(tables[k], named[k]) for k in links}, "check": checks}
    counted = {0: (tables, named)}
    for seed, member in members:
        counted[int(seed)] = _screen_run(member, links, (), setup, log)[:2]
    if len(counted) > 1:
        out["ensemble"] = pe.ensemble_summary(counted, tuple(picks), places)
    out["wall_s"] = dict(prep.wall_s, links=time.perf_counter() - t_all)
    out["peak_rss_gb"] = _peak_rss_gb()
    return out


@dataclass
class _Kept:
    """What the every-link study needs of :class:`Prepared` (kept between studies)."""

    basis: PatchBasis
    link_params: object
    picks: dict
    points: np.ndarray
    sharp: np.ndarray
    patch: np.ndarray
    dt: float
    wall_s: dict


def _link_row(table: dict, named: tuple) -> dict:
    """A link's JSON row: its places (without node indices), three hot spots, its cost."""
    return {"places": {n: {f: v for f, v in row.items() if not f.endswith("node")}
                       for n, row in table["places"].items()},
            "hot_spots": table["hot_spots"][:3], "computed_nodes": table["computed_nodes"],
            "counted_nodes": table["counted_nodes"], "wall_s": table["wall_s"],
            "named_dynamic_Pa": named[0].tolist(), "named_static_Pa": named[1].tolist()}


def _screen_run(rec, links, check_links, setup, log):
    """Every link ``links`` of run record ``rec`` screened (``setup`` of
    :func:`every_link_study`): their tables, named peaks and the every-node checks."""
    from trackchain.postproc import patch_every_link as pe
    from trackchain.postproc.every_link import link_results

    prep, model, points_model, picks, places, vm_cols, share = setup
    b, sn = prep.basis, rec.params.fatigue
    tables, named, checks = {}, {}, []
    for i, link in enumerate(links):
        _, compact, values = ps.link_series(rec, link)
        c = ps.coefficients(b, compact, values)
        r = pe.screen_link(model, points_model, picks, c, prep.dt, places, sn,
                           vm_columns=vm_cols, fatigue_share=share)
        tables[link] = pe.link_table(r, places)
        named[link] = (r.named_dynamic, r.named_static)
        log(f"link {link} ({i + 1}/{len(links)}): {tables[link]['computed_nodes']} nodes "
            f"computed, {tables[link]['counted_nodes']} counted, {r.wall_s:.1f} s")
        if link not in check_links:
            continue
        t0 = time.perf_counter()
        off = ~places.sharp
        full = link_results(pe.subset(model, np.flatnonzero(off)), c, prep.dt, pe.LOAD, {},
                            sn)
        wall_full = time.perf_counter() - t0
        n = len(places.points)
        arrays = [np.full(n, np.nan), np.full(n, np.nan), np.zeros((n, 4)), np.zeros((n, 4))]
        for a, v in zip(arrays, (full.peak_dynamic, full.peak_static, full.fatigue_dynamic,
                                 full.fatigue_static)):
            a[off] = v
        every = pe.link_table(pe.ScreenedLink(*arrays, *arrays[:2], off, off,
                                              r.named_dynamic, r.named_static, wall_full),
                              places)
        worst = {}
        for name, row in tables[link]["places"].items():
            ref = every["places"][name]
            d_full = ref["damage_dynamic"]
            worst[name] = {
                "peak_dynamic_change": row["peak_dynamic_Pa"] / ref["peak_dynamic_Pa"] - 1,
                "largest_static_change": row["largest_static_Pa"] / ref["largest_static_Pa"]
                - 1,
                "damage_dynamic_change": (row["damage_dynamic"] / d_full - 1
                                          if 0 < d_full < np.inf else
                                          float(row["damage_dynamic"] == d_full) - 1)}
        checks.append({"link": link, "every_node_wall_s": wall_full, "screened_wall_s": r.wall_s,
                       "places": worst, "same_hot_spots": [
                           s["node"] for s in tables[link]["hot_spots"]] == [
                           s["node"] for s in every["hot_spots"]]})
        log(f"link {link} at every node: {wall_full:.0f} s (screened {r.wall_s:.1f} s)")
    return tables, named, checks
