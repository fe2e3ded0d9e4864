"""arcpath: exact line–arc paths for mobile robots, driven in physics and recorded.

Use it from Python::

    import arcpath
    scene = arcpath.load_scene()                  # the bundled seed scene; or a path or a bundled name
    plan = arcpath.plan(scene, ["O", "B"])        # objective="length" | "time", method="exact" | "aco"
    plan.length, plan.time, plan.segments         # u, s, lines and arcs
    run = arcpath.simulate(plan, rrd=None)        # or rrd="run.rrd"
    run.reached_goal, run.collisions, run.rollovers, run.min_clearance

The pipeline's packages: :mod:`arcpath.scenes` (bundled floors),
:mod:`arcpath.planner` (scenes, geometry, the exact planner, the checker),
:mod:`arcpath.controllers` (pure pursuit and speed laws),
:mod:`arcpath.sim` (pymunk world, monitors, Rerun recording); the functions
below and the CLI (``arcpath``) sit on top. Units: u, s, u/s, rad.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

#: Where each public name lives. ``import arcpath`` loads none of them, so a
#: command that only plans never pays for pymunk, Rerun or SciPy; a name's
#: module is imported on first use.
_EXPORTS = {
    "arcpath.api": ("RoutePoint", "load_scene", "plan", "plan_fleet", "resolve_points", "simulate", "simulate_fleet"),
    "arcpath.planner.fleet": ("FleetNoPlanError", "FleetParams", "FleetPlan"),
    "arcpath.planner.fleet_io": ("FleetError",),
    "arcpath.controllers.params": ("PursuitParams",),
    "arcpath.planner.aco": ("AcoParams",),
    "arcpath.planner.errors": (
        "ArcpathError",
        "InputFileError",
        "NoPathError",
        "PathCheckError",
        "RouteError",
        "SceneError",
        "UnsupportedError",
    ),
    "arcpath.planner.geometry": ("Arc", "Line", "Path"),
    "arcpath.planner.plan": ("PlanResult", "Planner"),
    "arcpath.planner.scene": ("CircleObstacle", "PolygonObstacle", "Scene"),
    "arcpath.planner.speed": ("SpeedLaw",),
    "arcpath.session": ("RecordingPathError", "TaskResult"),
    "arcpath.sim.params": ("RobotParams", "SimParams"),
    "arcpath.sim.types": ("SimResult",),
}
_MODULE_OF = {name: module for module, names in _EXPORTS.items() for name in names}

__all__ = sorted(_MODULE_OF, key=lambda n: (not n[0].isupper(), n))

if TYPE_CHECKING:
    from arcpath.api import RoutePoint, load_scene, plan, plan_fleet, resolve_points, simulate, simulate_fleet
    from arcpath.controllers.params import PursuitParams
    from arcpath.planner.aco import AcoParams
    from arcpath.planner.errors import (
        ArcpathError,
        InputFileError,
        NoPathError,
        PathCheckError,
        RouteError,
        SceneError,
        UnsupportedError,
    )
    from arcpath.planner.fleet import FleetNoPlanError, FleetParams, FleetPlan
    from arcpath.planner.fleet_io import FleetError
    from arcpath.planner.geometry import Arc, Line, Path
    from arcpath.planner.plan import Planner, PlanResult
    from arcpath.planner.scene import CircleObstacle, PolygonObstacle, Scene
    from arcpath.planner.speed import SpeedLaw
    from arcpath.session import RecordingPathError, TaskResult
    from arcpath.sim.params import RobotParams, SimParams
    from arcpath.sim.types import SimResult


#: Modules reachable as attributes (``arcpath.vda5050.read_order``), loaded on first use.
_SUBMODULES = {"vda5050": "arcpath.interop.vda5050"}


def __getattr__(name: str) -> Any:
    if name in _SUBMODULES:
        return importlib.import_module(_SUBMODULES[name])
    module = _MODULE_OF.get(name)
    if module is None:
        raise AttributeError(f"module 'arcpath' has no attribute {name!r}")
    return getattr(importlib.import_module(module), name)


def __dir__() -> list[str]:
    return sorted([*globals(), *__all__, *_SUBMODULES])
