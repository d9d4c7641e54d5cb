"""The filleted tet10 link: its parameters' refusals (before any meshing), its solid (mass,
the fillets rounding every re-entrant edge but the plate's end corners), the patch loads'
resultants (closed form) and their static responses against a direct bordered FE solve."""

import dataclasses

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from trackchain.fe_link import patches
from trackchain.fe_link import quadratic_convergence as qc
from trackchain.fe_link.quadratic_link import InertiaRelief, build_quadratic_link, rear_bore_faces
from trackchain.fe_link.reduced import rigid_modes
from trackchain.params import ParameterError, load_params, max_fillet_radius

LINK = load_params().link


def with_quadratic(**kw):
    return dataclasses.replace(LINK, quadratic=dataclasses.replace(LINK.quadratic, **kw))


@pytest.mark.parametrize("kw, name", [
    ({"fillet_radius": 0.004}, "fillet_radius"),  # > half the bushing's 6.5 mm wall
    ({"fillet_radius": -0.001}, "fillet_radius"),
    ({"element_size": 0.002}, "element_size"),
    ({"element_size": 0.05}, "element_size"),
    ({"q3": 0.0005}, "q3"),
    ({"q1": 0.02}, "q1"),  # larger than the bulk size
    ({"rail_strip_width": 0.0}, "rail_strip_width"),
    ({"ground_patch_length": 0.0}, "ground_patch_length"),
    ({"tooth_half_angle": 0.0}, "tooth_half_angle"),
])
def test_bad_quadratic_parameters_are_refused_naming_them(kw, name):
    with pytest.raises(ParameterError, match=f"link.quadratic.{name}"):
        with_quadratic(**kw)


def test_fillet_bound_is_half_the_thinnest_wall():
    g = LINK.geometry
    assert max_fillet_radius(g) == pytest.approx(0.5 * (g.bushing_radius - g.rear_bore_radius))
    with_quadratic(fillet_radius=max_fillet_radius(g))  # the bound itself is allowed


def test_bad_mesh_name_is_refused_before_meshing():
    with pytest.raises(ParameterError, match="mesh = 'q4'"):
        build_quadratic_link(LINK, "q4")


@pytest.fixture(scope="module")
def coarse(coarse_link):
    """The shared coarse filleted link (tests/conftest.py)."""
    return coarse_link


def test_solid_weighs_the_link_and_keeps_only_the_plate_end_corners_sharp(coarse):
    link, fe = coarse
    g = link.geometry
    assert fe.props.mass == pytest.approx(link.mass, rel=1e-12)
    # the fillets add material in the corners: more volume than the sharp paper solid's
    # plate, grousers and rails, a steel-like density
    assert 7000 < fe.props.density < 8200
    # 14 sharp edges left, all at the plate's ends (x = +-plate_length / 2) at plate top height
    assert len(fe.sharp) == 14
    pts = np.concatenate(fe.sharp)
    assert np.allclose(np.abs(pts[:, 0]), g.plate_length / 2, atol=1e-6)
    assert np.all(np.abs(pts[:, 1] - g.plate_top) <= link.quadratic.fillet_radius + 1e-6)
    for name in ("front_bore", "bushing_surface", "rail_tops", "grouser_tips"):
        assert len(fe.mesh.face_sets[name]) > 0, name


def test_uniform_patch_loads_carry_their_force_exactly(coarse):
    """Each ground point's patch: the nodal forces sum to its own force (all nine differ)."""
    link, fe = coarse
    rng = np.random.default_rng(1)
    for k in range(9):
        F = rng.normal(size=3) * 1e3
        faces, inside = qc.ground_patch(fe, link, k)
        f = patches.region_loads(fe.mesh.nodes, faces, F, inside)
        np.testing.assert_allclose(f.reshape(-1, 3).sum(0), F, atol=1e-9 * np.abs(F).max())


@pytest.mark.parametrize("angle", [0.0, 40.0, 135.0])
def test_bearing_pressure_resultant_is_the_pin_force(coarse, angle):
    """The cosine bearing pressure on the front bore: resultant = F along F; across F it is
    what the mesh's asymmetry leaves, below 2 % of |F|; no axial force (normal pressure on a
    z-parallel cylinder)."""
    link, fe = coarse
    g = link.geometry
    d = np.array([np.cos(np.radians(angle)), np.sin(np.radians(angle))])
    faces = fe.mesh.faces[fe.mesh.face_sets["front_bore"]]
    f = patches.bearing_loads(fe.mesh.nodes, faces, (g.pitch / 2, 0.0), 1e4 * d)
    R = f.reshape(-1, 3).sum(0)
    assert R[:2] @ d == pytest.approx(1e4, rel=1e-12)
    assert abs(R[0] * d[1] - R[1] * d[0]) < 0.02 * 1e4
    assert abs(R[2]) < 1e-6 * 1e4


