"""A fleet driven in one pymunk world, keeping its plan's order at every shared stretch.

Every robot is a dynamic body with its own pure-pursuit controller, driven
as in :mod:`sim.world` (a kinematic control body, force-limited joints) and
watched by its own monitors (rollover, clearance, tracking). Robot–robot
contacts are collisions too: every robot footprint collides with every other.

**Execution rule** (``rule="dependencies"``, the default): a robot may not
pass the arc length ``enter`` of a :class:`~planner.fleet.Dependency` until the
robot it depends on has reached ``left`` along its own path, as in an action
dependency graph (Hönig et al., 2019). It brakes (at ``brake`` u/s^2) so as to
stop short of the first such point, and goes on once the other robot has left.
A delayed robot therefore delays the robots behind it, and nobody collides.
``rule="schedule"`` replaces that with the plan's clock: a robot waits at a
planned stop until the planned departure time, whatever the others do (the
baseline that the dependency rule is tested against).

``delays`` stop a robot: ``(name, t, d)`` holds robot ``name`` still from
``t`` for ``d`` seconds. When every robot is at rest and held (by a delay, a
planned departure or stop, or a gate that only a held robot can open) or
parked at its goal, nothing can change before the next of those clock times,
so the run skips there without stepping the physics: a delay's cost in
physics steps does not grow with its length (``--delay a:5:1e7`` costs what a
short one does).

A run is clean only if it also kept the plan's separation: two robots whose
centres came closer than ``plan.separation`` make the run not clean, even
without a contact (:attr:`FleetSimResult.separation_broken`).

Units: u, s, u/s.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import pymunk

from arcpath.controllers.drive import wheel_speeds
from arcpath.controllers.params import PursuitParams
from arcpath.controllers.pursuit import Pose, PurePursuitController
from arcpath.planner.fleet import FleetPlan, Trajectory, dependencies
from arcpath.planner.profile import drive_profile
from arcpath.planner.scene import Scene
from arcpath.planner.scene_io import check_robot_fits

from .monitors import ClearanceMonitor, RolloverMonitor, TrackingMonitor
from .params import RobotParams, SimParams
from .run import check_batch
from .types import Event
from .world import OBSTACLE_TYPE, ROBOT_TYPE, WALL_TYPE, add_floor, add_robot, drive_wheels

__all__ = [
    "REST_SPEED",
    "RULES",
    "Delay",
    "FleetBody",
    "FleetRobotResult",
    "FleetSimResult",
    "FleetWorld",
    "LoopResult",
    "check_monitors",
    "drive_loop",
    "gate_limit",
    "pursue",
    "run_params",
    "simulate_fleet",
]

#: How execution keeps robots apart: the plan's order (dependencies) or the plan's clock (schedule).
RULES = ("dependencies", "schedule")

#: A held robot counts as at rest when its body's speed (u/s) and turn rate
#: (rad/s) are both at most this (the joints hold it at the control body's
#: zero velocity; what is left is solver round-off), so the run may skip
#: ahead without stepping the physics (see the module docstring).
REST_SPEED = 1e-9


@dataclass(frozen=True, slots=True)
class Delay:
    """Robot ``robot`` is held still from ``t`` (s) for ``duration`` (s)."""

    robot: str
    t: float
    duration: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.t) and self.t >= 0 and math.isfinite(self.duration) and self.duration > 0):
            raise ValueError(f"a delay needs t >= 0 and a duration > 0 (s), got {self.t}, {self.duration}")


@dataclass(frozen=True)
class FleetRobotResult:
    """One robot's run.

    Attributes
    ----------
    name : str
    reached_goal : bool
    time : s, its arrival (or the end of the run)
    collisions : contacts with obstacles or the floor's edge
    robot_contacts : contacts with other robots
    rollovers : rollover episodes
    min_clearance : u, least distance of its centre to an obstacle
    max_tracking_error : u
    events : its events (``details["robot"]`` names it)
    trace : ``t``, ``x``, ``y``, ``heading``, ``speed``, ``progress`` at every controller tick
    """

    name: str
    reached_goal: bool
    time: float
    collisions: int
    robot_contacts: int
    rollovers: int
    min_clearance: float
    max_tracking_error: float
    events: tuple[Event, ...] = field(repr=False)
    trace: dict[str, np.ndarray] = field(repr=False)

    @property
    def clean(self) -> bool:
        """Arrived with no collision, robot contact or rollover."""
        return self.reached_goal and self.collisions == 0 and self.robot_contacts == 0 and self.rollovers == 0


@dataclass(frozen=True)
class FleetSimResult:
    """A fleet's run.

    Attributes
    ----------
    robots : per-robot results, in plan order
    robot_contacts : robot–robot contacts that began (each pair once per contact)
    min_separation : u, least centre-to-centre distance of any two robots over the run
        (inf with one robot)
    makespan : s, the last arrival (the end of the run if someone did not arrive)
    separation : ``t`` (s) and ``min_distance`` (u) at every controller tick
    rule : the execution rule
    wall_time : s
    required_separation : u, the plan's separation (the least centre distance a clean run keeps)
    closest_pair : the two robots (plan order) that came closest, or None with one robot
    t_min_separation : s, when they were closest (the first such time; nan with one robot)
    physics_steps : physics steps taken (the steps skipped while every robot was held are not counted)
    """

    robots: tuple[FleetRobotResult, ...]
    robot_contacts: int
    min_separation: float
    makespan: float
    separation: dict[str, np.ndarray] = field(repr=False)
    rule: str
    wall_time: float
    required_separation: float = 0.0
    closest_pair: tuple[str, str] | None = None
    t_min_separation: float = math.nan
    physics_steps: int = 0

    @property
    def separation_broken(self) -> bool:
        """Two robots came closer than the required separation (a contact or not)."""
        return self.min_separation < self.required_separation

    @property
    def clean(self) -> bool:
        """Every robot arrived cleanly, no two touched and no two came closer than the separation."""
        return self.robot_contacts == 0 and not self.separation_broken and all(r.clean for r in self.robots)


#: The columns of a fleet robot's logged batch, in order (the raw columns :func:`sim.run.check_batch` reads).
_BATCH_KEYS = ("t", "x", "y", "heading", "vx", "vy", "omega", "progress")


class FleetBody:
    """One robot's body, drive, controller, monitors and bookkeeping."""

    def __init__(
        self,
        space: pymunk.Space,
        traj: Trajectory,
        scene: Scene,
        robot: RobotParams,
        sim: SimParams,
        pursuit: PursuitParams,
    ) -> None:
        self.name, self.robot = traj.name, robot
        self.scene, self.sim, self.pursuit = scene, sim, pursuit
        x, y = traj.path.start
        self.body, self.foot, self.control = add_robot(space, robot, (x, y, traj.path.segments[0].start_heading))
        self.wheel_left = self.wheel_right = 0.0
        self.target_left = self.target_right = 0.0
        self.control_still = False  # the last drive() left the control body at rest with the wheels stopped
        self.parked = False  # at rest, held, nothing to drive: its position need not be read (FleetWorld.positions)
        self.rollover = RolloverMonitor(scene.speed)
        self.clearance = ClearanceMonitor(scene, sim.clearance_tol)
        self.follow(traj)
        self.stopped = False  # a monitor ended this robot's run
        self.t_end = math.nan
        self.events: list[Event] = []
        self.batch: list[tuple[float, ...]] = []
        self.trace: list[tuple[float, ...]] = []
        self.min_clearance = math.inf
        self.max_track = 0.0
        self.held = False  # this tick's speed is 0 by a delay, a departure or stop time, or a gate
        self.collisions = 0
        self.robot_contacts = 0

    def follow(self, traj: Trajectory) -> None:
        """Drive ``traj``'s path from now on: its controller and tracking monitor, progress 0.
        The logged batch must have been checked first (:func:`check_monitors`: its progress is along the old path)."""
        self.path = traj.path
        # The speed schedule is the whole path's drive profile (the plan's legs only add stops,
        # which the gates enforce); without turn limits (a monitor test) there is none, as in sim.run.
        schedule = drive_profile(traj.path, self.scene.speed, self.robot) if self.pursuit.limit_turn_speed else None
        self.controller = PurePursuitController(traj.path, self.scene.speed, self.pursuit, schedule)
        self.tracking = TrackingMonitor(traj.path, self.pursuit.progress_window, self.sim.max_cross_track)
        self.progress = 0.0
        self.reached = False

    @property
    def idle(self) -> bool:
        """Nothing this robot does can change before the next clock time: arrived, stopped or held."""
        return self.reached or self.stopped or self.held

    def log_step(self, t: float, x: float, y: float, tick: bool) -> None:
        """Log the physics step that ended at ``t`` (s) with the body at ``x``, ``y`` (u): a row of
        the monitors' batch, and on a controller tick (``tick``) a row of the trace."""
        b = self.body
        self.batch.append((t, x, y, b.angle, b.velocity.x, b.velocity.y, b.angular_velocity, self.progress))
        if tick:
            self.trace.append((t, x, y, b.angle, math.hypot(b.velocity.x, b.velocity.y), self.progress))

    def drive(self, dt: float) -> None:
        """Slew the wheels toward their set-points and drive the control body (as :meth:`sim.world.World.step`).
        Wheels stopped and told to stay so leave the control body at rest, where the last call put it:
        nothing to do."""
        still = self.wheel_left == self.wheel_right == self.target_left == self.target_right == 0.0
        if still and self.control_still:
            return
        self.control_still = still
        self.wheel_left, self.wheel_right = drive_wheels(
            self.body,
            self.control,
            self.robot,
            (self.wheel_left, self.wheel_right),
            (self.target_left, self.target_right),
            dt,
        )

    def event(self, t: float, kind: str, details: dict) -> Event:
        p = self.body.position
        e = Event(t, kind, (float(p.x), float(p.y)), {"robot": self.name, **details})
        self.events.append(e)
        return e


