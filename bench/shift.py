"""Shift figures: 12 robots work 60 transport tasks released over a 20-minute shift.

``python bench/shift.py`` builds a 15-rack floor by hand (a 3 x 5 grid of racks
40 x 10 u with a named pick face north and south of each, 4 drop stations along
the top wall, 12 docks on the side walls; clearance 3, least turn radius 12),
draws 60 tasks (seeded: a random pick face to a random station, releases
uniform over the first 18 minutes) and plans the shift with
:func:`planner.fleet.shift.plan_shift` twice, with Hungarian and with greedy
assignment, then again with the default rule and one robot broken down for
120 s mid-shift. It prints, per case, the makespan (last drop) against the
lower bound (``ShiftPlan.lower_bound``: the larger of the latest ``release +
solo pickup-to-drop drive + 2 dwell`` and the total of that work over the
robots), whether every task was done, the per-task planning time p50 / p99
(ms, wall clock, all of a task's searches) and the mean flow time (release to
drop), and checks every pair of robots by the certified conflict check.

Goals (issue 26): makespan within 1.3 x the bound, per-task planning p99 < 300 ms.
``--seeds`` repeats the comparison over several task draws.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import pickle
import statistics
import sys
import time

import numpy as np


def warehouse(rows: int = 3, cols: int = 5):
    """The hand-made floor, its docks (12) and its pick faces and stations (labels)."""
    from arcpath.planner.scene import PolygonObstacle, Scene

    obstacles = []
    points: list[tuple[str, tuple[float, float]]] = []
    faces = []
    for r in range(rows):
        for c in range(cols):
            x0, y0 = 50.0 + 64.0 * c, 50.0 + 50.0 * r
            x1, y1 = x0 + 40.0, y0 + 10.0
            obstacles.append(PolygonObstacle(f"rack{r}{c}", ((x0, y0), (x1, y0), (x1, y1), (x0, y1))))
            for side, y in (("south", y0 - 6.0), ("north", y1 + 6.0)):
                name = f"rack{r}{c}-{side}"
                points.append((name, (x0 + 20.0, y)))
                faces.append(name)
    width = 50.0 + 64.0 * cols + 10.0
    height = 50.0 + 50.0 * rows + 40.0
    stations = []
    for k in range(4):
        name = f"station{k + 1}"
        points.append((name, (70.0 + (width - 140.0) * k / 3.0, height - 20.0)))
        stations.append(name)
    docks = []
    for k in range(12):
        wall, row = divmod(k, 6)
        name = f"dock{k + 1}"
        points.append((name, (10.0 if wall == 0 else width - 10.0, 40.0 + 30.0 * row)))
        docks.append(name)
    scene = Scene("warehouse", (0.0, 0.0, width, height), 3.0, 12.0, points=tuple(points), obstacles=tuple(obstacles))
    return scene, docks, faces, stations


def tasks_for(scene, faces, stations, n: int, span: float, seed: int, wave: float = 0.0):
    """``n`` tasks, a random pick face to a random station, released uniformly over ``span`` s
    (``wave`` > 0: rounded down to multiples of ``wave`` s, so they come in batches)."""
    from arcpath.planner.fleet.tasks import Task

    rng = np.random.default_rng(seed)
    out = []
    releases = np.sort(rng.uniform(0.0, span, size=n))
    if wave > 0:
        releases = np.floor(releases / wave) * wave
    for i in range(n):
        pickup = faces[int(rng.integers(len(faces)))]
        drop = stations[int(rng.integers(len(stations)))]
        out.append(Task(f"t{i + 1}", pickup, drop, scene.point(pickup), scene.point(drop), float(releases[i])))
    return out


def check_pairs(plan) -> int:
    """Pairs of robots the certified check finds closer than the planning separation (0: none)."""
    from arcpath.planner.fleet.shift import shift_conflict

    sep = plan.params.plan_separation(plan.separation)
    bad = 0
    for i in range(len(plan.robots)):
        for j in range(i + 1, len(plan.robots)):
            a, b = plan.robots[i], plan.robots[j]
            bad += shift_conflict(a, plan.trips[i], b, plan.trips[j], sep, plan.params.dt) is not None
    return bad


def least_distance(plan, step: float = 0.05) -> float:
    """Least centre distance (u) over every pair of robots, sampled every ``step`` s."""
    from arcpath.planner.fleet.shift import shift_positions

    end = max((tr.trajectory.arrive for trips in plan.trips for tr in trips), default=0.0)
    t = np.arange(0.0, end + 1.0, step)
    pos = [shift_positions(r.point, trips, t) for r, trips in zip(plan.robots, plan.trips)]
    return min(float(np.hypot(*(pos[i] - pos[j]).T).min()) for i in range(len(pos)) for j in range(i + 1, len(pos)))


def run_case(
    label,
    scene,
    robots,
    tasks,
    *,
    assign,
    breakdowns=(),
    planner=None,
    paths=None,
    reassign=True,
    dwell=5.0,
    join_headings=False,
):
    from arcpath.planner.fleet.shift import plan_shift

    t0 = time.perf_counter()
    plan = plan_shift(
        scene,
        robots,
        tasks,
        6.0,
        dwell=dwell,
        assign=assign,
        breakdowns=breakdowns,
        planner=planner,
        paths=paths,
        reassign=reassign,
        join_headings=join_headings,
    )
    wall = time.perf_counter() - t0
    done = plan.completed
    flow = [r.dropped - r.release for r in plan.tasks if r.dropped is not None]
    ms = [r.plan_ms for r in plan.tasks if r.assigned is not None]
    out = {
        "case": label,
        "assign": assign,
        "tasks_done": f"{done}/{len(tasks)}",
        "makespan": round(plan.makespan, 2),
        "lower_bound": round(plan.lower_bound, 2),
        "ratio": round(plan.makespan / plan.lower_bound, 4) if plan.lower_bound > 0 else None,
        "flow_mean": round(statistics.mean(flow), 2) if flow else None,
        "flow_max": round(max(flow), 2) if flow else None,
        "plan_ms_p50": round(float(np.percentile(ms, 50)), 1) if ms else None,
        "plan_ms_p99": round(float(np.percentile(ms, 99)), 1) if ms else None,
        "plan_ms_without_paths_p99": round(plan.extra["plan_ms_without_paths"]["p99"], 1) if ms else None,
        "path_s": round(plan.extra["path_s"], 1),
        "wall_s": round(wall, 2),
        "conflicting_pairs": check_pairs(plan),
        "least_distance_u": round(least_distance(plan), 3),
        "extra": {k: v for k, v in plan.extra.items() if k not in ("search_ms", "plan_ms", "plan_ms_without_paths")},
    }
    print(json.dumps(out), flush=True)
    return plan, out


ASSIGN = ("hungarian", "greedy")


def mid_drive(plan, mid: float):
    """(robot, time): the first robot driving to a pickup in the middle of a leg at or after ``mid``."""
    return min(
        (
            (r.name, leg.depart + 0.5 * leg.timing.time)
            for r, trips in zip(plan.robots, plan.trips)
            for tr in trips
            if tr.kind == "to_pickup"
            for leg in tr.trajectory.legs
            if leg.depart + 0.5 * leg.timing.time >= mid and leg.timing.time > 2.0
        ),
        key=lambda x: x[1],
    )


def shift_file(path: str):
    """(scene, robots, tasks, dwell) of a shift fleet file, loaded and checked by
    :func:`planner.fleet_io.load_shift` (what ``arcpath fleet`` reads)."""
    from arcpath.planner.fleet_io import load_shift

    shift = load_shift(path)
    return shift.scene, list(shift.robots), list(shift.tasks), shift.dwell


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=12)
    ap.add_argument("--tasks", type=int, default=60)
    ap.add_argument("--span", type=float, default=1080.0, help="s over which tasks are released")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1])
    ap.add_argument("--no-breakdown", action="store_true")
    ap.add_argument("--shift", action="store_true", default=True, help=argparse.SUPPRESS)
    ap.add_argument("--no-shift", dest="shift", action="store_false", help="skip the plain shift cases")
    ap.add_argument(
        "--wave", type=float, default=0.0, help="s: also the tasks released in batches this far apart (0: not)"
    )
    ap.add_argument("--paths", help="pickle file of solo paths to load and save (the floor's path cache)")
    ap.add_argument("--fleet", help="plan this shift file instead (robots with start, [[tasks]]), both rules")
    ap.add_argument(
        "--burst", type=float, default=300.0, help="s: also the same number of tasks released over this (0: not)"
    )
    ap.add_argument("--join-headings", action="store_true", help="plan each trip from the pose it arrives in")
    args = ap.parse_args(argv)
    run = functools.partial(run_case, join_headings=args.join_headings)
    from arcpath.planner.fleet.tasks import Breakdown, ShiftRobot
    from arcpath.planner.plan import Planner

    if args.fleet:
        scene, robots, tasks, dwell = shift_file(args.fleet)
        planner = Planner(scene)
        cache: dict = {}
        for label in ("paths cold", "warm"):
            for assign in ASSIGN if label == "warm" else ASSIGN[:1]:
                plan, _ = run(
                    f"{args.fleet}, {label}",
                    scene,
                    robots,
                    tasks,
                    assign=assign,
                    planner=planner,
                    paths=cache,
                    dwell=dwell,
                )
        if not args.no_breakdown:
            name, at = mid_drive(plan, 0.5 * max(t.release for t in tasks))
            b = (Breakdown(name, round(at, 1), 120.0),)
            for reassign in (True, False):
                run(
                    f"{args.fleet}, {name} down 120 s at {b[0].at:g} s" + ("" if reassign else ", keeps its task"),
                    scene,
                    robots,
                    tasks,
                    assign=ASSIGN[0],
                    breakdowns=b,
                    planner=planner,
                    paths=cache,
                    dwell=dwell,
                    reassign=reassign,
                )
        return 0
    scene, docks, faces, stations = warehouse()
    planner = Planner(scene)
    robots = [ShiftRobot(f"agv{k + 1}", d, scene.point(d)) for k, d in enumerate(docks[: args.robots])]
    rows = []
    paths: dict = {}  # solo paths by (from, to): planned once per floor, shared by the cases
    if args.paths and os.path.exists(args.paths):
        with open(args.paths, "rb") as fh:
            paths = pickle.load(fh)
    for seed in args.seeds:
        tasks = tasks_for(scene, faces, stations, args.tasks, args.span, seed)
        if not paths and args.shift:
            rows.append(
                run(f"seed {seed}, paths cold", scene, robots, tasks, assign=ASSIGN[0], planner=planner, paths=paths)[1]
            )
        plans = {}
        for assign in ASSIGN if args.shift else ():
            plans[assign], row = run(f"seed {seed}", scene, robots, tasks, assign=assign, planner=planner, paths=paths)
            rows.append(row)
        if args.shift and not args.no_breakdown:
            # the first robot driving to a pickup at mid-shift breaks down in the middle of a leg
            name, at = mid_drive(plans[ASSIGN[0]], 0.5 * args.span)
            b = (Breakdown(name, round(at, 1), 120.0),)
            for reassign in (True, False):
                for assign in ASSIGN if reassign else ASSIGN[:1]:
                    label = f"seed {seed}, {name} down 120 s at {b[0].at:g} s" + (
                        "" if reassign else ", keeps its task"
                    )
                    rows.append(
                        run(
                            label,
                            scene,
                            robots,
                            tasks,
                            assign=assign,
                            breakdowns=b,
                            planner=planner,
                            paths=paths,
                            reassign=reassign,
                        )[1]
                    )
        if args.wave:
            waves = tasks_for(scene, faces, stations, args.tasks, args.span, seed, wave=args.wave)
            for assign in ASSIGN:
                label = f"seed {seed}, released in batches every {args.wave:g} s"
                rows.append(run(label, scene, robots, waves, assign=assign, planner=planner, paths=paths)[1])
        if args.burst:
            burst = tasks_for(scene, faces, stations, args.tasks, args.burst, seed)
            for assign in ASSIGN:
                label = f"seed {seed}, released over {args.burst:g} s"
                rows.append(run(label, scene, robots, burst, assign=assign, planner=planner, paths=paths)[1])
    if args.paths:
        with open(args.paths, "wb") as fh:
            pickle.dump(paths, fh)
    print()
    print(
        "| case | assign | tasks done | makespan / bound (s) | ratio | mean flow (s) | plan ms p50 / p99 "
        "| p99 without new paths | conflicting pairs | least distance (u) |"
    )
    print("|---|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        print(
            f"| {r['case']} | {r['assign']} | {r['tasks_done']} | {r['makespan']} / {r['lower_bound']} | "
            f"{r['ratio']} | {r['flow_mean']} | {r['plan_ms_p50']} / {r['plan_ms_p99']} | "
            f"{r['plan_ms_without_paths_p99']} | {r['conflicting_pairs']} | {r['least_distance_u']} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
