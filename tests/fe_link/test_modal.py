"""Modal analysis and mode classification on a box beam whose modes are known.

References: for a free-free beam along z with section a (x) by b (y), b < a: the lowest
modes are bending with deflection along y (bending about x), then along x; St-Venant torsion
f = (1 / 2L) sqrt(G J / (rho I_p)), J = beta a b^3; extension f = (1 / 2L) sqrt(E / rho).
"""

import numpy as np
import pytest

from trackchain.fe_link import assembly, hex8, modal
from trackchain.fe_link.mesh import box_mesh

E, NU, RHO = 210e9, 0.3, 7850.0
L, A_X, B_Y = 0.6, 0.06, 0.03


@pytest.fixture(scope="module")
def beam():
    mesh = box_mesh((A_X, B_Y, L), (6, 3, 40))
    D = hex8.elasticity_matrix(E, NU)
    K = assembly.stiffness_matrix(mesh.nodes, mesh.hexes, D)
    M = assembly.mass_matrix(mesh.nodes, mesh.hexes, RHO)
    return mesh, K, M, modal.free_modes(K, M, 12)


def test_mass_normalised_and_orthogonal(beam):
    mesh, K, M, modes = beam
    Phi = modes.shapes
    np.testing.assert_allclose(Phi.T @ M @ Phi, np.eye(Phi.shape[1]), atol=1e-8)
    np.testing.assert_allclose(Phi.T @ K @ Phi, np.diag(modes.omega**2),
                               atol=1e-6 * modes.omega.max() ** 2)
    R = assembly.rigid_body_modes(mesh.nodes)
    assert np.abs(R.T @ M @ Phi).max() < 1e-8  # elastic modes carry no rigid motion


def test_six_rigid_modes_separated(beam):
    _, _, _, modes = beam
    assert modes.rigid_eigenvalues.shape == (6,)
    assert np.abs(modes.rigid_eigenvalues).max() < 1e-6 * modes.omega[0] ** 2


def test_classification_of_known_modes(beam):
    mesh, _, _, modes = beam
    kinds = [modal.classify_mode(mesh.nodes, modes.shapes[:, k]) for k in range(12)]
    assert kinds[0] == "bending-x"  # deflection along y, the thin direction
    assert kinds[1] == "bending-y"
    G = E / (2 * (1 + NU))
    r = A_X / B_Y  # St-Venant J for a 2:1 rectangle, beta = 0.229
    J = 0.229 * A_X * B_Y**3
    Ip = A_X * B_Y * (A_X**2 + B_Y**2) / 12
    f_torsion = np.sqrt(G * J / (RHO * Ip)) / (2 * L)
    f_ext = np.sqrt(E / RHO) / (2 * L)
    k_t = kinds.index("torsion")
    assert modes.frequencies_hz[k_t] == pytest.approx(f_torsion, rel=0.05), r
    k_e = kinds.index("extension")
    assert modes.frequencies_hz[k_e] == pytest.approx(f_ext, rel=0.02)


def test_two_disconnected_bodies_are_refused():
    a = box_mesh((0.1, 0.1, 0.1), (1, 1, 1))
    b = box_mesh((0.1, 0.1, 0.1), (1, 1, 1), origin=(1.0, 0.0, 0.0))
    nodes = np.vstack([a.nodes, b.nodes])
    hexes = np.vstack([a.hexes, b.hexes + len(a.nodes)])
    D = hex8.elasticity_matrix(E, NU)
    K = assembly.stiffness_matrix(nodes, hexes, D)
    M = assembly.mass_matrix(nodes, hexes, RHO)
    with pytest.raises(ValueError, match="six rigid-body modes"):
        modal.free_modes(K, M, 2)
