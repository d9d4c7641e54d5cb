"""Uniform refinement of hex8 meshes (trackchain.fe_link.refine) and the study's tools.

References: exact identities of the midpoint subdivision of a trilinear map: each child is the
parent's map on one octant of [-1, 1]^3 (same solid, so the same volume, centre of mass and
inertia, exact for 3x3x3 Gauss), det J_child = det J_parent / 8; a box subdivided is the box
meshed twice as fine; the refined mesh is conforming (every face shared by two elements or on
the boundary, whose area is the parent's); the coarse trilinear space is contained in the fine
one (the prolongation reproduces the node coordinates); rigid-body modes and the patch test
of both hex8 formulations; the shift-invert solution of a small problem for the LOBPCG one;
the fit of f = f_inf + C h^p on data made from known p and f_inf.
"""

import numpy as np
import pytest

from trackchain.fe_link import assembly, convergence, hex8, modal, refine
from trackchain.fe_link.link import mass_properties
from trackchain.fe_link.mesh import box_mesh, build_link_mesh
from trackchain.params import load_params

LINK = load_params().link
G = LINK.geometry
D = hex8.elasticity_matrix(LINK.material.youngs_modulus, LINK.material.poisson_ratio)
FACES = np.array([[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6],
                  [3, 0, 4, 7]])


@pytest.fixture(scope="module")
def coarse():
    return build_link_mesh(G, LINK.mesh.coarse)


@pytest.fixture(scope="module", params=[1, 2])
def refined(request, coarse):
    return request.param, refine.subdivide(coarse, request.param)


def faces_of(mesh):
    """Sorted-node keys (6 ne, 4) of all element faces and the (6 ne, 4) ordered faces."""
    f = mesh.hexes[:, FACES].reshape(-1, 4)
    return np.sort(f, axis=1), f


def face_area(nodes, quads, order=4):
    """Areas of bilinear quads (nq, 4) by order x order Gauss (exact for planar ones)."""
    x, w = np.polynomial.legendre.leggauss(order)
    s, t = np.meshgrid(x, x, indexing="ij")
    s, t = s.ravel(), t.ravel()
    ww = np.outer(w, w).ravel()
    X = nodes[quads]  # (nq, 4, 3), counter-clockwise
    ds = 0.25 * (np.outer(-(1 - t), X[:, 0]) + np.outer(1 - t, X[:, 1]) + np.outer(1 + t, X[:, 2])
                 - np.outer(1 + t, X[:, 3]))
    dt = 0.25 * (np.outer(-(1 - s), X[:, 0]) - np.outer(1 + s, X[:, 1]) + np.outer(1 + s, X[:, 2])
                 + np.outer(1 - s, X[:, 3]))
    n = np.cross(ds.reshape(len(s), len(X), 3), dt.reshape(len(s), len(X), 3))
    return np.einsum("g,gq->q", ww, np.linalg.norm(n, axis=2))


def set_faces(mesh, name):
    """Element faces all four of whose nodes are in node set ``name``, each counted once."""
    mask = np.zeros(mesh.n_nodes, bool)
    mask[mesh.node_sets[name]] = True
    keys, f = faces_of(mesh)
    sel = mask[f].all(axis=1)
    _, first = np.unique(keys[sel], axis=0, return_index=True)
    return f[sel][first]


