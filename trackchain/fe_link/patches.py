"""Contact loads as surface tractions over patches of physical size, on a tet10 mesh.

A contact force acts where the contact model says it does, as a pressure over a patch
(docs/link-stress.md section 20): the consistent nodal forces of a traction field t(x) over
the mesh's boundary faces are f_a = int N_a t dA (6-node faces, degree-6 quadrature), so a
patch load's resultant and moment are those of the traction exactly. Free of Exudyn and gmsh.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from trackchain.fe_link import tet10

Traction = Callable[[np.ndarray, np.ndarray], np.ndarray]


def face_loads(nodes: np.ndarray, faces: np.ndarray, traction: Traction,
               degree: int = 6) -> np.ndarray:
    """Consistent nodal forces (3n,), N, of the traction ``traction(x, n)`` (nf, ng, 3) N/m^2
    at the faces' quadrature points x (nf, ng, 3) m with unit outward normals n (nf, ng, 3),
    over the boundary faces ``faces`` (nf, 6) of a mesh with nodes (n, 3)."""
    x, ndA, N = tet10.face_quadrature(nodes[faces], degree)
    dA = np.linalg.norm(ndA, axis=2)
    t = traction(x, ndA / dA[..., None])
    fa = np.einsum("ga,fgi,fg->fai", N, t, dA)  # (nf, 6, 3)
    f = np.zeros((len(nodes), 3))
    np.add.at(f, faces, fa)
    return f.ravel()


def region_loads(nodes: np.ndarray, faces: np.ndarray, F: np.ndarray, inside) -> np.ndarray:
    """Nodal forces (3n,) of the force F (3,) N as a uniform traction over the part of
    ``faces`` where ``inside(x)`` (bool at points (nf, ng, 3)) holds, resolved by the faces'
    quadrature points (a patch narrower than a face loads the points inside it), scaled so
    that the resultant is F exactly."""
    F = np.asarray(F, float)

    def shape(x, n):
        return np.broadcast_to(inside(x)[..., None].astype(float), x.shape)
    unit = face_loads(nodes, faces, shape)  # a traction of 1 N/m^2 in x, y and z
    carried = unit.reshape(-1, 3).sum(0)
    if np.any(carried <= 0):
        raise ValueError("a load patch that no quadrature point falls in")
    return (unit.reshape(-1, 3) * (F / carried)).ravel()


def bearing_loads(nodes: np.ndarray, faces: np.ndarray, axis_xy: np.ndarray, F: np.ndarray,
                  half_angle_deg: float = 90.0, inward: bool = False) -> np.ndarray:
    """Nodal forces (3n,) of the in-plane force F (x, y; N) as a bearing pressure on the
    cylindrical faces about the z-parallel axis through ``axis_xy`` (2,) m:
    p = p0 cos(90 deg * theta / half_angle) for theta < half_angle, theta the angle between
    the face's radial direction (pressed from inside, a bore: +r; from outside, the bushing
    under a tooth: -r) and F; normal to the face; p0 so that the resultant along F is |F|.
    With the default 90 degrees it is the classical cosine law of a pin in a lug."""
    F = np.asarray(F, float)[:2]
    mag = np.linalg.norm(F)
    if mag == 0:
        return np.zeros(nodes.size)
    d = np.append(F / mag, 0.0)
    theta0 = np.radians(half_angle_deg)
    sign = -1.0 if inward else 1.0

    def traction(x, n):
        r = x.copy()
        r[..., :2] -= axis_xy
        r[..., 2] = 0.0
        r *= sign / np.linalg.norm(r, axis=-1, keepdims=True)
        theta = np.arccos(np.clip(r @ d, -1.0, 1.0))
        p = np.where(theta < theta0, np.cos(0.5 * np.pi * theta / theta0), 0.0)
        return p[..., None] * r
    f = face_loads(nodes, faces, traction)
    along = f.reshape(-1, 3).sum(0) @ d
    if along <= 0:
        raise ValueError("the bearing patch carries no load along F (faces on the wrong side)")
    return f * (mag / along)
