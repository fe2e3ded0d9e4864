"""The pymunk world: static obstacles and walls, and a differential-drive robot.

The robot is a dynamic body with a circular footprint. It is driven the way
pymunk's tank example drives its tank: a kinematic *control body* is given
the velocity and turn rate of the wheels, and two force-limited joints drag
the robot body after it (a :class:`pymunk.PivotJoint` for the velocity, a
:class:`pymunk.GearJoint` for the turn rate; both with ``max_bias = 0`` so
they only match velocities and never correct positions). The robot's
position is never written: contacts push back on it, and the drive cannot
push harder than :attr:`RobotParams.drive_force`.

Every obstacle is a static shape (a polygon as one convex :class:`pymunk.Poly`,
or triangles when it is not convex; a circle as a :class:`pymunk.Circle`).
The floor's edge is four static segments placed one footprint radius (plus
:data:`WALL_SLACK`) outside the bounds, so the robot's centre may reach the
boundary itself (the scene's rule for the point robot) but not cross it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import pymunk
import shapely
from shapely.geometry import Polygon as _ShapelyPolygon

from arcpath.controllers.drive import body_speeds
from arcpath.planner.geometry import Point
from arcpath.planner.scene import CircleObstacle, Obstacle, PolygonObstacle, Scene, signed_area
from arcpath.planner.tolerances import GEOMETRY_TOL

from .params import RobotParams

__all__ = [
    "OBSTACLE_TYPE",
    "ROBOT_TYPE",
    "WALL_NAME",
    "WALL_SLACK",
    "WALL_TYPE",
    "Contact",
    "World",
    "add_floor",
    "add_robot",
    "convex_pieces",
    "drive_wheels",
    "obstacle_shapes",
    "traction_binds",
]

#: pymunk collision types.
ROBOT_TYPE = 1
OBSTACLE_TYPE = 2
WALL_TYPE = 3

#: Obstacle name reported for contacts with the floor's edge.
WALL_NAME = "bounds"

_WALL_RADIUS = 1.0  # u; thick walls so nothing tunnels through them
#: How far (u) beyond the footprint radius the walls' inner faces sit: a robot
#: that stops on the boundary (a route point on the floor's edge) comes to
#: rest within ~1e-4 u of it, on either side; it must not count as touching.
WALL_SLACK = 1e-3


def obstacle_shapes(static: pymunk.Body, ob: Obstacle) -> list[pymunk.Shape]:
    """The static pymunk shapes of obstacle ``ob`` on body ``static`` (a polygon's convex
    pieces, or a circle), of collision type :data:`OBSTACLE_TYPE`; not yet added to a space."""
    shapes: list[pymunk.Shape]
    if isinstance(ob, PolygonObstacle):
        shapes = [pymunk.Poly(static, piece) for piece in convex_pieces(ob.vertices)]
    elif isinstance(ob, CircleObstacle):
        shapes = [pymunk.Circle(static, ob.radius, ob.center)]
    else:  # pragma: no cover - the scene types are closed
        raise TypeError(f"unknown obstacle type {type(ob).__name__}")
    for sh in shapes:
        sh.collision_type = OBSTACLE_TYPE
    return shapes


def add_floor(space: pymunk.Space, scene: Scene, robot: RobotParams) -> dict[pymunk.Shape, str]:
    """Add the scene's obstacles and the floor's four walls to ``space`` as static shapes.

    Polygons are split into convex pieces; the walls stand just outside the
    bounds, ``robot.radius`` (u) plus a hair away, so a robot whose centre
    stays inside the bounds never touches them. Returns each shape's name
    (the obstacle's, or :data:`WALL_NAME`), for naming contacts.
    """
    names: dict[pymunk.Shape, str] = {}
    static = space.static_body
    for ob in scene.obstacles:
        shapes = obstacle_shapes(static, ob)
        for sh in shapes:
            names[sh] = ob.name
        space.add(*shapes)
    xmin, ymin, xmax, ymax = scene.bounds
    off = robot.radius + WALL_SLACK + _WALL_RADIUS
    corners = [(xmin - off, ymin - off), (xmax + off, ymin - off), (xmax + off, ymax + off), (xmin - off, ymax + off)]
    for i in range(4):
        wall = pymunk.Segment(static, corners[i], corners[(i + 1) % 4], _WALL_RADIUS)
        wall.collision_type = WALL_TYPE
        names[wall] = WALL_NAME
        space.add(wall)
    for sh in names:
        sh.friction, sh.elasticity = robot.friction, robot.elasticity
    return names


def add_robot(
    space: pymunk.Space, robot: RobotParams, start: tuple[float, float, float]
) -> tuple[pymunk.Body, pymunk.Circle, pymunk.Body]:
    """Add a robot at ``start`` (x u, y u, heading rad) to ``space``: its body,
    its round footprint (collision type :data:`ROBOT_TYPE`) and the kinematic
    control body that drags it through a force-limited pivot (velocity) and
    gear (turn rate), both with ``max_bias = 0`` so they never correct
    position. Returns (body, footprint, control)."""
    x, y, heading = start
    assert robot.moment is not None, "RobotParams.__post_init__ fills in a None moment"
    body = pymunk.Body(robot.mass, robot.moment)
    body.position = (x, y)
    body.angle = heading
    foot = pymunk.Circle(body, robot.radius)
    foot.collision_type = ROBOT_TYPE
    foot.friction = robot.friction
    foot.elasticity = robot.elasticity
    control = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
    control.position = (x, y)
    control.angle = heading
    pivot = pymunk.PivotJoint(control, body, (0.0, 0.0), (0.0, 0.0))
    pivot.max_bias = 0.0
    pivot.max_force = robot.drive_force
    gear = pymunk.GearJoint(control, body, 0.0, 1.0)
    gear.max_bias = 0.0
    gear.max_force = robot.drive_torque
    space.add(body, foot, control, pivot, gear)
    return body, foot, control


def drive_wheels(
    body: pymunk.Body,
    control: pymunk.Body,
    robot: RobotParams,
    wheels: tuple[float, float],
    targets: tuple[float, float],
    dt: float,
    traction: bool | None = None,
) -> tuple[float, float]:
    """Slew the wheel speeds ``wheels`` (left, right; u/s) toward ``targets`` by
    at most ``robot.wheel_max_accel * dt`` (both scaled alike, so the turn
    keeps its shape), and no faster than the drives can move the body
    (traction control, where ``traction`` or :func:`traction_binds`), drive
    the kinematic ``control`` body that pulls ``body`` at the wheels' speed
    and turn rate for the next ``dt`` (s), and return the new wheel speeds."""
    dl = targets[0] - wheels[0]
    dr = targets[1] - wheels[1]
    big = max(abs(dl), abs(dr))
    lim = robot.wheel_max_accel * dt
    if big > lim:
        f = lim / big
        dl *= f
        dr *= f
    # Traction control: the wheels change the body's speed no faster than the
    # drive force can (beside the centripetal force of the turn it is in), and
    # its turn rate no faster than the drive torque can, so the body keeps up
    # with them instead of slipping behind. Skipped where it cannot bind
    # (traction_binds), as for the default robot: 40 u/s^2 and 40 rad/s^2
    # against wheels of 20 u/s^2 and at most 7 u/s^2 of turn on a 4 u track.
    if traction is None:
        traction = traction_binds(robot)
    if traction:
        b = robot.track_width
        dv, dw = abs(0.5 * (dl + dr)), abs(dr - dl) / b
        a_n = abs(0.5 * (wheels[0] + wheels[1]) * (wheels[1] - wheels[0]) / b) * dt  # |v omega| dt
        a_body, a_turn = robot.body_accel * dt, robot.turn_accel * dt
        g = 1.0
        if dv > 0.0 and dv * dv + a_n * a_n > a_body * a_body:
            g = math.sqrt(max(a_body * a_body - a_n * a_n, 0.0)) / dv
        if dw * g > a_turn:
            g = a_turn / dw
        if g < 1.0:
            dl *= g
            dr *= g
    left, right = wheels[0] + dl, wheels[1] + dr
    v, omega = body_speeds(left, right, robot.track_width)
    # pymunk moves a body with the velocity solved in the previous step, so
    # the velocity solved now moves it during the next step, while its
    # angle turns from (angle + current turn rate * dt) by omega * dt:
    # drive along the heading at the middle of that step (exact on a
    # circle up to O((omega dt)^2) in length).
    th = body.angle + (body.angular_velocity + 0.5 * omega) * dt
    control.velocity = (v * math.cos(th), v * math.sin(th))
    control.angular_velocity = omega
    return left, right


def traction_binds(robot: RobotParams) -> bool:
    """Whether :func:`drive_wheels`' traction control can ever bind for ``robot``:
    the wheels' slew ``a_w`` beside the largest centripetal acceleration they
    can drive, ``w^2 / (2 b)`` (``|v omega| = |r^2 - l^2| / (2 b)``), beyond
    ``F / m``, or their turn slew ``2 a_w / b`` beyond ``T / I``. False for the
    default robot."""
    a_w, b = robot.wheel_max_accel, robot.track_width
    a_n = robot.wheel_max_speed**2 / (2.0 * b)
    return a_w * a_w + a_n * a_n > robot.body_accel**2 or 2.0 * a_w / b > robot.turn_accel


@dataclass(frozen=True, slots=True)
class Contact:
    """A contact that began: time (s), robot centre (u), obstacle name, contact point (u)."""

    t: float
    position: Point
    obstacle: str
    point: Point


def _is_convex(vertices: tuple[Point, ...]) -> bool:
    n = len(vertices)
    for i in range(n):
        (x0, y0), (x1, y1), (x2, y2) = vertices[i], vertices[(i + 1) % n], vertices[(i + 2) % n]
        if (x1 - x0) * (y2 - y1) - (y1 - y0) * (x2 - x1) < -GEOMETRY_TOL:
            return False
    return True


def convex_pieces(vertices: tuple[Point, ...]) -> list[tuple[Point, ...]]:
    """Split a simple polygon (u) into convex pieces that tile it exactly.

    A convex polygon is returned whole; any other is cut into the triangles
    of its constrained Delaunay triangulation (which uses only the polygon's
    own vertices and stays inside it). Each piece is counter-clockwise.
    """
    verts = tuple((float(x), float(y)) for x, y in vertices)
    if signed_area(verts) < 0:
        verts = tuple(reversed(verts))
    if _is_convex(verts):
        return [verts]
    tris = shapely.constrained_delaunay_triangles(_ShapelyPolygon(verts))
    pieces = []
    for tri in shapely.get_parts(tris):
        coords = tuple((float(x), float(y)) for x, y in list(tri.exterior.coords)[:-1])
        if abs(signed_area(coords)) <= GEOMETRY_TOL:
            continue
        if signed_area(coords) < 0:
            coords = tuple(reversed(coords))
        pieces.append(coords)
    return pieces


class World:
    """A pymunk space holding the scene and the robot.

    Parameters
    ----------
    scene : the obstacles and bounds
    robot : the robot's parameters
    start : (x, y, heading), u and rad: the robot's initial pose, at rest

    Attributes
    ----------
    space, body, control : the pymunk space, robot body and kinematic control body
    time : s, simulated time
    contacts : every :class:`Contact` that began, in order
    shape_names : obstacle name of each static shape
    """

    def __init__(self, scene: Scene, robot: RobotParams, start: tuple[float, float, float]) -> None:
        self.scene = scene
        self.robot = robot
        self.time = 0.0
        self.contacts: list[Contact] = []
        self.shape_names: dict[pymunk.Shape, str] = {}
        self.wheel_left = 0.0
        self.wheel_right = 0.0
        self._target_left = 0.0
        self._target_right = 0.0
        self._t_step = 0.0
        self._traction = traction_binds(robot)

        space = pymunk.Space()
        space.gravity = (0.0, 0.0)
        self.space = space

        self.body, self.footprint, self.control = add_robot(space, robot, start)

        self.shape_names.update(add_floor(space, scene, robot))

        space.on_collision(ROBOT_TYPE, OBSTACLE_TYPE, begin=self._on_contact)
        space.on_collision(ROBOT_TYPE, WALL_TYPE, begin=self._on_contact)

    def _on_contact(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data) -> None:
        a, b = arbiter.shapes
        other = b if a is self.footprint else a
        pts = arbiter.contact_point_set.points
        point = (float(pts[0].point_a.x), float(pts[0].point_a.y)) if pts else (math.nan, math.nan)
        p = self.body.position
        self.contacts.append(Contact(self._t_step, (float(p.x), float(p.y)), self.shape_names.get(other, "?"), point))

    def set_wheel_targets(self, left: float, right: float) -> None:
        """Wheel speed set-points (u/s), clamped to the wheel's top speed."""
        top = self.robot.wheel_max_speed
        self._target_left = min(max(left, -top), top)
        self._target_right = min(max(right, -top), top)

    def step(self, dt: float) -> None:
        """Advance ``dt`` (s): slew the wheels toward their set-points, drive the
        control body at the wheels' velocity and turn rate, step the physics."""
        self.wheel_left, self.wheel_right = drive_wheels(
            self.body,
            self.control,
            self.robot,
            (self.wheel_left, self.wheel_right),
            (self._target_left, self._target_right),
            dt,
            self._traction,
        )
        self._t_step = self.time + dt
        self.space.step(dt)
        self.time = self._t_step

    def pose(self) -> tuple[float, float, float]:
        """(x, y, heading) of the body, u and rad."""
        p = self.body.position
        return float(p.x), float(p.y), float(self.body.angle)
