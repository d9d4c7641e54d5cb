"""The patch route (postproc.patch_stress): hat weights reproduce linear functions (closed
form); the route's coefficients carry every set's recorded wrench exactly (the link's load
is the vehicle's, whatever the interpolation); with the stations and angles on basis nodes
the interpolated load is the direct one (to round-off); the basis' stresses of a history are
those of solving each instant's direct load; the record of a run sums to its compact loads."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trackchain.fe_link import patch_basis as pb
from trackchain.fe_link.quadratic_link import InertiaRelief, surface_stresses
from trackchain.fe_link.stress import von_mises
from trackchain.postproc import patch_stress as ps
from trackchain.postproc.patch_loads import PATCH_NAMES

COM = np.array([0.001, 0.012, 0.0])
NODES = np.array([-0.1, -0.05, 0.0, 0.02, 0.1])


@settings(max_examples=50, deadline=None)
@given(x=st.lists(st.floats(-0.1, 0.1), min_size=1, max_size=20))
def test_hat_weights_reproduce_linear_functions(x):
    w = ps.hat_weights(np.array(x), NODES)
    assert np.all(w >= 0)
    assert np.allclose(w.sum(1), 1.0)
    assert np.allclose(w @ NODES, x, atol=1e-15)
    assert np.all((w > 0).sum(1) <= 2)


@settings(max_examples=50, deadline=None)
@given(t=st.lists(st.floats(-10.0, 10.0), min_size=1, max_size=20))
def test_periodic_hat_weights_wrap_round_the_turn(t):
    angles = pb.basis_angles(30.0)
    w = ps.periodic_hat_weights(np.array(t), angles)
    assert np.all(w >= 0) and np.allclose(w.sum(1), 1.0)
    # the weighted angle (unwrapped about the two nodes) is the angle itself
    j = np.argmax(w, 1)
    rel = np.angle(np.exp(1j * (angles[None, :] - angles[j][:, None])))  # nodes about node j
    mid = angles[j] + (w * rel).sum(1)
    assert np.allclose(np.angle(np.exp(1j * (mid - np.array(t)))), 0.0, atol=1e-12)
    on = ps.periodic_hat_weights(angles, angles)
    assert np.allclose(on, np.eye(len(angles)))


@pytest.fixture(scope="module")
def route(coarse_link):
    """The coarse link's basis loads and a PatchBasis of them (stresses not solved)."""
    link, fe = coarse_link
    st_, an = pb.rail_stations(link), pb.basis_angles()
    loads, names, slices = pb.basis_loads(fe, link, COM, st_, an)
    W = pb.wrenches(fe.mesh.nodes, loads, COM)
    basis = pb.PatchBasis(names, slices, st_, an, COM, W, np.zeros(0, int),
                          np.zeros((len(names), 0, 6)))
    return link, fe, loads, basis


def random_loads(rng, basis, n_t: int, on_nodes: bool = False):
    """Compact components (n_t, 33) and contact values (n_t, 37) of random loads: every
    set's wrench, the ground points' forces, a wheel on each rail at a station (a basis
    station with ``on_nodes``), the bearings' forces at angles (basis angles)."""
    compact = rng.normal(0, 1e4, (n_t, 33))
    compact[:, 30:] = rng.normal(0, 5.0, (n_t, 3))  # angular velocity
    values = np.zeros((n_t, len(PATCH_NAMES)))
    values[:, :27] = rng.normal(0, 2e3, (n_t, 27))
    for r in range(2):
        i = 27 + 5 * r
        values[:, i] = (rng.choice(basis.stations, n_t) if on_nodes
                        else rng.uniform(basis.stations[0], basis.stations[-1], n_t))
        values[:, i + 2:i + 5] = rng.normal(0, 1e4, (n_t, 3))
    if on_nodes:
        for label in pb.BEARING_GROUPS:
            j = ps.COMPACT.index(f"{label}.Fx")
            a = rng.choice(basis.angles, n_t)
            m = rng.uniform(1e3, 3e4, n_t)
            compact[:, j], compact[:, j + 1] = m * np.cos(a), m * np.sin(a)
    return compact, values


