"""Model parameters: one TOML file mirrored by frozen, validated dataclasses.

The packaged file ``trackchain/data/paper_vehicle.toml`` (the paper's vehicle) is the only
source of default values: no dataclass field has one. A user file passed with ``--config`` is
an overlay on it: its keys replace the packaged values, the keys it leaves out keep them.
Unknown keys and non-physical values raise :class:`ParameterError`, whose message names the
parameter (dotted TOML path) and the allowed range. Validation happens here, before any
meshing or assembly. :func:`to_toml` writes a parameter set back as a complete file that loads
to identical parameters.

Units are SI throughout (m, kg, s, N, Pa).
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import typing
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, ClassVar

from trackchain.errors import ParameterError

MESH_NAMES = ("coarse", "paper", "fine")

__all__ = ["CASES", "FATIGUE_MEASURES", "MESH_NAMES", "QUADRATIC_MESH_NAMES", "SOIL_NAMES",
           "TERRAINS", "ParameterError",
           "Params", "load_params", "params_from_dict", "to_toml", "with_changes",
           "default_config_path"]


def _positive(name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ParameterError(f"{name} = {value!r}: must be a finite number > 0")


def _in_range(name: str, value: float, lo: float, hi: float, *, open_lo: bool = False,
              open_hi: bool = False) -> None:
    ok = isinstance(value, (int, float)) and math.isfinite(value)
    ok = ok and (value > lo if open_lo else value >= lo)
    ok = ok and (value < hi if open_hi else value <= hi)
    if not ok:
        lo_s = f"{'(' if open_lo else '['}{lo:g}"
        hi_s = f"{hi:g}{')' if open_hi else ']'}"
        raise ParameterError(f"{name} = {value!r}: must lie in {lo_s}, {hi_s}")


def _whole_multiple(name: str, value: float, of_name: str, of: float) -> None:
    """Records are taken every whole number of steps, from t = 0 to t_end."""
    n = round(value / of)
    if n < 1 or abs(value - n * of) > 1e-9 * value:
        near = ", ".join(f"{k * of:g}" for k in sorted({max(1, math.floor(value / of)),
                                                         max(1, math.ceil(value / of))}))
        raise ParameterError(f"{name} = {value!r}: must be a whole multiple of {of_name} = "
                             f"{of:g} (nearest: {near})")


def _require(cond: bool, message: str) -> None:
    if not cond:
        raise ParameterError(message)


# --------------------------------------------------------------------------------------------
# Track link
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class LinkMaterial:
    """Linear elastic steel; the density follows from the link mass and the meshed volume."""

    youngs_modulus: float  # Pa
    poisson_ratio: float

    def __post_init__(self) -> None:
        _positive("link.material.youngs_modulus", self.youngs_modulus)
        _in_range("link.material.poisson_ratio", self.poisson_ratio, 0.0, 0.5, open_hi=True)


@dataclass(frozen=True)
class LinkGeometry:
    """Solid geometry of one track link in the link frame (metres).

    Frame: origin midway between the two pin axes, x from the rear pin to the front pin,
    y from the grousers towards the rails, z along the pin axes. The pins sit at
    x = -pitch/2 and x = +pitch/2, y = 0.
    """

    pitch: float
    width: float
    plate_length: float
    plate_thickness: float
    grouser_count: int
    grouser_spacing: float
    grouser_height: float
    grouser_thickness: float
    pin_height: float
    rail_top: float
    rail_center_z: float
    rail_width: float
    rail_offset: float
    boss_half_size: float
    rear_bore_radius: float
    front_bore_radius: float
    bushing_radius: float
    rail_window_height: float
    ground_point_inset: float

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            if f.name not in ("grouser_count", "rail_offset", "rail_window_height",
                              "ground_point_inset"):
                _positive(f"link.geometry.{f.name}", getattr(self, f.name))
        p = "link.geometry."
        _require(isinstance(self.grouser_count, int) and 1 <= self.grouser_count <= 5,
                 f"{p}grouser_count = {self.grouser_count!r}: must be an integer in [1, 5]")
        _in_range(p + "pitch", self.pitch, 0.0, self.plate_length, open_lo=True, open_hi=True)
        a = self.boss_half_size
        _in_range(p + "boss_half_size", a, 0.0, min(self.pin_height, self.rail_top,
                                                    self.pitch / 2), open_lo=True)
        for name in ("rear_bore_radius", "front_bore_radius"):
            _in_range(p + name, getattr(self, name), 0.0, 0.8 * a, open_lo=True)
        _in_range(p + "bushing_radius", self.bushing_radius, self.rear_bore_radius,
                  self.pin_height, open_lo=True, open_hi=True)
        _in_range(p + "rail_offset", self.rail_offset, 0.0, 0.8 * self.rail_width)
        _in_range(p + "rail_window_height", self.rail_window_height, 0.0,
                  0.8 * min(self.pin_height, self.rail_top) * 2)
        outer = self.rail_center_z + self.rail_offset + self.rail_width / 2
        _require(outer <= self.width / 2,
                 f"{p}rail_center_z + rail_offset + rail_width/2 = {outer:g} m: must be "
                 f"<= width/2 = {self.width / 2:g} m (rails on the plate)")
        inner = self.rail_center_z - self.rail_width / 2
        _require(inner > 0, f"{p}rail_center_z - rail_width/2 = {inner:g} m: must be > 0 "
                 "(the two rails may not overlap)")
        span = (self.grouser_count - 1) * self.grouser_spacing + self.grouser_thickness
        _require(span <= self.plate_length,
                 f"{p}(grouser_count-1)*grouser_spacing + grouser_thickness = {span:g} m: must "
                 f"be <= plate_length = {self.plate_length:g} m")
        _in_range(p + "ground_point_inset", self.ground_point_inset, 0.0, self.width / 4)

    @property
    def plate_top(self) -> float:
        """y of the plate's top face (rail side), m."""
        return -self.pin_height

    @property
    def plate_bottom(self) -> float:
        """y of the plate's bottom face (grouser side), m."""
        return -self.pin_height - self.plate_thickness

    @property
    def grouser_tip(self) -> float:
        """y of the grouser tips (ground contact), m."""
        return self.plate_bottom - self.grouser_height

    @property
    def grouser_x(self) -> tuple[float, ...]:
        """x of the grouser centre planes, m, rear to front."""
        n = self.grouser_count
        return tuple((i - (n - 1) / 2) * self.grouser_spacing for i in range(n))


