"""``arcpath fleet``: plan a fleet on one floor without conflicts and drive it in one physics world.

A fleet file lists one-way routes (planned at once, :func:`planner.fleet.plan_fleet`) or, for a
shift, robots parked at docks and transport tasks released over time (planned online as they
arrive, :func:`planner.fleet.shift.plan_shift`; ``--breakdown`` and ``--until`` apply).

Exit 0 when every robot arrived cleanly (a shift: every task dropped and the run clean), 2 for bad input (the fleet file, the
scene, a separation not above the robots' diameter, a ``--delay``), 3 when no
conflict-free plan was found (the message names the robots and what was
searched) or a robot has no path even alone (the message names it), 4 when the
run was not clean (a collision, a robot–robot contact, two robots closer than
the separation, a rollover, or a robot that did not arrive).
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib

from .common import (
    add_rrd_args,
    add_vda5050_args,
    make_parent,
    output_dir,
    png_path,
    run_exit,
    vda5050_header,
    write_messages,
)
from .simulate import DEFAULT_LOGS_DIR, recording_path

__all__ = ["add_parser", "parse_delay", "run"]


def parse_delay(text: str) -> tuple[str, float, float]:
    """``NAME:T:D`` (robot name, start s >= 0, duration s > 0) for ``--delay`` and ``--breakdown``."""
    parts = text.rsplit(":", 2)
    if len(parts) != 3 or not parts[0]:
        raise argparse.ArgumentTypeError(f"{text}: expected NAME:T:D (robot, start s, duration s)")
    try:
        t, d = float(parts[1]), float(parts[2])
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text}: T and D must be numbers (s)") from None
    if not (math.isfinite(t) and t >= 0 and math.isfinite(d) and d > 0):
        raise argparse.ArgumentTypeError(f"{text}: needs T >= 0 and D > 0 (s)")
    return parts[0], t, d


def add_parser(sub) -> None:
    p = sub.add_parser(
        "fleet",
        help="plan many robots on one floor without conflicts and drive them in one world",
        description="Plan every robot of a fleet file conflict-free (prioritised safe-interval planning over "
        "line-arc drive-time paths, then a bounded search over lanes and orders of the robots involved) and drive "
        "them together in one pymunk world, keeping the plan's order at every shared stretch. Exit 0: all arrived "
        "cleanly; 2: bad input; 3: no conflict-free plan found; 4: the run was not clean (a contact, two robots "
        "closer than the separation, a rollover, or a robot that did not arrive).",
    )
    p.add_argument("fleet", metavar="FILE.toml", help="fleet file (see docs/fleet.md)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a summary")
    add_rrd_args(p, f"{DEFAULT_LOGS_DIR}/fleet-<file>-<UTC time>.rrd")
    p.add_argument("--plot", metavar="FILE.png", type=png_path, help="draw the floor, the plans and the trails")
    p.add_argument(
        "--delay",
        metavar="NAME:T:D",
        type=parse_delay,
        action="append",
        default=[],
        help="hold robot NAME still for D seconds from time T (repeatable)",
    )
    p.add_argument(
        "--vda5050",
        metavar="DIR",
        type=output_dir,
        help="write each robot's VDA 5050 2.1.0 order (DIR/<robot>.json) and the order between them "
        "(DIR/schedule.json); docs/vda5050.md",
    )
    add_vda5050_args(p, serial=False)
    shift = p.add_argument_group("shifts (a fleet file with tasks; docs/fleet.md)")
    shift.add_argument(
        "--breakdown",
        metavar="NAME:T:D",
        type=parse_delay,
        action="append",
        default=[],
        help="robot NAME breaks down at time T for D seconds, unknown to the plan before T (repeatable)",
    )
    shift.add_argument(
        "--until",
        metavar="S",
        type=positive_seconds,
        default=math.inf,
        help="end the shift at S seconds (exit 4 and the tasks left undone if any; default: when all are done)",
    )
    shift.add_argument(
        "--assign",
        choices=("hungarian", "greedy"),
        default="hungarian",
        help="how idle robots are matched to open tasks (default hungarian; bench/shift.py compares them)",
    )
    p.add_argument(
        "--no-dependencies",
        action="store_true",
        help="drive by the plan's clock instead of its order (to show what the dependency rule prevents)",
    )
    p.set_defaults(run=run)


def positive_seconds(text: str) -> float:
    """A time in s > 0 for ``--until``."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text}: expected a number of seconds") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{text}: needs S > 0 (s)")
    return value


