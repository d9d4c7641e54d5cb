"""Rigid-body kinematics with Euler parameters (docs/model.md section 1), pure numpy.

theta = [e0, e1, e2, e3]; A (body -> global); G-bar with omega-bar = G-bar theta_dot,
alpha-bar = G-bar theta_ddot, G-bar G-bar^T = 4 I.
"""

from __future__ import annotations

import numpy as np

G = 9.81  # m/s^2, gravity's magnitude
GRAVITY = np.array([0.0, -G, 0.0])  # m/s^2, global (Y up)


def rotation_from_ep(ep: np.ndarray) -> np.ndarray:
    """Rotation matrices (n, 3, 3) body->global from Euler parameters (n, 4) (normalised)."""
    e = ep / np.linalg.norm(ep, axis=-1, keepdims=True)
    e0, e1, e2, e3 = np.moveaxis(e, -1, 0)
    rows = [[e0**2 + e1**2 - e2**2 - e3**2, 2 * (e1 * e2 - e0 * e3), 2 * (e1 * e3 + e0 * e2)],
            [2 * (e1 * e2 + e0 * e3), e0**2 - e1**2 + e2**2 - e3**2, 2 * (e2 * e3 - e0 * e1)],
            [2 * (e1 * e3 - e0 * e2), 2 * (e2 * e3 + e0 * e1), e0**2 - e1**2 - e2**2 + e3**2]]
    return np.stack([np.stack(r, -1) for r in rows], -2)


def rotation_from_vector(theta: np.ndarray) -> np.ndarray:
    """Rotation matrices (n, 3, 3) of rotation vectors theta (n, 3) rad (axis times angle),
    through the Euler parameters [cos(|theta|/2), sin(|theta|/2) theta/|theta|]."""
    angle = np.linalg.norm(theta, axis=-1, keepdims=True)
    half = 0.5 * np.sinc(angle / (2 * np.pi))  # sin(|theta|/2) / |theta|, 1/2 at 0
    return rotation_from_ep(np.concatenate([np.cos(angle / 2), half * theta], axis=-1))


def G_bar(ep: np.ndarray) -> np.ndarray:
    """G-bar (..., 3, 4): body angular velocity = G-bar theta_dot."""
    e0, e1, e2, e3 = np.moveaxis(ep, -1, 0)
    return 2 * np.stack([np.stack([-e1, e0, e3, -e2], -1),
                         np.stack([-e2, -e3, e0, e1], -1),
                         np.stack([-e3, e2, -e1, e0], -1)], -2)


def G_global(ep: np.ndarray) -> np.ndarray:
    """G (..., 3, 4): global angular velocity = G theta_dot (see :func:`omega_global`), for
    Euler parameters ep (..., 4), normalised first; G G^T = 4 I."""
    e = ep / np.linalg.norm(ep, axis=-1, keepdims=True)
    e0, e1, e2, e3 = np.moveaxis(e, -1, 0)
    return 2 * np.stack([np.stack([-e1, e0, -e3, e2], -1),
                         np.stack([-e2, e3, e0, -e1], -1),
                         np.stack([-e3, -e2, e1, e0], -1)], -2)


def omega_global(ep: np.ndarray, ep_t: np.ndarray) -> np.ndarray:
    """Angular velocity (..., 3) rad/s in global components, 2 G theta_dot with the global
    G = [[-e1, e0, -e3, e2], [-e2, e3, e0, -e1], [-e3, -e2, e1, e0]] (= A G-bar theta_dot).
    ep (..., 4) is normalised first, ep_t (..., 4) is used as given: exact when ep_t is
    tangent to the unit sphere (ep . ep_t = 0), as the solver's rates are; for a predicted,
    slightly non-unit ep the error is of second order in the prediction step."""
    e = ep / np.linalg.norm(ep, axis=-1, keepdims=True)
    e0, e1, e2, e3 = np.moveaxis(e, -1, 0)
    d0, d1, d2, d3 = np.moveaxis(ep_t, -1, 0)
    return 2 * np.stack([-e1 * d0 + e0 * d1 - e3 * d2 + e2 * d3,
                         -e2 * d0 + e3 * d1 + e0 * d2 - e1 * d3,
                         -e3 * d0 - e2 * d1 + e1 * d2 + e0 * d3], -1)


def omega_body(ep: np.ndarray, ep_t: np.ndarray) -> np.ndarray:
    """G-bar(ep) ep_t (..., 3): the body-frame angular velocity for Euler-parameter rates
    ep_t (or the angular acceleration for ep_tt), ep (..., 4) normalised first; one
    expression (faster than building G-bar)."""
    e = ep / np.linalg.norm(ep, axis=-1, keepdims=True)
    e0, e1, e2, e3 = np.moveaxis(e, -1, 0)
    d0, d1, d2, d3 = np.moveaxis(ep_t, -1, 0)
    return 2 * np.stack([-e1 * d0 + e0 * d1 + e3 * d2 - e2 * d3,
                         -e2 * d0 - e3 * d1 + e0 * d2 + e1 * d3,
                         -e3 * d0 + e2 * d1 - e1 * d2 + e0 * d3], -1)


def skew(u: np.ndarray) -> np.ndarray:
    """Skew matrices (..., 3, 3) with skew(u) v = u x v."""
    z = np.zeros(u.shape[:-1])
    return np.stack([np.stack([z, -u[..., 2], u[..., 1]], -1),
                     np.stack([u[..., 2], z, -u[..., 0]], -1),
                     np.stack([-u[..., 1], u[..., 0], z], -1)], -2)
