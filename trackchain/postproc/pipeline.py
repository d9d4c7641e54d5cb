"""The post-processing of one link of a saved run: reactions, modal forces by origin, modal
response (dynamic) and the static approach, element stresses (docs/model.md section 9,
docs/link-stress.md sections 10-13).

The paper's route (``modal``): P'' + 2 zeta w P' + w^2 P = Q with all origins (Duhamel, exact
recurrence) on the first ten free-free modes; its static approach P = Q / w^2 with the
contact, joint and gravity forces only (no inertia or centrifugal terms).
The reported stress (``corrected``, docs/link-stress.md section 13): the inertia-relief static FE
response sigma_qs to the loads at each instant plus the dynamic part of 80 modes
(mode acceleration); its static stress is sigma_qs. Both are computed; the summary gives
the paper's route beside the reported one, and optionally the full-FE reference.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import trackchain
from trackchain.fe_link.link import (
    LinkFE,
    build_link,
    link_modes,
    link_stress_modes,
    modal_damping_ratios,
)
from trackchain.fe_link.quasi_static import component_names
from trackchain.fe_link.stress import paper_measure, von_mises
from trackchain.io import schema as s
from trackchain.io.schema import RunRecord
from trackchain.kinematics import rotation_from_ep
from trackchain.params import ParameterError
from trackchain.postproc import link_stress as ls
from trackchain.postproc.equilibrium import link_reactions, newton_euler_residual
from trackchain.postproc.link_stress import LinkLoads
from trackchain.postproc.modal_forces import KIND_SETS, ModalLink, modal_forces
from trackchain.postproc.modal_response import duhamel_recursive
from trackchain.postproc.static_fe import clamped_static_von_mises

SNAPSHOT_KINDS = ("sprocket", "idler")  # the paper's Fig. 21 and 22
STAGES = ("FE link and modes", "joint reactions", "stresses", "every link",
          "static snapshots", "corrected stresses")  # of postprocess_link with all_links
# (and "full-FE reference" with reference)

STATIC_ORIGINS = ("contact", "joints", "gravity")


@dataclass(frozen=True)
class LinkPost:
    """Results for one link: time (n_t,), modal forces by origin (n_t, K), dynamic and static
    modal coordinates (n_t, K), stresses of the named elements (n_t, n_pick, 6) Pa, von Mises
    of all elements at the dynamic and static peaks (ne,)."""

    link: int
    time: np.ndarray
    modal_forces: dict[str, np.ndarray]
    P_dynamic: np.ndarray
    P_static: np.ndarray
    picks: dict[str, int]
    stress_dynamic: np.ndarray
    stress_static: np.ndarray
    peak_vm_dynamic: np.ndarray
    peak_vm_static: np.ndarray
    frequencies_hz: np.ndarray
    damping: np.ndarray
    ne_force_residual: float
    ne_moment_residual: float
    peak_joint_force: float
    node_displacement_dynamic: np.ndarray  # (n_t, 3) m, body frame, node pick
    node_displacement_static: np.ndarray
    rear_force_link: np.ndarray  # (n_t, 3) N, joint reaction at the rear pin, link frame
    front_force_link: np.ndarray
    forcing: str  # "every_step" or "records": the loads that drove the modal equations
    all_links: dict | None = None  # groups (N, n_links, K), P_dynamic, P_static, time (N,)
    snapshots: dict | None = None  # kind -> (record index, F (3,), M (3,), von Mises (ne,))
    # the reported route (stress_dynamic/static, peak_vm_*) and its dynamic modes; the
    # paper's route's stresses of the named elements (n_t, n_pick, 6) Pa and peaks (ne,)
    stress_route: str = "modal"
    stress_modes: int = 0
    stress_modal_dynamic: np.ndarray | None = None
    stress_modal_static: np.ndarray | None = None
    peak_vm_modal_dynamic: np.ndarray | None = None
    peak_vm_modal_static: np.ndarray | None = None
    histories: tuple | None = None  # (dynamic, static) StressHistory of the reported route
    reference: ls.Reference | None = None  # the full-FE reference, if asked for


def link_loads(rec: RunRecord, rx, li: int, com: np.ndarray, pitch: float) -> LinkLoads:
    """The loads on link index ``li`` of ``rec`` (reactions ``rx``): its rotation, rigid
    motion and the wrenches by origin, each on its node set (``KIND_SETS``, the bores)."""
    link = int(rec.contact.link_number[li])
    row = rec.body_row(link)
    A = rotation_from_ep(rec.bodies.euler_parameters[:, row])
    arm = {"rear": np.einsum("tij,j->ti", A, np.array([-pitch / 2, 0, 0]) - com),
           "front": np.einsum("tij,j->ti", A, np.array([pitch / 2, 0, 0]) - com)}
    wrenches = {}
    for k, kind in enumerate(rec.kinds):
        wrenches[f"contact_{kind}"] = (KIND_SETS[kind], rec.contact.force_global[:, k, li],
                                       rec.contact.moment_global[:, k, li])
    for end, F, M in (("rear", rx.rear_force[:, li], rx.rear_moment[:, li]),
                      ("front", rx.front_force[:, li], rx.front_moment[:, li])):
        wrenches[f"joint_{end}"] = (f"{end}_bore", F, M + np.cross(arm[end], F))
    return LinkLoads(A, rec.bodies.acceleration[:, row],
                     rec.bodies.angular_velocity_body[:, row],
                     rec.bodies.angular_acceleration_body[:, row], wrenches)


def link_modal_forces(rec: RunRecord, ml: ModalLink, rx, li: int, com: np.ndarray,
                      pitch: float
                      ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray], np.ndarray]:
    """Modal forces (n_t, K) of link index ``li``: (groups, single origins, rotation A)."""
    ld = link_loads(rec, rx, li, com, pitch)
    Q = modal_forces(ml, ld.A, ld.acc, ld.w_body, ld.alpha_body, ld.wrenches)
    groups = {"contact": sum(v for k, v in Q.items() if k.startswith("contact_")),
              "joints": Q["joint_rear"] + Q["joint_front"],
              "gravity": Q["gravity"], "inertia": Q["inertia"],
              "centrifugal": Q["centrifugal"]}
    return groups, {k: v for k, v in Q.items() if k.startswith(("contact_", "joint_"))}, ld.A


def all_links_modal(rec: RunRecord, ml: ModalLink, rx, com, pitch, omega, zeta
                    ) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray]:
    """Modal forces by group (n_t, n_links, K) and dynamic / static modal coordinates of
    every link."""
    n_links = len(rec.contact.link_number)
    dt = float(rec.time[1] - rec.time[0])
    groups = None
    for li in range(n_links):
        g, _, _ = link_modal_forces(rec, ml, rx, li, com, pitch)
        if groups is None:
            groups = {k: np.zeros((len(v), n_links, v.shape[1])) for k, v in g.items()}
        for k, v in g.items():
            groups[k][:, li] = v
    total = sum(groups.values())
    P_dyn, _ = duhamel_recursive(dt, total, omega, zeta, load=load_kind(rec))
    P_sta = sum(groups[g] for g in STATIC_ORIGINS) / omega**2
    return groups, P_dyn, P_sta


def static_snapshots(rec: RunRecord, fe: LinkFE, li: int, A: np.ndarray) -> dict:
    """Clamped FE snapshots of link index ``li`` at the records of the largest sprocket and
    idler contact force (the paper's t = 1.2 s and 2.4 s; Fig. 21, 22): kind -> (record
    index, force (3,) N and moment (3,) N m about the CoM in the link frame, von Mises of
    every element (ne,) Pa). ``A`` (n_t, 3, 3) the link's rotations."""
    out = {}
    for kind in SNAPSHOT_KINDS:
        k = rec.kinds.index(kind)
        F = rec.contact.force_global[:, k, li]
        i = int(np.argmax(np.linalg.norm(F, axis=1)))
        Fb, Mb = A[i].T @ F[i], A[i].T @ rec.contact.moment_global[i, k, li]
        out[kind] = (i, Fb, Mb, clamped_static_von_mises(fe, KIND_SETS[kind], Fb, Mb))
    return out


