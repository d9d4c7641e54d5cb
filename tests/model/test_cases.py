"""The paper's four manoeuvres (Section 5): the sides named the right way round, the road's
bump profile, the per-side drive, short runs of every case and their refused inputs.

References: the half-cosine formula and its derivative; the ground law's invariance under a
rotation of the road (a gentle incline is the flat road turned: at the profile's inflection
point the bump is an incline to third order); the right-handed frame (X forward, Y up: +Z is
the driver's right, a positive yaw about +Y turns the nose towards -Z, to the left); skid
steering (the faster side is the outside of the turn).
"""

import copy

import numpy as np
import pytest

from trackchain.errors import ParameterError
from trackchain.model.assembly import build_vehicle, drive_speed
from trackchain.model.contact.laws import ground_gap
from trackchain.model.contact.states import BodyStates
from trackchain.model.coupling import Runner
from trackchain.model.layout import build_layout
from trackchain.model.simulate import run
from trackchain.params import CASES, load_params, with_changes
from trackchain.postproc.cases import case_summary, chassis_motion, kinematic_yaw_rate
from trackchain.road import bump_profile
from trackchain.topology import CONTACT_KINDS as KINDS
from trackchain.topology import Topology

P = load_params()


def case(name: str, **changes):
    return with_changes(P, case__name=name, **changes)


# ---------------------------------------------------------------------------------------
# Sides
# ---------------------------------------------------------------------------------------
def test_right_side_sits_at_plus_z():
    """+Z = X x Y points to the driver's right: bodies 3-12 and 23-64 there, 13-22 and 65-106
    at -Z (the numbering is the paper's)."""
    lay = build_layout(P)
    assert lay.chain_z == (P.track.gauge / 2, -P.track.gauge / 2)
    veh = build_vehicle(P)
    import exudyn as exu

    top = Topology.of(P)
    for side, sign in (("right", 1.0), ("left", -1.0)):
        for b in top.side_wheels(side) + top.links(side):
            z = veh.mbs.GetNodeOutput(veh.nodes[b], exu.OutputVariableType.Position,
                                      configuration=exu.ConfigurationType.Reference)[2]
            assert np.sign(z) == sign and abs(abs(z) - 1.0) < 0.05, (side, b, z)
    assert np.cross([1, 0, 0], [0, 1, 0])[2] == 1.0  # Z = X x Y


@pytest.fixture(scope="module")
def pivot_turns():
    """One sprocket driven, the other held (speed ratio 0): 0.5 s each way."""
    out = {}
    for fast, slow in (("right", "left"), ("left", "right")):
        p = case("turning", **{f"case__turning__{fast}_speed": 10.0,
                               f"case__turning__{slow}_speed": 0.0})
        res = run(p, t_end=0.5, progress=False)
        assert res.completed, res.message
        out[fast] = res.record
    return out


def test_right_sprocket_faster_turns_the_vehicle_left(pivot_turns):
    """The right track pushes, the left brakes: positive yaw about +Y, nose towards -Z."""
    m = chassis_motion(pivot_turns["right"])
    assert m["yaw_rate"][-1] > 0.01 and m["yaw"][-1] > 0
    assert m["z"][-1] < m["z"][0]  # the path bends to the driver's left (-Z)
    assert kinematic_yaw_rate(pivot_turns["right"]) > 0


def test_left_sprocket_faster_turns_the_vehicle_right(pivot_turns):
    """The mirror: the same yaw rate with the opposite sign (the vehicle is symmetric)."""
    r, left = chassis_motion(pivot_turns["right"]), chassis_motion(pivot_turns["left"])
    assert left["yaw_rate"][-1] < -0.01 and left["z"][-1] > left["z"][0]
    np.testing.assert_allclose(left["yaw_rate"][-1], -r["yaw_rate"][-1], rtol=0.05)


# ---------------------------------------------------------------------------------------
# The road's profile
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("height, length, start", [(0.08, 0.6, 3.74), (0.05, 1.5, 0.0),
                                                    (0.02, 0.2, -1.0)])
