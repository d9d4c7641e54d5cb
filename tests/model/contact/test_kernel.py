"""The compiled contact kernel (backend "numba") computes the numpy model's forces.

Reference: ``ContactModel.evaluate`` with backend "numpy" on the built vehicle's states,
perturbed into contact in many ways (drawn by hypothesis from seeds): links pressed into the
road, wheels pressed onto the rails (surface and edge contact, tilted axles), bushings pushed
into the seat and the flanks of their tooth gaps, chains shifted beyond the side stops'
clearance, the bump case's road, slip below and above the regularisation speed, dt = 0 and a
step's dt (the friction's regularisation floor). Every field of ``ContactForces`` agrees to
1e-9 of the largest force (moments: of the largest moment); a short run gives the same chassis
path with either backend.
"""

import copy

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trackchain.model.contact.forces import BACKENDS, ContactModel
from trackchain.model.contact.laws import tooth_gap
from trackchain.model.contact.states import BodyStates
from trackchain.model.coupling import Runner
from trackchain.model.simulate import run
from trackchain.params import load_params
from trackchain.road import bump_profile
from trackchain.topology import CHASSIS
from trackchain.topology import CONTACT_KINDS as KINDS

P = load_params()
RTOL = 1e-9  # of the largest force (moment) of the evaluation
FORCES = ("per_kind", "link_force", "wheel_force")
MOMENTS = ("moments", "link_torque", "wheel_torque")
DTS = st.sampled_from([0.0, P.simulation.dt])
SEEDS = st.integers(0, 2**32 - 1)
EXAMPLES = settings(max_examples=30, deadline=None)


@pytest.fixture(scope="module")
def setup():
    """The numpy model, the same model with backend numba, the initial link and wheel
    states."""
    r = Runner(P, backend="numpy")
    numba = ContactModel(P, r.veh.link_props, r.veh.layout, backend="numba")
    s = r.body_states()
    return r.contact, numba, s.take(r.rows_links), s.take(r.rows_wheels)


def assert_same(reference: ContactModel, model: ContactModel, links: BodyStates,
                wheels: BodyStates, dt: float):
    """Both models' forces for these states agree; returns the reference's."""
    a = reference.evaluate(links, wheels, dt)
    b = model.evaluate(links, wheels, dt)
    f_scale = np.abs(a.per_kind).max()
    m_scale = max(np.abs(a.moments).max(), np.abs(a.wheel_torque).max())
    for names, scale in ((FORCES, f_scale), (MOMENTS, m_scale)):
        for name in names:
            x, y = getattr(a, name), getattr(b, name)
            assert x.shape == y.shape, name
            assert np.all(np.isfinite(y)), name
            err = np.abs(x - y).max()
            assert err <= RTOL * scale, (name, err, scale)
    assert b.link_R is links.R
    # where the forces act: each grouser point's force, each rail's contact sums (fn, fn x,
    # fn x^2 with x < 0.12 m, the force)
    scale_x = np.array([1.0, 0.12, 0.12**2, 1.0, 1.0, 1.0])
    assert np.abs(a.ground_points - b.ground_points).max() <= RTOL * f_scale
    assert np.all(np.abs(a.rail_contacts - b.rail_contacts) <= RTOL * f_scale * scale_x)
    assert_where_they_act(reference, a, links)
    return a