@dataclass(frozen=True)
class MeshResolution:
    """Target element edge length and the number of radial element layers around each bore."""

    element_size: float
    radial_layers: int

    def __post_init__(self) -> None:
        _in_range("link.mesh.*.element_size", self.element_size, 1e-3, 0.1)
        _require(isinstance(self.radial_layers, int) and 1 <= self.radial_layers <= 8,
                 f"link.mesh.*.radial_layers = {self.radial_layers!r}: must be an integer in "
                 "[1, 8]")


@dataclass(frozen=True)
class LinkMesh:
    """Mesh resolutions and the hex8 stiffness formulation (``standard`` or ``incompatible``)."""

    coarse: MeshResolution
    paper: MeshResolution
    fine: MeshResolution
    formulation: str

    def __post_init__(self) -> None:
        allowed = ("standard", "incompatible")
        _require(self.formulation in allowed, f"link.mesh.formulation = {self.formulation!r}: "
                 f"must be one of {', '.join(allowed)}")

    def get(self, name: str) -> MeshResolution:
        """The resolution called ``name`` (one of ``MESH_NAMES``)."""
        if name not in MESH_NAMES:
            raise ParameterError(f"mesh = {name!r}: must be one of {', '.join(MESH_NAMES)}")
        return getattr(self, name)


QUADRATIC_MESH_NAMES = ("q1", "q2", "q3")  # the filleted tet10 link, coarse to fine


@dataclass(frozen=True)
class QuadraticLink:
    """The filleted link meshed with 10-node tetrahedra (docs/link-stress.md section 20):
    one fillet radius on every re-entrant edge (m, 0 = sharp), the bulk element size (m) and
    the surface size on the fillets, bores and bushing of each of the three meshes q1-q3 (m);
    the contact patches: each ground point's patch length along the grouser tip (m), the
    rollers' strip width along the rail (m), the sprocket tooth's half angle on the bushing
    (degrees)."""

    fillet_radius: float
    element_size: float
    q1: float
    q2: float
    q3: float
    ground_patch_length: float
    rail_strip_width: float
    tooth_half_angle: float

    def __post_init__(self) -> None:
        p = "link.quadratic."
        _in_range(p + "element_size", self.element_size, 0.004, 0.03)
        for name in QUADRATIC_MESH_NAMES:
            _in_range(p + name, getattr(self, name), 0.001, self.element_size)
        _in_range(p + "rail_strip_width", self.rail_strip_width, 0.0, 0.1, open_lo=True)
        _in_range(p + "tooth_half_angle", self.tooth_half_angle, 0.0, 90.0, open_lo=True)

    def surface_size(self, name: str) -> float:
        """The surface element size of mesh ``name`` (one of QUADRATIC_MESH_NAMES), m."""
        if name not in QUADRATIC_MESH_NAMES:
            raise ParameterError(f"mesh = {name!r}: must be one of "
                                 f"{', '.join(QUADRATIC_MESH_NAMES)}")
        return getattr(self, name)


def max_fillet_radius(g: LinkGeometry) -> float:
    """The largest fillet radius the link's walls take, m: half the thinnest wall a fillet
    joins (the grouser's height, the plate's thickness, the rail's width, the bushing's
    wall, the rails' offset)."""
    walls = [g.grouser_height, g.plate_thickness, g.rail_width,
             g.bushing_radius - g.rear_bore_radius]
    if g.rail_offset > 0:
        walls.append(g.rail_offset)
    return 0.5 * min(walls)


@dataclass(frozen=True)
class Link:
    mass: float  # kg (paper)
    geometry: LinkGeometry
    material: LinkMaterial
    mesh: LinkMesh
    quadratic: QuadraticLink

    def __post_init__(self) -> None:
        _positive("link.mass", self.mass)
        g, q = self.geometry, self.quadratic
        r_max = max_fillet_radius(g)
        _require(isinstance(q.fillet_radius, float) and 0.0 <= q.fillet_radius <= r_max,
                 f"link.quadratic.fillet_radius = {q.fillet_radius!r}: must lie in "
                 f"[0, {r_max:g}] m (half the thinnest wall it joins)")
        _in_range("link.quadratic.ground_patch_length", q.ground_patch_length, 0.0,
                  g.width, open_lo=True)


LINK_MODELS = ("rigid", "ffrf")
BASES = ("free-free", "free-free+attachment")
# where a flexible link's contact gaps are measured: on its floating frame, or following each
# contact node set's elastic motion (docs/flexible.md)
CONTACT_GAPS = ("frame", "elastic")


MAX_FREE_MODES = 80  # free-free modes a flexible link's basis may take


@dataclass(frozen=True)
class Links:
    """The track links' model: ``rigid`` bodies, or ``ffrf`` floating-frame flexible bodies
    (component-mode synthesis from fe_link) for the links ``flexible`` (LINKS), the rest
    rigid; ``basis`` (``BASES``): the first ``free_modes`` free-free modes, with or without
    the pin bores' inertia-relief attachment modes; joint markers average ``interface_nodes``
    nodes of each bore; the FE model is the link mesh ``mesh``; a run with flexible links
    integrates with generalized-alpha's ``spectral_radius`` (replacing
    ``simulation.spectral_radius``)."""

    model: str
    flexible: str
    basis: str
    free_modes: int
    interface_nodes: int
    mesh: str
    spectral_radius: float  # generalized-alpha's, in place of simulation's with flexible links
    contact_gaps: str  # CONTACT_GAPS: "frame" or "elastic"

    def __post_init__(self) -> None:
        _in_range("links.spectral_radius", self.spectral_radius, 0.0, 1.0)
        _require(self.contact_gaps in CONTACT_GAPS, f"links.contact_gaps = "
                 f"{self.contact_gaps!r}: must be one of {', '.join(CONTACT_GAPS)}")
        _require(self.model in LINK_MODELS, f"links.model = {self.model!r}: must be one of "
                 f"{', '.join(LINK_MODELS)}")
        _require(self.basis in BASES, f"links.basis = {self.basis!r}: must be one of "
                 f"{', '.join(BASES)}")
        _require(isinstance(self.free_modes, int) and not isinstance(self.free_modes, bool)
                 and 1 <= self.free_modes <= MAX_FREE_MODES,
                 f"links.free_modes = {self.free_modes!r}: must be an integer in "
                 f"[1, {MAX_FREE_MODES}] (Table II damps modes 1-10, their mean the others)")
        _require(isinstance(self.interface_nodes, int)
                 and not isinstance(self.interface_nodes, bool)
                 and 3 <= self.interface_nodes <= 1000,
                 f"links.interface_nodes = {self.interface_nodes!r}: must be an integer in "
                 "[3, 1000] (a rigid marker needs three nodes)")
        _require(self.mesh in MESH_NAMES, f"links.mesh = {self.mesh!r}: must be one of "
                 f"{', '.join(MESH_NAMES)}")


