"""Initial layout of the vehicle: wheel positions and the wrap of each chain (pure numpy).

All in the global frame at t = 0 (docs/model.md section 1): X forward, Y up, Z lateral, ground at
Y = 0. Both chains share the same side view (X, Y); they sit at Z = +gauge/2 (right: the frame
is right-handed, so +Z points to the driver's right) and -gauge/2 (left).

The chain path in side view is the pin line: the ground run (straight, at the pin height h
of a link resting on its grousers), the front idler arc (pins at
hypot(idler radius + rail height, pitch/2), so that each wrapped link's rail touches the rim
at mid-link),
the top run (the upper common tangent) and the rear sprocket arc (pin pitch radius). Link
numbers increase against the chain's circulation, i.e. along the path forward on the ground
run, up the idler, back along the top run and down the sprocket. Pins are placed one pitch
apart along the path; the idler's longitudinal position is solved so that the chain of
``links_per_chain`` links closes exactly.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from trackchain.params import ParameterError, Params
from trackchain.topology import Topology


@dataclass(frozen=True)
class Path:
    """Closed pin path in side view: ground run, idler arc, top run, sprocket arc (m)."""

    sprocket: np.ndarray  # (2,) centre
    r_sprocket: float
    idler: np.ndarray  # (2,) centre
    r_idler: float
    sag: float = 0.0  # m, mid-span sag of the two top-run spans either side of the carrier

    def _tangent_angle(self) -> float:
        """Angle (rad) of the outward normal of the upper common external tangent."""
        d = self.idler - self.sprocket
        L = np.hypot(*d)
        base = math.atan2(d[1], d[0])
        # outward normal n with n.(c_i - c_s) = r_s - r_i  (external tangent)
        return base + math.acos((self.r_sprocket - self.r_idler) / L)

    @functools.cached_property
    def _segments(self) -> list[tuple]:
        return self._build_segments()

    @functools.cached_property
    def _lengths(self) -> np.ndarray:
        return self._build_lengths()

    def segments(self) -> list[tuple]:
        """The path's pieces (cached), see ``_build_segments``."""
        return self._segments

    def lengths(self) -> np.ndarray:
        """Length of each piece (m)."""
        return self._lengths

    def _build_segments(self) -> list[tuple]:
        """[('line', p0, p1) | ('arc', centre, radius, angle0, angle1)], counter-clockwise."""
        S, I, rs, ri = self.sprocket, self.idler, self.r_sprocket, self.r_idler
        phi = self._tangent_angle()
        n = np.array([math.cos(phi), math.sin(phi)])
        bottom = -math.pi / 2
        a, b = I + ri * n, S + rs * n
        if self.sag == 0:
            top = ("line", a, b)
        else:
            pts = self._sagging(a, b)
            cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
            top = ("poly", pts, cum)
        return [("line", S + [0.0, -rs], I + [0.0, -ri]),
                ("arc", I, ri, bottom, phi),
                top,
                ("arc", S, rs, phi, bottom + 2 * math.pi)]

    def _sagging(self, a: np.ndarray, b: np.ndarray, n: int = 2001) -> np.ndarray:
        """Top run from a to b as two parabolic spans of mid sag ``sag``, supported at the
        midpoint (the carrier roller): points (n, 2)."""
        u = np.linspace(0.0, 1.0, n)
        t = (b - a) / np.hypot(*(b - a))
        inward = np.array([-t[1], t[0]])  # left of the path: into the loop (downwards)
        span = np.where(u < 0.5, 2 * u, 2 * u - 1)
        offset = 4 * self.sag * span * (1 - span)
        return a + u[:, None] * (b - a) + offset[:, None] * inward

    def _build_lengths(self) -> np.ndarray:
        out = []
        for seg in self.segments():
            if seg[0] == "line":
                out.append(np.hypot(*(seg[2] - seg[1])))
            elif seg[0] == "poly":
                out.append(seg[2][-1])
            else:
                out.append(seg[2] * (seg[4] - seg[3]))
        return np.array(out)

    @property
    def length(self) -> float:
        return float(self.lengths().sum())

    def point(self, s: float) -> np.ndarray:
        """Point (2,) at arc length s (wrapped) from the sprocket's bottom, m."""
        s = s % self.length
        for seg, L in zip(self.segments(), self.lengths()):
            if s <= L:
                if seg[0] == "line":
                    return seg[1] + (seg[2] - seg[1]) * (s / L)
                if seg[0] == "poly":
                    pts, cum = seg[1], seg[2]
                    return np.array([np.interp(s, cum, pts[:, 0]), np.interp(s, cum, pts[:, 1])])
                a = seg[3] + s / seg[2]
                return seg[1] + seg[2] * np.array([math.cos(a), math.sin(a)])
            s -= L
        return self.segments()[0][1].copy()


def walk_pins(path: Path, s0: float, n: int, pitch: float) -> tuple[np.ndarray, np.ndarray]:
    """n + 1 successive pins one pitch apart along the path from arc length s0.

    Returns path parameters (n + 1,) m and points (n + 1, 2) m.
    """
    s = [s0]
    pts = [path.point(s0)]
    for _ in range(n):
        p0, s_prev = pts[-1], s[-1]
        f = lambda t, p0=p0: np.hypot(*(path.point(t) - p0)) - pitch  # noqa: E731
        s_next = brentq(f, s_prev + 0.5 * pitch, s_prev + 1.5 * pitch, xtol=1e-14)
        s.append(s_next)
        pts.append(path.point(s_next))
    return np.array(s), np.array(pts)


