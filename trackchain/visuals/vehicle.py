"""The paper's vehicle figures (Fig. 6-10, 15-17) from a results file's datasets."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from trackchain.io.files import atomic_path  # noqa: E402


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


def vehicle_figures(res: dict, out_dir: str | Path, link: int = 50) -> list[Path]:
    """Draw Fig. 6, 7, 8, 9, 10, 15, 16, 17 for ``link`` from ``read_results`` output."""
    out = Path(out_dir)
    t = res["time"]
    numbers = list(res["bodies/number"])
    ch, li = numbers.index(2), numbers.index(link)
    kinds = [k.decode() for k in res["contact/kinds"]]
    lk = list(res["contact/link_number"]).index(link)
    pos, vel = res["bodies/position"], res["bodies/velocity"]
    F = res["contact/force_link"][:, :, lk]  # (n, 6, 3) link frame
    wheel = sum(F[:, kinds.index(k)] for k in ("sprocket", "rollers", "carrier", "idler"))
    paths = [
        _plot(out / "fig06_chassis_velocity.png", t, [vel[:, ch, 0]], ["X"],
              "chassis forward velocity [m/s]", "Fig. 6: horizontal velocity of the chassis"),
        _plot(out / "fig07_link_vertical.png", t, [pos[:, li, 1]], ["Y"],
              "vertical position [m]", f"Fig. 7: vertical motion of link {link}"),
        _plot(out / "fig08_link_contact_forces.png", t, [wheel[:, 0], wheel[:, 1], wheel[:, 2]],
              ["x (link)", "y (link)", "z (link)"], "contact force [N]",
              f"Fig. 8: sprocket, roller and idler contact forces on link {link} (link frame)"),
        _plot(out / "fig09_side_stop_force.png", t, [F[:, kinds.index("side_stop"), 2]],
              ["z (link)"], "side-stop force [N]", f"Fig. 9: side-stop force on link {link}"),
        _plot(out / "fig10_link_lateral.png", t, [pos[:, li, 2] - pos[:, ch, 2]], ["Z"],
              "lateral position [m]",
              f"Fig. 10: lateral position of link {link} relative to the chassis"),
        _plot(out / "fig15_link_acceleration_x.png", t, [res["bodies/acceleration"][:, li, 0]],
              ["X"], "acceleration [m/s^2]", f"Fig. 15: x acceleration of link {link}"),
        _plot(out / "fig16_link_angular_acceleration_z.png", t,
              [res["bodies/angular_acceleration_body"][:, li, 2]], ["z"],
              "angular acceleration [rad/s^2]",
              f"Fig. 16: angular acceleration of link {link} about z"),
        _plot(out / "fig17_link_angular_velocity_z.png", t,
              [res["bodies/angular_velocity_body"][:, li, 2]], ["z"], "angular velocity [rad/s]",
              f"Fig. 17: angular velocity of link {link} about z"),
    ]
    return paths
