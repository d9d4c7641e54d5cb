"""Flexible (floating frame of reference) links in Exudyn against independent references.

References, one per test:

- eigenfrequencies of one free flexible link: the reduced basis's own frequencies (the
  linearised FFRF system at rest with a mean-axis basis is block diagonal: six rigid-body
  zeros, then Phi^T K Phi = diag(omega^2)) and fe_link's free-free modes of the full FE model
  (Ritz values are exact for vectors in the basis's span);
- a flexible pendulum against the rigid one of the same mass properties (an Exudyn rigid body,
  itself checked against the pendulum ODE integrated with scipy): the difference shrinks like
  1/E, the first-order perturbation of linear elasticity;
- a link clamped at its rear bore and loaded at its front bore against a full-FE static solve
  with scipy on fe.K with the same boundary conditions (those of Exudyn's
  ``MarkerSuperElementRigid``, written out as linear constraints on the nodal displacements);
- Newton-Euler of a swinging flexible link: m a_com = F_joint + m g, and dH/dt = M_joint about
  the centre of mass with H summed over all mesh nodes with the consistent mass matrix.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from trackchain.fe_link.link import link_modes
from trackchain.fe_link.reduced import rigid_modes
from trackchain.fe_link.stress import element_stresses, von_mises
from trackchain.kinematics import GRAVITY
from trackchain.model.flexible import (
    FlexibleLinkModel,
    add_flexible_link,
    bore_marker,
    bore_point,
    flexible_link_model,
    named_stresses,
)
from trackchain.params import load_params, with_changes

P = load_params(None)
E_STEEL = P.link.material.youngs_modulus


@cache
def _model(mesh: str = "coarse", basis: str = "free-free+attachment", interface_nodes: int = 16,
           e_factor: float = 1.0) -> FlexibleLinkModel:
    return flexible_link_model(with_changes(
        P, links__mesh=mesh, links__basis=basis, links__interface_nodes=interface_nodes,
        link__material__youngs_modulus=E_STEEL * e_factor))


def _system():
    import exudyn as exu
    import exudyn.itemInterface as ei

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    return SC, mbs, mbs.AddObject(ei.ObjectGround())


def _settings(t_end: float, h: float, rho: float = 0.8):
    import exudyn as exu

    ss = exu.SimulationSettings()
    ss.timeIntegration.numberOfSteps = int(round(t_end / h))
    ss.timeIntegration.endTime = t_end
    ss.timeIntegration.generalizedAlpha.spectralRadius = rho
    ss.timeIntegration.newton.relativeTolerance = 1e-10
    ss.timeIntegration.newton.absoluteTolerance = 1e-12
    ss.timeIntegration.verboseMode = 0
    ss.solution.file.write = False
    ss.solution.sensors.writePeriod = h  # every step
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    return ss


def _solve(mbs, t_end: float, h: float, rho: float = 0.8) -> None:
    import exudyn as exu

    mbs.Assemble()
    mbs.SolveDynamic(_settings(t_end, h, rho), solverType=exu.DynamicSolverType.GeneralizedAlpha)


def _sensor(mbs, kind: str, number: int, variable: str) -> int:
    import exudyn as exu
    import exudyn.itemInterface as ei

    ov = getattr(exu.OutputVariableType, variable)
    if kind == "node":
        s = ei.SensorNode(nodeNumber=number, outputVariableType=ov, storeInternal=True)
    elif kind == "object":
        s = ei.SensorObject(objectNumber=number, outputVariableType=ov, storeInternal=True)
    else:
        s = ei.SensorMarker(markerNumber=number, outputVariableType=ov, storeInternal=True)
    return mbs.AddSensor(s)


def _skew(a: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def _interface_rotation_matrix(points: np.ndarray) -> np.ndarray:
    """W^-1 S (3, 3N): the least-squares rotation theta = W^-1 sum_i w_i p_i x u_i of the
    displacements u (3N,) of ``points`` (N, 3) with equal weights w_i = 1/N, p_i from their
    mean, W = -sum_i w_i p~_i p~_i (Exudyn's MarkerSuperElementRigid, alternative approach)."""
    p = points - points.mean(0)
    w = 1.0 / len(p)
    W = -w * sum(_skew(x) @ _skew(x) for x in p)
    return np.linalg.solve(W, w * np.hstack([_skew(x) for x in p]))


# --------------------------------------------------------------------------------------------
# 1. eigenfrequencies of one free flexible link
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("basis", ["free-free", "free-free+attachment"])
def test_free_link_eigenfrequencies(basis):
    """Linearised at rest, a free FFRF body with a mean-axis, M-orthonormal, K-diagonal basis
    has six rigid-body zeros and then exactly the basis's omega^2: measured 1e-13..2e-12
    relative (round-off), asserted 1e-9. Its first six are fe_link's free-free frequencies
    (the free-free modes lie in the basis's span, so their Ritz values are exact): measured
    6e-11 (eigsh tolerance), asserted 1e-8 (the issue's bound is 1 %)."""
    model = _model(basis=basis)
    _, mbs, _ = _system()
    add_flexible_link(mbs, model, [0.0, 0.0, 0.0], np.eye(3), [0.0, 0.0, 0.0])
    mbs.Assemble()
    ev, _ = mbs.ComputeODE2Eigenvalues()  # omega^2, ascending, the Euler parameter
    ev = np.sort(np.asarray(ev))           # constraint projected out
    b = model.basis
    assert ev.shape == (6 + b.n_modes,)
    assert np.abs(ev[:6]).max() < 1e-9 * b.omega[0] ** 2
    f_exu = np.sqrt(ev[6:]) / (2 * np.pi)
    np.testing.assert_allclose(f_exu, b.frequencies_hz, rtol=1e-9)
    f_fe = link_modes(model.fe, 6).frequencies_hz
    np.testing.assert_allclose(f_exu[:6], f_fe, rtol=1e-8)
    np.testing.assert_allclose(f_exu[:6], f_fe, rtol=1e-2)


# --------------------------------------------------------------------------------------------
# 2. the flexible pendulum tends to the rigid one as E grows
# --------------------------------------------------------------------------------------------
T_SWING, H_SWING = 0.2, 2e-4  # s: from horizontal to ~70 degrees below


def _pivot_arm(fe, bp):
    """(mass, c - bp (3,) from the pivot to the centre of mass, link frame, I_O about z)."""
    m, r = fe.props.mass, fe.props.center_of_mass - bp
    return m, r, fe.props.inertia[2, 2] + m * (r[0] ** 2 + r[1] ** 2)


def _rigid_pendulum(model: FlexibleLinkModel):
    """An Exudyn rigid body (node at the centre of mass, fe.props) hinged at the rear bore
    centre to ground at the origin, released at rest from horizontal: (t, frame angle, force
    of the joint on the link (n, 3))."""
    import exudyn.itemInterface as ei
    from exudyn.rigidBodyUtilities import RigidBodyInertia

    fe = model.fe
    bp = bore_point(model, "rear_bore")
    _, mbs, ground = _system()
    c = fe.props.center_of_mass
    d = mbs.CreateRigidBody(inertia=RigidBodyInertia(fe.props.mass, fe.props.inertia),
                            referencePosition=list(c - bp), gravity=list(GRAVITY),
                            returnDict=True)
    mb = mbs.AddMarker(ei.MarkerBodyRigid(bodyNumber=d["bodyNumber"],
                                          localPosition=list(bp - c)))
    mg = mbs.AddMarker(ei.MarkerBodyRigid(bodyNumber=ground, localPosition=[0.0, 0.0, 0.0]))
    joint = mbs.AddObject(ei.ObjectJointRevoluteZ(markerNumbers=[mg, mb]))
    sA = _sensor(mbs, "node", d["nodeNumber"], "RotationMatrix")
    sF = _sensor(mbs, "object", joint, "ForceLocal")
    _solve(mbs, T_SWING, H_SWING)
    A, F = mbs.GetSensorStoredData(sA), mbs.GetSensorStoredData(sF)
    # ForceLocal is the raw multiplier, the force on body 0 (ground): the link gets -F
    return A[:, 0], np.arctan2(A[:, 4], A[:, 1]), -F[:, 1:]


def _flexible_pendulum(model: FlexibleLinkModel):
    """The same pendulum with the flexible link, hinged by ``bore_marker`` of its rear bore,
    released at rest from horizontal in the quasi-static deformation of its initial joint
    load (the rigid pendulum's F0 = m (a_com - g) at release: the modal coordinates q0 =
    Omega^-2 J^T F0, J the bore marker's modal Jacobian; gravity and the rigid-body inertia
    do not load a mean-axis basis), the frame placed so that the bore marker starts on the
    pivot with the ground's axes. Released undeformed instead, the sudden load excites the
    elastic modes, whose reaction oscillation (~30 % of the reaction at E = steel) does not
    shrink with E. Returns (t, frame angle, force of the joint on the link (n, 3))."""
    import exudyn.itemInterface as ei

    fe, b = model.fe, model.basis
    bp = bore_point(model, "rear_bore")
    m, r, I_O = _pivot_arm(fe, bp)
    alpha = m * (r[0] * GRAVITY[1] - r[1] * GRAVITY[0]) / I_O
    F0 = m * (alpha * np.array([-r[1], r[0], 0.0]) - GRAVITY)
    idx = b.interface["rear_bore"]
    J = b.Phi.reshape(-1, 3, b.n_modes)[idx]  # (N, 3, m) the interface nodes' mode rows
    q0 = (J.mean(0).T @ F0) / b.omega**2
    theta = _interface_rotation_matrix(fe.mesh.nodes[idx]) @ (J @ q0).ravel()
    A0 = Rotation.from_rotvec(-theta).as_matrix()
    _, mbs, ground = _system()
    fb = add_flexible_link(mbs, model, -A0 @ (bp + J.mean(0) @ q0), A0, GRAVITY)
    mbs.SetNodeParameter(fb.modal_node, "initialCoordinates", [float(x) for x in q0])
    mr, _ = bore_marker(mbs, model, fb.body, "rear_bore")
    mg = mbs.AddMarker(ei.MarkerBodyRigid(bodyNumber=ground, localPosition=[0.0, 0.0, 0.0]))
    joint = mbs.AddObject(ei.ObjectJointRevoluteZ(markerNumbers=[mg, mr]))
    sA = _sensor(mbs, "node", fb.node, "RotationMatrix")
    sF = _sensor(mbs, "object", joint, "ForceLocal")
    _solve(mbs, T_SWING, H_SWING)
    A, F = mbs.GetSensorStoredData(sA), mbs.GetSensorStoredData(sF)
    return A[:, 0], np.arctan2(A[:, 4], A[:, 1]), -F[:, 1:]


def test_rigid_pendulum_reference_against_the_ode():
    """The rigid reference of the next test: the Exudyn rigid pendulum against the pendulum
    ODE I_O phi'' = (r(phi) x m g)_z integrated with scipy (DOP853, rtol 1e-11), and its
    joint force against m (a_com - g). Generalized-alpha is second order: its phase error
    after a time T is about (omega h)^2 omega T (omega = sqrt(m g d / I_O) = 8.4 rad/s), here
    4.8e-6; measured 1.1e-6 rad in the angle (2.8e-7 at half the step) and 1.2e-6 relative in
    the force (6.8e-7 at half the step); both asserted below that estimate."""
    model = _model()
    t, phi, F = _rigid_pendulum(model)
    m, r, I_O = _pivot_arm(model.fe, bore_point(model, "rear_bore"))

    def rhs(_, y):
        c, s = np.cos(y[0]), np.sin(y[0])
        rx, ry = c * r[0] - s * r[1], s * r[0] + c * r[1]
        return [y[1], m * (rx * GRAVITY[1] - ry * GRAVITY[0]) / I_O]

    sol = solve_ivp(rhs, (0.0, T_SWING), [0.0, 0.0], t_eval=t, rtol=1e-11, atol=1e-13,
                    method="DOP853")
    phi_ref, w = sol.y
    alpha = np.array([rhs(0, y)[1] for y in sol.y.T])
    c, s = np.cos(phi_ref), np.sin(phi_ref)
    rg = np.stack([c * r[0] - s * r[1], s * r[0] + c * r[1], np.zeros_like(c)], 1)
    ez = np.array([0.0, 0.0, 1.0])
    a_com = alpha[:, None] * np.cross(ez, rg) - w[:, None] ** 2 * rg
    F_ref = m * (a_com - GRAVITY)
    omega = np.sqrt(m * np.linalg.norm(GRAVITY) * np.linalg.norm(r[:2]) / I_O)
    bound = (omega * H_SWING) ** 2 * omega * T_SWING
    assert np.abs(phi - phi_ref).max() < bound
    assert np.abs(F - F_ref).max() < bound * np.abs(F_ref).max()


def test_flexible_pendulum_tends_to_rigid_like_one_over_E():
    """Difference of the flexible pendulum from the rigid one, in the frame angle at 0.2 s
    (released horizontal, ~70 degrees swung) and in the joint force (largest over all steps,
    relative), for E = 0.01, 0.1 and 1 times steel. Linear elasticity makes it first order in
    the deformation, i.e. ~ 1/E: measured log-log slopes -1.003 (angle) and -0.972 (force);
    asserted within +-0.05, the band the two known departures allow: the O(1/E^2) terms
    (deformation / arm ~ 2e-3 at the softest) and the comparison's numerical floor, ~9e-7 in
    the force whatever h (0.05-0.2 ms) or the Newton tolerance (measured at E = 1000 times
    steel; it is why the range stops at steel: 10 % of steel's 9.2e-6, <= 0.02 on the slope).
    The steel link must be within the quasi-static bound of its pin-to-centre-of-mass sag,
    (F_max / m) / (omega_1^2 d) = 1.9e-5 (rad and relative force); measured 2.9e-6 rad and
    9.2e-6. (With 1, 10, 100 times steel the two stiffer runs sit at that floor: measured
    force differences 8.3e-6, 1.4e-6, 6.8e-7, which measures the floor, not the rate.)"""
    factors = np.array([0.01, 0.1, 1.0])
    t, phi_r, F_r = _rigid_pendulum(_model(e_factor=1.0))
    d_angle, d_force = [], []
    for k in factors:
        model = _model(e_factor=float(k))
        t_f, phi_f, F_f = _flexible_pendulum(model)
        np.testing.assert_allclose(t_f, t)
        d_angle.append(abs(phi_f[-1] - phi_r[-1]))
        d_force.append((np.linalg.norm(F_f - F_r, axis=1) / np.linalg.norm(F_r, axis=1)).max())
    slope_angle = np.polyfit(np.log(factors), np.log(d_angle), 1)[0]
    slope_force = np.polyfit(np.log(factors), np.log(d_force), 1)[0]
    assert slope_angle == pytest.approx(-1.0, abs=0.05), (d_angle, slope_angle)
    assert slope_force == pytest.approx(-1.0, abs=0.05), (d_force, slope_force)
    model = _model(e_factor=1.0)
    m, r, _ = _pivot_arm(model.fe, bore_point(model, "rear_bore"))
    bound = np.abs(F_r).max() / m / (model.basis.omega[0] ** 2 * np.linalg.norm(r[:2]))
    assert d_angle[-1] < bound and d_force[-1] < bound, (d_angle, d_force, bound)


# --------------------------------------------------------------------------------------------
# 3. clamped at the rear bore, loaded at the front bore: against the full FE model
# --------------------------------------------------------------------------------------------
F_STATIC = 1.0e4  # N


def _marker_rows(model: FlexibleLinkModel, bore: str) -> tuple[np.ndarray, np.ndarray]:
    """Exudyn's ``bore_marker`` (a MarkerSuperElementRigid on the bore's interface nodes, equal
    weights, offset o from their mean to the bore centre) as linear functions of the nodal
    displacements U (3n,) of the full FE body, the body at rest in the identity pose:
    (P (3, 3n), Q (3, 3n)) with marker displacement P U and rotation Q U.

    The marker's position is p_r + A (o + sum_i w_i (x_i + u_i)): the offset turns with the
    floating frame only, so P U = mean_i U_i + theta_f x o, theta_f the frame's rotation,
    which for a mean-axis frame is the rotational part of (R^T M R)^-1 R^T M U; its rotation
    is the least-squares rotation of the interface nodes, Q U = W^-1 sum_i w_i p_i x U_i."""
    fe = model.fe
    n = fe.mesh.n_nodes
    idx = model.basis.interface[bore]
    R = rigid_modes(fe.mesh.nodes)
    MR = fe.M @ R
    T_rot = np.linalg.solve(R.T @ MR, MR.T)[3:]  # (3, 3n)
    o = bore_point(model, bore) - fe.mesh.nodes[idx].mean(0)
    cols = (3 * idx[:, None] + np.arange(3)).ravel()
    P = np.zeros((3, 3 * n))
    P[:, cols] = np.tile(np.eye(3), len(idx)) / len(idx)
    P -= _skew(o) @ T_rot
    Q = np.zeros((3, 3 * n))
    Q[:, cols] = _interface_rotation_matrix(fe.mesh.nodes[idx])
    return P, Q


def _full_fe_static(model: FlexibleLinkModel, F: np.ndarray):
    """Full-FE static solution with the rear bore marker's displacement and rotation held at
    zero (6 Lagrange multipliers) and the force F (3,) N on the front bore marker (nodal
    loads P_front^T F, which is w_i F on each interface node plus the offset's moment carried
    as M R c, as Exudyn's marker Jacobian does): (front marker displacement (3,), von Mises
    (picks,) Pa of the named elements)."""
    fe = model.fe
    Pr, Qr = _marker_rows(model, "rear_bore")
    Pf, _ = _marker_rows(model, "front_bore")
    C = sp.csr_matrix(np.vstack([Pr, Qr]))
    A = sp.bmat([[fe.K, C.T], [C, None]], format="csc")
    U = spla.splu(A).solve(np.concatenate([Pf.T @ F, np.zeros(6)]))[: fe.K.shape[0]]
    s = element_stresses(fe.mesh.nodes, fe.mesh.hexes[model.pick_elements], fe.D, U)
    return Pf @ U, von_mises(s)


def _exudyn_static(model: FlexibleLinkModel, F: np.ndarray):
    """The flexible link in Exudyn at rest in the identity pose, gravity off, its rear bore
    marker clamped to ground (ObjectJointGeneric, six axes), F on its front bore marker,
    SolveStatic: (front marker displacement (3,), von Mises (picks,) Pa)."""
    import exudyn as exu
    import exudyn.itemInterface as ei

    _, mbs, ground = _system()
    fb = add_flexible_link(mbs, model, [0.0, 0.0, 0.0], np.eye(3), [0.0, 0.0, 0.0])
    mr, pr = bore_marker(mbs, model, fb.body, "rear_bore")
    mf, pf = bore_marker(mbs, model, fb.body, "front_bore")
    mg = mbs.AddMarker(ei.MarkerBodyRigid(bodyNumber=ground, localPosition=list(pr)))
    mbs.AddObject(ei.ObjectJointGeneric(markerNumbers=[mg, mr], constrainedAxes=[1] * 6))
    mbs.AddLoad(ei.LoadForceVector(markerNumber=mf, loadVector=[float(x) for x in F]))
    mbs.Assemble()
    ss = exu.SimulationSettings()
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    ss.solution.file.write = False
    ss.staticSolver.verboseMode = 0
    ss.staticSolver.newton.relativeTolerance = 1e-10
    mbs.SolveStatic(ss)
    q = np.asarray(mbs.GetNodeOutput(fb.modal_node, exu.OutputVariableType.Coordinates))
    pos = np.asarray(mbs.GetMarkerOutput(mf, exu.OutputVariableType.Position))
    return pos - pf, von_mises(named_stresses(model, q))


def _static_errors(model: FlexibleLinkModel, direction: str) -> tuple[float, float]:
    """(displacement error |d - d_FE| / |d_FE|, largest relative von Mises error of the named
    elements) of the reduced model against the full FE model, force F_STATIC along
    ``direction`` (link frame)."""
    F = F_STATIC * np.eye(3)["xyz".index(direction)]
    d, vm = _exudyn_static(model, F)
    d_ref, vm_ref = _full_fe_static(model, F)
    assert np.linalg.norm(d_ref) > 1e-7 and vm_ref.min() > 1e5  # it is loaded
    return (float(np.linalg.norm(d - d_ref) / np.linalg.norm(d_ref)),
            float(np.abs(vm / vm_ref - 1).max()))


@pytest.mark.parametrize("direction", ["x", "y", "z"])
@pytest.mark.parametrize("interface_nodes", [16, 1000], ids=["16-nodes", "whole-bores"])
def test_clamped_link_static_against_full_fe(direction, interface_nodes):
    """Front bore marker displacement and von Mises of the named elements of the link clamped
    at its rear bore marker and loaded by 10 kN at its front bore marker, reduced model
    (free-free+attachment) against the full FE model with the same boundary conditions:
    within 2 % (the issue). The attachment modes come from the six unit wrenches spread on
    the markers' own interface nodes, so the joint loads are in the span and the result is
    exact up to the static solver's geometric nonlinearity: measured (2026-12-16, coarse
    mesh) 3.1e-4 / 3.9e-5 (x), 6.1e-4 / 7.6e-5 (y: the clamp passes the moment about the pin
    axis, the sixth wrench), 1.6e-3 / 2.4e-4 (z) in displacement / stress with 16 interface
    nodes, 2.5e-4 - 6.7e-4 with whole bores (interface_nodes above the bores' node counts).
    Built on the whole bore sets while the markers held 16 nodes, the attachment modes
    missed by 3-18 %, and without the sixth wrench y missed by 77 % (fixed 2026-12-16). The
    free-free basis alone is much worse (the justification of the attachment modes):
    measured 18-98 % in displacement, 79-94 % in stress; asserted > 10 % and > 50 times the
    attachment basis's error."""
    model = _model(interface_nodes=interface_nodes)
    err_d, err_s = _static_errors(model, direction)
    assert err_d < 0.02 and err_s < 0.02, (err_d, err_s)
    ff_d, ff_s = _static_errors(_model(basis="free-free", interface_nodes=interface_nodes),
                                direction)
    assert max(ff_d, ff_s) > 0.10 and max(ff_d, ff_s) > 50 * max(err_d, err_s), (ff_d, ff_s)


# --------------------------------------------------------------------------------------------
# 4. Newton-Euler of a swinging flexible link
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("basis", ["free-free", "free-free+attachment"])
def test_newton_euler_of_a_swinging_flexible_link(basis):
    """A steel link hinged at its rear bore, released undeformed from horizontal (the sudden
    load rings its elastic modes: the joint force swings by 79-87 % of its mean), 50 ms.

    Linear momentum: m a_com = F + m g, a_com the acceleration of the frame point c (the
    centre of mass of the deformed body: Phi is M-orthogonal to the rigid-body motions, so
    sum_j M u_j = 0), checked also against sum_ij M_ij a_j / m of all mesh nodes; angular
    momentum about the centre of mass: dH/dt = (p_pin - c) x F + M_joint, H = sum_ij r_i x
    M_ij v_j over all mesh nodes (dH/dt = sum_ij r_i x M_ij a_j, the v_i x v_j terms cancel),
    nodal accelerations from the rigid node's and modal coordinates and their derivatives,
    the joint's moments from its two orientation multipliers. Measured residuals 0.9-1.1e-10
    (force) and 5.7-6.6e-10 (moment) of the largest joint force / moment (both bases);
    asserted 1e-8. Dropping the elastic terms of H (I_c alpha + w x I_c w, the rigid body's)
    leaves 7.3-7.5e-5 of the moment about z: the elastic inertia of a stiff steel link is that
    small, but the balance resolves it; asserted > 100 times the full residual. (The elastic
    terms of the linear momentum vanish identically in the mean-axis frame: the nodal sum
    agrees with the frame point's acceleration to 5e-12; asserted 1e-8.)"""
    import exudyn.itemInterface as ei

    model = _model(basis=basis)
    fe, b = model.fe, model.basis
    _, mbs, ground = _system()
    bp = bore_point(model, "rear_bore")
    fb = add_flexible_link(mbs, model, -bp, np.eye(3), GRAVITY)
    mr, _ = bore_marker(mbs, model, fb.body, "rear_bore")
    mg = mbs.AddMarker(ei.MarkerBodyRigid(bodyNumber=ground, localPosition=[0.0, 0.0, 0.0]))
    joint = mbs.AddObject(ei.ObjectJointRevoluteZ(markerNumbers=[mg, mr]))
    sensors = {k: _sensor(mbs, "node", fb.node, v) for k, v in [
        ("R_tt", "Acceleration"), ("A", "RotationMatrix"), ("w", "AngularVelocity"),
        ("alpha", "AngularAcceleration"), ("R", "Position")]}
    sensors |= {k: _sensor(mbs, "node", fb.modal_node, v) for k, v in [
        ("q", "Coordinates"), ("q_t", "Coordinates_t"), ("q_tt", "Coordinates_tt")]}
    sensors |= {"lam_F": _sensor(mbs, "object", joint, "ForceLocal"),
                "lam_M": _sensor(mbs, "object", joint, "TorqueLocal"),
                "p_m": _sensor(mbs, "marker", mr, "Position"),
                "A_m": _sensor(mbs, "marker", mr, "RotationMatrix")}
    _solve(mbs, 0.05, 1e-4)
    D = {k: mbs.GetSensorStoredData(s)[:, 1:] for k, s in sensors.items()}
    n = len(D["R"])
    A, A_m = D["A"].reshape(n, 3, 3), D["A_m"].reshape(n, 3, 3)
    m, c, I_c = fe.props.mass, fe.props.center_of_mass, fe.props.inertia
    # reactions on the link: the multipliers act on body 0 (ground) with + sign; the
    # orientation constraints z0.x1 = 0, z0.y1 = 0 give body 1 the moments -lam (x1 x z0) ...
    ez = np.array([0.0, 0.0, 1.0])
    F = -D["lam_F"]
    M_joint = -(D["lam_M"][:, [0]] * np.cross(A_m[:, :, 0], ez)
                + D["lam_M"][:, [1]] * np.cross(A_m[:, :, 1], ez))
    assert np.ptp(np.linalg.norm(F, axis=1)) > 0.5 * np.linalg.norm(F, axis=1).mean()

    Ac = np.einsum("nij,j->ni", A, c)
    a_com = D["R_tt"] + np.cross(D["alpha"], Ac) + np.cross(D["w"], np.cross(D["w"], Ac))
    res_F = np.abs(m * a_com - F - m * GRAVITY).max() / np.abs(F).max()
    x = fe.mesh.nodes
    H_t, H_t_rigid, a_nodal = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))
    for k in range(n):
        w, al = A[k].T @ D["w"][k], A[k].T @ D["alpha"][k]  # body frame
        u, u_t, u_tt = ((b.Phi @ D[s][k]).reshape(-1, 3) for s in ("q", "q_t", "q_tt"))
        r = x + u
        a = (A[k].T @ D["R_tt"][k] + np.cross(al, r) + np.cross(w, np.cross(w, r))
             + 2 * np.cross(w, u_t) + u_tt)
        Ma = (fe.M @ a.ravel()).reshape(-1, 3)
        a_nodal[k] = A[k] @ Ma.sum(0) / m
        H_t[k] = A[k] @ np.cross(r - c, Ma).sum(0)
        H_t_rigid[k] = A[k] @ (I_c @ al + np.cross(w, I_c @ w))
    M_com = np.cross(D["p_m"] - (D["R"] + Ac), F) + M_joint
    scale = np.abs(M_com).max()
    res_M = np.abs(H_t - M_com).max() / scale
    res_M_rigid = np.abs(H_t_rigid[:, 2] - M_com[:, 2]).max() / scale
    assert np.abs(a_nodal - a_com).max() < 1e-8 * np.abs(a_com).max()
    assert res_F < 1e-8, res_F
    assert res_M < 1e-8, res_M
    assert res_M_rigid > 100 * res_M, (res_M, res_M_rigid)


