"""The paper-mesh link against the regression table (tests/regression_values.py)."""

import numpy as np
import pytest

from tests.regression_values import REGRESSION
from trackchain.fe_link.link import analyse_link
from trackchain.params import load_params


@pytest.fixture(scope="module")
def paper():
    return analyse_link(load_params().link, "paper", 10)


def test_mesh_size(paper):
    v = REGRESSION["paper_mesh_size"]["value"]
    assert (paper.fe.mesh.n_elements, paper.fe.mesh.n_nodes) == (v["n_elements"], v["n_nodes"])


@pytest.mark.parametrize("key, attr", [("paper_mesh_consistent_hz", "modes"),
                                       ("paper_mesh_lumped_hz", "lumped")])
def test_frequencies(paper, key, attr):
    entry = REGRESSION[key]
    np.testing.assert_allclose(getattr(paper, attr).frequencies_hz, entry["value"],
                               rtol=entry["rtol"])


def test_mass_properties(paper):
    entry = REGRESSION["paper_mesh_mass_properties"]
    p = paper.fe.props
    np.testing.assert_allclose(p.center_of_mass, entry["value"]["center_of_mass_m"],
                               atol=entry["atol"])
    np.testing.assert_allclose(np.diag(p.inertia), entry["value"]["inertia_diag_kgm2"],
                               atol=entry["atol"])
