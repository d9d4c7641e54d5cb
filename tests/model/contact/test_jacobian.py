"""The implicit contact coupling (``simulation.contact_coupling = "implicit"``).

References:
- the contact forces themselves, differentiated link by link (central differences of
  ``ContactModel.evaluate`` with one link moved at a time): the one-call Jacobians with every
  link moved at once hold the same blocks, and the compiled ones equal numpy's;
- the generalized force Q = [f, G^T tau] of each link differentiated in its Exudyn
  coordinates (position, Euler parameters): K = -dQ/dq and D = -dQ/dq_t;
- the kernel's own wheel loads, rebuilt from the links' forces and the wheels they are
  assigned to; momentum: the wheels' reaction changes balance the links' force changes;
- the vehicle: every link's Newton-Euler balance with the recorded (linearised) forces, the
  lagged coupling's path at a fine step, and the impact peaks at twice the step, which the
  lagged coupling inflates.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.model.contact.test_kernel import everything_at_once
from trackchain.errors import ParameterError
from trackchain.kinematics import G_global, omega_global, rotation_from_ep
from trackchain.model.contact import jacobian as cj
from trackchain.model.contact.forces import ContactModel
from trackchain.model.contact.states import BodyStates
from trackchain.model.coupling import Runner
from trackchain.model.simulate import run
from trackchain.params import load_params, with_changes
from trackchain.postproc.equilibrium import link_reactions, newton_euler_residual
from trackchain.topology import CONTACT_KINDS as KINDS

P = load_params()
SEEDS = st.integers(0, 2**32 - 1)


@pytest.fixture(scope="module")
def setup():
    """The numpy and the numba model, the initial link and wheel states, the runner."""
    r = Runner(P, backend="numpy")
    numba = ContactModel(P, r.veh.link_props, r.veh.layout, backend="numba")
    s = r.body_states()
    return r.contact, numba, s.take(r.rows_links), s.take(r.rows_wheels), r


def _one_link(links: BodyStates, i: int, direction: int, eps: float) -> BodyStates:
    """``links`` with link i alone moved by eps in ``direction`` (as cj.perturbed)."""
    moved = cj.perturbed(links, direction, eps)
    out = [a.copy() for a in (links.R, links.A, links.v, links.w)]
    for a, b in zip(out, (moved.R, moved.A, moved.v, moved.w)):
        a[i] = b[i]
    return BodyStates(*out)


def _sharing_a_rim(cf, wheels: BodyStates, model: ContactModel) -> np.ndarray:
    """The links (indices) touching an idler, roller or carrier another link also touches."""
    of = cj.wheel_of_contact(cf, wheels.R, model.wheel_kind, model.n)
    rails = [KINDS.index(k) for k in ("idler", "rollers", "carrier")]
    w = of[rails]
    shared = [x for x in np.unique(w[w >= 0]) if len(np.flatnonzero((w == x).any(0))) > 1]
    return np.flatnonzero(np.isin(w, shared).any(0))


def test_links_on_one_rim_share_its_regularisation(setup):
    """The exception above exists (so the filter there is needed): in seed 3511's state,
    moving link 38 alone changes its carrier force otherwise than moving every link."""
    model, _, links, wheels, _ = setup
    L, W = everything_at_once(np.random.default_rng(3511), links, wheels, model)
    base = model.evaluate(L, W, P.simulation.dt)
    assert 38 in _sharing_a_rim(base, W, model)
    k, e = KINDS.index("carrier"), cj.EPS[1]
    every = model.evaluate(cj.perturbed(L, 5, e), W, P.simulation.dt).per_kind[k, 38]
    alone = model.evaluate(_one_link(L, 38, 5, e), W, P.simulation.dt).per_kind[k, 38]
    f0 = base.per_kind[k, 38]
    slope = np.abs(alone - f0).max() / e  # N/rad, its own derivative
    assert np.abs(every - alone).max() / e > 1e-2 * slope


@settings(max_examples=5, deadline=None)
@given(seed=SEEDS)
def test_all_links_at_once_is_link_by_link(setup, seed):
    """A link's forces depend on its own state only: the one-call forward differences equal
    those of each link moved alone (round-off), and central differences to the differences'
    own error. The one exception is left out: a wheel's friction regularisation grows with
    the sum of the normal forces on its rim (contact.py ``_rails``), so links pressing on the
    same idler, roller or carrier share it (found by hypothesis on 2026-12-20, seed 3511:
    links 37 and 38 on the carrier)."""
    model, _, links, wheels, _ = setup
    rng = np.random.default_rng(seed)
    L, W = everything_at_once(rng, links, wheels, model)
    base = model.evaluate(L, W, P.simulation.dt)
    J = cj.link_jacobians(lambda x: model.evaluate(x, W, P.simulation.dt), L, base).per_kind
    active = np.flatnonzero(np.any(base.link_force != 0, 1))
    active = np.setdiff1d(active, _sharing_a_rim(base, W, model))
    assert len(active) > 20
    for i in rng.choice(active, 4, replace=False):
        for d in range(12):
            e = cj.EPS[d // 3]
            one = model.evaluate(_one_link(L, i, d, e), W, P.simulation.dt)
            fd = np.concatenate([(one.per_kind[:, i] - base.per_kind[:, i]),
                                 (one.moments[:, i] - base.moments[:, i])], -1) / e
            scale = np.abs(J[:, i, :, d]).max() + 1.0
            np.testing.assert_allclose(J[:, i, :, d], fd, rtol=0, atol=1e-6 * scale)
            back = model.evaluate(_one_link(L, i, d, -e), W, P.simulation.dt)
            central = np.concatenate([(one.per_kind[:, i] - back.per_kind[:, i]),
                                      (one.moments[:, i] - back.moments[:, i])], -1) / (2 * e)
            np.testing.assert_allclose(J[:, i, :, d], central, rtol=0, atol=2e-2 * scale)


@settings(max_examples=8, deadline=None)
@given(seed=SEEDS)
def test_compiled_jacobians_equal_numpy(setup, seed):
    model, numba, links, wheels, _ = setup
    L, W = everything_at_once(np.random.default_rng(seed), links, wheels, model)
    a = model.jacobians(L, W, P.simulation.dt, model.evaluate(L, W, P.simulation.dt)).per_kind
    b = numba.jacobians(L, W, P.simulation.dt, numba.evaluate(L, W, P.simulation.dt)).per_kind
    assert np.abs(a).max() > 1e6  # N/m: contact stiffness
    # forward differences amplify the backends' round-off (1e-13 of the forces) by 1/eps
    np.testing.assert_allclose(b, a, rtol=0, atol=1e-6 * np.abs(a).max())


def _generalized_force(model, q: np.ndarray, qt: np.ndarray, W: BodyStates) -> np.ndarray:
    """Q (n, 7) = [f, G^T tau] of each link's contact from its Exudyn coordinates."""
    ep = q[:, 3:]
    L = BodyStates(q[:, :3], rotation_from_ep(ep), qt[:, :3], omega_global(ep, qt[:, 3:]))
    cf = model.evaluate(L, W, P.simulation.dt)
    G = G_global(ep)
    return np.concatenate([cf.link_force, (np.swapaxes(G, 1, 2) @ cf.link_torque[:, :, None])[
        ..., 0]], 1), cf


