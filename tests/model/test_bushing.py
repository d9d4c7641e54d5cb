"""The bushing pin (``pins.model = "bushing"``) against its closed-form law.

Reference (docs/model.md "Compliant pins"): with the joint frames J0 = A0 H0, J1 = A1 H1 and
the joint points p0 = R0 + A0 u0, p1 = R1 + A1 u1, the displacement d = J0^T (p1 - p0), its
rate v = J0^T (p1_t - p0_t), the Tait-Bryan xyz angles theta of J0^T J1 = Rx Ry Rz and
w = J0^T (w1 - w0): f = K d + D v and m = K theta + D w in joint frame 0 (diagonal K, D);
body 0 takes the force J0 f at p0 and the moment J0 m, body 1 their opposites at p1. The
angles are scipy's intrinsic "XYZ" Euler angles here (independent of Exudyn and of the
kernel). Exudyn's applied loads are read from its ODE2 right-hand side: the force rows and,
through B_G = G-bar / 4 (Eq. 54), the moment about the centre of mass.
"""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from trackchain.kinematics import G_bar
from trackchain.params import ParameterError, load_params, with_changes

K6 = np.array([3.5e7, 2.0e7, 1.0e7, 5e5, 3e5, 700.0])
D6 = np.array([100.0, 80.0, 60.0, 2.0, 1.5, 0.7])


def closed_form(A0, A1, R0, R1, V0, V1, W0, W1, u0, u1, H0, H1, K, D):
    """The law's loads on body 0: force (3,) global at p0 and moment (3,) global."""
    J0, J1 = A0 @ H0, A1 @ H1
    a0, a1 = A0 @ u0, A1 @ u1
    d = J0.T @ (R1 + a1 - R0 - a0)
    v = J0.T @ (V1 + np.cross(W1, a1) - V0 - np.cross(W0, a0))
    theta = Rotation.from_matrix(J0.T @ J1).as_euler("XYZ")
    w = J0.T @ (W1 - W0)
    f = K[:3] * d + D[:3] * v
    m = K[3:] * theta + D[3:] * w
    return J0 @ f, J0 @ m


def _two_bodies(A0, A1, R0, R1, V0, V1, W0, W1, u0, u1, H0, H1, K, D):
    """Two free rigid bodies (Euler-parameter nodes) joined by the vehicle's bushing object;
    returns (mbs, solver, nodes, connector)."""
    import exudyn as exu
    import exudyn.itemInterface as ei
    from exudyn.rigidBodyUtilities import RigidBodyInertia

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    nodes, markers = [], []
    for R, A, V, W, u, H in ((R0, A0, V0, W0, u0, H0), (R1, A1, V1, W1, u1, H1)):
        b = mbs.CreateRigidBody(inertia=RigidBodyInertia(10.0, np.diag([1.0, 2.0, 3.0])),
                                referencePosition=list(R), referenceRotationMatrix=A,
                                initialVelocity=list(V), initialAngularVelocity=list(W),
                                nodeType=exu.NodeType.RotationEulerParameters,
                                returnDict=True)
        nodes.append(b["nodeNumber"])
        markers.append(mbs.AddMarker(ei.MarkerBodyRigid(
            bodyNumber=b["bodyNumber"], localHT=exu.HT(rotation=H, translation=list(u)))))
    c = mbs.AddObject(ei.ObjectConnectorRigidBodySpringDamper(
        markerNumbers=markers, stiffness=np.diag(K), damping=np.diag(D),
        visualization=ei.VObjectConnectorRigidBodySpringDamper(show=False)))
    mbs.Assemble()
    solver = exu.MainSolverImplicitSecondOrder()
    solver.InitializeSolver(mbs, exu.SimulationSettings())
    return mbs, solver, nodes, c


