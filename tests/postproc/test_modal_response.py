"""Duhamel integral (Eq. 25-27): closed-form single-degree-of-freedom responses, and the fast
recursive evaluation against the paper's Simpson evaluation."""

import numpy as np
import pytest

from trackchain.postproc.modal_response import (
    duhamel_recursive,
    duhamel_simpson,
    free_response,
)

W = 2 * np.pi * 564.8  # mode 1 of Table I
Z = 0.002122  # Table II, mode 1


def _grid(periods=20, per_period=200):
    T = 2 * np.pi / W
    n = periods * per_period
    return np.linspace(0.0, periods * T, n + 1)


def step_response(t, w, z, q0):
    wd = w * np.sqrt(1 - z**2)
    return q0 / w**2 * (1 - np.exp(-z * w * t) * (np.cos(wd * t) + z / np.sqrt(1 - z**2)
                                                     * np.sin(wd * t)))


def test_step_load():
    t = _grid()
    Q = np.full(len(t), 3.0e4)
    P, V = duhamel_recursive(t[1] - t[0], Q, W, Z)
    ref = step_response(t, W, Z, 3.0e4)
    np.testing.assert_allclose(P, ref, rtol=0, atol=1e-12 * np.abs(ref).max())
    np.testing.assert_allclose(duhamel_simpson(t, Q, W, Z), ref, atol=1e-6 * np.abs(ref).max())


def test_impulse_and_initial_conditions():
    """An impulse I gives P' = I at 0+; initial conditions follow the free response."""
    t = _grid()
    for P0, V0 in ((0.0, 5.0), (1e-4, 0.0), (2e-5, -3.0)):
        P, V = duhamel_recursive(t[1] - t[0], np.zeros(len(t)), W, Z, P0, V0)
        ref = free_response(t, W, Z, P0, V0)
        np.testing.assert_allclose(P, ref, atol=1e-12 * np.abs(ref).max())
        np.testing.assert_allclose(duhamel_simpson(t[:400], np.zeros(400), W, Z, P0, V0),
                                   ref[:400], atol=1e-12 * np.abs(ref).max())
        # velocity: finite difference of the closed form
        np.testing.assert_allclose(V[1:-1], np.gradient(ref, t)[1:-1],
                                   atol=1e-3 * np.abs(V).max())


def test_resonant_harmonic():
    """Q = q sin(w t) at resonance: P = q / (2 z w^2) [e^{-z w t} ... ] (closed form)."""
    t = _grid(periods=20)
    q = 1.0e3
    Q = q * np.sin(W * t)
    P, _ = duhamel_recursive(t[1] - t[0], Q, W, Z)
    # particular solution at resonance -q/(2 z w^2) cos(w t); homogeneous from P(0)=0,
    # P'(0)=0 against the particular P_p(0) = -q/(2 z w^2), P_p'(0) = 0
    pp = -q / (2 * Z * W**2) * np.cos(W * t)
    ref = pp + free_response(t, W, Z, q / (2 * Z * W**2), 0.0)
    # the load is sampled 200 times per period; linear interpolation error ~ (w h)^2 / 12
    np.testing.assert_allclose(P, ref, atol=2e-4 * np.abs(ref).max())
    # Simpson (fourth order in h) on the same samples
    np.testing.assert_allclose(duhamel_simpson(t, Q, W, Z), ref, atol=1e-6 * np.abs(ref).max())


@pytest.mark.parametrize("seed", [0, 1])
def test_recursive_agrees_with_simpson(seed):
    """Smooth load, well resolved: the two evaluations agree to 1e-6 relative."""
    rng = np.random.default_rng(seed)
    t = _grid(periods=5, per_period=1200)  # linear-load error ~ (w h)^2 below 1e-6
    w = np.array([W, 1.7 * W])  # two modes at once, (n_t, 2)
    z = np.array([Z, 0.003192])
    amps, freqs = rng.normal(size=4), rng.uniform(0.1, 0.8, size=4) * W
    Q = np.stack([sum(a * np.sin(f * t) for a, f in zip(amps, freqs))] * 2, axis=1) * 1e4
    P_fast, _ = duhamel_recursive(t[1] - t[0], Q, w, z)
    P_ref = duhamel_simpson(t, Q, w, z)
    np.testing.assert_allclose(P_fast, P_ref, atol=1e-6 * np.abs(P_ref).max())


def test_bad_input():
    with pytest.raises(ValueError, match="zeta"):
        duhamel_recursive(1e-4, np.zeros(5), W, 1.0)
    with pytest.raises(ValueError, match="omega"):
        duhamel_recursive(1e-4, np.zeros(5), 0.0, 0.01)


def test_held_load_is_exact_for_loads_constant_over_each_interval():
    """Reference: the closed-form step response. With ``load="held"`` sample i + 1 acts over
    (t_i, t_{i+1}]: a step applied from the first interval on (Q_0 is never used), and a
    load switched on at sample k acts from t_{k-1}."""
    t = _grid()
    Q = np.full(len(t), 3.0e4)
    Q[0] = -7.0  # never acts
    P, _ = duhamel_recursive(t[1] - t[0], Q, W, Z, load="held")
    ref = step_response(t, W, Z, 3.0e4)
    np.testing.assert_allclose(P, ref, rtol=0, atol=1e-12 * np.abs(ref).max())
    k = 37
    Q2 = np.where(np.arange(len(t)) >= k, 3.0e4, 0.0)
    P2, _ = duhamel_recursive(t[1] - t[0], Q2, W, Z, load="held")
    ref2 = np.where(t >= t[k - 1], step_response(t - t[k - 1], W, Z, 3.0e4), 0.0)
    np.testing.assert_allclose(P2, ref2, rtol=0, atol=1e-12 * np.abs(ref2).max())
    with pytest.raises(ValueError, match="load = 'cubic'"):
        duhamel_recursive(t[1] - t[0], Q, W, Z, load="cubic")


@pytest.mark.parametrize("load", ["held", "linear"])
def test_the_compiled_recurrence_is_the_numpy_one_to_the_last_bit(load):
    """duhamel_recursive(compiled=True), the streamed stress's loop, against its numpy loop."""
    rng = np.random.default_rng(4)
    Q = rng.normal(size=(500, 12))
    w, z = rng.uniform(1e3, 1e5, 12), rng.uniform(1e-3, 0.1, 12)
    P0, V0 = rng.normal(size=12), rng.normal(size=12)
    a = duhamel_recursive(2.5e-4, Q, w, z, P0, V0, load=load)
    b = duhamel_recursive(2.5e-4, Q, w, z, P0, V0, load=load, compiled=True)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
