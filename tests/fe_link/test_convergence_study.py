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

from tests.regression_values import REGRESSION
from trackchain.fe_link.convergence import convergence_study
from trackchain.params import load_params

pytestmark = pytest.mark.slow

LINK = load_params().link
MEASURED = REGRESSION["link_convergence_paper_mesh"]["value"]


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
