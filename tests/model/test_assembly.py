"""The built Exudyn system: counts, numbering, initial joint residual, refusal of bad input."""

import numpy as np
import pytest

from trackchain.model import assembly
from trackchain.model.assembly import build_vehicle, drive_speed, system_counts
from trackchain.params import ParameterError, load_params, with_changes
from trackchain.topology import Topology

P = load_params()


@pytest.fixture(scope="module")
def vehicle():
    return build_vehicle(P)


def test_counts_from_the_built_system(vehicle):
    c = system_counts(vehicle)
    assert c["bodies"] == 106
    assert c["revolute_joints"] == 102
    assert c["constraint_equations"] == 510
    assert c["ground_constraints"] == 6
    assert c["dof"] == 120
    assert c["dof_driven"] == 118
    assert c["euler_parameter_constraints"] == 105
    assert c["cut_joint_elements"] == 4
    assert c["ode2_coordinates"] == 735


def test_numbering(vehicle):
    assert sorted(vehicle.nodes) == list(range(2, 107))
    assert sorted(vehicle.wheel_joints) == list(range(3, 23))
    assert sorted(vehicle.link_joints) == list(range(23, 64)) + list(range(65, 106))
    assert Topology.of(P).links("left") == list(range(65, 107))


def _pin_positions(vehicle, body, local):
    import exudyn as exu

    mbs = vehicle.mbs
    R = np.array(mbs.GetNodeOutput(vehicle.nodes[body], exu.OutputVariableType.Position,
                                   configuration=exu.ConfigurationType.Reference))
    A = np.array(mbs.GetNodeOutput(vehicle.nodes[body], exu.OutputVariableType.RotationMatrix,
                                   configuration=exu.ConfigurationType.Reference)).reshape(3, 3)
    return R + A @ (np.asarray(local) - vehicle.link_props.center_of_mass)


def test_initial_joint_residual_below_1e9(vehicle):
    p = P.link.geometry.pitch
    worst = 0.0
    for side in ("right", "left"):
        nums = vehicle.topology.links(side)
        for a, b in zip(nums, nums[1:] + nums[:1]):  # includes the cut
            ra = _pin_positions(vehicle, a, [p / 2, 0, 0])
            rb = _pin_positions(vehicle, b, [-p / 2, 0, 0])
            worst = max(worst, np.linalg.norm(ra - rb))
    assert worst < 1e-9


def test_link_mass_properties_come_from_fe_link(vehicle):
    from trackchain.fe_link.link import build_link, mass_properties

    ref = mass_properties(build_link(P.link, "paper").mesh, P.link.mass)
    np.testing.assert_allclose(vehicle.link_props.inertia, ref.inertia)


def test_drive_ramp():
    t0 = P.simulation.settle_time
    assert drive_speed(P, 0.0) == 0.0
    assert drive_speed(P, t0) == 0.0
    assert drive_speed(P, t0 + P.drive.ramp_time / 2) == pytest.approx(-P.drive.speed / 2)
    assert drive_speed(P, t0 + 1.0) == -P.drive.speed


def test_bad_input_refused_before_assembly(monkeypatch):
    import exudyn

    def boom(*_a, **_k):
        raise AssertionError("assembly started")

    monkeypatch.setattr(exudyn, "SystemContainer", boom)
    with pytest.raises(ParameterError, match="links_per_chain"):
        assembly.build_vehicle(with_changes(P, track__links_per_chain=20,
                                            track__reference_link=30))