def assert_where_they_act(model: ContactModel, cf, links: BodyStates) -> None:
    """The grouser points' forces sum to the ground's force, and their moments about the
    centres of mass to its moment; the rails' forces sum to the idler's, rollers' and
    carrier's; where each of a link's rails holds at most one contact (fn x^2 fn = (fn x)^2),
    those forces at (x, rail_top, rail_z) give those kinds' moments: the contact model's own
    points."""
    k = {name: KINDS.index(name) for name in KINDS}
    scale = max(np.abs(cf.per_kind).max(), 1.0)
    arms = np.einsum("lij,pj->lpi", links.A, model.ground_pts)  # (2n, 9, 3) global
    assert np.allclose(cf.ground_points.sum(1), cf.per_kind[k["ground"]], rtol=0,
                       atol=1e-12 * scale)
    assert np.allclose(np.cross(arms, cf.ground_points).sum(1), cf.moments[k["ground"]],
                       rtol=0, atol=1e-12 * scale)
    wheels = [k["rollers"], k["carrier"], k["idler"]]
    F = cf.rail_contacts[..., 3:]
    assert np.allclose(F.sum(1), cf.per_kind[wheels].sum(0), rtol=0, atol=1e-12 * scale)
    fn, fnx, fnxx = (cf.rail_contacts[..., c] for c in range(3))
    single = np.all(np.abs(fnxx * fn - fnx**2) <= 1e-9 * np.maximum(fnx**2, 1e-12), 1)
    x = np.divide(fnx, fn, out=np.zeros_like(fn), where=fn != 0)
    p = np.stack([x, np.full_like(x, model.rail_top), np.broadcast_to(model.rail_z, x.shape)],
                 -1) - model.com  # (2n, 2, 3) CoM -> contact, link frame
    M = np.cross(np.einsum("lij,lrj->lri", links.A, p), F).sum(1)
    assert np.allclose(M[single], cf.moments[wheels].sum(0)[single], rtol=0,
                       atol=1e-9 * scale)


def _rotations(rng, n: int, angle: float) -> np.ndarray:
    """n rotation matrices about random axes by up to ``angle`` rad (Rodrigues)."""
    th = rng.normal(size=(n, 3))
    th *= (rng.uniform(0, angle, n) / np.linalg.norm(th, axis=1))[:, None]
    a = np.linalg.norm(th, axis=1)[:, None, None]
    k = th / np.maximum(a[:, :, 0], 1e-300)
    K = np.zeros((n, 3, 3))
    K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -k[:, 2], k[:, 1], -k[:, 0]
    K -= np.swapaxes(K, 1, 2)
    return np.eye(3) + np.sin(a) * K + (1 - np.cos(a)) * K @ K


def _velocities(rng, n: int, low: float = 1e-4, high: float = 1.0) -> np.ndarray:
    """Random directions, speeds log-uniform in [low, high] m/s: slip below and above the
    regularisation speed (0.01 m/s)."""
    d = rng.normal(size=(n, 3))
    return d / np.linalg.norm(d, axis=1)[:, None] * np.exp(
        rng.uniform(np.log(low), np.log(high), n))[:, None]


def _moving(rng, s: BodyStates, w_scale: float) -> BodyStates:
    """s with random velocities and angular velocities."""
    n = len(s.R)
    return BodyStates(s.R, s.A, _velocities(rng, n), rng.normal(size=(n, 3)) * w_scale)


def _pressed_wheels(rng, links: BodyStates, wheels: BodyStates, depth: float,
                    model: ContactModel) -> BodyStates:
    """Every wheel but the sprockets moved by 0.5-1 ``depth`` m towards its nearest link,
    its axle tilted by up to 2 mrad."""
    R, A = wheels.R.copy(), wheels.A.copy()
    ns = model.n_side
    for j in range(len(R)):
        if j % ns == 0:
            continue
        d = links.R - R[j]
        k = np.argmin(np.linalg.norm(d, axis=1))
        R[j] += rng.uniform(0.5, 1.0) * depth * d[k] / np.linalg.norm(d[k])
    A = _rotations(rng, len(R), 2e-3) @ A
    return BodyStates(R, A, wheels.v, wheels.w)


def _active(cf, kind: str) -> bool:
    return bool(np.abs(cf.per_kind[KINDS.index(kind)]).max() > 0)


# ---------------------------------------------------------------------------------------
def test_backends_and_refused_backend(setup):
    assert BACKENDS == ("numpy", "numba")
    numpy_model, numba_model, links, wheels = setup
    assert numpy_model.backend == "numpy" and numba_model.backend == "numba"
    with pytest.raises(ValueError) as err:
        ContactModel(P, None, None, backend="cuda")  # refused before anything is built
    for word in ("'cuda'", "numpy", "numba"):
        assert word in str(err.value)
    # the initial layout (touching without overlap): the same (near-zero) forces
    assert_same(numpy_model, numba_model, links, wheels, 0.0)


