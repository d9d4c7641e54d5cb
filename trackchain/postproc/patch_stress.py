"""The patch route: a link's quasi-static stress on the filleted tet10 link with every contact
load where it acts (docs/link-stress.md section 21), free of Exudyn.

A step's loads (the compact components of ``every_step_loads/`` and the contact points of
``every_step_patches/``) become coefficients of the static basis
(:class:`trackchain.fe_link.patch_basis.PatchBasis`): the nine ground points' forces as they
are; each rail's wheel force at its station as hat-function weights on the two nearest basis
stations; the sprocket's, rear pin's and front pin's in-plane forces at their angles as hat
weights on the two nearest basis angles, times the force's magnitude; each set's wrench
columns take the set's recorded wrench minus what its patch columns carry (the remainder:
side stops, the pins' moments and axial forces, the interpolated and patch moments'
differences); the centrifugal coefficients from the angular velocity. sigma_qs(t) =
c(t) @ S, as the corrected route's quasi-static part (:mod:`trackchain.postproc.link_stress`).

:func:`direct_loads` builds one instant's nodal loads without interpolation (the strip at its
own station, the bearing pressure at its own angle): the check of the interpolation.
"""

from __future__ import annotations

import numpy as np

from trackchain.fe_link import patch_basis as pb
from trackchain.fe_link import patches
from trackchain.fe_link.link import extended_damping_ratios
from trackchain.fe_link.loads import set_wrench_loads
from trackchain.fe_link.quadratic_link import QuadraticLinkFE
from trackchain.fe_link.quasi_static import LOAD_SETS, StaticBasis, compact_component_names
from trackchain.params import Link
from trackchain.postproc import link_stress as ls
from trackchain.postproc.every_link import centrifugal_coefficients
from trackchain.postproc.patch_loads import ground_point_forces, rail_contacts

COMPACT = compact_component_names()
SET_COLUMNS = {"ground": ("ground",), "rails": ("rail0", "rail1"), "sprocket": ("sprocket",),
               "rear": ("rear",), "front": ("front",)}
BEARINGS = pb.BEARING_GROUPS


def _set(compact: np.ndarray, label: str) -> np.ndarray:
    """The set ``label``'s body-frame wrench (..., 6) of compact components (..., 33)."""
    j = COMPACT.index(f"{label}.Fx")
    return compact[..., j:j + 6]


def hat_weights(x: np.ndarray, nodes: np.ndarray) -> np.ndarray:
    """Linear-interpolation weights (n, S) of points x (n,) on rising nodes (S,) (clamped to
    the end nodes): two neighbours' weights, summing to 1."""
    x = np.clip(np.asarray(x, float), nodes[0], nodes[-1])
    j = np.clip(np.searchsorted(nodes, x, side="right") - 1, 0, len(nodes) - 2)
    t = (x - nodes[j]) / (nodes[j + 1] - nodes[j])
    w = np.zeros((len(x), len(nodes)))
    rows = np.arange(len(x))
    w[rows, j] = 1 - t
    w[rows, j + 1] += t
    return w