FORCINGS = ("every_step", "records")  # the loads that drive the modal equations


def load_kind(rec: RunRecord) -> str:
    """How a record's loads vary between its samples, for the Duhamel recurrence: ``held``
    when it holds every step (each step's load acted unchanged over it, as the simulation
    applies it), ``linear`` for samples of a varying load (the output-step records)."""
    spacing = rec.time[1] - rec.time[0]
    return "held" if abs(spacing - rec.info.dt) <= 1e-9 * rec.info.dt else "linear"


def forcing_record(rec: RunRecord, link: int, forcing: str = "auto") -> tuple[RunRecord, str]:
    """The record whose loads drive ``link``'s modal equations, and its name: the every-step
    records if the link was recorded at every step (``auto`` or ``every_step``), else the
    output-step records (``records``, or ``auto`` without every-step records of the link)."""
    every = rec.every_step
    has_every = every is not None and link in list(every.contact.link_number)
    if forcing not in ("auto",) + FORCINGS:
        raise ParameterError(f"forcing = {forcing!r}: must be one of auto, "
                             f"{', '.join(FORCINGS)}")
    if forcing == "every_step" and not has_every:
        raise ParameterError(f"link = {link}: not recorded at every step in this run "
                             "(simulation.record_links); use forcing = records")
    if forcing == "records" or not has_every:
        return rec, "records"
    return every, "every_step"