def exudyn_loads(mbs, solver, nodes, c):
    """The connector's applied loads on both bodies from the ODE2 right-hand side: force
    (2, 3) and moment about each centre of mass (2, 3), global."""
    import exudyn as exu

    def rhs():
        solver.ComputeODE2RHS(mbs)
        return np.array(solver.GetSystemResidual())[:14]

    mbs.SetObjectParameter(c, "activeConnector", False)
    base = rhs()
    mbs.SetObjectParameter(c, "activeConnector", True)
    Q = rhs() - base
    F, M = np.zeros((2, 3)), np.zeros((2, 3))
    out = exu.OutputVariableType
    for i, n in enumerate(nodes):
        ep = np.array(mbs.GetNodeOutput(n, out.Coordinates)) + np.array(mbs.GetNodeOutput(
            n, out.Coordinates, configuration=exu.ConfigurationType.Reference))
        A = np.asarray(mbs.GetNodeOutput(n, out.RotationMatrix)).reshape(3, 3)
        F[i] = Q[7 * i: 7 * i + 3]
        M[i] = A @ (G_bar(ep[3:]) @ Q[7 * i + 3: 7 * i + 7]) / 4  # Eq. 54, u = 0
    return F, M


def _random_state(rng, tilt=0.05, turn=None):
    rot = Rotation.random(random_state=rng).as_matrix()
    pin_angle = rng.uniform(-np.pi, np.pi) if turn is None else turn
    rel = Rotation.from_euler("XYZ", [rng.uniform(-tilt, tilt), rng.uniform(-tilt, tilt),
                                      pin_angle]).as_matrix()
    H0 = Rotation.random(random_state=rng).as_matrix()
    H1 = Rotation.random(random_state=rng).as_matrix()
    A0 = rot
    A1 = A0 @ H0 @ rel @ H1.T  # so that J0^T J1 = rel
    u0, u1 = rng.normal(scale=0.1, size=3), rng.normal(scale=0.1, size=3)
    R0 = rng.normal(size=3)
    R1 = R0 + A0 @ u0 - A1 @ u1 + rng.normal(scale=2e-3, size=3)  # a 2 mm deflection
    return dict(A0=A0, A1=A1, R0=R0, R1=R1, V0=rng.normal(size=3), V1=rng.normal(size=3),
                W0=rng.normal(size=3), W1=rng.normal(size=3), u0=u0, u1=u1, H0=H0, H1=H1)


def _kernel_loads(s, K, D):
    from trackchain.postproc.kernels import bushing_loads

    R = np.array([s["R0"], s["R1"]])
    Rt = np.array([s["V0"], s["V1"]])
    Ab = np.array([s["A0"], s["A1"]])
    W = np.array([s["A0"].T @ s["W0"], s["A1"].T @ s["W1"]])  # body frames
    F0, M0, FL, ML = (np.zeros((1, 3)) for _ in range(4))
    bushing_loads(R, Rt, Ab, W, np.array([0]), np.array([[0, 1]]), s["u0"][None],
                  s["u1"][None], s["H0"][None], s["H1"][None], K, D, F0, M0, FL, ML)
    J0 = s["A0"] @ s["H0"]
    np.testing.assert_allclose(J0 @ FL[0], F0[0], atol=1e-12 * np.abs(F0).max())
    return F0[0], M0[0]


@pytest.mark.parametrize("seed", range(5))
def test_exudyns_bushing_applies_the_closed_form_law(seed):
    """Random poses, joint frames and velocities (pin angle anywhere in (-pi, pi), tilts up to
    0.05 rad): Exudyn's loads on both bodies, and the recorder's kernel, are the law's."""
    s = _random_state(np.random.default_rng(seed))
    f0, m0 = closed_form(**s, K=K6, D=D6)
    F, M = exudyn_loads(*_two_bodies(**s, K=K6, D=D6))
    scale = np.abs(f0).max()
    assert scale > 1e4
    a0, a1 = s["A0"] @ s["u0"], s["A1"] @ s["u1"]
    np.testing.assert_allclose(F[0], f0, atol=1e-10 * scale)
    np.testing.assert_allclose(F[1], -f0, atol=1e-10 * scale)
    np.testing.assert_allclose(M[0], m0 + np.cross(a0, f0), atol=1e-10 * scale)
    np.testing.assert_allclose(M[1], -m0 - np.cross(a1, f0), atol=1e-10 * scale)
    kf, km = _kernel_loads(s, K6, D6)
    np.testing.assert_allclose(kf, f0, atol=1e-10 * scale)
    np.testing.assert_allclose(km, m0, atol=1e-10 * np.abs(m0).max())


