"""Each link's Newton-Euler equations with the reactions extracted from a saved run.

Reference: m a = F and I alpha + w x I w = M for every rigid link, with its contact loads,
gravity and the two joint reactions recovered from the multipliers (Eq. 49-54); action and
reaction between neighbours.
"""

import numpy as np
import pytest

from trackchain.io.results import read_results
from trackchain.jobs import checked_params, simulate_job
from trackchain.params import load_params
from trackchain.postproc.equilibrium import link_reactions, newton_euler_residual


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    simulate_job(checked_params(load_params(), 0.05, None), out, progress=False)
    return read_results(out / "results.h5")


def test_newton_euler_of_every_link(saved):
    rx = link_reactions(saved)
    r_f, r_m = newton_euler_residual(saved, rx)
    peak_f = max(np.abs(rx.rear_force).max(), np.abs(rx.front_force).max())
    arm = 0.2  # m, about a link's size
    assert peak_f > 1e3
    print(f"residuals: force {np.abs(r_f[1:]).max():.3g} N, moment "
          f"{np.abs(r_m[1:]).max():.3g} N m, peak joint force {peak_f:.3g} N")
    assert np.abs(r_f[1:]).max() < 1e-6 * peak_f
    assert np.abs(r_m[1:]).max() < 1e-6 * peak_f * arm


def test_action_equals_reaction_between_neighbours(saved):
    rx = link_reactions(saved)
    n = len(rx.links) // 2
    for side in (0, 1):
        s = slice(side * n, (side + 1) * n)
        front, rear = rx.front_force[:, s][:, :-1], rx.rear_force[:, s][:, 1:]
        np.testing.assert_allclose(front, -rear, atol=1e-9)
        np.testing.assert_allclose(rx.front_moment[:, s][:, :-1], -rx.rear_moment[:, s][:, 1:],
                                   atol=1e-9)
