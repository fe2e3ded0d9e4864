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

A *shift* file (:func:`load_shift`) has robots with a ``start`` instead of a
``route`` and transport tasks, listed or generated::

    scene = "warehouse-3x5.toml"
    dwell = 5.0                    # s at each pickup and drop (optional, default 0)

    [[robots]]
    name = "agv1"
    start = "dock1"                # a named point (a dock): parked there at time 0

    [[tasks]]
    name = "t1"
    pickup = "rack3-south"         # named points, different
    drop = "station2"
    release = 12.5                 # s, >= 0 (optional, default 0): unknown before then

    [stream]                       # tasks released by a seeded Poisson process
    rate = 180.0                   # tasks per hour, > 0
    seed = 1                       # integer >= 0
    pickups = ["rack*-*"]          # point names, or patterns with * and ?
    drops = ["station*"]
    until = 1200.0                 # s, > 0: no release at or after it

A file may list tasks, have a stream, or both. :func:`fleet_kind` tells the
two kinds of file apart and :func:`load_any` loads either; a robot with both
``start`` and ``route``, a file mixing the two kinds of robot, and tasks,
``dwell`` or ``[stream]`` with route robots are one-line errors naming the
field.
"""

from __future__ import annotations

import fnmatch
import math
import os
import tomllib
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import InputFileError, RouteError
from .fleet import FleetRobot, separation_message
from .fleet.tasks import ShiftRobot, Task
from .geometry import Point
from .scene import Scene
from .scene_io import check_route_point, load_scene, read_input_text, resolve_point
from .tolerances import MAX_COORDINATE

__all__ = [
    "MAX_FLEET_CHARS",
    "MAX_ROBOTS",
    "MAX_TASKS",
    "Fleet",
    "FleetError",
    "Shift",
    "fleet_from_dict",
    "fleet_kind",
    "load_any",
    "load_fleet",
    "load_shift",
    "parse_fleet",
    "parse_shift",
    "shift_from_dict",
    "stream_tasks",
]

#: Largest fleet file read (characters).
MAX_FLEET_CHARS = 1_000_000
#: Most robots in one fleet.
MAX_ROBOTS = 500
#: Most points in one robot's route.
MAX_ROUTE_POINTS = 100

#: Most tasks in one shift (listed and generated together).
MAX_TASKS = 20_000

_TOP_KEYS = ("scene", "separation", "robots")
_ROBOT_KEYS = ("name", "route", "depart")
_SHIFT_TOP_KEYS = ("scene", "separation", "dwell", "robots", "tasks", "stream")
_SHIFT_ONLY_KEYS = ("dwell", "tasks", "stream")
_SHIFT_ROBOT_KEYS = ("name", "start")
_TASK_KEYS = ("name", "pickup", "drop", "release")
_STREAM_KEYS = ("rate", "seed", "pickups", "drops", "until")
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


@dataclass(frozen=True, slots=True)
class Shift:
    """A loaded shift file.

    Attributes
    ----------
    scene : the floor
    separation : u, least centre-to-centre distance
    dwell : s at each pickup and drop
    robots : the robots, in file order, each parked at its start at time 0
    tasks : listed and generated, sorted by release (s) then name
    until : s, the stream's end (no release at or after it); inf without a stream
    source : the file
    """

    scene: Scene
    separation: float
    dwell: float
    robots: tuple[ShiftRobot, ...]
    tasks: tuple[Task, ...]
    until: float = math.inf
    source: str = "<string>"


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


def fleet_kind(data: Any, source: str = "<string>") -> str:
    """``"shift"`` or ``"fleet"``: what kind of file parsed TOML ``data`` is.

    A shift has ``dwell``, ``[[tasks]]`` or ``[stream]``, or robots with a
    ``start``; anything else is a fleet (whose own loader then finds what is
    wrong with it). Raises :class:`FleetError` naming the field for a robot
    with both ``start`` and ``route``, for a file mixing robots of the two
    kinds, and for shift keys beside route robots.
    """
    if not isinstance(data, dict):
        return "fleet"
    robots = data.get("robots")
    items = list(enumerate(robots, start=1)) if isinstance(robots, list) else []
    starts = [i for i, r in items if isinstance(r, dict) and "start" in r]
    routes = [i for i, r in items if isinstance(r, dict) and "route" in r]
    both = sorted(set(starts) & set(routes))
    if both:
        raise FleetError(
            source,
            f"robots[{both[0]}]",
            "has both start and route: a shift's robot has a start (a dock), a fleet's robot a route",
        )
    if starts and routes:
        first, other = (starts[0], routes[0]) if starts[0] < routes[0] else (routes[0], starts[0])
        kind = "route" if other in routes else "start"
        first_kind = "start" if kind == "route" else "route"
        raise FleetError(
            source,
            f"robots[{other}].{kind}",
            f"robots[{first}] has a {first_kind} but this one a {kind}: a file is either a shift "
            "(every robot has a start) or a fleet (every robot has a route)",
        )
    shift_keys = [k for k in _SHIFT_ONLY_KEYS if k in data]
    if shift_keys and routes:
        raise FleetError(
            source,
            shift_keys[0],
            f"belongs to a shift, whose robots have a start, but robots[{routes[0]}] has a route "
            "(a fleet of one-way trips has no tasks, dwell or stream)",
        )
    return "shift" if starts or shift_keys else "fleet"


def _common(source: str, data: Any, keys: tuple[str, ...], robot_radius: float | None) -> tuple[Scene, float, list]:
    """The checks a fleet and a shift share: the top-level keys, the scene, the separation and the
    robots' list; returns (scene, separation, robot tables)."""
    if not isinstance(data, dict):
        raise FleetError(source, "", f"expected a table, got {_show(data)}")
    for key in data:
        if key not in keys:
            raise FleetError(source, key, f"unknown key (expected one of: {', '.join(keys)})")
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
    return scene, separation, robots_data