# --------------------------------------------------------------------------------------------
# topology and geometry
# --------------------------------------------------------------------------------------------
def test_counts_regions_and_no_duplicate_nodes(coarse, refined):
    L, m = refined
    assert m.n_elements == 8 ** L * coarse.n_elements
    np.testing.assert_array_equal(m.region, np.repeat(coarse.region, 8 ** L))
    np.testing.assert_array_equal(m.nodes[:coarse.n_nodes], coarse.nodes)  # indices kept
    keys = np.round(m.nodes / 1e-9).astype(np.int64)
    assert len(np.unique(keys, axis=0)) == m.n_nodes, "duplicate nodes"
    assert np.array_equal(np.unique(m.hexes), np.arange(m.n_nodes)), "unused nodes"
    assert all(len(set(h)) == 8 for h in m.hexes[:: max(1, m.n_elements // 2000)])


def test_conforming_with_the_parent_boundary(coarse, refined):
    """Each face is shared by two elements or lies on the boundary; the boundary has 4^L times
    the parent's faces and the same area (no cracks, no hanging nodes)."""
    L, m = refined
    areas = []
    for mesh in (coarse, m):
        keys, f = faces_of(mesh)
        _, inv, count = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
        assert count.max() == 2
        boundary = count[inv.ravel()] == 1
        areas.append((boundary.sum(), face_area(mesh.nodes, f[boundary]).sum()))
    assert areas[1][0] == 4 ** L * areas[0][0]
    assert areas[1][1] == pytest.approx(areas[0][1], rel=1e-9)  # 4x4 Gauss on warped quads


def test_children_are_the_parent_trilinear_map(coarse):
    m = refine.subdivide(coarse, 1)
    rng = np.random.default_rng(1)
    xi = rng.uniform(-1, 1, (5, 3))
    N, dN = hex8.shape_functions(xi)
    Xp = coarse.nodes[coarse.hexes]  # (ne, 8, 3)
    Xc = m.nodes[m.hexes].reshape(coarse.n_elements, 8, 8, 3)
    for c in range(8):
        o = np.array([c & 1, (c >> 1) & 1, (c >> 2) & 1])
        xi_p = 0.5 * (xi + 1) + o - 1  # the child's natural point in the parent
        Np, dNp = hex8.shape_functions(xi_p)
        np.testing.assert_allclose(np.einsum("ga,eai->egi", N, Xc[:, c]),
                                   np.einsum("ga,eai->egi", Np, Xp), rtol=0, atol=1e-15)
        det_c, _ = hex8.jacobian(Xc[:, c], dN)  # raises on a non-positive Jacobian
        det_p, _ = hex8.jacobian(Xp, dNp)
        np.testing.assert_allclose(det_c, det_p / 8, rtol=1e-12)


def test_positive_jacobians(refined):
    _, m = refined
    pts, _ = hex8.gauss_points(3)
    det, _ = hex8.jacobian(m.nodes[m.hexes], hex8.shape_functions(pts)[1])
    assert det.min() > 0


def test_same_volume_and_mass_properties(coarse, refined):
    _, m = refined
    p0, p = mass_properties(coarse, LINK.mass), mass_properties(m, LINK.mass)
    assert p.volume == pytest.approx(p0.volume, rel=1e-13)
    assert p.density == pytest.approx(p0.density, rel=1e-13)
    np.testing.assert_allclose(p.center_of_mass, p0.center_of_mass, rtol=0,
                               atol=1e-12 * G.width)  # summation round-off only
    np.testing.assert_allclose(p.inertia, p0.inertia, rtol=0, atol=1e-12 * p0.inertia.max())


def test_box_subdivided_is_the_box_meshed_twice_as_fine():
    size, div = (0.3, 0.2, 0.5), (2, 3, 4)
    for L in (1, 2):
        sub = refine.subdivide(box_mesh(size, div), L)
        box = box_mesh(size, tuple(2 ** L * d for d in div))
        assert sub.n_nodes == box.n_nodes and sub.n_elements == box.n_elements
        key = lambda x: np.round(x / 1e-12).astype(np.int64)  # noqa: E731
        lookup = {tuple(k): i for i, k in enumerate(key(box.nodes))}
        to_box = np.array([lookup[tuple(k)] for k in key(sub.nodes)])
        np.testing.assert_allclose(sub.nodes, box.nodes[to_box], rtol=0, atol=1e-15)
        assert {tuple(h) for h in to_box[sub.hexes]} == {tuple(h) for h in box.hexes}
        dofs = (3 * to_box[:, None] + np.arange(3)).ravel()
        for form in hex8.FORMULATIONS:
            Ks = assembly.stiffness_matrix(sub.nodes, sub.hexes, D, form)
            Kb = assembly.stiffness_matrix(box.nodes, box.hexes, D, form)
            assert abs(Ks - Kb[dofs][:, dofs]).max() <= 1e-9 * abs(Kb).max()


def test_levels_validated_and_zero_is_identity(coarse):
    assert refine.subdivide(coarse, 0) is coarse
    for bad in (-1, 1.0, True):
        with pytest.raises(ValueError, match="levels"):
            refine.subdivide(coarse, bad)


def test_prolongation_reproduces_the_geometry(coarse):
    """The refined nodes are the parent's trilinear map: P applied to the parent's node
    coordinates gives them exactly; P has unit row sums (constants are kept)."""
    P = refine.prolongation(coarse)
    m = refine.subdivide(coarse, 1)
    np.testing.assert_allclose(P @ coarse.nodes, m.nodes, rtol=0, atol=1e-16)
    np.testing.assert_allclose(P.sum(axis=1).A1, 1.0, rtol=1e-15)


# --------------------------------------------------------------------------------------------
# node sets and picks
# --------------------------------------------------------------------------------------------
def test_point_sets_and_node_picks_keep_the_original_nodes(coarse, refined):
    _, m = refined
    np.testing.assert_array_equal(m.node_sets["ground_points"], coarse.node_sets["ground_points"])
    for name, i in coarse.picks.items():
        if name.startswith("node_"):
            assert m.picks[name] == i
            np.testing.assert_array_equal(m.nodes[i], coarse.nodes[i])
    for name, members in coarse.node_sets.items():
        assert np.all(np.isin(members, m.node_sets[name])), name
        if name != "ground_points":
            assert np.all(np.diff(m.node_sets[name]) > 0), name


def test_planar_and_box_sets_equal_their_geometric_definition(refined):
    """rail_tops, grouser_tips (planes) and shoe_plate (a box): the topological rule gives the
    same nodes as the mesher's geometric predicate applied to the refined nodes."""
    _, m = refined
    from trackchain.fe_link.mesh import _node_sets

    geo = _node_sets(G, m.nodes)
    for name in ("rail_tops", "grouser_tips", "shoe_plate"):
        np.testing.assert_array_equal(m.node_sets[name], geo[name], err_msg=name)


@pytest.mark.parametrize("name", ["rear_bore", "front_bore", "bushing_surface"])
def test_bore_sets_cover_the_same_faceted_surface(coarse, refined, name):
    """A bore of n_c nodes round and n_z along z becomes (2^L n_c) x (2^L (n_z - 1) + 1) nodes
    (its new nodes on the chords, not on the circle), with the same faces' area. The front
    bores are two (one per rail, 0.2 m apart), the others one."""
    L, m = refined
    s0 = coarse.node_sets[name]
    z = np.unique(np.round(coarse.nodes[s0, 2], 9))
    pieces = np.split(z, np.nonzero(np.diff(z) > 0.05)[0] + 1)
    assert len(pieces) == (2 if name == "front_bore" else 1)
    n_c = len(s0) // len(z)
    assert n_c * len(z) == len(s0)
    expected = sum(2 ** L * n_c * (2 ** L * (len(p) - 1) + 1) for p in pieces)
    assert len(m.node_sets[name]) == expected
    q0, q = set_faces(coarse, name), set_faces(m, name)
    assert len(q) == 4 ** L * len(q0)
    assert face_area(m.nodes, q).sum() == pytest.approx(face_area(coarse.nodes, q0).sum(),
                                                        rel=1e-12)  # planar facets: exact
    xc, r = (-G.pitch / 2, G.rear_bore_radius) if name == "rear_bore" else (
        (G.pitch / 2, G.front_bore_radius) if name == "front_bore" else
        (-G.pitch / 2, G.bushing_radius))
    ang = np.sort(np.arctan2(coarse.nodes[s0, 1], coarse.nodes[s0, 0] - xc))
    ang = np.unique(np.round(ang, 9))
    step = np.diff(np.r_[ang, ang[0] + 2 * np.pi]).max()
    assert len(ang) == n_c
    rad = np.hypot(m.nodes[m.node_sets[name], 0] - xc, m.nodes[m.node_sets[name], 1])
    assert rad.max() <= r * (1 + 1e-12)  # on the facets, inside the circle: not projected
    assert rad.min() >= r * np.cos(step / 2) * (1 - 1e-12)


def test_element_picks_surround_the_original_centre(coarse, refined):
    L, m = refined
    for name, i in coarse.picks.items():
        if name.startswith("element_"):
            j = m.picks[name]
            assert j // 8 ** L == i and m.region[j] == coarse.region[i]
            centre = coarse.nodes[coarse.hexes[i]].mean(axis=0)
            assert np.abs(m.nodes[m.hexes[j]] - centre).max(axis=1).min() < 1e-15


# --------------------------------------------------------------------------------------------
# stiffness: rigid modes, patch test
# --------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def refined_coarse_K(coarse):
    m = refine.subdivide(coarse, 1)
    return m, {f: assembly.stiffness_matrix(m.nodes, m.hexes, D, f) for f in hex8.FORMULATIONS}


@pytest.mark.parametrize("form", hex8.FORMULATIONS)
def test_rigid_modes_and_patch_test_on_the_refined_link(refined_coarse_K, form):
    m, Ks = refined_coarse_K
    K = Ks[form]
    R = assembly.rigid_body_modes(m.nodes)
    assert np.abs(K @ R).max() < 1e-8 * abs(K).max()
    # linear displacement: zero force at every node off the boundary (constant stress)
    keys, f = faces_of(m)
    _, inv, count = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    boundary = np.unique(f[count[inv.ravel()] == 1])
    interior = np.setdiff1d(np.arange(m.n_nodes), boundary)
    assert len(interior) > 1000
    Gd = np.array([[1.0, 0.3, -0.2], [0.1, -0.5, 0.4], [0.25, 0.2, 0.7]]) * 1e-3
    u = (m.nodes @ Gd.T).ravel()
    F = (K @ u).reshape(-1, 3)
    scale = np.abs(F[boundary]).max()
    assert np.abs(F[interior]).max() < 1e-9 * scale


# --------------------------------------------------------------------------------------------
# modal solvers
# --------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def beam():
    m0 = box_mesh((0.06, 0.03, 0.6), (3, 2, 16))
    m1 = refine.subdivide(m0, 1)
    ops = [(assembly.stiffness_matrix(m.nodes, m.hexes, D), assembly.mass_matrix(m.nodes,
                                                                                m.hexes, 7850.))
           for m in (m0, m1)]
    return m0, m1, ops


def test_direct_modes_equal_free_modes(beam):
    _, m1, ops = beam
    K, M = ops[1]
    a, b = convergence.direct_modes(K, M, 8), modal.free_modes(K, M, 8)
    # ARPACK's Ritz values carry ~1e-11 relative error (cond(K - sigma M) * eps)
    np.testing.assert_allclose(a.frequencies_hz, b.frequencies_hz, rtol=1e-9)
    np.testing.assert_allclose(np.abs(convergence.mac_matrix(a.shapes, b.shapes, M).diagonal()), 1,
                               atol=1e-8)


def test_lobpcg_two_grid_equals_shift_invert(beam):
    m0, m1, ops = beam
    (K0, M0), (K1, M1) = ops
    coarse = convergence.direct_modes(K0, M0, 11)
    P = convergence.dof_prolongation(refine.prolongation(m0))
    modes, info = convergence.lobpcg_modes(K1, M1, P @ coarse.shapes, P,
                                      assembly.rigid_body_modes(m1.nodes), 8, rtol=1e-8)
    ref = convergence.direct_modes(K1, M1, 8)
    # residual 1e-8 bounds the eigenvalue error to ~1e-16; the reference has ARPACK's ~1e-11
    np.testing.assert_allclose(modes.frequencies_hz[:8], ref.frequencies_hz, rtol=1e-9)
    assert np.all(info["relative_residuals"][:8] <= 1e-8)
    assert np.abs(modes.rigid_eigenvalues).max() < 1e-6 * (2 * np.pi * 100) ** 2
    # converged from above: the refined beam is softer in every mode
    assert np.all(ref.frequencies_hz < coarse.frequencies_hz[:8])


def test_match_modes_recovers_a_permutation(beam):
    _, m1, ops = beam
    K, M = ops[1]
    modes = convergence.direct_modes(K, M, 8)
    perm = np.array([1, 0, 2, 5, 3, 4, 7, 6])
    idx, mac = convergence.match_modes(modes.shapes, -modes.shapes[:, perm], M)
    np.testing.assert_array_equal(perm[idx], np.arange(8))
    np.testing.assert_allclose(mac, 1.0, atol=1e-10)


def test_richardson_recovers_order_and_limit():
    h = np.array([1.0, 0.5, 0.25])
    p = np.array([1.0, 1.5, 2.0, 0.8])
    f = 500.0 + 40.0 * h[:, None] ** p[None, :]
    fit = convergence.richardson(f)
    np.testing.assert_allclose(fit["order"], p, rtol=1e-10)
    np.testing.assert_allclose(fit["limit"], 500.0, rtol=1e-12)
    np.testing.assert_allclose(fit["C"], 40.0, rtol=1e-9)
    bad = convergence.richardson(np.array([[3.0], [2.0], [2.5]]))
    assert np.isnan(bad["order"][0]) and not bad["monotone"][0]
    with pytest.raises(ValueError, match="three levels"):
        convergence.richardson(f[:2])
