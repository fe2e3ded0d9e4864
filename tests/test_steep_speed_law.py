"""A steep speed law (issue 22, item 7): the time objective stays finite, warns of nothing,
and is never slower than a brute-force one-arc witness.

With ``turn_a`` in the hundreds an arc is slow (v ~ e^-690 u/s at radius 10 for
turn_a = 700) except beyond a large radius, where it is as fast as a straight.
The witness: every one-arc path O -> circle -> A round either corner of the
box that passes that corner at exactly the clearance (radius 10-160 u, the
centre's direction every 1 degree), timed in closed form through the log of
the pace and checked by the independent checker; the best valid one.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from arcpath.planner.checker import check_path
from arcpath.planner.geometry import Arc, Line, Path
from arcpath.planner.plan import Planner
from arcpath.planner.profile import drive_time
from arcpath.planner.refine import Refiner
from arcpath.planner.scene import PolygonObstacle, Scene
from arcpath.planner.speed import SpeedLaw, path_time

START, GOAL = (0.0, 0.0), (300.0, 300.0)
BOX = ((80.0, 60.0), (230.0, 60.0), (230.0, 210.0), (80.0, 210.0))


def _floor(turn_a: float, turn_b: float) -> Scene:
    return Scene(
        "steep",
        (0.0, 0.0, 800.0, 800.0),
        10.0,
        10.0,
        speed=SpeedLaw(5.0, turn_a, turn_b),
        points=(("O", START), ("A", GOAL)),
        obstacles=(PolygonObstacle("sq", BOX),),
    )


def _arcs(corner, orient: float, d: float):
    """Every grid circle through the clearance circle of ``corner``: centres (n, 2),
    radii (n,), and the one-arc path's tangent angles at the circle (n,), (n,)
    and its lines' total length (n,); NaN where START or GOAL is inside the circle."""
    r, psi = np.meshgrid(np.arange(10.0, 160.0, 0.5), np.radians(np.arange(360.0)), indexing="ij")
    r, psi = r.ravel(), psi.ravel()
    c = np.stack([corner[0] + (r - d) * np.cos(psi), corner[1] + (r - d) * np.sin(psi)], axis=1)

    def touch(p, side):
        # the tangent from p touches where the radius is turned +-acos(r / |p - c|) from c -> p
        dx, dy = p[0] - c[:, 0], p[1] - c[:, 1]
        dist = np.hypot(dx, dy)
        with np.errstate(invalid="ignore"):
            ang = np.arctan2(dy, dx) + side * np.arccos(r / dist)
            length = np.sqrt(dist * dist - r * r)
        return np.where(dist > r, ang, np.nan), length

    a1, l1 = touch(START, orient)  # arriving from START, driving in orient
    a2, l2 = touch(GOAL, -orient)  # leaving for GOAL: GOAL's tangent driven backwards
    return c, r, a1, a2, l1 + l2


def witness(scene: Scene) -> tuple[float, Path]:
    """The best valid one-arc path of the grid: (log time, path)."""
    law, d = scene.speed, scene.clearance
    parts = []
    for orient, corner in ((-1.0, BOX[3]), (1.0, BOX[1])):
        c, r, a1, a2, lines = _arcs(corner, orient, d)
        sweep = np.mod((a2 - a1) if orient > 0 else (a1 - a2), 2 * math.pi)
        with np.errstate(invalid="ignore", divide="ignore"):
            # log of the pace (1 + e^(a - b r^2)) / v0, which no float could hold for turn_a = 1000
            log_arc = np.log(r * sweep) + np.logaddexp(0.0, law.turn_a - law.turn_b * r * r) - math.log(law.straight)
            log_t = np.logaddexp(log_arc, np.log(lines / law.straight))
        ok = np.isfinite(log_t)
        parts.append((np.where(ok, log_t, np.inf), orient, c, r, a1, sweep))
    order = sorted(
        ((float(part[0][k]), j, int(k)) for j, part in enumerate(parts) for k in np.argsort(part[0])[:4000]),
    )
    for log_t, j, k in order:
        _, orient, c, r, a1, sweep = parts[j]
        centre, rad = (float(c[k, 0]), float(c[k, 1])), float(r[k])
        p1 = (centre[0] + rad * math.cos(a1[k]), centre[1] + rad * math.sin(a1[k]))
        arc = Arc(centre, rad, float(a1[k]), float(orient * sweep[k]))
        path = Path((Line(START, p1), arc, Line(arc.end, GOAL)))
        if math.isfinite(log_t) and check_path(path, scene, [START, GOAL]).ok:
            return log_t, path
    raise AssertionError("no valid one-arc witness")


