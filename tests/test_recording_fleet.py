"""The fleet's recording (sim/recording/fleet.py), read back from the file.

Two robots cross on an open floor; the one through the crossing first is
held for 15 s in it, so the other waits for it. The recording must show the
floor upright in scene coordinates (no y-flip), every robot as a disc with a
heading arrow that reads at full-floor zoom, trails distinct from plans,
plots on fixed whole-run ranges, the delay and the wait as events, and a
fleet summary whose closest pair matches a brute-force witness.
"""

from __future__ import annotations

import colorsys
import itertools
import math

import numpy as np
import pytest

from arcpath.planner.fleet import FleetParams, FleetRobot, plan_fleet
from arcpath.planner.scene import Scene
from arcpath.sim.fleet import Delay, simulate_fleet
from arcpath.sim.recording import read_recording
from arcpath.sim.recording.fleet import FLEET_VIEW_NAMES, closest_pair, record_fleet, robot_color
from arcpath.sim.recording.style import FLEET_COLORS, HAZARD

from .test_recording import DARK_BG, LIGHT_BG, contrast

OPEN = Scene("open", (0.0, 0.0, 300.0, 300.0), 3.0, 3.0)
CROSS = [
    FleetRobot("a", ("w", "e"), ((60.0, 150.0), (240.0, 150.0))),
    FleetRobot("b", ("s", "n"), ((150.0, 60.0), (150.0, 240.0))),
]


#: Rerun may write config/analytics under HOME: each test gets its own (tests/conftest.py).
pytestmark = pytest.mark.usefixtures("private_home")


@pytest.fixture(scope="module")
def delayed(tmp_path_factory):
    plan = plan_fleet(OPEN, CROSS, 6.0, params=FleetParams(alternatives=0))
    times = {t.name: float(t.time_at(np.array([90.0]))[0]) for t in plan.trajectories}
    first = min(times, key=times.__getitem__)
    delay = Delay(first, times[first] - 0.5, 15.0)
    run = simulate_fleet(plan, delays=[delay])
    assert run.clean
    path = record_fleet(tmp_path_factory.mktemp("fleet") / "cross.rrd", plan, run, delays=[delay])
    return plan, run, delay, read_recording(path)


def test_the_floor_is_upright_in_scene_coordinates(delayed):
    _, _, _, rec = delayed
    assert ("3D", "Floor", "/world") in rec.views
    assert sorted(v[1] for v in rec.views) == sorted(FLEET_VIEW_NAMES)
    assert not any("Transform3D" in c for c in rec.components["/world"])  # no y-flip
    _, _, axes = rec.column("world", "ViewCoordinates:xyz")
    assert axes.to_pylist()[-1] == [3, 5, 1]  # RIGHT_HAND_Z_UP: +x right, +y forward, +z up
    _, _, points = rec.column("world/robots/a", "Points3D:positions")
    assert np.all(points.flatten().to_numpy().reshape(-1, 3)[:, 2] == 0.0)


def test_robots_are_discs_with_heading_arrows_where_they_were(delayed):
    _, run, _, rec = delayed
    side = 300.0
    for r in run.robots:
        t, xy = rec.positions(f"world/robots/{r.name}")
        np.testing.assert_allclose(t, r.trace["t"], atol=1e-9)
        np.testing.assert_allclose(xy, np.column_stack([r.trace["x"], r.trace["y"]]), atol=1e-3)
        _, _, radii = rec.column(f"world/robots/{r.name}", "Points3D:radii")
        assert radii.to_pylist()[-1] <= -5.0  # a screen size (negative: UI points) of 5 points or more
        _, _, vectors = rec.column(f"world/robots/{r.name}/heading", "Arrows3D:vectors")
        v = vectors.flatten().to_numpy().reshape(-1, 3)
        assert len(v) == r.trace["t"].size
        assert np.all(np.hypot(v[:, 0], v[:, 1]) >= 0.03 * side - 1e-4)  # reads at full-floor zoom
        np.testing.assert_allclose(np.arctan2(v[:, 1], v[:, 0]), np.angle(np.exp(1j * r.trace["heading"])), atol=1e-5)
        # the name is on the arrow until the robot has arrived, then it goes (goals stay readable)
        t_show, _, show = rec.column(f"world/robots/{r.name}/heading", "Arrows3D:show_labels")
        assert show.to_pylist() == [True, False]
        assert t_show.tolist() == pytest.approx([r.trace["t"][0], r.time], abs=1e-9)  # temporal: static would win


