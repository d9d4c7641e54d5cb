"""Solid geometry with gmsh's OpenCASCADE kernel, meshed with quadratic tetrahedra.

The link of :class:`trackchain.params.LinkGeometry` as a CAD solid (docs/link-stress.md
section 20): the shoe plate, its grousers, the four rail halves with their bosses, the front
bores cut, the rear pin and its bushing bonded in (as in the paper mesh), and every re-entrant
(concave) edge rounded with a fillet of one radius. Its mesh is 10-node tetrahedra
(:mod:`trackchain.fe_link.tet10`) whose edge nodes sit on the curved faces. Also the small
solids the element is checked on (a box, a plate with a hole). gmsh lives only here.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass, field

import numpy as np

from trackchain.fe_link import tet10

QUADRATIC_REGIONS = ("plate", "grouser", "rail", "pin", "bushing")


@dataclass(frozen=True)
class TetMesh:
    """A tet10 mesh: nodes (n, 3) m, tets (ne, 10) gmsh order, region (ne,) index into
    ``regions``; boundary faces (nf, 6) with outward normals; named node sets (sorted node
    indices), face sets (indices into ``faces``) and picks (a node index)."""

    nodes: np.ndarray
    tets: np.ndarray
    region: np.ndarray
    regions: tuple[str, ...]
    faces: np.ndarray
    node_sets: dict[str, np.ndarray] = field(default_factory=dict)
    face_sets: dict[str, np.ndarray] = field(default_factory=dict)
    picks: dict[str, int] = field(default_factory=dict)

    @property
    def n_nodes(self) -> int:
        return len(self.nodes)

    @property
    def n_elements(self) -> int:
        return len(self.tets)

    def surface_nodes(self) -> np.ndarray:
        """Sorted indices of the nodes on the boundary (where fatigue cracks start)."""
        return np.unique(self.faces)


@contextlib.contextmanager
def _gmsh(name: str):
    import gmsh  # imported here: only meshing needs it
    gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.NumThreads", 1)  # 2 threads mesh differently per run
        gmsh.model.add(name)
        yield gmsh
    finally:
        gmsh.finalize()


def _mesh_tet10(gmsh, size: float, regions_of=None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mesh the synchronised model with tet10 of size at most ``size`` (m; finer where a
    background field asks); returns nodes (n, 3), tets (ne, 10) and the region of each tet
    (``regions_of(volume tag) -> int``, default 0)."""
    opt = gmsh.option.setNumber
    opt("Mesh.MeshSizeMax", size)
    opt("Mesh.MeshSizeMin", 0.0)
    opt("Mesh.MeshSizeFromCurvature", 0)
    opt("Mesh.ElementOrder", 2)
    opt("Mesh.SecondOrderLinear", 0)  # edge nodes on the curved faces
    opt("Mesh.Algorithm3D", 1)  # Delaunay
    opt("Mesh.Optimize", 1)
    opt("Mesh.HighOrderOptimize", 2)  # untangle curved elements (elastic + optimisation)
    gmsh.model.mesh.generate(3)
    tags, coords, _ = gmsh.model.mesh.getNodes()
    index = np.full(int(tags.max()) + 1, -1)
    index[tags.astype(np.int64)] = np.arange(len(tags))
    nodes = coords.reshape(-1, 3)
    cells, region = [], []
    for _, vtag in gmsh.model.getEntities(3):
        types, _, conn = gmsh.model.mesh.getElements(3, vtag)
        for t, c in zip(types, conn):
            if t != 11:
                raise RuntimeError(f"gmsh returned element type {t}, expected 11 (tet10)")
            c = index[c.astype(np.int64)].reshape(-1, 10)
            cells.append(c)
            region.append(np.full(len(c), 0 if regions_of is None else regions_of(vtag)))
    tets = np.concatenate(cells)
    used, tets = np.unique(tets, return_inverse=True)
    return nodes[used], tets.reshape(-1, 10), np.concatenate(region)


def _tet_mesh(nodes, tets, region, regions) -> TetMesh:
    faces, _ = tet10.boundary_faces(nodes, tets)
    return TetMesh(nodes, tets, region, tuple(regions), faces)


