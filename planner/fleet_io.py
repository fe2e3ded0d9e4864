"""Fleet files (TOML): a floor and the robots that share it, with one-line errors.

A fleet file looks like::

    scene = "cumcm2012.toml"       # relative to this file; or a bundled scene's name
    separation = 6.0               # least centre-to-centre distance, u (default 2 * robot.radius + 2,
                                   # the scene's [robot] table)

    [[robots]]
    name = "agv1"
    route = ["O", "A"]             # scene point names or [x, y] (u); waypoints allowed
    depart = 0.0                   # earliest departure, s (optional, default 0)

Every problem raises :class:`FleetError` (exit code 2), one line naming the
file, the field and the value: unknown keys, wrong types, duplicate names,
route points that are unknown, outside the floor or closer than the
clearance to an obstacle, and two robots that start (or end) closer than
``separation``, and a separation not above the robots' diameter
(``2 * robot.radius``, the scene's ``[robot]`` table: the bodies would
overlap). A bad scene file raises the scene loader's own error.
"""

from __future__ import annotations

import math
import os
import tomllib
from dataclasses import dataclass
from typing import Any

from .errors import InputFileError, RouteError
from .fleet import FleetRobot, separation_message
from .geometry import Point
from .scene import Scene
from .scene_io import check_route_point, load_scene, read_input_text, resolve_point
from .tolerances import MAX_COORDINATE

__all__ = [
    "MAX_FLEET_CHARS",
    "MAX_ROBOTS",
    "Fleet",
    "FleetError",
    "fleet_from_dict",
    "load_fleet",
    "parse_fleet",
]

#: Largest fleet file read (characters).
MAX_FLEET_CHARS = 1_000_000
#: Most robots in one fleet.
MAX_ROBOTS = 500
#: Most points in one robot's route.
MAX_ROUTE_POINTS = 100

_TOP_KEYS = ("scene", "separation", "robots")
_ROBOT_KEYS = ("name", "route", "depart")
_NAME_CHARS = frozenset("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-.")


class FleetError(InputFileError):
    """A fleet file is unusable: ``"file: field: what is wrong"`` (exit code 2)."""


@dataclass(frozen=True, slots=True)
class Fleet:
    """A loaded fleet file: the scene, the separation (u) and the robots, in file order."""

    source: str
    scene: Scene
    separation: float
    robots: tuple[FleetRobot, ...]


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _number(source: str, field: str, value: Any, lo: float, *, lo_open: bool) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise FleetError(source, field, f"expected a number, got {_show(value)}")
    x = float(value)
    if not math.isfinite(x) or x > MAX_COORDINATE:
        raise FleetError(source, field, f"must be finite and at most {MAX_COORDINATE:g}, got {_show(value)}")
    if x < lo or (lo_open and x == lo):
        raise FleetError(source, field, f"must be {'>' if lo_open else '>='} {lo:g}, got {_show(value)}")
    return x


def _point(source: str, field: str, scene: Scene, value: Any) -> tuple[str, Point]:
    if isinstance(value, str):
        try:
            label, p = resolve_point(scene, value)
        except RouteError as err:
            raise FleetError(source, field, str(err)) from None
    elif isinstance(value, list) and len(value) == 2:
        x = _number(source, field, value[0], -MAX_COORDINATE, lo_open=False)
        y = _number(source, field, value[1], -MAX_COORDINATE, lo_open=False)
        label, p = f"{x:g},{y:g}", (x, y)
    else:
        raise FleetError(source, field, f"expected a point name or [x, y], got {_show(value)}")
    try:
        check_route_point(scene, label, p)
    except RouteError as err:
        raise FleetError(source, field, str(err)) from None
    return label, p


def _scene(source: str, value: Any) -> Scene:
    if not isinstance(value, str) or not value.strip():
        raise FleetError(source, "scene", f"expected a scene file or a bundled scene's name, got {_show(value)}")
    from arcpath.scenes import bundled_scene_names, bundled_scene_path

    here = os.path.dirname(os.path.abspath(source)) if source != "<string>" else os.getcwd()
    path = value if os.path.isabs(value) else os.path.join(here, value)
    if not os.path.exists(path) and value in bundled_scene_names():
        path = str(bundled_scene_path(value))
    if not os.path.exists(path):
        raise FleetError(
            source,
            "scene",
            f"no scene file {value!r} (relative to the fleet file) and no bundled scene "
            f"of that name (bundled: {', '.join(bundled_scene_names())})",
        )
    return load_scene(path)  # its SceneError names the scene file, the field and the value


