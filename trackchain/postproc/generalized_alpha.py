"""Generalized-alpha's own damping and period error on an undamped mode, in closed form
(Chung & Hulbert 1993): what a run's integrator does to a flexible link's modes at omega h
(docs/flexible.md section 16; Exudyn's solver checked against it in
tests/model/test_integrator.py).
"""

from __future__ import annotations

import numpy as np


def ga_parameters(rho: float) -> tuple[float, float, float, float]:
    """alpha_m, alpha_f, gamma, beta of generalized-alpha for spectral radius ``rho`` at
    infinite frequency (Chung & Hulbert 1993, Eq. 25; second-order accurate)."""
    if not 0.0 <= rho <= 1.0:
        raise ValueError(f"rho = {rho!r}: the spectral radius must lie in [0, 1]")
    am, af = (2 * rho - 1) / (rho + 1), rho / (rho + 1)
    gamma = 0.5 - am + af
    return am, af, gamma, 0.25 * (1 - am + af) ** 2


def amplification(omega_h, rho: float) -> np.ndarray:
    """The one-step amplification matrices (..., 3, 3) of [x, h v, h^2 a] for the undamped
    oscillator x'' + omega^2 x = 0 at omega h = ``omega_h`` (any shape)."""
    am, af, g, b = ga_parameters(rho)
    w2 = np.asarray(omega_h, float) ** 2
    one, zero = np.ones_like(w2), np.zeros_like(w2)
    # x1 = x0 + v0 + (1/2 - b) a0 + b a1; v1 = v0 + (1 - g) a0 + g a1;
    # (1 - am) a1 + am a0 + w2 ((1 - af) x1 + af x0) = 0
    lhs = np.stack([np.stack([one, zero, -b * one], -1), np.stack([zero, one, -g * one], -1),
                    np.stack([(1 - af) * w2, zero, (1 - am) * one], -1)], -2)
    rhs = np.stack([np.stack([one, one, (0.5 - b) * one], -1),
                    np.stack([zero, one, (1 - g) * one], -1),
                    np.stack([-af * w2, zero, -am * one], -1)], -2)
    return np.linalg.solve(lhs, rhs)


def algorithmic_damping(omega_h, rho: float) -> tuple[np.ndarray, np.ndarray]:
    """The integrator's own damping ratio and its period's ratio to the exact one's
    (apparent frequency over the true, below 1 = slower), both (...) for the undamped modes
    at omega h = ``omega_h`` (rad; Chung & Hulbert's measures, from the principal roots of
    :func:`amplification`). Zero damping and 2 atan(omega h / 2) / (omega h) at rho = 1
    (the trapezoidal rule)."""
    ev = np.linalg.eigvals(amplification(omega_h, rho))
    pick = np.argmax(np.abs(ev.imag), -1)
    lam = np.take_along_axis(ev, pick[..., None], -1)[..., 0]
    phase = np.abs(np.angle(lam))
    xi = -np.log(np.abs(lam)) / phase
    return xi, phase / np.asarray(omega_h, float)
