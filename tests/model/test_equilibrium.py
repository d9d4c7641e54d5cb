"""Every link's translational Newton equation with the recorded loads (a check on the records
that the post-processor relies on).

Reference: m a = F_contact + m g + joint forces, where Exudyn's position multipliers of a
revolute joint are the global force on its body 0 (the joint's first link) and minus that on
body 1, and a cut spring-damper's force acts on its marker-0 link (+) and marker-1 link (-).
"""

import numpy as np
import pytest

from trackchain.model.simulate import Runner, run
from trackchain.params import load_params

P = load_params()


@pytest.fixture(scope="module")
def records():
    r = Runner(P)
    return r, run(P, t_end=0.05, progress=False, runner=r).data


def test_links_satisfy_newtons_equation(records):
    r, d = records
    rows = {b: i for i, b in enumerate(r.body_ids)}
    jrow = {j: i for i, j in enumerate(r.joint_ids)}
    lam = d["joint_multipliers"][:, :, :3]
    m = P.link.mass
    n = P.track.links_per_chain
    worst = 0.0
    for side, links in ((0, range(23, 23 + n)), (1, range(23 + n, 23 + 2 * n))):
        links = list(links)
        cut = d["cut_force"][:, side].sum(1)
        for b in links:
            F = d["contact_force_global"][:, :, r.link_ids.index(b)].sum(1)
            F[:, 1] -= m * 9.81
            F += -lam[:, jrow[b - 1]] if b != links[0] else -cut
            F += lam[:, jrow[b]] if b != links[-1] else cut
            worst = max(worst, np.abs(m * d["acceleration"][1:, rows[b]] - F[1:]).max())
    peak = np.abs(lam).max()
    assert peak > 1e3
    assert worst < 1e-6 * peak