def box_tet_mesh(lengths: tuple[float, float, float], size: float) -> TetMesh:
    """Tet10 mesh of the box [0, lx] x [0, ly] x [0, lz] (tests, checks), m."""
    with _gmsh("box") as gmsh:
        gmsh.model.occ.addBox(0, 0, 0, *lengths)
        gmsh.model.occ.synchronize()
        nodes, tets, region = _mesh_tet10(gmsh, size)
    return _tet_mesh(nodes, tets, region, ("box",))


def plate_with_hole_mesh(half_width: float, half_length: float, radius: float,
                         thickness: float, size: float, hole_size: float) -> TetMesh:
    """A quarter of a plate with a central hole (tests: the stress concentration), m: the
    solid x in [0, half_length], y in [0, half_width], z in [0, thickness] less the cylinder
    of ``radius`` about the z axis; elements of ``size``, ``hole_size`` on the hole."""
    with _gmsh("plate_with_hole") as gmsh:
        occ = gmsh.model.occ
        box = occ.addBox(0, 0, 0, half_length, half_width, thickness)
        hole = occ.addCylinder(0, 0, 0, 0, 0, thickness, radius)
        occ.cut([(3, box)], [(3, hole)])
        occ.synchronize()
        f = gmsh.model.mesh.field
        d = f.add("Distance")
        curved = [t for _, t in gmsh.model.getEntities(2) if gmsh.model.getType(2, t) != "Plane"]
        f.setNumbers(d, "SurfacesList", curved)
        th = f.add("Threshold")
        f.setNumber(th, "InField", d)
        for k, v in (("SizeMin", hole_size), ("SizeMax", size), ("DistMin", 0.0),
                     ("DistMax", 2 * radius)):
            f.setNumber(th, k, v)
        f.setAsBackgroundMesh(th)
        gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
        nodes, tets, region = _mesh_tet10(gmsh, size)
    return _tet_mesh(nodes, tets, region, ("plate",))


# --------------------------------------------------------------------------------------------
# the link
# --------------------------------------------------------------------------------------------
def _rail_boxes(g) -> list[tuple[float, ...]]:
    """(x0, y0, z0, dx, dy, dz) of the four rail halves (with their bosses), m."""
    a, p2 = g.boss_half_size, g.pitch / 2
    out = []
    for side in (-1, 1):
        for x0, shift in ((-(p2 + a), g.rail_offset), (0.0, 0.0)):
            c = side * (g.rail_center_z + shift)
            out.append((x0, g.plate_top, c - g.rail_width / 2, p2 + a,
                        g.rail_top - g.plate_top, g.rail_width))
    return out


