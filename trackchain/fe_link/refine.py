"""Uniform refinement of hex8 meshes on the parent geometry (for h-convergence studies).

:func:`subdivide` splits every hex8 into eight by the midpoints of its edges, faces and body
*in the parent's trilinear map*: an edge midpoint is the mean of the edge's two nodes, a face
centre the mean of its four nodes, the body centre the mean of the eight. Each child is the
restriction of the parent's trilinear map to one octant of [-1, 1]^3, so the refined mesh
describes exactly the same solid (faceted bores stay faceted: the new bore nodes lie on the
chords, not on the circle), with det J_child = det J_parent / 8 at corresponding points and the
same orientation.

Node numbering: the parent's nodes keep their indices, then come the edge nodes, the face nodes
and the body nodes. New nodes are shared between neighbours through the *topological* keys of
the parent entity (the sorted node indices of the edge or face), never through coordinates.
Children are numbered parent-major: child ``8 * e + c`` of parent ``e``, with
``c = a + 2 b + 4 d`` for the octant (a, b, d) in {0, 1}^3 along the parent's xi, eta, zeta.

:func:`prolongation` is the exact interpolation from a mesh to its subdivision; the
h-convergence study of the link lives in :mod:`trackchain.fe_link.convergence`.
"""

from __future__ import annotations

from itertools import product

import numpy as np
import scipy.sparse as sp

from trackchain.fe_link.hex8 import NODES_XI
from trackchain.fe_link.mesh import Mesh

POINT_SETS = ("ground_points",)  # node sets of isolated points: kept as the original nodes


def _lattice() -> tuple[list[list[int]], np.ndarray]:
    """The 27 points of the 3x3x3 lattice of a parent in natural coordinates.

    Returns, for lattice point (i, j, k) (index 9 i + 3 j + k, xi = i - 1 etc.), the parent
    corners of the entity it is the centre of (1: corner, 2: edge, 4: face, 8: body), and the
    children's connectivity (8, 8) as lattice indices in the hex8 natural order.
    """
    corners = []
    for p in product((-1, 0, 1), repeat=3):
        fixed = [d for d in range(3) if p[d] != 0]
        corners.append([a for a in range(8) if all(NODES_XI[a, d] == p[d] for d in fixed)])
    s = ((NODES_XI + 1) // 2).astype(int)  # (8, 3) corner offsets 0|1
    children = np.empty((8, 8), dtype=int)
    for c in range(8):
        o = np.array([c & 1, (c >> 1) & 1, (c >> 2) & 1])
        q = o + s
        children[c] = 9 * q[:, 0] + 3 * q[:, 1] + q[:, 2]
    return corners, children


_CORNERS, _CHILDREN = _lattice()


def _split(mesh: Mesh) -> tuple[np.ndarray, list[np.ndarray]]:
    """Global node (ne, 27) of each lattice point of each parent, and the parent-node keys
    (n_new, m) of the new nodes, per kind (edges m = 2, faces 4, bodies 8), in numbering
    order (new node ``n_nodes + i`` is row i of the keys concatenated kind after kind)."""
    hexes = np.asarray(mesh.hexes)
    ne = len(hexes)
    gid = np.empty((ne, 27), dtype=np.int64)
    keys_out = []
    offset = mesh.n_nodes
    for m in (1, 2, 4, 8):
        pts = [p for p in range(27) if len(_CORNERS[p]) == m]
        if m == 1:
            gid[:, pts] = hexes[:, [_CORNERS[p][0] for p in pts]]
            continue
        keys = np.sort(hexes[:, np.array([_CORNERS[p] for p in pts])], axis=2)  # (ne, np, m)
        flat = keys.reshape(-1, m)
        if m == 8:  # one body per element: nothing to share
            uniq, inv = flat, np.arange(len(flat))
        else:  # shared by the neighbours through the sorted parent nodes, not coordinates
            uniq, inv = np.unique(flat, axis=0, return_inverse=True)
        gid[:, pts] = offset + inv.reshape(ne, len(pts))
        keys_out.append(uniq)
        offset += len(uniq)
    return gid, keys_out


def _refine_once(mesh: Mesh, point_sets: tuple[str, ...],
                 pick_points: dict[str, np.ndarray] | None = None) -> Mesh:
    nodes = np.asarray(mesh.nodes, dtype=float)
    hexes = np.asarray(mesh.hexes)
    ne, n0 = len(hexes), len(nodes)
    gid, new_keys = _split(mesh)
    children = gid[:, _CHILDREN].reshape(8 * ne, 8)
    all_nodes = np.concatenate([nodes] + [nodes[k].mean(axis=1) for k in new_keys])

    sets = {}
    starts = n0 + np.cumsum([0] + [len(k) for k in new_keys[:-1]])
    for name, members in mesh.node_sets.items():
        members = np.asarray(members)
        if name in point_sets:
            sets[name] = members.copy()
            continue
        mask = np.zeros(n0, dtype=bool)
        mask[members] = True
        added = [s + np.nonzero(mask[k].all(axis=1))[0] for s, k in zip(starts, new_keys)]
        sets[name] = np.sort(np.concatenate([members] + added))

    picks = {}
    for name, idx in mesh.picks.items():
        if name.startswith("element_"):
            target = mesh.nodes[hexes[idx]].mean(axis=0) if pick_points is None else \
                pick_points[name]
            child_c = all_nodes[children[8 * idx:8 * idx + 8]].mean(axis=1)
            d = np.linalg.norm(child_c - target, axis=1)
            # nearest child centroid; ties (a regular parent about its own centre: all eight
            # equidistant) go to the lowest child number, deterministically
            c = int(np.nonzero(d <= d.min() * (1 + 1e-9))[0][0])
            picks[name] = 8 * int(idx) + c
        else:
            picks[name] = int(idx)
    region = np.repeat(np.asarray(mesh.region), 8)
    return Mesh(all_nodes, children, region, sets, picks)


def prolongation(mesh: Mesh) -> sp.csr_matrix:
    """Node interpolation P (n_fine, n_nodes) from ``mesh`` onto ``subdivide(mesh, 1)``.

    The trilinear field of ``mesh`` with nodal values u takes the values P @ u at the refined
    mesh's nodes (weights 1 for the kept nodes, 1/2, 1/4, 1/8 for edge, face and body nodes),
    so it is exact: the coarse displacement space is contained in the fine one.
    """
    n0 = mesh.n_nodes
    _, keys = _split(mesh)
    rows = [np.arange(n0)]
    cols = [np.arange(n0)]
    vals = [np.ones(n0)]
    start = n0
    for k in keys:
        m = k.shape[1]
        rows.append(np.repeat(np.arange(start, start + len(k)), m))
        cols.append(k.ravel())
        vals.append(np.full(k.size, 1.0 / m))
        start += len(k)
    return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                         shape=(start, n0))


