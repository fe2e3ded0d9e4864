"""Planning from a pose (issue 25): ``start_heading`` leaves the start along a
heading, on a turning circle tangent to it, then the usual line-arc path.

Held against Dubins' closed form on empty floors (every heading, goals far,
behind, within a turning diameter and inside a turning circle), against a
brute-force witness of checked first-arc + tangent paths on the seed floor
and random seeded floors, and against the free optimum when the heading is
the free optimum's own first heading.
"""

from __future__ import annotations

import math

import pytest

from arcpath.planner.checker import check_path
from arcpath.planner.errors import NoPathError, RouteError, UnsupportedError
from arcpath.planner.generate import RandomSceneParams, random_scene
from arcpath.planner.geometry import Arc, Line, Path
from arcpath.planner.plan import Planner
from arcpath.planner.pose import initial_heading, pose_circle
from arcpath.planner.scene import PolygonObstacle, Scene
from arcpath.planner.scene_io import load_scene
from arcpath.planner.tolerances import HEADING_TOL, OPTIMUM_MATCH_RTOL, PLAN_MATCH_RTOL
from arcpath.scenes import bundled_scene_path

from .pose_witness import dubins_point, pose_witness

HEADINGS = [2 * math.pi * k / 24 for k in range(24)]


@pytest.fixture(scope="module")
def seed() -> Scene:
    return load_scene(bundled_scene_path())


@pytest.fixture(scope="module")
def seed_planner(seed: Scene) -> Planner:
    return Planner(seed)


def _heading_ok(result, heading: float) -> None:
    """The plan leaves along ``heading`` and passes the checker with it."""
    h = initial_heading(result.path.segments)
    if h is not None:
        assert abs((h - heading + math.pi) % (2 * math.pi) - math.pi) <= HEADING_TOL
    report = check_path(result.path, result.scene, result.points, start_heading=heading)
    assert report.ok, report.findings


# ---------------------------------------------------------------- empty floor: Dubins


@pytest.mark.parametrize(("clearance", "radius"), [(5.0, 10.0), (10.0, 10.0)])
def test_empty_floor_equals_dubins_for_every_heading(clearance, radius):
    """On an empty floor the planner's answer is Dubins' shortest path to a
    point (end heading free), to round-off, at 24 headings and goals far off,
    straight behind, within a turning diameter and inside either turning
    circle (where only turn-turn paths reach it soon)."""
    scene = Scene("empty", (-300, -300, 300, 300), clearance, radius)
    planner = Planner(scene)
    start = (0.0, 0.0)
    r = radius
    goals = [(150.0, 40.0), (-150.0, 0.0), (0.0, 0.5 * r), (0.3 * r, -1.2 * r), (-0.5 * r, 0.0), (1.5 * r, 0.1 * r)]
    worst = 0.0
    for goal in goals:
        for th in HEADINGS:
            res = planner.plan([start, goal], start_heading=th)
            _heading_ok(res, th)
            want = dubins_point(start, th, goal, r)
            assert res.length == pytest.approx(want, rel=PLAN_MATCH_RTOL, abs=1e-9), (goal, math.degrees(th))
            worst = max(worst, abs(res.length - want))
    assert worst < 1e-9


def test_dubins_witness_is_the_known_optimum():
    """The witness itself, on cases with known answers: straight ahead (the
    distance), a half turn and then straight back (pi r + the line), a goal
    on the left turning circle a quarter turn on (an arc only)."""
    r, far = 10.0, 200.0
    assert dubins_point((0, 0), 0.0, (50, 0), r) == pytest.approx(50.0)
    assert dubins_point((0, 0), 0.0, (-far, 2 * r), r) == pytest.approx(math.pi * r + far)
    assert dubins_point((0, 0), 0.0, (-far, -2 * r), r) == pytest.approx(math.pi * r + far)
    assert dubins_point((0, 0), 0.0, (r, r), r) == pytest.approx(r * math.pi / 2)


# ---------------------------------------------------------------- the free optimum's own heading


def _free_first_heading_matches(planner: Planner, route, objective: str, rtol: float) -> None:
    free = planner.plan(route, objective=objective)
    th = initial_heading(free.path.segments)
    assert th is not None
    posed = planner.plan(route, objective=objective, start_heading=th)
    _heading_ok(posed, th)
    got, want = (posed.length, free.length) if objective == "length" else (posed.time, free.time)
    assert got == pytest.approx(want, rel=rtol), (route, objective)