@EXAMPLES
@given(seed=SEEDS, dt=DTS)
def test_ground_pressed_and_sliding(setup, seed, dt):
    """Links pressed 0-3 mm into the road, turned by up to 2 mrad, sliding and spinning."""
    numpy_model, numba_model, links, wheels = setup
    rng = np.random.default_rng(seed)
    n = len(links.R)
    R = links.R - np.outer(rng.uniform(0, 3e-3, n), [0, 1, 0])
    L = _moving(rng, BodyStates(R, _rotations(rng, n, 2e-3) @ links.A, links.v, links.w), 0.5)
    cf = assert_same(numpy_model, numba_model, L, wheels, dt)
    assert _active(cf, "ground")


@EXAMPLES
@given(seed=SEEDS, dt=DTS, depth=st.floats(1e-5, 2e-3))
def test_wheels_pressed_onto_the_rails(setup, seed, dt, depth):
    """Idler, rollers and carrier moved towards their links (surface and edge contacts on
    both rails, tilted axles), everything moving; the side stops of the pairs."""
    numpy_model, numba_model, links, wheels = setup
    rng = np.random.default_rng(seed)
    W = _moving(rng, _pressed_wheels(rng, links, wheels, depth, numpy_model), 5.0)
    L = _moving(rng, links, 0.5)
    cf = assert_same(numpy_model, numba_model, L, W, dt)
    if depth > 5e-4:  # pressed harder than the dampers can pull off
        for kind in ("rollers", "carrier", "idler"):
            assert _active(cf, kind), kind


def _ground_run_links(links: BodyStates, n: int) -> np.ndarray:
    """Right-chain links on the flat ground run."""
    flat = np.nonzero(np.abs(links.R[:n, 1] - links.R[:n, 1].min()) < 1e-9)[0]
    assert len(flat) >= 10
    return flat


@EXAMPLES
@given(seed=SEEDS, dt=DTS, beyond=st.floats(1e-4, 0.06), depth=st.floats(1e-6, 1.5e-3),
       end=st.sampled_from([-1.0, 1.0]), tilt=st.floats(0.0, 0.02))
def test_roller_on_a_rail_end(setup, seed, dt, beyond, depth, end, tilt):
    """A roller's centre beyond the rail end of a ground-run link (edge contact, on the
    neighbour too), its axle tilted: the rails' planes meet it at different heights."""
    numpy_model, numba_model, links, wheels = setup
    rng = np.random.default_rng(seed)
    k = rng.choice(_ground_run_links(links, numpy_model.n))
    A = links.A[k]
    origin = links.R[k] - A @ numpy_model.com
    radius = P.rollers.radius
    x = end * (numpy_model.rail_half + beyond)
    y = np.sqrt(max(radius**2 - beyond**2, 0.0)) - depth
    R, WA = wheels.R.copy(), wheels.A.copy()
    R[:, 1] += 0.5  # every wheel clear of the chains, but this roller
    j = 2 + rng.integers(P.rollers.count)
    R[j] = origin + A @ np.array([x, numpy_model.rail_top + max(y, 1e-4), 0.0])
    WA[j] = _rotations(rng, 1, tilt)[0] @ A
    W = _moving(rng, BodyStates(R, WA, wheels.v, wheels.w), 5.0)
    cf = assert_same(numpy_model, numba_model, _moving(rng, links, 0.5), W, dt)
    # pressed harder than the dampers can pull off (5e7 N/m x 0.8 mm > 5e3 N s/m x 2.5 m/s);
    # the tilt moves the rails' meeting points by up to rail_center_z * tilt
    if depth > 1e-3 and 1.01 * P.link.geometry.rail_center_z * tilt < depth - 1e-3:
        assert np.abs(cf.per_kind[KINDS.index("rollers"), k]).max() > 0


def _sprocket_links(model: ContactModel, links: BodyStates, wheels: BodyStates):
    """Links whose bushing sits in a gap of its side's sprocket: their indices, the
    sprockets' (per link) rotation and the bushings' centres in the sprocket frame."""
    n, ns = model.n, model.n_side
    side = np.arange(2 * n) // n
    S = wheels.A[side * ns]
    b = links.R + links.A @ (model.pin_rear - model.com) - wheels.R[side * ns]
    u = np.einsum("lij,li->lj", S, b)
    on = np.abs(np.hypot(u[:, 0], u[:, 1]) - model.R_sprocket) < 1e-6
    assert on.sum() >= 8
    return np.nonzero(on)[0], S, u


