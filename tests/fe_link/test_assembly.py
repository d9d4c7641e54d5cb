"""Global matrices: symmetry, rigid-body null space, total mass, a uniaxial bar (sigma = F/A)."""

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from trackchain.fe_link import assembly, hex8
from trackchain.fe_link.mesh import box_mesh
from trackchain.fe_link.stress import element_stresses

E, NU, RHO = 210e9, 0.3, 7850.0
D = hex8.elasticity_matrix(E, NU)


def test_rigid_body_modes_are_in_the_null_space():
    m = box_mesh((0.3, 0.1, 0.05), (6, 2, 2))
    K = assembly.stiffness_matrix(m.nodes, m.hexes, D)
    R = assembly.rigid_body_modes(m.nodes, center=[0.1, 0.02, 0.01])
    assert np.abs(K @ R).max() < 1e-9 * abs(K).max()


def test_lumped_mass_keeps_mass_and_center():
    m = box_mesh((0.3, 0.1, 0.05), (3, 2, 2), origin=(0.1, -0.2, 0.3))
    M = assembly.mass_matrix(m.nodes, m.hexes, RHO)
    ML = assembly.lumped_mass_matrix(M)
    R = assembly.rigid_body_modes(m.nodes)
    np.testing.assert_allclose(R[:, :3].T @ ML @ R[:, :3], R[:, :3].T @ M @ R[:, :3], rtol=1e-12)
    # first moments (centre of mass) agree: translations times rotations
    np.testing.assert_allclose(R[:, :3].T @ ML @ R[:, 3:], R[:, :3].T @ M @ R[:, 3:],
                               rtol=1e-12, atol=1e-12)
    assert np.all(ML.diagonal() > 0)


@pytest.mark.parametrize("divisions", [(4, 1, 1), (5, 2, 3)])
def test_uniaxial_bar_stress_equals_force_over_area(divisions):
    """Reference: a bar loaded by an axial end force F carries sigma_xx = F/A everywhere."""
    L, b, h, F = 1.0, 0.1, 0.05, 1.0e4
    m = box_mesh((L, b, h), divisions)
    K = assembly.stiffness_matrix(m.nodes, m.hexes, D).tocsr()
    x = m.nodes
    fixed = []
    left = np.nonzero(x[:, 0] < 1e-12)[0]
    fixed += list(3 * left)  # u_x = 0 on x = 0 (free lateral contraction)
    corner = left[np.argmin(np.linalg.norm(x[left], axis=1))]
    fixed += [3 * corner + 1, 3 * corner + 2]
    other = left[np.argmin(np.linalg.norm(x[left] - [0, b, 0], axis=1))]
    fixed += [3 * other + 2]  # no rotation about x
    right = np.nonzero(x[:, 0] > L - 1e-12)[0]
    f = np.zeros(K.shape[0])
    # consistent nodal forces of a uniform traction on the end face: assemble by element faces
    tr = F / (b * h)
    ny, nz = divisions[1], divisions[2]
    for j in range(ny):
        for k in range(nz):
            y0, y1 = b * j / ny, b * (j + 1) / ny
            z0, z1 = h * k / nz, h * (k + 1) / nz
            corners = [[L, y0, z0], [L, y1, z0], [L, y1, z1], [L, y0, z1]]
            for c in corners:
                n = right[np.argmin(np.linalg.norm(x[right] - c, axis=1))]
                f[3 * n] += tr * (y1 - y0) * (z1 - z0) / 4
    free = np.setdiff1d(np.arange(K.shape[0]), fixed)
    u = np.zeros(K.shape[0])
    u[free] = spla.spsolve(K[free][:, free].tocsc(), f[free])
    sig = element_stresses(m.nodes, m.hexes, D, u)
    np.testing.assert_allclose(sig[:, 0], F / (b * h), rtol=1e-9)
    np.testing.assert_allclose(sig[:, 1:], 0.0, atol=1e-9 * F / (b * h))