@pytest.mark.parametrize("torsion", [0.0, 400.0])
def test_a_full_turn_about_the_pin_axis(torsion):
    """Body 1 turned once about the pin axis (72 angles over 2 pi) at a fixed tilt
    (0.03, -0.02) rad and a fixed offset, at rest: the tilt moments stay k_t * tilt at every
    angle (the angle about the pin axis enters last, so the tilt is exact at any angle) and
    the moment about the axis is zero with zero torsional stiffness, k_z * angle (wrapped to
    (-pi, pi]) with one; the force is K d throughout."""
    K = np.array([3.5e7, 3.5e7, 3.5e7, 5e5, 5e5, torsion])
    D = np.zeros(6)
    H = np.eye(3)
    offset = np.array([1e-3, -5e-4, 2e-4])
    tilt = (0.03, -0.02)
    for phi in np.linspace(0.0, 2 * np.pi, 72, endpoint=False):
        rel = Rotation.from_euler("XYZ", [*tilt, phi]).as_matrix()
        s = dict(A0=np.eye(3), A1=rel, R0=np.zeros(3), R1=offset, V0=np.zeros(3),
                 V1=np.zeros(3), W0=np.zeros(3), W1=np.zeros(3), u0=np.zeros(3),
                 u1=np.zeros(3), H0=H, H1=H)
        F, M = exudyn_loads(*_two_bodies(**s, K=K, D=D))
        wrapped = math.remainder(phi, 2 * np.pi)
        expected_m = np.array([K[3] * tilt[0], K[4] * tilt[1], torsion * wrapped])
        if abs(abs(wrapped) - np.pi) < 1e-9:  # at pi the wrap may give either sign
            expected_m[2] = torsion * (M[0, 2] / torsion if torsion else 0.0)
        np.testing.assert_allclose(M[0], expected_m, atol=1e-9 * K[3])
        np.testing.assert_allclose(F[0], K[:3] * offset, rtol=1e-12)


def _pendulum(bushing_k: float | None, t_end=0.3, h=1e-4):
    """Two links of the vehicle's mass properties, the first hanging from a ground pin at the
    origin, the second from the first's front pin, released from horizontal (the chain
    along +X) under gravity; revolute joints (``bushing_k`` None) or bushings of radial and
    axial stiffness k, tilt k s^2/4 (s = 0.24 m), torsion 0, no damping. Returns the second
    link's front pin position (3,) m at t_end."""
    import exudyn as exu
    import exudyn.itemInterface as ei
    from exudyn.rigidBodyUtilities import RigidBodyInertia

    from trackchain.fe_link.link import build_link, mass_properties

    P = load_params()
    props = mass_properties(build_link(P.link, "coarse").mesh, P.link.mass)
    p = P.link.geometry.pitch
    com = props.center_of_mass
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    ground = mbs.AddObject(ei.ObjectGround())
    bodies = []
    for k in range(2):
        origin = np.array([p / 2 + k * p, 0.0, 0.0])
        d = mbs.CreateRigidBody(inertia=RigidBodyInertia(P.link.mass, props.inertia),
                                referencePosition=list(origin + com), gravity=[0, -9.81, 0],
                                nodeType=exu.NodeType.RotationEulerParameters,
                                returnDict=True)
        bodies.append(d)
    pins = [np.zeros(3), np.array([p, 0.0, 0.0])]
    pairs = [(ground, bodies[0]["bodyNumber"]), (bodies[0]["bodyNumber"],
                                                 bodies[1]["bodyNumber"])]
    for pin, (b0, b1) in zip(pins, pairs):
        if bushing_k is None:
            mbs.CreateRevoluteJoint(itemNumbers=[b0, b1], position=list(pin), axis=[0, 0, 1],
                                    useGlobalFrame=True, show=False)
            continue
        ms = []
        for b in (b0, b1):
            if b == ground:
                ms.append(mbs.AddMarker(ei.MarkerBodyRigid(bodyNumber=b,
                                                           localPosition=list(pin))))
            else:
                c = np.asarray(mbs.GetObject(b)["nodeNumber"])
                ref = np.asarray(mbs.GetNodeOutput(int(c), exu.OutputVariableType.Position,
                                                   configuration=exu.ConfigurationType.Reference))
                ms.append(mbs.AddMarker(ei.MarkerBodyRigid(bodyNumber=b,
                                                           localPosition=list(pin - ref))))
        k, t = bushing_k, bushing_k * 0.24**2 / 4
        mbs.AddObject(ei.ObjectConnectorRigidBodySpringDamper(
            markerNumbers=ms, stiffness=np.diag([k, k, k, t, t, 0.0]),
            visualization=ei.VObjectConnectorRigidBodySpringDamper(show=False)))
    tip = mbs.AddMarker(ei.MarkerBodyPosition(bodyNumber=bodies[1]["bodyNumber"],
                                              localPosition=list(np.array([p / 2, 0, 0]) - com)))
    mbs.Assemble()
    ss = exu.SimulationSettings()
    ss.timeIntegration.numberOfSteps = int(round(t_end / h))
    ss.timeIntegration.endTime = t_end
    ss.timeIntegration.generalizedAlpha.spectralRadius = 0.8
    ss.timeIntegration.verboseMode = 0
    ss.solution.file.write = False
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    return np.asarray(mbs.GetMarkerOutput(tip, exu.OutputVariableType.Position))