@EXAMPLES
@given(seed=SEEDS, dt=DTS, offset=st.floats(0.0, 4e-3), turn=st.floats(-0.03, 0.03))
def test_bushings_in_their_tooth_gaps(setup, seed, dt, offset, turn):
    """The bushings on the sprockets moved up to ``offset`` in random directions of the
    sprocket plane, the sprockets turned by ``turn`` rad: seat and flank contacts."""
    numpy_model, numba_model, links, wheels = setup
    rng = np.random.default_rng(seed)
    idx, S, _ = _sprocket_links(numpy_model, links, wheels)
    R = links.R.copy()
    phi = rng.uniform(0, 2 * np.pi, len(idx))
    d = rng.uniform(0, offset, len(idx))[:, None] * np.stack([np.cos(phi), np.sin(phi)], 1)
    R[idx] += np.einsum("lij,lj->li", S[idx, :, :2], d)
    WA = wheels.A.copy()
    c, s = np.cos(turn), np.sin(turn)
    for j in (0, numpy_model.n_side):
        WA[j] = WA[j] @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    W = _moving(rng, BodyStates(wheels.R, WA, wheels.v, wheels.w), 5.0)
    L = _moving(rng, BodyStates(R, links.A, links.v, links.w), 0.5)
    cf = assert_same(numpy_model, numba_model, L, W, dt)
    if abs(turn) > 0.01 and offset < 5e-4:  # the gaps moved 3 mm along the pitch circle
        assert _active(cf, "sprocket")


@pytest.mark.parametrize("surface, direction", [(0, (-1.0, 0.0)), (0, (-0.6, 0.8)),
                                                (1, (0.0, 1.0)), (2, (0.0, -1.0)),
                                                (1, (0.5, 0.85)), (2, (0.5, -0.85))])
@pytest.mark.parametrize("dt", [0.0, P.simulation.dt])
def test_bushing_pushed_into_the_seat_and_each_flank(setup, surface, direction, dt):
    """Every bushing on the sprockets pushed 2.5 mm in the gap's (radial, tangential)
    ``direction``: the law's ``surface`` (seat, left or right flank) is penetrated."""
    numpy_model, numba_model, links, wheels = setup
    idx, S, u = _sprocket_links(numpy_model, links, wheels)
    a = np.arctan2(u[idx, 1], u[idx, 0])
    er = np.stack([np.cos(a), np.sin(a)], 1)
    et = np.stack([-np.sin(a), np.cos(a)], 1)
    d = 2.5e-3 * (direction[0] * er + direction[1] * et)
    sp = P.sprocket
    delta, _ = tooth_gap(u[idx, :2] + d, numpy_model.R_sprocket, sp.teeth,
                         numpy_model.tooth_phase, numpy_model.bushing, sp.seat_clearance,
                         np.radians(sp.flank_angle_deg), sp.tooth_height)
    assert np.all(delta[:, surface] > 0)
    R = links.R.copy()
    R[idx] += np.einsum("lij,lj->li", S[idx, :, :2], d)
    rng = np.random.default_rng(surface)
    L = _moving(rng, BodyStates(R, links.A, links.v, links.w), 0.5)
    cf = assert_same(numpy_model, numba_model, L, _moving(rng, wheels, 5.0), dt)
    assert np.all(np.abs(cf.per_kind[KINDS.index("sprocket"), idx]).max(1) > 0)


@EXAMPLES
@given(seed=SEEDS, dt=DTS, shift=st.floats(0.0, 0.012))
def test_chains_shifted_beyond_the_side_stops(setup, seed, dt, shift):
    """Links shifted sideways by up to ``shift`` either way (beyond the 5 mm clearance),
    wheels pressed a little, everything moving (the damper may try to pull: never)."""
    numpy_model, numba_model, links, wheels = setup
    rng = np.random.default_rng(seed)
    n = len(links.R)
    R = links.R.copy()
    R += links.A[:, :, 2] * (rng.choice([-1.0, 1.0], n) * rng.uniform(0, shift, n))[:, None]
    L = _moving(rng, BodyStates(R, links.A, links.v, links.w), 0.5)
    W = _moving(rng, _pressed_wheels(rng, links, wheels, 5e-4, numpy_model), 5.0)
    cf = assert_same(numpy_model, numba_model, L, W, dt)
    if shift > 0.009:
        assert _active(cf, "side_stop")


