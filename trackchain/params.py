"""Model parameters: one TOML file mirrored by frozen, validated dataclasses.

The packaged file ``trackchain/data/paper_vehicle.toml`` holds the paper's vehicle. A user file
passed with ``--config`` must have the same layout; unknown keys and non-physical values raise
:class:`ParameterError`, whose message names the parameter (dotted TOML path) and the allowed
range. Validation happens here, before any meshing or assembly.

Units are SI throughout (m, kg, s, N, Pa).
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import typing
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

MESH_NAMES = ("coarse", "paper", "fine")


class ParameterError(ValueError):
    """A parameter is missing, unknown or outside its allowed range."""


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


def _require(cond: bool, message: str) -> None:
    if not cond:
        raise ParameterError(message)


# --------------------------------------------------------------------------------------------
# Track link
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class LinkMaterial:
    """Linear elastic steel; the density follows from the link mass and the meshed volume."""

    youngs_modulus: float = 210e9  # Pa
    poisson_ratio: float = 0.3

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

    pitch: float = 0.175
    width: float = 0.500
    plate_length: float = 0.1989
    plate_thickness: float = 0.014
    grouser_count: int = 3
    grouser_spacing: float = 0.066
    grouser_height: float = 0.022
    grouser_thickness: float = 0.018
    pin_height: float = 0.040
    rail_top: float = 0.045
    rail_center_z: float = 0.105
    rail_width: float = 0.045
    rail_offset: float = 0.020
    boss_half_size: float = 0.028
    rear_bore_radius: float = 0.020
    front_bore_radius: float = 0.0165
    bushing_radius: float = 0.030
    rail_window_height: float = 0.0
    ground_point_inset: float = 0.0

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
    radial_layers: int = 2

    def __post_init__(self) -> None:
        _in_range("link.mesh.*.element_size", self.element_size, 1e-3, 0.1)
        _require(isinstance(self.radial_layers, int) and 1 <= self.radial_layers <= 8,
                 f"link.mesh.*.radial_layers = {self.radial_layers!r}: must be an integer in "
                 "[1, 8]")


@dataclass(frozen=True)
class LinkMesh:
    """Mesh resolutions and the hex8 stiffness formulation (``standard`` or ``incompatible``)."""

    coarse: MeshResolution = MeshResolution(0.035, 1)
    paper: MeshResolution = MeshResolution(0.019, 1)
    fine: MeshResolution = MeshResolution(0.008, 2)
    formulation: str = "incompatible"

    def __post_init__(self) -> None:
        allowed = ("standard", "incompatible")
        _require(self.formulation in allowed, f"link.mesh.formulation = {self.formulation!r}: "
                 f"must be one of {', '.join(allowed)}")

    def get(self, name: str) -> MeshResolution:
        """The resolution called ``name`` (one of ``MESH_NAMES``)."""
        if name not in MESH_NAMES:
            raise ParameterError(f"mesh = {name!r}: must be one of {', '.join(MESH_NAMES)}")
        return getattr(self, name)


@dataclass(frozen=True)
class Link:
    mass: float = 18.7  # kg (paper)
    geometry: LinkGeometry = field(default_factory=LinkGeometry)
    material: LinkMaterial = field(default_factory=LinkMaterial)
    mesh: LinkMesh = field(default_factory=LinkMesh)

    def __post_init__(self) -> None:
        _positive("link.mass", self.mass)


@dataclass(frozen=True)
class Params:
    """The whole parameter set (one TOML file)."""

    name: str = "unnamed"
    link: Link = field(default_factory=Link)


# --------------------------------------------------------------------------------------------
# Loading
# --------------------------------------------------------------------------------------------
def _build(cls: type, data: dict[str, Any], path: str) -> Any:
    """Build dataclass ``cls`` from a TOML table, refusing unknown keys."""
    if not isinstance(data, dict):
        raise ParameterError(f"{path or 'file'}: must be a table, got {type(data).__name__}")
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - names)
    if unknown:
        where = f"{path}." if path else ""
        raise ParameterError(f"unknown parameter {where}{unknown[0]} (known here: "
                             f"{', '.join(sorted(names))})")
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        sub = f"{path}.{key}" if path else key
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


def default_config_path() -> Path:
    """The packaged parameter file of the paper's vehicle."""
    return Path(str(resources.files("trackchain") / "data" / "paper_vehicle.toml"))


def load_params(path: str | Path | None = None) -> Params:
    """Read and validate a parameter file (default: the paper's vehicle)."""
    path = Path(path) if path is not None else default_config_path()
    if not path.is_file():
        raise ParameterError(f"config = {str(path)!r}: no such file")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"config = {str(path)!r}: not valid TOML ({exc})") from exc
    return _build(Params, data, "")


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
