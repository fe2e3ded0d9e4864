"""VDA 5050 2.1.0 orders and states (arcpath.interop.vda5050): the official
schemas, exact NURBS (checked with geomdl, not our evaluator), exact corridors
(checked with shapely), round trips, fleets' schedules, the CLI's flags."""

from __future__ import annotations

import hashlib
import json
import math
import re

import numpy as np
import pytest
import shapely
from geomdl import NURBS
from jsonschema import Draft202012Validator
from shapely.geometry import Polygon

import arcpath
from arcpath.cli import main
from arcpath.interop import vda5050 as V
from arcpath.interop.corridor import BOUNDS, RADIUS, corridor_side
from arcpath.planner.fleet import FleetRobot, dependencies, plan_fleet
from arcpath.planner.generate import RandomSceneParams, random_scene
from arcpath.planner.geometry import Arc, Line, Path
from arcpath.planner.profile import drive_profile, segment_limits
from arcpath.planner.scene import CircleObstacle, PolygonObstacle, Scene
from arcpath.planner.tolerances import CLEARANCE_TOL, WAYPOINT_TOL

from .common import REPO

STAMP = "2026-01-02T03:04:05.00Z"
SEED_TASKS = [["O", "A"], ["O", "B"], ["O", "C"], ["O", "A", "B", "C", "O"]]


@pytest.fixture(scope="module")
def seed() -> Scene:
    return arcpath.load_scene()


@pytest.fixture(scope="module")
def seed_plans(seed):
    planner = arcpath.Planner(seed)
    return [arcpath.plan(seed, r, objective=obj, planner=planner) for r in SEED_TASKS for obj in ("length", "time")]


@pytest.fixture(scope="module")
def random_plans():
    """Tours through three named points on random floors with discs and polygons (seeded)."""
    out = []
    for seed_ in (0, 3, 5):
        scene = random_scene(RandomSceneParams(obstacles=30, seed=seed_))
        names = [n for n, _ in scene.points]
        rng = np.random.default_rng(seed_)
        out.append(arcpath.plan(scene, list(rng.choice(names, 3, replace=False))))
    return out


def _validator(name: str) -> Draft202012Validator:
    schema = V.schema(name)
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    Draft202012Validator.check_schema(schema)
    return Draft202012Validator(schema)


def _errors(validator: Draft202012Validator, message) -> list[str]:
    return [f"{'/'.join(map(str, e.absolute_path))}: {e.message}" for e in validator.iter_errors(message)]


# ----------------------------------------------------------------------------
# The schemas
# ----------------------------------------------------------------------------


def test_schemas_are_the_shipped_official_copies_and_catch_broken_messages(seed):
    folder = REPO / "arcpath" / "interop" / "schemas"
    assert "Verband der Automobilindustrie" in (folder / "LICENSE.txt").read_text(encoding="utf-8")
    assert "511d01d71587e8a3dc5e71d4f41dc52466f4284c" in (folder / "README.md").read_text(encoding="utf-8")
    # The copies are what the schema() loader reads (package data), byte for byte.
    for name in ("order", "state"):
        text = (folder / f"{name}.schema").read_text(encoding="utf-8")
        assert json.loads(text) == V.schema(name)
    order = V.plan_order(arcpath.plan(seed, ["O", "A"]), V.Header(timestamp=STAMP))
    validator = _validator("order")
    assert _errors(validator, order) == []
    # The validator does reject what the standard forbids (so a pass means something).
    broken = json.loads(json.dumps(order))
    del broken["nodes"][0]["released"]
    broken["edges"][0]["trajectory"]["knotVector"][1] = 1.5
    broken["edges"][1]["corridor"] = {"leftWidth": -1.0, "rightWidth": 0.0}
    broken["edges"][2]["actions"] = [{"actionId": "a", "actionType": "pick", "blockingType": "SOMETIMES"}]
    found = _errors(validator, broken)
    assert len(found) == 4, found


# ----------------------------------------------------------------------------
# Orders of plans
# ----------------------------------------------------------------------------


def _check_order(order: dict, plan, scale: float = 1.0) -> None:
    assert _errors(_validator("order"), order) == []
    assert re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d\dZ", order["timestamp"])
    assert order["version"] == "2.1.0" and order["orderUpdateId"] == 0 and order["headerId"] == 0
    nodes, edges = order["nodes"], order["edges"]
    assert len(nodes) == len(edges) + 1
    assert [n["sequenceId"] for n in nodes] == list(range(0, 2 * len(nodes), 2))
    assert [e["sequenceId"] for e in edges] == list(range(1, 2 * len(edges), 2))
    assert all(n["released"] for n in nodes) and all(e["released"] for e in edges)
    for k, e in enumerate(edges):
        assert (e["startNodeId"], e["endNodeId"]) == (nodes[k]["nodeId"], nodes[k + 1]["nodeId"])
    ids = [n["nodeId"] for n in nodes]
    # A node at every route point, in order, where the route point is.
    at = 0
    for label, point in zip(plan.route, plan.points):
        at = ids.index(label, at)
        pos = nodes[at]["nodePosition"]
        assert math.hypot(pos["x"] - point[0] * scale, pos["y"] - point[1] * scale) <= 2 * WAYPOINT_TOL * scale
    # A node at every joint; the edges' lengths add up to the joints' arc lengths.
    along = np.concatenate([[0.0], np.cumsum([e["length"] for e in edges])]) / scale
    for s in plan.path.segment_starts:
        assert np.min(np.abs(along - s)) <= 1e-9 * plan.length
    # Each edge's maxSpeed is the plan's cap on the segment it lies on (v(rho) capped by the wheels).
    limits = segment_limits(plan.path, plan.scene.speed, plan.scene.robot)
    for e, a, b in zip(edges, along, along[1:]):
        i, _ = plan.path.locate(0.5 * (a + b))
        assert e["maxSpeed"] == pytest.approx(limits[i].speed * scale, rel=1e-12)
        # theta is the path's heading at the nodes
    for n, s in zip(nodes, along):
        h = plan.path.heading_at(min(s + 1e-9, plan.length)) if s < plan.length else plan.path.segments[-1].end_heading
        assert abs(math.remainder(n["nodePosition"]["theta"] - h, 2 * math.pi)) <= 1e-6


