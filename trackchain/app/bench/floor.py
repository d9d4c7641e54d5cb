"""The step's floor: (a) the full vehicle, (b) the same system with the contact frozen at zero,
(c) the contact evaluation alone."""

from __future__ import annotations

import time

from trackchain.params import load_params


def bench_floor(t_end: float, repeat: int = 2) -> dict:
    """The floor of a step, in wall seconds per simulated second, alternating A/B ``repeat``
    times (best of each): (a) the full vehicle; (b) the same Exudyn system with the contact
    forces frozen at zero (the vehicle falls freely: Exudyn's own cost of the joints and
    bodies, with the drive, the state reading and the recording); (c) the contact evaluation
    alone, on the states (a) evaluated, replayed. No every-step records."""
    from trackchain.model.contact.states import ContactForces
    from trackchain.model.coupling import Runner, _zero_forces
    from trackchain.model.simulate import run
    from trackchain.params import with_changes

    p = with_changes(load_params(), simulation__record_links="")
    best = {"a": float("inf"), "b": float("inf"), "c": float("inf")}
    split = {}
    for _ in range(repeat):
        r = Runner(p)
        seen: list[tuple] = []
        evaluate = r.contact.evaluate

        def keep(links, wheels, dt=0.0, _eval=evaluate, _seen=seen) -> ContactForces:
            _seen.append((links, wheels, dt))
            return _eval(links, wheels, dt)

        r.contact.evaluate = keep
        res = run(p, t_end=t_end, progress=False, runner=r)
        if res.wall_s < best["a"]:
            best["a"], split = res.wall_s, res.wall_split()
        r0 = Runner(p)
        zero = _zero_forces(len(r0.rows_links), len(r0.rows_wheels))
        r0.contact.evaluate = lambda links, wheels, dt=0.0, _z=zero: _z
        best["b"] = min(best["b"], run(p, t_end=t_end, progress=False, runner=r0).wall_s)
        t0 = time.perf_counter()
        for links, wheels, dt in seen:
            evaluate(links, wheels, dt)
        best["c"] = min(best["c"], time.perf_counter() - t0)
    per = {k: round(v / t_end, 3) for k, v in best.items()}
    return {"t_end": t_end, "repeat": repeat,
            "a_full_wall_s_per_simulated_s": per["a"],
            "b_contact_frozen_wall_s_per_simulated_s": per["b"],
            "c_contact_alone_wall_s_per_simulated_s": per["c"],
            "ratio_a_over_b": round(best["a"] / best["b"], 3),
            "a_split_s": {k: round(v, 3) for k, v in split.items()}}