# --------------------------------------------------------------------------------------------
# Vehicle (docs/model.md sections 2 and 14)
# --------------------------------------------------------------------------------------------
def _check_positive_fields(obj: Any, prefix: str, skip: tuple[str, ...] = ()) -> None:
    for f in dataclasses.fields(obj):
        if f.name not in skip and f.type in ("float", float):
            _positive(f"{prefix}.{f.name}", getattr(obj, f.name))


@dataclass(frozen=True)
class Chassis:
    """Rigid chassis: mass kg, centroidal inertia kg m^2 about X (roll), Y (yaw), Z (pitch)."""

    mass: float
    inertia_roll: float
    inertia_yaw: float
    inertia_pitch: float
    height_above_sprocket: float  # m, chassis centre of mass above the sprocket axis

    def __post_init__(self) -> None:
        _check_positive_fields(self, "chassis")


@dataclass(frozen=True)
class Track:
    """The two chains: links per chain, gauge (m, between chain centre planes), phase."""

    links_per_chain: int
    gauge: float
    reference_link: int
    reference_sprocket_time: float  # s, when the reference link meets the sprocket
    sag: float  # m, mid-span sag of the top run either side of the carrier roller

    def __post_init__(self) -> None:
        _require(isinstance(self.links_per_chain, int) and 6 <= self.links_per_chain <= 400,
                 f"track.links_per_chain = {self.links_per_chain!r}: must be an integer in "
                 "[6, 400]")
        _positive("track.gauge", self.gauge)
        _require(isinstance(self.reference_link, int),
                 f"track.reference_link = {self.reference_link!r}: must be an integer")
        _in_range("track.reference_sprocket_time", self.reference_sprocket_time, 0.0, 1e3)
        _in_range("track.sag", self.sag, 0.0, 0.2)


@dataclass(frozen=True)
class Sprocket:
    """Rear drive sprocket. Pin pitch radius R = pitch / (2 sin(2 pi / teeth)) (hunting tooth:
    consecutive pins seat in every other tooth)."""

    teeth: int
    mass: float
    width: float
    tooth_height: float  # m, tooth tip above the pin pitch circle
    flank_angle_deg: float  # flank inclination from the radial direction
    seat_clearance: float  # m, seat radius minus bushing radius

    def __post_init__(self) -> None:
        _require(isinstance(self.teeth, int) and 3 <= self.teeth <= 99,
                 f"sprocket.teeth = {self.teeth!r}: must be an integer in [3, 99]")
        _check_positive_fields(self, "sprocket", skip=("seat_clearance",))
        _in_range("sprocket.flank_angle_deg", self.flank_angle_deg, 0.0, 60.0)
        _in_range("sprocket.seat_clearance", self.seat_clearance, 0.0, 0.01)

    def pitch_radius(self, pitch: float) -> float:
        """Pin pitch radius (m) for the link pitch (m), hunting-tooth engagement."""
        return pitch / (2.0 * math.sin(2.0 * math.pi / self.teeth))


@dataclass(frozen=True)
class _Wheel:
    """A wheel: rail contact radius m, mass kg, width m (a solid disc for its inertia)."""

    section: ClassVar[str] = "wheel"
    radius: float
    mass: float
    width: float

    def __post_init__(self) -> None:
        _check_positive_fields(self, self.section)


@dataclass(frozen=True)
class Rollers(_Wheel):
    section: ClassVar[str] = "rollers"
    count: int

    def __post_init__(self) -> None:
        super().__post_init__()
        _require(isinstance(self.count, int) and 1 <= self.count <= 20,
                 f"rollers.count = {self.count!r}: must be an integer in [1, 20]")


@dataclass(frozen=True)
class Idler(_Wheel):
    section: ClassVar[str] = "idler"


@dataclass(frozen=True)
class Carrier(_Wheel):
    section: ClassVar[str] = "carrier"


@dataclass(frozen=True)
class PenaltyContact:
    """Normal penalty contact F_n = max(0, K d + D d_dot) and Coulomb friction."""

    stiffness: float
    damping: float
    friction: float

    def __post_init__(self) -> None:
        _positive("contact.*.stiffness", self.stiffness)
        _in_range("contact.*.damping", self.damping, 0.0, 1e12)
        _in_range("contact.*.friction", self.friction, 0.0, 2.0)


@dataclass(frozen=True)
class GroundContact:
    stiffness: float
    damping: float
    friction_longitudinal: float
    friction_lateral: float

    def __post_init__(self) -> None:
        _positive("contact.ground.stiffness", self.stiffness)
        _in_range("contact.ground.damping", self.damping, 0.0, 1e12)
        _in_range("contact.ground.friction_longitudinal", self.friction_longitudinal, 0.0, 2.0)
        _in_range("contact.ground.friction_lateral", self.friction_lateral, 0.0, 2.0)


@dataclass(frozen=True)
class SideStop:
    clearance: float
    stiffness: float
    damping: float

    def __post_init__(self) -> None:
        _in_range("contact.side_stop.clearance", self.clearance, 0.0, 0.1)
        _positive("contact.side_stop.stiffness", self.stiffness)
        _in_range("contact.side_stop.damping", self.damping, 0.0, 1e12)


@dataclass(frozen=True)
class Contact:
    wheel: PenaltyContact
    ground: GroundContact
    side_stop: SideStop
    friction_regularisation: float  # m/s, Coulomb friction is linear below this slip

    def __post_init__(self) -> None:
        _positive("contact.friction_regularisation", self.friction_regularisation)