class FleetWorld:
    """One pymunk space: the scene's obstacles and walls, and a body per robot.

    Attributes
    ----------
    space : pymunk.Space
    robots : the per-robot state, in plan order
    contacts : (t, robot a, robot b, x, y) of every robot–robot contact that began
    """

    def __init__(
        self,
        scene: Scene,
        trajectories: Sequence[Trajectory],
        robot: RobotParams,
        sim: SimParams,
        pursuit: PursuitParams,
        robot_type: type[FleetBody] | None = None,
    ) -> None:
        """A body per trajectory, parked at its path's start; ``robot_type`` (default :class:`FleetBody`) holds each."""
        space = pymunk.Space()
        space.gravity = (0.0, 0.0)
        self.space, self.time = space, 0.0
        self.shape_names: dict[pymunk.Shape, str] = {}
        self.shape_names.update(add_floor(space, scene, robot))
        kind = robot_type if robot_type is not None else FleetBody
        self.robots = [kind(space, traj, scene, robot, sim, pursuit) for traj in trajectories]
        self._by_shape: dict[pymunk.Shape, FleetBody] = {r.foot: r for r in self.robots}
        self._points = [(r.body.position.x, r.body.position.y) for r in self.robots]
        self.contacts: list[tuple[float, str, str, float, float]] = []
        self._t_step = 0.0
        space.on_collision(ROBOT_TYPE, OBSTACLE_TYPE, begin=self._on_obstacle)
        space.on_collision(ROBOT_TYPE, WALL_TYPE, begin=self._on_obstacle)
        space.on_collision(ROBOT_TYPE, ROBOT_TYPE, begin=self._on_robot)

    def _on_obstacle(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data) -> None:
        a, b = arbiter.shapes
        who, other = (a, b) if a in self._by_shape else (b, a)
        r = self._by_shape[who]
        r.collisions += 1
        pts = arbiter.contact_point_set.points
        point = (float(pts[0].point_a.x), float(pts[0].point_a.y)) if pts else (math.nan, math.nan)
        r.event(
            self._t_step,
            "collision",
            {"obstacle": self.shape_names.get(other, "?"), "contact_x": point[0], "contact_y": point[1]},
        )

    def _on_robot(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data) -> None:
        a, b = arbiter.shapes
        ra, rb = self._by_shape[a], self._by_shape[b]
        pts = arbiter.contact_point_set.points
        point = (float(pts[0].point_a.x), float(pts[0].point_a.y)) if pts else (math.nan, math.nan)
        self.contacts.append((self._t_step, ra.name, rb.name, point[0], point[1]))
        for r, o in ((ra, rb), (rb, ra)):
            r.robot_contacts += 1
            r.event(self._t_step, "collision", {"other_robot": o.name, "contact_x": point[0], "contact_y": point[1]})

    def step(self, dt: float) -> None:
        """Drive every robot and advance the physics ``dt`` (s)."""
        for r in self.robots:
            r.drive(dt)
        self._t_step = self.time + dt
        self.space.step(dt)
        self.time = self._t_step

    def skip(self, duration: float) -> None:
        """Advance the clock ``duration`` (s) without stepping the physics (every body at rest)."""
        self.time += duration

    def at_rest(self) -> bool:
        """Every robot at rest (:data:`REST_SPEED`), its wheels stopped and commanded to stay so, and touching nothing."""
        for r in self.robots:
            b = r.body
            if (r.wheel_left, r.wheel_right, r.target_left, r.target_right) != (0.0, 0.0, 0.0, 0.0):
                return False
            if math.hypot(b.velocity.x, b.velocity.y) > REST_SPEED or abs(b.angular_velocity) > REST_SPEED:
                return False
            touching: list[pymunk.Arbiter] = []
            b.each_arbiter(touching.append)
            if touching:
                return False
        return True

    def positions(self) -> np.ndarray:
        """(N, 2) robot centres (u). A robot ``parked`` (at rest on its joints, nothing to drive) keeps
        the centre read when it was last not: only a contact could move it, and contacts are counted."""
        pts = self._points
        for k, r in enumerate(self.robots):
            if not r.parked:
                p = r.body.position
                pts[k] = (p.x, p.y)
        return np.array(pts)


