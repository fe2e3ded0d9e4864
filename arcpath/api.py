"""The library's front door: load a scene, plan a route, simulate the plan.

These are the functions ``import arcpath`` exposes; the CLI and the tests call
them too. Units: lengths in u, times in s, speeds in u/s, angles in rad.

>>> import arcpath
>>> scene = arcpath.load_scene()               # the bundled seed scene
>>> plan = arcpath.plan(scene, ["O", "B"])
>>> round(plan.length, 4)
853.7001
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

from arcpath.planner.errors import RouteError
from arcpath.planner.plan import Planner, PlanResult
from arcpath.planner.scene import Scene
from arcpath.planner.scene_io import check_route_point, resolve_point
from arcpath.planner.scene_io import load_scene as _load_scene_file
from arcpath.scenes import bundled_scene_names, bundled_scene_path

if TYPE_CHECKING:  # the simulation (pymunk) loads on the first simulate(), not for planning
    from arcpath.controllers.params import PursuitParams
    from arcpath.fleet import FleetRun
    from arcpath.planner.aco import AcoParams
    from arcpath.planner.fleet import FleetParams, FleetPlan
    from arcpath.planner.fleet_io import Fleet
    from arcpath.session import TaskResult
    from arcpath.sim.params import RobotParams, SimParams

__all__ = ["RoutePoint", "load_scene", "plan", "plan_fleet", "resolve_points", "simulate", "simulate_fleet"]

#: A route point: a point name from the scene, ``"x,y"``, or an ``(x, y)`` pair (u).
RoutePoint = str | tuple[float, float]


def load_scene(source: str | os.PathLike | None = None) -> Scene:
    """Read a scene: a TOML file's path, a bundled scene's name, or None.

    Parameters
    ----------
    source : path of a scene file; or the name of a bundled scene (e.g.
        ``"cumcm2012"``, see :func:`arcpath.scenes.bundled_scene_names`);
        or None for the bundled seed scene

    Raises
    ------
    SceneError : the file is missing, unreadable or invalid (exit code 2); the
        message names the file, the field and the value
    """
    if source is None:
        return _load_scene_file(bundled_scene_path())
    text = os.fspath(source)
    if not os.path.exists(text) and text in bundled_scene_names():
        return _load_scene_file(bundled_scene_path(text))
    return _load_scene_file(text)


def resolve_points(scene: Scene, route: Sequence[RoutePoint]) -> tuple[list[str], list[tuple[float, float]]]:
    """Labels and coordinates (u) of ``route``'s points, each checked against the scene.

    Raises
    ------
    RouteError : an unknown name, malformed coordinates, or a point inside an
        obstacle's clearance or outside the bounds (exit code 2)
    """
    labels: list[str] = []
    points: list[tuple[float, float]] = []
    for item in route:
        if isinstance(item, str):
            label, point = resolve_point(scene, item)
        else:
            try:
                x, y = (float(v) for v in item)
            except (TypeError, ValueError):
                raise RouteError(f"malformed point {item!r}: expected a name, 'x,y' or an (x, y) pair") from None
            label, point = f"{x:g},{y:g}", (x, y)
        check_route_point(scene, label, point)
        labels.append(label)
        points.append(point)
    return labels, points


def plan(
    scene: Scene,
    route: Sequence[RoutePoint],
    *,
    objective: str = "length",
    method: str = "exact",
    aco_params: AcoParams | None = None,
    planner: Planner | None = None,
    start_heading: float | None = None,
) -> PlanResult:
    """The best checked line–arc path through ``route``'s points, in order.

    Parameters
    ----------
    scene : the floor (:func:`load_scene`)
    route : at least two points, start first: names from the scene, ``"x,y"``
        strings or ``(x, y)`` pairs (u)
    objective : ``"length"`` (shortest, u) or ``"time"`` (fastest at the
        scene's speed law, s)
    method : ``"exact"`` (the exact search) or ``"aco"`` (the paper's ant colony
        on the same graph; ``aco_params`` tunes it)
    planner : a :class:`~arcpath.planner.plan.Planner` for ``scene`` to reuse
        its tangent graphs across many queries
    start_heading : radians, counter-clockwise from +x (None: any): plan from
        a pose, leaving the start along this heading on a turning circle
        tangent to it (either side, radius >= min_turn_radius), then the usual
        line-arc path (:mod:`arcpath.planner.pose`); ``.start_heading`` of the
        result. Exact method only.

    Returns
    -------
    PlanResult : ``.length`` (u), ``.time`` (s), ``.segments`` (lines and arcs),
        ``.path``, ``.to_json()``

    Raises
    ------
    RouteError, UnsupportedError : bad points or options, a start heading not
        finite (exit code 2)
    NoPathError : no collision-free path, or none from the start heading (exit code 3)
    PathCheckError : the independent checker rejected the path, a bug (exit code 1)
    """
    labels, points = resolve_points(scene, route)
    if planner is None:
        planner = Planner(scene)
    elif planner.scene is not scene:
        raise ValueError("plan: the planner was made for another scene")
    return planner.plan(
        points, labels=labels, objective=objective, method=method, aco_params=aco_params, start_heading=start_heading
    )


def simulate(
    plan: PlanResult,
    *,
    rrd: str | os.PathLike | None = None,
    robot: RobotParams | None = None,
    sim: SimParams | None = None,
    pursuit: PursuitParams | None = None,
    progress: Callable[[float], None] | None = None,
) -> TaskResult:
    """Drive ``plan`` with the pure-pursuit controller on a pymunk robot.

    Parameters
    ----------
    plan : from :func:`plan`
    rrd : where to write a Rerun recording of the run, or None for none
    robot, sim, pursuit : the robot body, the simulation and the controller
        (defaults: the scene's ``[robot]``, :class:`SimParams`, :class:`PursuitParams`)
    progress : optional ``callable(fraction)``, 0..1 of the path driven

    Returns
    -------
    TaskResult : ``.reached_goal``, ``.collisions``, ``.rollovers``,
        ``.min_clearance`` (u), ``.time`` (s), ``.clean``, ``.sim`` (every
        figure and the trace), ``.recording`` (the ``.rrd`` path or None)

    Raises
    ------
    RecordingPathError : ``rrd`` cannot be written (exit code 2)
    """
    from arcpath.controllers.params import PursuitParams
    from arcpath.session import simulate_plan
    from arcpath.sim.params import SimParams

    return simulate_plan(
        plan,
        rrd_path=rrd,
        progress=progress,
        sim_params=sim if sim is not None else SimParams(),
        robot=robot,
        pursuit=pursuit if pursuit is not None else PursuitParams(),
    )


def plan_fleet(fleet: str | os.PathLike | Fleet, *, params: FleetParams | None = None) -> FleetPlan:
    """Conflict-free trajectories for every robot of a fleet file (see ``docs/fleet.md``).

    Parameters
    ----------
    fleet : a fleet file's path, or a :class:`~arcpath.planner.fleet_io.Fleet`
        from :func:`arcpath.planner.fleet_io.load_fleet`
    params : :class:`~arcpath.planner.fleet.FleetParams` (time grid, stops, alternatives, restarts)

    Returns
    -------
    FleetPlan : ``.trajectories`` (path, legs, waits), ``.makespan``,
        ``.lower_bound`` (s), ``.sum_of_times``, ``.wall_time``

    Raises
    ------
    FleetError, SceneError : a bad fleet or scene file (exit code 2), a separation
        not above the robots' diameter among them
    NoPathError : a robot has no path even alone; the message names it (exit code 3)
    FleetNoPlanError : no conflict-free plan found; ``.robots`` names them (exit code 3)
    """
    from arcpath.fleet import plan_fleet_file

    return plan_fleet_file(fleet, params)


def simulate_fleet(
    plan: FleetPlan,
    *,
    delays: Sequence[tuple[str, float, float]] = (),
    rule: str = "dependencies",
    rrd: str | os.PathLike | None = None,
    robot: RobotParams | None = None,
    sim: SimParams | None = None,
    pursuit: PursuitParams | None = None,
) -> FleetRun:
    """Drive every robot of ``plan`` in one pymunk world, keeping the plan's order.

    Parameters
    ----------
    plan : from :func:`plan_fleet`
    delays : ``(name, t, d)``: hold robot ``name`` still for ``d`` s from ``t`` s
    rule : ``"dependencies"`` (a robot enters a shared stretch only after the
        robot planned ahead of it has left) or ``"schedule"`` (the plan's clock only)
    rrd : where to write one Rerun recording of all robots, or None

    Returns
    -------
    FleetRun : ``.sim`` (per-robot results, ``robot_contacts``,
        ``min_separation`` u with ``closest_pair`` and ``t_min_separation`` s,
        ``separation_broken``, ``makespan`` s), ``.recording``, ``.failure_reason()``
    """
    from arcpath.fleet import run_fleet
    from arcpath.sim.fleet import Delay

    return run_fleet(
        plan, delays=[Delay(*d) for d in delays], rule=rule, rrd=rrd, robot=robot, sim=sim, pursuit=pursuit
    )
