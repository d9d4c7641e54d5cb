"""The filleted link's contact patches and the static basis of the patch route
(docs/link-stress.md section 21), free of Exudyn and gmsh.

A contact load acts as a pressure over a patch where the contact model says it acts: each
grouser point over its own part of the grouser tip, a wheel over a strip of the rail top at
its station, the sprocket tooth over an arc of the bushing at its angle, each pin over the
loaded half of its bore in its force's direction (:mod:`trackchain.fe_link.patches`). The
stations and angles change at every step; the route keeps the corrected route's structure:
inertia-relief static responses are computed once for a basis of patch loads (the nine ground
points' patches, unit forces; rail strips at stations every ``station_spacing`` along each
rail, unit forces; the tooth's arc and each bore's bearing pressure at angles every
``angle_step``, unit force) and a step's load is their hat-function interpolation
(:mod:`trackchain.postproc.patch_stress`). Five wrench columns per loaded set (the
wrench spread over the set's nodes, :func:`trackchain.fe_link.loads.set_wrench_loads`) carry
what the patches do not (the side stops, the pins' moments and axial forces, the
interpolation's and the patches' moment differences), so that each set's total load is the
vehicle's exactly; nine centrifugal fields complete it.

Arrays: nodal patterns (3n, J) N per unit coefficient, dofs interleaved; wrenches (J, 6)
[F, M about the centre of mass ``com``], body frame; surface stresses (J, ns, 6) Pa.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trackchain.fe_link import patches
from trackchain.fe_link.loads import set_wrench_loads
from trackchain.fe_link.quadratic_link import (
    InertiaRelief,
    QuadraticLinkFE,
    ground_points,
    modes,
    point_stresses,
    rear_bore_faces,
    surface_stresses,
)
from trackchain.params import Link

# the loaded sets (the compact records' labels) and the tet10 node set a set's wrench
# column spreads over
WRENCH_SETS = {"ground": "grouser_tips", "rails": "rail_tops", "sprocket": "bushing_surface",
               "rear": "rear_bore", "front": "front_bore"}
STATION_SPACING = 0.01  # m between the rail strips' basis stations (at most)
ANGLE_STEP = 15.0  # degrees between the basis angles of the tooth's arc and the bores
AXES = ("Fx", "Fy", "Fz")
BEARING_GROUPS = ("sprocket", "rear", "front")  # the bearing columns' groups (bores())


# --------------------------------------------------------------------------------------------
# patches of the link
# --------------------------------------------------------------------------------------------
def _face_centres(fe: QuadraticLinkFE, idx: np.ndarray) -> np.ndarray:
    return fe.mesh.nodes[fe.mesh.faces[idx, :3]].mean(1)


def ground_patch(fe: QuadraticLinkFE, link: Link, k: int, length: float | None = None):
    """Ground point k's patch: its grouser's tip faces (nf, 6) and the test of a point x
    (..., 3) being on it: nearer to point k than to its grouser's other two (its tributary
    part of the tip) and within length / 2 of it along z (``link.quadratic
    .ground_patch_length`` by default; the tributary part binds for length >= width / 2)."""
    g = link.geometry
    L = link.quadratic.ground_patch_length if length is None else length
    pts = ground_points(link)
    p = pts[k]
    same = pts[3 * (k // 3):3 * (k // 3) + 3]
    idx = fe.mesh.face_sets["grouser_tips"]
    c = _face_centres(fe, idx)
    faces = fe.mesh.faces[idx[np.abs(c[:, 0] - p[0]) < g.grouser_thickness / 2]]

    def inside(x):
        dz = np.abs(x[..., 2, None] - same[:, 2])  # (..., 3)
        return (np.argmin(dz, axis=-1) == k % 3) & (np.abs(x[..., 2] - p[2]) <= L / 2)
    return faces, inside


def rail_strip(fe: QuadraticLinkFE, link: Link, x: float, side: int,
               width: float | None = None):
    """A roller's strip on the top of rail ``side`` (+1: z > 0) at station x (m), ``width``
    along x (``link.quadratic.rail_strip_width`` by default): the rail's top faces (nf, 6)
    and the test of a point (..., 3) being on the strip."""
    w = link.quadratic.rail_strip_width if width is None else width
    idx = fe.mesh.face_sets["rail_tops"]
    c = _face_centres(fe, idx)
    faces = fe.mesh.faces[idx[np.sign(c[:, 2]) == side]]
    return faces, lambda X: np.abs(X[..., 0] - x) <= w / 2


def patch_loads(fe: QuadraticLinkFE, patch, F) -> np.ndarray:
    """Nodal forces (3n,) of the force F (3,) N uniform over ``patch`` (faces, inside)."""
    faces, inside = patch
    return patches.region_loads(fe.mesh.nodes, faces, F, inside)


def rail_side(rail: int) -> int:
    """The mesh side (sign of z) of the contact model's rail 0 (z < 0) or 1 (z > 0)."""
    return (-1, 1)[rail]


