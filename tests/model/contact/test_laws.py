"""Contact laws: never pulling, continuous at first touch, friction opposing slip, symmetry."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trackchain.model.contact import laws as law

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


@settings(max_examples=100)
@given(st.floats(0, 2 * np.pi), st.floats(1.0, 1e3), st.floats(1.0, 1e5), st.floats(0.01, 1))
def test_coulomb_isotropic_is_mu_fn_against_the_slip_above_v_reg(angle, factor, fn, mu):
    """Above v_reg: F = -mu F_n v / |v| (antiparallel, magnitude mu F_n, any speed)."""
    v_reg = 0.01
    e = np.array([np.cos(angle), np.sin(angle)])
    v = factor * v_reg * e
    f = law.coulomb(v, np.array(fn), mu, v_reg)
    np.testing.assert_allclose(np.linalg.norm(f), mu * fn, rtol=1e-12)
    np.testing.assert_allclose(f, -mu * fn * e, rtol=1e-12, atol=1e-12 * mu * fn)


@settings(max_examples=100)
@given(st.floats(0, 2 * np.pi), st.floats(0.0, 1.0), st.floats(1.0, 1e5), st.floats(0.01, 1))
def test_coulomb_is_viscous_below_v_reg(angle, frac, fn, mu):
    """Below v_reg: F = -(mu F_n / v_reg) v, a linear damper reaching mu F_n at v_reg."""
    v_reg = 0.01
    v = frac * v_reg * np.array([np.cos(angle), np.sin(angle)])
    f = law.coulomb(v, np.array(fn), mu, v_reg)
    np.testing.assert_allclose(f, -(mu * fn / v_reg) * v, rtol=1e-12, atol=1e-12 * mu * fn)
    half = law.coulomb(v / 2, np.array(fn), mu, v_reg)
    np.testing.assert_allclose(half, f / 2, rtol=1e-12, atol=1e-12 * mu * fn)


def test_coulomb_literal_values_isotropic_and_anisotropic():
    """Hand-computed: F_n = 100 N, slip (3, 4) m/s (|v| = 5) and (0.003, 0.004) m/s
    (|v| = 0.005 < v_reg = 0.01), mu = 0.2 or (0.1, 0.01) per component; broadcasting over
    pairs with per-pair F_n and v_reg."""
    fn = np.array(100.0)
    fast, slow = np.array([3.0, 4.0]), np.array([0.003, 0.004])
    np.testing.assert_allclose(law.coulomb(fast, fn, 0.2, 0.01), [-12.0, -16.0], rtol=1e-12)
    np.testing.assert_allclose(law.coulomb(slow, fn, 0.2, 0.01), [-6.0, -8.0], rtol=1e-12)
    mu = np.array([0.1, 0.01])  # longitudinal, lateral: each component its own coefficient
    np.testing.assert_allclose(law.coulomb(fast, fn, mu, 0.01), [-6.0, -0.8], rtol=1e-12)
    np.testing.assert_allclose(law.coulomb(slow, fn, mu, 0.01), [-3.0, -0.4], rtol=1e-12)
    np.testing.assert_allclose(law.coulomb(np.array([0.0, -2.0]), fn, mu, 0.01), [0.0, 1.0],
                               atol=1e-15)
    slips = np.stack([fast, slow, -fast])  # (3, 2)
    f = law.coulomb(slips, np.array([100.0, 100.0, 50.0]), mu, np.array([[0.01], [0.01],
                                                                           [10.0]]))
    np.testing.assert_allclose(f, [[-6.0, -0.8], [-3.0, -0.4], [1.5, 0.2]], rtol=1e-12)
    # no slip, no force; no normal force, no friction
    assert np.all(law.coulomb(np.zeros(2), fn, mu, 0.01) == 0)
    assert np.all(law.coulomb(fast, np.array(0.0), mu, 0.01) == 0)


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
