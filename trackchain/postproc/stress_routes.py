"""The link's stress by every route on the same loads, against the full-FE reference
(scripts/stress_routes.py; docs/link-stress.md section 13), free of Exudyn.

For one link of a run with its every-step records: the full-FE reference (every mode of the
paper mesh), its convergence (fewer modes with the static rest against every mode; the
held against the linear load between steps; a refined mesh), the paper's modal route and
the corrected route for a list of mode counts, the dynamic/static ratios with sigma_qs and
with the paper's static approach, the ground loads spread on the grouser tips instead of the
nine points, and, in an ffrf run with the link flexible, the coupled stresses against the
reference driven by that run's own loads.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from trackchain.fe_link.link import build_link
from trackchain.fe_link.quasi_static import LOAD_SETS, static_basis
from trackchain.fe_link.stress import paper_measure
from trackchain.io.schema import RunRecord
from trackchain.postproc import link_stress as ls
from trackchain.postproc.equilibrium import link_reactions
from trackchain.postproc.pipeline import (
    STRESSED,
    element_picks,
    link_loads,
    load_kind,
    require_every_step,
)

COUNTS = (10, 20, 40, 80)  # the mode-count study
CONVERGENCE_COUNTS = (200, 400, 800)  # modes with the static rest against every mode
GROUND_SPREAD = {**LOAD_SETS, "ground": "grouser_tips"}


@dataclasses.dataclass(frozen=True)
class Study:
    """What :func:`stress_routes` computed: the JSON-ready ``summary`` and, for the
    figure, the time (n_t,) and the named elements' histories of the paper's measure
    {route label: (n_t, P)} Pa, with the element names ``names`` (P,)."""

    summary: dict
    time: np.ndarray
    names: tuple
    histories: dict


def named_measures(s: np.ndarray, names) -> np.ndarray:
    """The paper's measure (n_t, P) Pa of the named elements' stresses s (n_t, P, 6)."""
    return np.stack([paper_measure(k)(s[:, j]) for j, k in enumerate(names)], 1)


def _named(h: ls.StressHistory, picks: dict) -> np.ndarray:
    """The paper's measure of the named elements, (n_t, P) Pa."""
    return named_measures(h.at(list(picks.values())), picks)


def every_step_components(rec: RunRecord, link: int, fe) -> tuple[np.ndarray, float, str]:
    """The generalized load components c (n_t, J) of ``link`` from ``rec``'s every-step
    records (its loads on the node sets of FE link ``fe``), the step dt (s) and how the
    load varies between the records (``load_kind``)."""
    src = rec.every_step
    loads = link_loads(src, link_reactions(src), src.link_index(link),
                       fe.props.center_of_mass, rec.params.link.geometry.pitch)
    return ls.load_components(loads), float(src.time[1] - src.time[0]), load_kind(src)


def _against(peaks_named: np.ndarray, peaks_all: np.ndarray, ref_named: np.ndarray,
             ref_all: np.ndarray, names) -> dict:
    """Peak / reference - 1 per named element and, over the elements whose reference peak
    is above STRESSED of the largest, the median, min and max of peak / reference."""
    sel = ref_all >= STRESSED * ref_all.max()
    q = peaks_all[sel] / ref_all[sel]
    return {"named_error": {k: float(a / b - 1) for k, a, b in zip(names, peaks_named,
                                                                   ref_named)},
            "over_elements": {"median": float(np.median(q)), "min": float(q.min()),
                              "max": float(q.max()),
                              "share_within_5pct": float(np.mean(np.abs(q - 1) <= 0.05))}}


