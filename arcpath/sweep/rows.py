"""One case, one row: run a case and tabulate the rows of many."""

from __future__ import annotations

import dataclasses
import json
import math
import time as _time
import traceback
from collections.abc import Mapping, Sequence
from typing import Any

from arcpath.planner.errors import ArcpathError, UnsupportedError
from arcpath.planner.robot import RobotParams
from arcpath.planner.scene import Scene
from arcpath.planner.scene_io import resolve_route
from arcpath.session import json_safe, run_task

from .cases import Case, build_scene

__all__ = ["ROW_FIELDS", "case_robot", "online_figures", "results_table", "run_case", "summarize"]

#: The keys of every row :func:`run_case` returns, in table order.
ROW_FIELDS = (
    "case",
    "status",
    "scene",
    "route",
    "objective",
    "params",
    "planned_length",
    "planned_time",
    "drive_time",
    "sim_time",
    "reached_goal",
    "clean",
    "collisions",
    "rollovers",
    "overspeeds",
    "clearance_violations",
    "min_clearance",
    "max_tracking_error",
    "end_reason",
    "end_detail",
    "online",
    "error_type",
    "error",
    "traceback",
    "wall_time",
)

#: The row fields that are the run's own figures, as :meth:`SimResult.summary` names them.
_RUN_FIGURES = (
    "reached_goal",
    "collisions",
    "rollovers",
    "overspeeds",
    "clearance_violations",
    "min_clearance",
    "max_tracking_error",
    "end_reason",
    "end_detail",
)


def case_robot(case: Case, scene: Scene) -> RobotParams:
    """The robot a case drives: the scene's ``[robot]`` with the case's
    ``[case.robot]`` fields over it (a new radius or mass without a moment
    gets the disc's moment again)."""
    overrides = dict(case.robot)
    if not overrides:
        return scene.robot
    if "moment" not in overrides and {"mass", "radius"} & overrides.keys():
        overrides["moment"] = None
    return dataclasses.replace(scene.robot, **overrides)


def _with_walkers(scene: Scene, case: Case, points) -> Scene:
    """The case's scene with its random walkers (:func:`sim.walkers.walker_scene`),
    kept clear of the route's points; a floor too crowded for them is an input error."""
    from arcpath.sim.walkers import walker_scene

    assert case.walker_params is not None
    try:
        return walker_scene(scene, case.walker_params, points)
    except ValueError as err:
        raise UnsupportedError(str(err)) from None


def online_figures(result: Any) -> dict[str, Any] | None:
    """A run's figures on a changing floor (:class:`~sim.types.OnlineStats`) plus ``replans``
    (new paths), ``replan_ms`` (each planning's wall-clock ms, in order, those that found no
    path too) and ``blocked``; None for a run
    without a sensor, movers or appearing obstacles."""
    if result.online is None:
        return None
    out = result.online.as_dict()
    out["replans"] = sum(1 for r in result.replans if r.path is not None)
    out["replan_ms"] = [float(r.ms) for r in result.replans]
    out["blocked"] = bool(getattr(result.online, "blocked", False))
    return out


