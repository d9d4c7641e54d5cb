"""A short full-vehicle run: it completes, the joints hold, the records have the layout."""

import numpy as np
import pytest

from trackchain.kinematics import rotation_from_ep
from trackchain.model.coupling import Runner
from trackchain.model.simulate import run
from trackchain.params import load_params, with_changes
from trackchain.topology import CONTACT_KINDS as KINDS

P = load_params()


@pytest.fixture(scope="module")
def short():
    return run(P, t_end=0.02, progress=False)


def test_short_run_completes_with_records(short):
    res = short
    assert res.completed, res.message
    rec = res.record
    n_out = len(rec.time)
    assert n_out == int(round(0.02 / P.simulation.output_dt)) + 1  # t = 0 ... t_end
    np.testing.assert_allclose(rec.time, np.arange(n_out) * P.simulation.output_dt,
                               rtol=0, atol=1e-15)
    assert rec.bodies.position.shape == (n_out, 105, 3)
    assert rec.bodies.euler_parameters.shape == (n_out, 105, 4)
    assert rec.joints.multipliers.shape == (n_out, 102, 5)
    assert rec.contact.force_global.shape == (n_out, len(KINDS), 84, 3)
    assert np.all(np.isfinite(rec.bodies.position))
    assert rec.contact.force_peak.shape == (n_out, len(KINDS), 84)


def test_interval_peak_is_the_largest_of_every_steps_loads(short):
    """Reference: a run recording every step (output_dt = dt; recording only reads, so the
    dynamics are the same) holds each step's loads; grouped by output interval, their largest
    magnitudes are the default run's peaks. Record k of the every-step run holds the loads of
    the step ending at it, so record j of the default run covers records (j-1) n + 1 ... j n."""
    h = P.simulation.dt
    every = run(with_changes(P, simulation__output_dt=h), t_end=0.02, progress=False).record
    n = int(round(P.simulation.output_dt / h))
    f = np.linalg.norm(every.contact.force_global, axis=-1)  # (steps + 1, kinds, links)
    np.testing.assert_array_equal(every.contact.force_peak, f)
    peak = short.record.contact.force_peak
    expected = np.stack([np.zeros_like(f[0])] + [f[(j - 1) * n + 1: j * n + 1].max(0)
                                                  for j in range(1, len(peak))])
    np.testing.assert_array_equal(peak, expected)
    sample = np.linalg.norm(short.record.contact.force_global, axis=-1)
    assert np.any(peak > sample * (1 + 1e-9))  # the samples alone miss some peaks


def test_joint_residual_along_the_run(short):
    rec = short.record
    p = P.link.geometry.pitch
    com = rec.info.link_center_of_mass_m
    worst = 0.0
    for t in range(len(rec.time)):
        A = rotation_from_ep(rec.bodies.euler_parameters[t])
        R = rec.bodies.position[t]
        for k in rec.topology.link_joints("right") + rec.topology.link_joints("left"):
            i, j = rec.body_row(k), rec.body_row(k + 1)
            ra = R[i] + A[i] @ (np.array([p / 2, 0, 0]) - com)
            rb = R[j] + A[j] @ (np.array([-p / 2, 0, 0]) - com)
            worst = max(worst, np.linalg.norm(ra - rb))
    assert worst < 1e-8


def test_momentum_balance_with_the_ground(tmp_path):
    """Reference: the ground and gravity are the only external forces, so over the run
    sum_n F_ground(t_n) h - W t = P(t) - P(0) for the vehicle's linear momentum P (X and Y).
    Generalized-alpha blends the loads of two successive steps into each velocity update, so
    the discrete balance holds up to about one step's impulse, h max|F|, at the window ends."""
    h = P.simulation.dt
    params = with_changes(P, simulation__output_dt=h)
    r = Runner(params)
    rec = run(params, t_end=0.06, progress=False, runner=r).record
    masses = np.array([r.veh.mbs.GetObjectParameter(r.veh.bodies[b], "mass")
                       for b in rec.bodies.number])
    momentum = np.einsum("b,tbi->ti", masses, rec.bodies.velocity)
    ground = rec.contact.force_global[:, KINDS.index("ground")].sum(1)  # (n, 3)
    # record n holds the loads of the step that ended at t_n (none at t_0)
    impulse = np.cumsum(ground, axis=0)[1:] * h
    gravity = masses.sum() * 9.81 * h * np.arange(1, len(rec.time))
    lhs = impulse.copy()
    lhs[:, 1] -= gravity
    dP = momentum[1:] - momentum[0]
    one_step = h * np.abs(ground[:, :2]).max()
    err = np.abs(lhs[:, :2] - dP[:, :2]).max()
    print(f"momentum balance error {err:.3g} N s, one step's impulse {one_step:.3g} N s")
    assert err < 1.5 * one_step
    assert gravity[-1] > 20 * one_step  # the balance is not trivially small
    assert np.abs(ground[:, 1]).max() > 0.3 * masses.sum() * 9.81  # the ground did carry it


