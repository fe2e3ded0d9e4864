"""Touching and overlapping obstacles are planned as their union (issue 24).

The witness is the planner itself run on the obstacles as written
(``RouteParams(merge=False)``): the free space is the same, so the shortest
path must be too, and both paths must pass the independent checker against
the scene as written. The merge itself is checked against shapely's union of
the pieces as written: the same area (symmetric difference zero), no holes,
no corner inside the union, circles untouched.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from arcpath.planner.checker import check_path
from arcpath.planner.geometry import Arc
from arcpath.planner.graph import build_graph
from arcpath.planner.merge import merge_obstacles, merged_scene
from arcpath.planner.plan import Planner
from arcpath.planner.route import RouteParams
from arcpath.planner.scene import CircleObstacle, Obstacle, PolygonObstacle, Scene
from arcpath.planner.scene_io import parse_scene, scene_to_toml

from .strategies import free_point

SIZE = 200.0


def _box(name: str, x0: float, y0: float, x1: float, y1: float) -> PolygonObstacle:
    return PolygonObstacle(name, ((x0, y0), (x1, y0), (x1, y1), (x0, y1)))


def _scene(name: str, obstacles: list[Obstacle], clearance: float = 3.0, turn: float | None = None) -> Scene:
    turn = clearance if turn is None else turn
    return Scene(name, (0.0, 0.0, SIZE, SIZE), clearance, turn, obstacles=tuple(obstacles))


def cell_floor(seed: int, runs: bool) -> Scene:
    """Blocked cells of a seeded 12 x 12 grid (10 u cells), each cell a square
    or each run of cells in a row a rectangle: they touch along collinear
    shared edges and at corners."""
    rng = np.random.default_rng(seed)
    blocked = rng.random((12, 12)) < 0.3
    blocked[[0, -1], :] = blocked[:, [0, -1]] = False
    obstacles: list[Obstacle] = []
    for r in range(12):
        c = 0
        while c < 12:
            if not blocked[r, c]:
                c += 1
                continue
            end = c + 1
            while runs and end < 12 and blocked[r, end]:
                end += 1
            for k in range(c, end) if not runs else (c,):
                stop = end if runs else k + 1
                x0, y0 = 40 + 10 * k, 40 + 10 * r
                obstacles.append(_box(f"cell {len(obstacles) + 1}", x0, y0, 40 + 10 * stop, y0 + 10))
            c = end
    return _scene(f"cells-{seed}-{'runs' if runs else 'squares'}", obstacles)


def chain_floor(seed: int) -> Scene:
    """A touching chain of quads along a seeded zigzag (edges at any angle):
    each quad shares its end edge, vertex for vertex, with the next; plus a
    circle touching one quad (it must stay a circle)."""
    rng = np.random.default_rng(seed)
    xs = np.linspace(30, 170, 9)
    ys = 100 + rng.uniform(-20, 20, size=9)
    half = rng.uniform(3, 6, size=9)
    left, right = [], []
    for k in range(9):
        a = xs[max(k - 1, 0)], ys[max(k - 1, 0)]
        b = xs[min(k + 1, 8)], ys[min(k + 1, 8)]
        t = math.atan2(b[1] - a[1], b[0] - a[0])
        nx, ny = -math.sin(t) * half[k], math.cos(t) * half[k]
        left.append((float(xs[k] + nx), float(ys[k] + ny)))
        right.append((float(xs[k] - nx), float(ys[k] - ny)))
    obstacles: list[Obstacle] = [
        PolygonObstacle(f"link {k + 1}", (right[k], right[k + 1], left[k + 1], left[k])) for k in range(8)
    ]
    assert all(shapely.Polygon(ob.vertices).is_valid for ob in obstacles)  # type: ignore[union-attr]
    # A disc resting on the first link's right edge, at its middle.
    (ax, ay), (bx, by) = right[0], right[1]
    mx, my = (ax + bx) / 2, (ay + by) / 2
    L = math.hypot(bx - ax, by - ay)
    nx, ny = (by - ay) / L, -(bx - ax) / L  # outward (the quads are counter-clockwise)
    obstacles.append(CircleObstacle("disc", (mx + 6 * nx, my + 6 * ny), 6.0))
    return _scene(f"chain-{seed}", obstacles, clearance=2.5)


def ring_floor(seed: int) -> Scene:
    """Rooms of four walls overlapping at the corners (a ring: a union with a
    hole) and a U of three walls, at seeded places; a free-standing box
    inside the closed room."""
    rng = np.random.default_rng(seed)
    obstacles: list[Obstacle] = []
    x0, y0 = rng.uniform(25, 40, size=2)
    w, h, t = rng.uniform(55, 70), rng.uniform(55, 70), rng.uniform(3, 6)
    obstacles += [
        _box("south", x0, y0, x0 + w, y0 + t),
        _box("north", x0, y0 + h - t, x0 + w, y0 + h),
        _box("west", x0, y0, x0 + t, y0 + h),
        _box("east", x0 + w - t, y0, x0 + w, y0 + h),
        _box("inside", x0 + w / 2 - 5, y0 + h / 2 - 5, x0 + w / 2 + 5, y0 + h / 2 + 5),
    ]
    u0, v0 = rng.uniform(110, 120), rng.uniform(100, 115)
    obstacles += [
        _box("u floor", u0, v0, u0 + 50, v0 + 5),
        _box("u left", u0, v0 + 5, u0 + 5, v0 + 55),  # touches the floor along its top edge
        _box("u right", u0 + 44, v0 - 2, u0 + 50, v0 + 55),  # overlaps it
    ]
    return _scene(f"rings-{seed}", obstacles)


def overlap_floor(seed: int) -> Scene:
    """Seeded clusters of 2 to 4 convex and star-shaped polygons round a
    common centre (they overlap), some polygons alone, and circles, one
    overlapping a polygon."""
    rng = np.random.default_rng(seed)
    obstacles: list[Obstacle] = []
    for _cluster in range(5):
        cx, cy = rng.uniform(40, 160, size=2)
        for _ in range(int(rng.integers(1, 5))):
            r = float(rng.uniform(8, 18))
            px, py = cx + rng.uniform(-12, 12), cy + rng.uniform(-12, 12)
            if rng.random() < 0.5:
                pts = rng.uniform(-r, r, size=(10, 2)) + (px, py)
                verts = [tuple(map(float, v)) for v in shapely.MultiPoint(pts).convex_hull.exterior.coords[:-1]]
            else:
                k = int(rng.integers(5, 8))
                ang = np.sort(rng.uniform(0, 2 * math.pi, size=k))
                rad = rng.uniform(0.4 * r, r, size=k)
                verts = [(float(px + q * math.cos(a)), float(py + q * math.sin(a))) for a, q in zip(ang, rad)]
            if shapely.Polygon(verts).is_valid and shapely.Polygon(verts).area > 20:
                obstacles.append(PolygonObstacle(f"poly {len(obstacles) + 1}", tuple(verts)))
    first = obstacles[0]
    assert isinstance(first, PolygonObstacle)
    obstacles.append(CircleObstacle("on poly 1", first.vertices[0], 5.0))
    obstacles.append(CircleObstacle("free disc", (float(rng.uniform(20, 180)), 185.0), 6.0))
    return _scene(f"overlaps-{seed}", obstacles)


def _shape(ob: Obstacle):
    if isinstance(ob, CircleObstacle):
        return shapely.Point(ob.center).buffer(ob.radius, quad_segs=64)
    return shapely.Polygon(ob.vertices)


def _convex_corners(ob: PolygonObstacle) -> list[tuple[float, float]]:
    """Convex corners of a counter-clockwise polygon (the only ones a path may bend at)."""
    v = ob.vertices
    out = []
    for i in range(len(v)):
        (ax, ay), (bx, by), (cx, cy) = v[i - 1], v[i], v[(i + 1) % len(v)]
        cross = (bx - ax) * (cy - by) - (by - ay) * (cx - bx)
        if cross > 1e-9 * math.hypot(bx - ax, by - ay) * math.hypot(cx - bx, cy - by):
            out.append(v[i])
    return out


FLOORS = [
    *(cell_floor(s, runs) for s in (1, 2, 3) for runs in (False, True)),
    *(chain_floor(s) for s in (3, 4, 5)),
    *(ring_floor(s) for s in (5, 6, 7)),
    *(overlap_floor(s) for s in (8, 11, 15, 17)),
]


@pytest.mark.parametrize("scene", FLOORS, ids=lambda s: s.name)
def test_merge_keeps_the_free_space_and_drops_the_inner_corners(scene: Scene) -> None:
    merged = merge_obstacles(scene.obstacles)
    polys = [ob for ob in merged if isinstance(ob, PolygonObstacle)]
    # Circles are never polygonised: the same objects, in the same order.
    assert [ob for ob in merged if isinstance(ob, CircleObstacle)] == [
        ob for ob in scene.obstacles if isinstance(ob, CircleObstacle)
    ]
    written = shapely.union_all([_shape(ob) for ob in scene.obstacles if isinstance(ob, PolygonObstacle)])
    pieces = [shapely.Polygon(ob.vertices) for ob in polys]
    assert all(p.is_valid and not p.interiors for p in pieces)
    union = shapely.union_all(pieces)
    assert union.symmetric_difference(written).area <= 1e-9 * written.area
    assert sum(p.area for p in pieces) == pytest.approx(written.area, rel=1e-12)  # no overlaps left
    # No two pieces overlap or touch unless they are cuts of one union (a hole
    # split): so far fewer pieces than written here.
    assert len(polys) < sum(isinstance(ob, PolygonObstacle) for ob in scene.obstacles)
    # Every corner lies on the union's boundary, none inside it, and fewer
    # are left than were written (those inside the union or on a shared edge).
    corners = [c for ob in polys for c in _convex_corners(ob)]
    assert max(written.boundary.distance(shapely.Point(c)) for c in corners) <= 1e-9
    before = [c for ob in scene.obstacles if isinstance(ob, PolygonObstacle) for c in _convex_corners(ob)]
    assert len(corners) < len(before)


def _route(scene: Scene, seed: int, n: int) -> list[tuple[float, float]]:
    rng = np.random.default_rng(seed)
    points = []
    while len(points) < n:
        p = free_point(scene, rng, margin=1.0)
        assert p is not None
        points.append(p)
    return points


@pytest.mark.parametrize("scene", FLOORS, ids=lambda s: s.name)
def test_merged_floor_plans_the_same_path(scene: Scene) -> None:
    points = _route(scene, 100 + FLOORS.index(scene), 4)
    planner = Planner(scene)
    merged = planner.plan(points, check=False)
    written = Planner(scene, RouteParams(merge=False)).plan(points, check=False)
    assert merged.length == pytest.approx(written.length, rel=1e-9, abs=1e-9)
    for res in (merged, written):
        report = check_path(res.path, scene, res.points)
        assert report.ok, report.findings
    # It did plan on the union, with fewer circles, and the path bends at a
    # corner of a merged piece (so the comparison is not idle).
    union = [ob for ob in planner.graph.scene.obstacles if ob not in scene.obstacles]
    assert union and len(planner.graph.scene.obstacles) < len(scene.obstacles)
    assert len(planner.graph.circles) < len(build_graph(scene, merge=False).circles)
    pieces = shapely.union_all([_shape(ob) for ob in union])
    assert any(
        pieces.distance(shapely.Point(seg.center)) < 1e-9 for seg in merged.path.segments if isinstance(seg, Arc)
    )


def test_ring_room_inside_is_planned_round_the_inner_box() -> None:
    """Both points inside the closed room of four overlapping walls: the union
    has a hole, and the path stays inside it, round the box in the middle."""
    scene = ring_floor(5)
    south, north = scene.obstacle("south"), scene.obstacle("north")
    box = scene.obstacle("inside")
    assert isinstance(south, PolygonObstacle) and isinstance(north, PolygonObstacle)
    assert isinstance(box, PolygonObstacle)
    bx0, by0, bx1, by1 = box.bbox
    y0 = south.bbox[3]
    y1 = north.bbox[1]
    a, b = ((bx0 + bx1) / 2, (y0 + by0) / 2), ((bx0 + bx1) / 2, (by1 + y1) / 2)
    merged = Planner(scene).plan([a, b], check=False)
    written = Planner(scene, RouteParams(merge=False)).plan([a, b], check=False)
    assert merged.length == pytest.approx(written.length, rel=1e-9, abs=1e-9)
    assert check_path(merged.path, scene, merged.points).ok
    west, east = scene.obstacle("west"), scene.obstacle("east")
    assert isinstance(west, PolygonObstacle) and isinstance(east, PolygonObstacle)
    room = shapely.box(west.bbox[2], y0, east.bbox[0], y1)
    assert room.buffer(1e-9).contains(shapely.LineString(merged.path.sample(0.5)))


@pytest.mark.parametrize("base", [cell_floor(2, runs=True), ring_floor(6), overlap_floor(11)], ids=lambda s: s.name)
def test_wider_turns_plan_the_same_path(base: Scene) -> None:
    """Turns wider than the clearance (ring circles at every corner): the same path too."""
    scene = base.with_changes(min_turn_radius=5.0)
    points = _route(scene, 7, 3)
    merged = Planner(scene).plan(points, check=False)
    written = Planner(scene, RouteParams(merge=False)).plan(points, check=False)
    assert merged.length == pytest.approx(written.length, rel=1e-9, abs=1e-9)
    assert check_path(merged.path, scene, merged.points).ok


def test_seed_squares_10_and_11_merge_and_the_tour_stays(seed: Scene) -> None:
    """The seed's squares 10 and 11 share a piece of edge (y = 600): the merge
    makes them one L, the rest stays as written, and the tour's length is the
    one planned on the obstacles as written (the pinned figure of
    tests/test_route.py, which plans on the merged floor)."""
    merged = merge_obstacles(seed.obstacles)
    assert [ob.name for ob in merged if ob not in seed.obstacles] == ["square 10 and 1 more"]
    assert len(merged) == len(seed.obstacles) - 1
    route = [seed.point(n) for n in "OABCO"]
    written = Planner(seed, RouteParams(merge=False)).plan(route)
    assert written.length == pytest.approx(2730.0089, abs=1e-3)
    assert Planner(seed).plan(route).length == pytest.approx(written.length, rel=1e-9)


def test_separate_obstacles_are_left_as_written() -> None:
    a = PolygonObstacle("a", ((0, 0), (1, 0), (1, 1), (0, 1)))
    b = PolygonObstacle("b", ((1 + 1e-9, 0), (2, 0), (2, 1), (1 + 1e-9, 1)))  # a gap: not merged
    c = CircleObstacle("c", (1.5, 2.0), 1.0)  # touches b: stays a circle, b stays b
    assert merge_obstacles([a, b, c]) == (a, b, c)
    scene = _scene("apart", [a, b, c])
    assert merged_scene(scene) is scene


HAND_WRITTEN = """
name = "two rooms"
bounds = [0, 0, 120, 80]
clearance = 2.0
min_turn_radius = 2.0