def test_two_link_pendulum_on_bushings_approaches_the_revolute_one():
    """The tip of the double pendulum after 0.3 s of swinging from horizontal: its distance
    from the revolute pendulum's falls as 1/k (the bushings' deflection m g / k and what it
    does to the swing), a fitted log-log slope within [-1.2, -0.8] over k = 1e6 ... 1e8 N/m,
    and 0.1 mm or less at 1e8 N/m."""
    ref = _pendulum(None)
    ks = np.array([1e6, 1e7, 1e8])
    err = np.array([np.linalg.norm(_pendulum(k) - ref) for k in ks])
    slope = np.polyfit(np.log(ks), np.log(err), 1)[0]
    print(f"tip error {err} m, slope {slope:.3f}")
    assert -1.2 < slope < -0.8
    assert err[-1] < 1e-4
    assert ref[1] < -0.1  # it did swing down


def test_bad_bushing_values_are_refused_naming_the_parameter():
    P = load_params()
    for name, value in (("radial_stiffness", -1.0), ("axial_stiffness", 0.0),
                        ("tilt_stiffness", -5.0), ("torsion_stiffness", -1.0),
                        ("radial_damping", -1.0), ("torsion_damping", -0.1)):
        with pytest.raises(ParameterError, match=rf"pins\.{name}"):
            with_changes(P, **{f"pins__{name}": value})
    with pytest.raises(ParameterError, match=r"pins\.model"):
        with_changes(P, pins__model="spherical")
    # zero torsional stiffness is allowed: a free hinge
    assert with_changes(P, pins__model="bushing", pins__torsion_stiffness=0.0).pins.bushing


def test_unused_parameters_are_named():
    """The bushing's values do nothing with revolute pins, the cut joint's with bushings."""
    P = load_params()
    assert "pins.model = 'revolute'" in P.unused_reason("pins.tilt_stiffness")
    assert P.unused_reason("cut_joint.stiffness") is None
    B = with_changes(P, pins__model="bushing")
    assert "pins.model = 'bushing'" in B.unused_reason("cut_joint.stiffness")
    assert B.unused_reason("pins.tilt_stiffness") is None


def test_counts_with_bushing_pins():
    """`trackchain info --pins bushing`: the 20 wheel joints remain (5 equations each), the
    84 pins (42 a chain, the cut included) are connectors, and the freed pin equations become
    degrees of freedom: 6 a link plus the chassis and 20 wheel rotations (the revolute
    vehicle's 120 plus 5 (84 - 2) + 2 x 6 ... counted below from the bodies)."""
    from trackchain.model.assembly import build_vehicle, system_counts

    P = load_params()
    rev = system_counts(build_vehicle(P))
    bus = system_counts(build_vehicle(with_changes(P, pins__model="bushing")))
    assert (rev["revolute_joints"], rev["pin_bushings"], rev["cut_joints"]) == (102, 0, 2)
    assert (bus["revolute_joints"], bus["pin_bushings"], bus["cut_joints"]) == (20, 84, 0)
    assert bus["constraint_equations"] == 20 * 5
    assert rev["constraint_equations"] == 102 * 5
    # chassis 6 + 20 wheels x 1 + 84 links x 6 (each link a free body on compliant pins)
    assert bus["dof"] == 6 + 20 + 84 * 6
    assert rev["dof"] == 120