@dataclass(frozen=True)
class CutJoint:
    """Compliant revolute force element closing each chain (paper: 1.3e8 N/m, 3.0e5 N s/m).

    Modelled as two Cartesian spring-dampers, each carrying half the stiffness and damping, at
    the two ends of the pin, ``pin_end_spacing`` (s) apart along it: translation is held with
    the paper's stiffness k, the rotation about the pin is free and the tilt about the other
    two axes is held with k s^2 / 4 (1.9e6 N m/rad for the defaults).
    """

    stiffness: float
    damping: float
    pin_end_spacing: float  # m

    def __post_init__(self) -> None:
        _check_positive_fields(self, "cut_joint")


PIN_MODELS = ("revolute", "bushing")


@dataclass(frozen=True)
class Pins:
    """The track pins' model (beyond the paper): ``revolute`` (the paper's ideal revolute
    joints, Lagrange multipliers, the chains closed by the compliant cut joint) or
    ``bushing`` (every pin, the cut included, a rubber bushing: a six-component linear
    spring-damper in the pin frame, docs/model.md "Compliant pins"). Stiffness N/m and
    N m/rad, damping N s/m and N m s/rad: radial (the pin frame's x and y, normal to the pin
    axis), axial (along it), tilt (about x and y) and torsion (about the pin axis, exact for
    any angle; 0 leaves the hinge free). Read only with ``model = "bushing"``."""

    model: str
    radial_stiffness: float
    axial_stiffness: float
    tilt_stiffness: float
    torsion_stiffness: float
    radial_damping: float
    axial_damping: float
    tilt_damping: float
    torsion_damping: float

    def __post_init__(self) -> None:
        _require(self.model in PIN_MODELS, f"pins.model = {self.model!r}: must be one of "
                 f"{', '.join(PIN_MODELS)}")
        for name in ("radial_stiffness", "axial_stiffness", "tilt_stiffness"):
            _in_range(f"pins.{name}", getattr(self, name), 0.0, 1e12, open_lo=True)
        _in_range("pins.torsion_stiffness", self.torsion_stiffness, 0.0, 1e12)
        for name in ("radial_damping", "axial_damping", "tilt_damping", "torsion_damping"):
            _in_range(f"pins.{name}", getattr(self, name), 0.0, 1e10)

    @property
    def bushing(self) -> bool:
        """True when the pins are bushings."""
        return self.model == "bushing"

    def stiffness_diagonal(self) -> tuple[float, ...]:
        """The bushing's six stiffnesses in the pin frame [x, y, z, rx, ry, rz]."""
        r, t = self.radial_stiffness, self.tilt_stiffness
        return (r, r, self.axial_stiffness, t, t, self.torsion_stiffness)

    def damping_diagonal(self) -> tuple[float, ...]:
        """The bushing's six dampings in the pin frame [x, y, z, rx, ry, rz]."""
        r, t = self.radial_damping, self.tilt_damping
        return (r, r, self.axial_damping, t, t, self.torsion_damping)


@dataclass(frozen=True)
class Drive:
    """Sprocket speed relative to the chassis, rad/s, reached by a smooth ramp (0: a step);
    ``drawbar_pull`` N, a constant force on the chassis's centre of mass along -X (a drawbar
    test; 0: none)."""

    speed: float
    ramp_time: float
    drawbar_pull: float

    def __post_init__(self) -> None:
        _in_range("drive.speed", self.speed, -100.0, 100.0)
        _in_range("drive.ramp_time", self.ramp_time, 0.0, 100.0)
        _in_range("drive.drawbar_pull", self.drawbar_pull, 0.0, 1e6)


CASES = ("forward", "backward", "turning", "bump")


@dataclass(frozen=True)
class Backward:
    """Backward motion: both sprockets at ``speed`` rad/s (negative: backwards)."""

    speed: float

    def __post_init__(self) -> None:
        _in_range("case.backward.speed", self.speed, -100.0, 0.0, open_hi=True)


@dataclass(frozen=True)
class Turning:
    """Skid steer: right and left sprocket speeds, rad/s (the slower side is the inner one)."""

    right_speed: float
    left_speed: float

    MAX_RATIO: ClassVar[float] = 0.95

    def __post_init__(self) -> None:
        _in_range("case.turning.right_speed", self.right_speed, -100.0, 100.0)
        _in_range("case.turning.left_speed", self.left_speed, -100.0, 100.0)
        same_way = self.right_speed * self.left_speed >= 0
        _require(same_way and self.ratio <= self.MAX_RATIO,
                 f"case.turning.left_speed / case.turning.right_speed = {self.left_speed!r} / "
                 f"{self.right_speed!r}: the slower over the faster sprocket speed must lie in "
                 f"[0, {self.MAX_RATIO:g}], both turning the same way (a ratio near 1 is the "
                 "straight run: use case.name = 'forward'; a pivot turn with the sprockets "
                 "counter-rotating is not modelled)")

    @property
    def ratio(self) -> float:
        """Slower over faster sprocket speed (1 when both are at rest: no turn)."""
        a, b = abs(self.right_speed), abs(self.left_speed)
        return min(a, b) / max(a, b) if max(a, b) > 0 else 1.0


@dataclass(frozen=True)
class Bump:
    """A half-cosine bump across the road: ``height`` m, ``length`` m along X, its start
    ``start`` m ahead of the front idler's ground contact (the idler centre's X at t = 0)."""

    height: float
    length: float
    start: float

    def __post_init__(self) -> None:
        _positive("case.bump.height", self.height)
        _positive("case.bump.length", self.length)
        _in_range("case.bump.start", self.start, 0.0, 1e3)
        slope = math.pi * self.height / self.length  # steepest slope of the half-cosine
        _require(slope <= 1.0, f"case.bump.height / case.bump.length = {self.height!r} / "
                 f"{self.length!r}: the bump's steepest slope pi h / l = {slope:.2f} must be "
                 "at most 1 (45 degrees)")


@dataclass(frozen=True)
class Case:
    """The manoeuvre (paper Section 5): ``name`` one of ``CASES``; forward drives both
    sprockets at ``drive.speed``, the others take their values from their own tables."""

    name: str
    backward: Backward
    turning: Turning
    bump: Bump

    def __post_init__(self) -> None:
        _require(self.name in CASES, f"case.name = {self.name!r}: must be one of "
                 f"{', '.join(CASES)}")


