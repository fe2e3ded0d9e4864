"""Argument helpers shared by the subcommands."""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Callable
from pathlib import Path as FilePath

from arcpath.files import nearest_existing, unwritable_reason
from arcpath.planner.plan import OBJECTIVES
from arcpath.planner.scene import Scene
from arcpath.planner.scene_io import resolve_route
from arcpath.progress import format_duration
from arcpath.scenes import bundled_scene_path

__all__ = [
    "DEFAULT_SCENE",
    "LARGE_SCENE_OBSTACLES",
    "LONG_RUN_SECONDS",
    "SIM_STEPS_PER_SECOND",
    "add_rrd_args",
    "add_scene_args",
    "add_start_heading_arg",
    "add_vda5050_args",
    "heading_degrees",
    "load_scene_arg",
    "long_run_warning",
    "make_parent",
    "output_dir",
    "output_path",
    "png_path",
    "positive_number",
    "resolve_route",
    "rrd_name",
    "run_exit",
    "vda5050_header",
    "whole_number",
    "write_messages",
]

#: The bundled seed scene.
DEFAULT_SCENE = bundled_scene_path()


def add_scene_args(p: argparse.ArgumentParser, *, route_required: bool = True, many_routes: bool = False) -> None:
    p.add_argument(
        "--scene",
        default=str(DEFAULT_SCENE),
        help="scene file (TOML) or a bundled scene's name; default: the bundled seed scene",
    )
    p.add_argument(
        "--route",
        nargs="+",
        required=route_required,
        action="append" if many_routes else "store",
        metavar="POINT",
        help="route points in order: names from the scene or x,y"
        + ("; repeat --route for several routes" if many_routes else ""),
    )
    p.add_argument(
        "--objective",
        choices=OBJECTIVES,
        default="length",
        help="what to minimise: length, the paper's time (instant speed changes) or the robot's "
        "drive time (wheel speed and acceleration)",
    )


def heading_degrees(text: str) -> float:
    """``type=`` for ``--start-heading``: a finite angle in degrees, returned
    in radians (the library's unit); anything else is a usage error (exit 2)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite angle in degrees, got {text!r}")
    return math.radians(value)


def add_start_heading_arg(p: argparse.ArgumentParser) -> None:
    """``--start-heading DEG``: plan from a pose (the robot leaves the start facing DEG)."""
    p.add_argument(
        "--start-heading",
        metavar="DEG",
        type=heading_degrees,
        help="leave the start facing this heading (degrees counter-clockwise from +x): the path starts "
        "on a turning circle tangent to it",
    )


def output_path(text: str) -> str:
    """``type=`` for an output file option: checked before any work, so a bad
    name is a one-line usage error (exit 2): not a directory, writable if it
    exists, and in a directory that is writable or, when it does not exist
    yet, can be made in the nearest existing one (:func:`make_parent` makes
    it when the file is written; ``--rrd`` does the same)."""
    path = FilePath(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text} is a directory")
    existing = nearest_existing(path.parent)
    if not existing.is_dir():
        raise argparse.ArgumentTypeError(f"{text}: cannot create its directory: {existing} is not a directory")
    if unwritable_reason(existing) is not None or (path.exists() and not os.access(path, os.W_OK)):
        raise argparse.ArgumentTypeError(f"{text}: not writable")
    return text


def make_parent(path: str | os.PathLike) -> None:
    """Make the directory an output file goes in, if it does not exist yet."""
    FilePath(path).parent.mkdir(parents=True, exist_ok=True)


def png_path(text: str) -> str:
    """``type=`` for an output PNG option: checked before any work, so a bad name
    is a one-line usage error (exit 2), not a traceback after planning."""
    if FilePath(text).suffix.lower() != ".png":
        raise argparse.ArgumentTypeError(f"{text}: expected a file name ending in .png")
    return output_path(text)


#: Scenes up to this many obstacles plan in about a second or a few
#: (bench/scaling.py, bench/tour_speed.py); larger ones, up to the loader's
#: 10,000, load with a warning on stderr that planning may take tens of
#: seconds (bench/tour_speed.py --big: 10-30 s for direct queries, tours and
#: the time objective on 10,000 obstacles).
LARGE_SCENE_OBSTACLES = 1000


#: A run longer than this (s of robot time: the plan's drive time) is
#: announced before it starts, with how long it will take: 3600 s is 864,000
#: physics steps at 240 Hz, about 35 s at SIM_STEPS_PER_SECOND.
LONG_RUN_SECONDS = 3600.0

#: Physics steps per wall second of a single robot's run without recording,
#: for the long-run estimate: bench/sim_speed.py measures O->A (23,127 steps)
#: in 0.57 s (about 40,000 steps/s) and bench/run.py 117x real time (28,000
#: steps/s); rounded down, since a loaded machine and a recording are slower.
SIM_STEPS_PER_SECOND = 25_000


def long_run_warning(
    command: str, drive_time: float, dt: float, *, runs: int = 1, recording: bool = False
) -> str | None:
    """The one-line warning for a run of ``drive_time`` s of robot time (``runs``
    of them) at physics step ``dt`` (s), or None when it is no longer than
    :data:`LONG_RUN_SECONDS`: its step count and the wall time that takes at
    :data:`SIM_STEPS_PER_SECOND`."""
    if not drive_time > LONG_RUN_SECONDS:
        return None
    steps = math.ceil(drive_time / dt) * runs
    wall = steps / SIM_STEPS_PER_SECOND
    many = f" x {runs} runs" if runs > 1 else ""
    slower = ", longer with the recording" if recording else ""
    return (
        f"arcpath {command}: warning: a long run: drive time {drive_time:,.0f} s{many} (more than "
        f"{LONG_RUN_SECONDS:,.0f} s) is {steps:,} physics steps, about {format_duration(wall)} at "
        f"{SIM_STEPS_PER_SECOND:,} steps/s{slower}; --progress shows the time left"
    )


def load_scene_arg(path: str) -> Scene:
    import sys

    from arcpath.api import load_scene

    scene = load_scene(path)
    if len(scene.obstacles) > LARGE_SCENE_OBSTACLES:
        print(
            f"arcpath: warning: {path} has {len(scene.obstacles)} obstacles, more than {LARGE_SCENE_OBSTACLES}; "
            "planning may take tens of seconds (measured: 10-30 s at 10,000)",
            file=sys.stderr,
        )
    return scene


def positive_number(hi: float = math.inf) -> Callable[[str], float]:
    """An argparse ``type`` for a finite number in (0, ``hi``]."""

    def parse(text: str) -> float:
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text}: not a number") from None
        if not (0.0 < x <= hi and math.isfinite(x)):
            bound = "> 0" if math.isinf(hi) else f"> 0 and <= {hi:g}"
            raise argparse.ArgumentTypeError(f"{text}: must be {bound}")
        return x

    return parse


def whole_number(text: str, minimum: int = 1) -> int:
    """An argparse ``type`` for a whole number >= ``minimum`` (default 1)."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text}: not a whole number") from None
    if n < minimum:
        raise argparse.ArgumentTypeError(f"{text}: must be >= {minimum}")
    return n