def _name(source: str, field: str, value: Any) -> str:
    if not isinstance(value, str) or not value or len(value) > 64 or not set(value) <= _NAME_CHARS:
        raise FleetError(
            source, field, f"expected a name of 1 to 64 letters, digits, '_', '-' or '.', got {_show(value)}"
        )
    return value


def _robot_table(source: str, i: int, item: Any, keys: tuple[str, ...], seen: dict[str, int]) -> str:
    """Check robot table ``i`` (keys, name, unique); return its name."""
    where = f"robots[{i}]"
    if not isinstance(item, dict):
        raise FleetError(source, where, f"expected a table, got {_show(item)}")
    for key in item:
        if key not in keys:
            raise FleetError(source, f"{where}.{key}", f"unknown key (expected one of: {', '.join(keys)})")
    name = _name(source, f"{where}.name", item.get("name"))
    if name in seen:
        raise FleetError(source, f"{where}.name", f"duplicate robot name {name!r} (also robots[{seen[name]}])")
    seen[name] = i
    return name


def _not_a_shift(source: str, data: Any) -> None:
    if fleet_kind(data, source) == "shift":
        field = next((k for k in _SHIFT_ONLY_KEYS if k in data), "robots[1].start")
        raise FleetError(source, field, "this is a shift file (robots with a start, tasks): load it with load_shift")


def fleet_from_dict(data: Any, source: str, robot_radius: float | None = None) -> Fleet:
    """Build and validate a :class:`Fleet` from parsed TOML ``data``; raises :class:`FleetError`."""
    _not_a_shift(source, data)
    scene, separation, robots_data = _common(source, data, _TOP_KEYS, robot_radius)
    robots: list[FleetRobot] = []
    seen: dict[str, int] = {}
    for i, item in enumerate(robots_data, start=1):
        where = f"robots[{i}]"
        name = _robot_table(source, i, item, _ROBOT_KEYS, seen)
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


def _named_point(source: str, field: str, scene: Scene, value: Any) -> tuple[str, Point]:
    """A scene's named point (checked as a route point), by name."""
    if not isinstance(value, str):
        raise FleetError(source, field, f"expected a point name, got {_show(value)}")
    if value not in dict(scene.points):
        names = [n for n, _ in scene.points]
        known = ", ".join(names[:12]) + (", ..." if len(names) > 12 else "")
        raise FleetError(source, field, f"unknown point {value!r} (known: {known or 'none'})")
    return _point(source, field, scene, value)


def _labels(source: str, field: str, scene: Scene, value: Any) -> tuple[str, ...]:
    """The scene's point names that a list of names and ``*``/``?`` patterns picks, in scene order."""
    if not isinstance(value, list) or not value:
        raise FleetError(source, field, f"expected a list of one or more point names or patterns, got {_show(value)}")
    names = [n for n, _ in scene.points]
    picked: set[str] = set()
    for k, item in enumerate(value, start=1):
        where = f"{field}[{k}]"
        if not isinstance(item, str) or not item:
            raise FleetError(source, where, f"expected a point name or a pattern such as 'rack*-*', got {_show(item)}")
        if any(c in item for c in "*?["):
            hits = [n for n in names if fnmatch.fnmatchcase(n, item)]
            if not hits:
                raise FleetError(source, where, f"pattern {item!r} matches no point of the scene")
            picked.update(hits)
        else:
            picked.add(_named_point(source, where, scene, item)[0])
    for n in picked:  # every point a stream may draw keeps the clearance
        _point(source, field, scene, n)
    return tuple(n for n in names if n in picked)