@dataclass(frozen=True)
class Tensioner:
    """Optional track tensioner (beyond the paper): each idler on a prismatic joint along the
    chassis X axis, pushed forward by a preloaded spring-damper (``preload`` N at the initial
    position, ``stiffness`` N/m, ``damping`` N s/m), its travel from the initial position
    limited to [``travel_min``, ``travel_max``] m by a stop of ``stop_stiffness`` N/m."""

    enabled: bool
    preload: float
    stiffness: float
    damping: float
    travel_min: float  # m, towards the sprocket (recoil), <= 0
    travel_max: float  # m, forwards, >= 0
    stop_stiffness: float

    def __post_init__(self) -> None:
        _require(isinstance(self.enabled, bool),
                 f"tensioner.enabled = {self.enabled!r}: must be true or false")
        _in_range("tensioner.preload", self.preload, 0.0, 1e7)
        _in_range("tensioner.stiffness", self.stiffness, 0.0, 1e10)
        _in_range("tensioner.damping", self.damping, 0.0, 1e8)
        _in_range("tensioner.travel_min", self.travel_min, -0.5, 0.0)
        _in_range("tensioner.travel_max", self.travel_max, 0.0, 0.5)
        _in_range("tensioner.stop_stiffness", self.stop_stiffness, 0.0, 1e10, open_lo=True)


FATIGUE_MEASURES = ("signed_von_mises", "trace_signed_von_mises", "max_principal")
MEAN_STRESS_CORRECTIONS = ("goodman", "none")


@dataclass(frozen=True)
class Fatigue:
    """The S-N curve of the post-processor's fatigue damage (beyond the paper; docs/model.md
    section 18): a cycle of stress amplitude S (half its rainflow range of the scalar
    ``measure``, after the ``mean_stress_correction``) lasts N = reference_cycles
    (reference_amplitude / S)^slope cycles if S > cutoff_amplitude and does no damage
    otherwise; Miner's sum adds 1/N per cycle (a half cycle 1/(2N)). ``ultimate_strength``
    is the Goodman line's end, S_eq = S_a / (1 - S_m / R_m) for a tensile mean S_m."""

    measure: str  # one of FATIGUE_MEASURES: the signed scalar that is rainflow counted
    reference_amplitude: float  # Pa, S_ref
    reference_cycles: float  # N_ref, the cycles to failure at S_ref
    slope: float  # m, Basquin's exponent
    cutoff_amplitude: float  # Pa, amplitudes at or below it do no damage (0: none)
    mean_stress_correction: str  # one of MEAN_STRESS_CORRECTIONS
    ultimate_strength: float  # Pa, R_m

    def __post_init__(self) -> None:
        p = "fatigue."
        _require(self.measure in FATIGUE_MEASURES, f"{p}measure = {self.measure!r}: must be "
                 f"one of {', '.join(FATIGUE_MEASURES)}")
        _require(self.mean_stress_correction in MEAN_STRESS_CORRECTIONS,
                 f"{p}mean_stress_correction = {self.mean_stress_correction!r}: must be one "
                 f"of {', '.join(MEAN_STRESS_CORRECTIONS)}")
        _in_range(p + "ultimate_strength", self.ultimate_strength, 0.0, 1e10, open_lo=True)
        _in_range(p + "reference_amplitude", self.reference_amplitude, 0.0,
                  self.ultimate_strength, open_lo=True)
        _in_range(p + "reference_cycles", self.reference_cycles, 1.0, 1e12)
        _in_range(p + "slope", self.slope, 1.0, 50.0)
        _in_range(p + "cutoff_amplitude", self.cutoff_amplitude, 0.0, self.reference_amplitude)


TERRAINS = ("flat", "iso8608", "soil", "profile")
ROAD_CLASS_NAMES = ("A", "B", "C", "D", "E", "F", "G", "H")  # ISO 8608 Table 1
SOIL_NAMES = ("dry_sand", "sandy_loam", "clayey_soil", "heavy_clay", "scm_soft", "scm_hard")


@dataclass(frozen=True)
class Iso8608:
    """An ISO 8608 rough road (``terrain.kind = "iso8608"``): class ``road_class`` (A-H, the
    class's geometric-mean displacement PSD at n0 = 0.1 cycles/m), waviness ``waviness``,
    synthesised from ``seed`` as cosines at the centres of bins of 1 / ``length`` cycles/m
    over [``band_min``, ``band_max``] cycles/m, sampled every ``spacing`` m."""

    road_class: str
    seed: int
    band_min: float  # cycles/m
    band_max: float  # cycles/m
    waviness: float
    spacing: float  # m
    length: float  # m, the inverse of the cosines' frequency spacing

    def __post_init__(self) -> None:
        p = "terrain.iso8608."
        _require(self.road_class in ROAD_CLASS_NAMES, f"{p}road_class = {self.road_class!r}: "
                 f"must be one of {', '.join(ROAD_CLASS_NAMES)}")
        _require(isinstance(self.seed, int) and not isinstance(self.seed, bool)
                 and self.seed >= 0, f"{p}seed = {self.seed!r}: must be an integer >= 0")
        _in_range(p + "spacing", self.spacing, 1e-3, 0.5)
        nyquist = 0.5 / self.spacing
        _in_range(p + "band_max", self.band_max, 0.0, nyquist, open_lo=True)
        _in_range(p + "band_min", self.band_min, 0.0, self.band_max, open_lo=True,
                  open_hi=True)
        _in_range(p + "waviness", self.waviness, 0.0, 4.0, open_lo=True)
        _in_range(p + "length", self.length, 1.0 / self.band_min, 1e5)
        cosines = (self.band_max - self.band_min) * self.length
        _require(cosines <= 20000, f"{p}length = {self.length!r}: (band_max - band_min) x "
                 f"length = {cosines:.0f} cosines; must be at most 20000 (shorten the length "
                 "or the band)")


@dataclass(frozen=True)
class ProfileFile:
    """A measured rigid road (``terrain.kind = "profile"``): ``file``, a CSV of x, right,
    left (m; docs/model.md "Terrain")."""

    file: str