# --------------------------------------------------------------------------------------------
# the basis
# --------------------------------------------------------------------------------------------
def rail_stations(link: Link, spacing: float = STATION_SPACING) -> np.ndarray:
    """The basis stations (S,) m along the rail top, from end to end (the contact model's
    rail: x in [-pitch/2 - boss_half_size, +...]) at most ``spacing`` apart, and closer where
    the stress under a strip changes fast with its station: about the rail halves' offset
    step at x = 0 (at 0, +-w/2, +-w, +-3w/2, +-2w, w the strip's width: the strip's edges
    crossing the step) and at the rail's ends (+-(half - w/2), +-(half - w): the strip
    leaving the rail). Uniform stations within w/4 of one of those are dropped."""
    g, w = link.geometry, link.quadratic.rail_strip_width
    half = g.pitch / 2 + g.boss_half_size
    uniform = np.linspace(-half, half, int(np.ceil(2 * half / spacing)) + 1)
    f = np.array([0.0, w / 2, w, 1.5 * w, 2 * w, half - w / 2, half - w])
    features = np.unique(np.concatenate([f, -f]))
    features = features[np.abs(features) < half]
    keep = np.min(np.abs(uniform[:, None] - features[None]), 1) >= w / 4
    keep[[0, -1]] = True  # the ends
    return np.unique(np.concatenate([uniform[keep], features]))


def basis_angles(step_deg: float = ANGLE_STEP) -> np.ndarray:
    """The basis angles (A,) rad, a whole turn from -pi at ``step_deg`` (dividing 360)."""
    n = round(360.0 / step_deg)
    if abs(n * step_deg - 360.0) > 1e-9:
        raise ValueError(f"angle step {step_deg} degrees: must divide 360")
    return -np.pi + np.arange(n) * (2 * np.pi / n)


def bearing_columns(fe: QuadraticLinkFE, faces: np.ndarray, centre, angles: np.ndarray,
                    half_angle: float = 90.0, inward: bool = False) -> np.ndarray:
    """Nodal patterns (3n, A) of a unit in-plane force at each angle as a bearing pressure on
    ``faces`` about the axis through ``centre`` (:func:`patches.bearing_loads`)."""
    return np.column_stack([patches.bearing_loads(fe.mesh.nodes, faces, centre,
                                                  (np.cos(a), np.sin(a)), half_angle, inward)
                            for a in angles])


def bores(fe: QuadraticLinkFE, link: Link) -> dict[str, tuple]:
    """The sprocket's, the rear pin's and the front pin's bearing surfaces: label ->
    (faces (nf, 6), axis (2,), half angle of the pressure (deg), pressed from outside)."""
    g, m = link.geometry, fe.mesh
    return {"sprocket": (m.faces[m.face_sets["bushing_surface"]], (-g.pitch / 2, 0.0),
                         link.quadratic.tooth_half_angle, True),
            "rear": (rear_bore_faces(m), (-g.pitch / 2, 0.0), 90.0, False),
            "front": (m.faces[m.face_sets["front_bore"]], (g.pitch / 2, 0.0), 90.0, False)}


def patch_zone(fe: QuadraticLinkFE, link: Link, points: np.ndarray) -> np.ndarray:
    """True for the points (m, 3) within one patch width of a surface a moving contact patch
    can load: the grouser tips (the grouser's thickness), the rail tops (the strip's width),
    the bushing (the tooth's arc). The bores' bearing pressure is the pins' real load path:
    no zone. Their stress is the contact's own near field, not a result of this model."""
    from scipy.spatial import cKDTree

    g, q = link.geometry, link.quadratic
    arc = 2 * np.radians(q.tooth_half_angle) * g.bushing_radius
    out = np.zeros(len(points), bool)
    for name, d in (("grouser_tips", g.grouser_thickness), ("rail_tops", q.rail_strip_width),
                    ("bushing_surface", arc)):
        out |= cKDTree(fe.mesh.nodes[fe.mesh.node_sets[name]]).query(points)[0] < d
    return out


def centrifugal_fields(fe: QuadraticLinkFE, com: np.ndarray) -> np.ndarray:
    """The nine centrifugal patterns M (u_a e_b) (3n, 9), u from ``com`` (the coefficient
    of column 3a + b is delta_ab |w|^2 - w_a w_b)."""
    u = fe.mesh.nodes - com
    fields = np.zeros((u.size, 9))
    for a in range(3):
        for b in range(3):
            fields[b::3, 3 * a + b] = u[:, a]
    return fe.M @ fields


def wrenches(nodes: np.ndarray, loads: np.ndarray, com: np.ndarray) -> np.ndarray:
    """Each column's resultant force and moment about ``com`` (J, 6) of nodal patterns
    (3n, J)."""
    f = loads.T.reshape(loads.shape[1], -1, 3)
    return np.concatenate([f.sum(1), np.cross(nodes - com, f).sum(1)], 1)


