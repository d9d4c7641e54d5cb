"""What Exudyn's generalized-alpha integrator does to a link's modes: the modal equations
integrated by Exudyn's solver under given modal forces, to be set against their exact
response (:func:`trackchain.postproc.modal_response.duhamel_recursive`), and the study of
a run's link (the closed-form damping and period error per mode are
:mod:`trackchain.postproc.generalized_alpha`'s).

A coupled (ffrf) run integrates the links' elastic coordinates with the vehicle's step and
spectral radius; this module says how far that moves their response to the same loads
(docs/flexible.md section 16; ``scripts/integrator_damping.py``). The small ``mbs`` built here
holds the modal equations only (one generic node and object), not the vehicle, which
:mod:`trackchain.model.assembly` alone builds.
"""

from __future__ import annotations

import numpy as np

from trackchain.postproc.generalized_alpha import algorithmic_damping


def modal_response(omega: np.ndarray, zeta: np.ndarray, Q: np.ndarray, dt: float,
                   substeps: int, rho: float, P0=None, V0=None) -> np.ndarray:
    """The modal equations P'' + 2 zeta omega P' + omega^2 P = Q (mass-normalised, m modes)
    integrated by Exudyn's generalized-alpha (the vehicle's solver settings, spectral radius
    ``rho``) at the step dt / ``substeps``, the load sample Q[i + 1] held over
    (t_i, t_{i+1}] as a run holds it (``duhamel_recursive(load="held")``'s convention).
    omega rad/s, zeta (m,); Q (n_t, m) at samples dt s apart; P0, V0 (m,) the initial
    state (default the static P0 = Q[0] / omega^2, at rest). Returns P (n_t, m)."""
    import exudyn as exu
    import exudyn.itemInterface as ei

    from trackchain.model.solver import simulation_settings, solve
    from trackchain.params import load_params, with_changes

    omega, zeta = np.asarray(omega, float), np.asarray(zeta, float)
    Q = np.asarray(Q, float)
    n_t, m = Q.shape
    if not 0.0 <= rho <= 1.0:
        raise ValueError(f"rho = {rho!r}: the spectral radius must lie in [0, 1]")
    if not (isinstance(substeps, int) and substeps >= 1):
        raise ValueError(f"substeps = {substeps!r}: must be an integer >= 1")
    P0 = Q[0] / omega**2 if P0 is None else np.asarray(P0, float)
    V0 = np.zeros(m) if V0 is None else np.asarray(V0, float)
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    node = mbs.AddNode(ei.NodeGenericODE2(numberOfODE2Coordinates=m,
                                          referenceCoordinates=[0.0] * m,
                                          initialCoordinates=P0.tolist(),
                                          initialCoordinates_t=V0.tolist()))
    mbs.AddObject(ei.ObjectGenericODE2(nodeNumbers=[node], massMatrix=np.eye(m),
                                       stiffnessMatrix=np.diag(omega**2),
                                       dampingMatrix=np.diag(2 * zeta * omega)))
    loads = [mbs.AddLoad(ei.LoadCoordinate(markerNumber=mbs.AddMarker(
        ei.MarkerNodeCoordinate(nodeNumber=node, coordinate=k)), load=float(Q[0, k])))
        for k in range(m)]
    mbs.Assemble()
    h = dt / substeps
    steps = (n_t - 1) * substeps
    out = np.empty((n_t, m))
    out[0] = P0
    state = {"done": 0}
    rows = Q.tolist()

    def pre_step(mbs_, t_next: float) -> bool:
        i = state["done"] // substeps + 1  # the load sample acting over this step
        for ld, value in zip(loads, rows[i]):
            mbs_.SetLoadParameter(ld, "load", value)
        return True

    def post_step(mbs_, t: float) -> bool:
        k = round(t / h)
        state["done"] = k
        if k and k % substeps == 0:
            out[k // substeps] = mbs_.systemData.GetODE2Coordinates()
        return True

    mbs.SetPreStepUserFunction(pre_step)
    mbs.SetPostStepUserFunction(post_step)
    sim = with_changes(load_params().simulation, spectral_radius=float(rho))
    ok, message = solve(mbs, simulation_settings(sim, h, steps), lambda: state["done"] * h)
    if not ok or state["done"] != steps:
        raise RuntimeError(f"Exudyn stopped after {state['done']} of {steps} steps: {message}")
    return out


SUBSTEPS = (1, 2, 5, 10, 20, 40)  # the step study: the vehicle's step divided by these
RHOS = (0.6, 0.9, 1.0)


def integrator_study(rec, link: int = 50, substeps=SUBSTEPS, rhos=RHOS, n_modes: int = 10,
                     log=None) -> dict:
    """How Exudyn's generalized-alpha changes link ``link``'s response in its first
    ``n_modes`` free-free modes to the loads of run ``rec`` (every-step records): the modal
    equations integrated by Exudyn at the run's step divided by each of ``substeps``, at each
    spectral radius of ``rhos``, against their exact response to the same held loads; the
    named elements' peaks of the paper's measure (and each mode's peak) in percent of the
    exact ones, and each mode's omega h, algorithmic damping ratio and period ratio. The
    JSON-ready summary."""
    from trackchain.fe_link.link import build_link
    from trackchain.postproc import link_stress as ls
    from trackchain.postproc.modal_response import duhamel_recursive
    from trackchain.postproc.pipeline import element_picks, require_every_step
    from trackchain.postproc.stress_routes import every_step_components, named_measures

    log = log or (lambda *_: None)
    require_every_step(rec, link, "the integrator study")
    fe = build_link(rec.params.link, "paper")
    c, dt, _ = every_step_components(rec, link, fe)  # each step's load held, as run
    model = ls.stress_model(fe, n_modes)
    w, z = model.omega, model.zeta
    Q = c @ model.W.T
    picks = element_picks(fe)
    names = tuple(picks)
    sm = model.stress_modes[:, list(picks.values())]

    def peaks(P):
        return named_measures(np.einsum("tk,kpc->tpc", P, sm), names).max(0), np.abs(P).max(0)

    P0 = Q[0] / w**2
    exact, _ = duhamel_recursive(dt, Q, w, z, P0=P0, Pd0=np.zeros_like(w), load="held")
    ex_named, ex_modes = peaks(exact)
    out = {"link": link, "run_id": rec.info.run_id, "run_dt_s": dt, "steps": len(Q),
           "modes": n_modes, "frequencies_hz": (w / (2 * np.pi)).tolist(),
           "damping_ratio": z.tolist(), "exact_peak_Pa": dict(zip(names, ex_named.tolist())),
           "cases": []}
    for rho in rhos:
        for s in substeps:
            log(f"rho {rho}, step / {s}")
            P = modal_response(w, z, Q, dt, int(s), float(rho), P0=P0)
            pn, pm = peaks(P)
            xi, ratio = algorithmic_damping(w * dt / s, rho)
            out["cases"].append({
                "spectral_radius": rho, "substeps": int(s), "step_s": dt / s,
                "named_peak_error_pct": {k: float(100 * (a / b - 1))
                                         for k, a, b in zip(names, pn, ex_named)},
                "largest_named_error_pct": float(100 * np.max(np.abs(pn / ex_named - 1))),
                "mode_peak_error_pct": (100 * (pm / ex_modes - 1)).tolist(),
                "omega_h": (w * dt / s).tolist(), "algorithmic_damping": xi.tolist(),
                "period_ratio": ratio.tolist()})
    return out
