"""The figure of an ensemble of runs' contact rankings (scripts/ensemble.py)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from trackchain.visuals.figfile import save_figure  # noqa: E402


def _label(kind: str) -> str:
    return "no wheel" if kind == "none" else kind.replace("_", " ")


def draw_ensemble(rankings: Sequence[dict], path: str | Path, title: str,
                  labels: Sequence[str] | None = None) -> Path:
    """Three panels over the contact kinds, one marker per run (``rankings``:
    :func:`trackchain.postproc.ranking.contact_ranking` results): the median and the 90th
    percentile of the per-link peaks (kN), and for how many links each wheel kind gives the
    largest wheel force."""
    n = len(rankings)
    labels = list(labels) if labels is not None else [f"run {i}" for i in range(n)]
    kinds = list(rankings[0]["per_kind"])
    counted = list(rankings[0]["largest_wheel_kind"])
    links = rankings[0]["links"]
    pct = rankings[0].get("percentile", 90.0)
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2))
    width = 0.7
    offsets = (np.arange(n) - (n - 1) / 2) * (width / max(n, 1))
    panels = [(axes[0], kinds, lambda r, k: r["per_kind"][k]["median_N"] / 1e3,
               "median over the links of the per-link peak [kN]"),
              (axes[1], kinds, lambda r, k: r["per_kind"][k]["p90_N"] / 1e3,
               f"{pct:g}th percentile of the per-link peak [kN]"),
              (axes[2], counted, lambda r, k: r["largest_wheel_kind"][k],
               f"links (of {links}) whose largest wheel force it gives")]
    for ax, names, value, ylabel in panels:
        x = np.arange(len(names))
        for i, r in enumerate(rankings):
            ax.bar(x + offsets[i], [value(r, k) for k in names], width / max(n, 1),
                   label=labels[i])
        ax.set_xticks(x, [_label(k) for k in names], rotation=30, fontsize=8)
        ax.set_ylabel(ylabel, fontsize=9)
        ax.set_ylim(bottom=0)
        ax.grid(axis="y", lw=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path)


def draw_distributions(members: Sequence[dict], path: str | Path, title: str,
                       reference_link: int = 50) -> Path:
    """Per named element (columns) the dynamic/static ratio (top) and the peak dynamic
    stress (bottom) of every link, a box (full range) per run (``members``: runs with their
    :func:`trackchain.postproc.ensemble.member_values` under ``values``, failed runs left
    out) and one of all runs pooled, the reference link's value in each run starred."""
    used = [m for m in members if m.get("values")]
    names = list(used[0]["values"]["named"])
    links = used[0]["values"]["links"]
    ref = links.index(reference_link) if reference_link in links else None
    rows = (("ratio", 1.0, "dynamic / static peak (every link)"),
            ("dynamic_Pa", 1e-6, "peak dynamic stress (every link) [MPa]"))
    fig, axes = plt.subplots(2, len(names), figsize=(4.6 * len(names), 7.6), squeeze=False)
    for r, (quantity, scale, ylabel) in enumerate(rows):
        for ax, name in zip(axes[r], names):
            data = [scale * np.asarray(m["values"]["named"][name][quantity]) for m in used]
            ax.boxplot(data + [np.concatenate(data)], whis=(0, 100), widths=0.6)
            if ref is not None:
                ax.plot(np.arange(1, len(data) + 1), [d[ref] for d in data], "r*", ms=9,
                        label=f"link {reference_link}")
            if quantity == "ratio":
                ax.axhline(1.0, color="k", lw=0.6, ls="--")
            ax.set_xticks(np.arange(1, len(data) + 2),
                          [f"seed {m['seed']}" for m in used] + ["all"], rotation=45,
                          fontsize=8)
            ax.set_title(name.replace("element_", "element ").replace("_", " "), fontsize=9)
            ax.set_ylabel(ylabel, fontsize=9)
            ax.grid(axis="y", lw=0.3)
    axes[0][0].legend(fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path)