def test_the_route_carries_each_sets_recorded_wrench_exactly(route):
    link, fe, loads, basis = route
    compact, values = random_loads(np.random.default_rng(1), basis, 20)
    c = ps.coefficients(basis, compact, values)
    sl = basis.slices
    for label, groups in ps.SET_COLUMNS.items():
        cols = [g for g in groups] + [f"wrench.{label}"]
        carried = sum(c[:, sl[g]] @ basis.wrench[sl[g]] for g in cols)
        j = ps.COMPACT.index(f"{label}.Fx")
        # to round-off: the wrench columns' own wrench is the identity to 1e-12
        assert np.allclose(carried, compact[:, j:j + 6], rtol=0,
                           atol=1e-10 * np.abs(compact).max()), label
    # the ground points' patches carry the points' own forces
    assert np.allclose(c[:, sl["ground"]], values[:, :27])


def test_on_basis_nodes_the_interpolated_load_is_the_direct_load(route):
    link, fe, loads, basis = route
    compact, values = random_loads(np.random.default_rng(2), basis, 4, on_nodes=True)
    c = ps.coefficients(basis, compact, values)
    for k in range(len(c)):
        direct = ps.direct_loads(fe, link, COM, compact[k], values[k])
        interp = loads @ c[k]
        assert np.abs(interp - direct).max() <= 1e-9 * np.abs(direct).max()


def test_between_nodes_the_direct_load_has_the_same_total(route):
    """Off the nodes the distribution differs (the study measures it), the total not."""
    link, fe, loads, basis = route
    compact, values = random_loads(np.random.default_rng(3), basis, 3)
    c = ps.coefficients(basis, compact, values)
    for k in range(len(c)):
        direct = ps.direct_loads(fe, link, COM, compact[k], values[k])
        a = pb.wrenches(fe.mesh.nodes, (loads @ c[k])[:, None], COM)
        b = pb.wrenches(fe.mesh.nodes, direct[:, None], COM)
        assert np.allclose(a, b, rtol=0, atol=1e-7 * np.abs(b).max())


def test_surface_von_mises_in_chunks_is_the_whole_history_at_once():
    """Peaks, their steps and the masked step maxima, chunked in single precision, against
    the history computed at once in double precision (synthetic basis)."""
    rng = np.random.default_rng(5)
    J, ns, n_t = 7, 50, 23
    basis = pb.PatchBasis(tuple(map(str, range(J))), {}, NODES, pb.basis_angles(), COM,
                          np.zeros((J, 6)), np.arange(ns), rng.normal(0, 1e6, (J, ns, 6)))
    c = rng.normal(size=(n_t, J))
    mask = rng.random(ns) < 0.5
    peak, at, step_max = ps.surface_von_mises(basis, c, chunk=5, mask=mask)
    vm = von_mises(np.einsum("tj,jsi->tsi", c, basis.stresses))
    assert np.allclose(peak, vm.max(0), rtol=1e-5)
    assert np.array_equal(at, vm.argmax(0))
    assert np.allclose(step_max, vm[:, mask].max(1), rtol=1e-5)


@pytest.mark.slow
def test_the_histories_stresses_are_those_of_the_direct_solves(coarse_link):
    """build_patch_basis + coefficients + surface_von_mises against solving each instant's
    direct load on nodes (stations and angles on the basis): the same peaks (1e-6, the
    single-precision history) at the same steps."""
    link, fe = coarse_link
    solver = InertiaRelief(fe)
    basis = pb.build_patch_basis(fe, link, COM, solver, station_spacing=0.06, angle_step=45.0)
    compact, values = random_loads(np.random.default_rng(4), basis, 6, on_nodes=True)
    c = ps.coefficients(basis, compact, values)
    peak, at, step_max = ps.surface_von_mises(basis, c, chunk=4)
    direct = np.column_stack([ps.direct_loads(fe, link, COM, compact[k], values[k])
                              for k in range(len(c))])
    surf, S = surface_stresses(fe, solver.solve(direct))
    assert np.array_equal(surf, basis.surface)
    vm = von_mises(S)  # (n_t, ns)
    assert np.allclose(peak, vm.max(0), rtol=1e-5, atol=1e-6 * vm.max())
    assert np.allclose(step_max, vm.max(1), rtol=1e-5)
    clear = vm.max(0) > 1.001 * np.sort(vm, 0)[-2]  # nodes with a clear peak step
    assert np.array_equal(at[clear], vm.argmax(0)[clear])
