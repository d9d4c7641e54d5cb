"""The Exudyn assembly of the 106-body tracked vehicle: the only code that builds an ``mbs``.

Numbering (MODEL.md section 2): body 1 ground, 2 chassis, 3 right sprocket, 4 right idler,
5-11 right lower rollers (rear to front), 12 right carrier roller, 13-22 the left side in the
same order, 23-64 right links, 65-106 left links. Wheel joint b (3-22) holds wheel b on the
chassis; link joint k holds links k and k+1 (k = 23-63, 65-105); the chains are cut between
links 64/23 and 106/65, where a compliant force element closes them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from trackchain.fe_link.link import MassProperties, build_link, mass_properties
from trackchain.model.layout import Layout, build_layout
from trackchain.params import Params

RIGHT_LINKS = range(23, 65)
LEFT_LINKS = range(65, 107)


def wheel_numbers(side: str) -> dict[str, list[int]]:
    """Paper body numbers of one side's wheels: sprocket, idler, rollers, carrier."""
    base = 3 if side == "right" else 13
    return {"sprocket": [base], "idler": [base + 1], "rollers": list(range(base + 2, base + 9)),
            "carrier": [base + 9]}


def link_numbers(side: str, n: int = 42) -> list[int]:
    """Paper body numbers of one chain's links (rear to front along the chain)."""
    first = 23 if side == "right" else 23 + n
    return list(range(first, first + n))


@dataclass
class Vehicle:
    """Handles into a built Exudyn system, by paper number.

    ``nodes``/``bodies``: body number -> Exudyn node / object index (ground has no node);
    ``wheel_joints``: wheel body number -> joint object; ``link_joints``: joint k -> object;
    ``cut_joints``: side -> the two spring-damper objects; ``drives``: side -> constraint;
    ``link_loads``/``wheel_loads``: body number -> (force load, torque load) (global frame).
    """

    params: Params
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

    @property
    def n_links(self) -> int:
        return self.params.track.links_per_chain

    def body_numbers(self) -> list[int]:
        """Paper numbers of every moving body, ascending (2 ... 106)."""
        return sorted(self.nodes)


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
    """Prescribe the sprocket speed of time t (rad/s) on both drive constraints."""
    w = drive_speed(veh.params, t)
    for obj in veh.drives.values():
        veh.mbs.SetObjectParameter(obj, "offset", w)


def _disc_inertia(mass: float, radius: float, width: float) -> np.ndarray:
    """Solid disc with its axis along Z, kg m^2."""
    ia = 0.5 * mass * radius**2
    it = mass * (3 * radius**2 + width**2) / 12
    return np.diag([it, it, ia])


