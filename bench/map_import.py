"""How ``arcpath scene import`` does on real maps, and how fast it is.

For each map nobody here made (tests/data/maps/: the MovingAI warehouse
``warehouse-10-20-10-2-1.map`` and the TurtleBot3 world, a SLAM map in ROS
map_server format) and for a synthetic 4000 x 4000-cell map (a warehouse of
16 halls: walls with doorways, 1100 racks, 60 round pillars, written as a
PGM + YAML first): import time (median of ``--runs``), blocked cells,
obstacles, vertices, area added, and a plan across the imported floor.

Then planning on the imported warehouse floor against a hand-written floor
of the same obstacles: the same 200 shelves, and the border written as a
person would, four walls overlapping at the corners, instead of the
import's two pieces cut through the floor.

Prints markdown tables; with ``--plot docs/map-import.png`` also draws the
imported TurtleBot3 world and warehouse with their plans (the README's picture). Times are
wall-clock on this shared machine; there are no pass/fail assertions.

Run: ``.venv/bin/python bench/map_import.py [--runs 3] [--plot docs/map-import.png]``
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

import arcpath
from arcpath.interop.scene_import import ImportParams, MapImport, import_map
from arcpath.planner.plan import Planner
from arcpath.planner.route import RouteParams
from arcpath.planner.scene import PolygonObstacle, Scene

MAPS = REPO / "tests" / "data" / "maps"
WAREHOUSE = MAPS / "movingai" / "warehouse-10-20-10-2-1.map"
TB3 = MAPS / "turtlebot3" / "map.yaml"
#: Import-time goal for the 4000 x 4000 map (s).
SYNTHETIC_TARGET_S = 30.0

#: (label, map, import params, route)
CASES = [
    (
        "TurtleBot3 world (ROS, 384 x 384, 0.05 m)",
        TB3,
        ImportParams(clearance=0.1, points=(("A", (-1.8, -0.5)), ("B", (1.8, 0.5)), ("C", (0.0, -2.0)))),
        ["A", "B", "C"],
    ),
    (
        "MovingAI warehouse-10-20-10-2-1 (161 x 63)",
        WAREHOUSE,
        ImportParams(points=(("A", (1.5, 61.5)), ("B", (40.5, 31.5)), ("C", (159.5, 1.5)))),
        ["A", "C"],
    ),
]


def synthetic_blocked(n: int = 4000, seed: int = 0) -> np.ndarray:
    """A warehouse of 4 x 4 halls: outer and inner walls with doorways, racks, round pillars."""
    rng = np.random.default_rng(seed)
    b = np.zeros((n, n), dtype=bool)
    b[:20, :] = b[-20:, :] = True
    b[:, :20] = b[:, -20:] = True
    q = n // 4
    for k in range(1, 4):
        b[k * q - 6 : k * q + 6, :] = True
        b[:, k * q - 6 : k * q + 6] = True
    for k in range(1, 4):
        for j in range(4):
            mid = j * q + q // 2
            b[k * q - 6 : k * q + 6, mid - 40 : mid + 40] = False
            b[mid - 40 : mid + 40, k * q - 6 : k * q + 6] = False
    for i in range(4):
        for j in range(4):
            r0, c0 = i * q + 100, j * q + 100
            for rr in range(r0, r0 + q - 250, 60):
                for cc in range(c0, c0 + q - 250, 130):
                    b[rr : rr + 20, cc : cc + 100] = True
    for _ in range(60):
        cx, cy = rng.uniform(100, n - 100, 2)
        r = rng.uniform(8, 30)
        x0, x1, y0, y1 = int(cx - r - 2), int(cx + r + 2), int(cy - r - 2), int(cy + r + 2)
        yy, xx = np.mgrid[y0:y1, x0:x1]
        b[y0:y1, x0:x1] |= (xx - cx) ** 2 + (yy - cy) ** 2 <= r * r
    return b


def write_ros_map(blocked: np.ndarray, folder: str, resolution: float = 0.05) -> str:
    """``blocked`` as a map_server map (P5 PGM: 0 occupied, 254 free) in ``folder``."""
    h, w = blocked.shape
    pixels = np.where(blocked, 0, 254).astype(np.uint8)
    with open(os.path.join(folder, "synthetic.pgm"), "wb") as fh:
        fh.write(f"P5\n{w} {h}\n255\n".encode() + pixels.tobytes())
    path = os.path.join(folder, "synthetic.yaml")
    with open(path, "w") as fh:
        fh.write(
            f"image: synthetic.pgm\nresolution: {resolution}\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
            "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
        )
    return path


def timed_import(path: Path | str, params: ImportParams, runs: int) -> tuple[MapImport, float]:
    times = []
    res = None
    for _ in range(runs):
        t0 = time.perf_counter()
        res = import_map(path, params)
        times.append(time.perf_counter() - t0)
    assert res is not None
    return res, statistics.median(times)


def timed_plan(scene: Scene, route: list[str]):
    """The shortest route's plan and its wall time (s)."""
    t0 = time.perf_counter()
    plan = arcpath.plan(scene, route)
    return plan, time.perf_counter() - t0