@settings(max_examples=4, deadline=None)
@given(seed=SEEDS)
def test_blocks_are_minus_the_derivative_in_exudyn_coordinates(setup, seed):
    """K = -dQ/dq, D = -dQ/dq_t by central differences in the 7 coordinates of each link (the
    bodies at rest, so that dG/dq q_t = 0; the left-out tau dG^T/dq term is bounded by
    2 |tau|)."""
    model, _, links, wheels, r = setup
    rng = np.random.default_rng(seed)
    L, W = everything_at_once(rng, links, wheels, model, still=True)
    q = np.empty((len(L.R), 7))
    q[:, :3] = L.R
    from scipy.spatial.transform import Rotation

    xyzw = Rotation.from_matrix(L.A).as_quat()
    q[:, 3], q[:, 4:] = xyzw[:, 3], xyzw[:, :3]  # Euler parameters (e0, e1, e2, e3)
    qt = np.zeros_like(q)
    Q0, cf = _generalized_force(model, q, qt, W)
    np.testing.assert_allclose(rotation_from_ep(q[:, 3:]), L.A, atol=1e-12)
    jac = model.jacobians(L, W, P.simulation.dt, cf)
    K, D = cj.generalized_blocks(jac.total, q[:, 3:])
    active = np.flatnonzero(np.any(cf.link_force != 0, 1))
    tau = np.abs(cf.link_torque).max()
    for name, M, which, eps in (("K", K, 0, 1e-8), ("D", D, 1, 1e-6)):
        for c in range(7):
            x = [q.copy(), qt.copy()]
            y = [q.copy(), qt.copy()]
            x[which][:, c] += eps
            y[which][:, c] -= eps
            dQ = (_generalized_force(model, *x, W)[0] - _generalized_force(model, *y, W)[0]) / (
                2 * eps)
            scale = np.abs(M[active]).max()
            np.testing.assert_allclose(-M[active, :, c], dQ[active], rtol=0,
                                       atol=1e-3 * scale + (4 * tau if which == 0 else 0),
                                       err_msg=f"{name}, coordinate {c}")