def check_stress_options(stress: str, stress_modes: int | None) -> int:
    """The dynamic mode count of route ``stress`` (``ls.ROUTES``): ``stress_modes`` checked,
    or the route's default (``ls.STRESS_MODES``)."""
    if stress not in ls.ROUTES:
        raise ParameterError(f"stress = {stress!r}: must be one of {', '.join(ls.ROUTES)}")
    n = ls.STRESS_MODES[stress] if stress_modes is None else stress_modes
    if not (isinstance(n, (int, np.integer)) and not isinstance(n, bool)
            and 1 <= n <= ls.MAX_STRESS_MODES):
        raise ParameterError(f"stress_modes = {n!r}: must lie in [1, {ls.MAX_STRESS_MODES}]")
    return int(n)


def require_every_step(rec: RunRecord, link: int, what: str) -> None:
    """Refuse ``what`` (the corrected stress, the reference) for a link the run did not
    record at every step: it needs the loads of every step."""
    every = rec.every_step
    recorded = [] if every is None else [int(x) for x in every.contact.link_number]
    if link not in recorded:
        have = ", ".join(map(str, recorded)) or "none"
        raise ParameterError(
            f"link = {link}: {what} needs the link's loads at every step, and this run "
            f"recorded links {have} at every step; run again with --record-links including "
            f"{link} (or post-process with --stress modal, the paper's route)")


