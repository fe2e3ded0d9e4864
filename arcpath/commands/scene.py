"""``arcpath scene random``: write a reproducible random scene file;
``arcpath scene import``: make a scene of a floor map (ROS map_server, MovingAI, DXF);
``arcpath scene warehouse``: a warehouse floor of racks, pick faces, drop stations and docks."""

from __future__ import annotations

import argparse
import os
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
    m = kinds.add_parser(
        "import",
        help="a scene of a floor map",
        description="Make a scene (TOML) of a floor map: a ROS map_server YAML (with its PGM or PNG image), "
        "a MovingAI .map or a DXF drawing. Every blocked cell (occupied, and unknown unless --unknown free) "
        "lies inside the scene's obstacles.",
    )
    m.add_argument("map", metavar="MAP", help="the map file: .yaml (ROS), .map (MovingAI) or .dxf")
    m.add_argument("--out", type=output_path, required=True, metavar="SCENE.toml", help="scene file to write")
    m.add_argument("--clearance", type=float, help="clearance (default 0.4 cell for grids, 10 for a DXF)")
    m.add_argument("--min-turn-radius", type=float, help="least turning radius (default as --clearance)")
    m.add_argument("--point", action="append", default=[], metavar="NAME=X,Y", help="a named route point (repeatable)")
    m.add_argument("--cell", type=float, help="scene units per cell of a MovingAI map (default 1)")
    m.add_argument(
        "--unknown",
        choices=("obstacle", "free"),
        default="obstacle",
        help="a ROS map's unknown cells (default obstacle)",
    )
    m.add_argument(
        "--layer", action="append", default=[], metavar="NAME", help="DXF layer to read (repeatable; default all)"
    )
    m.add_argument("--wall-thickness", type=float, help="width of a DXF's lines as walls")
    m.add_argument(
        "--name-points",
        action="store_true",
        help="grid maps: name pick faces shelfK-J beside shelf blocks, docks dockN in the largest open area and "
        "stations stationN along the walls of the next (docs/fleet.md)",
    )
    w = kinds.add_parser(
        "warehouse",
        help="a warehouse floor: racks, pick faces, stations, docks",
        description="Write a warehouse scene (TOML): ROWS x COLS racks with aisles between them, pick faces "
        "rackK-south / rackK-north, drop stations station1.. along the north wall and docks dock1.. along the "
        "south wall (docs/fleet.md).",
    )
    w.add_argument("--rows", type=int, required=True, help="racks north to south (>= 1)")
    w.add_argument("--cols", type=int, required=True, help="racks west to east (>= 1)")
    w.add_argument(
        "--aisle",
        type=float,
        help="aisle width, u (default 34 for the defaults; refused below what two passing robots need)",
    )
    w.add_argument("--docks", type=int, help="docks along the south wall (default: as many as fit 12 u apart)")
    w.add_argument("--stations", type=int, help="drop stations along the north wall (default: one per column)")
    w.add_argument(
        "--separation", type=float, default=6.0, help="the fleet's separation the aisles are for (default 6)"
    )
    w.add_argument("--clearance", type=float, default=10.0, help="the scene's clearance, u (default 10)")
    w.add_argument("--min-turn-radius", type=float, default=10.0, help="least turning radius, u (default 10)")
    w.add_argument("--out", type=output_path, help="file to write (default: standard output)")
    p.set_defaults(run=run)


def _point(text: str) -> tuple[str, tuple[float, float]]:
    name, sep, xy = text.partition("=")
    parts = xy.split(",")
    try:
        if not (sep and name and len(parts) == 2):
            raise ValueError
        x, y = float(parts[0]), float(parts[1])
    except ValueError:
        raise UnsupportedError(f"--point {text!r}: expected NAME=X,Y, e.g. A=1.5,2") from None
    return name, (x, y)


