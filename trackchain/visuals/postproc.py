"""The paper's post-processing figures (Fig. 20, 23-25, 27-29) and a map of the
dynamic/static peak ratio, from a postproc file's datasets."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from trackchain.fe_link.stress import paper_measure  # noqa: E402
from trackchain.visuals.link import draw_element_field  # noqa: E402
from trackchain.visuals.vehicle import _plot, _save, _tick, pick_title  # noqa: E402


def ratio_norm(ratio: np.ndarray):
    """A colour scale for dynamic/static ratios that is neutral (white) at 1.0, its ends the
    ratios' range (at least 0.5 to 2)."""
    from matplotlib.colors import TwoSlopeNorm

    lo = min(0.5, float(np.nanmin(ratio))) if np.size(ratio) else 0.5
    hi = max(2.0, float(np.nanmax(ratio))) if np.size(ratio) else 2.0
    return TwoSlopeNorm(vmin=lo, vcenter=1.0, vmax=hi)


def postproc_figures(pp, out_dir: str | Path, mesh=None, bar=None,
                     joints: tuple[str, str] | None = None) -> list[Path]:
    """Draw the figures of a post-processing record
    (:class:`trackchain.io.schema.PostprocRecord`); with the FE ``mesh`` also the ratio map,
    the static snapshots (Fig. 21, 22) and, if the record holds them, the fatigue figures
    (:func:`trackchain.visuals.fatigue.fatigue_figures`). ``bar``: a progress bar to
    advance; ``joints``: the names of the rear and front joints (``Topology.pin_joints``)."""
    out = Path(out_dir)
    t = pp.time
    link = pp.info.link
    names = [str(n) for n in pp.picks.names]
    r = pp.reactions
    mf = pp.modal_forces
    q = mf.contact + mf.joints + mf.gravity + mf.inertia + mf.centrifugal
    P = pp.modal_coordinates.dynamic
    rear, front = joints or ("the rear joint", "the front joint")
    figures = [
        ("fig20a_rear_joint_reaction.png", list(r.rear_force_link.T),
         ["x (link)", "y (link)", "z (link)"], "reaction force [N]",
         f"Fig. 20a: reaction of {rear} on link {link}"),
        ("fig20b_front_joint_reaction.png", list(r.front_force_link.T),
         ["x (link)", "y (link)", "z (link)"], "reaction force [N]",
         f"Fig. 20b: reaction of {front} on link {link}"),
        ("fig23_modal_forces.png", list(q[:, :3].T), ["mode 1", "mode 2", "mode 3"],
         "modal force [N/kg^0.5]", f"Fig. 23: first three modal forces, link {link}"),
        ("fig24_modal_coordinates.png", list(P[:, :3].T), ["mode 1", "mode 2", "mode 3"],
         "modal coordinate [kg^0.5 m]",
         f"Fig. 24: first three modal coordinates, link {link}"),
        ("fig25_node_displacement.png", [pp.picks.node_displacement_dynamic[:, 0] * 1e6,
                                         pp.picks.node_displacement_static[:, 0] * 1e6],
         ["dynamic", "static"], "longitudinal displacement [um]",
         "Fig. 25: longitudinal displacement at the pin region (node 696)"),
    ]
    corrected = pp.corrected is not None  # the reported route, the paper's beside it
    for fig, j in (("fig27", 0), ("fig28", 1), ("fig29", 2)):
        name = names[j]
        measure = paper_measure(name)
        label = "maximum shear" if "shear" in name else "von Mises"
        ys = [measure(pp.picks.stress_dynamic[:, j]) / 1e6,
              measure(pp.picks.stress_static[:, j]) / 1e6]
        labels = ["dynamic", "static"]
        if corrected:
            ys += [measure(pp.picks.stress_modal_dynamic[:, j]) / 1e6,
                   measure(pp.picks.stress_modal_static[:, j]) / 1e6]
            labels = ["dynamic (corrected)", "static (full static stress)",
                      "dynamic, the paper's 10 modes", "static, the paper's approach"]
        figures.append((f"{fig}_{name}.png", ys, labels, f"{label} [MPa]",
                        f"{fig.replace('fig', 'Fig. ')}: {label}, {pick_title(name)}, "
                        f"link {link}"))
    paths = [_tick(bar, _plot(out / name, t, ys, labels, ylabel, title))
             for name, ys, labels, ylabel, title in figures]
    if mesh is None:
        return paths
    centroids = mesh.centroids()
    e = pp.elements
    ratio = e.peak_von_mises_dynamic / np.maximum(e.peak_von_mises_static, 1e-300)
    fig, ax = plt.subplots(figsize=(8, 3.5))
    sc = ax.scatter(centroids[:, 2], centroids[:, 0], c=ratio, s=6, cmap="coolwarm",
                    norm=ratio_norm(ratio))
    fig.colorbar(sc, ax=ax, label="peak dynamic / peak static von Mises")
    ax.set_xlabel("z (link) [m]")
    ax.set_ylabel("x (link) [m]")
    ax.set_aspect("equal")
    ax.set_title(f"Dynamic/static peak ratio over the elements of link {link}", fontsize=10)
    paths.append(_tick(bar, _save(fig, out / "ratio_map.png")))
    if pp.fatigue is not None:  # postprocess --fatigue
        from trackchain.visuals.fatigue import fatigue_figures

        paths += fatigue_figures(pp, out, mesh, bar)
    s = pp.snapshots
    for fig_name, kind in (("fig21", "sprocket"), ("fig22", "idler")):
        if kind not in list(s.kinds):
            continue
        i = list(s.kinds).index(kind)
        title = (f"{fig_name.replace('fig', 'Fig. ')}: static von Mises, pin ends clamped, "
                 f"largest {kind} force ({np.linalg.norm(s.force_body[i]) / 1e3:.1f} kN, "
                 f"t = {s.time[i]:.3f} s)")
        paths.append(_tick(bar, draw_element_field(
            mesh, s.von_mises[i], out / f"{fig_name}_static_{kind}.png", title)))
    return paths
