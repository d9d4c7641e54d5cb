"""The figure of the stress-route study (scripts/stress_routes.py): the named elements'
histories by every route, one panel per element, and a zoom on each one's peak."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from trackchain.visuals.figfile import save_figure  # noqa: E402

STYLES = {"full-FE reference": dict(color="k", lw=0.7, zorder=3),
          "modal, 10 modes (paper)": dict(color="tab:red", lw=0.8, ls="--"),
          "coupled (ffrf run)": dict(color="tab:green", lw=0.8)}
OTHER = dict(lw=1.8, alpha=0.6)  # the corrected route: wide, under the reference


def draw_stress_routes(study, path: str | Path, zoom_s: float = 0.02) -> Path:
    """Per named element (rows): the whole history and a window of ``zoom_s`` s about the
    reference's peak (columns), every route of ``study.histories`` overlaid, MPa."""
    t = study.time
    n = len(study.names)
    fig, axes = plt.subplots(n, 2, figsize=(13, 2.8 * n), squeeze=False,
                             gridspec_kw={"width_ratios": [3, 1]})
    ref = study.histories["full-FE reference"]
    for j, name in enumerate(study.names):
        i = int(np.argmax(ref[:, j]))
        win = (t >= t[i] - zoom_s / 2) & (t <= t[i] + zoom_s / 2)
        for label, h in study.histories.items():
            style = STYLES.get(label, OTHER)
            m = min(len(t), len(h))
            axes[j, 0].plot(t[:m], h[:m, j] / 1e6, label=label, **style)
            w = win[:m]
            axes[j, 1].plot(t[:m][w], h[:m][w, j] / 1e6, **style)
        axes[j, 0].set_title(name.replace("_", " "), fontsize=9)
        axes[j, 0].set_ylabel("MPa")
        axes[j, 1].set_title("around the reference's peak", fontsize=9)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(f"link {study.summary['link']}: stress by route on the same loads")
    fig.tight_layout()
    return save_figure(fig, path)
