"""The library's front door, ``import arcpath``: the five lines of the README."""

from __future__ import annotations

import subprocess
import sys

import pytest

import arcpath
from arcpath.planner.geometry import Arc, Line

from .common import SEED_SCENE


def test_readme_five_lines_plan_and_simulate_o_to_b():
    scene = arcpath.load_scene()
    plan = arcpath.plan(scene, ["O", "B"])
    assert plan.length == pytest.approx(853.7001, abs=5e-5)
    assert plan.time == pytest.approx(179.080, abs=5e-4)
    assert plan.segments == plan.path.segments and all(isinstance(s, (Line, Arc)) for s in plan.segments)
    assert sum(s.length for s in plan.segments) == pytest.approx(plan.length, rel=1e-12)
    run = arcpath.simulate(plan, rrd=None)
    assert run.reached_goal and run.collisions == 0 and run.rollovers == 0
    assert 9.9 < run.min_clearance <= 10.0 + 1e-9
    assert run.recording is None and run.time == run.sim.time > plan.time


def test_load_scene_takes_none_a_bundled_name_or_a_path():
    by_default, by_name, by_path = arcpath.load_scene(), arcpath.load_scene("cumcm2012"), arcpath.load_scene(SEED_SCENE)
    assert by_default == by_name == by_path
    assert len(by_default.obstacles) == 12
    with pytest.raises(arcpath.SceneError, match=r"^no-such-scene: file not found$"):
        arcpath.load_scene("no-such-scene")


def test_points_by_name_string_or_pair_give_the_same_plan():
    scene = arcpath.load_scene()
    a = scene.point("A")
    by_name = arcpath.plan(scene, ["O", "A"])
    by_pair = arcpath.plan(scene, [(0.0, 0.0), a])
    by_text = arcpath.plan(scene, ["0,0", f"{a[0]!r},{a[1]!r}"])
    assert by_pair.length == pytest.approx(by_name.length, rel=1e-12)
    assert by_text.length == pytest.approx(by_name.length, rel=1e-12)
    assert by_pair.route == ("0,0", f"{a[0]:g},{a[1]:g}") and by_name.route == ("O", "A")


def test_time_objective_and_aco_method_are_typed():
    scene = arcpath.load_scene()
    fast = arcpath.plan(scene, ["O", "A"], objective="time")
    assert fast.time == pytest.approx(94.2283, abs=5e-5) and fast.aco is None
    colony = arcpath.plan(scene, ["O", "A"], method="aco", aco_params=arcpath.AcoParams(ants=5, generations=3, seed=2))
    assert colony.aco is not None and colony.aco.cost == pytest.approx(colony.length, rel=1e-9)
    assert colony.to_json()["aco"]["ants"] == 5 and "aco" not in fast.to_json()


@pytest.mark.parametrize(
    ("route", "error", "message"),
    [
        (["O"], arcpath.UnsupportedError, "at least two points"),
        (["O", "nowhere"], arcpath.RouteError, "unknown point 'nowhere'"),
        (["O", (1.0,)], arcpath.RouteError, "malformed point"),
        (["O", (350.0, 450.0)], arcpath.RouteError, "inside|from obstacle"),
    ],
)
def test_bad_routes_raise_arcpath_errors_with_exit_code_2(route, error, message):
    with pytest.raises(error, match=message) as info:
        arcpath.plan(arcpath.load_scene(), route)
    assert info.value.exit_code == 2


def test_planner_for_another_scene_is_refused():
    seed = arcpath.load_scene()
    other = arcpath.load_scene(SEED_SCENE)
    with pytest.raises(ValueError, match="another scene"):
        arcpath.plan(seed, ["O", "A"], planner=arcpath.Planner(other))


def test_every_public_name_resolves_and_unknown_names_raise():
    assert sorted(arcpath.__all__) == sorted(set(arcpath.__all__))
    for name in arcpath.__all__:
        assert getattr(arcpath, name) is not None, name
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        _ = arcpath.nope  # type: ignore[attr-defined]


def test_planning_through_the_api_loads_no_simulation_or_plotting():
    code = (
        "import sys, arcpath\n"
        "arcpath.plan(arcpath.load_scene(), ['O', 'B'])\n"
        "print(sorted(m for m in ('matplotlib', 'pymunk', 'rerun') if m in sys.modules))\n"
    )
    res = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True, timeout=60)
    assert res.stdout.strip() == "[]"
