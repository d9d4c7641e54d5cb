"""Euler-parameter kinematics (MODEL.md section 1). Reference: the identities of the
definitions themselves (G-bar G-bar^T = 4 I, omega = A omega-bar, A orthonormal)."""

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