CASES = [(a, 0.1) for a in (10.0, 40.0, 70.0, 80.0, 200.0, 700.0, 1000.0)] + [
    (700.0, 0.03),
    (1000.0, 10.0),
    (10.0, 10.0),
    (300.0, 0.02),
    (10.0, 0.001),  # gentle: the arc's time falls with its radius only beyond a local minimum at r = 10
    (1000.0, 0.005),  # no turn on this floor is faster than e^800 s: finite (the pace's cap), no warning
]


@pytest.mark.parametrize(("turn_a", "turn_b"), CASES)
def test_the_time_objective_beats_the_one_arc_witness_and_never_overflows(turn_a, turn_b):
    scene = _floor(turn_a, turn_b)
    log_w, _ = witness(scene)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an overflow warning anywhere fails the test
        plan = Planner(scene).plan([START, GOAL], labels=("O", "A"), objective="time")
        drive = drive_time(plan.path, scene.speed, scene.robot)
    assert check_path(plan.path, scene, [START, GOAL]).ok
    assert math.isfinite(plan.time) and math.isfinite(drive) and plan.time <= drive * (1.0 + 1e-12)
    assert plan.time == pytest.approx(path_time(plan.path, scene.speed), rel=1e-9)
    # never slower than the witness (1e-6 relative: the grid is 0.5 u by 1 degree)
    assert math.log(plan.time) <= log_w + 1e-6, (plan.time, math.exp(log_w))


def test_the_issue_floor_is_driven_round_a_wide_arc_in_about_95_s():
    scene = _floor(700.0, 0.1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        plan = Planner(scene).plan([START, GOAL], labels=("O", "A"), objective="time")
    arcs = [s for s in plan.path.segments if isinstance(s, Arc)]
    assert plan.time < 94.72 and arcs and min(a.radius for a in arcs) > 84.0  # was 6.6e286 s on r = 20.2


def test_the_log_cost_and_its_gradient_agree_with_the_linear_ones_where_both_are_finite():
    # the seed law on the same floor: log_value_and_grad is log(cost) and grad(cost) / cost
    from arcpath.planner.refine import Stop
    from arcpath.planner.search import CostModel

    scene = _floor(40.0, 0.1)
    planner = Planner(scene)
    graph = planner.graph
    corner = next(c for c in graph.circles if c.anchor is not None and math.dist(c.anchor, BOX[3]) < 1e-9)
    stops = [
        Stop(type(corner)(START, 0.0, "point", -1, START), 1.0, point=True),
        Stop(corner, -1.0),
        Stop(type(corner)(GOAL, 0.0, "point", -1, GOAL), 1.0, point=True),
    ]
    ref = Refiner(stops, scene, CostModel.for_scene(scene, "time"), 40.0)
    rng = np.random.default_rng(7)
    x0, _ = ref.x0()
    for _ in range(20):
        x = x0 + np.array([rng.uniform(0.0, 30.0), rng.uniform(-0.3, 0.3)])
        f, g = ref.value_and_grad(x)
        lf, lg = ref.log_value_and_grad(x)
        assert lf == pytest.approx(math.log(f), rel=1e-12)
        assert lg == pytest.approx(g / f, rel=1e-9, abs=1e-15)