def rrd_name(text: str) -> str:
    """``type=`` for ``--rrd``: a file name ending in ``.rrd``."""
    if not text.lower().endswith(".rrd"):
        raise argparse.ArgumentTypeError(f"{text}: expected a file name ending in .rrd")
    return text


def add_rrd_args(p: argparse.ArgumentParser, default: str) -> None:
    """``--rrd PATH`` or ``--no-rrd``; ``default`` says where the recording goes without either."""
    rec = p.add_mutually_exclusive_group()
    rec.add_argument(
        "--rrd", metavar="PATH", type=rrd_name, help=f"write the Rerun recording here (default: {default})"
    )
    rec.add_argument("--no-rrd", action="store_true", help="do not record the run")


def run_exit(command: str, reason: str | None) -> int:
    """The exit code of a run: 0 when clean (``reason`` None), else ``reason`` as
    one line ``arcpath COMMAND: REASON`` on stderr and exit 4."""
    import sys

    from arcpath.planner.errors import EXIT_OK, EXIT_RUN_NOT_CLEAN

    if reason is None:
        return EXIT_OK
    print(f"arcpath {command}: {reason}", file=sys.stderr)
    return EXIT_RUN_NOT_CLEAN


def output_dir(text: str) -> str:
    """``type=`` for an output directory option: checked before any work (one
    line, exit 2): a directory that is writable, or one that can be made in the
    nearest existing directory (made when the files are written)."""
    path = FilePath(text)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"{text} is not a directory")
    existing = nearest_existing(path)
    if not existing.is_dir():
        raise argparse.ArgumentTypeError(f"{text}: cannot create it: {existing} is not a directory")
    if unwritable_reason(existing) is not None:
        raise argparse.ArgumentTypeError(f"{text}: not writable")
    return text


def _non_negative(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text}: not a number") from None
    if not (math.isfinite(x) and x >= 0):
        raise argparse.ArgumentTypeError(f"{text}: must be >= 0")
    return x


def _timestamp(text: str) -> str:
    from arcpath.interop.vda5050 import parse_timestamp

    try:
        parse_timestamp(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None
    return text


def add_vda5050_args(p: argparse.ArgumentParser, *, serial: bool = True) -> argparse._ArgumentGroup:
    """The header flags of the VDA 5050 messages (``docs/vda5050.md``)."""
    g = p.add_argument_group("VDA 5050 (docs/vda5050.md)")
    g.add_argument("--manufacturer", default="arcpath", help="the messages' manufacturer (default arcpath)")
    if serial:
        g.add_argument("--serial-number", default="agv1", help="the vehicle's serialNumber (default agv1)")
    g.add_argument("--map-id", help="nodePosition.mapId (default: the scene's name)")
    g.add_argument(
        "--order-id",
        help="orderId (default: map, route and a digest of the nodes and edges: the same plan, the same id)",
    )
    g.add_argument(
        "--corridor-clearance",
        type=_non_negative,
        metavar="C",
        help="clearance (u) the edges' corridors keep (default: the scene's; the side a path hugs then has none)",
    )
    g.add_argument(
        "--timestamp",
        type=_timestamp,
        metavar="ISO8601",
        help="the order's timestamp, e.g. 2026-01-02T03:04:05.00Z (default: now); pin it for a reproducible file",
    )
    return g


def vda5050_header(args: argparse.Namespace):
    """The :class:`~arcpath.interop.vda5050.Header` the flags ask for."""
    from arcpath.interop.vda5050 import Header

    return Header(
        manufacturer=args.manufacturer,
        serial_number=getattr(args, "serial_number", None) or "agv1",
        order_id=args.order_id,
        timestamp=args.timestamp,
        map_id=args.map_id,
    )


def write_messages(files: dict[str, object], jsonl: bool = False) -> None:
    """Write each message (or, with ``jsonl``, each list of messages) to its file,
    making missing directories; a failure is one line, exit 2."""
    from arcpath.interop.vda5050 import write_json, write_jsonl
    from arcpath.planner.errors import InputFileError

    for name, message in files.items():
        try:
            make_parent(name)
            if jsonl:
                write_jsonl(name, message)  # type: ignore[arg-type]
            else:
                write_json(name, message)
        except OSError as err:
            raise InputFileError(name, "", f"cannot write it ({err.strerror or type(err).__name__})") from None
