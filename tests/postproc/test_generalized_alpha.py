"""Generalized-alpha's damping and period error in closed form
(trackchain.postproc.generalized_alpha).

References: the trapezoidal rule at spectral radius 1 (no damping, apparent frequency
2 atan(omega h / 2) / h); the spectral radius at infinite frequency; second-order accuracy
(the damping vanishes like (omega h)^3). Exudyn's own solver against these:
tests/model/test_integrator.py.
"""

import numpy as np
import pytest

from trackchain.postproc.generalized_alpha import algorithmic_damping, amplification

OMEGA_H = np.array([0.05, 0.3, 0.9, 1.5, 3.7])


def test_trapezoidal_limit():
    """rho = 1: no damping, and the trapezoidal rule's period error."""
    xi, ratio = algorithmic_damping(OMEGA_H, 1.0)
    np.testing.assert_allclose(xi, 0.0, atol=1e-12)
    np.testing.assert_allclose(ratio, 2 * np.arctan(OMEGA_H / 2) / OMEGA_H, rtol=1e-12)


@pytest.mark.parametrize("rho", [0.0, 0.6, 0.8, 0.9])
def test_spectral_radius_and_low_frequency(rho):
    """The largest eigenvalue's modulus tends to rho at infinite omega h; the damping
    grows with omega h and vanishes like (omega h)^3 at low omega h (second-order accuracy:
    the ratio of damping at halved omega h tends to 8)."""
    ev = np.linalg.eigvals(amplification(np.array([1e5]), rho))
    assert np.abs(ev).max() == pytest.approx(rho, abs=1e-3)
    xi, ratio = algorithmic_damping(OMEGA_H, rho)
    if rho < 1:
        assert np.all(np.diff(xi) > 0)
        x1, _ = algorithmic_damping(np.array([0.02, 0.01]), rho)
        assert x1[0] / x1[1] == pytest.approx(8.0, rel=0.02)
    assert np.all(ratio < 1) and np.all(np.diff(ratio) < 0)


def test_bad_rho():
    with pytest.raises(ValueError, match="rho"):
        algorithmic_damping(OMEGA_H, 1.2)
