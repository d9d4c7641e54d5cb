"""Contact laws: never pulling, continuous at first touch, friction opposing slip, symmetry."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trackchain.model import contact_laws as law

finite = st.floats(-1e3, 1e3)


@given(st.floats(-0.01, 0.01), st.floats(-10, 10))
def test_kelvin_voigt_never_pulls_and_is_zero_apart(delta, rate):
    f = law.kelvin_voigt(np.array(delta), np.array(rate), 1e8, 1e4)
    assert f >= 0
    if delta <= 0:
        assert f == 0


@given(st.floats(0, 1e-3), st.floats(-1, 1))
def test_hunt_crossley_continuous_at_first_touch(delta, rate):
    f = law.hunt_crossley(np.array(delta), np.array(rate), 1e9, 1.5, 0.5)
    assert f >= 0
    assert law.hunt_crossley(np.array(0.0), np.array(rate), 1e9, 1.5, 0.5) == 0
    # small penetration gives small force: |f| <= K d^n (1 + c |v|)
    assert f <= 1e9 * delta**1.5 * (1 + 0.5 * abs(rate)) + 1e-12


@settings(max_examples=200)
@given(st.lists(finite, min_size=2, max_size=2), st.floats(0, 1e5), st.floats(0, 1),
       st.floats(0, 1))
def test_coulomb_opposes_slip_and_is_bounded(v, fn, mu_x, mu_z):
    v = np.array(v)
    mu = np.array([mu_x, mu_z])
    f = law.coulomb(v, np.array(fn), mu, 0.01)
    assert f @ v <= 1e-9 * (1 + abs(fn))  # dissipative
    assert np.all(np.abs(f) <= mu * fn + 1e-9)
    # mirror symmetry: mirrored slip, mirrored force
    np.testing.assert_allclose(law.coulomb(v * [1, -1], np.array(fn), mu, 0.01), f * [1, -1])


def test_coulomb_saturates_at_mu_fn():
    f = law.coulomb(np.array([5.0, 0.0]), np.array(100.0), np.array([0.1, 0.01]), 0.01)
    np.testing.assert_allclose(f, [-10.0, 0.0])


@given(st.floats(-0.3, 0.3), st.floats(0.05, 0.3))
def test_circle_on_segment_surface_and_edge(x, y):
    r, half, top = 0.1, 0.12, 0.0
    delta, n, q = law.circle_on_segment(np.array([x, y]), r, half, top)
    if abs(x) <= half:  # surface contact: straight down onto the rail top
        assert delta == pytest.approx(r - y)
        np.testing.assert_allclose(n, [0, 1], atol=1e-12)
    else:  # edge contact at the rail end
        assert delta == pytest.approx(r - np.hypot(abs(x) - half, y))
    # mirror symmetry about x = 0
    d2, n2, _ = law.circle_on_segment(np.array([-x, y]), r, half, top)
    assert d2 == pytest.approx(delta)
    np.testing.assert_allclose(n2, n * [-1, 1], atol=1e-12)


def test_circle_on_segment_continuous_across_the_edge():
    r, half = 0.1, 0.12
    a = law.circle_on_segment(np.array([half - 1e-9, 0.09]), r, half, 0.0)[0]
    b = law.circle_on_segment(np.array([half + 1e-9, 0.09]), r, half, 0.0)[0]
    assert a == pytest.approx(b, abs=1e-8)


R, N, RB, C, ALPHA, H = 0.2969, 21, 0.0235, 0.001, np.radians(20), 0.045


def _gap(u):
    return law.tooth_gap(np.array(u, float), R, N, 0.0, RB, C, ALPHA, H)


def test_tooth_gap_centred_bushing_is_free():
    delta, _ = _gap([R, 0.0])
    assert np.all(delta < 0)


@given(st.floats(0.0, 0.004), st.floats(0, 2 * np.pi))
def test_tooth_gap_seat_and_flanks_push_back(d, phi):
    """Push the bushing off the gap centre by d: the penetration never exceeds d - clearance,
    the force never pulls the bushing further off, and it is continuous (no jump)."""
    w = d * np.array([np.cos(phi), np.sin(phi)])
    delta, normal = _gap(np.array([R, 0.0]) + w)
    assert np.all(delta <= d - C + 1e-12)
    for k in range(3):
        if delta[k] > 0:
            assert normal[k] @ w <= 1e-12  # restoring


@given(st.floats(0.0, 0.004), st.floats(-1.5, 1.5))
def test_tooth_gap_mirror_symmetry(d, phi):
    w = d * np.array([np.cos(phi), np.sin(phi)])
    a, na = _gap(np.array([R, 0.0]) + w)
    b, nb = _gap(np.array([R, 0.0]) + w * [1, -1])
    np.testing.assert_allclose(a[[0, 1, 2]], b[[0, 2, 1]], atol=1e-12)


def test_tooth_gap_periodic_over_teeth():
    u = np.array([R + 0.001, 0.002])
    a, _ = _gap(u)
    c, s = np.cos(2 * np.pi / N * 5), np.sin(2 * np.pi / N * 5)
    b, _ = _gap(np.array([[c, -s], [s, c]]) @ u)
    np.testing.assert_allclose(a, b, atol=1e-12)


@given(st.floats(-0.02, 0.02))
def test_side_stop_odd_and_zero_inside_clearance(z):
    p = law.side_stop(np.array(z), 0.005)
    assert law.side_stop(np.array(-z), 0.005) == pytest.approx(-p)
    if abs(z) <= 0.005:
        assert p == 0
    else:
        assert p == pytest.approx(np.sign(z) * (abs(z) - 0.005))
