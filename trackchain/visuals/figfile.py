"""Writing a figure: one PNG, atomically (a crash never leaves a half-written image)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from trackchain.io.files import atomic_path  # noqa: E402


def save_figure(fig, path: str | Path) -> Path:
    """Save ``fig`` as the PNG ``path`` (its folder created), close it, return the path."""
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, bbox_inches="tight", format="png")
    plt.close(fig)
    return path


LINK_VIEWS = ((0, 2, "z"), (0, 1, "y"))  # (horizontal, vertical axis, its name): above, side


def link_views(figsize, xlabel: str = "x, mm", **kw):
    """A figure of the link seen from above (x-z) and from the side (x-y): the figure and
    [(ax, i, j)] for the two views (axes i, j of a point), labelled in mm, equal aspect."""
    fig, axes = plt.subplots(1, 2, figsize=figsize, **kw)
    for ax, (_, _, name) in zip(axes, LINK_VIEWS):
        ax.set_xlabel(xlabel)
        ax.set_ylabel(f"{name}, mm")
        ax.set_aspect("equal")
    return fig, [(ax, i, j) for ax, (i, j, _) in zip(axes, LINK_VIEWS)]


def finish_log_axes(ax, xlabel: str, ylabel: str, title: str) -> None:
    """Log y axis, labels, title, legend and grid, as the lifetime plots draw them."""
    ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, which="both")
