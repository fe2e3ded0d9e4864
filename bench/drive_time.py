"""How close the physics run comes to the plan's ``drive_time``.

For each task: plan (shortest, or fastest where named), compute the exact
drive-time profile (:func:`arcpath.planner.profile.drive_profile`) and
simulate the robot driving it (:func:`arcpath.sim.run.simulate`). Prints
``sim time / drive_time - 1`` per task and the largest ``|...|`` of each
group, against the goals: 0.2 % on the five seed tasks, 0.5 % on random
floors, floors with slow arcs and short legs. For comparison it also prints
the same ratio against the paper's ``time`` (instant speed changes).

The random floors are :func:`arcpath.planner.generate.random_scene` with
fixed seeds (reproducible); "slow arcs" lower the clearance and the turning
radius to 9 u, where ``v(9) = 0.65 u/s``, and add hand-made paths with arcs
down to ``v(8.5) = 0.25 u/s``; "short legs" drive from a floor's ``O`` to a
point 0.5-5 u away. "crawl" (an arc at ``v(6) = 0.0083 u/s``, no goal) shows
where the agreement ends: at a hundredth of a u/s a millimetre of tracking
error is a tenth of a second.

"robots" (``--robots``) sweeps the robot (issue 22, item 8): wheel_max_accel
1-50, track_width 1-40, the drives' F / m from 400 down to 0.25 u/s^2 (mass
and drive_force), a radius-9 footprint (20 times the moment), a weak
torque, and combinations, each on the plan round a box on a 300 x 300 floor
and on a line / arc / S-bend / line path; and the seed O->A with
``turn_b = 0.05`` (radius-10 arcs at v ~ 0.03 u/s). Goal 0.5 %.

Run: ``.venv/bin/python bench/drive_time.py [--floors 4] [--robots] [--only-robots]``
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:  # run as a script from anywhere
    sys.path.insert(0, str(REPO))

__all__ = ["GOALS", "main", "tasks"]

#: Goal on |sim / drive_time - 1| per group.
GOALS = {"seed": 0.002, "random": 0.005, "slow arcs": 0.005, "short legs": 0.005, "robots": 0.005}

#: The robot sweep: keyword arguments of RobotParams.
ROBOTS: tuple[dict[str, float], ...] = (
    *({"wheel_max_accel": a} for a in (1.0, 2.0, 3.0, 5.0, 10.0, 20.0, 50.0)),
    *({"track_width": b} for b in (1.0, 10.0, 20.0, 30.0, 40.0)),
    *({"mass": m} for m in (1.0, 100.0, 400.0, 1600.0)),
    *({"drive_force": f} for f in (5.0, 20.0)),
    {"radius": 9.0},
    {"drive_torque": 10.0},
    {"wheel_max_accel": 1.0, "track_width": 40.0},
    {"wheel_max_accel": 50.0, "track_width": 1.0, "mass": 400.0},
    {"wheel_max_accel": 1.0, "track_width": 40.0, "mass": 400.0, "radius": 9.0},
)

_SEED_TASKS = (
    (("O", "A"), "length"),
    (("O", "B"), "length"),
    (("O", "C"), "length"),
    (("O", "A", "B", "C", "O"), "length"),
    (("O", "A"), "time"),
)


def tasks(floors: int):
    """(group, scene, labels, points, objective) for every task of the benchmark."""
    from arcpath.planner.generate import RandomSceneParams, random_scene
    from arcpath.planner.scene_io import load_scene
    from arcpath.scenes import bundled_scene_path

    seed = load_scene(bundled_scene_path())
    for labels, objective in _SEED_TASKS:
        yield "seed", seed, labels, [seed.point(p) for p in labels], objective
    for k in range(floors):
        floor = random_scene(RandomSceneParams(obstacles=12, seed=k, size=300.0))
        for labels in (("O", "Z"), ("B", "C")):
            yield "random", floor, labels, [floor.point(p) for p in labels], "length"
        slow = random_scene(
            RandomSceneParams(obstacles=12, seed=100 + k, size=300.0, clearance=9.0, min_turn_radius=9.0)
        )
        yield "slow arcs", slow, ("O", "A"), [slow.point("O"), slow.point("A")], "length"
        ox, oy = floor.point("O")
        d = (0.5, 1.0, 2.6, 5.0)[k % 4]
        yield "short legs", floor, ("O", f"+{d}"), [(ox, oy), (ox + d * 0.6, oy + d * 0.8)], "length"


#: Hand-made paths with very slow arcs (v(8.5) = 0.25 u/s, v(9) = 0.65 u/s, v(10) = 2.5 u/s) and, for
#: information only (no goal), a crawl at v(6) = 0.0083 u/s.
_SLOW_PATHS = {
    "r8.5 arc": [("line", 2.0), ("arc", 8.5, 0.6), ("line", 2.0)],
    "r9 S-bend": [("line", 3.0), ("arc", 9.0, 0.5), ("arc", 9.0, -0.5), ("line", 3.0)],
    "r10 U-turn": [("line", 10.0), ("arc", 10.0, 3.14159), ("line", 10.0)],
    "r10 S-bend": [("line", 10.0), ("arc", 10.0, 1.5), ("arc", 10.0, -1.5), ("line", 10.0)],
    "r6 crawl": [("line", 0.5), ("arc", 6.0, 0.04), ("line", 0.5)],
}


def slow_paths():
    """(group, scene, name, path) for the hand-made slow-arc paths on an empty floor."""
    from arcpath.planner.scene import Scene
    from tests.common import build_path

    empty = Scene("empty", (-500.0, -500.0, 500.0, 500.0), 2.5, 0.0)
    for name, pieces in _SLOW_PATHS.items():
        yield ("crawl" if "crawl" in name else "slow arcs"), empty, name, build_path((0.0, 0.0), 0.3, pieces)


def robot_runs():
    """(label, scene, path) for the robot sweep: each robot on the box floor's plan and on the S path,
    then the seed O->A with turn_b = 0.05."""
    from arcpath.planner.plan import Planner
    from arcpath.planner.robot import RobotParams
    from arcpath.planner.scene import PolygonObstacle, Scene
    from arcpath.planner.scene_io import load_scene
    from arcpath.planner.speed import SpeedLaw
    from arcpath.scenes import bundled_scene_path
    from tests.common import build_path

    box = Scene(
        "box",
        (0.0, 0.0, 300.0, 300.0),
        10.0,
        10.0,
        points=(("O", (20.0, 20.0)), ("Z", (280.0, 260.0))),
        obstacles=(PolygonObstacle("box", ((100.0, 80.0), (200.0, 80.0), (200.0, 180.0), (100.0, 180.0))),),
    )
    box_path = Planner(box).plan([box.point("O"), box.point("Z")]).path
    empty = Scene("empty", (-500.0, -500.0, 500.0, 500.0), 10.0, 0.0)
    s_path = build_path((0.0, 0.0), 0.3, [("line", 10.0), ("arc", 10.0, 1.5), ("arc", 10.0, -1.5), ("line", 10.0)])
    for kw in ROBOTS:
        label = ",".join(f"{k}={v:g}" for k, v in kw.items())
        robot = RobotParams(**kw)
        yield label, box.with_changes(robot=robot), "box O-Z", box_path
        yield label, empty.with_changes(robot=robot), "S-bend", s_path
    seed = load_scene(bundled_scene_path())
    slow = seed.with_changes(speed=SpeedLaw(turn_b=0.05))
    yield "seed, turn_b=0.05", slow, "O-A", Planner(slow).plan([slow.point("O"), slow.point("A")]).path


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--floors", type=int, default=4, help="random floors per group (default 4)")
    ap.add_argument("--robots", action="store_true", help="also sweep the robot (about 2 min)")
    ap.add_argument("--only-robots", action="store_true", help="only the robot sweep")
    args = ap.parse_args(argv)
    if args.only_robots:
        args.robots, args.floors = True, 0

    from arcpath.planner.plan import Planner
    from arcpath.planner.profile import drive_time
    from arcpath.sim.run import simulate

    worst: dict[str, float] = {}
    print(
        f"{'group':10s} {'scene':16s} {'route':12s} {'obj':6s} {'time':>9s} {'drive':>9s} {'sim':>9s} "
        f"{'sim/drive-1':>11s} {'sim/time-1':>10s}  end"
    )
    for group, scene, labels, points, objective in [] if args.only_robots else tasks(args.floors):
        plan = Planner(scene).plan(points, labels=labels, objective=objective)
        dt = drive_time(plan.path, scene.speed, scene.robot)
        run = simulate(scene, plan.path)
        err = run.time / dt - 1.0 if run.reached_goal else math.inf
        worst[group] = max(worst.get(group, 0.0), abs(err))
        print(
            f"{group:10s} {scene.name:16s} {'-'.join(labels):12s} {objective:6s} {plan.time:9.3f} {dt:9.3f} "
            f"{run.time:9.3f} {100 * err:+10.3f}% {100 * (run.time / plan.time - 1):+9.2f}%  "
            f"{run.end_reason}{'' if run.clean else ' (not clean)'}"
        )
    for group, scene, name, path in [] if args.only_robots else slow_paths():
        dt = drive_time(path, scene.speed, scene.robot)
        run = simulate(scene, path)
        err = run.time / dt - 1.0 if run.reached_goal else math.inf
        worst[group] = max(worst.get(group, 0.0), abs(err))
        print(
            f"{group:10s} {scene.name:16s} {name:12s} {'-':6s} {run.planned_time:9.3f} {dt:9.3f} "
            f"{run.time:9.3f} {100 * err:+10.3f}% {100 * (run.time / run.planned_time - 1):+9.2f}%  "
            f"{run.end_reason}{'' if run.clean else ' (not clean)'}"
        )
    if args.robots:
        print(f"\n{'robot':52s} {'path':9s} {'drive':>9s} {'sim':>9s} {'sim/drive-1':>11s}  end")
        for label, scene, name, path in robot_runs():
            dt = drive_time(path, scene.speed, scene.robot)
            run = simulate(scene, path)
            err = run.time / dt - 1.0 if run.reached_goal else math.inf
            worst["robots"] = max(worst.get("robots", 0.0), abs(err))
            print(
                f"{label:52s} {name:9s} {dt:9.3f} {run.time:9.3f} {100 * err:+10.3f}%  "
                f"{run.end_reason}{'' if run.clean else ' (not clean)'}",
                flush=True,
            )
    print()
    for group, w in worst.items():
        goal = GOALS.get(group, math.nan)
        verdict = "no goal" if math.isnan(goal) else f"goal {100 * goal:.1f} %: {'met' if w <= goal else 'NOT met'}"
        print(f"{group:10s} max |sim/drive_time - 1| = {100 * w:.3f} %  ({verdict})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
