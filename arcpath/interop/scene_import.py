"""``import_map``: a floor map file (ROS map_server, MovingAI, DXF) becomes a scene.

The format is picked from the file's name (``.yaml``/``.yml``, ``.map``,
``.dxf``) or, failing that, its first bytes. Grid maps go through
:func:`~arcpath.interop.trace.trace_grid` (conservative: every blocked cell
lies inside the obstacles); a DXF through :func:`~arcpath.interop.dxf.read_dxf`.
The scene is checked as a scene file is (``parse_scene`` of its own TOML),
so what is returned is exactly what the written file loads as.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field

from arcpath.planner.geometry import Point
from arcpath.planner.robot import RobotParams
from arcpath.planner.scene import Obstacle, PolygonObstacle, Scene
from arcpath.planner.scene_io import MAX_OBSTACLES, MAX_TOTAL_VERTICES, parse_scene, scene_to_toml
from arcpath.planner.speed import SpeedLaw

from .errors import MapError
from .trace import Grid, Traced, TraceParams, trace_grid

__all__ = ["FORMATS", "UNKNOWN_CHOICES", "ImportParams", "MapImport", "detect_format", "import_map", "scaled_seed"]

FORMATS = ("ros", "movingai", "dxf")
UNKNOWN_CHOICES = ("obstacle", "free")
#: Default clearance and least turning radius of a grid map's scene, in cells:
#: a point robot keeping this much room fits every corridor one cell wide.
GRID_DEFAULT_CELLS = 0.4
#: Defaults for a DXF, in drawing units (the scene file's own defaults).
DXF_DEFAULT = 10.0


@dataclass(frozen=True, slots=True)
class ImportParams:
    """How to import a map.

    Attributes
    ----------
    clearance, min_turn_radius : u, or None for the default
        (0.4 cell for grid maps, 10 for a DXF; the turning radius defaults
        to the clearance when that is given). The speed law and the robot
        are the seed scene's, scaled to the clearance (:func:`scaled_seed`).
    points : named route points (u), checked against the obstacles
    cell : u per cell of a MovingAI map (default 1); refused for other formats
    unknown : ``"obstacle"`` (default) or ``"free"``: what a ROS map's unknown cells are
    layers : DXF layers to read (default: all)
    wall_thickness : u, the width of a DXF's lines as walls
    trace : how far grid tracing may simplify
    """

    clearance: float | None = None
    min_turn_radius: float | None = None
    points: tuple[tuple[str, Point], ...] = ()
    cell: float | None = None
    unknown: str = "obstacle"
    layers: tuple[str, ...] = ()
    wall_thickness: float | None = None
    trace: TraceParams = field(default_factory=TraceParams)

    def __post_init__(self) -> None:
        for name in ("clearance", "min_turn_radius", "cell", "wall_thickness"):
            value = getattr(self, name)
            if value is not None and not (
                math.isfinite(value) and value >= 0 and (value > 0 or name == "clearance" or name == "min_turn_radius")
            ):
                raise ValueError(
                    f"{name} must be a finite number {'>= 0' if name in ('clearance', 'min_turn_radius') else '> 0'}, got {value!r}"
                )
        if self.unknown not in UNKNOWN_CHOICES:
            raise ValueError(f"unknown must be one of {', '.join(UNKNOWN_CHOICES)}, got {self.unknown!r}")


@dataclass(frozen=True, slots=True)
class MapImport:
    """A map made into a scene, with what the import did.

    Attributes
    ----------
    scene : the scene (what its TOML loads as)
    format : one of :data:`FORMATS`
    cells : the map's blocked cells (0 for a DXF)
    filled : free cells filled to remove corner-only contacts
    holes : free holes kept inside blocked regions
    area_added : u^2, the obstacles' area beyond the blocked cells (0 for a DXF)
    cell_area : u^2, the blocked cells' area
    seconds : wall time of the import
    """

    scene: Scene
    format: str
    cells: int
    filled: int
    holes: int
    area_added: float
    cell_area: float
    seconds: float

    @property
    def obstacles(self) -> int:
        return len(self.scene.obstacles)

    @property
    def vertices(self) -> int:
        return sum(len(ob.vertices) for ob in self.scene.obstacles if isinstance(ob, PolygonObstacle))

    @property
    def area_added_fraction(self) -> float:
        return self.area_added / self.cell_area if self.cell_area > 0 else 0.0

    def summary(self) -> str:
        """One line: cells, obstacles, vertices, the area added and the time."""
        if self.format == "dxf":
            made = f"{self.obstacles} obstacles, {self.vertices} vertices"
        else:
            made = (
                f"{self.cells} blocked cells ({self.filled} filled at corner contacts, {self.holes} holes kept free) "
                f"-> {self.obstacles} obstacles, {self.vertices} vertices, area added "
                f"{100 * self.area_added_fraction:.2f} % ({self.area_added:.6g} u^2)"
            )
        return f"{self.format}: {made}, in {self.seconds:.2f} s"


def detect_format(path: str) -> str:
    """One of :data:`FORMATS`, from the name or the first bytes; :class:`MapError` otherwise."""
    lower = path.lower()
    if lower.endswith((".yaml", ".yml")):
        return "ros"
    if lower.endswith(".map"):
        return "movingai"
    if lower.endswith(".dxf"):
        return "dxf"
    try:
        with open(path, "rb") as fh:
            head = fh.read(4096)
    except FileNotFoundError:
        raise MapError(path, "", "file not found") from None
    except OSError as err:
        raise MapError(path, "", f"cannot read: {err.strerror or err}") from None
    text = head.decode("latin-1")
    first = text.lstrip().split("\n", 1)[0].strip()
    if first.startswith("type octile"):
        return "movingai"
    if first == "0" and "SECTION" in text[:200]:
        return "dxf"
    if any(line.strip().startswith("image:") for line in text.splitlines()):
        return "ros"
    raise MapError(path, "", "unknown map format (expected a ROS map_server .yaml, a MovingAI .map or a .dxf)")


def scaled_seed(scene: Scene) -> Scene:
    """``scene`` with the seed scene's speed law and robot scaled to it.

    The seed floor keeps a clearance of 10 u; a map's scene of clearance ``d``
    gets the same robot and rollover law shrunk by ``k = d / 10`` (turning
    radius ``d`` if the clearance is 0): straight speed ``5 k``, ``turn_b = 0.1 / k^2``
    (so v(k rho) on the map is the seed's v(rho)), footprint radius ``2 k``,
    track ``4 k``, wheel speed ``7.5 k`` and acceleration ``20 k``. Planning
    times and simulations then mean on the map what they mean on the seed.
    """
    size = scene.clearance or scene.min_turn_radius or 10.0
    k = size / 10.0
    law = SpeedLaw(straight=5.0 * k, turn_a=10.0, turn_b=0.1 / (k * k))
    robot = RobotParams(radius=2.0 * k, track_width=4.0 * k, wheel_max_speed=7.5 * k, wheel_max_accel=20.0 * k)
    return scene.with_changes(speed=law, robot=robot)


def _turn(params: ImportParams, default: float) -> float:
    """The least turning radius: as given, else the clearance given, else ``default``."""
    if params.min_turn_radius is not None:
        return params.min_turn_radius
    return default if params.clearance is None else params.clearance


def _grid_scene(name: str, grid: Grid, traced: Traced, params: ImportParams, mpu: float) -> Scene:
    d = GRID_DEFAULT_CELLS * grid.cell
    obstacles: list[Obstacle] = [PolygonObstacle(f"obstacle {k + 1}", v) for k, v in enumerate(traced.outlines)]
    return Scene(
        name=name,
        bounds=grid.bounds,
        clearance=d if params.clearance is None else params.clearance,
        min_turn_radius=_turn(params, d),
        points=params.points,
        obstacles=tuple(obstacles),
        meters_per_unit=mpu,
    )


def _turned(traced: Traced, grid: Grid, yaw: float, unknown_blocked: bool) -> tuple[list[tuple[Point, ...]], tuple]:
    """The outlines turned by ``yaw`` (rad, counter-clockwise) about the grid's
    origin, and the bounds: the turned map's bounding box. Where the box is
    not map (four corner triangles) nothing is known, so those are obstacles
    too unless ``unknown_blocked`` is False."""
    import shapely

    ox, oy = grid.origin
    c, s = math.cos(yaw), math.sin(yaw)

    def turn(p: Point) -> Point:
        dx, dy = p[0] - ox, p[1] - oy
        return (ox + c * dx - s * dy, oy + s * dx + c * dy)

    outlines = [tuple(turn(p) for p in o) for o in traced.outlines]
    x0, y0, x1, y1 = grid.bounds
    rect = shapely.Polygon([turn(p) for p in ((x0, y0), (x1, y0), (x1, y1), (x0, y1))])
    bounds = rect.bounds
    if unknown_blocked:
        outside = shapely.box(*bounds).difference(rect)
        for g in getattr(outside, "geoms", [outside]):
            if isinstance(g, shapely.Polygon) and g.area > 1e-9 * rect.area:
                outlines.append(tuple((float(x), float(y)) for x, y in g.exterior.coords[:-1]))
    return outlines, bounds


def _check_size(source: str, obstacles: int, vertices: int) -> None:
    if obstacles > MAX_OBSTACLES:
        raise MapError(source, "", f"traces to {obstacles} obstacles, more than a scene holds ({MAX_OBSTACLES})")
    if vertices > MAX_TOTAL_VERTICES:
        raise MapError(source, "", f"traces to {vertices} vertices, more than a scene holds ({MAX_TOTAL_VERTICES})")


def import_map(path: str | os.PathLike, params: ImportParams = ImportParams()) -> MapImport:
    """Import the map at ``path`` as a scene (see the module).

    Raises :class:`MapError` (or :class:`~arcpath.planner.errors.SceneError`
    for a route point inside an obstacle), each one line with exit code 2.
    """
    from .dxf import read_dxf
    from .movingai import read_movingai
    from .ros_map import read_ros_map

    t0 = time.perf_counter()
    source = os.fspath(path)
    if not os.path.exists(source):
        raise MapError(source, "", "file not found")
    if os.path.isdir(source):
        raise MapError(source, "", "is a directory, not a map file")
    kind = detect_format(source)
    name = os.path.splitext(os.path.basename(source))[0] or "imported"
    if params.cell is not None and kind != "movingai":
        raise MapError(source, "cell", "--cell applies to MovingAI maps only (a ROS map gives its resolution)")
    if params.unknown != "obstacle" and kind != "ros":
        raise MapError(source, "unknown", "--unknown applies to ROS maps only")
    if kind != "dxf" and (params.layers or params.wall_thickness is not None):
        raise MapError(source, "layer", "--layer and --wall-thickness apply to DXF files only")
    if kind == "dxf":
        floor = read_dxf(source, params.layers, params.wall_thickness or 0.0)
        _check_size(source, len(floor.outlines) + len(floor.circles), floor.vertices)
        obstacles: list[Obstacle] = [PolygonObstacle(f"obstacle {k + 1}", v) for k, v in enumerate(floor.outlines)]
        obstacles += list(floor.circles)
        scene = Scene(
            name=name,
            bounds=floor.bounds,
            clearance=DXF_DEFAULT if params.clearance is None else params.clearance,
            min_turn_radius=_turn(params, DXF_DEFAULT),
            points=params.points,
            obstacles=tuple(obstacles),
            meters_per_unit=floor.meters_per_unit,
        )
        cells = filled = holes = 0
        added = cell_area = 0.0
    else:
        yaw = 0.0
        if kind == "ros":
            ros = read_ros_map(source)
            yaw = ros.origin[2]
            grid = ros.grid(unknown_blocked=params.unknown == "obstacle")
        else:
            grid = read_movingai(source, 1.0 if params.cell is None else params.cell)
        traced = trace_grid(grid, params.trace)
        _check_size(source, len(traced.outlines), traced.vertices)
        scene = _grid_scene(name, grid, traced, params, 1.0)
        if yaw != 0.0:
            outlines, bounds = _turned(traced, grid, yaw, params.unknown == "obstacle")
            obs = tuple(PolygonObstacle(f"obstacle {k + 1}", v) for k, v in enumerate(outlines))
            scene = scene.with_changes(obstacles=obs, bounds=bounds)
        cells, filled, holes = traced.cells, traced.filled, traced.holes
        added, cell_area = traced.area_added, traced.cell_area
    scene = scaled_seed(scene)
    # What the file will load as, with the scene file's checks (route points too).
    scene = parse_scene(scene_to_toml(scene), source)
    return MapImport(scene, kind, cells, filled, holes, added, cell_area, time.perf_counter() - t0)