@pytest.fixture(scope="module")
def driving():
    """The contact model and the states of the last step of 0.3 s of the forward run (the
    chains driven, every kind of wheel engaged)."""
    r = Runner(with_changes(P, simulation__record_links=""))
    seen = []
    evaluate = r.contact.evaluate

    def keep(links, wheels, dt=0.0):
        seen[:] = [(links, wheels, dt)]
        return evaluate(links, wheels, dt)

    r.contact.evaluate = keep
    assert run(r.params, t_end=0.3, progress=False, runner=r).completed
    r.contact.evaluate = evaluate
    return r.contact, *seen[0]


def test_wheel_assignment_rebuilds_the_wheel_loads(driving):
    """Minus the sum over the links assigned to a wheel of their forces, and of their
    moments about its centre, is the kernel's own load on that wheel (while the vehicle
    drives; a link pressed on two wheels of one kind at once would be given the nearer)."""
    model, L, W, dt = driving
    cf = model.evaluate(L, W, dt)
    of = cj.wheel_of_contact(cf, W.R, model.wheel_kind, model.n)
    assert np.all(of[KINDS.index("ground")] == -1)
    for kind in ("sprocket", "rollers", "idler"):  # (the carrier: off the top run at 0.3 s)
        assert (of[KINDS.index(kind)] >= 0).sum() >= 2, kind
    f_w, m_w = np.zeros_like(W.R), np.zeros_like(W.R)
    k, i = np.nonzero(of >= 0)
    np.add.at(f_w, of[k, i], -cf.per_kind[k, i])
    np.add.at(m_w, of[k, i], -(np.cross(cf.link_R[i] - W.R[of[k, i]], cf.per_kind[k, i])
                               + cf.moments[k, i]))
    assert np.abs(cf.wheel_force).max() > 1e3
    np.testing.assert_allclose(f_w, cf.wheel_force, rtol=0,
                               atol=1e-9 * np.abs(cf.wheel_force).max())
    np.testing.assert_allclose(m_w, cf.wheel_torque, rtol=0,
                               atol=1e-9 * np.abs(cf.wheel_torque).max())


@pytest.mark.parametrize("compiled", [False, True])
def test_wheel_reactions_conserve_momentum(setup, compiled):
    """The links' force change (wheel kinds) plus the wheels' reaction change is zero, and so
    is the change of their moment about the origin (to first order in the motion)."""
    model, _, links, wheels, r = setup
    rng = np.random.default_rng(7)
    L, W = everything_at_once(rng, links, wheels, model)
    cf = model.evaluate(L, W, P.simulation.dt)
    jac = model.jacobians(L, W, P.simulation.dt, cf)
    q = np.concatenate([L.R, np.tile([1.0, 0, 0, 0], (len(L.R), 1))], 1)
    qt = np.zeros_like(q)
    *_, lin = cj.linearise(cf, jac, q, qt, np.zeros_like(q), W.R, model.wheel_kind, model.n,
                           compiled=compiled)
    dq = rng.normal(size=q.shape) * 1e-6
    dqt = rng.normal(size=q.shape) * 1e-4
    new, f_w, m_w = cj.settle(lin, q + dq, qt + dqt, compiled=compiled)
    wheel_kinds = np.array([k != KINDS.index("ground") for k in range(len(KINDS))])
    df = (new.per_kind - cf.per_kind)[wheel_kinds]
    dm = (new.moments - cf.moments)[wheel_kinds]
    assert np.abs(df).max() > 1.0
    np.testing.assert_allclose(df.sum((0, 1)) + f_w.sum(0), 0, atol=1e-9 * np.abs(df).max())
    R = cf.link_R
    links_m = (np.cross(R, df) + dm + np.cross(dq[:, :3], cf.per_kind[wheel_kinds])).sum((0, 1))
    wheels_m = (np.cross(W.R, f_w) + m_w).sum(0)
    np.testing.assert_allclose(links_m + wheels_m, 0, atol=1e-9 * np.abs(df).max() * 10)


