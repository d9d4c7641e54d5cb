"""Clamped static FE snapshots: linear and odd-symmetric in the load, zero for no load."""

import numpy as np
import pytest

from trackchain.fe_link.link import build_link
from trackchain.params import load_params
from trackchain.postproc.static_fe import clamped_static_von_mises


@pytest.fixture(scope="module")
def fe():
    return build_link(load_params().link, "coarse")


def test_linear_and_symmetric_in_the_load(fe):
    F = np.array([0.0, -2.0e4, 0.0])
    vm1 = clamped_static_von_mises(fe, "rail_tops", F)
    vm2 = clamped_static_von_mises(fe, "rail_tops", 2 * F)
    np.testing.assert_allclose(vm2, 2 * vm1, rtol=1e-9, atol=1e-6)
    np.testing.assert_allclose(clamped_static_von_mises(fe, "rail_tops", -F), vm1, rtol=1e-9)
    assert vm1.max() > 1e5
    assert np.all(clamped_static_von_mises(fe, "rail_tops", np.zeros(3)) == 0)
