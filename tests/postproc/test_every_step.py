"""The decoupled route driven by the loads of every simulation step.

References: an independent ODE solution (scipy's DOP853) of the same modal equations
P'' + 2 zeta w P' + w^2 P = Q(t) with Q linear between the samples; the link's Newton-Euler
balance with the every-step records alone; the output-step records, which the every-step
records must equal at their common times.
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from trackchain.model.simulate import run
from trackchain.params import load_params
from trackchain.postproc.equilibrium import link_reactions, newton_euler_residual
from trackchain.postproc.pipeline import postprocess_link

P = load_params()


@pytest.fixture(scope="module")
def rec():
    return run(P, t_end=0.04, progress=False).record


def test_every_step_records_hold_the_analysed_links(rec):
    e = rec.every_step
    h = P.simulation.dt
    np.testing.assert_allclose(e.time, np.arange(len(e.time)) * h, rtol=0, atol=1e-15)
    assert list(e.contact.link_number) == [49, 50, 51]  # simulation.record_links
    assert list(e.bodies.number) == [48, 49, 50, 51, 52]  # and their chain neighbours
    assert list(e.joints.number) == [48, 49, 50, 51]  # the joints at their pins
    every = round(P.simulation.output_dt / h)
    for path, a in (("position", e.bodies.position), ("acceleration", e.bodies.acceleration),
                    ("euler_parameters", e.bodies.euler_parameters)):
        full = getattr(rec.bodies, path)[:, [rec.body_row(b) for b in e.bodies.number]]
        np.testing.assert_array_equal(a[::every], full, err_msg=path)
    full = rec.contact.force_global[:, :, [rec.link_index(k) for k in e.contact.link_number]]
    np.testing.assert_array_equal(e.contact.force_global[::every], full)
    np.testing.assert_array_equal(e.joints.multipliers[::every],
                                  rec.joints.multipliers[:, [rec.joint_index(j)
                                                             for j in e.joints.number]])


def test_newton_euler_balance_from_the_every_step_records_alone(rec):
    e = rec.every_step
    rx = link_reactions(e)
    r_f, r_m = newton_euler_residual(e, rx)
    peak = np.abs(rx.rear_force).max()
    assert peak > 1e3
    assert np.abs(r_f[1:]).max() < 1e-6 * peak
    assert np.abs(r_m[1:]).max() < 1e-6 * peak * 0.2


def test_duhamel_of_every_step_forcing_matches_an_ode_solution(rec):
    """The every-step loads acted unchanged over each step (the simulation holds them): the
    ODE is integrated step by step with the load of the step's end sample held."""
    post = postprocess_link(rec, 50, 4)
    assert post.forcing == "every_step"
    t = post.time
    Q = sum(post.modal_forces[g] for g in ("contact", "joints", "gravity", "inertia",
                                           "centrifugal"))
    w = 2 * np.pi * post.frequencies_hz
    z = post.damping
    assert np.abs(Q).max() > 0
    y = np.zeros(2 * len(w))
    ode = [y[: len(w)]]
    for i in range(1, len(t)):
        def rhs(time, y, q=Q[i]):
            p, v = y[: len(w)], y[len(w):]
            return np.concatenate([v, q - 2 * z * w * v - w**2 * p])

        y = solve_ivp(rhs, (t[i - 1], t[i]), y, method="DOP853", rtol=1e-12,
                      atol=1e-22).y[:, -1]
        ode.append(y[: len(w)])
    ode = np.array(ode)
    peak = np.abs(ode).max(axis=0)
    err = np.abs(post.P_dynamic - ode).max(axis=0)
    print("Duhamel vs ODE, relative to the peak:", err / peak)
    assert np.all(err < 1e-6 * peak)
    # a load taken as linear between the step samples would lag it by half a step
    from trackchain.postproc.modal_response import duhamel_recursive

    lagged, _ = duhamel_recursive(t[1] - t[0], Q, w, z, load="linear")
    assert np.abs(lagged - ode).max(axis=0)[1] > 1e-3 * peak[1]


def test_forcing_of_a_link_not_recorded_every_step_is_refused(rec):
    from trackchain.errors import ParameterError

    assert postprocess_link(rec, 30, 2, stress="modal").forcing == "records"
    with pytest.raises(ParameterError, match="link = 30: not recorded at every step"):
        postprocess_link(rec, 30, 2, forcing="every_step", stress="modal")
    # the corrected stress and the reference need every step's loads: the refusal names
    # the option that records them
    for kw in ({}, {"stress": "modal", "reference": True}):
        with pytest.raises(ParameterError, match="link = 30: .*--record-links"):
            postprocess_link(rec, 30, 2, **kw)
    with pytest.raises(ParameterError, match="forcing = records"):
        postprocess_link(rec, 50, 2, forcing="records")


def test_a_reference_that_would_not_fit_is_refused_before_the_work(rec, monkeypatch):
    from trackchain.errors import ParameterError
    from trackchain.postproc import link_stress

    monkeypatch.setattr(link_stress, "available_memory_bytes", lambda: 2**30)
    with pytest.raises(ParameterError, match="mesh 'paper'.*more than 80 % of the 1.0 GiB"):
        postprocess_link(rec, 50, 2, stress="modal", reference=True)


def test_links_at_the_chain_ends_recorded_every_step(tmp_path, capsys):
    """Links next to the cut joints (23, 64, 65, 106): their every-step records carry the cut
    forces; their reactions equal the full records' and balance their Newton-Euler
    equations. Also through the command line (--record-links)."""
    from trackchain.app.cli import main
    from trackchain.io.results import read_results

    out = tmp_path / "run"
    assert main(["simulate", "--t-end", "0.01", "--record-links", "23,64,65,106", "--out",
                 str(out), "--no-progress"]) == 0
    rec = read_results(out / "results.h5")
    e = rec.every_step
    assert list(e.contact.link_number) == [23, 64, 65, 106]
    rx_e, rx = link_reactions(e), link_reactions(rec)
    every = round(P.simulation.output_dt / P.simulation.dt)
    for i, k in enumerate(e.contact.link_number):
        li = rec.link_index(int(k))
        np.testing.assert_array_equal(rx_e.rear_force[::every, i], rx.rear_force[:, li])
        np.testing.assert_array_equal(rx_e.front_force[::every, i], rx.front_force[:, li])
    r_f, _ = newton_euler_residual(e, rx_e)
    assert np.abs(r_f[1:]).max() < 1e-6 * np.abs(rx_e.rear_force).max()
    assert main(["postprocess", str(out), "--link", "64", "--modes", "2",
                 "--no-progress"]) == 0
    assert '"forcing": "every_step"' in (out / "postproc_summary.json").read_text()
