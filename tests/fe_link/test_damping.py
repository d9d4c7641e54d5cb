"""Modal damping ratios from the paper's Table II (experimental modal analysis).

Reference: the paper's Table II damping ratios, written out here in percent (not read from
the packaged JSON), so that a wrong unit conversion or a wrong table is caught.
"""

import numpy as np
import pytest

from trackchain.fe_link.link import modal_damping_ratios
from trackchain.params import ParameterError

TABLE_II_PERCENT = [0.2122, 0.1740, 0.1692, 0.2250, 0.1081, 0.3192, 0.0840, 0.1827, 0.1197,
                    0.2716]


def test_first_ratio_is_dimensionless():
    assert modal_damping_ratios(1)[0] == pytest.approx(0.002122, rel=1e-12)


@pytest.mark.parametrize("n", range(1, 11))
def test_ratios_are_table_ii_percent_over_100(n):
    zeta = modal_damping_ratios(n)
    assert zeta.shape == (n,)
    assert zeta.dtype == np.float64
    np.testing.assert_allclose(zeta, np.array(TABLE_II_PERCENT[:n]) * 1e-2, rtol=1e-12)
    assert np.all((zeta > 5e-4) & (zeta < 5e-3))  # lightly damped steel link: 0.08-0.32 %


@pytest.mark.parametrize("n", [0, -1, 11, 100, 2.0, "3", None, True])
def test_out_of_range_is_refused_naming_modes_and_range(n):
    with pytest.raises(ParameterError, match=r"modes = .*\[1, 10\]"):
        modal_damping_ratios(n)