def stress_routes(rec: RunRecord, link: int = 50, counts=COUNTS,
                  convergence_counts=CONVERGENCE_COUNTS, refined: bool = False,
                  reference_modes: int | None = None, mesh: str = "paper",
                  log=None) -> Study:
    """The study of the module docstring for ``link`` of ``rec`` on ``mesh`` (``refined``:
    also the reference on the paper mesh subdivided once, 400 modes and the static rest).
    The reference takes every mode, or with ``reference_modes`` that many and the static
    rest (a quick look, or a mesh too large for the dense eigensolution)."""
    log = log or (lambda *_: None)
    require_every_step(rec, link, "the stress routes")
    t0 = time.perf_counter()
    src = rec.every_step
    fe = build_link(rec.params.link, mesh)
    c, dt, load = every_step_components(rec, link, fe)
    picks = element_picks(fe)
    names = tuple(picks)
    if reference_modes is None:
        log(f"reference: every mode of the {mesh} mesh")
        full = ls.all_modes_model(fe, n_steps=len(c))
    else:
        log(f"reference: {reference_modes} modes and the static rest")
        full = ls.stress_model(fe, reference_modes)
    method = ls.reference_method(full)
    P_all, _ = ls.modal_response(full, c, dt, load)
    h_ref = ls.route_stress(full, "corrected", c, dt, load, P=P_all)
    ref_hist = _named(h_ref, picks)
    ref_named, ref_all = ref_hist.max(0), h_ref.peaks()
    qs = ls.route_stress(full, "quasi_static", c, dt)
    qs_named, qs_all = _named(qs, picks).max(0), qs.peaks()
    stressed = ref_all >= STRESSED * ref_all.max()
    s = {"link": link, "run_id": rec.info.run_id, "steps": len(c), "dt_s": dt, "load": load,
         "mesh": {"elements": fe.mesh.n_elements, "dofs": int(fe.K.shape[0])},
         "stressed_elements": int(stressed.sum()),
         "reference": {"method": method, "modes": full.n_modes,
                       "highest_frequency_hz": float(full.omega[-1] / (2 * np.pi)),
                       "peak_Pa": dict(zip(names, ref_named.tolist())),
                       "largest_element_peak_von_mises_Pa": float(ref_all.max()),
                       "ratio_dynamic_static": dict(zip(names, (ref_named / qs_named)
                                                        .tolist())),
                       "ratio_dynamic_static_median_stressed": float(np.median(
                           (ref_all / qs_all)[stressed]))}}
    hist = {"full-FE reference": ref_hist}
    # convergence of the reference: fewer modes and the static rest, against every mode
    conv = {}
    for n in (k for k in convergence_counts if k < full.n_modes):
        h = ls.route_stress(full, "corrected", c, dt, load, n, P_all[:, :n])
        peaks = h.peaks()  # once: 14 001 steps of 800 modes' stresses take seconds
        conv[n] = _against(_named(h, picks).max(0), peaks, ref_named, ref_all, names)
        conv[n]["over_elements"]["share_within_0.5pct"] = float(np.mean(np.abs(
            peaks[stressed] / ref_all[stressed] - 1) <= 0.005))
    s["reference"]["fewer_modes"] = conv
    h_lin = ls.route_stress(full, "corrected", c, dt, "linear")
    s["reference"]["load_linear_between_steps"] = _against(
        _named(h_lin, picks).max(0), h_lin.peaks(), ref_named, ref_all, names)
    del P_all, h_lin
    log(f"reference done ({time.perf_counter() - t0:.0f} s); the routes")
    # the routes: modal (the paper's) and corrected, for each mode count
    model = ls.stress_model(fe, int(max(counts)), basis=full.basis)
    P, _ = ls.modal_response(model, c, dt, load)
    ms = ls.route_stress(model, "modal_static", c, dt, n=10)
    ms_named, ms_all = _named(ms, picks).max(0), ms.peaks()
    s["static"] = {"sigma_qs_peak_Pa": dict(zip(names, qs_named.tolist())),
                   "paper_static_10_modes_peak_Pa": dict(zip(names, ms_named.tolist())),
                   "sigma_qs_over_paper_static": dict(zip(names, (qs_named / ms_named)
                                                          .tolist()))}
    routes = {}
    for n in counts:
        for route in ("modal", "corrected"):
            h = ls.route_stress(model, route, c, dt, load, n, P[:, :n])
            named_h = _named(h, picks)
            pk_named, pk_all = named_h.max(0), h.peaks()
            sta_named, sta_all = (ms_named, ms_all) if route == "modal" else (qs_named,
                                                                              qs_all)
            r = _against(pk_named, pk_all, ref_named, ref_all, names)
            r["peak_Pa"] = dict(zip(names, pk_named.tolist()))
            r["ratio_dynamic_static"] = dict(zip(names, (pk_named / sta_named).tolist()))
            r["ratio_static"] = "sigma_qs" if route == "corrected" else "paper's static"
            routes[f"{route}_{n}"] = r
            if n == 10 and route == "modal":
                hist["modal, 10 modes (paper)"] = named_h
            if route == "corrected" and n == ls.STRESS_MODES["corrected"]:
                hist[f"corrected, {n} modes"] = named_h
    s["routes"] = routes
    # the ground contact spread on the grouser tips instead of the nine points
    spread = static_basis(fe, GROUND_SPREAD)
    full_s = ls.with_basis(full, spread)
    h_s = ls.route_stress(full_s, "corrected", c, dt, load)
    gp = np.asarray(fe.mesh.node_sets["ground_points"])
    near = np.isin(fe.mesh.hexes, gp).any(1)
    pk_s = h_s.peaks()
    s["ground_spread_on_grouser_tips"] = {
        **_against(_named(h_s, picks).max(0), pk_s, ref_named, ref_all, names),
        "elements_at_ground_points": int(near.sum()),
        "their_peak_von_mises_points_Pa": float(ref_all[near].max()),
        "their_peak_von_mises_spread_Pa": float(pk_s[near].max()),
        "largest_other_element_points_Pa": float(ref_all[~near].max())}
    del full, full_s, h_s
    if refined:
        log("refined mesh (400 modes and the static rest)")
        s["refined_mesh"] = _refined(rec, c, dt, load, picks, mesh)
    if rec.flexible is not None and link in rec.flexible.link_number.tolist():
        from trackchain.postproc.compare import coupled_stresses

        cp = coupled_stresses(rec, link)
        cp_named = named_measures(cp, picks)
        hist["coupled (ffrf run)"] = cp_named
        s["coupled"] = {"basis": rec.params.links.basis,
                        "spectral_radius": rec.params.links.spectral_radius,
                        "peak_Pa": dict(zip(names, cp_named.max(0).tolist())),
                        "named_error": {k: float(a / b - 1) for k, a, b in zip(
                            names, cp_named.max(0), ref_named)}}
    s["wall_s"] = time.perf_counter() - t0
    return Study(s, np.asarray(src.time), names, hist)


