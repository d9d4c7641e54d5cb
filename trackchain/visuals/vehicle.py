"""The paper's vehicle figures (Fig. 6-10, 15-17) from a results file's datasets."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from trackchain.io.files import atomic_path  # noqa: E402
from trackchain.topology import CHASSIS  # noqa: E402


def _save(fig, path: Path) -> Path:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, bbox_inches="tight", format="png")
    plt.close(fig)
    return path


def _plot(path: Path, t, ys, labels, ylabel: str, title: str) -> Path:
    fig, ax = plt.subplots(figsize=(7, 3.6))
    for y, lab in zip(ys, labels):
        ax.plot(t, y, lw=0.9, label=lab)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    if len(ys) > 1:
        ax.legend(fontsize=8)
    return _save(fig, path)


def _tick(bar, path: Path) -> Path:
    if bar is not None:
        bar.update(1)
    return path


def vehicle_figures(rec, out_dir: str | Path, link: int = 50, bar=None) -> list[Path]:
    """Draw Fig. 6, 7, 8, 9, 10, 15, 16, 17 for ``link`` from a run record
    (:class:`trackchain.io.schema.RunRecord`); ``bar``: a progress bar to advance."""
    out = Path(out_dir)
    t = rec.time
    b = rec.bodies
    ch, li = rec.body_row(CHASSIS), rec.body_row(link)
    kinds = rec.kinds
    F = rec.contact.force_link[:, :, rec.link_index(link)]  # (n, 6, 3) link frame
    wheel = sum(F[:, kinds.index(k)] for k in ("sprocket", "rollers", "carrier", "idler"))
    figures = [
        ("fig06_chassis_velocity.png", [b.velocity[:, ch, 0]], ["X"],
         "chassis forward velocity [m/s]", "Fig. 6: horizontal velocity of the chassis"),
        ("fig07_link_vertical.png", [b.position[:, li, 1]], ["Y"], "vertical position [m]",
         f"Fig. 7: vertical motion of link {link}"),
        ("fig08_link_contact_forces.png", [wheel[:, 0], wheel[:, 1], wheel[:, 2]],
         ["x (link)", "y (link)", "z (link)"], "contact force [N]",
         f"Fig. 8: sprocket, roller and idler contact forces on link {link} (link frame)"),
        ("fig09_side_stop_force.png", [F[:, kinds.index("side_stop"), 2]], ["z (link)"],
         "side-stop force [N]", f"Fig. 9: side-stop force on link {link}"),
        ("fig10_link_lateral.png", [b.position[:, li, 2] - b.position[:, ch, 2]], ["Z"],
         "lateral position [m]", f"Fig. 10: lateral position of link {link} relative to the "
         "chassis"),
        ("fig15_link_acceleration_x.png", [b.acceleration[:, li, 0]], ["X"],
         "acceleration [m/s^2]", f"Fig. 15: x acceleration of link {link}"),
        ("fig16_link_angular_acceleration_z.png", [b.angular_acceleration_body[:, li, 2]],
         ["z"], "angular acceleration [rad/s^2]",
         f"Fig. 16: angular acceleration of link {link} about z"),
        ("fig17_link_angular_velocity_z.png", [b.angular_velocity_body[:, li, 2]], ["z"],
         "angular velocity [rad/s]", f"Fig. 17: angular velocity of link {link} about z"),
    ]
    return [_tick(bar, _plot(out / name, t, ys, labels, ylabel, title))
            for name, ys, labels, ylabel, title in figures]
