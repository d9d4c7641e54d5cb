"""A link's stress history by four routes on the same loads (docs/link-stress.md section 13), free
of Exudyn.

Every route is a linear map sigma(t) = C(t) @ S from coefficients C (n_t, m) to stress shapes
S (m, ne, 6) Pa (:class:`StressHistory`); they differ in C and S:

- ``modal`` (the paper's, Section 10): sigma = sum_k P_k sigma_k over the first ten free-free
  modes, P from the Duhamel integral of Q = Phi^T f;
- ``quasi_static``: sigma_qs = sum_j c_j sigma_j, the inertia-relief static FE response to the
  loads' generalized components c_j at the same instant (:mod:`trackchain.fe_link.quasi_static`);
  the "static" stress of every dynamic/static ratio;
- ``corrected`` (mode acceleration): sigma = sigma_qs + sum_{k<=N} (P_k - Q_k / w_k^2) sigma_k;
- the full-FE reference (:func:`full_fe_reference`): the whole FE model under the same
  loads, every elastic mode of a mesh of up to ``DENSE_REFERENCE_DOFS`` dofs integrated
  exactly (nothing truncated), or ``REFERENCE_MODES`` modes plus the exact static response
  of all the others (the corrected form) for a larger mesh; :func:`mode_convergence`
  measures how the peaks move with the mode count.

The modal forces are the components' projections, Q = c @ W^T with W = Phi^T f_j, so every
route sees exactly the same loads.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from trackchain.fe_link.link import (
    MAX_STRESS_MODES,
    LinkFE,
    extended_damping_ratios,
    link_modes,
)
from trackchain.fe_link.quasi_static import (
    LOAD_SETS,
    StaticBasis,
    available_memory_bytes,
    memory_estimate_bytes,
    static_basis,
)
from trackchain.fe_link.stress import stress_modes, von_mises
from trackchain.params import ParameterError
from trackchain.postproc.modal_response import duhamel_recursive

ROUTES = ("corrected", "modal")  # the stress a post-processing reports (postprocess --stress)
STRESS_MODES = {"corrected": 80, "modal": 10}  # default dynamic modes of each route
# The full-FE reference takes every mode (a dense eigensolution) of a mesh up to this many
# dofs (the paper mesh's 7455: 1 min); a larger mesh takes REFERENCE_MODES modes and the
# static response of the rest (docs/link-stress.md section 13 states the convergence of both).
DENSE_REFERENCE_DOFS = 12000
REFERENCE_MODES = 800
DIRECT_MODES_DOFS = 20000  # above: the modes by convergence.direct_modes (refined meshes)


@dataclass(frozen=True)
class LinkLoads:
    """The loads on one link over time: rotation A (n_t, 3, 3), centre-of-mass acceleration
    (n_t, 3) m/s^2 global, body angular velocity and acceleration (n_t, 3), and the wrenches
    by origin: {origin: (node set, F (n_t, 3) N, M (n_t, 3) N m about the CoM, global)}."""

    A: np.ndarray
    acc: np.ndarray
    w_body: np.ndarray
    alpha_body: np.ndarray
    wrenches: dict


def load_components(loads: LinkLoads, sets: dict = LOAD_SETS) -> np.ndarray:
    """The generalized components c (n_t, J) of ``loads`` in the order of
    :func:`trackchain.fe_link.quasi_static.component_names`: per set label the body-frame
    force and moment about the CoM summed over the origins acting on it, then the centrifugal
    coefficients delta_ab |w|^2 - w_a w_b. Node sets of the wrenches map to the labels of
    ``sets`` by name (the ground set may be replaced, e.g. by the grouser tips)."""
    label_of = {name: lab for lab, name in LOAD_SETS.items()}
    labels = list(sets)
    n_t = len(loads.A)
    c = np.zeros((n_t, 6 * len(labels) + 9))
    At = np.swapaxes(loads.A, -1, -2)
    for set_name, F, M in loads.wrenches.values():
        j = 6 * labels.index(label_of[set_name])
        c[:, j:j + 3] += np.einsum("tij,tj->ti", At, F)
        c[:, j + 3:j + 6] += np.einsum("tij,tj->ti", At, M)
    w = loads.w_body
    cf = np.sum(w**2, 1)[:, None, None] * np.eye(3) - w[:, :, None] * w[:, None, :]
    c[:, 6 * len(labels):] = cf.reshape(n_t, 9)
    return c


@dataclass(frozen=True)
class StressHistory:
    """sigma(t) = coefficients (n_t, m) @ shapes (m, ne, 6): element-centre stresses, Pa."""

    coefficients: np.ndarray
    shapes: np.ndarray

    def at(self, elements) -> np.ndarray:
        """Stresses (n_t, len(elements), 6) Pa of some elements."""
        return np.einsum("tm,mei->tei", self.coefficients, self.shapes[:, list(elements)])

    def peaks(self, measure=von_mises, chunk: int = 256) -> np.ndarray:
        """Peak over time of ``measure`` of every element (ne,), Pa, ``chunk`` steps at a
        time (bounded memory)."""
        m, ne, _ = self.shapes.shape
        flat = self.shapes.reshape(m, -1)
        peak = np.zeros(ne)
        for i in range(0, len(self.coefficients), chunk):
            s = (self.coefficients[i:i + chunk] @ flat).reshape(-1, ne, 6)
            peak = np.maximum(peak, measure(s).max(0))
        return peak


@dataclass(frozen=True)
class LinkStressModel:
    """What the stress routes need of an FE link: the model ``fe``, its first n free-free
    modes (omega (n,) rad/s, damping zeta (n,), stress modes (n, ne, 6) Pa per unit modal
    coordinate), the static basis and W = Phi^T f_j (n, J), the modal force per unit load
    component."""

    fe: LinkFE
    omega: np.ndarray
    zeta: np.ndarray
    stress_modes: np.ndarray
    basis: StaticBasis
    W: np.ndarray
    shapes: np.ndarray  # (3 n_nodes, n) mass-normalised

    @property
    def n_modes(self) -> int:
        return len(self.omega)


def check_memory(fe: LinkFE, n_modes: int, n_components: int = 39, n_steps: int = 0,
                 dense: bool = False) -> None:
    """Refuse, before any work, a mesh whose stress model would not fit in the memory now
    available (:func:`trackchain.fe_link.quasi_static.memory_estimate_bytes`; with ``dense``
    also six dense (3n, 3n) matrices of the dense eigensolution); ``n_steps`` the history's
    length (its modal forces and coordinates)."""
    n = fe.K.shape[0]
    need = memory_estimate_bytes(n, fe.K.nnz, n_modes, n_components, fe.mesh.n_elements)
    need += 2 * 8 * n_steps * (n_modes + n_components) + (6 * 8 * n * n if dense else 0)
    have = available_memory_bytes()
    if need > 0.8 * have:
        raise ParameterError(
            f"mesh '{fe.mesh_name}' ({fe.mesh.n_elements} elements, {fe.K.shape[0]} dofs) with "
            f"{n_modes} modes: needs about {need / 2**30:.1f} GiB, more than 80 % of the "
            f"{have / 2**30:.1f} GiB available; use a coarser mesh or fewer modes")


def stress_model(fe: LinkFE, n_modes: int, sets: dict = LOAD_SETS,
                 basis: StaticBasis | None = None) -> LinkStressModel:
    """The :class:`LinkStressModel` of ``fe`` with ``n_modes`` elastic modes and the static
    basis of the load components on ``sets`` (or ``basis``, any load patterns), checked
    against the memory available first."""
    if not (isinstance(n_modes, (int, np.integer)) and not isinstance(n_modes, bool)
            and 1 <= n_modes <= MAX_STRESS_MODES):
        raise ParameterError(f"modes = {n_modes!r}: must lie in [1, {MAX_STRESS_MODES}]")
    check_memory(fe, n_modes, 6 * len(sets) + 9 if basis is None else len(basis.names))
    if fe.K.shape[0] > DIRECT_MODES_DOFS:  # a refined mesh: the symmetric ordering pays
        from trackchain.fe_link.convergence import direct_modes

        modes = direct_modes(fe.K, fe.M, int(n_modes))
    else:
        modes = link_modes(fe, int(n_modes))
    basis = static_basis(fe, sets) if basis is None else basis
    return _model(fe, modes.omega, modes.shapes, basis)


def _model(fe: LinkFE, omega: np.ndarray, shapes: np.ndarray, basis: StaticBasis
           ) -> LinkStressModel:
    sm = stress_modes(fe.mesh.nodes, fe.mesh.hexes, fe.D, shapes)
    return LinkStressModel(fe, omega, extended_damping_ratios(len(omega)), sm, basis,
                           shapes.T @ basis.loads, shapes)


def with_basis(model: LinkStressModel, basis: StaticBasis) -> LinkStressModel:
    """``model`` with another static basis (other load patterns, e.g. the ground spread on
    the grouser tips): the same modes, W = Phi^T f_j of the new patterns."""
    return dataclasses.replace(model, basis=basis, W=model.shapes.T @ basis.loads)


def all_modes_model(fe: LinkFE, sets: dict = LOAD_SETS, n_steps: int = 0,
                    basis: StaticBasis | None = None) -> LinkStressModel:
    """The :class:`LinkStressModel` with every elastic mode of ``fe`` (a dense generalized
    eigensolution of K and M, the six rigid-body modes set apart): its modal response is
    the full FE model's, with no static rest. ``basis``: the static basis of ``sets`` if
    already computed. Refused above ``DENSE_REFERENCE_DOFS`` dofs or beyond the memory
    available."""
    n = fe.K.shape[0]
    if n > DENSE_REFERENCE_DOFS:
        raise ParameterError(f"mesh '{fe.mesh_name}' ({n} dofs): every mode needs a dense "
                             f"eigensolution, done up to {DENSE_REFERENCE_DOFS} dofs; use "
                             f"{REFERENCE_MODES} modes and the static rest")
    check_memory(fe, n - 6, 6 * len(sets) + 9, n_steps, dense=True)
    lam, vec = scipy.linalg.eigh(fe.K.toarray(), fe.M.toarray(), driver="gvd")
    if lam[6] <= 0 or np.max(np.abs(lam[:6])) > 1e-6 * lam[6]:
        raise ValueError(f"expected exactly six rigid-body modes; eigenvalues {lam[:7]}")
    return _model(fe, np.sqrt(lam[6:]), vec[:, 6:],
                  static_basis(fe, sets) if basis is None else basis)


@dataclass(frozen=True)
class Reference:
    """The full-FE reference stress of one link: ``method`` ("all modes" or "<n> modes and
    the static rest"), ``n_modes``, the stresses (n_t, P, 6) Pa of the named elements
    ``elements`` (name -> index) and every element's peak von Mises (ne,) Pa."""

    method: str
    n_modes: int
    elements: dict
    stress: np.ndarray
    peak_von_mises: np.ndarray


def check_reference(fe: LinkFE, n_steps: int, n_components: int = 39) -> None:
    """Refuse, before any work, a reference that would not fit in the memory available
    (every mode up to ``DENSE_REFERENCE_DOFS`` dofs, else ``REFERENCE_MODES``)."""
    n = fe.K.shape[0]
    if n <= DENSE_REFERENCE_DOFS:
        check_memory(fe, n - 6, n_components, n_steps, dense=True)
    else:
        check_memory(fe, REFERENCE_MODES, n_components, n_steps)


def reference_model(fe: LinkFE, sets: dict = LOAD_SETS, n_steps: int = 0,
                    basis: StaticBasis | None = None) -> LinkStressModel:
    """The model of the full-FE reference: every mode up to ``DENSE_REFERENCE_DOFS`` dofs,
    else ``REFERENCE_MODES`` modes (with the static rest, by the corrected form);
    ``basis`` the static basis of ``sets`` if already computed."""
    if fe.K.shape[0] <= DENSE_REFERENCE_DOFS:
        return all_modes_model(fe, sets, n_steps, basis)
    return stress_model(fe, REFERENCE_MODES, sets, basis)


def reference_method(model: LinkStressModel) -> str:
    """How a reference model represents the link: "all modes", or "<n> modes and the
    static rest"."""
    if model.n_modes == model.fe.K.shape[0] - 6:
        return "all modes"
    return f"{model.n_modes} modes and the static rest"


def full_fe_reference(fe: LinkFE, c: np.ndarray, dt: float, elements: dict,
                      load: str = "held", sets: dict = LOAD_SETS,
                      basis: StaticBasis | None = None) -> Reference:
    """The full-FE reference (docs/link-stress.md section 13) for load components c (n_t, J) at
    steps dt s: the exact Duhamel response of the reference model's modes plus the static
    response of the others (none with every mode); ``basis`` the static basis of ``sets``
    if already computed."""
    model = reference_model(fe, sets, len(c), basis)
    h = route_stress(model, "corrected", c, dt, load)
    return Reference(reference_method(model), model.n_modes, dict(elements),
                     h.at(list(elements.values())), h.peaks())


def modal_response(model: LinkStressModel, c: np.ndarray, dt: float, load: str = "held",
                   n: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(P, Q) (n_t, n) of the first ``n`` modes (default all) for components c (n_t, J):
    Q = c W^T, P its exact Duhamel response (``load`` held or linear between samples)."""
    n = model.n_modes if n is None else n
    Q = c @ model.W[:n].T
    P, _ = duhamel_recursive(dt, Q, model.omega[:n], model.zeta[:n], load=load)
    return P, Q


ALL_ROUTES = ("modal", "modal_static", "quasi_static", "corrected")


def route_stress(model: LinkStressModel, route: str, c: np.ndarray, dt: float,
                 load: str = "held", n: int | None = None, P: np.ndarray | None = None,
                 field: str = "stress") -> StressHistory:
    """The :class:`StressHistory` of ``route`` (one of ``ALL_ROUTES``) with the first ``n``
    modes, for components c (n_t, J) at steps dt s; P (n_t, n) the modal coordinates if
    already integrated. ``field`` "displacement" gives the nodal displacements instead
    (shapes (m, n_nodes, 3), m)."""
    if route not in ALL_ROUTES:
        raise ValueError(f"route = {route!r}: must be one of {', '.join(ALL_ROUTES)}")
    n = model.n_modes if n is None else n
    if field == "stress":
        static, sm = model.basis.stresses, model.stress_modes[:n]
    elif field == "displacement":
        static = model.basis.displacements.T.reshape(len(c[0]), -1, 3)
        sm = model.shapes[:, :n].T.reshape(n, -1, 3)
    else:
        raise ValueError(f"field = {field!r}: must be stress or displacement")
    if route == "quasi_static":
        return StressHistory(c, static)
    Q = c @ model.W[:n].T
    if route == "modal_static":
        return StressHistory(Q / model.omega[:n]**2, sm)
    if P is None:
        P, _ = duhamel_recursive(dt, Q, model.omega[:n], model.zeta[:n], load=load)
    if route == "modal":
        return StressHistory(P, sm)
    # corrected (mode acceleration): sigma_qs + sum_k (P_k - Q_k / w_k^2) sigma_k
    return StressHistory(np.hstack([c, P - Q / model.omega[:n]**2]),
                         np.concatenate([static, sm]))


def relative_change(a: np.ndarray, b: np.ndarray, floor: float = 0.2) -> float:
    """Largest |a / b - 1| over the elements whose b is above ``floor`` of b's largest."""
    sel = b >= floor * b.max()
    return float(np.max(np.abs(a[sel] / b[sel] - 1)))


def mode_convergence(fe: LinkFE, c: np.ndarray, dt: float, elements: dict[str, int],
                     counts=(100, 200), load: str = "held", measure_of=None,
                     sets: dict = LOAD_SETS) -> dict:
    """The reference's convergence in the mode count: for each count the peaks of the named
    ``elements`` (name -> index; ``measure_of(name)`` the measure, default von Mises) and
    of every element's von Mises, and the change of the peaks from one count to the next
    (named elements and the elements above 20 % of the largest peak)."""
    measure_of = measure_of or (lambda name: von_mises)
    model = stress_model(fe, int(max(counts)), sets)
    P, _ = modal_response(model, c, dt, load)
    out = {"counts": list(counts), "named": {}, "all_max_change": [], "named_max_change": []}
    prev = None
    for n in counts:
        h = route_stress(model, "corrected", c, dt, load, n, P[:, :n])
        named = {k: float(measure_of(k)(h.at([e])[:, 0]).max()) for k, e in elements.items()}
        peaks = h.peaks()
        out["named"][n] = named
        if prev is not None:
            out["named_max_change"].append(max(abs(named[k] / prev[0][k] - 1) for k in named))
            out["all_max_change"].append(relative_change(peaks, prev[1]))
        prev = (named, peaks)
    return out