def test_patch_responses_equal_the_direct_bordered_solve(coarse):
    """The inertia-relief responses of the load cases (3-2-1 support and projection, one
    symmetric factorisation) against the bordered system [[K, M R], [R^T M, 0]] (as
    trackchain.fe_link.reduced.attachment_modes) solved by SuperLU directly, to 1e-6; the
    response of the nine patches' sum is the sum of their responses (the basis superposes)."""
    link, fe = coarse
    cases = qc.load_cases(fe, link)
    F = np.column_stack(list(cases.values()))
    solver = InertiaRelief(fe)
    u = solver.solve(F)
    R = rigid_modes(fe.mesh.nodes - fe.props.center_of_mass)
    MR = sp.csr_matrix(fe.M @ R)
    A = sp.bmat([[fe.K, MR], [MR.T, None]], format="csc")  # the bordered system, direct
    ref = spla.splu(A, permc_spec="MMD_AT_PLUS_A").solve(
        np.vstack([F, np.zeros((6, F.shape[1]))]))[:fe.n_dofs]
    assert np.abs(u - ref).max() < 1e-6 * np.abs(ref).max()
    def point_load(k):
        faces, inside = qc.ground_patch(fe, link, k)
        return patches.region_loads(fe.mesh.nodes, faces, qc.GROUND_POINT_FORCE, inside)
    parts = np.column_stack([point_load(k) for k in range(9)])
    np.testing.assert_allclose(solver.solve(parts).sum(1), u[:, 0],
                               atol=1e-9 * np.abs(u[:, 0]).max())


def test_rear_bore_faces_point_into_the_bosses(coarse):
    link, fe = coarse
    faces = rear_bore_faces(fe.mesh)
    c = fe.mesh.nodes[faces[:, :3]].mean(1)
    n = np.cross(fe.mesh.nodes[faces[:, 1]] - fe.mesh.nodes[faces[:, 0]],
                 fe.mesh.nodes[faces[:, 2]] - fe.mesh.nodes[faces[:, 0]])
    radial = c[:, :2] - [-link.geometry.pitch / 2, 0.0]
    assert len(faces) > 0 and np.all(np.einsum("fi,fi->f", n[:, :2], radial) > 0)


@pytest.mark.slow
def test_table1_on_the_coarsest_filleted_mesh():
    """Table I (the paper's consistent-mass free-free frequencies) on mesh q1: the first six
    within 12 % (the fitted geometry's paper mesh is within 8.3 %; the fillets add stiffness
    at the rail-to-plate joint, and the tet10 mesh is not the paper's hex8)."""
    from trackchain.fe_link.link import paper_reference
    from trackchain.fe_link.quadratic_link import modes
    fe = build_quadratic_link(LINK, "q1")
    f = modes(fe, 6).frequencies_hz
    ref = np.array(paper_reference()["table1_link_natural_frequencies_hz"]["consistent_mass"][:6])
    assert np.all(np.abs(f / ref - 1) < 0.12), f


def test_submodel_carries_a_rigid_global_motion_exactly(coarse):
    """A submodel driven on its cut faces by a rigid motion of the global mesh (translation
    and small rotation; the global quadratic elements, curved ones included, interpolate it
    exactly) and no load returns that motion inside, with no stress: the cut faces'
    transfer and the point location on the curved map are exact."""
    from trackchain.fe_link import submodel as sm
    link, fe = coarse
    g = link.geometry
    c, w = np.array([1.0, -2.0, 0.5]) * 1e-5, np.array([0.3, -0.2, 0.5]) * 1e-4
    rigid = lambda x: c + np.cross(w, x)  # noqa: E731
    u = rigid(fe.mesh.nodes).ravel()
    spot = (0.5 * (g.grouser_x[0] + g.grouser_x[1]), g.plate_top, g.rail_center_z
            + g.rail_offset + g.rail_width / 2)  # the rear rail half's outer fillet
    sub = sm.build_submodel(g, link.quadratic.fillet_radius, spot, 0.006, 0.003, 0.008)
    us = sm.solve_submodel(sub, fe, u, np.zeros_like(u))
    exact = rigid(sub.mesh.nodes).ravel()
    assert np.abs(us - exact).max() < 1e-9 * np.abs(exact).max()
    E = link.material.youngs_modulus
    assert sm.spot_peak(sub, fe.D, us, spot, 0.003) < 1e-9 * E * np.abs(w).max()
