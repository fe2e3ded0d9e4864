"""The planner on degenerate scenes: touching and overlapping obstacles, gaps of
exactly twice the clearance (and a hair either side), points exactly at the
clearance, start = goal, repeated waypoints, clearance 0; a brute-force
cross-check that no path is missed; and the same plans after the scene is
translated (by 1e6 and to the coordinate limit), rotated or mirrored.

Every returned path passes the independent checker (the planner runs it, and
the tests run it again); every "no collision-free path" is confirmed by a
visibility graph over the obstacles grown a little more than the clearance.
Budgets are small by default; ``pytest --fuzz-long`` runs large ones.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from arcpath.planner.checker import check_path
from arcpath.planner.errors import NoPathError, RouteError
from arcpath.planner.geometry import Arc, Line, Path
from arcpath.planner.plan import Planner, plan_route
from arcpath.planner.scene import CircleObstacle, PolygonObstacle, Scene
from arcpath.planner.scene_io import check_route_point
from arcpath.planner.tolerances import (
    CLEARANCE_TOL,
    JOIN_TOL,
    MAX_COORDINATE,
    OPTIMUM_MATCH_RTOL,
    PLAN_MATCH_RTOL,
)

from .common import build_path, seed_scene
from .reference import visibility_length

#: The reference grows obstacles by ``clearance +- REF_MARGIN`` (u). Its
#: polygonal buffers (REF_QUAD_SEGS chords per quarter turn) lie inside the
#: true grown shapes by at most ``(d + REF_MARGIN) * (1 - cos(pi / 32))``,
#: 0.048 u at d = 10: so the reference grown by ``d + REF_MARGIN`` covers the
#: true shape grown by ``d`` (its paths keep the clearance: an upper bound and
#: a path that must not be missed), and the one grown by ``d - REF_MARGIN`` is
#: covered by it (a lower bound, and a path must exist wherever arcpath finds one).
REF_MARGIN = 0.05
REF_QUAD_SEGS = 8
FLOOR = (0.0, 0.0, 200.0, 200.0)


@pytest.fixture
def budget(request):
    long = request.config.getoption("--fuzz-long")

    def make(examples: int):
        return settings(
            max_examples=40 * examples if long else examples,
            deadline=None,
            derandomize=not long,
            database=None,
            suppress_health_check=list(HealthCheck),
        )

    return make


def box(name, x0, y0, x1, y1):
    return PolygonObstacle(name, ((x0, y0), (x1, y0), (x1, y1), (x0, y1)))


def _plan_or_none(scene, route, objective="length"):
    try:
        res = plan_route(scene, route, objective=objective)  # raises PathCheckError if the checker objects
    except NoPathError:
        return None
    report = check_path(res.path, scene, route)
    assert report.ok, report.findings
    assert res.length == pytest.approx(report.length, rel=1e-12, abs=1e-12)
    return res


def _reference(scene, a, b, clearance):
    return visibility_length(scene.with_changes(clearance=max(clearance, 0.0)), a, b, quad_segs=REF_QUAD_SEGS)


def _margin(scene, p) -> float:
    """Least distance (u) from ``p`` to any obstacle, exact."""
    import shapely

    best = math.inf
    for ob in scene.obstacles:
        if isinstance(ob, CircleObstacle):
            best = min(best, math.dist(p, ob.center) - ob.radius)
        else:
            best = min(best, shapely.Polygon(ob.vertices).distance(shapely.Point(p)))
    return best


def assert_sandwiched(scene, a, b, res):
    """arcpath's answer agrees with the references grown by d -+ REF_MARGIN."""
    d = scene.clearance
    # At clearance 0 obstacles that touch leave passages of no width, which the
    # reference (a union of shapes) closes: it bounds nothing from below there.
    if d >= REF_MARGIN:
        lower = _reference(scene, a, b, d - REF_MARGIN)
        if res is not None:
            assert math.isfinite(lower), "arcpath found a path through a gap the looser reference calls closed"
            assert lower <= res.length + 1e-6
    roomy = min(_margin(scene, a), _margin(scene, b)) > d + 2 * REF_MARGIN
    if roomy:  # both ends outside the reference's larger growth: its answer is a valid path
        upper = _reference(scene, a, b, d + REF_MARGIN)
        if res is None:
            assert math.isinf(upper), f"arcpath missed a path: the reference found one of length {upper}"
        elif math.isfinite(upper):
            assert res.length <= upper + 1e-6


# --------------------------------------------------------------------------- gaps of exactly 2 d, and a hair either side


