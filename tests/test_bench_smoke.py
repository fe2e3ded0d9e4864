"""Cheap checks of the benchmark scripts (no peers installed, no timings asserted)."""

from __future__ import annotations

import subprocess
import sys

import pytest

from .common import REPO

sys.path.insert(0, str(REPO / "bench"))


def test_run_help_lists_the_sections():
    res = subprocess.run(
        [sys.executable, str(REPO / "bench" / "run.py"), "--help"],
        check=False,
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=60,
    )
    assert res.returncode == 0, res.stderr
    for name in ("ompl", "visgraph", "aco", "scaling", "sim", "--quick"):
        assert name in res.stdout


def test_arcpath_bench_rejects_an_unknown_section():
    res = subprocess.run(
        [sys.executable, "-m", "arcpath", "bench", "--sections", "nope"],
        check=False,
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=60,
    )
    assert res.returncode == 2
    assert "invalid choice" in res.stderr


def test_point_robot_scene_has_no_circles_and_zero_clearance():
    from compare_visgraph import point_robot_scene

    from arcpath.planner.scene import CircleObstacle

    scene = point_robot_scene(10, 1)
    assert scene.clearance == 0 and scene.min_turn_radius == 0
    assert scene.obstacles and not any(isinstance(ob, CircleObstacle) for ob in scene.obstacles)


def test_arcpath_point_robot_length_is_the_visibility_graph_length():
    # Three squares in a row between O and Z: the shortest path hugs their corners.
    from compare_visgraph import arcpath_lengths

    from arcpath.planner.scene import PolygonObstacle, Scene

    squares = tuple(
        PolygonObstacle(f"s{i}", ((x, 40.0), (x + 20.0, 40.0), (x + 20.0, 60.0), (x, 60.0)))
        for i, x in enumerate((20.0, 50.0, 80.0))
    )
    scene = Scene(
        "three",
        (0.0, 0.0, 120.0, 100.0),
        0.0,
        0.0,
        points=(("O", (10.0, 50.0)), ("Z", (110.0, 50.0))),
        obstacles=squares,
    )
    # Blocked straight line; around the squares' tops: O -> (20, 60) -> (100, 60) -> Z.
    expected = 2 * (10.0**2 + 10.0**2) ** 0.5 + 80.0
    (length,) = arcpath_lengths(scene, [("O", "Z")])
    assert length == pytest.approx(expected, abs=1e-9)


def test_direct_breakdown_times_every_phase_and_restores_the_planner():
    from direct_breakdown import PHASES, measure

    from arcpath.planner import search
    from arcpath.planner.plan import plan_route
    from arcpath.scenes import bundled_scene_path

    from .common import seed_scene

    before = search.QueryGraph.validate
    r = measure(str(bundled_scene_path("cumcm2012")), "O A")
    assert search.QueryGraph.validate is before  # the wrappers are taken off again
    assert set(r["phases"]) == set(PHASES)
    assert all(t >= 0 for t in r["phases"].values())
    assert sum(r["phases"].values()) <= r["wall_s"] + 1e-6
    scene = seed_scene()
    assert r["length"] == pytest.approx(plan_route(scene, [scene.point("O"), scene.point("A")]).length, rel=1e-12)