class _Gates:
    """Where each robot must stop for now: the dependency rule or the plan's clock."""

    def __init__(self, plan: FleetPlan, rule: str) -> None:
        self.rule = rule
        names = [t.name for t in plan.trajectories]
        self.index = {n: i for i, n in enumerate(names)}
        self.depart = [r.depart for r in plan.robots]
        #: per robot, per robot it waits for (index): (enter, left) arc lengths, enter ascending
        self.pairs: list[dict[int, list[tuple[float, float]]]] = [{} for _ in names]
        self.legs = [t.legs for t in plan.trajectories]
        if rule == "dependencies":
            for dep in dependencies(plan):
                self.pairs[self.index[dep.robot]].setdefault(self.index[dep.after], []).append((dep.enter, dep.left))
            for per in self.pairs:
                for deps in per.values():
                    deps.sort()
        self.pointer = [{k: 0 for k in per} for per in self.pairs]
        #: every clock time at which a gate opens (a departure or a planned stop's end)
        self.clock_times = sorted({*self.depart, *(leg.depart for legs in self.legs for leg in legs)})

    def gate(self, i: int, t: float, progress: Sequence[float]) -> float:
        """Arc length (u) robot ``i`` may not reach at time ``t`` (s) (inf: none)."""
        if t < self.depart[i]:
            return 0.0
        if self.rule == "schedule":
            for leg in self.legs[i]:
                if t < leg.depart:
                    return leg.s0
            return math.inf
        return gate_limit(self.pairs[i], self.pointer[i], progress)


