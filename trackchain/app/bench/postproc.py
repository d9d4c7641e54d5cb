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