def _concave_curves(gmsh, vtag: int, probe: float, keep=None) -> list[int]:
    """The curves of volume ``vtag`` (those whose midpoint passes ``keep``, default all)
    along which the solid is re-entrant: of 16 points on a circle of radius ``probe`` (m)
    about the curve's midpoint, normal to it, more than 10 lie inside (a 90 degree
    re-entrant edge has 12, a convex one 4, a tangent fillet boundary 8)."""
    model = gmsh.model
    curves = sorted({abs(c) for _, s in model.getBoundary([(3, vtag)], combined=False,
                                                          oriented=False)
                     for _, c in model.getBoundary([(2, s)], combined=False, oriented=False)})
    ang = np.linspace(0, 2 * np.pi, 16, endpoint=False) + np.pi / 16
    out = []
    for c in curves:
        x = _midpoint(gmsh, c)
        if keep is not None and not keep(x):
            continue
        lo, hi = model.getParametrizationBounds(1, c)
        t = np.asarray(model.getDerivative(1, c, [0.5 * (lo[0] + hi[0])]))
        t /= np.linalg.norm(t)
        e1 = np.cross(t, [1.0, 0, 0] if abs(t[0]) < 0.9 else [0, 1.0, 0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(t, e1)
        pts = x + probe * (np.cos(ang)[:, None] * e1 + np.sin(ang)[:, None] * e2)
        if model.isInside(3, vtag, list(pts.ravel())) > 10:
            out.append(c)
    return out


def _midpoint(gmsh, ctag: int) -> np.ndarray:
    lo, hi = gmsh.model.getParametrizationBounds(1, ctag)
    return np.asarray(gmsh.model.getValue(1, ctag, [0.5 * (lo[0] + hi[0])]))


def _fillet_groups(g):
    """The re-entrant edges in the order they are rounded (OpenCASCADE rounds each group
    alone but not all at once: the rail-to-plate edges along x and those under the bosses at
    the plate's ends meet at vertices of mixed convexity). Each is (name, predicate on an
    edge's midpoint)."""
    tol, half = 1e-6, g.plate_length / 2
    return (("grouser_to_plate", lambda p: abs(p[1] - g.plate_bottom) < tol),
            ("rail_step", lambda p: abs(p[0]) < tol and p[1] > g.plate_top + tol),
            ("bushing_to_rail", lambda p: abs(p[1]) < tol),
            ("boss_to_plate_end", lambda p: abs(p[1] - g.plate_top) < tol
             and abs(abs(p[0]) - half) < tol),
            ("rail_to_plate", lambda p: abs(p[1] - g.plate_top) < tol
             and abs(abs(p[0]) - half) > tol))


def _curve_points(gmsh, ctag: int, n: int = 9) -> np.ndarray:
    """n points (n, 3) along curve ``ctag``, m."""
    lo, hi = gmsh.model.getParametrizationBounds(1, ctag)
    s = np.linspace(lo[0], hi[0], n)
    return np.asarray(gmsh.model.getValue(1, ctag, list(s))).reshape(n, 3)


def _link_body(gmsh, g, fillet_radius: float) -> tuple[int, list[np.ndarray]]:
    """The link less its pin, as one OCC volume with rounded re-entrant edges: its tag, and
    points along each re-entrant edge left sharp (a list of (9, 3) arrays, m): with a radius,
    the short edges at the plate's ends where the plate's end face meets a rail's side under
    the overhanging boss (2 r long; OpenCASCADE does not round the three-face corner)."""
    occ = gmsh.model.occ
    parts = [(3, occ.addBox(-g.plate_length / 2, g.plate_bottom, -g.width / 2, g.plate_length,
                            g.plate_thickness, g.width))]
    for xg in g.grouser_x:
        parts.append((3, occ.addBox(xg - g.grouser_thickness / 2, g.grouser_tip, -g.width / 2,
                                    g.grouser_thickness, g.grouser_height, g.width)))
    parts += [(3, occ.addBox(*b)) for b in _rail_boxes(g)]
    z_in = g.rail_center_z + g.rail_offset - g.rail_width / 2
    parts.append((3, occ.addCylinder(-g.pitch / 2, 0, -z_in, 0, 0, 2 * z_in, g.bushing_radius)))
    out, _ = occ.fuse(parts[:1], parts[1:])
    occ.synchronize()
    body = out[0][1]
    if fillet_radius > 0:
        for _name, on in _fillet_groups(g):
            curves = _concave_curves(gmsh, body, 0.05 * fillet_radius, keep=on)
            body = occ.fillet([body], curves, [fillet_radius])[0][1]
            occ.synchronize()
    left = [_curve_points(gmsh, c) for c in _concave_curves(gmsh, body, 0.05 * max(
        fillet_radius, 1e-3))]
    front = occ.addCylinder(g.pitch / 2, 0, -g.width / 2, 0, 0, g.width, g.front_bore_radius)
    return occ.cut([(3, body)], [(3, front)])[0][0][1], left


def _refine_near(gmsh, surfaces: list[int], size: float, far_size: float, distance: float,
                 balls: np.ndarray | None = None):
    """Background size: ``size`` on ``surfaces`` and within ``distance`` of the points
    ``balls`` (k, 3), growing linearly to ``far_size`` at ``distance`` (m) from them."""
    f = gmsh.model.mesh.field
    d = f.add("Distance")
    f.setNumbers(d, "SurfacesList", surfaces)
    f.setNumber(d, "Sampling", 40)
    th = f.add("Threshold")
    f.setNumber(th, "InField", d)
    for k, v in (("SizeMin", size), ("SizeMax", far_size), ("DistMin", 0.0),
                 ("DistMax", distance)):
        f.setNumber(th, k, v)
    fields = [th]
    for c in (balls if balls is not None else []):
        b = f.add("Ball")
        for k, v in (("XCenter", c[0]), ("YCenter", c[1]), ("ZCenter", c[2]),
                     ("Radius", distance), ("Thickness", distance), ("VIn", size),
                     ("VOut", far_size)):
            f.setNumber(b, k, float(v))
        fields.append(b)
    m = f.add("Min")
    f.setNumbers(m, "FieldsList", fields)
    f.setAsBackgroundMesh(m)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)


def _stress_raisers(gmsh, g) -> list[int]:
    """The curved faces where links crack: the fillets, the bores and the bushing; not the
    pin's bonded interface with its bushing (inside the solid, |z| < the rails' inner face)."""
    z_in = g.rail_center_z + g.rail_offset - g.rail_width / 2
    out = []
    for _, t in gmsh.model.getEntities(2):
        if gmsh.model.getType(2, t) == "Plane":
            continue
        x0, y0, z0, x1, y1, z1 = gmsh.model.occ.getBoundingBox(2, t)
        inner = (abs(x1 - x0 - 2 * g.rear_bore_radius) < 1e-4 and max(abs(z0), abs(z1))
                 <= z_in + 1e-4)
        if not inner:
            out.append(t)
    return out


def link_tet_mesh(g, fillet_radius: float, element_size: float, surface_size: float,
                  refine_at: np.ndarray | None = None):
    """Tet10 mesh of the filleted link ``g`` (a :class:`LinkGeometry`): elements of
    ``element_size`` (m) in the bulk and ``surface_size`` on the fillets, the bores and the
    bushing (where links crack) and about the points ``refine_at`` (k, 3) m (the named
    locations), graded over 3 surface sizes. Returns the nodes (n, 3), tets
    (ne, 10), the region of each tet (index into QUADRATIC_REGIONS) and the points along the
    re-entrant edges left sharp (see :func:`_link_body`)."""
    z_out = g.rail_center_z + g.rail_offset + g.rail_width / 2
    with _gmsh("link") as gmsh:
        occ = gmsh.model.occ
        body, sharp = _link_body(gmsh, g, fillet_radius)
        pin = occ.addCylinder(-g.pitch / 2, 0, -z_out, 0, 0, 2 * z_out, g.rear_bore_radius)
        out, _ = occ.fragment([(3, body)], [(3, pin)])
        occ.synchronize()
        pin_vol = [t for _, t in out if abs(occ.getMass(3, t) - np.pi * g.rear_bore_radius ** 2
                                            * 2 * z_out) < 1e-3 * occ.getMass(3, t)]
        _refine_near(gmsh, _stress_raisers(gmsh, g), surface_size, element_size,
                     3 * surface_size, refine_at)
        nodes, tets, is_pin = _mesh_tet10(gmsh, element_size,
                                          regions_of=lambda v: int(v in pin_vol))
    region = _classify(g, nodes[tets[:, :4]].mean(1), is_pin.astype(bool))
    return nodes, tets, region, sharp


def _classify(g, c: np.ndarray, is_pin: np.ndarray) -> np.ndarray:
    """Region index (into QUADRATIC_REGIONS) of tets with centres c (ne, 3), m."""
    x, y, z = c.T
    out = np.full(len(c), QUADRATIC_REGIONS.index("rail"))
    out[y < g.plate_top] = QUADRATIC_REGIONS.index("plate")
    out[y < g.plate_bottom] = QUADRATIC_REGIONS.index("grouser")
    z_in = g.rail_center_z + g.rail_offset - g.rail_width / 2
    bush = (np.hypot(x + g.pitch / 2, y) < g.bushing_radius) & (np.abs(z) < z_in)
    out[bush] = QUADRATIC_REGIONS.index("bushing")
    out[is_pin] = QUADRATIC_REGIONS.index("pin")
    return out
