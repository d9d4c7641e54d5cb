"""The duty cycle's life report (report.md, report.html, figures/), from life.json and the
segments' folders, in the form of the paper run's report (:mod:`trackchain.app.report`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from trackchain.app.report import Report, Row, Table, write_report


def _km(x: float | None) -> str:
    """A life in km; None (infinite: no damage counted) as such."""
    return f"{x:,.0f} km" if x is not None and np.isfinite(x) else "no damage"


def _dmg(x: float | None) -> str:
    """A damage; None (life.json's infinite: a cycle's mean at or above R_m) as such."""
    return "infinite" if x is None else f"{x:.3g}"


def _ratio(dynamic: float | None, static: float | None) -> str:
    """The dynamic over the static life, where both are finite and the static positive."""
    if dynamic is None or static is None or static <= 0 or not np.isfinite(dynamic):
        return ""
    return f"dynamic / static life {dynamic / static:.3g}"


def _spread(s: dict) -> str:
    return f"{_km(s['median'])} (runs: {_km(s['min'])} to {_km(s['max'])}, n = {s['n']})"


def life_tables(life: dict) -> list[Table]:
    """The life, by segment, per named location and the shortest-lived links."""
    w = life["weakest"]
    m0 = w["member0"]
    t1 = Table("Life over the mission", [
        Row("weakest link and location (run 0)", "", f"link {m0['link']}: {m0['location']}"),
        Row("its life, dynamic (the ensemble)", "", _spread(w["life_km"])),
        Row("the vehicle's life (each run's weakest)", "", _spread(life["vehicle_life_km"])),
        Row("the same location: static (sigma_qs) life", "",
            _km(w["life_km_static_same_location"]),
            _ratio(m0["life_km"], w["life_km_static_same_location"])),
        Row("the same location: Miner without the cut-off", "",
            _km(w["life_km_no_cutoff_same_location"])),
        Row("links' median life (over the links, per run)", "",
            _spread(life["link_life_km_median_over_links"])),
        Row("cycles across the segments' boundaries", "",
            f"{100 * w['boundary_share_of_damage']:.2g} % of the weakest location's damage "
            f"(once per {life['block_km']:g} km block)" if w["boundary_share_of_damage"]
            is not None else "no share: the weakest place's damage is infinite or none")],
        note=f"Stress: {life['stress']}. Every one of the {life['links']} links' "
        f"{life['elements']} elements counted. Start-up transient excluded from each run: "
        f"{life['transient']} (auto: the drive's settling and ramp, then 1.2 v / (mu g), "
        "the slip-limited acceleration; per segment below).")
    rows = []
    for s in life["by_segment"]:
        share = s["share_of_mission_damage_at_weakest"]
        rows.append(Row(f"{s['segment']}: {s['terrain']}, {s['manoeuvre']} at "
                        f"{s['speed_kmh']:.1f} km/h ({100 * s['distance_share']:.0f} % of the "
                        "distance)", "",
                        f"{_dmg(s['damage_per_km_at_weakest'])} per km at the weakest "
                        f"location; largest anywhere {_dmg(s['largest_damage_per_km_any_link'])}",
                        f"{100 * share:.1f} % of its mission damage" if share is not None
                        else "",
                        reason=f"speed {np.mean(s['mean_speed_mps']):.2f} m/s; "
                        f"{s['simulated_s']:g} s simulated ({s['counted_s']:g} s counted "
                        f"after {s['transient_s']:g} s, "
                        f"{np.mean(s['distance_m']):.1f} m); wall "
                        f"{np.mean(s['wall_s']):.0f} s a run"))
    t2 = Table("Damage per km by segment", rows, note="Per km of the segment's own driving; "
               "the share is of the mission's damage per km at the weakest location.")
    t3 = Table("Named locations (the paper's elements)", [
        Row(name, "", f"{d['location']}: weakest link {_spread(d['life_km_weakest_link'])}",
            f"static {_spread(d['life_km_static_weakest_link'])}",
            reason="typical link (1 / the links' mean damage per km) "
            f"{_spread(d['life_km_chain_mean'])}" if "life_km_chain_mean" in d else "")
        for name, d in life["named"].items()],
        note="Every link drives the same loop, so their spread in a short segment is mostly "
        "the road's sampling; the typical link's life, of the links' mean damage, converges "
        "with 84 times the history (docs/findings.md, 'Segments long enough?').")
    t_reg = Table("The weakest place of each part of the link", [
        Row(region, "", f"{_spread(d['life_km'])}", f"static {_km(d['life_km_static_member0'])}"
            f", without the cut-off {_km(d['life_km_no_cutoff_member0'])}",
            reason=f"run 0: link {d['link_member0']}, {d['location_member0']}; largest peak "
            f"{d['largest_peak_MPa_member0']:.0f} MPa, "
            f"{d['links_with_a_peak_above_ultimate_member0']} links with a peak at or above "
            "R_m")
        for region, d in life.get("by_region", {}).items()],
        note="Today's load introduction puts the ground's force on nine points of the "
        "grouser and each pin's force evenly on its bore (docs/link-stress.md): the elements "
        "next to them carry point-load peaks a patch load would not. A linear-elastic peak at "
        "or above R_m is beyond the model (the link would yield): Goodman then gives an "
        "infinite damage, a life of 0 km, which is no fatigue life.")
    per = {p["link"]: p for p in life["per_link"]}
    t4 = Table("Shortest-lived links (run 0)", [
        Row(f"link {k}", "", _spread(per[k]["life_km"]), f"static "
            f"{_km(per[k]['life_km_static_member0'])}", reason=per[k]["location_member0"])
        for k in life["shortest_lived_links_member0"]])
    return [t1, t_reg, t2, t3, t4]


def write_life_report(mission, out: Path, life: dict, life_npz: Path, jobs: list
                      ) -> tuple[Path, Path]:
    """The figures and report.md / report.html of a finished duty-cycle run in ``out``
    (its lives ``life_npz``; ``jobs`` the segments' first members, whose chassis and
    convergence are drawn)."""
    from trackchain.app.duty.segment import (
        RESULT,
        forward_speed,
        json_damage,
        read_status,
        stress_setup,
    )
    from trackchain.visuals import duty as fig

    figs = out / "figures"
    with np.load(life_npz) as z:
        links, life_km, life_st = z["links"], z["life_km"], z["life_km_static"]
    model, _ = stress_setup(mission.params.link)
    m0 = life["weakest"]["member0"]
    with np.errstate(divide="ignore"):  # a life of 0: an infinite damage
        damage_e = (1.0 / life_km[0].astype(float)).max(0)  # (E,) largest over the links
    figures = [
        ("Life per link", fig.life_per_link(links, life_km.min(2), life_st[0].min(1),
                                            figs / "life_per_link.png")),
        ("Damage per km by segment", fig.damage_by_segment(
            [s["segment"] for s in life["by_segment"]],
            [s["damage_per_km_at_weakest"] for s in life["by_segment"]],
            [s["largest_damage_per_km_any_link"] for s in life["by_segment"]],
            figs / "damage_by_segment.png")),
        ("Hot spots on the link", fig.hot_spots(model.fe.mesh.centroids(), damage_e,
                                                m0["element"], figs / "hot_spots.png"))]
    speeds, conv = [], []
    for j in jobs:
        with np.load(j.folder / RESULT) as z:
            ch = z["chassis"]
        speeds.append((j.segment, ch[:, 0], forward_speed(ch)))
        st = read_status(j.folder)
        sn = st["snapshots"]
        if sn:
            conv.append((j.segment, np.array([s["counted_s"] for s in sn]),
                         np.array([json_damage(s["link_damage_per_km"]).max() for s in sn]),
                         np.array([json_damage(s["link_damage_per_km_half_residue"]).max()
                                   for s in sn])))
    figures.append(("Chassis speed by segment", fig.segment_speeds(
        speeds, [s.transient for s in mission.segments], figs / "segment_speeds.png")))
    if conv:
        figures.append(("Segment length convergence", fig.convergence(
            conv, figs / "convergence.png")))
    rep = Report(
        title=f"Duty cycle: {life['mission']}",
        intro=(f"Life in km of every track link over the mission '{life['mission']}' "
               f"({len(life['by_segment'])} segments, {life['ensemble']} run(s) each; "
               f"S-N: S_ref {life['sn_curve']['reference_amplitude_Pa'] / 1e6:g} MPa at "
               f"{life['sn_curve']['reference_cycles']:g} cycles, slope "
               f"{life['sn_curve']['slope']:g}, cut-off "
               f"{life['sn_curve']['cutoff_amplitude_Pa'] / 1e6:g} MPa, "
               f"{life['sn_curve']['mean_stress_correction']}). "
               "The stress is today's (docs/link-stress.md): the loads' introduction is "
               "not yet that of the physical contact patches."),
        tables=life_tables(life),
        provenance={"digest": life["digest"], "ensemble": life["ensemble"],
                    "block_km": life["block_km"], "share": life["share"]},
        figures=figures)
    return write_report(rep, out)
