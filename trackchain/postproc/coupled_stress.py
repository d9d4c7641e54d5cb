"""The coupled (ffrf) route's stress against the full-FE reference driven by the same run's
own loads, with what separates them taken apart (scripts/coupled_stress.py; docs/flexible.md
section 16), free of Exudyn.

For a flexible link of an ffrf run with its every-step records, on the named elements:

- ``reference``: the full-FE reference (``reference_modes`` modes and the static rest) of
  the run's loads, the pin reactions spread on the whole bores (the decoupled route's);
- ``reference, interface loads``: the same with the pin reactions on the joint markers'
  interface nodes, as the coupled run applies them (so that the difference from the first
  is the load's spreading, not the coupling);
- ``basis, exact``: the coupled run's own reduced basis (free-free + attachment vectors),
  integrated exactly under those interface loads (the difference from the coupled run is
  then its integrator and the floating-frame coupling; the difference from the line above
  is the basis' truncation);
- ``coupled``: the coupled run's stresses (its whole basis as integrated);
- issue 10's measure: the coupled deformation's first ten free-free modes against their
  exact response to the same loads (the paper's modal route), and its whole free-free part
  against the exact response of as many free-free modes (the integrator's effect on them).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from trackchain.fe_link.link import build_link
from trackchain.fe_link.quasi_static import LOAD_SETS, static_basis
from trackchain.fe_link.reduced import reduced_basis
from trackchain.fe_link.stress import stress_modes
from trackchain.io.schema import RunRecord
from trackchain.postproc import link_stress as ls
from trackchain.postproc.compare import coupled_stresses
from trackchain.postproc.modal_response import duhamel_recursive
from trackchain.postproc.pipeline import (
    element_picks,
    require_every_step,
)
from trackchain.postproc.stress_routes import Study, every_step_components, named_measures

REFERENCE_MODES = 400  # with the static rest: within 0.5 % of every mode at the named elements
REF, COUPLED = "full-FE reference", "coupled (ffrf run)"  # as in stress_routes' figure
INTERFACE_SETS = {**LOAD_SETS, "rear": "rear_interface", "front": "front_interface"}


def _pct(a: np.ndarray, b: np.ndarray, names) -> dict:
    """100 (a / b - 1) per named element."""
    return {k: float(100 * (x / y - 1)) for k, x, y in zip(names, a, b)}


def coupled_routes(rec: RunRecord, link: int = 50, reference_modes: int = REFERENCE_MODES,
                   t_end: float | None = None, log=None) -> Study:
    """The comparison of the module docstring for flexible ``link`` of ffrf run ``rec``,
    over t <= ``t_end`` (default the whole run): a :class:`stress_routes.Study` (its
    histories {route: (n_t, P) Pa of the paper's measure}). Refused for a rigid link or a
    link without every-step records (naming ``--record-links``)."""
    log = log or (lambda *_: None)
    require_every_step(rec, link, "the coupled comparison")
    fx = rec.flexible
    if fx is None or link not in fx.link_number.tolist():
        raise ValueError(f"link {link} is not flexible in this run (links.flexible = "
                         f"{rec.params.links.flexible!r})")
    src = rec.every_step
    n_t = len(src.time) if t_end is None else int(np.searchsorted(src.time, t_end + 1e-12))
    links = rec.params.links
    fe = build_link(rec.params.link, links.mesh)
    rb = reduced_basis(fe, links.basis, links.free_modes, links.interface_nodes)
    c, dt, load = every_step_components(rec, link, fe)
    c = c[:n_t]
    picks = element_picks(fe)
    names = tuple(picks)
    el = list(picks.values())
    hist = {}

    log(f"reference: {reference_modes} modes and the static rest, {n_t} steps")
    model = ls.stress_model(fe, reference_modes)
    P, _ = ls.modal_response(model, c, dt, load)
    hist[REF] = named_measures(ls.route_stress(model, "corrected", c, dt, load,
                                                  P=P).at(el), names)
    half = reference_modes // 2  # the reference's own convergence: half the modes
    ref_half = named_measures(ls.route_stress(model, "corrected", c, dt, load, half,
                                         P[:, :half]).at(el), names).max(0)
    n_free = rb.n_free
    paper = named_measures(ls.route_stress(model, "modal", c, dt, load, 10, P[:, :10]).at(el),
                           names)
    free_exact = named_measures(ls.route_stress(model, "modal", c, dt, load, n_free,
                                                P[:, :n_free]).at(el), names)
    del P

    log("reference with the pin loads on the interface nodes")
    sets = {**fe.mesh.node_sets, "rear_interface": np.sort(rb.interface["rear_bore"]),
            "front_interface": np.sort(rb.interface["front_bore"])}
    fe_i = dataclasses.replace(fe, mesh=dataclasses.replace(fe.mesh, node_sets=sets))
    basis_i = static_basis(fe_i, INTERFACE_SETS)
    model_i = ls.with_basis(model, basis_i)
    hist["reference, interface loads"] = named_measures(ls.route_stress(
        model_i, "corrected", c, dt, load).at(el), names)
    del model, model_i

    log("the coupled run's basis, integrated exactly")
    W = rb.Phi.T @ basis_i.loads  # (m, J)
    Pb, _ = duhamel_recursive(dt, c @ W.T, rb.omega, rb.zeta, load=load)
    sm = stress_modes(fe.mesh.nodes, fe.mesh.hexes, fe.D, rb.Phi)[:, el]  # (m, P, 6)
    hist["basis, exact"] = named_measures(np.einsum("tm,mpc->tpc", Pb, sm), names)
    hist[COUPLED] = named_measures(coupled_stresses(rec, link)[:n_t], names)
    ten = named_measures(coupled_stresses(rec, link, True, 10)[:n_t], names)
    free = named_measures(coupled_stresses(rec, link, free_only=True)[:n_t], names)

    peak = {k: v.max(0) for k, v in hist.items()}
    ref = peak[REF]
    fs = rb.omega[rb.n_free - 1] / (2 * np.pi)
    summary = {
        "link": link, "run_id": rec.info.run_id, "dt_s": dt, "steps": n_t,
        "t_end_s": float(src.time[n_t - 1]),
        "spectral_radius": links.spectral_radius, "basis": links.basis,
        "basis_vectors": rb.n_modes, "free_modes": rb.n_free,
        "highest_free_mode_omega_h": float(2 * np.pi * fs * dt),
        "reference_modes": reference_modes,
        "peak_Pa": {k: dict(zip(names, v.tolist())) for k, v in peak.items()},
        "coupled_vs_reference_pct": _pct(peak[COUPLED], ref, names),
        "coupled_vs_reference_interface_pct": _pct(peak[COUPLED],
                                                   peak["reference, interface loads"], names),
        "coupled_vs_basis_exact_pct": _pct(peak[COUPLED], peak["basis, exact"], names),
        "basis_exact_vs_reference_interface_pct": _pct(
            peak["basis, exact"], peak["reference, interface loads"], names),
        "interface_vs_bore_loads_pct": _pct(peak["reference, interface loads"], ref, names),
        "reference_half_modes_pct": _pct(ref_half, ref, names),
        "free_part_vs_ten_modes_exact_pct": _pct(ten.max(0), paper.max(0), names),
        "free_part_vs_free_modes_exact_pct": _pct(free.max(0), free_exact.max(0), names),
    }
    return Study(summary, np.asarray(src.time[:n_t]), names, hist)
