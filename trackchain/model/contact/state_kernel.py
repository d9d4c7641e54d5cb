"""The bodies' states for the contact, compiled (numba): the same arithmetic, in the same
order, as ``coupling.predict_positions``, ``kinematics.rotation_from_ep`` and
``kinematics.omega_global`` (tests/model/contact/test_state_kernel.py checks bit-identity)."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def body_states(q: np.ndarray, qt: np.ndarray, qtt: np.ndarray, h: float):
    """Positions (n, 3) m predicted by q + h q_t + h^2/2 q_tt (h = 0: as given), rotations
    (n, 3, 3) body -> global and angular velocities (n, 3) rad/s global, from the
    coordinates (n, 7) (position, Euler parameters) and their rates; velocities (n, 3)."""
    n = q.shape[0]
    R = np.empty((n, 3))
    A = np.empty((n, 3, 3))
    v = np.empty((n, 3))
    w = np.empty((n, 3))
    hh = 0.5 * h * h
    e = np.empty(4)
    for i in range(n):
        for j in range(7):
            x = q[i, j]
            if h != 0.0:
                x = x + h * qt[i, j] + hh * qtt[i, j]
            if j < 3:
                R[i, j] = x
                v[i, j] = qt[i, j]
            else:
                e[j - 3] = x
        nrm = np.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2] + e[3] * e[3])
        e0, e1, e2, e3 = e[0] / nrm, e[1] / nrm, e[2] / nrm, e[3] / nrm
        A[i, 0, 0] = e0**2 + e1**2 - e2**2 - e3**2
        A[i, 0, 1] = 2 * (e1 * e2 - e0 * e3)
        A[i, 0, 2] = 2 * (e1 * e3 + e0 * e2)
        A[i, 1, 0] = 2 * (e1 * e2 + e0 * e3)
        A[i, 1, 1] = e0**2 - e1**2 + e2**2 - e3**2
        A[i, 1, 2] = 2 * (e2 * e3 - e0 * e1)
        A[i, 2, 0] = 2 * (e1 * e3 - e0 * e2)
        A[i, 2, 1] = 2 * (e2 * e3 + e0 * e1)
        A[i, 2, 2] = e0**2 - e1**2 - e2**2 + e3**2
        d0, d1, d2, d3 = qt[i, 3], qt[i, 4], qt[i, 5], qt[i, 6]
        w[i, 0] = 2 * (-e1 * d0 + e0 * d1 - e3 * d2 + e2 * d3)
        w[i, 1] = 2 * (-e2 * d0 + e3 * d1 + e0 * d2 - e1 * d3)
        w[i, 2] = 2 * (-e3 * d0 - e2 * d1 + e1 * d2 + e0 * d3)
    return R, A, v, w