@EXAMPLES
@given(seed=SEEDS, dt=DTS, height=st.floats(0.01, 0.09), length=st.floats(0.3, 1.5),
       start=st.floats(-0.5, 2.5))
def test_the_bump_road(setup, seed, dt, height, length, start):
    """The bump case's road under the ground run (copies of the models with ``bump`` set):
    links lifted onto the profile and turned to its slope, pressed 0-2 mm into it."""
    numpy_model, numba_model, links, wheels = setup
    rng = np.random.default_rng(seed)
    a, b = copy.copy(numpy_model), copy.copy(numba_model)
    a.bump = b.bump = (height, length, start)
    n = len(links.R)
    h, slope = bump_profile(links.R[:, 0], height, length, start)
    R = links.R + np.outer(h - rng.uniform(0, 2e-3, n), [0, 1, 0])
    ang = np.arctan(slope)
    Rz = np.zeros((n, 3, 3))
    Rz[:, 0, 0] = Rz[:, 1, 1] = np.cos(ang)
    Rz[:, 1, 0], Rz[:, 0, 1], Rz[:, 2, 2] = np.sin(ang), -np.sin(ang), 1.0
    L = _moving(rng, BodyStates(R, Rz @ _rotations(rng, n, 2e-3) @ links.A, links.v,
                                links.w), 0.5)
    cf = assert_same(a, b, L, wheels, dt)
    assert _active(cf, "ground")
    # the flat road's models are untouched by their copies
    assert numpy_model.bump is None and numba_model.bump is None


@settings(max_examples=40, deadline=None)
@given(seed=SEEDS, dt=DTS)
def test_everything_at_once(setup, seed, dt):
    """All the perturbations together, the bodies moving fast or slowly."""
    numpy_model, numba_model, links, wheels = setup
    L, W = everything_at_once(np.random.default_rng(seed), links, wheels, numpy_model)
    assert_same(numpy_model, numba_model, L, W, dt)


def everything_at_once(rng, links: BodyStates, wheels: BodyStates, model: ContactModel,
                       still: bool = False) -> tuple[BodyStates, BodyStates]:
    """Links pressed up to 2 mm into the road, shifted sideways beyond the side stops and
    turned by up to 3 mrad, wheels pressed onto the rails; moving fast or slowly, or with
    ``still`` at rest. (Also the states of tests/model/contact/test_jacobian.py.)"""
    n = len(links.R)
    R = links.R - np.outer(rng.uniform(0, 2e-3, n), [0, 1, 0])
    R += links.A[:, :, 2] * rng.uniform(-0.009, 0.009, n)[:, None]
    R += rng.normal(size=R.shape) * 5e-4
    L = BodyStates(R, _rotations(rng, n, 3e-3) @ links.A, links.v, links.w)
    if still:
        W = _pressed_wheels(rng, links, wheels, 1.5e-3, model)
        return (BodyStates(L.R, L.A, np.zeros_like(L.v), np.zeros_like(L.w)),
                BodyStates(W.R, W.A, np.zeros_like(W.v), np.zeros_like(W.w)))
    L = _moving(rng, L, 1.0)
    return L, _moving(rng, _pressed_wheels(rng, links, wheels, 1.5e-3, model), 10.0)


def test_runner_passes_the_backend():
    r = Runner(P, backend="numba")
    assert r.contact.backend == "numba"
    with pytest.raises(ValueError, match="numpy, numba"):
        Runner(P, backend="torch")


def test_short_runs_agree():
    """0.03 s of the vehicle with each backend: the same chassis path to 1e-9 m (every
    body's to 1e-8 m)."""
    t_end = 0.03
    recs = {b: run(P, t_end=t_end, progress=False, runner=Runner(P, backend=b)).record
            for b in BACKENDS}
    a, b = recs["numpy"], recs["numba"]
    assert a.info.completed and b.info.completed
    ch = a.body_row(CHASSIS)
    np.testing.assert_allclose(b.bodies.position[:, ch], a.bodies.position[:, ch], rtol=0,
                               atol=1e-9)
    np.testing.assert_allclose(b.bodies.position, a.bodies.position, rtol=0, atol=1e-8)
    assert np.abs(a.bodies.position[-1, ch] - a.bodies.position[0, ch]).max() > 1e-6
