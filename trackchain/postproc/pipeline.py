"""The post-processing of one link of a saved run: reactions, modal forces by origin, modal
response (dynamic) and the static approach, element stresses (MODEL.md sections 6-10).

Dynamic: P'' + 2 zeta w P' + w^2 P = Q with all origins (Duhamel, exact recurrence).
Static (the paper's comparison): P = Q / w^2 with the contact, joint and gravity forces only
(no inertia or centrifugal terms).
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

from trackchain.fe_link.link import build_link, link_modes, link_stress_modes, paper_reference
from trackchain.fe_link.stress import max_shear, von_mises
from trackchain.kinematics import rotation_from_ep
from trackchain.params import ParameterError, params_from_dict
from trackchain.postproc.equilibrium import link_reactions, newton_euler_residual
from trackchain.postproc.modal_forces import KIND_SETS, ModalLink, modal_forces
from trackchain.postproc.modal_response import duhamel_recursive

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
    all_links: dict | None = None  # groups (n_t, n_links, K), P_dynamic, P_static


def link_modal_forces(res: dict, ml: ModalLink, rx, li: int, com: np.ndarray, pitch: float
                      ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray], np.ndarray]:
    """Modal forces (n_t, K) of link index ``li``: (groups, single origins, rotation A)."""
    links = list(res["contact/link_number"])
    link = links[li]
    row = list(res["bodies/number"]).index(link)
    A = rotation_from_ep(res["bodies/euler_parameters"][:, row])
    kinds = [k.decode() if isinstance(k, bytes) else k for k in res["contact/kinds"]]
    arm = {"rear": np.einsum("tij,j->ti", A, np.array([-pitch / 2, 0, 0]) - com),
           "front": np.einsum("tij,j->ti", A, np.array([pitch / 2, 0, 0]) - com)}
    wrenches = {}
    for k, kind in enumerate(kinds):
        wrenches[f"contact:{kind}"] = (KIND_SETS[kind], res["contact/force_global"][:, k, li],
                                       res["contact/moment_global"][:, k, li])
    for end, F, M in (("rear", rx.rear_force[:, li], rx.rear_moment[:, li]),
                      ("front", rx.front_force[:, li], rx.front_moment[:, li])):
        wrenches[f"joint:{end}"] = (f"{end}_bore", F, M + np.cross(arm[end], F))
    Q = modal_forces(ml, A, res["bodies/acceleration"][:, row],
                     res["bodies/angular_velocity_body"][:, row],
                     res["bodies/angular_acceleration_body"][:, row], wrenches)
    groups = {"contact": sum(v for k, v in Q.items() if k.startswith("contact:")),
              "joints": Q["joint:rear"] + Q["joint:front"],
              "gravity": Q["gravity"], "inertia": Q["inertia"],
              "centrifugal": Q["centrifugal"]}
    return groups, {k: v for k, v in Q.items() if ":" in k}, A


def all_links_modal(res: dict, ml: ModalLink, rx, com, pitch, omega, zeta
                    ) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray]:
    """Modal forces by group (n_t, n_links, K) and dynamic / static modal coordinates of
    every link."""
    n_links = len(res["contact/link_number"])
    dt = float(res["time"][1] - res["time"][0])
    groups = None
    for li in range(n_links):
        g, _, _ = link_modal_forces(res, ml, rx, li, com, pitch)
        if groups is None:
            groups = {k: np.zeros((len(v), n_links, v.shape[1])) for k, v in g.items()}
        for k, v in g.items():
            groups[k][:, li] = v
    total = sum(groups.values())
    P_dyn, _ = duhamel_recursive(dt, total, omega, zeta)
    P_sta = sum(groups[g] for g in STATIC_ORIGINS) / omega**2
    return groups, P_dyn, P_sta


def postprocess_link(res: dict, link: int = 50, n_modes: int = 10, mesh: str = "paper",
                     all_links: bool = False) -> LinkPost:
    """Post-process ``link`` of the run in ``res`` (``read_results`` output); with
    ``all_links`` also the modal forces and coordinates of every link."""
    links = list(res["contact/link_number"])
    if link not in links:
        raise ParameterError(f"link = {link}: must be a link number in "
                             f"[{min(links)}, {max(links)}]")
    if not (1 <= n_modes <= 10):
        raise ParameterError(f"modes = {n_modes}: must lie in [1, 10] (Table II damping)")
    params = load_params_from(res)
    fe = build_link(params.link, mesh)
    modes = link_modes(fe, n_modes)  # consistent mass only: no lumped solve needed here
    ml = ModalLink.from_fe(fe, modes)
    li = links.index(link)
    t = res["time"]
    rx = link_reactions(res)
    com = fe.props.center_of_mass
    groups, singles, A = link_modal_forces(res, ml, rx, li, com, params.link.geometry.pitch)
    Q = singles
    table2 = paper_reference()["table2_experimental_modal_analysis"]
    zeta = np.array(table2["damping_ratio_percent"][:n_modes]) / 100
    w = modes.omega
    total = sum(groups.values())
    dt = float(t[1] - t[0])
    P_dyn, _ = duhamel_recursive(dt, total, w, zeta)
    P_sta = sum(groups[g] for g in STATIC_ORIGINS) / w**2
    sm = link_stress_modes(fe, modes)  # (K, ne, 6)
    picks = {k: v for k, v in fe.mesh.picks.items() if k.startswith("element_")}
    pick_idx = list(picks.values())
    s_dyn = np.einsum("tk,kei->tei", P_dyn, sm[:, pick_idx])
    s_sta = np.einsum("tk,kei->tei", P_sta, sm[:, pick_idx])
    vm_dyn_all = _peak_von_mises(P_dyn, sm)
    vm_sta_all = _peak_von_mises(P_sta, sm)
    r_f, r_m = newton_euler_residual(res, rx)
    peak_f = float(max(np.abs(rx.rear_force).max(), np.abs(rx.front_force).max()))
    groups_full = {**groups, **Q}
    every = None
    if all_links:
        g_all, Pd_all, Ps_all = all_links_modal(res, ml, rx, com, params.link.geometry.pitch,
                                                w, zeta)
        every = {"groups": g_all, "P_dynamic": Pd_all, "P_static": Ps_all,
                 "links": np.asarray(links)}
    node = fe.mesh.picks["node_696_pin_longitudinal"]
    phi_node = modes.shapes.reshape(-1, 3, n_modes)[node]  # (3, K)
    At = np.swapaxes(A, -1, -2)
    return LinkPost(link, t, groups_full, P_dyn, P_sta, picks, s_dyn, s_sta, vm_dyn_all,
                    vm_sta_all, modes.frequencies_hz, zeta,
                    float(np.abs(r_f[1:]).max()), float(np.abs(r_m[1:]).max()), peak_f,
                    P_dyn @ phi_node.T, P_sta @ phi_node.T,
                    np.einsum("tij,tj->ti", At, rx.rear_force[:, li]),
                    np.einsum("tij,tj->ti", At, rx.front_force[:, li]), every)


def _peak_von_mises(P: np.ndarray, sm: np.ndarray, chunk: int = 256) -> np.ndarray:
    """Peak over time of the von Mises stress of every element (ne,), Pa."""
    peak = np.zeros(sm.shape[1])
    flat = sm.reshape(len(sm), -1)
    for i in range(0, len(P), chunk):
        s = (P[i:i + chunk] @ flat).reshape(-1, sm.shape[1], 6)
        peak = np.maximum(peak, von_mises(s).max(0))
    return peak


def load_params_from(res: dict):
    """The parameter set a results file was produced with (validated again)."""
    return params_from_dict(json.loads(res["attrs"]["params_json"]))


def summary(post: LinkPost) -> dict:
    """postproc_summary.json: peaks of the named elements, ratios, residuals, force shares."""
    out = {"link": post.link, "frequencies_hz": post.frequencies_hz.tolist(),
           "damping_ratio": post.damping.tolist(),
           "newton_euler_force_residual_N": post.ne_force_residual,
           "newton_euler_moment_residual_Nm": post.ne_moment_residual,
           "peak_joint_force_N": post.peak_joint_force, "elements": {}}
    for j, name in enumerate(post.picks):
        measure = max_shear if "shear" in name else von_mises  # the paper's measure
        dyn = float(measure(post.stress_dynamic[:, j]).max())
        sta = float(measure(post.stress_static[:, j]).max())
        vm_d = float(von_mises(post.stress_dynamic[:, j]).max())
        vm_s = float(von_mises(post.stress_static[:, j]).max())
        out["elements"][name] = {"measure": measure.__name__, "peak_dynamic_Pa": dyn,
                                 "peak_static_Pa": sta, "ratio_dynamic_static": dyn / sta
                                 if sta > 0 else None, "peak_von_mises_dynamic_Pa": vm_d,
                                 "peak_von_mises_static_Pa": vm_s}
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
    ratio = post.peak_vm_dynamic / np.maximum(post.peak_vm_static, 1e-300)
    out["peak_ratio_over_elements"] = {"min": float(ratio.min()), "median": float(
        np.median(ratio)), "max": float(ratio.max())}
    return out