@dataclass(frozen=True)
class Soil:
    """One soil's Bekker-Wong values (SI): pressure p = (k_c / b + k_phi) z^n on loading,
    linear unloading and reloading at ``unloading_stiffness`` Pa/m, viscous ``damping``
    Pa s/m on the penetration rate, shear tau = (cohesion + p tan(friction_angle))
    (1 - exp(-j / shear_modulus)) (Janosi-Hanamoto)."""

    n: float  # sinkage exponent, (0, 2]
    k_c: float  # N/m^(n+1), cohesive modulus
    k_phi: float  # N/m^(n+2), frictional modulus
    cohesion: float  # Pa
    friction_angle: float  # degrees, [0, 60]
    shear_modulus: float  # m, Janosi-Hanamoto K
    unloading_stiffness: float  # Pa/m
    damping: float  # Pa s/m

    def check(self, prefix: str) -> None:
        _in_range(prefix + "n", self.n, 0.0, 2.0, open_lo=True)
        _in_range(prefix + "k_c", self.k_c, 0.0, 1e9)
        _in_range(prefix + "k_phi", self.k_phi, 0.0, 1e10)
        _require(self.k_c + self.k_phi > 0, f"{prefix}k_c + {prefix}k_phi = 0: the soil has "
                 "no bearing strength; one of them must be > 0")
        _in_range(prefix + "cohesion", self.cohesion, 0.0, 1e6)
        _in_range(prefix + "friction_angle", self.friction_angle, 0.0, 60.0)
        _in_range(prefix + "shear_modulus", self.shear_modulus, 1e-4, 1.0)
        _in_range(prefix + "unloading_stiffness", self.unloading_stiffness, 0.0, 1e12,
                  open_lo=True)
        _in_range(prefix + "damping", self.damping, 0.0, 1e9)


@dataclass(frozen=True)
class Soils:
    """The named soil sets (``terrain.soil`` picks one), each with its source in the
    parameter file."""

    dry_sand: Soil
    sandy_loam: Soil
    clayey_soil: Soil
    heavy_clay: Soil
    scm_soft: Soil
    scm_hard: Soil

    def __post_init__(self) -> None:
        for name in SOIL_NAMES:
            getattr(self, name).check(f"terrain.soils.{name}.")


@dataclass(frozen=True)
class Terrain:
    """The ground the vehicle drives on (beyond the paper; docs/model.md "Terrain"):
    ``kind`` one of ``TERRAINS``; the ISO 8608 road fades in over ``lead_in`` m ahead of the
    front idler's ground contact at t = 0 (zero height under the vehicle at rest; a measured
    profile must be flat there itself); the soil (``soil``, one of ``SOIL_NAMES``) keeps its
    memory on a height field of square cells of ``cell_size`` m."""

    kind: str
    lead_in: float  # m
    soil: str
    cell_size: float  # m
    shear_cap: float  # the shear displacement kept, in multiples of the soil's K
    shear_unloading: float  # the reversed displacement that unloads the shear, in K
    iso8608: Iso8608
    profile: ProfileFile
    soils: Soils

    def __post_init__(self) -> None:
        _require(self.kind in TERRAINS, f"terrain.kind = {self.kind!r}: must be one of "
                 f"{', '.join(TERRAINS)}")
        _require(self.soil in SOIL_NAMES, f"terrain.soil = {self.soil!r}: must be one of "
                 f"{', '.join(SOIL_NAMES)}")
        _in_range("terrain.lead_in", self.lead_in, 0.0, 100.0)
        _in_range("terrain.cell_size", self.cell_size, 1e-3, 0.2)
        _in_range("terrain.shear_cap", self.shear_cap, 1.0, 100.0)
        _in_range("terrain.shear_unloading", self.shear_unloading, 0.0, 10.0, open_lo=True)
        if self.kind == "profile":
            _require(bool(self.profile.file), "terrain.profile.file = '': terrain.kind = "
                     "'profile' needs the profile's CSV file")

    def describe(self) -> str:
        """One line: the kind and its choice ("iso8608 class C, seed 1")."""
        if self.kind == "iso8608":
            return f"iso8608 class {self.iso8608.road_class}, seed {self.iso8608.seed}"
        if self.kind == "soil":
            return f"soil {self.soil}"
        if self.kind == "profile":
            return f"profile {self.profile.file}"
        return "flat"

    @property
    def soil_values(self) -> Soil:
        """The chosen soil's values."""
        return getattr(self.soils, self.soil)


def terrain_option(text: str) -> dict[str, Any]:
    """The parameter changes (dotted keys) of a ``--terrain`` value: ``KIND[:VALUE]``, KIND one
    of ``TERRAINS``; VALUE an ISO 8608 class (iso8608:E), a soil's name (soil:dry_sand) or the
    profile's CSV (profile:road.csv, required); flat takes none."""
    kind, colon, value = str(text).partition(":")
    _require(kind in TERRAINS, f"terrain = {text!r}: must be KIND[:VALUE] with KIND one of "
             f"{', '.join(TERRAINS)}")
    out: dict[str, Any] = {"terrain.kind": kind}
    key = {"iso8608": "terrain.iso8608.road_class", "soil": "terrain.soil",
           "profile": "terrain.profile.file"}.get(kind)
    if colon and key is None:
        raise ParameterError(f"terrain = {text!r}: flat takes no value")
    if kind == "profile" and not value:
        raise ParameterError(f"terrain = {text!r}: give the profile's CSV, profile:FILE")
    if colon:
        allowed = {"iso8608": ROAD_CLASS_NAMES, "soil": SOIL_NAMES}.get(kind)
        _require(allowed is None or value in allowed, f"terrain = {text!r}: {value!r} must "
                 f"be one of {', '.join(allowed or ())}")
        out[key] = value
    return out


CONTACT_BACKENDS = ("numba", "numpy")
# how the contact forces enter a step: held from the predicted state ("lagged", explicit), or
# with each link's contact stiffness and damping in Newton's Jacobian ("implicit",
# model/contact/jacobian.py)
CONTACT_COUPLINGS = ("lagged", "implicit")


