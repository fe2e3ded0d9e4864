"""A fleet in one pymunk world (sim.fleet), the dependency rule, and ``arcpath fleet``."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import arcpath
from arcpath.cli import main
from arcpath.planner.fleet import FleetParams, FleetRobot, plan_fleet
from arcpath.planner.scene import Scene
from arcpath.sim.fleet import Delay, simulate_fleet
from arcpath.sim.params import SimParams

OPEN = Scene("open", (0.0, 0.0, 300.0, 300.0), 3.0, 3.0)
CROSS = [
    FleetRobot("a", ("w", "e"), ((60.0, 150.0), (240.0, 150.0))),
    FleetRobot("b", ("s", "n"), ((150.0, 60.0), (150.0, 240.0))),
]


@pytest.fixture(scope="module")
def cross_plan():
    return plan_fleet(OPEN, CROSS, 6.0, params=FleetParams(alternatives=0))


def _first(plan):
    """The robot the plan sends through the crossing first, and its time there (s)."""
    times = {t.name: float(t.time_at(np.array([90.0]))[0]) for t in plan.trajectories}
    name = min(times, key=times.__getitem__)
    return name, times[name]


def test_crossing_runs_clean_and_keeps_the_separation(cross_plan):
    run = simulate_fleet(cross_plan)
    assert run.clean and run.robot_contacts == 0
    assert run.min_separation >= 6.0
    assert all(r.reached_goal and r.collisions == 0 and r.rollovers == 0 for r in run.robots)
    assert run.makespan <= 1.25 * cross_plan.lower_bound


def test_delay_in_the_crossing_is_absorbed_by_the_dependency_rule(cross_plan):
    name, t_cross = _first(cross_plan)
    delay = Delay(name, t_cross - 0.5, 15.0)  # stopped right in the crossing
    run = simulate_fleet(cross_plan, delays=[delay])
    assert run.robot_contacts == 0 and run.clean
    assert run.min_separation >= 6.0
    delayed = next(r for r in run.robots if r.name == name)
    other = next(r for r in run.robots if r.name != name)
    assert delayed.time >= cross_plan.trajectories[0].arrive + 10.0  # it really was held
    assert other.time > max(t.arrive for t in cross_plan.trajectories) + 5.0  # and the other waited for it
    assert run.makespan <= 1.25 * cross_plan.lower_bound + delay.duration


def test_without_the_rule_the_same_delay_collides(cross_plan):
    name, t_cross = _first(cross_plan)
    run = simulate_fleet(cross_plan, rule="schedule", delays=[Delay(name, t_cross - 0.5, 15.0)])
    assert run.robot_contacts >= 1
    assert run.min_separation < 6.0
    assert any(e.kind == "collision" and "other_robot" in e.details for r in run.robots for e in r.events)


def test_unknown_rule_and_delay_robot_are_refused(cross_plan):
    with pytest.raises(ValueError, match="rule"):
        simulate_fleet(cross_plan, rule="yolo")
    with pytest.raises(ValueError, match="unknown robot 'zz'"):
        simulate_fleet(cross_plan, delays=[Delay("zz", 1.0, 1.0)])


SCENE = """name = "open"
bounds = [0.0, 0.0, 300.0, 300.0]
clearance = 3.0
min_turn_radius = 3.0
[points]
w = [60.0, 150.0]
[[obstacles]]
circle = { center = [280.0, 280.0], radius = 5.0 }
"""

FLEET = """scene = "open.toml"
[[robots]]
name = "a"
route = [[60.0, 150.0], [240.0, 150.0]]
[[robots]]
name = "b"
route = [[150.0, 60.0], [150.0, 240.0]]
"""


def test_cli_json_and_recording(tmp_path, capsys):
    (tmp_path / "open.toml").write_text(SCENE)
    (tmp_path / "f.toml").write_text(FLEET)
    rrd = tmp_path / "f.rrd"
    code = main(["fleet", str(tmp_path / "f.toml"), "--json", "--rrd", str(rrd), "--plot", str(tmp_path / "f.png")])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    for key in (
        "scene",
        "separation",
        "robots",
        "robot_contacts",
        "min_separation",
        "makespan",
        "planned_makespan",
        "lower_bound",
        "sum_of_times",
        "plan_wall_time",
        "rrd",
    ):
        assert key in out
    assert out["robot_contacts"] == 0 and out["min_separation"] >= 6.0
    # 180 u at 5 u/s, plus v / (2 a) = 0.125 s each to reach it from rest and to stop (wheel accel 20 u/s^2)
    assert out["lower_bound"] == pytest.approx(36.25, abs=1e-6)
    for row in out["robots"]:
        assert set(row["planned"]) >= {"length", "time", "drive_time", "depart", "arrive"}
        assert set(row["sim"]) >= {"reached_goal", "time", "collisions", "rollovers", "min_clearance"}
        assert row["sim"]["reached_goal"]
    assert (tmp_path / "f.png").stat().st_size > 0
    from arcpath.sim.recording import read_recording

    summary = read_recording(rrd)
    for name in ("a", "b"):
        assert f"/world/robots/{name}" in summary.entities
        assert summary.rows[f"/world/robots/{name}"] > 100
        assert f"/metrics/speed/{name}" in summary.entities
        assert f"/world/robots/{name}/plan" in summary.static_entities
    assert "/metrics/separation" in summary.entities
    assert ("3D", "Floor", "/world") in summary.views  # the z-up map, no y-flip


def test_cli_delay_without_rule_exits_4_and_bad_delay_exits_2(tmp_path, capsys):
    (tmp_path / "open.toml").write_text(SCENE)
    (tmp_path / "f.toml").write_text(FLEET)
    f = str(tmp_path / "f.toml")
    plan = arcpath.plan_fleet(f)
    name, t_cross = _first(plan)
    code = main(["fleet", f, "--no-rrd", "--no-dependencies", "--delay", f"{name}:{t_cross - 0.5}:15"])
    err = capsys.readouterr().err
    assert code == 4 and "robot contacts" in err
    assert main(["fleet", f, "--no-rrd", "--delay", "zz:1:1"]) == 2
    assert "unknown robot 'zz'" in capsys.readouterr().err
    with pytest.raises(SystemExit) as ex:
        main(["fleet", f, "--no-rrd", "--delay", "a:1"])
    assert ex.value.code == 2


def test_cli_dead_end_swap_exits_3_naming_both(tmp_path, capsys):
    (tmp_path / "c.toml").write_text(
        'name = "corridor"\nbounds = [0.0, 0.0, 200.0, 100.0]\nclearance = 3.0\nmin_turn_radius = 3.0\n'
        "[points]\ni = [10, 50]\n"
        "[[obstacles]]\npolygon = [[0, 0], [120, 0], [120, 46.5], [0, 46.5]]\n"
        "[[obstacles]]\npolygon = [[0, 53.5], [120, 53.5], [120, 100], [0, 100]]\n"
    )
    (tmp_path / "f.toml").write_text(
        'scene = "c.toml"\n[[robots]]\nname = "inner"\nroute = [[10, 50], [60, 50]]\n'
        '[[robots]]\nname = "outer"\nroute = [[60, 50], [10, 50]]\n'
    )
    code = main(["fleet", str(tmp_path / "f.toml"), "--no-rrd"])
    err = capsys.readouterr().err
    assert code == 3
    assert "'inner'" in err and "'outer'" in err and err.count("\n") == 1


def test_api_exports():
    assert callable(arcpath.plan_fleet) and callable(arcpath.simulate_fleet)
    assert "plan_fleet" in arcpath.__all__ and "simulate_fleet" in arcpath.__all__


def test_demo_fleet_task_writes_its_files(tmp_path):
    from arcpath.demo import run_fleet_demo

    (tmp_path / "open.toml").write_text(SCENE)
    (tmp_path / "f.toml").write_text(FLEET)
    out = run_fleet_demo(tmp_path / "logs", fleet_file=tmp_path / "f.toml")
    assert out["clean"] and out["robot_contacts"] == 0
    for ext in ("rrd", "png", "json"):
        assert (tmp_path / "logs" / f"fleet-cumcm2012.{ext}").stat().st_size > 0
    saved = json.loads((tmp_path / "logs" / "fleet-cumcm2012.json").read_text())
    assert saved["makespan"] == pytest.approx(out["makespan"]) and saved["lower_bound"] == pytest.approx(36.25)


@pytest.mark.parametrize("kind", ["exploding", "nan velocity"])
def test_a_fleet_robot_whose_state_blows_up_is_stopped_at_that_step(cross_plan, monkeypatch, kind):
    """The fleet's monitors are sim.run.check_batch: a robot whose state blows
    up (an exploding speed, NaN) ends as an invalid state at the step it
    happened, once, not as whatever a later finding calls it (without the
    check a NaN state went on as a tracking fault, an exploding one as
    several)."""
    from arcpath.sim.fleet import FleetWorld
    from arcpath.sim.params import SimParams
    from arcpath.sim.types import END_INVALID

    at_step = 601  # not a control tick (every 4 steps), not a batch boundary
    original = FleetWorld.step
    victim = cross_plan.trajectories[0].name

    def step(self, dt):
        original(self, dt)
        self._steps = getattr(self, "_steps", 0) + 1
        if self._steps == at_step:
            body = next(r for r in self.robots if r.name == victim).body
            body.velocity = (math.nan, math.nan) if kind == "nan velocity" else (300.0, 0.0)

    monkeypatch.setattr(FleetWorld, "step", step)
    run = simulate_fleet(cross_plan)
    hit = next(r for r in run.robots if r.name == victim)
    other = next(r for r in run.robots if r.name != victim)
    fault = [e for e in hit.events if e.kind == "fault"]
    assert len(fault) == 1 and fault[0].details["reason"] == END_INVALID, hit.events
    assert fault[0].t == pytest.approx(at_step * SimParams().dt, abs=1e-9) and hit.time == fault[0].t
    assert not hit.reached_goal
    # the other robot is judged on its own state (it may wait at the crossing for the stopped one)
    assert not any(e.kind == "fault" and e.details["reason"] == END_INVALID for e in other.events)


def _hold_before_the_crossing(plan, s_hold=84.0):
    """A delay that stops the first robot through the crossing 6 u short of the
    other's line (its centre at x = 60 + s_hold, the other's path at x = 150):
    under the plan's clock the other passes it closer than the separation (6 u)
    but farther than the bodies' contact distance (2 radii, 4 u)."""
    name, _ = _first(plan)
    traj = next(t for t in plan.trajectories if t.name == name)
    return Delay(name, float(traj.time_at(np.array([s_hold]))[0]), 15.0)