def postprocess_link(rec: RunRecord, link: int = 50, n_modes: int = 10, mesh: str = "paper",
                     all_links: bool = False, stage=None, forcing: str = "auto",
                     stress: str = "corrected", stress_modes: int | None = None,
                     reference: bool = False) -> LinkPost:
    """Post-process ``link`` of the run ``rec``, its modal equations driven by the loads of
    ``forcing_record(rec, link, forcing)``; with ``all_links`` also the modal forces and
    coordinates of every link (from the output-step records) and the clamped static
    snapshots. ``stage(name)``, if given, is called as each of ``STAGES`` starts.

    ``n_modes`` (1-10) modes carry the paper's route; the reported stress is ``stress``
    (corrected: sigma_qs plus ``stress_modes`` dynamic modes, default 80; modal: the paper's
    route itself); ``reference`` adds the full-FE reference (``ls.full_fe_reference``).
    The corrected stress and the reference need the link's every-step records."""
    stage = stage or (lambda name: None)
    rec.topology.check_link(link)
    n_stress = check_stress_options(stress, stress_modes)
    if stress == "corrected" or reference:
        require_every_step(rec, link, "the corrected stress" if stress == "corrected"
                           else "the full-FE reference")
        if forcing == "records":
            raise ParameterError("forcing = records: the corrected stress and the reference "
                                 "take the every-step loads; use --stress modal")
    src, used = forcing_record(rec, link, forcing)
    if len(src.time) < 2:
        raise ParameterError(f"results: {len(src.time)} record(s); the modal response needs "
                             "at least 2 (a longer run)")
    zeta = modal_damping_ratios(n_modes)  # refuses n_modes outside Table II's [1, 10]
    params = rec.params
    stage("FE link and modes")
    fe = build_link(params.link, mesh)
    if stress == "corrected":  # what would not fit is refused before the long work
        ls.check_memory(fe, n_stress, N_COMPONENTS, len(src.time))
    if reference:
        ls.check_reference(fe, len(src.time), N_COMPONENTS)
    modes = link_modes(fe, n_modes)  # consistent mass only: no lumped solve needed here
    ml = ModalLink.from_fe(fe, modes)
    li = src.link_index(link)
    t = src.time
    stage("joint reactions")
    rx = link_reactions(src)
    com = fe.props.center_of_mass
    pitch = params.link.geometry.pitch
    groups, singles, A = link_modal_forces(src, ml, rx, li, com, pitch)
    w = modes.omega
    total = sum(groups.values())
    P_dyn, _ = duhamel_recursive(float(t[1] - t[0]), total, w, zeta, load=load_kind(src))
    P_sta = sum(groups[g] for g in STATIC_ORIGINS) / w**2
    stage("stresses")
    sm = link_stress_modes(fe, modes)  # (K, ne, 6)
    picks = element_picks(fe)
    s_dyn, s_sta = pick_stresses(P_dyn, sm, picks), pick_stresses(P_sta, sm, picks)
    vm_dyn_all = _peak_von_mises(P_dyn, sm)
    vm_sta_all = _peak_von_mises(P_sta, sm)
    r_f, r_m = newton_euler_residual(src, rx)
    peak_f = float(max(np.abs(rx.rear_force).max(), np.abs(rx.front_force).max()))
    every, snaps = None, None
    if all_links:
        stage("every link")
        rx_all = rx if src is rec else link_reactions(rec)
        g_all, Pd_all, Ps_all = all_links_modal(rec, ml, rx_all, com, pitch, w, zeta)
        every = {"groups": g_all, "P_dynamic": Pd_all, "P_static": Ps_all,
                 "links": np.asarray(rec.contact.link_number), "time": rec.time}
        stage("static snapshots")
        snaps = static_snapshots(src, fe, li, A)
    modal = (s_dyn, s_sta, vm_dyn_all, vm_sta_all)
    histories, ref = (ls.StressHistory(P_dyn, sm), ls.StressHistory(P_sta, sm)), None
    if stress == "corrected" or reference:
        stage("corrected stresses")
        c = ls.load_components(link_loads(src, rx, li, com, pitch))
        dt = float(t[1] - t[0])
        basis = None
        if stress == "corrected":
            model = ls.stress_model(fe, n_stress)
            basis = model.basis
            histories = (ls.route_stress(model, "corrected", c, dt, load_kind(src)),
                         ls.route_stress(model, "quasi_static", c, dt))
            idx = list(picks.values())
            s_dyn, s_sta = histories[0].at(idx), histories[1].at(idx)
            vm_dyn_all, vm_sta_all = histories[0].peaks(), histories[1].peaks()
        if reference:
            stage("full-FE reference")
            ref = ls.full_fe_reference(fe, c, dt, picks, load_kind(src), basis=basis)
    node = fe.mesh.picks["node_696_pin_longitudinal"]
    phi_node = modes.shapes.reshape(-1, 3, n_modes)[node]  # (3, K)
    At = np.swapaxes(A, -1, -2)
    return LinkPost(link, t, {**groups, **singles}, P_dyn, P_sta, picks, s_dyn, s_sta,
                    vm_dyn_all, vm_sta_all, modes.frequencies_hz, zeta,
                    float(np.abs(r_f[1:]).max()), float(np.abs(r_m[1:]).max()), peak_f,
                    P_dyn @ phi_node.T, P_sta @ phi_node.T,
                    np.einsum("tij,tj->ti", At, rx.rear_force[:, li]),
                    np.einsum("tij,tj->ti", At, rx.front_force[:, li]), used, every, snaps,
                    stress, n_stress if stress == "corrected" else n_modes, *modal,
                    histories, ref)


