"""The bushing pins' vehicle beside the revolute one: wall time per simulated second by part
and Newton's work over the same run, one after the other in one process."""

from __future__ import annotations

from trackchain.app.bench.coupling import _coupling_run
from trackchain.params import load_params, with_changes

KEYS = ("wall_s_per_simulated_s", "solver_s_per_simulated_s", "newton_iterations_per_step")


def bench_pins(t_end: float, repeat: int = 1) -> dict:
    """The paper's forward run of ``t_end`` s with each pin model, the default step and
    settings, ``repeat`` pairs in the order revolute, bushing, bushing, revolute, ... (so a
    drift of the machine's speed falls on both alike): each run's wall seconds per simulated
    second by part, Newton iterations per step and Jacobians per 100 steps, the chassis speed
    and the median peaks; and the bushing vehicle's mean over the revolute's mean."""
    base = with_changes(load_params(), simulation__record_links="")
    order = [("revolute", "bushing")[(i + i // 2) % 2] for i in range(2 * repeat)]
    runs: dict[str, list[dict]] = {"revolute": [], "bushing": []}
    for pins in order:
        params = with_changes(base, pins__model=pins)
        r, _ = _coupling_run(params, t_end, params.simulation.dt)
        r.pop("contact_ranking")
        runs[pins].append(r)
        print(pins, r)

    def mean(pins: str, key: str) -> float:
        return sum(r[key] for r in runs[pins]) / len(runs[pins])

    return {"t_end_s": t_end, "order": order, "runs": runs,
            "bushing_over_revolute": {k: round(mean("bushing", k) / mean("revolute", k), 3)
                                      for k in KEYS},
            "bushing_over_revolute_per_pair": [
                round(b["wall_s_per_simulated_s"] / r["wall_s_per_simulated_s"], 3)
                for r, b in zip(runs["revolute"], runs["bushing"])]}
