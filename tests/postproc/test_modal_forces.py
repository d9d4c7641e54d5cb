"""Modal forces by origin: exact wrench distribution, orthogonality of rigid fields to the
free-free modes, and the fast set projectors against explicit nodal forces."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trackchain.fe_link.link import build_link, link_modes
from trackchain.fe_link.loads import distribute_wrench
from trackchain.params import load_params
from trackchain.postproc.modal_forces import ModalLink, modal_forces

P = load_params()


@pytest.fixture(scope="module")
def fe():
    return build_link(P.link, "coarse")


@pytest.fixture(scope="module")
def link(fe):
    return ModalLink.from_fe(fe, link_modes(fe, 6))


@settings(max_examples=40)
@given(st.lists(st.floats(-1e4, 1e4), min_size=6, max_size=6))
def test_distribution_keeps_force_and_moment(v):
    rng = np.random.default_rng(0)
    pts = rng.normal(size=(9, 3))
    F, M = np.array(v[:3]), np.array(v[3:])
    f = distribute_wrench(pts, F, M)
    r = pts - pts.mean(0)
    np.testing.assert_allclose(f.sum(0), F, atol=1e-8 * (1 + np.abs(v).max()))
    np.testing.assert_allclose(np.cross(r, f).sum(0), M, atol=1e-8 * (1 + np.abs(v).max()))


def test_rigid_fields_give_no_modal_force_but_centrifugal_does(link):
    n_t = 4
    rng = np.random.default_rng(1)
    A = np.broadcast_to(np.eye(3), (n_t, 3, 3))
    acc, w, alpha = (rng.normal(size=(n_t, 3)) * s for s in (10.0, 20.0, 500.0))
    Q = modal_forces(link, A, acc, w, alpha, {})
    scale = P.link.mass * 10.0 * np.abs(link.Phi).max() * 100
    assert np.abs(Q["inertia"]).max() < 1e-9 * scale
    assert np.abs(Q["gravity"]).max() < 1e-9 * scale
    assert np.abs(Q["centrifugal"]).max() > 1e-3 * np.abs(Q["inertia"]).max() + 1e-6


@pytest.mark.parametrize("set_name", ["ground_points", "rail_tops", "bushing_surface",
                                      "rear_bore"])
def test_set_projector_equals_explicit_nodal_forces(link, set_name):
    rng = np.random.default_rng(2)
    F, M = rng.normal(size=3) * 1e4, rng.normal(size=3) * 1e3  # body frame, about the CoM
    idx = np.asarray(link.node_sets[set_name])
    c = link.nodes[idx].mean(0)
    f = np.zeros((len(link.nodes), 3))
    f[idx] = distribute_wrench(link.nodes[idx], F, M - np.cross(c, F))
    Q_explicit = link.Phi.T @ f.ravel()
    Q = modal_forces(link, np.eye(3)[None], np.zeros((1, 3)), np.zeros((1, 3)),
                     np.zeros((1, 3)), {"x": (set_name, F[None], M[None])})["x"][0]
    np.testing.assert_allclose(Q, Q_explicit, rtol=1e-9, atol=1e-9 * np.abs(Q_explicit).max())


def test_centrifugal_equals_explicit_nodal_field(fe, link):
    """Eq. 35 against the explicit product Q = Phi^T M f, f_n = -w x (w x u_n) per node
    (u_n = node - centre of mass, body frame), with the consistent mass: independent of the
    cached bilinear projections (Pab, Pu) that ``modal_forces`` uses. Its sign is checked too:
    the field points away from the spin axis (|w|^2 u - (w.u) w), so it is outward-radial."""
    n_t = 5
    rng = np.random.default_rng(3)
    w = rng.normal(size=(n_t, 3)) * 30.0  # rad/s, body frame
    A = np.stack([np.linalg.qr(rng.normal(size=(3, 3)))[0] for _ in range(n_t)])
    acc, alpha = rng.normal(size=(n_t, 3)) * 10.0, rng.normal(size=(n_t, 3)) * 500.0
    Q = modal_forces(link, A, acc, w, alpha, {})["centrifugal"]
    u = fe.mesh.nodes - fe.props.center_of_mass
    Phi = link.Phi
    for t in range(n_t):
        f = -np.cross(w[t], np.cross(w[t], u))  # (n, 3) per unit mass
        radial = u - np.outer(u @ w[t], w[t]) / (w[t] @ w[t])
        assert np.all(np.sum(f * radial, 1) >= -1e-12 * np.abs(f).max())  # outward
        Q_ref = Phi.T @ (fe.M @ f.ravel())
        assert np.abs(Q_ref).max() > 0
        np.testing.assert_allclose(Q[t], Q_ref, rtol=1e-10, atol=1e-10 * np.abs(Q_ref).max())
