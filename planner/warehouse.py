"""A generated warehouse floor: racks in a grid, aisles, named pick faces, drop stations and docks.

The floor (x east, y north, u) is, from south to north::

    dock strip      docks "dock1".. along the south wall, out of the aisles
    aisle           W wide
    rack row 1      racks "rack1".."rackC" (L long east-west, D deep), W apart
    aisle           W wide
    ...
    rack row R
    aisle           W wide
    station strip   drop stations "station1".. along the north wall

with an aisle W wide west of the first rack column, between every two
columns and east of the last one. Racks are numbered row by row from the
south-west corner (``rack1`` .. ``rack{R*C}``). Each rack has two pick faces
on its long sides, ``rack{k}-south`` and ``rack{k}-north``, each
``clearance + margin`` (u) out into the aisle, the south one a quarter of the
way along the rack and the north one three quarters, so that the two faces of
an aisle (one rack's north face, the next row's south face) are ``L / 2`` apart
along it and two robots working them do not stand side by side.

**The aisle width.** A robot dwelling at a pick face stands ``clearance +
margin`` from its rack; another robot passing it must keep the fleet
planner's give-way width (:func:`~planner.fleet.sipp.give_way_width` of the
planning separation at full speed: 7.75 u for the fleet default separation
6 u and the seed robot) from it and the clearance from the rack across the
aisle. So ``aisle >= clearance + margin + give_way + clearance``
(:attr:`WarehouseParams.min_aisle`, 28.75 u for the defaults); a narrower
aisle is refused. The default aisle is ``min_aisle + 5`` rounded up (34 u).

**The clearance.** The default clearance and turning radius are the seed
floor's, 10 u (the seed robot, radius 2 u): with the turning radius equal to
the clearance, a two-point query on the 3 x 5 floor plans in 48 ms median,
0.39 s at worst (30 dock/face/station legs, time objective), against 0.55 s
median and 5.4 s at worst at clearance 3 and radius 10, the radius above the
clearance (turning rings); the aisles are wider and the drives about 30 %
longer.

Docks and stations sit ``clearance + margin`` from their wall in strips
``2 (clearance + margin)`` deep, so a parked robot is out of the aisle in
front of it; they are spread evenly along the wall, at least
``2 * separation`` apart (by default as many docks as fit, and one
station per rack column).

Everything is closed form: the same parameters give the same scene.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .fleet.sipp import FleetParams, give_way_width
from .robot import RobotParams
from .scene import PolygonObstacle, Scene
from .speed import SpeedLaw

__all__ = ["WAREHOUSE_MAX_RACKS", "WarehouseParams", "warehouse_scene"]

#: Most racks in one generated warehouse (rows * cols); each is one obstacle of the scene.
WAREHOUSE_MAX_RACKS = 400
#: Most docks or stations along one wall.
_MAX_PARKING = 500


@dataclass(frozen=True, slots=True)
class WarehouseParams:
    """What a generated warehouse looks like (lengths in u).

    Attributes
    ----------
    rows, cols : racks north-south and east-west (1 or more each, at most
        :data:`WAREHOUSE_MAX_RACKS` racks)
    aisle : width of every aisle, or None for the default (module docstring)
    docks : how many along the south wall, or None for as many as fit
        ``2 * separation`` apart
    stations : how many along the north wall, or None for one per rack column
    rack_length, rack_depth : a rack's east-west and north-south size
    clearance, min_turn_radius : the scene's
    separation : the fleet's centre-to-centre separation the aisles are made
        for (default the fleet file's, ``2 * robot.radius + 2`` = 6 for the seed robot)
    margin : named points keep ``clearance + margin`` from every rack and wall
    """

    rows: int
    cols: int
    aisle: float | None = None
    docks: int | None = None
    stations: int | None = None
    rack_length: float = 40.0
    rack_depth: float = 10.0
    clearance: float = 10.0
    min_turn_radius: float = 10.0
    separation: float = 6.0
    margin: float = 1.0

    def __post_init__(self) -> None:
        for name in ("rows", "cols"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
        if self.rows * self.cols > WAREHOUSE_MAX_RACKS:
            raise ValueError(f"rows * cols must be at most {WAREHOUSE_MAX_RACKS} racks, got {self.rows * self.cols}")
        for name in ("rack_length", "rack_depth", "clearance", "separation"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
        for name in ("min_turn_radius", "margin"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
        radius = RobotParams().radius
        if not self.clearance > radius:
            raise ValueError(
                f"clearance {self.clearance:g} must exceed the robot's radius {radius:g} (the seed robot), "
                "or its body would touch the racks"
            )
        if not self.separation > 2.0 * radius:
            raise ValueError(f"separation {self.separation:g} must exceed the robots' diameter {2 * radius:g}")
        if self.aisle is not None:
            if not math.isfinite(self.aisle):
                raise ValueError(f"aisle must be a finite number, got {self.aisle!r}")
            if self.aisle < self.min_aisle:
                raise ValueError(
                    f"aisle {self.aisle:g} u is too narrow for two robots to pass: a robot at a pick face stands "
                    f"{self.stand:g} from its rack, one passing keeps {self.pass_width:g} from it (separation "
                    f"{self.separation:g}) and {self.clearance:g} from the rack across; need at least {self.min_aisle:g}"
                )
        for name in ("docks", "stations"):
            value = getattr(self, name)
            if value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
            most = self._fit()
            if value > most:
                raise ValueError(
                    f"{value} {name} do not fit along a wall {self.width:g} u long at least "
                    f"{self.parking_spacing:g} u (2 * separation) apart: at most {most}"
                )

    @property
    def stand(self) -> float:
        """How far (u) a named point stands from the nearest rack or wall: ``clearance + margin``."""
        return self.clearance + self.margin

    @property
    def pass_width(self) -> float:
        """Centre distance (u) a robot passing a parked one keeps: the fleet planner's give-way width
        at the seed robot's top speed."""
        params = FleetParams()
        v = min(SpeedLaw().straight, RobotParams().wheel_max_speed)
        return give_way_width(params.plan_separation(self.separation), v, v, params.dt)

    @property
    def min_aisle(self) -> float:
        """Narrowest aisle (u) in which a robot passes one dwelling at a pick face."""
        return self.stand + self.pass_width + self.clearance

    @property
    def aisle_width(self) -> float:
        """The aisle width used (u)."""
        if self.aisle is not None:
            return float(self.aisle)
        return float(math.ceil(self.min_aisle + 5.0))

    @property
    def parking_spacing(self) -> float:
        """Least distance (u) between two docks or two stations: ``2 * separation``."""
        return 2.0 * self.separation

    @property
    def strip(self) -> float:
        """Depth (u) of the dock strip and of the station strip."""
        return 2.0 * self.stand

    @property
    def width(self) -> float:
        """East-west size of the floor (u)."""
        return self.cols * self.rack_length + (self.cols + 1) * self.aisle_width

    @property
    def height(self) -> float:
        """North-south size of the floor (u)."""
        return 2.0 * self.strip + self.rows * self.rack_depth + (self.rows + 1) * self.aisle_width

    def _fit(self) -> int:
        """Most docks (or stations) along a wall: each takes ``parking_spacing`` of the wall less
        ``stand`` at either end."""
        return max(0, min(_MAX_PARKING, math.floor((self.width - 2.0 * self.stand) / self.parking_spacing)))


def _spread(count: int, lo: float, hi: float) -> list[float]:
    """``count`` positions evenly spread over [lo, hi], each in the middle of its share."""
    step = (hi - lo) / count
    return [lo + (i + 0.5) * step for i in range(count)]


def warehouse_scene(params: WarehouseParams) -> Scene:
    """The warehouse floor of ``params`` (see the module): racks as rectangles named
    ``rack1``.., pick faces ``rack{k}-south``/``rack{k}-north``, stations ``station1``..
    and docks ``dock1``.. as named points. The scene's name is ``warehouse-{rows}x{cols}``.

    >>> s = warehouse_scene(WarehouseParams(rows=1, cols=2))
    >>> [ob.name for ob in s.obstacles], s.bounds
    (['rack1', 'rack2'], (0.0, 0.0, 182.0, 122.0))
    >>> [n for n, _ in s.points][:4]
    ['rack1-south', 'rack1-north', 'rack2-south', 'rack2-north']
    """
    p = params
    w, ln, dp, st = p.aisle_width, p.rack_length, p.rack_depth, p.stand
    racks: list[PolygonObstacle] = []
    faces: list[tuple[str, tuple[float, float]]] = []
    for r in range(p.rows):
        y0 = p.strip + w + r * (dp + w)
        for c in range(p.cols):
            x0 = w + c * (ln + w)
            k = r * p.cols + c + 1
            racks.append(PolygonObstacle(f"rack{k}", ((x0, y0), (x0 + ln, y0), (x0 + ln, y0 + dp), (x0, y0 + dp))))
            faces.append((f"rack{k}-south", (x0 + ln / 4.0, y0 - st)))
            faces.append((f"rack{k}-north", (x0 + 3.0 * ln / 4.0, y0 + dp + st)))
    most = p._fit()
    if most < 1:
        raise ValueError(f"the floor is too narrow ({p.width:g} u) for one dock")
    n_docks = most if p.docks is None else p.docks
    n_stations = min(p.cols, most) if p.stations is None else p.stations
    xs_docks = _spread(n_docks, st, p.width - st)
    xs_stations = _spread(n_stations, st, p.width - st)
    stations = [(f"station{i + 1}", (x, p.height - st)) for i, x in enumerate(xs_stations)]
    docks = [(f"dock{i + 1}", (x, st)) for i, x in enumerate(xs_docks)]
    return Scene(
        f"warehouse-{p.rows}x{p.cols}",
        (0.0, 0.0, p.width, p.height),
        p.clearance,
        p.min_turn_radius,
        points=tuple(faces + stations + docks),
        obstacles=tuple(racks),
    )