@dataclass(frozen=True)
class Layout:
    """Side-view layout (m) and link poses of one chain (both chains share it).

    ``pins[k]`` is the rear pin of chain link k (k = 0 ... n-1 along the chain, the k-th of
    ``Topology.links(side)``), its front pin is ``pins[(k + 1) % n]``; ``link_angle[k]``
    (rad) is the rotation about Z of link k's frame; ``closure_gap`` (m) is the distance
    between the pin reached after n pitches and the first pin (the cut joint's initial stretch).
    """

    pin_height: float
    sprocket: np.ndarray
    idler: np.ndarray
    rollers: np.ndarray  # (n_rollers, 2) centres, rear to front
    carrier: np.ndarray  # (1, 2)
    chassis: np.ndarray  # (2,) chassis centre of mass (X, Y)
    chain_z: tuple[float, float]  # right (+gauge/2: Z points to the driver's right), left
    path: Path
    pins: np.ndarray  # (n, 2)
    link_angle: np.ndarray  # (n,)
    closure_gap: float


def pin_height(params: Params) -> float:
    """Height of the ground-run pin line of links resting on their grousers, m."""
    return -params.link.geometry.grouser_tip


def build_layout(params: Params) -> Layout:
    """Place wheels and wrap the chain; raises ParameterError if the chain cannot wrap."""
    g = params.link.geometry
    n, p = params.track.links_per_chain, g.pitch
    h = pin_height(params)
    rs = params.sprocket.pitch_radius(p)
    # a wrapped link's straight rail touches the idler rim at mid-link: pins lie further out
    ri = math.hypot(params.idler.radius + g.rail_top, p / 2)
    S = np.array([0.0, h + rs])

    def make_path(d: float) -> Path:
        return Path(S, rs, np.array([d, h + ri]), ri, params.track.sag)

    # the idler may not overlap the sprocket and the rollers must fit between them
    rr = params.rollers
    d_min = max(rs + ri + 0.05, (rr.count + 1) * (2 * rr.radius + 0.02))
    s_ref = _reference_arc_length(params, rs)

    def closure(d: float) -> float:
        s, _ = walk_pins(make_path(d), s_ref, n, p)
        return s[-1] - s_ref - make_path(d).length

    length = n * p
    if closure(d_min) <= 0:  # even the shortest admissible path is longer than the chain
        raise ParameterError(
            f"track.links_per_chain = {n}: a chain of {n} x {p:g} m = {length:.3f} m is too "
            f"short to wrap the sprocket, idler and {rr.count} rollers (needs more than "
            f"{make_path(d_min).length:.3f} m): give more links or fewer rollers "
            f"(rollers.count = {rr.count})")
    d_max = length / 2
    d = brentq(closure, d_min, d_max, xtol=1e-13)
    path = make_path(d)
    s, pts = walk_pins(path, s_ref, n, p)
    k_ref = Topology.of(params).links("right").index(params.track.reference_link)
    pins = np.roll(pts[:-1], k_ref, axis=0)  # pins[k] = rear pin of link k
    front = np.roll(pins, -1, axis=0)
    angle = np.arctan2(front[:, 1] - pins[:, 1], front[:, 0] - pins[:, 0])
    gap = float(np.hypot(*(pts[-1] - pts[0])))
    x_r = np.linspace(0.0, d, rr.count + 2)[1:-1]
    rollers = np.stack([x_r, np.full_like(x_r, h + g.rail_top + rr.radius)], axis=1)
    top = path.segments()[2]
    a, b = (top[1], top[2]) if top[0] == "line" else (top[1][0], top[1][-1])
    mid = 0.5 * (a + b)  # the carrier supports the top run at its middle
    t = (b - a) / np.hypot(*(b - a))
    normal = np.array([-t[1], t[0]])  # left of the top run's direction: into the loop
    carrier = mid + normal * (g.rail_top + params.carrier.radius)
    # the top run is a polygon of straight links: lower the carrier until it only touches
    front = np.roll(pins, -1, axis=0)
    for _ in range(3):
        delta = _wheel_overlap(carrier, params.carrier.radius, pins, front, angle, g)
        carrier = carrier + max(delta, 0.0) * normal  # normal points into the loop: down
    carrier = carrier[None, :]
    chassis = np.array([0.5 * d, S[1] + params.chassis.height_above_sprocket])
    half = params.track.gauge / 2
    return Layout(h, S, path.idler, rollers, carrier, chassis, (half, -half), path, pins,
                  angle, gap)


def _wheel_overlap(centre: np.ndarray, radius: float, rear: np.ndarray, front: np.ndarray,
                   angle: np.ndarray, g) -> float:
    """Largest overlap (m) of a wheel (side view) with the rail tops of the links."""
    from trackchain.model.contact.laws import circle_on_segment

    mid = 0.5 * (rear + front)
    c, s_ = np.cos(angle), np.sin(angle)
    d = centre - mid
    local = np.stack([c * d[:, 0] + s_ * d[:, 1], -s_ * d[:, 0] + c * d[:, 1]], axis=1)
    delta, _, _ = circle_on_segment(local, radius, g.pitch / 2 + g.boss_half_size, g.rail_top)
    return float(delta.max())


def _reference_arc_length(params: Params, rs: float) -> float:
    """Arc length from the sprocket's bottom (engagement) to the reference link's rear pin.

    The chain moves towards the sprocket at the sprocket's pitch speed; with a linear-average
    ramp the distance covered by time t is R (omega (t - settle - ramp/2)). The phase is that
    of the forward case (``drive.speed``) in every case, so the cases start alike.
    """
    d = params.drive
    t = params.track.reference_sprocket_time - params.simulation.settle_time - d.ramp_time / 2
    return max(rs * abs(d.speed) * t, 0.0) + 1e-9