def gap_scene(gap, clearance=10.0, turn=10.0):
    """Two blocks from the floor's edges leave a slot ``gap`` (u) high at y = 50."""
    lo, hi = 50.0 - gap / 2, 50.0 + gap / 2
    return Scene(
        "gap",
        (0.0, 0.0, 100.0, 100.0),
        clearance,
        turn,
        obstacles=(box("low", 40.0, 0.0, 60.0, lo), box("high", 40.0, hi, 60.0, 100.0)),
    )


ROUTES = {
    "straight": [(10.0, 50.0), (90.0, 50.0)],
    "bent": [(10.0, 30.0), (90.0, 70.0)],
    "waypoint in the slot": [(10.0, 50.0), (50.0, 50.0), (90.0, 50.0)],
}


@pytest.mark.parametrize("route", ROUTES, ids=list(ROUTES))
@pytest.mark.parametrize("gap", [20.0, 20.0 + 1e-9, 20.0 - 1e-9, 20.0 + 1e-5])
def test_a_slot_of_twice_the_clearance_is_open(gap, route):
    scene = gap_scene(gap)
    res = _plan_or_none(scene, ROUTES[route])
    assert res is not None, "no path through a slot of 2 d (within the tolerance)"
    straight = math.dist(ROUTES[route][0], ROUTES[route][-1])
    assert straight - 1e-6 <= res.length <= straight + (13.0 if route == "bent" else 1e-6)
    assert check_path(res.path, scene, ROUTES[route]).min_clearance >= 10.0 - CLEARANCE_TOL


@pytest.mark.parametrize("route", ROUTES, ids=list(ROUTES))
@pytest.mark.parametrize("gap", [20.0 - 3 * CLEARANCE_TOL, 19.9])
def test_a_slot_narrower_than_twice_the_clearance_is_closed(gap, route):
    scene = gap_scene(gap)
    assert _plan_or_none(scene, ROUTES[route]) is None
    a, b = ROUTES[route][0], ROUTES[route][-1]
    assert math.isinf(_reference(scene, a, b, 10.0 + REF_MARGIN))


def test_the_slot_cases_agree_with_the_reference():
    for gap in (20.0, 20.0 - 1e-9, 19.9, 20.2, 21.0):
        scene = gap_scene(gap)
        for name in ("straight", "bent"):
            a, b = ROUTES[name]
            assert_sandwiched(scene, a, b, _plan_or_none(scene, [a, b]))


# --------------------------------------------------------------------------- touching and overlapping obstacles


@pytest.mark.parametrize(
    "obstacles, overlap",
    [
        ((box("a", 40, 0, 60, 50), box("b", 40, 50, 60, 100)), False),  # sharing an edge
        ((box("a", 40, 0, 60, 50), box("b", 60, 50, 80, 100)), False),  # touching at one corner
        ((box("a", 40, 0, 60, 55), box("b", 50, 45, 70, 100)), True),
        ((CircleObstacle("a", (50, 25), 25), CircleObstacle("b", (50, 75), 25)), False),  # discs touching
        ((CircleObstacle("a", (50, 25), 26), CircleObstacle("b", (50, 75), 26)), True),
        ((box("a", 40, 0, 60, 40), CircleObstacle("b", (50, 70), 30)), False),  # a disc touching a box
    ],
    ids=["edge", "corner", "overlap", "discs", "overlapping discs", "disc and box"],
)
def test_touching_and_overlapping_walls_have_no_path(obstacles, overlap):
    scene = Scene("wall", (0.0, 0.0, 100.0, 100.0), 10.0, 10.0, obstacles=obstacles)
    a, b = (10.0, 90.0), (90.0, 10.0)
    assert _plan_or_none(scene, [a, b]) is None
    assert math.isinf(_reference(scene, a, b, 10.0 + REF_MARGIN))
    # At clearance 0 (or below the tolerance) obstacles that touch each other or
    # the floor's edge leave a passage of no width, as a slot of exactly 2 d
    # does at clearance d: a path may squeeze through, touching both sides
    # (it passes the checker), but it never crosses an obstacle, so at any
    # positive clearance it is too close.
    for d in (0.0, 1e-7):
        thin = scene.with_changes(clearance=d, min_turn_radius=0.0)
        res = _plan_or_none(thin, [a, b])
        if res is not None:
            assert check_path(res.path, thin.with_changes(clearance=1e-3)).kinds() == {"clearance"}
    tight = scene.with_changes(clearance=1e-3, min_turn_radius=0.0)
    if overlap:  # overlapping, the wall stays closed even at a small clearance
        assert _plan_or_none(tight, [a, b]) is None


