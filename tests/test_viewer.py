"""What a user sees: the seed O->A recording opened in a headless Rerun viewer.

Uses rerun's experimental ViewerClient (rerun-sdk 0.41) to open the file,
then asserts on what the viewer reports: the views the blueprint declares,
no view with an error report, no ERROR log, the sim_time range of the run,
and, on a screenshot, that the robot is drawn upright in the map (at the
end of O->A it stands at A, left of and below the floor's centre).

Needs software (or real) Vulkan for the headless renderer; skipped with the
reason where no Vulkan driver is installed (Debian: mesa-vulkan-drivers).
"""

from __future__ import annotations

import io

import numpy as np
import pytest

from arcpath.sim.recording import read_recording
from arcpath.sim.recording.blueprint import VIEW_NAMES
from arcpath.sim.recording.look import has_vulkan, look
from arcpath.sim.recording.style import PLAN, ROBOT, TRAIL
from arcpath.sim.recording.viewer import rerun_executable

pytestmark = [
    pytest.mark.skipif(not has_vulkan(), reason="no Vulkan driver here (software Vulkan: mesa-vulkan-drivers)"),
    pytest.mark.skipif(rerun_executable() is None, reason="the rerun viewer executable is not installed"),
]

#: Viewer log lines that are expected on a machine with software Vulkan only.
_EXPECTED_WARNINGS = ("Software rasterizer",)


@pytest.fixture(scope="module")
def seen(tmp_path_factory):
    """Simulate O->A with a recording, open it in a headless viewer, and collect what it shows."""
    from PIL import Image

    from arcpath.commands.common import DEFAULT_SCENE, resolve_route
    from arcpath.planner.plan import Planner
    from arcpath.planner.scene_io import load_scene
    from arcpath.session import simulate_plan

    home = tmp_path_factory.mktemp("viewer-home")
    with pytest.MonkeyPatch.context() as mp:
        for var in ("HOME", "XDG_CONFIG_HOME", "XDG_DATA_HOME", "XDG_CACHE_HOME", "XDG_RUNTIME_DIR"):
            mp.setenv(var, str(home))
        mp.setenv("RERUN_ANALYTICS", "off")
        scene = load_scene(DEFAULT_SCENE)
        labels, points = resolve_route(scene, ["O", "A"])
        plan = Planner(scene).plan(points, labels=labels)
        task = simulate_plan(plan, rrd_path=tmp_path_factory.mktemp("rrd") / "oa.rrd")
        assert task.clean
        t_end = task.sim.time
        seen = look(task.recording, [t_end])
    shot = np.asarray(Image.open(io.BytesIO(seen.screenshots[t_end])).convert("RGB"))
    return {"look": seen, "shot": shot, "recording": read_recording(task.recording)}


def test_the_viewer_shows_the_blueprints_views_without_errors(seen):
    views = seen["look"].views
    assert sorted(v.name for v in views) == sorted(VIEW_NAMES)
    assert {v.name: v.view_class for v in views}["Map"] == "3D"
    assert all(v.visible for v in views)
    assert [(v.name, v.reports) for v in views if v.reports] == []  # no visualizer errors in any view
    logs = seen["look"].logs
    errors = [(target, message) for level, target, message in logs if level == "ERROR"]
    if seen["look"].screenshot_retries:  # our own screenshot requests that timed out on a loaded machine
        errors = [(t, m) for t, m in errors if not (t == "egui_kittest" and "screenshot" in m)]
    assert errors == []
    warnings = [message for level, _, message in logs if level == "WARN"]
    assert [w for w in warnings if not w.startswith(_EXPECTED_WARNINGS)] == []


def test_the_viewer_has_the_runs_time_range(seen):
    t, _ = seen["recording"].positions("world/robot")
    assert seen["look"].time_range == (round(t[0] * 1e9), round(t[-1] * 1e9))