def test_bump_profile_is_the_half_cosine(height, length, start):
    x = np.linspace(start - 0.5, start + length + 0.5, 2001)
    h, slope = bump_profile(x, height, length, start)
    on = (x >= start) & (x <= start + length)
    s = (x - start) / length
    np.testing.assert_allclose(h[on], height / 2 * (1 - np.cos(2 * np.pi * s[on])),
                               atol=1e-15)
    assert np.all(h[~on] == 0) and np.all(slope[~on] == 0)
    mid = bump_profile(np.array([start + length / 2]), height, length, start)
    assert mid[0][0] == pytest.approx(height) and abs(mid[1][0]) < 1e-12
    # the slope is the derivative (central differences), steepest pi h / l at the quarters
    num = np.gradient(h, x)
    inner = on & (x > start + 0.01 * length) & (x < start + 0.99 * length)
    np.testing.assert_allclose(slope[inner], num[inner], atol=2e-3 * np.pi * height / length)
    quarters = bump_profile(start + length * np.array([0.25, 0.75]), height, length, start)[1]
    np.testing.assert_allclose(quarters, [np.pi * height / length, -np.pi * height / length],
                               rtol=1e-12)
    assert np.abs(slope).max() <= np.pi * height / length


def test_ground_gap_on_an_incline_is_the_normal_distance():
    """A straight incline y = a x: the distance of a point below it along the normal."""
    a = 0.3
    pts = np.array([[1.0, 0.25, 0.2], [-0.5, -0.2, 0.0]])
    delta, n = ground_gap(pts, a * pts[:, 0], np.full(2, a))
    exact = (a * pts[:, 0] - pts[:, 1]) / np.hypot(1.0, a)
    np.testing.assert_allclose(delta, exact, rtol=1e-14)
    np.testing.assert_allclose(n, np.array([[-a, 1, 0]] * 2) / np.hypot(1.0, a), rtol=1e-14)
    d0, n0 = ground_gap(pts, np.zeros(2), np.zeros(2))  # flat: -y and +Y
    np.testing.assert_array_equal(d0, -pts[:, 1])
    np.testing.assert_array_equal(n0, [[0, 1, 0]] * 2)


@pytest.fixture(scope="module")
def runner():
    return Runner(P)


