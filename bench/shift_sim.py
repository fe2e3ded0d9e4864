"""How fast a shift is simulated: simulated seconds per wall second for many robots.

A synthetic shift that needs no planner: ``--robots`` robots, each on its own
straight lane (lanes ``LANE_GAP`` u apart, further than the dependency rule's
reach, so no robot waits for another), shuttling between a pickup and a drop
``--lane`` u apart for ``--seconds`` simulated seconds: a trip east, a dwell, a
half turn on the spot, a trip west, a dwell, ... Each trip is the robot's exact
time-optimal drive of the line (:func:`planner.fleet.drive_timing`), leaving
``TURN_ALLOWANCE`` s after the dwell before it (the turn is not in the trip's
timing). The robots' first departures are spread over one cycle (seeded), so
they are never all parked at once and the whole-fleet skip-ahead does not
help: what is measured is the per-step cost of the fleet.

The shift is driven by :func:`arcpath.sim.shift.simulate_shift` (all its
machinery: trip changes, dwells, the lazy dependency computation at every trip
start against every other robot's cells, contacts, separation) at the default
240 Hz physics / 60 Hz control, and again at ``--dt`` / ``--control-rate`` if
given, with a trace row every 6th controller tick of a moving robot and every
60th of a parked one (the traces are held in memory). Reports the wall time, the real-time factor (simulated s per wall s),
physics steps, trips and tasks done, contacts, and how the wall time splits
between the physics step and the rest (from a profile of a short run).

With ``--fleet FILE [--breakdown NAME:T:D]`` the shift is a shift file planned
by ``plan_shift`` (the shift planner's branch) instead, and the run's makespan
against the plan's bound and its least separation are printed too.

Run: ``.venv/bin/python bench/shift_sim.py [--robots 100] [--seconds 120] [--runs 1]
[--dt 0.008333 --control-rate 30] [--fleet scenes/warehouse-3x5.fleet.toml]``. Wall-clock figures on a shared machine (the
load average is printed); no assertions.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:  # run as a script from anywhere
    sys.path.insert(0, str(REPO))

__all__ = ["LANE_GAP", "TURN_ALLOWANCE", "lanes_shift", "main"]

#: u between two lanes (the default fleet's reach is 6.65 u).
LANE_GAP = 15.0
#: s between a dwell's end and the next trip's departure: the half turn on the spot.
TURN_ALLOWANCE = 3.0


def lanes_shift(robots: int, seconds: float, lane: float = 60.0, dwell: float = 5.0, seed: int = 0):
    """The synthetic shift of the module docstring (a :class:`ShiftPlan`)."""
    from arcpath.planner.fleet import FleetParams, PlannedLeg, Trajectory, drive_timing
    from arcpath.planner.fleet.tasks import ShiftPlan, ShiftRobot, TaskRecord, Trip
    from arcpath.planner.geometry import Line
    from arcpath.planner.geometry import Path as GPath
    from arcpath.planner.scene import Scene

    height = LANE_GAP * (robots + 1)
    scene = Scene("lanes", (0.0, 0.0, lane + 40.0, height), 3.0, 3.0)
    timing = drive_timing(scene.speed, scene.robot)
    rng = np.random.default_rng(seed)
    x0, x1 = 20.0, 20.0 + lane
    cycle = 2.0 * (timing(GPath((Line((x0, 0.0), (x1, 0.0)),))).time + dwell + TURN_ALLOWANCE)
    shift_robots, trips, records = [], [], []
    for i in range(robots):
        y = LANE_GAP * (i + 1)
        name = f"r{i + 1}"
        east = GPath((Line((x0, y), (x1, y)),))
        west = GPath((Line((x1, y), (x0, y)),))
        te, tw = timing(east), timing(west)
        shift_robots.append(ShiftRobot(name, f"dock{i + 1}", (x0, y)))
        mine = []
        t = float(rng.uniform(0.0, cycle))
        k = 0
        while True:
            path, tim = (east, te) if k % 2 == 0 else (west, tw)
            traj = Trajectory(name, path, (PlannedLeg(0.0, path.length, round(t, 1), tim),))
            if traj.arrive + dwell > seconds:
                break
            task = f"{name}-t{k // 2 + 1}"  # picked up at the lane's east end, dropped at its west end
            kind = "to_drop" if k % 2 else "to_pickup"
            mine.append(Trip(name, kind, task, traj, traj.arrive + dwell))
            t = traj.arrive + dwell + TURN_ALLOWANCE
            k += 1
        if len(mine) % 2:  # end on a drop
            mine.pop()
        trips.append(tuple(mine))
        for a, b in zip(mine[::2], mine[1::2]):
            records.append(
                TaskRecord(
                    a.task or "", name, a.trajectory.depart, a.trajectory.depart, a.dwell_until, b.dwell_until, 0.0
                )
            )
    return ShiftPlan(
        scene, 6.0, FleetParams(), dwell, tuple(shift_robots), tuple(trips), tuple(records), (), math.inf, 0.0, 0.0
    )


def planned_shift(path: str, breakdown: str | None = None, join_headings: bool = False):
    """A shift file (loaded by :func:`planner.fleet_io.load_shift`) planned by
    :func:`arcpath.planner.fleet.shift.plan_shift`, with an optional
    breakdown ``NAME:T:D``. Returns (plan, planning wall s)."""
    from arcpath.planner.fleet.shift import plan_shift
    from arcpath.planner.fleet.tasks import Breakdown
    from arcpath.planner.fleet_io import load_shift

    shift = load_shift(path)
    breaks = []
    if breakdown:
        name, at, duration = breakdown.split(":")
        breaks.append(Breakdown(name, float(at), float(duration)))
    t0 = time.perf_counter()
    plan = plan_shift(
        shift.scene,
        shift.robots,
        shift.tasks,
        shift.separation,
        dwell=shift.dwell,
        breakdowns=breaks,
        join_headings=join_headings,
    )
    return plan, time.perf_counter() - t0


def _run(plan, dt: float | None, rate: float | None):
    from arcpath.sim.params import SimParams
    from arcpath.sim.shift import simulate_shift

    sim = SimParams() if dt is None else SimParams(dt=dt, control_rate=rate or 30.0)
    t0 = time.perf_counter()
    cpu0 = time.process_time()
    res = simulate_shift(plan, sim=sim, trace_stride=6, parked_stride=60)
    return res, time.perf_counter() - t0, time.process_time() - cpu0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", type=int, default=100)
    ap.add_argument("--seconds", type=float, default=120.0)
    ap.add_argument("--runs", type=int, default=1)
    ap.add_argument("--dt", type=float, default=None, help="also run at this physics step (s)")
    ap.add_argument("--control-rate", type=float, default=None, help="with --dt: controller Hz (default 30)")
    ap.add_argument("--profile", action="store_true", help="profile one run and print the top functions")
    ap.add_argument("--fleet", help="instead, a shift file planned by plan_shift (the shift planner's branch)")
    ap.add_argument("--breakdown", help="with --fleet: NAME:T:D")
    args = ap.parse_args(argv)
    if args.fleet:
        plan, plan_wall = planned_shift(args.fleet, args.breakdown)
        what = f"{args.fleet} planned by plan_shift in {plan_wall:.1f} s, makespan bound {plan.lower_bound:.2f} s"
    else:
        plan = lanes_shift(args.robots, args.seconds)
        what = f"{args.robots} lanes, {args.seconds:g} s"
    n_trips = sum(len(t) for t in plan.trips)
    print(f"# shift simulation speed: {what}; {len(plan.robots)} robots, {n_trips} trips, {len(plan.tasks)} tasks")
    print(f"load average {os.getloadavg()[0]:.2f} (2 cores shared)")
    print()
    print(
        "| physics dt (s) | control (Hz) | wall (s) | CPU (s) | sim s / wall s | sim s / CPU s | physics steps | done | contacts |"
    )
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for dt, rate in [(None, None)] + ([(args.dt, args.control_rate)] if args.dt else []):
        walls, cpus = [], []
        res = None
        for _ in range(args.runs):
            res, wall, cpu = _run(plan, dt, rate)
            walls.append(wall)
            cpus.append(cpu)
        assert res is not None
        wall, cpu = statistics.median(walls), statistics.median(cpus)
        d = dt if dt is not None else 1.0 / 240.0
        r = rate if rate is not None else 60.0
        print(
            f"| {d:.5f} | {r:g} | {wall:.1f} | {cpu:.1f} | {res.end / wall:.2f} | {res.end / cpu:.2f} | "
            f"{res.physics_steps} | {res.completed}/{len(res.tasks)} | {res.robot_contacts + res.collisions} |"
        )
        if args.fleet:
            ratio = res.makespan / plan.lower_bound if plan.lower_bound > 0 else math.nan
            print(
                f"\nmakespan {res.makespan:.2f} s (x{ratio:.3f} the bound), least separation "
                f"{res.min_separation:.3f} u (required {plan.separation:g}), flow time {res.flow_time}\n"
            )
    if args.profile:
        import cProfile
        import pstats

        small = lanes_shift(args.robots, min(args.seconds, 30.0))
        prof = cProfile.Profile()
        prof.enable()
        _run(small, None, None)
        prof.disable()
        pstats.Stats(prof).sort_stats("tottime").print_stats(12)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
