"""A picture of a fleet's run: the floor, each robot's plan and trail, and the least separation over time."""

from __future__ import annotations

import os

import numpy as np

from arcpath.planner.fleet import FleetPlan
from arcpath.planner.plot import draw_scene

from .fleet import FleetSimResult

__all__ = ["plot_fleet"]


def plot_fleet(
    plan: FleetPlan, result: FleetSimResult, out_png: str | os.PathLike, *, title: str | None = None
) -> None:
    """Write a PNG: the floor with every robot's plan (thin) and trail (dashed), start (o) and goal (*),
    beside the least centre-to-centre distance (u) against the separation over time (s)."""
    import matplotlib
    from matplotlib.figure import Figure

    fig = Figure(figsize=(13.0, 7.0))
    gs = fig.add_gridspec(1, 2, width_ratios=[1.4, 1.0])
    ax, ax2 = fig.add_subplot(gs[0, 0]), fig.add_subplot(gs[0, 1])
    draw_scene(ax, plan.scene)
    cmap = matplotlib.colormaps["tab10"]
    trajs = {t.name: t for t in plan.trajectories}
    for k, r in enumerate(result.robots):
        c = cmap(k % 10)
        path = trajs[r.name].path
        pts = path.sample(1.0)
        ax.plot(pts[:, 0], pts[:, 1], color=c, lw=0.8, alpha=0.6)
        tr = r.trace
        if tr["x"].size:
            ax.plot(tr["x"], tr["y"], color=c, lw=1.5, ls="--", label=r.name)
        ax.plot(*path.start, "o", color=c, ms=6, mec="black", mew=0.5)
        ax.plot(*path.end, "*", color=c, ms=11, mec="black", mew=0.5)
        for e in r.events:
            if e.kind == "collision":
                ax.plot(*e.position, "X", color="red", ms=10, mec="black")
    ax.legend(loc="upper left", fontsize=7, ncols=2)
    ax.set_aspect("equal")
    sep = result.separation
    ok = np.isfinite(sep["min_distance"])
    ax2.plot(sep["t"][ok], sep["min_distance"][ok], color="tab:blue", lw=1.0, label="least separation (u)")
    ax2.axhline(plan.separation, color="tab:red", lw=1.0, ls="--", label=f"required {plan.separation:g} u")
    ax2.set_yscale("log")
    ax2.set_xlabel("time (s)")
    ax2.set_ylabel("least centre-to-centre distance (u)")
    ax2.legend(loc="upper right", fontsize=8)
    fig.suptitle(
        title
        or (
            f"{len(result.robots)} robots on {plan.scene.name}: makespan {result.makespan:.1f} s "
            f"(lower bound {plan.lower_bound:.1f} s), min separation {result.min_separation:.2f} u, "
            f"{result.robot_contacts} contacts"
        ),
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(out_png, dpi=100)