def test_elastic_gaps_are_work_conjugate_to_the_contact_modal_forces():
    """``contact_S``: moving each contact set by S dq does, against any wrench of that kind,
    the virtual work Q . dq of the wrench's modal force (contact_modal_forces), so the elastic
    gaps' coupling is conservative; its translation is the set's mean displacement carried
    to the centre of mass by the set's rotation about its centroid."""
    from trackchain.model.flexible import contact_modal_forces

    m = _model()
    rng = np.random.default_rng(3)
    S = m.contact_S  # (k, 6, n)
    nk, n = S.shape[0], S.shape[2]
    A = np.eye(3)[None]
    for k in range(nk):
        F, M = np.zeros((nk, 1, 3)), np.zeros((nk, 1, 3))
        F[k, 0], M[k, 0] = rng.normal(size=3) * 1e3, rng.normal(size=3) * 1e2
        Q = contact_modal_forces(m, A, F, M)[0]  # (n,), body = global frame here
        dq = rng.normal(size=n)
        work = F[k, 0] @ (S[k, :3] @ dq) + M[k, 0] @ (S[k, 3:] @ dq)
        assert work == pytest.approx(Q @ dq, rel=1e-10, abs=1e-9 * np.abs(Q).max())
    # the translation part is the set's mean nodal displacement when the rotation is zero
    u = m.contact_TF.swapaxes(1, 2)
    np.testing.assert_allclose(S[:, :3] - np.cross(m.contact_centroid[:, :, None],
                                                   S[:, 3:], axisa=1, axisb=1, axisc=1), u)
