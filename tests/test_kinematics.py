"""Euler-parameter kinematics (docs/model.md section 1). References: the identities of the
definitions (G-bar G-bar^T = 4 I, omega = A omega-bar, A orthonormal) and, independent of
G, the angular velocity from the rotation's finite difference, skew(omega) = A_dot A^T."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from trackchain.kinematics import G_bar, omega_global, rotation_from_ep

vec4 = arrays(np.float64, (5, 4), elements=st.floats(-1, 1))


@settings(max_examples=50, deadline=None)
@given(vec4, vec4)
def test_global_angular_velocity_is_A_times_body(ep, ep_t):
    norms = np.linalg.norm(ep, axis=1)
    ep = ep[norms > 0.1]
    if not len(ep):
        return
    e = ep / np.linalg.norm(ep, axis=1, keepdims=True)
    ep_t = ep_t[: len(ep)]
    ep_t = ep_t - np.sum(ep_t * e, 1, keepdims=True) * e  # tangent to the unit sphere
    A = rotation_from_ep(ep)
    assert np.allclose(np.einsum("nij,njk->nik", A, np.swapaxes(A, 1, 2)), np.eye(3))
    Gb = G_bar(e)
    assert np.allclose(Gb @ np.swapaxes(Gb, 1, 2), 4 * np.eye(3))
    w_body = np.einsum("nij,nj->ni", Gb, ep_t)
    assert np.allclose(omega_global(ep, ep_t), np.einsum("nij,nj->ni", A, w_body))


def test_global_angular_velocity_against_finite_differences():
    rng = np.random.default_rng(1)
    ep = rng.normal(size=(20, 4))
    ep /= np.linalg.norm(ep, axis=1, keepdims=True)
    ep_t = rng.normal(size=(20, 4))
    ep_t -= np.sum(ep_t * ep, 1, keepdims=True) * ep
    h = 1e-6
    A_dot = (rotation_from_ep(ep + h * ep_t) - rotation_from_ep(ep - h * ep_t)) / (2 * h)
    W = A_dot @ np.swapaxes(rotation_from_ep(ep), 1, 2)  # skew(omega)
    w_fd = np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], -1)
    np.testing.assert_allclose(omega_global(ep, ep_t), w_fd, atol=1e-8)


def test_omega_body_is_g_bar_times_the_rates():
    from trackchain.kinematics import G_bar, omega_body

    rng = np.random.default_rng(3)
    ep = rng.normal(size=(20, 4))
    ep_t = rng.normal(size=(20, 4))
    e = ep / np.linalg.norm(ep, axis=1, keepdims=True)
    np.testing.assert_allclose(omega_body(ep, ep_t), np.einsum("nij,nj->ni", G_bar(e), ep_t),
                               rtol=1e-13, atol=1e-13)


def test_g_global_is_a_g_bar_and_gives_omega_global():
    """G = A G-bar (both map theta_dot to the angular velocity), G G^T = 4 I, G theta = 0."""
    from trackchain.kinematics import G_global

    rng = np.random.default_rng(5)
    ep = rng.normal(size=(20, 4))
    ep_t = rng.normal(size=(20, 4))
    e = ep / np.linalg.norm(ep, axis=1, keepdims=True)
    G = G_global(ep)
    np.testing.assert_allclose(G, rotation_from_ep(ep) @ G_bar(e), atol=1e-13)
    np.testing.assert_allclose(G @ np.swapaxes(G, 1, 2), np.broadcast_to(4 * np.eye(3),
                                                                           (20, 3, 3)),
                               atol=1e-13)
    np.testing.assert_allclose((G @ e[:, :, None])[..., 0], 0, atol=1e-14)
    np.testing.assert_allclose((G @ ep_t[:, :, None])[..., 0], omega_global(ep, ep_t),
                               rtol=1e-13, atol=1e-13)


def test_rotation_from_vector_is_rodrigues():
    """Reference: Rodrigues' formula A = I + sin(a) K + (1 - cos(a)) K^2 (K the unit axis'
    cross-product matrix), for angles from 0 to 3 rad; the zero vector gives I."""
    from trackchain.kinematics import rotation_from_vector, skew

    rng = np.random.default_rng(7)
    axes = rng.normal(size=(20, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = np.linspace(0.0, 3.0, 20)
    K = skew(axes)
    ref = (np.eye(3) + np.sin(angles)[:, None, None] * K
           + (1 - np.cos(angles))[:, None, None] * K @ K)
    np.testing.assert_allclose(rotation_from_vector(axes * angles[:, None]), ref, atol=1e-14)
