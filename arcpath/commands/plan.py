"""``arcpath plan``: the shortest or fastest path, as a table, JSON or a picture."""

from __future__ import annotations

import argparse
import json
import math

from arcpath.api import plan, resolve_points
from arcpath.planner.errors import UnsupportedError
from arcpath.planner.plan import METHODS, Planner, PlanResult

from .common import (
    add_scene_args,
    add_start_heading_arg,
    add_vda5050_args,
    load_scene_arg,
    make_parent,
    output_path,
    png_path,
    vda5050_header,
    write_messages,
)

__all__ = ["add_parser", "convergence_png", "format_table", "run"]


def add_parser(sub) -> None:
    p = sub.add_parser("plan", help="plan a path and print it", description="Plan an exact line-arc path.")
    add_scene_args(p, many_routes=True)
    add_start_heading_arg(p)
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.add_argument(
        "--plot",
        metavar="FILE.png",
        type=png_path,
        help="draw the scene and the path to a PNG (with --method aco also FILE-convergence.png)",
    )
    p.add_argument(
        "--method",
        choices=METHODS,
        default="exact",
        help="exact: the exact search; aco: an ant colony (MAX-MIN Ant System) picks the route",
    )
    p.add_argument(
        "--vda5050",
        metavar="ORDER.json",
        type=output_path,
        help="write the route as a VDA 5050 2.1.0 order message (one route; docs/vda5050.md)",
    )
    add_vda5050_args(p)
    aco = p.add_argument_group("ant colony (--method aco)")
    aco.add_argument("--seed", type=int, help="random seed (default 1)")
    aco.add_argument("--ants", type=int, help="ants per generation (default 50)")
    aco.add_argument("--generations", type=int, help="generations (default 100)")
    aco.add_argument(
        "--evaporation",
        type=float,
        metavar="RHO",
        help="fraction of pheromone evaporating per generation, in (0, 1] (default 0.8)",
    )
    aco.add_argument("--alpha", type=float, help="pheromone exponent (default 1)")
    aco.add_argument("--beta", type=float, help="heuristic exponent (default 1 for step, 5 for goal)")
    aco.add_argument(
        "--heuristic",
        choices=("step", "goal"),
        help="eta = 1/step cost, or 1/(step + straight line to the goal) (default step)",
    )
    p.set_defaults(run=run)


_ACO_FLAGS = ("seed", "ants", "generations", "evaporation", "alpha", "beta", "heuristic")


def _aco_params(args: argparse.Namespace):
    """The colony's parameters from the flags (None when not asked for ACO)."""
    given = {k: getattr(args, k) for k in _ACO_FLAGS if getattr(args, k) is not None}
    if args.method != "aco":
        if given:
            raise UnsupportedError(f"--{next(iter(given))} applies to --method aco only")
        return None
    from arcpath.planner.aco import AcoParams

    try:
        return AcoParams(**given)
    except ValueError as err:
        raise UnsupportedError(f"invalid ant colony parameter: {err}") from None


def convergence_png(plot: str, number: int | None = None) -> str:
    """Where ``--plot FILE.png --method aco`` writes the convergence figure
    (of route ``number`` when there are several)."""
    stem = plot[: -len(".png")]
    return f"{stem}-convergence.png" if number is None else f"{stem}-convergence-{number}.png"


def _xy(p) -> str:
    return f"({p[0]:.4f}, {p[1]:.4f})"


def format_table(result: PlanResult) -> str:
    """The path as a table like the seed paper's Table 3, with times."""
    rows = result.to_json()["segments"]
    head = f"{'No':>3}  {'Start':<22} {'End':<22} {'Type':<5} {'Centre':<22} {'Radius':>8} {'Speed':>7} {'Length':>10} {'Time':>9}"
    lines = [
        f"scene {result.scene.name}: {' -> '.join(result.route)} (objective: {result.objective}"
        + (f", start heading {math.degrees(result.start_heading):g} deg)" if result.start_heading is not None else ")"),
        head,
        "-" * len(head),
    ]
    for i, r in enumerate(rows, 1):
        centre = _xy(r["center"]) if r["type"] == "arc" else ""
        radius = f"{r['radius']:.4f}" if r["type"] == "arc" else ""
        lines.append(
            f"{i:>3}  {_xy(r['start']):<22} {_xy(r['end']):<22} {r['type']:<5} {centre:<22} {radius:>8} "
            f"{r.get('speed', result.scene.speed.straight):>7.4f} {r['length']:>10.4f} {r['time']:>9.4f}"
        )
    lines.append("-" * len(head))
    lines.append(
        f"total length {result.length:.4f} u, time {result.time:.4f} s, drive time {result.drive_time:.4f} s "
        "(from rest to rest at the robot's wheel limits)"
    )
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    scene = load_scene_arg(args.scene)
    aco_params = _aco_params(args)
    if args.vda5050 and len(args.route) > 1:
        raise UnsupportedError(f"--vda5050 writes one order: give one --route, not {len(args.route)}")
    for tokens in args.route:  # every route's points checked before any planning
        resolve_points(scene, tokens)
    planner = Planner(scene)
    results = [
        plan(
            scene,
            tokens,
            objective=args.objective,
            method=args.method,
            aco_params=aco_params,
            planner=planner,
            start_heading=args.start_heading,
        )
        for tokens in args.route
    ]
    colonies = [r.aco.to_json() if r.aco is not None else None for r in results]
    figures = []
    if args.plot:
        from arcpath.planner.plot import plot_convergence, plot_plans

        make_parent(args.plot)
        plot_plans(scene, results, args.plot)
        figures.append(f"figure written to {args.plot}")
        for k, (result, aco) in enumerate(zip(results, colonies)):
            if aco is None:
                continue
            png = convergence_png(args.plot, k + 1 if len(results) > 1 else None)
            unit = "u" if result.objective == "length" else "s"
            title = f"{scene.name}: {' -> '.join(result.route)}, ant colony ({aco['ants']} ants, seed {aco['seed']})"
            plot_convergence(aco["best_per_generation"], aco["mean_per_generation"], png, title=title, unit=unit)
            figures.append(f"convergence figure written to {png}")
    if args.vda5050:
        from arcpath.interop.vda5050 import plan_order

        write_messages(
            {args.vda5050: plan_order(results[0], vda5050_header(args), corridor_clearance=args.corridor_clearance)}
        )
        figures.append(f"VDA 5050 order written to {args.vda5050}")
    if args.json:
        if len(results) == 1:
            print(json.dumps(results[0].to_json()))
        else:
            print(json.dumps({"scene": scene.name, "plans": [r.to_json() for r in results]}))
        return 0
    for k, (result, aco) in enumerate(zip(results, colonies)):
        if k:
            print()
        print(format_table(result))
        if aco is not None:
            print(
                f"ant colony: {aco['ants']} ants x {aco['generations']} generations, seed {aco['seed']}, "
                f"evaporation {aco['evaporation']:g}, alpha {aco['alpha']:g}, beta {aco['beta']:g} "
                f"({aco['heuristic']} heuristic); best tour in generation {aco['generation_of_best'] + 1}, "
                f"{aco['dead_ends']} dead-end ants"
            )
    for line in figures:
        print(line)
    return 0
