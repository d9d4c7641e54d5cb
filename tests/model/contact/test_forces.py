"""The vectorised contact model on the built vehicle's states.

References: the initial layout touches without overlap (zero force); Newton's third law
(every wheel contact force on a link has its reaction on the wheel: forces and moments about
the origin cancel); a known penetration gives K times it (ground: per grouser point; a
wheel on a link: per link-wheel pair, shared by the two rails); side stops restore.
"""

import numpy as np
import pytest

from trackchain.model.contact.states import BodyStates
from trackchain.model.coupling import Runner
from trackchain.params import load_params
from trackchain.topology import CONTACT_KINDS as KINDS

P = load_params()


@pytest.fixture(scope="module")
def runner():
    return Runner(P)


def _split(r, s):
    return s.take(r.rows_links), s.take(r.rows_wheels)


def _evaluate(r, s):
    return r.contact.evaluate(*_split(r, s))


def test_initial_layout_is_force_free(runner):
    cf = _evaluate(runner, runner.body_states())
    assert np.abs(cf.per_kind).max() < 1.0  # N: overlaps below 1e-8 m (round-off)


def test_ground_penetration_gives_k_delta(runner):
    s = runner.body_states()
    d = 1e-4
    cf = _evaluate(runner, BodyStates(s.R - [0, d, 0], s.A, s.v, s.w))
    g = cf.per_kind[KINDS.index("ground")]
    lay = runner.veh.layout
    flat = np.abs(lay.pins[:, 1] - lay.pin_height) < 1e-12
    flat &= np.roll(flat, -1)  # both pins of the link on the ground run
    flat = np.concatenate([flat, flat])  # right and left chains
    assert flat.sum() >= 20
    np.testing.assert_allclose(g[flat, 1], 9 * P.contact.ground.stiffness * d, rtol=1e-6)
    assert np.all(g[~flat, 1] < 9 * P.contact.ground.stiffness * d)


def test_roller_penetration_gives_the_pairs_k_delta(runner):
    """A roller set d into the middle of a flat ground-run link (both rails, surface contact),
    the other wheels lifted clear: the link gets K_pair d (half from each rail) and the
    roller the reaction."""
    s = runner.body_states()
    d = 1e-4
    lay = runner.veh.layout
    flat = np.abs(lay.pins[:, 1] - lay.pin_height) < 1e-12
    flat &= np.roll(flat, -1)
    k = int(np.nonzero(flat)[0][len(np.nonzero(flat)[0]) // 2])  # a right-chain ground link
    row = runner.rows_links[k]
    A, R = s.A[row], s.R[row]
    com = runner.veh.link_props.center_of_mass
    origin = R - A @ com
    roller = runner.topology.wheel_bodies.index(runner.topology.wheels("right")["rollers"][0])
    Rw = s.R.copy()
    Rw[runner.rows_wheels, 1] += 0.5  # every wheel clear of the chains ...
    radius = P.rollers.radius
    Rw[runner.rows_wheels[roller]] = origin + A @ np.array(
        [0.0, P.link.geometry.rail_top + radius - d, 0.0])  # ... but this roller
    cf = _evaluate(runner, BodyStates(Rw, s.A, s.v * 0, s.w * 0))
    f = cf.per_kind[KINDS.index("rollers")]
    np.testing.assert_allclose(A.T @ f[k], [0.0, -P.contact.wheel.stiffness * d, 0.0],
                               atol=1e-6 * P.contact.wheel.stiffness * d)
    others = np.delete(np.arange(len(f)), k)
    assert np.abs(f[others]).max() == 0.0
    np.testing.assert_allclose(cf.wheel_force[roller], -f[k], rtol=1e-12)


def test_action_equals_reaction(runner):
    """Lower the chassis and its wheels 0.3 mm, spin the sprockets and nudge every body:
    the wheel contacts' forces and moments on links and wheels sum to zero."""
    s = runner.body_states()
    rng = np.random.default_rng(0)
    R = s.R.copy()
    rows_w = runner.rows_wheels
    R[rows_w, 1] -= 3e-4
    v = rng.normal(size=s.v.shape) * 0.05
    w = rng.normal(size=s.w.shape) * 0.2
    st = BodyStates(R, s.A, v, w)
    L, W = _split(runner, st)
    cf = runner.contact.evaluate(L, W)
    wheel = [KINDS.index(k) for k in ("sprocket", "rollers", "carrier", "idler", "side_stop")]
    f_links = cf.per_kind[wheel].sum((0, 1))
    # moments about the origin (R x F + moment about the CoM) of the wheel contacts
    m_links = (np.cross(L.R, cf.per_kind[wheel].sum(0)) + cf.moments[wheel].sum(0)).sum(0)
    m_wheels = np.cross(W.R, cf.wheel_force).sum(0) + cf.wheel_torque.sum(0)
    assert np.abs(cf.per_kind[wheel]).max() > 1e3  # the perturbation did load the contacts
    np.testing.assert_allclose(f_links + cf.wheel_force.sum(0), 0.0, atol=1e-6 * np.abs(
        cf.wheel_force).max())
    np.testing.assert_allclose(m_links + m_wheels, 0.0,
                               atol=1e-6 * np.abs(cf.wheel_torque).max() + 1e-3)
    # per-kind moments add up to the resultant torque on each link
    np.testing.assert_allclose(cf.moments.sum(0), cf.link_torque, atol=1e-9)


def test_side_stops_restore_a_shifted_chain(runner):
    s = runner.body_states()
    R = s.R.copy()
    shift = 0.008
    right = runner.rows_links[: P.track.links_per_chain]
    R[right, 2] += shift
    R[right, 1] += 2e-4  # lift off the rollers a little: no rail contact
    cf = _evaluate(runner, BodyStates(R, s.A, s.v, s.w))
    fz = cf.per_kind[KINDS.index("side_stop"), : P.track.links_per_chain, 2]
    active = fz != 0
    assert active.sum() >= 7  # under the rollers, the idler and the sprocket
    assert np.all(fz[active] < 0)  # pushed back
    excess = shift - P.contact.side_stop.clearance
    per_pair = P.contact.side_stop.stiffness * excess
    ratio = -fz[active] / per_pair
    np.testing.assert_allclose(ratio, np.round(ratio), atol=1e-6)  # whole wheels' worth
