"""Every link at every step (docs/link-stress.md section 19), free of Exudyn.

What the reported stress (the corrected route, :mod:`trackchain.postproc.link_stress`) needs
of a link at a step is its 39 generalized load components c: the body-frame wrench on each
of the five loaded node sets (30) and the nine centrifugal products of its angular velocity.
The run keeps, for every link and every step, the 30 wrench components and the angular
velocity (33 numbers, :func:`compact_components`, computed from blocks of the run's records
as it goes: results.h5's ``every_step_loads/``); :func:`expand` rebuilds c. From c, each
link's named elements' stress histories, every element's peak von Mises stress, dynamic
(corrected) and static (sigma_qs), and every element's fatigue damage follow
(:func:`link_results`, compiled kernels of :mod:`trackchain.postproc.kernels`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from trackchain.fe_link.quasi_static import LOAD_SETS, compact_component_names
from trackchain.fe_link.stress import paper_measure
from trackchain.io.schema import RunRecord
from trackchain.params import Fatigue
from trackchain.postproc import link_stress as ls
from trackchain.postproc.kernels import compact_loads, compact_step, element_peaks_and_damage
from trackchain.postproc.modal_forces import KIND_SETS
from trackchain.postproc.modal_response import duhamel_recursive
from trackchain.topology import SIDES

N_WRENCH = 6 * len(LOAD_SETS)  # 30: the five sets' body-frame forces and moments
COMPACT_NAMES = compact_component_names()
# every element's history is built in chunks of elements that fill two buffers of about
# this size together (496 elements for the 3.5 s run; fewer, smaller products are slower)
ELEMENT_BUFFER_BYTES = 400e6
# every element's histories (peaks, fatigue) are built in single precision: twice as fast,
# within 1e-6 of the double-precision peaks and damage (tests/postproc/test_every_link.py);
# the named elements' stresses stay in double precision
ELEMENT_DTYPE = np.float32


def fatigue_candidates(peak_dynamic: np.ndarray, peak_static: np.ndarray, sn: Fatigue
                       ) -> np.ndarray:
    """The elements whose histories can do damage above the S-N curve's cut-off (bool, E):
    a cycle of the signed von Mises stress has an amplitude of at most the peak von Mises p
    and a mean of at most p, so its Goodman amplitude is at most p / (1 - p / R_m); an
    element whose bound (of its larger peak, dynamic or static) is at or below the cut-off
    takes no damage. All elements for a zero cut-off or the max_principal measure (which von
    Mises does not bound)."""
    p = np.maximum(peak_dynamic, peak_static)
    if sn.cutoff_amplitude <= 0 or sn.measure == "max_principal":
        return np.ones(len(p), bool)
    if sn.mean_stress_correction == "goodman":
        with np.errstate(divide="ignore"):
            bound = np.where(p < sn.ultimate_strength, p / (1 - p / sn.ultimate_strength),
                             np.inf)
    else:
        bound = p
    return bound > sn.cutoff_amplitude


def centrifugal_coefficients(w: np.ndarray) -> np.ndarray:
    """The nine centrifugal load components delta_ab |w|^2 - w_a w_b (..., 9) of body
    angular velocities w (..., 3) rad/s (component_names' 'centrifugal.ab')."""
    cf = np.sum(w**2, -1)[..., None, None] * np.eye(3) - w[..., :, None] * w[..., None, :]
    return cf.reshape(w.shape[:-1] + (9,))


def expand(compact: np.ndarray) -> np.ndarray:
    """The 39 load components c (..., 39) of compact ones (..., 33) (COMPACT_NAMES)."""
    return np.concatenate([compact[..., :N_WRENCH],
                           centrifugal_coefficients(compact[..., N_WRENCH:])], -1)


@dataclass(frozen=True)
class CompactSetup:
    """What :func:`trackchain.postproc.kernels.compact_loads` takes besides the states: the
    links' rows among the bodies (L,), each joint's body rows (J, 2), points u0, u1 (J, 3)
    and frames H0, H1 (J, 3, 3), the revolute joints' and the bushings' rows among them
    (``rev``, ``bus``), the bushings' diagonal stiffness and damping K, D (6,), each link's
    rear and front joint (-1: the cut) and chain side (L,), each contact kind's set column
    (K,), the CoM -> pin arms (3,) and the cut's pin ends (2, 3)."""

    lrows: np.ndarray
    jrows: np.ndarray
    u0: np.ndarray
    u1: np.ndarray
    H0: np.ndarray
    H1: np.ndarray
    rev: np.ndarray
    bus: np.ndarray
    K: np.ndarray
    D: np.ndarray
    rear_j: np.ndarray
    front_j: np.ndarray
    side: np.ndarray
    kind_col: np.ndarray
    arm_rear: np.ndarray
    arm_front: np.ndarray
    u_end: np.ndarray

    @classmethod
    def of(cls, params, com, links, bodies, joints, body0, body1, u0, u1, H0, H1, kinds
           ) -> CompactSetup:
        """From the numbers of the links, bodies and joints of a record (the joints at the
        links' pins, with their bodies 0 and 1, points and frames) and its contact kinds;
        the joints are bushings with ``pins.model = "bushing"``, revolute otherwise."""
        from trackchain.topology import Topology

        top = Topology.of(params)
        row = {int(b): i for i, b in enumerate(bodies)}
        jidx = {int(j): i for i, j in enumerate(joints)}
        rear, front = [], []
        for k in links:
            r, f = top.rear_joint(k), top.front_joint(k)
            rear.append(-1 if r is None else jidx[r])
            front.append(-1 if f is None else jidx[f])
        labels = list(LOAD_SETS)
        if labels[3:] != ["rear", "front"]:
            raise AssertionError("compact_loads takes the bores as the fourth and fifth sets")
        label_of = {name: lab for lab, name in LOAD_SETS.items()}
        s, pitch = params.cut_joint.pin_end_spacing, params.link.geometry.pitch
        com = np.asarray(com, float)
        every = np.arange(len(joints), dtype=np.int64)
        none = np.zeros(0, np.int64)
        bushing = params.pins.bushing
        return cls(np.array([row[k] for k in links], np.int64),
                   np.array([[row[int(a)], row[int(b)]] for a, b in zip(body0, body1)],
                            np.int64).reshape(-1, 2),
                   np.ascontiguousarray(u0, float).reshape(-1, 3),
                   np.ascontiguousarray(u1, float).reshape(-1, 3),
                   np.ascontiguousarray(H0, float).reshape(-1, 3, 3),
                   np.ascontiguousarray(H1, float).reshape(-1, 3, 3),
                   none if bushing else every, every if bushing else none,
                   np.array(params.pins.stiffness_diagonal(), float),
                   np.array(params.pins.damping_diagonal(), float),
                   np.array(rear, np.int64), np.array(front, np.int64),
                   np.array([SIDES.index(top.side_of_link(k)) for k in links], np.int64),
                   np.array([6 * labels.index(label_of[KIND_SETS[k]]) for k in kinds],
                            np.int64),
                   np.array([-pitch / 2, 0, 0]) - com, np.array([pitch / 2, 0, 0]) - com,
                   np.array([[0.0, 0.0, -s / 2], [0.0, 0.0, s / 2]]))

    def fill(self, ep, F0, M0, cut, F, M, w_body, out) -> None:
        """out (n, L, 33) from the states of n records: Euler parameters ep (n, B, 4), the
        joints' loads on their body 0 F0, M0 (n, J, 3) (``joints/force``, ``joints/moment``),
        cut forces (n, 2, 2, 3), contact forces and moments F, M (n, K, L, 3) and the links'
        body angular velocities w_body (n, L, 3)."""
        f = np.ascontiguousarray
        compact_loads(f(ep, float), self.lrows, f(F0, float), f(M0, float), f(cut, float),
                      self.side, f(F, float), f(M, float), self.kind_col, self.rear_j,
                      self.front_j, self.arm_rear, self.arm_front, self.u_end, out)
        out[..., N_WRENCH:] = w_body

    def step(self, q, qt, brows, ae, ae_index, cut, F, M, out, bus=None, given=None,
             Fg=None, Mg=None) -> None:
        """One step's out (L, 33) (:func:`trackchain.postproc.kernels.compact_step`): the
        revolute joints' multipliers at ``ae_index`` (5 R,) of ``ae``, the bushings' loads
        from the state by their law (``bus``, default all the setup's), the joints
        ``given`` (G,) with their loads Fg, Mg (G, 3) as they are."""
        none = np.zeros(0, np.int64)
        compact_step(q, qt, brows, ae, ae_index, self.rev, self.bus if bus is None else bus,
                     self.lrows, self.jrows, self.u0, self.u1, self.H0, self.H1, self.K,
                     self.D, none if given is None else given,
                     np.zeros((0, 3)) if Fg is None else Fg,
                     np.zeros((0, 3)) if Mg is None else Mg, cut, self.side, F, M,
                     self.kind_col, self.rear_j, self.front_j, self.arm_rear, self.arm_front,
                     self.u_end, out)


def compact_components(rec: RunRecord) -> np.ndarray:
    """The compact load components (n_t, L, 33) of every link of ``rec`` (records holding
    the joints at the links' pins: the every-step records of some links, or the whole
    vehicle's): the same loads as :func:`trackchain.postproc.pipeline.link_loads` and
    :func:`trackchain.postproc.link_stress.load_components` give link by link, for all
    links at once (compiled, :func:`trackchain.postproc.kernels.compact_loads`); the last
    three the body angular velocity, rad/s."""
    links = [int(x) for x in rec.contact.link_number]
    j = rec.joints
    link_joints = np.isin(j.number, links) & np.isin(j.body0, links)  # not the wheels'
    setup = CompactSetup.of(rec.params, rec.info.link_center_of_mass_m, links,
                            rec.bodies.number, j.number[link_joints], j.body0[link_joints],
                            j.body1[link_joints], j.u0[link_joints], j.u1[link_joints],
                            j.H0[link_joints], j.H1[link_joints], rec.kinds)
    c = np.zeros((len(rec.time), len(links), N_WRENCH + 3))
    setup.fill(rec.bodies.euler_parameters, j.force[:, link_joints], j.moment[:, link_joints],
               rec.cut.force, rec.contact.force_global, rec.contact.moment_global,
               rec.bodies.angular_velocity_body[:, setup.lrows], c)
    return c


def element_chunk(n_elements: int, n_t: int, dtype) -> int:
    """The elements whose histories (n_t steps, two buffers of ``dtype``) fill
    ``ELEMENT_BUFFER_BYTES``, at least one, at most all."""
    per = 2 * 6 * n_t * np.dtype(dtype).itemsize
    return int(max(1, min(n_elements, ELEMENT_BUFFER_BYTES // per)))


@dataclass(frozen=True)
class LinkResults:
    """One link's stresses from its every-step loads: the named elements' peak of the
    paper's measure, dynamic (corrected) and static (sigma_qs) (P,) Pa; every element's
    peak von Mises, dynamic and static (E,) Pa; and with an S-N curve every element's
    fatigue (E, 4), dynamic and static (kernels.element_peaks_and_damage's columns)."""

    named_dynamic: np.ndarray
    named_static: np.ndarray
    peak_dynamic: np.ndarray
    peak_static: np.ndarray
    fatigue_dynamic: np.ndarray | None
    fatigue_static: np.ndarray | None


def dynamic_coefficients(model: ls.LinkStressModel, c: np.ndarray, dt: float,
                         load: str = "held") -> np.ndarray:
    """The corrected route's dynamic coefficients X = P - Q / w^2 (n_t, n) of load components
    c (n_t, J) at steps dt s (mode acceleration: the modal response less its static part)."""
    Q = c @ model.W.T
    P, _ = duhamel_recursive(dt, Q, model.omega, model.zeta, load=load)
    return P - Q / model.omega**2


def named_histories(model: ls.LinkStressModel, c: np.ndarray, dt: float, load: str,
                    picks: dict[str, int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The corrected route's dynamic coefficients X = P - Q / w^2 (n_t, n) and the named
    elements' stresses (n_t, P, 6) Pa, dynamic (corrected) and static (sigma_qs), in double
    precision, for load components c (n_t, 39) at steps dt s."""
    X = dynamic_coefficients(model, c, dt, load)
    idx = list(picks.values())
    sta = np.einsum("tm,mei->tei", c, model.basis.stresses[:, idx])
    return X, sta + np.einsum("tm,mei->tei", X, model.stress_modes[:, idx]), sta


def link_results(model: ls.LinkStressModel, c: np.ndarray, dt: float, load: str,
                 picks: dict[str, int], sn: Fatigue | None = None, dtype=None,
                 work: dict | None = None) -> LinkResults:
    """The :class:`LinkResults` of a link with load components c (n_t, 39) at steps dt s
    (``load`` held or linear between them), by the corrected route of ``model``'s modes:
    the same stresses as ``link_stress.route_stress(model, 'corrected' | 'quasi_static')``,
    every element's history built :func:`element_chunk` elements at a time in ``dtype``
    (default ``ELEMENT_DTYPE``) in the buffers of ``work`` (a dict kept between links)."""
    X, dyn_named, sta_named = named_histories(model, c, dt, load, picks)
    S_st, S_dy = model.basis.stresses, model.stress_modes  # (39, E, 6), (n, E, 6)
    measure = [paper_measure(k) for k in picks]
    named_d = np.array([m(dyn_named[:, j]).max() for j, m in enumerate(measure)])
    named_s = np.array([m(sta_named[:, j]).max() for j, m in enumerate(measure)])
    dtype = ELEMENT_DTYPE if dtype is None else dtype
    cT, XT = (np.ascontiguousarray(a.T, dtype=dtype) for a in (c, X))
    S_st, S_dy = S_st.astype(dtype, copy=False), S_dy.astype(dtype, copy=False)
    n_t, ne = len(c), S_st.shape[1]
    chunk = element_chunk(ne, n_t, dtype)
    # two history buffers reused for every chunk (fresh arrays of this size cost more in
    # page faults than the products that fill them)
    work = {} if work is None else work
    key = (dtype, n_t, chunk)
    if work.get("key") != key:
        work.clear()
        work.update(key=key, s=np.empty((6 * chunk, n_t), dtype),
                    d=np.empty((6 * chunk, n_t), dtype))

    def histories(elements, static_out, dynamic_out, fatigue):
        """Each chunk of ``elements``' sigma_qs and corrected histories through the kernel."""
        for i in range(0, len(elements), chunk):
            sel = elements[i:i + chunk]
            m = 6 * len(sel)
            st, dy = work["s"][:m], work["d"][:m]
            np.matmul(S_st[:, sel].reshape(len(S_st), -1).T, cT, out=st)  # sigma_qs
            np.matmul(S_dy[:, sel].reshape(len(S_dy), -1).T, XT, out=dy)
            dy += st  # the corrected (dynamic) stress
            for out, rows in ((static_out, st), (dynamic_out, dy)):
                pk, f = element_peaks_and_damage(rows, sn if fatigue else None)
                out[sel] = f if fatigue else pk

    peak_s, peak_d = np.zeros(ne), np.zeros(ne)
    histories(np.arange(ne), peak_s, peak_d, False)
    fat_s = fat_d = None
    if sn is not None:  # counted where the cut-off can be exceeded (the others: no damage)
        fat_s, fat_d = np.zeros((ne, 4)), np.zeros((ne, 4))
        histories(np.flatnonzero(fatigue_candidates(peak_d, peak_s, sn)), fat_s, fat_d, True)
    return LinkResults(named_d, named_s, peak_d, peak_s, fat_d, fat_s)



@dataclass(frozen=True)
class EveryLink(LinkResults):
    """Every link's :class:`LinkResults` stacked (named peaks (L, P), element peaks (L, E),
    fatigue (L, E, 4) or None), with ``links`` (L,), the named elements' names (P,) and
    indices, the duration (s) of the histories and the wall time (s)."""

    links: np.ndarray
    names: tuple
    elements: np.ndarray
    duration_s: float
    wall_s: float


def every_link(compact: np.ndarray, time_s: np.ndarray, links, model: ls.LinkStressModel,
               picks: dict[str, int], load: str = "held", sn: Fatigue | None = None,
               progress=None) -> EveryLink:
    """:func:`link_results` of every link from the compact components (L, 33, n_t) (as
    results.h5's every_step_loads/components) at the times ``time_s`` (n_t,) s;
    ``progress(i)`` called after each link."""
    t0 = time.perf_counter()
    dt = float(time_s[1] - time_s[0])
    res, work = [], {}
    for li in range(compact.shape[0]):
        res.append(link_results(model, expand(compact[li].T), dt, load, picks, sn,
                                work=work))
        if progress is not None:
            progress(li)

    def stack(name):
        return None if getattr(res[0], name) is None else np.stack([getattr(r, name)
                                                                     for r in res])
    return EveryLink(**{f: stack(f) for f in LinkResults.__dataclass_fields__},
                     links=np.asarray(links, int), names=tuple(picks),
                     elements=np.array(list(picks.values())),
                     duration_s=float(time_s[-1] - time_s[0]), wall_s=time.perf_counter() - t0)


def spread(x) -> dict:
    """Median, range, 10th and 90th percentiles and mean of the values x."""
    x = np.asarray(x, dtype=float)
    return {"median": float(np.median(x)), "min": float(x.min()), "max": float(x.max()),
            "p10": float(np.percentile(x, 10)), "p90": float(np.percentile(x, 90)),
            "mean": float(x.mean()), "n": int(x.size)}


MOST_DAMAGED = 10  # rows of the every-link fatigue table


STRESSED = 0.2  # elements above this share of a link's largest static peak: its median ratio


def every_link_summary(ev: EveryLink, reference_link: int = 50,
                       stressed: float = STRESSED) -> dict:
    """postproc_summary.json's ``every_link``: per named element the distribution over the
    links of its dynamic and static peaks and their ratio, the share of links where the
    static stress is below the dynamic one (the static approach not conservative); per link
    the median element ratio over its stressed elements; ``reference_link`` as one named
    sample (its values and rank); the fatigue table (the most damaged links and elements)."""
    links = [int(k) for k in ev.links]
    ratio = ev.named_dynamic / ev.named_static
    ref = links.index(reference_link) if reference_link in links else None
    out = {"links": len(links), "duration_s": ev.duration_s, "wall_s": round(ev.wall_s, 2),
           "route": "corrected (dynamic) and sigma_qs (static), every step", "named": {}}
    for j, name in enumerate(ev.names):
        d = {"peak_dynamic_Pa": spread(ev.named_dynamic[:, j]),
             "peak_static_Pa": spread(ev.named_static[:, j]),
             "ratio_dynamic_static": spread(ratio[:, j]),
             "static_not_conservative_share": float(np.mean(ratio[:, j] > 1)),
             "link_of_largest_dynamic": links[int(np.argmax(ev.named_dynamic[:, j]))]}
        if ref is not None:
            d["reference_link"] = {
                "peak_dynamic_Pa": float(ev.named_dynamic[ref, j]),
                "ratio_dynamic_static": float(ratio[ref, j]),
                "rank_of_ratio": int(np.sum(ratio[:, j] > ratio[ref, j])) + 1}
        out["named"][name] = d
    per_link = []
    for li in range(len(links)):
        sel = ev.peak_static[li] >= stressed * ev.peak_static[li].max()
        per_link.append(np.median(ev.peak_dynamic[li, sel] / ev.peak_static[li, sel]))
    out["element_ratio_median_stressed"] = spread(per_link)
    out["largest_element_peak_dynamic_Pa"] = spread(ev.peak_dynamic.max(1))
    out["reference_link"] = reference_link if ref is not None else None
    if ev.fatigue_dynamic is not None:
        dd, ds_ = ev.fatigue_dynamic[..., 0], ev.fatigue_static[..., 0]
        order = np.argsort(dd, axis=None)[::-1][:MOST_DAMAGED]
        rows = []
        for flat in order:
            li, e = np.unravel_index(flat, dd.shape)
            rows.append({"link": links[li], "element": int(e),
                         "damage_dynamic": float(dd[li, e]),
                         "damage_static": float(ds_[li, e]),
                         "ratio_dynamic_static": float(dd[li, e] / ds_[li, e])
                         if ds_[li, e] > 0 else None})
        out["fatigue"] = {
            "most_damaged": rows,
            "link_damage_dynamic": spread(dd.max(1)), "link_damage_static": spread(
                ds_.max(1)),
            "links_damaged_dynamic": int(np.sum(dd.max(1) > 0)),
            "links_damaged_static": int(np.sum(ds_.max(1) > 0)),
            "elements_counted": int(np.sum(ev.fatigue_dynamic[..., 1] > 0)),
            "damage_per": f"the history of {ev.duration_s:g} s (the run)"}
    return out


def to_record(ev: EveryLink):
    """The ``every_link/`` group of postproc.h5 (:class:`trackchain.io.schema.EveryLinkRecord`)."""
    from trackchain.io.schema import EveryLinkRecord

    zero = np.zeros_like(ev.peak_dynamic)
    fd = ev.fatigue_dynamic if ev.fatigue_dynamic is not None else None
    fs = ev.fatigue_static if ev.fatigue_static is not None else None
    return EveryLinkRecord(
        ev.links, np.array(ev.names), ev.named_dynamic, ev.named_static, ev.peak_dynamic,
        ev.peak_static, zero if fd is None else fd[..., 0], zero if fs is None else fs[..., 0],
        zero if fd is None else fd[..., 1], zero if fs is None else fs[..., 1])


def every_link_of_run(rec: RunRecord, fatigue: bool = True, mesh: str = "paper",
                      progress=None) -> EveryLink:
    """:func:`every_link` of a run record's ``every_step_loads`` (every link, every step)
    with the reported route's model (the corrected route's default modes) and, with
    ``fatigue``, the run's ``[fatigue]`` S-N curve."""
    from trackchain.fe_link.link import build_link
    from trackchain.params import ParameterError
    from trackchain.postproc.pipeline import element_picks

    loads = rec.every_step_loads
    if loads is None or len(loads.time) < 2:
        raise ParameterError("results: no every-link loads at every step in this run "
                             "(every_step_loads/; run it again with this version)")
    fe = build_link(rec.params.link, mesh)
    model = ls.stress_model(fe, ls.STRESS_MODES["corrected"])
    return every_link(loads.components, loads.time, loads.link_number, model,
                      element_picks(fe), "held", rec.params.fatigue if fatigue else None,
                      progress)