@pytest.mark.parametrize("route", [("O", "A"), ("O", "B"), ("O", "C"), ("O", "A", "B", "C", "O")])
def test_seed_free_heading_gives_the_free_optimum(seed, seed_planner, route):
    points = [seed.point(p) for p in route]
    _free_first_heading_matches(seed_planner, points, "length", PLAN_MATCH_RTOL)


def test_seed_fastest_free_heading_gives_the_free_optimum(seed, seed_planner):
    points = [seed.point("O"), seed.point("A")]
    _free_first_heading_matches(seed_planner, points, "time", OPTIMUM_MATCH_RTOL)


@pytest.mark.parametrize("seed_no", [1, 2, 3])
def test_random_floor_free_heading_gives_the_free_optimum(seed_no):
    scene = random_scene(RandomSceneParams(obstacles=12, seed=seed_no))
    planner = Planner(scene)
    for route in (("O", "Z"), ("A", "B"), ("C", "O")):
        _free_first_heading_matches(planner, [scene.point(p) for p in route], "length", PLAN_MATCH_RTOL)


def test_ring_floor_free_heading_gives_the_free_optimum():
    """Turns wider than the clearance: the free path may start on an arc (a
    circle through the start touching a corner); its heading still gives it."""
    scene = random_scene(RandomSceneParams(obstacles=8, seed=4, clearance=4.0, min_turn_radius=15.0))
    planner = Planner(scene)
    for route in (("O", "Z"), ("A", "C")):
        _free_first_heading_matches(planner, [scene.point(p) for p in route], "length", PLAN_MATCH_RTOL)


# ---------------------------------------------------------------- brute-force witness


def _never_beaten(scene: Scene, start, goal, headings, corners: int) -> tuple[int, int]:
    """Per heading, the planner's path against the best checked witness up to
    a hair longer: never shorter than the planner's. Returns (headings with
    a path, headings where the witness ties the planner to 1e-9)."""
    planner = Planner(scene)
    r = scene.min_turn_radius
    radii = (r, 1.05 * r, 1.2 * r, 1.5 * r, 2 * r, 3 * r)
    planned = tied = 0
    for th in headings:
        try:
            res = planner.plan([start, goal], start_heading=th)
        except NoPathError:
            length = math.inf
        else:
            _heading_ok(res, th)
            length = res.length
            planned += 1
        bound = length * (1 + 1e-6) if math.isfinite(length) else 1e9
        w = pose_witness(scene, start, th, goal, bound, radii, corners=corners)
        assert w.length >= length * (1 - 1e-9), (math.degrees(th), length, w.length)
        tied += math.isfinite(length) and w.length <= length * (1 + 1e-9)
    return planned, tied


def test_seed_floor_witness_never_beats_the_planner(seed):
    """24 headings from O and from an open point, to A and B: no checked
    first arc + tangent (+ a corner) path is shorter; to A the witness finds
    the planner's own path (to 1e-9) at every heading that has one."""
    planned = tied = 0
    for start in (seed.point("O"), (260.0, 250.0)):
        for goal in ("A", "B"):
            p, t = _never_beaten(seed, start, seed.point(goal), HEADINGS, corners=1)
            planned, tied = planned + p, tied + (t if goal == "A" else 0)
    assert planned == 2 * (7 + 24)  # from O (a corner of the floor) only the headings 0-90 deg leave into it
    assert tied == 7 + 24


@pytest.mark.parametrize("seed_no", [5, 6, 7])
def test_random_floor_witness_never_beats_the_planner(seed_no):
    """Random floors, 24 headings: never beaten, and tied (the witness's first
    arc, tangent and up to two corners hold the optimum) at most headings."""
    scene = random_scene(RandomSceneParams(obstacles=6, seed=seed_no))
    planned, tied = _never_beaten(scene, scene.point("A"), scene.point("B"), HEADINGS, corners=2)
    assert planned == 24 and tied >= 20


def test_witness_catches_a_worse_planner(seed, monkeypatch):
    """The witness can fail: a planner offered only the left-hand pose
    circles is beaten wherever turning right first is shorter."""
    from arcpath.planner import route as route_module

    full = route_module.pose_circles

    def left_only(start, heading, radii):
        return [c for c in full(start, heading, radii) if c.kind == "pose left"]

    monkeypatch.setattr(route_module, "pose_circles", left_only)
    planner = Planner(seed)
    start, goal = (260.0, 250.0), seed.point("A")
    beaten = 0
    for th in HEADINGS[::3]:
        res = planner.plan([start, goal], start_heading=th)
        w = pose_witness(seed, start, th, goal, res.length * (1 - 1e-9), (10.0,), corners=1)
        beaten += w.path is not None
    assert beaten >= 3


# ---------------------------------------------------------------- extremes and errors


