"""The floor's changes in the pymunk world: movers and obstacles that appear.

Each :class:`~planner.scene.Mover` is a kinematic body with a circular shape
(collision type :data:`MOVER_TYPE`). Before every physics step from ``t`` to
``t + dt`` it is put where :func:`~planner.scene.mover_state` says it is at
``t`` and given the velocity that carries it to where it is at ``t + dt``, so
it walks its path exactly and pushes (infinitely heavy) whatever is in its way.
An :class:`~planner.scene.AppearingObstacle` becomes static shapes at the start
of the step that ends at or after its time (at most one step early): between
steps, at the world's time ``t``, it is in the space if and only if
``appears <= t``, as :meth:`Scene.obstacles_at` says.

Contacts of the robot with a mover are recorded in :attr:`DynamicFloor.mover_contacts`,
with the robot's speed at the time; contacts with appeared obstacles are the
world's own (:attr:`World.contacts`), named after the obstacle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import pymunk

from arcpath.planner.geometry import Point
from arcpath.planner.scene import Mover, Scene, mover_state

from .world import ROBOT_TYPE, World, obstacle_shapes

__all__ = ["MOVER_TYPE", "DynamicFloor", "MoverContact"]

#: pymunk collision type of the movers' shapes.
MOVER_TYPE = 4


@dataclass(frozen=True, slots=True)
class MoverContact:
    """A contact of the robot with a mover that began: time (s), the robot's
    centre (u) and forward speed (u/s, the size of its velocity), the mover's
    name and centre (u), the contact point (u)."""

    t: float
    position: Point
    speed: float
    mover: str
    mover_position: Point
    point: Point


class DynamicFloor:
    """The movers and appearing obstacles of ``scene`` in ``world``'s space.

    Call :meth:`before_step` with the world's time and the step before each
    :meth:`World.step`.

    Attributes
    ----------
    bodies : the movers' kinematic bodies, in scene order
    appeared : names of the obstacles added so far, in order
    mover_contacts : every :class:`MoverContact` that began
    """

    def __init__(self, world: World, scene: Scene) -> None:
        self.world = world
        self.scene = scene
        self.movers: tuple[Mover, ...] = scene.movers
        self.bodies: list[pymunk.Body] = []
        self.appeared: list[str] = []
        self.mover_contacts: list[MoverContact] = []
        self._pending = sorted(scene.appearing, key=lambda a: a.appears)  # stable: file order among equals
        self._names: dict[pymunk.Shape, Mover] = {}
        self._t_step = 0.0
        robot = world.robot
        for m in self.movers:
            body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            body.position = mover_state(m, world.time)[0]
            shape = pymunk.Circle(body, m.radius)
            shape.collision_type = MOVER_TYPE
            shape.friction, shape.elasticity = robot.friction, robot.elasticity
            world.space.add(body, shape)
            self.bodies.append(body)
            self._names[shape] = m
        world.space.on_collision(ROBOT_TYPE, MOVER_TYPE, begin=self._on_contact)
        self._add_appeared(world.time)

    def _on_contact(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data) -> None:
        a, b = arbiter.shapes
        other = b if a is self.world.footprint else a
        m = self._names.get(other)
        pts = arbiter.contact_point_set.points
        point = (float(pts[0].point_a.x), float(pts[0].point_a.y)) if pts else (math.nan, math.nan)
        body = self.world.body
        other_body = other.body
        q = other_body.position if other_body is not None else pymunk.Vec2d(math.nan, math.nan)
        p, v = body.position, body.velocity
        self.mover_contacts.append(
            MoverContact(
                self._t_step,
                (float(p.x), float(p.y)),
                float(math.hypot(v.x, v.y)),
                m.name if m is not None else "?",
                (float(q.x), float(q.y)),
                point,
            )
        )

    def _add_appeared(self, t: float) -> None:
        world = self.world
        while self._pending and self._pending[0].appears <= t:
            ob = self._pending.pop(0).obstacle
            shapes = obstacle_shapes(world.space.static_body, ob)
            for sh in shapes:
                sh.friction, sh.elasticity = world.robot.friction, world.robot.elasticity
                world.shape_names[sh] = ob.name
            world.space.add(*shapes)
            self.appeared.append(ob.name)

    def before_step(self, t: float, dt: float) -> None:
        """Ready the space for the step from ``t`` to ``t + dt`` (s): add the
        obstacles whose time comes by ``t + dt``, set each mover at its place
        at ``t`` with the velocity that takes it to its place at ``t + dt``."""
        self._t_step = t + dt
        self._add_appeared(t + dt)
        for m, body in zip(self.movers, self.bodies):
            (x0, y0), _ = mover_state(m, t)
            (x1, y1), _ = mover_state(m, t + dt)
            body.position = (x0, y0)
            body.velocity = ((x1 - x0) / dt, (y1 - y0) / dt)

    def mover_positions(self) -> list[Point]:
        """Where the movers' bodies are (u), in scene order."""
        return [(float(b.position.x), float(b.position.y)) for b in self.bodies]

    def min_gap(self) -> float:
        """Least surface distance (u) now between the robot's footprint and a
        mover (negative when overlapping); ``inf`` without movers."""
        p = self.world.body.position
        r = self.world.robot.radius
        gaps = [
            math.hypot(b.position.x - p.x, b.position.y - p.y) - r - m.radius for m, b in zip(self.movers, self.bodies)
        ]
        return min(gaps, default=math.inf)
