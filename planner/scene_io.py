"""Reading and writing scene files (TOML), with one-line errors.

A scene file looks like::

    name = "cumcm2012-d"                  # optional, default: the file's stem
    bounds = [0.0, 0.0, 800.0, 800.0]     # xmin, ymin, xmax, ymax (u)
    clearance = 10.0                      # u, >= 0
    min_turn_radius = 10.0                # u, >= 0
    meters_per_unit = 1.0                 # optional, m/u, > 0 (for exports)

    [speed]                               # optional, each key defaults as shown
    straight = 5.0                        # u/s, > 0
    turn_a = 10.0
    turn_b = 0.1                          # 1/u^2, > 0

    [robot]                               # optional, each key defaults as shown
    radius = 2.0                          # u, footprint; simulating needs clearance > radius
    track_width = 4.0                     # u, between the wheels
    wheel_max_speed = 7.5                 # u/s, caps the speed law (never refused)
    wheel_max_accel = 20.0                # u/s^2
    # also: mass, moment, drive_force, drive_torque, friction, elasticity

    [points]                              # route points (u)
    O = [0.0, 0.0]

    [[obstacles]]
    name = "square 1"                     # optional, default "obstacle N"
    polygon = [[300, 400], [500, 400], [500, 600], [300, 600]]

    [[obstacles]]
    circle = { center = [550, 450], radius = 70 }
    appears = 45.0                        # optional, s, >= 0: absent, and unknown to every plan, until then

    [sensor]                              # optional, each key defaults as shown
    range = 40.0                          # u, > 0
    beams = 360                           # integer >= 1, over 360 degrees
    rate = 10.0                           # Hz, > 0
    noise = 0.0                           # u, >= 0, standard deviation of each range
    seed = 0                              # integer >= 0, of the noise

    [[movers]]                            # optional: bodies that move on their own
    name = "walker"                       # optional, default "mover N"
    radius = 3.0                          # u, > 0
    path = [[420, 40], [420, 260]]        # >= 2 points, walked in order, the disc on the floor
    speed = 1.2                           # u/s, > 0
    depart = 0.0                          # optional, s, >= 0
    repeat = "pingpong"                   # optional, "once" (default) | "loop" | "pingpong"

A floor without obstacles needs no ``[[obstacles]]`` (or ``obstacles = []``).

Every problem raises :class:`~planner.errors.SceneError` whose message is one
line naming the file, the field and the value, for example
``scenes/x.toml: obstacles[3].polygon[1]: expected [x, y] numbers, got 'a'``.
Indices in field names count from 1, like the default obstacle names.

Nothing is silently repaired: the only change made to the input is that
polygons are stored counter-clockwise (see :class:`PolygonObstacle`).
"""

from __future__ import annotations

import datetime as _dt
import math
import os
import re
import tomllib
import unicodedata
from collections.abc import Sequence
from pathlib import PurePath
from typing import Any

import numpy as np
import shapely

from .errors import InputFileError, RouteError, SceneError
from .geometry import Point
from .robot import RobotParams
from .scene import (
    MOVER_REPEATS,
    AppearingObstacle,
    CircleObstacle,
    Mover,
    Obstacle,
    PolygonObstacle,
    Scene,
    SensorParams,
    polygon_shapes,
    signed_area,
)
from .speed import SpeedLaw
from .tolerances import CLEARANCE_TOL, GEOMETRY_TOL, MAX_COORDINATE

__all__ = [
    "MAX_BEAMS",
    "MAX_MOVERS",
    "MAX_MOVER_POINTS",
    "MAX_OBSTACLES",
    "MAX_POINTS",
    "MAX_POLYGON_VERTICES",
    "MAX_SCENE_CHARS",
    "MAX_TOTAL_VERTICES",
    "check_robot_fits",
    "check_route_point",
    "load_scene",
    "parse_scene",
    "read_input_text",
    "resolve_point",
    "resolve_route",
    "scene_from_dict",
    "scene_to_toml",
]

#: Largest scene text accepted (characters); parsing it takes a few seconds.
MAX_SCENE_CHARS: int = 8_000_000
#: Most vertices one polygon may have.
MAX_POLYGON_VERTICES: int = 10_000
#: Most polygon vertices a scene may have in all.
MAX_TOTAL_VERTICES: int = 100_000
#: Most obstacles a scene may have.
MAX_OBSTACLES: int = 10_000
#: Most named route points a scene may have.
MAX_POINTS: int = 10_000
#: Most movers a scene may have.
MAX_MOVERS: int = 1_000
#: Most points one mover's path may have.
MAX_MOVER_POINTS: int = 10_000
#: Most beams a sensor may have.
MAX_BEAMS: int = 100_000

