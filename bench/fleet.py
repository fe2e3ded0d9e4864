"""Fleet figures: makespan against the lower bound, planning time, a clean run, and the scale run.

``python bench/fleet.py`` plans the bundled 8-robot seed-floor fleet
(``scenes/cumcm2012.fleet.toml``) ``--repeats`` times (median planning time),
drives it once in one pymunk world, and again with one robot delayed by 15 s
mid-run. ``--scale`` adds the 50-robot run on a 1000-obstacle 4000 x 4000
random floor (``planner.generate.random_scene``, seed 1; robots' starts and
goals drawn with seed 2). ``--corridors`` plans and drives the three corridor
instances prioritised planning alone gave up on (the scenes of
tests/test_fleet.py: a swap with a passing bay, a head-on, a 3 + 3 jam) and
compares each with hand-made lanes 8 u apart. It prints one JSON object per
case and a Markdown table; ``--out FILE.md`` writes the table too.

Baselines measured in the same run: the lower bound (every robot alone on its
fastest path, the drive-time objective's, from its departure, no waits: max
over robots of depart + drive time for the makespan, the sum for
sum-of-costs); for the corridors, the hand-made lanes' makespan (each robot
alone on its lane-waypoint route's drive-time path, no waits).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

BENCH = Path(__file__).resolve().parent
REPO = BENCH.parent


def _seed_fleet():
    from arcpath.planner.fleet_io import load_fleet

    return load_fleet(REPO / "scenes" / "cumcm2012.fleet.toml")


def _scale_fleet(n_robots: int, obstacles: int, size: float, seed: int):
    from arcpath.planner.errors import RouteError
    from arcpath.planner.fleet import FleetRobot
    from arcpath.planner.generate import RandomSceneParams, random_scene
    from arcpath.planner.scene_io import check_route_point

    scene = random_scene(RandomSceneParams(obstacles, seed=1, size=size))
    rng = np.random.default_rng(seed)
    sep = 6.0
    starts: list[tuple[float, float]] = []
    goals: list[tuple[float, float]] = []

    def draw(taken):
        while True:
            p = (float(rng.uniform(20, size - 20)), float(rng.uniform(20, size - 20)))
            try:
                check_route_point(scene, "p", p)
            except RouteError:
                continue
            if all(math.hypot(p[0] - q[0], p[1] - q[1]) >= 4 * sep for q in taken):
                return p

    robots = []
    for k in range(n_robots):
        s = draw(starts)
        starts.append(s)
        g = draw(goals)
        goals.append(g)
        robots.append(FleetRobot(f"r{k + 1:02d}", ("start", "goal"), (s, g)))
    return scene, tuple(robots), sep


def _corridor_cases():
    """The corridor instances of tests/test_fleet.py: (name, scene, robots, hand-laned robots)."""
    from arcpath.planner.fleet import FleetRobot
    from arcpath.planner.scene import PolygonObstacle, Scene

    def rect(name, x0, y0, x1, y1):
        return PolygonObstacle(name, ((x0, y0), (x1, y0), (x1, y1), (x0, y1)))

    def robot(name, *pts):
        return FleetRobot(name, tuple(f"{name}{k}" for k in range(len(pts))), pts)

    above = ((0, 53.5), (70, 53.5), (100, 61), (140, 61), (170, 53.5), (240, 53.5), (240, 100), (0, 100))
    bay = Scene(
        "bay", (0, 0, 240, 100), 3.0, 12.0, obstacles=(rect("below", 0, 0, 240, 46.5), PolygonObstacle("above", above))
    )
    two = Scene(
        "corridor", (0, 0, 240, 100), 3.0, 12.0, obstacles=(rect("b", 0, 0, 240, 43), rect("a", 0, 57, 240, 100))
    )
    w, e = (10.0, 50.0), (230.0, 50.0)
    jam, jam_hand = [], []
    for k, x in enumerate((10.0, 22.0, 34.0)):
        a, b = (x, 50.0), (x + 196.0, 50.0)
        jam.append(robot(f"w{k + 1}", a, b))
        jam_hand.append(robot(f"w{k + 1}", a, (x + 40.0, 46.0), (x + 156.0, 46.0), b))
    for k, x in enumerate((10.0, 22.0, 34.0)):
        a, b = (x + 196.0, 50.0), (x, 50.0)
        jam.append(robot(f"e{k + 1}", a, b))
        jam_hand.append(robot(f"e{k + 1}", a, (x + 156.0, 54.0), (x + 40.0, 54.0), b))
    return [
        (
            "swap with a passing bay",
            bay,
            [robot("west", w, e), robot("east", e, w)],
            [robot("west", w, e), robot("east", e, (135.0, 58.0), (105.0, 58.0), w)],
        ),
        (
            "head-on, two lanes",
            two,
            [robot("west", w, e), robot("east", e, w)],
            [robot("west", w, (60.0, 46.0), (180.0, 46.0), e), robot("east", e, (180.0, 54.0), (60.0, 54.0), w)],
        ),
        ("3 + 3 jam, two lanes", two, jam, jam_hand),
    ]


def _pairs_min(trajs, step=0.01):
    t = np.arange(0.0, max(tr.arrive for tr in trajs) + 1.0, step)
    pts = [tr.points(t) for tr in trajs]
    return min(float(np.hypot(*(pts[i] - pts[j]).T).min()) for i in range(len(pts)) for j in range(i + 1, len(pts)))


def _corridors(no_sim: bool):
    from arcpath.planner.fleet import FleetNoPlanError, FleetParams, PlannedLeg, Trajectory, drive_timing, plan_fleet
    from arcpath.planner.plan import Planner
    from arcpath.sim.fleet import simulate_fleet

    rows = []
    for name, scene, robots, hand in _corridor_cases():
        planner = Planner(scene)
        timing = drive_timing(scene.speed, scene.robot)
        lanes = []
        for r in hand:
            path = planner.plan(r.points, objective="drive-time").path
            lanes.append(Trajectory(r.name, path, (PlannedLeg(0.0, path.length, 0.0, timing(path)),)))
        try:
            plan_fleet(scene, robots, 6.0, params=FleetParams(fallback_nodes=0))
            without = "plans"
        except FleetNoPlanError:
            without = "no plan found"
        c0 = time.process_time()
        plan = plan_fleet(scene, robots, 6.0, planner=planner)
        cpu = time.process_time() - c0
        row = {
            "case": name,
            "robots": len(robots),
            "without_fallback": without,
            "planned_makespan": plan.makespan,
            "hand_lanes_makespan": max(t.arrive for t in lanes),
            "hand_lanes_min_distance": _pairs_min(lanes),
            "lower_bound": plan.lower_bound,
            "planned_min_distance": _pairs_min(plan.trajectories),
            "plan_wall_time": plan.wall_time,
            "plan_cpu_time": cpu,
        }
        if not no_sim:
            sim = simulate_fleet(plan)
            row["sim"] = {"clean": sim.clean, "min_separation": sim.min_separation, "makespan": sim.makespan}
        rows.append(row)
        print(json.dumps(row), flush=True)
    lines = [
        "| case | without the fallback | planned makespan | hand lanes | lower bound | least distance plan / sim (u) "
        "| sim clean | planning wall / CPU (s) |",
        "|---|---|---:|---:|---:|---:|---|---:|",
    ]
    for r in rows:
        s = r.get("sim", {})
        lines.append(
            f"| {r['case']} | {r['without_fallback']} | {r['planned_makespan']:.2f} s | {r['hand_lanes_makespan']:.2f} s "
            f"| {r['lower_bound']:.2f} s | {r['planned_min_distance']:.3f} / {s.get('min_separation', float('nan')):.3f} "
            f"| {s.get('clean', '')} | {r['plan_wall_time']:.2f} / {r['plan_cpu_time']:.2f} |"
        )
    return "\n".join(lines)


def _row(name, plan, runs):
    run = runs[0]
    row = {
        "case": name,
        "robots": len(plan.robots),
        "plan_wall_time_median": statistics.median(p.wall_time for p in runs[1]),
        "plan_wall_times": [round(p.wall_time, 3) for p in runs[1]],
        "planned_makespan": plan.makespan,
        "lower_bound": plan.lower_bound,
        "planned_makespan_ratio": plan.makespan / plan.lower_bound,
        "planned_sum_of_times": plan.sum_of_times,
        "sum_lower_bound": plan.sum_lower_bound,
        "planned_sum_ratio": plan.sum_of_times / plan.sum_lower_bound,
    }
    for label, sim in run:
        row[label] = {
            "clean": sim.clean,
            "arrived": sum(r.reached_goal for r in sim.robots),
            "collisions": sum(r.collisions for r in sim.robots),
            "robot_contacts": sim.robot_contacts,
            "rollovers": sum(r.rollovers for r in sim.robots),
            "min_separation": sim.min_separation,
            "makespan": sim.makespan,
            "makespan_ratio": sim.makespan / plan.lower_bound,
            "sum_of_times": sum(r.time for r in sim.robots),
            "sum_ratio": sum(r.time for r in sim.robots) / plan.sum_lower_bound,
            "sim_wall_time": sim.wall_time,
        }
    return row


def main(argv=None) -> int:
    from arcpath.planner.fleet import plan_fleet
    from arcpath.sim.fleet import Delay, simulate_fleet
    from arcpath.sim.params import SimParams

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--scale", action="store_true", help="also the 50-robot, 1000-obstacle run (slow)")
    ap.add_argument("--scale-only", action="store_true")
    ap.add_argument("--robots", type=int, default=50)
    ap.add_argument("--obstacles", type=int, default=1000)
    ap.add_argument("--size", type=float, default=4000.0)
    ap.add_argument("--no-sim", action="store_true", help="plan only")
    ap.add_argument("--corridors", action="store_true", help="only the corridor instances, against hand-made lanes")
    ap.add_argument("--out", type=Path)
    args = ap.parse_args(argv)
    if args.corridors:
        table = _corridors(args.no_sim)
        print(table)
        if args.out:
            args.out.write_text(table + "\n")
        return 0
    rows = []
    if not args.scale_only:
        fleet = _seed_fleet()
        plans, cpu = [], []
        for _ in range(args.repeats):
            c0 = time.process_time()
            plans.append(plan_fleet(fleet.scene, fleet.robots, fleet.separation))
            cpu.append(time.process_time() - c0)
        plan = plans[0]
        sims = []
        if not args.no_sim:
            sims.append(("sim", simulate_fleet(plan)))
            victim = max(plan.trajectories, key=lambda t: t.arrive)
            mid = 0.5 * (victim.depart + victim.arrive)
            sims.append(("sim_delay_15s", simulate_fleet(plan, delays=[Delay(victim.name, mid, 15.0)])))
        row = _row("seed floor, 8 robots", plan, (sims, plans))
        row["plan_cpu_time_median"] = statistics.median(cpu)
        if sims:
            row["delayed_robot"] = {"name": victim.name, "t": mid, "duration": 15.0}
        rows.append(row)
        print(json.dumps(row), flush=True)
    if args.scale or args.scale_only:
        t0 = time.perf_counter()
        scene, robots, sep = _scale_fleet(args.robots, args.obstacles, args.size, seed=2)
        setup = time.perf_counter() - t0
        c0 = time.process_time()
        plan = plan_fleet(scene, robots, sep)
        cpu = time.process_time() - c0
        sims = []
        if not args.no_sim:
            sims.append(("sim", simulate_fleet(plan, sim=SimParams(dt=1 / 120, control_rate=30.0, batch_steps=480))))
        row = _row(
            f"{args.obstacles} obstacles, {args.size:g} x {args.size:g}, {args.robots} robots", plan, (sims, [plan])
        )
        row["scene_setup_time"] = setup
        row["plan_cpu_time_median"] = cpu
        rows.append(row)
        print(json.dumps(row), flush=True)
    lines = [
        "| case | planning wall / CPU (s, median) | planned makespan / lower bound | planned sum / sum bound "
        "| sim clean "
        "| contacts | min separation (u) | sim makespan / lower bound | with 15 s delay: clean, makespan / bound |",
        "|---|---:|---:|---:|---|---:|---:|---:|---|",
    ]
    for r in rows:
        s = r.get("sim", {})
        d = r.get("sim_delay_15s")
        delay = f"{d['clean']}, {d['makespan']:.1f} / {r['lower_bound']:.1f} s" if d else ""
        lines.append(
            f"| {r['case']} | {r['plan_wall_time_median']:.2f} / {r['plan_cpu_time_median']:.2f} "
            f"| {r['planned_makespan']:.1f} / {r['lower_bound']:.1f} s "
            f"(x{r['planned_makespan_ratio']:.3f}) | x{r['planned_sum_ratio']:.3f} | {s.get('clean', '')} "
            f"| {s.get('robot_contacts', '')} | {s.get('min_separation', float('nan')):.3f} "
            f"| x{s.get('makespan_ratio', float('nan')):.3f} | {delay} |"
        )
    table = "\n".join(lines)
    print(table)
    if args.out:
        args.out.write_text(table + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
