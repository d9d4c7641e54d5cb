"""A short full-vehicle run: it completes, the joints hold, the records have the layout."""

import numpy as np
import pytest

from trackchain.model.contact import KINDS
from trackchain.model.simulate import Runner, rotation_from_ep, run
from trackchain.params import load_params, with_changes

P = load_params()


@pytest.fixture(scope="module")
def short():
    r = Runner(P)
    return r, run(P, t_end=0.02, progress=False, runner=r)


def test_short_run_completes_with_records(short):
    r, res = short
    assert res.completed, res.message
    d = res.data
    n_out = len(d["time"])
    assert n_out == int(round(0.02 / P.simulation.output_dt))
    assert d["position"].shape == (n_out, 105, 3)
    assert d["euler_parameters"].shape == (n_out, 105, 4)
    assert d["joint_multipliers"].shape == (n_out, 102, 5)
    assert d["contact_force_global"].shape == (n_out, len(KINDS), 84, 3)
    assert np.all(np.isfinite(d["position"]))


def test_joint_residual_along_the_run(short):
    r, res = short
    d = res.data
    p = P.link.geometry.pitch
    com = r.veh.link_props.center_of_mass
    rows = {b: i for i, b in enumerate(r.body_ids)}
    worst = 0.0
    for t in range(len(d["time"])):
        A = rotation_from_ep(d["euler_parameters"][t])
        R = d["position"][t]
        for k in r.veh.link_joints:
            i, j = rows[k], rows[k + 1]
            ra = R[i] + A[i] @ (np.array([p / 2, 0, 0]) - com)
            rb = R[j] + A[j] @ (np.array([-p / 2, 0, 0]) - com)
            worst = max(worst, np.linalg.norm(ra - rb))
    assert worst < 1e-8


def test_vehicle_weight_carried_by_the_ground(short):
    """Averaged over the settling oscillation, the ground carries the whole weight."""
    _, res = short
    d = res.data
    fy = d["contact_force_global"][:, KINDS.index("ground"), :, 1].sum(1)
    m = P.chassis.mass + 2 * (P.sprocket.mass + P.idler.mass + P.rollers.count *
                              P.rollers.mass + P.carrier.mass) + 84 * P.link.mass
    assert 0.5 * m * 9.81 < fy[len(fy) // 2:].mean() < 1.5 * m * 9.81


def test_divergence_stops_with_a_message_and_keeps_the_data():
    bad = with_changes(P, contact__ground__stiffness=1e12, contact__ground__damping=0.0)
    res = run(bad, t_end=0.02, dt=1e-3, progress=False)
    assert not res.completed
    assert "t = " in res.message
    assert len(res.data.get("time", [])) >= 1