def test_goal_behind_and_within_two_radii_on_the_seed_floor(seed_planner, seed):
    """Goal straight behind, and within a turning diameter: the plan is
    checked, leaves along the heading, and is no shorter than the free one."""
    start = (260.0, 250.0)
    for goal, th in (((160.0, 250.0), 0.0), ((260.0, 262.0), 0.0), ((266.0, 244.0), math.pi / 2)):
        res = seed_planner.plan([start, goal], start_heading=th)
        _heading_ok(res, th)
        free = seed_planner.plan([start, goal])
        assert res.length >= free.length - 1e-9


def test_heading_into_the_floor_edge_is_exit_3_with_the_reason(seed_planner, seed):
    with pytest.raises(NoPathError) as err:
        seed_planner.plan([seed.point("O"), seed.point("A")], start_heading=math.pi)
    msg = str(err.value)
    assert err.value.exit_code == 3 and "\n" not in msg
    assert "heading 180 deg" in msg and "leaves the floor" in msg


def test_heading_into_an_obstacle_is_exit_3_naming_it():
    wall = PolygonObstacle("wall", ((90, 0), (94, 0), (94, 200), (90, 200)))
    box_ = PolygonObstacle("box", ((60, 0), (64, 0), (64, 200), (60, 200)))
    scene = Scene("corridor", (0, 0, 200, 200), 5.0, 10.0, obstacles=(wall, box_))
    # 16 u between the clearances: a turn of radius 10 cannot reverse in it.
    planner = Planner(scene)
    with pytest.raises(NoPathError) as err:
        planner.plan([(77.0, 100.0), (77.0, 20.0)], start_heading=0.0)
    msg = str(err.value)
    assert err.value.exit_code == 3 and "\n" not in msg
    assert "turning left comes within the clearance of 'wall'" in msg
    assert "turning right comes within the clearance of 'wall'" in msg
    assert planner.plan([(77.0, 100.0), (77.0, 20.0)], start_heading=-math.pi / 2).length == pytest.approx(80.0)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_heading_is_exit_2(seed_planner, seed, bad):
    with pytest.raises(RouteError) as err:
        seed_planner.plan([seed.point("O"), seed.point("A")], start_heading=bad)
    assert err.value.exit_code == 2


def test_heading_with_the_ant_colony_is_unsupported(seed_planner, seed):
    with pytest.raises(UnsupportedError):
        seed_planner.plan([seed.point("O"), seed.point("A")], start_heading=0.5, method="aco")


def test_time_objectives_leave_along_the_heading(seed_planner, seed):
    """Fastest from a pose: checked, along the heading, never slower than the
    shortest pose path driven at the speed law."""
    start, goal = (260.0, 250.0), seed.point("A")
    wider = 0
    for th in HEADINGS[::4]:
        fast = seed_planner.plan([start, goal], start_heading=th, objective="time")
        short = seed_planner.plan([start, goal], start_heading=th)
        _heading_ok(fast, th)
        assert fast.time <= short.time + 1e-9
        first = fast.path.segments[0]
        # The time objective swings wider than the tightest turn (driven faster).
        wider += isinstance(first, Arc) and first.radius > seed.min_turn_radius + 0.5
        drive = seed_planner.plan([start, goal], start_heading=th, objective="drive-time")
        _heading_ok(drive, th)
        assert drive.drive_time <= min(fast.drive_time, short.drive_time) + 1e-9
    assert wider >= 3


# ---------------------------------------------------------------- the checker's start heading


def test_checker_flags_a_wrong_start_heading(seed):
    """The check can fail: a straight line leaving at 0 deg, checked against 0
    (ok), 1e-5 rad off (flagged) and a turn that starts tangent to 90 deg."""
    line = Path((Line((260.0, 250.0), (320.0, 250.0)),))
    route = ((260.0, 250.0), (320.0, 250.0))
    assert check_path(line, seed, route, start_heading=0.0).ok
    assert check_path(line, seed, route, start_heading=2 * math.pi).ok
    bad = check_path(line, seed, route, start_heading=1e-5)
    assert bad.kinds() == {"start_heading"} and bad.findings[0].value == pytest.approx(1e-5)
    c = pose_circle((260.0, 250.0), math.pi / 2, 10.0, 1.0)
    arc = Path((Arc(c.center, 10.0, 0.0, 1.0),))
    assert check_path(arc, seed, (), start_heading=math.pi / 2).ok
    assert not check_path(arc, seed, (), start_heading=-math.pi / 2).ok


# ---------------------------------------------------------------- the refiner's pose stop