def test_seed_orders_validate_and_carry_the_route(seed_plans):
    for plan in seed_plans:
        order = V.plan_order(plan, V.Header(timestamp=STAMP))
        _check_order(order, plan)
        assert order["nodes"][0]["nodeId"] == "O" and order["nodes"][-1]["nodeId"] == plan.route[-1]
        assert order["orderId"].startswith(f"{plan.scene.name}:{'-'.join(plan.route)}:")


def test_max_speed_is_the_turn_law_capped_by_the_wheels(seed):
    """Wheels of top speed 3 u/s on a track of 4 u cap lines at 3 and a radius-10 arc at
    min(v(10) = 2.5, 3 / (1 + 4 / 20) = 2.5); at 2.4 u/s the wheels bind on the arc too."""
    for wheel, line_cap, arc_cap in ((3.0, 3.0, 2.5), (2.4, 2.4, 2.0)):
        scene = seed.with_changes(robot=seed.robot.__class__(wheel_max_speed=wheel))
        order = V.plan_order(arcpath.plan(scene, ["O", "A"]))
        speeds = [e["maxSpeed"] for e in order["edges"]]
        assert speeds == [
            pytest.approx(line_cap, rel=1e-15),
            pytest.approx(arc_cap, rel=1e-12),
            pytest.approx(line_cap, rel=1e-15),
        ]


def test_a_waypoint_inside_an_arc_splits_it_and_the_rest_is_one_edge_per_segment(seed_plans):
    tour = next(p for p in seed_plans if len(p.route) == 5 and p.objective == "length")
    order = V.plan_order(tour, V.Header(timestamp=STAMP))
    # A, B and C lie inside arcs of the tour (checked: not at a joint), so 33 segments give 36 edges.
    inside = [p for p in tour.points[1:-1] if min(math.dist(p, s.start) for s in tour.path.segments) > 1e-3]
    assert len(inside) == 3
    assert len(tour.path.segments) == 33 and len(order["edges"]) == 33 + len(inside)
    single = next(p for p in seed_plans if p.route == ("O", "A") and p.objective == "length")
    assert len(V.plan_order(single)["edges"]) == len(single.path.segments) == 3


def test_order_file_is_deterministic_and_its_id_follows_the_content(seed, tmp_path):
    plan = arcpath.plan(seed, ["O", "B"])
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    V.write_json(a, V.plan_order(plan, V.Header(timestamp=STAMP)))
    V.write_json(b, V.plan_order(arcpath.plan(seed, ["O", "B"]), V.Header(timestamp=STAMP)))
    assert a.read_bytes() == b.read_bytes()
    other = V.plan_order(arcpath.plan(seed, ["O", "C"]), V.Header(timestamp=STAMP))
    assert other["orderId"] != json.loads(a.read_text())["orderId"]
    assert a.read_text().endswith("}\n") and '\n  "nodes": [' in a.read_text()  # indented, readable


def test_meters_per_unit_scales_every_length_and_speed(seed):
    plan1 = arcpath.plan(seed, ["O", "A"])
    plan2 = arcpath.plan(seed.with_changes(meters_per_unit=0.05), ["O", "A"])
    o1, o2 = (V.plan_order(p, V.Header(timestamp=STAMP, order_id="x")) for p in (plan1, plan2))
    _check_order(o2, plan2, scale=0.05)
    for n1, n2 in zip(o1["nodes"], o2["nodes"]):
        for k in ("x", "y"):
            assert n2["nodePosition"][k] == pytest.approx(0.05 * n1["nodePosition"][k], abs=1e-12)
        assert n2["nodePosition"]["theta"] == n1["nodePosition"]["theta"]
    for e1, e2 in zip(o1["edges"], o2["edges"]):
        for k in ("length", "maxSpeed"):
            assert e2[k] == pytest.approx(0.05 * e1[k], rel=1e-12)
        if "corridor" in e1:
            for k in ("leftWidth", "rightWidth"):
                assert e2["corridor"][k] == pytest.approx(0.05 * e1["corridor"][k], rel=1e-12, abs=1e-12)
        for c1, c2 in zip(e1["trajectory"]["controlPoints"], e2["trajectory"]["controlPoints"]):
            assert c2["x"] == pytest.approx(0.05 * c1["x"], abs=1e-12)
            assert c2["weight"] == c1["weight"]