_TOP_KEYS = (
    "name",
    "bounds",
    "clearance",
    "min_turn_radius",
    "meters_per_unit",
    "speed",
    "robot",
    "points",
    "obstacles",
    "sensor",
    "movers",
)
_SPEED_KEYS = ("straight", "turn_a", "turn_b")
#: Keys of ``[robot]`` and the range each must lie in: (low, high, low included).
_ROBOT_RANGES: dict[str, tuple[float, float, bool]] = {
    "radius": (0.0, MAX_COORDINATE, False),
    "track_width": (0.0, MAX_COORDINATE, False),
    "wheel_max_speed": (0.0, MAX_COORDINATE, False),
    "wheel_max_accel": (0.0, MAX_COORDINATE, False),
    "mass": (0.0, MAX_COORDINATE, False),
    "moment": (0.0, math.inf, False),
    "drive_force": (0.0, math.inf, False),
    "drive_torque": (0.0, math.inf, False),
    "friction": (0.0, math.inf, True),
    "elasticity": (0.0, 1.0, True),
}
_ROBOT_KEYS = tuple(_ROBOT_RANGES)
_OBSTACLE_KEYS = ("name", "polygon", "circle", "appears")
_SENSOR_KEYS = ("range", "beams", "rate", "noise", "seed")
_MOVER_KEYS = ("name", "radius", "path", "speed", "depart", "repeat")
_CIRCLE_KEYS = ("center", "radius")
_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")
_LOCATION = re.compile(r"\[\s*([^\s\]]+)\s+([^\s\]]+)")
_SHOW_LIMIT = 60
_SHOW_ITEMS = 6
_KNOWN_LIMIT = 20


# ----------------------------------------------------------------------------
# Formatting values for messages and for TOML output
# ----------------------------------------------------------------------------


def _num(x: float) -> str:
    """A number for messages: ``300`` not ``300.0``, 12 significant digits."""
    return f"{float(x):.12g}"


def _xy_text(p: Point) -> str:
    return f"({_num(p[0])}, {_num(p[1])})"


def _show(value: Any) -> str:
    """A short one-line rendering of a TOML value for messages."""
    text = _render(value)
    if len(text) > _SHOW_LIMIT:
        text = text[: _SHOW_LIMIT - 3] + "..."
    return text


