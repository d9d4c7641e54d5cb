"""Fatigue damage per element (beyond the paper; docs/link-stress.md section 18): rainflow counting
(ASTM E1049-85, the ``rainflow`` package) of a signed scalar of each element's stress history
and Miner's sum over the cycles with the S-N curve of ``[fatigue]``
(:class:`trackchain.params.Fatigue`).

The stress history of an element is ``sigma(t) = sum_k P_k(t) sigma_k`` (its stress modes,
docs/link-stress.md section 13); the post-processor does not store it for every element, so
:func:`modal_element_damage` builds it from the modal coordinates chunk by chunk. Damage is
that of the history given: for a post-processed run, per ``t_end`` of simulated driving.
Pure numpy and ``rainflow``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import rainflow

from trackchain.fe_link.stress import von_mises
from trackchain.params import FATIGUE_MEASURES, Fatigue, ParameterError

CHUNK_VALUES = 4_000_000  # stress values (steps x elements x 6) built at a time


# --------------------------------------------------------------------------------------------
# One history
# --------------------------------------------------------------------------------------------
def turning_points(history: np.ndarray) -> np.ndarray:
    """The reversals of a 1-D history (the first and last points included, plateaus merged):
    the points the rainflow count depends on (``rainflow.reversals`` keeps the same ones;
    filtering them with numpy first only makes the count faster)."""
    x = np.asarray(history, dtype=float).ravel()
    if len(x) < 3:
        return x
    x = x[np.concatenate(([True], np.diff(x) != 0))]  # merge plateaus
    if len(x) < 3:
        return x
    d = np.diff(x)
    keep = np.concatenate(([True], d[:-1] * d[1:] < 0, [True]))
    return x[keep]


def cycles(history: np.ndarray) -> np.ndarray:
    """Rainflow cycles of a 1-D history, ASTM E1049-85 (``rainflow.extract_cycles``):
    (n_cycles, 3) with columns range, mean and count (1.0 a full cycle, 0.5 a half)."""
    out = [c[:3] for c in rainflow.extract_cycles(turning_points(history))]
    return np.array(out, dtype=float).reshape(-1, 3)


def equivalent_amplitude(ranges: np.ndarray, means: np.ndarray, sn: Fatigue) -> np.ndarray:
    """The fully reversed amplitude of cycles of ``ranges`` and ``means`` (Pa) after the
    mean stress correction of ``sn``: Goodman S_a / (1 - S_m / R_m) for tensile means (inf
    for a mean at or above R_m), the amplitude itself for compressive means or ``none``."""
    amp = 0.5 * np.asarray(ranges, dtype=float)
    if sn.mean_stress_correction == "none":
        return amp
    m = np.maximum(np.asarray(means, dtype=float), 0.0)
    with np.errstate(divide="ignore"):
        return np.where(m < sn.ultimate_strength, amp / (1.0 - m / sn.ultimate_strength),
                        np.inf)


def cycles_to_failure(amplitude: np.ndarray, sn: Fatigue) -> np.ndarray:
    """N(S) = N_ref (S_ref / S)^m of equivalent amplitudes S (Pa); inf at or below the
    cut-off (no damage)."""
    S = np.asarray(amplitude, dtype=float)
    with np.errstate(divide="ignore", over="ignore"):
        N = sn.reference_cycles * (sn.reference_amplitude / S) ** sn.slope
    return np.where(S > sn.cutoff_amplitude, N, np.inf)


def basquin_damage(amplitude: np.ndarray, sn: Fatigue) -> np.ndarray:
    """1 / N(S) on the Basquin line, without the cut-off: (S / S_ref)^m / N_ref."""
    with np.errstate(over="ignore"):
        return (np.asarray(amplitude, dtype=float) / sn.reference_amplitude) ** sn.slope \
            / sn.reference_cycles


def cycle_damage(cyc: np.ndarray, sn: Fatigue) -> np.ndarray:
    """Miner's damage of each cycle of :func:`cycles`: count / N(S), zero at or below the
    cut-off (inf for a mean at or above R_m with Goodman)."""
    amp = equivalent_amplitude(cyc[:, 0], cyc[:, 1], sn)
    return np.where(amp > sn.cutoff_amplitude, cyc[:, 2] * basquin_damage(amp, sn), 0.0)


def miner_damage(history: np.ndarray, sn: Fatigue) -> float:
    """Miner's sum of a 1-D signed stress history (Pa) with the S-N curve ``sn``."""
    return float(cycle_damage(cycles(history), sn).sum())