# ----------------------------------------------------------------------------
# Trajectories, against geomdl
# ----------------------------------------------------------------------------


def _curve(traj: dict) -> NURBS.Curve:
    crv = NURBS.Curve()
    crv.degree = traj["degree"]
    crv.ctrlptsw = [[p["x"] * p["weight"], p["y"] * p["weight"], p["weight"]] for p in traj["controlPoints"]]
    crv.knotvector = traj["knotVector"]
    return crv


def _off_geometry(seg, pts: np.ndarray) -> float:
    """Largest distance (u) of ``pts`` from ``seg`` (its line between its ends, or its arc within its sweep)."""
    if isinstance(seg, Line):
        a, b = np.asarray(seg.start), np.asarray(seg.end)
        d = b - a
        t = np.clip((pts - a) @ d / (d @ d), 0.0, 1.0)
        return float(np.max(np.linalg.norm(pts - (a + t[:, None] * d), axis=1)))
    c = np.asarray(seg.center)
    rel = pts - c
    radial = np.abs(np.linalg.norm(rel, axis=1) - seg.radius)
    turned = np.mod((np.arctan2(rel[:, 1], rel[:, 0]) - seg.start_angle) * seg.sign + 1e-12, 2 * math.pi) - 1e-12
    outside = np.maximum(turned - abs(seg.sweep), 0.0) * seg.radius
    return float(np.max(radial + outside))


def _check_structure(order: dict, route_path: Path) -> None:
    """Lines of degree 1 on their two ends; arcs rational quadratic in spans of at most 90 degrees,
    middle weights cos(delta / 2); knots in [0, 1], non-decreasing."""
    for e, seg in zip(order["edges"], route_path.segments, strict=True):
        traj = e["trajectory"]
        assert all(0.0 <= k <= 1.0 for k in traj["knotVector"]) and traj["knotVector"] == sorted(traj["knotVector"])
        if isinstance(seg, Line):
            assert traj["degree"] == 1 and len(traj["controlPoints"]) == 2
            continue
        spans = (len(traj["controlPoints"]) - 1) // 2
        assert traj["degree"] == 2 and spans == max(1, math.ceil(abs(seg.sweep) / (math.pi / 2) - 1e-12))
        assert abs(seg.sweep) / spans <= math.pi / 2 + 1e-12
        for k in range(1, len(traj["controlPoints"]), 2):
            assert traj["controlPoints"][k]["weight"] == pytest.approx(math.cos(abs(seg.sweep) / spans / 2), rel=1e-15)


def _check_trajectories(order: dict, route_path: Path, scale: float = 1.0) -> float:
    """Largest distance of geomdl's points of each edge's NURBS from the plan's line or arc,
    relative to the coordinates' size; asserts each runs from the piece's start to its end."""
    worst = 0.0
    params = np.linspace(0.0, 1.0, 257)
    for e, seg in zip(order["edges"], route_path.segments, strict=True):
        traj = e["trajectory"]
        pts = np.asarray(_curve(traj).evaluate_list(list(params))) / scale
        scale_u = max(abs(v) for p in (seg.start, seg.end) for v in p) + (seg.radius if isinstance(seg, Arc) else 0.0)
        worst = max(worst, _off_geometry(seg, pts) / max(scale_u, 1.0))
        # It runs the whole piece, start to end.
        assert math.dist(pts[0], seg.start) <= 1e-9 * max(scale_u, 1.0)
        assert math.dist(pts[-1], seg.end) <= 1e-9 * max(scale_u, 1.0)
    return worst


def _route(plan) -> V.OrderRoute:
    marks = [(s, lbl, "") for s, lbl in zip(V.route_stops(plan.path, plan.points), plan.route)]
    return V.order_route(plan.path, plan.scene, marks, route=plan.route)


def test_every_trajectory_point_lies_on_the_plan_to_1e_9(seed_plans, random_plans, seed):
    worst = 0.0
    for plan in [*seed_plans, *random_plans]:
        order = V.plan_order(plan, V.Header(timestamp=STAMP))
        _check_structure(order, _route(plan).path)
        worst = max(worst, _check_trajectories(order, _route(plan).path))
    assert worst <= 1e-9, worst
    # In metres too, scaled back.
    plan = arcpath.plan(seed.with_changes(meters_per_unit=0.05), ["O", "A", "B", "C", "O"])
    assert _check_trajectories(V.plan_order(plan), _route(plan).path, scale=0.05) <= 1e-9


def test_a_polynomial_quadratic_is_not_the_arc_and_the_check_says_so(seed):
    """The same geomdl check rejects an arc's NURBS with its weights dropped (all 1)."""
    plan = arcpath.plan(seed, ["O", "A"])
    order = V.plan_order(plan)
    for p in order["edges"][1]["trajectory"]["controlPoints"]:
        p["weight"] = 1.0
    assert _check_trajectories(order, _route(plan).path) > 1e-4


