"""The hex8 element against exact references: patch test, rigid modes, volume, symmetry."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trackchain.fe_link import assembly, hex8
from trackchain.fe_link.mesh import box_mesh

E, NU, RHO = 210e9, 0.3, 7850.0
D = hex8.elasticity_matrix(E, NU)


def distorted_cube(seed: int = 0, amp: float = 0.12):
    """A 2x2x2 mesh of the unit cube with its interior and face nodes moved at random
    (the boundary stays planar, so the volume is exactly 1)."""
    m = box_mesh((1.0, 1.0, 1.0), (2, 2, 2))
    rng = np.random.default_rng(seed)
    nodes = m.nodes.copy()
    for i in range(3):
        free = (nodes[:, i] > 1e-9) & (nodes[:, i] < 1 - 1e-9)
        nodes[free, i] += amp * rng.uniform(-1, 1, free.sum())
    return nodes, m.hexes


@given(st.lists(st.floats(-1, 1), min_size=3, max_size=3))
def test_shape_functions_partition_of_unity(xi):
    N, dN = hex8.shape_functions(np.array([xi]))
    assert N.sum() == pytest.approx(1.0)
    np.testing.assert_allclose(dN.sum(axis=1), 0.0, atol=1e-14)


def test_shape_functions_are_nodal():
    N, _ = hex8.shape_functions(hex8.NODES_XI)
    np.testing.assert_allclose(N, np.eye(8), atol=1e-15)


@pytest.mark.parametrize("formulation", hex8.FORMULATIONS)
@pytest.mark.parametrize("seed", range(4))
def test_patch_test_linear_field_is_exact(seed, formulation):
    """Reference: any linear displacement field must be reproduced exactly (constant strain)."""
    nodes, hexes = distorted_cube(seed)
    rng = np.random.default_rng(100 + seed)
    G, c = rng.normal(size=(3, 3)) * 1e-3, rng.normal(size=3) * 1e-3
    u_exact = (nodes @ G.T + c).ravel()
    K = assembly.stiffness_matrix(nodes, hexes, D, formulation).toarray()
    boundary = np.any((nodes < 1e-9) | (nodes > 1 - 1e-9), axis=1)
    fixed = np.repeat(boundary, 3)
    u = u_exact.copy()
    free = ~fixed
    u[free] = np.linalg.solve(K[np.ix_(free, free)], -K[np.ix_(free, fixed)] @ u_exact[fixed])
    np.testing.assert_allclose(u, u_exact, rtol=0, atol=1e-12)
    from trackchain.fe_link.stress import element_stresses

    eps = 0.5 * (G + G.T)
    sigma_exact = D @ np.array([eps[0, 0], eps[1, 1], eps[2, 2], 2 * eps[0, 1], 2 * eps[1, 2],
                                2 * eps[0, 2]])
    sig = element_stresses(nodes, hexes, D, u)
    np.testing.assert_allclose(sig, np.broadcast_to(sigma_exact, sig.shape), rtol=1e-9,
                               atol=1e-9 * np.abs(sigma_exact).max())


@pytest.mark.parametrize("formulation", hex8.FORMULATIONS)
@pytest.mark.parametrize("seed", range(3))
def test_element_matrices_symmetric_with_six_rigid_modes(seed, formulation):
    nodes, hexes = distorted_cube(seed, amp=0.2)
    X = nodes[hexes]
    Ke = hex8.stiffness(X, D, formulation)
    np.testing.assert_allclose(Ke, np.swapaxes(Ke, 1, 2), rtol=0, atol=1e-6 * np.abs(Ke).max())
    for k in Ke:
        lam = np.linalg.eigvalsh(k)
        assert np.sum(np.abs(lam) < 1e-8 * lam.max()) == 6
        assert lam.min() > -1e-8 * lam.max()


@settings(max_examples=25, deadline=None)
@given(st.floats(0.2, 3.0), st.floats(0.2, 3.0), st.floats(0.2, 3.0),
       st.floats(-0.5, 0.5), st.floats(-0.5, 0.5))
def test_consistent_mass_total_equals_rho_volume(a, b, c, sx, sy):
    """Reference: a sheared box a x b x c has volume abc; 1^T M 1 per direction = rho abc."""
    m = box_mesh((a, b, c), (2, 1, 2))
    nodes = m.nodes.copy()
    nodes[:, 0] += sx * nodes[:, 2]
    nodes[:, 1] += sy * nodes[:, 2]
    M = assembly.mass_matrix(nodes, m.hexes, RHO)
    for i in range(3):
        e = np.zeros(M.shape[0])
        e[i::3] = 1.0
        assert e @ M @ e == pytest.approx(RHO * a * b * c, rel=1e-12)
    assert hex8.volumes(nodes[m.hexes]).sum() == pytest.approx(a * b * c, rel=1e-12)


def test_incompatible_modes_only_soften():
    """Condensing extra shapes can only lower the energy: K_std - K_inc is PSD."""
    nodes, hexes = distorted_cube(1, amp=0.2)
    X = nodes[hexes]
    diff = hex8.stiffness(X, D, "standard") - hex8.stiffness(X, D, "incompatible")
    for d in diff:
        assert np.linalg.eigvalsh(0.5 * (d + d.T)).min() > -1e-8 * np.abs(d).max()


def test_unknown_formulation_is_refused():
    nodes, hexes = distorted_cube()
    with pytest.raises(ValueError, match="formulation = 'reduced'"):
        hex8.stiffness(nodes[hexes], D, "reduced")


def test_non_positive_jacobian_is_refused():
    nodes, hexes = distorted_cube()
    with pytest.raises(ValueError, match="non-positive Jacobian"):
        hex8.volumes(nodes[hexes][:, [0, 3, 2, 1, 4, 7, 6, 5]])