@dataclass(frozen=True)
class PatchBasis:
    """The patch route's static basis on a filleted link: column names (J,), the slices of
    each group of columns ({"ground": 27, "rail0", "rail1": (S, 3) flattened, "sprocket",
    "rear", "front": A angles, "wrench.<set>": 6, "centrifugal": 9}), the stations (S,) m and
    angles (A,) rad, each column's wrench about ``com`` (J, 6) (body frame), the surface nodes
    (ns,) and their stresses per unit coefficient (J, ns, 6) Pa; optionally at ``points``
    (P, 3) m inside the link, their stresses (J, P, 6) Pa; with n elastic free-free modes:
    their circular frequencies omega (n,) rad/s, modal loads Phi^T f_j (n, J) (mass-normalised
    shapes) and stresses per unit modal coordinate (n, ns, 6) and (n, P, 6) Pa."""

    names: tuple
    slices: dict
    stations: np.ndarray
    angles: np.ndarray
    com: np.ndarray
    wrench: np.ndarray
    surface: np.ndarray
    stresses: np.ndarray
    points: np.ndarray | None = None
    point_stresses: np.ndarray | None = None
    omega: np.ndarray | None = None
    modal_loads: np.ndarray | None = None
    mode_stresses: np.ndarray | None = None
    mode_point_stresses: np.ndarray | None = None

    @property
    def n_modes(self) -> int:
        return 0 if self.omega is None else len(self.omega)

    @property
    def n_columns(self) -> int:
        return len(self.names)


def basis_loads(fe: QuadraticLinkFE, link: Link, com: np.ndarray, stations: np.ndarray,
                angles: np.ndarray) -> tuple[np.ndarray, tuple, dict]:
    """The basis' nodal patterns (3n, J), their names (J,) and the groups' slices."""
    cols, names, slices = [], [], {}

    def add(label, block, block_names):
        slices[label] = slice(len(names), len(names) + block.shape[1])
        cols.append(block)
        names.extend(block_names)
    E = np.eye(3)
    add("ground", np.column_stack([patch_loads(fe, ground_patch(fe, link, k), E[a])
                                   for k in range(9) for a in range(3)]),
        [f"ground.{k}.{ax}" for k in range(9) for ax in AXES])
    for r in range(2):
        add(f"rail{r}", np.column_stack([patch_loads(fe, rail_strip(fe, link, x, rail_side(r)),
                                                     E[a])
                                         for x in stations for a in range(3)]),
            [f"rail{r}.{j}.{ax}" for j in range(len(stations)) for ax in AXES])
    for label, (faces, centre, half, inward) in bores(fe, link).items():
        add(label, bearing_columns(fe, faces, centre, angles, half, inward),
            [f"{label}.{j}" for j in range(len(angles))])
    nodes = fe.mesh.nodes
    for label, node_set in WRENCH_SETS.items():
        add(f"wrench.{label}", set_wrench_loads(nodes, fe.mesh.node_sets[node_set], com),
            [f"wrench.{label}.{ax}" for ax in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")])
    add("centrifugal", centrifugal_fields(fe, com),
        [f"centrifugal.{a}{b}" for a in "xyz" for b in "xyz"])
    return np.hstack(cols), tuple(names), slices


def build_patch_basis(fe: QuadraticLinkFE, link: Link, com: np.ndarray,
                      solver: InertiaRelief | None = None,
                      station_spacing: float = STATION_SPACING,
                      angle_step: float = ANGLE_STEP,
                      points: np.ndarray | None = None, n_modes: int = 0) -> PatchBasis:
    """The :class:`PatchBasis` of ``fe`` with the moments about ``com`` (3,) m (the
    vehicle's link centre of mass, the records' reference point), with the stresses at
    ``points`` (P, 3) m if given (e.g. the named locations) and the first ``n_modes``
    elastic modes (0: none; the corrected route's dynamic part)."""
    com = np.asarray(com, float)
    stations, angles = rail_stations(link, station_spacing), basis_angles(angle_step)
    loads, names, slices = basis_loads(fe, link, com, stations, angles)
    U = (solver or InertiaRelief(fe)).solve(loads)
    surf, S = surface_stresses(fe, U)
    pts = None if points is None else np.asarray(points, float)
    at = None if pts is None else point_stresses(fe, pts, U)
    del U
    dyn = {}
    if n_modes:
        md = modes(fe, n_modes)
        shapes = md.shapes  # (3n, n) mass-normalised
        dyn = {"omega": md.omega, "modal_loads": shapes.T @ loads,
               "mode_stresses": surface_stresses(fe, shapes)[1],
               "mode_point_stresses": None if pts is None else point_stresses(fe, pts,
                                                                              shapes)}
    return PatchBasis(names, slices, stations, angles, com,
                      wrenches(fe.mesh.nodes, loads, com), surf, S, pts, at, **dyn)