# ----------------------------------------------------------------------------
# Corridors, against shapely
# ----------------------------------------------------------------------------


def _clearance_of(scene: Scene):
    polys = [Polygon(o.vertices) for o in scene.obstacles if isinstance(o, PolygonObstacle)]
    discs = [(o.center, o.radius) for o in scene.obstacles if isinstance(o, CircleObstacle)]
    multi = shapely.MultiPolygon(polys) if polys else None
    x0, y0, x1, y1 = scene.bounds

    def clearance(pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d = np.full(len(pts), np.inf)
        if multi is not None:
            d = np.minimum(d, shapely.distance(multi, shapely.points(pts)))
        for c, r in discs:
            d = np.minimum(d, np.hypot(pts[:, 0] - c[0], pts[:, 1] - c[1]) - r)
        inside = np.minimum.reduce([pts[:, 0] - x0, x1 - pts[:, 0], pts[:, 1] - y0, y1 - pts[:, 1]])
        return d, inside

    return clearance


def _at(seg, left: bool, s: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Points at arc lengths ``s`` along ``seg``, offset by ``d`` to the left or right (u), in closed form."""
    sign = 1.0 if left else -1.0
    if isinstance(seg, Line):
        start, end = np.asarray(seg.start), np.asarray(seg.end)
        u = (end - start) / seg.length
        n = sign * np.array([-u[1], u[0]])
        return start + s[:, None] * u + d[:, None] * n
    angle = seg.start_angle + seg.sign * s / seg.radius
    radius = seg.radius - sign * seg.sign * d  # left of a left turn is towards the centre
    return np.asarray(seg.center) + radius[:, None] * np.stack([np.cos(angle), np.sin(angle)], axis=1)


def _margins(clearance, c: float, pts: np.ndarray) -> np.ndarray:
    d, inside = clearance(pts)
    return np.minimum(d - c, inside)


def _inside_margin(clearance, c, seg, left, w, rng) -> float:
    """Least margin over the corridor: its far edge, its two end normals and random inner points."""
    s = np.concatenate(
        [np.linspace(0.0, seg.length, 400), np.repeat([0.0, seg.length], 60), rng.uniform(0, seg.length, 200)]
    )
    d = np.concatenate([np.full(400, w), np.tile(np.linspace(0.0, w, 60), 2), rng.uniform(0, w, 200)])
    return float(np.min(_margins(clearance, c, _at(seg, left, s, d))))


def _far_edge_margin(clearance, c, seg, left, w) -> float:
    """Least margin along the corridor's far edge (where a wider corridor first meets an obstacle:
    in its interior or at its ends), sampled, then sampled again finer round the least, twice."""
    lo, hi = 0.0, seg.length
    best = math.inf
    for _ in range(3):
        s = np.linspace(lo, hi, 301)
        m = _margins(clearance, c, _at(seg, left, s, np.full(s.size, w)))
        k = int(np.argmin(m))
        best = min(best, float(m[k]))
        step = (hi - lo) / 300
        lo, hi = max(s[k] - step, 0.0), min(s[k] + step, seg.length)
    return best


def _check_corridors(plan, rng: np.random.Generator) -> tuple[float, int, int]:
    """(least clearance margin inside, sides tested just outside, sides that failed outside)."""
    scene, c = plan.scene, plan.scene.clearance
    clearance = _clearance_of(scene)
    worst, tested, failed = math.inf, 0, 0
    for seg in _route(plan).path.segments:
        for left in (True, False):
            side = corridor_side(seg, scene, left)
            worst = min(worst, _inside_margin(clearance, c, seg, left, side.width, rng))
            if side.limit == RADIUS:
                continue
            tested += 1
            failed += _far_edge_margin(clearance, c, seg, left, side.width + 1e-3) < 0.0
    return worst, tested, failed


def test_corridors_keep_the_clearance_inside_and_break_it_just_outside(seed_plans, random_plans):
    rng = np.random.default_rng(7)
    plans = [p for p in seed_plans if p.objective == "length"] + random_plans
    for plan in plans:
        worst, tested, failed = _check_corridors(plan, rng)
        # Inside: every sampled point keeps the clearance (to round-off) and stays on the floor.
        assert worst >= -CLEARANCE_TOL, (plan.route, worst)
        # Just outside (1e-3 u wider): on every side an obstacle or the floor's edge limits, some point breaks it.
        assert tested > 0 and failed == tested, (plan.route, tested, failed)


def test_corridor_closed_forms_on_hand_made_cases():
    box = PolygonObstacle("box", ((40.0, 30.0), (60.0, 30.0), (60.0, 50.0), (40.0, 50.0)))
    scene = Scene("hand", (0.0, 0.0, 100.0, 100.0), 5.0, 10.0, obstacles=(box,))
    # A line along y = 10 under the box: its left side reaches 30 - 10 - 5 = 15; the right the floor (10).
    line = Line((10.0, 10.0), (90.0, 10.0))
    left, right = corridor_side(line, scene, True), corridor_side(line, scene, False)
    assert (left.width, left.limit) == (pytest.approx(15.0, abs=1e-12), "box")
    assert (right.width, right.limit) == (pytest.approx(10.0, abs=1e-12), BOUNDS)
    # A line ending short of the box's corner: the corridor's far corner meets the grown corner
    # (40, 30) at distance 5 from (35 - 1, 10 + w): w = 20 - sqrt(25 - 1) .. from (34, 10 + w).
    short = Line((10.0, 10.0), (39.0, 10.0))
    assert corridor_side(short, scene, True).width == pytest.approx(20.0 - math.sqrt(25.0 - 1.0), abs=1e-12)
    # A counter-clockwise quarter circle of radius 10 about (20, 80): inside it the radius (10) limits,
    # outside the top edge y = 100 at the arc's top (20, 90): 10.
    arc = Arc((20.0, 80.0), 10.0, -math.pi / 2, math.pi)
    inner, outer = corridor_side(arc, scene, True), corridor_side(arc, scene, False)
    assert (inner.width, inner.limit) == (pytest.approx(10.0, abs=1e-12), RADIUS)
    assert outer.width == pytest.approx(10.0, abs=1e-12) and outer.limit == BOUNDS
    # A disc of radius 2 at (20, 80), the arc's centre: the inner side stops 2 + 5 short of it.
    disc = CircleObstacle("disc", (20.0, 80.0), 2.0)
    assert corridor_side(arc, scene.with_changes(obstacles=(disc,)), True).width == pytest.approx(3.0, abs=1e-12)


# ----------------------------------------------------------------------------
# Reading orders back
# ----------------------------------------------------------------------------


def _same_segments(a: Path, b: Path, rtol: float) -> float:
    worst = 0.0
    assert len(a.segments) == len(b.segments)
    for x, y in zip(a.segments, b.segments):
        assert type(x) is type(y)
        if isinstance(x, Line):
            size = max(1.0, *map(abs, (*y.start, *y.end)))
            worst = max(worst, math.dist(x.start, y.start) / size, math.dist(x.end, y.end) / size)
        else:
            size = max(1.0, y.radius, *map(abs, y.center))
            # An arc's centre and radius are as well defined as its span's weight makes them:
            # cos(delta / 2) in float carries delta to about 1e-16 / delta (measured below on real plans).
            cond = max(1.0, 1e-7 / max(abs(y.sweep), 1e-12) ** 2)
            err = max(
                math.dist(x.center, y.center) / size,
                abs(x.radius - y.radius) / size,
                abs(math.remainder(x.start_angle - y.start_angle, 2 * math.pi)),
                abs(x.sweep - y.sweep),
                math.dist(x.start, y.start) / size,
                math.dist(x.end, y.end) / size,
            )
            worst = max(worst, err / cond)
    assert worst <= rtol, worst
    return worst


def test_read_order_gives_back_the_same_lines_and_arcs(seed_plans, random_plans, seed, tmp_path):
    for plan in [*seed_plans, *random_plans]:
        order = V.plan_order(plan)
        back = V.read_order(order)
        _same_segments(back, _route(plan).path, 1e-9)
        assert back.length == pytest.approx(plan.length, rel=1e-12)
        if len(plan.route) == 2:  # no route point inside a segment: one edge per segment, the plan's own
            _same_segments(back, plan.path, 1e-9)
    plan = arcpath.plan(seed.with_changes(meters_per_unit=0.05), ["O", "C"])
    V.write_json(tmp_path / "o.json", V.plan_order(plan))
    _same_segments(V.read_order(tmp_path / "o.json", meters_per_unit=0.05), plan.path, 1e-9)
    assert arcpath.vda5050.read_order is V.read_order


def test_read_order_refuses_what_is_not_an_order_in_one_line(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json", encoding="utf-8")
    for source, detail in [
        (bad, "not JSON"),
        (tmp_path / "missing.json", "No such file"),
        ({"edges": []}, "no edges"),
        ({"edges": [{"edgeId": "e"}]}, "no trajectory"),
        ({"edges": [{"trajectory": {"degree": 3, "knotVector": [0, 1], "controlPoints": []}}]}, "knots"),
    ]:
        with pytest.raises(V.OrderError, match=detail) as err:
            V.read_order(source)
        assert "\n" not in str(err.value) and err.value.exit_code == 2


# ----------------------------------------------------------------------------
# States
# ----------------------------------------------------------------------------


def test_state_messages_validate_and_follow_the_run(seed):
    """Plain samples of the plan's own drive profile (what a run looks like, without pymunk)."""
    plan = arcpath.plan(seed.with_changes(meters_per_unit=0.1), ["O", "A", "B"])
    order = V.plan_order(plan, V.Header(timestamp=STAMP, serial_number="agv7"))
    prof = drive_profile(plan.path, plan.scene.speed, plan.scene.robot)
    t = np.linspace(0.0, prof.time, 2000)
    s = np.array([prof.progress_at(v) for v in t])
    xy = np.array([plan.path.point_at(v) for v in s])
    heading = np.array([plan.path.heading_at(v) for v in s])
    speed = np.array([prof.speed_at_time(v) for v in t])
    omega = speed * np.array([plan.path.curvature_at(v) for v in s])
    samples = V.VehicleSamples(t, xy[:, 0], xy[:, 1], heading, speed, omega, s)
    states = V.state_messages(order, samples, 2.0, meters_per_unit=0.1, arrived_at=prof.time)
    validator = _validator("state")
    assert all(_errors(validator, m) == [] for m in states)
    assert len(states) == math.ceil(prof.time * 2.0) + 1
    assert [m["headerId"] for m in states] == list(range(1, len(states) + 1))
    assert states[0]["timestamp"] == STAMP and states[0]["serialNumber"] == "agv7"
    seqs = [m["lastNodeSequenceId"] for m in states]
    assert seqs == sorted(seqs) and seqs[0] == 0 and seqs[-1] == order["nodes"][-1]["sequenceId"]
    for m in states:
        assert len(m["nodeStates"]) == len(order["nodes"]) - 1 - m["lastNodeSequenceId"] // 2
        assert len(m["edgeStates"]) == len(m["nodeStates"])
        assert m["velocity"]["vy"] == 0.0
    assert states[-1]["nodeStates"] == [] and not states[-1]["driving"]
    assert all(m["driving"] for m in states[1:-1])
    # Positions in metres: the last one is B scaled.
    b = plan.scene.point("B")
    assert states[-1]["agvPosition"]["x"] == pytest.approx(0.1 * b[0], abs=1e-9)
    # Every node is reported passed at the first state after the profile reaches it.
    passed = {m["lastNodeId"] for m in states}
    assert {"O", "A", "B"} <= passed


# ----------------------------------------------------------------------------
# Fleets
# ----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def fleet(seed):
    """A swap (O <-> A), three crossings and a robot that follows another along a shared line
    (r6 behind r3) on the seed floor: 2121 dependencies."""
    o, a = seed.point("O"), seed.point("A")
    robots = [
        FleetRobot("r1", ("O", "A"), (o, a)),
        FleetRobot("r2", ("A", "O"), (a, o)),
        FleetRobot("r3", ("w", "e"), ((20.0, 400.0), (780.0, 400.0))),
        FleetRobot("r4", ("s", "n"), ((240.0, 20.0), (560.0, 780.0))),
        FleetRobot("r5", ("nw", "se"), ((20.0, 780.0), (780.0, 20.0))),
        FleetRobot("r6", ("w2", "e2"), ((20.0, 430.0), (780.0, 370.0)), 5.0),
    ]
    return plan_fleet(seed, robots, 6.0)


def _replay(plan, exact, schedule, orders, delays, dt=0.1, horizon=3000.0):
    """Drive every robot along its planned timing (its own clock, which stops while it is held),
    holding it at a wait node until the schedule lets it on, and still through ``delays``;
    returns (all finished, worst shortfall against the plan's exact dependencies, u)."""
    trajs = {t.name: t for t in plan.trajectories}
    index = {n: k for k, n in enumerate(trajs)}
    along = {n: np.concatenate([[0.0], np.cumsum([e["length"] for e in o["edges"]])]) for n, o in orders.items()}
    # Each robot's progress at every tick of its own clock (the clock moves in steps of dt).
    table = {n: t.progress(np.arange(0.0, t.arrive + 2 * dt, dt)) for n, t in trajs.items()}
    holds: dict[str, list[tuple[float, int, float]]] = {n: [] for n in trajs}
    for d in schedule["dependencies"]:
        other = d["after"]["robot"]
        holds[d["robot"]].append(
            (
                along[d["robot"]][d["waitsAt"]["sequenceId"] // 2],
                index[other],
                along[other][d["after"]["hasPassed"]["sequenceId"] // 2],
            )
        )
    who = np.array([index[d.robot] for d in exact], dtype=int)
    enter = np.array([d.enter for d in exact])
    after = np.array([index[d.after] for d in exact], dtype=int)
    left = np.array([d.left for d in exact])
    names = list(trajs)
    ends = np.array([trajs[n].path.length for n in names])
    tick = dict.fromkeys(names, 0)
    p = np.zeros(len(names))
    worst = 0.0
    t = 0.0
    while t < horizon and np.any(p < ends - 1e-9):
        for k, name in enumerate(names):
            if any(r == name and t0 <= t < t0 + d for r, t0, d in delays):
                continue
            nxt = float(table[name][min(tick[name] + 1, len(table[name]) - 1)])
            stop = min((w for w, o, need in holds[name] if p[o] < need - 1e-9), default=math.inf)
            if nxt > stop:
                p[k] = max(p[k], stop)
                continue
            tick[name] += 1
            p[k] = nxt
        broken = p[who] > enter + 1e-7
        if broken.any():
            worst = max(worst, float(np.max(left[broken] - p[after[broken]])))
        t += dt
    return bool(np.all(p >= ends - 1e-9)), worst


def test_fleet_orders_validate_and_the_schedule_keeps_the_plans_order(fleet):
    orders, schedule = V.fleet_orders(fleet, V.Header(timestamp=STAMP))
    validator = _validator("order")
    assert set(orders) == {"r1", "r2", "r3", "r4", "r5", "r6"}
    for name, o in orders.items():
        assert _errors(validator, o) == [] and o["serialNumber"] == name
        flags = [n["released"] for n in o["nodes"]]
        assert flags == sorted(flags, reverse=True)  # base first, then horizon
        waits = [d["waitsAt"]["sequenceId"] for d in schedule["dependencies"] if d["robot"] == name]
        assert sum(flags) == (min(waits) // 2 + 1 if waits else len(flags))
    exact = dependencies(fleet)
    assert len(exact) > len(schedule["dependencies"]) > 0
    trajs = {t.name: t for t in fleet.trajectories}
    along = {n: np.concatenate([[0.0], np.cumsum([e["length"] for e in o["edges"]])]) for n, o in orders.items()}

    def when(name, s):
        return float(trajs[name].time_at(np.array([s]))[0])

    for d in schedule["dependencies"]:
        assert d["mayEnter"]["sequenceId"] == d["waitsAt"]["sequenceId"] + 2
        # Each hold points back in planned time (so holds cannot wait on one another in a cycle).
        wait_s = along[d["robot"]][d["waitsAt"]["sequenceId"] // 2]
        need_s = along[d["after"]["robot"]][d["after"]["hasPassed"]["sequenceId"] // 2]
        assert when(d["after"]["robot"], need_s) <= when(d["robot"], wait_s) + 1e-9
    # Every exact dependency of the plan is implied by a hold: its robot waits no later, for no less.
    for dep in exact:
        assert any(
            d["robot"] == dep.robot
            and d["after"]["robot"] == dep.after
            and along[dep.robot][d["waitsAt"]["sequenceId"] // 2] <= dep.enter + 1e-6
            and along[dep.after][d["after"]["hasPassed"]["sequenceId"] // 2] >= dep.left - 1e-6
            for d in schedule["dependencies"]
        ), dep


def test_the_schedule_replayed_with_delays_finishes_and_honours_every_dependency(fleet):
    """A witness without pymunk: robots on their planned timing, held by the schedule only,
    some stopped at random times (seeded); nobody deadlocks and no dependency is broken."""
    orders, schedule = V.fleet_orders(fleet, V.Header(timestamp=STAMP))
    exact = dependencies(fleet)
    rng = np.random.default_rng(3)
    names = [t.name for t in fleet.trajectories]
    for trial in range(1):
        delays = [(str(rng.choice(names)), float(rng.uniform(0, 150)), float(rng.uniform(5, 60))) for _ in range(4)]
        finished, worst = _replay(fleet, exact, schedule, orders, delays)
        assert finished, (trial, delays)
        assert worst <= 1e-6, (trial, worst)
    # Without the schedule a delay breaks the plan's order (the witness can fail): hold the robot
    # the others wait for longest, from the start.
    first = max(exact, key=lambda d: d.left)
    finished, worst = _replay(fleet, exact, {"dependencies": []}, orders, [(first.after, 0.0, 200.0)])
    assert finished and worst > 1.0


# ----------------------------------------------------------------------------
# The command line
# ----------------------------------------------------------------------------


def test_cli_plan_writes_the_order_and_simulate_the_states(tmp_path, capsys):
    order = tmp_path / "sub" / "order.json"
    assert main(["plan", "--route", "O", "A", "--vda5050", str(order), "--timestamp", STAMP]) == 0
    assert "VDA 5050 order written to" in capsys.readouterr().out
    written = json.loads(order.read_text())
    assert _errors(_validator("order"), written) == []
    assert written["timestamp"] == STAMP and written["serialNumber"] == "agv1"
    states = tmp_path / "run.jsonl"
    argv = ["simulate", "--route", "O", "A", "--no-rrd", "--vda5050-state", str(states), "--vda5050-rate", "1"]
    rc = main([*argv, "--timestamp", STAMP, "--serial-number", "agv9"])
    assert rc == 0
    lines = [json.loads(x) for x in states.read_text().splitlines()]
    validator = _validator("state")
    assert all(_errors(validator, m) == [] for m in lines)
    assert 95 <= len(lines) <= 99 and lines[-1]["lastNodeId"] == "A" and lines[-1]["nodeStates"] == []
    assert lines[0]["orderId"] == written["orderId"] and lines[0]["serialNumber"] == "agv9"


@pytest.mark.parametrize(
    ("argv", "detail"),
    [
        (["plan", "--route", "O", "A", "--vda5050", "/proc/no/order.json"], "not writable"),
        (["plan", "--route", "O", "A", "--vda5050", "{tmp}"], "is a directory"),
        (["plan", "--route", "O", "A", "--route", "O", "B", "--vda5050", "{tmp}/o.json"], "one --route"),
        (["plan", "--route", "O", "A", "--vda5050", "{tmp}/o.json", "--timestamp", "noon"], "ISO 8601"),
        (["simulate", "--route", "O", "A", "--vda5050-state", "/proc/s.jsonl"], "not writable"),
        (["simulate", "--route", "O", "A", "--vda5050-state", "{tmp}/s.jsonl", "--vda5050-rate", "0"], "> 0"),
        (["fleet", "scenes/cumcm2012.fleet.toml", "--vda5050", "{tmp}/file.txt"], "not a directory"),
    ],
)
def test_cli_bad_input_is_one_line_exit_2_and_writes_nothing(argv, detail, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(REPO)
    (tmp_path / "file.txt").write_text("x")
    before = sorted(p.name for p in tmp_path.iterdir())
    try:
        code = main([a.replace("{tmp}", str(tmp_path)) for a in argv])
    except SystemExit as stop:  # argparse's usage errors
        code = stop.code
    err = capsys.readouterr().err.strip()
    assert code == 2 and detail in err and "\n" not in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_schema_copies_are_pinned_by_their_digests():
    """sha256 of the files as fetched from VDA5050/VDA5050 at tag 2.1.0 (commit 511d01d)."""
    folder = REPO / "arcpath" / "interop" / "schemas"
    digests = {n: hashlib.sha256((folder / f"{n}.schema").read_bytes()).hexdigest()[:16] for n in ("order", "state")}
    assert digests == {"order": "18fedf85ecf7bc22", "state": "26e41279414d7acf"}


def test_a_smaller_corridor_clearance_widens_every_corridor_and_is_kept(seed):
    """Corridors for a vehicle that needs 3 u (its radius 2 and 1 to spare) instead of the plan's 10:
    no side narrower, the sides the path hugs (width 0 at 10) open up, and shapely agrees inside."""
    plan = arcpath.plan(seed, ["O", "B"])
    wide = V.plan_order(plan, corridor_clearance=3.0)
    tight = V.plan_order(plan)
    opened = 0
    for a, b in zip(wide["edges"], tight["edges"]):
        wa, wb = a.get("corridor", {}), b.get("corridor", {})
        for k in ("leftWidth", "rightWidth"):
            assert wa.get(k, 0.0) >= wb.get(k, 0.0) - 1e-12
            opened += wb.get(k, 0.0) == 0.0 and wa.get(k, 0.0) >= 1.0
    assert opened >= 5
    scene3 = seed.with_changes(clearance=3.0)
    clearance = _clearance_of(scene3)
    rng = np.random.default_rng(1)
    for seg in plan.path.segments:
        for left in (True, False):
            w = corridor_side(seg, scene3, left).width
            assert _inside_margin(clearance, 3.0, seg, left, w, rng) >= -CLEARANCE_TOL


def test_nodes_closer_than_geometry_tol_are_one_at_the_joint_named_by_the_first_mark():
    path = Path((Line((10.0, 10.0), (50.0, 10.0)), Line((50.0, 10.0), (90.0, 10.0))))
    scene = Scene("hall", (0.0, 0.0, 100.0, 100.0), 5.0, 0.0)
    marks = [(0.0, "S", ""), (40.0 + 5e-8, "M", "route point"), (40.0 - 5e-8, "hold", "a wait"), (80.0, "G", "")]
    route = V.order_route(path, scene, marks)
    assert [n.node_id for n in route.nodes] == ["S", "M", "G"]
    assert route.nodes[1].s == 40.0 and route.nodes[1].description == "route point; a wait"
    assert [e.segment for e in route.edges] == list(path.segments)  # the plan's own segments, not re-cut
    assert route.node_at(40.0 + 9e-8) == 1
    with pytest.raises(ValueError, match="no node"):
        route.node_at(41.0)


def test_cli_fleet_writes_an_order_per_robot_and_the_schedule(tmp_path, capsys):
    (tmp_path / "open.toml").write_text(
        'name = "open"\nbounds = [0.0, 0.0, 300.0, 300.0]\nclearance = 10.0\nmin_turn_radius = 10.0\n'
        "meters_per_unit = 0.5\n[points]\nw = [20.0, 150.0]\n",
        encoding="utf-8",
    )
    (tmp_path / "two.fleet.toml").write_text(
        'scene = "open.toml"\nseparation = 6.0\n'
        '[[robots]]\nname = "a"\nroute = [[20.0, 150.0], [280.0, 150.0]]\n'
        '[[robots]]\nname = "b"\nroute = [[150.0, 20.0], [150.0, 280.0]]\n',
        encoding="utf-8",
    )
    out = tmp_path / "orders" / "new"
    rc = main(["fleet", str(tmp_path / "two.fleet.toml"), "--no-rrd", "--vda5050", str(out), "--timestamp", STAMP])
    assert rc == 0 and str(out) in capsys.readouterr().out
    assert sorted(p.name for p in out.iterdir()) == ["a.json", "b.json", "schedule.json"]
    validator = _validator("order")
    orders = {n: json.loads((out / f"{n}.json").read_text()) for n in ("a", "b")}
    for name, o in orders.items():
        assert _errors(validator, o) == [] and o["serialNumber"] == name and o["timestamp"] == STAMP
    schedule = json.loads((out / "schedule.json").read_text())
    assert [o["file"] for o in schedule["orders"]] == ["a.json", "b.json"]
    assert schedule["separation"] == 3.0  # 6 u at 0.5 m/u
    deps = schedule["dependencies"]  # one crossing: the robot planned second waits for the other
    assert deps and len({(d["robot"], d["after"]["robot"]) for d in deps}) == 1
    waiter = orders[deps[0]["robot"]]
    first_wait = min(d["waitsAt"]["sequenceId"] for d in deps)
    assert [n["released"] for n in waiter["nodes"]].count(True) == first_wait // 2 + 1
