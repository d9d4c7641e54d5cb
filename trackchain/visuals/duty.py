"""The duty cycle's figures: life per link, damage per km by segment, the hot spots on the
link, each segment's chassis speed and the segment-length convergence."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from trackchain.visuals.figfile import finish_log_axes, link_views, plt, save_figure


def life_per_link(links, life_km: np.ndarray, life_static_km: np.ndarray, path: Path) -> Path:
    """Each link's life (km) over the ensemble (median, min-max bars; life_km (M, L)) and
    the static (sigma_qs) life of member 0 (L,)."""
    fig, ax = plt.subplots(figsize=(10, 3.8))
    floor = 1e-3  # km: a life of 0 (a peak beyond R_m under Goodman) drawn at the axis' foot
    life_km = np.where(np.isfinite(life_km), np.maximum(life_km, floor), np.nan)
    life_static_km = np.where(np.isfinite(life_static_km), np.maximum(life_static_km, floor),
                              np.nan)
    med = np.median(life_km, 0)
    ax.errorbar(links, med, yerr=[med - life_km.min(0), life_km.max(0) - med], fmt="o",
                ms=3, lw=0.8, label=f"dynamic (median, range of {len(life_km)} runs)")
    ax.plot(links, life_static_km, "x", ms=4, color="C3", label="static (sigma_qs), run 0")
    finish_log_axes(ax, "link", "life, km",
                    "Life per link over the mission (weakest element of each link)")
    return save_figure(fig, path)


def damage_by_segment(names, at_weakest, any_link, path: Path) -> Path:
    """Damage per km by segment: at the mission's weakest location and the largest over the
    vehicle (each per km of the segment's own driving)."""
    fig, ax = plt.subplots(figsize=(7, 3.6))
    x = np.arange(len(names))
    vals = [np.array([np.nan if v is None else v for v in a], float)
            for a in (at_weakest, any_link)]
    top = np.nanmax(np.where(np.isfinite(np.concatenate(vals)), np.concatenate(vals), np.nan),
                    initial=1.0)
    for k, (v, off, label) in enumerate(zip(vals, (-0.2, 0.2), (
            "at the weakest location", "largest of any link and element"))):
        inf = ~np.isfinite(v)  # infinite damage (a peak beyond R_m): a hatched bar to the top
        ax.bar(x + off, np.where(inf, 10 * top, v), 0.4, color=f"C{k}", label=label,
               hatch=None)
        for xi in x[inf]:
            ax.text(xi + off, 10 * top, "inf", ha="center", va="bottom", fontsize=7)
    ax.set_xticks(x, names, rotation=20)
    ax.set_yscale("log")
    ax.set_ylabel("damage per km")
    ax.set_title("Damage per km of driving, by segment")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="y")
    return save_figure(fig, path)


def hot_spots(centroids: np.ndarray, damage_per_km: np.ndarray, weakest: int, path: Path
              ) -> Path:
    """Every element's damage per km (its largest over the links, (E,)) on the link, seen
    from above (x-z) and from the side (x-y); the weakest element marked."""
    fig, views = link_views((11, 4))
    dmg = np.asarray(damage_per_km, float)
    finite = np.isfinite(dmg)
    top = dmg[finite].max(initial=1e-30)
    d = np.log10(np.maximum(np.where(finite, dmg, 10 * top), 1e-30))  # infinite at the top
    lo = max(d.max() - 8, d.min())
    c = 1e3 * centroids
    order = np.argsort(d)
    for ax, i, j in views:
        sc = ax.scatter(c[order, i], c[order, j], c=d[order], s=6, cmap="inferno_r", vmin=lo)
        ax.plot(c[weakest, i], c[weakest, j], "o", mfc="none", mec="C0", ms=12, mew=2)
    axes = [v[0] for v in views]
    fig.colorbar(sc, ax=axes, label="log10 damage per km (largest over the links; "
                 "infinite at the top)")
    axes[0].set_title("Hot spots (the weakest circled): from above")
    axes[1].set_title("from the side")
    return save_figure(fig, path)


def segment_speeds(series: list[tuple[str, np.ndarray, np.ndarray]], transients: list[float],
                   path: Path) -> Path:
    """Each segment's chassis forward speed (m/s) against time (s), run 0, and the end of
    its start-up transient (dashed)."""
    fig, ax = plt.subplots(figsize=(8, 3.6))
    for k, ((name, t, v), tr) in enumerate(zip(series, transients)):
        ax.plot(t, v, lw=0.8, color=f"C{k}", label=name)
        ax.axvline(tr, color=f"C{k}", ls="--", lw=0.8)
    ax.set_xlabel("t, s")
    ax.set_ylabel("chassis forward speed, m/s")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return save_figure(fig, path)


def convergence(series: list[tuple[str, np.ndarray, np.ndarray, np.ndarray]], path: Path
                ) -> Path:
    """Damage per km (the weakest link's, the residue closed and as half cycles) against the
    counted length (s) of each segment, run 0."""
    fig, ax = plt.subplots(figsize=(7, 3.6))
    for k, (name, s, closed, half) in enumerate(series):
        ax.plot(s, closed, "-o", ms=3, color=f"C{k}", label=f"{name}")
        ax.plot(s, half, ":", color=f"C{k}", lw=0.8)
    finish_log_axes(ax, "counted length, s", "largest damage per km",
                    "Segment length: damage per km (dotted: residue as half cycles)")
    return save_figure(fig, path)