[points]
A = [10, 40]
B = [110, 40]

[[obstacles]]
name = "west wall"
polygon = [[40, 0], [44, 0], [44, 35], [40, 35]]

[[obstacles]]
name = "west wall top"
polygon = [[40, 45], [44, 45], [44, 80], [40, 80]]

[[obstacles]]
name = "corridor north"
polygon = [[44, 45], [80, 45], [80, 49], [44, 49]]

[[obstacles]]
name = "corridor south"
polygon = [[44, 31], [80, 31], [80, 35], [44, 35]]

[[obstacles]]
name = "east wall"
polygon = [[76, 0], [80, 0], [80, 31], [76, 31]]

[[obstacles]]
name = "pillar"
circle = { center = [82, 47], radius = 2 }
"""


def test_hand_written_walls_load_as_written_and_plan_as_one() -> None:
    """A floor typed by hand (walls meeting flush, as a drawing's do): the
        loaded scene and its file keep every wall and name, the graph is built on
    X, and the path
        is the one planned on the walls as written."""
    scene = parse_scene(HAND_WRITTEN, "two-rooms.toml")
    assert [ob.name for ob in scene.obstacles][:2] == ["west wall", "west wall top"]
    assert parse_scene(scene_to_toml(scene), "again.toml") == scene
    graph = Planner(scene).graph
    assert [ob.name for ob in graph.scene.obstacles] == [
        "west wall and 2 more",
        "west wall top and 1 more",
        "pillar",
    ]
    area = [shapely.union_all([_shape(ob) for ob in s.obstacles]) for s in (scene, graph.scene)]
    assert area[0].symmetric_difference(area[1]).area <= 1e-9
    route = [scene.point("A"), scene.point("B")]
    merged = Planner(scene).plan(route)
    written = Planner(scene, RouteParams(merge=False)).plan(route)
    assert merged.length == pytest.approx(written.length, rel=1e-9)


def test_components_match_scipy_on_random_graphs():
    """The union-find that groups touching polygons (no SciPy in a plan's process) against
    SciPy's connected components, on seeded random graphs sparse to dense, and no edges."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from arcpath.planner.merge import components

    rng = np.random.default_rng(7)
    for n, m in [(1, 0), (5, 0), (30, 10), (30, 40), (200, 150), (200, 2000)]:
        a, b = rng.integers(0, n, size=(2, m))
        ours = np.array(components(n, a, b))
        _, theirs = connected_components(coo_matrix((np.ones(m), (a, b)), shape=(n, n)), directed=False)
        # the same partition: equal labels exactly where SciPy's are equal
        assert np.array_equal(ours[:, None] == ours[None, :], theirs[:, None] == theirs[None, :])