def fleet_from_dict(data: Any, source: str, robot_radius: float | None = None) -> Fleet:
    """Build and validate a :class:`Fleet` from parsed TOML ``data``; raises :class:`FleetError`."""
    if not isinstance(data, dict):
        raise FleetError(source, "", f"expected a table, got {_show(data)}")
    for key in data:
        if key not in _TOP_KEYS:
            raise FleetError(source, key, f"unknown key (expected one of: {', '.join(_TOP_KEYS)})")
    if "scene" not in data:
        raise FleetError(source, "scene", "missing (a scene file relative to this file, or a bundled scene's name)")
    scene = _scene(source, data["scene"])
    if "separation" in data:
        separation = _number(source, "separation", data["separation"], 0.0, lo_open=True)
    else:
        separation = 2.0 * (scene.robot.radius if robot_radius is None else robot_radius) + 2.0
    radius = scene.robot.radius if robot_radius is None else robot_radius
    if not separation > 2.0 * radius:
        raise FleetError(source, "separation", separation_message(separation, radius))
    robots_data = data.get("robots")
    if not isinstance(robots_data, list) or not robots_data:
        raise FleetError(source, "robots", f"expected one or more [[robots]] tables, got {_show(robots_data)}")
    if len(robots_data) > MAX_ROBOTS:
        raise FleetError(source, "robots", f"too many robots: {len(robots_data)} (limit {MAX_ROBOTS})")
    robots: list[FleetRobot] = []
    seen: dict[str, int] = {}
    for i, item in enumerate(robots_data, start=1):
        where = f"robots[{i}]"
        if not isinstance(item, dict):
            raise FleetError(source, where, f"expected a table, got {_show(item)}")
        for key in item:
            if key not in _ROBOT_KEYS:
                raise FleetError(source, f"{where}.{key}", f"unknown key (expected one of: {', '.join(_ROBOT_KEYS)})")
        name = item.get("name")
        if not isinstance(name, str) or not name or len(name) > 64 or not set(name) <= _NAME_CHARS:
            raise FleetError(
                source,
                f"{where}.name",
                f"expected a name of 1 to 64 letters, digits, '_', '-' or '.', got {_show(name)}",
            )
        if name in seen:
            raise FleetError(source, f"{where}.name", f"duplicate robot name {name!r} (also robots[{seen[name]}])")
        seen[name] = i
        route = item.get("route")
        if not isinstance(route, list) or not 2 <= len(route) <= MAX_ROUTE_POINTS:
            raise FleetError(
                source, f"{where}.route", f"expected a list of 2 to {MAX_ROUTE_POINTS} points, got {_show(route)}"
            )
        labels, points = [], []
        for k, value in enumerate(route, start=1):
            label, p = _point(source, f"{where}.route[{k}]", scene, value)
            labels.append(label)
            points.append(p)
        for k in range(1, len(points)):
            if math.hypot(points[k][0] - points[k - 1][0], points[k][1] - points[k - 1][1]) == 0.0:
                raise FleetError(source, f"{where}.route[{k + 1}]", f"repeats the point before it ({labels[k]})")
        depart = _number(source, f"{where}.depart", item.get("depart", 0.0), 0.0, lo_open=False)
        robots.append(FleetRobot(name, tuple(labels), tuple(points), depart))
    for which, idx in (("start", 0), ("goal", -1)):
        for a in range(len(robots)):
            for b in range(a + 1, len(robots)):
                pa, pb = robots[a].points[idx], robots[b].points[idx]
                d = math.hypot(pa[0] - pb[0], pa[1] - pb[1])
                if d < separation:
                    raise FleetError(
                        source,
                        f"robots[{b + 1}].route",
                        f"robots {robots[a].name!r} and {robots[b].name!r} {which} {d:.4g} apart, "
                        f"closer than the separation {separation:g}",
                    )
    return Fleet(source, scene, separation, tuple(robots))


def parse_fleet(text: str, source: str = "<string>", robot_radius: float | None = None) -> Fleet:
    """Parse and validate fleet TOML ``text``; ``source`` names it (and anchors a relative scene path)."""
    if len(text) > MAX_FLEET_CHARS:
        raise FleetError(source, "", f"too large: {len(text)} characters (limit {MAX_FLEET_CHARS})")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise FleetError(source, "", "invalid TOML: " + str(err).replace("\n", " ")) from None
    except RecursionError:
        raise FleetError(source, "", "invalid TOML: values nested too deeply") from None
    return fleet_from_dict(data, source, robot_radius)


def load_fleet(path: str | os.PathLike, robot_radius: float | None = None) -> Fleet:
    """Read, parse and validate the fleet file at ``path``; every problem is a :class:`FleetError`
    (or the scene's :class:`SceneError`) naming the file."""
    source = os.fspath(path)
    return parse_fleet(read_input_text(source, MAX_FLEET_CHARS, FleetError, "fleet file"), source, robot_radius)
