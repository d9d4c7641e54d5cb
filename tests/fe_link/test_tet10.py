"""The tet10 element against exact references: quadrature, gmsh's node order, the patch
test, Timoshenko & Goodier's cantilever (a closed form of degree 3, so the quadratic element
converges to it), and the stress concentration of a hole in a strip (Howland's 3.03)."""

import math

import numpy as np
import pytest
import scipy.sparse.linalg as spla
from hypothesis import given
from hypothesis import strategies as st

from trackchain.fe_link import assembly, cad, hex8, patches, stress, tet10

E = 210e9


def solve(K, f, fixed, values):
    """u (3n,) with u[fixed] = values and K u = f on the other dofs."""
    u = np.zeros(K.shape[0])
    u[fixed] = values
    free = np.setdiff1d(np.arange(K.shape[0]), fixed)
    u[free] = spla.spsolve(K[free][:, free].tocsc(), f[free] - K[free][:, fixed] @ u[fixed])
    return u


def dofs(idx, comps=(0, 1, 2)):
    return (3 * np.asarray(idx)[:, None] + np.asarray(comps)).ravel()


@pytest.mark.parametrize("degree", [2, 3, 5, 7])
def test_quadrature_integrates_monomials(degree):
    """int x^a y^b z^c over the unit tet = a! b! c! / (a + b + c + 3)!"""
    pts, w = tet10.gauss_points(degree)
    for a in range(degree + 1):
        for b in range(degree + 1 - a):
            c = degree - a - b
            exact = math.factorial(a) * math.factorial(b) * math.factorial(c) / math.factorial(
                a + b + c + 3)
            assert (w * pts[:, 0] ** a * pts[:, 1] ** b * pts[:, 2] ** c).sum() == pytest.approx(
                exact, rel=1e-12)


@given(st.lists(st.floats(0, 0.33), min_size=3, max_size=3))
def test_partition_of_unity(xi):
    N, dN = tet10.shape_functions(np.array([xi]))
    assert N.sum() == pytest.approx(1.0)
    np.testing.assert_allclose(dN.sum(axis=1), 0.0, atol=1e-13)


def test_node_order_is_gmsh_and_shape_functions_are_nodal():
    gmsh = pytest.importorskip("gmsh")
    gmsh.initialize()
    try:
        props = gmsh.model.mesh.getElementProperties(11)
    finally:
        gmsh.finalize()
    np.testing.assert_array_equal(np.reshape(props[4], (10, 3)), tet10.NODES_XI)
    np.testing.assert_allclose(tet10.shape_functions(tet10.NODES_XI)[0], np.eye(10), atol=1e-15)


@pytest.fixture(scope="module")
def box():
    return cad.box_tet_mesh((1.0, 0.5, 0.3), 0.15)


def test_box_volume_faces_and_rigid_modes(box):
    """The volume, the outward boundary (divergence theorem: int n dA = 0, int x.n dA = 3V),
    and K's six zero-energy modes."""
    vol = tet10.volumes(box.nodes[box.tets]).sum()
    assert vol == pytest.approx(0.15, rel=1e-12)
    x, ndA, _ = tet10.face_quadrature(box.nodes[box.faces])
    np.testing.assert_allclose(ndA.sum((0, 1)), 0.0, atol=1e-14)
    assert np.einsum("fgi,fgi->", x, ndA) == pytest.approx(3 * vol, rel=1e-12)
    K = assembly.stiffness_matrix(box.nodes, box.tets, hex8.elasticity_matrix(E, 0.3))
    R = assembly.rigid_body_modes(box.nodes)
    assert np.abs(K @ R).max() < 1e-6 * abs(K).max()
    M = assembly.mass_matrix(box.nodes, box.tets, 7850.0)
    assert (R[:, 0] @ M @ R[:, 0]) == pytest.approx(7850.0 * vol, rel=1e-12)


@pytest.mark.parametrize("order", [1, 2])
def test_patch_test_linear_and_quadratic_fields(box, order):
    """Boundary nodes on an exact field, interior solved: a linear field (constant stress) and
    a quadratic one in equilibrium without body force (pure bending with nu = 0:
    u = -k x y, v = k x^2 / 2) are reproduced to round-off, and so are their nodal stresses."""
    nu = 0.3 if order == 1 else 0.0
    D = hex8.elasticity_matrix(E, nu)
    K = assembly.stiffness_matrix(box.nodes, box.tets, D)
    x, y = box.nodes[:, 0], box.nodes[:, 1]
    if order == 1:
        A = np.array([[1, 2, 0.5], [0.3, -1, 0.2], [0.7, 0.1, 0.4]]) * 1e-4
        ue = box.nodes @ A.T
        eps = (A + A.T) / 2
        s_exact = np.broadcast_to(D @ [eps[0, 0], eps[1, 1], eps[2, 2], 2 * eps[0, 1],
                                       2 * eps[1, 2], 2 * eps[0, 2]], (len(x), 6))
    else:
        k = 1e-4
        ue = np.stack([-k * x * y, k * x ** 2 / 2, 0 * x], 1)
        s_exact = np.zeros((len(x), 6))
        s_exact[:, 0] = -E * k * y
    fixed = dofs(box.surface_nodes())
    u = solve(K, np.zeros(K.shape[0]), fixed, ue.ravel()[fixed])
    assert np.abs(u - ue.ravel()).max() < 1e-12 * np.abs(ue).max()
    s = stress.nodal_stresses(box.nodes, box.tets, D, u)
    assert np.abs(s - s_exact).max() < 1e-9 * np.abs(s_exact).max()