@dataclass(frozen=True)
class Simulation:
    t_end: float
    dt: float
    output_dt: float
    spectral_radius: float
    settle_time: float  # s, drive held at zero while the vehicle settles
    newton_tolerance: float  # Newton's relative residual tolerance per step
    record_links: str  # links recorded at every step (LINKS: "49-51", "45-55,60", "all")
    contact_backend: str  # "numba" (compiled) or "numpy": the same forces to round-off
    contact_coupling: str  # "lagged" or "implicit" (CONTACT_COUPLINGS)

    def __post_init__(self) -> None:
        _require(self.contact_coupling in CONTACT_COUPLINGS,
                 f"simulation.contact_coupling = {self.contact_coupling!r}: must be one of "
                 f"{', '.join(CONTACT_COUPLINGS)}")
        _require(self.contact_backend in CONTACT_BACKENDS,
                 f"simulation.contact_backend = {self.contact_backend!r}: must be one of "
                 f"{', '.join(CONTACT_BACKENDS)}")
        _in_range("simulation.t_end", self.t_end, 0.0, 1e4, open_lo=True)
        _in_range("simulation.dt", self.dt, 1e-6, 1e-2)
        _in_range("simulation.output_dt", self.output_dt, self.dt, max(self.t_end, self.dt))
        _whole_multiple("simulation.t_end", self.t_end, "simulation.dt", self.dt)
        _whole_multiple("simulation.output_dt", self.output_dt, "simulation.dt", self.dt)
        _whole_multiple("simulation.t_end", self.t_end, "simulation.output_dt", self.output_dt)
        _in_range("simulation.spectral_radius", self.spectral_radius, 0.0, 1.0)
        _in_range("simulation.settle_time", self.settle_time, 0.0, 1e3)
        _in_range("simulation.newton_tolerance", self.newton_tolerance, 1e-12, 1e-4)


@dataclass(frozen=True)
class Params:
    """The whole parameter set (one TOML file)."""

    name: str
    link: Link
    chassis: Chassis
    track: Track
    sprocket: Sprocket
    idler: Idler
    rollers: Rollers
    carrier: Carrier
    contact: Contact
    cut_joint: CutJoint
    pins: Pins
    drive: Drive
    simulation: Simulation
    links: Links
    case: Case
    tensioner: Tensioner
    fatigue: Fatigue  # the post-processor's S-N curve (postprocess --fatigue)
    terrain: Terrain  # the ground (beyond the paper)

    def __post_init__(self) -> None:
        from trackchain.topology import Topology

        top = Topology.of(self)
        right = top.links("right")
        _require(right[0] <= self.track.reference_link <= right[-1],
                 f"track.reference_link = {self.track.reference_link!r}: must be a right-chain "
                 f"link number in [{right[0]}, {right[-1]}]")
        top.parse_links(self.simulation.record_links, "simulation.record_links")
        if self.links.model == "ffrf":
            _require(bool(top.parse_links(self.links.flexible, "links.flexible")),
                     f"links.flexible = {self.links.flexible!r}: names no link; with "
                     "links.model = 'ffrf' give the flexible links ('45-55,60' or 'all')")
            _require(self.simulation.contact_coupling == "lagged",
                     "simulation.contact_coupling = 'implicit': must be 'lagged' with "
                     "links.model = 'ffrf' (the implicit coupling linearises rigid links "
                     "only)")
        if self.terrain.kind == "soil":
            _require(self.simulation.contact_coupling == "lagged",
                     "simulation.contact_coupling = 'implicit': must be 'lagged' with "
                     "terrain.kind = 'soil' (the soil's memory is updated once a step, from "
                     "the lagged contact)")
            _require(self.links.model == "rigid" or self.links.contact_gaps == "frame",
                     "links.contact_gaps = 'elastic': must be 'frame' with terrain.kind = "
                     "'soil' (the soil's memory is updated from the frame's contact)")

        if self.case.name == "bump":
            r = self.rollers.radius
            _require(self.case.bump.height < r,
                     f"case.bump.height = {self.case.bump.height!r}: a bump higher than the "
                     f"lower rollers can climb; must lie in (0, {r:g}) m (rollers.radius: a "
                     "wheel cannot roll over an obstacle as high as its radius)")

    def unused_reason(self, dotted: str) -> str | None:
        """Why parameter ``dotted`` (``pins.tilt_stiffness``) has no effect on a run of
        these parameters, or None: the bushing values with revolute pins, the cut joint's
        with bushing pins (the cut is a bushing), a terrain's values on another terrain."""
        table, _, key = dotted.partition(".")
        if table == "pins" and key != "model" and not self.pins.bushing:
            return (f"{dotted} is not used with pins.model = 'revolute' (the bushing's "
                    "values; set pins.model = 'bushing' with it)")
        if table == "terrain" and key != "kind":
            head = key.split(".")[0]
            reader = {"iso8608": "iso8608", "lead_in": "iso8608", "profile": "profile",
                      "soils": "soil", "soil": "soil", "cell_size": "soil",
                      "shear_cap": "soil", "shear_unloading": "soil"}.get(head)
            if reader is not None and self.terrain.kind != reader:
                return (f"{dotted} is not used with terrain.kind = {self.terrain.kind!r} "
                        f"(it is read with terrain.kind = {reader!r})")
        if table == "cut_joint" and self.pins.bushing:
            return (f"{dotted} is not used with pins.model = 'bushing' (the cut is a bushing "
                    "like every pin: vary the pins.* values)")
        return None

    def sprocket_speeds(self) -> dict[str, float]:
        """The case's sprocket speed per side (rad/s, positive drives forward) after the ramp."""
        c = self.case
        if c.name == "backward":
            return {"right": c.backward.speed, "left": c.backward.speed}
        if c.name == "turning":
            return {"right": c.turning.right_speed, "left": c.turning.left_speed}
        return {"right": self.drive.speed, "left": self.drive.speed}

    def bump(self) -> Bump | None:
        """The road's bump of the bump case, None on the flat road of the others."""
        return self.case.bump if self.case.name == "bump" else None

    def flexible_links(self) -> list[int]:
        """The flexible links' numbers (none for rigid links), ascending."""
        from trackchain.topology import Topology

        if self.links.model == "rigid":
            return []
        return Topology.of(self).parse_links(self.links.flexible, "links.flexible")


