"""Where each contact load acts on a link, at every step: the record the patch route takes
(docs/link-stress.md section 21), free of Exudyn.

The contact model evaluates each grouser point's force and each wheel's contact on a rail at
its own station (:class:`trackchain.model.contact.states.ContactForces`: ``ground_points``,
``rail_contacts``). A run keeps them for every link at every step in the link frame
(results.h5's ``every_step_patches/``, 37 numbers a link and step, single precision):

- ``ground.<k>.F<x|y|z>``, k = 0..8: grouser point k's force, N (points in the order of
  :func:`trackchain.fe_link.mesh.ground_point_targets`: grouser by grouser, z = 0, +-);
- ``rail<r>.x``, ``rail<r>.spread``, ``rail<r>.F<x|y|z>``, r = 0 (z < 0), 1 (z > 0): the
  normal-force-weighted station of the wheel contacts on rail r (m, link frame; 0 without
  contact), their spread about it (the weighted standard deviation, m: 0 for one contact;
  two wheels on one rail at once have a spread of half their distance) and their summed
  force (idler, rollers and carrier; not the side stops), N.

The sprocket tooth's contact angle and the pins' force directions need no record of their
own: the tooth's normal passes through the bushing's centre, the rear pin's axis (its force
in ``every_step_loads/``' sprocket set is the tooth's), and the pins' forces are the bores'
sets' forces.
"""

from __future__ import annotations

import numpy as np

from trackchain.io.schema import N_GROUND_POINTS, PATCH_NAMES, RAIL_FIELDS

PATCH_DTYPE = np.float32
__all__ = ["PATCH_DTYPE", "PATCH_NAMES", "ground_point_forces", "patch_record",
           "rail_contacts"]


def patch_record(A: np.ndarray, ground_points: np.ndarray | None,
                 rail_contacts: np.ndarray | None, out: np.ndarray) -> None:
    """One step's record into out (L, 37) (PATCH_NAMES) from the links' rotations A
    (L, 3, 3) body -> global and the contact evaluation's ground_points (L, 9, 3) and
    rail_contacts (L, 2, 6) (global forces; None: no contact evaluated, zeros)."""
    out[:] = 0.0
    if ground_points is None:
        return
    ng = 3 * N_GROUND_POINTS
    out[:, :ng] = np.einsum("lji,lpj->lpi", A, ground_points).reshape(len(A), ng)
    fn, fnx, fnxx = (rail_contacts[..., c] for c in range(3))
    on = fn > 0
    x = np.divide(fnx, fn, out=np.zeros_like(fn), where=on)
    var = np.divide(fnxx, fn, out=np.zeros_like(fn), where=on) - x * x
    rail = out[:, ng:].reshape(len(A), 2, len(RAIL_FIELDS))
    rail[..., 0] = x
    rail[..., 1] = np.sqrt(np.maximum(var, 0.0))
    rail[..., 2:] = np.einsum("lji,lrj->lri", A, rail_contacts[..., 3:])


def ground_point_forces(values: np.ndarray) -> np.ndarray:
    """The grouser points' forces (..., 9, 3) N, link frame, of records (..., 37)."""
    return values[..., :3 * N_GROUND_POINTS].reshape(values.shape[:-1] + (N_GROUND_POINTS, 3))


def rail_contacts(values: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Station x (..., 2) m, spread (..., 2) m and force (..., 2, 3) N (link frame) of the
    rails' wheel contacts in records (..., 37)."""
    r = values[..., 3 * N_GROUND_POINTS:].reshape(values.shape[:-1] + (2, len(RAIL_FIELDS)))
    return r[..., 0], r[..., 1], r[..., 2:]