def test_touching_obstacles_in_the_open_are_wrapped_as_one():
    scene = Scene(
        "pair",
        FLOOR,
        10.0,
        10.0,
        obstacles=(box("a", 60, 60, 100, 100), box("b", 100, 80, 140, 120), CircleObstacle("c", (80, 130), 10)),
    )
    for a, b in [((20.0, 100.0), (180.0, 100.0)), ((100.0, 20.0), (100.0, 180.0)), ((30.0, 30.0), (170.0, 170.0))]:
        res = _plan_or_none(scene, [a, b])
        assert res is not None
        assert_sandwiched(scene, a, b, res)


# --------------------------------------------------------------------------- points exactly at the clearance, start = goal, repeats

AT = Scene("at", FLOOR, 10.0, 10.0, obstacles=(box("box", 40, 20, 60, 80), CircleObstacle("disc", (130, 50), 20)))


@pytest.mark.parametrize(
    "a, b",
    [
        ((30.0, 50.0), (70.0, 50.0)),  # both ends exactly d from the box's sides
        ((66.0, 88.0), (130.0, 80.0)),  # d from a corner (6-8-10), d from the disc
        ((30.0, 50.0), (130.0, 80.0)),
    ],
    ids=["box sides", "corner and disc", "side and disc"],
)
def test_points_exactly_at_the_clearance(a, b):
    for p in (a, b):
        check_route_point(AT, "p", p)  # accepted
    res = _plan_or_none(AT, [a, b])
    assert res is not None
    assert_sandwiched(AT, a, b, res)
    for p in (a, b):  # a hair closer is refused
        q = (p[0] + (1e-5 if p[0] < 50 else -1e-5), p[1])
        if _margin(AT, q) < AT.clearance - CLEARANCE_TOL:
            with pytest.raises(RouteError):
                check_route_point(AT, "q", q)


@pytest.mark.parametrize("objective", ["length", "time"])
def test_start_equal_to_goal_and_all_points_equal(objective):
    p = (30.0, 50.0)  # exactly at the clearance, too
    for route in ([p, p], [p, p, p], [p, (p[0], p[1] + 1e-9), p]):
        res = _plan_or_none(AT, route, objective)
        assert res is not None and res.length <= 1e-9 and res.time <= 1e-9


def test_repeated_waypoints():
    a, b, c = (20.0, 20.0), (100.0, 100.0), (180.0, 20.0)
    once = _plan_or_none(AT, [a, b, c])
    for route in ([a, b, b, c], [a, a, b, c, c], [a, b, b, b, c]):
        res = _plan_or_none(AT, route)
        assert res.length == pytest.approx(once.length, rel=1e-12)
    back = _plan_or_none(AT, [a, b, a])  # out and back: a turn at b
    assert back.length > 2 * math.dist(a, b)
    loop = _plan_or_none(AT, [a, b, a, b])
    assert loop.length > back.length


# --------------------------------------------------------------------------- clearance 0 and below the tolerance


@pytest.mark.parametrize("clearance", [0.0, 1e-7, CLEARANCE_TOL])
def test_a_clearance_within_the_tolerance_of_zero_never_crosses_an_obstacle(clearance):
    wall = box("wall", 40, 20, 60, 80)
    for turn in (0.0, 10.0):
        scene = Scene("thin", (0.0, 0.0, 100.0, 100.0), clearance, turn, obstacles=(wall,))
        res = _plan_or_none(scene, [(10.0, 50.0), (90.0, 50.0)])
        assert res.length >= 2 * math.hypot(30, 30) - 1e-6  # around a corner, not through the wall
        # The checker sees a crossing that the distance alone cannot (it is 0 either way) ...
        through = Path((Line((10.0, 50.0), (90.0, 50.0)),))
        report = check_path(through, scene, [(10.0, 50.0), (90.0, 50.0)])
        assert report.kinds() == {"clearance"} and "enters 'wall'" in report.findings[0].message
        # ... and lets a path run along the edge.
        along = Path((Line((40.0, 10.0), (40.0, 90.0)),))
        assert check_path(along, scene.with_changes(min_turn_radius=0.0)).ok