def test_a_bushing_on_a_flexible_links_bore():
    """Link 50 flexible (its pins' bushings on its bore markers, their loads read from
    Exudyn), the others rigid (the compiled law): a short run completes, the records carry
    finite loads of both of link 50's bushings and its every-step loads its bores'
    wrenches."""
    from trackchain.model.simulate import run

    P = with_changes(load_params(), pins__model="bushing", links__model="ffrf",
                     links__flexible="50", simulation__record_links="50")
    rec = run(P, t_end=0.01, progress=False).record
    assert rec.info.completed
    j = rec.every_step.joints
    for k in (49, 50):  # link 50's rear joint (49) and front joint (50)
        i = list(j.number).index(k)
        F = j.force[:, i]
        assert np.isfinite(F).all() and np.abs(F).max() > 10
    loads = rec.every_step_loads
    li = list(loads.link_number).index(50)
    c = loads.components[li]
    assert np.isfinite(c).all() and np.abs(c[18:30]).max() > 10  # the bores' wrenches


def test_the_vehicles_recorded_bushing_loads_are_exudyns():
    """In the built vehicle (84 bushings, the cut ones included, the vehicle's markers and
    frames), at a state shifted off the reference (positions by up to 1 mm, Euler
    parameters by up to 1e-3, so off the unit sphere by up to 4e-3, and random velocities):
    the recorder's compiled law, on the recorder's own joint data, gives Exudyn's
    ForceLocal and TorqueLocal of every bushing and, through marker 0's frame, the global
    loads (Exudyn evaluates the Euler parameters' rotation unnormalised, as the kernel
    does)."""
    import exudyn as exu

    from trackchain.model.coupling import Runner
    from trackchain.model.recorder import Recorder
    from trackchain.postproc.kernels import bushing_loads_of_state

    runner = Runner(with_changes(load_params(), pins__model="bushing"))
    rec = Recorder(runner)
    assert len(rec.law_rows) == 84 and not rec.bushing_markers
    sd, cur = runner.mbs.systemData, exu.ConfigurationType.Current
    rng = np.random.default_rng(7)
    q = np.array(sd.GetODE2Coordinates(cur))
    sd.SetODE2Coordinates(q + rng.uniform(-1e-3, 1e-3, q.shape), cur)
    sd.SetODE2Coordinates_t(rng.normal(scale=0.5, size=q.shape), cur)
    qa, qta, _ = runner.current_coordinates()
    n = len(rec.law_rows)
    F0, M0, FL, ML = (np.zeros((n, 3)) for _ in range(4))
    bushing_loads_of_state(qa, qta, *rec.law, F0, M0, FL, ML)
    out = exu.OutputVariableType
    mbs = runner.mbs
    for i, k in enumerate(rec.law_rows):
        o = rec.joint_objs[k]
        f = np.asarray(mbs.GetObjectOutput(o, out.ForceLocal))
        m = np.asarray(mbs.GetObjectOutput(o, out.TorqueLocal))
        J0 = np.asarray(mbs.GetMarkerOutput(mbs.GetObject(o)["markerNumbers"][0],
                                            out.RotationMatrix)).reshape(3, 3)
        scale = np.abs(f).max()
        assert scale > 100
        np.testing.assert_allclose(FL[i], f, atol=1e-10 * scale)
        np.testing.assert_allclose(ML[i], m, atol=1e-10 * max(np.abs(m).max(), 1.0))
        np.testing.assert_allclose(F0[i], J0 @ f, atol=1e-10 * scale)
        np.testing.assert_allclose(M0[i], J0 @ m, atol=1e-10 * max(np.abs(m).max(), 1.0))
