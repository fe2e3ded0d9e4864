"""The robot's map (planner/sensed.py) against independent witnesses: shapely's
distances, hulls and buffers, and a brute-force flood fill, on seeded random
point sets across rotations; tracks of a static box and a moving disc; the map
planner's answer against the planner on the whole map."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from arcpath.planner.errors import NoPathError
from arcpath.planner.geometry import Arc
from arcpath.planner.graph import build_graph
from arcpath.planner.plan import Planner
from arcpath.planner.scene import CircleObstacle, PolygonObstacle
from arcpath.planner.sensed import (
    MapPlanner,
    boundary_distances,
    cluster_indices,
    cluster_obstacle,
    convex_hull,
    inflate,
    obstacle_distances,
    replan_radius,
    shadows,
    surface_distances,
    unexplained,
    update_tracks,
    visit_arc_lengths,
)

from .common import seed_scene

ANGLES = (0.0, 0.3, math.pi / 2, 2.0, -2.7)


def _rot(points: np.ndarray, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.asarray(points, dtype=float) @ np.array([[c, s], [-s, c]])


def _shape(ob):
    if isinstance(ob, CircleObstacle):
        return shapely.Point(ob.center).buffer(ob.radius, quad_segs=256)
    return shapely.Polygon(ob.vertices)


def _random_polygon(rng: np.random.Generator, angle: float) -> PolygonObstacle:
    pts = _rot(rng.uniform(-10, 10, (12, 2)), angle)
    return PolygonObstacle("p", tuple(map(tuple, convex_hull(pts))))


@pytest.mark.parametrize("angle", ANGLES)
def test_distances_and_unexplained_hits_match_shapely(angle):
    rng = np.random.default_rng(7)
    for _ in range(8):
        ob = _random_polygon(rng, angle)
        poly = shapely.Polygon(ob.vertices)
        pts = _rot(rng.uniform(-14, 14, (200, 2)), angle)
        # hits on the boundary, some nudged by less / more than the tolerance
        ring = poly.exterior
        on = np.array([ring.interpolate(f, normalized=True).coords[0] for f in rng.uniform(0, 1, 40)])
        pts = np.vstack([pts, on, on + rng.normal(0, 0.05, on.shape)])
        want_b = np.array([ring.distance(shapely.Point(p)) for p in pts])
        want_d = np.array([poly.distance(shapely.Point(p)) for p in pts])
        assert boundary_distances(pts, ob) == pytest.approx(want_b, abs=1e-9)
        assert obstacle_distances(pts, ob) == pytest.approx(want_d, abs=1e-9)
        tol = 0.05
        clear = np.abs(want_b - tol) > 1e-9  # leave out the hits on the tolerance itself
        assert (unexplained(pts, [ob], tol)[clear] == (want_b > tol)[clear]).all()
    disc = CircleObstacle("d", (1.0, 2.0), 3.0)
    pts = rng.uniform(-5, 7, (100, 2))
    want = np.array([max(math.dist(p, disc.center) - 3.0, 0.0) for p in pts])
    assert obstacle_distances(pts, disc) == pytest.approx(want, abs=1e-12)


@pytest.mark.parametrize("angle", ANGLES)
def test_convex_hull_is_shapelys(angle):
    rng = np.random.default_rng(11)
    for n in (3, 4, 10, 60, 300):
        pts = _rot(rng.normal(0, 5, (n, 2)), angle)
        hull = convex_hull(pts)
        want = shapely.MultiPoint(pts).convex_hull
        got = shapely.Polygon(hull)
        assert got.is_valid and shapely.area(shapely.symmetric_difference(got, want)) < 1e-9 * want.area
        assert len(hull) == len(want.exterior.coords) - 1  # no repeated or collinear vertex
        x, y = hull[:, 0], hull[:, 1]
        assert 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)) > 0  # counter-clockwise
        # points on a line have a hull of two points: a disc round them
        line = _rot(np.column_stack([rng.uniform(0, 10, n), np.zeros(n)]), angle)
        ob = cluster_obstacle("l", line, 0.25)
        assert isinstance(ob, CircleObstacle)
        assert max(math.dist(p, ob.center) for p in line) <= ob.radius - 0.25 + 1e-9


def _flood(points: np.ndarray, gap: float) -> set[frozenset[int]]:
    """Connected components of the 'closer than gap' graph, by a plain flood fill."""
    n, seen, out = len(points), set(), set()
    for i in range(n):
        if i in seen:
            continue
        comp, todo = {i}, [i]
        while todo:
            k = todo.pop()
            for j in range(n):
                if j not in comp and math.dist(points[k], points[j]) < gap:
                    comp.add(j)
                    todo.append(j)
        seen |= comp
        out.add(frozenset(comp))
    return out


@pytest.mark.parametrize("angle", ANGLES)
def test_clusters_are_the_flood_fills_and_their_obstacles_hold_them(angle):
    rng = np.random.default_rng(3)
    for _ in range(5):
        pts = _rot(rng.uniform(0, 30, (80, 2)), angle)
        got = {frozenset(c.tolist()) for c in cluster_indices(pts, 2.0)}
        assert got == _flood(pts, 2.0)
        for c in cluster_indices(pts, 2.0):
            ob = cluster_obstacle("c", pts[c])
            shape = _shape(ob)
            assert all(shape.distance(shapely.Point(p)) < 1e-9 for p in pts[c])


@pytest.mark.parametrize("angle", ANGLES)
def test_inflate_holds_the_buffer_and_little_more(angle):
    rng = np.random.default_rng(5)
    for m in (0.1, 1.0, 3.0):
        ob = _random_polygon(rng, angle)
        grown = shapely.Polygon(inflate(ob, m).vertices)
        buffer = shapely.Polygon(ob.vertices).buffer(m, quad_segs=64)
        assert shapely.area(shapely.difference(buffer, grown)) < 1e-9 * buffer.area  # holds it
        excess = m * (1 / math.cos(math.pi / 8) - 1) + m * (1 - math.cos(math.pi / 256))  # + the buffer's chords
        assert grown.hausdorff_distance(buffer) <= excess * (1 + 1e-4)  # 8 % more at most


def test_shadows_and_surface_distances():
    pts = np.array([[10.0, 0.0], [0.0, -4.0]])
    assert shadows(pts, (0.0, 0.0), 2.0).tolist() == [[12.0, 0.0], [0.0, -6.0]]
    face = np.column_stack([np.linspace(0, 10, 21), np.zeros(21)])
    again = np.column_stack([np.linspace(0.1, 9.9, 30), np.zeros(30)])  # same face, other samples
    assert surface_distances(again, face, 1.0) == pytest.approx(0.0, abs=1e-12)
    assert surface_distances(again + [0.0, 0.3], face, 1.0) == pytest.approx(0.3, abs=1e-12)


def _box_scan(origin, heading, beams=360, reach=40.0, box=((20.0, -4.0), (28.0, 4.0))):
    """Hits of a ray fan on an axis-aligned box (closed form), ranges with inf for none."""
    (x0, y0), (x1, y1) = box
    ang = heading + 2 * math.pi * np.arange(beams) / beams
    out = np.full(beams, math.inf)
    for k, a in enumerate(ang):
        dx, dy = math.cos(a), math.sin(a)
        best = math.inf
        for t in (
            (x0 - origin[0]) / dx if dx else math.inf,
            (x1 - origin[0]) / dx if dx else math.inf,
            (y0 - origin[1]) / dy if dy else math.inf,
            (y1 - origin[1]) / dy if dy else math.inf,
        ):
            if 0 < t < best and t <= reach:
                px, py = origin[0] + t * dx, origin[1] + t * dy
                if x0 - 1e-9 <= px <= x1 + 1e-9 and y0 - 1e-9 <= py <= y1 + 1e-9:
                    best = t
        out[k] = best
    hit = np.isfinite(out)
    pts = np.column_stack([origin[0] + out[hit] * np.cos(ang[hit]), origin[1] + out[hit] * np.sin(ang[hit])])
    return pts, out


def test_a_box_seen_from_a_moving_robot_is_static_and_a_walking_disc_moves():
    tracks, nid = (), 0
    for k in range(12):  # the robot drives by at 5 u/s: the box's hits slide along its faces
        origin = (5.0 * k * 0.1, -10.0)
        pts, ranges = _box_scan(origin, 0.0)
        tracks, nid = update_tracks(tracks, pts, k * 0.1, origin, 0.0, ranges, next_id=nid)
    assert len(tracks) == 1 and tracks[0].static and tracks[0].surface_speed < 0.05
    tracks, nid = (), 0
    for k in range(12):  # a disc of radius 2 walking at 1 u/s along +x, seen from a robot at rest
        c = (10.0 + 1.0 * k * 0.1, 5.0)
        a = np.linspace(-math.pi, 0.0, 40)
        pts = np.column_stack([c[0] + 2 * np.cos(a), c[1] + 2 * np.sin(a)])  # the side facing the robot
        tracks, nid = update_tracks(tracks, pts, k * 0.1, (10.0, -20.0), 0.0, np.full(360, math.inf), next_id=nid)
    assert len(tracks) == 1 and not tracks[0].static
    assert tracks[0].velocity == pytest.approx((1.0, 0.0), abs=1e-6)
    last = pts.mean(axis=0)  # the latest hits' centroid, 2 s on at 1 u/s
    assert tracks[0].predict(2.0) == pytest.approx((last[0] + 2.0, last[1]), abs=1e-6)


@pytest.mark.parametrize(
    "start, heading, pallet",
    [
        ((150.0, 245.0), 0.35, ((182, 252), (198, 252), (198, 268), (182, 268))),
        ((60.0, 180.0), 1.25, ((60, 225), (76, 225), (76, 241), (60, 241))),
        ((320.0, 250.0), 2.4, ((262, 272), (276, 272), (276, 286), (262, 286))),
    ],
)
def test_the_map_planner_gives_the_whole_maps_answer(start, heading, pallet):
    scene = seed_scene()
    sensed = (PolygonObstacle("sensed pallet", pallet),)
    goal = scene.point("A")
    mp = MapPlanner(scene, min_turn_radius=replan_radius(scene))
    driving = Planner(scene).plan([start, goal], start_heading=heading).path
    got = mp.plan(start, heading, goal, sensed, driving=driving)
    assert got.path is not None and got.known_used < len(scene.obstacles)
    whole = mp.map_scene(sensed)  # every known obstacle and the pallet
    want = Planner(whole).plan([start, goal], start_heading=heading).path
    assert got.path.length == pytest.approx(want.length, rel=1e-9)


@pytest.mark.parametrize("goal", ["B", "C"])
def test_the_map_planner_adds_the_obstacles_its_path_meets(goal):
    # From the ends' obstacles alone the first plan runs through others (1000.3 u to C
    # where the floor's best is 1065.4): it must plan again with them.
    scene = seed_scene()
    mp = MapPlanner(scene, min_turn_radius=replan_radius(scene))
    start, heading = (20.0, 20.0), 0.8
    got = mp.plan(start, heading, scene.point(goal))
    want = Planner(mp.map_scene(())).plan([start, scene.point(goal)], start_heading=heading).path
    assert got.path is not None and got.rounds >= 2
    assert got.path.length == pytest.approx(want.length, rel=1e-9)


def _random_replan(seed: int):
    """A random box (6-20 u a side, turned) dropped 20-40 u ahead on the seed floor's
    tour O -> A -> B -> C -> O at a random pose before C, and a random disc beside the
    path: (scene, start, heading, goal, sensed, driving path, s, waypoints ahead)."""
    scene = seed_scene()
    rng = np.random.default_rng(seed)
    route = [scene.point(p) for p in ("O", "A", "B", "C", "O")]
    driving = Planner(scene).plan(route).path
    visits = visit_arc_lengths(driving, route[1:-1])
    while True:
        s = float(rng.uniform(0.0, visits[-1] - 10.0))  # before C: a waypoint or more ahead
        c = np.array(driving.point_at(s + rng.uniform(20.0, 40.0)))
        half, turn = rng.uniform(3.0, 10.0), rng.uniform(0.0, math.pi)
        box = c + _rot(np.array([[-half, -half], [half, -half], [half, half], [-half, half]]), turn)
        disc = CircleObstacle("sensed disc", tuple(c + rng.uniform(-30.0, 30.0, 2)), float(rng.uniform(1.0, 4.0)))
        sensed = (inflate(PolygonObstacle("sensed box", tuple(map(tuple, box))), 0.5), disc)
        start = driving.point_at(s)
        free = all(obstacle_distances(np.array([start]), ob)[0] > scene.clearance for ob in sensed)
        if free and all(obstacle_distances(np.array(route), ob).min() > scene.clearance for ob in sensed):
            break
    via = tuple(w for w, sw in zip(route[1:-1], visits) if sw > s)
    assert via
    return scene, start, driving.heading_at(s), route[-1], sensed, driving, s, via


@pytest.mark.parametrize("seed", range(6))
def test_the_map_planner_equals_the_whole_map_on_seeded_random_sensed_obstacles(seed):
    # replanning through the waypoints still ahead gives the whole map's length
    scene, start, heading, goal, sensed, driving, s, via = _random_replan(seed)
    mp = MapPlanner(scene, min_turn_radius=replan_radius(scene))
    got = mp.plan(start, heading, goal, sensed, driving=driving, s_from=s, via=via)
    try:
        want = Planner(mp.map_scene(sensed)).plan([start, *via, goal], start_heading=heading).path
    except NoPathError:
        want = None
    assert (got.path is None) == (want is None)
    if want is not None:
        assert got.path.length == pytest.approx(want.length, rel=1e-9)
        assert all(v is not None for v in visit_arc_lengths(got.path, via))


def test_the_free_arcs_kept_across_replans_change_no_answer():
    # one map planner over a run of replans (its arc cache warm from the earlier ones)
    # gives, segment for segment, what one keeping nothing gives
    scene = seed_scene()
    warm = MapPlanner(scene, min_turn_radius=replan_radius(scene))
    cold = MapPlanner(scene, min_turn_radius=replan_radius(scene))
    cold.arc_cache = None
    found = 0
    for seed in range(6, 10):
        _, start, heading, goal, sensed, driving, s, via = _random_replan(seed)
        a = warm.plan(start, heading, goal, sensed, driving=driving, s_from=s, via=via)
        b = cold.plan(start, heading, goal, sensed, driving=driving, s_from=s, via=via)
        assert (a.path is None) == (b.path is None) and a.error == b.error
        assert a.path is None or a.path.segments == b.path.segments
        found += a.path is not None
    assert found >= 2 and warm.arc_cache


def test_a_sensed_box_on_a_known_corners_turn_is_not_met_with_its_kept_free_arcs():
    # The turn O -> A takes round a known corner: a box dropped on it cuts that corner
    # circle's free arcs, so the arcs kept from the plan before it came must not serve.
    scene = seed_scene()
    start, goal = scene.point("O"), scene.point("A")
    warm = MapPlanner(scene, min_turn_radius=replan_radius(scene))
    cold = MapPlanner(scene, min_turn_radius=replan_radius(scene))
    cold.arc_cache = None
    first = warm.plan(start, 0.8, goal)
    assert first.path is not None
    arc = max((seg for seg in first.path.segments if isinstance(seg, Arc)), key=lambda seg: seg.length)
    mid = np.array(arc.point_at(0.5 * arc.length))
    out = (mid - np.array(arc.center)) / np.linalg.norm(mid - np.array(arc.center))
    c = mid + 3.0 * out  # 3 u outside the turn: within its clearance
    box = (PolygonObstacle("sensed box", tuple(map(tuple, c + np.array([[-2, -2], [2, -2], [2, 2], [-2, 2]])))),)
    a = warm.plan(start, 0.8, goal, box, driving=first.path)
    b = cold.plan(start, 0.8, goal, box, driving=first.path)
    assert a.path is not None and b.path is not None
    assert a.path.segments == b.path.segments and a.path.length > first.path.length + 1e-6


def test_kept_free_arcs_are_the_ones_worked_out_afresh():
    # build_graph's free arcs through a cache warmed on the floor without the box equal
    # those of a graph keeping none, circle by circle, bit for bit; the box sits just
    # outside a kept circle's free arc, within the clearance of it (it cuts that arc)
    scene = seed_scene()
    cache: dict = {}
    build_graph(scene, arc_cache=cache)
    (c, r, *_), arcs = next((k, f) for k, f in cache.items() if not f.whole and len(f.lo))
    gap = (arcs.hi[0] - arcs.lo[0]) % (2 * math.pi)
    mid = arcs.lo[0] + 0.5 * gap
    p = np.array(c) + (r + 0.5 * scene.clearance) * np.array([math.cos(mid), math.sin(mid)])
    box = PolygonObstacle(
        "sensed box", tuple(map(tuple, p + np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])))
    )
    with_box = scene.with_changes(obstacles=scene.obstacles + (box,))
    kept, fresh = build_graph(with_box, arc_cache=cache), build_graph(with_box)
    assert len(kept.circles) == len(fresh.circles)
    cut = 0
    for k in range(len(kept.circles)):
        a, b = kept.free[k], fresh.free[k]
        assert a.whole == b.whole and np.array_equal(a.lo, b.lo) and np.array_equal(a.hi, b.hi)
        cut += kept.circles[k].center == c and kept.circles[k].radius == r and len(b.lo) > len(arcs.lo)
    assert cut == 1  # the box did cut the kept circle's arc in two
