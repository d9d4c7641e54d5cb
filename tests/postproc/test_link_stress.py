"""The stress routes (trackchain.postproc.link_stress) on a free beam, against closed forms
and exact solutions: the full-FE reference under a step load against each mode's closed-form
step response summed over every mode; a slow ramp tending to the inertia-relief static
solution; the reference's projection on ten modes equal to the modal route's coordinates
when only those modes are loaded; the corrected route converging in the mode count where the
paper's modal route does not; refusals before any work."""

import numpy as np
import pytest
import scipy.linalg

from tests.fe_link.test_quasi_static import BEAM_SETS, beam_fe
from trackchain.fe_link.quasi_static import static_responses
from trackchain.fe_link.stress import von_mises
from trackchain.params import ParameterError
from trackchain.postproc import link_stress as ls

N_COMPONENTS = 6 * len(BEAM_SETS) + 9
TIP_FY, TIP_MX = 1, 3  # component columns: tip force y, tip moment x (torsion)


@pytest.fixture(scope="module")
def beam():
    return beam_fe()


@pytest.fixture(scope="module")
def full(beam):
    return ls.all_modes_model(beam, BEAM_SETS)


@pytest.fixture(scope="module")
def model(beam):
    return ls.stress_model(beam, 80, BEAM_SETS)


def loads(t, shape):
    c = np.zeros((len(t), N_COMPONENTS))
    c[:, TIP_FY], c[:, TIP_MX] = 1e3 * shape, 50.0 * shape
    return c


def smooth_rise(t, rise_time):
    """0 to 1 over ``rise_time`` by a half cosine, then 1 (no kink to excite high modes)."""
    return np.where(t < rise_time, 0.5 * (1 - np.cos(np.pi * t / rise_time)), 1.0)


def step_response(t, w, z, q):
    """Closed-form response of a damped oscillator to a step load q from t = 0."""
    wd = w * np.sqrt(1 - z**2)
    return q / w**2 * (1 - np.exp(-z * w * t) * (np.cos(wd * t) + z / np.sqrt(1 - z**2)
                                                 * np.sin(wd * t)))


def history(h, fe):
    return h.at(range(fe.mesh.n_elements))


def test_all_modes_model_is_complete(beam, full):
    """Every elastic mode: 3n - 6 of them, mass-normalised, the six rigid modes set apart."""
    assert full.n_modes == beam.K.shape[0] - 6
    np.testing.assert_allclose(full.shapes.T @ (beam.M @ full.shapes), np.eye(full.n_modes),
                               atol=1e-8)


def test_reference_step_load_is_the_closed_form(beam, full):
    T1 = 2 * np.pi / full.omega[0]
    dt = T1 / 20
    t = np.arange(0, 5 * T1, dt)
    c = loads(t, np.ones(len(t)))  # held from t = 0 on
    exact = np.einsum("tk,kei->tei", step_response(t[:, None], full.omega, full.zeta,
                                                   c[0] @ full.W.T), full.stress_modes)
    ref = history(ls.route_stress(full, "corrected", c, dt, "held"), beam)
    np.testing.assert_allclose(ref, exact, atol=1e-9 * np.abs(exact).max())


def test_slow_ramp_tends_to_the_inertia_relief_static_response(beam, full):
    """A load ramped over T_r: the dynamic deviation from the quasi-static stress falls as
    1 / (omega_1 T_r) (a ramp's particular solution lags by 1 / omega)."""
    T1 = 2 * np.pi / full.omega[0]
    dev = []
    for periods in (10, 40):
        dt = T1 / 20
        t = np.arange(0, periods * T1, dt)
        c = loads(t, t / t[-1])
        ref = history(ls.route_stress(full, "corrected", c, dt, "linear"), beam)
        qs = history(ls.route_stress(full, "quasi_static", c, dt), beam)
        dev.append(np.abs(ref - qs).max() / np.abs(qs).max())
        assert dev[-1] < 1.5 / (2 * np.pi * periods)
    assert dev[1] < dev[0] / 3


