"""Every link's translational Newton equation with the recorded loads (a check on the records
that the post-processor relies on).

Reference: m a = F_contact + m g + joint forces, where Exudyn's position multipliers of a
revolute joint are the global force on its body 0 (the joint's first link) and minus that on
body 1, and a cut spring-damper's force acts on its marker-0 link (+) and marker-1 link (-).
"""

import numpy as np
import pytest

from trackchain.model.simulate import run
from trackchain.params import load_params

P = load_params()


@pytest.fixture(scope="module")
def records():
    return run(P, t_end=0.05, progress=False).record


def test_links_satisfy_newtons_equation(records):
    rec = records
    lam = rec.joints.multipliers[:, :, :3]
    m = P.link.mass
    worst = 0.0
    for side, chain in enumerate(("right", "left")):
        links = rec.topology.links(chain)
        cut = rec.cut.force[:, side].sum(1)
        for b in links:
            F = rec.contact.force_global[:, :, rec.link_index(b)].sum(1)
            F[:, 1] -= m * 9.81
            F += -lam[:, rec.joint_index(b - 1)] if b != links[0] else -cut
            F += lam[:, rec.joint_index(b)] if b != links[-1] else cut
            worst = max(worst, np.abs(m * rec.bodies.acceleration[1:, rec.body_row(b)]
                                      - F[1:]).max())
    peak = np.abs(lam).max()
    assert peak > 1e3
    assert worst < 1e-6 * peak
