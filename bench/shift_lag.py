"""How closely a shift's execution in physics follows its plan, and whether any trip turns on the spot.

``python bench/shift_lag.py --fleet scenes/warehouse-3x5.fleet.toml`` plans the shift file with
:func:`arcpath.planner.fleet.shift.plan_shift` (bench/shift_sim.py's ``planned_shift``), drives it
with :func:`arcpath.sim.shift.simulate_shift` and prints: the trips begun with a turn on the spot
(``ShiftRobotResult.turns_on_spot``), the largest heading jump (rad) where two consecutive moving
trips of a robot join in the plan, and the lag (s, executed minus planned) of every pick and drop
(the end of its dwell) and of every trip's arrival: max, p99 and median.

Before issue 26's heading fix each trip after the first was planned with a free start heading
and began with a turn on the spot; after it, every trip leaves along the heading it arrived in.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))


def _jumps(plan) -> list[float]:
    out = []
    for trips in plan.trips:
        arrived = None
        for tr in trips:
            segs = [s for s in tr.trajectory.path.segments if s.length > 0.0]
            if not segs:
                continue
            if arrived is not None:
                out.append(abs(math.remainder(segs[0].start_heading - arrived, 2 * math.pi)))
            arrived = segs[-1].end_heading
    return out


def _stats(x: np.ndarray) -> str:
    if x.size == 0:
        return "-"
    return f"max {x.max():.3f} / p99 {np.percentile(x, 99):.3f} / median {np.median(x):.3f}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fleet", default="scenes/warehouse-3x5.fleet.toml")
    ap.add_argument("--breakdown", help="NAME:T:D")
    ap.add_argument("--join-headings", action="store_true", help="plan each trip from the pose it arrives in")
    args = ap.parse_args(argv)
    from shift_sim import planned_shift

    from arcpath.sim.shift import simulate_shift

    plan, wall = planned_shift(args.fleet, args.breakdown, args.join_headings)
    t0 = time.perf_counter()
    run = simulate_shift(plan, trace_stride=6, parked_stride=60)
    sim_wall = time.perf_counter() - t0
    jumps = np.array(_jumps(plan))
    tasks = np.array(
        [
            x
            for t in run.tasks
            if None not in (t.picked, t.planned_picked, t.dropped, t.planned_dropped)
            for x in (t.picked - t.planned_picked, t.dropped - t.planned_dropped)
        ]
    )
    arrive = np.array(
        [
            rt[1] - tr.trajectory.arrive
            for r, trips in zip(run.robots, plan.trips)
            for rt, tr in zip(r.trip_times, trips)
            if tr.trajectory.path.length > 0.0
        ]
    )
    turns = sum(getattr(r, "turns_on_spot", -1) for r in run.robots)
    print(f"# {args.fleet}: planned in {wall:.1f} s, simulated in {sim_wall:.1f} s; load {os.getloadavg()[0]:.2f}")
    print(f"tasks done {run.completed}/{len(run.tasks)}, contacts {run.robot_contacts + run.collisions}")
    print(f"turns on the spot: {turns if turns >= 0 else 'not counted'}")
    print(f"heading jump at trip joins in the plan (rad): {_stats(jumps)} over {jumps.size} joins")
    print(f"pick/drop lag vs plan (s): {_stats(tasks)}")
    print(f"trip arrival lag vs plan (s): {_stats(arrive)}")
    print(f"makespan {run.makespan:.2f} s against the plan's {max(t.dropped for t in plan.tasks if t.dropped):.2f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
