"""Figures of a walk: footsteps and hip path, and the theta phase portrait."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from biped_description.kinematics import theta, theta_rate  # noqa: E402


def walk_figures(result, gait, out: Path) -> list:
    """Write ``footsteps.png`` and ``theta.png`` into ``out``; return their paths."""
    series, steps = result.series, result.steps
    paths = []
    fig, ax = plt.subplots(figsize=(8, 3.5))
    feet = np.array([s.foot for s in steps]) if steps else np.zeros((0, 3))
    for side, marker in (("left", "^"), ("right", "v")):
        chosen = np.array([s.stance == "right" if side == "left" else s.stance == "left"
                           for s in steps], dtype=bool)
        if chosen.any():
            ax.plot(feet[chosen, 0], feet[chosen, 1], marker, ls="none", label=f"{side} foot")
    ax.set_xlabel("x [m] (odom)")
    ax.set_ylabel("y [m] (odom)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(f"footsteps, gait {gait.name}")
    ax.legend()
    fig.tight_layout()
    paths.append(out / "footsteps.png")
    fig.savefig(paths[-1], dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(5, 4))
    if len(series.get("t", [])):
        thetas = np.array([theta(q) for q in series["q"]])
        rates = np.array([theta_rate(dq) for dq in series["dq"]])
        # Break the line at impacts, where theta jumps from theta- back to theta+.
        jumps = np.flatnonzero(np.diff(series["stance"]) != 0) + 1
        ax.plot(np.insert(thetas, jumps, np.nan), np.insert(rates, jumps, np.nan), lw=0.8,
                label="walk (each step left to right)")
    ax.axvline(gait.theta_plus, color="grey", ls=":", label="theta+, theta-")
    ax.axvline(gait.theta_minus, color="grey", ls=":")
    ax.set_xlabel("theta [rad]")
    ax.set_ylabel("dtheta/dt [rad/s]")
    ax.set_title("stance leg angle: phase portrait")
    ax.legend()
    fig.tight_layout()
    paths.append(out / "theta.png")
    fig.savefig(paths[-1], dpi=120)
    plt.close(fig)
    return paths