def test_a_run_closer_than_the_separation_without_contact_is_not_clean(cross_plan):
    """Without the separation in ``clean`` this run was clean (exit 0): no contact,
    every robot arrived, yet the two passed 5.33 u apart against a required 6 u."""
    delay = _hold_before_the_crossing(cross_plan)
    run = simulate_fleet(cross_plan, rule="schedule", delays=[delay])
    assert run.robot_contacts == 0 and all(r.reached_goal and r.clean for r in run.robots)
    assert 4.0 < run.min_separation < 6.0 and run.required_separation == 6.0
    assert run.separation_broken and not run.clean
    assert run.closest_pair == ("a", "b")
    # the closest moment is the least of the logged separation trace, while the held robot waits
    k = int(np.argmin(run.separation["min_distance"]))
    assert run.t_min_separation == pytest.approx(run.separation["t"][k], abs=SimParams().substeps * SimParams().dt)
    assert delay.t < run.t_min_separation < delay.t + delay.duration
    # the same crossing kept apart by the dependency rule keeps the separation and stays clean
    kept = simulate_fleet(cross_plan, delays=[delay])
    assert not kept.separation_broken and kept.clean and kept.min_separation >= 6.0


def test_cli_exits_4_naming_the_pair_that_broke_the_separation(tmp_path, capsys):
    (tmp_path / "open.toml").write_text(SCENE)
    (tmp_path / "f.toml").write_text(FLEET)
    f = str(tmp_path / "f.toml")
    delay = _hold_before_the_crossing(arcpath.plan_fleet(f))
    code = main(["fleet", f, "--no-rrd", "--no-dependencies", "--delay", f"{delay.robot}:{delay.t!r}:15"])
    cap = capsys.readouterr()
    assert code == 4
    assert cap.err.count("\n") == 1 and "separation broken" in cap.err and "a and b" in cap.err
    assert "required 6 u" in cap.err and "robot contacts" not in cap.err
    assert "min separation 5.3" in cap.out


