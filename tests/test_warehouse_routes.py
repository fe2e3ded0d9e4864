"""Time plans on generated warehouse floors pass the planner's own checker.

At clearance 5 and turning radius 5 (``arcpath scene warehouse --rows 3 --cols 5
--clearance 5 --min-turn-radius 5``) the time refinement wraps the 10 u end of a rack
on its two corners' circles and widens both until they touch from inside (the optimum
is one arc round both corners; radii 13.13 and 13.03 u, centres 0.097 u apart). Their
tangent there has length 0 and a discriminant of round-off size below 0, which the
tangent construction accepted (up to 1e-7 * max(|d|^2, 1)) but with a normal of length
|d| / |k|, not 1: the tangent point was r (1 - |d| / |k|) off both circles, and the
arcs ending on the circles missed the tangent by 1e-5 u, 10 times the join tolerance,
so ``plan`` raised "the planned path failed the checker" (dock9 -> rack6-north ->
station4, dock8 -> rack5-north -> station1). Now touching circles are those reaching
into each other by at most TOUCH_TOL, and their tangent's one point lies between
them, at most that reach off either.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from arcpath.planner.checker import check_path
from arcpath.planner.plan import Planner
from arcpath.planner.refine import tangent_scalar
from arcpath.planner.tangents import tangent_segments
from arcpath.planner.tolerances import JOIN_TOL, OPTIMUM_MATCH_RTOL, TOUCH_TOL
from arcpath.planner.warehouse import WarehouseParams, warehouse_scene

from .manoeuvres import Floor, turned


def _floor(clearance: float) -> Planner:
    return Planner(warehouse_scene(WarehouseParams(rows=3, cols=5, clearance=clearance, min_turn_radius=clearance)))


def _touching_pairs(seed: int, count: int):
    """Seeded oriented circle pairs (centre u, radius u, orientation) where one reaches
    into the other by -2 to +2 TOUCH_TOL (negative: a gap), from inside (same
    orientation, |d| ~ |r1 - r2|) or outside (opposite, |d| ~ r1 + r2), centres 1e-3 to
    100 u apart, radii 0 (a point) to 60 u, at coordinates up to 1e3 u."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        s1 = float(rng.choice([-1.0, 1.0]))
        s2 = s1 if rng.random() < 0.6 else -s1
        dist = float(10 ** rng.uniform(-3.0, 2.0))
        k_abs = dist + float(rng.uniform(-2.0, 2.0)) * TOUCH_TOL
        r1 = 0.0 if rng.random() < 0.1 else float(rng.uniform(3.0, 60.0))
        r2 = r1 + k_abs if s2 == s1 else k_abs - r1
        if r2 < 0.0:
            continue
        if s2 == s1 and rng.random() < 0.5:  # the larger circle first or second
            r1, r2 = r2, r1
        c1 = (float(rng.uniform(-1e3, 1e3)), float(rng.uniform(-1e3, 1e3)))
        a = float(rng.uniform(0.0, 2 * math.pi))
        yield c1, r1, s1, (c1[0] + dist * math.cos(a), c1[1] + dist * math.sin(a)), r2, s2


def test_touching_circles_have_tangent_points_on_them() -> None:
    """Seeded sweep over circles touching to within 2 TOUCH_TOL (from inside and
    outside, and points on circles): every pair reaching in by at most TOUCH_TOL has a
    tangent; where one is given (scalar and vectorised forms alike) its points lie on
    their circles to round-off or, touching, its one point lies at most the reach,
    shared by the radii, off either circle, so the arcs ending there meet it within
    JOIN_TOL."""
    given = touching = 0
    for c1, r1, s1, c2, r2, s2 in _touching_pairs(seed=22, count=4000):
        reach = abs(s2 * r2 - s1 * r1) - math.dist(c1, c2)
        t = tangent_scalar(c1, r1, s1, c2, r2, s2)
        p1v, p2v, lv = tangent_segments(
            np.array([c1]), np.array([r1]), np.array([s1]), np.array([c2]), np.array([r2]), np.array([s2])
        )
        case = (c1, r1, s1, c2, r2, s2, reach)
        if reach <= 0.99 * TOUCH_TOL:
            assert t is not None, case
        assert (t is None) == bool(np.isnan(lv[0])), case
        if t is None:
            continue
        given += 1
        touching += reach > 0
        share = max(reach, 0.0) * max(r1, r2) / (r1 + r2) + 1e-9
        for p1, p2, length in (t, (tuple(p1v[0]), tuple(p2v[0]), float(lv[0]))):
            off1 = abs(math.dist(c1, p1) - r1)
            off2 = abs(math.dist(c2, p2) - r2)
            assert off1 <= share and off2 <= share, (case, off1, off2)
            assert max(off1, off2) <= JOIN_TOL, (case, off1, off2)
            assert abs(math.dist(p1, p2) - length) <= 1e-9, (case, math.dist(p1, p2), length)
    assert given > 1500 and touching > 500, (given, touching)


