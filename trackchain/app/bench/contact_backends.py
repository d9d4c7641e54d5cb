"""The contact backends, numpy and numba: the time per call, the first call's compilation, the
same forces."""

from __future__ import annotations

import os
import sys
import time

from trackchain.params import load_params


def bench_contact_backends(t_end: float, repeat: int = 3) -> dict:
    """The contact model's backends, numpy and numba (alternated, best of ``repeat``): wall
    seconds of ``t_end`` s vehicle runs and their split; microseconds per evaluation replaying
    the states a numpy run evaluated (the same list for both); the largest differences of the
    forces (relative to the evaluation's largest) and of the chassis paths; numba's first call
    cold (compiling, an empty cache in a subprocess) and warm (loading its cache)."""
    import subprocess
    import tempfile

    import numpy as np

    from trackchain.model.contact.forces import BACKENDS, ContactModel
    from trackchain.model.coupling import Runner
    from trackchain.model.simulate import run
    from trackchain.params import with_changes
    from trackchain.topology import CHASSIS

    p = with_changes(load_params(), simulation__record_links="")
    probe = ("import time; t0 = time.perf_counter(); "
             "from trackchain.model.contact import kernel as contact_kernel; "
             "t1 = time.perf_counter(); "
             "from trackchain.model.coupling import Runner; from trackchain.params import "
             "load_params; k = Runner(load_params(), backend='numba').contact.kernel(); "
             "print(t1 - t0, k.load_s)")
    first = {}
    with tempfile.TemporaryDirectory() as cache:
        for name in ("cold", "warm"):  # compiled into the empty cache, then loaded from it
            out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                                 check=True, env={**os.environ, "NUMBA_CACHE_DIR": cache}
                                 ).stdout.split()
            first[name] = {"import_s": round(float(out[0]), 3),
                           "first_call_s": round(float(out[1]), 3)}
    runs: dict[str, dict] = {}
    paths: dict[str, np.ndarray] = {}
    seen: list[tuple] = []
    for rep in range(repeat):
        for b in (BACKENDS if rep % 2 == 0 else BACKENDS[::-1]):
            r = Runner(p, backend=b)
            if b == "numpy" and not seen:  # the states the run evaluates, for the replay
                evaluate = r.contact.evaluate

                def keep(links, wheels, dt=0.0, _eval=evaluate):
                    seen.append((links, wheels, dt))
                    return _eval(links, wheels, dt)

                r.contact.evaluate = keep
            res = run(p, t_end=t_end, progress=False, runner=r)
            w = res.wall_split()
            if b not in runs or w["wall_s"] < runs[b]["wall_s"]:
                runs[b] = {**{k: round(v, 3) for k, v in w.items()}, "steps": res.steps,
                           "completed": res.completed,
                           "contact_ms_per_step": round(1e3 * w["contact_s"] / res.steps, 4),
                           "contact_share": round(w["contact_s"] / w["wall_s"], 3)}
            rec = res.record
            paths[b] = rec.bodies.position[:, rec.body_row(CHASSIS)]
    veh = Runner(p).veh
    models = {b: ContactModel(p, veh.link_props, veh.layout, backend=b) for b in BACKENDS}
    per_call = {b: float("inf") for b in BACKENDS}
    for rep in range(repeat):
        for b in (BACKENDS if rep % 2 == 0 else BACKENDS[::-1]):
            ev = models[b].evaluate
            t0 = time.perf_counter()
            for links, wheels, dt in seen:
                ev(links, wheels, dt)
            per_call[b] = min(per_call[b], (time.perf_counter() - t0) / len(seen))
    rel = 0.0
    for links, wheels, dt in seen[::10]:
        a, c = (models[b].evaluate(links, wheels, dt) for b in BACKENDS)
        for fields in (("per_kind", "link_force", "wheel_force"),
                       ("moments", "link_torque", "wheel_torque")):
            scale = max(np.abs(getattr(a, f)).max() for f in fields)
            err = max(np.abs(getattr(a, f) - getattr(c, f)).max() for f in fields)
            rel = max(rel, err / scale if scale > 0 else err)
    a, c = runs["numpy"], runs["numba"]
    return {"t_end_s": t_end, "repeat": repeat, "evaluations_replayed": len(seen),
            "per_call_us": {b: round(1e6 * v, 2) for b, v in per_call.items()},
            "per_call_speedup": round(per_call["numpy"] / per_call["numba"], 1),
            "runs": runs,
            "contact_s_speedup": round(a["contact_s"] / c["contact_s"], 1),
            "wall_s_ratio_numba_over_numpy": round(c["wall_s"] / a["wall_s"], 3),
            "max_relative_force_difference": rel,
            "chassis_path_max_difference_m": float(np.abs(paths["numpy"]
                                                          - paths["numba"]).max()),
            "chassis_path_bit_identical": bool(np.array_equal(paths["numpy"], paths["numba"])),
            "numba_first_call": first}