def hand_written_warehouse(scene: Scene) -> Scene:
    """The imported warehouse with its border as four overlapping walls, as a person writes it."""
    x0, y0, x1, y1 = scene.bounds
    shelves = [ob for ob in scene.obstacles if isinstance(ob, PolygonObstacle) and len(ob.vertices) == 4]
    walls = [
        ((x0, y0), (x1, y0), (x1, y0 + 1), (x0, y0 + 1)),
        ((x0, y1 - 1), (x1, y1 - 1), (x1, y1), (x0, y1)),
        ((x0, y0), (x0 + 1, y0), (x0 + 1, y1), (x0, y1)),
        ((x1 - 1, y0), (x1, y0), (x1, y1), (x1 - 1, y1)),
    ]
    obs = tuple(shelves) + tuple(PolygonObstacle(f"wall {k + 1}", w) for k, w in enumerate(walls))
    return scene.with_changes(obstacles=obs)


def row_rectangles(grid) -> tuple[PolygonObstacle, ...]:
    """The crude import: every run of blocked cells in a row its own rectangle (they touch)."""
    rows, _ = grid.blocked.shape
    x0, y0 = grid.origin
    s = grid.cell
    out = []
    for r, row in enumerate(grid.blocked):
        padded = np.concatenate([[False], row, [False]]).astype(np.int8)
        starts = np.flatnonzero(np.diff(padded) == 1)
        ends = np.flatnonzero(np.diff(padded) == -1)
        y = y0 + (rows - 1 - r) * s
        for a, b in zip(starts, ends):
            xa, xb = x0 + a * s, x0 + b * s
            out.append(PolygonObstacle(f"run {len(out) + 1}", ((xa, y), (xb, y), (xb, y + s), (xa, y + s))))
    return tuple(out)


