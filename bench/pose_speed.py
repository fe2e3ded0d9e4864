"""How long planning from a pose takes next to the free plan (issue 25).

On the seed floor, from an open point and from O to A, B and C, the planning
call ``Planner.plan(route, start_heading=theta)`` (warm: one ``Planner``, its
graph built) over 24 headings, next to the free ``Planner.plan(route)`` timed
in the same run, interleaved, with the independent check in both. Prints per
route the medians and their ratio, and how many headings have a path; the
headings with none (into the floor's edge from O) are timed too, since
finding that out is part of the cost. This is the base replanning from the
robot's pose will call; no pass/fail assertions (times depend on the shared
machine's load, shown as the load average).

Run: ``.venv/bin/python bench/pose_speed.py [--repeats 3] [--objective length]``
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time

from arcpath.planner.errors import NoPathError
from arcpath.planner.plan import Planner
from arcpath.planner.scene_io import load_scene
from arcpath.scenes import bundled_scene_path

__all__ = ["ROUTES", "main", "measure"]

#: (start, goal) pairs on the seed floor: names or (x, y) in u.
ROUTES = (("O", "A"), ("O", "B"), ("O", "C"), ((260.0, 250.0), "A"), ((260.0, 250.0), "C"))


def measure(planner: Planner, route, headings, repeats: int, objective: str) -> dict:
    """Median wall times (s) of the free plan and of the pose plans over ``headings`` (rad)."""
    free_t, pose_t = [], []
    found = 0
    for _ in range(repeats):
        for th in headings:
            t0 = time.perf_counter()
            planner.plan(route, objective=objective)
            t1 = time.perf_counter()
            try:
                planner.plan(route, objective=objective, start_heading=th)
                found += 1
            except NoPathError:
                pass
            t2 = time.perf_counter()
            free_t.append(t1 - t0)
            pose_t.append(t2 - t1)
    return {
        "free_ms": 1e3 * statistics.median(free_t),
        "pose_ms": 1e3 * statistics.median(pose_t),
        "pose_p90_ms": 1e3 * sorted(pose_t)[int(0.9 * (len(pose_t) - 1))],
        "with_path": found // repeats,
        "headings": len(headings),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--headings", type=int, default=24)
    ap.add_argument("--objective", default="length", choices=("length", "time", "drive-time"))
    args = ap.parse_args(argv)
    scene = load_scene(bundled_scene_path())
    planner = Planner(scene)
    headings = [2 * math.pi * k / args.headings for k in range(args.headings)]
    print(f"seed floor, objective {args.objective}, {args.headings} headings x {args.repeats}, warm planner")
    print(f"load average {os.getloadavg()[0]:.2f}")
    print()
    print("| route | free plan (ms, median) | from a pose (ms, median) | p90 (ms) | ratio | headings with a path |")
    print("|---|---:|---:|---:|---:|---:|")
    for start, goal in ROUTES:
        route = [scene.point(p) if isinstance(p, str) else p for p in (start, goal)]
        planner.plan(route, objective=args.objective)  # warm the graph
        m = measure(planner, route, headings, args.repeats, args.objective)
        name = " -> ".join(p if isinstance(p, str) else f"{p[0]:g},{p[1]:g}" for p in (start, goal))
        print(
            f"| {name} | {m['free_ms']:.1f} | {m['pose_ms']:.1f} | {m['pose_p90_ms']:.1f} | "
            f"{m['pose_ms'] / m['free_ms']:.2f} | {m['with_path']}/{m['headings']} |"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
