"""The quasi-static basis (trackchain.fe_link.quasi_static) against independent solutions:
the resultants of every load pattern, the centrifugal field -M w x (w x u) built directly,
the inertia-relief static response by a dense pseudo-inverse on a free beam, and the sum of
Q_k / omega_k^2 sigma_k over every elastic mode (a dense eigensolution)."""

import numpy as np
import pytest
import scipy.linalg

from trackchain.fe_link import assembly, hex8
from trackchain.fe_link.link import LinkFE, build_link, mass_properties
from trackchain.fe_link.loads import set_wrench_loads
from trackchain.fe_link.mesh import Mesh, box_mesh
from trackchain.fe_link.quasi_static import (
    CENTRIFUGAL,
    LOAD_SETS,
    component_loads,
    component_names,
    static_basis,
)
from trackchain.fe_link.reduced import rigid_modes
from trackchain.fe_link.stress import element_stresses
from trackchain.params import load_params


def beam_fe(divisions=(16, 3, 2), lengths=(0.8, 0.06, 0.04)) -> LinkFE:
    """A free steel beam (rectangular section: no two bending modes alike) with node sets
    'tip' (the face x = L) and 'root' (x = 0), as a LinkFE."""
    box = box_mesh(lengths, divisions)
    x = box.nodes[:, 0]
    sets = {"tip": np.flatnonzero(np.isclose(x, lengths[0])),
            "root": np.flatnonzero(np.isclose(x, 0.0))}
    mesh = Mesh(box.nodes, box.hexes, box.region, sets)
    props = mass_properties(mesh, 7850.0 * np.prod(lengths))
    D = hex8.elasticity_matrix(2.1e11, 0.3)
    K = assembly.stiffness_matrix(mesh.nodes, mesh.hexes, D, "standard")
    M = assembly.mass_matrix(mesh.nodes, mesh.hexes, props.density)
    return LinkFE("beam", mesh, D, K, M, props)


BEAM_SETS = {"tip": "tip", "root": "root"}


@pytest.fixture(scope="module")
def beam():
    return beam_fe()


@pytest.fixture(scope="module")
def link():
    return build_link(load_params().link, "coarse")


def test_component_names_follow_the_patterns():
    names = component_names()
    assert len(names) == 6 * len(LOAD_SETS) + 9
    assert names[:2] == ("ground.Fx", "ground.Fy") and names[-9:] == CENTRIFUGAL


def test_wrench_patterns_carry_unit_resultants_about_the_origin(link):
    """Each set's six patterns: resultant force e_j (j < 3) or moment e_j (j >= 3) about the
    centre of mass, nothing else; nodes outside the set unloaded."""
    nodes = link.mesh.nodes - link.props.center_of_mass
    f = component_loads(nodes, link.mesh.node_sets, link.M)
    for s, name in enumerate(LOAD_SETS.values()):
        block = f[:, 6 * s:6 * s + 6].reshape(-1, 3, 6)
        F = block.sum(0)
        Mo = np.cross(nodes[:, :, None], block, axis=1).sum(0)
        np.testing.assert_allclose(np.vstack([F, Mo]), np.eye(6), atol=1e-9)
        outside = np.setdiff1d(np.arange(len(nodes)), link.mesh.node_sets[name])
        assert np.abs(block[outside]).max() == 0.0


def test_centrifugal_patterns_rebuild_the_field(link):
    """sum_ab (delta_ab |w|^2 - w_a w_b) M (u_a e_b) = -M w x (w x u) for any w."""
    nodes = link.mesh.nodes - link.props.center_of_mass
    f = component_loads(nodes, link.mesh.node_sets, link.M)[:, -9:]
    w = np.array([3.0, -7.0, 11.0])
    coef = (w @ w) * np.eye(3) - np.outer(w, w)
    direct = -(link.M @ np.cross(w, np.cross(w, nodes)).ravel())
    np.testing.assert_allclose(f @ coef.ravel(), direct, atol=1e-9 * np.abs(direct).max())


def test_static_basis_is_the_inertia_relief_solution(beam):
    """Against a dense pseudo-inverse: the load balanced by its rigid-body inertia,
    f - M R (R^T M R)^-1 R^T f, solved with K^+; equal stresses, rigid motion aside."""
    b = static_basis(beam, BEAM_SETS)
    nodes = beam.mesh.nodes - beam.props.center_of_mass
    R = rigid_modes(nodes)
    M, K = beam.M.toarray(), beam.K.toarray()
    f = b.loads
    f_bal = f - M @ R @ np.linalg.solve(R.T @ M @ R, R.T @ f)
    u = np.linalg.pinv(K, rcond=1e-10, hermitian=True) @ f_bal
    s = element_stresses(beam.mesh.nodes, beam.mesh.hexes, beam.D, u)
    np.testing.assert_allclose(b.stresses, s, atol=1e-6 * np.abs(s).max())
    np.testing.assert_allclose(R.T @ M @ b.displacements, 0.0,
                               atol=1e-9 * np.abs(b.displacements).max())
    np.testing.assert_allclose(K @ b.displacements, f_bal, atol=1e-7 * np.abs(f).max())


def test_static_basis_is_the_sum_over_every_mode(beam):
    """sigma_j = sum over every elastic mode of (phi_k^T f_j) / omega_k^2 sigma_k."""
    b = static_basis(beam, BEAM_SETS)
    lam, V = scipy.linalg.eigh(beam.K.toarray(), beam.M.toarray())
    lam, V = lam[6:], V[:, 6:]
    u = V @ ((V.T @ b.loads) / lam[:, None])
    s = element_stresses(beam.mesh.nodes, beam.mesh.hexes, beam.D, u)
    np.testing.assert_allclose(b.stresses, s, atol=1e-7 * np.abs(s).max())


def test_set_wrench_loads_about_a_point_moves_the_moment(beam):
    """A unit force given about a point o acts through o (no moment about o); the unit
    moments stay unit moments about o."""
    nodes = beam.mesh.nodes
    o = np.array([0.1, 0.2, -0.3])
    f = set_wrench_loads(nodes, beam.mesh.node_sets["tip"], about=o).reshape(-1, 3, 6)
    Mo = np.cross(nodes[:, :, None] - o[None, :, None], f, axis=1).sum(0)
    np.testing.assert_allclose(f.sum(0), np.hstack([np.eye(3), np.zeros((3, 3))]), atol=1e-12)
    np.testing.assert_allclose(Mo, np.hstack([np.zeros((3, 3)), np.eye(3)]), atol=1e-9)
