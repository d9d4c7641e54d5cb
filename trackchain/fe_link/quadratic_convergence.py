"""The filleted tet10 link's convergence study on fixed patch loads (run by
scripts/link_quadratic_study.py; docs/link-stress.md section 20): the three meshes q1-q3 on
the same four load cases, the paper's named locations read at the same points and the link's
ten hottest surface spots outside the load patches' exclusion zones, a Richardson fit per
quantity, Table I's frequencies per mesh, the patch bases' interpolation against direct
solves and the patch sizes halved and doubled.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from trackchain.fe_link import patches, tet10
from trackchain.fe_link.convergence import _peak_rss_gb, richardson
from trackchain.fe_link.link import paper_reference
from trackchain.fe_link.patch_basis import ground_patch, patch_loads, rail_strip
from trackchain.fe_link.quadratic_link import (
    InertiaRelief,
    QuadraticLinkFE,
    build_quadratic_link,
    modes,
    named_points,
    point_stresses,
    rear_bore_faces,
    sharp_zone,
    surface_stresses,
)
from trackchain.fe_link.stress import max_shear, von_mises
from trackchain.params import QUADRATIC_MESH_NAMES, Link

GROUND_POINT_FORCE = (-450.0, 1500.0, 0.0)  # N per ground point: weight share, friction 0.3
ROLLER_FORCE = 10e3  # N on each rail
TENSION = 30e3  # N, chain tension through the pins
TOOTH_FORCE = 20e3  # N, sprocket tooth on the bushing
ROLLER_STATION = 0.03  # m, x of the roller on the front rail halves
HOT_SPOTS = 10
SPOT_SPACING = 0.01  # m between two hot spots
SPOT_RADIUS = 0.003  # m: a spot's value on a mesh is the largest within this of its place





def ground_loads(fe: QuadraticLinkFE, link: Link, length: float | None = None) -> np.ndarray:
    """The ``ground`` case (3n,), N: the nine patches (``length``: see :func:`ground_patch`),
    each with its own force GROUND_POINT_FORCE."""
    return sum(patch_loads(fe, ground_patch(fe, link, k, length), GROUND_POINT_FORCE)
               for k in range(9))


def roller_loads(fe: QuadraticLinkFE, link: Link, width: float | None = None) -> np.ndarray:
    """The ``roller`` case (3n,), N: a strip (``width``: see :func:`rail_strip`) on each
    front rail half at ROLLER_STATION."""
    return sum(patch_loads(fe, rail_strip(fe, link, ROLLER_STATION, s, width),
                            (0.0, -ROLLER_FORCE, 0.0)) for s in (-1, 1))


def load_cases(fe: QuadraticLinkFE, link: Link) -> dict[str, np.ndarray]:
    """The study's four load cases as nodal loads (3n,), N (each balanced by the link's
    inertia): ``ground`` (nine patches, each its own force), ``roller`` (a strip on each
    front rail half), ``tension`` (the pins pulled apart, cosine bearing pressure on the front
    bore and the rear bore interface), ``sprocket`` (a tooth on the bushing's rear, the front
    bore reacting)."""
    g, n = link.geometry, fe.mesh.nodes
    out = {"ground": ground_loads(fe, link), "roller": roller_loads(fe, link)}
    front = fe.mesh.faces[fe.mesh.face_sets["front_bore"]]
    rear = rear_bore_faces(fe.mesh)
    out["tension"] = (patches.bearing_loads(n, front, (g.pitch / 2, 0.0), (TENSION, 0.0))
                      + patches.bearing_loads(n, rear, (-g.pitch / 2, 0.0), (-TENSION, 0.0)))
    bush = fe.mesh.faces[fe.mesh.face_sets["bushing_surface"]]
    out["sprocket"] = (patches.bearing_loads(n, bush, (-g.pitch / 2, 0.0), (TOOTH_FORCE, 0.0),
                                             link.quadratic.tooth_half_angle, inward=True)
                       + patches.bearing_loads(n, front, (g.pitch / 2, 0.0),
                                               (-TOOTH_FORCE, 0.0)))
    return out


def exclusion_mask(fe: QuadraticLinkFE, link: Link, points: np.ndarray) -> np.ndarray:
    """True for the points (m, 3) inside an exclusion zone: within one patch width of a
    ground patch (the grouser's thickness), of a roller strip (its width) or of the tooth's
    arc (its length), or within three fillet radii (at least 5 mm) of an edge left sharp.
    The bores' bearing pressure is the pin's real load path: no zone."""
    from scipy.spatial import cKDTree
    g, q = link.geometry, link.quadratic
    def loaded_nodes(patch):
        faces, inside = patch
        x, _, _ = tet10.face_quadrature(fe.mesh.nodes[faces])
        return np.unique(faces[inside(x).any(1)])
    zones = [(np.concatenate([loaded_nodes(ground_patch(fe, link, k)) for k in range(9)]),
              g.grouser_thickness),
             (np.concatenate([loaded_nodes(rail_strip(fe, link, ROLLER_STATION, s))
                              for s in (-1, 1)]), q.rail_strip_width)]
    arc = 2 * np.radians(q.tooth_half_angle) * g.bushing_radius
    bush = fe.mesh.faces[fe.mesh.face_sets["bushing_surface"]]
    c = fe.mesh.nodes[bush].mean(1)
    rear = np.arctan2(c[:, 1], c[:, 0] + g.pitch / 2)
    zones.append((np.unique(bush[np.abs(np.abs(rear) - np.pi) < np.radians(
        q.tooth_half_angle)]), arc))
    out = sharp_zone(fe, link, points)
    for nodes, d in zones:
        out |= cKDTree(fe.mesh.nodes[nodes]).query(points)[0] < d
    return out


def location_name(link: Link, p: np.ndarray) -> str:
    """A durability engineer's name for the place p (3,) m on the link."""
    g, r = link.geometry, link.quadratic.fillet_radius + 1.5e-3
    x, y, z = p
    if np.hypot(x - g.pitch / 2, y) < g.front_bore_radius + r:
        return "front bore (pin boss)"
    if np.hypot(x + g.pitch / 2, y) < g.rear_bore_radius + r and abs(z) > g.rail_center_z:
        return "rear bore (pin boss)"
    if np.hypot(x + g.pitch / 2, y) < g.bushing_radius + r:
        return "bushing" if abs(z) < g.rail_center_z - g.rail_width / 2 else (
            "bushing-to-rail fillet")
    if abs(y - g.plate_bottom) < r and y > g.grouser_tip + 1e-4:
        return "grouser-to-plate fillet"
    if abs(y - g.grouser_tip) < 1e-4:
        return "grouser tip"
    if y < g.plate_bottom:
        return "grouser flank"
    if abs(y - g.plate_top) < r and abs(abs(x) - g.plate_length / 2) < r:
        return "plate end under the boss"
    if abs(y - g.plate_top) < r:
        return "rail-to-plate fillet" if abs(z) > g.rail_center_z - g.rail_width else (
            "shoe plate top")
    if y < g.plate_top:
        return "shoe plate"
    if abs(x) < r and y > g.plate_top:
        return "rail step (offset)"
    if abs(y - g.rail_top) < 1e-4:
        return "rail top"
    return "rail web"


# --------------------------------------------------------------------------------------------
# one mesh
# --------------------------------------------------------------------------------------------
def _measure(stresses: np.ndarray, pick: str) -> np.ndarray:
    return (max_shear if "shear" in pick else von_mises)(stresses)


def hot_spots(points: np.ndarray, vm: np.ndarray, excluded: np.ndarray,
              n: int = HOT_SPOTS, spacing: float = SPOT_SPACING) -> np.ndarray:
    """Indices of the ``n`` largest of vm (ns,) at surface points (ns, 3) outside the
    exclusion zones, each at least ``spacing`` (m) from the ones before (greedy)."""
    order = np.argsort(-vm)
    chosen: list[int] = []
    for i in order:
        if excluded[i]:
            continue
        if all(np.linalg.norm(points[i] - points[j]) >= spacing for j in chosen):
            chosen.append(int(i))
            if len(chosen) == n:
                break
    return np.array(chosen, int)


def spot_values(points: np.ndarray, vm: np.ndarray, places: np.ndarray,
                radius: float = SPOT_RADIUS) -> np.ndarray:
    """The largest vm (ns,) within ``radius`` of each place (m, 3), or at the nearest surface
    point where none is that close."""
    from scipy.spatial import cKDTree
    tree = cKDTree(points)
    out = np.empty(len(places))
    for j, p in enumerate(places):
        near = tree.query_ball_point(p, radius)
        out[j] = vm[near].max() if near else vm[tree.query(p)[1]]
    return out


def measure_mesh(link: Link, name: str, n_modes: int = 10, log=print) -> dict:
    """Build mesh ``name``, solve the load cases and return the raw measurements: sizes,
    timings, frequencies, named values per case, the surface points and their von Mises per
    case, the exclusion mask, the patch sensitivities and the basis interpolation errors."""
    t0 = time.perf_counter()
    fe = build_quadratic_link(link, name)
    t_build = time.perf_counter() - t0
    log(f"{name}: {fe.mesh.n_nodes} nodes, {fe.n_dofs} dofs, {fe.mesh.n_elements} tets "
        f"({t_build:.0f} s)")
    t0 = time.perf_counter()
    solver = InertiaRelief(fe)
    cases = load_cases(fe, link)
    names = list(cases)
    q = link.quadratic
    variants = {"ground_half": ground_loads(fe, link, q.ground_patch_length / 2),
                "ground_double": ground_loads(fe, link, 2 * q.ground_patch_length),
                "roller_half": roller_loads(fe, link, q.rail_strip_width / 2),
                "roller_double": roller_loads(fe, link, 2 * q.rail_strip_width)}
    basis = _basis_loads(fe, link)
    F = np.column_stack([cases[k] for k in names] + list(variants.values())
                        + [b for b in basis["loads"]])
    U = solver.solve(F)
    t_solve = time.perf_counter() - t0
    surf, S = surface_stresses(fe, U)
    pts = fe.mesh.nodes[surf]
    vm = von_mises(S)  # (k, ns)
    picks = named_points(link)
    P = point_stresses(fe, np.array(list(picks.values())), U)  # (k, 3, 6)
    named = {c: {p: float(_measure(P[i, j], p)) for j, p in enumerate(picks)}
             for i, c in enumerate(names + list(variants))}
    t0 = time.perf_counter()
    md = modes(fe, n_modes)
    t_modes = time.perf_counter() - t0
    nb = len(names) + len(variants)
    log(f"{name}: solves {t_solve:.0f} s, modes {t_modes:.0f} s, peak RSS {_peak_rss_gb():.1f} GB")
    return {"name": name, "surface_size_m": link.quadratic.surface_size(name),
            "n_nodes": fe.mesh.n_nodes, "n_dofs": fe.n_dofs, "n_elements": fe.mesh.n_elements,
            "mass_kg": fe.props.mass, "density_kg_m3": fe.props.density,
            "volume_m3": fe.props.volume, "frequencies_hz": md.frequencies_hz.tolist(),
            "time_build_s": t_build, "time_solve_s": t_solve, "time_modes_s": t_modes,
            "peak_rss_gb": _peak_rss_gb(), "cases": names, "variants": list(variants),
            "named": named, "points": pts, "vm": vm[:nb],
            "excluded": exclusion_mask(fe, link, pts),
            "basis": {"kind": basis["kind"], "S": S[nb:], "vm": vm[nb:], "named": P[nb:]}}


def _basis_loads(fe: QuadraticLinkFE, link: Link) -> dict:
    """Loads of the interpolation check: a roller on the z > 0 front rail half at stations
    ``STATIONS`` (two basis stations and their midpoint), and the tension's front-bore
    bearing at ``ANGLES`` (two basis angles and their midpoint). ``kind`` names each column."""
    g, n = link.geometry, fe.mesh.nodes
    kind, loads = [], []
    for x in STATIONS:
        kind.append(("station", x))
        loads.append(patch_loads(fe, rail_strip(fe, link, x, 1), (0, -ROLLER_FORCE, 0)))
    front = fe.mesh.faces[fe.mesh.face_sets["front_bore"]]
    for a in ANGLES:
        kind.append(("angle", a))
        d = np.array([np.cos(np.radians(a)), np.sin(np.radians(a))])
        loads.append(patches.bearing_loads(n, front, (g.pitch / 2, 0.0), TENSION * d))
    return {"kind": kind, "loads": loads}


STATIONS = (0.025, 0.03, 0.035)  # m: the basis every 10 mm, the direct solve between
ANGLES = (-15.0, -7.5, 0.0)  # degrees: the basis every 15 degrees, the direct solve between


# --------------------------------------------------------------------------------------------
# the study
# --------------------------------------------------------------------------------------------
def convergence_table(meshes: list[dict], link: Link) -> dict:
    """The study's results from the three meshes' measurements (coarse to fine): per case,
    the named values and the finest mesh's hot spots read on every mesh, Richardson's order
    and limit, the change between the two finest, the patch sensitivities, the interpolation
    errors and the frequencies against Table I."""
    ratio = meshes[0]["surface_size_m"] / meshes[1]["surface_size_m"]
    fine = meshes[-1]
    out: dict = {"meshes": [{k: m[k] for k in ("name", "surface_size_m", "n_nodes", "n_dofs",
                                               "n_elements", "density_kg_m3", "volume_m3",
                                               "time_build_s", "time_solve_s", "time_modes_s",
                                               "peak_rss_gb", "frequencies_hz")}
                            for m in meshes],
                 "ratio": ratio, "cases": {}}
    ref = paper_reference()["table1_link_natural_frequencies_hz"]["consistent_mass"]
    f = np.array([m["frequencies_hz"] for m in meshes])
    out["table1"] = {"paper_hz": ref[:f.shape[1]],
                     "deviation_percent": (100 * (f / np.array(ref[:f.shape[1]]) - 1)).tolist(),
                     "richardson": _fit(f, ratio)}
    for i, case in enumerate(fine["cases"]):
        named = np.array([[m["named"][case][p] for p in m["named"][case]] for m in meshes])
        spots = hot_spots(fine["points"], fine["vm"][i], fine["excluded"])
        places = fine["points"][spots]
        vals = np.array([spot_values(m["points"], m["vm"][i], places) for m in meshes])
        unexcluded = hot_spots(fine["points"], fine["vm"][i], np.zeros_like(fine["excluded"]),
                               n=1)
        out["cases"][case] = {
            "named": {p: _series(named[:, j], ratio) for j, p in
                      enumerate(fine["named"][case])},
            "hot_spots": [{"where": location_name(link, p), "point_m": p.tolist(),
                           **_series(vals[:, j], ratio)} for j, p in enumerate(places)],
            "largest_anywhere": {"where": location_name(link, fine["points"][unexcluded[0]]),
                                 "MPa": float(fine["vm"][i][unexcluded[0]] / 1e6),
                                 "excluded": bool(fine["excluded"][unexcluded[0]])}}
    out["sensitivity"] = _sensitivity(fine, link)
    out["interpolation"] = _interpolation(fine)
    return out


def _series(v: np.ndarray, ratio: float) -> dict:
    fit = richardson(v[:, None], ratio)
    return {"MPa": (v / 1e6).tolist(), "change_fine_percent": float(100 * (v[-1] / v[-2] - 1)),
            "order": float(fit["order"][0]), "limit_MPa": float(fit["limit"][0] / 1e6)}


def _fit(f: np.ndarray, ratio: float) -> dict:
    fit = richardson(f, ratio)
    return {"order": fit["order"].tolist(), "limit_hz": fit["limit"].tolist()}


def _sensitivity(fine: dict, link: Link) -> dict:
    """Half and double patch sizes on the finest mesh: the change of the named values and of
    the case's ten hot spots (their largest change), percent."""
    out = {}
    for v in fine["variants"]:
        base = v.split("_")[0]
        i, j = fine["cases"].index(base), len(fine["cases"]) + fine["variants"].index(v)
        spots = hot_spots(fine["points"], fine["vm"][i], fine["excluded"])
        a, b = fine["vm"][i][spots], fine["vm"][j][spots]
        named = {p: 100 * (fine["named"][v][p] / fine["named"][base][p] - 1)
                 for p in fine["named"][base]}
        out[v] = {"named_percent": named,
                  "hot_spots_max_abs_percent": float(np.max(np.abs(100 * (b / a - 1))))}
    return out


def _interpolation(fine: dict) -> dict:
    """The mid station's and mid angle's response from its two neighbours' against the
    direct solve: the largest von Mises error at the named points and at the case's ten
    hottest spots (outside the exclusion zones), percent of the direct value. Stations:
    linear weights (1/2, 1/2). Angles: the weights that keep the resultant exactly,
    e_theta = a e_lo + b e_hi (a = sin(theta_hi - theta) / sin(dtheta), b likewise)."""
    b = fine["basis"]
    da = np.radians(ANGLES[2] - ANGLES[0])
    w_angle = np.sin(da / 2) / np.sin(da)
    out = {}
    for kind, (lo, mid, hi), w in (("station", (0, 1, 2), 0.5), ("angle", (3, 4, 5), w_angle)):
        spots = hot_spots(fine["points"], b["vm"][mid], fine["excluded"])
        s_int = w * (b["S"][lo][spots] + b["S"][hi][spots])  # stresses: linear in the load
        err_spots = np.abs(von_mises(s_int) / b["vm"][mid][spots] - 1)
        n_int = w * (b["named"][lo] + b["named"][hi])
        err_named = np.abs(von_mises(n_int) / von_mises(b["named"][mid]) - 1)
        out[kind] = {"hot_spots_max_percent": float(100 * err_spots.max()),
                     "named_max_percent": float(100 * err_named.max()),
                     "weights": [float(w), float(w)]}
    return out


def run_study(link: Link, names=QUADRATIC_MESH_NAMES, log=print) -> dict:
    """Measure each mesh (coarse to fine) and tabulate (:func:`convergence_table`)."""
    meshes = [measure_mesh(link, n, log=log) for n in names]
    return convergence_table(meshes, link)


def with_fillet(link: Link, radius: float) -> Link:
    """``link`` with another fillet radius (validated)."""
    return replace(link, quadratic=replace(link.quadratic, fillet_radius=radius))


# --------------------------------------------------------------------------------------------
# submodels at the hot spots
# --------------------------------------------------------------------------------------------
SUBMODEL_SIZES = (0.0014, 0.001, 0.0007)  # m, surface sizes of the submodels (ratio sqrt 2)
SUBMODEL_HALF = 0.008  # m, half side of a submodel's box


def submodel_study(link: Link, name: str = "q3", n_spots: int = 3,
                   sizes=SUBMODEL_SIZES, half_size: float = SUBMODEL_HALF, log=print) -> dict:
    """Each load case's ``n_spots`` hottest spots on mesh ``name``, each resolved by
    submodels of surface sizes ``sizes`` (m; far size 4 times) in a box of ``half_size``
    about it, driven by the global solution: the peaks (the largest within SPOT_RADIUS),
    their change between the two finest and a Richardson fit; for each case's hottest spot
    also the box doubled (the cut faces' distance), at the middle size. A spot with a load
    patch within the doubled box is skipped (the submodel carries no patch loads: its cut
    faces and its inertia are all it is driven by)."""
    from trackchain.fe_link import submodel as sm
    t0 = time.perf_counter()
    fe = build_quadratic_link(link, name)
    cases = load_cases(fe, link)
    U = InertiaRelief(fe).solve(np.column_stack(list(cases.values())))
    surf, S = surface_stresses(fe, U)
    pts, vm = fe.mesh.nodes[surf], von_mises(S)
    excluded = exclusion_mask(fe, link, pts)
    log(f"{name}: global solved ({time.perf_counter() - t0:.0f} s)")
    ratio = sizes[0] / sizes[1]
    out = {"global_mesh": name, "sizes_m": list(sizes), "half_size_m": half_size, "cases": {}}
    for i, case in enumerate(cases):
        rows = []
        loaded = np.nonzero(np.abs(cases[case].reshape(-1, 3)).max(1) > 0)[0]
        boxed = False  # the box-doubled check done for this case's first resolved spot
        for k in hot_spots(pts, vm[i], excluded, n=n_spots):
            p = pts[k]
            if np.any(np.all(np.abs(fe.mesh.nodes[loaded] - p) <= 2 * half_size, axis=1)):
                rows.append({"where": location_name(link, p), "point_m": p.tolist(),
                             "global_MPa": float(spot_values(pts, vm[i], p[None])[0] / 1e6),
                             "skipped": "a load patch lies within the doubled box: the "
                                        "submodel does not carry patch loads"})
                log(f"{case} {rows[-1]['where']}: skipped (a load patch in the box)")
                continue
            vals = []
            for size in sizes:
                sub = sm.build_submodel(link.geometry, link.quadratic.fillet_radius, p,
                                        half_size, size, min(4 * size, link.quadratic.q3))
                us = sm.solve_submodel(sub, fe, U[:, i], cases[case])
                vals.append(sm.spot_peak(sub, fe.D, us, p, SPOT_RADIUS))
            row = {"where": location_name(link, p), "point_m": p.tolist(),
                   "global_MPa": float(spot_values(pts, vm[i], p[None])[0] / 1e6),
                   **_series(np.array(vals), ratio)}
            if not boxed:
                boxed = True
                sub = sm.build_submodel(link.geometry, link.quadratic.fillet_radius, p,
                                        2 * half_size, sizes[1], min(4 * sizes[1],
                                                                     link.quadratic.q3))
                us = sm.solve_submodel(sub, fe, U[:, i], cases[case])
                big = sm.spot_peak(sub, fe.D, us, p, SPOT_RADIUS)
                row["box_doubled_change_percent"] = float(100 * (big / vals[1] - 1))
            rows.append(row)
            log(f"{case} {row['where']}: global {row['global_MPa']:.1f}, submodels "
                + " / ".join(f"{v:.1f}" for v in row["MPa"]) + " MPa")
        out["cases"][case] = rows
    out["wall_s"] = time.perf_counter() - t0
    return out


def figure_spots(study: dict, submodels: dict | None = None, n: int = 5) -> dict:
    """Each case's ``n`` hottest spots of a study's JSON (case -> list of (point (3,) m,
    MPa, place)), the submodel's finest value where it resolved the spot, else the finest
    global mesh's."""
    sub = {}
    for case, rows in (submodels or {}).get("cases", {}).items():
        for r in rows:
            if "MPa" in r:
                sub[(case, tuple(np.round(r["point_m"], 6)))] = r["MPa"][-1]
    out = {}
    for case, c in study["cases"].items():
        out[case] = [(np.asarray(s["point_m"]), sub.get((case, tuple(np.round(s["point_m"], 6))),
                                                      s["MPa"][-1]), s["where"])
                     for s in c["hot_spots"][:n]]
    return out
