"""The post-processing: the exact Duhamel recurrence against Simpson's rule, and the stresses
of every element of every link."""

from __future__ import annotations

import time

from trackchain.params import load_params


def bench_postproc(n_steps: int = 3500, n_links: int = 84, n_modes: int = 10) -> dict:
    """Duhamel: the exact recurrence for all links x modes x steps, and Simpson for one link's
    modes (its O(n^2) cost scaled to all links); element stresses of all links and steps."""
    import numpy as np

    from trackchain.fe_link.link import analyse_link, link_stress_modes
    from trackchain.postproc.modal_response import duhamel_recursive, duhamel_simpson

    rng = np.random.default_rng(0)
    a = analyse_link(load_params().link, "paper", n_modes)
    w, z = a.modes.omega, np.full(n_modes, 0.002)
    dt = 1e-3
    Q = rng.normal(size=(n_steps, n_links, n_modes))
    t0 = time.perf_counter()
    duhamel_recursive(dt, Q, w, z)
    t_fast = time.perf_counter() - t0
    t = np.arange(n_steps) * dt
    t0 = time.perf_counter()
    duhamel_simpson(t, Q[:, 0], w, z)
    t_simpson_one = time.perf_counter() - t0
    sm = link_stress_modes(a.fe, a.modes)
    t0 = time.perf_counter()
    flat = sm.reshape(n_modes, -1)
    for li in range(n_links):
        (Q[:, li] @ flat).reshape(n_steps, -1, 6)
    t_stress = time.perf_counter() - t0
    return {"n_steps": n_steps, "n_links": n_links, "n_modes": n_modes,
            "duhamel_recursive_all_s": round(t_fast, 3),
            "duhamel_simpson_one_link_s": round(t_simpson_one, 3),
            "duhamel_simpson_all_links_estimated_s": round(t_simpson_one * n_links, 1),
            "speed_ratio_recursive_over_simpson": round(t_simpson_one * n_links / t_fast, 1),
            "element_stresses_all_links_s": round(t_stress, 2),
            "n_elements": int(sm.shape[1])}


def bench_every_link(n_steps: int = 14001, n_links: int = 4) -> dict:
    """Every link's stresses from its every-step loads (postproc.every_link.link_results,
    the reported route of 80 modes with every element's peaks and fatigue): the wall time of
    ``n_links`` links of ``n_steps`` steps of random load components (pin forces of tens of
    kN varying over milliseconds), scaled to the 84 links."""
    import numpy as np

    from trackchain.fe_link.link import build_link
    from trackchain.postproc import link_stress as ls
    from trackchain.postproc.every_link import expand, link_results
    from trackchain.postproc.pipeline import element_picks

    params = load_params()
    fe = build_link(params.link, "paper")
    t0 = time.perf_counter()
    model = ls.stress_model(fe, ls.STRESS_MODES["corrected"])
    t_model = time.perf_counter() - t0
    rng = np.random.default_rng(0)
    kernel = np.exp(-0.5 * (np.arange(-40, 41) / 10.0) ** 2)
    loads = np.stack([np.convolve(rng.normal(size=n_steps), kernel, "same")
                      for _ in range(33)], 1) * 2e4
    loads[:, 30:] *= 1e-3  # angular velocities of tens of rad/s
    c = expand(loads)
    picks, work = element_picks(fe), {}
    link_results(model, c[:200], params.simulation.dt, "held", picks, params.fatigue)
    times = {}
    for label, sn in (("with_fatigue", params.fatigue), ("peaks_only", None)):
        t0 = time.perf_counter()
        for _ in range(n_links):
            link_results(model, c, params.simulation.dt, "held", picks, sn, work=work)
        times[label] = (time.perf_counter() - t0) / n_links
    return {"n_steps": n_steps, "links_timed": n_links, "stress_model_s": round(t_model, 2),
            "per_link_s": {k: round(v, 3) for k, v in times.items()},
            "all_84_links_estimated_s": {k: round(84 * v + t_model, 1)
                                         for k, v in times.items()},
            "n_elements": int(fe.mesh.n_elements)}