def _fd_gradient(ref, x, h: float = 1e-5, total=None):
    import numpy as np

    f = ref.total if total is None else total
    out = np.zeros(len(x))
    for j in range(len(x)):
        xp, xm = np.array(x, dtype=float), np.array(x, dtype=float)
        xp[j] += h
        xm[j] -= h
        out[j] = (f(xp) - f(xm)) / (2 * h)
    return out


@pytest.mark.parametrize("objective", ["length", "time"])
def test_pose_stop_gradient_matches_finite_differences(objective):
    """The refiner's pose stop (radius free, centre on the heading's normal):
    its analytic gradient against central differences of the closed-form
    cost, with waypoint circles after it, on random poses. (Dropping the
    guard that keeps a pose arc's arrival term off the last line fails this.)"""
    import numpy as np

    from arcpath.planner.graph import Circle
    from arcpath.planner.refine import Refiner, Stop
    from arcpath.planner.search import CostModel

    rng = np.random.default_rng(25)
    scene = Scene("open", (-500.0, -500.0, 2000.0, 2000.0), 2.0, 10.0)
    cost = CostModel(objective)
    checked = 0
    for _ in range(60):
        heading, orient = float(rng.uniform(0, 2 * math.pi)), float(rng.choice([-1.0, 1.0]))
        start = (0.0, 0.0)
        c = pose_circle(start, heading, float(rng.uniform(10.0, 20.0)), orient)
        stops = [Stop(c, orient, start, pose=True)]
        for m in range(1, int(rng.integers(1, 4))):
            w = (80.0 * m, float(rng.uniform(-30, 30)))
            phi, rho, o = float(rng.uniform(0, 2 * math.pi)), float(rng.uniform(10.0, 15.0)), float(rng.choice([-1, 1]))
            cw = (w[0] + rho * math.cos(phi), w[1] + rho * math.sin(phi))
            stops.append(Stop(Circle(cw, rho, "waypoint", -1, w), o, w))
        end = (80.0 * len(stops), float(rng.uniform(-30, 30)))
        stops.append(Stop(Circle(end, 0.0, "point", -1, end), 1.0, None, point=True))
        ref = Refiner(stops, scene, cost, 40.0)
        assert ref.kinds[0] == "pose"
        x0, _ = ref.x0()
        geo = ref.geometry(x0, 0, len(stops) - 1)
        if geo is None or not all(0.01 < s < 2 * math.pi - 0.01 for _, s in geo["arcs"].values()):
            continue
        if any(
            0.01 > p % (2 * math.pi) or p % (2 * math.pi) > 2 * math.pi - 0.01
            for ps in geo["parts"].values()
            for p in ps
        ):
            continue
        value, grad = ref.value_and_grad(x0)
        assert value == pytest.approx(ref.total(x0), rel=1e-12)
        fd = _fd_gradient(ref, x0)
        assert np.max(np.abs(grad - fd) / np.maximum(1.0, np.abs(fd))) < 1e-5
        if objective == "time":  # the log-domain form the steep speed laws use
            _, lgrad = ref.log_value_and_grad(x0)
            lfd = _fd_gradient(ref, x0, total=ref.log_total)
            assert np.max(np.abs(lgrad - lfd) / np.maximum(1.0, np.abs(lfd))) < 1e-5
        checked += 1
    assert checked >= 20


def test_tour_from_a_pose(seed_planner, seed):
    """A route through waypoints from a pose: checked, along the heading, no
    shorter than the free tour, at headings into the floor from O."""
    points = [seed.point(p) for p in ("O", "A", "B", "C", "O")]
    free = seed_planner.plan(points)
    for deg in (0.0, 30.0, 90.0):
        res = seed_planner.plan(points, start_heading=math.radians(deg))
        _heading_ok(res, math.radians(deg))
        assert free.length - 1e-9 <= res.length <= free.length + 20.0


@pytest.mark.parametrize("objective", ["length", "time"])
def test_bounded_search_loses_nothing_to_the_exhaustive_one(seed, seed_planner, objective):
    """The backward search into the pose circles stops at the first (as for a
    start point); searching on until every circle settles, with the best 4
    topologies refined, finds nothing better at 8 headings from two starts."""
    from arcpath.planner.route import best_route

    for start in ((260.0, 250.0), (420.0, 360.0)):
        route = [start, seed.point("A") if start[0] < 300 else seed.point("B")]
        graph = seed_planner.graph_for(objective, route)
        for th in HEADINGS[::3]:
            fast = best_route(graph, route, objective, start_heading=th)
            full = best_route(graph, route, objective, bounded=False, start_heading=th)
            assert fast.cost <= full.cost * (1 + 1e-9), (start, math.degrees(th))