def stream_tasks(
    scene: Scene, rate: float, seed: int, pickups: tuple[str, ...], drops: tuple[str, ...], until: float
) -> tuple[Task, ...]:
    """Tasks ``s1``, ``s2``, ... released by a Poisson process of ``rate`` per hour from time 0 until
    ``until`` (s, exclusive), with the pickup drawn uniformly from ``pickups`` and the drop uniformly
    from the ``drops`` that are not the pickup (labels of ``scene``'s points). The same arguments
    give the same tasks (numpy's seeded generator: per task an exponential gap of mean
    ``3600 / rate`` s, then the pickup's index, then the drop's).

    Raises ``ValueError`` when a pickup has no drop other than itself.
    """
    for p in pickups:
        if not any(d != p for d in drops):
            raise ValueError(f"pickup {p!r} has no drop other than itself")
    rng = np.random.default_rng(seed)
    mean_gap = 3600.0 / rate
    tasks: list[Task] = []
    t = 0.0
    while True:
        t += float(rng.exponential(mean_gap))
        if t >= until:
            break
        pickup = pickups[int(rng.integers(len(pickups)))]
        choices = [d for d in drops if d != pickup]
        drop = choices[int(rng.integers(len(choices)))]
        tasks.append(Task(f"s{len(tasks) + 1}", pickup, drop, scene.point(pickup), scene.point(drop), t))
    return tuple(tasks)


def _stream(source: str, scene: Scene, value: Any) -> tuple[tuple[Task, ...], float]:
    if not isinstance(value, dict):
        raise FleetError(source, "stream", f"expected a table [stream], got {_show(value)}")
    for key in value:
        if key not in _STREAM_KEYS:
            raise FleetError(source, f"stream.{key}", f"unknown key (expected one of: {', '.join(_STREAM_KEYS)})")
    for key in _STREAM_KEYS:
        if key not in value:
            raise FleetError(source, f"stream.{key}", "missing")
    rate = _number(source, "stream.rate", value["rate"], 0.0, lo_open=True)
    until = _number(source, "stream.until", value["until"], 0.0, lo_open=True)
    seed = value["seed"]
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**63:
        raise FleetError(source, "stream.seed", f"expected an integer >= 0, got {_show(seed)}")
    expected = rate * until / 3600.0
    if expected > MAX_TASKS / 2:
        raise FleetError(
            source,
            "stream.rate",
            f"{rate:g} per hour until {until:g} s releases about {expected:.0f} tasks (limit {MAX_TASKS // 2})",
        )
    pickups = _labels(source, "stream.pickups", scene, value["pickups"])
    drops = _labels(source, "stream.drops", scene, value["drops"])
    try:
        tasks = stream_tasks(scene, rate, seed, pickups, drops, until)
    except ValueError as err:
        raise FleetError(source, "stream.drops", str(err)) from None
    return tasks, until