def gate_limit(
    pairs: dict[int, list[tuple[float, float]]], pointer: dict[int, int], progress: Sequence[float]
) -> float:
    """The least ``enter`` (u) of a robot's dependencies not yet met, inf when all are: ``pairs``
    maps each robot it waits for (an index of ``progress``, u) to its ``(enter, left)`` pairs,
    ``enter`` ascending, ``left`` ascending (the Pareto front); ``pointer`` holds, per robot, how
    many of them are met (advanced here: progress only grows)."""
    out = math.inf
    for after, deps in pairs.items():
        k = pointer[after]
        p = progress[after]
        while k < len(deps) and p >= deps[k][1]:
            k += 1
        pointer[after] = k
        if k < len(deps):
            out = min(out, deps[k][0])
    return out


def simulate_fleet(
    plan: FleetPlan,
    *,
    robot: RobotParams | None = None,
    sim: SimParams | None = None,
    pursuit: PursuitParams | None = None,
    rule: str = "dependencies",
    delays: Sequence[Delay] = (),
    brake: float = 4.0,
    stop_margin: float = 0.05,
    skip_rest: bool = True,
) -> FleetSimResult:
    """Drive every robot of ``plan`` in one world (see the module docstring).

    Parameters
    ----------
    plan : a conflict-free plan (:func:`planner.fleet.plan_fleet`)
    robot, sim, pursuit : the robots' body (default: the scene's ``[robot]``), the run and the controller
    rule : ``"dependencies"`` (the plan's order) or ``"schedule"`` (the plan's clock)
    delays : robots held still for a while
    brake : u/s^2, the deceleration used to stop short of a gate
    stop_margin : u, how far short of a gate a robot stops
    skip_rest : skip ahead while every robot is held or parked (the default; False steps
        every physics step, the witness the tests compare the skip with)

    Returns
    -------
    FleetSimResult
    """
    if rule not in RULES:
        raise ValueError(f"unknown execution rule {rule!r} (choose from {', '.join(RULES)})")
    robot, sim, pursuit = run_params(plan.scene, robot, sim, pursuit)
    names = [t.name for t in plan.trajectories]
    for d in delays:
        if d.robot not in names:
            raise ValueError(f"delay for unknown robot {d.robot!r} (robots: {', '.join(names)})")
    wall0 = _time.perf_counter()
    world = FleetWorld(plan.scene, plan.trajectories, robot, sim, pursuit)
    gates = _Gates(plan, rule)
    total_delay = sum(d.duration for d in delays)
    t_limit = (
        sim.time_limit
        if sim.time_limit is not None
        else (sim.time_limit_factor * plan.makespan + sim.time_limit_slack + total_delay)
    )
    max_steps = math.ceil(t_limit / sim.dt - 1e-9)
    robots = world.robots
    # every clock time at which a held robot may be released or a delay begins (s)
    switches = sorted({*gates.clock_times, *(d.t for d in delays), *(d.t + d.duration for d in delays)})

    def tick(t: float) -> None:
        progress = [r.path.length if r.reached else r.progress for r in robots]
        for i, r in enumerate(robots):
            _control(r, i, t, gates, progress, delays, brake, stop_margin, robot)

    loop = drive_loop(
        world,
        sim,
        max_steps,
        tick,
        lambda t: next((c for c in switches if c > t), math.inf),
        lambda: all(r.reached or r.stopped for r in robots),
        skip_rest,
    )
    for r in robots:
        check_monitors(r, sim)
        if not r.reached and not r.stopped:
            r.t_end = world.time
            r.event(
                world.time,
                "fault",
                {"reason": "time limit", "detail": f"{r.name} did not arrive within {t_limit:.3f} s"},
            )
    results = tuple(
        FleetRobotResult(
            r.name,
            r.reached,
            r.t_end,
            r.collisions,
            r.robot_contacts,
            sum(1 for e in r.events if e.kind == "rollover"),
            r.min_clearance,
            r.max_track,
            tuple(sorted(r.events, key=lambda e: e.t)),
            {
                k: np.array([row[j] for row in r.trace])
                for j, k in enumerate(("t", "x", "y", "heading", "speed", "progress"))
            },
        )
        for r in robots
    )
    makespan = max(r.time for r in results)
    return FleetSimResult(
        results,
        len(world.contacts),
        loop.min_separation,
        makespan,
        loop.separation,
        rule,
        _time.perf_counter() - wall0,
        plan.separation,
        loop.closest_pair,
        loop.t_min_separation,
        loop.physics_steps,
    )


