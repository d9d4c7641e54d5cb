"""The reduced basis of a flexible link (trackchain.fe_link.reduced), against the FE model it
comes from: invariants of every basis kind, the free-free frequencies it keeps, what the
attachment modes add (the static response to a bore load), and refused choices."""

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from trackchain.errors import ParameterError
from trackchain.fe_link.link import build_link, link_modes
from trackchain.fe_link.reduced import (
    BORES,
    attachment_modes,
    check_rigid_orthogonal,
    reduced_basis,
    rigid_modes,
    spread_subset,
    wrench_loads,
)
from trackchain.params import BASES, load_params


@pytest.fixture(scope="module")
def fe():
    return build_link(load_params().link, "coarse")


@pytest.fixture(scope="module")
def bases(fe):
    return {kind: reduced_basis(fe, kind, 6, 8) for kind in BASES}


@pytest.mark.parametrize("kind", BASES)
def test_basis_is_mass_orthonormal_stiffness_diagonal_and_mean_axis(fe, bases, kind):
    """Phi^T M Phi = I, Phi^T K Phi = diag(omega^2), R^T M Phi = 0 (rigid-body motions)."""
    b = bases[kind]
    m = b.n_modes
    assert np.allclose(b.Phi.T @ (fe.M @ b.Phi), np.eye(m), atol=1e-9)
    KK = b.Phi.T @ (fe.K @ b.Phi)
    assert np.allclose(KK, np.diag(b.omega**2), rtol=1e-8, atol=1e-6 * b.omega.max()**2)
    scale = np.abs(rigid_modes(fe.mesh.nodes)).max() * fe.props.mass
    assert check_rigid_orthogonal(fe, b) < 1e-9 * scale
    assert np.all(np.diff(b.omega) >= 0)


@pytest.mark.parametrize("kind", BASES)
def test_first_frequencies_are_the_free_free_ones(fe, bases, kind):
    """Rayleigh-Ritz with the free-free modes in the span reproduces their frequencies (the
    issue asks 1 %; the span makes it exact to the eigensolver's tolerance)."""
    free = link_modes(fe, 6)
    b = bases[kind]
    assert np.allclose(b.frequencies_hz[:6], free.frequencies_hz, rtol=1e-8)
    # and the same shapes (signs kept)
    mac = np.einsum("ij,ij->j", b.Phi[:, :6], fe.M @ free.shapes)
    assert np.allclose(mac, 1.0, atol=1e-6)


def test_damping_is_table_two_and_attachment_vectors_take_its_largest(bases):
    b = bases["free-free+attachment"]
    from trackchain.fe_link.link import modal_damping_ratios

    assert np.allclose(b.zeta[:6], modal_damping_ratios(6))
    assert np.allclose(b.zeta[6:], modal_damping_ratios(10).max())
    assert b.n_modes == 6 + 6 * len(BORES)


def test_attachment_modes_span_the_static_response_to_a_bore_load(fe, bases):
    """A static load on the front bore's interface nodes (the joint marker's), balanced by
    inertia relief: the attachment basis reproduces the full FE deformation exactly (it is
    in the span); the free-free basis alone misses most of it (measured 35 % of the strain
    energy norm)."""
    nodes = fe.mesh.nodes
    f = wrench_loads(nodes, bases["free-free"].interface["front_bore"], 6)[:, 1] * 1e4  # 10 kN y
    u = attachment_modes(fe.K, fe.M, nodes, f[:, None])[:, 0]
    energy = u @ (fe.K @ u)
    for kind, worst in (("free-free+attachment", 1e-8), ("free-free", 0.3)):
        Phi = bases[kind].Phi
        q = Phi.T @ (fe.M @ u)  # the M-orthogonal projection
        r = u - Phi @ q
        rel = np.sqrt(r @ (fe.K @ r) / energy)
        if kind == "free-free":
            assert rel > worst  # most of the strain energy lies outside the free-free modes
        else:
            assert rel < worst


def test_attachment_solve_is_inertia_relief(fe):
    """K u = f - M R mu with R^T M u = 0: the residual load is a rigid-body inertia field."""
    nodes = fe.mesh.nodes
    f = wrench_loads(nodes, np.asarray(fe.mesh.node_sets["rear_bore"]))
    u = attachment_modes(fe.K, fe.M, nodes, f)
    R = rigid_modes(nodes)
    resid = f - fe.K @ u
    mu = spla.lsqr(fe.M @ R, resid[:, 0])[0]
    assert np.linalg.norm(resid[:, 0] - fe.M @ R @ mu) < 1e-8 * np.linalg.norm(f[:, 0])
    assert np.abs(R.T @ (fe.M @ u)).max() < 1e-12


def test_spread_subset_is_deterministic_and_spread():
    rng = np.random.default_rng(0)
    pts = rng.normal(size=(200, 3))
    a, b = spread_subset(pts, 12), spread_subset(pts, 12)
    assert np.array_equal(a, b) and len(np.unique(a)) == 12
    d = np.linalg.norm(pts[a][:, None] - pts[a][None], axis=-1) + np.eye(12) * 1e9
    rand = rng.choice(200, 12, replace=False)
    dr = np.linalg.norm(pts[rand][:, None] - pts[rand][None], axis=-1) + np.eye(12) * 1e9
    assert d.min() > dr.min()  # farther apart than a random pick
    assert np.array_equal(spread_subset(pts[:5], 12), np.arange(5))


@pytest.mark.parametrize("args, message", [
    (("craig-bampton", 6, 8), "links.basis = 'craig-bampton'"),
    (("free-free", 0, 8), "modes = 0"),
    (("free-free", 6, 2), "links.interface_nodes = 2"),
])
def test_bad_choices_are_refused(fe, args, message):
    with pytest.raises(ParameterError, match=message.replace("(", r"\(")):
        reduced_basis(fe, *args)