def shift_from_dict(data: Any, source: str, robot_radius: float | None = None) -> Shift:
    """Build and validate a :class:`Shift` from parsed TOML ``data``; raises :class:`FleetError`."""
    if fleet_kind(data, source) != "shift":
        raise FleetError(
            source, "robots", "a shift's robots have a start, not a route (a fleet file: load it with load_fleet)"
        )
    scene, separation, robots_data = _common(source, data, _SHIFT_TOP_KEYS, robot_radius)
    dwell = _number(source, "dwell", data.get("dwell", 0.0), 0.0, lo_open=False)
    robots: list[ShiftRobot] = []
    seen: dict[str, int] = {}
    for i, item in enumerate(robots_data, start=1):
        name = _robot_table(source, i, item, _SHIFT_ROBOT_KEYS, seen)
        if "start" not in item:
            raise FleetError(source, f"robots[{i}].start", "missing (a named point, the robot's dock)")
        label, p = _named_point(source, f"robots[{i}].start", scene, item["start"])
        robots.append(ShiftRobot(name, label, p))
    for a in range(len(robots)):
        for b in range(a + 1, len(robots)):
            pa, pb = robots[a].point, robots[b].point
            d = math.hypot(pa[0] - pb[0], pa[1] - pb[1])
            if d < separation:
                raise FleetError(
                    source,
                    f"robots[{b + 1}].start",
                    f"robots {robots[a].name!r} and {robots[b].name!r} start {d:.4g} apart, "
                    f"closer than the separation {separation:g}",
                )
    tasks: list[Task] = []
    names: dict[str, str] = {}
    tasks_data = data.get("tasks", [])
    if not isinstance(tasks_data, list):
        raise FleetError(source, "tasks", f"expected [[tasks]] tables, got {_show(tasks_data)}")
    if len(tasks_data) > MAX_TASKS // 2:
        raise FleetError(source, "tasks", f"too many tasks: {len(tasks_data)} (limit {MAX_TASKS // 2})")
    for k, item in enumerate(tasks_data, start=1):
        where = f"tasks[{k}]"
        if not isinstance(item, dict):
            raise FleetError(source, where, f"expected a table, got {_show(item)}")
        for key in item:
            if key not in _TASK_KEYS:
                raise FleetError(source, f"{where}.{key}", f"unknown key (expected one of: {', '.join(_TASK_KEYS)})")
        for key in ("name", "pickup", "drop"):
            if key not in item:
                raise FleetError(source, f"{where}.{key}", "missing")
        name = _name(source, f"{where}.name", item["name"])
        if name in names:
            raise FleetError(source, f"{where}.name", f"duplicate task name {name!r} (also {names[name]})")
        names[name] = where
        pickup, pp = _named_point(source, f"{where}.pickup", scene, item["pickup"])
        drop, dp = _named_point(source, f"{where}.drop", scene, item["drop"])
        if pp == dp:
            raise FleetError(source, f"{where}.drop", f"is the pickup's point ({pickup} = {drop}): nothing to carry")
        release = _number(source, f"{where}.release", item.get("release", 0.0), 0.0, lo_open=False)
        tasks.append(Task(name, pickup, drop, pp, dp, release))
    until = math.inf
    if "stream" in data:
        generated, until = _stream(source, scene, data["stream"])
        for task in generated:
            if task.name in names:
                raise FleetError(
                    source,
                    names[task.name] + ".name",
                    f"task name {task.name!r} is also the stream's (its tasks are s1, s2, ...)",
                )
        tasks += generated
    if not tasks:
        raise FleetError(source, "tasks", "a shift needs one or more [[tasks]] or a [stream] that releases some")
    tasks.sort(key=lambda t: (t.release, t.name))
    return Shift(scene, separation, dwell, tuple(robots), tuple(tasks), until, source)


def _toml(text: str, source: str) -> Any:
    if len(text) > MAX_FLEET_CHARS:
        raise FleetError(source, "", f"too large: {len(text)} characters (limit {MAX_FLEET_CHARS})")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise FleetError(source, "", "invalid TOML: " + str(err).replace("\n", " ")) from None
    except RecursionError:
        raise FleetError(source, "", "invalid TOML: values nested too deeply") from None


def parse_fleet(text: str, source: str = "<string>", robot_radius: float | None = None) -> Fleet:
    """Parse and validate fleet TOML ``text``; ``source`` names it (and anchors a relative scene path)."""
    return fleet_from_dict(_toml(text, source), source, robot_radius)


def parse_shift(text: str, source: str = "<string>", robot_radius: float | None = None) -> Shift:
    """Parse and validate shift TOML ``text``; ``source`` names it (and anchors a relative scene path)."""
    return shift_from_dict(_toml(text, source), source, robot_radius)


def load_shift(path: str | os.PathLike, robot_radius: float | None = None) -> Shift:
    """Read, parse and validate the shift file at ``path``; every problem is a :class:`FleetError`
    (or the scene's :class:`SceneError`) naming the file."""
    source = os.fspath(path)
    return parse_shift(read_input_text(source, MAX_FLEET_CHARS, FleetError, "fleet file"), source, robot_radius)


def load_any(path: str | os.PathLike, robot_radius: float | None = None) -> Fleet | Shift:
    """The fleet or the shift file at ``path`` (:func:`fleet_kind` decides), loaded and validated."""
    source = os.fspath(path)
    data = _toml(read_input_text(source, MAX_FLEET_CHARS, FleetError, "fleet file"), source)
    if fleet_kind(data, source) == "shift":
        return shift_from_dict(data, source, robot_radius)
    return fleet_from_dict(data, source, robot_radius)


def load_fleet(path: str | os.PathLike, robot_radius: float | None = None) -> Fleet:
    """Read, parse and validate the fleet file at ``path``; every problem is a :class:`FleetError`
    (or the scene's :class:`SceneError`) naming the file."""
    source = os.fspath(path)
    return parse_fleet(read_input_text(source, MAX_FLEET_CHARS, FleetError, "fleet file"), source, robot_radius)