# --------------------------------------------------------------------------------------------
# Stress measures
# --------------------------------------------------------------------------------------------
def principal_extremes(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The largest and smallest principal stresses (...,) of Voigt stresses (..., 6), Pa,
    in closed form (the trigonometric solution of the characteristic cubic: far faster than
    an eigen-solver on millions of tensors, to about 1e-8 of the deviatoric norm)."""
    sx, sy, sz, txy, tyz, tzx = np.moveaxis(np.asarray(s, dtype=float), -1, 0)
    q = (sx + sy + sz) / 3.0
    dx, dy, dz = sx - q, sy - q, sz - q
    p2 = (dx * dx + dy * dy + dz * dz + 2.0 * (txy * txy + tyz * tyz + tzx * tzx)) / 6.0
    p = np.sqrt(p2)
    safe = np.where(p > 0, p, 1.0)
    det = (dx * (dy * dz - tyz * tyz) - txy * (txy * dz - tyz * tzx)
           + tzx * (txy * tyz - dy * tzx))
    r = np.clip(det / (2.0 * safe**3), -1.0, 1.0)
    phi = np.arccos(r) / 3.0
    s1 = q + 2.0 * p * np.cos(phi)
    s3 = q + 2.0 * p * np.cos(phi + 2.0 * np.pi / 3.0)
    return s1, s3


def signed_measure(s: np.ndarray, measure: str) -> np.ndarray:
    """The signed scalar (...,) of Voigt stresses (..., 6) that is rainflow counted, Pa:
    ``signed_von_mises`` (von Mises with the sign of the principal stress of largest
    magnitude), ``trace_signed_von_mises`` (with the sign of the hydrostatic stress) or
    ``max_principal`` (sigma_1). docs/link-stress.md section 18 says why."""
    if measure not in FATIGUE_MEASURES:
        raise ParameterError(f"measure = {measure!r}: must be one of "
                             f"{', '.join(FATIGUE_MEASURES)}")
    if measure == "max_principal":
        return principal_extremes(s)[0]
    vm = von_mises(s)
    if measure == "trace_signed_von_mises":
        sign = np.where(s[..., 0] + s[..., 1] + s[..., 2] < 0, -1.0, 1.0)
    else:
        s1, s3 = principal_extremes(s)
        sign = np.where(s1 + s3 < 0, -1.0, 1.0)  # |s3| > |s1|: compression dominates
    return sign * vm


# --------------------------------------------------------------------------------------------
# Every element
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ElementDamage:
    """Per element (ne,): Miner's damage of the history, the same without the cut-off
    (every cycle on the Basquin line: defined wherever the history has cycles, so that two
    histories compare where the cut-off leaves both undamaged), the largest equivalent
    amplitude of its cycles (Pa) and the cycles above the cut-off (halves as 0.5)."""

    damage: np.ndarray
    damage_no_cutoff: np.ndarray
    peak_amplitude: np.ndarray
    damaging_cycles: np.ndarray


def _columns_damage(series: np.ndarray, sn: Fatigue, out: ElementDamage, start: int) -> None:
    """Rainflow and Miner of each column of ``series`` (n_t, c) into ``out`` from ``start``."""
    for j in range(series.shape[1]):
        cyc = cycles(series[:, j])
        amp = equivalent_amplitude(cyc[:, 0], cyc[:, 1], sn)
        per_cycle = cyc[:, 2] * basquin_damage(amp, sn)
        above = amp > sn.cutoff_amplitude
        out.damage[start + j] = float(per_cycle[above].sum())
        out.damage_no_cutoff[start + j] = float(per_cycle.sum())
        out.peak_amplitude[start + j] = float(amp.max(initial=0.0))
        out.damaging_cycles[start + j] = float(cyc[above, 2].sum())


def _empty(ne: int) -> ElementDamage:
    return ElementDamage(np.zeros(ne), np.zeros(ne), np.zeros(ne), np.zeros(ne))


def element_damage(stress_histories: np.ndarray, sn: Fatigue,
                   measure: str | None = None) -> ElementDamage:
    """Miner's damage of every element of stress histories (n_steps, n_elements, 6) Pa
    (Voigt), each element's ``measure`` (default ``sn.measure``) rainflow counted."""
    s = np.asarray(stress_histories, dtype=float)
    if s.ndim != 3 or s.shape[-1] != 6:
        raise ValueError(f"stress_histories: shape {s.shape}, expected (n_steps, "
                         "n_elements, 6)")
    out = _empty(s.shape[1])
    _columns_damage(signed_measure(s, measure or sn.measure), sn, out, 0)
    return out


def modal_element_damage(P: np.ndarray, stress_modes: np.ndarray, sn: Fatigue,
                         measure: str | None = None, chunk: int | None = None
                         ) -> ElementDamage:
    """:func:`element_damage` of the histories sigma(t) = sum_k P_k(t) sigma_k of every
    element, from modal coordinates P (n_steps, K) and stress modes (K, ne, 6), built
    ``chunk`` elements at a time (default: about ``CHUNK_VALUES`` stresses), counted by the
    compiled kernel (:func:`trackchain.postproc.kernels.element_peaks_and_damage`, the same
    count as :func:`element_damage`'s ``rainflow`` package to round-off)."""
    from trackchain.postproc.kernels import element_peaks_and_damage

    P = np.asarray(P, dtype=float)
    K, ne, _ = stress_modes.shape
    if P.ndim != 2 or P.shape[1] != K:
        raise ValueError(f"P: shape {P.shape}, expected (n_steps, {K})")
    if measure is not None and measure not in FATIGUE_MEASURES:
        raise ParameterError(f"measure = {measure!r}: must be one of "
                             f"{', '.join(FATIGUE_MEASURES)}")
    chunk = chunk or max(1, CHUNK_VALUES // (6 * max(len(P), 1)))
    out = _empty(ne)
    PT = np.ascontiguousarray(P.T)
    for e0 in range(0, ne, chunk):
        sm = stress_modes[:, e0:e0 + chunk]
        _, res = element_peaks_and_damage(sm.reshape(K, -1).T @ PT, sn, measure)
        for j, a in enumerate((out.damage, out.damage_no_cutoff, out.peak_amplitude,
                               out.damaging_cycles)):
            a[e0:e0 + sm.shape[1]] = res[:, j]
    return out


def damage_ratio(dynamic: np.ndarray, static: np.ndarray) -> np.ndarray:
    """Dynamic over static damage per element: inf where only the dynamic history does
    damage, NaN where neither does."""
    d, s = np.asarray(dynamic, dtype=float), np.asarray(static, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = d / s
    return np.where(s > 0, r, np.where(d > 0, np.inf, np.nan))


# --------------------------------------------------------------------------------------------
# A post-processed link
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class LinkFatigue:
    """Fatigue of a post-processed link: dynamic and static :class:`ElementDamage`, their
    ratios (ne,) with and without the cut-off, the named elements (name -> index), the
    duration of the history (s), the S-N curve used and the forcing of the modal
    equations."""

    link: int
    dynamic: ElementDamage
    static: ElementDamage
    ratio: np.ndarray
    ratio_no_cutoff: np.ndarray
    picks: dict[str, int]
    duration_s: float
    sn: Fatigue
    forcing: str


def link_damage(dynamic: tuple, static: tuple, sn: Fatigue, measure: str | None = None
                ) -> tuple[ElementDamage, ElementDamage, np.ndarray, np.ndarray]:
    """Dynamic and static damage of every element and their ratios (:func:`damage_ratio`)
    with and without the cut-off, from the dynamic and static stress histories, each
    (coefficients (n_steps, m), shapes (m, ne, 6) Pa): sigma(t) = coefficients @ shapes
    (modal coordinates and stress modes, or any route of postproc.link_stress)."""
    dyn = modal_element_damage(*dynamic, sn, measure)
    sta = modal_element_damage(*static, sn, measure)
    return (dyn, sta, damage_ratio(dyn.damage, sta.damage),
            damage_ratio(dyn.damage_no_cutoff, sta.damage_no_cutoff))


def link_fatigue(post, params) -> LinkFatigue:
    """The fatigue damage of the link of ``post`` (:class:`postproc.pipeline.LinkPost`) with
    ``params.fatigue``, from the reported route's dynamic and static stress histories
    (``post.histories``: the corrected stress and sigma_qs by default, the same from which
    its named elements' stresses were taken)."""
    dyn_h, sta_h = post.histories
    dyn, sta, ratio, ratio_nc = link_damage((dyn_h.coefficients, dyn_h.shapes),
                                            (sta_h.coefficients, sta_h.shapes), params.fatigue)
    return LinkFatigue(post.link, dyn, sta, ratio, ratio_nc, dict(post.picks),
                       float(post.time[-1] - post.time[0]), params.fatigue, post.forcing)


def _finite(x: float) -> float | None:
    """JSON-safe: None for inf and NaN."""
    return float(x) if np.isfinite(x) else None


def _element(f: LinkFatigue, e: int) -> dict:
    hours = f.duration_s / 3600.0
    d, s = float(f.dynamic.damage[e]), float(f.static.damage[e])
    return {"element": int(e), "damage_dynamic": d, "damage_static": s,
            "ratio_dynamic_static": _finite(f.ratio[e]),
            "damage_no_cutoff_dynamic": float(f.dynamic.damage_no_cutoff[e]),
            "damage_no_cutoff_static": float(f.static.damage_no_cutoff[e]),
            "ratio_no_cutoff_dynamic_static": _finite(f.ratio_no_cutoff[e]),
            "damage_rate_dynamic_per_h": d / hours, "damage_rate_static_per_h": s / hours,
            "life_dynamic_h": hours / d if d > 0 else None,
            "life_static_h": hours / s if s > 0 else None,
            "peak_amplitude_dynamic_Pa": float(f.dynamic.peak_amplitude[e]),
            "peak_amplitude_static_Pa": float(f.static.peak_amplitude[e]),
            "damaging_cycles_dynamic": float(f.dynamic.damaging_cycles[e]),
            "damaging_cycles_static": float(f.static.damaging_cycles[e])}


def _spread(r: np.ndarray) -> dict | None:
    return ({"min": float(r.min()), "median": float(np.median(r)), "max": float(r.max()),
             "elements": len(r)} if len(r) else None)


def fatigue_summary(f: LinkFatigue, wall_s: float | None = None) -> dict:
    """postproc_summary.json's ``fatigue``: the S-N curve, the named elements, the elements
    of largest dynamic and static damage, and counts and ratios over the elements. Damage
    is per ``duration_s`` of simulated time (the run); rates and lives per hour of it."""
    import dataclasses

    d, s, r = f.dynamic.damage, f.static.damage, f.ratio
    both = (d > 0) & (s > 0)
    out = {"link": f.link, "forcing": f.forcing, "duration_s": f.duration_s,
           "damage_per": f"the history of {f.duration_s:g} s (the run)",
           "sn_curve": {**dataclasses.asdict(f.sn), "stress": "amplitude (half the rainflow "
                        "range), Pa", "counting": "rainflow, ASTM E1049-85 (rainflow "
                        f"{rainflow.__version__})"},
           "elements": {name: _element(f, e) for name, e in f.picks.items()},
           "max_dynamic": _element(f, int(np.argmax(d))),
           "max_static": _element(f, int(np.argmax(s))),
           "total_damage_dynamic": float(d.sum()), "total_damage_static": float(s.sum()),
           "elements_damaged": {"dynamic": int((d > 0).sum()), "static": int((s > 0).sum()),
                                "both": int(both.sum()),
                                "dynamic_only": int(((d > 0) & (s == 0)).sum()),
                                "of": len(d)},
           "ratio_over_elements": _spread(r[both]),
           "ratio_no_cutoff_over_elements": _spread(f.ratio_no_cutoff[
               (f.dynamic.damage_no_cutoff > 0) & (f.static.damage_no_cutoff > 0)])}
    if wall_s is not None:
        out["wall_s"] = round(float(wall_s), 2)
    return out


def fatigue_record(f: LinkFatigue):
    """The ``fatigue/`` group of postproc.h5 (:class:`trackchain.io.schema.FatigueRecord`)."""
    from trackchain.io.schema import FatigueRecord

    d, s = f.dynamic, f.static
    return FatigueRecord(d.damage, s.damage, f.ratio, d.damage_no_cutoff, s.damage_no_cutoff,
                         f.ratio_no_cutoff, d.peak_amplitude, s.peak_amplitude,
                         d.damaging_cycles, s.damaging_cycles)
