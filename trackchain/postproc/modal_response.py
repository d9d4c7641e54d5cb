"""Modal response of the elastic link coordinates (Eq. 25-27), free of Exudyn.

P_k'' + 2 zeta_k omega_k P_k' + omega_k^2 P_k = Q_k(t), solved by the Duhamel integral
(docs/link-stress.md section 12). Two evaluations:

- :func:`duhamel_simpson`, the paper's: the convolution integral by composite Simpson's rule
  at every output time, O(n^2): the reference;
- :func:`duhamel_recursive`, exact for a load that is linear between samples (the
  Nigam-Jennings recurrence), O(n), vectorised over any trailing axes (links, modes).

Arrays: time first; Q (n_t, ...) in N (modal force per unit modal mass), omega and zeta
broadcast against the trailing axes.
"""

from __future__ import annotations

import numpy as np


def _check(t_or_dt, Q: np.ndarray, omega, zeta) -> tuple[np.ndarray, np.ndarray]:
    omega = np.asarray(omega, float)
    zeta = np.asarray(zeta, float)
    if np.any(omega <= 0):
        raise ValueError("omega: must be > 0 (elastic modes only)")
    if np.any((zeta < 0) | (zeta >= 1)):
        raise ValueError("zeta: must lie in [0, 1) (underdamped modes)")
    if Q.ndim < 1 or Q.shape[0] < 2:
        raise ValueError("Q: needs at least two time samples along axis 0")
    return omega, zeta


def free_response(t: np.ndarray, omega, zeta, P0, Pd0) -> np.ndarray:
    """Homogeneous solution from P(0) = P0, P'(0) = Pd0: (n_t, ...)."""
    t = np.asarray(t, float).reshape((-1,) + (1,) * np.ndim(omega))
    wd = omega * np.sqrt(1 - zeta**2)
    e = np.exp(-zeta * omega * t)
    return e * (P0 * np.cos(wd * t) + (Pd0 + zeta * omega * P0) / wd * np.sin(wd * t))


def duhamel_simpson(t: np.ndarray, Q: np.ndarray, omega, zeta, P0=0.0, Pd0=0.0) -> np.ndarray:
    """Duhamel integral by composite Simpson's rule (Simpson 3/8 on the last three intervals
    when the count is odd, trapezoid for a single interval); uniform t (n_t,) s."""
    omega, zeta = _check(t, Q, omega, zeta)
    t = np.asarray(t, float)
    h = t[1] - t[0]
    wd = omega * np.sqrt(1 - zeta**2)
    P = free_response(t, omega, zeta, P0, Pd0) * np.ones_like(Q)
    for i in range(1, len(t)):
        s = (t[i] - t[: i + 1]).reshape((-1,) + (1,) * (Q.ndim - 1))
        g = Q[: i + 1] * np.exp(-zeta * omega * s) * np.sin(wd * s)  # (i+1, ...)
        P[i] += _simpson(g, h) / wd
    return P


def _simpson(g: np.ndarray, h: float) -> np.ndarray:
    n = len(g) - 1  # intervals
    if n == 1:
        return 0.5 * h * (g[0] + g[1])
    if n % 2 == 0:
        return h / 3 * (g[0] + g[-1] + 4 * g[1:-1:2].sum(0) + 2 * g[2:-1:2].sum(0))
    head = _simpson(g[:-3], h) if n > 3 else 0.0
    tail = 3 * h / 8 * (g[-4] + 3 * g[-3] + 3 * g[-2] + g[-1])
    return head + tail


def duhamel_recursive(dt: float, Q: np.ndarray, omega, zeta, P0=0.0, Pd0=0.0,
                      load: str = "linear", compiled: bool = False
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Exact response to a load given at samples dt apart (Nigam-Jennings).

    ``load``: ``linear`` between samples (samples of a varying load, the output-step
    records), or ``held``: sample i + 1 acted unchanged over the interval (t_i, t_{i+1}]
    (the simulation's every-step loads, each held over its step). Returns P and P' (n_t, ...).
    The recurrence [P, P']_{i+1} = A [P, P']_i + b_i Q_i + b_{i+1} Q_{i+1} is the exact
    solution over each interval (Nigam & Jennings 1969; the coefficients derived here from
    the particular solution of a linear load; a held load is the linear one with
    Q_i = Q_{i+1}). ``compiled``: the loop compiled, for Q (n_t, n) (the same arithmetic).
    """
    if load not in ("linear", "held"):
        raise ValueError(f"load = {load!r}: must be linear or held")
    omega, zeta = _check(dt, Q, omega, zeta)
    w, z = omega, zeta
    wd = w * np.sqrt(1 - z**2)
    e = np.exp(-z * w * dt)
    s, c = np.sin(wd * dt), np.cos(wd * dt)
    zr = z / np.sqrt(1 - z**2)
    # homogeneous transition
    a11 = e * (zr * s + c)
    a12 = e * s / wd
    a21 = -w / np.sqrt(1 - z**2) * e * s
    a22 = e * (c - zr * s)
    # load terms, exact for a load linear over the interval: for f = a + b tau the particular
    # solution is x_p = b tau / w^2 + (a / w^2 - 2 z b / w^3), plus the homogeneous part that
    # cancels x_p(0), x_p'(0). Q_i enters with (a, b) = (1, -1/dt), Q_{i+1} with (0, 1/dt).
    def load_terms(a, b):
        xp0 = a / w**2 - 2 * z * b / w**3
        vp = b / w**2
        x1 = vp * dt + xp0 - (a11 * xp0 + a12 * vp)
        v1 = vp - (a21 * xp0 + a22 * vp)
        return x1, v1

    b11, b21 = load_terms(1.0, -1.0 / dt)
    b12, b22 = load_terms(0.0, 1.0 / dt)
    if load == "held":  # Q_{i+1} over the whole interval: its weight is both coefficients'
        b11, b12, b21, b22 = 0.0 * b11, b11 + b12, 0.0 * b21, b21 + b22
    P = np.empty(Q.shape)
    V = np.empty(Q.shape)
    P[0] = P0
    V[0] = Pd0
    if compiled and Q.ndim == 2:  # the same recurrence compiled (bit-identical; 30x faster)
        from trackchain.postproc.kernels import duhamel_loop

        c = [np.broadcast_to(np.asarray(x, float), Q.shape[1:]).copy()
             for x in (a11, a12, a21, a22, b11, b12, b21, b22)]
        duhamel_loop(P, V, np.ascontiguousarray(Q, dtype=float), *c)
        return P, V
    for i in range(len(Q) - 1):  # a time loop over whole arrays (links x modes)
        P[i + 1] = a11 * P[i] + a12 * V[i] + b11 * Q[i] + b12 * Q[i + 1]
        V[i + 1] = a21 * P[i] + a22 * V[i] + b21 * Q[i] + b22 * Q[i + 1]
    return P, V