def run_params(
    scene: Scene, robot: RobotParams | None, sim: SimParams | None, pursuit: PursuitParams | None
) -> tuple[RobotParams, SimParams, PursuitParams]:
    """A run's robot body (default: the scene's ``[robot]``, checked to fit the scene), run and
    controller parameters (defaults where None)."""
    robot = robot if robot is not None else scene.robot
    check_robot_fits(scene, robot=robot)
    return robot, sim if sim is not None else SimParams(), pursuit if pursuit is not None else PursuitParams()


def _skippable(t: float, nxt: float, dt: float, sub: int, left: int) -> int:
    """How many physics steps (a multiple of ``sub``) a run at rest at time
    ``t`` (s), on a controller tick, may skip: up to the last tick before the
    next switch ``nxt`` (s, the first clock time after ``t`` at which a held
    robot may be released; inf: none), and at most ``left`` steps (to the
    time limit). 0 when that is less than one tick. The tick that reaches the
    switch is stepped as usual, so it decides the release as a run without
    the skip would."""
    ticks = left // sub if math.isinf(nxt) else math.ceil((nxt - t) / (sub * dt)) - 1
    return max(min(ticks * sub, left - left % sub), 0)


@dataclass(frozen=True)
class LoopResult:
    """What :func:`drive_loop` measured: the least centre distance of any two
    robots (u; inf with one robot), the pair (names) and the first time (s) it
    happened, the per-tick series ``t`` / ``min_distance``, and the physics steps taken."""

    min_separation: float
    closest_pair: tuple[str, str] | None
    t_min_separation: float
    separation: dict[str, np.ndarray] = field(repr=False)
    physics_steps: int