def test_trails_follow_the_run_and_differ_from_plans(delayed):
    _, run, _, rec = delayed
    for r in run.robots:
        pieces = sorted(e for e in rec.entities if e.startswith(f"/world/robots/{r.name}/trail/"))
        assert len(pieces) >= 2
        joined: list[np.ndarray] = []
        for ent in pieces:
            _, rows = rec.strips(ent)
            last = rows[-1][0]
            assert len(last) <= 101  # a piece never holds the whole trail
            joined.extend(last[1:] if joined else last)
        xy = np.column_stack([r.trace["x"], r.trace["y"]])
        expected = xy[np.unique(np.append(np.arange(0, len(xy), 6), len(xy) - 1))]  # every 6th tick, the last
        if np.all(expected[-1] == expected[-2]):  # parked at the goal: the last tick is no new point
            expected = expected[:-1]
        np.testing.assert_allclose(np.asarray(joined), expected, atol=1e-3)
        _, _, trail_r = rec.column(pieces[0], "LineStrips3D:radii")
        _, _, plan_r = rec.column(f"world/robots/{r.name}/plan", "LineStrips3D:radii")
        _, _, plan_c = rec.column(f"world/robots/{r.name}/plan", "LineStrips3D:colors")
        _, _, trail_c = rec.column(pieces[0], "LineStrips3D:colors")
        assert -trail_r.to_pylist()[-1] >= 2.5 * -plan_r.to_pylist()[-1]  # wide trail over a thin plan
        assert plan_c.to_pylist()[-1] & 255 < 128 and trail_c.to_pylist()[-1] & 255 == 255  # faint plan
        _, _, tz = rec.column(pieces[0], "LineStrips3D:strips")
        _, _, pz = rec.column(f"world/robots/{r.name}/plan", "LineStrips3D:strips")
        assert tz.flatten().flatten().to_numpy()[2] > pz.flatten().flatten().to_numpy()[2]  # trail over plan


def test_plots_show_the_whole_run_with_the_required_separation(delayed):
    plan, run, _, rec = delayed
    for name in ("Least separation (u)", "Speed (u/s)"):
        view = rec.view_settings[name]
        assert view["VisibleTimeRanges:ranges"] == [{"timeline": "sim_time", "range": {"start": None, "end": None}}]
        assert view["TimeAxis:view_range"] == [{"start": None, "end": None}]
    ((lo, hi),) = rec.view_settings["Least separation (u)"]["ScalarAxis:range"]
    assert lo <= 0.0 and 2.0 * plan.separation <= hi <= 5.0 * plan.separation  # the required line well inside
    ((lo, hi),) = rec.view_settings["Speed (u/s)"]["ScalarAxis:range"]
    assert lo <= 0.0 and hi >= OPEN.speed.straight
    t, values = rec.scalars("metrics/separation_required")
    assert values.tolist() == [plan.separation] * 2
    assert t == pytest.approx([run.separation["t"][0], run.separation["t"][-1]])


def _hue(rgb) -> float:
    return colorsys.rgb_to_hsv(*(c / 255 for c in rgb[:3]))[0] * 360.0


def _lab(rgb) -> np.ndarray:
    """CIELAB (D65) of an sRGB colour."""
    c = np.asarray(rgb[:3], float) / 255
    lin = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    xyz = np.array([[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]]) @ lin
    f = np.where(xyz / [0.95047, 1.0, 1.08883] > (6 / 29) ** 3, np.cbrt(xyz / [0.95047, 1.0, 1.08883]), 0.0)
    return np.array([116 * f[1] - 16, 500 * (f[0] - f[1]), 200 * (f[1] - f[2])])


