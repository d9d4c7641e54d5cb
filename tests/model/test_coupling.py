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
