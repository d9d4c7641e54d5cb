"""The bodies' states the contact is evaluated on and the forces it returns (the types every
part of the contact shares), and two small vector helpers."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class BodyStates:
    """Rigid-body states: centre of mass R (n, 3) m, rotation A (n, 3, 3) body->global,
    velocity v (n, 3) m/s, angular velocity w (n, 3) rad/s (global components)."""

    R: np.ndarray
    A: np.ndarray
    v: np.ndarray
    w: np.ndarray

    def take(self, rows) -> BodyStates:
        """The states of the bodies ``rows`` (index array)."""
        return BodyStates(self.R[rows], self.A[rows], self.v[rows], self.w[rows])


@dataclass(frozen=True)
class ContactForces:
    """per_kind (6, n_links, 3) N global force of each kind on each link; moments
    (6, n_links, 3) N m its moment about the link's centre of mass (global); link_force/
    link_torque (n_links, 3) resultant at each link's centre of mass; wheel_force/wheel_torque
    (n_wheels, 3) on the wheels (about their centres); link_R (n_links, 3) m the links'
    centres of mass the moments are taken about.

    Where the forces act, for the link's stress (docs/link-stress.md section 21), from the
    contact evaluation itself (with the implicit coupling: of the linearisation point, whose
    corrected forces differ from them by the step's linear change): ground_points
    (n_links, 9, 3) N each grouser point's ground force, global (sums to per_kind's ground);
    rail_contacts (n_links, 2, 6) per rail (0: z < 0, 1: z > 0) the sums over its wheel
    contacts (idler, rollers, carrier; not the side stops) of the normal force fn, N, of fn x
    and fn x^2 (x the contact's station along the rail, link frame, m) and the force (3) on
    the link, global N. None where not evaluated (the zero forces before the first step)."""

    per_kind: np.ndarray
    moments: np.ndarray
    link_force: np.ndarray
    link_torque: np.ndarray
    wheel_force: np.ndarray
    wheel_torque: np.ndarray
    link_R: np.ndarray
    ground_points: np.ndarray | None = None
    rail_contacts: np.ndarray | None = None


def application_points(F: np.ndarray, M: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Points (..., 3) m where the forces F (..., 3) N with moments M (..., 3) N m about the
    centres of mass R (broadcasting) act: the point on each resultant's line nearest the
    centre of mass (r x F = M with r perpendicular to F); NaN where F = 0."""
    f2 = np.sum(F**2, -1, keepdims=True)
    return np.where(f2 > 0, R + cross(F, M) / np.maximum(f2, 1e-30), np.nan)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product over the last axis (3), broadcasting; faster than np.cross here."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    np.subtract(a1 * b2, a2 * b1, out=out[..., 0])
    np.subtract(a2 * b0, a0 * b2, out=out[..., 1])
    np.subtract(a0 * b1, a1 * b0, out=out[..., 2])
    return out