def element_picks(fe: LinkFE) -> dict[str, int]:
    """The named elements of the link's mesh (the paper's 865, 834, 1354): name -> index."""
    return {k: v for k, v in fe.mesh.picks.items() if k.startswith("element_")}


def pick_stresses(P: np.ndarray, sm: np.ndarray, picks: dict[str, int]) -> np.ndarray:
    """Stresses (..., n_picks, 6) Pa of the elements ``picks`` for modal coordinates
    P (..., K) and stress modes sm (K, ne, 6)."""
    return np.einsum("...k,kei->...ei", P, sm[:, list(picks.values())])


def _peak_von_mises(P: np.ndarray, sm: np.ndarray, chunk: int = 256) -> np.ndarray:
    """Peak over time of the von Mises stress of every element (ne,), Pa."""
    peak = np.zeros(sm.shape[1])
    flat = sm.reshape(len(sm), -1)
    for i in range(0, len(P), chunk):
        s = (P[i:i + chunk] @ flat).reshape(-1, sm.shape[1], 6)
        peak = np.maximum(peak, von_mises(s).max(0))
    return peak


def every_link_named_peaks(rec: RunRecord, n_modes: int = 10, mesh: str = "paper") -> dict:
    """Peak dynamic and static stress (the paper's measure) of the named elements of every
    link of ``rec`` (e.g. its every-step records of many links), the modal equations driven
    by ``rec``'s loads: {pick: {"dynamic": (L,), "static": (L,)}} Pa, links in
    ``rec.contact.link_number`` order."""
    params = rec.params
    fe = build_link(params.link, mesh)
    modes = link_modes(fe, n_modes)
    ml = ModalLink.from_fe(fe, modes)
    _, P_dyn, P_sta = all_links_modal(rec, ml, link_reactions(rec), fe.props.center_of_mass,
                                      params.link.geometry.pitch, modes.omega,
                                      modal_damping_ratios(n_modes))
    sm = link_stress_modes(fe, modes)
    picks = element_picks(fe)
    stress = {"dynamic": pick_stresses(P_dyn, sm, picks),  # (n, L, n_picks, 6)
              "static": pick_stresses(P_sta, sm, picks)}
    return {name: {kind: paper_measure(name)(s[..., j, :]).max(0) for kind, s in stress.items()}
            for j, name in enumerate(picks)}


def summary(post: LinkPost) -> dict:
    """postproc_summary.json: peaks of the named elements, ratios, residuals, force shares."""
    out = {"link": post.link, "forcing": post.forcing,
           "forcing_dt_s": float(post.time[1] - post.time[0]),
           "frequencies_hz": post.frequencies_hz.tolist(),
           "damping_ratio": post.damping.tolist(),
           "newton_euler_force_residual_N": post.ne_force_residual,
           "newton_euler_moment_residual_Nm": post.ne_moment_residual,
           "peak_joint_force_N": post.peak_joint_force,
           "stress_route": {"route": post.stress_route, "dynamic_modes": post.stress_modes,
                            "static": STATIC_MEANING[post.stress_route]},
           "elements": _named_peaks(post.picks, post.stress_dynamic, post.stress_static)}
    if post.stress_route != "modal":
        out["elements_paper_route"] = _named_peaks(post.picks, post.stress_modal_dynamic,
                                                   post.stress_modal_static)
        out["peak_ratio_over_elements_paper_route"] = _ratio_spread(
            post.peak_vm_modal_dynamic, post.peak_vm_modal_static)
    if post.reference is not None:
        out["reference"] = reference_summary(post)
    rms = {g: float(np.sqrt(np.mean(post.modal_forces[g] ** 2)))
           for g in ("contact", "joints", "gravity", "inertia", "centrifugal")}
    tot = sum(rms.values()) or 1.0
    out["modal_force_share"] = {g: v / tot for g, v in rms.items()}
    if post.all_links is not None:
        Pd, Ps = post.all_links["P_dynamic"], post.all_links["P_static"]
        r = np.abs(Pd).max(0) / np.maximum(np.abs(Ps).max(0), 1e-300)  # (n_links, K)
        out["all_links_peak_modal_ratio"] = {
            "median": float(np.median(r)), "max": float(r.max()),
            "link_of_max": int(post.all_links["links"][np.unravel_index(r.argmax(),
                                                                         r.shape)[0]])}
    out["peak_ratio_over_elements"] = _ratio_spread(post.peak_vm_dynamic, post.peak_vm_static)
    return out


