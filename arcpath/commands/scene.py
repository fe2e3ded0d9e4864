"""``arcpath scene random``: write a reproducible random scene file."""

from __future__ import annotations

import argparse
import sys

from arcpath.planner.errors import UnsupportedError
from arcpath.planner.scene_io import MAX_OBSTACLES

from .common import make_parent, output_path

__all__ = ["add_parser", "run"]


def add_parser(sub) -> None:
    p = sub.add_parser("scene", help="make scene files", description="Make scene files.")
    kinds = p.add_subparsers(dest="scene_command", required=True)
    r = kinds.add_parser("random", help="a reproducible random floor", description="Write a random scene (TOML).")
    r.add_argument(
        "--obstacles", type=int, required=True, help=f"how many obstacles (0 to {MAX_OBSTACLES}, the loader's limit)"
    )
    r.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    r.add_argument("--size", type=float, help="side of the square floor (default grows with --obstacles)")
    r.add_argument("--clearance", type=float, default=10.0, help="clearance (default 10)")
    r.add_argument("--min-turn-radius", type=float, default=10.0, help="least turning radius (default 10)")
    r.add_argument("--out", type=output_path, help="file to write (default: standard output)")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from arcpath.planner.generate import RandomSceneParams, random_scene
    from arcpath.planner.scene_io import scene_to_toml

    try:
        params = RandomSceneParams(args.obstacles, args.seed, args.size, args.clearance, args.min_turn_radius)
        scene = random_scene(params)
        text = scene_to_toml(scene)
    except ValueError as err:
        raise UnsupportedError(str(err)) from None
    if args.out:
        try:
            make_parent(args.out)
            with open(args.out, "w", encoding="utf-8") as fh:
                fh.write(text)
        except OSError as err:
            raise UnsupportedError(f"cannot write {args.out}: {err.strerror}") from None
        print(f"wrote {args.out}: {len(scene.obstacles)} obstacles, seed {args.seed}", file=sys.stderr)
    else:
        sys.stdout.write(text)
    return 0