def _rotate_z(v: np.ndarray, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    return v @ R.T


def test_ground_law_on_the_bump_is_the_flat_law_turned(runner):
    """The ground run pressed 1 mm into the road and sliding: the force on the link above a
    pivot point equals, on the inflection point of a long bump (an incline of slope
    pi h / l there, curvature zero), the flat-road force turned by the incline's angle."""
    s = runner.body_states()
    links, wheels = s.take(runner.rows_links), s.take(runner.rows_wheels)
    R = links.R - np.array([0.0, 1e-3, 0.0])
    v = np.broadcast_to([0.4, 0.02, 0.05], R.shape).copy()  # sliding and sinking
    w = np.broadcast_to([0.0, 0.0, 0.3], R.shape).copy()
    flat = runner.contact.evaluate(BodyStates(R, links.A, v, links.w + w), wheels)
    k = KINDS.index("ground")
    i = int(np.argmin(np.abs(R[:42, 0] - 1.2) + 10 * (R[:42, 1] > 0.1)))  # a ground-run link
    pivot = np.array([R[i, 0], 0.0, 0.0])
    height, length = 5.0, 50.0  # gentle: slope 0.314, third-order error ~1e-6 m over a link
    x_inf = 100.0 + length / 4  # the inflection point
    cm = copy.copy(runner.contact)
    cm.bump = (height, length, 100.0)
    h_inf, slope = bump_profile(np.array([x_inf]), height, length, 100.0)
    angle = float(np.arctan(slope[0]))
    target = np.array([x_inf, h_inf[0], 0.0])
    Rb = _rotate_z(R - pivot, angle) + target
    Ab = np.einsum("ij,njk->nik", _rotate_z(np.eye(3), angle).T, links.A)  # R A
    bumped = cm.evaluate(BodyStates(Rb, Ab, _rotate_z(v, angle), _rotate_z(links.w + w,
                                                                              angle)), wheels)
    expected = _rotate_z(flat.per_kind[k, i], angle)
    assert np.linalg.norm(flat.per_kind[k, i]) > 5e4  # 9 points x 1e7 N/m x 1 mm
    np.testing.assert_allclose(bumped.per_kind[k, i], expected, rtol=0,
                               atol=5e-4 * np.linalg.norm(expected))
    np.testing.assert_allclose(bumped.moments[k, i], _rotate_z(flat.moments[k, i], angle),
                               rtol=0, atol=2e-3 * np.linalg.norm(flat.moments[k, i]))


def test_flat_road_unchanged_by_a_bump_far_ahead(runner):
    """The bump's law reduces to the flat one where the profile is zero (bit for bit)."""
    s = runner.body_states()
    links, wheels = s.take(runner.rows_links), s.take(runner.rows_wheels)
    R = links.R - np.array([0.0, 1e-4, 0.0])
    moved = BodyStates(R, links.A, links.v + np.array([0.3, -0.01, 0.02]), links.w)
    cm = copy.copy(runner.contact)
    cm.bump = (0.08, 0.6, 50.0)
    a, b = runner.contact.evaluate(moved, wheels), cm.evaluate(moved, wheels)
    np.testing.assert_array_equal(a.per_kind, b.per_kind)


# ---------------------------------------------------------------------------------------
# Drive and short runs
# ---------------------------------------------------------------------------------------
def test_sprocket_speeds_per_case():
    assert case("forward").sprocket_speeds() == {"right": 10.0, "left": 10.0}
    assert case("backward").sprocket_speeds() == {"right": -10.0, "left": -10.0}
    assert case("turning").sprocket_speeds() == {"right": 10.0, "left": 5.0}
    assert case("bump").sprocket_speeds() == {"right": 10.0, "left": 10.0}
    p = case("turning")
    t = P.simulation.settle_time + 1.0
    assert drive_speed(p, t, "right") == -10.0 and drive_speed(p, t, "left") == -5.0
    half = P.simulation.settle_time + P.drive.ramp_time / 2
    assert drive_speed(p, half, "left") == pytest.approx(-2.5)
    assert case("forward").bump() is None and case("bump").bump() == P.case.bump


@pytest.mark.parametrize("name", CASES)
def test_every_case_runs_briefly(name):
    """A few hundredths of a second of each case: the sprockets turn at the case's speeds
    relative to the chassis (the drive constraint), and the summary names the case."""
    from trackchain.postproc.run_summary import run_summary

    p = case(name, simulation__settle_time=0.0, drive__ramp_time=0.0)
    res = run(p, t_end=0.03, progress=False)
    assert res.completed, res.message
    rec = res.record
    ang = rec.sprocket.angle  # (n, 2) right, left, global Z
    ch = chassis_motion(rec)
    rate = np.diff(ang, axis=0) / np.diff(rec.time)[:, None] - np.diff(
        np.unwrap(ch["pitch"]))[:, None] / np.diff(rec.time)[:, None]
    w = p.sprocket_speeds()
    np.testing.assert_allclose(rate[-5:], np.tile([-w["right"], -w["left"]], (5, 1)),
                               rtol=1e-3)
    s = run_summary(rec, res.steps, res.wall_split())
    assert s["case"]["name"] == name
    assert (name == "turning") == ("turning" in s["case"])
    assert (name == "bump") == ("bump" in s["case"])


# ---------------------------------------------------------------------------------------
# Refused inputs
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("changes, words", [
    ({"case__name": "slalom"}, ["case.name", "forward, backward, turning, bump"]),
    ({"case__name": "bump", "case__bump__height": 0.1}, ["case.bump.height", "(0, 0.1)",
                                                          "rollers.radius"]),
    ({"case__bump__height": -0.01}, ["case.bump.height", "> 0"]),
    ({"case__bump__height": 0.09, "case__bump__length": 0.2}, ["case.bump.length",
                                                                "slope"]),
    ({"case__turning__left_speed": 9.8}, ["case.turning.left_speed", "[0, 0.95]"]),
    ({"case__turning__left_speed": -5.0}, ["case.turning.left_speed", "same way"]),
    ({"case__turning__right_speed": 0.0, "case__turning__left_speed": 0.0},
     ["case.turning.right_speed"]),
    ({"case__backward__speed": 10.0}, ["case.backward.speed", "[-100, 0)"]),
])
def test_bad_case_parameters_are_refused(changes, words):
    with pytest.raises(ParameterError) as err:
        with_changes(P, **changes)
    for word in words:
        assert word in str(err.value), (word, str(err.value))


def test_a_bump_case_summary_from_a_record_with_the_bump_under_the_front(tmp_path):
    """The bump summary on a short run with the bump started right at the idler: the
    idler is on it at once and the flat-road peak has no window (zero)."""
    p = case("bump", case__bump__start=0.0)
    res = run(p, t_end=0.02, progress=False)
    s = case_summary(res.record)
    assert s["bump"]["idler_reaches_s"] == 0.0
    assert s["bump"]["rear_roller_reaches_s"] is None
    assert s["bump"]["bump_start_x_m"] == pytest.approx(build_layout(p).idler[0])
