"""``arcpath plan``: the shortest or fastest path, as a table, JSON or a picture."""

from __future__ import annotations

import argparse
import json

from planner.plan import PlanResult, Planner

from .common import add_scene_args, load_scene_arg, png_path, resolve_route

__all__ = ["add_parser", "run", "format_table"]


def add_parser(sub) -> None:
    p = sub.add_parser("plan", help="plan a path and print it", description="Plan an exact line-arc path.")
    add_scene_args(p)
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.add_argument("--plot", metavar="FILE.png", type=png_path, help="draw the scene and the path to a PNG")
    p.set_defaults(run=run)


def _xy(p) -> str:
    return f"({p[0]:.4f}, {p[1]:.4f})"


def format_table(result: PlanResult) -> str:
    """The path as a table like the seed paper's Table 3, with times."""
    rows = result.to_json()["segments"]
    head = f"{'No':>3}  {'Start':<22} {'End':<22} {'Type':<5} {'Centre':<22} {'Radius':>8} {'Speed':>7} {'Length':>10} {'Time':>9}"
    lines = [
        f"scene {result.scene.name}: {' -> '.join(result.route)} (objective: {result.objective})",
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
    lines.append(f"total length {result.length:.4f} u, time {result.time:.4f} s")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    scene = load_scene_arg(args.scene)
    labels, points = resolve_route(scene, args.route)
    result = Planner(scene).plan(points, labels=labels, objective=args.objective)
    if args.plot:
        from planner.plot import plot_plans

        plot_plans(scene, [result], args.plot)
    if args.json:
        print(json.dumps(result.to_json()))
    else:
        print(format_table(result))
        if args.plot:
            print(f"figure written to {args.plot}")
    return 0