def test_a_long_delay_costs_the_physics_steps_of_a_short_one(cross_plan, monkeypatch):
    """While every robot is held or parked the run skips to the next clock time
    without stepping the physics: a 1e7 s delay takes as many physics steps as a
    15 s one (before, every step of the hold was stepped: 2.4e9 steps for 1e7 s),
    and the result is the one stepping every step gives (the witness)."""
    from arcpath.sim.fleet import FleetWorld

    counted = {"n": 0}
    original = FleetWorld.step

    def step(self, dt):
        counted["n"] += 1
        original(self, dt)

    monkeypatch.setattr(FleetWorld, "step", step)
    name, t_cross = _first(cross_plan)

    def run(duration, **kw):
        counted["n"] = 0
        out = simulate_fleet(cross_plan, delays=[Delay(name, t_cross - 0.5, duration)], **kw)
        assert out.physics_steps == counted["n"]
        return out

    short, stepped, long = run(15.0), run(15.0, skip_rest=False), run(1e7)
    dt = SimParams().dt
    # the witness steps through the hold: 15 s / dt more steps than the skipping run, less the braking
    assert stepped.physics_steps - short.physics_steps > 0.9 * 15.0 / dt
    assert long.physics_steps == short.physics_steps
    for a, b in zip(short.robots, stepped.robots):
        assert a.reached_goal and b.reached_goal and a.time == pytest.approx(b.time, abs=1e-6)
        assert a.trace["x"][-1] == pytest.approx(b.trace["x"][-1], abs=1e-6)
    assert short.min_separation == pytest.approx(stepped.min_separation, abs=1e-9)
    # the long delay: the delayed robot arrives 1e7 s late, the other waits for it, nobody touches
    assert long.clean and long.min_separation >= 6.0
    times = {r.name: r.time for r in long.robots}
    short_times = {r.name: r.time for r in short.robots}
    for n in times:
        assert times[n] == pytest.approx(short_times[n] + 1e7 - 15.0, abs=1e-3)


def test_a_fleet_of_one_says_no_other_robot(tmp_path, capsys):
    (tmp_path / "open.toml").write_text(SCENE)
    (tmp_path / "f.toml").write_text(FLEET.split('[[robots]]\nname = "b"')[0])
    assert main(["fleet", str(tmp_path / "f.toml"), "--no-rrd"]) == 0
    out = capsys.readouterr().out
    assert "min separation no other robot" in out and "inf" not in out and "1 robot on" in out
    assert main(["fleet", str(tmp_path / "f.toml"), "--no-rrd", "--json"]) == 0
    js = json.loads(capsys.readouterr().out)
    assert js["min_separation"] is None and js["closest_pair"] is None and js["separation_broken"] is False
