"""The lagged contact coupling: the predictor's stability under generalized-alpha."""

import pytest

from trackchain.params import load_params

P = load_params()


def _lagged_oscillator(omega_h: float, second_order: bool, steps: int = 400) -> float:
    """Amplitude ratio after ``steps`` of a 1 kg mass on a lagged penalty spring (no damping)
    integrated by Exudyn's generalized-alpha exactly as the vehicle is: the force is set in
    the pre-step function from the predicted end-of-step position."""
    import exudyn as exu
    from exudyn.utilities import LoadCoordinate, MarkerNodeCoordinate, NodePoint, ObjectMassPoint

    from trackchain.model.coupling import predict_positions

    h, k = 1e-3, (omega_h / 1e-3) ** 2
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    n = mbs.AddNode(NodePoint(referenceCoordinates=[0, 0, 0], initialCoordinates=[1e-3, 0, 0]))
    mbs.AddObject(ObjectMassPoint(mass=1.0, nodeNumber=n))
    mk = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=n, coordinate=0))
    load = mbs.AddLoad(LoadCoordinate(markerNumber=mk, load=0.0))
    peak = {"x": 0.0}

    def pre_step(mbs_, t):
        x = mbs_.GetNodeOutput(n, exu.OutputVariableType.Position)[0]
        v = mbs_.GetNodeOutput(n, exu.OutputVariableType.Velocity)[0]
        a = mbs_.GetNodeOutput(n, exu.OutputVariableType.Acceleration)[0]
        if t > (steps - 100) * h:
            peak["x"] = max(peak["x"], abs(x))
        xp = predict_positions(x, v, a if second_order else 0.0, h)
        mbs_.SetLoadParameter(load, "load", -k * xp)
        return True

    mbs.SetPreStepUserFunction(pre_step)
    mbs.Assemble()
    ss = exu.SimulationSettings()
    ss.timeIntegration.numberOfSteps = steps
    ss.timeIntegration.endTime = steps * h
    ss.timeIntegration.generalizedAlpha.spectralRadius = P.simulation.spectral_radius
    ss.timeIntegration.verboseMode = 0
    ss.solution.file.write = False
    mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    return peak["x"] / 1e-3


@pytest.mark.parametrize("omega_h", [0.3, 0.6, 1.0, 1.3])
def test_lagged_force_predictor_stability(omega_h):
    """Reference: the discrete amplification of generalized-alpha with an explicit force
    (our analysis, documented in ``predict_positions``): with the second-order prediction the
    undamped oscillation never grows up to omega h = 1.35; with x + h v only it grows."""
    assert _lagged_oscillator(omega_h, second_order=True) <= 1.0 + 1e-6
    assert _lagged_oscillator(omega_h, second_order=False) > 1.05


def test_elastic_gaps_are_the_contact_of_the_moved_contact_sets():
    """``links.contact_gaps = "elastic"``: a flexible link's contact forces and moments of
    each kind are those of its floating frame moved, turned and set moving as that kind's
    node set does (S q predicted to the step's end, S q_t: ``FlexibleLinkModel.contact_S``),
    re-evaluated in full, the moment about the frame's centre of mass: against the same
    construction done link by link here (a second-order rotation, the moment moved by
    hand), to 1e-9 of each kind's largest force; and the wheels' reactions balance the
    change (momentum)."""
    import numpy as np

    from tests.model.contact.test_kernel import everything_at_once
    from trackchain.model.contact.states import BodyStates
    from trackchain.model.coupling import Runner
    from trackchain.params import with_changes

    p = with_changes(P, links__model="ffrf", links__flexible="all",
                     links__contact_gaps="elastic", simulation__record_links="",
                     links__basis="free-free")
    r = Runner(p, backend="numba")
    s = r.body_states()
    links, wheels = everything_at_once(np.random.default_rng(5), s.take(r.rows_links),
                                       s.take(r.rows_wheels), r.contact)
    dt = p.simulation.dt
    base = r.contact.evaluate(links, wheels, dt)
    S = r.veh.flex.contact_S  # (k, 6, m)
    rng = np.random.default_rng(6)
    q0 = rng.normal(size=r.modal.shape) * 2e-6  # elastic displacements of a few microns
    qt0 = rng.normal(size=r.modal.shape) * 2e-3  # and their velocities, mm/s
    r.modal, r.modal_t, r.modal_tt = q0, qt0, 0 * q0
    got = r._elastic_gaps(links, wheels, base, dt)
    changed = 0
    for k in range(S.shape[0]):
        sq = np.einsum("am,nm->na", S[k], q0 + dt * qt0)  # body frame (n, 6)
        sv = np.einsum("am,nm->na", S[k], qt0)
        dR = np.einsum("nij,nj->ni", links.A, sq[:, :3])
        th = np.einsum("nij,nj->ni", links.A, sq[:, 3:])  # global small rotation
        A = np.empty_like(links.A)
        for i in range(len(A)):
            w = th[i]
            W = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
            A[i] = (np.eye(3) + W + W @ W / 2) @ links.A[i]
        full = r.contact.evaluate(BodyStates(links.R + dR, A,
                                             links.v + np.einsum("nij,nj->ni", links.A, sv[:, :3]),
                                             links.w + np.einsum("nij,nj->ni", links.A, sv[:, 3:])),
                                  wheels, dt)
        scale = np.abs(base.per_kind[k]).max()
        np.testing.assert_allclose(got.per_kind[k], full.per_kind[k], atol=1e-9 * scale)
        np.testing.assert_allclose(got.moments[k], full.moments[k] + np.cross(dR, full.per_kind[k]),
                                   atol=1e-9 * scale)
        changed += np.abs(full.per_kind[k] - base.per_kind[k]).max() > 1e-6 * scale
    assert changed >= 3  # the elastic motion changes most kinds' forces (not a vacuous check)
    # momentum: the wheels take what the links' forces changed by
    d_links = got.link_force.sum(0) - base.link_force.sum(0)
    d_wheels = got.wheel_force.sum(0) - base.wheel_force.sum(0)
    ground = got.per_kind[4].sum(0) - base.per_kind[4].sum(0)
    np.testing.assert_allclose(d_wheels, -(d_links - ground), atol=1e-6 * np.abs(
        base.link_force).max())