def build_vehicle(params: Params, link_props: MassProperties | None = None) -> Vehicle:
    """Build the rigid vehicle of ``params`` in a new Exudyn system (nothing is simulated)."""
    import exudyn as exu
    import exudyn.itemInterface as ei
    from exudyn.rigidBodyUtilities import RigidBodyInertia, RotationMatrixZ

    layout = build_layout(params)  # validates the chain wrap before anything is built
    if link_props is None:
        fe_mesh = build_link(params.link, "paper").mesh
        link_props = mass_properties(fe_mesh, params.link.mass)
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    veh = Vehicle(params, layout, link_props, SC, mbs)
    gravity = [0.0, -9.81, 0.0]
    ground = mbs.AddObject(ei.ObjectGround())
    veh.bodies[1] = ground
    ep = exu.NodeType.RotationEulerParameters

    def add_body(number: int, mass: float, inertia: np.ndarray, pos, rot=None) -> None:
        rot = np.eye(3) if rot is None else rot
        d = mbs.CreateRigidBody(inertia=RigidBodyInertia(mass, inertia),
                                referencePosition=list(map(float, pos)),
                                referenceRotationMatrix=rot, gravity=gravity, nodeType=ep,
                                returnDict=True)
        veh.nodes[number], veh.bodies[number] = d["nodeNumber"], d["bodyNumber"]

    c = params.chassis
    chassis_pos = np.array([layout.chassis[0], layout.chassis[1], 0.0])
    add_body(2, c.mass, np.diag([c.inertia_roll, c.inertia_yaw, c.inertia_pitch]), chassis_pos)

    wheel_centres = {"sprocket": layout.sprocket[None], "idler": layout.idler[None],
                     "rollers": layout.rollers, "carrier": layout.carrier}
    wheel_data = {"sprocket": (params.sprocket.mass, params.sprocket.pitch_radius(
        params.link.geometry.pitch), params.sprocket.width),
        "idler": (params.idler.mass, params.idler.radius, params.idler.width),
        "rollers": (params.rollers.mass, params.rollers.radius, params.rollers.width),
        "carrier": (params.carrier.mass, params.carrier.radius, params.carrier.width)}
    for side, z in zip(("right", "left"), layout.chain_z):
        for kind, numbers in wheel_numbers(side).items():
            m, r, w = wheel_data[kind]
            for b, xy in zip(numbers, wheel_centres[kind]):
                add_body(b, m, _disc_inertia(m, r, w), [xy[0], xy[1], z])

    # links: node at the centre of mass, orientation of the link frame
    com = link_props.center_of_mass
    n = params.track.links_per_chain
    for side, z in zip(("right", "left"), layout.chain_z):
        for k, b in enumerate(link_numbers(side, n)):
            A = RotationMatrixZ(float(layout.link_angle[k]))
            mid = 0.5 * (layout.pins[k] + layout.pins[(k + 1) % n])
            pos = np.array([mid[0], mid[1], z]) + A @ com
            add_body(b, params.link.mass, link_props.inertia, pos, A)

    # wheel revolute joints (axis Z, at the wheel centre)
    for side in ("right", "left"):
        for numbers in wheel_numbers(side).values():
            for b in numbers:
                pos = mbs.GetNodeOutput(veh.nodes[b], exu.OutputVariableType.Position,
                                         configuration=exu.ConfigurationType.Reference)
                veh.wheel_joints[b] = mbs.CreateRevoluteJoint(
                    itemNumbers=[veh.bodies[2], veh.bodies[b]], position=list(pos),
                    axis=[0, 0, 1], useGlobalFrame=True, show=False)

    # link revolute joints k between links k and k+1 at their shared pin
    for side, z in zip(("right", "left"), layout.chain_z):
        numbers = link_numbers(side, n)
        for k, b in enumerate(numbers[:-1]):
            pin = layout.pins[k + 1]
            veh.link_joints[b] = mbs.CreateRevoluteJoint(
                itemNumbers=[veh.bodies[b], veh.bodies[b + 1]], position=[pin[0], pin[1], z],
                axis=[0, 0, 1], useGlobalFrame=True, show=False)

    # cut joints: compliant revolute (two spring-dampers at the pin ends)
    cj = params.cut_joint
    p = params.link.geometry.pitch
    for side in ("right", "left"):
        numbers = link_numbers(side, n)
        last, first = numbers[-1], numbers[0]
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

    # sprocket drive: relative angular velocity about Z, velocity level
    gnode = mbs.AddNode(ei.NodePointGround())
    mg = mbs.AddMarker(ei.MarkerNodeCoordinate(nodeNumber=gnode, coordinate=0))
    for side in ("right", "left"):
        s = wheel_numbers(side)["sprocket"][0]
        data = mbs.AddNode(ei.NodeGenericData(initialCoordinates=[0.0],
                                              numberOfDataCoordinates=1))
        mrel = mbs.AddMarker(ei.MarkerBodiesRelativeRotationCoordinate(
            bodyNumbers=[veh.bodies[2], veh.bodies[s]], nodeNumber=data, axis0=[0, 0, 1]))

        # the offset (prescribed relative speed) is set every step by the runner
        # (set_drive), so that no Python runs inside the Newton iterations
        veh.drives[side] = mbs.AddObject(ei.ObjectConnectorCoordinate(
            markerNumbers=[mg, mrel], velocityLevel=True, offset=drive_speed(params, 0.0)))

    # contact loads: one force and one torque (global) at each link's and wheel's centre
    for b in veh.body_numbers():
        if b == 2:
            continue
        m = mbs.AddMarker(ei.MarkerBodyRigid(bodyNumber=veh.bodies[b], localPosition=[0, 0, 0]))
        fl = mbs.AddLoad(ei.LoadForceVector(markerNumber=m, loadVector=[0, 0, 0],
                                            bodyFixed=False))
        tl = mbs.AddLoad(ei.LoadTorqueVector(markerNumber=m, loadVector=[0, 0, 0],
                                             bodyFixed=False))
        (veh.link_loads if b >= 23 else veh.wheel_loads)[b] = (fl, tl)
    mbs.Assemble()
    return veh


def system_counts(veh: Vehicle) -> dict:
    """Counts read from the built Exudyn system (INTERFACE.md ``trackchain info``)."""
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
        "links_per_chain": veh.n_links,
        "ode2_coordinates": ode2,
        "links": "rigid",
    }