def test_cantilever_converges_to_timoshenko_goodier():
    """Plane-stress cantilever of Timoshenko & Goodier (Theory of Elasticity, art. 21), nu = 0
    so that the 2D solution is exact in 3D: load P as the parabolic shear on the end x = 0,
    the exact displacements held on the root x = L. Tip deflection P L^3 / (3 E I) and the
    bending stress at mid-span's top, to 0.5 % on the finest of three meshes, the errors
    falling with the element size."""
    L, c, b, P = 1.0, 0.05, 0.1, 1000.0
    I = b * (2 * c) ** 3 / 12
    G = E / 2
    D = hex8.elasticity_matrix(E, 0.0)
    errors = []
    for size in (0.1, 0.05, 0.033):
        m = cad.box_tet_mesh((L, 2 * c, b), size)
        x, y = m.nodes[:, 0], m.nodes[:, 1] - c
        K = assembly.stiffness_matrix(m.nodes, m.tets, D)
        u_ex = -P * x ** 2 * y / (2 * E * I) + P * y ** 3 / (6 * G * I) + (
            P * L ** 2 / (2 * E * I) - P * c ** 2 / (2 * G * I)) * y
        v_ex = P * x ** 3 / (6 * E * I) - P * L ** 2 * x / (2 * E * I) + P * L ** 3 / (3 * E * I)
        root = np.nonzero(x > L - 1e-9)[0]
        fixed = np.concatenate([dofs(root, (0, 1)), dofs(np.arange(len(x)), (2,))])
        vals = np.stack([u_ex, v_ex, 0 * x], 1).ravel()[fixed]
        cf = m.nodes[m.faces[:, :3]].mean(1)
        end = m.faces[cf[:, 0] < 1e-9]
        f = patches.face_loads(m.nodes, end, lambda X, n: np.stack(
            [0 * X[..., 0], P / (2 * I) * (c ** 2 - (X[..., 1] - c) ** 2), 0 * X[..., 0]], -1))
        u = solve(K, f, fixed, vals)
        tip = np.nonzero((x < 1e-9) & (np.abs(y) < 1e-9))[0]
        s = stress.nodal_stresses(m.nodes, m.tets, D, u)
        top = np.nonzero(np.abs(y - c) < 1e-9)[0]
        k = top[np.argmin(np.abs(x[top] - L / 2))]
        errors.append((abs(u[3 * tip + 1].mean() / (P * L ** 3 / (3 * E * I)) - 1),
                       abs(s[k, 0] / (-P * x[k] * c / I) - 1)))
    errors = np.array(errors)
    assert errors[-1].max() < 5e-3, errors
    assert errors[-1, 0] < errors[0, 0], errors


def test_hole_in_a_strip_converges_to_howland():
    """A strip of width W with a central hole d = W / 10 in tension: Howland's (1930) gross
    stress concentration 3.03 (Heywood's fit, (2 + (1 - d/W)^3) / (1 - d/W) = 3.032); nu = 0,
    so the plane-stress value is exact through the thickness. Quarter model on its symmetry
    planes; the recovered stress at the hole's surface node on the net section converges to
    within 1 % with the errors falling."""
    r, D = 0.01, hex8.elasticity_matrix(E, 0.0)
    kt = []
    for size, hole in ((0.03, 0.004), (0.02, 0.002), (0.014, 0.001)):
        m = cad.plate_with_hole_mesh(0.1, 0.2, r, 0.005, size, hole)
        x = m.nodes
        K = assembly.stiffness_matrix(x, m.tets, D)
        fixed = np.unique(np.concatenate([dofs(np.nonzero(np.abs(x[:, a]) < 1e-9)[0], (a,))
                                          for a in range(3)]))
        cf = x[m.faces[:, :3]].mean(1)
        f = patches.face_loads(x, m.faces[cf[:, 0] > 0.2 - 1e-9],
                               lambda X, n: np.broadcast_to([1e6, 0.0, 0.0], X.shape))
        s = stress.nodal_stresses(x, m.tets, D, solve(K, f, fixed, np.zeros(len(fixed))))
        at = np.nonzero((np.abs(x[:, 0]) < 1e-9) & (np.abs(x[:, 1] - r) < 1e-7))[0]
        kt.append(s[at, 0].mean() / 1e6)
    err = np.abs(np.array(kt) / 3.03 - 1)
    assert err[-1] < 0.01, kt
    assert err[0] > err[1] > err[2] or err[-1] < 2e-3, kt


def test_traction_resultant_and_moment_are_exact(box):
    """A linear traction over the box's top face: the nodal forces' resultant and moment
    equal the traction's integrals (closed form)."""
    cf = box.nodes[box.faces[:, :3]].mean(1)
    top = box.faces[cf[:, 1] > 0.5 - 1e-9]
    f = patches.face_loads(box.nodes, top, lambda X, n: np.stack(
        [0 * X[..., 0], -(1 + X[..., 0]) * 1e3, 0 * X[..., 0]], -1)).reshape(-1, 3)
    # int_0^1 int_0^0.3 -(1 + x) dz dx = -0.45 kN; moment about z at the origin: x * F_y
    assert f.sum(0) == pytest.approx([0.0, -450.0, 0.0], abs=1e-9)
    Mz = np.sum(box.nodes[:, 0] * f[:, 1] - box.nodes[:, 1] * f[:, 0])
    assert Mz == pytest.approx(-0.3e3 * (1 / 2 + 1 / 3), rel=1e-12)
