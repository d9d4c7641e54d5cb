"""A short full-vehicle run: it completes, the joints hold, the records have the layout."""

import numpy as np
import pytest

from trackchain.model.assembly import wheel_numbers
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
    assert d["contact_force_peak"].shape == (n_out, len(KINDS), 84)


def test_interval_peak_is_the_largest_of_every_steps_loads(short):
    """Reference: a run recording every step (output_dt = dt; recording only reads, so the
    dynamics are the same) holds each step's loads; grouped by output interval, their largest
    magnitudes are the default run's peaks. Record k of the every-step run holds the loads of
    the step ending at it, so record j of the default run covers records (j-1) n + 1 ... j n."""
    _, res = short
    h = P.simulation.dt
    every = run(with_changes(P, simulation__output_dt=h), t_end=0.02, progress=False)
    n = int(round(P.simulation.output_dt / h))
    f = np.linalg.norm(every.data["contact_force_global"], axis=-1)  # (steps, kinds, links)
    np.testing.assert_array_equal(every.data["contact_force_peak"], f)
    peak = res.data["contact_force_peak"]
    expected = np.stack([np.zeros_like(f[0])] + [f[(j - 1) * n + 1: j * n + 1].max(0)
                                                  for j in range(1, len(peak))])
    np.testing.assert_array_equal(peak, expected)
    sample = np.linalg.norm(res.data["contact_force_global"], axis=-1)
    assert np.any(peak > sample * (1 + 1e-9))  # the samples alone miss some peaks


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


def test_momentum_balance_with_the_ground(tmp_path):
    """Reference: the ground and gravity are the only external forces, so over the run
    sum_n F_ground(t_n) h - W t = P(t) - P(0) for the vehicle's linear momentum P (X and Y).
    Generalized-alpha blends the loads of two successive steps into each velocity update, so
    the discrete balance holds up to about one step's impulse, h max|F|, at the window ends."""
    h = P.simulation.dt
    params = with_changes(P, simulation__output_dt=h)
    r = Runner(params)
    res = run(params, t_end=0.06, progress=False, runner=r)
    d = res.data
    masses = np.array([r.veh.mbs.GetObjectParameter(r.veh.bodies[b], "mass")
                       for b in r.body_ids])
    momentum = np.einsum("b,tbi->ti", masses, d["velocity"])
    ground = d["contact_force_global"][:, KINDS.index("ground")].sum(1)  # (n, 3)
    # record n holds the loads of the step that ended at t_n (none at t_0)
    impulse = np.cumsum(ground, axis=0)[1:] * h
    gravity = masses.sum() * 9.81 * h * np.arange(1, len(d["time"]))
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
    assert len(res.data.get("time", [])) >= 1


def _lagged_oscillator(omega_h: float, second_order: bool, steps: int = 400) -> float:
    """Amplitude ratio after ``steps`` of a 1 kg mass on a lagged penalty spring (no damping)
    integrated by Exudyn's generalized-alpha exactly as the vehicle is: the force is set in
    the pre-step function from the predicted end-of-step position."""
    import exudyn as exu
    from exudyn.utilities import LoadCoordinate, MarkerNodeCoordinate, NodePoint, ObjectMassPoint

    from trackchain.model.simulate import predict_positions

    h, k = 1e-3, (omega_h / 1e-3) ** 2
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    n = mbs.AddNode(NodePoint(referenceCoordinates=[0, 0, 0], initialCoordinates=[1e-3, 0, 0]))
    mbs.AddObject(ObjectMassPoint(mass=1.0, nodeNumber=n))
    mk = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n, coordinate=0))
    load = mbs.AddLoad(LoadCoordinate(markerNumber=mk, load=0.0))
    peak = {"x": 0.0}

    def pre_step(mbs_, t):
        x = mbs_.GetNodeOutput(n, exu.OutputVariableType.Position)[0]
        v = mbs_.GetNodeOutput(n, exu.OutputVariableType.Velocity)[0]
        a = mbs_.GetNodeOutput(n, exu.OutputVariableType.Acceleration)[0]
        if t > (steps - 100) * h:
            peak["x"] = max(peak["x"], abs(x))
        xp = predict_positions(x, v, a if second_order else 0.0, h)
        mbs_.SetLoadParameter(load, "load", -k * xp)
        return True

    mbs.SetPreStepUserFunction(pre_step)
    mbs.Assemble()
    ss = exu.SimulationSettings()
    ss.timeIntegration.numberOfSteps = steps
    ss.timeIntegration.endTime = steps * h
    ss.timeIntegration.generalizedAlpha.spectralRadius = P.simulation.spectral_radius
    ss.timeIntegration.verboseMode = 0
    ss.solution.file.write = False
    mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    return peak["x"] / 1e-3


@pytest.mark.parametrize("omega_h", [0.3, 0.6, 1.0, 1.3])
def test_lagged_force_predictor_stability(omega_h):
    """Reference: the discrete amplification of generalized-alpha with an explicit force
    (our analysis, documented in ``predict_positions``): with the second-order prediction the
    undamped oscillation never grows up to omega h = 1.35; with x + h v only it grows."""
    assert _lagged_oscillator(omega_h, second_order=True) <= 1.0 + 1e-6
    assert _lagged_oscillator(omega_h, second_order=False) > 1.05


def test_wheels_do_not_chatter_at_rest():
    """Reference: while the vehicle settles (no drive, t < settle_time) nothing drives a wheel
    about its axle back and forth at the step rate, so its spin may change direction only
    now and then. A lagged friction damper the step cannot resolve reverses it every other
    step (idler: 36 % of the steps, before the regularisation floor of ContactModel)."""
    params = with_changes(P, simulation__output_dt=P.simulation.dt)
    r = Runner(params)
    res = run(params, t_end=0.06, progress=False, runner=r)
    t = res.data["time"]
    sprockets = [wheel_numbers(s)["sprocket"][0] for s in ("right", "left")]  # driven
    rows = [r.body_ids.index(b) for b in r.wheel_ids if b not in sprockets]
    wz = res.data["angular_velocity_body"][t > 0.03][:, rows, 2]
    d = np.diff(wz, axis=0)
    reversals = (np.sign(d[1:]) != np.sign(d[:-1])).mean(axis=0)
    assert reversals.max() < 0.15, reversals.round(2)