STATIC_MEANING = {
    "corrected": "sigma_qs, the inertia-relief static FE response to the loads at each instant",
    "modal": "the paper's static approach, (contact + joints + gravity) / omega^2 on the modes"}
N_COMPONENTS = len(component_names())  # the load components of the corrected route (39)
STRESSED = 0.2  # elements above this share of the largest peak enter the spreads


def _named_peaks(picks: dict, dynamic: np.ndarray, static: np.ndarray) -> dict:
    """Per named element: peaks of the paper's measure and of von Mises, dynamic and
    static, and their ratio; stresses (n_t, n_pick, 6) Pa."""
    out = {}
    for j, name in enumerate(picks):
        measure = paper_measure(name)
        dyn = float(measure(dynamic[:, j]).max())
        sta = float(measure(static[:, j]).max())
        out[name] = {"measure": measure.__name__, "peak_dynamic_Pa": dyn,
                     "peak_static_Pa": sta, "ratio_dynamic_static": dyn / sta
                     if sta > 0 else None,
                     "peak_von_mises_dynamic_Pa": float(von_mises(dynamic[:, j]).max()),
                     "peak_von_mises_static_Pa": float(von_mises(static[:, j]).max())}
    return out


def _ratio_spread(dynamic: np.ndarray, static: np.ndarray) -> dict:
    """Peak dynamic over peak static von Mises of every element: min, median, max, and the
    median over the stressed elements (static peak above ``STRESSED`` of the largest)."""
    ratio = dynamic / np.maximum(static, 1e-300)
    sel = static >= STRESSED * static.max()
    return {"min": float(ratio.min()), "median": float(np.median(ratio)),
            "max": float(ratio.max()), "median_stressed": float(np.median(ratio[sel]))}


def reference_summary(post: LinkPost) -> dict:
    """The reported and the paper's route against the full-FE reference: per named element
    the reference's peak and each route's peak / reference - 1; over the elements whose
    reference peak von Mises is above ``STRESSED`` of the largest, the median and range of
    each route's peak / reference."""
    ref = post.reference
    out = {"method": ref.method, "modes": ref.n_modes, "elements": {}, "over_elements": {}}
    routes = {post.stress_route: (post.stress_dynamic, post.peak_vm_dynamic)}
    if post.stress_route != "modal":
        routes["modal"] = (post.stress_modal_dynamic, post.peak_vm_modal_dynamic)
    for j, name in enumerate(post.picks):
        measure = paper_measure(name)
        r = float(measure(ref.stress[:, j]).max())
        out["elements"][name] = {"peak_reference_Pa": r, **{
            f"error_{route}": float(measure(h[:, j]).max()) / r - 1
            for route, (h, _) in routes.items()}}
    sel = ref.peak_von_mises >= STRESSED * ref.peak_von_mises.max()
    out["over_elements"]["n_elements"] = int(sel.sum())
    for route, (_, peaks) in routes.items():
        q = peaks[sel] / ref.peak_von_mises[sel]
        out["over_elements"][route] = {"median": float(np.median(q)), "min": float(q.min()),
                                       "max": float(q.max())}
    return out


