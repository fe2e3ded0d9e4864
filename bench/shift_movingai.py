"""A shift on a warehouse map nobody here made: the MovingAI ``warehouse-10-20-10-2-1.map``.

``python bench/shift_movingai.py [--robots 50 100] [--minutes 60] [--rate R] [--sim]``
imports the map (``tests/data/maps/movingai/``, licence beside it) exactly as
``arcpath scene import MAP --cell C --name-points`` does (shelves traced to
obstacles; pick faces ``shelfK-J`` beside the shelves, docks in the largest
open area, stations along the walls of the next), parks the robots on docks
(every k-th, so that no two are closer than the separation), draws a task
stream (a seeded Poisson process, pickups uniform over the pick faces, drops
over the stations; :func:`planner.fleet_io.stream_tasks`) and plans the shift
with :func:`planner.fleet.shift.plan_shift`. With ``--sim`` it also drives the
plan in physics (:func:`arcpath.fleet.run_shift`) and reports contacts and the
simulated seconds per wall second.

Throughput is reported against the **capacity bound**: the robots can drop at
most ``robots * 3600 / mean(solo pickup-to-drop drive + 2 dwell)`` tasks an
hour (each task's loaded work, the empty drives to the pickups not counted),
and never more than the stream releases; the bound is the smaller of the two.
Goals (issue 26): 100 robots for one simulated hour, zero contacts, simulated at
>= 10x real time. Figures are wall clock on this machine: quote them with the
load they were measured at.
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import statistics
import sys
import time

REPO = pathlib.Path(__file__).resolve().parents[1]
MAP = REPO / "tests" / "data" / "maps" / "movingai" / "warehouse-10-20-10-2-1.map"


def floor(cell: float):
    """The imported scene with its named points, and the names of faces, docks and stations."""
    from arcpath.interop.grid_points import with_grid_points
    from arcpath.interop.movingai import read_movingai
    from arcpath.interop.scene_import import ImportParams, import_map

    scene = import_map(MAP, ImportParams(cell=cell)).scene
    scene, named = with_grid_points(scene, read_movingai(MAP, cell))
    return scene, [n for n, _ in named.faces], [n for n, _ in named.docks], [n for n, _ in named.stations]


def docks_for(scene, docks: list[str], robots: int, separation: float) -> list[str]:
    """``robots`` docks, spread over the list, each at least ``2 * separation`` from the others."""
    chosen: list[str] = []
    for name in docks:
        p = scene.point(name)
        if all(math.dist(p, scene.point(c)) >= 2.0 * separation for c in chosen):
            chosen.append(name)
        if len(chosen) == robots:
            return chosen
    raise SystemExit(f"only {len(chosen)} docks at least {2 * separation:g} u apart; asked for {robots} robots")


def run_case(args: argparse.Namespace, robots: int) -> dict:
    from arcpath.planner.fleet.shift import plan_shift
    from arcpath.planner.fleet.sipp import drive_timing, fastest_path
    from arcpath.planner.fleet.tasks import ShiftRobot
    from arcpath.planner.fleet_io import stream_tasks
    from arcpath.planner.plan import Planner

    scene, faces, docks, stations = floor(args.cell)
    sep = args.separation if args.separation else 2.0 * scene.robot.radius + 0.25 * args.cell
    fleet = [ShiftRobot(f"agv{i + 1}", d, scene.point(d)) for i, d in enumerate(docks_for(scene, docks, robots, sep))]
    rate = args.rate if args.rate else 30.0 * robots
    tasks = stream_tasks(scene, rate, args.seed, tuple(faces), tuple(stations), 60.0 * args.minutes)
    planner = Planner(scene)
    timing = drive_timing(scene.speed, scene.robot)
    t0 = time.perf_counter()
    plan = plan_shift(
        scene, fleet, tasks, sep, dwell=args.dwell, until=60.0 * args.minutes, planner=planner, timing=timing
    )
    plan_s = time.perf_counter() - t0
    from arcpath.planner.fleet.sipp import FleetRobot

    work = []
    for t in tasks:
        path = fastest_path(planner, FleetRobot(t.name, (t.pickup, t.drop), (t.pickup_point, t.drop_point)), timing)
        work.append(timing(path).time + 2.0 * args.dwell)
    hours = args.minutes / 60.0
    capacity = robots * 3600.0 / statistics.fmean(work) if work else math.inf
    bound = min(capacity, len(tasks) / hours)
    done = sum(1 for r in plan.tasks if r.dropped is not None and r.dropped <= 60.0 * args.minutes)
    ms = sorted(r.plan_ms for r in plan.tasks if r.robot is not None)
    row = {
        "robots": robots,
        "cell": args.cell,
        "separation": sep,
        "tasks_released": len(tasks),
        "planned_dropped_in_shift": done,
        "throughput_per_hour": done / hours,
        "capacity_bound_per_hour": capacity,
        "bound_per_hour": bound,
        "throughput_vs_bound": (done / hours) / bound if bound > 0 else None,
        "plan_s": plan_s,
        "plan_ms_p50": ms[len(ms) // 2] if ms else None,
        "plan_ms_p99": ms[min(len(ms) - 1, int(0.99 * len(ms)))] if ms else None,
    }
    if args.sim:
        from arcpath.fleet import run_shift

        run = run_shift(plan)
        sim = run.sim
        row.update(
            {
                "sim_completed": sim.completed,
                "robot_contacts": sim.robot_contacts,
                "collisions": sim.collisions,
                "min_separation": sim.min_separation,
                "sim_seconds": sim.end,
                "sim_wall_s": sim.wall_time,
                "realtime_factor": sim.end / sim.wall_time if sim.wall_time > 0 else None,
            }
        )
    return row


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, nargs="+", default=[50, 100])
    ap.add_argument("--minutes", type=float, default=60.0, help="shift length (simulated minutes)")
    ap.add_argument("--rate", type=float, default=0.0, help="tasks per hour (default 30 per robot)")
    ap.add_argument("--cell", type=float, default=2.0, help="scene units per map cell")
    ap.add_argument("--separation", type=float, default=0.0, help="u (default 2 radius + a quarter cell)")
    ap.add_argument("--dwell", type=float, default=5.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--sim", action="store_true", help="also drive the plan in physics")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    rows = []
    for n in args.robots:
        row = run_case(args, n)
        rows.append(row)
        if not args.json:
            print(
                f"{n} robots, {args.minutes:g} min, {row['tasks_released']} tasks released: "
                f"{row['planned_dropped_in_shift']} dropped in the shift, {row['throughput_per_hour']:.0f}/h "
                f"against a bound of {row['bound_per_hour']:.0f}/h (capacity {row['capacity_bound_per_hour']:.0f}/h; "
                f"x{row['throughput_vs_bound']:.2f}); planning {row['plan_s']:.1f} s, per task p50 "
                f"{row['plan_ms_p50'] or 0:.0f} ms, p99 {row['plan_ms_p99'] or 0:.0f} ms"
            )
            if args.sim:
                print(
                    f"  physics: {row['sim_completed']} done, robot contacts {row['robot_contacts']}, collisions "
                    f"{row['collisions']}, min separation {row['min_separation']:.3f} u, "
                    f"x{row['realtime_factor']:.2f} real time"
                )
            sys.stdout.flush()
    if args.json:
        print(json.dumps(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