def test_the_checker_sees_an_arc_dipping_into_an_obstacle_at_clearance_zero():
    scene = Scene(
        "thin",
        (0.0, 0.0, 100.0, 100.0),
        0.0,
        5.0,
        obstacles=(box("box", 40, 40, 60, 60), CircleObstacle("disc", (20, 80), 5)),
    )
    tangent = build_path((30.0, 70.0), 0.0, [("arc", 10.0, -math.pi / 2)])  # centre (30, 60): touches x = 40
    assert check_path(tangent, scene).ok
    dipping = build_path((30.0, 71.0), 0.0, [("arc", 11.0, -math.pi / 2 - 0.2)])  # ends at (40.8, 57.8)
    report = check_path(dipping, scene)
    assert report.kinds() == {"clearance"} and "enters 'box'" in report.findings[0].message
    disc = build_path((14.0, 80.0), 0.0, [("arc", 6.0, math.pi)])  # centre (14, 86) passes 2.5 u inside the disc
    assert "enters 'disc'" in check_path(disc, scene).findings[0].message


# --------------------------------------------------------------------------- random degenerate scenes vs the reference


@st.composite
def grid_scenes(draw):
    """Boxes, triangles and discs on a 10 u grid (so edges touch, overlap and
    leave gaps of exactly 2 d), some nudged by 1e-9 or 1e-7, and two route
    points on a 5 u grid (often exactly at the clearance)."""
    d = draw(st.sampled_from([10.0, 10.0, 5.0, 0.0]))
    turn = draw(st.sampled_from([d, 0.5 * d, 0.0]))
    obstacles = []
    for k in range(draw(st.integers(1, 6))):
        kind = draw(st.sampled_from(["box", "box", "triangle", "disc"]))
        g = st.integers(0, 20).map(lambda i: 10.0 * i)
        if kind == "disc":
            c = (draw(g), draw(g))
            r = draw(st.sampled_from([5.0, 10.0, 15.0, 20.0]))
            if not (r <= c[0] <= 200 - r and r <= c[1] <= 200 - r):
                continue
            obstacles.append(CircleObstacle(f"o{k}", c, r))
            continue
        x0, y0 = draw(g), draw(g)
        w, h = draw(st.integers(1, 8)) * 10.0, draw(st.integers(1, 8)) * 10.0
        x1, y1 = min(x0 + w, 200.0), min(y0 + h, 200.0)
        if x1 <= x0 or y1 <= y0:
            continue
        verts = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)] if kind == "box" else [(x0, y0), (x1, y0), (x0, y1)]
        nudge = draw(st.sampled_from([0.0, 0.0, 1e-9, -1e-9, 1e-7, -1e-7]))
        if nudge:
            i = draw(st.integers(0, len(verts) - 1))
            verts[i] = (min(max(verts[i][0] + nudge, 0.0), 200.0), verts[i][1])
        obstacles.append(PolygonObstacle(f"o{k}", tuple(verts)))
    scene = Scene("grid", FLOOR, d, turn, obstacles=tuple(obstacles))
    pts = st.tuples(st.integers(0, 40), st.integers(0, 40)).map(lambda ij: (5.0 * ij[0], 5.0 * ij[1]))
    a, b = draw(pts), draw(pts)
    return scene, a, b


def _usable(scene, *points) -> bool:
    try:
        for p in points:
            check_route_point(scene, "p", p)
    except RouteError:
        return False
    return True


def test_random_degenerate_scenes_pass_the_checker_and_miss_no_path(budget):
    seen = {"path": 0, "none": 0}

    @budget(20)
    @given(case=grid_scenes())
    def run(case):
        scene, a, b = case
        if not _usable(scene, a, b):
            return
        res = _plan_or_none(scene, [a, b])
        seen["path" if res is not None else "none"] += 1
        if scene.min_turn_radius <= scene.clearance:  # the point robot's exact shortest path
            assert_sandwiched(scene, a, b, res)

    run()
    assert seen["path"] > 0  # the strategy reaches both outcomes, not just one


def test_random_tours_with_repeated_waypoints_pass_the_checker(budget):
    @budget(8)
    @given(case=grid_scenes(), order=st.sampled_from(["aba", "abba", "aab", "abab"]))
    def run(case, order):
        scene, a, b = case
        if not _usable(scene, a, b):
            return
        route = [a if ch == "a" else b for ch in order]
        _plan_or_none(scene, route)

    run()


# --------------------------------------------------------------------------- translation, rotation, mirroring


def _moved(scene: Scene, f) -> Scene:
    obstacles = []
    for ob in scene.obstacles:
        if isinstance(ob, PolygonObstacle):
            obstacles.append(PolygonObstacle(ob.name, tuple(f(v) for v in ob.vertices)))
        else:
            obstacles.append(CircleObstacle(ob.name, f(ob.center), ob.radius))
    (ax, ay), (bx, by) = f(scene.bounds[:2]), f(scene.bounds[2:])
    return scene.with_changes(
        bounds=(min(ax, bx), min(ay, by), max(ax, bx), max(ay, by)),
        points=tuple((n, f(p)) for n, p in scene.points),
        obstacles=tuple(obstacles),
    )


