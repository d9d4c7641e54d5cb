"""Clamped static FE snapshots.

References: linear and odd-symmetric in the load, zero for no load; a slender hex8 beam
against Timoshenko beam theory, clamped at both ends with a load at mid-span
(delta = P L^3 / (192 E I) + P L / (4 kappa G A), each wall carrying P / 2) and as a
cantilever loaded at a = L / 2 (delta = P a^3 / (3 E I) + P a / (kappa G A)); on the link,
zero displacement on both pin bores and reactions in equilibrium with the applied load.
"""

import numpy as np
import pytest

from trackchain.fe_link import assembly, hex8
from trackchain.fe_link.link import LinkFE, build_link, mass_properties
from trackchain.fe_link.mesh import Mesh, box_mesh
from trackchain.params import load_params
from trackchain.postproc.static_fe import (
    StaticSolution,
    clamped_static,
    clamped_static_von_mises,
    set_load,
    solve_clamped,
)

E, NU = 210e9, 0.3


@pytest.fixture(scope="module")
def fe():
    return build_link(load_params().link, "coarse")


def test_linear_and_symmetric_in_the_load(fe):
    F = np.array([0.0, -2.0e4, 0.0])
    vm1 = clamped_static_von_mises(fe, "rail_tops", F)
    vm2 = clamped_static_von_mises(fe, "rail_tops", 2 * F)
    np.testing.assert_allclose(vm2, 2 * vm1, rtol=1e-9, atol=1e-6)
    np.testing.assert_allclose(clamped_static_von_mises(fe, "rail_tops", -F), vm1, rtol=1e-9)
    assert vm1.max() > 1e5
    assert np.all(clamped_static_von_mises(fe, "rail_tops", np.zeros(3)) == 0)


# --------------------------------------------------------------------------------------------
# a beam with an analytic deflection
# --------------------------------------------------------------------------------------------
L, H, B = 1.0, 0.05, 0.05  # m, slender: L / h = 20


@pytest.fixture(scope="module")
def beam() -> LinkFE:
    """A box beam along x as a LinkFE: its end faces are the node sets ``rear_bore``
    (x = 0) and ``front_bore`` (x = L), its mid-span section the set ``mid``."""
    box = box_mesh((L, H, B), (40, 4, 4))
    x = box.nodes[:, 0]
    sets = {"rear_bore": np.nonzero(x < 1e-12)[0], "front_bore": np.nonzero(x > L - 1e-12)[0],
            "mid": np.nonzero(np.abs(x - L / 2) < 1e-12)[0]}
    mesh = Mesh(box.nodes, box.hexes, box.region, sets)
    D = hex8.elasticity_matrix(E, NU)
    K = assembly.stiffness_matrix(mesh.nodes, mesh.hexes, D, "incompatible")
    M = assembly.mass_matrix(mesh.nodes, mesh.hexes, 7850.0)
    return LinkFE("beam", mesh, D, K, M, mass_properties(mesh, 7850.0 * L * H * B))


@pytest.mark.parametrize("clamped_sets", [("rear_bore", "front_bore"), ("rear_bore",)],
                         ids=["clamped-clamped", "cantilever"])
def test_beam_mid_span_deflection_against_timoshenko(beam, clamped_sets):
    """Mean deflection of the loaded mid-span section. The FE solution converges from the
    stiff side: 1.7 % below Timoshenko on this mesh (1.0 % on one twice as fine), the rest
    being the 3D clamp, which also holds the section's Poisson contraction and warping at the
    wall, and the load on one section of nodes. Hence the band [-3 %, +0.5 %]. A missing
    clamp turns the clamped-clamped beam into a cantilever: 8 times the deflection."""
    P = 1.0e3
    G, I, A = E / (2 * (1 + NU)), B * H**3 / 12, B * H
    kappa = 10 * (1 + NU) / (12 + 11 * NU)
    if len(clamped_sets) == 2:
        ref = P * L**3 / (192 * E * I) + P * L / (4 * kappa * G * A)
        sol = clamped_static(beam, "mid", np.array([0.0, -P, 0.0]))  # the default clamps
    else:
        a = L / 2
        ref = P * a**3 / (3 * E * I) + P * a / (kappa * G * A)
        sol = clamped_static(beam, "mid", np.array([0.0, -P, 0.0]), clamped_sets=clamped_sets)
    assert isinstance(sol, StaticSolution)
    deflection = -sol.u[beam.mesh.node_sets["mid"], 1].mean()
    assert 0.97 * ref < deflection < 1.005 * ref, f"{deflection / ref - 1:+.2%}"
    walls = [sol.reactions[beam.mesh.node_sets[s], 1].sum() for s in clamped_sets]
    # symmetric: P / 2 on each wall; cantilever: P on the one wall
    np.testing.assert_allclose(walls, P / len(clamped_sets), rtol=1e-8)


# --------------------------------------------------------------------------------------------
# the link, both pin bores clamped
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("set_name", ["rail_tops", "ground_points", "bushing_surface"])
def test_link_clamped_at_both_bores_is_in_equilibrium(fe, set_name):
    rng = np.random.default_rng(4)
    F, M = rng.normal(size=3) * 1e4, rng.normal(size=3) * 5e2  # body frame, M about the CoM
    sol = clamped_static(fe, set_name, F, M)
    sets = fe.mesh.node_sets
    n = fe.mesh.n_nodes
    assert sol.u.shape == sol.reactions.shape == (n, 3)
    bores = np.union1d(sets["rear_bore"], sets["front_bore"])
    assert np.abs(sol.u).max() > 1e-7  # m: it did deform ...
    assert np.all(sol.u[bores] == 0)  # ... but not at the clamps
    other = np.setdiff1d(np.arange(n), bores)
    assert np.all(sol.reactions[other] == 0)
    if set_name != "bushing_surface":  # the bushing sits on the clamped rear pin interface
        for s in ("rear_bore", "front_bore"):  # a load on the link body reaches both bores
            assert np.abs(sol.reactions[sets[s]].sum(0)).max() > 1e-3 * np.abs(F).max()
    # equilibrium: the reactions' resultant and moment about the CoM cancel the applied load
    r = fe.mesh.nodes - fe.props.center_of_mass
    np.testing.assert_allclose(sol.reactions.sum(0), -F, rtol=1e-8,
                               atol=1e-8 * np.abs(F).max())
    np.testing.assert_allclose(np.cross(r, sol.reactions).sum(0), -M, rtol=1e-8,
                               atol=1e-8 * np.abs(M).max())
    # K u = f on the free nodes, and the stresses are those of clamped_static_von_mises
    f = set_load(fe, set_name, F, M)
    residual = (fe.K @ sol.u.ravel()).reshape(n, 3) - f
    assert np.abs(residual[other]).max() < 1e-8 * np.abs(F).max()
    np.testing.assert_array_equal(sol.von_mises, clamped_static_von_mises(fe, set_name, F, M))


def test_solve_clamped_rejects_a_free_body(beam):
    with pytest.raises(ValueError, match="no clamped node"):
        solve_clamped(beam.K, beam.mesh.n_nodes, np.array([], int),
                      np.zeros((beam.mesh.n_nodes, 3)))
