"""h-convergence of the link's free-free frequencies on the paper mesh's own geometry (slow).

The paper mesh (1488 hex8) is refined 0, 1, 2 times by :func:`trackchain.fe_link.refine.
subdivide` (1488, 11904, 95232 elements; 7455, 47244, 330942 dofs), same solid and density,
consistent mass, first ten elastic modes followed by MAC; f_h = f_inf + C h^p through the three
levels (scripts/link_convergence.py writes the same study to benchmarks/link_convergence.json).
About 3 minutes per formulation, 2.4 GB.

References and tolerances:
- monotone decrease: for the standard (conforming) brick the refined spaces are nested, so by
  the min-max principle every eigenvalue can only decrease; the incompatible brick is
  non-conforming, so for it this is an observed property, asserted for every matched mode.
- fitted order: eigenvalues of trilinear elements converge as h^2 for smooth eigenfunctions
  and as h^(2 alpha) where the eigenfunctions are singular; the link has re-entrant 270 degree
  edges (grousers, rails on the plate: alpha ~ 0.54) and crack-like fronts (the bushing's end
  faces lie against the bosses unbonded: alpha = 0.5), so p -> ~1 as h -> 0. The band
  0.75 <= p <= 1.25 for the incompatible brick is that first-order regime with +-0.25 for what
  three levels cannot separate from higher-order terms. The standard brick starts from a
  locked (too stiff) mesh whose locking error decays faster, so its apparent order lies higher,
  between 1 and 2 (2: the element's smooth order).
- measured values (the run in the benchmark file): the solvers converge to ~1e-10 in
  frequency (relative residual 1e-7), far below the rounding of the values written here, so
  the tolerances are that rounding: frequencies (to 1 mHz) rtol 2e-6, order (4 decimals)
  1e-3, paper-mesh error (3 decimals of a percent) 1e-3 percentage points.
- both formulations converge to the same continuum (same geometry): their limits must agree
  to a fraction of the paper mesh's error (4-6 %); 1 % is asserted for modes 1-9. Mode 10 of
  the standard brick changes shape along the levels (MAC 0.82 against the level below: it
  mixes with mode 11, 2.5 % above it) and is left out of that comparison.
"""

import numpy as np
import pytest

from trackchain.fe_link.convergence import convergence_study
from trackchain.params import load_params

pytestmark = pytest.mark.slow

LINK = load_params().link
MEASURED = {  # the run of benchmarks/link_convergence.json
    "incompatible": {
        "f": [[566.255, 629.229, 901.380, 1263.669, 1424.061, 1430.590, 1633.533, 1924.152,
               2128.413, 2352.827],
              [551.535, 615.261, 884.453, 1225.728, 1384.609, 1403.746, 1592.231, 1871.009,
               2060.084, 2280.858],
              [543.532, 608.503, 874.869, 1207.109, 1364.404, 1390.568, 1573.887, 1846.164,
               2029.661, 2246.103]],
        "p": [0.8792, 1.0477, 0.8207, 1.0271, 0.9653, 1.0265, 1.1708, 1.0970, 1.1673, 1.0501],
        "error_percent": [6.041, 4.493, 4.525, 6.265, 6.021, 3.827, 4.765, 5.470, 6.142,
                          6.287],
    },
    "standard": {
        "f": [[591.727, 707.009, 1083.883, 1385.950, 1576.165, 1717.968, 1871.081, 2247.064,
               2256.732, 2596.745],
              [559.941, 638.946, 937.975, 1264.417, 1430.508, 1489.528, 1660.840, 1968.356,
               2104.295, 2383.319],
              [546.194, 615.334, 890.037, 1218.567, 1377.870, 1414.296, 1592.768, 1873.812,
               2044.777, 2280.734]],
        "p": [1.2092, 1.5273, 1.6058, 1.4063, 1.4684, 1.6024, 1.6269, 1.5597, 1.3568, 1.0569],
        "error_percent": [10.455, 17.289, 25.076, 16.389, 16.919, 24.730, 19.928, 23.108,
                          12.462, 18.801],
    },
}


@pytest.fixture(scope="module")
def studies():
    return {f: convergence_study(LINK, "paper", 2, 10, f) for f in MEASURED}


@pytest.mark.parametrize("form", list(MEASURED))
def test_levels_share_the_geometry(studies, form):
    levels = studies[form]["levels"]
    assert [lv["n_elements"] for lv in levels] == [1488, 11904, 95232]
    assert [lv["n_dofs"] for lv in levels] == [7455, 47244, 330942]
    v0 = levels[0]["volume_m3"]
    assert all(abs(lv["volume_m3"] / v0 - 1) < 1e-12 for lv in levels)
    assert levels[2]["method"].startswith("LOBPCG")
    assert levels[2]["lobpcg_max_relative_residual"] <= 1e-7


@pytest.mark.parametrize("form", list(MEASURED))
def test_frequencies_decrease_with_refinement(studies, form):
    s = studies[form]
    assert np.all(np.diff(s["frequencies_hz"], axis=0) < 0)  # matched by shape
    assert np.all(s["fit"]["monotone_decreasing"])
    if form == "standard":  # nested spaces: also by order (min-max)
        by_order = np.array([lv["frequencies_by_order_hz"][:10] for lv in s["levels"]])
        assert np.all(np.diff(by_order, axis=0) < 0)


def test_modes_followed_by_shape(studies):
    for lv in studies["incompatible"]["levels"]:
        assert np.min(lv["mac_to_previous_level"]) > 0.95
        np.testing.assert_array_equal(lv["index_in_level"], np.arange(10))  # no swaps
    for lv in studies["standard"]["levels"]:
        assert np.min(lv["mac_to_previous_level"][:9]) > 0.95


def test_fitted_order_is_singularity_limited(studies):
    p = studies["incompatible"]["fit"]["order"]
    assert np.all((p >= 0.75) & (p <= 1.25)), p
    q = studies["standard"]["fit"]["order"]
    assert np.all((q >= 1.0) & (q <= 2.0)), q


@pytest.mark.parametrize("form", list(MEASURED))
def test_measured_values(studies, form):
    s, ref = studies[form], MEASURED[form]
    np.testing.assert_allclose(s["frequencies_hz"], ref["f"], rtol=2e-6)
    np.testing.assert_allclose(s["fit"]["order"], ref["p"], rtol=0, atol=1e-3)
    np.testing.assert_allclose(100 * s["fit"]["base_error"], ref["error_percent"], rtol=0,
                               atol=1e-3)


def test_paper_mesh_is_several_percent_stiff(studies):
    err = studies["incompatible"]["fit"]["base_error"]
    assert np.all((err > 0.035) & (err < 0.065)), err  # 3.8 % to 6.3 % measured


def test_both_formulations_reach_the_same_limit(studies):
    a = studies["incompatible"]["fit"]["limit_hz"][:9]
    b = studies["standard"]["fit"]["limit_hz"][:9]
    np.testing.assert_allclose(b, a, rtol=0.01)
