"""The chain wrap: exact pitch, closed chain, wheels where the geometry says."""

import math

import numpy as np
import pytest

from trackchain.model.layout import build_layout, pin_height
from trackchain.params import ParameterError, load_params, with_changes

P = load_params()


@pytest.fixture(scope="module")
def layout():
    return build_layout(P)


def test_pitch_exact_and_chain_closed(layout):
    pins = layout.pins
    pitch = np.hypot(*(np.roll(pins, -1, 0) - pins).T)  # includes the cut: last -> first
    np.testing.assert_allclose(pitch, P.link.geometry.pitch, rtol=0, atol=1e-12)
    assert layout.closure_gap < 1e-9
    assert len(pins) == P.track.links_per_chain


def test_pins_on_the_path(layout):
    """Each pin is on the ground run, a wheel's pitch circle, or the sagging top run."""
    S, rs = layout.sprocket, P.sprocket.pitch_radius(P.link.geometry.pitch)
    I, ri = layout.idler, layout.path.r_idler
    h = layout.pin_height
    top = layout.path.segments()[2][1]
    a, b = top[0], top[-1]
    t = (b - a) / np.linalg.norm(b - a)
    inward = np.array([-t[1], t[0]])  # into the loop: below the top run
    sag_of = lambda q: (q - a) @ inward  # noqa: E731  (distance below the chord a-b)
    n_top = 0
    for q in layout.pins:
        on_ground = abs(q[1] - h) < 1e-12 and S[0] <= q[0] <= I[0]
        on_s = abs(np.hypot(*(q - S)) - rs) < 1e-9
        on_i = abs(np.hypot(*(q - I)) - ri) < 1e-9
        u = (q - a) @ t / np.linalg.norm(b - a)
        on_top = 0 < u < 1 and -1e-9 < sag_of(q) <= P.track.sag + 1e-9
        n_top += on_top and not (on_s or on_i)
        assert on_ground or on_s or on_i or on_top, q
    assert n_top >= 10
    quarter = [q for q in layout.pins if q[1] > 0.3
               and abs((q - a) @ t / np.linalg.norm(b - a) - 0.25) < 0.03]
    assert quarter and sag_of(quarter[0]) == pytest.approx(P.track.sag, rel=0.05)


def test_wheels_touch_the_rails(layout):
    g = P.link.geometry
    h = pin_height(P)
    assert h == pytest.approx(g.pin_height + g.plate_thickness + g.grouser_height)
    np.testing.assert_allclose(layout.rollers[:, 1], h + g.rail_top + P.rollers.radius)
    # idler rim touches a wrapped link's rail at mid-link (chord)
    assert math.sqrt(layout.path.r_idler**2 - (g.pitch / 2) ** 2) == pytest.approx(
        P.idler.radius + g.rail_top)
    # rollers evenly spaced between sprocket and idler
    x = np.concatenate([[layout.sprocket[0]], layout.rollers[:, 0], [layout.idler[0]]])
    np.testing.assert_allclose(np.diff(x), np.diff(x)[0])


def test_reference_link_phase(layout):
    """Link 50's rear pin starts R omega (t_meet - settle - ramp/2) upstream of the sprocket."""
    k = P.track.reference_link - 23
    rs = P.sprocket.pitch_radius(P.link.geometry.pitch)
    s_expected = rs * P.drive.speed * (P.track.reference_sprocket_time - P.drive.ramp_time / 2
                                       - P.simulation.settle_time)
    path = layout.path
    ss = np.linspace(0, path.length, 200001)
    pts = np.array([path.point(s) for s in ss[::50]])
    s_pin = ss[::50][np.argmin(np.hypot(*(pts - layout.pins[k]).T))]
    assert s_pin == pytest.approx(s_expected, abs=path.length / 4000 * 2)


def test_link_frames_follow_the_chain(layout):
    ang = layout.link_angle
    front = layout.pins + 0.175 * np.stack([np.cos(ang), np.sin(ang)], 1)
    np.testing.assert_allclose(front, np.roll(layout.pins, -1, 0), atol=1e-12)


def test_chain_too_short_is_refused():
    with pytest.raises(ParameterError, match=r"track\.links_per_chain = 20: .* too short"):
        build_layout(with_changes(P, track__links_per_chain=20, track__reference_link=30))


def test_bad_vehicle_parameters_are_refused():
    with pytest.raises(ParameterError, match=r"sprocket\.teeth = 2"):
        with_changes(P, sprocket__teeth=2)
    with pytest.raises(ParameterError, match=r"chassis\.mass = -1"):
        with_changes(P, chassis__mass=-1.0)
