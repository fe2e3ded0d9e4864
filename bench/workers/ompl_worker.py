"""Plan one query with OMPL (runs inside ``bench/.venv-ompl``, never imports arcpath).

Reads one JSON object on stdin::

    {"bounds": [xmin, ymin, xmax, ymax], "clearance": 10, "turn_radius": 10,
     "polygons": [[[x, y], ...], ...], "circles": [[cx, cy, r], ...],
     "start": [x, y, heading], "goal": [x, y, heading],
     "planner": "BITstar" | "RRTstar", "budget_s": 1.0, "seed": 1,
     "resolution": 0.002}

A state is valid when it lies in the bounds and its distance to every
obstacle is at least the clearance (polygons: shapely distance; circles:
centre distance minus radius). Motions are checked by OMPL's discrete motion
validator at ``resolution`` (a fraction of the space's extent).

Prints one JSON object: status, exact, length (u, OMPL's path length in the
Dubins metric), solve_s (wall time of ``solve``), valid_checks, the least
clearance (u) of the path sampled densely, and the versions used.
"""

import json
import math
import os
import sys
import time

import numpy as np
import shapely
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

__all__ = ["main"]


def main() -> None:
    job = json.load(sys.stdin)
    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(int(job["seed"]))
    xmin, ymin, xmax, ymax = job["bounds"]
    d = float(job["clearance"])

    space = ob.DubinsStateSpace(float(job["turn_radius"]))
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(0, xmin)
    bounds.setHigh(0, xmax)
    bounds.setLow(1, ymin)
    bounds.setHigh(1, ymax)
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)

    polys = np.array([shapely.Polygon(p) for p in job["polygons"]], dtype=object)
    circles = np.array(job["circles"], dtype=float).reshape(-1, 3)
    circle_list = [tuple(c) for c in circles.tolist()]
    tree = shapely.STRtree(polys) if len(polys) else None
    checks = [0]

    def clearance_of(x: float, y: float) -> float:
        """Least distance (u) from (x, y) to any obstacle."""
        best = math.inf
        if len(polys):
            best = float(np.min(shapely.distance(polys, shapely.Point(x, y))))
        if len(circles):
            best = min(best, float(np.min(np.hypot(circles[:, 0] - x, circles[:, 1] - y) - circles[:, 2])))
        return best

    def valid(state) -> bool:
        checks[0] += 1
        x, y = state.getX(), state.getY()
        if not (xmin <= x <= xmax and ymin <= y <= ymax):
            return False
        for cx, cy, r in circle_list:
            if math.hypot(cx - x, cy - y) - r < d:
                return False
        if tree is not None:
            p = shapely.Point(x, y)
            near = tree.query(p, predicate="dwithin", distance=d)  # distance <= d: candidates only
            if len(near) and float(shapely.distance(polys[near], p).min()) < d:
                return False
        return True

    si.setStateValidityChecker(valid)
    si.setStateValidityCheckingResolution(float(job["resolution"]))
    si.setup()

    start = space.allocState()
    start.setX(job["start"][0])
    start.setY(job["start"][1])
    start.setYaw(job["start"][2])
    goal = space.allocState()
    goal.setX(job["goal"][0])
    goal.setY(job["goal"][1])
    goal.setYaw(job["goal"][2])
    pdef = ob.ProblemDefinition(si)
    pdef.setStartAndGoalStates(start, goal)
    pdef.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    planner = {"BITstar": og.BITstar, "RRTstar": og.RRTstar}[job["planner"]](si)
    planner.setProblemDefinition(pdef)
    planner.setup()

    t0 = time.perf_counter()
    status = planner.solve(float(job["budget_s"]))
    solve_s = time.perf_counter() - t0

    out = {
        "status": status.asString(),
        "exact": bool(pdef.hasExactSolution()),
        "solved": bool(pdef.hasSolution()),
        "solve_s": solve_s,
        "valid_checks": checks[0],
        "check_spacing_u": float(job["resolution"]) * space.getMaximumExtent(),
        "length": None,
        "min_clearance": None,
        "versions": _versions(),
    }
    if pdef.hasSolution():
        path = pdef.getSolutionPath()
        out["length"] = float(path.length())
        out["states"] = int(path.getStateCount())
        path.interpolate(max(2, int(path.length() / 0.1)))  # every ~0.1 u along the Dubins curves
        pts = [(s.getX(), s.getY()) for s in path.getStates()]
        out["min_clearance"] = min(clearance_of(x, y) for x, y in pts)
        if pdef.hasExactSolution():
            out["goal_gap"] = 0.0
        else:
            out["goal_gap"] = float(pdef.getSolutionDifference())
    print(json.dumps(out), flush=True)
    # The bindings report reference leaks at interpreter exit; skip that noise.
    os._exit(0)


def _versions() -> dict:
    from importlib.metadata import version

    return {name: version(name) for name in ("ompl", "numpy", "shapely")}


if __name__ == "__main__":
    main()