def run_case(case: Case) -> dict[str, Any]:
    """Run one case: build its scene, plan and simulate (no recording); one JSON-ready row.

    The row has the keys :data:`ROW_FIELDS`; ``status`` is ``"ok"`` (the case
    ran; ``clean`` says whether the run was clean), ``"error"`` (an
    :class:`~planner.errors.ArcpathError`: ``error_type`` and ``error`` say
    which) or ``"crash"`` (any other exception, a bug: ``traceback`` too).
    Figures that do not apply are None, so are non-finite ones (e.g. the
    least clearance on a floor with no obstacles). ``wall_time`` (s) is the
    only field that differs between two runs of the same case.
    """
    wall0 = _time.perf_counter()
    row: dict[str, Any] = dict.fromkeys(ROW_FIELDS)
    row.update(
        case=case.id,
        status="ok",
        scene=case.scene_label,
        route=list(case.route),
        objective=case.objective,
        params=case.params,
    )
    try:
        scene = build_scene(case)
        scene = scene.with_changes(robot=case_robot(case, scene))  # plan and drive for the case's robot
        row["scene"] = scene.name
        labels, points = resolve_route(scene, case.route)
        if case.walker_params is not None:
            scene = _with_walkers(scene, case, points)
        task = run_task(
            scene,
            labels,
            points,
            case.objective,
            rrd_path=None,
            sim_params=case.sim_params,
            disturbance=case.disturb_params,
            pursuit=case.pursuit_params,
        )
    except ArcpathError as err:
        row.update(status="error", error_type=type(err).__name__, error=str(err))
    except Exception as err:
        row.update(
            status="crash",
            error_type=type(err).__name__,
            error=" ".join(str(err).split()),
            traceback=traceback.format_exc(),
        )
    else:
        figures = task.sim.summary()
        row.update({key: figures[key] for key in _RUN_FIGURES})
        row.update(
            planned_length=task.plan.length,
            planned_time=task.plan.time,
            drive_time=task.plan.drive_time,
            sim_time=task.sim.time,
            clean=task.sim.clean,
            online=online_figures(task.sim),
        )
    row["wall_time"] = _time.perf_counter() - wall0
    return json_safe(row)


# ----------------------------------------------------------------------------
# Reporting
# ----------------------------------------------------------------------------


def summarize(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Counts of the rows: ``cases``, ``clean``, ``not_clean`` (ran, not clean), ``errors``,
    ``crashes``, and ``case_wall_time`` (s, the sum over the cases)."""
    ok = [r for r in rows if r["status"] == "ok"]
    return {
        "cases": len(rows),
        "clean": sum(1 for r in ok if r["clean"]),
        "not_clean": sum(1 for r in ok if not r["clean"]),
        "errors": sum(1 for r in rows if r["status"] == "error"),
        "crashes": sum(1 for r in rows if r["status"] == "crash"),
        "case_wall_time": math.fsum(r["wall_time"] or 0.0 for r in rows),
    }


def _cell(value: Any, digits: int = 4) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    if isinstance(value, Mapping):  # the overrides, exactly as given
        return ", ".join(f"{k}={json.dumps(v)}" for k, v in value.items())
    if isinstance(value, list):
        return " -> ".join(str(v) for v in value)
    return str(value).replace("|", "\\|").replace("\n", " ")


_TABLE = (
    ("case", "case", 4),
    ("scene", "scene", 4),
    ("route", "route", 4),
    ("objective", "objective", 4),
    ("params", "params", 4),
    ("status", "status", 4),
    ("planned_length", "planned length (u)", 4),
    ("planned_time", "planned time (s)", 3),
    ("drive_time", "drive time (s)", 3),
    ("sim_time", "sim time (s)", 3),
    ("clean", "clean", 4),
    ("collisions", "collisions", 4),
    ("rollovers", "rollovers", 4),
    ("overspeeds", "overspeeds", 4),
    ("clearance_violations", "clearance violations", 4),
    ("min_clearance", "min clearance (u)", 3),
    ("max_tracking_error", "max tracking error (u)", 4),
    ("end_reason", "end", 4),
    ("wall_time", "wall time (s)", 2),
    ("error", "error", 4),
)


def results_table(rows: Sequence[Mapping[str, Any]]) -> str:
    """The rows as a Markdown table (one line per case, in order)."""
    lines = [
        "| " + " | ".join(title for _, title, _ in _TABLE) + " |",
        "|" + "|".join("---" for _ in _TABLE) + "|",
    ]
    for row in rows:
        lines.append("| " + " | ".join(_cell(row.get(key), digits) for key, _, digits in _TABLE) + " |")
    return "\n".join(lines) + "\n"