def test_robot_colours_are_distinct_readable_and_not_the_hazard():
    colours = [robot_color(k) for k in range(len(FLEET_COLORS))]
    assert robot_color(len(FLEET_COLORS)) == colours[0]
    for c in colours:
        assert min(contrast(c, DARK_BG), contrast(c, LIGHT_BG)) >= 2.7, c
        assert np.linalg.norm(_lab(c) - _lab(HAZARD)) >= 45.0, c
    assert min(np.linalg.norm(_lab(a) - _lab(b)) for a, b in itertools.combinations(colours, 2)) >= 30.0
    assert sum(75.0 <= _hue(c) <= 165.0 for c in colours) == 1  # one green (yellow-green included)
    # the old golden-angle colours failed: an orange near the hazard and two greens
    import colorsys as cs

    old = [tuple(int(255 * v) for v in cs.hsv_to_rgb((k * 0.618034) % 1.0, 0.75, 0.85)) for k in range(8)]
    assert sum(75.0 <= _hue(c) <= 165.0 for c in old) == 2
    assert min(np.linalg.norm(_lab(c) - _lab(HAZARD)) for c in old) < 45.0


def test_the_delay_and_the_wait_are_events(delayed):
    _, run, delay, rec = delayed
    rows = rec.texts("events")
    held = [r for r in rows if r.text.startswith(f"{delay.robot}: delay")]
    assert len(held) == 1 and held[0].level == "WARN" and held[0].t == pytest.approx(delay.t)
    assert f"held still for {delay.duration:g} s" in held[0].text
    other = next(r.name for r in run.robots if r.name != delay.robot)
    waited = [r for r in rows if r.text.startswith(f"{other}: wait")]
    assert len(waited) == 1 and waited[0].level == "INFO"
    assert f"waits for {delay.robot}" in waited[0].text
    # it stood still from then until the delayed robot was on its way: about the delay's length
    tr = next(r.trace for r in run.robots if r.name == other)
    still = (tr["t"] >= waited[0].t) & (tr["t"] <= waited[0].t + 1.0)
    assert np.all(tr["speed"][still] < 0.05)
    assert {r.text.split(":")[0] for r in rows if "goal" in r.text} == {"a", "b"}


def test_event_labels_do_not_pile_up(delayed):
    _, _, _, rec = delayed
    _, lengths, pos = rec.column("world/events", "Points3D:positions")
    _, _, labels = rec.column("world/events", "Points3D:labels")
    n = int(lengths[-1])
    xy = pos.flatten().to_numpy().reshape(-1, 3)[-n:, :2]
    text = labels.to_pylist()[-n:]
    named = [p for p, s in zip(xy, text) if s]
    assert named and all(np.hypot(*(p - q)) > 0.04 * 300.0 for p, q in itertools.combinations(named, 2))


def test_the_summary_states_makespan_bound_contacts_and_the_closest_pair(delayed):
    plan, run, delay, rec = delayed
    _, _, text = rec.column("fleet/summary", "TextDocument:text")
    (summary,) = text.to_pylist()
    assert f"makespan: {run.makespan:.2f} s simulated, {plan.makespan:.2f} s planned" in summary
    assert f"lower bound {plan.lower_bound:.2f} s" in summary
    assert "robot contacts: 0" in summary and "outcome: clean" in summary
    # the closest pair by brute force over the ticks, independently of closest_pair()
    a, b = run.robots
    best = min(
        (math.hypot(a.trace["x"][i] - b.trace["x"][i], a.trace["y"][i] - b.trace["y"][i]), a.trace["t"][i])
        for i in range(a.trace["t"].size)
    )
    assert closest_pair(run) == ("a", "b", pytest.approx(best[0]), pytest.approx(best[1]))
    assert f"closest pair: a and b, {best[0]:.3f} u apart at t={best[1]:.2f} s" in summary
    assert f"delay: {delay.robot} held still for {delay.duration:g} s" in summary
    assert ("TextDocument", "Fleet", "/fleet/summary") in rec.views