def plot(panels: list[tuple[str, MapImport, object, tuple[float, float, float, float] | None]], out: str) -> None:
    """One panel per imported map with its plan: (title, import, plan, view box or None)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from arcpath.planner.plot import draw_path, draw_scene

    fig, axes = plt.subplots(1, len(panels), figsize=(13.0, 5.2), gridspec_kw={"width_ratios": [1.0, 2.2]})
    for ax, (title, res, plan, view) in zip(axes, panels):
        unnamed = tuple(
            PolygonObstacle("", ob.vertices) for ob in res.scene.obstacles if isinstance(ob, PolygonObstacle)
        )
        draw_scene(ax, res.scene.with_changes(obstacles=unnamed))  # no labels: the pieces' names say nothing
        draw_path(ax, plan.path, label=f"{plan.length:.2f} u")
        if view is not None:
            ax.set_xlim(view[0], view[2])
            ax.set_ylim(view[1], view[3])
        ax.legend(loc="upper right", fontsize=8)
        ax.set_title(
            f"{title}: {res.obstacles} obstacles, {res.vertices} vertices, +{100 * res.area_added_fraction:.2f} % area",
            fontsize=9,
        )
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=3, help="imports per map (median); default 3")
    ap.add_argument("--size", type=int, default=4000, help="side of the synthetic map in cells (default 4000)")
    ap.add_argument("--plot", help="write the picture of the imported TurtleBot3 world with its plan here")
    ap.add_argument("--no-compare", action="store_true", help="skip the hand-written floor comparison")
    args = ap.parse_args(argv)

    print(f"load average {os.getloadavg()[0]:.2f}; import time is the median of {args.runs}\n")
    print("| map | import (s) | blocked cells | obstacles | vertices | area added | route | plan length | plan (s) |")
    print("|---|---:|---:|---:|---:|---:|---|---:|---:|")
    imported = {}
    plans = {}
    for label, path, params, route in CASES:
        res, t = timed_import(path, params, args.runs)
        imported[path] = res
        plan, tp = timed_plan(res.scene, route)
        plans[path] = plan
        print(
            f"| {label} | {t:.3f} | {res.cells} | {res.obstacles} | {res.vertices} | "
            f"{100 * res.area_added_fraction:.2f} % | {' → '.join(route)} | {plan.length:.3f} | {tp:.2f} |"
        )
    with tempfile.TemporaryDirectory() as d:
        blocked = synthetic_blocked(args.size)
        path = write_ros_map(blocked, d)
        res, t = timed_import(path, ImportParams(clearance=0.5, points=(("A", (5.0, 5.0)), ("B", (195.0, 195.0)))), 1)
        verdict = "goal met" if t < SYNTHETIC_TARGET_S else "goal missed"
        print(
            f"| synthetic {args.size} x {args.size} (ROS, 0.05 m) | {t:.2f} ({verdict}: < {SYNTHETIC_TARGET_S:g} s) | "
            f"{res.cells} | {res.obstacles} | {res.vertices} | {100 * res.area_added_fraction:.2f} % | — | — | — |"
        )
    if not args.no_compare:
        res = imported[WAREHOUSE]
        hand = hand_written_warehouse(res.scene)
        route = ["A", "B"]
        pi, ti = timed_plan(res.scene, route)
        ph, th = timed_plan(hand, route)
        li, lh = pi.length, ph.length
        print(
            "\nPlanning A → B on the warehouse: the imported floor against a hand-written one of the same obstacles\n"
        )
        print("| floor | obstacles | length | plan (s) | ratio to hand-written |")
        print("|---|---:|---:|---:|---:|")
        print(
            f"| imported (border in 2 pieces cut through the floor) | {len(res.scene.obstacles)} | {li:.4f} | {ti:.2f} | {ti / th:.2f} |"
        )
        print(f"| hand-written (border as 4 overlapping walls) | {len(hand.obstacles)} | {lh:.4f} | {th:.2f} | 1.00 |")
        print(
            "\nThe traced floors against the crude import (every run of blocked cells in a row a rectangle, touching),"
            " which the planner merges (bench/merge_touching.py) or, as before, plans as written\n"
        )
        print(
            "| map | route | traced: obstacles, plan (s) | crude: obstacles, plan (s) | crude as written: plan (s) "
            "| lengths equal |"
        )
        print("|---|---|---:|---:|---:|---|")
        from arcpath.interop.movingai import read_movingai
        from arcpath.interop.ros_map import read_ros_map

        for label, path, grid, route in (
            ("warehouse", WAREHOUSE, read_movingai(WAREHOUSE), ["A", "B"]),
            ("TurtleBot3 world", TB3, read_ros_map(TB3).grid(), ["A", "B"]),
        ):
            scene = imported[path].scene
            crude = scene.with_changes(obstacles=row_rectangles(grid))
            pt, tt = timed_plan(scene, route)
            pc, tc = timed_plan(crude, route)
            t0 = time.perf_counter()
            pw = Planner(crude, RouteParams(merge=False)).plan([crude.point(n) for n in route])
            tw = time.perf_counter() - t0
            same = max(abs(pt.length - pc.length), abs(pw.length - pc.length)) <= 1e-9 * pt.length
            print(
                f"| {label} | {' → '.join(route)} | {len(scene.obstacles)}, {tt:.2f} | "
                f"{len(crude.obstacles)}, {tc:.2f} | {tw:.2f} | "
                f"{'yes' if same else f'no: {pt.length:.6f} vs {pc.length:.6f} vs {pw.length:.6f}'} |"
            )
    if args.plot:
        panels = [
            ("TurtleBot3 world (ROS map)", imported[TB3], plans[TB3], (-3.2, -2.9, 3.0, 2.9)),
            ("MovingAI warehouse-10-20-10-2-1", imported[WAREHOUSE], plans[WAREHOUSE], None),
        ]
        plot(panels, args.plot)
        print(f"\nfigure written to {args.plot}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