def _pixels_of(shot: np.ndarray, rgba, tol: int = 12) -> np.ndarray:
    """(row, col) of the screenshot's pixels within ``tol`` of the colour ``rgba``."""
    near = np.all(np.abs(shot.astype(int) - np.asarray(rgba[:3])) <= tol, axis=-1)
    return np.argwhere(near)


def test_the_map_is_upright_with_a_visible_robot(seen):
    shot = seen["shot"]
    height, width, _ = shot.shape
    map_part = shot[:, : width // 2]  # the map is the left half of the layout
    robot = _pixels_of(map_part, ROBOT)
    # the path: the plan, and the trail over it where the robot has driven (the whole plan at the end)
    plan = np.vstack([_pixels_of(map_part, PLAN), _pixels_of(map_part, TRAIL)])
    assert len(robot) >= 50, "robot marker not visible on the map"  # a 7-point disc is > 100 pixels
    assert len(plan) >= 300, "planned path not visible on the map"
    # At the end of O->A the robot is at A = (300, 300) on the 800 x 800 floor, whose centre is the
    # view's centre: upright (+y up), that is left of and below the centre of the map.
    row, col = robot.mean(axis=0)
    assert col < 0.5 * map_part.shape[1]
    assert row > 0.5 * height


@pytest.fixture(scope="module")
def fleet_seen(tmp_path_factory):
    """Two robots crossing an open 300 u floor: ``a`` west to east along y = 150, ``b`` south to
    north along x = 150; the recording opened in a headless viewer 10 s in."""
    from PIL import Image

    from arcpath.planner.fleet import FleetParams, FleetRobot, plan_fleet
    from arcpath.planner.scene import Scene
    from arcpath.sim.fleet import simulate_fleet
    from arcpath.sim.recording.fleet import record_fleet

    home = tmp_path_factory.mktemp("viewer-home-fleet")
    with pytest.MonkeyPatch.context() as mp:
        for var in ("HOME", "XDG_CONFIG_HOME", "XDG_DATA_HOME", "XDG_CACHE_HOME", "XDG_RUNTIME_DIR"):
            mp.setenv(var, str(home))
        mp.setenv("RERUN_ANALYTICS", "off")
        scene = Scene("open", (0.0, 0.0, 300.0, 300.0), 3.0, 3.0)
        robots = [
            FleetRobot("a", ("w", "e"), ((60.0, 150.0), (240.0, 150.0))),
            FleetRobot("b", ("s", "n"), ((150.0, 60.0), (150.0, 240.0))),
        ]
        plan = plan_fleet(scene, robots, 6.0, params=FleetParams(alternatives=0))
        run = simulate_fleet(plan)
        path = record_fleet(tmp_path_factory.mktemp("rrd") / "fleet.rrd", plan, run)
        seen = look(path, [10.0])
    shot = np.asarray(Image.open(io.BytesIO(seen.screenshots[10.0])).convert("RGB"))
    return {"look": seen, "shot": shot, "run": run}


def test_the_fleet_view_draws_upright_visible_robots_without_errors(fleet_seen):
    from arcpath.sim.recording.fleet import FLEET_VIEW_NAMES, robot_color

    views = fleet_seen["look"].views
    assert sorted(v.name for v in views) == sorted(FLEET_VIEW_NAMES)
    assert {v.name: v.view_class for v in views}["Floor"] == "3D"
    assert [(v.name, v.reports) for v in views if v.reports] == []
    shot = fleet_seen["shot"]
    height, width, _ = shot.shape
    floor = shot[:, : width // 2]
    b = _pixels_of(floor, robot_color(1))  # robot b's disc, arrow and trail, all in its colour
    a = _pixels_of(floor, robot_color(0))
    assert len(a) >= 100 and len(b) >= 100, "robots not visible at full-floor zoom"
    # 10 s in, b has driven north from y = 60 toward the centre (y = 150): upright (+y up), all of
    # it is below the floor's centre on screen, and a's is left of it (x from 60 toward 150)
    assert b[:, 0].mean() > 0.5 * height + 0.05 * height
    assert a[:, 1].mean() < 0.5 * floor.shape[1] - 0.05 * floor.shape[1]
