"""The Exudyn assembly of the tracked vehicle: the only code that builds an ``mbs``.

Numbering from :class:`trackchain.topology.Topology` (the paper's for 7 rollers and 42 links:
body 1 ground, 2 chassis, 3 right sprocket, 4 right idler, 5-11 right lower rollers (rear to
front), 12 right carrier roller, 13-22 the left side in the same order, 23-64 right links,
65-106 left links). Wheel joint b holds wheel b on the chassis; link joint k holds links k and
k+1; each chain is cut between its last and first link, where a compliant force element
closes it. :func:`build_vehicle` returns a :class:`Vehicle` with handles by those numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from trackchain.fe_link.link import MassProperties, link_mesh, mass_properties
from trackchain.kinematics import GRAVITY
from trackchain.model.layout import Layout, build_layout
from trackchain.params import Params
from trackchain.topology import CHASSIS, GROUND, SIDES, Topology


def exudyn_version() -> str:
    """The version of the Exudyn the model is built with."""
    import exudyn

    return exudyn.__version__


@dataclass
class Vehicle:
    """Handles into a built Exudyn system, by paper number.

    ``nodes``/``bodies``: body number -> Exudyn node / object index (ground has no node);
    ``wheel_joints``: wheel body number -> joint object; ``link_joints``: joint k -> object;
    ``cut_joints``: side -> the two spring-damper objects; ``drives``: side -> constraint;
    ``link_loads``/``wheel_loads``: body number -> (force load, torque load) (global frame).
    """

    params: Params
    topology: Topology
    layout: Layout
    link_props: MassProperties
    SC: object
    mbs: object
    nodes: dict[int, int] = field(default_factory=dict)
    bodies: dict[int, int] = field(default_factory=dict)
    wheel_joints: dict[int, int] = field(default_factory=dict)
    link_joints: dict[int, int] = field(default_factory=dict)
    cut_joints: dict[str, list[int]] = field(default_factory=dict)
    drives: dict[str, int] = field(default_factory=dict)
    link_loads: dict[int, tuple[int, int]] = field(default_factory=dict)
    wheel_loads: dict[int, tuple[int, int]] = field(default_factory=dict)

    def joint_object(self, joint: int) -> int:
        """The Exudyn object of revolute joint ``joint`` (a wheel's or a link's)."""
        return self.wheel_joints[joint] if joint in self.wheel_joints else self.link_joints[
            joint]


def drive_speed(params: Params, t: float) -> float:
    """Sprocket angular velocity about Z relative to the chassis (rad/s) at time t.

    Forward motion turns the sprocket clockwise seen from +Z (negative about Z), so that its
    bottom, and the ground run, move backwards. The speed follows a C1 ramp
    (1 - cos)/2 over ``drive.ramp_time`` after ``simulation.settle_time``.
    """
    d = params.drive
    tau = t - params.simulation.settle_time
    if tau <= 0:
        return 0.0
    f = 1.0 if d.ramp_time == 0 or tau >= d.ramp_time else 0.5 * (
        1 - math.cos(math.pi * tau / d.ramp_time))
    return -d.speed * f


def set_drive(veh: Vehicle, t: float) -> None:
    """Prescribe the sprocket speed of time t (rad/s) on both drive constraints (the
    velocity-level constraint holds at the end of the step: pass that step's end time)."""
    w = drive_speed(veh.params, t)
    for obj in veh.drives.values():
        veh.mbs.SetObjectParameter(obj, "offset", w)


def _disc_inertia(mass: float, radius: float, width: float) -> np.ndarray:
    """Solid disc with its axis along Z, kg m^2."""
    ia = 0.5 * mass * radius**2
    it = mass * (3 * radius**2 + width**2) / 12
    return np.diag([it, it, ia])


def build_vehicle(params: Params, link_props: MassProperties | None = None) -> Vehicle:
    """Build the rigid vehicle of ``params`` in a new Exudyn system (nothing is simulated).

    ``link_props``: the links' mass properties (default: from the paper mesh of fe_link)."""
    import exudyn as exu

    layout = build_layout(params)  # validates the chain wrap before anything is built
    if link_props is None:
        link_props = mass_properties(link_mesh(params.link, "paper"), params.link.mass)
    SC = exu.SystemContainer()
    veh = Vehicle(params, Topology.of(params), layout, link_props, SC, SC.AddSystem())
    _add_bodies(veh)
    _add_wheel_joints(veh)
    _add_link_joints(veh)
    _add_cut_joints(veh)
    _add_drives(veh)
    _add_contact_loads(veh)
    veh.mbs.Assemble()
    return veh


def _add_body(veh: Vehicle, number: int, mass: float, inertia: np.ndarray, pos, rot=None
              ) -> None:
    """A rigid body with Euler-parameter node at centre of mass ``pos`` (m, global)."""
    import exudyn as exu
    from exudyn.rigidBodyUtilities import RigidBodyInertia

    rot = np.eye(3) if rot is None else rot
    d = veh.mbs.CreateRigidBody(inertia=RigidBodyInertia(mass, inertia),
                                referencePosition=list(map(float, pos)),
                                referenceRotationMatrix=rot, gravity=GRAVITY.tolist(),
                                nodeType=exu.NodeType.RotationEulerParameters, returnDict=True)
    veh.nodes[number], veh.bodies[number] = d["nodeNumber"], d["bodyNumber"]


def _add_bodies(veh: Vehicle) -> None:
    """Ground, chassis, wheels (solid discs) and links (centre of mass, link frame)."""
    import exudyn.itemInterface as ei
    from exudyn.rigidBodyUtilities import RotationMatrixZ

    params, layout, top = veh.params, veh.layout, veh.topology
    veh.bodies[GROUND] = veh.mbs.AddObject(ei.ObjectGround())
    c = params.chassis
    _add_body(veh, CHASSIS, c.mass, np.diag([c.inertia_roll, c.inertia_yaw, c.inertia_pitch]),
              [layout.chassis[0], layout.chassis[1], 0.0])
    centres = {"sprocket": layout.sprocket[None], "idler": layout.idler[None],
               "rollers": layout.rollers, "carrier": layout.carrier}
    data = {"sprocket": (params.sprocket.mass, params.sprocket.pitch_radius(
        params.link.geometry.pitch), params.sprocket.width),
        "idler": (params.idler.mass, params.idler.radius, params.idler.width),
        "rollers": (params.rollers.mass, params.rollers.radius, params.rollers.width),
        "carrier": (params.carrier.mass, params.carrier.radius, params.carrier.width)}
    for side, z in zip(SIDES, layout.chain_z):
        for kind, numbers in top.wheels(side).items():
            m, r, w = data[kind]
            for b, xy in zip(numbers, centres[kind]):
                _add_body(veh, b, m, _disc_inertia(m, r, w), [xy[0], xy[1], z])
    com, n = veh.link_props.center_of_mass, top.links_per_chain
    for side, z in zip(SIDES, layout.chain_z):
        for k, b in enumerate(top.links(side)):
            A = RotationMatrixZ(float(layout.link_angle[k]))
            mid = 0.5 * (layout.pins[k] + layout.pins[(k + 1) % n])
            _add_body(veh, b, params.link.mass, veh.link_props.inertia,
                      np.array([mid[0], mid[1], z]) + A @ com, A)


def _add_wheel_joints(veh: Vehicle) -> None:
    """Revolute joints (axis Z) of every wheel on the chassis, at the wheel centre."""
    import exudyn as exu

    mbs = veh.mbs
    for b in veh.topology.wheel_bodies:
        pos = mbs.GetNodeOutput(veh.nodes[b], exu.OutputVariableType.Position,
                                configuration=exu.ConfigurationType.Reference)
        veh.wheel_joints[b] = mbs.CreateRevoluteJoint(
            itemNumbers=[veh.bodies[CHASSIS], veh.bodies[b]], position=list(pos),
            axis=[0, 0, 1], useGlobalFrame=True, show=False)


def _add_link_joints(veh: Vehicle) -> None:
    """Revolute joint k between links k and k+1 at their shared pin."""
    for side, z in zip(SIDES, veh.layout.chain_z):
        for k, b in enumerate(veh.topology.link_joints(side)):
            pin = veh.layout.pins[k + 1]
            veh.link_joints[b] = veh.mbs.CreateRevoluteJoint(
                itemNumbers=[veh.bodies[b], veh.bodies[b + 1]], position=[pin[0], pin[1], z],
                axis=[0, 0, 1], useGlobalFrame=True, show=False)


def _add_cut_joints(veh: Vehicle) -> None:
    """Compliant revolute closing each chain: two spring-dampers at the pin ends."""
    import exudyn.itemInterface as ei

    cj, mbs = veh.params.cut_joint, veh.mbs
    p, com = veh.params.link.geometry.pitch, veh.link_props.center_of_mass
    for side in SIDES:
        last, first = veh.topology.cut_joint(side)
        objs = []
        for dz in (-cj.pin_end_spacing / 2, cj.pin_end_spacing / 2):
            m0 = mbs.AddMarker(ei.MarkerBodyPosition(
                bodyNumber=veh.bodies[last], localPosition=list(np.array([p / 2, 0, dz]) - com)))
            m1 = mbs.AddMarker(ei.MarkerBodyPosition(
                bodyNumber=veh.bodies[first], localPosition=list(np.array([-p / 2, 0, dz]) - com)))
            objs.append(mbs.AddObject(ei.ObjectConnectorCartesianSpringDamper(
                markerNumbers=[m0, m1], stiffness=[cj.stiffness / 2] * 3,
                damping=[cj.damping / 2] * 3)))
        veh.cut_joints[side] = objs


def _add_drives(veh: Vehicle) -> None:
    """Sprocket speed relative to the chassis about Z, a velocity-level constraint whose
    offset the runner sets every step (:func:`set_drive`), so no Python runs inside Newton."""
    import exudyn.itemInterface as ei

    mbs = veh.mbs
    gnode = mbs.AddNode(ei.NodePointGround())
    mg = mbs.AddMarker(ei.MarkerNodeCoordinate(nodeNumber=gnode, coordinate=0))
    for side in SIDES:
        data = mbs.AddNode(ei.NodeGenericData(initialCoordinates=[0.0],
                                              numberOfDataCoordinates=1))
        mrel = mbs.AddMarker(ei.MarkerBodiesRelativeRotationCoordinate(
            bodyNumbers=[veh.bodies[CHASSIS], veh.bodies[veh.topology.sprocket(side)]],
            nodeNumber=data, axis0=[0, 0, 1]))
        veh.drives[side] = mbs.AddObject(ei.ObjectConnectorCoordinate(
            markerNumbers=[mg, mrel], velocityLevel=True, offset=drive_speed(veh.params, 0.0)))


def _add_contact_loads(veh: Vehicle) -> None:
    """One force and one torque load (global) at each link's and wheel's centre of mass."""
    import exudyn.itemInterface as ei

    mbs, top = veh.mbs, veh.topology
    for b in top.wheel_bodies + top.link_bodies:
        m = mbs.AddMarker(ei.MarkerBodyRigid(bodyNumber=veh.bodies[b], localPosition=[0, 0, 0]))
        fl = mbs.AddLoad(ei.LoadForceVector(markerNumber=m, loadVector=[0, 0, 0],
                                            bodyFixed=False))
        tl = mbs.AddLoad(ei.LoadTorqueVector(markerNumber=m, loadVector=[0, 0, 0],
                                             bodyFixed=False))
        (veh.wheel_loads if b in veh.topology.wheel_bodies else veh.link_loads)[b] = (fl, tl)


def system_counts(veh: Vehicle) -> dict:
    """Counts read from the built Exudyn system (docs/cli.md, ``trackchain info``)."""
    mbs = veh.mbs
    n_objects = mbs.systemData.NumberOfObjects()
    revolute, ground, cut, rigid = 0, 0, 0, 0
    joint_eq = 0
    cut_objs = {int(o) for objs in veh.cut_joints.values() for o in objs}
    for i in range(n_objects):
        t = mbs.GetObject(i)["objectType"]
        if t == "RigidBody":
            rigid += 1
        elif t == "JointRevoluteZ":
            revolute += 1
            joint_eq += len(mbs.systemData.GetObjectLTGAE(i))
        elif t == "Ground":
            ground += 1
        elif i in cut_objs:
            cut += 1
    n_bodies = rigid + ground
    ode2 = len(mbs.systemData.GetODE2Coordinates())
    n_ep = sum(1 for i in range(mbs.systemData.NumberOfNodes())
               if mbs.GetNode(i)["nodeType"] == "RigidBodyEP")
    ae = len(mbs.systemData.GetAECoordinates())
    drive_eq = sum(len(mbs.systemData.GetObjectLTGAE(o)) for o in veh.drives.values())
    dof = ode2 - joint_eq - n_ep  # Euler-parameter normalisation: one equation per node
    return {
        "bodies": n_bodies,
        "revolute_joints": revolute,
        "cut_joints": len(veh.cut_joints),
        "cut_joint_elements": cut,
        "constraint_equations": joint_eq,
        "ground_constraints": 6 * ground,
        "euler_parameter_constraints": n_ep,
        "drive_constraints": drive_eq,
        "algebraic_coordinates": ae,
        "dof": dof,
        "dof_driven": dof - drive_eq,
        "links_per_chain": veh.topology.links_per_chain,
        "ode2_coordinates": ode2,
        "links": "rigid",
    }
