"""Contact laws and contact geometry as pure numpy functions (broadcasting over any shape).

Sign conventions: a penetration ``delta`` > 0 means overlap (m); a normal force is >= 0 (N)
and pushes the bodies apart; ``normal`` vectors point from the surface towards the
contacting body.
"""

from __future__ import annotations

import numpy as np


def kelvin_voigt(delta: np.ndarray, delta_dot: np.ndarray, stiffness: float,
                 damping: float) -> np.ndarray:
    """Normal force max(0, K delta + D delta_dot) where delta > 0, else 0 (never pulling), N."""
    f = stiffness * delta + damping * delta_dot
    return np.where(delta > 0, np.maximum(f, 0.0), 0.0)


def hunt_crossley(delta: np.ndarray, delta_dot: np.ndarray, stiffness: float, exponent: float,
                  c: float) -> np.ndarray:
    """Normal force K delta^n (1 + c delta_dot), >= 0, continuous at first touch, N."""
    d = np.maximum(delta, 0.0)
    return np.maximum(stiffness * d**exponent * (1.0 + c * delta_dot), 0.0)


def coulomb(slip: np.ndarray, normal_force: np.ndarray, mu: np.ndarray | float,
            v_reg: float) -> np.ndarray:
    """Regularised Coulomb friction force (..., k) opposing the slip velocity (..., k).

    |F| = mu F_n |v| / v_reg below v_reg (viscous), mu F_n above; ``mu`` may be (k,) for
    anisotropic friction (each component scaled by its coefficient); ``v_reg`` (m/s) a scalar
    or an array broadcasting against slip[..., :1].
    """
    speed = np.linalg.norm(slip, axis=-1, keepdims=True)
    return -np.asarray(mu) * normal_force[..., None] * slip / np.maximum(speed, v_reg)


def circle_on_segment(center: np.ndarray, radius: float, half_length: float,
                      height: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A circle (wheel) against the top of a straight segment (rail), in the segment's plane.

    The segment runs over x in [-half_length, half_length] at y = height; contact is on its
    upper side. center (..., 2) m. Surface contact when the circle's centre lies above the
    segment, edge contact (the segment's end) otherwise.
    Returns penetration (...,), normal (..., 2) from segment to circle, and the contact point
    on the segment (..., 2).
    """
    qx = np.clip(center[..., 0], -half_length, half_length)
    q = np.stack([qx, np.full_like(qx, height)], axis=-1)
    d = center - q
    dist = np.linalg.norm(d, axis=-1)
    above = center[..., 1] > height
    normal = np.where(dist[..., None] > 0, d / np.maximum(dist, 1e-300)[..., None], [0.0, 1.0])
    delta = np.where(above, radius - dist, -1.0)
    return delta, normal, q


def tooth_gap(u: np.ndarray, pitch_radius: float, teeth: int, phase: float, bushing: float,
              clearance: float, flank_angle: float, tooth_height: float
              ) -> tuple[np.ndarray, np.ndarray]:
    """A bushing (circle) in the tooth gaps of a sprocket, in the sprocket's plane.

    u (..., 2) m: bushing centre in the sprocket frame. Gaps are centred on the pitch circle at
    angles phase + j 2 pi / teeth. Each gap has a seating surface (concave arc of radius
    bushing + clearance about the gap centre) and two straight flanks tangent to it, opening
    outwards at ``flank_angle`` (rad) from the radial direction, up to ``tooth_height`` above
    the pitch circle. A bushing at the gap centre has the clearance all round.
    Returns penetrations (..., 3) for [seat, left flank, right flank] and the normals
    (..., 3, 2) (sprocket frame) of the force on the bushing.
    """
    pitch = 2 * np.pi / teeth
    ang = np.arctan2(u[..., 1], u[..., 0])
    j = np.round((ang - phase) / pitch)
    a = phase + j * pitch
    er = np.stack([np.cos(a), np.sin(a)], -1)
    et = np.stack([-np.sin(a), np.cos(a)], -1)
    w = u - pitch_radius * er
    wr, wt = np.sum(w * er, -1), np.sum(w * et, -1)
    dist = np.hypot(wr, wt)
    seat_r = bushing + clearance
    sa, ca = np.sin(flank_angle), np.cos(flank_angle)
    delta = np.full(u.shape[:-1] + (3,), -1.0)
    normal = np.zeros(u.shape[:-1] + (3, 2))
    beyond = []
    for k, s in ((1, 1.0), (2, -1.0)):
        # flank tangent to the seat circle, opening outwards at flank_angle from the radial
        # direction; n: unit normal into the gap, d: direction up the flank, (r, t) coords
        nr, nt = sa, -s * ca
        dr, dt = ca, s * sa
        along = (wr + seat_r * nr) * dr + (wt + seat_r * nt) * dt  # beyond the tangent point
        on = (along > 0) & (wr < tooth_height)
        beyond.append(along > 0)
        delta[..., k] = np.where(on, -clearance - (nr * wr + nt * wt), -1.0)
        normal[..., k, :] = nr * er + nt * et
    seat = ~(beyond[0] | beyond[1]) & (dist < seat_r + bushing)  # between the tangent points
    delta[..., 0] = np.where(seat, dist - clearance, -1.0)
    normal[..., 0, :] = -w / np.maximum(dist, 1e-300)[..., None]
    return delta, normal


def side_stop(z_rel: np.ndarray, clearance: float) -> np.ndarray:
    """Signed lateral penetration beyond the free play: sign(z) (|z| - c) where |z| > c, else
    0 (m). The restoring force is -K * this."""
    excess = np.abs(z_rel) - clearance
    return np.where(excess > 0, np.sign(z_rel) * excess, 0.0)


def ground_gap(point: np.ndarray, height: np.ndarray, slope: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
    """Penetration (...,) m and unit normal (..., 3) of points (..., 3) into a road whose
    surface, constant along Z, has height ``height`` and slope dh/dx ``slope`` below each
    point. The normal is the surface's, (-h', 1, 0) / sqrt(1 + h'^2); the penetration is the
    vertical overlap times its cosine, the normal distance to the tangent plane (exact on a flat
    road, off by O(delta^2 kappa) on one of curvature kappa)."""
    c = 1.0 / np.sqrt(1.0 + slope**2)
    normal = np.stack([-slope * c, c, np.zeros_like(c)], axis=-1)
    return (height - point[..., 1]) * c, normal
