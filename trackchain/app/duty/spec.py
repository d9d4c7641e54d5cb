"""The duty-cycle file (docs/duty-cycle.md): a mission of segments, each a terrain, a
manoeuvre, how long it is simulated and its share of the mission, read and checked before
any work. Every refusal names the segment and the field.

.. code-block:: toml

    [mission]
    name = "MIL-style mix"
    share = "distance"      # the segments' shares are of the distance driven, or "time"
    block_km = 80.47        # a mission block (50 miles): its boundary cycles close once a block
    transient = "auto"      # s of each run's start excluded from the count, or "auto": the
                            # drive's settling and ramp, then 1.2 v / (mu g) (slip-limited)
    links = "all"           # the links counted (LINKS)
    pins = "revolute"       # or "bushing"
    params = ""             # a parameter file (TOML, over the packaged one), beside this file
    road_realisations = true  # ensemble member m on an ISO road drives its seed + m

    [[segment]]
    name = "paved"
    terrain = "iso8608:A"   # flat, iso8608:CLASS, soil:NAME, profile:FILE
    manoeuvre = "forward"   # forward, backward, turn, bump
    speed = 10.7            # km/h
    duration = 12.0         # s simulated (or length = m driven after the transient)
    share = 0.25
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from trackchain.errors import InputError
from trackchain.params import (
    ParameterError,
    Params,
    load_params,
    read_toml,
    terrain_option,
    with_changes,
)

MANOEUVRES = ("forward", "backward", "turn", "bump")
SHARES = ("distance", "time")
SPEED_KMH = (0.5, 20.0)  # the speeds the vehicle's step was converged for (10.7 km/h paper)
TRANSIENT_S = (0.2, 30.0)  # s, the start-up transient excluded (at least the ramp)
MIN_COUNTED_S = 0.05  # s of counted driving a segment must keep after the transient
MAX_DURATION_S = 3600.0
MISSION_KEYS = {"name", "share", "block_km", "transient", "links", "pins", "params",
                "chunk", "road_realisations"}
SEGMENT_KEYS = {"name", "terrain", "manoeuvre", "speed", "duration", "length", "share",
                "radius", "direction", "height", "bump_length"}
KMH = 1 / 3.6  # m/s per km/h


def _err(where: str, field_: str, value: Any, why: str) -> ParameterError:
    return ParameterError(f"{where}: {field_} = {value!r}: {why}")


@dataclass(frozen=True)
class Segment:
    """One segment: its name, terrain (``--terrain``'s KIND[:VALUE]), manoeuvre, speed
    (km/h, of the chain: sprocket speed x pitch radius), the simulated duration (s, the
    transient included), the share of the mission (normalised to sum to 1), and the
    manoeuvre's own values: a turn's radius (m, of the chassis centre's path, kinematic:
    no slip) and direction, a bump's height and length (m)."""

    name: str
    terrain: str
    manoeuvre: str
    speed: float
    duration: float
    share: float
    transient: float  # s of the run's start excluded from the count
    radius: float = 0.0
    direction: str = "left"
    height: float = 0.0
    bump_length: float = 0.0

    def changes(self, params: Params) -> dict[str, Any]:
        """The parameter changes (``with_changes`` keys) of this segment's run."""
        r_p = params.sprocket.pitch_radius(params.link.geometry.pitch)
        w = self.speed * KMH / r_p  # rad/s of the sprocket
        ch: dict[str, Any] = {k.replace(".", "__"): v
                              for k, v in terrain_option(self.terrain).items()}
        ch["simulation__t_end"] = self.duration
        if self.manoeuvre == "forward":
            ch.update(case__name="forward", drive__speed=w)
        elif self.manoeuvre == "backward":
            ch.update(case__name="backward", case__backward__speed=-w)
        elif self.manoeuvre == "turn":
            half = params.track.gauge / 2
            outer, inner = w * (self.radius + half) / self.radius, w * (
                self.radius - half) / self.radius
            right, left = (outer, inner) if self.direction == "left" else (inner, outer)
            ch.update(case__name="turning", case__turning__right_speed=right,
                      case__turning__left_speed=left)
        else:  # bump: met after the transient, half a metre past where the run's count starts
            start = self.speed * KMH * self.transient + 0.5
            ch.update(case__name="bump", drive__speed=w, case__bump__height=self.height,
                      case__bump__length=self.bump_length, case__bump__start=start)
        return ch


@dataclass(frozen=True)
class Mission:
    """A duty cycle: its segments, the kind of their shares, the mission block (km), the
    start-up transient's rule ("auto" or the seconds given), the links counted, the pin model, the
    chunk of simulated seconds between checkpoints, the vehicle's parameters and the file's
    text (its hash marks a run folder)."""

    name: str
    share: str
    block_km: float
    transient: str
    links: str
    pins: str
    chunk: float
    road_realisations: bool
    segments: tuple[Segment, ...]
    params: Params = field(repr=False)
    text: str = field(repr=False, default="")
    params_file: str = ""

    def segment_params(self, seg: Segment, member: int = 0) -> Params:
        """The run parameters of segment ``seg`` for ensemble member ``member`` (validated:
        a refusal names the segment). With ``road_realisations`` a rough road's member m
        drives the road's realisation of seed s + m (s the parameter file's: member 0 its
        road), so that the ensemble's spread covers the road's as well as the run's chaos."""
        ch = seg.changes(self.params)
        if member and self.road_realisations and ch.get("terrain__kind") == "iso8608":
            ch["terrain__iso8608__seed"] = self.params.terrain.iso8608.seed + member
        try:
            return with_changes(self.params, **ch)
        except ParameterError as exc:
            raise ParameterError(f"segment {seg.name!r}: {exc}") from exc

    @property
    def digest(self) -> str:
        """The hash of the duty-cycle file, of the parameters it runs with and of its
        measured profiles' files."""
        from trackchain.params import to_toml

        h = hashlib.sha256(self.text.encode())
        h.update(to_toml(self.params).encode())
        for seg in self.segments:  # a measured road's samples, not only its path
            kind, _, value = seg.terrain.partition(":")
            if kind == "profile" and Path(value).is_file():
                h.update(Path(value).read_bytes())
        return h.hexdigest()[:16]


def _number(where, key, value, lo, hi, open_lo=True) -> float:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(
        value) and (value > lo if open_lo else value >= lo) and value <= hi
    if not ok:
        raise _err(where, key, value, f"must be a number in {'(' if open_lo else '['}{lo:g}, "
                   f"{hi:g}]")
    return float(value)


def _segment(i: int, raw: dict, mission: dict, params: Params, base_dir: Path
             ) -> Segment:
    if not isinstance(raw, dict):
        raise _err(f"segment {i + 1}", "segment", raw, "must be a table ([[segment]])")
    name = raw.get("name", f"segment {i + 1}")
    where = f"segment {name!r}"
    if not isinstance(name, str) or not name or "/" in name:
        raise _err(f"segment {i + 1}", "name", name, "must be a non-empty text without '/'")
    unknown = sorted(set(raw) - SEGMENT_KEYS)
    if unknown:
        raise _err(where, unknown[0], raw[unknown[0]], "unknown field (the fields: "
                   f"{', '.join(sorted(SEGMENT_KEYS))})")
    terrain = raw.get("terrain", "flat")
    try:
        terrain_option(terrain)
    except ParameterError as exc:
        raise ParameterError(f"{where}: {exc}") from exc
    kind, _, value = str(terrain).partition(":")
    if kind == "profile":  # beside the duty-cycle file
        terrain = f"profile:{(base_dir / value).resolve()}"
    man = raw.get("manoeuvre", "forward")
    if man not in MANOEUVRES:
        raise _err(where, "manoeuvre", man, f"must be one of {', '.join(MANOEUVRES)}")
    r_p = params.sprocket.pitch_radius(params.link.geometry.pitch)
    default_kmh = params.drive.speed * r_p / KMH
    speed = _number(where, "speed", raw.get("speed", default_kmh), *SPEED_KMH)
    transient = mission["transient"]
    if transient is None:  # the rule: settle, ramp, then slip-limited at mu g, 20 % margin
        g = params.contact.ground
        transient = math.ceil(10 * (mission["ramp_end"] + 1.2 * speed * KMH / (
            g.friction_longitudinal * 9.81))) / 10
    if ("duration" in raw) == ("length" in raw):
        raise _err(where, "duration", raw.get("duration"), "give either duration (s) or "
                   "length (m driven after the transient), not both or neither")
    if "duration" in raw:
        duration = _number(where, "duration", raw["duration"], 0.0, MAX_DURATION_S)
    else:
        length = _number(where, "length", raw["length"], 0.0, 1e5)
        duration = transient + length / (speed * KMH)
    dt_out = params.simulation.output_dt
    duration = round(duration / dt_out) * dt_out  # on the record grid
    if duration < transient + MIN_COUNTED_S:
        raise _err(where, "duration", round(duration, 6), f"is not longer than the "
                   f"start-up transient ({transient:g} s, [mission] transient) by "
                   f"{MIN_COUNTED_S:g} s: nothing would be counted")
    share = _number(where, "share", raw.get("share"), 0.0, 100.0)
    extra: dict[str, Any] = {}
    if man == "turn":
        half = params.track.gauge / 2
        # the inner over the outer sprocket speed (R - g/2)/(R + g/2) in (0, 0.95]
        lo, hi = half, half * (1 + 0.95) / (1 - 0.95)
        extra["radius"] = _number(where, "radius", raw.get("radius"), lo, hi)
        direction = raw.get("direction", "left")
        if direction not in ("left", "right"):
            raise _err(where, "direction", direction, "must be left or right")
        extra["direction"] = direction
    if man == "bump":
        extra["height"] = _number(where, "height", raw.get("height",
                                                           params.case.bump.height), 0.0, 0.3)
        extra["bump_length"] = _number(where, "bump_length", raw.get(
            "bump_length", params.case.bump.length), 0.05, 10.0)
    for key in ("radius", "direction", "height", "bump_length"):
        if key in raw and key not in extra:
            raise _err(where, key, raw[key], f"is not read by the manoeuvre {man!r}")
    return Segment(name, terrain, man, speed, duration, share, transient, **extra)


def mission_from_dict(data: dict, base_dir: Path, text: str = "",
                      where: str = "duty cycle") -> Mission:
    """The :class:`Mission` of a parsed duty-cycle file (``base_dir``: the folder its
    relative paths, the parameter file and profile terrains, are read from)."""
    m = data.get("mission", {})
    if not isinstance(m, dict):
        raise _err(where, "mission", m, "must be a table ([mission])")
    unknown = sorted(set(m) - MISSION_KEYS) + sorted(set(data) - {"mission", "segment"})
    if unknown:
        raise _err(where, unknown[0], "...", "unknown field (the mission's fields: "
                   f"{', '.join(sorted(MISSION_KEYS))}; then [[segment]] tables)")
    pfile = m.get("params", "")
    params = load_params(base_dir / pfile if pfile else None)
    pins = m.get("pins", params.pins.model)
    try:
        params = with_changes(params, pins__model=pins, simulation__record_links="")
    except ParameterError as exc:
        raise ParameterError(f"{where}: [mission] {exc}") from exc
    from trackchain.model.chunked import check_chunkable

    try:
        check_chunkable(params)
    except ParameterError as exc:
        raise ParameterError(f"{where}: [mission] params: {exc}") from exc
    share = m.get("share", "distance")
    if share not in SHARES:
        raise _err(where, "[mission] share", share, f"must be one of {', '.join(SHARES)}")
    ramp_end = params.simulation.settle_time + params.drive.ramp_time
    t_raw = m.get("transient", "auto")
    mission: dict[str, Any] = {"ramp_end": ramp_end, "transient": None}
    if t_raw != "auto":
        mission["transient"] = _number(where, "[mission] transient", t_raw, *TRANSIENT_S,
                                       open_lo=False)
        if mission["transient"] < ramp_end:
            raise _err(where, "[mission] transient", t_raw, "must cover the drive's "
                       f"settling and ramp ({ramp_end:g} s)")
    block_km = _number(where, "[mission] block_km", m.get("block_km", 80.4672), 0.0, 1e5)
    chunk = _number(where, "[mission] chunk", m.get("chunk", 1.0), 0.0, 60.0)
    realisations = m.get("road_realisations", True)
    if not isinstance(realisations, bool):
        raise _err(where, "[mission] road_realisations", realisations, "must be true or false")
    links = m.get("links", "all")
    from trackchain.topology import Topology

    try:
        Topology.of(params).parse_links(links, "[mission] links")
    except ParameterError as exc:
        raise ParameterError(f"{where}: {exc}") from exc
    raw = data.get("segment", [])
    if not isinstance(raw, list) or not raw:
        raise _err(where, "segment", raw, "give at least one [[segment]] table")
    segs = [_segment(i, s, mission, params, base_dir) for i, s in enumerate(raw)]
    names = [s.name for s in segs]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise _err(f"segment {dup[0]!r}", "name", dup[0], "is given to two segments")
    total = sum(s.share for s in segs)
    scale = next((t for t in (1.0, 100.0) if abs(total - t) <= 1e-6 * t), None)
    if scale is None:
        listed = ", ".join(f"{n}: {s.share:g}" for n, s in zip(names, segs))
        raise _err(where, "share", round(total, 9), "the segments' shares must sum to 1 "
                   f"(or 100 %); they are {listed}")
    segs = [dataclasses.replace(s, share=s.share / scale) for s in segs]
    mission_obj = Mission(name=str(m.get("name", where)), share=share, block_km=block_km,
                          transient=str(t_raw), links=links, pins=pins, chunk=chunk,
                          road_realisations=realisations,
                          segments=tuple(segs), params=params, text=text,
                          params_file=str(base_dir / pfile) if pfile else "")
    from trackchain.app.jobs import check_terrain

    for seg in segs:  # every segment's run parameters valid before anything runs
        seg_params = mission_obj.segment_params(seg)
        try:
            check_terrain(seg_params)
        except ParameterError as exc:
            raise ParameterError(f"segment {seg.name!r}: terrain: {exc}") from exc
    return mission_obj


def read_mission(path: str | Path) -> Mission:
    """Read and check a duty-cycle file (refusals name the segment and the field)."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"duty cycle = {str(path)!r}: no such file")
    text = path.read_text()
    data = read_toml(path, "duty cycle")
    return mission_from_dict(data, path.parent, text, where=f"duty cycle {path.name}")
