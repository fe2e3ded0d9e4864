"""Planning on touching obstacles: as written against merged (issue 24).

A floor written as many touching pieces (a map imported cell run by cell
run, a drawing's walls) has the free space of their union, but planned
piece by piece every corner inside the union or on a shared edge gets
corner circles and tangents. The planner now merges touching and
overlapping polygons when it builds its graph (:mod:`planner.merge`);
``RouteParams(merge=False)`` plans on the obstacles as written, as before.

For each floor: the crude import of a real map (every run of blocked cells
in a row a rectangle, bench/map_import.py's ``row_rectangles``) planned as
written and merged, the merged obstacles written out as the floor (what
the merged plan should cost, less the merge), and the traced import for
reference (its staircases simplified outward, so fewer corners); the hand-written
warehouse (four border walls overlapping at the corners). Times are CPU
seconds of this process (``time.process_time``, median of ``--runs``, the
machine is shared so wall time says little), each plan on a fresh
:class:`Planner` (graph built inside the timing); the merge's own cost is
in the merged figure and shown alone. Lengths must agree to 1e-9.

Run: ``.venv/bin/python bench/merge_touching.py [--runs 3] [--quick] [--synthetic 600]``
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "bench"))

from map_import import (
    CASES,
    TB3,
    WAREHOUSE,
    hand_written_warehouse,
    row_rectangles,
    synthetic_blocked,
    write_ros_map,
)

from arcpath.interop.movingai import read_movingai
from arcpath.interop.ros_map import read_ros_map
from arcpath.interop.scene_import import ImportParams, import_map
from arcpath.interop.trace import Grid
from arcpath.planner.merge import merged_scene
from arcpath.planner.plan import Planner
from arcpath.planner.route import RouteParams
from arcpath.planner.scene import Scene


def cpu_plan(scene: Scene, route: list[str], merge: bool, runs: int) -> tuple[float, float]:
    """Median CPU seconds of planning ``route`` on a fresh planner, and the length."""
    times, length = [], 0.0
    for _ in range(runs):
        t0 = time.process_time()
        res = Planner(scene, RouteParams(merge=merge)).plan([scene.point(n) for n in route])
        times.append(time.process_time() - t0)
        length = res.length
    return statistics.median(times), length


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=3, help="plans per row (median); default 3")
    ap.add_argument("--quick", action="store_true", help="the short routes only")
    ap.add_argument(
        "--synthetic",
        type=int,
        default=0,
        help="also bench_map's synthetic warehouse of SIZE x SIZE cells (0.05 u), e.g. 600 (slow as written: ~1 min)",
    )
    args = ap.parse_args(argv)

    params = {path: p for _, path, p, _ in CASES}
    warehouse = import_map(WAREHOUSE, params[WAREHOUSE]).scene
    tb3 = import_map(TB3, params[TB3]).scene
    floors = [
        ("warehouse, crude", warehouse.with_changes(obstacles=row_rectangles(read_movingai(WAREHOUSE))), warehouse),
        ("TurtleBot3 world, crude", tb3.with_changes(obstacles=row_rectangles(read_ros_map(TB3).grid())), tb3),
        ("warehouse, hand-written border", hand_written_warehouse(warehouse), None),
    ]
    if args.synthetic:
        n = args.synthetic
        with tempfile.TemporaryDirectory() as d:
            path = write_ros_map(synthetic_blocked(n), d)
            corners = (("A", (1.5, 1.5)), ("B", (n * 0.05 - 1.5, n * 0.05 - 1.5)))
            traced = import_map(path, ImportParams(clearance=0.2, points=corners)).scene
        crude = traced.with_changes(obstacles=row_rectangles(Grid(synthetic_blocked(n), (0.0, 0.0), 0.05)))
        floors.append((f"synthetic {n} x {n}, crude", crude, traced))
    routes = {
        **{label: [["A", "B"]] for label, _, _ in floors},
        "warehouse, crude": [["A", "B"]] + ([] if args.quick else [["A", "C"]]),
        "TurtleBot3 world, crude": [["A", "B"]] + ([] if args.quick else [["A", "B", "C"]]),
        "warehouse, hand-written border": [["A", "B"]],
    }
    print(f"load average {os.getloadavg()[0]:.2f}; CPU s, median of {args.runs}\n")
    print(
        "| floor | obstacles as written → merged (traced) | route | as written (s) | merged (s) | speed-up "
        "| written pre-merged (s) | traced (s) | merge alone (s) | lengths equal |"
    )
    print("|---|---:|---|---:|---:|---:|---:|---:|---:|---|")
    for label, scene, traced in floors:
        t0 = time.process_time()
        merged = merged_scene(scene)
        t_merge = time.process_time() - t0
        for route in routes[label]:
            tw, lw = cpu_plan(scene, route, False, args.runs)
            tm, lm = cpu_plan(scene, route, True, args.runs)
            tp, lp = cpu_plan(merged, route, False, args.runs)
            tt = cpu_plan(traced, route, True, args.runs)[0] if traced is not None else None
            same = max(abs(lw - lm), abs(lp - lm)) <= 1e-9 * max(lw, 1.0)
            count = f"{len(scene.obstacles)} → {len(merged.obstacles)}"
            count += f" ({len(traced.obstacles)})" if traced is not None else ""
            print(
                f"| {label} | {count} | {' → '.join(route)} | {tw:.2f} | {tm:.2f} | {tw / tm:.2f} | {tp:.2f} | "
                f"{'—' if tt is None else f'{tt:.2f}'} | {t_merge:.3f} | "
                f"{'yes' if same else f'no: {lw:.9f} vs {lm:.9f} vs {lp:.9f}'} |"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
