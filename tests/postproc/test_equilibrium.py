"""Each link's Newton-Euler equations with the reactions extracted from a saved run, with
the paper's revolute pins and with bushing pins.

Reference: m a = F and I alpha + w x I w = M for every rigid link, with its contact loads,
gravity and the two joint reactions recovered from the multipliers (Eq. 49-54) or, with
bushings, their law's forces and moments; action and reaction between neighbours.
"""

import numpy as np
import pytest

from trackchain.app.jobs import checked_params, simulate_job
from trackchain.io.results import read_results
from trackchain.params import load_params
from trackchain.postproc.equilibrium import link_reactions, newton_euler_residual


@pytest.fixture(scope="module", params=["revolute", "bushing"])
def saved(tmp_path_factory, request):
    out = tmp_path_factory.mktemp("run")
    simulate_job(checked_params(load_params(), 0.05, None, pins=request.param), out,
                 progress=False)
    return read_results(out / "results.h5")


def test_newton_euler_of_every_link(saved):
    rx = link_reactions(saved)
    r_f, r_m = newton_euler_residual(saved, rx)
    peak_f = max(np.abs(rx.rear_force).max(), np.abs(rx.front_force).max())
    arm = 0.2  # m, about a link's size
    assert peak_f > 1e3
    print(f"residuals: force {np.abs(r_f[1:]).max():.3g} N, moment "
          f"{np.abs(r_m[1:]).max():.3g} N m, peak joint force {peak_f:.3g} N")
    assert np.abs(r_f[1:]).max() < 1e-6 * peak_f
    assert np.abs(r_m[1:]).max() < 1e-6 * peak_f * arm


def test_action_equals_reaction_between_neighbours(saved):
    rx = link_reactions(saved)
    n = len(rx.links) // 2
    for side in (0, 1):
        s = slice(side * n, (side + 1) * n)
        front, rear = rx.front_force[:, s][:, :-1], rx.rear_force[:, s][:, 1:]
        np.testing.assert_allclose(front, -rear, atol=1e-9)
        np.testing.assert_allclose(rx.front_moment[:, s][:, :-1], -rx.rear_moment[:, s][:, 1:],
                                   atol=1e-9)


def test_nodal_forces_of_a_rigid_link_are_self_equilibrated(saved):
    """All nodal forces of link 50 (contact and joint wrenches spread on their node sets,
    gravity, inertia and centrifugal with the consistent mass) sum to zero force and moment."""
    from trackchain.fe_link.link import build_link
    from trackchain.fe_link.loads import distribute_wrench
    from trackchain.kinematics import rotation_from_ep
    from trackchain.postproc.modal_forces import KIND_SETS

    params = load_params()
    fe = build_link(params.link, "coarse")
    u = fe.mesh.nodes - fe.props.center_of_mass
    rx = link_reactions(saved)
    links = list(saved.contact.link_number)
    li, row = links.index(50), list(saved.bodies.number).index(50)
    kinds = saved.kinds
    t = len(saved.time) - 1
    A = rotation_from_ep(saved.bodies.euler_parameters[t, row])
    p = params.link.geometry.pitch
    f = np.zeros_like(u)

    def spread(set_name, F, M_com):  # global F, moment about the CoM -> nodal, body frame
        idx = np.asarray(fe.mesh.node_sets[set_name])
        c = u[idx].mean(0)
        Fb, Mb = A.T @ F, A.T @ M_com
        f[idx] += distribute_wrench(u[idx], Fb, Mb - np.cross(c, Fb))

    for k, kind in enumerate(kinds):
        spread(KIND_SETS[kind], saved.contact.force_global[t, k, li],
               saved.contact.moment_global[t, k, li])
    for end, x, F, M in (("rear_bore", -p / 2, rx.rear_force[t, li], rx.rear_moment[t, li]),
                         ("front_bore", p / 2, rx.front_force[t, li], rx.front_moment[t, li])):
        arm = A @ (np.array([x, 0, 0]) - fe.props.center_of_mass)
        spread(end, F, M + np.cross(arm, F))
    w = saved.bodies.angular_velocity_body[t, row]
    al = saved.bodies.angular_acceleration_body[t, row]
    b = A.T @ saved.bodies.acceleration[t, row]
    g = A.T @ np.array([0.0, -9.81, 0.0])
    field = np.broadcast_to(g - b, u.shape) - np.cross(al, u) - np.cross(w, np.cross(w, u))
    f += (fe.M @ field.ravel()).reshape(-1, 3)
    scale = np.abs(rx.front_force[t, li]).max() + np.abs(rx.rear_force[t, li]).max()
    assert scale > 100
    assert np.abs(f.sum(0)).max() < 1e-6 * scale
    assert np.abs(np.cross(u, f).sum(0)).max() < 1e-6 * scale * 0.2


def test_chassis_carried_by_its_wheel_joints(saved):
    """The chassis has only its 20 wheel joints on it: m a = sum of their forces + m g exactly,
    and at rest those forces carry its weight."""
    params = load_params()
    joints = list(saved.joints.number)
    wheel = [joints.index(b) for b in range(3, 23)]
    assert all(saved.joints.body0[j] == 2 for j in wheel)  # the chassis is body 0
    F = saved.joints.multipliers[:, wheel, :3].sum(1)  # force on the chassis
    m = params.chassis.mass
    a = saved.bodies.acceleration[:, list(saved.bodies.number).index(2)]
    r = m * a - F - m * np.array([0, -9.81, 0])
    assert np.abs(r[1:]).max() < 1e-6 * np.abs(F).max()
    # the vertical load path: sum of the wheel-joint forces = weight + m a_y (settling)
    np.testing.assert_allclose(F[1:, 1], m * 9.81 + m * a[1:, 1], rtol=1e-9)


def test_reactions_equal_exudyns_reported_joint_forces(saved):
    """F_c on a joint's first link (body 0), in the joint frame on that link, is Exudyn's
    ForceLocal (its TorqueLocal is checked out of plane in test_reactions.py); the revolute
    pins' (a bushing's ForceLocal is its law's f, tests/model/test_bushing.py)."""
    from trackchain.kinematics import rotation_from_ep
    from trackchain.postproc.reactions import joint_loads

    if saved.params.pins.bushing:
        pytest.skip("the revolute joints' multipliers")
    rows = {b: i for i, b in enumerate(saved.bodies.number)}
    A = rotation_from_ep(saved.bodies.euler_parameters)
    A0 = A[:, [rows[b] for b in saved.joints.body0]]
    A1 = A[:, [rows[b] for b in saved.joints.body1]]
    F0, M0 = joint_loads(saved.joints.multipliers, A0, A1, saved.joints.H0[None],
                         saved.joints.H1[None])
    B0 = A0 @ saved.joints.H0[None]  # joint frame on body 0, global
    f_local = np.einsum("tjik,tji->tjk", B0, F0)
    scale = np.abs(saved.joints.force_local).max()
    np.testing.assert_allclose(f_local, saved.joints.force_local, atol=1e-9 * scale)
    # and the link reactions are these forces: joint k acts on link k's front pin
    rx = link_reactions(saved)
    joints = list(saved.joints.number)
    for li, k in enumerate(rx.links):
        if k in joints:
            np.testing.assert_allclose(rx.front_force[:, li], F0[:, joints.index(k)])