def test_projection_on_ten_modes_equals_the_modal_route(beam):
    """Loads in the span of M phi_1..10 (dense modes): the reference (60 modes and the
    static rest) projected on the first ten modes, Phi^T M u, equals the modal route's P."""
    lam, V = scipy.linalg.eigh(beam.K.toarray(), beam.M.toarray())
    basis = static_responses(beam, beam.M @ V[:, 6:16], tuple(f"mode{k}" for k in range(10)))
    m = ls.stress_model(beam, 60, basis=basis)
    T1 = 2 * np.pi / m.omega[0]
    dt = T1 / 30
    t = np.arange(0, 8 * T1, dt)
    rng = np.random.default_rng(1)
    c = np.sin(np.outer(t, rng.uniform(0.2, 2.0, 10) * m.omega[0]) + rng.uniform(0, 6, 10))
    u = ls.route_stress(m, "corrected", c, dt, "linear", field="displacement")
    u = u.at(range(beam.mesh.n_nodes)).reshape(len(t), -1)
    proj = u @ (beam.M @ m.shapes[:, :10])
    P, _ = ls.modal_response(m, c, dt, "linear", n=10)
    np.testing.assert_allclose(proj, P, atol=1e-6 * np.abs(P).max())
    assert np.abs(c @ m.W[10:].T).max() < 1e-9 * np.abs(c @ m.W[:10].T).max()


def test_corrected_route_converges_where_the_modal_route_does_not(beam, full, model):
    """A load rising smoothly over two periods of mode 1: the corrected route's error
    against the reference falls with the mode count (3.5e-4 with 5 modes to 8e-6 with 80);
    the paper's route misses the stress at the load's introduction (36 % with 80 modes)."""
    T1 = 2 * np.pi / full.omega[0]
    dt = T1 / 50
    t = np.arange(0, 6 * T1, dt)
    c = loads(t, smooth_rise(t, 2 * T1))
    ref = history(ls.route_stress(full, "corrected", c, dt, "linear"), beam)
    scale = np.abs(ref).max()
    err = {r: [np.abs(history(ls.route_stress(model, r, c, dt, "linear", n=n), beam)
                      - ref).max() / scale for n in (5, 10, 20, 40, 80)]
           for r in ("corrected", "modal")}
    assert max(err["corrected"]) < 1e-3 and err["corrected"][-1] < err["corrected"][0] / 10
    assert np.all(np.diff(err["corrected"]) <= 0)
    assert min(err["modal"]) > 0.2
    peaks = ls.route_stress(model, "corrected", c, dt, "linear", n=40).peaks()
    vm = von_mises(ref).max(0)
    assert ls.relative_change(peaks, vm) < 1e-3


def test_mode_convergence_study(beam, full):
    T1 = 2 * np.pi / full.omega[0]
    dt = T1 / 50
    t = np.arange(0, 4 * T1, dt)
    c = loads(t, smooth_rise(t, 2 * T1))
    static = von_mises(full.basis.stresses[TIP_FY])  # the most and the median stressed
    named = {"max": int(np.argmax(static)), "median": int(np.argsort(static)[len(static) // 2])}
    out = ls.mode_convergence(beam, c, dt, named, counts=(10, 20, 40), load="linear",
                              sets=BEAM_SETS)
    assert out["counts"] == [10, 20, 40] and len(out["all_max_change"]) == 2
    # measured: 7e-5 and 3e-4 over the elements (not monotone: mode 21-40's share)
    assert max(out["all_max_change"]) < 1e-3 and max(out["named_max_change"]) < 1e-3


def test_stress_model_refuses_what_would_not_fit(beam, monkeypatch):
    monkeypatch.setattr(ls, "available_memory_bytes", lambda: 10**6)
    with pytest.raises(ParameterError, match="mesh 'beam'.*GiB"):
        ls.stress_model(beam, 10, BEAM_SETS)
    with pytest.raises(ParameterError, match="mesh 'beam'.*GiB"):
        ls.all_modes_model(beam, BEAM_SETS)
    with pytest.raises(ParameterError, match="mesh 'beam'.*GiB"):
        ls.check_reference(beam, 1000)


def test_refusals(beam, monkeypatch):
    for bad in (0, ls.MAX_STRESS_MODES + 1, True, 2.5):
        with pytest.raises(ParameterError, match="modes"):
            ls.stress_model(beam, bad, BEAM_SETS)
    monkeypatch.setattr(ls, "DENSE_REFERENCE_DOFS", 100)
    with pytest.raises(ParameterError, match="dense eigensolution"):
        ls.all_modes_model(beam, BEAM_SETS)
    with pytest.raises(ValueError, match="route"):
        ls.route_stress(ls.stress_model(beam, 2, BEAM_SETS), "static", np.zeros((3, 21)), 1.0)