def _render(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return _num(value) if isinstance(value, float) else str(value)
    if isinstance(value, str):
        return repr(value)
    if isinstance(value, list):
        items = [_render(v) for v in value[:_SHOW_ITEMS]]
        if len(value) > _SHOW_ITEMS:
            items.append("...")
        return "[" + ", ".join(items) + "]"
    if isinstance(value, dict):
        items = [f"{_toml_key(str(k))} = {_render(v)}" for k, v in list(value.items())[:_SHOW_ITEMS]]
        if len(value) > _SHOW_ITEMS:
            items.append("...")
        return "{" + ", ".join(items) + "}"
    if isinstance(value, (_dt.datetime, _dt.date, _dt.time)):
        return value.isoformat()
    return repr(value)


def _toml_str(text: str) -> str:
    """A TOML basic string."""
    out = ['"']
    for ch in text:
        if ch == '"':
            out.append('\\"')
        elif ch == "\\":
            out.append("\\\\")
        elif ch < " " or ch == "\x7f":
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    out.append('"')
    return "".join(out)


def _toml_key(key: str) -> str:
    return key if _BARE_KEY.fullmatch(key) else _toml_str(key)


def _toml_float(x: float) -> str:
    # repr is the shortest text that round-trips, and always a TOML float
    # ("300.0", "1e-05", "inf", "nan").
    return repr(float(x))


# ----------------------------------------------------------------------------
# Field readers
# ----------------------------------------------------------------------------


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _bool_note(value: Any) -> str:
    if isinstance(value, bool) or (isinstance(value, list) and any(isinstance(v, bool) for v in value)):
        return " (booleans are not numbers)"
    return ""


def _number(source: str, field: str, value: Any) -> float:
    if not _is_number(value):
        raise SceneError(source, field, f"expected a number, got {_show(value)}{_bool_note(value)}")
    try:
        x = float(value)
    except OverflowError:
        raise SceneError(source, field, f"must be finite, got {_show(value)}") from None
    if not math.isfinite(x):
        raise SceneError(source, field, f"must be finite, got {_show(value)}")
    return x


def _numbers(source: str, field: str, value: Any, count: int, shape: str) -> tuple[float, ...]:
    if not (isinstance(value, list) and len(value) == count and all(_is_number(v) for v in value)):
        raise SceneError(source, field, f"expected {shape} numbers, got {_show(value)}{_bool_note(value)}")
    try:
        out = tuple(float(v) for v in value)
    except OverflowError:
        out = (math.inf,)
    if not all(math.isfinite(v) for v in out):
        raise SceneError(source, field, f"coordinates must be finite, got {_show(value)}")
    return out


def _xy(source: str, field: str, value: Any) -> Point:
    x, y = _numbers(source, field, value, 2, "[x, y]")
    return (x, y)


def _table(source: str, field: str, value: Any, what: str) -> dict:
    if not isinstance(value, dict):
        raise SceneError(source, field, f"expected {what}, got {_show(value)}")
    return value


def _short_text(text: str) -> str:
    """``text`` cut to a length fit for a one-line message."""
    return text if len(text) <= _SHOW_LIMIT else text[: _SHOW_LIMIT - 3] + "..."


def _reject_unknown(source: str, prefix: str, table: dict, allowed: tuple[str, ...]) -> None:
    for key in table:
        if key not in allowed:
            raise SceneError(
                source,
                prefix + _short_text(_toml_key(key)),
                f"unknown field {_short_text(key)!r} (allowed: {', '.join(allowed)})",
            )


def _has_control(text: str) -> bool:
    return any(unicodedata.category(ch) == "Cc" for ch in text)


def _name(source: str, field: str, value: Any) -> str:
    if not isinstance(value, str):
        raise SceneError(source, field, f"expected a string, got {_show(value)}")
    if not value.strip():
        raise SceneError(source, field, f"must not be empty, got {_show(value)}")
    if _has_control(value):
        raise SceneError(source, field, f"must not contain control characters, got {_show(value)}")
    return value


def _point_name(source: str, field: str, name: str) -> str:
    # Names are matched against command-line tokens by resolve_point, where
    # "x,y" means coordinates: keep the two apart and unambiguous.
    if not name.strip() or name != name.strip() or "," in name or _has_control(name):
        raise SceneError(
            source,
            field,
            f"invalid point name {_short_text(name)!r}: must be non-empty, without ',', control "
            "characters or surrounding spaces",
        )
    return name


def _required(source: str, data: dict, key: str, prefix: str = "") -> Any:
    if key not in data:
        raise SceneError(source, prefix + key, "missing required field")
    return data[key]


def _default_name(source: str) -> str:
    if source.startswith("<"):
        return "scene"
    return PurePath(source).stem or "scene"


# ----------------------------------------------------------------------------
# Obstacles
# ----------------------------------------------------------------------------


def _edge_distance(p: Point, a: Point, b: Point) -> float:
    ax, ay = a
    dx, dy = b[0] - ax, b[1] - ay
    dd = dx * dx + dy * dy
    t = 0.0 if dd == 0.0 else min(max(((p[0] - ax) * dx + (p[1] - ay) * dy) / dd, 0.0), 1.0)
    return math.hypot(p[0] - (ax + t * dx), p[1] - (ay + t * dy))


def _crossing_message(verts: tuple[Point, ...], reason: str) -> str:
    """Describe where a polygon's outline meets itself, from GEOS's reason."""
    match = _LOCATION.search(reason)
    if not match:
        return f"edges cross or touch ({reason})"
    try:
        where = (float(match.group(1)), float(match.group(2)))
    except ValueError:
        return f"edges cross or touch ({reason})"
    scale = max(1.0, max(abs(c) for v in verts for c in v))
    tol = GEOMETRY_TOL * scale
    n = len(verts)
    edges = [
        f"{i + 1}-{(i + 1) % n + 1}" for i in range(n) if _edge_distance(where, verts[i], verts[(i + 1) % n]) <= tol
    ]
    if len(edges) > 4:
        edges = edges[:4] + ["..."]
    on = f", on edges {', '.join(edges)} (vertices numbered from 1)" if edges else ""
    return f"outline crosses or touches itself at {_xy_text(where)}{on}"


def _polygon(source: str, field: str, value: Any, budget: int) -> tuple[Point, ...]:
    """The vertices (u) of a polygon's outline, each checked; whether they
    make a polygon is :func:`_shape_error`'s question."""
    if not isinstance(value, list):
        raise SceneError(source, field, f"expected a list of [x, y] vertices, got {_show(value)}")
    n = len(value)
    if n > MAX_POLYGON_VERTICES:
        raise SceneError(source, field, f"too many vertices: {n} (limit {MAX_POLYGON_VERTICES})")
    if n > budget:
        raise SceneError(
            source,
            field,
            f"too many vertices in the scene: this polygon's {n} exceed the limit of {MAX_TOTAL_VERTICES} in all",
        )
    if n < 3:
        raise SceneError(source, field, f"needs at least 3 vertices, got {n}: {_show(value)}")
    verts = tuple(_xy(source, f"{field}[{i + 1}]", v) for i, v in enumerate(value))
    for i, v in enumerate(verts):
        if max(abs(v[0]), abs(v[1])) > MAX_COORDINATE:  # outside any bounds; keeps GEOS from overflowing
            raise SceneError(
                source, f"{field}[{i + 1}]", f"coordinates must be within +-{MAX_COORDINATE:g}, got {_xy_text(v)}"
            )
    shape = field.rsplit(".", 1)[-1]
    for i in range(n):
        j = (i + 1) % n
        a, b = verts[i], verts[j]
        if math.hypot(a[0] - b[0], a[1] - b[1]) <= GEOMETRY_TOL:
            later, earlier = (j, i) if j else (i, j)
            hint = " (do not repeat the first vertex at the end)" if j == 0 else ""
            raise SceneError(
                source,
                f"{field}[{later + 1}]",
                f"duplicate consecutive vertex {_xy_text(verts[later])}, same as {shape}[{earlier + 1}]{hint}",
            )
    distinct = len(set(verts))
    if distinct < 3:
        raise SceneError(source, field, f"needs at least 3 distinct vertices, got {distinct}: {_show(value)}")
    return verts


def _shape_error(verts: tuple[Point, ...], value: Any) -> str | None:
    """Why an outline with well-formed vertices is not a polygon (zero area,
    crossing itself), or None."""
    geom = shapely.Polygon(verts)
    hull = shapely.multipoints(np.asarray(verts, dtype=float)).convex_hull  # vectorised: 10k vertices in ms
    xs = [v[0] for v in verts]
    ys = [v[1] for v in verts]
    diameter = math.hypot(max(xs) - min(xs), max(ys) - min(ys))
    # Zero area: all vertices on one line (within GEOMETRY_TOL of it).
    if hull.area <= GEOMETRY_TOL * diameter:
        return f"has zero area (all vertices on one line): {_show(value)}"
    if not geom.is_valid:
        return _crossing_message(verts, shapely.is_valid_reason(geom))
    if abs(signed_area(verts)) <= GEOMETRY_TOL * diameter:
        return f"has zero area: {_show(value)}"
    return None


def _check_shapes(source: str, outlines: list[tuple[str, tuple[Point, ...], Any]]) -> None:
    """Raise the :func:`_shape_error` of the first bad outline (field, vertices, raw value), if any.

    All outlines are screened at once (shapely's vectorised validity, hull
    and area, with twice the zero-area tolerance); only those the screen
    flags go through :func:`_shape_error` one by one, which decides."""
    if not outlines:
        return
    verts = [v for _, v, _ in outlines]
    counts = np.array([len(v) for v in verts], dtype=np.int64)
    coords = np.array([xy for v in verts for xy in v], dtype=float)
    owner = np.repeat(np.arange(len(verts)), counts)
    geoms = polygon_shapes(verts)
    hulls = shapely.convex_hull(shapely.multipoints(coords, indices=owner))
    starts = np.cumsum(counts) - counts
    span = np.maximum.reduceat(coords, starts) - np.minimum.reduceat(coords, starts)
    tol = 2.0 * GEOMETRY_TOL * np.hypot(span[:, 0], span[:, 1])
    flagged = (shapely.area(hulls) <= tol) | ~shapely.is_valid(geoms) | (shapely.area(geoms) <= tol)
    for k in np.flatnonzero(flagged):
        field, v, value = outlines[k]
        message = _shape_error(v, value)
        if message is not None:
            raise SceneError(source, field, message)


def _circle(source: str, field: str, value: Any, name: str) -> CircleObstacle:
    table = _table(source, field, value, "a table { center = [x, y], radius = r }")
    _reject_unknown(source, field + ".", table, _CIRCLE_KEYS)
    center = _xy(source, f"{field}.center", _required(source, table, "center", field + "."))
    radius = _number(source, f"{field}.radius", _required(source, table, "radius", field + "."))
    if radius <= 0:
        raise SceneError(source, f"{field}.radius", f"must be > 0, got {_num(radius)}")
    return CircleObstacle(name, center, radius)


def _inside_bounds(box: tuple[float, float, float, float], bounds: tuple[float, ...]) -> bool:
    tol = GEOMETRY_TOL
    return (
        box[0] >= bounds[0] - tol
        and box[1] >= bounds[1] - tol
        and box[2] <= bounds[2] + tol
        and box[3] <= bounds[3] + tol
    )


def _obstacles(
    source: str, value: Any, bounds: tuple[float, ...]
) -> tuple[tuple[Obstacle, ...], tuple[AppearingObstacle, ...]]:
    if not isinstance(value, list):
        raise SceneError(source, "obstacles", f"expected an array of tables ([[obstacles]]), got {_show(value)}")
    if len(value) > MAX_OBSTACLES:
        raise SceneError(source, "obstacles", f"too many obstacles: {len(value)} (limit {MAX_OBSTACLES})")
    # Polygons' shapes are checked in bulk (_check_shapes): at the end, or
    # before any later error is raised, so the first error in file order wins.
    outlines: list[tuple[str, tuple[Point, ...], Any]] = []
    try:
        out = _obstacle_list(source, value, bounds, outlines)
    except SceneError:
        _check_shapes(source, outlines)
        raise
    _check_shapes(source, outlines)
    return out


def _obstacle_list(
    source: str, value: list, bounds: tuple[float, ...], outlines: list[tuple[str, tuple[Point, ...], Any]]
) -> tuple[tuple[Obstacle, ...], tuple[AppearingObstacle, ...]]:
    """The obstacles of ``value`` (known ones, and those with ``appears``), each
    checked but for its polygon's shape: the outlines (field, vertices, raw
    value) go to ``outlines``."""
    out: list[Obstacle] = []
    later: list[AppearingObstacle] = []
    seen: dict[str, str] = {}
    budget = MAX_TOTAL_VERTICES
    for i, item in enumerate(value, start=1):
        where = f"obstacles[{i}]"
        table = _table(source, where, item, "a table with polygon or circle")
        _reject_unknown(source, where + ".", table, _OBSTACLE_KEYS)
        if "name" in table:
            name_field = f"{where}.name"
            name = _name(source, name_field, table["name"])
        else:
            name_field = where
            name = f"obstacle {i}"
        if name in seen:
            raise SceneError(source, name_field, f"duplicate obstacle name {_short_text(name)!r} (also {seen[name]})")
        seen[name] = name_field
        shapes = [k for k in ("polygon", "circle") if k in table]
        if len(shapes) != 1:
            got = "both" if shapes else "neither"
            raise SceneError(source, where, f"obstacle {name!r} needs exactly one of polygon or circle, got {got}")
        shape_field = f"{where}.{shapes[0]}"
        if shapes[0] == "polygon":
            verts = _polygon(source, shape_field, table["polygon"], budget)
            outlines.append((shape_field, verts, table["polygon"]))
            budget -= len(verts)
            ob: Obstacle = PolygonObstacle(name, verts)
        else:
            ob = _circle(source, shape_field, table["circle"], name)
        if not _inside_bounds(ob.bbox, bounds):
            raise SceneError(
                source,
                shape_field,
                f"obstacle {name!r} spans ({', '.join(_num(b) for b in ob.bbox)}), "
                f"not inside the bounds ({', '.join(_num(b) for b in bounds)})",
            )
        if "appears" in table:
            appears = _number(source, f"{where}.appears", table["appears"])
            if appears < 0:
                raise SceneError(source, f"{where}.appears", f"must be >= 0, got {_num(appears)}")
            later.append(AppearingObstacle(ob, appears))
        else:
            out.append(ob)
    return tuple(out), tuple(later)


def _integer(source: str, field: str, value: Any, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise SceneError(source, field, f"expected an integer, got {_show(value)}{_bool_note(value)}")
    if not lo <= value <= hi:
        raise SceneError(source, field, f"must be >= {lo} and <= {hi}, got {value}")
    return value


def _sensor(source: str, value: Any) -> SensorParams:
    table = _table(source, "sensor", value, "a table [sensor]")
    _reject_unknown(source, "sensor.", table, _SENSOR_KEYS)
    values: dict[str, Any] = {}
    for key, closed in (("range", False), ("rate", False), ("noise", True)):
        if key in table:
            x = _number(source, f"sensor.{key}", table[key])
            if x < 0 or (x == 0 and not closed):
                raise SceneError(source, f"sensor.{key}", f"must be {'>=' if closed else '>'} 0, got {_num(x)}")
            if x > MAX_COORDINATE:
                raise SceneError(source, f"sensor.{key}", f"must be <= {MAX_COORDINATE:g}, got {_num(x)}")
            values[key] = x
    if "beams" in table:
        values["beams"] = _integer(source, "sensor.beams", table["beams"], 1, MAX_BEAMS)
    if "seed" in table:
        values["seed"] = _integer(source, "sensor.seed", table["seed"], 0, 2**63 - 1)
    return SensorParams(**values)


def _movers(source: str, value: Any, bounds: tuple[float, ...]) -> tuple[Mover, ...]:
    if not isinstance(value, list):
        raise SceneError(source, "movers", f"expected an array of tables ([[movers]]), got {_show(value)}")
    if len(value) > MAX_MOVERS:
        raise SceneError(source, "movers", f"too many movers: {len(value)} (limit {MAX_MOVERS})")
    out: list[Mover] = []
    seen: dict[str, str] = {}
    for i, item in enumerate(value, start=1):
        where = f"movers[{i}]"
        table = _table(source, where, item, "a table with radius, path and speed")
        _reject_unknown(source, where + ".", table, _MOVER_KEYS)
        if "name" in table:
            name_field = f"{where}.name"
            name = _name(source, name_field, table["name"])
        else:
            name_field, name = where, f"mover {i}"
        if name in seen:
            raise SceneError(source, name_field, f"duplicate mover name {_short_text(name)!r} (also {seen[name]})")
        seen[name] = name_field
        values: dict[str, float] = {}
        for key, closed in (("radius", False), ("speed", False), ("depart", True)):
            if key == "depart" and key not in table:
                continue
            x = _number(source, f"{where}.{key}", _required(source, table, key, where + "."))
            if x < 0 or (x == 0 and not closed):
                raise SceneError(source, f"{where}.{key}", f"must be {'>=' if closed else '>'} 0, got {_num(x)}")
            if x > MAX_COORDINATE:
                raise SceneError(source, f"{where}.{key}", f"must be <= {MAX_COORDINATE:g}, got {_num(x)}")
            values[key] = x
        raw = _required(source, table, "path", where + ".")
        if not isinstance(raw, list) or len(raw) < 2:
            n = f"{len(raw)} point{'s' if len(raw) != 1 else ''}" if isinstance(raw, list) else _show(raw)
            raise SceneError(source, f"{where}.path", f"expected at least 2 [x, y] points, got {n}")
        if len(raw) > MAX_MOVER_POINTS:
            raise SceneError(source, f"{where}.path", f"too many points: {len(raw)} (limit {MAX_MOVER_POINTS})")
        path = [_xy(source, f"{where}.path[{k}]", p) for k, p in enumerate(raw, start=1)]
        r = values["radius"]
        for k, p in enumerate(path, start=1):
            if k > 1 and p == path[k - 2]:
                raise SceneError(source, f"{where}.path[{k}]", f"{_xy_text(p)} repeats the point before it")
            if not _inside_bounds((p[0] - r, p[1] - r, p[0] + r, p[1] + r), bounds):
                raise SceneError(
                    source,
                    f"{where}.path[{k}]",
                    f"mover {_short_text(name)!r} of radius {_num(r)} at {_xy_text(p)} is off the floor "
                    f"(bounds {', '.join(_num(b) for b in bounds)})",
                )
        repeat = "once"
        if "repeat" in table:
            repeat = table["repeat"]
            if not isinstance(repeat, str) or repeat not in MOVER_REPEATS:
                raise SceneError(
                    source, f"{where}.repeat", f"expected one of {', '.join(MOVER_REPEATS)}, got {_show(repeat)}"
                )
        out.append(Mover(name, r, tuple(path), values["speed"], values.get("depart", 0.0), repeat))
    return tuple(out)


# ----------------------------------------------------------------------------
# Route points
# ----------------------------------------------------------------------------


class _ClearanceIndex:
    """Exact signed distances from points to a scene's obstacles.

    Polygons go through a shapely STRtree (queried within the clearance);
    circles use centre distance minus radius, never a polygon.
    """

    def __init__(self, scene: Scene) -> None:
        self._scene = scene
        poly_idx = [k for k, ob in enumerate(scene.obstacles) if isinstance(ob, PolygonObstacle)]
        circ_idx = [k for k, ob in enumerate(scene.obstacles) if isinstance(ob, CircleObstacle)]
        polys = [ob for ob in scene.obstacles if isinstance(ob, PolygonObstacle)]
        circles = [ob for ob in scene.obstacles if isinstance(ob, CircleObstacle)]
        self._poly_idx = np.asarray(poly_idx, dtype=int)
        self._polys = polygon_shapes([ob.vertices for ob in polys])
        self._tree = shapely.STRtree(self._polys) if poly_idx else None
        self._circ_idx = np.asarray(circ_idx, dtype=int)
        self._centers = np.array([ob.center for ob in circles], dtype=float).reshape(-1, 2)
        self._radii = np.array([ob.radius for ob in circles], dtype=float)

    def check(self, label: str, point: Point) -> None:
        scene = self._scene
        x, y = float(point[0]), float(point[1])
        here = f"route point {_short_text(label)!r} {_xy_text((x, y))}"
        if not (math.isfinite(x) and math.isfinite(y)):
            raise RouteError(f"{here} has non-finite coordinates")
        xmin, ymin, xmax, ymax = scene.bounds
        if not (xmin <= x <= xmax and ymin <= y <= ymax):
            raise RouteError(f"{here} is outside the bounds ({_num(xmin)}, {_num(ymin)}, {_num(xmax)}, {_num(ymax)})")
        limit = scene.clearance - CLEARANCE_TOL
        worst: tuple[float, int] | None = None  # (signed distance, obstacle index)
        if self._tree is not None:
            pt = shapely.Point(x, y)
            hits = self._tree.query(pt, predicate="dwithin", distance=scene.clearance)
            if hits.size:
                geoms = self._polys[hits]
                dist = shapely.distance(geoms, pt)
                inside = shapely.contains(geoms, pt)
                if inside.any():
                    dist = np.where(inside, -shapely.distance(shapely.get_exterior_ring(geoms), pt), dist)
                for d, k in zip(dist.tolist(), self._poly_idx[hits].tolist()):
                    if d < limit and (worst is None or (d, k) < worst):
                        worst = (d, k)
        if self._radii.size:
            dist = np.hypot(self._centers[:, 0] - x, self._centers[:, 1] - y) - self._radii
            bad = np.nonzero(dist < limit)[0]
            for d, k in zip(dist[bad].tolist(), self._circ_idx[bad].tolist()):
                if worst is None or (d, k) < worst:
                    worst = (d, k)
        if worst is None:
            return
        d, k = worst
        name = scene.obstacles[k].name
        if d < 0:
            raise RouteError(f"{here} is inside obstacle {name!r}, {_num(-d)} from its boundary")
        raise RouteError(
            f"{here} is {_fmt_below(d, scene.clearance)} from obstacle {name!r}, "
            f"closer than the clearance {_num(scene.clearance)}"
        )


def _fmt_below(d: float, clearance: float) -> str:
    """``d`` with the fewest digits (from 4) that still show it below ``clearance``."""
    for digits in (4, 6, 9, 12):
        text = f"{d:.{digits}g}"
        if float(text) < clearance:
            return text
    return repr(d)


def check_route_point(scene: Scene, label: str, point: Point) -> None:
    """Raise :class:`RouteError` unless ``point`` (u) is a usable route point.

    A route point must lie inside ``scene.bounds`` (the boundary counts as
    inside), outside every obstacle and at least ``scene.clearance`` (u) from
    each, allowing ``CLEARANCE_TOL``. Distances are exact: shapely for
    polygons, centre distance minus radius for circles.

    The message names the point, the nearest offending obstacle and the
    distance, e.g. ``route point 'A' (300, 300) is 4.2 from obstacle
    'square 1', closer than the clearance 10``.
    """
    _ClearanceIndex(scene).check(label, point)


def resolve_point(scene: Scene, token: str) -> tuple[str, Point]:
    """Look up a route point given by name or as ``"x,y"`` (u).

    Returns ``(label, (x, y))``: the label is the point's name, or the token
    itself for coordinates. Raises :class:`RouteError` for an unknown name or
    malformed or non-finite coordinates. The point is not checked against the
    obstacles; see :func:`check_route_point`.
    """
    for name, p in scene.points:
        if name == token:
            return name, p
    if "," not in token:
        names = [n for n, _ in scene.points]
        known = ", ".join(names[:_KNOWN_LIMIT]) + (", ..." if len(names) > _KNOWN_LIMIT else "")
        raise RouteError(f"unknown point {token!r} (known: {known or 'none'})")
    parts = token.split(",")
    bad = RouteError(f"malformed point {token!r}: expected a point name or 'x,y' with two numbers")
    if len(parts) != 2 or any("_" in part for part in parts):
        raise bad
    try:
        x, y = float(parts[0]), float(parts[1])
    except ValueError:
        raise bad from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise RouteError(f"point {token!r} has non-finite coordinates")
    return token, (x, y)


def resolve_route(scene: Scene, tokens: Sequence[str]) -> tuple[list[str], list[Point]]:
    """Labels and coordinates (u) of the route tokens, in order.

    Each token is looked up with :func:`resolve_point` and checked with
    :func:`check_route_point`; the first bad one raises :class:`RouteError`.
    """
    labels, points = [], []
    for token in tokens:
        label, point = resolve_point(scene, token)
        check_route_point(scene, label, point)
        labels.append(label)
        points.append(point)
    return labels, points


# ----------------------------------------------------------------------------
# Loading
# ----------------------------------------------------------------------------


def scene_from_dict(data: dict, source: str) -> Scene:
    """Build and validate a :class:`Scene` from parsed TOML ``data``.

    ``source`` names the file in messages. Raises :class:`SceneError`.
    """
    if not isinstance(data, dict):
        raise SceneError(source, "", f"expected a table at the top level, got {_show(data)}")
    _reject_unknown(source, "", data, _TOP_KEYS)

    name = _name(source, "name", data["name"]) if "name" in data else _default_name(source)

    b = _numbers(source, "bounds", _required(source, data, "bounds"), 4, "[xmin, ymin, xmax, ymax]")
    if b[0] >= b[2]:
        raise SceneError(source, "bounds", f"xmin {_num(b[0])} must be < xmax {_num(b[2])}")
    if b[1] >= b[3]:
        raise SceneError(source, "bounds", f"ymin {_num(b[1])} must be < ymax {_num(b[3])}")
    if max(abs(v) for v in b) > MAX_COORDINATE:
        raise SceneError(
            source,
            "bounds",
            f"coordinates must be within +-{MAX_COORDINATE:g} (float round-off beyond "
            f"that exceeds the planner's tolerances), got {_show(data['bounds'])}",
        )

    clearance = _number(source, "clearance", _required(source, data, "clearance"))
    if clearance < 0:
        raise SceneError(source, "clearance", f"must be >= 0, got {_num(clearance)}")
    if clearance > MAX_COORDINATE:
        raise SceneError(source, "clearance", f"must be <= {MAX_COORDINATE:g}, got {_num(clearance)}")
    turn = _number(source, "min_turn_radius", _required(source, data, "min_turn_radius"))
    if turn < 0:
        raise SceneError(source, "min_turn_radius", f"must be >= 0, got {_num(turn)}")
    if turn > MAX_COORDINATE:
        raise SceneError(source, "min_turn_radius", f"must be <= {MAX_COORDINATE:g}, got {_num(turn)}")

    mpu = 1.0
    if "meters_per_unit" in data:
        mpu = _number(source, "meters_per_unit", data["meters_per_unit"])
        if mpu <= 0:
            raise SceneError(source, "meters_per_unit", f"must be > 0, got {_num(mpu)}")

    speed = SpeedLaw()
    if "speed" in data:
        table = _table(source, "speed", data["speed"], "a table [speed]")
        _reject_unknown(source, "speed.", table, _SPEED_KEYS)
        values = {k: _number(source, f"speed.{k}", table[k]) for k in _SPEED_KEYS if k in table}
        for k in ("straight", "turn_b"):
            if k in values and values[k] <= 0:
                raise SceneError(source, f"speed.{k}", f"must be > 0, got {_num(values[k])}")
        speed = SpeedLaw(**values)

    robot = _robot(source, data["robot"]) if "robot" in data else RobotParams()

    raw_points = _table(source, "points", _required(source, data, "points"), "a table [points]")
    if len(raw_points) > MAX_POINTS:
        raise SceneError(source, "points", f"too many points: {len(raw_points)} (limit {MAX_POINTS})")
    points = []
    for pname, value in raw_points.items():
        field = f"points.{_short_text(_toml_key(pname))}"
        points.append((_point_name(source, field, pname), _xy(source, field, value)))

    obstacles, appearing = _obstacles(source, data.get("obstacles", []), b)
    sensor = _sensor(source, data["sensor"]) if "sensor" in data else None
    movers = _movers(source, data["movers"], b) if "movers" in data else ()

    scene = Scene(
        name=name,
        bounds=(b[0], b[1], b[2], b[3]),  # _numbers checked exactly 4 values
        clearance=clearance,
        min_turn_radius=turn,
        speed=speed,
        points=tuple(points),
        obstacles=obstacles,
        robot=robot,
        meters_per_unit=mpu,
        sensor=sensor,
        movers=movers,
        appearing=appearing,
    )
    if scene.points:
        index = _ClearanceIndex(scene)
        for pname, p in scene.points:
            try:
                index.check(pname, p)
            except RouteError as err:
                raise SceneError(source, f"points.{_short_text(_toml_key(pname))}", str(err)) from None
    return scene


def _robot(source: str, value: Any) -> RobotParams:
    table = _table(source, "robot", value, "a table [robot]")
    _reject_unknown(source, "robot.", table, _ROBOT_KEYS)
    values = {}
    for key, (lo, hi, closed) in _ROBOT_RANGES.items():
        if key not in table:
            continue
        x = _number(source, f"robot.{key}", table[key])
        if x < lo or (x == lo and not closed):
            raise SceneError(source, f"robot.{key}", f"must be {'>=' if closed else '>'} {_num(lo)}, got {_num(x)}")
        if x > hi:
            raise SceneError(source, f"robot.{key}", f"must be <= {_num(hi)}, got {_num(x)}")
        values[key] = x
    if "moment" not in values:
        default = RobotParams()
        mass = values.get("mass", default.mass)
        radius = values.get("radius", default.radius)
        moment = 0.5 * mass * radius * radius
        if not (math.isfinite(moment) and moment > 0):
            raise SceneError(
                source,
                "robot",
                f"the footprint's moment of inertia 0.5 * mass * radius^2 is "
                f"{_num(moment)} (mass {_num(mass)}, radius {_num(radius)}): give robot.moment > 0",
            )
    return RobotParams(**values)


def check_robot_fits(scene: Scene, source: str | None = None, robot: RobotParams | None = None) -> None:
    """Raise :class:`SceneError` unless the robot's footprint fits the scene's
    clearance: ``clearance > robot.radius``, so a robot driving the path keeps
    its body off the obstacles. Planning treats the robot as a point and does
    not need this; simulating does. ``source`` names the scene in the message
    (default: its name); ``robot`` replaces ``scene.robot``."""
    r = (scene.robot if robot is None else robot).radius
    if not scene.clearance > r:
        raise SceneError(
            source if source is not None else scene.name,
            "clearance",
            f"{_num(scene.clearance)} is not above robot.radius {_num(r)}: the robot's footprint would "
            "reach the obstacles (raise clearance or lower robot.radius to simulate)",
        )


def parse_scene(text: str, source: str = "<string>") -> Scene:
    """Parse and validate scene TOML ``text``; ``source`` names it in messages."""
    if len(text) > MAX_SCENE_CHARS:
        raise SceneError(source, "", f"too large: {len(text)} characters (limit {MAX_SCENE_CHARS})")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise SceneError(source, "", _toml_error_message(str(err), text)) from None
    except RecursionError:
        raise SceneError(source, "", "invalid TOML: values nested too deeply") from None
    return scene_from_dict(data, source)


def _toml_error_message(message: str, text: str) -> str:
    lines = text.splitlines()
    match = re.search(r"at line (\d+)", message)
    if match:
        lineno = int(match.group(1))
    else:
        lineno = len(lines)
        if "end of document" in message:
            message = message.replace("end of document", f"end of document, line {lineno}")
    message = message.replace("\n", " ")
    if message.startswith("Cannot overwrite a value"):
        message = "duplicate key or table: " + message
    excerpt = ""
    if 1 <= lineno <= len(lines) and lines[lineno - 1].strip():
        excerpt = f": {_show(lines[lineno - 1].strip())}"
    return f"invalid TOML: {message}{excerpt}"


def read_input_text(source: str, max_chars: int, error: type[InputFileError], what: str) -> str:
    """The UTF-8 text of an input file, read at most ``4 * max_chars`` bytes deep.

    Every problem (missing, unreadable, a directory, too large, not UTF-8) is an
    ``error(source, "", ...)``: one line naming the file. ``what`` names the kind
    of file in the directory message. The caller checks the character count.
    """
    try:
        if os.path.isdir(source):
            raise error(source, "", f"is a directory, not a {what}")
        size = os.path.getsize(source)
        if size > 4 * max_chars:
            raise error(source, "", f"too large: {size} bytes (limit {max_chars} characters)")
        with open(source, "rb") as fh:
            raw = fh.read(4 * max_chars + 1)
    except FileNotFoundError:
        raise error(source, "", "file not found") from None
    except OSError as err:
        raise error(source, "", f"cannot read: {err.strerror or err}") from None
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise error(source, "", f"not UTF-8 text (bad byte at offset {err.start})") from None


def load_scene(path: str | os.PathLike) -> Scene:
    """Read, parse and validate the scene file at ``path``.

    Raises :class:`SceneError` naming the file for every problem, including a
    missing or unreadable file.
    """
    source = os.fspath(path)
    return parse_scene(read_input_text(source, MAX_SCENE_CHARS, SceneError, "scene file"), source)


# ----------------------------------------------------------------------------
# Writing
# ----------------------------------------------------------------------------


def scene_to_toml(scene: Scene) -> str:
    """The scene as scene-file TOML; ``parse_scene`` reads it back equal.

    Floats are written with ``repr`` so every value round-trips exactly.
    """
    f = _toml_float
    out = [
        f"name = {_toml_str(scene.name)}",
        f"bounds = [{', '.join(f(b) for b in scene.bounds)}]",
        f"clearance = {f(scene.clearance)}",
        f"min_turn_radius = {f(scene.min_turn_radius)}",
    ]
    if scene.meters_per_unit != 1.0:
        out.append(f"meters_per_unit = {f(scene.meters_per_unit)}")
    if not scene.obstacles and not scene.appearing:
        out.append("obstacles = []")
    out += [
        "",
        "[speed]",
        f"straight = {f(scene.speed.straight)}",
        f"turn_a = {f(scene.speed.turn_a)}",
        f"turn_b = {f(scene.speed.turn_b)}",
        "",
    ]
    if scene.robot != RobotParams():
        out += ["[robot]"]
        out += [f"{k} = {f(getattr(scene.robot, k))}" for k in _ROBOT_KEYS]
        out += [""]
    out += ["[points]"]
    out += [f"{_toml_key(n)} = [{f(p[0])}, {f(p[1])}]" for n, p in scene.points]
    later: list[tuple[Obstacle, float | None]] = [(a.obstacle, a.appears) for a in scene.appearing]
    for ob, appears in [(ob, None) for ob in scene.obstacles] + later:
        out += ["", "[[obstacles]]", f"name = {_toml_str(ob.name)}"]
        if isinstance(ob, PolygonObstacle):
            verts = ", ".join(f"[{f(x)}, {f(y)}]" for x, y in ob.vertices)
            out.append(f"polygon = [{verts}]")
        else:
            out.append(f"circle = {{ center = [{f(ob.center[0])}, {f(ob.center[1])}], radius = {f(ob.radius)} }}")
        if appears is not None:
            out.append(f"appears = {f(appears)}")
    if scene.sensor is not None:
        sn = scene.sensor
        out += ["", "[sensor]", f"range = {f(sn.range)}", f"beams = {sn.beams}", f"rate = {f(sn.rate)}"]
        out += [f"noise = {f(sn.noise)}", f"seed = {sn.seed}"]
    for m in scene.movers:
        path = ", ".join(f"[{f(x)}, {f(y)}]" for x, y in m.path)
        out += ["", "[[movers]]", f"name = {_toml_str(m.name)}", f"radius = {f(m.radius)}", f"path = [{path}]"]
        out += [f"speed = {f(m.speed)}", f"depart = {f(m.depart)}", f"repeat = {_toml_str(m.repeat)}"]
    return "\n".join(out) + "\n"
