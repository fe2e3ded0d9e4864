"""``arcpath simulate``: plan a route, drive it in the physics simulation, record it.

A thin layer over :func:`arcpath.session.run_task`. Exit 0 when the goal was
reached cleanly, 4 when the run was not clean (collision, rollover,
overspeed, clearance violation or fault; the reason goes to stderr), 2 for
bad input (an unwritable recording is caught before any work), 130 on Ctrl-C.
"""

from __future__ import annotations

import argparse
import functools
import json
import pathlib
import sys

from .common import (
    add_rrd_args,
    add_scene_args,
    add_start_heading_arg,
    add_vda5050_args,
    load_scene_arg,
    long_run_warning,
    make_parent,
    output_path,
    png_path,
    positive_number,
    resolve_route,
    run_exit,
    vda5050_header,
    whole_number,
    write_messages,
)

__all__ = ["DEFAULT_LOGS_DIR", "add_parser", "add_recording_args", "recording_path", "run", "sim_options"]

#: Default directory of the recordings, relative to the working directory.
DEFAULT_LOGS_DIR = pathlib.Path("logs")


def add_recording_args(p: argparse.ArgumentParser) -> None:
    """``--rrd PATH`` / ``--no-rrd`` and ``--progress`` / ``--no-progress``."""
    add_rrd_args(p, f"{DEFAULT_LOGS_DIR}/<scene>-<route>-<objective>-<UTC time>.rrd")
    p.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="show a progress bar on stderr (default: only on a terminal)",
    )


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

    sim_params = SimParams(
        stop_on_rollover=not args.no_stop_on_rollover,
        speed_scale=args.speed_scale,
        patience=getattr(args, "patience", SimParams().patience),
    )
    pursuit = PursuitParams(
        limit_turn_speed=not args.no_turn_limit,
        slip_margin=getattr(args, "slip_margin", 0.0),
        slip_allowance=getattr(args, "slip_allowance", PursuitParams().slip_allowance),
    )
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
    add_start_heading_arg(p)
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a summary")
    add_recording_args(p)
    p.add_argument(
        "--plot",
        metavar="FILE.png",
        type=png_path,
        help="draw the trajectory, the events and the speed against its limit to a PNG",
    )
    p.add_argument(
        "--vda5050",
        metavar="ORDER.json",
        type=output_path,
        help="write the planned route as a VDA 5050 2.1.0 order message (docs/vda5050.md)",
    )
    p.add_argument(
        "--vda5050-state",
        metavar="FILE.jsonl",
        type=output_path,
        help="write the run's VDA 5050 2.1.0 state messages, one JSON object a line",
    )
    p.add_argument(
        "--vda5050-rate",
        type=positive_number(1000.0),
        default=1.0,
        metavar="HZ",
        help="state messages per second of simulated time (default 1)",
    )
    add_vda5050_args(p)
    p.add_argument(
        "--no-stop-on-rollover",
        action="store_true",
        help="keep driving after a rollover (every episode is still counted)",
    )
    p.add_argument(
        "--patience",
        type=_patience,
        default=30.0,
        metavar="S",
        help="on a floor that changes (a scene with a [sensor]): how long the robot, stopped with no path on "
        "what it knows, retries at each sensor update that changed its map (the same map gives the same "
        "answer) before the run ends blocked, exit 4 (default 30)",
    )
    adv = p.add_argument_group("advanced (to see the monitors fire)")
    adv.add_argument(
        "--speed-scale",
        type=positive_number(100.0),
        default=1.0,
        metavar="FACTOR",
        help="multiply the controller's speed and turn-rate commands by FACTOR (default 1)",
    )
    adv.add_argument(
        "--no-turn-limit",
        action="store_true",
        help="disable the controller's turn-speed limits: drive v0 through the turns",
    )
    adv.add_argument(
        "--slip-margin",
        type=_fraction,
        default=0.0,
        metavar="F",
        help="drive turns slowly enough for an inner wheel slipping by the fraction F (default 0)",
    )
    adv.add_argument(
        "--slip-allowance",
        type=_fraction,
        default=0.05,
        metavar="F",
        help="once the controller measures wheel slip, drive turns slowly enough for slip F (default 0.05; "
        "0 trusts the wheels, e.g. to see --speed-scale roll the robot over)",
    )
    mc = p.add_argument_group("disturbances and Monte Carlo (see docs/guarantees.md)")
    mc.add_argument(
        "--disturb",
        metavar="SPEC",
        type=_disturbance,
        help="seeded disturbances: wheel slip fraction, lateral impulses SIZE@RATE per s, pose noise "
        "SIGMA/HEADING_SIGMA seen by the controller; e.g. slip=0.05,pose=0.05/0.5deg (O A runs clean), "
        "while push=50@0.2 added rolls the robot over (seed 1: at 23 s)",
    )
    mc.add_argument(
        "--runs",
        type=whole_number,
        metavar="N",
        help="run a seeded Monte Carlo of N disturbed runs (no recording) and report the fraction of "
        "clean runs, the worst and 1st-percentile least clearance, the worst tracking error and how "
        "many runs rolled over or collided",
    )
    mc.add_argument(
        "--walkers",
        type=functools.partial(whole_number, minimum=0),
        metavar="N",
        help="put N random walkers on the floor (seeded routes between free points, 0.5-1.5 u/s; a scene "
        "without a [sensor] gets the default one); with --runs, each run draws its own and the report gives "
        "the clean fraction, contacts, the closest approach, replan latency and the time lost",
    )
    mc.add_argument(
        "--seed",
        type=functools.partial(whole_number, minimum=0),
        default=0,
        metavar="S",
        help="master seed of the disturbances and the walkers (default 0)",
    )
    where = mc.add_mutually_exclusive_group()
    where.add_argument(
        "--workers", type=whole_number, metavar="N", help="with --runs: local worker processes (default: the CPU count)"
    )
    where.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="with --runs: run on the Dask distributed scheduler at ADDRESS (needs the dask extra)",
    )
    p.set_defaults(run=run)


