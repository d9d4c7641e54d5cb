"""The paper's post-processing figures (Fig. 20, 23-25, 27-29) and a map of the
dynamic/static peak ratio, from a postproc file's datasets."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from trackchain.fe_link.stress import max_shear, von_mises  # noqa: E402
from trackchain.visuals.vehicle import _plot, _save  # noqa: E402


def postproc_figures(pp: dict, out_dir: str | Path, centroids: np.ndarray | None = None
                     ) -> list[Path]:
    """Draw the figures; ``centroids`` (ne, 3) of the FE link for the ratio map."""
    out = Path(out_dir)
    t = pp["time"]
    link = int(pp["attrs"]["link"])
    names = [n.decode() for n in pp["picks/names"]]
    paths = [
        _plot(out / "fig20a_rear_joint_reaction.png", t, list(pp["reactions/rear_force_link"].T),
              ["x (link)", "y (link)", "z (link)"], "reaction force [N]",
              f"Fig. 20a: reaction of joint {link - 1} on link {link}"),
        _plot(out / "fig20b_front_joint_reaction.png", t,
              list(pp["reactions/front_force_link"].T), ["x (link)", "y (link)", "z (link)"],
              "reaction force [N]", f"Fig. 20b: reaction of joint {link} on link {link}"),
    ]
    q = sum(pp[k] for k in pp if k.startswith("modal_forces/") and k.split("/")[1] in (
        "contact", "joints", "gravity", "inertia", "centrifugal"))
    paths.append(_plot(out / "fig23_modal_forces.png", t, list(q[:, :3].T),
                       ["mode 1", "mode 2", "mode 3"], "modal force",
                       f"Fig. 23: first three modal forces, link {link}"))
    P = pp["modal_coordinates/dynamic"]
    paths.append(_plot(out / "fig24_modal_coordinates.png", t, list(P[:, :3].T),
                       ["mode 1", "mode 2", "mode 3"], "modal coordinate",
                       f"Fig. 24: first three modal coordinates, link {link}"))
    paths.append(_plot(out / "fig25_node_displacement.png", t,
                       [pp["picks/node_displacement_dynamic"][:, 0] * 1e6,
                        pp["picks/node_displacement_static"][:, 0] * 1e6],
                       ["dynamic", "static"], "longitudinal displacement [um]",
                       "Fig. 25: longitudinal displacement at the pin region (node 696)"))
    for fig, j in (("fig27", 0), ("fig28", 1), ("fig29", 2)):
        name = names[j]
        measure = max_shear if "shear" in name else von_mises
        label = "maximum shear" if "shear" in name else "von Mises"
        paths.append(_plot(out / f"{fig}_{name}.png", t,
                           [measure(pp["picks/stress_dynamic"][:, j]) / 1e6,
                            measure(pp["picks/stress_static"][:, j]) / 1e6],
                           ["dynamic", "static"], f"{label} [MPa]",
                           f"{fig.replace('fig', 'Fig. ')}: {label}, {name}"))
    if centroids is not None:
        ratio = pp["elements/peak_von_mises_dynamic"] / np.maximum(
            pp["elements/peak_von_mises_static"], 1e-300)
        fig, ax = plt.subplots(figsize=(8, 3.5))
        sc = ax.scatter(centroids[:, 2], centroids[:, 0], c=ratio, s=6, cmap="coolwarm",
                        vmin=0.5, vmax=2.0)
        fig.colorbar(sc, ax=ax, label="peak dynamic / peak static von Mises")
        ax.set_xlabel("z (link) [m]")
        ax.set_ylabel("x (link) [m]")
        ax.set_aspect("equal")
        ax.set_title(f"Dynamic/static peak ratio over the elements of link {link}", fontsize=10)
        paths.append(_save(fig, out / "ratio_map.png"))
    return paths