def test_divergence_stops_with_a_message_and_keeps_the_data():
    bad = with_changes(P, contact__ground__stiffness=1e12, contact__ground__damping=0.0)
    res = run(bad, t_end=0.02, dt=1e-3, progress=False)
    assert not res.completed
    assert "t = " in res.message
    assert len(res.record.time) >= 1
    # the steps completed, the summary's t_end and the message's time are the last state's
    assert res.record.time[-1] <= res.steps * 1e-3
    assert f"t = {res.steps * 1e-3:.5f} s" in res.message


def test_wheels_do_not_chatter_at_rest():
    """Reference: while the vehicle settles (no drive, t < settle_time) nothing drives a wheel
    about its axle back and forth at the step rate, so its spin may change direction only
    now and then. A lagged friction damper the step cannot resolve reverses it every other
    step (idler: 36 % of the steps, before the regularisation floor of ContactModel)."""
    params = with_changes(P, simulation__output_dt=P.simulation.dt)
    rec = run(params, t_end=0.06, progress=False).record
    t = rec.time
    top = rec.topology
    sprockets = [top.sprocket(s) for s in ("right", "left")]  # driven
    rows = [rec.body_row(b) for b in top.wheel_bodies if b not in sprockets]
    wz = rec.bodies.angular_velocity_body[t > 0.03][:, rows, 2]
    d = np.diff(wz, axis=0)
    reversals = (np.sign(d[1:]) != np.sign(d[:-1])).mean(axis=0)
    assert reversals.max() < 0.15, reversals.round(2)


def test_record_times_are_the_times_of_their_states():
    """Reference: free fall. The whole vehicle is lifted 1 m (an initial displacement of
    every body), so until it lands (after 0.45 s) it falls as one rigid body: at record time t
    the chassis is at y0 + 1 - g t^2 / 2 with velocity -g t. A record labelled with the
    pre-step function's time (the end of the coming step) is off by g t h = 4.9e-5 m and
    g h = 2.5e-3 m/s at t = 0.02 s."""
    import exudyn as exu

    r = Runner(P)
    sd = r.mbs.systemData
    q0 = np.array(sd.GetODE2Coordinates(exu.ConfigurationType.Initial))
    q0[r.coord[:, 1]] += 1.0
    sd.SetODE2Coordinates(q0.tolist(), exu.ConfigurationType.Initial)
    rec = run(P, t_end=0.02, progress=False, runner=r).record
    t = rec.time
    assert t[0] == 0.0 and t[-1] == pytest.approx(0.02, abs=1e-15)
    ch = rec.body_row(2)
    y0 = rec.bodies.position[0, ch, 1]
    assert np.abs(rec.contact.force_global).max() < 1e-3  # N: in the air (wheels touch)
    np.testing.assert_allclose(rec.bodies.position[:, ch, 1], y0 - 9.81 * t**2 / 2,
                               atol=2e-6)
    np.testing.assert_allclose(rec.bodies.velocity[:, ch, 1], -9.81 * t, atol=1e-4)
    np.testing.assert_allclose(rec.bodies.acceleration[1:, :, 1], -9.81, atol=1e-4)


def test_the_drive_is_prescribed_for_the_step_it_acts_in():
    """Reference: the drive law. The velocity-level drive holds at the end of each step, so
    at each record the sprocket's speed relative to the chassis is drive_speed(t) of that
    record's time. Here the ramp is 10 ms long: prescribed one step ahead, the speed would
    lead the law by up to its slope times h = 0.39 rad/s."""
    from trackchain.model.assembly import drive_speed

    p = with_changes(P, simulation__settle_time=0.002, drive__ramp_time=0.01,
                     simulation__output_dt=P.simulation.dt)
    rec = run(p, t_end=0.015, progress=False).record
    w = rec.bodies.angular_velocity_body[:, :, 2]
    rel = w[:, rec.body_row(rec.topology.sprocket("right"))] - w[:, rec.body_row(2)]
    law = np.array([drive_speed(p, t) for t in rec.time])
    ahead = np.array([drive_speed(p, t + p.simulation.dt) for t in rec.time])
    assert np.abs(ahead - law).max() > 0.3
    np.testing.assert_allclose(rel[1:], law[1:], atol=1e-4)


def test_euler_parameters_are_stored_as_integrated():
    """The file keeps the solver's Euler parameters, so the normalisation constraint can be
    checked from it: |theta| - 1 is small but not rounded away."""
    import exudyn as exu

    r = Runner(P)
    rec = run(P, t_end=0.01, progress=False, runner=r).record
    sd = r.mbs.systemData
    q = np.asarray(sd.GetODE2Coordinates(exu.ConfigurationType.Current))[r.coord] + r.q_ref
    np.testing.assert_array_equal(rec.bodies.euler_parameters[-1], q[:, 3:])
    norm = np.linalg.norm(rec.bodies.euler_parameters, axis=-1)
    assert np.abs(norm - 1).max() < 1e-6