# --------------------------------------------------------------------------------------------
# Loading and writing
# --------------------------------------------------------------------------------------------
def _build(cls: type, data: dict[str, Any], path: str) -> Any:
    """Build dataclass ``cls`` from a complete TOML table, refusing unknown and missing keys."""
    if not isinstance(data, dict):
        raise ParameterError(f"{path or 'file'}: must be a table, got {type(data).__name__}")
    hints = typing.get_type_hints(cls)
    names = [f.name for f in dataclasses.fields(cls)]
    where = f"{path}." if path else ""
    unknown = sorted(set(data) - set(names))
    if unknown:
        raise ParameterError(f"unknown parameter {where}{unknown[0]} (known here: "
                             f"{', '.join(sorted(names))})")
    missing = [n for n in names if n not in data]
    if missing:
        raise ParameterError(f"missing parameter {where}{missing[0]}")
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        sub = f"{where}{key}"
        hint = hints[key]
        if dataclasses.is_dataclass(hint):
            kwargs[key] = _build(hint, value, sub)
        else:
            if hint is float and isinstance(value, int) and not isinstance(value, bool):
                value = float(value)
            wrong = hint in (float, int, str) and (not isinstance(value, hint)
                                                   or isinstance(value, bool))
            if wrong:
                raise ParameterError(f"{sub} = {value!r}: must be of type {hint.__name__}")
            kwargs[key] = value
    return cls(**kwargs)


def _overlay(base: dict[str, Any], user: dict[str, Any], path: str = "") -> dict[str, Any]:
    """``base`` with the keys of ``user`` replaced, table by table (a new dict)."""
    out = dict(base)
    for key, value in user.items():
        sub = f"{path}.{key}" if path else key
        if isinstance(base.get(key), dict):
            if not isinstance(value, dict):
                raise ParameterError(f"{sub}: must be a table ([{sub}]), got "
                                     f"{type(value).__name__}")
            out[key] = _overlay(base[key], value, sub)
        elif isinstance(value, dict) and key in base:
            raise ParameterError(f"{sub}: is a value, not a table")
        else:
            out[key] = value
    return out


POSTPROC_TABLES = ("fatigue",)  # tables read by the post-processor only, not by a run
# tables and keys a stored parameter set may lack because it was written before they existed,
# with what that older run did: no [case] was the forward case, no [tensioner] a fixed idler
# (the packaged defaults), no contact_backend the numpy contact, no contact_coupling the
# lagged one, no [pins] the paper's revolute pins, no [terrain] the flat rigid road
LATER_TABLES = ("case", "tensioner", "pins", "terrain", *POSTPROC_TABLES)
LATER_KEYS = {("simulation", "contact_backend"): "numpy",
              ("simulation", "contact_coupling"): "lagged", ("links", "contact_gaps"): "frame",
              ("drive", "drawbar_pull"): 0.0}


def with_postproc_tables(data: dict[str, Any]) -> dict[str, Any]:
    """A stored parameter set (results.h5's) completed with the tables and keys added since
    it was written (``LATER_TABLES`` from the packaged file, ``LATER_KEYS``), which describe
    what the older run did: a file of 2026-12-15 still reads."""
    if not isinstance(data, dict):
        return data
    missing = [k for k in LATER_TABLES if k not in data]
    out = dict(data)
    if missing:
        packaged = read_toml(default_config_path())
        out.update({k: packaged[k] for k in missing})
    for (table, key), value in LATER_KEYS.items():
        if isinstance(out.get(table), dict) and key not in out[table]:
            out[table] = {**out[table], key: value}
    return out


def params_from_dict(data: dict[str, Any]) -> Params:
    """Validate a complete parameter set given as nested dicts (``dataclasses.asdict``)."""
    return _build(Params, data, "")


def default_config_path() -> Path:
    """The packaged parameter file of the paper's vehicle."""
    return Path(str(resources.files("trackchain") / "data" / "paper_vehicle.toml"))


def read_toml(path: Path, name: str = "config") -> dict[str, Any]:
    """A TOML file as nested dicts; a missing or unreadable file is a ParameterError naming
    the option ``name`` it was given for."""
    if not path.is_file():
        raise ParameterError(f"{name} = {str(path)!r}: no such file")
    try:
        return tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ParameterError(f"{name} = {str(path)!r}: not valid TOML ({exc})") from exc


def load_params(path: str | Path | None = None) -> Params:
    """The packaged paper vehicle, overlaid by the parameter file ``path`` if given."""
    data = read_toml(default_config_path())
    if path is not None:
        data = _overlay(data, read_toml(Path(path)))
    return _build(Params, data, "")


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        text = repr(value)  # shortest text that reads back to the same float
        return text if any(c in text for c in ".en") else text + ".0"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):  # a TOML basic string: escape quotes, backslash, controls
        out = []
        for ch in value:
            if ch in '"\\':
                out.append("\\" + ch)
            elif (ord(ch) < 0x20 and ch != "\t") or ord(ch) == 0x7F:
                out.append(f"\\u{ord(ch):04X}")
            else:
                out.append(ch)
        return '"' + "".join(out) + '"'
    raise TypeError(f"no TOML form for {type(value).__name__}")


def to_toml(params: Any, header: str = "") -> str:
    """The complete parameter file of ``params`` as TOML text; :func:`load_params` of it gives
    parameters equal to ``params``."""
    lines = [f"# {line}" if line else "#" for line in header.splitlines()]

    def table(obj: Any, path: str) -> None:
        values = [f for f in dataclasses.fields(obj)
                  if not dataclasses.is_dataclass(getattr(obj, f.name))]
        subs = [f for f in dataclasses.fields(obj)
                if dataclasses.is_dataclass(getattr(obj, f.name))]
        if path and values:
            lines.extend(["", f"[{path}]"])
        for f in values:
            lines.append(f"{f.name} = {_toml_value(getattr(obj, f.name))}")
        for f in subs:
            table(getattr(obj, f.name), f"{path}.{f.name}" if path else f.name)

    table(params, "")
    return "\n".join(lines).lstrip("\n") + "\n"


def with_changes(params: Any, **changes: Any) -> Any:
    """A copy of a frozen parameter dataclass with some fields replaced (validated again).

    Nested fields use double underscores: ``with_changes(p, link__geometry__pitch=0.2)``.
    """
    direct: dict[str, Any] = {}
    nested: dict[str, dict[str, Any]] = {}
    for key, value in changes.items():
        head, _, rest = key.partition("__")
        if rest:
            nested.setdefault(head, {})[rest] = value
        else:
            direct[head] = value
    for head, sub in nested.items():
        direct[head] = with_changes(getattr(params, head), **sub)
    return dataclasses.replace(params, **direct)