def _refined(rec, c, dt, load, picks, mesh: str = "paper", n_modes: int = 400) -> dict:
    """The mesh's discretisation error of the stresses: ``mesh`` and ``mesh`` subdivided once
    (each parent's stress the mean of its eight children's), both by ``n_modes`` modes and
    the static rest, with the ground's point loads and with them spread on the grouser
    tips: refined over unrefined peaks, per named element and over the stressed elements."""
    from trackchain.fe_link.convergence import refined_link

    coarse = build_link(rec.params.link, mesh)
    fine = refined_link(rec.params.link, 1, mesh)
    gp = np.asarray(coarse.mesh.node_sets["ground_points"])
    near = np.isin(coarse.mesh.hexes, gp).any(1)
    models = {name: ls.stress_model(fe, n_modes) for name, fe in (("coarse", coarse),
                                                                  ("fine", fine))}
    out = {"elements": fine.mesh.n_elements, "dofs": int(fine.K.shape[0]), "modes": n_modes}
    for ground, sets in (("ground_points", LOAD_SETS), ("ground_spread", GROUND_SPREAD)):
        peaks = {}
        for name, model in models.items():
            if sets is not LOAD_SETS:
                model = ls.with_basis(model, static_basis(model.fe, sets))
            h = ls.route_stress(model, "corrected", c, dt, load)
            if name == "fine":
                m, ne, _ = h.shapes.shape
                h = ls.StressHistory(h.coefficients, h.shapes.reshape(m, ne // 8, 8, 6)
                                     .mean(2))
            peaks[name] = (_named(h, picks).max(0), h.peaks())
        r = _against(*peaks["fine"], *peaks["coarse"], tuple(picks))
        r["at_ground_points_peak_Pa"] = {k: float(v[1][near].max()) for k, v in
                                         peaks.items()}
        out[ground] = r
    return out
