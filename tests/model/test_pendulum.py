"""Exudyn rigid bodies as the vehicle builds them, against closed-form mechanics.

References: the small-amplitude period of a physical pendulum, T = 2 pi sqrt(I_O / (m g d));
conservation of energy and angular momentum of a free chain without gravity or damping.
"""

import numpy as np
import pytest

from trackchain.fe_link.link import build_link, mass_properties
from trackchain.params import load_params

P = load_params()
PROPS = mass_properties(build_link(P.link, "coarse").mesh, P.link.mass)


def _simulate(mbs, t_end, h, rho=1.0):
    import exudyn as exu

    ss = exu.SimulationSettings()
    ss.timeIntegration.numberOfSteps = int(round(t_end / h))
    ss.timeIntegration.endTime = t_end
    ss.timeIntegration.generalizedAlpha.spectralRadius = rho
    ss.timeIntegration.newton.useModifiedNewton = True
    ss.timeIntegration.verboseMode = 0
    ss.solution.file.write = False
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.GeneralizedAlpha)


def test_single_link_pendulum_period():
    import exudyn as exu
    from exudyn.rigidBodyUtilities import RigidBodyInertia, RotationMatrixZ

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    import exudyn.itemInterface as ei

    ground = mbs.AddObject(ei.ObjectGround())
    p = P.link.geometry.pitch
    theta0 = np.radians(2.0)  # hanging from its rear pin, centre of mass 2 degrees off
    pin = np.array([-p / 2, 0, 0]) - PROPS.center_of_mass  # pin in the body frame
    beta = -np.pi / 2 + theta0 - np.arctan2(-pin[1], -pin[0])
    A = RotationMatrixZ(beta)
    pos = -A @ pin
    d = mbs.CreateRigidBody(inertia=RigidBodyInertia(P.link.mass, PROPS.inertia),
                            referencePosition=list(pos), referenceRotationMatrix=A,
                            gravity=[0, -9.81, 0], returnDict=True)
    mbs.CreateRevoluteJoint(itemNumbers=[ground, d["bodyNumber"]], position=[0, 0, 0],
                            axis=[0, 0, 1], useGlobalFrame=True, show=False)
    samples = []

    def pre(mbs_, t):
        R = mbs_.GetNodeOutput(d["nodeNumber"], exu.OutputVariableType.Position)
        samples.append((t, np.arctan2(R[0], -R[1])))  # swing angle of the centre of mass
        return True

    mbs.SetPreStepUserFunction(pre)
    mbs.Assemble()
    _simulate(mbs, 2.0, 2e-4)
    t, ang = np.array(samples).T
    crossings = t[1:][(ang[:-1] > 0) & (ang[1:] <= 0)]
    T_sim = np.mean(np.diff(crossings))
    arm = np.linalg.norm(np.asarray(pin)[:2])  # CoM to pin, in the swing plane
    I_O = PROPS.inertia[2, 2] + P.link.mass * arm**2
    T_ref = 2 * np.pi * np.sqrt(I_O / (P.link.mass * 9.81 * arm))
    assert T_sim == pytest.approx(T_ref, rel=2e-3)


def test_free_chain_conserves_energy_and_momentum():
    import exudyn as exu
    import exudyn.itemInterface as ei
    from exudyn.rigidBodyUtilities import RigidBodyInertia

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    mbs.AddObject(ei.ObjectGround())
    p = P.link.geometry.pitch
    com = PROPS.center_of_mass
    nodes, bodies = [], []
    rng = np.random.default_rng(3)
    w = rng.normal(size=4) * 2.0  # planar motion consistent with the joints
    v = [np.array([0.3, -0.2, 0.0])]
    a = np.array([p / 2, 0, 0]) - com  # CoM -> front pin
    b = np.array([-p / 2, 0, 0]) - com  # CoM -> rear pin
    for k in range(3):
        v.append(v[k] + np.cross([0, 0, w[k]], a) - np.cross([0, 0, w[k + 1]], b))
    for k in range(4):
        pos = np.array([k * p, 0, 0]) + com
        d = mbs.CreateRigidBody(inertia=RigidBodyInertia(P.link.mass, PROPS.inertia),
                                referencePosition=list(pos), initialVelocity=list(v[k]),
                                initialAngularVelocity=[0, 0, float(w[k])],
                                returnDict=True)
        nodes.append(d["nodeNumber"])
        bodies.append(d["bodyNumber"])
    for k in range(3):
        mbs.CreateRevoluteJoint(itemNumbers=[bodies[k], bodies[k + 1]],
                                position=[k * p + p / 2, 0, 0], axis=[0, 0, 1],
                                useGlobalFrame=True, show=False)
    out = []

    def energy(mbs_):
        E, L = 0.0, np.zeros(3)
        for n in nodes:
            v = np.array(mbs_.GetNodeOutput(n, exu.OutputVariableType.Velocity))
            w = np.array(mbs_.GetNodeOutput(n, exu.OutputVariableType.AngularVelocityLocal))
            E += 0.5 * P.link.mass * v @ v + 0.5 * w @ PROPS.inertia @ w
            L += P.link.mass * v
        return E, L

    def pre(mbs_, t):
        out.append(energy(mbs_))
        return True

    mbs.SetPreStepUserFunction(pre)
    mbs.Assemble()
    _simulate(mbs, 0.5, 1e-4, rho=1.0)  # no numerical damping
    E = np.array([o[0] for o in out])
    Lm = np.array([o[1] for o in out])
    assert np.ptp(E) < 1e-4 * E.mean()
    assert np.abs(Lm - Lm[0]).max() < 1e-6 * (np.abs(Lm[0]).max() + 1)
