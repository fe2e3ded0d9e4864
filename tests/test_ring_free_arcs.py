"""The free arcs of a tour's waypoint circles, in bulk where their surroundings
are empty (issue 14), against :func:`planner.graph.free_arcs` one by one.

``simple_free_arcs`` calls a waypoint's turning circle wholly free when no
obstacle comes within the clearance of it (a hair more against round-off) and
it stays on the floor; otherwise it leaves the circle to ``free_arcs``. The
witness is ``free_arcs`` on every circle: the same free arcs, to the bit, on
the seed's rings, random floors' rings, and circles put at the clearance's
edge of an obstacle (a disc and a polygon's edge), a hair either side.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from arcpath.planner.generate import RandomSceneParams, random_scene
from arcpath.planner.graph import Circle, build_graph, free_arcs, simple_free_arcs
from arcpath.planner.route import RouteParams, ring_layers
from arcpath.planner.scene import CircleObstacle, PolygonObstacle, Scene
from arcpath.planner.tolerances import CLEARANCE_TOL

from .common import seed_scene


def _check(scene: Scene, circles: list[Circle]) -> tuple[int, int]:
    """(circles done in bulk, wholly free ones) after checking each against ``free_arcs``."""
    graph = build_graph(scene, lazy=False)
    bulk = simple_free_arcs(circles, scene, graph.obstacles, graph.corners_of)
    whole = 0
    for c, got in zip(circles, bulk):
        want = free_arcs(c, scene, graph.obstacles, graph.corners_of)
        whole += want.whole
        if got is not None:
            assert got.whole == want.whole, c
            assert np.array_equal(got.lo, want.lo) and np.array_equal(got.hi, want.hi)
    return sum(f is not None for f in bulk), whole


def _rings(scene: Scene, route: str) -> list[Circle]:
    points = [scene.point(p) for p in route]
    out = []
    for objective in ("length", "time"):
        for layer in ring_layers(scene, points, objective, RouteParams())[1:-1]:
            out += layer
    return out


@pytest.mark.parametrize(
    ("scene", "route"),
    [
        (seed_scene(), "OABCO"),
        (random_scene(RandomSceneParams(30, 1, 500.0, clearance=8.0, min_turn_radius=8.0)), "OABCZ"),
        (random_scene(RandomSceneParams(40, 2, 450.0, clearance=5.0, min_turn_radius=12.0)), "OABCZ"),
    ],
    ids=["seed", "random 1", "random 2"],
)
def test_rings_in_bulk_are_the_free_arcs(scene: Scene, route: str) -> None:
    circles = _rings(scene, route)
    bulk, whole = _check(scene, circles)
    assert bulk > 0.3 * len(circles)  # not vacuous
    assert bulk <= whole  # bulk only calls circles wholly free


def test_circles_at_the_edge_of_the_clearance_are_the_free_arcs() -> None:
    """A waypoint circle whose distance to an obstacle is the clearance to
    within round-off either side, or a hair more: bulk says wholly free only
    where free_arcs does."""
    disc = CircleObstacle("disc", (200.0, 200.0), 30.0)
    box = PolygonObstacle("box", ((300.0, 100.0), (380.0, 100.0), (380.0, 160.0), (300.0, 160.0)))
    scene = Scene(
        name="edge", bounds=(0.0, 0.0, 500.0, 400.0), clearance=10.0, min_turn_radius=10.0, obstacles=(disc, box)
    )
    d, rho = scene.clearance, 12.0
    circles = []
    for gap in (-1e-6, -1e-9, -1e-12, 0.0, 1e-12, 1e-10, 1e-9, 2e-9, 1e-6, 1.0):
        for phi in np.linspace(0.0, 2 * math.pi, 7, endpoint=False):
            r = 30.0 + rho + d - CLEARANCE_TOL + gap  # centre this far from the disc's centre
            c = (200.0 + r * math.cos(phi), 200.0 + r * math.sin(phi))
            w = (c[0] + rho, c[1])
            circles.append(Circle(c, rho, "waypoint", -1, w))
        c = (340.0, 160.0 + rho + d - CLEARANCE_TOL + gap)  # above the box's top edge
        circles.append(Circle(c, rho, "waypoint", -1, (c[0], c[1] + rho)))
    bulk, whole = _check(scene, circles)
    assert bulk > 0 and whole > bulk  # some in bulk; some wholly free left to free_arcs (the hair)
