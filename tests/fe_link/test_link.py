"""The meshed track link: invariants on every resolution, Table I, node sets and picks.

References: the paper's Table I (first six consistent-mass frequencies within 10 %, mode 1
torsion, mode 2 bending, lumped below consistent mode by mode); exact invariants of a free
elastic body (six rigid modes, symmetric K and M, K positive semi-definite, Phi^T M Phi = I).
"""

import numpy as np
import pytest

from trackchain.fe_link import assembly, link
from trackchain.fe_link.mesh import REGIONS, ground_point_targets, pick_targets
from trackchain.params import ParameterError, load_params

PARAMS = load_params()
G = PARAMS.link.geometry
MESHES = ["coarse", "paper", pytest.param("fine", marks=pytest.mark.slow)]


@pytest.fixture(scope="module", params=MESHES)
def analysis(request):
    return link.analyse_link(PARAMS.link, request.param, 10)


@pytest.fixture(scope="module")
def paper():
    return link.analyse_link(PARAMS.link, "paper", 10)


def test_invariants(analysis):
    fe = analysis.fe
    for A in (fe.K, fe.M):
        assert abs(A - A.T).max() <= 1e-12 * abs(A).max()
    R = assembly.rigid_body_modes(fe.mesh.nodes)
    assert np.abs(fe.K @ R).max() < 1e-8 * abs(fe.K).max()
    np.testing.assert_allclose(R[:, :3].T @ fe.M @ R[:, :3], PARAMS.link.mass * np.eye(3),
                               rtol=1e-12, atol=1e-12)
    for modes, M in ((analysis.modes, fe.M), (analysis.lumped, fe.M_lumped)):
        Phi = modes.shapes
        np.testing.assert_allclose(Phi.T @ M @ Phi, np.eye(Phi.shape[1]), atol=1e-8)
        assert np.all(np.diff(modes.frequencies_hz) >= 0)
        assert modes.frequencies_hz[0] > 100.0  # K PSD: no spurious low or negative modes
        assert np.abs(modes.rigid_eigenvalues).max() < 1e-6 * modes.omega[0] ** 2


def test_mass_properties(analysis):
    p = analysis.fe.props
    assert p.mass == 18.7
    assert 7000 < p.density < 8500, "density far from steel: the geometry is implausible"
    # the link is mirror-symmetric about z = 0
    assert abs(p.center_of_mass[2]) < 1e-9
    assert abs(p.inertia[0, 2]) < 1e-9 and abs(p.inertia[1, 2]) < 1e-9
    # independent estimate: inertia of the lumped nodal masses
    m = analysis.fe.M_lumped.diagonal()[::3]
    r = analysis.fe.mesh.nodes - p.center_of_mass
    I_nodes = np.einsum("n,nk,nl->kl", m, r, r)
    I_nodes = np.trace(I_nodes) * np.eye(3) - I_nodes
    np.testing.assert_allclose(p.inertia, I_nodes, rtol=0.05, atol=0.01 * p.inertia.max())
    assert np.all(np.linalg.eigvalsh(p.inertia) > 0)


def test_table_one(paper):
    ref = link.paper_reference()["table1_link_natural_frequencies_hz"]
    fc, fl = paper.modes.frequencies_hz, paper.lumped.frequencies_hz
    assert paper.kinds[0] == "torsion"
    assert paper.kinds[1].startswith("bending")
    np.testing.assert_allclose(fc[:6], ref["consistent_mass"][:6], rtol=0.10)
    assert np.all(fl < fc), "lumped-mass frequencies below the consistent ones, as in Table I"


def test_paper_mesh_size_is_close_to_the_papers(paper):
    # the paper: 1682 elements, 2570 nodes
    assert 0.8 * 1682 < paper.fe.mesh.n_elements < 1.25 * 1682
    assert 0.8 * 2570 < paper.fe.mesh.n_nodes < 1.25 * 2570


def test_node_sets(analysis):
    mesh = analysis.fe.mesh
    x = mesh.nodes
    for name, xc, r in (("rear_bore", -G.pitch / 2, G.rear_bore_radius),
                        ("front_bore", G.pitch / 2, G.front_bore_radius),
                        ("bushing_surface", -G.pitch / 2, G.bushing_radius)):
        idx = mesh.node_sets[name]
        assert len(idx) > 8
        np.testing.assert_allclose(np.hypot(x[idx, 0] - xc, x[idx, 1]), r, atol=1e-9)
    np.testing.assert_allclose(x[mesh.node_sets["rail_tops"], 1], G.rail_top, atol=1e-12)
    gp = mesh.node_sets["ground_points"]
    assert len(gp) == 9
    np.testing.assert_allclose(x[gp], ground_point_targets(G), atol=1.6e-3)
    plate = x[mesh.node_sets["shoe_plate"]]
    assert plate[:, 1].min() >= G.plate_bottom - 1e-12 and plate[:, 1].max() <= G.plate_top + 1e-12


def test_picks(analysis):
    mesh = analysis.fe.mesh
    cent = mesh.centroids()
    for name, (where, target) in pick_targets(G).items():
        idx = mesh.picks[name]
        if name.startswith("element_"):
            assert REGIONS[mesh.region[idx]] == where
            assert np.linalg.norm(cent[idx] - target) < 1.5 * PARAMS.link.mesh.coarse.element_size
        else:
            assert idx in mesh.node_sets[where]
            assert np.linalg.norm(mesh.nodes[idx] - target) < 1.5 * (
                PARAMS.link.mesh.coarse.element_size)


@pytest.mark.slow
def test_paper_mesh_is_converged(paper):
    """Mesh convergence: the paper mesh is within 1.5 % of the fine mesh on the first six."""
    fine = link.link_modes(link.build_link(PARAMS.link, "fine"), 6).frequencies_hz
    np.testing.assert_allclose(paper.modes.frequencies_hz[:6], fine, rtol=0.015)


def test_coarse_mesh_is_close_to_paper(paper):
    coarse = link.link_modes(link.build_link(PARAMS.link, "coarse"), 6).frequencies_hz
    np.testing.assert_allclose(coarse, paper.modes.frequencies_hz[:6], rtol=0.03)


def test_bad_input_refused_before_meshing(monkeypatch):
    def boom(*_a, **_k):
        raise AssertionError("meshing started")

    monkeypatch.setattr(link, "build_link_mesh", boom)
    with pytest.raises(ParameterError, match="mesh = 'huge'"):
        link.analyse_link(PARAMS.link, "huge", 6)
    with pytest.raises(ParameterError, match="n = 0"):
        link.analyse_link(PARAMS.link, "paper", 0)


def test_stress_modes(analysis):
    """Rigid-body motion is stress free; stress modes are linear in the mode shapes."""
    fe = analysis.fe
    sm = link.link_stress_modes(fe, analysis.modes)
    assert sm.shape == (analysis.modes.shapes.shape[1], fe.mesh.n_elements, 6)
    from trackchain.fe_link.stress import element_stresses, von_mises

    R = assembly.rigid_body_modes(fe.mesh.nodes)
    rigid = element_stresses(fe.mesh.nodes, fe.mesh.hexes, fe.D, R)
    assert np.abs(rigid).max() < 1e-6 * np.abs(sm).max()
    combo = 2.0 * analysis.modes.shapes[:, 0] - 0.5 * analysis.modes.shapes[:, 1]
    direct = element_stresses(fe.mesh.nodes, fe.mesh.hexes, fe.D, combo)
    np.testing.assert_allclose(direct, 2.0 * sm[0] - 0.5 * sm[1], atol=1e-6 * np.abs(sm).max())
    assert np.all(von_mises(sm) >= 0)
