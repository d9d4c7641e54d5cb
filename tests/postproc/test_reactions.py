"""Joint reactions by Eq. 42-54.

References: Exudyn's own C_q^T lambda of a joint (``ComputeItemType.ReactionForces``), against
which the conversion of its multipliers is checked; Eq. 54 inverting Eq. 49 for a known
force and moment; action and reaction.
"""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from trackchain.kinematics import rotation_from_ep
from trackchain.postproc.reactions import (
    generalized_constraint_forces,
    joint_loads,
    reaction_from_generalized,
    revolute_jacobian,
)


@settings(max_examples=50)
@given(st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(
    lambda e: np.linalg.norm(e) > 0.1), st.lists(st.floats(-1e4, 1e4), min_size=9, max_size=9))
def test_eq54_recovers_a_known_moment(e, v):
    ep = np.array(e) / np.linalg.norm(e)
    F, M, u = np.array(v[:3]), np.array(v[3:6]), np.array(v[6:]) * 1e-5
    Q_R, Q_theta = generalized_constraint_forces(F, M, ep, u)
    F2, M2 = reaction_from_generalized(Q_R, Q_theta, ep, u)
    np.testing.assert_allclose(F2, F, atol=1e-9 * (1 + np.abs(F).max()))
    np.testing.assert_allclose(M2, M, atol=1e-7 * (1 + np.abs(v).max()))


def _two_body_system():
    """Body 0 held on the ground by a generic joint, body 1 on a revolute joint to it, loaded
    out of the joint's plane so that all five multipliers act."""
    import exudyn as exu
    import exudyn.itemInterface as ei
    from exudyn.rigidBodyUtilities import RigidBodyInertia, RotationMatrixX, RotationMatrixZ

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    g = mbs.AddObject(ei.ObjectGround())
    A0 = RotationMatrixZ(0.4) @ RotationMatrixX(0.2)
    b0 = mbs.CreateRigidBody(inertia=RigidBodyInertia(3.0, np.diag([0.1, 0.2, 0.3])),
                             referencePosition=[0, 0, 0], referenceRotationMatrix=A0,
                             returnDict=True)
    b1 = mbs.CreateRigidBody(inertia=RigidBodyInertia(2.0, np.diag([0.1, 0.15, 0.1])),
                             referencePosition=[0.3, -0.4, 0.05],
                             referenceRotationMatrix=RotationMatrixZ(-0.7),
                             gravity=[0, -9.81, 0], initialAngularVelocity=[0, 0, 2.0],
                             returnDict=True)
    mg = mbs.AddMarker(ei.MarkerBodyRigid(bodyNumber=g, localPosition=[0, 0, 0]))
    m0 = mbs.AddMarker(ei.MarkerBodyRigid(bodyNumber=b0["bodyNumber"], localPosition=[0, 0, 0]))
    mbs.AddObject(ei.ObjectJointGeneric(markerNumbers=[mg, m0], constrainedAxes=[1] * 6,
                                        rotationMarker0=A0))
    axis = A0 @ np.array([0, 0, 1.0])
    j = mbs.CreateRevoluteJoint(itemNumbers=[b0["bodyNumber"], b1["bodyNumber"]],
                                position=[0.1, 0.05, 0.02], axis=list(axis),
                                useGlobalFrame=True, show=False)
    mk = mbs.AddMarker(ei.MarkerBodyRigid(bodyNumber=b1["bodyNumber"],
                                          localPosition=[0.1, 0, 0.2]))
    mbs.AddLoad(ei.LoadForceVector(markerNumber=mk, loadVector=[3.0, 1.0, 7.0]))
    mbs.AddLoad(ei.LoadTorqueVector(markerNumber=mk, loadVector=[2.0, -1.0, 0.5]))
    mbs.Assemble()
    ss = exu.SimulationSettings()
    ss.timeIntegration.numberOfSteps = 20
    ss.timeIntegration.endTime = 0.02
    ss.solution.file.write = False
    mbs.SolveDynamic(ss)
    return exu, mbs, j, b0, b1


def test_conversion_matches_exudyns_constraint_jacobian():
    exu, mbs, j, b0, b1 = _two_body_system()
    sd = mbs.systemData
    lam = np.array(sd.GetAECoordinates())[sd.GetObjectLTGAE(j)]
    assert np.abs(lam[3:]).min() > 1e-3  # the orientation multipliers are loaded
    RF = np.array(mbs.ComputeItem(j, exu.ComputeItemType.ReactionForces))  # C_q^T lambda
    q = np.array(sd.GetODE2Coordinates()) + np.array(
        sd.GetODE2Coordinates(exu.ConfigurationType.Reference))
    ob = mbs.GetObject(j)
    data = []
    for k, (bd, rot) in enumerate(((b0, ob["rotationMarker0"]), (b1, ob["rotationMarker1"]))):
        m = mbs.GetMarker(ob["markerNumbers"][k])
        i = mbs.GetNodeODE2Index(bd["nodeNumber"])
        ep = q[i + 3:i + 7]
        data.append((ep, rotation_from_ep(ep), np.asarray(m["localPosition"]),
                     np.asarray(m["localHT"])[:3, :3] @ rot))
    (e0, A0, u0, H0), (e1, A1, u1, H1) = data
    F0, M0 = joint_loads(lam, A0, A1, H0, H1)
    Q0 = np.concatenate(generalized_constraint_forces(F0, M0, e0, u0))
    Q1 = np.concatenate(generalized_constraint_forces(-F0, -M0, e1, u1))
    np.testing.assert_allclose(np.concatenate([Q0, Q1]), -RF, atol=1e-8 * np.abs(RF).max())
    # the paper's route: Eq. 42 Jacobian with i = Exudyn's body 1, j = its body 0
    Ci, Cj = revolute_jacobian(e1, e0, u1, u0, H0[:, 2], H1[:, 0], H1[:, 1])
    np.testing.assert_allclose(np.concatenate([-Cj.T @ lam, -Ci.T @ lam]), -RF,
                               atol=1e-8 * np.abs(RF).max())
    # Exudyn's reported ForceLocal is the force on body 0 in its joint frame; its TorqueLocal
    # holds the two raw orientation multipliers (not a moment vector): M0 above is the moment
    B0 = A0 @ H0
    fl = np.array(mbs.GetObjectOutput(j, exu.OutputVariableType.ForceLocal))
    tl = np.array(mbs.GetObjectOutput(j, exu.OutputVariableType.TorqueLocal))
    np.testing.assert_allclose(B0.T @ F0, fl, atol=1e-9 * np.abs(fl).max())
    np.testing.assert_allclose(tl, [lam[3], lam[4], 0.0], atol=1e-9 * np.abs(lam).max())