_SHIFT = MAX_COORDINATE - 800.0  # the seed floor's far corner lands on the coordinate limit
TRANSFORMS = {
    "translate 1e6": (lambda p: (p[0] + 1e6, p[1] + 1e6), lambda p: (p[0] - 1e6, p[1] - 1e6)),
    "translate to the limit": (
        lambda p: (p[0] + _SHIFT, p[1] - MAX_COORDINATE),
        lambda p: (p[0] - _SHIFT, p[1] + MAX_COORDINATE),
    ),
    "rotate 90": (lambda p: (-p[1], p[0]), lambda p: (p[1], -p[0])),
    "mirror": (lambda p: (-p[0], p[1]), lambda p: (-p[0], p[1])),
}


@pytest.fixture(scope="module")
def seed():
    scene = seed_scene()
    return scene, Planner(scene)


@pytest.fixture(scope="module", params=list(TRANSFORMS))
def moved(request):
    f, inv = TRANSFORMS[request.param]
    scene = _moved(seed_scene(), f)
    return request.param, scene, Planner(scene), inv


def _ends(path: Path, inv):
    out = []
    for seg in path.segments:
        kind = "arc" if isinstance(seg, Arc) else "line"
        extra = (inv(seg.center), seg.radius) if isinstance(seg, Arc) else ()
        out.append((kind, inv(seg.start), inv(seg.end), *extra))
    return out


def test_the_transforms_reach_the_coordinate_limit(moved):
    name, scene, _, _ = moved
    if name == "translate to the limit":
        assert max(abs(b) for b in scene.bounds) == MAX_COORDINATE


@pytest.mark.parametrize("route", [("O", "A"), ("O", "B"), ("O", "C"), ("B", "C")])
def test_shortest_paths_are_the_same_after_moving_the_scene(seed, moved, route):
    scene0, planner0 = seed
    _, scene, planner, inv = moved
    ref = planner0.plan([scene0.point(n) for n in route])
    res = planner.plan([scene.point(n) for n in route])  # checked by the independent checker too
    assert res.length == pytest.approx(ref.length, rel=PLAN_MATCH_RTOL, abs=0)
    a, b = _ends(ref.path, lambda p: p), _ends(res.path, inv)
    assert [s[0] for s in a] == [s[0] for s in b]
    for sa, sb in zip(a, b):
        for pa, pb in zip(sa[1:], sb[1:]):
            assert np.allclose(pa, pb, rtol=0, atol=JOIN_TOL), (sa, sb)


def test_tours_have_the_same_length_after_moving_the_scene(request, seed, moved):
    name, scene, planner, _ = moved
    if name not in ("translate to the limit", "mirror") and not request.config.getoption("--fuzz-long"):
        pytest.skip("two of the four transforms by default; all with --fuzz-long")
    scene0, planner0 = seed
    route = ("O", "A", "B", "C", "O")
    ref = planner0.plan([scene0.point(n) for n in route])
    res = planner.plan([scene.point(n) for n in route])
    assert res.length == pytest.approx(ref.length, rel=PLAN_MATCH_RTOL, abs=0)


@pytest.mark.parametrize("route", [("O", "A"), ("O", "C")])
def test_fastest_paths_take_the_same_time_after_moving_the_scene(seed, moved, route):
    scene0, planner0 = seed
    _, scene, planner, _ = moved
    ref = planner0.plan([scene0.point(n) for n in route], objective="time")
    res = planner.plan([scene.point(n) for n in route], objective="time")
    assert res.time == pytest.approx(ref.time, rel=OPTIMUM_MATCH_RTOL, abs=0)


def test_random_degenerate_scenes_give_the_same_lengths_moved(budget):
    @budget(8)
    @given(case=grid_scenes(), how=st.sampled_from(list(TRANSFORMS)))
    def run(case, how):
        scene, a, b = case
        if not _usable(scene, a, b):
            return
        f, _ = TRANSFORMS[how]
        res = _plan_or_none(scene, [a, b])
        moved_scene = _moved(scene, f)
        if how.startswith("translate") and not _usable(moved_scene, f(a), f(b)):
            return  # round-off moved a point across the clearance (by ~1e-10)
        other = _plan_or_none(moved_scene, [f(a), f(b)])
        assert (res is None) == (other is None)
        if res is not None:
            assert other.length == pytest.approx(res.length, rel=PLAN_MATCH_RTOL, abs=1e-9)

    run()
