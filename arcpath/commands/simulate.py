"""``arcpath simulate``: plan a route, drive it in the physics simulation, record it.

A thin layer over :func:`arcpath.session.run_task`. Exit 0 when the goal was
reached cleanly, 4 when the run was not clean (collision, rollover,
overspeed, clearance violation or fault; the reason goes to stderr), 2 for
bad input (an unwritable recording is caught before any work), 130 on Ctrl-C.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys

from arcpath.planner.errors import EXIT_OK, EXIT_RUN_NOT_CLEAN

from .common import add_scene_args, load_scene_arg, make_parent, png_path, positive_number, resolve_route

__all__ = ["DEFAULT_LOGS_DIR", "add_parser", "add_recording_args", "recording_path", "run", "sim_options"]

#: Default directory of the recordings, relative to the working directory.
DEFAULT_LOGS_DIR = pathlib.Path("logs")


def _rrd_name(text: str) -> str:
    if not text.lower().endswith(".rrd"):
        raise argparse.ArgumentTypeError(f"{text}: expected a file name ending in .rrd")
    return text


def add_recording_args(p: argparse.ArgumentParser) -> None:
    """``--rrd PATH`` / ``--no-rrd`` and ``--progress`` / ``--no-progress``."""
    rec = p.add_mutually_exclusive_group()
    rec.add_argument("--rrd", metavar="PATH", type=_rrd_name,
                     help=f"write the Rerun recording here (default: {DEFAULT_LOGS_DIR}/<scene>-<route>-<objective>-<UTC time>.rrd)")
    rec.add_argument("--no-rrd", action="store_true", help="do not record the run")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="show a progress bar on stderr (default: only on a terminal)")


def recording_path(args: argparse.Namespace, scene_name: str, labels, objective: str) -> pathlib.Path | None:
    """Where the recording goes: ``--rrd``, none with ``--no-rrd``, else the default under ``logs/``."""
    if args.no_rrd:
        return None
    if args.rrd:
        return pathlib.Path(args.rrd)
    from arcpath.sim.recording import default_recording_path

    return default_recording_path(DEFAULT_LOGS_DIR, scene_name, labels, objective)


def sim_options(args: argparse.Namespace):
    """The :class:`SimParams` and :class:`PursuitParams` the flags ask for."""
    from arcpath.controllers.params import PursuitParams
    from arcpath.sim.params import SimParams

    sim_params = SimParams(stop_on_rollover=not args.no_stop_on_rollover, speed_scale=args.speed_scale)
    pursuit = PursuitParams(limit_turn_speed=not args.no_turn_limit)
    return sim_params, pursuit


def add_parser(sub) -> None:
    p = sub.add_parser(
        "simulate",
        help="plan a route and simulate the robot driving it",
        description="Plan a route, simulate a differential-drive robot tracking it (pymunk) and record the run "
        "(Rerun .rrd). Exit 0: goal reached cleanly; 4: collision, rollover, overspeed, clearance violation "
        "or fault.",
    )
    add_scene_args(p)
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a summary")
    add_recording_args(p)
    p.add_argument("--plot", metavar="FILE.png", type=png_path,
                   help="draw the trajectory, the events and the speed against its limit to a PNG")
    p.add_argument("--no-stop-on-rollover", action="store_true",
                   help="keep driving after a rollover (every episode is still counted)")
    adv = p.add_argument_group("advanced (to see the monitors fire)")
    adv.add_argument("--speed-scale", type=positive_number(100.0), default=1.0, metavar="FACTOR",
                     help="multiply the controller's speed and turn-rate commands by FACTOR (default 1)")
    adv.add_argument("--no-turn-limit", action="store_true",
                     help="disable the controller's turn-speed limits: drive v0 through the turns")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from arcpath.planner.scene_io import check_robot_fits
    from arcpath.progress import ProgressBar
    from arcpath.session import run_task

    scene = load_scene_arg(args.scene)
    check_robot_fits(scene, args.scene)  # planning would pass; the robot's body would not
    labels, points = resolve_route(scene, args.route)
    rrd = recording_path(args, scene.name, labels, args.objective)
    sim_params, pursuit = sim_options(args)
    try:
        with ProgressBar("simulating", enabled=args.progress) as bar:
            task = run_task(scene, labels, points, args.objective, rrd_path=rrd, progress=bar,
                            sim_params=sim_params, pursuit=pursuit)
            if task.sim.reached_goal:
                bar(1.0)
    except KeyboardInterrupt as err:
        partial = getattr(err, "partial_recording", None)
        where = f"; partial recording kept at {partial}" if partial is not None else ""
        print(f"arcpath simulate: interrupted{where}", file=sys.stderr)
        return 130
    except BaseException as err:
        partial = getattr(err, "partial_recording", None)
        if partial is not None:
            print(f"arcpath simulate: partial recording kept at {partial}", file=sys.stderr)
        raise
    if args.plot:
        from arcpath.sim.plot import plot_run

        make_parent(args.plot)
        plot_run(scene, task.plan.path, task.sim, args.plot)
    if args.json:
        print(json.dumps(task.to_json(), allow_nan=False))
    else:
        print("\n".join(task.summary_lines()))
        if args.plot:
            print(f"  figure: {args.plot}")
    reason = task.failure_reason()
    if reason is not None:
        print(f"arcpath simulate: {reason}", file=sys.stderr)
        return EXIT_RUN_NOT_CLEAN
    return EXIT_OK