def drive_loop(
    world: FleetWorld,
    sim: SimParams,
    max_steps: int,
    tick: Callable[[float], None],
    next_switch: Callable[[float], float],
    finished: Callable[[], bool],
    skip_rest: bool = True,
) -> LoopResult:
    """Step ``world`` until ``finished()`` or ``max_steps`` physics steps.

    On every controller tick ``tick(t)`` sets every robot's wheel targets and
    its ``held`` flag; when every robot is :attr:`FleetBody.idle` and the world
    is at rest, the clock skips to the tick before ``next_switch(t)`` (s)
    without stepping the physics (``skip_rest``). Every step is logged
    (:meth:`FleetBody.log_step`), the least separation measured, and the
    monitors run every ``sim.batch_steps`` steps (:func:`check_monitors`)."""
    sub = sim.substeps
    robots = world.robots
    sep_t: list[float] = []
    sep_d: list[float] = []
    min_sep, closest, t_closest = math.inf, None, math.nan
    n = len(robots)
    iu = np.triu_indices(n, 1)
    steps = physics_steps = unchecked = 0
    while steps < max_steps and not finished():
        t = world.time
        skipped = 0
        if steps % sub == 0:
            tick(t)
            if finished():
                break
            if skip_rest and all(r.idle for r in robots) and world.at_rest():
                skipped = _skippable(t, next_switch(t), sim.dt, sub, max_steps - steps)
        if skipped:
            # nothing moves and no gate can open before the next switch: jump to the tick before it
            world.skip(skipped * sim.dt)
            steps += skipped
        else:
            world.step(sim.dt)
            steps += 1
            physics_steps += 1
        t = world.time
        pos = world.positions()
        if n > 1:
            d = np.hypot(pos[iu[0], 0] - pos[iu[1], 0], pos[iu[0], 1] - pos[iu[1], 1])
            k_min = int(d.argmin())
            dmin = float(d[k_min])
            if dmin < min_sep:
                min_sep, t_closest = dmin, t
                closest = (robots[int(iu[0][k_min])].name, robots[int(iu[1][k_min])].name)
        else:
            dmin = math.inf
        on_tick = steps % sub == 0
        if on_tick:
            sep_t.append(t)
            sep_d.append(dmin)
        for k, r in enumerate(robots):
            r.log_step(t, pos[k, 0], pos[k, 1], on_tick)
        unchecked += 1
        if unchecked >= sim.batch_steps:
            unchecked = 0
            for r in robots:
                check_monitors(r, sim)
    return LoopResult(
        min_sep, closest, t_closest, {"t": np.array(sep_t), "min_distance": np.array(sep_d)}, physics_steps
    )


