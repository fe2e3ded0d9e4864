"""How long replanning from the robot's pose takes (issue 25: p99 < 50 ms on
the seed floor, < 300 ms on the 1000-obstacle floor).

On each floor the route is planned once; then at ``--poses`` points along it
a 16 x 16 pallet is dropped on the path 30 u ahead of the robot, and the
robot, standing there facing along its path, replans to the goal on its map
(the known floor plus the pallet, grown by ``SENSED_MARGIN``) two ways, timed
interleaved in the same run:

* **map planner** -- what ``sim/online.py`` calls:
  :meth:`planner.sensed.MapPlanner.plan`, on the known obstacles near the
  robot, the goal and the path it was driving, adding the ones the found path
  meets until none is left out (the answer is the whole map's);
* **baseline** -- a fresh ``Planner`` on the whole map (the floor changed, so
  no cached graph applies), from the same pose.

Both at the replanning turn radius (:func:`planner.sensed.replan_radius`).
A third, the **previous** map planner (as on main before branch replan2: the
obstacles of the driven path only within the clearance plus 1 u, rounds on
subsets however large, no free arcs kept across replans), is timed too. The tour row replans through the route's waypoints not yet passed.
Prints per floor the medians, p99 and max (ms), the ratios, how many of the
answers have equal lengths (rel 1e-9) in all three and how many found none. The 1000-obstacle
floor is ``random_scene(RandomSceneParams(1000, seed, 4000))``, route O -> Z, as
``bench/scaling.py`` builds it. Times depend on the shared machine's load
(shown); no pass/fail.

Run: ``.venv/bin/python bench/replan_speed.py [--poses 40] [--big-poses 20] [--seed 0]``
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time

import numpy as np

from arcpath.planner.errors import NoPathError
from arcpath.planner.generate import RandomSceneParams, random_scene
from arcpath.planner.plan import Planner
from arcpath.planner.scene import PolygonObstacle, Scene
from arcpath.planner.scene_io import load_scene
from arcpath.planner.sensed import MapPlanner, inflate, obstacle_distances, replan_radius, visit_arc_lengths
from arcpath.planner.tolerances import SENSED_MARGIN
from arcpath.scenes import bundled_scene_path

__all__ = ["cases", "main", "measure"]


def cases(scene: Scene, route: list, poses: int, ahead: float = 30.0, side: float = 16.0):
    """(start, heading, goal, pallet, driving path, s, via) at ``poses`` points along the
    route's plan, each with a pallet ``ahead`` (u) on the path and the route's inner
    points the path visits after ``s`` (``via``, u); poses whose pallet touches a
    known obstacle or the robot's own clearance are skipped."""
    plan = Planner(scene).plan(route)
    path = plan.path
    inner = [tuple(p) for p in route[1:-1]]
    visits = visit_arc_lengths(path, inner)
    out = []
    for k in range(poses):
        s = (k + 0.5) / poses * (path.length - ahead - side)
        cx, cy = path.point_at(s + ahead)
        h = side / 2
        box = PolygonObstacle("sensed pallet", ((cx - h, cy - h), (cx + h, cy - h), (cx + h, cy + h), (cx - h, cy + h)))
        corners = np.asarray(box.vertices)
        if any(obstacle_distances(corners, ob).min() <= 0.0 for ob in scene.obstacles):
            continue
        via = tuple(w for w, sw in zip(inner, visits) if sw is None or sw > s)
        out.append((path.point_at(s), path.heading_at(s), path.end, inflate(box, SENSED_MARGIN), path, s, via))
    return out


def _length(path) -> float | None:
    return None if path is None else path.length


def _same(a, b) -> bool:
    a, b = _length(a), _length(b)
    return (a is None and b is None) or (a is not None and b is not None and math.isclose(a, b, rel_tol=1e-9))


