"""Ground friction of the vectorised contact model on the built vehicle's states.

Reference, computed here from the states and the link geometry alone: the slip velocity of
the nine grouser ground points, v + w x r projected on the ground plane. The ground friction
(the tangential part of each link's ground force) must take power out of that slip, and when
the slip is mainly along the link and well above the regularisation speed its longitudinal
part is mu_x F_n (Coulomb, mu_x = 0.1 along the link's x axis), against the slip.
"""

import numpy as np
import pytest

from trackchain.fe_link.mesh import ground_point_targets
from trackchain.model.contact.states import BodyStates
from trackchain.model.coupling import Runner
from trackchain.params import load_params
from trackchain.topology import CONTACT_KINDS as KINDS

P = load_params()
D_PRESS = 1e-4  # m, every body pressed into the ground


@pytest.fixture(scope="module")
def pressed():
    """(links, ground forces (n_links, 3) N, point slips (n_links, 9, 3) m/s): every body
    pressed D_PRESS into the ground, every link given a random horizontal velocity (half of
    them nearly along the global x axis, the ground run's link axis) and a small random
    angular velocity."""
    runner = Runner(P)
    s = runner.body_states()
    rng = np.random.default_rng(7)
    n_b = len(s.R)
    speed = rng.uniform(0.05, 1.0, n_b) * rng.choice([-1.0, 1.0], n_b)
    angle = np.where(np.arange(n_b) % 2 == 0, rng.uniform(-0.05, 0.05, n_b),
                     rng.uniform(-np.pi, np.pi, n_b))
    v = np.zeros_like(s.v)
    v[:, 0], v[:, 2] = speed * np.cos(angle), speed * np.sin(angle)
    w = rng.normal(size=s.w.shape) * 0.02  # rad/s: |w x r| < 0.02 m/s at the grousers
    st = BodyStates(s.R - [0.0, D_PRESS, 0.0], s.A, v, w)
    links, wheels = st.take(runner.rows_links), st.take(runner.rows_wheels)
    cf = runner.contact.evaluate(links, wheels)
    g = cf.per_kind[KINDS.index("ground")]
    # the slip of the ground points, from the states alone
    pts = ground_point_targets(P.link.geometry) - runner.veh.link_props.center_of_mass
    r = np.einsum("lij,pj->lpi", links.A, pts)  # (n_links, 9, 3) arms from the CoM, global
    vp = links.v[:, None] + np.cross(links.w[:, None], r)
    slip = vp * [1.0, 0.0, 1.0]
    return links, g, slip


def _in_contact(g):
    return np.nonzero(g[:, 1] > 0)[0]


def test_ground_friction_opposes_the_slip_of_every_link(pressed):
    links, g, slip = pressed
    v_reg = P.contact.friction_regularisation
    idx = _in_contact(g)
    assert len(idx) >= 20  # the ground runs of both chains
    ft = g * [1.0, 0.0, 1.0]  # the tangential part: ground force less its normal (vertical)
    checked = 0
    for k in idx:
        v_slip = slip[k].mean(0)
        if np.linalg.norm(slip[k], axis=1).min() <= v_reg:
            continue
        checked += 1
        power = ft[k] @ v_slip
        assert power < 0, f"link row {k}: friction power {power:.3g} W on slip {v_slip}"
        # and it is friction, not noise: at least mu_z F_n of it against the slip direction
        assert -power / np.linalg.norm(v_slip) > 0.5 * P.contact.ground.friction_lateral * g[k, 1]
    assert checked >= 20


def test_longitudinal_friction_is_mu_fn_against_a_longitudinal_slip(pressed):
    links, g, slip = pressed
    mu_x = P.contact.ground.friction_longitudinal
    checked = 0
    for k in _in_contact(g):
        ex = links.A[k][:, 0] * [1.0, 0.0, 1.0]
        ex /= np.linalg.norm(ex)
        ez = np.cross(ex, [0.0, 1.0, 0.0])
        s_x, s_z = slip[k] @ ex, slip[k] @ ez  # (9,) per point
        fast = np.abs(s_x).min() > 10 * P.contact.friction_regularisation
        longitudinal = np.all(np.abs(s_z) < 0.1 * np.abs(s_x))
        if not (fast and longitudinal and np.all(np.sign(s_x) == np.sign(s_x[0]))):
            continue  # not mainly longitudinal and well above the regularisation speed
        checked += 1
        fx, fn = g[k] @ ex, g[k, 1]
        assert np.sign(fx) == -np.sign(s_x[0]), f"link row {k}: {fx:.3g} N on slip {s_x[0]:.3g}"
        # |F_x| = mu_x F_n cos(slip angle) per point, the slip angle below 0.1 rad
        assert abs(fx) == pytest.approx(mu_x * fn, rel=0.01)
    assert checked >= 10


def test_recorded_ground_friction_opposes_each_links_recorded_slip():
    """The same on a run's records: a short drive (settled 20 ms, then the sprockets ramped
    in 20 ms) makes the tracks slip on the ground (the vehicle accelerates at the slip limit).
    For every record and every link in ground contact whose grouser points slip faster than
    10 times the regularisation speed, the recorded ground force's tangential part takes power
    out of the slip computed from the recorded velocity and angular velocity."""
    from trackchain.kinematics import rotation_from_ep
    from trackchain.model.simulate import run
    from trackchain.params import with_changes

    p = with_changes(P, simulation__settle_time=0.02, drive__ramp_time=0.02)
    rec = run(p, t_end=0.08, progress=False).record
    rows = [rec.body_row(b) for b in rec.contact.link_number]
    A = rotation_from_ep(rec.bodies.euler_parameters[:, rows])  # (n, L, 3, 3)
    w = np.einsum("tlij,tlj->tli", A, rec.bodies.angular_velocity_body[:, rows])  # global
    pts = ground_point_targets(P.link.geometry) - rec.info.link_center_of_mass_m
    r = np.einsum("tlij,pj->tlpi", A, pts)
    v = rec.bodies.velocity[:, rows, None] + np.cross(w[:, :, None], r)
    slip = v * [1.0, 0.0, 1.0]  # (n, L, 9, 3)
    g = rec.contact.force_global[:, KINDS.index("ground")]  # (n, L, 3)
    fast = (g[..., 1] > 0) & (np.linalg.norm(slip, axis=-1).min(-1)
                              > 10 * P.contact.friction_regularisation)
    assert fast.sum() > 100  # many slipping link-records
    power = np.einsum("tli,tli->tl", g * [1.0, 0.0, 1.0], slip.mean(2))[fast]
    assert np.all(power < 0), f"{(power >= 0).sum()} of {power.size} link-records gain power"