def periodic_hat_weights(theta: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Hat weights (n, A) of angles theta (n,) rad on the equally spaced whole-turn basis
    angles (A,) (:func:`trackchain.fe_link.patch_basis.basis_angles`)."""
    step = 2 * np.pi / len(angles)
    s = np.mod(np.asarray(theta, float) - angles[0], 2 * np.pi) / step
    j = np.floor(s).astype(int) % len(angles)
    t = s - np.floor(s)
    w = np.zeros((len(s), len(angles)))
    rows = np.arange(len(s))
    w[rows, j] = 1 - t
    w[rows, (j + 1) % len(angles)] += t
    return w


def coefficients(basis: pb.PatchBasis, compact: np.ndarray, values: np.ndarray) -> np.ndarray:
    """The basis coefficients c (n_t, J) of one link's compact components (n_t, 33) and
    contact values (n_t, 37) (``every_step_patches/``)."""
    n_t = len(compact)
    c = np.zeros((n_t, basis.n_columns))
    sl = basis.slices
    c[:, sl["ground"]] = ground_point_forces(values).reshape(n_t, -1)
    x, _, F = rail_contacts(values)
    for r in range(2):
        w = hat_weights(x[:, r], basis.stations)  # (n_t, S)
        c[:, sl[f"rail{r}"]] = (w[:, :, None] * F[:, r, None, :]).reshape(n_t, -1)
    for label in BEARINGS:
        f = _set(compact, label)[:, :2]
        c[:, sl[label]] = periodic_hat_weights(np.arctan2(f[:, 1], f[:, 0]), basis.angles) * (
            np.hypot(f[:, 0], f[:, 1])[:, None])
    for label, groups in SET_COLUMNS.items():
        carried = sum(c[:, sl[g]] @ basis.wrench[sl[g]] for g in groups)
        c[:, sl[f"wrench.{label}"]] = _set(compact, label) - carried
    c[:, sl["centrifugal"]] = centrifugal_coefficients(compact[:, -3:])
    return c


def direct_loads(fe: QuadraticLinkFE, link: Link, com: np.ndarray, compact: np.ndarray,
                 values: np.ndarray) -> np.ndarray:
    """One instant's nodal loads (3n,) N without interpolation: the ground patches with
    their points' forces, each rail's strip at its own station, the tooth's arc and the
    bores' bearing pressure at their own angles, the sets' remainders spread as the basis'
    wrench columns, the centrifugal field; ``compact`` (33,), ``values`` (37,)."""
    com = np.asarray(com, float)
    nodes = fe.mesh.nodes
    groups: dict[str, np.ndarray] = {}
    G = ground_point_forces(values)
    groups["ground"] = sum(pb.patch_loads(fe, pb.ground_patch(fe, link, k), G[k])
                           for k in range(len(G)))
    x, _, F = rail_contacts(values)
    end = pb.rail_stations(link)[-1]
    groups["rails"] = np.zeros(nodes.size)
    for r in range(2):
        if np.any(F[r]):
            strip = pb.rail_strip(fe, link, float(np.clip(x[r], -end, end)), pb.rail_side(r))
            groups["rails"] += pb.patch_loads(fe, strip, F[r])
    for label, (faces, centre, half, inward) in pb.bores(fe, link).items():
        f = _set(compact, label)[:2]
        groups[label] = (patches.bearing_loads(nodes, faces, centre, f, half, inward)
                         if np.any(f) else np.zeros(nodes.size))
    total = np.zeros(nodes.size)
    for label, node_set in pb.WRENCH_SETS.items():
        patch = groups[label]
        rest = _set(compact, label) - pb.wrenches(nodes, patch[:, None], com)[0]
        total += patch + set_wrench_loads(nodes, fe.mesh.node_sets[node_set], com) @ rest
    w = compact[-3:]
    return total + pb.centrifugal_fields(fe, com) @ centrifugal_coefficients(w)


def link_series(rec, link: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Link ``link``'s every-step time (n_t,) s, compact components (n_t, 33) and contact
    values (n_t, 37) of a run record with ``every_step_loads/`` and ``every_step_patches/``."""
    loads, pt = rec.every_step_loads, rec.every_step_patches
    if loads is None or pt is None:
        raise ValueError("the patch route needs every_step_loads/ and every_step_patches/ "
                         "(a run of 2026-12-22 or later)")
    numbers = [int(k) for k in loads.link_number]
    if link not in numbers:
        raise ValueError(f"link {link}: not a link of the run (links {numbers[0]} ... "
                         f"{numbers[-1]})")
    i, j = numbers.index(link), [int(k) for k in pt.link_number].index(link)
    return (np.asarray(loads.time), np.asarray(loads.components[i]).T,
            np.asarray(pt.values[j], float).T)


def surface_von_mises(basis: pb.PatchBasis, c: np.ndarray, chunk: int = 512,
                      dtype=np.float32, mask: np.ndarray | None = None
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Over a history of coefficients c (n_t, J): each surface node's peak von Mises (ns,)
    Pa, the step of that peak (ns,) and each step's largest von Mises over the surface
    nodes ``mask`` (bool (ns,), default all) (n_t,) Pa, ``chunk`` steps at a time in
    ``dtype``."""
    from trackchain.fe_link.stress import von_mises

    J, ns, _ = basis.stresses.shape
    S = basis.stresses.reshape(J, -1).astype(dtype)
    peak, at = np.zeros(ns), np.zeros(ns, int)
    step_max = np.zeros(len(c))
    for i in range(0, len(c), chunk):
        vm = von_mises((c[i:i + chunk].astype(dtype) @ S).reshape(-1, ns, 6))
        k = vm.argmax(0)
        v = vm[k, np.arange(ns)]
        better = v > peak
        peak[better], at[better] = v[better], i + k[better]
        step_max[i:i + chunk] = (vm if mask is None else vm[:, mask]).max(1)
    return peak, at, step_max


def stress_model(basis: pb.PatchBasis, at_points: bool = False) -> ls.LinkStressModel:
    """The basis as a :class:`trackchain.postproc.link_stress.LinkStressModel` whose
    "elements" are the surface nodes (or, ``at_points``, the basis' points), so that every
    route of :func:`trackchain.postproc.link_stress.route_stress` (the corrected one:
    sigma_qs + sum_k (P_k - Q_k / w_k^2) sigma_k) runs on it unchanged; the modes' damping as
    the paper mesh's (Table II for the first ten, their mean beyond)."""
    if not basis.n_modes:
        raise ValueError("the basis has no modes (build_patch_basis(..., n_modes=...))")
    J = basis.n_columns
    static = basis.point_stresses if at_points else basis.stresses
    sm = basis.mode_point_stresses if at_points else basis.mode_stresses
    empty = np.zeros((0, J))
    return ls.LinkStressModel(None, basis.omega, extended_damping_ratios(basis.n_modes), sm,
                              StaticBasis(basis.names, {}, empty, empty, static),
                              basis.modal_loads, np.zeros((0, basis.n_modes)))


__all__ = ["LOAD_SETS", "coefficients", "direct_loads", "hat_weights", "link_series",
           "periodic_hat_weights", "stress_model", "surface_von_mises"]