def measure(scene: Scene, route: list, poses: int, baseline: bool = True) -> dict:
    """Wall times (ms) of the map planner, of the previous map planner (its
    seeding and caching before branch replan2) and of the
    baseline over the cases, interleaved."""
    radius = replan_radius(scene)
    mp = MapPlanner(scene, min_turn_radius=radius)
    prev = MapPlanner(scene, min_turn_radius=radius)
    # as before this change: the driven path's obstacles within the clearance plus 1 u,
    # rounds on subsets however large, no free arcs kept across replans
    prev.driving_reach, prev.whole_share, prev.arc_cache = prev.proof_reach, math.inf, None
    fast, old, slow, same, none, used = [], [], [], 0, 0, []
    todo = cases(scene, route, poses)
    for start, heading, goal, pallet, driving, s, via in todo:
        t0 = time.perf_counter()
        got = mp.plan(start, heading, goal, (pallet,), driving=driving, s_from=s, via=via)
        t1 = time.perf_counter()
        before = prev.plan(start, heading, goal, (pallet,), driving=driving, s_from=s, via=via)
        old.append(1e3 * (time.perf_counter() - t1))
        fast.append(1e3 * (t1 - t0))
        used.append(got.known_used)
        if got.path is None:
            none += 1
        ok = _same(got.path, before.path)
        if baseline:
            whole = mp.map_scene((pallet,))
            t2 = time.perf_counter()
            try:
                want = Planner(whole).plan([start, *via, goal], start_heading=heading, check=False).path
            except NoPathError:
                want = None
            slow.append(1e3 * (time.perf_counter() - t2))
            ok = ok and _same(got.path, want)
        same += ok
    return {"fast": fast, "old": old, "slow": slow, "same": same, "none": none, "n": len(todo), "used": used}


def _p(values: list[float], q: float) -> float:
    return float(np.percentile(values, q)) if values else math.nan


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--poses", type=int, default=40, help="poses on each seed-floor route (default 40)")
    ap.add_argument("--big-poses", type=int, default=20, help="poses on the 1000-obstacle floor (default 20)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the 1000-obstacle floor (default 0)")
    ap.add_argument("--no-baseline-big", action="store_true", help="skip the slow baseline on the big floor")
    args = ap.parse_args(argv)
    seed = load_scene(bundled_scene_path())
    big = random_scene(RandomSceneParams(1000, args.seed, 4000.0))
    print(f"load average {os.getloadavg()[0]:.2f}; replanning radius {replan_radius(seed):g} u")
    print()
    print("| floor, route | cases | map planner p50 / p99 / max (ms) | previous p50 / p99 (ms) | ratio p50 / p99 | "
          "baseline p50 / p99 (ms) | ratio p50 / p99 | same answer | known obstacles planned on (median of) |")  # fmt: skip
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    rows = [(seed, f"seed floor, O -> {g}", ["O", g], args.poses, True) for g in ("A", "B", "C")]
    rows.append((seed, "seed floor, tour O -> A -> B -> C -> O", ["O", "A", "B", "C", "O"], args.poses, True))
    rows.append((big, "1000 obstacles (4000 x 4000), O -> Z", ["O", "Z"], args.big_poses, not args.no_baseline_big))
    for scene, name, labels, poses, baseline in rows:
        route = [scene.point(p) for p in labels]
        Planner(scene).plan(route)  # warm imports and caches outside the timing
        m = measure(scene, route, poses, baseline)
        f, o, s = m["fast"], m["old"], m["slow"]
        prev = f"{_p(o, 50):.1f} / {_p(o, 99):.1f} | {_p(o, 50) / _p(f, 50):.1f}x / {_p(o, 99) / _p(f, 99):.1f}x"
        base = f"{_p(s, 50):.1f} / {_p(s, 99):.1f}" if s else "-"
        ratio = f"{_p(s, 50) / _p(f, 50):.1f}x / {_p(s, 99) / _p(f, 99):.1f}x" if s else "-"
        print(
            f"| {name} | {m['n']} | {_p(f, 50):.1f} / {_p(f, 99):.1f} / {max(f):.1f} | {prev} | {base} | {ratio} | "
            f"{m['same']}/{m['n']} | {statistics.median(m['used']):.0f} of {len(scene.obstacles)} |"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