def coupled_summary(rec: RunRecord, decoupled: dict) -> dict | None:
    """The coupled stresses of an ffrf run's link beside the decoupled ones (``decoupled``:
    :func:`summary` of the same link), for postproc_summary.json; None if the link is rigid.

    Per named element: the peak of the paper's measure from the coupled run's coordinates
    with the whole basis (``peak_coupled_Pa``) and with their free-free projection only
    (``peak_coupled_free_free_Pa``: the decoupled route's modes, so that the difference to
    ``peak_decoupled_dynamic_Pa`` is the coupling, not the basis), and the ratios."""
    fx, link = rec.flexible, int(decoupled["link"])
    if fx is None or link not in fx.link_number.tolist():
        return None
    from trackchain.postproc.compare import coupled_stresses

    full = coupled_stresses(rec, link)
    free = coupled_stresses(rec, link, free_only=True)
    out = {"link": link, "basis": rec.params.links.basis,
           "modes": int(fx.stress_modes_named.shape[0]),
           "free_modes": int(fx.free_projection.shape[0]), "elements": {}}
    for j, name in enumerate(str(x) for x in fx.pick_names):
        measure = paper_measure(name)
        d = decoupled["elements"][name]
        series = measure(full[:, j])
        peak, peak_free = float(series.max()), float(measure(free[:, j]).max())
        out["elements"][name] = {
            "measure": measure.__name__, "peak_coupled_Pa": peak,
            "time_of_peak_s": float(fx.time[int(series.argmax())]),
            "peak_coupled_free_free_Pa": peak_free,
            "peak_decoupled_dynamic_Pa": d["peak_dynamic_Pa"],
            "peak_static_Pa": d["peak_static_Pa"],
            "ratio_coupled_decoupled": peak / d["peak_dynamic_Pa"],
            "ratio_coupled_free_free_decoupled": peak_free / d["peak_dynamic_Pa"],
            "ratio_coupled_static": peak / d["peak_static_Pa"]}
    return out


def snapshot_summary(post: LinkPost) -> dict:
    """The static snapshots' instants, forces and peak von Mises (postproc_summary.json)."""
    return {kind: {"time_s": float(post.time[i]), "force_N": float(np.linalg.norm(F)),
                   "peak_von_mises_Pa": float(vm.max())}
            for kind, (i, F, _, vm) in (post.snapshots or {}).items()}


def to_record(post: LinkPost, run_id: str, summary: dict) -> s.PostprocRecord:
    """The :class:`trackchain.io.schema.PostprocRecord` of a post-processing with
    ``all_links`` (the content of ``postproc.h5``)."""
    if post.all_links is None or post.snapshots is None:
        raise ValueError("to_record: needs a post-processing with all_links=True")
    mf = post.modal_forces
    snaps = post.snapshots
    a = post.all_links
    return s.PostprocRecord(
        info=s.PostprocInfo(run_id=run_id, link=post.link, forcing=post.forcing,
                            trackchain_version=trackchain.__version__, summary=summary),
        time=post.time, frequencies_hz=post.frequencies_hz, damping_ratio=post.damping,
        modal_forces=s.ModalForces(**{f: mf[f] for f in s.ModalForces.__dataclass_fields__}),
        modal_coordinates=s.ModalCoordinates(post.P_dynamic, post.P_static),
        picks=s.Picks(np.array(list(post.picks)), np.array(list(post.picks.values())),
                      post.stress_dynamic, post.stress_static, post.stress_modal_dynamic,
                      post.stress_modal_static, post.node_displacement_dynamic,
                      post.node_displacement_static),
        reactions=s.Reactions(post.rear_force_link, post.front_force_link),
        elements=s.Elements(post.peak_vm_dynamic, post.peak_vm_static,
                            post.peak_vm_modal_dynamic, post.peak_vm_modal_static),
        all_links=s.AllLinks(a["time"], a["links"], a["P_dynamic"], a["P_static"]),
        snapshots=s.Snapshots(np.array(list(snaps)),
                              np.array([post.time[v[0]] for v in snaps.values()]),
                              np.array([v[1] for v in snaps.values()]),
                              np.array([v[2] for v in snaps.values()]),
                              np.array([v[3] for v in snaps.values()])),
        corrected=None if post.stress_route != "corrected" else s.CorrectedRecord(
            post.histories[0].coefficients[:, :N_COMPONENTS],
            post.histories[0].coefficients[:, N_COMPONENTS:]),
        reference=None if post.reference is None else s.ReferenceRecord(
            post.reference.stress, post.reference.peak_von_mises))