@settings(max_examples=5, deadline=None)
@given(seed=SEEDS)
def test_compiled_linearisation_equals_numpy(setup, seed):
    model, _, links, wheels, r = setup
    rng = np.random.default_rng(seed)
    L, W = everything_at_once(rng, links, wheels, model)
    cf = model.evaluate(L, W, P.simulation.dt)
    jac = model.jacobians(L, W, P.simulation.dt, cf)
    n = len(L.R)
    q = np.concatenate([L.R, rng.normal(size=(n, 4))], 1)
    qt = rng.normal(size=(n, 7))
    q_ref = rng.normal(size=(n, 7))
    a = cj.linearise(cf, jac, q, qt, q_ref, W.R, model.wheel_kind, model.n, compiled=False)
    b = cj.linearise(cf, jac, q, qt, q_ref, W.R, model.wheel_kind, model.n, compiled=True)
    for x, y in zip(a[:3], b[:3]):
        np.testing.assert_allclose(y, x, rtol=0, atol=1e-12 * np.abs(x).max())
    np.testing.assert_allclose(b[3].G, a[3].G, atol=1e-14)
    np.testing.assert_array_equal(b[3].wheel_of, a[3].wheel_of)
    dq, dqt = rng.normal(size=q.shape) * 1e-6, rng.normal(size=q.shape) * 1e-4
    sa = cj.settle(a[3], q + dq, qt + dqt, compiled=False)
    sb = cj.settle(b[3], q + dq, qt + dqt, compiled=True)
    for x, y in ((sa[0].per_kind, sb[0].per_kind), (sa[0].moments, sb[0].moments),
                 (sa[1], sb[1]), (sa[2], sb[2])):
        np.testing.assert_allclose(y, x, rtol=0, atol=1e-10 * (np.abs(x).max() + 1))


def test_coupling_is_validated():
    with pytest.raises(ParameterError, match="simulation.contact_coupling = 'explicit'"):
        with_changes(P, simulation__contact_coupling="explicit")
    with pytest.raises(ParameterError, match="must be 'lagged' with links.model = 'ffrf'"):
        with_changes(P, simulation__contact_coupling="implicit", links__model="ffrf",
                     links__flexible="50")


# ---------------------------------------------------------------------------------------
# the vehicle
# ---------------------------------------------------------------------------------------
def _implicit(dt: float, **changes):
    return with_changes(P, simulation__contact_coupling="implicit", simulation__dt=dt,
                        **changes)


def test_recorded_forces_balance_every_link():
    """Every link's Newton-Euler balance with the recorded contact forces, which for the
    implicit coupling are the linearised forces at each step's end (Runner.settle_applied):
    the same bound as the lagged coupling's (tests/postproc/test_equilibrium.py)."""
    p = _implicit(5e-4, simulation__output_dt=5e-4)
    rec = run(p, t_end=0.05, progress=False).record
    assert rec.info.completed
    rx = link_reactions(rec)
    r_f, r_m = newton_euler_residual(rec, rx)
    peak = max(np.abs(rx.rear_force).max(), np.abs(rx.front_force).max())
    assert peak > 1e3
    assert np.abs(r_f[1:]).max() < 1e-6 * peak
    assert np.abs(r_m[1:]).max() < 1e-6 * peak * 0.2


@pytest.fixture(scope="module")
def window():
    """0.2 s of the forward run (the drive starts at 0.1 s): lagged and implicit at
    h = 2.5e-4 s and 5e-4 s."""
    base = with_changes(P, simulation__record_links="")
    out = {}
    for coupling in ("lagged", "implicit"):
        for dt in (2.5e-4, 5e-4):
            p = with_changes(base, simulation__contact_coupling=coupling)
            out[coupling, dt] = run(p, t_end=0.2, dt=dt, progress=False).record
    return out


def test_implicit_follows_the_lagged_path_at_the_default_step(window):
    """Both couplings solve the same equations: link 50's path agrees within 0.2 mm over
    0.2 s at h = 2.5e-4 s (measured 0.06 mm; the implicit coupling without the wheels'
    reactions to the links' correction drifted 1.2 mm, its chassis 11 % faster)."""
    a, b = window["lagged", 2.5e-4], window["implicit", 2.5e-4]
    assert a.info.completed and b.info.completed
    row = a.body_row(P.track.reference_link)
    d = np.abs(a.bodies.position[:, row] - b.bodies.position[:, row]).max()
    assert d < 2e-4, d
    ch = a.body_row(2)
    va, vb = a.bodies.velocity[-1, ch, 0], b.bodies.velocity[-1, ch, 0]
    assert va > 0.05 and abs(vb / va - 1) < 0.05


def _median_peaks(rec) -> dict:
    pk = rec.contact.force_peak.max(axis=0)
    return {k: float(np.median(pk[j][pk[j] > 0])) for j, k in enumerate(rec.kinds)
            if (pk[j] > 0).any()}


def test_implicit_keeps_the_impact_peaks_at_twice_the_step(window):
    """At h = 5e-4 s the lagged coupling inflates the rollers' and the road's median impact
    peaks (measured 3x over this window); the implicit coupling keeps them within 15 % of
    the lagged run at 2.5e-4 s."""
    ref = _median_peaks(window["lagged", 2.5e-4])
    lag = _median_peaks(window["lagged", 5e-4])
    imp = _median_peaks(window["implicit", 5e-4])
    for kind in ("rollers", "ground"):
        assert lag[kind] > 1.5 * ref[kind], (kind, lag[kind], ref[kind])
        assert abs(imp[kind] / ref[kind] - 1) < 0.15, (kind, imp[kind], ref[kind])