#: (clearance and turning radius, route): the routes the bug report found failing.
FAILING_ROUTES = [
    (5.0, ("dock9", "rack6-north", "station4")),
    (5.0, ("dock8", "rack5-north", "station1")),
]


@pytest.mark.parametrize(("clearance", "route"), FAILING_ROUTES)
def test_reported_routes_plan_and_pass_the_checker(clearance: float, route: tuple[str, ...]) -> None:
    planner = _floor(clearance)
    points = dict(planner.scene.points)
    result = planner.plan([points[n] for n in route], labels=route, objective="time")  # verifies
    report = check_path(result.path, planner.scene, result.points)
    assert report.ok, report.findings
    assert report.min_clearance >= clearance - 1e-6


#: Legs per floor in the sweep (each is planned twice: as is and turned by 90 degrees);
#: at 0.03 to 0.3 s a leg, the sweep takes a few seconds.
SWEEP_LEGS = 12


@pytest.mark.parametrize("clearance", [3.0, 5.0, 10.0])
def test_seeded_legs_plan_checked_and_agree_when_turned(clearance: float) -> None:
    """Seeded legs between the floor's named points (docks, pick faces, stations), time
    objective: every one plans, passes the checker, and takes the same time (to
    OPTIMUM_MATCH_RTOL) as the same leg on the floor turned by 90 degrees (the witness:
    the planner's answer cannot depend on the frame)."""
    planner = _floor(clearance)
    scene = planner.scene
    names = sorted(n for n, _ in scene.points)
    points = dict(scene.points)
    rng = np.random.default_rng(int(clearance))
    legs = [tuple(str(n) for n in rng.choice(names, 2, replace=False)) for _ in range(SWEEP_LEGS)]
    floor = turned(Floor(scene, ()), math.pi / 2)
    turned_planner = Planner(floor.scene)
    turned_points = dict(floor.scene.points)
    for leg in legs:
        result = planner.plan([points[n] for n in leg], labels=leg, objective="time")
        assert check_path(result.path, scene, result.points).ok
        witness = turned_planner.plan([turned_points[n] for n in leg], labels=leg, objective="time")
        assert result.time == pytest.approx(witness.time, rel=OPTIMUM_MATCH_RTOL), leg


#: Routes through a pick face per floor in the sweep: 1 to 8 s each.
SWEEP_ROUTES = 2


@pytest.mark.parametrize("clearance", [3.0, 5.0, 10.0])
def test_seeded_dock_face_station_routes_plan_checked(clearance: float) -> None:
    """Seeded routes dock -> pick face -> station (the bug report's kind), time
    objective: every one plans and passes the checker."""
    planner = _floor(clearance)
    scene = planner.scene
    points = dict(scene.points)
    rng = np.random.default_rng(100 + int(clearance))
    groups = [sorted(n for n in points if n.startswith(prefix)) for prefix in ("dock", "rack", "station")]
    for _ in range(SWEEP_ROUTES):
        route = tuple(str(rng.choice(group)) for group in groups)
        result = planner.plan([points[n] for n in route], labels=route, objective="time")
        assert check_path(result.path, scene, result.points).ok, route
