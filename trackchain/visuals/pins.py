"""The figure of the compliant pins' study (scripts/pins_study.py)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from trackchain.visuals.figfile import save_figure  # noqa: E402

ENSEMBLES = ("forward revolute", "forward bushing", "turning revolute", "turning bushing")


def _values(config: dict, key: str) -> list[float]:
    """One dotted value (``pin_tilt_moment_Nm.median``) of every completed member."""
    out = []
    for m in config["members"]:
        v = m["values"]
        if v is None:
            continue
        for part in key.split("."):
            v = v[part]
        out.append(float(v))
    return out


def draw_pins_study(data: dict, path: str | Path) -> Path:
    """Three panels: each ensemble's runs (one marker each) of the pins' peak out-of-plane
    moment (median over the 84 pins) and of mode 1's rms modal force over mode 2's at link
    50; and the tilt sweep's median pin moment against the tilt stiffness (a dotted line at
    a run that stopped), beside the revolute forward ensemble's range and the runs with
    every bushing stiffness stiff and rigid."""
    cfg = data["configurations"]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    names = [n for n in ENSEMBLES if n in cfg]
    for ax, key, label in ((axes[0], "pin_tilt_moment_Nm.median",
                            "pins' peak out-of-plane moment, median over the pins [N m]"),
                           (axes[1], "mode1_modal_force.over_mode_2",
                            "link 50: mode 1's rms modal force / mode 2's")):
        for i, n in enumerate(names):
            v = _values(cfg[n], key)
            ax.plot(np.full(len(v), i), v, "o", color="C1" if "bushing" in n else "C0")
        ax.set_xticks(range(len(names)), [n.replace(" ", "\n") for n in names])
        ax.set_yscale("log")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    ax = axes[2]
    tilts = sorted((float(n.split()[1]), n) for n in cfg if n.startswith("tilt "))
    done = [(k, _values(cfg[n], "pin_tilt_moment_Nm.median")) for k, n in tilts]
    if tilts:
        k = [t for t, v in done if v]
        ax.loglog(k, [v[0] for _, v in done if v], "o-", color="C1",
                  label="bushing pins (one run each)")
        failed = [t for t, v in done if not v]
        if failed:
            for t in failed:
                ax.axvline(t, color="C3", ls=":", lw=1)
            ax.plot([], [], color="C3", ls=":", label="run stopped (solver), no value")
        for name, color, what in (("stiff bushing", "C2", "radial 2.6e8 N/m, tilt 5.04e8"),
                                  ("rigid bushing", "C4", "radial 5.5e9 N/m, tilt 5.04e9")):
            v = _values(cfg.get(name, {"members": []}), "pin_tilt_moment_Nm.median")
            if v:
                ax.axhline(v[0], color=color, ls="--", label=f"{name} ({what})")
        rev = _values(cfg.get("forward revolute", {"members": []}),
                      "pin_tilt_moment_Nm.median")
        if rev:
            ax.axhspan(min(rev), max(rev), color="C0", alpha=0.25,
                       label="revolute pins (the ensemble's range)")
        ax.set_xlabel("bushing tilt stiffness [N m/rad]")
        ax.set_ylabel("pins' peak out-of-plane moment, median [N m]")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3, which="both")
    fig.suptitle("Compliant pins: forward and turning cases, ensembles of perturbed runs, "
                 "and the tilt sweep (forward)")
    return save_figure(fig, path)
