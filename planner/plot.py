"""Pictures of scenes and plans (matplotlib, Agg). Imported only when plotting."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .scene import CircleObstacle, Scene

__all__ = ["PATH_COLOURS", "draw_path", "draw_scene", "plot_convergence", "plot_plans"]

PATH_COLOURS = ("tab:red", "tab:blue", "tab:green", "tab:purple", "tab:orange", "tab:brown")


def _figure(width: float = 8.0, height: float = 8.0):
    # A bare Figure, not pyplot: no global backend switch and no figure registry
    # for a library caller to clean up; savefig picks the Agg canvas itself.
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height))
    return fig, fig.subplots()


def draw_scene(ax, scene: Scene, *, hazard: bool = True) -> None:
    """Obstacles (grey), their clearance zones (pale), the bounds and the named points."""
    import shapely
    from matplotlib.patches import Circle as CirclePatch
    from matplotlib.patches import Polygon as PolygonPatch

    d = scene.clearance
    for ob in scene.obstacles:
        if isinstance(ob, CircleObstacle):
            if hazard and d > 0:
                ax.add_patch(CirclePatch(ob.center, ob.radius + d, color="#f5d0c5", zorder=1))
            ax.add_patch(CirclePatch(ob.center, ob.radius, color="#777777", zorder=2))
            cx, cy = ob.center
        else:
            if hazard and d > 0:
                zone = shapely.Polygon(ob.vertices).buffer(d, quad_segs=32)
                ax.add_patch(PolygonPatch(np.asarray(zone.exterior.coords), color="#f5d0c5", zorder=1))
            ax.add_patch(PolygonPatch(np.asarray(ob.vertices), color="#777777", zorder=2))
            cx, cy = np.mean(np.asarray(ob.vertices), axis=0)
        if len(scene.obstacles) <= 20:
            ax.annotate(ob.name, (cx, cy), ha="center", va="center", fontsize=7, color="white", zorder=3)
    xmin, ymin, xmax, ymax = scene.bounds
    ax.plot([xmin, xmax, xmax, xmin, xmin], [ymin, ymin, ymax, ymax, ymin], color="black", lw=1)
    for name, (x, y) in scene.points:
        ax.plot(x, y, "ko", ms=4, zorder=5)
        ax.annotate(name, (x, y), textcoords="offset points", xytext=(4, 4), fontsize=10, weight="bold", zorder=5)
    ax.set_xlim(xmin - 0.02 * (xmax - xmin), xmax + 0.02 * (xmax - xmin))
    ax.set_ylim(ymin - 0.02 * (ymax - ymin), ymax + 0.02 * (ymax - ymin))
    ax.set_aspect("equal")


def draw_path(ax, path, *, colour: str = "tab:red", label: str | None = None, step: float = 0.5) -> None:
    """The path as a line, arcs sampled every ``step`` u."""
    pts = path.sample(step)
    ax.plot(pts[:, 0], pts[:, 1], color=colour, lw=1.6, label=label, zorder=4)


def plot_plans(scene: Scene, results: Sequence, out_png: str, *, title: str | None = None) -> None:
    """Draw ``scene`` and each planned result (anything with ``.path``, ``.route``,
    ``.length`` and ``.time``) to ``out_png``."""
    fig, ax = _figure()
    draw_scene(ax, scene)
    for k, r in enumerate(results):
        label = f"{' → '.join(r.route)}: {r.length:.4f} u, {r.time:.2f} s"
        draw_path(ax, r.path, colour=PATH_COLOURS[k % len(PATH_COLOURS)], label=label)
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(title or f"{scene.name}: clearance {scene.clearance:g}, min turn radius {scene.min_turn_radius:g}")
    fig.tight_layout()
    fig.savefig(out_png, dpi=110)


def plot_convergence(
    best: Sequence,
    mean: Sequence,
    out_png: str,
    *,
    title: str | None = None,
    reference: float | None = None,
    unit: str = "u",
) -> None:
    """An ant colony's convergence, like the seed paper's Figure 6: the best-so-far
    and the mean tour cost per generation (None/NaN where no ant finished), and
    optionally a ``reference`` cost (e.g. the exact optimum) as a dashed line."""
    best_arr = np.array([np.nan if v is None else v for v in best], dtype=float)
    mean_arr = np.array([np.nan if v is None else v for v in mean], dtype=float)
    best_arr[~np.isfinite(best_arr)] = np.nan
    gens = np.arange(1, len(best_arr) + 1)
    fig, ax = _figure(7.0, 4.2)
    ax.plot(gens, mean_arr, color="tab:blue", lw=1.0, label="mean of the generation's tours")
    ax.plot(gens, best_arr, color="tab:red", lw=1.8, drawstyle="steps-post", label="best so far")
    if reference is not None:
        ax.axhline(reference, color="black", lw=0.8, ls="--", label=f"exact optimum {reference:.4f} {unit}")
    ax.set_xlabel("generation")
    ax.set_ylabel(f"tour cost ({unit})")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(title or "ant colony convergence")
    fig.tight_layout()
    fig.savefig(out_png, dpi=110)