def _check_names(flag: str, given: list[tuple[str, float, float]], names: set[str]) -> None:
    from arcpath.planner.errors import RouteError

    for name, _, _ in given:
        if name not in names:
            raise RouteError(f"{flag}: unknown robot {name!r} (robots: {', '.join(sorted(names))})")


def _recording(args: argparse.Namespace, kind: str) -> pathlib.Path | None:
    """Where the run's recording goes (``kind``: "fleet" or "shift" in its default name), checked
    writable before any planning, or None with ``--no-rrd``."""
    rrd = recording_path(args, kind, [pathlib.Path(args.fleet).name.removesuffix(".toml")], "plan")
    if rrd is not None:
        from arcpath.session import check_recording_path

        check_recording_path(rrd)
    return rrd


def run(args: argparse.Namespace) -> int:

    from arcpath.fleet import fleet_json, run_fleet, separation_line
    from arcpath.planner.errors import RouteError
    from arcpath.planner.fleet import plan_fleet
    from arcpath.planner.fleet_io import Shift, load_any
    from arcpath.planner.scene_io import check_robot_fits
    from arcpath.sim.fleet import Delay

    fleet = load_any(args.fleet)
    check_robot_fits(fleet.scene)  # planning would pass; the robots' bodies would not
    if isinstance(fleet, Shift):
        return run_shift_file(args, fleet)
    for flag, used in (("--breakdown", args.breakdown), ("--until", math.isfinite(args.until))):
        if used:
            raise RouteError(f"{flag} is for a shift (a fleet file with tasks); {args.fleet} lists routes")
    _check_names("--delay", args.delay, {r.name for r in fleet.robots})
    delays = [Delay(n, t, d) for n, t, d in args.delay]
    rrd = _recording(args, "fleet")
    plan = plan_fleet(fleet.scene, fleet.robots, fleet.separation)
    if args.vda5050:
        from arcpath.interop.vda5050 import fleet_orders

        orders, schedule = fleet_orders(plan, vda5050_header(args), corridor_clearance=args.corridor_clearance)
        out_dir = pathlib.Path(args.vda5050)
        files: dict[str, object] = {str(out_dir / f"{name}.json"): order for name, order in orders.items()}
        files[str(out_dir / "schedule.json")] = schedule
        write_messages(files)
    result = run_fleet(plan, delays=delays, rule="schedule" if args.no_dependencies else "dependencies", rrd=rrd)
    if args.plot:
        from arcpath.sim.fleet_plot import plot_fleet

        make_parent(args.plot)
        plot_fleet(plan, result.sim, args.plot)
    out = fleet_json(plan, result.sim, result.recording)
    if args.json:
        print(json.dumps(out, allow_nan=False))
    else:
        n = len(plan.robots)
        print(
            f"fleet {args.fleet}: {n} robot{'s' if n != 1 else ''} on {plan.scene.name}, separation {plan.separation:g} u"
        )
        print(
            f"  planned makespan {plan.makespan:.2f} s, lower bound {plan.lower_bound:.2f} s "
            f"(x{plan.makespan / plan.lower_bound:.3f}), planning {plan.wall_time:.2f} s"
        )
        print(f"  simulated makespan {result.sim.makespan:.2f} s, robot contacts {result.sim.robot_contacts}")
        print(f"  min separation {separation_line(result.sim)}")
        for row in out["robots"]:
            s = row["sim"]
            print(
                f"  {row['name']}: {' '.join(row['route'])}  planned {row['planned']['depart']:.1f}"
                f"-{row['planned']['arrive']:.1f} s, arrived {s['reached_goal']} at {s['time'] or 0:.1f} s, "
                f"collisions {s['collisions']}, contacts {s['robot_contacts']}, rollovers {s['rollovers']}"
            )
        if result.recording is not None:
            print(f"  recording: {result.recording}")
        if args.plot:
            print(f"  figure: {args.plot}")
        if args.vda5050:
            print(f"  VDA 5050 orders and schedule.json: {args.vda5050}")
    return run_exit("fleet", result.failure_reason())