def subdivide(mesh: Mesh, levels: int = 1, point_sets: tuple[str, ...] = POINT_SETS) -> Mesh:
    """``mesh`` refined ``levels`` times, each hex8 split into 8 on the parent's trilinear map.

    The refined mesh has 8**levels times the elements and the same geometry, volume and mass
    properties. Element regions are inherited by the children.

    Node sets: the parent's members stay members (same indices); a new node joins a set when
    every parent node of the edge, face or body it was created on is in the set. For surface
    sets (bores, rail tops, grouser tips) that adds the new nodes on the set's faces and
    edges; for volume sets (shoe plate) those inside it. Sets named in ``point_sets`` (isolated
    points such as ``ground_points``) stay the same original nodes, in their original order.

    Picks: a node pick keeps its node (original nodes keep their indices). An element pick
    (the paper's element-centre stress) moves, level by level, to the child of the picked
    element whose centroid is nearest the *original* element's centroid. All eight children
    touch that point (it is the parent's body node); among equidistant ones (a regular
    parent) the lowest child number is taken, and on later levels the child at that corner.
    So the refined pick is one of the 8 elements around the original element's centre, and
    the original centroid is one of its nodes.
    """
    if not (isinstance(levels, (int, np.integer)) and not isinstance(levels, bool)
            and levels >= 0):
        raise ValueError(f"levels = {levels!r}: must be an integer >= 0")
    points = {name: mesh.nodes[mesh.hexes[idx]].mean(axis=0)
              for name, idx in mesh.picks.items() if name.startswith("element_")}
    for _ in range(levels):
        mesh = _refine_once(mesh, point_sets, points)
    return mesh
