"""Stress measures of known states (closed form) and their invariance under rotation."""

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from trackchain.fe_link.stress import max_shear, principal_stresses, von_mises

KNOWN = [  # (Voigt [xx, yy, zz, xy, yz, zx], von Mises, max shear)
    ([100.0, 0, 0, 0, 0, 0], 100.0, 50.0),  # uniaxial
    ([0, 0, 0, 40.0, 0, 0], np.sqrt(3) * 40.0, 40.0),  # pure shear
    ([70.0, 70.0, 70.0, 0, 0, 0], 0.0, 0.0),  # hydrostatic
    ([50.0, -50.0, 0, 0, 0, 0], np.sqrt(3) * 50.0, 50.0),  # pure shear, principal axes
    ([100.0, 100.0, 0, 0, 0, 0], 100.0, 50.0),  # equibiaxial
]


@pytest.mark.parametrize("s, vm, tau", KNOWN)
def test_known_states(s, vm, tau):
    s = np.array(s)
    assert von_mises(s) == pytest.approx(vm, abs=1e-9)
    assert max_shear(s) == pytest.approx(tau, abs=1e-9)


def test_principal_stresses_of_a_shear_state():
    p = principal_stresses(np.array([0, 0, 0, 30.0, 0, 0]))
    np.testing.assert_allclose(p, [30.0, 0.0, -30.0], atol=1e-12)


def _rotation(angles):
    a, b, c = angles
    Rx = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    Ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    Rz = np.array([[np.cos(c), -np.sin(c), 0], [np.sin(c), np.cos(c), 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


@settings(max_examples=50)
@given(st.lists(st.floats(-1e8, 1e8), min_size=6, max_size=6),
       st.lists(st.floats(-3.2, 3.2), min_size=3, max_size=3))
@example([0.0, 0.0, 0.0, 0.0, 4.0, 0.0], [0.0, 0.0, 7.387600227880292e-162])  # 2026-12-21:
# LAPACK gave +-4.011 for this pure shear turned by 7e-162 (a 3e-161 component)
def test_measures_are_invariant_under_rotation(s, angles):
    s = np.array(s)
    T = np.array([[s[0], s[3], s[5]], [s[3], s[1], s[4]], [s[5], s[4], s[2]]])
    R = _rotation(angles)
    Tr = R @ T @ R.T
    sr = np.array([Tr[0, 0], Tr[1, 1], Tr[2, 2], Tr[0, 1], Tr[1, 2], Tr[0, 2]])
    scale = 1e-9 * max(1.0, np.abs(s).max())
    assert von_mises(sr) == pytest.approx(von_mises(s), abs=scale * 10)
    assert max_shear(sr) == pytest.approx(max_shear(s), abs=scale * 10)
    np.testing.assert_allclose(principal_stresses(sr), principal_stresses(s), atol=scale * 10)
    # von Mises from principal stresses (independent formula)
    p = principal_stresses(s)
    vm_p = np.sqrt(0.5 * ((p[0] - p[1]) ** 2 + (p[1] - p[2]) ** 2 + (p[2] - p[0]) ** 2))
    assert von_mises(s) == pytest.approx(vm_p, abs=scale * 10)