def run_shift_file(args: argparse.Namespace, shift) -> int:
    """``arcpath fleet`` on a shift file: plan the shift online, drive it, report its tasks."""
    from arcpath.fleet import left_undone_line, run_shift, separation_line, shift_json
    from arcpath.planner.errors import RouteError
    from arcpath.planner.fleet.shift import plan_shift
    from arcpath.planner.fleet.tasks import Breakdown
    from arcpath.progress import ProgressBar

    for flag, used in (("--delay", args.delay), ("--vda5050", args.vda5050), ("--plot", args.plot)):
        if used:
            raise RouteError(f"{flag} is for a fleet of routes; a shift ({args.fleet}) takes --breakdown")
    _check_names("--breakdown", args.breakdown, {r.name for r in shift.robots})
    breakdowns = [Breakdown(n, t, d) for n, t, d in args.breakdown]
    rrd = _recording(args, "shift")
    with ProgressBar("planning the shift", enabled=None if not args.json else False) as bar:
        plan = plan_shift(
            shift.scene,
            shift.robots,
            shift.tasks,
            shift.separation,
            dwell=shift.dwell,
            breakdowns=breakdowns,
            until=args.until,
            assign=args.assign,
            progress=lambda done, total: bar(done / total if total else 1.0, f"{done}/{total} tasks"),
        )
    result = run_shift(plan, rrd=rrd, rule="none" if args.no_dependencies else "dependencies")
    out = shift_json(plan, result.sim, result.recording)
    if args.json:
        print(json.dumps(out, allow_nan=False))
    else:
        sim = result.sim
        n, m = len(plan.robots), len(plan.tasks)
        print(f"shift {args.fleet}: {n} robots, {m} tasks on {plan.scene.name}, separation {plan.separation:g} u")
        flow = out["flow_time"]
        flow_text = (
            f"flow time mean {flow['mean']:.1f} s, p95 {flow['p95']:.1f} s" if flow["mean"] is not None else "no flow"
        )
        ms = out["replan_ms"]
        print(
            f"  done {out['completed']}/{m}, makespan {sim.makespan:.2f} s, lower bound {plan.lower_bound:.2f} s "
            f"(x{sim.makespan / plan.lower_bound:.3f}), throughput {out['throughput_per_hour']:.1f}/h, {flow_text}"
        )
        print(
            f"  planning {plan.wall_time:.2f} s, per task p50 {ms['p50'] or 0:.0f} ms, p99 {ms['p99'] or 0:.0f} ms "
            f"({args.assign}); utilisation {100.0 * (sim.utilisation or 0.0):.0f} %"
        )
        print(
            f"  robot contacts {sim.robot_contacts}, collisions {sim.collisions}, min separation {separation_line(sim)}"
        )
        for b in plan.breakdowns:
            print(f"  breakdown: {b.robot} at {b.at:g} s for {b.duration:g} s")
        undone = left_undone_line(sim)
        if undone:
            print(f"  {undone}")
        if result.recording is not None:
            print(f"  recording: {result.recording}")
    return run_exit("fleet", result.failure_reason())