def _control(
    r: FleetBody,
    i: int,
    t: float,
    gates: _Gates,
    progress: list[float],
    delays: Sequence[Delay],
    brake: float,
    stop_margin: float,
    robot: RobotParams,
) -> None:
    """One controller tick of robot ``r``: pursuit, then the gate and any delay cap the speed."""
    r.held = False
    if r.reached or r.stopped:
        r.target_left = r.target_right = 0.0
        return
    hold = any(d.robot == r.name and d.t <= t < d.t + d.duration for d in delays)
    pursue(r, t, lambda: gates.gate(i, t, progress), hold, brake, stop_margin, robot)


def pursue(
    r: FleetBody,
    t: float,
    gate: Callable[[], float],
    hold: bool,
    brake: float,
    stop_margin: float,
    robot: RobotParams,
    goal_event: bool = True,
) -> bool:
    """One pursuit tick of ``r`` along its path at time ``t`` (s): the speed is capped so as to stop
    ``stop_margin`` (u) short of the arc length ``gate()`` (u along its path; inf: no gate) at
    ``brake`` (u/s^2), and is 0 while ``hold``. Sets the wheel targets and ``r.held`` (stopped by the
    gate or the hold, not by its own command); returns True when the robot has arrived (then
    ``r.reached``, ``r.t_end`` and, with ``goal_event``, a ``goal`` event)."""
    b = r.body
    vel = b.velocity
    v_fwd = vel.x * math.cos(b.angle) + vel.y * math.sin(b.angle)
    cmd = r.controller.command(Pose(b.position.x, b.position.y, b.angle), v_fwd, t)
    r.progress = cmd.progress
    if cmd.done:
        r.reached, r.t_end = True, t
        r.target_left = r.target_right = 0.0
        if goal_event:
            end = r.path.end
            r.event(t, "goal", {"distance_to_end": math.hypot(b.position.x - end[0], b.position.y - end[1])})
        return True
    v = cmd.v
    limit = gate()
    if math.isfinite(limit):
        room = limit - stop_margin - cmd.progress
        v = min(v, math.sqrt(2.0 * brake * room) if room > 0 else 0.0)
    # held: stopped by a gate or a delay (not by the controller's own command, which may change)
    r.held = v == 0.0 and cmd.v > 0
    if hold:
        v, r.held = 0.0, True
    omega = cmd.omega * (v / cmd.v) if cmd.v > 0 else 0.0
    r.target_left, r.target_right = wheel_speeds(v, omega, robot.track_width, robot.wheel_max_speed)
    return False


def check_monitors(r: FleetBody, sim: SimParams) -> None:
    """Run ``r``'s monitors over its logged batch: :func:`sim.run.check_batch`,
    the single robot's, so a fleet robot stops for the same findings (a
    rollover, a tracking fault, a non-finite or exploding state) at the same
    step, and keeps its events up to that step. A robot already stopped is
    not judged again (its run has ended, as a single robot's does)."""
    if r.stopped:
        r.batch = []
    if not r.batch:
        return
    a = np.array(r.batch)
    r.batch = []
    raw = {key: a[:, j] for j, key in enumerate(_BATCH_KEYS)}
    found = check_batch(raw, r.rollover, r.clearance, r.tracking, sim)
    for e in found.events:
        r.events.append(Event(e.t, e.kind, e.position, {"robot": r.name, **e.details}))
    rows = found.rows
    if np.isfinite(rows["clearance"]).any():
        r.min_clearance = min(r.min_clearance, float(np.nanmin(rows["clearance"])))
    if np.isfinite(rows["cross_track_error"]).any():
        r.max_track = max(r.max_track, float(np.nanmax(rows["cross_track_error"])))
    if found.stop is not None and not r.reached:
        reason, detail, t_stop = found.stop
        r.stopped, r.t_end = True, t_stop
        r.target_left = r.target_right = 0.0
        r.event(t_stop, "fault", {"reason": reason, "detail": f"{r.name}: {detail}"})