def run_import(args: argparse.Namespace) -> int:
    from arcpath.interop.scene_import import ImportParams, import_map
    from arcpath.planner.scene_io import scene_to_toml

    try:
        params = ImportParams(
            clearance=args.clearance,
            min_turn_radius=args.min_turn_radius,
            points=tuple(_point(t) for t in args.point),
            cell=args.cell,
            unknown=args.unknown,
            layers=tuple(args.layer),
            wall_thickness=args.wall_thickness,
        )
    except ValueError as err:
        raise UnsupportedError(str(err)) from None
    if args.name_points and args.map.lower().endswith(".dxf"):
        raise UnsupportedError("--name-points applies to grid maps (ROS, MovingAI), not a DXF drawing")
    result = import_map(args.map, params)
    scene, named = result.scene, ""
    if args.name_points:
        scene, named = _name_points(args, scene)
    text = scene_to_toml(scene)
    _write(args.out, text)
    print(f"wrote {args.out}: {result.summary()}{named}", file=sys.stderr)
    return 0


def _name_points(args: argparse.Namespace, scene):
    """``scene`` with the grid's pick faces, docks and stations named, and the summary's tail."""
    from arcpath.interop.grid_points import with_grid_points
    from arcpath.interop.movingai import read_movingai
    from arcpath.interop.ros_map import read_ros_map
    from arcpath.interop.scene_import import detect_format

    kind = detect_format(args.map)
    if kind == "movingai":
        grid = read_movingai(args.map, 1.0 if args.cell is None else args.cell)
    elif kind == "ros":
        ros = read_ros_map(args.map)
        if ros.origin[2] != 0.0:
            raise UnsupportedError("--name-points: a ROS map with a turned origin (yaw != 0) is not supported")
        grid = ros.grid(unknown_blocked=args.unknown == "obstacle")
    else:
        raise UnsupportedError("--name-points applies to grid maps (ROS, MovingAI), not a DXF drawing")
    try:
        scene, named = with_grid_points(scene, grid)
    except ValueError as err:
        raise UnsupportedError(f"--name-points: {err}") from None
    return scene, f"; named {named.summary()}"


def _write(path: str, text: str) -> None:
    tmp = f"{path}.part"
    try:
        make_parent(path)
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except OSError as err:
        raise UnsupportedError(f"cannot write {path}: {err.strerror}") from None


def run_warehouse(args: argparse.Namespace) -> int:
    from arcpath.planner.scene_io import scene_to_toml
    from arcpath.planner.warehouse import WarehouseParams, warehouse_scene

    try:
        params = WarehouseParams(
            rows=args.rows,
            cols=args.cols,
            aisle=args.aisle,
            docks=args.docks,
            stations=args.stations,
            separation=args.separation,
            clearance=args.clearance,
            min_turn_radius=args.min_turn_radius,
        )
        scene = warehouse_scene(params)
    except ValueError as err:
        raise UnsupportedError(str(err)) from None
    command = f"arcpath scene warehouse --rows {args.rows} --cols {args.cols}"
    for flag in ("aisle", "docks", "stations"):
        if getattr(args, flag) is not None:
            command += f" --{flag} {getattr(args, flag):g}"
    for flag, default in (("separation", 6.0), ("clearance", 10.0), ("min_turn_radius", 10.0)):
        if getattr(args, flag) != default:
            command += f" --{flag.replace('_', '-')} {getattr(args, flag)!r}"
    text = f"# Made by: {command}\n" + scene_to_toml(scene)
    names = [n for n, _ in scene.points]
    summary = (
        f"{len(scene.obstacles)} racks, aisles {params.aisle_width:g} u (at least {params.min_aisle:g}), "
        f"{sum(n.startswith('rack') for n in names)} pick faces, {sum(n.startswith('station') for n in names)} "
        f"stations, {sum(n.startswith('dock') for n in names)} docks, floor {params.width:g} x {params.height:g} u"
    )
    if args.out:
        _write(args.out, text)
        print(f"wrote {args.out}: {summary}", file=sys.stderr)
    else:
        sys.stdout.write(text)
        print(summary, file=sys.stderr)
    return 0


def run(args: argparse.Namespace) -> int:
    if args.scene_command == "import":
        return run_import(args)
    if args.scene_command == "warehouse":
        return run_warehouse(args)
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
