"""Coupled (ffrf) against decoupled (rigid run + post-processing) results of the same case,
free of Exudyn: the test of the paper's decoupling assumption (docs/model.md, "Flexible
links").

Each quantity is compared as a percentage: the largest difference of the two time series
relative to the largest magnitude of the decoupled one (``max_diff_pct``), and the change of
the peak (``peak_diff_pct``). A ``baseline`` pair (two rigid runs that differ only in their
numerics) gives the spread the chaotic impacts cause on their own, against which the
coupled differences are to be read.
"""

from __future__ import annotations

import numpy as np

from trackchain.fe_link.stress import paper_measure
from trackchain.io.schema import PostprocRecord, RunRecord
from trackchain.topology import CHASSIS


def _pct(a: np.ndarray, b: np.ndarray) -> dict:
    """Differences of the series b against the reference a (same shape; leading axis
    time): largest difference and change of the peak magnitude, percent of a's peak."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    n = min(len(a), len(b))
    a, b = a[:n], b[:n]
    mag_a = np.linalg.norm(a, axis=-1) if a.ndim > 1 else np.abs(a)
    mag_b = np.linalg.norm(b, axis=-1) if b.ndim > 1 else np.abs(b)
    ref = float(mag_a.max(initial=0.0)) or 1.0
    diff = np.linalg.norm(b - a, axis=-1) if a.ndim > 1 else np.abs(b - a)
    return {"peak_reference": float(mag_a.max(initial=0.0)),
            "peak_compared": float(mag_b.max(initial=0.0)),
            "peak_diff_pct": 100.0 * (float(mag_b.max(initial=0.0)) / ref - 1.0),
            "max_diff_pct": 100.0 * float(diff.max(initial=0.0)) / ref,
            "rms_diff_pct": 100.0 * float(np.sqrt(np.mean(diff**2))) / ref if n else 0.0}


def coupled_stresses(rec: RunRecord, link: int, free_only: bool = False,
                     n_free: int | None = None) -> np.ndarray:
    """Named-element stresses (s, P, 6) Pa of ``link`` in an ffrf run, every step: from the
    whole basis, or with ``free_only`` from the projection on the free-free modes (the
    first ``n_free`` of them, default all)."""
    fx = rec.flexible
    i = fx.link_number.tolist().index(link)
    if free_only:
        n = fx.free_projection.shape[0] if n_free is None else min(n_free,
                                                                   fx.free_projection.shape[0])
        return np.einsum("tf,fpc->tpc", fx.free_modal_coordinates[:, i, :n],
                         fx.stress_modes_named[:n])
    return np.einsum("tm,mpc->tpc", fx.modal_coordinates[:, i], fx.stress_modes_named)


def compare_runs(ref: RunRecord, ref_post: PostprocRecord, other: RunRecord,
                 other_post: PostprocRecord, link: int) -> dict:
    """Differences of ``other`` (an ffrf run, or another rigid run for the baseline) and
    its post-processing against the decoupled reference ``ref`` (rigid) and ``ref_post``,
    for link ``link``: chassis velocity, the link's trajectory, the reactions of its two
    joints, its first three modal coordinates, the named elements' stresses (the paper's
    measures) and their dynamic/static ratios. Both post-processings must be of ``link``
    with every-step forcing (the same time axis as ``flexible/``)."""
    for p in (ref_post, other_post):
        if p.info.link != link:
            raise ValueError(f"post-processing of link {p.info.link}, expected {link}")
    c = ref.body_row(CHASSIS)
    out: dict = {"link": link, "links_compared": other.info.links,
                 "chassis_velocity_x": _pct(ref.bodies.velocity[:, c, 0],
                                            other.bodies.velocity[:, c, 0])}
    b = ref.body_row(link)
    traj_ref, traj = ref.bodies.position[:, b], other.bodies.position[:, b]
    span = float(np.ptp(traj_ref, axis=0).max()) or 1.0
    n = min(len(traj_ref), len(traj))
    out["link_trajectory"] = {"span_m": span, "max_diff_m": float(
        np.linalg.norm(traj[:n] - traj_ref[:n], axis=-1).max(initial=0.0)),
        "max_diff_pct_of_span": 100.0 * float(np.linalg.norm(
            traj[:n] - traj_ref[:n], axis=-1).max(initial=0.0)) / span}
    out["reaction_rear"] = _pct(ref_post.reactions.rear_force_link,
                                other_post.reactions.rear_force_link)
    out["reaction_front"] = _pct(ref_post.reactions.front_force_link,
                                 other_post.reactions.front_force_link)
    P_ref = ref_post.modal_coordinates.dynamic
    if other.flexible is not None and link in other.flexible.link_number.tolist():
        i = other.flexible.link_number.tolist().index(link)
        P = other.flexible.free_modal_coordinates[:, i]
        S = coupled_stresses(other, link)
        S_free = coupled_stresses(other, link, free_only=True)
        out["coupled"] = True
    else:  # a rigid run: its own decoupled post-processing
        P, S, S_free = other_post.modal_coordinates.dynamic, other_post.picks.stress_dynamic, None
        out["coupled"] = False
    out["modal_coordinates"] = {f"mode_{k + 1}": _pct(P_ref[:, k], P[:, k]) for k in range(3)}
    out["elements"] = {}
    for j, name in enumerate(str(x) for x in ref_post.picks.names):
        measure = paper_measure(name)
        dec = measure(ref_post.picks.stress_dynamic[:, j])
        sta = float(measure(ref_post.picks.stress_static[:, j]).max())
        e = {"measure": measure.__name__, "stress": _pct(dec, measure(S[:, j])),
             "ratio_dynamic_static_decoupled": float(dec.max()) / sta,
             "ratio_dynamic_static_compared": float(measure(S[:, j]).max()) / sta}
        if S_free is not None:
            e["stress_free_free_part"] = _pct(dec, measure(S_free[:, j]))
            e["ratio_dynamic_static_free_free_part"] = float(measure(S_free[:, j]).max()) / sta
        out["elements"][name] = e
    return out


def series_for_figure(ref: RunRecord, ref_post: PostprocRecord, other: RunRecord,
                      other_post: PostprocRecord, link: int) -> dict:
    """The time series :func:`trackchain.visuals.compare.draw_comparison` draws: name ->
    (time (n,), decoupled (n,), compared (n,), unit)."""
    c = ref.body_row(CHASSIS)
    b = ref.body_row(link)
    out = {"chassis velocity x": (ref.time, ref.bodies.velocity[:, c, 0],
                                  other.bodies.velocity[:, c, 0], "m/s"),
           f"link {link} height y": (ref.time, ref.bodies.position[:, b, 1],
                                     other.bodies.position[:, b, 1], "m")}
    t = ref_post.time
    for side, name in (("rear", "rear_force_link"), ("front", "front_force_link")):
        out[f"{side} joint reaction |F|"] = (
            t, np.linalg.norm(getattr(ref_post.reactions, name), axis=-1),
            np.linalg.norm(getattr(other_post.reactions, name), axis=-1), "N")
    coupled = other.flexible is not None and link in other.flexible.link_number.tolist()
    if coupled:
        i = other.flexible.link_number.tolist().index(link)
        P = other.flexible.free_modal_coordinates[:, i]
        S = coupled_stresses(other, link)
    else:
        P, S = other_post.modal_coordinates.dynamic, other_post.picks.stress_dynamic
    for k in range(3):
        out[f"modal coordinate {k + 1}"] = (t, ref_post.modal_coordinates.dynamic[:, k],
                                            P[:, k], "kg^0.5 m")
    for j, name in enumerate(str(x) for x in ref_post.picks.names):
        measure = paper_measure(name)
        label = "max shear" if "shear" in name else "von Mises"
        nice = name.replace("element_", "element ").replace("_", " ")
        out[f"{label}, {nice}"] = (t, measure(ref_post.picks.stress_dynamic[:, j]),
                                   measure(S[:, j]), "Pa")
    return out
