"""The filleted link's hot spots on a picture of the link (docs/link-stress.md section 20)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from trackchain.visuals.figfile import link_views, plt, save_figure

MARKERS = {"ground": "o", "roller": "s", "tension": "^", "sprocket": "D"}
SIZES = {"ground": 110, "roller": 50, "tension": 45, "sprocket": 35}  # large first: all seen


def hot_spots_figure(outline: np.ndarray, spots: dict, path: Path) -> Path:
    """The link seen from above (x, z) and from the side (x, y), its nodes ``outline``
    (n, 3) m in grey, and each load case's hot spots ``spots`` (case -> list of
    (point (3,) m, MPa, label)) marked and coloured by their stress."""
    fig, views = link_views((11, 4.6), "x, mm (rear pin to front pin)",
                            gridspec_kw={"width_ratios": [1.0, 1.6]})
    vals = [v for rows in spots.values() for _, v, _ in rows]
    norm = plt.Normalize(min(vals), max(vals))
    for ax, i, j in views:
        ax.scatter(1e3 * outline[:, i], 1e3 * outline[:, j], s=1.0, c="0.65", lw=0)
        for case, rows in spots.items():
            p = np.array([r[0] for r in rows])
            sc = ax.scatter(1e3 * p[:, i], 1e3 * p[:, j], c=[r[1] for r in rows], cmap="inferno",
                            norm=norm, marker=MARKERS.get(case, "o"), s=SIZES.get(case, 40),
                            edgecolors="k", linewidths=0.5, label=case)
    axes = [v[0] for v in views]
    axes[0].set_title("from above")
    axes[1].set_title("from the side")
    axes[1].legend(fontsize=8, loc="upper right")
    fig.colorbar(sc, ax=axes, label="von Mises, MPa (submodel where resolved, else q3)",
                 shrink=0.8)
    fig.suptitle("Hot spots of the filleted link on the four patch load cases")
    return save_figure(fig, path)