def _patience(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text}: not a number") from None
    if not 0.0 <= x <= 1e6:
        raise argparse.ArgumentTypeError(f"{text}: must be >= 0 and <= 1e6 s")
    return x


def _fraction(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text}: not a number") from None
    if not 0.0 <= x < 0.5:
        raise argparse.ArgumentTypeError(f"{text}: must be >= 0 and < 0.5")
    return x


def _disturbance(text: str):
    from arcpath.sim.disturb import parse_disturbance

    try:
        return parse_disturbance(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def run(args: argparse.Namespace) -> int:
    from arcpath.planner.scene_io import check_robot_fits
    from arcpath.progress import ProgressBar
    from arcpath.session import run_task

    scene = load_scene_arg(args.scene)
    check_robot_fits(scene, args.scene)  # planning would pass; the robot's body would not
    labels, points = resolve_route(scene, args.route)
    if args.disturb is not None:
        from arcpath.sim.run import expected_slip

        expected_slip(sim_options(args)[1], args.disturb)  # more slip than the limits allow for: exit 2 now
    if args.runs is not None:
        if args.start_heading is not None:
            print("arcpath simulate: --start-heading does not apply to --runs", file=sys.stderr)
            return 2
        if args.vda5050 or args.vda5050_state:
            print(
                "arcpath simulate: --runs writes no VDA 5050 messages: drop --vda5050 and --vda5050-state",
                file=sys.stderr,
            )
            return 2
        if args.walkers is not None:
            return _walker_monte_carlo(args, scene, labels, points)
        return _monte_carlo(args, scene, labels, points)
    if args.workers is not None or args.scheduler is not None:
        print("arcpath simulate: --workers and --scheduler need --runs", file=sys.stderr)
        return 2
    if args.walkers is not None:
        scene = _walker_scene(scene, args.walkers, args.seed, points)
    rrd = recording_path(args, scene.name, labels, args.objective)
    sim_params, pursuit = sim_options(args)
    disturbance = args.disturb.with_seed(args.seed) if args.disturb is not None else None

    def announce(plan) -> None:
        warning = long_run_warning("simulate", plan.drive_time, sim_params.dt, recording=rrd is not None)
        if warning is not None:
            print(warning, file=sys.stderr)

    try:
        with ProgressBar("simulating", enabled=args.progress) as bar:
            task = run_task(
                scene,
                labels,
                points,
                args.objective,
                rrd_path=rrd,
                progress=bar,
                sim_params=sim_params,
                pursuit=pursuit,
                disturbance=disturbance,
                on_plan=announce,
                start_heading=args.start_heading,
            )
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
    if args.vda5050 or args.vda5050_state:
        _write_vda5050(args, task)
    if args.json:
        print(json.dumps(task.to_json(), allow_nan=False))
    else:
        print("\n".join(task.summary_lines()))
        if args.plot:
            print(f"  figure: {args.plot}")
    return run_exit("simulate", task.failure_reason())


def _write_vda5050(args: argparse.Namespace, task) -> None:
    """The plan's order (``--vda5050``) and the run's states (``--vda5050-state``),
    fed to the interop module as plain samples of the run's trace."""
    from arcpath.interop.vda5050 import VehicleSamples, plan_order, state_messages

    order = plan_order(task.plan, vda5050_header(args), corridor_clearance=args.corridor_clearance)
    if args.vda5050:
        write_messages({args.vda5050: order})
    if args.vda5050_state:
        tr = task.sim.trace
        samples = VehicleSamples(tr.t, tr.x, tr.y, tr.heading, tr.speed, tr.omega, tr.progress)
        states = state_messages(
            order,
            samples,
            args.vda5050_rate,
            meters_per_unit=task.plan.scene.meters_per_unit,
            arrived_at=task.sim.time if task.sim.reached_goal else None,
        )
        write_messages({args.vda5050_state: states}, jsonl=True)


def _scene_file(arg: str) -> pathlib.Path:
    """The file behind ``--scene``: the path itself, else the bundled scene of that name."""
    path = pathlib.Path(arg)
    if path.is_file():
        return path
    from arcpath.scenes import bundled_scene_path

    return bundled_scene_path(arg)


def _monte_carlo(args: argparse.Namespace, scene, labels, points) -> int:
    """``--runs N``: plan once here (so a bad route fails at once, with its exit
    code), then run the N seeded cases through the sweep's executor."""
    from dataclasses import asdict

    from arcpath.montecarlo import monte_carlo_cases, robustness, robustness_lines
    from arcpath.planner.plan import Planner
    from arcpath.sim.disturb import Disturbance

    if args.plot or args.rrd:
        print("arcpath simulate: --runs records nothing: drop --rrd and --plot", file=sys.stderr)
        return 2
    plan = Planner(scene).plan(points, labels=labels, objective=args.objective)
    disturbance = args.disturb if args.disturb is not None else Disturbance()
    sim_params, pursuit = sim_options(args)
    warning = long_run_warning("simulate", plan.drive_time, sim_params.dt, runs=args.runs)
    if warning is not None:
        print(warning, file=sys.stderr)
    sim_over = {k: v for k, v in asdict(sim_params).items() if k in ("stop_on_rollover", "speed_scale", "patience")}
    pur_over = {k: v for k, v in asdict(pursuit).items() if k in ("limit_turn_speed", "slip_margin", "slip_allowance")}
    scene_file = _scene_file(args.scene)
    cases = monte_carlo_cases(
        str(scene_file),
        list(args.route),
        disturbance,
        args.runs,
        args.seed,
        objective=args.objective,
        scene_text=scene_file.read_text(encoding="utf-8"),
        pursuit=pur_over,
        sim=sim_over,
    )
    rows = _run_cases(args, cases)
    if rows is None:
        return 130
    figures = robustness(rows)
    if args.json:
        out = {
            "disturbance": disturbance.spec(),
            "seed": args.seed,
            "scene": scene.name,
            "route": list(labels),
            "objective": args.objective,
            **figures,
        }
        print(json.dumps(out, allow_nan=False))
    else:
        print(
            f"Monte Carlo: {scene.name}, {' -> '.join(labels)} ({args.objective}), disturbance "
            f"{disturbance.spec()}, seed {args.seed}"
        )
        print("\n".join(robustness_lines(figures, scene.clearance)))
    bad = figures["runs"] - round(figures["clean"] * figures["runs"])
    return run_exit("simulate", f"{bad} of {figures['runs']} runs not clean" if bad else None)


def _walker_scene(scene, count: int, seed: int, points):
    """``scene`` with ``count`` random walkers drawn under ``seed`` (exit 2 when they do not fit)."""
    from arcpath.planner.errors import UnsupportedError
    from arcpath.sim.walkers import WalkerParams, walker_scene

    try:
        return walker_scene(scene, WalkerParams(count, seed=seed), points)
    except ValueError as err:
        raise UnsupportedError(str(err)) from None


def _walker_monte_carlo(args: argparse.Namespace, scene, labels, points) -> int:
    """``--walkers N --runs K``: plan once here, draw the first run's walkers here (so a
    floor too crowded for them fails at once, exit 2), then run the baseline (no walker)
    and the K seeded runs through the sweep's executor."""
    from dataclasses import asdict

    from arcpath.montecarlo import run_seeds, walker_cases, walker_figures, walker_lines
    from arcpath.planner.plan import Planner

    if args.plot or args.rrd:
        print("arcpath simulate: --runs records nothing: drop --rrd and --plot", file=sys.stderr)
        return 2
    plan = Planner(scene).plan(points, labels=labels, objective=args.objective)
    _walker_scene(scene, args.walkers, run_seeds(args.seed, args.runs)[0], points)
    sim_params, pursuit = sim_options(args)
    warning = long_run_warning("simulate", plan.drive_time, sim_params.dt, runs=args.runs + 1)
    if warning is not None:
        print(warning, file=sys.stderr)
    sim_over = {k: v for k, v in asdict(sim_params).items() if k in ("stop_on_rollover", "speed_scale")}
    pur_over = {k: v for k, v in asdict(pursuit).items() if k in ("limit_turn_speed", "slip_margin", "slip_allowance")}
    scene_file = _scene_file(args.scene)
    cases = walker_cases(
        str(scene_file),
        list(args.route),
        args.walkers,
        args.runs,
        args.seed,
        objective=args.objective,
        scene_text=scene_file.read_text(encoding="utf-8"),
        pursuit=pur_over,
        sim=sim_over,
        disturbance=args.disturb,
    )
    rows = _run_cases(args, cases)
    if rows is None:
        return 130
    figures = walker_figures(rows[1:], rows[0])
    sensor = "the scene's" if scene.sensor is not None else "default (the scene has none)"
    if args.json:
        out = {
            "walkers": args.walkers,
            "seed": args.seed,
            "scene": scene.name,
            "route": list(labels),
            "objective": args.objective,
            "sensor": sensor,
            **({"disturbance": args.disturb.spec()} if args.disturb is not None else {}),
            **figures,
        }
        print(json.dumps(out, allow_nan=False))
    else:
        disturbed = f", disturbance {args.disturb.spec()}" if args.disturb is not None else ""
        print(
            f"Monte Carlo: {scene.name}, {' -> '.join(labels)} ({args.objective}), {args.walkers} walkers"
            f"{disturbed}, seed {args.seed}, sensor {sensor}"
        )
        print("\n".join(walker_lines(figures)))
    bad = figures["runs"] - round(figures["clean"] * figures["runs"])
    return run_exit("simulate", f"{bad} of {figures['runs']} runs not clean" if bad else None)


def _run_cases(args: argparse.Namespace, cases: list) -> list | None:
    """The Monte Carlo's rows, run through the sweep's executor with a progress bar; None when
    interrupted (Ctrl-C: the caller exits 130)."""
    from arcpath.progress import ProgressBar
    from arcpath.sweep import run_sweep

    try:
        with ProgressBar("simulating", enabled=args.progress) as bar:
            return run_sweep(
                cases, workers=args.workers, scheduler=args.scheduler, progress=lambda done, total: bar(done / total)
            )
    except KeyboardInterrupt:
        print("arcpath simulate: interrupted", file=sys.stderr)
        return None
